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
//! table). Each case: best of `--repeats` runs of the integration (the summary's wall time,
//! recording included), and the ratio to the run without stress outputs.

use std::path::{Path, PathBuf};

use flexbody::bench::{self, root, Args, OptionError};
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

/// Best integration wall time over the repeats \[s\], the steps, and the outputs' values per row.
fn time_run(
    dir: &Path,
    name: &str,
    text: &str,
    repeats: usize,
) -> Result<(f64, u64, usize), String> {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    let scene = flexbody_io::scene::load_scene(&path).map_err(|e| e.to_string())?;
    let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
    let mut best = f64::INFINITY;
    let mut steps = 0;
    let mut width = 0;
    for _ in 0..repeats {
        let r = flexbody_runtime::run::run(&built, name, &mut |_| {})
            .map_err(|e| format!("{name}: {e}"))?;
        best = best.min(r.summary.wall_time_s);
        steps = r.summary.steps;
        width = r.recorder.outputs().map(|(s, _)| s.columns.len()).sum();
    }
    Ok((best, steps, width))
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
    ];
    let mut rows = Vec::new();
    for (k, (label, outputs)) in cases.iter().enumerate() {
        let (wall, steps, width) = time_run(
            &o.out,
            &format!("stress{k}"),
            &scene(&file, o, outputs),
            o.repeats,
        )?;
        eprintln!("bench-stress: {label}: {wall:.4} s for {steps} steps ({width} values per row)");
        rows.push((label, wall, steps, width));
    }
    let base = rows[0].1;
    println!(
        "Block `block_tet10.msh` (6590 nodes), Craig–Bampton on `left`, {} modes, `ffrf`, {} steps of 1 ms, best of {} (`bench-stress --modes {} --end {} --repeats {}`):\n",
        o.modes, rows[0].2, o.repeats, o.modes, o.end, o.repeats
    );
    println!("| outputs besides the tip position | values per row | run wall time [s] | µs per step | ratio to no stress output |");
    println!("|---|---|---|---|---|");
    for (label, wall, steps, width) in &rows {
        println!(
            "| {label} | {width} | {wall:.4} | {:.1} | {:.2} |",
            1e6 * wall / (*steps).max(1) as f64,
            wall / base
        );
    }
    Ok(())
}
