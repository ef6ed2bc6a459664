//! `simulate system.toml [-o results.h5] [--csv DIR] [--vtu DIR [--vtu-every K]] [--plot] [--study]`:
//! runs a scene and writes its outputs, optionally a ParaView animation, SVG plots and the
//! error-against-run-time study of its `[study]` table. `simulate system.toml --fmu out.fmu`
//! packages the scene as an FMI 2.0 co-simulation FMU instead (docs/embedding-fmu.md).
//! `simulate system.toml --emit-jobs DIR`, `simulate --run-job DIR/jobs/job-K.toml` and
//! `simulate system.toml --collect DIR` make the same study as independent batch jobs (a Slurm
//! job array).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use flexbody_io::results::significant;
use flexbody_runtime::animation::Animation;
use flexbody_runtime::plot::write_plots;
use indicatif::{ProgressBar, ProgressStyle};

/// Simulate a mechanism of reduced flexible and rigid bodies described by a scene file.
#[derive(Parser, Debug)]
#[command(name = "simulate", version, about)]
struct Args {
    /// Scene file (TOML, see docs/scene-format.md).
    #[arg(required_unless_present = "run_job")]
    scene: Option<PathBuf>,
    /// Results file (HDF5, see docs/results-format.md); default: <scene>.results.h5 next to the scene.
    /// Its folder is created if missing (as for --csv and --vtu).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write one CSV file per output into this folder (created with its parents if missing).
    /// With --study, the reference's outputs go to DIR/reference/ too (and with --keep-variants
    /// each variant's to DIR/v1/, DIR/v2/, …); with --collect, every run's.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Write the deformed surfaces of all bodies as a ParaView animation into this folder:
    /// `<body>_<step>.vtu` files and one `<body>.pvd` series per body (see docs/vtu.md); the
    /// folder is created with its parents if missing.
    #[arg(long, value_name = "DIR")]
    vtu: Option<PathBuf>,
    /// With --vtu: write every K-th step (step 0 included).
    #[arg(long, value_name = "K", default_value_t = 1, requires = "vtu")]
    vtu_every: usize,
    /// Write one SVG plot per output, `<results stem>_<output>.svg` next to the results file.
    #[arg(long)]
    plot: bool,
    /// Also run the scene's `[study]` (reference and variants) and write `study.csv`,
    /// `study.svg` (error against wall time) and the reference run's results `reference.h5`
    /// (the format of -o) next to the results file.
    #[arg(long)]
    study: bool,
    /// With --study: keep every variant's results too, `v1.h5`, `v2.h5`, … next to
    /// reference.h5 (each as large as a results file of its run).
    #[arg(long, requires = "study")]
    keep_variants: bool,
    /// With --study: run N variants at the same time, each on its own thread (the reference
    /// runs first, alone). study.csv and study.svg hold the same rows in the same order as a
    /// serial study; the wall times of runs that share the cores include that contention, so
    /// time comparisons want N ≤ cores / threads per run (or a serial study).
    #[arg(long, value_name = "N", default_value_t = 1, requires = "study")]
    jobs: usize,
    /// Do not run: write the scene's `[study]` as independent jobs into DIR (created if
    /// missing): one job input per run (`jobs/job-K.toml`, K = 0 the reference, K the variant
    /// vK), a Slurm job-array script `study.sbatch` (task K = `$SLURM_ARRAY_TASK_ID` runs job
    /// K) and a shell runner `run-jobs.sh` (every job in turn). Then run them and `--collect DIR`.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["study", "output", "csv", "vtu", "plot", "collect"])]
    emit_jobs: Option<PathBuf>,
    /// Run one job of an emitted study (what study.sbatch and run-jobs.sh call): the run
    /// alone, its best wall time measured by the job itself; writes `results/job-K.h5` and
    /// `results/job-K.toml` in the jobs folder. A run that fails is recorded (a failed row, as
    /// in a serial study) and the exit status is 0; it is 1 only if nothing could be recorded.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scene", "study", "output", "csv", "vtu", "plot", "emit_jobs", "collect"])]
    run_job: Option<PathBuf>,
    /// Do not run: read the finished jobs in DIR (from `--emit-jobs DIR`) and write study.csv,
    /// study.svg and reference.h5 into DIR: the rows of a serial `--study` (every column but
    /// wall_time_s and repeats, which are each job's own; every job's results stay in
    /// DIR/results/). With --csv DIR2, every run's outputs as CSV in DIR2/reference/,
    /// DIR2/v1/, …. Refused, naming each, if a job has not finished.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["study", "output", "vtu", "plot"])]
    collect: Option<PathBuf>,
    /// No progress bar, no notes (nodes picked by position) and no run summary: only errors,
    /// and with --study its results, one line per run (`study  v1 …: error …`); the study's
    /// notes and file names are part of the summary and left out too.
    #[arg(short, long)]
    quiet: bool,
    /// Do not run: package the scene as an FMI 2.0 co-simulation FMU (docs/embedding-fmu.md):
    /// modelDescription.xml (the scene's inputs — point-load components, drive set-points — and
    /// output columns with units), the shared library libflexbody_fmu.so (built by `cargo
    /// build --release -p flexbody-fmu`, found next to `simulate` or at $FLEXBODY_FMU_LIBRARY)
    /// and the scene with its body files, deflated. Prints the inputs by name and any point
    /// load that is none (a constant global `value`: give it a `table`). Written atomically.
    #[arg(long, value_name = "OUT.fmu", conflicts_with_all = ["study", "csv", "vtu", "plot", "output", "emit_jobs", "collect", "run_job"])]
    fmu: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `--fmu`: the FMU of the scene.
fn export_fmu(args: &Args, out: &std::path::Path) -> Result<(), String> {
    use flexbody_runtime::fmu_export;
    let library = fmu_export::find_library().map_err(|e| e.to_string())?;
    let scene = args
        .scene
        .as_ref()
        .ok_or("give the scene file to package (simulate system.toml --fmu out.fmu)")?;
    let s = fmu_export::export_fmu(scene, out, &library).map_err(|e| e.to_string())?;
    if !args.quiet {
        println!("{}", fmu_summary(out, &s));
    }
    Ok(())
}

/// The lines `simulate --fmu` prints: counts, the inputs by name, why a point load is none.
fn fmu_summary(out: &std::path::Path, s: &flexbody_runtime::fmu_export::FmuSummary) -> String {
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let mut text = format!(
        "FMU {} (FMI 2.0 co-simulation, model identifier {}): {}, {}, {}",
        out.display(),
        s.model_identifier,
        plural(s.inputs.len(), "input", "inputs"),
        plural(s.outputs, "output", "outputs"),
        plural(s.body_files.len(), "body file", "body files"),
    );
    if !s.inputs.is_empty() {
        text += &format!("\n  inputs: {}", s.inputs.join(", "));
    }
    for load in &s.constant_loads {
        text += &format!(
            "\n  load '{load}' is no input: it has a constant global `value` (a potential in \
             the energy balance); give it a `table` (or `frame = \"marker\"`) to set it from \
             the master"
        );
    }
    text
}

fn run(args: &Args) -> Result<(), String> {
    if let Some(out) = &args.fmu {
        return export_fmu(args, out);
    }
    if args.jobs == 0 {
        return Err(
            "--jobs 0: give the number of variants to run at the same time, at least 1".into(),
        );
    }
    if let Some(job) = &args.run_job {
        return run_job(job, args.quiet);
    }
    let scene_path = args
        .scene
        .clone()
        .ok_or("give the scene file (simulate system.toml …)")?;
    let scene = flexbody_io::scene::load_scene(&scene_path).map_err(|e| e.to_string())?;
    if (args.study || args.emit_jobs.is_some() || args.collect.is_some()) && scene.study.is_none() {
        let scene = scene_path.display().to_string();
        return Err(flexbody_runtime::study::StudyError::NoStudy { scene }.to_string());
    }
    if let Some(dir) = &args.emit_jobs {
        return emit_jobs(&scene, dir, args.quiet);
    }
    if let Some(dir) = &args.collect {
        return collect_jobs(&scene, dir, args.csv.as_deref(), args.quiet);
    }
    let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| scene_path.with_extension("results.h5"));
    // the folder of the results file is made before the run, so a long run cannot fail at
    // its end for a missing folder (the file itself is still written atomically)
    create_folder_of(&out)?;
    if !args.quiet {
        for pick in &built.node_picks {
            eprintln!("simulate: {pick}");
        }
    }
    let end = built.settings.end_time;
    let started = std::time::Instant::now();
    let bar = ProgressBar::hidden();
    let mut shown = false;
    let mut progress = |t: f64| {
        if args.quiet {
            return;
        }
        if !shown && started.elapsed().as_secs_f64() > 1.0 {
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            bar.set_length(1000);
            bar.set_style(
                ProgressStyle::with_template(
                    "simulate [{bar:40}] {percent:>3}% t = {msg} s, eta {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            shown = true;
        }
        if shown {
            bar.set_position((1000.0 * t / end) as u64);
            bar.set_message(format!("{t:.4}"));
        }
    };
    let name = scene_path.display().to_string();
    let mut vtu_files = 0;
    // Ctrl-C stops the run after the current step; the results so far are written and marked
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let stop = stop.clone();
        // a second handler cannot be installed (e.g. in tests); then Ctrl-C just ends the process
        let _ = ctrlc::set_handler(move || stop.store(true, std::sync::atomic::Ordering::Relaxed));
    }
    let outcome = match &args.vtu {
        None => flexbody_runtime::run::run_partial(
            &built,
            &name,
            &mut progress,
            &mut |_, _, _| Ok(()),
            Some(&stop),
        )
        .map_err(|e| e.to_string())?,
        Some(dir) => {
            let mut animation = Animation::new(&scene, &built.system, dir, args.vtu_every)
                .map_err(|e| e.to_string())?;
            let run = flexbody_runtime::run::run_partial(
                &built,
                &name,
                &mut progress,
                &mut |s, st, k| animation.observe(s, st, k),
                Some(&stop),
            );
            // frames written so far stay a valid series even if the run failed
            let frames = animation.finish();
            let run = run.map_err(|e| e.to_string())?;
            vtu_files = frames.map_err(|e| e.to_string())?;
            run
        }
    };
    let result = outcome.result;
    bar.finish_and_clear();
    flexbody_io::results::write_hdf5(&out, &result.recorder, &result.summary)
        .map_err(|e| e.to_string())?;
    if let Some(dir) = &args.csv {
        flexbody_io::results::write_csv(dir, &result.recorder).map_err(|e| e.to_string())?;
    }
    let plots = if args.plot {
        let dir = match out.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let stem = out.file_stem().unwrap_or_default().to_string_lossy();
        write_plots(&dir, &format!("{stem}_"), &result.recorder).map_err(|e| e.to_string())?
    } else {
        Vec::new()
    };
    if let Some(e) = outcome.error {
        return Err(format!(
            "{e}\n  the results up to t = {} s are in {} (summary status: {:?})",
            result.summary.simulated_time_s,
            out.display(),
            result.summary.status
        ));
    }
    if result.summary.status != flexbody_io::results::STATUS_COMPLETE {
        eprintln!(
            "simulate: {}; the results up to there are in {}",
            result.summary.status,
            out.display()
        );
        return Err("interrupted".to_string());
    }
    if args.quiet {
        for w in &result.summary.warnings {
            eprintln!("simulate: warning: {w}");
        }
    }
    if !args.quiet {
        let s = &result.summary;
        println!(
            "simulated {} s with {} in {} steps of {} s",
            s.simulated_time_s, s.integrator, s.steps, s.step
        );
        println!(
            "  Newton iterations     {} ({:.2} per step), factorisations {}, rejected steps {}",
            s.newton_iterations,
            s.newton_iterations as f64 / s.steps.max(1) as f64,
            result.stats.factorizations,
            s.rejected_steps
        );
        println!(
            "  wall time             {:.3} s ({} µs per step), real-time factor {}",
            s.wall_time_s,
            significant(1e6 * s.wall_time_s / s.steps.max(1) as f64, 3),
            significant(s.real_time_factor, 3)
        );
        println!(
            "  energy drift          {:.3e} (max |E + W_diss − W_ext − E0| / max(T + U, |V − V0|, W_diss, |W_ext|))",
            s.energy_drift
        );
        let b = &result.balance;
        println!(
            "  work                  dissipated {:.4e} J, external {:.4e} J (E0 = {:.4e} J, scale {:.4e} J)",
            b.work.dissipated, b.work.external, b.initial_energy, b.scale
        );
        println!(
            "  constraint drift      {:.3e} (max scaled |g|)",
            s.constraint_drift
        );
        if s.linearity.is_finite() {
            println!(
                "  linearity             {:.3e} (max peak elastic displacement / body size; limit {})",
                s.linearity,
                flexbody_runtime::linearity::LINEARITY_LIMIT
            );
        }
        let system = &built.system;
        for line in flexbody_runtime::formulation::geometric_stiffening_lines(system.bodies()) {
            println!("  geometric stiffening  {line}");
        }
        for w in &s.warnings {
            println!("  warning               {w}");
        }
        for t in &s.hot_spots {
            print_hot_spots(t);
        }
        println!("  results               {}", out.display());
        if let Some(dir) = &args.csv {
            println!("  csv                   {}/", dir.display());
        }
        if let Some(dir) = &args.vtu {
            println!(
                "  animation             {vtu_files} .vtu files and one .pvd per body in {}/",
                dir.display()
            );
        }
        for p in &plots {
            println!("  plot                  {}", p.display());
        }
    }
    if args.study {
        study(args, &scene, &out)?;
    }
    Ok(())
}

/// The hot-spot table of a `max_von_mises` output in the run's summary: rank, node, peak von
/// Mises stress, when, and where (mesh coordinates).
fn print_hot_spots(t: &flexbody_io::results::HotSpots) {
    println!(
        "  hot spots             output '{}' at {}: {} most loaded nodes (peak von Mises over the run)",
        t.output,
        t.at,
        t.rows.len()
    );
    println!(
        "    {:>4} {:>8} {:>12} {:>10}   mesh position (x, y, z) m",
        "rank", "node", "peak Pa", "time s"
    );
    for (k, r) in t.rows.iter().enumerate() {
        let [x, y, z] = r.position;
        println!(
            "    {:>4} {:>8} {:>12.4e} {:>10.4}   ({x:.4}, {y:.4}, {z:.4})",
            k + 1,
            r.node,
            r.peak,
            r.time
        );
    }
}

/// Creates the folder of the results file `out` and its parents if missing (as `--csv` and
/// `--vtu` do for theirs); an error names the folder and says what to check.
fn create_folder_of(out: &std::path::Path) -> Result<(), String> {
    let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) else {
        return Ok(());
    };
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "{}: cannot write the results: {} exists and is not a folder; choose another output path",
            out.display(),
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        format!(
            "{}: cannot create the folder {} of the results file: {e}; check the path and that its parent is writable",
            out.display(),
            dir.display()
        )
    })
}

/// One result line per study run (`study  v1 …: 0.012 s (best of 20), …`), printed with -q too
/// (`simulate --help`); the model line only without -q.
fn print_row(row: &flexbody_runtime::study::StudyRow, quiet: bool) {
    use flexbody_runtime::linearity::{ENERGY_DRIFT_LIMIT, LINEARITY_LIMIT};
    let above = |x: f64, limit: f64| {
        if x > limit {
            format!(" (above its limit {limit})")
        } else {
            String::new()
        }
    };
    let what = format!(
        "{} {}{}{}, step {} s, rho_inf {}",
        row.id,
        row.formulation,
        row.modes.map_or(String::new(), |m| {
            format!(" {m} mode{}", if m == 1 { "" } else { "s" })
        }),
        row.file
            .as_ref()
            .map_or(String::new(), |f| format!(", {f}")),
        row.step,
        row.rho_inf
    );
    if let (Some(m), false) = (&row.model, quiet) {
        println!("study  {} model: {m}", row.id);
    }
    match &row.outcome {
        Ok(r) => println!(
            "study  {what}: {:.3} s (best of {}), {} steps, {} rejected, {} Newton \
             iterations, energy drift {:.2e}{}{}, error {:.3e}{}",
            r.wall_time_s,
            r.repeats,
            r.steps,
            r.rejected_steps,
            r.newton_iterations,
            r.energy_drift,
            above(r.energy_drift, ENERGY_DRIFT_LIMIT),
            // no flexible body (rigid): no linearity figure, as in study.csv
            if r.linearity.is_finite() {
                format!(
                    ", linearity {:.2e}{}",
                    r.linearity,
                    above(r.linearity, LINEARITY_LIMIT)
                )
            } else {
                String::new()
            },
            r.error,
            r.stress_error
                .map_or(String::new(), |e| format!(", stress error {e:.3e}"))
        ),
        Err(why) => println!("study  {what}: FAILED: {why}"),
    }
}

/// `--study`: runs the reference and the variants, prints one line per run, writes
/// `study.csv` and `study.svg` in the folder of the results file `out`.
fn study(
    args: &Args,
    scene: &flexbody_io::scene::Scene,
    out: &std::path::Path,
) -> Result<(), String> {
    use flexbody_runtime::study::{run_study_with, scene_options, StudyOptions};
    let quiet = args.quiet;
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let options = StudyOptions {
        jobs: args.jobs,
        results_dir: Some(dir.clone()),
        keep_variants: args.keep_variants,
        csv_dir: args.csv.clone(),
        ..scene_options(scene)
    };
    let report = run_study_with(scene, &options, &mut |row| print_row(row, quiet))
        .map_err(|e| e.to_string())?;
    write_and_summarise(&dir, &report, quiet)?;
    if !quiet {
        println!(
            "  reference results     {}",
            dir.join("reference.h5").display()
        );
        if args.keep_variants {
            println!("  variant results       {}", dir.join("v<K>.h5").display());
        }
        if let Some(c) = &args.csv {
            println!(
                "  reference as CSV      {}/<output>.csv",
                c.join("reference").display()
            );
            if args.keep_variants {
                println!(
                    "  variants as CSV       {}/<output>.csv",
                    c.join("v<K>").display()
                );
            }
        }
    }
    Ok(())
}

/// Writes study.csv and study.svg into `dir`; prints the study's warnings (with -q on stderr);
/// without -q, the variants that cost more than the reference, what was not compared, the
/// reference's model and the files.
fn write_and_summarise(
    dir: &std::path::Path,
    report: &flexbody_runtime::study::StudyReport,
    quiet: bool,
) -> Result<(), String> {
    let [csv, svg] =
        flexbody_runtime::study::write_study(dir, report).map_err(|e| e.to_string())?;
    if quiet {
        for w in &report.warnings {
            eprintln!("simulate: warning: study {w}");
        }
    }
    if !quiet {
        for w in &report.warnings {
            println!("  warning               {w}");
        }
        if let Some(hint) = flexbody_runtime::study::notes::cost_hint(report) {
            println!("  cost                  {hint}");
        }
        if !report.still.is_empty() {
            println!(
                "  not compared (no motion in the reference): {}",
                report.still.join(", ")
            );
        }
        for o in &report.left_out {
            println!("  not compared: {}: {}", o.name, o.reason);
        }
        let differ: Vec<&str> = report
            .variants
            .iter()
            .filter(|v| v.model.is_some() && v.model != report.reference.model)
            .map(|v| v.id.as_str())
            .collect();
        if let Some(m) = &report.reference.model {
            if differ.is_empty() {
                println!("  reference model       {m}: the same model as every variant, so the errors are truncation");
            } else {
                println!(
                    "  reference model       {m}; another frame or interface model in {}: the error there contains that difference besides truncation",
                    differ.join(", ")
                );
            }
        }
        println!("  study table           {}", csv.display());
        println!("  study plot            {}", svg.display());
    }
    Ok(())
}

/// `--emit-jobs DIR`: writes the study as jobs and says how to run and collect them.
fn emit_jobs(
    scene: &flexbody_io::scene::Scene,
    dir: &std::path::Path,
    quiet: bool,
) -> Result<(), String> {
    let simulate = std::env::current_exe()
        .and_then(|p| p.canonicalize())
        .map_err(|e| format!("cannot find the simulate binary for the job scripts: {e}"))?;
    let e = flexbody_runtime::study::jobs::emit_jobs(scene, dir, &simulate)
        .map_err(|e| e.to_string())?;
    if !quiet {
        println!(
            "study jobs            {} (job 0 the reference, job K variant vK) in {}/jobs",
            e.jobs,
            e.folder.display()
        );
        println!("  Slurm job array     sbatch {}", e.sbatch.display());
        println!("  or one after other  sh {}", e.runner.display());
        println!(
            "  then                simulate {} --collect {}",
            scene.path().display(),
            dir.display()
        );
    }
    Ok(())
}

/// `--run-job FILE`: makes one job's run in the job's working folder and prints its line.
fn run_job(job: &std::path::Path, quiet: bool) -> Result<(), String> {
    let file = job
        .canonicalize()
        .map_err(|e| format!("{}: cannot read the job input: {e}", job.display()))?;
    let input = flexbody_io::study_jobs::JobInput::read(&file).map_err(|e| e.to_string())?;
    std::env::set_current_dir(&input.working_dir).map_err(|e| {
        format!(
            "{}: cannot change into the job's working folder {}: {e}; run the jobs where that \
             folder exists (or emit them again there)",
            file.display(),
            input.working_dir.display()
        )
    })?;
    let r = flexbody_runtime::study::jobs::run_job(&file).map_err(|e| e.to_string())?;
    match &r.outcome {
        Ok((wall, repeats)) => println!(
            "study job {} ({}): {wall:.3} s (best of {repeats})",
            r.index, r.run
        ),
        Err(why) => println!("study job {} ({}): FAILED: {why}", r.index, r.run),
    }
    if !quiet {
        println!("  outcome             {}", r.outcome_file.display());
    }
    Ok(())
}

/// `--collect DIR`: the study from finished jobs, written into DIR.
fn collect_jobs(
    scene: &flexbody_io::scene::Scene,
    dir: &std::path::Path,
    csv: Option<&std::path::Path>,
    quiet: bool,
) -> Result<(), String> {
    let report = flexbody_runtime::study::jobs::collect_jobs_with(scene, dir, csv, &mut |row| {
        print_row(row, quiet)
    })
    .map_err(|e| e.to_string())?;
    write_and_summarise(dir, &report, quiet)?;
    if !quiet {
        println!(
            "  reference results     {}",
            dir.join("reference.h5").display()
        );
        if let Some(c) = csv {
            println!(
                "  run outputs as CSV    {}/<run>/<output>.csv (reference, v1, v2, …)",
                c.display()
            );
        }
    }
    Ok(())
}
