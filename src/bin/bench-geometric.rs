//! `bench-geometric`: cost per step of the geometric stiffening (docs/theory.md §6.5, §6.6) —
//! the spinning rotor of data/scenes/rotor.toml (free-free shaft of data/meshes/rotor_hex8.msh,
//! 8 modes, 50 Hz, two bearings, gravity, generalized-α, h = 1e-4 s), reduced with
//! `--geometric-stiffness`, run as plain ffrf, with `geometric_stiffness = true` (the six
//! centrifugal cases) and with `geometric_stiffness = "all"` (also the angular- and
//! translational-acceleration cases with gravity), in the same process; with `--callgrind N`
//! each variant's instructions per step in `run::run_partial` (valgrind, independent of the
//! machine's load: the run of 2N steps minus the run of N steps, over N). Writes the section
//! `## Geometric stiffening cost` of BENCHMARKS.md (replaced or appended) and prints it.
//!
//! ```text
//! cargo run --release --bin bench-geometric -- [--steps 1000] [--repeat 5] [--out DIR]
//!     [--benchmarks BENCHMARKS.md] [--callgrind N] [--no-write]
//!     [--only plain|centrifugal|all --body FILE]
//! ```
//! Each run: the scene built through the library, `run::run` timed alone (initial
//! accelerations, steps, outputs), best of `--repeat`, a fresh build each time. `--only` runs
//! one variant on an existing body file and prints its figures (what `--callgrind` runs under
//! valgrind).

use std::path::{Path, PathBuf};
use std::process::Command;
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
/// The function whose inclusive instructions are counted.
const COUNTED: &str = "flexbody_runtime::run::run_partial*";

/// The body variants compared: (name for `--only`, scene line, label in the table).
const VARIANTS: [(&str, &str, &str); 3] = [
    ("plain", "", "ffrf"),
    (
        "centrifugal",
        "geometric_stiffness = true",
        "ffrf, `geometric_stiffness = true`",
    ),
    (
        "all",
        "geometric_stiffness = \"all\"",
        "ffrf, `geometric_stiffness = \"all\"`",
    ),
];

struct Opts {
    steps: usize,
    repeat: usize,
    out: PathBuf,
    benchmarks: PathBuf,
    callgrind: usize,
    write: bool,
    only: Option<usize>,
    body: Option<PathBuf>,
}

const USAGE: &str = "usage: bench-geometric [--steps N] [--repeat N] [--out DIR] \
     [--benchmarks FILE] [--callgrind N] [--no-write] [--only plain|centrifugal|all --body FILE]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        steps: 1000,
        repeat: 5,
        out: root().join("bench-out"),
        benchmarks: root().join("BENCHMARKS.md"),
        callgrind: 0,
        write: true,
        only: None,
        body: None,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--steps" => o.steps = args.parsed(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--benchmarks" => o.benchmarks = PathBuf::from(args.value(&a)?),
            "--callgrind" => o.callgrind = args.parsed(&a)?,
            "--no-write" => o.write = false,
            "--only" => {
                let v = args.value(&a)?;
                o.only = Some(VARIANTS.iter().position(|x| x.0 == v).ok_or_else(|| {
                    OptionError::Invalid(format!(
                        "--only {v:?}: use one of plain, centrifugal, all"
                    ))
                })?);
            }
            "--body" => o.body = Some(PathBuf::from(args.value(&a)?)),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.steps == 0 || o.repeat == 0 {
        return Err(OptionError::Invalid(
            "--steps and --repeat must be at least 1".into(),
        ));
    }
    if o.only.is_some() != o.body.is_some() {
        return Err(OptionError::Invalid(
            "--only and --body go together (one variant on an existing body file)".into(),
        ));
    }
    Ok(o)
}

fn main() {
    bench::main("bench-geometric", USAGE, parse, |o| run(&o));
}

/// The rotor scene with the body file, `end_time` and the variant's `key` line.
fn scene_text(body: &Path, steps: usize, key: &str) -> Result<String, String> {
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
                if !key.is_empty() {
                    lines.push(key.to_string());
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

/// Reduces the rotor with `--geometric-stiffness` into `body`; (phase, whole) seconds.
fn reduce_body(body: &Path) -> Result<(f64, f64), String> {
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(root().join(MESH), body, MODES, Materials::uniform(steel));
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
    Ok((geo_s, reduce_s))
}

/// Instructions in [`COUNTED`] of `steps` steps of variant `v` on `body`, under callgrind.
fn instructions(o: &Opts, body: &Path, v: usize, steps: usize) -> Result<f64, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let out = o
        .out
        .join(format!("callgrind.{}.{steps}.out", VARIANTS[v].0));
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(format!("--toggle-collect={COUNTED}"))
        .arg(&exe)
        .args(["--only", VARIANTS[v].0, "--body"])
        .arg(body)
        .args(["--steps", &steps.to_string(), "--repeat", "1", "--no-write"])
        .output()
        .map_err(|e| format!("valgrind: {e} (install valgrind, or leave out --callgrind)"))?;
    if !status.status.success() {
        return Err(format!(
            "valgrind on {}: {}",
            VARIANTS[v].0,
            String::from_utf8_lossy(&status.stderr)
        ));
    }
    let text = std::fs::read_to_string(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    text.lines()
        .find_map(|l| {
            l.strip_prefix("totals:")
                .or_else(|| l.strip_prefix("summary:"))
        })
        .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .filter(|x| *x > 0.0)
        .ok_or_else(|| format!("{}: no instruction total in {COUNTED}", out.display()))
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    if let (Some(v), Some(body)) = (o.only, &o.body) {
        let (us, its) = measure(&scene_text(body, o.steps, VARIANTS[v].1)?, o.repeat)?;
        println!(
            "{}: {us:.1} µs/step, {its:.2} Newton its/step",
            VARIANTS[v].0
        );
        return Ok(());
    }
    let body = o.out.join("rotor-geometric.h5");
    let (geo_s, reduce_s) = reduce_body(&body)?;
    let mut rows = Vec::new();
    for (_, key, _) in VARIANTS {
        rows.push(measure(&scene_text(&body, o.steps, key)?, o.repeat)?);
    }
    let mut counts = Vec::new();
    if o.callgrind > 0 {
        for v in 0..VARIANTS.len() {
            let short = instructions(o, &body, v, o.callgrind)?;
            let long = instructions(o, &body, v, 2 * o.callgrind)?;
            counts.push((long - short) / o.callgrind as f64);
        }
    }
    let md = section(o, &rows, &counts, geo_s, reduce_s);
    print!("{md}");
    if o.write {
        bench::write_section(&o.benchmarks, HEADING, &md)?;
    }
    Ok(())
}

/// The BENCHMARKS.md section of the measured `rows` (µs/step, its/step) and instruction
/// `counts` per step (empty without `--callgrind`).
fn section(o: &Opts, rows: &[(f64, f64)], counts: &[f64], geo_s: f64, reduce_s: f64) -> String {
    let cg = if o.callgrind > 0 {
        format!(" --callgrind {}", o.callgrind)
    } else {
        String::new()
    };
    let mut md = format!(
        "{HEADING}\n\n\
         Command: `cargo run --release --bin bench-geometric -- --steps {steps} --repeat {rep}{cg}`.\n\
         The spinning rotor of `{SCENE}` (free-free steel shaft of `{MESH}`, {MODES} modes, 50 Hz, \
         two bearings, gravity across the axis, generalized-α ρ∞ = 0.5, h = 1e-4 s, {steps} \
         steps), its body file reduced with `--geometric-stiffness` (free body, inertia-relief \
         stress states; the phase took {geo_s:.3} s of the {reduce_s:.2} s reduction), run as \
         plain ffrf, with `geometric_stiffness = true` (docs/theory.md §6.5: six k×k products in \
         the forces, the combined matrix and its θ, θ̇ columns in the tangent) and with \
         `geometric_stiffness = \"all\"` (docs/theory.md §6.6: six more k×k products in the residual and the \
         forces, the mass block N at every refresh). `run::run` timed alone, best of {rep}, in \
         one process on a shared 2-core machine",
        steps = o.steps,
        rep = o.repeat,
    );
    if counts.is_empty() {
        md.push_str(
            ".\n\n| body | µs/step | Newton its/step | ratio to plain |\n|---|---|---|---|\n",
        );
    } else {
        md.push_str(&format!(
            "; instructions per step: valgrind `--tool=callgrind --toggle-collect={COUNTED}` of \
             `--only <variant> --steps N --repeat 1` for N = {n} and {n2}, the difference over \
             {n} (independent of the machine's load).\n\n\
             | body | µs/step | Newton its/step | ratio to plain | instructions/step | ratio to \
             plain |\n|---|---|---|---|---|---|\n",
            n = o.callgrind,
            n2 = 2 * o.callgrind
        ));
    }
    for (i, ((us, its), (_, _, label))) in rows.iter().zip(VARIANTS).enumerate() {
        md.push_str(&format!(
            "| {label} | {us:.1} | {its:.2} | {:.2} |",
            us / rows[0].0
        ));
        if let Some(c) = counts.get(i) {
            md.push_str(&format!(" {c:.3e} | {:.3} |", c / counts[0]));
        }
        md.push('\n');
    }
    md.push_str(
        "\nBefore this section the only figure for the stiffened cost was the stability suite's \
         single run of `spin-kane-stiffened` (docs/stability.md: 112.9 µs/step plain, 122.3 \
         stiffened, one run each at 0.5 ω₁ while other jobs shared the machine, a different \
         body and step); the table above replaces it. Wall times on this shared machine vary \
         by tens of per cent between runs; the instruction counts do not. The rotor is a free \
         body, so its translational cases are zero (inertia relief) and `\"all\"` costs their \
         products without changing the motion.\n",
    );
    md
}
