//! `bench-geometric`: cost per step of the centrifugal geometric stiffening
//! (docs/theory.md §6.5) — the spinning rotor of data/scenes/rotor.toml (free-free shaft of
//! data/meshes/rotor_hex8.msh, 8 modes, 50 Hz, two bearings, generalized-α, h = 1e-4 s), reduced
//! with `--geometric-stiffness`, run as plain ffrf and with `geometric_stiffness = true`, in the
//! same process. Writes the section `## Geometric stiffening cost` of BENCHMARKS.md (replaced or
//! appended) and prints it.
//!
//! ```text
//! cargo run --release --bin bench-geometric -- [--steps 1000] [--repeat 5] [--out DIR]
//!     [--benchmarks BENCHMARKS.md]
//! ```
//! Each run: the scene built through the library, `run::run` timed alone (initial
//! accelerations, steps, outputs), best of `--repeat`, a fresh build each time.

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexbody::bench::{self, root, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};

const SCENE: &str = "data/scenes/rotor.toml";
const MESH: &str = "data/meshes/rotor_hex8.msh";
const MODES: usize = 8;
const STEP: f64 = 1e-4;
const HEADING: &str = "## Geometric stiffening cost";

struct Opts {
    steps: usize,
    repeat: usize,
    out: PathBuf,
    benchmarks: PathBuf,
}

const USAGE: &str =
    "usage: bench-geometric [--steps N] [--repeat N] [--out DIR] [--benchmarks FILE]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        steps: 1000,
        repeat: 5,
        out: root().join("bench-out"),
        benchmarks: root().join("BENCHMARKS.md"),
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--steps" => o.steps = args.parsed(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--benchmarks" => o.benchmarks = PathBuf::from(args.value(&a)?),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.steps == 0 || o.repeat == 0 {
        return Err(OptionError::Invalid(
            "--steps and --repeat must be at least 1".into(),
        ));
    }
    Ok(o)
}

fn main() {
    bench::main("bench-geometric", USAGE, parse, |o| run(&o));
}

/// The rotor scene with the body file, `end_time` and (when `stiffened`) the key set.
fn scene_text(body: &Path, steps: usize, stiffened: bool) -> Result<String, String> {
    let template =
        std::fs::read_to_string(root().join(SCENE)).map_err(|e| format!("{SCENE}: {e}"))?;
    let body = body
        .to_str()
        .filter(|s| !s.contains('\''))
        .ok_or("body path not representable as a TOML literal string")?;
    let mut lines = Vec::new();
    for l in template.lines() {
        match l.split('=').next().unwrap_or("").trim() {
            "file" => {
                lines.push(format!("file = '{body}'"));
                if stiffened {
                    lines.push("geometric_stiffness = true".into());
                }
            }
            "end_time" => lines.push(format!("end_time = {:e}", steps as f64 * STEP)),
            _ => lines.push(l.to_string()),
        }
    }
    Ok(lines.join("\n") + "\n")
}

/// Best (µs/step, Newton its/step) of `repeat` runs of `text`.
fn measure(text: &str, repeat: usize) -> Result<(f64, f64), String> {
    let scene =
        flexbody_io::scene::parse_scene(text, &root().join(SCENE)).map_err(|e| e.to_string())?;
    let mut best = (f64::INFINITY, 0.0);
    for _ in 0..repeat {
        let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
        let t = Instant::now();
        let r =
            flexbody_runtime::run::run(&built, "rotor", &mut |_| {}).map_err(|e| e.to_string())?;
        let s = t.elapsed().as_secs_f64();
        let steps = r.summary.steps.max(1) as f64;
        let us = 1e6 * s / steps;
        if us < best.0 {
            best = (us, r.summary.newton_iterations as f64 / steps);
        }
    }
    Ok(best)
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let body = o.out.join("rotor-geometric.h5");
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(root().join(MESH), &body, MODES, Materials::uniform(steel));
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe3),
        ("right".to_string(), InterfaceKind::Rbe3),
    ];
    req.geometric_stiffness = true;
    let t = Instant::now();
    let outcome = reduce(&req, &Silent).map_err(|e| e.to_string())?;
    let reduce_s = t.elapsed().as_secs_f64();
    let geo_s = outcome
        .phases
        .iter()
        .find(|(p, _)| *p == "geometric stiffness")
        .map_or(f64::NAN, |(_, d)| d.as_secs_f64());
    let plain = measure(&scene_text(&body, o.steps, false)?, o.repeat)?;
    let stiff = measure(&scene_text(&body, o.steps, true)?, o.repeat)?;
    let md = format!(
        "{HEADING}\n\n\
         Command: `cargo run --release --bin bench-geometric -- --steps {steps} --repeat {rep}`.\n\
         The spinning rotor of `{SCENE}` (free-free steel shaft of `{MESH}`, {MODES} modes, 50 Hz, \
         two bearings, generalized-α ρ∞ = 0.5, h = 1e-4 s, {steps} steps), its body file reduced \
         with `--geometric-stiffness` (free body, inertia-relief stress states; the phase took \
         {geo_s:.3} s of the {reduce_s:.2} s reduction), run as plain ffrf and with \
         `geometric_stiffness = true` (docs/theory.md §6.5: six k×k products in the forces, the \
         combined matrix and its θ, θ̇ columns in the tangent). `run::run` timed alone, best of \
         {rep}, in one process on a shared 2-core machine.\n\n\
         | body | µs/step | Newton its/step | ratio to plain |\n|---|---|---|---|\n\
         | ffrf | {:.1} | {:.2} | 1.00 |\n\
         | ffrf, geometric_stiffness = true | {:.1} | {:.2} | {:.2} |\n",
        plain.0,
        plain.1,
        stiff.0,
        stiff.1,
        stiff.0 / plain.0,
        steps = o.steps,
        rep = o.repeat,
    );
    print!("{md}");
    bench::write_section(&o.benchmarks, HEADING, &md)
}
