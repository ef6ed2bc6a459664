//! `bench-slider-crank`: time per step of the slider-crank with a Craig–Bampton conrod
//! (data/scenes/slider_crank.toml: rigid crank and slider, the bundled hex8 block as conrod with
//! RBE2 faces `left` and `right`, 10 modal coordinates, four joints, gravity from rest at 60°,
//! generalized-α ρ∞ = 0.8, h = 1 ms, 0.5 s) in flexbody's runtime against Exudyn
//! (`benches/peers/slider_crank_peers.py`: `ObjectFFRFreducedOrder` conrod on the same body
//! file, interface markers over the face nodes), measured in the same run. Writes the section
//! `## Runtime: slider-crank with a Craig–Bampton conrod (issue 21)` into `BENCHMARKS.md`
//! (replacing it if present) and `OUT/slider_crank.md`.
//!
//! ```text
//! cargo run --release --bin bench-slider-crank -- [--out bench-out] [--repeat 5]
//!     [--peer-repeat 3] [--peer-timeout 600] [--python PY] [--skip-peers] [--no-write]
//!     [--reference OUT/slider_crank_outputs.json] [--newton-tolerance T]
//! ```
//! Every run writes its recorded outputs to `OUT/slider_crank_outputs.json` (time and every
//! output's rows); `--reference FILE` compares them with an earlier run's file and prints the
//! largest difference of each output relative to its range over the run (a change of the
//! integrator that should not change the motion: ≤ 1e-10). `--newton-tolerance T` runs
//! flexbody's side at Newton tolerance T instead of the scene's 1e-10: at T = 1e-14 its outputs
//! file is the converged run against which a change of Newton's path is judged
//! (docs/theory.md §16.22; use it with `--out` elsewhere and `--no-write`).
//! flexbody side: the scene built through the library (`parse_scene` on the bundled text with
//! the body file substituted, `scene::build`), then `run::run` timed alone (initial
//! accelerations, 500 steps, outputs recorded), best of `--repeat` after one untimed warm-up
//! run, a fresh build each time.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{self, root, run_limited, Args, OptionError};
use serde_json::Value;

const SCENE: &str = "data/scenes/slider_crank.toml";
const MESH: &str = "data/meshes/block_hex8.msh";
/// Fixed-interface modes in the conrod's body file (the scene uses its first 10 columns).
const FILE_MODES: usize = 10;
/// Modal coordinates the scene uses.
const MODES: usize = 10;
const HEADER: &str = "## Runtime: slider-crank with a Craig–Bampton conrod (issue 21)";

struct Opts {
    out: PathBuf,
    repeat: usize,
    peer_repeat: usize,
    peer_timeout: f64,
    python: PathBuf,
    skip_peers: bool,
    write: bool,
    reference: Option<PathBuf>,
    /// Newton tolerance of flexbody's run instead of the scene's (relative, > 0).
    newton_tolerance: Option<f64>,
}

const USAGE: &str =
    "usage: bench-slider-crank [--out DIR] [--repeat N] [--peer-repeat N] [--peer-timeout S]\n\
                     \x20                         [--python PY] [--skip-peers] [--no-write] [--reference FILE]\n\
                     \x20                         [--newton-tolerance T]";

fn main() {
    bench::main("bench-slider-crank", USAGE, parse, |o| run(&o));
}

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        repeat: 5,
        peer_repeat: 3,
        peer_timeout: 600.0,
        python: bench::python(),
        skip_peers: false,
        write: true,
        reference: None,
        newton_tolerance: None,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--peer-repeat" => o.peer_repeat = args.parsed(&a)?,
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--skip-peers" => o.skip_peers = true,
            "--no-write" => o.write = false,
            "--reference" => o.reference = Some(PathBuf::from(args.value(&a)?)),
            "--newton-tolerance" => o.newton_tolerance = Some(args.parsed(&a)?),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.newton_tolerance
        .is_some_and(|t| !t.is_finite() || t <= 0.0)
    {
        return Err(OptionError::Invalid(
            "--newton-tolerance must be a positive number (e.g. 1e-14)".into(),
        ));
    }
    if o.repeat == 0 || o.peer_repeat == 0 {
        return Err(OptionError::Invalid(
            "--repeat and --peer-repeat must be ≥ 1".into(),
        ));
    }
    Ok(o)
}

/// flexbody's fastest run.
struct Ours {
    run_s: f64,
    steps: u64,
    newton_iterations: u64,
    factorizations: u64,
    rejected_steps: u64,
    coordinates: usize,
    constraints: usize,
    slider_x: f64,
    /// The recorded outputs: `{"time": [..], "outputs": {name: [[row], ..]}}`.
    outputs: Value,
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let body = o.out.join("conrod_cb.h5");
    make_body(&root().join(MESH), &body)?;
    let template =
        std::fs::read_to_string(root().join(SCENE)).map_err(|e| format!("{SCENE}: {e}"))?;
    let ours = measure(&scene_text(&template, &body)?, o.repeat, o.newton_tolerance)?;
    eprintln!(
        "flexbody: {:.1} µs/step, {:.2} Newton its/step, {} factorisations",
        1e6 * ours.run_s / ours.steps as f64,
        ours.newton_iterations as f64 / ours.steps as f64,
        ours.factorizations
    );
    let outputs_path = o.out.join("slider_crank_outputs.json");
    let text = serde_json::to_string(&ours.outputs).map_err(|e| e.to_string())?;
    std::fs::write(&outputs_path, text).map_err(|e| format!("{}: {e}", outputs_path.display()))?;
    if let Some(reference) = &o.reference {
        let worst = compare_outputs(&ours.outputs, &bench::read_json(reference)?)
            .map_err(|e| format!("{}: {e}", reference.display()))?;
        for (name, d) in &worst {
            eprintln!(
                "output {name}: max |Δ| / range = {d:.2e} against {}",
                reference.display()
            );
        }
    }
    let peer = if o.skip_peers {
        None
    } else {
        let json_path = o.out.join("slider_crank_peer.json");
        let mut cmd = Command::new(&o.python);
        cmd.current_dir(root())
            .arg(root().join("benches/peers/slider_crank_peers.py"))
            .arg(&body)
            .args(["--modes", &MODES.to_string()])
            .args(["--repeat", &o.peer_repeat.to_string()])
            .arg("--out")
            .arg(&json_path);
        Some(run_limited(cmd, o.peer_timeout, &json_path)?)
    };
    let table = render(o, &ours, peer.as_ref());
    print!("{table}");
    let md = o.out.join("slider_crank.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    if o.write {
        write_section(&root().join("BENCHMARKS.md"), &table)?;
    }
    Ok(())
}

/// The conrod's body file: `reduce data/meshes/block_hex8.msh --basis cb --modes 10 --interface
/// left:rbe2 --interface right:rbe2 --material steel --for ffrf,ffrf-full` (the scene's line).
fn make_body(mesh: &Path, body: &Path) -> Result<(), String> {
    bench::reduce_two_interface_link(mesh, body, FILE_MODES)
}

/// The bundled scene text with its conrod's `file` replaced by `body`.
fn scene_text(template: &str, body: &Path) -> Result<String, String> {
    let body = body.to_str().filter(|s| !s.contains('\'')).ok_or_else(|| {
        format!(
            "body path {} is not representable as a TOML literal string",
            body.display()
        )
    })?;
    let mut seen = 0;
    let lines: Vec<String> = template
        .lines()
        .map(|l| {
            if l.split('=').next().unwrap_or("").trim() == "file" {
                seen += 1;
                format!("file = '{body}'")
            } else {
                l.to_string()
            }
        })
        .collect();
    if seen != 1 {
        return Err(format!("{SCENE}: expected one `file =` line, found {seen}"));
    }
    Ok(lines.join("\n") + "\n")
}

/// Builds the scene `text` (at Newton tolerance `tolerance` if given) and times `run::run`
/// `repeat` times after one untimed warm-up run (a fresh build each time, not timed); the
/// fastest run.
fn measure(text: &str, repeat: usize, tolerance: Option<f64>) -> Result<Ours, String> {
    let mut scene =
        flexbody_io::scene::parse_scene(text, &root().join(SCENE)).map_err(|e| e.to_string())?;
    if let Some(t) = tolerance {
        scene.simulation.newton.tolerance = t;
    }
    let best = bench::best_round_robin(1, repeat, |_| run_once(&scene), |a, b| a.run_s < b.run_s)?;
    best.into_iter()
        .next()
        .ok_or_else(|| "no repetition ran".into())
}

/// One timed run of `scene` (built fresh, not timed).
fn run_once(scene: &flexbody_io::scene::Scene) -> Result<Ours, String> {
    let built = flexbody_runtime::scene::build(scene).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let result = flexbody_runtime::run::run(&built, "slider-crank", &mut |_| {})
        .map_err(|e| e.to_string())?;
    let run_s = t.elapsed().as_secs_f64();
    let (_, rows) = result
        .recorder
        .outputs()
        .find(|(s, _)| s.name == "slider")
        .ok_or("the scene has no output `slider`")?;
    let slider_x = rows
        .chunks(3)
        .last()
        .map(|p| p[0])
        .ok_or("output `slider` is empty")?;
    let mut outputs = serde_json::Map::new();
    for (spec, rows) in result.recorder.outputs() {
        let w = spec.columns.len().max(1);
        let rows: Vec<Value> = rows.chunks(w).map(|r| serde_json::json!(r)).collect();
        outputs.insert(spec.name.clone(), Value::Array(rows));
    }
    Ok(Ours {
        run_s,
        steps: result.summary.steps,
        newton_iterations: result.summary.newton_iterations,
        factorizations: result.stats.factorizations,
        rejected_steps: result.summary.rejected_steps,
        coordinates: built.system.n_coordinates(),
        constraints: built.system.n_constraints(),
        slider_x,
        outputs: serde_json::json!({
            "time": result.recorder.times(),
            "outputs": outputs,
        }),
    })
}

/// For each output of `reference`, the largest |ours − reference| over its rows and columns
/// divided by the output's range: the largest max − min of one of its columns over the run (a
/// column that barely moves, such as the slider's y on its guide, is measured against the
/// motion of the others); 1 if nothing moves.
fn compare_outputs(ours: &Value, reference: &Value) -> Result<Vec<(String, f64)>, String> {
    let (a, b) = (&ours["outputs"], &reference["outputs"]);
    let names = b.as_object().ok_or("no `outputs` object")?;
    let mut worst = Vec::new();
    for (name, rows_b) in names {
        let rows_a = a[name]
            .as_array()
            .ok_or(format!("output `{name}` missing in this run"))?;
        let rows_b = rows_b
            .as_array()
            .ok_or(format!("output `{name}` is not an array"))?;
        if rows_a.len() != rows_b.len() {
            return Err(format!(
                "output `{name}`: {} rows here, {} in the reference",
                rows_a.len(),
                rows_b.len()
            ));
        }
        let ra: Vec<Vec<f64>> = rows_a.iter().map(bench::floats).collect();
        let rb: Vec<Vec<f64>> = rows_b.iter().map(bench::floats).collect();
        let width = rb.first().map_or(0, Vec::len);
        let mut range = 0.0f64;
        for c in 0..width {
            let col = rb.iter().filter_map(|r| r.get(c).copied());
            let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
            range = range.max(hi - lo);
        }
        if range <= 0.0 {
            range = 1.0;
        }
        let mut d = 0.0f64;
        for (x, y) in ra.iter().zip(&rb) {
            if x.len() != y.len() {
                return Err(format!("output `{name}`: rows of different width"));
            }
            for (x, y) in x.iter().zip(y) {
                d = d.max((x - y).abs() / range);
            }
        }
        worst.push((name.clone(), d));
    }
    Ok(worst)
}

/// Exudyn's row of linear solver `solver`: (µs per step, Newton iterations per step,
/// Jacobians, slider's final x).
fn peer_row(peer: Option<&Value>, solver: &str) -> Option<(f64, f64, f64, f64)> {
    let p = peer?;
    let r = &p["results"][solver];
    let steps = p["steps"].as_f64()?;
    Some((
        r["us_per_step"].as_f64()?,
        r["newton_iterations"].as_f64()? / steps,
        r["jacobians"].as_f64()?,
        r["slider_final_position"][0].as_f64()?,
    ))
}

fn render(o: &Opts, ours: &Ours, peer: Option<&Value>) -> String {
    let version = peer
        .and_then(|p| p["exudyn_version"].as_str())
        .unwrap_or("?");
    let status = match peer {
        None => Some("not run (--skip-peers)".to_string()),
        Some(p) => p["status"].as_str().map(|s| {
            format!(
                "{s} {}",
                p["error"]
                    .as_str()
                    .map(str::to_string)
                    .or_else(|| p["timeout_s"].as_f64().map(|t| format!("> {t:.0} s")))
                    .unwrap_or_default()
            )
        }),
    };
    let ours_us = 1e6 * ours.run_s / ours.steps as f64;
    let mut s = format!(
        "{HEADER}\n\n\
         Slider-crank `{SCENE}`: rigid crank (2 kg, 0.2 m) on a revolute joint to ground, the conrod\n\
         a Craig–Bampton body of `{MESH}` (steel block 1.0×0.1×0.1 m, RBE2 faces `left` on the crank\n\
         pin and `right` on the slider, frame attached to `left`, {MODES} modal coordinates), rigid\n\
         slider (5 kg) on a prismatic guide along x; falling under gravity from rest at a crank angle\n\
         of 60°; generalized-α ρ∞ = 0.8, h = 1 ms, 0.5 s ({steps} steps), Newton tolerance 1e-10 on both\n\
         sides (each code's own test; Exudyn: relative and absolute 1e-10). flexbody: `run::run` timed\n\
         alone (initial accelerations, steps, energy bookkeeping, outputs), best of {rep} after one untimed warm-up run,\n\
         single-threaded; {n} coordinates + {m} constraint rows. Exudyn {version}\n\
         (`benches/peers/slider_crank_peers.py`): `ObjectFFRFreducedOrder` conrod on the same body\n\
         file's first {MODES} columns with `MarkerSuperElementRigid` over all nodes of each face (file\n\
         weights), `ObjectRigidBody` crank and slider, `ObjectJointRevoluteZ` ×3 and\n\
         `ObjectJointPrismaticX`, native gravity; `SolveDynamic` timed alone, best of {prep},\n\
         single-threaded. Ratio = Exudyn µs/step ÷ flexbody µs/step. The slider's x at the end is\n\
         each code's own (Exudyn's native gravity leaves out the conrod's modal gravity moment,\n\
         docs/runtime.md \"Gravity and the peer\"). Where flexbody's step goes: docs/runtime.md,\n\
         \"Where a step goes: slider-crank\".\n\n",
        steps = ours.steps,
        rep = o.repeat,
        prep = o.peer_repeat,
        n = ours.coordinates,
        m = ours.constraints,
    );
    if let Some(t) = o.newton_tolerance {
        s.push_str(&format!(
            "flexbody's Newton tolerance set to {t:e} (`--newton-tolerance`): a reference run for \
             `--reference`, not the timed comparison.\n\n"
        ));
    }
    if let Some(st) = status {
        s.push_str(&format!("Exudyn: {st}.\n\n"));
    }
    s.push_str(
        "| code | µs/step | Newton its/step | factorisations (Exudyn: Jacobians) | rejected steps | slider x at 0.5 s [m] | ratio |\n\
         |---|---|---|---|---|---|---|\n",
    );
    s.push_str(&format!(
        "| flexbody | {ours_us:.1} | {:.2} | {} | {} | {:.9} | 1 |\n",
        ours.newton_iterations as f64 / ours.steps as f64,
        ours.factorizations,
        ours.rejected_steps,
        ours.slider_x,
    ));
    for (solver, label) in [
        ("dense", "Exudyn, EXUdense (its default)"),
        ("sparse", "Exudyn, EigenSparse"),
    ] {
        if let Some((us, its, jac, x)) = peer_row(peer, solver) {
            s.push_str(&format!(
                "| {label} | {us:.0} | {its:.2} | {jac:.0} | – | {x:.9} | {:.1}× |\n",
                us / ours_us
            ));
        }
    }
    s.push('\n');
    s
}

/// Replaces the section [`HEADER`] of `path` by `table` (bench::write_section) and says so.
fn write_section(path: &Path, table: &str) -> Result<(), String> {
    bench::write_section(path, HEADER, table.strip_suffix('\n').unwrap_or(table))?;
    eprintln!("wrote the section into {}", path.display());
    Ok(())
}
