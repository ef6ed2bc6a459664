//! `bench-pendulum`: time per step of the flexible pendulum (data/scenes/pendulum.toml:
//! Craig–Bampton body of the bundled tet10 block hinged at `left`, gravity, generalized-α
//! ρ∞ = 0.8, h = 1 ms, 1 s) in flexbody's runtime against Exudyn's `ObjectFFRFreducedOrder`
//! (`benches/peers/pendulum_peers.py`), measured in the same run, for several mode counts; plus
//! flexbody's time per step for the same scene on generated blocks of other mesh sizes (the cost
//! per step must not depend on the mesh). Writes a Markdown table to stdout and `OUT/pendulum.md`.
//!
//! ```text
//! cargo run --release --bin bench-pendulum -- --out bench-out [--modes 8,16,32] [--repeat 5]
//!     [--sizes 0.048,0.0163] [--size-modes 16] [--peer-repeat 3] [--skip-peers] [--python PY]
//! ```
//! flexbody side: scene built through the library (`parse_scene` on the bundled text with `modes`
//! and the body file substituted, `scene::build`), then `run::run` timed alone (initial
//! accelerations and 1000 steps, outputs recorded), best of `--repeat`, a fresh build each time.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{self, block_mesh, root, run_limited, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use serde_json::{json, Value};

/// The bundled scene, mesh and the node its `tip` output names.
const SCENE: &str = "data/scenes/pendulum.toml";
const MESH: &str = "data/meshes/block_tet10.msh";
const SCENE_TIP_NODE: usize = 525;
/// Fixed-interface normal modes in the bundled mesh's body file (the reference's file).
const FILE_MODES: usize = 32;

struct Opts {
    out: PathBuf,
    modes: Vec<usize>,
    repeat: usize,
    sizes: Vec<f64>,
    size_modes: usize,
    peer_repeat: usize,
    peer_timeout: f64,
    python: PathBuf,
    skip_peers: bool,
}

const USAGE: &str = "usage: bench-pendulum [--out DIR] [--modes 8,16,32] [--repeat N] [--sizes H1,H2,..]\n\
                     \x20                     [--size-modes K] [--peer-repeat N] [--peer-timeout S]\n\
                     \x20                     [--python PY] [--skip-peers]";

fn main() {
    bench::main("bench-pendulum", USAGE, parse, |o| run(&o));
}

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        modes: vec![8, 16, 32],
        repeat: 5,
        sizes: vec![0.048, 0.0163],
        size_modes: 16,
        peer_repeat: 3,
        peer_timeout: 1800.0,
        python: bench::python(),
        skip_peers: false,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--modes" => o.modes = args.list(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--sizes" => {
                // an empty list skips the mesh-size rows
                let v = args.value(&a)?;
                o.sizes = if v.is_empty() {
                    Vec::new()
                } else {
                    v.split(',')
                        .map(|x| bench::parse_value(&a, x.trim()))
                        .collect::<Result<_, _>>()?
                };
            }
            "--size-modes" => o.size_modes = args.parsed(&a)?,
            "--peer-repeat" => o.peer_repeat = args.parsed(&a)?,
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--skip-peers" => o.skip_peers = true,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.repeat == 0 || o.peer_repeat == 0 || o.modes.iter().any(|&k| k == 0 || k > FILE_MODES) {
        return Err(OptionError::Invalid(format!(
            "--repeat ≥ 1 and 1 ≤ modes ≤ {FILE_MODES}"
        )));
    }
    Ok(o)
}

/// The best of the repetitions of one flexbody configuration.
#[derive(Clone)]
struct Ours {
    /// Wall time of `run::run` (initial accelerations and all steps), s.
    run_s: f64,
    steps: u64,
    newton_iterations: u64,
    rejected_steps: u64,
    /// Coordinates and constraint rows of the system.
    coordinates: usize,
    constraints: usize,
    /// Tip output rows: time, x, y, z (m).
    tip: Vec<[f64; 4]>,
}

impl Ours {
    fn us_per_step(&self) -> f64 {
        1e6 * self.run_s / self.steps as f64
    }
    fn its_per_step(&self) -> f64 {
        self.newton_iterations as f64 / self.steps as f64
    }
}

/// A generated-mesh row: mesh facts and flexbody's run (and the peer's record if measured).
struct SizeRow {
    label: String,
    dofs: usize,
    left_nodes: usize,
    ours: Ours,
    peer: Option<Value>,
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    // body files are named in scene text whose relative paths resolve against data/scenes
    let out = std::fs::canonicalize(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let template = std::fs::read_to_string(root().join(SCENE))
        .map_err(|e| format!("{}: {e}", root().join(SCENE).display()))?;
    let bundled = root().join(MESH);
    let bundled_mesh = read_mesh(&bundled)?;
    let tip_at = *bundled_mesh.nodes.get(SCENE_TIP_NODE).ok_or_else(|| {
        format!(
            "{}: node {SCENE_TIP_NODE} named by {SCENE} does not exist",
            bundled.display()
        )
    })?;

    // flexbody on the bundled mesh, k = 8, 16, 32
    let body = out.join("pendulum_cb32.h5");
    make_body(&bundled, &body, FILE_MODES)?;
    let mut ours = Vec::new();
    for &k in &o.modes {
        eprintln!("flexbody: pendulum, {k} modes, best of {}", o.repeat);
        let text = scene_text(&template, &body, k, SCENE_TIP_NODE)?;
        let r = measure(&text, o.repeat)?;
        let reference = root().join(format!(
            "tests/reference/exudyn_pendulum_{k}_exactgravity.csv"
        ));
        let acc = if reference.exists() {
            Some(tip_difference(
                &r.tip,
                &read_tip_csv(&reference)?,
                &reference,
            )?)
        } else {
            None
        };
        eprintln!(
            "  {:.1} µs/step, {:.2} Newton its/step, tip diff {}",
            r.us_per_step(),
            r.its_per_step(),
            acc.map_or("–".into(), |a| format!("{a:.1e}"))
        );
        ours.push((k, r, acc));
    }

    // Exudyn on the bundled mesh, same k
    let peer = if o.skip_peers {
        None
    } else {
        let json_path = o.out.join("pendulum_peer.json");
        eprintln!(
            "peer (Exudyn reduced FFRF): {MESH}, best of {}",
            o.peer_repeat
        );
        let modes: Vec<String> = o.modes.iter().map(usize::to_string).collect();
        let mut cmd = peer_command(o, &json_path);
        cmd.args(["--modes", &modes.join(",")]);
        Some(run_limited(cmd, o.peer_timeout, &json_path)?)
    };

    // flexbody (and Exudyn's interface / corner markers) on other mesh sizes, k = size_modes
    let mut sizes = vec![SizeRow {
        label: format!("bundled `{MESH}`"),
        dofs: 3 * bundled_mesh.node_count(),
        left_nodes: left_nodes(&bundled_mesh, &bundled)?,
        ours: match ours.iter().find(|(k, _, _)| *k == o.size_modes) {
            Some((_, r, _)) => r.clone(),
            None => measure(
                &scene_text(&template, &body, o.size_modes, SCENE_TIP_NODE)?,
                o.repeat,
            )?,
        },
        peer: peer.clone(),
    }];
    for &h in &o.sizes {
        let mesh_path = block_mesh(&o.python, &o.out, h)?;
        let mesh = read_mesh(&mesh_path)?;
        let tip = nearest_node(&mesh.nodes, tip_at);
        let body = out.join(format!("pendulum_cb_h{h}.h5"));
        make_body(&mesh_path, &body, o.size_modes)?;
        eprintln!(
            "flexbody: pendulum on {} ({} DOFs), {} modes",
            mesh_path.display(),
            3 * mesh.node_count(),
            o.size_modes
        );
        let text = scene_text(&template, &body, o.size_modes, tip)?;
        let r = measure(&text, o.repeat)?;
        eprintln!("  {:.1} µs/step", r.us_per_step());
        let peer = if o.skip_peers {
            None
        } else {
            let json_path = o.out.join(format!("pendulum_peer_h{h}.json"));
            eprintln!("peer (Exudyn reduced FFRF): {}", mesh_path.display());
            let mut cmd = peer_command(o, &json_path);
            cmd.arg("--mesh")
                .arg(&mesh_path)
                .args(["--modes", &o.size_modes.to_string()])
                .args(["--variants", "revolute-z/interface,revolute-z/corners"]);
            Some(run_limited(cmd, o.peer_timeout, &json_path)?)
        };
        sizes.push(SizeRow {
            label: format!("generated, H = {h} m"),
            dofs: 3 * mesh.node_count(),
            left_nodes: left_nodes(&mesh, &mesh_path)?,
            ours: r,
            peer,
        });
    }

    let raw = json!({
        "modes": ours.iter().map(|(k, r, acc)| json!({
            "k": k, "run_s": r.run_s, "steps": r.steps, "newton_iterations": r.newton_iterations,
            "rejected_steps": r.rejected_steps, "coordinates": r.coordinates,
            "constraints": r.constraints, "us_per_step": r.us_per_step(),
            "tip_difference": acc,
        })).collect::<Vec<_>>(),
        "sizes": sizes.iter().map(|s| json!({
            "mesh": s.label, "dofs": s.dofs, "left_nodes": s.left_nodes,
            "us_per_step": s.ours.us_per_step(), "newton_its_per_step": s.ours.its_per_step(),
        })).collect::<Vec<_>>(),
    });
    let raw_path = o.out.join("pendulum_ours.json");
    std::fs::write(
        &raw_path,
        serde_json::to_string_pretty(&raw).unwrap_or_default(),
    )
    .map_err(|e| format!("{}: {e}", raw_path.display()))?;

    let table = render(o, &ours, peer.as_ref(), &sizes);
    let md = o.out.join("pendulum.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    print!("{table}");
    eprintln!("table written to {}", md.display());
    Ok(())
}

fn read_mesh(path: &Path) -> Result<flexbody_io::mesh::Mesh, String> {
    flexbody_io::msh::read_msh(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn left_nodes(mesh: &flexbody_io::mesh::Mesh, path: &Path) -> Result<usize, String> {
    mesh.node_sets
        .get("left")
        .map(Vec::len)
        .ok_or_else(|| format!("{}: no physical surface `left`", path.display()))
}

/// 0-based index of the node of `nodes` nearest to `at` (m).
fn nearest_node(nodes: &[[f64; 3]], at: [f64; 3]) -> usize {
    let d2 = |p: &[f64; 3]| (0..3).map(|i| (p[i] - at[i]).powi(2)).sum::<f64>();
    (0..nodes.len())
        .min_by(|&a, &b| d2(&nodes[a]).total_cmp(&d2(&nodes[b])))
        .unwrap_or(0)
}

/// Craig–Bampton body file of `mesh` with interface `left` (RBE2) and `modes` normal modes, steel
/// — the `reduce --basis cb --interface left --modes N` of the scene.
fn make_body(mesh: &Path, body: &Path, modes: usize) -> Result<(), String> {
    eprintln!(
        "reducing {} → {} ({modes} CB modes)",
        mesh.display(),
        body.display()
    );
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(mesh, body, modes, Materials::uniform(steel));
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).map_err(|e| format!("reduce {}: {e}", mesh.display()))?;
    Ok(())
}

/// The bundled scene text with its body's `file`, `modes` and the outputs' tip node replaced.
fn scene_text(template: &str, body: &Path, modes: usize, tip: usize) -> Result<String, String> {
    let body = body.to_str().filter(|s| !s.contains('\'')).ok_or_else(|| {
        format!(
            "body path {} is not representable as a TOML literal string",
            body.display()
        )
    })?;
    let tip_from = format!("\"arm#{SCENE_TIP_NODE}\"");
    let mut seen = [0usize; 3];
    let lines: Vec<String> = template
        .lines()
        .map(|l| {
            let key = l.split('=').next().unwrap_or("").trim();
            match key {
                "file" => {
                    seen[0] += 1;
                    format!("file = '{body}'")
                }
                "modes" => {
                    seen[1] += 1;
                    format!("modes = {modes}")
                }
                "at" if l.contains(&tip_from) => {
                    seen[2] += 1;
                    format!("at = \"arm#{tip}\"")
                }
                _ => l.to_string(),
            }
        })
        .collect();
    if seen[0] != 1 || seen[1] != 1 || seen[2] == 0 {
        return Err(format!(
            "{SCENE}: expected one `file =` and one `modes =` line and at least one `at = {tip_from}`, \
             found {} / {} / {}",
            seen[0], seen[1], seen[2]
        ));
    }
    Ok(lines.join("\n") + "\n")
}

/// Builds the scene `text` and times `run::run` `repeat` times (a fresh build each time, not
/// timed); the fastest run.
fn measure(text: &str, repeat: usize) -> Result<Ours, String> {
    let scene_path = root().join(SCENE);
    let scene = flexbody_io::scene::parse_scene(text, &scene_path).map_err(|e| e.to_string())?;
    let mut best: Option<Ours> = None;
    for _ in 0..repeat {
        let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
        let t = Instant::now();
        let result = flexbody_runtime::run::run(&built, "pendulum", &mut |_| {})
            .map_err(|e| e.to_string())?;
        let run_s = t.elapsed().as_secs_f64();
        if best.as_ref().is_some_and(|b| b.run_s <= run_s) {
            continue;
        }
        let times = result.recorder.times();
        let (_, rows) = result
            .recorder
            .outputs()
            .find(|(s, _)| s.name == "tip")
            .ok_or("the scene has no output `tip`")?;
        if rows.len() != 3 * times.len() {
            return Err(format!(
                "output `tip` has {} values for {} times",
                rows.len(),
                times.len()
            ));
        }
        let tip = times
            .iter()
            .zip(rows.chunks(3))
            .map(|(&t, p)| [t, p[0], p[1], p[2]])
            .collect();
        best = Some(Ours {
            run_s,
            steps: result.summary.steps,
            newton_iterations: result.summary.newton_iterations,
            rejected_steps: result.summary.rejected_steps,
            coordinates: built.system.n_coordinates(),
            constraints: built.system.n_constraints(),
            tip,
        });
    }
    best.ok_or_else(|| "no repetition ran".into())
}

/// The rows (time, x, y, z) of a reference tip CSV.
fn read_tip_csv(path: &Path) -> Result<Vec<[f64; 4]>, String> {
    let t = flexbody_io::results::read_csv(path).map_err(|e| e.to_string())?;
    if t.columns.len() != 3 {
        return Err(format!(
            "{}: expected columns time,x,y,z, found time,{}",
            path.display(),
            t.columns.join(",")
        ));
    }
    Ok(t.times
        .iter()
        .zip(t.rows.chunks(3))
        .map(|(&time, p)| [time, p[0], p[1], p[2]])
        .collect())
}

/// Max |tip difference| over time and axes, relative to the reference tip's largest excursion
/// from its start.
fn tip_difference(ours: &[[f64; 4]], peer: &[[f64; 4]], path: &Path) -> Result<f64, String> {
    if ours.len() != peer.len() {
        return Err(format!(
            "{}: {} samples, our run has {}",
            path.display(),
            peer.len(),
            ours.len()
        ));
    }
    let (mut d, mut exc) = (0.0f64, 0.0f64);
    for (a, b) in ours.iter().zip(peer) {
        if (a[0] - b[0]).abs() > 1e-9 {
            return Err(format!(
                "{}: time {} where our run has {}",
                path.display(),
                b[0],
                a[0]
            ));
        }
        for c in 1..4 {
            d = d.max((a[c] - b[c]).abs());
            exc = exc.max((b[c] - peer[0][c]).abs());
        }
    }
    Ok(d / exc)
}

fn peer_command(o: &Opts, json_path: &Path) -> Command {
    let mut cmd = Command::new(&o.python);
    cmd.current_dir(root())
        .arg(root().join("benches/peers/pendulum_peers.py"))
        .args(["--repeat", &o.peer_repeat.to_string()])
        .arg("--out")
        .arg(json_path);
    cmd
}

/// Exudyn's (µs per step, Newton iterations per step) of `variant` at `k` modes.
fn peer_cell(peer: Option<&Value>, variant: &str, k: usize) -> Option<(f64, f64)> {
    let p = peer?;
    let r = &p["results"][variant][k.to_string()];
    let steps = p["steps"].as_f64()?;
    Some((
        1e3 * r["ms_per_step"].as_f64()?,
        r["newton_iterations"].as_f64()? / steps,
    ))
}

/// The fastest variant at `k`: (name, µs per step, Newton iterations per step).
fn peer_fastest(peer: Option<&Value>, k: usize) -> Option<(String, f64, f64)> {
    peer?["results"]
        .as_object()?
        .keys()
        .filter_map(|v| peer_cell(peer, v, k).map(|(us, its)| (v.clone(), us, its)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

fn peer_status(peer: Option<&Value>) -> String {
    match peer {
        None => "not run (--skip-peers)".into(),
        Some(p) => match p["status"].as_str() {
            Some("timeout") => format!("timeout > {:.0} s", p["timeout_s"].as_f64().unwrap_or(0.0)),
            Some(s) => format!("{s}: {}", p["error"].as_str().unwrap_or("")),
            None => "–".into(),
        },
    }
}

fn us(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.0}")).unwrap_or_else(|| "–".into())
}

fn ratio(peer: Option<f64>, ours: f64) -> String {
    peer.map(|p| format!("{:.1}×", p / ours))
        .unwrap_or_else(|| "–".into())
}

fn render(
    o: &Opts,
    ours: &[(usize, Ours, Option<f64>)],
    peer: Option<&Value>,
    sizes: &[SizeRow],
) -> String {
    let version = peer
        .and_then(|p| p["exudyn_version"].as_str())
        .unwrap_or("?");
    let left = peer
        .and_then(|p| p["left_interface_nodes"].as_u64())
        .map_or(String::new(), |n| format!("{n} "));
    let status = peer_status(peer);
    let mut s = format!(
        "Flexible pendulum `{SCENE}`: Craig–Bampton body of `{MESH}` (steel block 1.0×0.1×0.1 m,\n\
         interface `left` RBE2, first k of {FILE_MODES} fixed-interface modes), revolute hinge about global z,\n\
         gravity, generalized-α ρ∞ = 0.8, h = 1 ms, 1 s (1000 steps), Newton tolerance 1e-10 on both\n\
         sides (each code's own convergence test; Exudyn: relative and absolute 1e-10, dense solver).\n\
         flexbody: scene built through the library, `run::run` timed alone (initial accelerations, steps,\n\
         energy bookkeeping and the scene's outputs recorded every step), best of {rep}, single-threaded.\n\
         Exudyn {version} `ObjectFFRFreducedOrder` (native C++; `benches/peers/pendulum_peers.py`):\n\
         `SolveDynamic` timed alone, best of {prep}, single-threaded, body file from the same `reduce` settings,\n\
         native gravity (no Python user function); variants: revolute-z or generic joint on a\n\
         `MarkerSuperElementRigid` over the {left}left-interface nodes, or over 4 corner nodes (Exudyn's\n\
         fastest; equivalent here because the left nodes do not move in the modes),\n\
         and Exudyn's default Newton tolerance. Ratio = Exudyn µs/step ÷ flexbody µs/step. Tip accuracy:\n\
         max |tip(flexbody) − tip(Exudyn, exact gravity)| over the run, relative to the tip excursion\n\
         (`tests/reference/exudyn_pendulum_<k>_exactgravity.csv`).\n\n",
        rep = o.repeat,
        prep = o.peer_repeat,
    );
    if peer.is_none_or(|p| !p["status"].is_null()) {
        s.push_str(&format!("Exudyn: {status}.\n\n"));
    }
    s.push_str(
        "| k | coordinates + constraints flexbody / Exudyn coordinates | flexbody [µs/step] | Exudyn fastest [µs/step] (variant) | Exudyn interface marker [µs/step] | ratio fastest / interface | Newton its/step flexbody / Exudyn | tip accuracy |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for (k, r, acc) in ours {
        let fastest = peer_fastest(peer, *k);
        let itf = peer_cell(peer, "revolute-z/interface", *k);
        let ours_us = r.us_per_step();
        s.push_str(&format!(
            "| {k} | {} + {} / {} | {:.1} | {} | {} | {} / {} | {:.2} / {} | {} |\n",
            r.coordinates,
            r.constraints,
            peer.and_then(
                |p| p["results"]["revolute-z/interface"][k.to_string()]["coordinates"].as_u64()
            )
            .map_or("–".into(), |n| n.to_string()),
            ours_us,
            fastest
                .as_ref()
                .map_or("–".into(), |(v, us, _)| format!("{us:.0} ({v})")),
            us(itf.map(|c| c.0)),
            ratio(fastest.as_ref().map(|f| f.1), ours_us),
            ratio(itf.map(|c| c.0), ours_us),
            r.its_per_step(),
            fastest
                .as_ref()
                .map_or("–".into(), |(_, _, its)| format!("{its:.2}")),
            acc.map_or("–".into(), |a| format!("{a:.1e}")),
        ));
    }
    let k = o.size_modes;
    s.push_str(&format!(
        "\nCost per step against mesh size, k = {k} (same scene; generated blocks from\n\
         `scripts/gen-block.py`, tip output at the node nearest to the bundled tip node; Exudyn with the\n\
         revolute-z joint on both markers, best of {prep}):\n\n\
         | mesh | DOFs | left-interface nodes | flexbody [µs/step] | Newton its/step | Exudyn interface marker [µs/step] | Exudyn 4 corners [µs/step] |\n\
         |---|---|---|---|---|---|---|\n",
        prep = o.peer_repeat,
    ));
    for r in sizes {
        let cell = |v: &str| {
            peer_cell(r.peer.as_ref(), v, k)
                .map(|c| format!("{:.0}", c.0))
                .unwrap_or_else(|| match &r.peer {
                    Some(p) if !p["status"].is_null() => peer_status(Some(p)),
                    _ => "–".into(),
                })
        };
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} | {:.2} | {} | {} |\n",
            r.label,
            r.dofs,
            r.left_nodes,
            r.ours.us_per_step(),
            r.ours.its_per_step(),
            cell("revolute-z/interface"),
            cell("revolute-z/corners"),
        ));
    }
    s
}
