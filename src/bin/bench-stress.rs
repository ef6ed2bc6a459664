//! `bench-stress`: what stress outputs cost a run (BENCHMARKS.md, "Stress output cost").
//!
//! ```text
//! cargo run --release --bin bench-stress -- [--out DIR] [--modes 16] [--end 1.0] [--repeats 3]
//! ```
//!
//! The bundled pendulum block (`data/meshes/block_tet10.msh`, 6590 nodes, steel) reduced to a
//! Craig–Bampton body on `left` with `--modes` fixed-interface modes and `--stress-modes`, swung
//! on its hinge under gravity (1 ms steps) as `ffrf`, with one tip `position` output and then
//! in addition: `stress` at a set of 1000 nodes (every 6th mesh node), `von_mises` at the same
//! nodes, and `max_von_mises` of the whole body (all 6590 nodes every step, with its hot-spot
//! table); each in double and in single precision (`stress_precision = "single"`: f32 rows
//! and products), each on one thread and with `stress_threads = 2` (each batch's panels in
//! two groups, one per thread, each thread handing out its own group,
//! docs/theory.md §13.24). The scenes are built first and the run without stress outputs is run twice
//! untimed (the host's warm-up); then the `--repeats` rounds run every case once in turn
//! (round robin), so that no case pays the warm-up or a slow phase of the host alone.
//! Each case: best of its `--repeats` runs of the integration (the summary's wall time,
//! recording included, and the process CPU time), and the wall and CPU ratios to the run
//! without stress outputs, one thread and two side by side; then the stress
//! output evaluated alone at the run's final state as the run evaluates it (batches of
//! `BATCH_ROWS` rows, docs/theory.md §13.14): µs per row and GFLOP/s of its product. Wall and
//! process CPU times are both given: on a loaded machine the wall clock also counts the time
//! the process waits for a core.
//!
//! First (and alone with `--floor`): the compute floor of the batched evaluation, faer's
//! matrix–matrix product of a 6000 × m block (1000 nodes, m = `--modes` + 6 columns of the
//! Craig–Bampton basis) with an m × B block of modal coordinates, B = 16 … 256, in panels of
//! 64 nodes as the runtime forms it, in f64 and f32 on one thread, and by the runtime's own
//! register-tiled kernels in f64 and f32 (docs/theory.md §13.20, §13.24): GFLOP/s and µs per row
//! (2·6000·m flop each).

use std::path::{Path, PathBuf};

use flexbody::bench::{self, process_cpu_seconds, root, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

struct Opts {
    out: PathBuf,
    modes: usize,
    end: f64,
    repeats: usize,
    /// Only the compute floor of the batched product.
    floor_only: bool,
}

const USAGE: &str =
    "usage: bench-stress [--out DIR] [--modes N] [--end SECONDS] [--repeats N] [--floor]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        modes: 16,
        end: 1.0,
        repeats: 3,
        floor_only: false,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--modes" => o.modes = args.parsed(&a)?,
            "--end" => o.end = args.parsed(&a)?,
            "--repeats" => o.repeats = args.parsed(&a)?,
            "--floor" => o.floor_only = true,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.repeats == 0 || o.modes == 0 || o.end.is_nan() || o.end <= 0.0 {
        return Err(OptionError::Invalid(
            "--repeats and --modes must be at least 1 and --end positive".into(),
        ));
    }
    Ok(o)
}

fn main() {
    bench::main("bench-stress", USAGE, parse, |o| run(&o));
}

/// The pendulum scene on body file `file` with the extra `outputs` (TOML text).
fn scene(file: &Path, o: &Opts, outputs: &str) -> String {
    format!(
        "[simulation]\nend_time = {end}\nstep = 1e-3\nintegrator = \"generalized-alpha\"\nrho_inf = 0.8\n\
         gravity = [0.0, -9.81, 0.0]\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = {file:?}\nmodes = {modes}\n\n\
         [[joint]]\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n\n\
         [[output]]\nname = \"tip\"\nat = \"arm#525\"\nquantity = \"position\"\n\n{outputs}",
        end = o.end,
        modes = o.modes,
        file = file.display().to_string()
    )
}

/// One case: the best integration wall time over the repeats \[s\], the steps, the outputs'
/// values per row, and the stress output's evaluation alone (if the case has one).
struct Case {
    /// Best wall time of the run (the summary's) \[s\].
    wall: f64,
    /// Best CPU time of the run (process CPU clock, page faults included) \[s\].
    cpu: f64,
    steps: u64,
    width: usize,
    kernel: Option<Kernel>,
}

impl Case {
    /// No run yet.
    fn new() -> Case {
        Case {
            wall: f64::INFINITY,
            cpu: f64::INFINITY,
            steps: 0,
            width: 0,
            kernel: None,
        }
    }
}

/// The stress output evaluated alone at the run's final state, as the run records it (a
/// batch of `BATCH_ROWS` rows for a modal body, `StressProbe::evaluate_block`, the hot-spot
/// bookkeeping included), per row.
struct Kernel {
    /// Recovery data one evaluation reads \[bytes\] (once per batch).
    bytes: usize,
    /// Best CPU time of one row (all threads of the process) \[s\].
    seconds: f64,
    /// Best wall time of one row \[s\].
    wall: f64,
    /// Flop of one row's product, 2·6k·m.
    flop: f64,
}

/// The scene key of the single-precision cases (docs/theory.md §13.14).
const SINGLE: &str = "stress_precision = \"single\"\n";

/// The scene key of the two-thread cases (docs/theory.md §13.20).
const TWO: &str = "stress_threads = 2\n";

/// Rows (÷ 8 batches) per timed pass of the kernel.
const KERNEL_REPS: usize = 200;

/// The scene `text` written to `dir/name.toml`, loaded and built.
fn build_case(
    dir: &Path,
    name: &str,
    text: &str,
) -> Result<flexbody_runtime::scene::Built, String> {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let scene = flexbody_io::scene::load_scene(&path).map_err(|e| e.to_string())?;
    flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())
}

/// One timed run of `built` into `case` (best wall and CPU so far), returning its final
/// state.
fn time_run(
    built: &flexbody_runtime::scene::Built,
    name: &str,
    case: &mut Case,
) -> Result<flexbody_runtime::integrator::State, String> {
    let c = process_cpu_seconds();
    let r =
        flexbody_runtime::run::run(built, name, &mut |_| {}).map_err(|e| format!("{name}: {e}"))?;
    case.cpu = case.cpu.min(process_cpu_seconds() - c);
    case.wall = case.wall.min(r.summary.wall_time_s);
    case.steps = r.summary.steps;
    case.width = r.recorder.outputs().map(|(s, _)| s.columns.len()).sum();
    Ok(r.state)
}

/// [`Kernel`] of the first stress output of `built` at `state`, best of `repeats` passes.
fn time_kernel(
    built: &flexbody_runtime::scene::Built,
    state: &flexbody_runtime::integrator::State,
    repeats: usize,
) -> Option<Kernel> {
    use flexbody_runtime::scene::OutputSource;
    let (plan, probe) = built.outputs.iter().find_map(|o| match &o.source {
        OutputSource::Stress(p) => Some((o, p)),
        _ => None,
    })?;
    let m = probe.batch_state()?;
    let batch = flexbody_runtime::run::BATCH_ROWS;
    let mut block = Vec::new();
    for _ in 0..batch {
        probe.push_state(&built.system, state.q.as_slice(), &mut block);
    }
    let mut scratch = flexbody_runtime::stress::StressScratch::default();
    let mut out = vec![0.0; batch * plan.columns.len()];
    let mut peaks = flexbody_runtime::stress::NodePeaks::new(probe.nodes().len());
    let times: Vec<f64> = (0..batch).map(|r| r as f64 * 1e-3).collect();
    let (mut seconds, mut wall) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats {
        let (t, clock) = (process_cpu_seconds(), std::time::Instant::now());
        for _ in 0..KERNEL_REPS / 8 {
            let book = Some((&mut peaks, &times[..]));
            probe.evaluate_block(&block, batch, &mut scratch, book, &mut out);
            std::hint::black_box(&mut out);
        }
        let rows = (KERNEL_REPS / 8 * batch) as f64;
        wall = wall.min(clock.elapsed().as_secs_f64() / rows);
        seconds = seconds.min((process_cpu_seconds() - t) / rows);
    }
    Some(Kernel {
        bytes: probe.bytes_per_evaluation(),
        seconds,
        wall,
        flop: 2.0 * (6 * probe.nodes().len() * m) as f64,
    })
}

/// Columns of the Craig–Bampton body besides its fixed-interface modes: the six constraint
/// modes of the RBE2 interface `left`.
const STATIC_COLUMNS: usize = 6;

/// Recorded rows per batch of the floor table.
const FLOOR_BATCHES: [usize; 5] = [16, 32, 64, 128, 256];

/// Rows of a panel of the floor's product (64 nodes, as the runtime's panels).
const FLOOR_PANEL: usize = 6 * 64;

/// Best CPU seconds of one faer product C = A Z (A: `rows` × `m`, Z: `m` × `b`, one
/// thread, in panels of [`FLOOR_PANEL`] rows) in `T`, best of `repeats` passes of enough products to last ≈ 20 ms.
fn gemm_seconds<T: faer::traits::ComplexField + Copy + From<f32>>(
    rows: usize,
    m: usize,
    b: usize,
    repeats: usize,
) -> f64 {
    let value = |i: usize| T::from(((i * 7919) % 1000) as f32 * 1e-3 - 0.5);
    let a: Vec<T> = (0..rows * m).map(value).collect();
    let z: Vec<T> = (0..m * b).map(|i| value(i + 17)).collect();
    let mut c: Vec<T> = vec![T::from(0.0); rows * b];
    let reps = (2e10 / (2.0 * (rows * m * b) as f64 * 1e3)).ceil().max(1.0) as usize;
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(3) {
        let t = process_cpu_seconds();
        let (a, z) = (
            faer::MatRef::from_column_major_slice(&a, rows, m),
            faer::MatRef::from_column_major_slice(&z, m, b),
        );
        for _ in 0..reps {
            for first in (0..rows).step_by(FLOOR_PANEL) {
                let h = FLOOR_PANEL.min(rows - first);
                faer::linalg::matmul::matmul(
                    faer::MatMut::from_column_major_slice_mut(&mut c[..h * b], h, b),
                    faer::Accum::Replace,
                    a.subrows(first, h),
                    z,
                    T::from(1.0),
                    faer::Par::Seq,
                );
                std::hint::black_box(&mut c);
            }
        }
        best = best.min((process_cpu_seconds() - t) / reps as f64);
    }
    best
}

/// Best CPU seconds of one product C = A Z as [`gemm_seconds`] in f64, by the runtime's
/// double-precision register tile (`flexbody_runtime::stress::double_panel_product`,
/// docs/theory.md §13.24) instead of faer.
fn double_kernel_seconds(rows: usize, m: usize, b: usize, repeats: usize) -> f64 {
    use flexbody_runtime::stress::double_panel_product;
    tile_seconds(rows, m, b, repeats, |v| v, double_panel_product)
}

/// Best CPU seconds of one product C = A Z as [`gemm_seconds`], by the runtime's
/// single-precision panel kernel (`flexbody_runtime::stress::single_panel_product`, the
/// register-tiled AVX2 + FMA kernel, docs/theory.md §13.20) instead of faer.
fn kernel_seconds(rows: usize, m: usize, b: usize, repeats: usize) -> f64 {
    use flexbody_runtime::stress::single_panel_product;
    tile_seconds(rows, m, b, repeats, |v| v as f32, single_panel_product)
}

/// Best CPU seconds of one product C = A Z (`rows` × `m` times `m` × `b`, the panels of
/// `FLOOR_PANEL` rows one after the other) by one of the runtime's register-tiled panel
/// products, on values `of(v)` of the same deterministic fill as [`gemm_seconds`].
fn tile_seconds<T: Copy + Default>(
    rows: usize,
    m: usize,
    b: usize,
    repeats: usize,
    of: fn(f64) -> T,
    product: fn(flexbody_runtime::stress::PanelShape, &[T], &[T], &mut [T]),
) -> f64 {
    use flexbody_runtime::stress::PanelShape;
    let value = |i: usize| of(((i * 7919) % 1000) as f64 * 1e-3 - 0.5);
    let a: Vec<T> = (0..rows * m).map(value).collect();
    let z: Vec<T> = (0..m * b).map(|i| value(i + 17)).collect();
    let mut c = vec![T::default(); rows * b];
    let reps = (2e10 / (2.0 * (rows * m * b) as f64 * 1e3)).ceil().max(1.0) as usize;
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(3) {
        let t = process_cpu_seconds();
        for _ in 0..reps {
            for first in (0..rows).step_by(FLOOR_PANEL) {
                let h = FLOOR_PANEL.min(rows - first);
                let shape = PanelShape {
                    rows: h,
                    inner: m,
                    columns: b,
                    lda: rows,
                };
                product(shape, &a[first..], &z, &mut c[..h * b]);
                std::hint::black_box(&mut c);
            }
        }
        best = best.min((process_cpu_seconds() - t) / reps as f64);
    }
    best
}

/// The floor table: per batch size B, f64 and f32 GFLOP/s and µs per recorded row of the
/// product of the 1000-node block.
fn floor_table(o: &Opts) -> String {
    let (rows, m) = (6000, o.modes + STATIC_COLUMNS);
    let flop = 2.0 * (rows * m) as f64;
    let mut md = format!(
        "Compute floor of the batched evaluation: faer `matmul` of the 6000 × {m} stress-mode \
         block (1000 nodes, {} modes + {STATIC_COLUMNS} static columns) with {m} × B modal \
         coordinates in panels of 64 nodes, one thread, CPU time, best of {} ({:.0} kflop per row):\n\n\
         | B | f64 GFLOP/s | f64 µs per row | f64 kernel GFLOP/s | f64 kernel µs per row | f32 GFLOP/s | f32 µs per row | f32 kernel GFLOP/s | f32 kernel µs per row |\n|---|---|---|---|---|---|---|---|---|\n",
        o.modes,
        o.repeats.max(3),
        flop / 1e3
    );
    for b in FLOOR_BATCHES {
        let d = gemm_seconds::<f64>(rows, m, b, o.repeats) / b as f64;
        let s = gemm_seconds::<f32>(rows, m, b, o.repeats) / b as f64;
        let k = kernel_seconds(rows, m, b, o.repeats) / b as f64;
        let dk = double_kernel_seconds(rows, m, b, o.repeats) / b as f64;
        md.push_str(&format!(
            "| {b} | {:.1} | {:.2} | {:.1} | {:.2} | {:.1} | {:.2} | {:.1} | {:.2} |\n",
            flop / d / 1e9,
            1e6 * d,
            flop / dk / 1e9,
            1e6 * dk,
            flop / s / 1e9,
            1e6 * s,
            flop / k / 1e9,
            1e6 * k
        ));
    }
    md
}

fn run(o: &Opts) -> Result<(), String> {
    println!("{}", floor_table(o));
    if o.floor_only {
        return Ok(());
    }
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let root = root();
    let file = o.out.join(format!("stress_block_cb{}.h5", o.modes));
    let started = std::time::Instant::now();
    let mut req = ReduceRequest::new(
        root.join("data/meshes/block_tet10.msh"),
        &file,
        o.modes,
        Materials::uniform(Material::preset("steel").map_err(|e| e.to_string())?),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf];
    req.stress_modes = true;
    reduce(&req, &Silent).map_err(|e| e.to_string())?;
    eprintln!(
        "bench-stress: reduced {} in {:.1} s",
        file.display(),
        started.elapsed().as_secs_f64()
    );
    let set: Vec<String> = (0..1000).map(|k| format!("\"arm#{}\"", 6 * k)).collect();
    let set = set.join(", ");
    let outputs = [
        (
            "stress at 1000 nodes",
            format!("[[output]]\nname = \"s\"\nat = [{set}]\nquantity = \"stress\"\n"),
        ),
        (
            "von_mises at 1000 nodes",
            format!("[[output]]\nname = \"vm\"\nat = [{set}]\nquantity = \"von_mises\"\n"),
        ),
        (
            "max_von_mises of all 6590 nodes",
            "[[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\n".to_string(),
        ),
    ];
    // (label, outputs, threads): the base, then per precision and output one and two threads
    let mut cases = vec![("no stress output".to_string(), String::new(), 1)];
    for (precision, key) in [("double", ""), ("single", SINGLE)] {
        for (label, text) in &outputs {
            for (threads, extra) in [(1, ""), (2, TWO)] {
                cases.push((
                    format!("{label}, {precision}"),
                    format!("{text}{key}{extra}"),
                    threads,
                ));
            }
        }
    }
    let mut built = Vec::new();
    for (k, (_, outputs, _)) in cases.iter().enumerate() {
        built.push(build_case(
            &o.out,
            &format!("stress{k}"),
            &scene(&file, o, outputs),
        )?);
    }
    // the host's warm-up: the base run twice, untimed
    for _ in 0..2 {
        time_run(&built[0], "warm-up", &mut Case::new())?;
    }
    let mut runs: Vec<Case> = cases.iter().map(|_| Case::new()).collect();
    let mut last = vec![None; cases.len()];
    for round in 0..o.repeats {
        for (k, b) in built.iter().enumerate() {
            last[k] = Some(time_run(b, &format!("stress{k}"), &mut runs[k])?);
        }
        eprintln!("bench-stress: round {} of {} done", round + 1, o.repeats);
    }
    for (k, state) in last.iter().enumerate() {
        if let Some(state) = state {
            runs[k].kernel = time_kernel(&built[k], state, o.repeats);
        }
    }
    print_tables(o, &cases, &runs);
    Ok(())
}

/// The run table (one and two threads side by side, wall and CPU ratios to the run without
/// stress outputs) and the kernel table of the `cases` (label, outputs, threads) and their
/// `runs`.
fn print_tables(o: &Opts, cases: &[(String, String, usize)], runs: &[Case]) {
    let base = &runs[0];
    let per_step = |t: f64| 1e6 * t / base.steps.max(1) as f64;
    println!(
        "Block `block_tet10.msh` (6590 nodes), Craig–Bampton on `left`, {} modes, `ffrf`, {} steps of 1 ms, \
         best of {} runs per case taken round robin after a warm-up (`bench-stress --modes {} --end {} --repeats {}`); \
         ratios to the run without stress outputs ({:.1} µs per step wall, {:.1} CPU):\n",
        o.modes,
        base.steps,
        o.repeats,
        o.modes,
        o.end,
        o.repeats,
        per_step(base.wall),
        per_step(base.cpu)
    );
    println!("| outputs besides the tip position | values per row | 1 thread: wall µs per step | wall ratio | CPU µs per step | CPU ratio | 2 threads: wall µs per step | wall ratio | CPU µs per step | CPU ratio |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let cells = |c: &Case| {
        format!(
            "{:.1} | {:.2} | {:.1} | {:.2}",
            per_step(c.wall),
            c.wall / base.wall,
            per_step(c.cpu),
            c.cpu / base.cpu
        )
    };
    println!(
        "| no stress output | {} | {} | – | – | – | – |",
        base.width,
        cells(base)
    );
    for k in (1..cases.len()).step_by(2) {
        println!(
            "| {} | {} | {} | {} |",
            cases[k].0,
            runs[k].width,
            cells(&runs[k]),
            cells(&runs[k + 1])
        );
    }
    println!(
        "\nThe stress output evaluated alone at the final state, batches of {} rows \
         ({} rows, best of {}):\n",
        flexbody_runtime::run::BATCH_ROWS,
        KERNEL_REPS / 8 * flexbody_runtime::run::BATCH_ROWS,
        o.repeats
    );
    println!("| output | threads | recovery data read per batch [KB] | CPU µs per row | GFLOP/s per CPU second | wall µs per row |");
    println!("|---|---|---|---|---|---|");
    for ((label, _, threads), c) in cases.iter().zip(runs) {
        if let Some(k) = &c.kernel {
            println!(
                "| {label} | {threads} | {:.0} | {:.2} | {:.1} | {:.2} |",
                k.bytes as f64 / 1e3,
                1e6 * k.seconds,
                k.flop / k.seconds / 1e9,
                1e6 * k.wall
            );
        }
    }
}
