//! `bench-rotor`: time per step of the spinning rotor on two bearings (data/scenes/rotor.toml:
//! free-free reduced shaft of data/meshes/rotor_hex8.msh, 8 modes, 50 Hz spin, two per-axis
//! spring-dampers to ground, gravity across the axis, generalized-α ρ∞ = 0.5, h = 1e-4 s) in
//! flexbody's runtime — with the iteration matrix kept in body axes (docs/theory.md §16.7) and
//! with the earlier global-axes matrix (`Settings::body_axes = false`) — against Exudyn's
//! `ObjectFFRFreducedOrder` (`benches/peers/rotor_peers.py`), all in the same run. Writes a
//! Markdown section to stdout, `OUT/rotor.md`, and replaces (or appends) the section
//! `## Runtime: spinning rotor on bearings (issue 21)` of BENCHMARKS.md.
//!
//! ```text
//! cargo run --release --bin bench-rotor -- --out bench-out [--steps 1000] [--repeat 5]
//!     [--peer-repeat 3] [--skip-peers] [--python PY] [--benchmarks BENCHMARKS.md]
//! ```
//! flexbody side: scene built through the library (`parse_scene` on the bundled text with the
//! body file and `end_time` substituted, `scene::build`), then `run::run` timed alone (initial
//! accelerations, steps, outputs recorded), best of `--repeat` after one untimed warm-up run,
//! the two configurations in turn, a fresh build each time.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{self, floats, root, run_limited, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use serde_json::Value;

/// The bundled scene and mesh, the modes the scene uses and its step.
const SCENE: &str = "data/scenes/rotor.toml";
const MESH: &str = "data/meshes/rotor_hex8.msh";
const MODES: usize = 8;
const STEP: f64 = 1e-4;
/// The section this binary owns in BENCHMARKS.md.
const HEADING: &str = "## Runtime: spinning rotor on bearings (issue 21)";

struct Opts {
    out: PathBuf,
    steps: usize,
    repeat: usize,
    peer_repeat: usize,
    peer_timeout: f64,
    python: PathBuf,
    skip_peers: bool,
    benchmarks: PathBuf,
}

const USAGE: &str = "usage: bench-rotor [--out DIR] [--steps N] [--repeat N] [--peer-repeat N]\n\
                     \x20                  [--peer-timeout S] [--python PY] [--skip-peers] [--benchmarks FILE]";

fn main() {
    bench::main("bench-rotor", USAGE, parse, |o| run(&o));
}

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        steps: 1000,
        repeat: 5,
        peer_repeat: 3,
        peer_timeout: 1800.0,
        python: bench::python(),
        skip_peers: false,
        benchmarks: root().join("BENCHMARKS.md"),
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--steps" => o.steps = args.parsed(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--peer-repeat" => o.peer_repeat = args.parsed(&a)?,
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--skip-peers" => o.skip_peers = true,
            "--benchmarks" => o.benchmarks = PathBuf::from(args.value(&a)?),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.steps == 0 || o.repeat == 0 || o.peer_repeat == 0 {
        return Err(OptionError::Invalid(
            "--steps, --repeat and --peer-repeat must be ≥ 1".into(),
        ));
    }
    Ok(o)
}

/// The best of the repetitions of one flexbody configuration.
struct Ours {
    /// Wall time of `run::run` (initial accelerations and all steps), s.
    run_s: f64,
    steps: u64,
    newton_iterations: u64,
    factorizations: u64,
    rejected_steps: u64,
    /// Rows of the `centre` output: time, x, y, z (m).
    centre: Vec<[f64; 4]>,
}

impl Ours {
    fn us_per_step(&self) -> f64 {
        1e6 * self.run_s / self.steps as f64
    }
    fn its_per_step(&self) -> f64 {
        self.newton_iterations as f64 / self.steps as f64
    }
    /// Refreshes of the kept matrix per step (the first factorisation included).
    fn refresh_fraction(&self) -> f64 {
        self.factorizations as f64 / self.steps as f64
    }
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let out = std::fs::canonicalize(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let template = std::fs::read_to_string(root().join(SCENE))
        .map_err(|e| format!("{}: {e}", root().join(SCENE).display()))?;
    let body = out.join("rotor.h5");
    make_body(&root().join(MESH), &body)?;

    let text = scene_text(&template, &body, o.steps, None)?;
    eprintln!(
        "flexbody: rotor, body axes and global axes (earlier matrix), one warm-up run, then \
         best of {} in turn",
        o.repeat
    );
    let scene = parse_rotor(&text)?;
    let mut both = bench::best_round_robin(
        2,
        o.repeat,
        |case| run_once(&scene, case == 0),
        |a, b| a.run_s < b.run_s,
    )?;
    let (old, new) = match (both.pop(), both.pop()) {
        (Some(old), Some(new)) => (old, new),
        _ => return Err("no repetition ran".into()),
    };
    // the two paths at a tight Newton tolerance: their difference is then round-off
    let tight = parse_rotor(&scene_text(&template, &body, o.steps, Some(1e-13))?)?;
    let (new_t, old_t) = (run_once(&tight, true)?, run_once(&tight, false)?);
    let same = relative_difference(&new_t.centre, &old_t.centre, "tight")?;
    let same_default = relative_difference(&new.centre, &old.centre, "default")?;

    let peer = if o.skip_peers {
        None
    } else {
        let json_path = o.out.join("rotor_peer.json");
        eprintln!("peer (Exudyn reduced FFRF), best of {}", o.peer_repeat);
        let mut cmd = Command::new(&o.python);
        cmd.arg(root().join("benches/peers/rotor_peers.py"))
            .arg("--body")
            .arg(&body)
            .args(["--modes", &MODES.to_string()])
            .args(["--steps", &o.steps.to_string()])
            .args(["--repeat", &o.peer_repeat.to_string()])
            .arg("--out")
            .arg(&json_path);
        Some(run_limited(cmd, o.peer_timeout, &json_path)?)
    };
    let motion = match &peer {
        Some(p) if p["status"].is_null() => Some(peer_difference(&new.centre, p)?),
        _ => None,
    };
    let md = render(o, &new, &old, same, same_default, peer.as_ref(), motion);
    print!("{md}");
    std::fs::write(out.join("rotor.md"), &md).map_err(|e| e.to_string())?;
    bench::write_section(&o.benchmarks, HEADING, &md)
}

/// The free-free body file of the scene: `reduce MESH --modes 8 --interface left:rbe3
/// --interface right:rbe3 --for ffrf,ffrf-full` (steel; the FE matrices for the peer).
fn make_body(mesh: &Path, body: &Path) -> Result<(), String> {
    eprintln!("reducing {} → {}", mesh.display(), body.display());
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(mesh, body, MODES, Materials::uniform(steel));
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe3),
        ("right".to_string(), InterfaceKind::Rbe3),
    ];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).map_err(|e| format!("reduce {}: {e}", mesh.display()))?;
    Ok(())
}

/// The bundled scene text with its body's `file`, `end_time` = steps · h and, if given, the
/// Newton tolerance replaced.
fn scene_text(
    template: &str,
    body: &Path,
    steps: usize,
    tolerance: Option<f64>,
) -> Result<String, String> {
    let body = body.to_str().filter(|s| !s.contains('\'')).ok_or_else(|| {
        format!(
            "body path {} is not representable as a TOML literal string",
            body.display()
        )
    })?;
    let mut seen = [0usize; 3];
    let mut lines = Vec::new();
    for l in template.lines() {
        let key = l.split('=').next().unwrap_or("").trim();
        match key {
            "file" => {
                seen[0] += 1;
                lines.push(format!("file = '{body}'"));
            }
            "end_time" => {
                seen[1] += 1;
                lines.push(format!("end_time = {:e}", steps as f64 * STEP));
            }
            "step" => {
                seen[2] += 1;
                if !l.contains(&format!("{STEP:e}")) && !l.contains("1e-4") {
                    return Err(format!("{SCENE}: expected `step = 1e-4`, found `{l}`"));
                }
                lines.push(l.to_string());
                if let Some(tol) = tolerance {
                    lines.push(format!("newton = {{ tolerance = {tol:e} }}"));
                }
            }
            _ => lines.push(l.to_string()),
        }
    }
    if seen != [1, 1, 1] {
        return Err(format!(
            "{SCENE}: expected one `file =`, `end_time =` and `step =` line, found {seen:?}"
        ));
    }
    Ok(lines.join("\n") + "\n")
}

/// The rotor scene `text`, parsed.
fn parse_rotor(text: &str) -> Result<flexbody_io::scene::Scene, String> {
    flexbody_io::scene::parse_scene(text, &root().join(SCENE)).map_err(|e| e.to_string())
}

/// One timed run of `scene` (built fresh, not timed) with the kept matrix in body axes or not.
fn run_once(scene: &flexbody_io::scene::Scene, body_axes: bool) -> Result<Ours, String> {
    let mut built = flexbody_runtime::scene::build(scene).map_err(|e| e.to_string())?;
    built.settings.body_axes = body_axes;
    let t = Instant::now();
    let result =
        flexbody_runtime::run::run(&built, "rotor", &mut |_| {}).map_err(|e| e.to_string())?;
    let run_s = t.elapsed().as_secs_f64();
    let times = result.recorder.times();
    let (_, rows) = result
        .recorder
        .outputs()
        .find(|(s, _)| s.name == "centre")
        .ok_or("the scene has no output `centre`")?;
    if rows.len() != 3 * times.len() {
        return Err(format!(
            "output `centre` has {} values for {} times",
            rows.len(),
            times.len()
        ));
    }
    Ok(Ours {
        run_s,
        steps: result.summary.steps,
        newton_iterations: result.summary.newton_iterations,
        factorizations: result.stats.factorizations,
        rejected_steps: result.summary.rejected_steps,
        centre: times
            .iter()
            .zip(rows.chunks(3))
            .map(|(&t, p)| [t, p[0], p[1], p[2]])
            .collect(),
    })
}

/// Largest |a − b| over common rows relative to the range of motion of `a` (max over axes of
/// max − min).
fn relative_difference(a: &[[f64; 4]], b: &[[f64; 4]], what: &str) -> Result<f64, String> {
    if a.len() != b.len() || a.is_empty() {
        return Err(format!(
            "{what}: the runs have {} and {} output rows",
            a.len(),
            b.len()
        ));
    }
    let mut range = 0.0f64;
    for d in 1..4 {
        let (lo, hi) = a
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| {
                (l.min(r[d]), h.max(r[d]))
            });
        range = range.max(hi - lo);
    }
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (1..4).map(|d| (x[d] - y[d]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    Ok(diff / range)
}

/// The mid-span node's motion of flexbody against the peer's (`centre`: rows time, x, y, z),
/// relative to flexbody's range of motion.
fn peer_difference(ours: &[[f64; 4]], peer: &Value) -> Result<f64, String> {
    let rows: Vec<[f64; 4]> = peer["centre"]
        .as_array()
        .ok_or("peer JSON has no `centre` rows")?
        .iter()
        .map(|r| {
            let v = floats(r);
            (v.len() == 4)
                .then(|| [v[0], v[1], v[2], v[3]])
                .ok_or("peer `centre` rows must be time, x, y, z")
        })
        .collect::<Result<_, _>>()?;
    if rows.len() != ours.len() {
        return Err(format!(
            "peer has {} centre rows, flexbody {}",
            rows.len(),
            ours.len()
        ));
    }
    if let Some((a, b)) = ours
        .iter()
        .zip(&rows)
        .find(|(a, b)| (a[0] - b[0]).abs() > 1e-9)
    {
        return Err(format!("output times differ: {} s and {} s", a[0], b[0]));
    }
    relative_difference(ours, &rows, "peer")
}

fn peer_cell(peer: Option<&Value>, variant: &str) -> Option<(f64, f64, f64)> {
    let r = &peer?["results"][variant];
    Some((
        r["us_per_step"].as_f64()?,
        r["newton_iterations"].as_f64()?,
        r["jacobians"].as_f64()?,
    ))
}

fn render(
    o: &Opts,
    new: &Ours,
    old: &Ours,
    same: f64,
    same_default: f64,
    peer: Option<&Value>,
    motion: Option<f64>,
) -> String {
    let version = peer
        .and_then(|p| p["exudyn_version"].as_str())
        .unwrap_or("?");
    let steps = o.steps;
    let mut s = format!(
        "{HEADING}\n\n\
         Command: `cargo run --release --bin bench-rotor -- --out bench-out --steps {steps}`.\n\
         The scene `{SCENE}`: free-free reduced steel shaft of `{MESH}` (0.6 m, radius 0.05 m, 117\n\
         nodes, {MODES} modes), spinning at 50 Hz about its axis (global z) on two per-axis spring-dampers\n\
         (2e8 N/m across the axis, 400 N·s/m, free along it) at its end-face interfaces (RBE3 markers),\n\
         gravity across the axis, generalized-α ρ∞ = 0.5, h = 1e-4 s, {steps} steps. flexbody: built\n\
         through the library, `run::run` timed alone (initial accelerations, steps, energy bookkeeping, the\n\
         three outputs recorded every step), best of {rep} after one untimed warm-up run, the two matrices in turn, single-threaded; \"body axes\" is the kept\n\
         iteration matrix of docs/theory.md §16.7, \"global axes\" the earlier one (`Settings::body_axes =\n\
         false`). Exudyn {version} `ObjectFFRFreducedOrder` (native C++, `exudynFast`;\n\
         `benches/peers/rotor_peers.py`): same body file, `ObjectConnectorCartesianSpringDamper` bearings on\n\
         `MarkerSuperElementPosition` over the interface nodes, dense solver, `SolveDynamic` timed alone,\n\
         best of {prep}. Refreshes = factorisations (flexbody) or Jacobian evaluations (Exudyn) per step.\n\
         Ratio = Exudyn µs/step ÷ flexbody µs/step.\n\n\
         | code, iteration matrix | µs/step | refreshes per step | Newton its/step | rejected steps | ratio to flexbody body axes |\n\
         |---|---|---|---|---|---|\n",
        rep = o.repeat,
        prep = o.peer_repeat,
    );
    for (name, r) in [("flexbody, body axes", new), ("flexbody, global axes", old)] {
        s.push_str(&format!(
            "| {name} | {:.1} | {:.3} | {:.2} | {} | {:.2} |\n",
            r.us_per_step(),
            r.refresh_fraction(),
            r.its_per_step(),
            r.rejected_steps,
            r.us_per_step() / new.us_per_step()
        ));
    }
    let status = peer.map_or("not run (--skip-peers)".to_string(), |p| {
        p["status"]
            .as_str()
            .map_or(String::new(), |st| format!("{st}: {}", p["error"]))
    });
    for (variant, label) in [
        ("modified", "Exudyn, modified Newton, tolerance 1e-10"),
        (
            "modified/default-tolerance",
            "Exudyn, modified Newton, default tolerance",
        ),
        ("full", "Exudyn, full Newton, tolerance 1e-10"),
    ] {
        match peer_cell(peer, variant) {
            Some((us, its, jac)) => s.push_str(&format!(
                "| {label} | {us:.1} | {:.3} | {:.2} | – | **{:.1}×** |\n",
                jac / steps as f64,
                its / steps as f64,
                us / new.us_per_step()
            )),
            None => s.push_str(&format!("| {label} | {status} | | | | |\n")),
        }
    }
    s.push_str(&format!(
        "\nThe two flexbody paths give the same motion: the mid-span node differs by {same:.1e} of its\n\
         range of motion at Newton tolerance 1e-13 (round-off), {same_default:.1e} at the default 1e-10.\n"
    ));
    if let Some(m) = motion {
        s.push_str(&format!(
            "flexbody against Exudyn (modified Newton, tolerance 1e-10): the mid-span node differs by {m:.1e}\n\
             of its range of motion.\n"
        ));
    }
    s
}
