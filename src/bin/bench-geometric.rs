//! `bench-geometric`: cost per step of the geometric stiffening (docs/theory.md §6.5, §6.6) and
//! of the geometrically nonlinear reference (docs/theory.md §10.2). Two cases:
//!
//! - the spinning rotor of data/scenes/rotor.toml (free-free shaft of data/meshes/rotor_hex8.msh,
//!   8 modes, 50 Hz, two bearings, gravity, generalized-α, h = 1e-4 s), reduced with
//!   `--geometric-stiffness`, run as plain ffrf, with `geometric_stiffness = true` (the six
//!   centrifugal cases) and with `geometric_stiffness = "all"` (also the angular- and
//!   translational-acceleration cases with gravity);
//! - Kane's spin-up beam of data/scenes/kane_spin_up.toml (block_hex8 cantilever on a driven
//!   hub, to 1.5 ω₁, h = 0.02/Ω), one body file `--for ffrf,acf,nonlinear,ffrf-full` (8-mode
//!   Craig–Bampton, RBE2 clamp, `--geometric-stiffness`), run as `acf`, as `nonlinear` and as the
//!   stiffened ffrf that the stability suite compares with `nonlinear` (spin-kane-stiffened).
//!
//! All in the same process: wall and CPU time per step; with `--callgrind N` each variant's
//! instructions per step in `run::run_partial` (valgrind, independent of the machine's load:
//! the run of 2N steps minus the run of N steps, over N). Writes the section
//! `## Geometric stiffening cost` of BENCHMARKS.md (replaced or appended) and prints it.
//!
//! ```text
//! cargo run --release --bin bench-geometric -- [--steps 1000] [--kane-steps 6413] [--repeat 5] [--out DIR]
//!     [--benchmarks BENCHMARKS.md] [--callgrind N] [--no-write]
//!     [--only VARIANT --body FILE]
//! ```
//! Each run: the scene built through the library, `run::run` timed alone (initial
//! accelerations, steps, outputs), best of `--repeat`, a fresh build each time; `--steps` steps
//! of the rotor, `--kane-steps` of Kane's beam (default its whole run). `--only` runs
//! one variant (plain, centrifugal, all, kane-ffrf, kane-acf, kane-nonlinear, kane-full, kane-full-stiffened) on an existing
//! body file and prints its figures (what `--callgrind` runs under valgrind).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{self, root, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

const SCENE: &str = "data/scenes/rotor.toml";
const MESH: &str = "data/meshes/rotor_hex8.msh";
const MODES: usize = 8;
const STEP: f64 = 1e-4;
/// Kane's spin-up beam: scene, mesh, its time step (s) and fixed-interface modes.
const KANE_SCENE: &str = "data/scenes/kane_spin_up.toml";
const KANE_MESH: &str = "data/meshes/block_hex8.msh";
const KANE_STEP: f64 = 2.1210914316e-5;
const KANE_MODES: usize = 8;
/// Steps of Kane's whole run (1.5 T of the scene).
const KANE_WHOLE_RUN: usize = 6413;
const HEADING: &str = "## Geometric stiffening cost";
/// The function whose inclusive instructions are counted.
const COUNTED: &str = "flexbody_runtime::run::run_partial*";

/// The two scenes of the bench.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Case {
    /// The spinning rotor (plain against stiffened ffrf).
    Rotor,
    /// Kane's spin-up beam (the nonlinear reference against acf).
    Kane,
}

/// One body variant: name for `--only`, its scene, the beam's formulation (None: the scene's),
/// the line added to the body table, label in the table.
struct Variant {
    name: &'static str,
    case: Case,
    formulation: Option<&'static str>,
    key: &'static str,
    label: &'static str,
}

/// The body variants compared; within a case the first is the ratios' denominator.
const VARIANTS: [Variant; 8] = [
    Variant {
        name: "plain",
        case: Case::Rotor,
        formulation: None,
        key: "",
        label: "ffrf",
    },
    Variant {
        name: "centrifugal",
        case: Case::Rotor,
        formulation: None,
        key: "geometric_stiffness = true",
        label: "ffrf, `geometric_stiffness = true`",
    },
    Variant {
        name: "all",
        case: Case::Rotor,
        formulation: None,
        key: "geometric_stiffness = \"all\"",
        label: "ffrf, `geometric_stiffness = \"all\"`",
    },
    Variant {
        name: "kane-acf",
        case: Case::Kane,
        formulation: Some("acf"),
        key: "",
        label: "acf (297 nodal coordinates)",
    },
    Variant {
        name: "kane-nonlinear",
        case: Case::Kane,
        formulation: Some("nonlinear"),
        key: "",
        label: "nonlinear (297 nodal coordinates)",
    },
    Variant {
        name: "kane-ffrf",
        case: Case::Kane,
        formulation: Some("ffrf"),
        key: "geometric_stiffness = true",
        label: "ffrf (CB, 8 modes), `geometric_stiffness = true`",
    },
    Variant {
        name: "kane-full",
        case: Case::Kane,
        formulation: Some("ffrf-full"),
        key: "",
        label: "ffrf-full (frame on the RBE2 clamp, 270 nodal coordinates)",
    },
    Variant {
        name: "kane-full-stiffened",
        case: Case::Kane,
        formulation: Some("ffrf-full"),
        key: "geometric_stiffness = true",
        label: "ffrf-full, `geometric_stiffness = true` (docs/theory.md §5.7)",
    },
];

struct Opts {
    steps: usize,
    /// Steps of Kane's case (default: its whole run, 1.5 T).
    kane_steps: usize,
    repeat: usize,
    out: PathBuf,
    benchmarks: PathBuf,
    callgrind: usize,
    write: bool,
    only: Option<usize>,
    body: Option<PathBuf>,
}

const USAGE: &str = "usage: bench-geometric [--steps N] [--kane-steps N] [--repeat N] [--out DIR] \
     [--benchmarks FILE] [--callgrind N] [--no-write] \
     [--only plain|centrifugal|all|kane-acf|kane-nonlinear|kane-ffrf|kane-full|kane-full-stiffened \
     --body FILE]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        steps: 1000,
        kane_steps: KANE_WHOLE_RUN,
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
            "--kane-steps" => o.kane_steps = args.parsed(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--benchmarks" => o.benchmarks = PathBuf::from(args.value(&a)?),
            "--callgrind" => o.callgrind = args.parsed(&a)?,
            "--no-write" => o.write = false,
            "--only" => {
                let v = args.value(&a)?;
                o.only = Some(VARIANTS.iter().position(|x| x.name == v).ok_or_else(|| {
                    OptionError::Invalid(format!(
                        "--only {v:?}: use one of plain, centrifugal, all, kane-acf, \
                         kane-nonlinear, kane-ffrf, kane-full, kane-full-stiffened"
                    ))
                })?);
            }
            "--body" => o.body = Some(PathBuf::from(args.value(&a)?)),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.steps == 0 || o.kane_steps == 0 || o.repeat == 0 {
        return Err(OptionError::Invalid(
            "--steps, --kane-steps and --repeat must be at least 1".into(),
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

/// The scene of `v` with the body file and `end_time` of `steps` steps: the template's `file`
/// line replaced, the variant's formulation and key line set on the flexible body.
fn scene_text(body: &Path, steps: usize, v: &Variant) -> Result<String, String> {
    let (scene, step) = match v.case {
        Case::Rotor => (SCENE, STEP),
        Case::Kane => (KANE_SCENE, KANE_STEP),
    };
    let template =
        std::fs::read_to_string(root().join(scene)).map_err(|e| format!("{scene}: {e}"))?;
    let body = body
        .to_str()
        .filter(|s| !s.contains('\''))
        .ok_or("body path not representable as a TOML literal string")?;
    let mut lines = Vec::new();
    for l in template.lines() {
        let value = l.split_once('=').map_or("", |(_, v)| v.trim());
        match l.split('=').next().unwrap_or("").trim() {
            "file" => {
                lines.push(format!("file = '{body}'"));
                if !v.key.is_empty() {
                    lines.push(v.key.to_string());
                }
            }
            "formulation" if !value.starts_with("\"rigid\"") => match v.formulation {
                Some(f) => lines.push(format!("formulation = \"{f}\"")),
                None => lines.push(l.to_string()),
            },
            "end_time" => lines.push(format!("end_time = {:e}", steps as f64 * step)),
            _ => lines.push(l.to_string()),
        }
    }
    Ok(lines.join("\n") + "\n")
}

/// What the best of `repeat` runs measured.
#[derive(Debug, Clone, Copy)]
struct Timing {
    /// Wall time per step of `run::run`, µs.
    wall_us: f64,
    /// CPU time of the process per step over the same run, µs.
    cpu_us: f64,
    /// Newton iterations per step.
    newton: f64,
}

/// Instructions counted over steps N + 1 … 2N of a variant.
#[derive(Debug, Clone, Copy)]
struct Count {
    /// Instructions per step.
    per_step: f64,
    /// Newton iterations per step over the same steps.
    newton: f64,
}

/// Best (smallest wall time) of `repeat` runs of `text`.
fn measure(text: &str, repeat: usize) -> Result<Timing, String> {
    let scene =
        flexbody_io::scene::parse_scene(text, &root().join(SCENE)).map_err(|e| e.to_string())?;
    let mut best = Timing {
        wall_us: f64::INFINITY,
        cpu_us: f64::NAN,
        newton: 0.0,
    };
    for _ in 0..repeat {
        let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
        let cpu = bench::process_cpu_seconds();
        let t = Instant::now();
        let r =
            flexbody_runtime::run::run(&built, "bench", &mut |_| {}).map_err(|e| e.to_string())?;
        let s = t.elapsed().as_secs_f64();
        let cpu = bench::process_cpu_seconds() - cpu;
        let steps = r.summary.steps.max(1) as f64;
        if 1e6 * s / steps < best.wall_us {
            best = Timing {
                wall_us: 1e6 * s / steps,
                cpu_us: 1e6 * cpu / steps,
                newton: r.summary.newton_iterations as f64 / steps,
            };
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

/// Reduces Kane's beam as the scene's comment says (8-mode Craig–Bampton, RBE2 clamp `left`,
/// `--geometric-stiffness`, for ffrf, acf and nonlinear) into `body`.
fn reduce_kane_body(body: &Path) -> Result<(), String> {
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(
        root().join(KANE_MESH),
        body,
        KANE_MODES,
        Materials::uniform(steel),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.geometric_stiffness = true;
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::Acf,
        FormulationKind::Nonlinear,
        FormulationKind::FfrfFull,
    ];
    reduce(&req, &Silent).map_err(|e| e.to_string())?;
    Ok(())
}

/// Instructions in [`COUNTED`] of `steps` steps of variant `v` on `body`, under callgrind, and
/// the run's Newton iterations per step (from its printed figures).
fn instructions(o: &Opts, body: &Path, v: usize, steps: usize) -> Result<(f64, f64), String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let name = VARIANTS[v].name;
    let out = o.out.join(format!("callgrind.{name}.{steps}.out"));
    let status = Command::new("valgrind")
        .arg("--tool=callgrind")
        .arg(format!("--callgrind-out-file={}", out.display()))
        .arg(format!("--toggle-collect={COUNTED}"))
        .arg(&exe)
        .args(["--only", name, "--body"])
        .arg(body)
        .args(["--steps", &steps.to_string(), "--repeat", "1", "--no-write"])
        .output()
        .map_err(|e| format!("valgrind: {e} (install valgrind, or leave out --callgrind)"))?;
    if !status.status.success() {
        return Err(format!(
            "valgrind on {name}: {}",
            String::from_utf8_lossy(&status.stderr)
        ));
    }
    let printed = String::from_utf8_lossy(&status.stdout);
    let its = printed
        .split(" Newton its/step")
        .next()
        .and_then(|t| t.rsplit(' ').next()?.parse::<f64>().ok())
        .ok_or_else(|| format!("{name} under valgrind printed no Newton figure: {printed}"))?;
    let text = std::fs::read_to_string(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let total = text
        .lines()
        .find_map(|l| {
            l.strip_prefix("totals:")
                .or_else(|| l.strip_prefix("summary:"))
        })
        .and_then(|t| t.split_whitespace().next()?.parse::<f64>().ok())
        .filter(|x| *x > 0.0)
        .ok_or_else(|| format!("{}: no instruction total in {COUNTED}", out.display()))?;
    Ok((total, its))
}

/// Steps of the timed runs of `case`.
fn steps_of(o: &Opts, case: Case) -> usize {
    match case {
        Case::Rotor => o.steps,
        Case::Kane => o.kane_steps,
    }
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    if let (Some(v), Some(body)) = (o.only, &o.body) {
        let t = measure(&scene_text(body, o.steps, &VARIANTS[v])?, o.repeat)?;
        // `--only` takes its step count from --steps (what --callgrind passes)
        println!(
            "{}: {:.1} µs/step wall, {:.1} µs/step CPU, {:.2} Newton its/step",
            VARIANTS[v].name, t.wall_us, t.cpu_us, t.newton
        );
        return Ok(());
    }
    let rotor = o.out.join("rotor-geometric.h5");
    let (geo_s, reduce_s) = reduce_body(&rotor)?;
    let kane = o.out.join("kane-beam.h5");
    reduce_kane_body(&kane)?;
    let body_of = |v: &Variant| match v.case {
        Case::Rotor => &rotor,
        Case::Kane => &kane,
    };
    let mut rows = Vec::new();
    for v in &VARIANTS {
        eprintln!("timing {}", v.name);
        let steps = steps_of(o, v.case);
        rows.push(measure(&scene_text(body_of(v), steps, v)?, o.repeat)?);
    }
    let mut counts: Vec<Count> = Vec::new();
    if o.callgrind > 0 {
        for (i, v) in VARIANTS.iter().enumerate() {
            eprintln!("counting {}", v.name);
            let n = o.callgrind as f64;
            let short = instructions(o, body_of(v), i, o.callgrind)?;
            let long = instructions(o, body_of(v), i, 2 * o.callgrind)?;
            counts.push(Count {
                per_step: (long.0 - short.0) / n,
                newton: (2.0 * n * long.1 - n * short.1) / n,
            });
        }
    }
    let md = section(o, &rows, &counts, geo_s, reduce_s);
    print!("{md}");
    if o.write {
        bench::write_section(&o.benchmarks, HEADING, &md)?;
    }
    Ok(())
}

/// The table of the variants of `case`: one row per variant with its timing and (if counted)
/// instructions per step, ratios to the case's first variant.
fn table(case: Case, rows: &[Timing], counts: &[Count]) -> String {
    let mine: Vec<usize> = (0..VARIANTS.len())
        .filter(|&i| VARIANTS[i].case == case)
        .collect();
    let first = mine[0];
    let mut md =
        String::from("| body | µs/step (wall) | µs/step (CPU) | Newton its/step | CPU ratio |");
    if counts.is_empty() {
        md.push_str("\n|---|---|---|---|---|\n");
    } else {
        md.push_str(
            " instructions/step | ratio | Newton its/step (counted steps) | instructions/iteration |\n\
             |---|---|---|---|---|---|---|---|---|\n",
        );
    }
    for &i in &mine {
        let t = rows[i];
        md.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.2} | {:.2} |",
            VARIANTS[i].label,
            t.wall_us,
            t.cpu_us,
            t.newton,
            t.cpu_us / rows[first].cpu_us
        ));
        if let Some(c) = counts.get(i) {
            md.push_str(&format!(
                " {:.3e} | {:.3} | {:.2} | {:.3e} |",
                c.per_step,
                c.per_step / counts[first].per_step,
                c.newton,
                c.per_step / c.newton
            ));
        }
        md.push('\n');
    }
    md
}

/// Index of the variant `name` in [`VARIANTS`].
fn index(name: &str) -> usize {
    VARIANTS
        .iter()
        .position(|v| v.name == name)
        .expect("a variant")
}

/// `a`'s ratio to `b` of CPU time per step and (if counted) of instructions per step and per
/// Newton iteration.
fn ratios(rows: &[Timing], counts: &[Count], a: &str, b: &str) -> (f64, Option<(f64, f64)>) {
    let (a, b) = (index(a), index(b));
    let cpu = rows[a].cpu_us / rows[b].cpu_us;
    let instr = match (counts.get(a), counts.get(b)) {
        (Some(x), Some(y)) => Some((
            x.per_step / y.per_step,
            (x.per_step / x.newton) / (y.per_step / y.newton),
        )),
        _ => None,
    };
    (cpu, instr)
}

/// The sentence under the rotor's table: what the stiffening costs.
fn rotor_reading(rows: &[Timing], counts: &[Count]) -> String {
    let part = |v: &str, label: &str| {
        let (cpu, instr) = ratios(rows, counts, v, "plain");
        match instr {
            Some((i, _)) => format!(
                "{label} {i:.2} × plain ffrf's instructions per step ({cpu:.2} × its CPU time)"
            ),
            None => format!("{label} {cpu:.2} × plain ffrf's CPU time per step"),
        }
    };
    format!(
        "\nMeasured: {}, {}.\n",
        part("centrifugal", "`geometric_stiffness = true` costs"),
        part("all", "`\"all\"`")
    )
}

/// The paragraph under Kane's table: the nonlinear reference and the stiffened ffrf against acf.
/// `span`: what the timed runs covered ("the whole run", "the first N steps").
fn kane_reading(rows: &[Timing], counts: &[Count], span: &str) -> String {
    let (nl, acf) = (index("kane-nonlinear"), index("kane-acf"));
    let (cpu, instr) = ratios(rows, counts, "kane-nonlinear", "kane-acf");
    let (ffrf, _) = ratios(rows, counts, "kane-ffrf", "kane-acf");
    let (full_cpu, full_instr) = ratios(rows, counts, "kane-full-stiffened", "kane-full");
    let full = match full_instr {
        Some((step, iteration)) => format!(
            "{full_cpu:.2} × plain ffrf-full's CPU time per step, {step:.2} × its instructions \
             per step and {iteration:.2} × per Newton iteration"
        ),
        None => format!("{full_cpu:.2} × plain ffrf-full's CPU time per step"),
    };
    let counted = match instr {
        Some((step, iteration)) => {
            let why = if iteration < 1.0 {
                " Per iteration it is the cheaper one on this mesh: acf refreshes its rotated \
                 matrix at every step (docs/runtime.md), while the nonlinear body keeps its \
                 factorised tangent until the refresh rule asks for a new one."
            } else {
                ""
            };
            format!(
                "; over the counted steps it executes {step:.2} × acf's instructions per step \
                 and {iteration:.2} × per Newton iteration.{why}"
            )
        }
        None => ".".to_string(),
    };
    format!(
        "\nMeasured: over {span} `nonlinear` costs {cpu:.2} × acf's CPU time per step, \
         with {:.2} against {:.2} Newton iterations per step{counted} The stiffened reduced ffrf \
         costs {ffrf:.3} × acf's CPU time per step. The stiffened ffrf-full costs {full} \
         (the stiffening's products on the node graph, and while the beam spins its nodal block \
         assembled and factorised at every refresh instead of the constant S₀; \
         docs/theory.md §5.7).\n",
        rows[nl].newton, rows[acf].newton
    )
}

/// The BENCHMARKS.md section of the measured `rows` and instruction `counts` per step (empty
/// without `--callgrind`).
fn section(o: &Opts, rows: &[Timing], counts: &[Count], geo_s: f64, reduce_s: f64) -> String {
    let cg = if o.callgrind > 0 {
        format!(" --callgrind {}", o.callgrind)
    } else {
        String::new()
    };
    let counted = if o.callgrind > 0 {
        format!(
            " Instructions per step: valgrind `--tool=callgrind --toggle-collect={COUNTED}` of \
             `--only <variant> --steps N --repeat 1` for N = {n} and {n2}, the difference over \
             {n} (independent of the machine's load): steps {n1} … {n2} from the start, for \
             Kane's beam early in the spin-up, where Newton needs fewer iterations than over the \
             whole run (its own column), so the count per Newton iteration is the figure to \
             compare.",
            n = o.callgrind,
            n1 = o.callgrind + 1,
            n2 = 2 * o.callgrind
        )
    } else {
        String::new()
    };
    format!(
        "{HEADING}\n\n\
         Issue 26. Command: `cargo run --release --bin bench-geometric -- --steps {steps}{ks} \
         --repeat {rep}{cg}` (src/bin/bench-geometric.rs). Each variant: `run::run` timed alone, best of \
         {rep} by wall time, in one process on a shared 2-core machine; CPU time is the \
         process's over the same run (it leaves out the time spent waiting for a core, not the \
         slowdown of a shared cache); ratios are of CPU time.{counted}\n\n\
         **Stiffened against plain ffrf.** The spinning rotor of `{SCENE}` (free-free steel \
         shaft of `{MESH}`, {MODES} modes, 50 Hz, two bearings, gravity across the axis, \
         generalized-α ρ∞ = 0.5, h = 1e-4 s, {steps} steps), its body file reduced with \
         `--geometric-stiffness` (free body, inertia-relief stress states; the phase took \
         {geo_s:.3} s of the {reduce_s:.2} s reduction), run as plain ffrf, with \
         `geometric_stiffness = true` (docs/theory.md §6.5: six k×k products in the forces, the \
         combined matrix and its θ, θ̇ columns in the tangent) and with `geometric_stiffness = \
         \"all\"` (docs/theory.md §6.6: six more k×k products in the residual and the forces, \
         the mass block N at every refresh).\n\n{}\n\
         The rotor is a free body, so its translational cases are zero (inertia relief) and \
         `\"all\"` costs their products without changing the motion. Before this section the \
         only figure for the stiffened cost was the stability suite's single run of \
         `spin-kane-stiffened` (one run each while other jobs shared the machine); the table \
         above replaces it.\n\n\
         **The nonlinear reference against acf.** Kane's spin-up beam of `{KANE_SCENE}` \
         (`{KANE_MESH}`, 99 nodes, 40 hex8 elements, on a driven hub, spin-up to 1.5 ω₁, h = \
         0.02/Ω, ρ∞ = 0.9; timed over {kane} steps{whole}), one body file (8-mode \
         Craig–Bampton, RBE2 clamp, `--geometric-stiffness`, `--for ffrf,acf,nonlinear,ffrf-full`) run as \
         `acf` (co-rotated linear strain, one factorised stiffness rotated with the best-fit \
         frame), as `nonlinear` (total-Lagrangian SVK, docs/theory.md §10.2: the elements' \
         force and tangent at every evaluation, the body refactorised at every refresh) and as \
         the stiffened reduced ffrf that follows `nonlinear` to 2 % in the stability suite \
         (docs/stability.md, `spin-kane-stiffened`; docs/theory.md §18.15), and as ffrf-full \
         plain and with its full-order geometric stiffness (`spin-kane-full-stiffened`).\n\n{}\n{}",
        table(Case::Rotor, rows, counts) + &rotor_reading(rows, counts),
        table(Case::Kane, rows, counts),
        kane_reading(
            rows,
            counts,
            &if o.kane_steps == KANE_WHOLE_RUN {
                "the whole run".to_string()
            } else {
                format!("the first {} steps", o.kane_steps)
            }
        ),
        steps = o.steps,
        rep = o.repeat,
        kane = o.kane_steps,
        ks = if o.kane_steps == KANE_WHOLE_RUN {
            String::new()
        } else {
            format!(" --kane-steps {}", o.kane_steps)
        },
        whole = if o.kane_steps == KANE_WHOLE_RUN {
            ", the whole run of 1.5 T"
        } else {
            ""
        },
    )
}
