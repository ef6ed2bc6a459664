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
//! table); then the same three with `stress_precision = "single"` (f32 rows, f64 sums).
//! Each case: best of `--repeats` runs of the integration (the summary's wall time,
//! recording included), and the ratio to the run without stress outputs; then the stress
//! output evaluated alone at the run's final state (µs per evaluation, bytes of recovery data
//! read and the rate), against the rate of summing a buffer of the same size (the floor the
//! caches set). Wall and process CPU times are both given: on a loaded machine the wall clock
//! also counts the time the process waits for a core.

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
}

const USAGE: &str = "usage: bench-stress [--out DIR] [--modes N] [--end SECONDS] [--repeats N]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        modes: 16,
        end: 1.0,
        repeats: 3,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--modes" => o.modes = args.parsed(&a)?,
            "--end" => o.end = args.parsed(&a)?,
            "--repeats" => o.repeats = args.parsed(&a)?,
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
    wall: f64,
    /// Best CPU time of the run (process CPU clock, page faults included) \[s\].
    cpu: f64,
    steps: u64,
    width: usize,
    kernel: Option<Kernel>,
}

/// The stress output evaluated alone at the run's final state, as the run records it
/// (`OutputHistory::evaluate_row`, the hot-spot bookkeeping included).
struct Kernel {
    /// Recovery data one evaluation reads \[bytes\].
    bytes: usize,
    /// Best CPU time of one evaluation \[s\].
    seconds: f64,
    /// Best CPU-time read rate of a buffer of `bytes` bytes summed alone \[bytes/s\].
    read_rate: f64,
}

/// The scene key of the single-precision cases (docs/theory.md §13.14).
const SINGLE: &str = "stress_precision = \"single\"\n";

/// Evaluations per timed pass of the kernel and of the read-rate reference.
const KERNEL_REPS: usize = 200;

fn time_run(dir: &Path, name: &str, text: &str, repeats: usize) -> Result<Case, String> {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let scene = flexbody_io::scene::load_scene(&path).map_err(|e| e.to_string())?;
    let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
    let mut case = Case {
        wall: f64::INFINITY,
        cpu: f64::INFINITY,
        steps: 0,
        width: 0,
        kernel: None,
    };
    let mut last = None;
    for _ in 0..repeats {
        let c = process_cpu_seconds();
        let r = flexbody_runtime::run::run(&built, name, &mut |_| {})
            .map_err(|e| format!("{name}: {e}"))?;
        case.cpu = case.cpu.min(process_cpu_seconds() - c);
        case.wall = case.wall.min(r.summary.wall_time_s);
        case.steps = r.summary.steps;
        case.width = r.recorder.outputs().map(|(s, _)| s.columns.len()).sum();
        last = Some(r.state);
    }
    if let Some(state) = last {
        case.kernel = time_kernel(&built, &state, repeats);
    }
    Ok(case)
}

/// [`Kernel`] of the first stress output of `built` at `state`, best of `repeats` passes.
fn time_kernel(
    built: &flexbody_runtime::scene::Built,
    state: &flexbody_runtime::integrator::State,
    repeats: usize,
) -> Option<Kernel> {
    use flexbody_runtime::scene::OutputSource;
    let (k, plan, probe) = built
        .outputs
        .iter()
        .enumerate()
        .find_map(|(k, o)| match &o.source {
            OutputSource::Stress(p) => Some((k, o, p)),
            _ => None,
        })?;
    let mut history = flexbody_runtime::run::OutputHistory::new(built.outputs.len());
    let mut row = vec![0.0; plan.columns.len()];
    let mut seconds = f64::INFINITY;
    for _ in 0..repeats {
        let t = process_cpu_seconds();
        for _ in 0..KERNEL_REPS {
            history.evaluate_row(&built.system, k, plan, state, &mut row);
            std::hint::black_box(&mut row);
        }
        seconds = seconds.min((process_cpu_seconds() - t) / KERNEL_REPS as f64);
    }
    let bytes = probe.bytes_per_evaluation();
    Some(Kernel {
        bytes,
        seconds,
        read_rate: read_rate(bytes, repeats),
    })
}

/// Bytes per second of summing a buffer of `bytes` bytes of f64 (eight sums, so the adds do
/// not limit it), best of `repeats` passes of [`KERNEL_REPS`] sums: what the caches deliver
/// at that size on this machine.
fn read_rate(bytes: usize, repeats: usize) -> f64 {
    let data: Vec<f64> = (0..bytes / 8).map(|i| (i % 7) as f64).collect();
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = process_cpu_seconds();
        for _ in 0..KERNEL_REPS {
            let mut s = [0.0; 8];
            for c in std::hint::black_box(&data).chunks_exact(8) {
                for i in 0..8 {
                    s[i] += c[i];
                }
            }
            std::hint::black_box(s);
        }
        best = best.min((process_cpu_seconds() - t) / KERNEL_REPS as f64);
    }
    bytes as f64 / best
}

fn run(o: &Opts) -> Result<(), String> {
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
    let cases = [
        ("no stress output", String::new()),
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
        (
            "stress at 1000 nodes, single",
            format!("[[output]]\nname = \"s\"\nat = [{set}]\nquantity = \"stress\"\n{SINGLE}"),
        ),
        (
            "von_mises at 1000 nodes, single",
            format!("[[output]]\nname = \"vm\"\nat = [{set}]\nquantity = \"von_mises\"\n{SINGLE}"),
        ),
        (
            "max_von_mises of all 6590 nodes, single",
            format!(
                "[[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\n{SINGLE}"
            ),
        ),
    ];
    let mut rows = Vec::new();
    for (k, (label, outputs)) in cases.iter().enumerate() {
        let case = time_run(
            &o.out,
            &format!("stress{k}"),
            &scene(&file, o, outputs),
            o.repeats,
        )?;
        eprintln!(
            "bench-stress: {label}: {:.4} s for {} steps ({} values per row)",
            case.wall, case.steps, case.width
        );
        rows.push((label, case));
    }
    let base = rows[0].1.wall;
    println!(
        "Block `block_tet10.msh` (6590 nodes), Craig–Bampton on `left`, {} modes, `ffrf`, {} steps of 1 ms, best of {} (`bench-stress --modes {} --end {} --repeats {}`):\n",
        o.modes, rows[0].1.steps, o.repeats, o.modes, o.end, o.repeats
    );
    let base_cpu = rows[0].1.cpu;
    println!("| outputs besides the tip position | values per row | run wall time [s] | µs per step | ratio to no stress output | run CPU time [s] | CPU µs per step | CPU ratio |");
    println!("|---|---|---|---|---|---|---|---|");
    for (label, c) in &rows {
        let per_step = |t: f64| 1e6 * t / c.steps.max(1) as f64;
        println!(
            "| {label} | {} | {:.4} | {:.1} | {:.2} | {:.4} | {:.1} | {:.2} |",
            c.width,
            c.wall,
            per_step(c.wall),
            c.wall / base,
            c.cpu,
            per_step(c.cpu),
            c.cpu / base_cpu
        );
    }
    println!(
        "\nThe stress output evaluated alone at the final state ({KERNEL_REPS} evaluations, best of {}, CPU time), against summing a buffer of the same size:\n",
        o.repeats
    );
    println!("| output | recovery data read per evaluation [KB] | µs per evaluation | GB/s read | GB/s summing a buffer that size | floor: bytes / that rate [µs] |");
    println!("|---|---|---|---|---|---|");
    for (label, c) in &rows {
        if let Some(k) = &c.kernel {
            println!(
                "| {label} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} |",
                k.bytes as f64 / 1e3,
                1e6 * k.seconds,
                k.bytes as f64 / k.seconds / 1e9,
                k.read_rate / 1e9,
                1e6 * k.bytes as f64 / k.read_rate
            );
        }
    }
    Ok(())
}
