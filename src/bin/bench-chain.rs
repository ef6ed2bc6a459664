//! `bench-chain`: time per step of the chain of N flexible links (src/chain.rs: the bundled hex8
//! block as a two-interface Craig–Bampton body, 16 columns per link, revolute hinges, gravity)
//! for N = 1, 4, 16, 64 in flexbody's runtime — the automatic choice (from two links the body
//! blocks and the joint rows' Schur complement) and the dense LU forced — against Exudyn's
//! `ObjectFFRFreducedOrder` (`benches/peers/chain_peers.py`, EigenSparse), measured in the same
//! run. Writes the scenes, `chain.md` and `chain_ours.json` into `--out`, the table to stdout, and
//! with `--benchmarks FILE` its subsection `### Chain: the latest bench-chain run` into the
//! section `## Runtime: chain of N flexible links (issue 21)` of FILE (that subsection replaced
//! if present, else appended to the section; the section's other text and subsections are kept).
//!
//! ```text
//! cargo run --release --bin bench-chain -- [--out DIR] [--links 1,4,16,64] [--steps 200]
//!     [--repeat 3] [--dense-up-to 64] [--peer-repeat 1] [--skip-peers] [--python PY]
//!     [--benchmarks BENCHMARKS.md]
//! ```
//! flexbody side: each scene parsed and built through the library, `run::run` timed alone
//! (initial accelerations, steps, outputs recorded), best of `--repeat` after one untimed warm-up
//! run, the cases (link counts, automatic and dense) in turn, a fresh build each time.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{self, process_cpu_seconds, root, run_limited, Args, OptionError};
use flexbody::chain::ChainScene;
use flexbody_runtime::integrator::SystemSolve;
use serde_json::{json, Value};

const MESH: &str = "data/meshes/block_hex8.msh";
/// Fixed-interface modes in the body file, and the columns each link keeps.
const FILE_MODES: usize = 16;
const MODES: usize = 16;
const STEP: f64 = 1e-3;
const HEADING: &str = "## Runtime: chain of N flexible links (issue 21)";
/// The subsection of [`HEADING`] that `--benchmarks` rewrites.
const SUBHEADING: &str = "### Chain: the latest bench-chain run";

struct Opts {
    out: PathBuf,
    links: Vec<usize>,
    steps: usize,
    repeat: usize,
    dense_up_to: usize,
    peer_repeat: usize,
    peer_timeout: f64,
    python: PathBuf,
    skip_peers: bool,
    benchmarks: Option<PathBuf>,
}

const USAGE: &str = "usage: bench-chain [--out DIR] [--links 1,4,16,64] [--steps N] [--repeat N]\n\
                     \x20                  [--dense-up-to N] [--peer-repeat N] [--peer-timeout S]\n\
                     \x20                  [--python PY] [--skip-peers] [--benchmarks FILE]";

fn main() {
    bench::main("bench-chain", USAGE, parse, |o| run(&o));
}

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        links: vec![1, 4, 16, 64],
        steps: 200,
        repeat: 3,
        dense_up_to: 64,
        peer_repeat: 1,
        peer_timeout: 1800.0,
        python: bench::python(),
        skip_peers: false,
        benchmarks: None,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--links" => o.links = args.list(&a)?,
            "--steps" => o.steps = args.parsed(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            "--dense-up-to" => o.dense_up_to = args.parsed(&a)?,
            "--peer-repeat" => o.peer_repeat = args.parsed(&a)?,
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--skip-peers" => o.skip_peers = true,
            "--benchmarks" => o.benchmarks = Some(PathBuf::from(args.value(&a)?)),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.repeat == 0 || o.peer_repeat == 0 || o.steps == 0 || o.links.contains(&0) {
        return Err(OptionError::Invalid(
            "--repeat, --peer-repeat, --steps and every link count ≥ 1".into(),
        ));
    }
    Ok(o)
}

/// The best of the repetitions of one flexbody configuration.
struct Ours {
    /// Wall time of `run::run` \[s\].
    run_s: f64,
    /// CPU time of the process during `run::run` \[s\].
    cpu_s: f64,
    steps: u64,
    newton_iterations: u64,
    factorizations: u64,
    rejected_steps: u64,
    unknowns: usize,
    /// Rows time, x, y, z of the output `tip` (m).
    tip: Vec<[f64; 4]>,
}

impl Ours {
    /// CPU µs per step (the measure of the table: the machine may be shared).
    fn us_per_step(&self) -> f64 {
        1e6 * self.cpu_s / self.steps as f64
    }
    /// Wall-clock µs per step.
    fn wall_us_per_step(&self) -> f64 {
        1e6 * self.run_s / self.steps as f64
    }
}

/// One chain length: flexbody automatic, dense (if measured), and the peer's record.
struct Row {
    links: usize,
    auto: Ours,
    dense: Option<Ours>,
    peer: Option<Value>,
    /// max |tip(auto) − tip(dense)| over the run / the tip's range.
    dense_difference: Option<f64>,
    /// max |tip(flexbody) − tip(Exudyn)| over the run / the tip's range.
    peer_difference: Option<f64>,
}

fn run(o: &Opts) -> Result<(), String> {
    let load_before = bench::load_average();
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let out = std::fs::canonicalize(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let body = out.join("chain_link.h5");
    make_body(&root().join(MESH), &body)?;
    let body_str = body
        .to_str()
        .filter(|s| !s.contains('"') && !s.contains('\\'))
        .ok_or_else(|| format!("body path {} cannot be written into TOML", body.display()))?
        .to_string();

    let peer = if o.skip_peers {
        None
    } else {
        let json_path = out.join("chain_peer.json");
        eprintln!(
            "peer (Exudyn reduced FFRF, EigenSparse): links {:?}",
            o.links
        );
        let links: Vec<String> = o.links.iter().map(usize::to_string).collect();
        let mut cmd = Command::new(&o.python);
        cmd.current_dir(root())
            .arg(root().join("benches/peers/chain_peers.py"))
            .arg("--body")
            .arg(&body)
            .args(["--links", &links.join(",")])
            .args(["--modes", &MODES.to_string()])
            .args(["--steps", &o.steps.to_string()])
            .args(["--step", &STEP.to_string()])
            .args(["--repeat", &o.peer_repeat.to_string()])
            .arg("--tip-dir")
            .arg(out.join("chain_peer_tips"))
            .arg("--out")
            .arg(&json_path);
        Some(run_limited(cmd, o.peer_timeout, &json_path)?)
    };

    // every configuration's scene, then the timed runs in turn (one warm-up run first), so
    // that no case pays the host's warm-up or a slow phase alone
    let mut cases = Vec::new();
    for &n in &o.links {
        let scene = ChainScene {
            links: n,
            body_file: body_str.clone(),
            modes: MODES,
            step: STEP,
            steps: o.steps,
            tolerance: 1e-10,
        };
        let path = out.join(format!("chain_{n}.toml"));
        std::fs::write(&path, scene.text()).map_err(|e| format!("{}: {e}", path.display()))?;
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let parsed = flexbody_io::scene::parse_scene(&text, &path).map_err(|e| e.to_string())?;
        cases.push((n, SystemSolve::Auto, parsed.clone()));
        if n <= o.dense_up_to {
            cases.push((n, SystemSolve::Dense, parsed));
        }
    }
    eprintln!(
        "flexbody: chains of {:?} links, one warm-up run, then best of {} in turn",
        o.links, o.repeat
    );
    let mut best = bench::best_round_robin(
        cases.len(),
        o.repeat,
        |k| run_once(&cases[k].2, cases[k].1),
        |a, b| a.cpu_s < b.cpu_s,
    )?
    .into_iter()
    .zip(&cases)
    .map(|(ours, (n, solve, _))| (*n, *solve, ours))
    .collect::<Vec<_>>();
    let mut rows = Vec::new();
    for &n in &o.links {
        let mut take = |solve: SystemSolve| {
            best.iter()
                .position(|(m, s, _)| *m == n && *s == solve)
                .map(|i| best.remove(i).2)
        };
        let auto = take(SystemSolve::Auto).ok_or("a chain case did not run")?;
        eprintln!(
            "  chain of {n}, automatic: {:.1} µs/step",
            auto.us_per_step()
        );
        let dense = take(SystemSolve::Dense);
        if let Some(d) = &dense {
            eprintln!("  chain of {n}, dense:     {:.1} µs/step", d.us_per_step());
        }
        let dense_difference = dense
            .as_ref()
            .map(|d| tip_difference(&auto.tip, &d.tip))
            .transpose()?;
        let peer_difference = match &peer {
            Some(p) if p["status"].is_null() => {
                let csv = out.join(format!("chain_peer_tips/chain_{n}.csv"));
                Some(tip_difference(&auto.tip, &read_tip_csv(&csv)?)?)
            }
            _ => None,
        };
        rows.push(Row {
            links: n,
            auto,
            dense,
            peer: peer.as_ref().map(|p| p["results"][n.to_string()].clone()),
            dense_difference,
            peer_difference,
        });
    }

    write_raw(&out, &rows)?;
    let load = [load_before, bench::load_average()];
    let table = render(o, peer.as_ref(), &rows, load);
    let md = out.join("chain.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    print!("{table}");
    if let Some(b) = &o.benchmarks {
        bench::write_subsection(b, HEADING, SUBHEADING, &table)?;
        eprintln!("section written into {}", b.display());
    }
    Ok(())
}

/// The link's body file: the hex8 block, Craig–Bampton on `left` and `right` (RBE2), steel,
/// for ffrf and (for the peer's FE matrices) ffrf-full.
fn make_body(mesh: &Path, body: &Path) -> Result<(), String> {
    bench::reduce_two_interface_link(mesh, body, FILE_MODES)
}

/// One timed run of `scene` (built fresh, not timed) with the system solve `solve`.
fn run_once(scene: &flexbody_io::scene::Scene, solve: SystemSolve) -> Result<Ours, String> {
    let mut built = flexbody_runtime::scene::build(scene).map_err(|e| e.to_string())?;
    built.settings.system_solve = solve;
    let (t, c) = (Instant::now(), process_cpu_seconds());
    let result =
        flexbody_runtime::run::run(&built, "chain", &mut |_| {}).map_err(|e| e.to_string())?;
    let (run_s, cpu_s) = (t.elapsed().as_secs_f64(), process_cpu_seconds() - c);
    let times = result.recorder.times();
    let (_, vals) = result
        .recorder
        .outputs()
        .find(|(s, _)| s.name == "tip")
        .ok_or("the scene has no output `tip`")?;
    let tip = times
        .iter()
        .zip(vals.chunks(3))
        .map(|(&t, p)| [t, p[0], p[1], p[2]])
        .collect();
    Ok(Ours {
        run_s,
        cpu_s,
        steps: result.summary.steps,
        newton_iterations: result.summary.newton_iterations,
        factorizations: result.stats.factorizations,
        rejected_steps: result.summary.rejected_steps,
        unknowns: built.system.n_coordinates() + built.system.n_constraints(),
        tip,
    })
}

fn read_tip_csv(path: &Path) -> Result<Vec<[f64; 4]>, String> {
    let t = flexbody_io::results::read_csv(path).map_err(|e| e.to_string())?;
    if t.columns.len() != 3 {
        return Err(format!("{}: expected columns time,x,y,z", path.display()));
    }
    Ok(t.times
        .iter()
        .zip(t.rows.chunks(3))
        .map(|(&time, p)| [time, p[0], p[1], p[2]])
        .collect())
}

/// max over common times of |a − b| / the range of b's motion.
fn tip_difference(a: &[[f64; 4]], b: &[[f64; 4]]) -> Result<f64, String> {
    if a.len() != b.len() {
        return Err(format!("tip histories of {} and {} rows", a.len(), b.len()));
    }
    let (mut d, mut range) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        if (x[0] - y[0]).abs() > 1e-9 {
            return Err(format!("tip histories at times {} and {}", x[0], y[0]));
        }
        for c in 1..4 {
            d = d.max((x[c] - y[c]).abs());
            range = range.max((y[c] - b[0][c]).abs());
        }
    }
    Ok(d / range)
}

fn write_raw(out: &Path, rows: &[Row]) -> Result<(), String> {
    let raw = json!(rows
        .iter()
        .map(|r| json!({
            "links": r.links,
            "unknowns": r.auto.unknowns,
            "auto_us_per_step": r.auto.us_per_step(),
            "auto_wall_us_per_step": r.auto.wall_us_per_step(),
            "auto_newton_iterations": r.auto.newton_iterations,
            "auto_factorizations": r.auto.factorizations,
            "auto_rejected_steps": r.auto.rejected_steps,
            "dense_us_per_step": r.dense.as_ref().map(Ours::us_per_step),
            "dense_wall_us_per_step": r.dense.as_ref().map(Ours::wall_us_per_step),
            "dense_newton_iterations": r.dense.as_ref().map(|d| d.newton_iterations),
            "dense_difference": r.dense_difference,
            "peer_difference": r.peer_difference,
            "peer": r.peer,
        }))
        .collect::<Vec<_>>());
    let p = out.join("chain_ours.json");
    std::fs::write(&p, serde_json::to_string_pretty(&raw).unwrap_or_default())
        .map_err(|e| format!("{}: {e}", p.display()))
}

fn opt(v: Option<f64>, f: impl Fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "–".into())
}

/// The subsection: what was run, the machine's one-minute load average at the start and the
/// end of the run (`load`), the table.
fn render(o: &Opts, peer: Option<&Value>, rows: &[Row], load: [Option<f64>; 2]) -> String {
    let version = peer
        .and_then(|p| p["exudyn_version"].as_str())
        .unwrap_or("?");
    let mut s = format!(
        "{SUBHEADING}\n\n\
         Chain of N links (`src/chain.rs`, `data/scenes/chain.toml` is N = 16): the bundled `{MESH}`\n\
         (steel, 1 × 0.1 × 0.1 m) as a two-interface Craig–Bampton body (`left`, `right` RBE2,\n\
         {FILE_MODES} fixed-interface modes; the first {MODES} of the 22 orthonormalised columns per link),\n\
         revolute hinges about global z end to end, link0 to the ground, gravity, from rest;\n\
         generalized-α ρ∞ = 0.8, h = 1 ms, {steps} steps, Newton tolerance 1e-10 on both sides.\n\
         Times are process CPU times (the machine may be shared; wall times are in\n\
         `chain_ours.json` and the peer's JSON). flexbody: scenes parsed and built through the library,\n\
         `run::run` timed alone (initial accelerations, steps, outputs), best of {rep} after one untimed warm-up run, the cases in turn; `auto` = the default choice (from 2 links\n\
         the body blocks first, then the joint rows' Schur complement, docs/theory.md §16.11), `dense` = the dense LU forced\n\
         (`Settings::system_solve`). Exudyn {version} `ObjectFFRFreducedOrder`\n\
         (`benches/peers/chain_peers.py`: `MarkerSuperElementRigid` on 4 corner nodes per face,\n\
         `ObjectJointRevoluteZ`, EigenSparse, index 3), `SolveDynamic` timed alone\n\
         (`time.process_time`), best of {prep},\n\
         single-threaded. Linearity = cost(N) / (N · cost(1)). Differences: max |Δ tip| over the run\n\
         relative to the tip's range of motion (last link's node 53, (1, 0.05, 0.05) m); Exudyn's\n\
         native gravity drops the modal part of the gravity moment (docs/runtime.md), so it differs\n\
         at that level.\n\n",
        steps = o.steps,
        rep = o.repeat,
        prep = o.peer_repeat,
    );
    let la = |x: Option<f64>| opt(x, |v| format!("{v:.1}"));
    s.push_str(&format!(
        "Machine load (one-minute load average, 2 cores): {} at the start, {} at the end of the run.\n\n",
        la(load[0]),
        la(load[1])
    ));
    if let Some(p) = peer.filter(|p| !p["status"].is_null()) {
        s.push_str(&format!(
            "Exudyn: {} {}.\n\n",
            p["status"].as_str().unwrap_or("?"),
            p["error"].as_str().unwrap_or("")
        ));
    }
    s.push_str(
        "| links N | unknowns | flexbody auto [µs/step] | linearity auto | flexbody dense [µs/step] | linearity dense | Newton its/step auto / dense | Exudyn [µs/step] | linearity Exudyn | Exudyn ÷ flexbody auto | auto vs dense | flexbody vs Exudyn |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let one = rows.iter().find(|r| r.links == 1);
    let peer_us = |r: &Row| r.peer.as_ref().and_then(|p| p["us_per_step"].as_f64());
    for r in rows {
        let n = r.links as f64;
        let lin = |c: Option<f64>, c1: Option<f64>| match (c, c1) {
            (Some(c), Some(c1)) => format!("{:.2}", c / (n * c1)),
            _ => "–".into(),
        };
        let a = r.auto.us_per_step();
        let d = r.dense.as_ref().map(Ours::us_per_step);
        let e = peer_us(r);
        let its = |x: &Ours| x.newton_iterations as f64 / x.steps as f64;
        s.push_str(&format!(
            "| {} | {} | {:.1} | {} | {} | {} | {:.2} / {} | {} | {} | {} | {} | {} |\n",
            r.links,
            r.auto.unknowns,
            a,
            lin(Some(a), one.map(|o| o.auto.us_per_step())),
            opt(d, |x| format!("{x:.1}")),
            lin(d, one.and_then(|o| o.dense.as_ref().map(Ours::us_per_step))),
            its(&r.auto),
            opt(r.dense.as_ref().map(its), |x| format!("{x:.2}")),
            opt(e, |x| format!("{x:.0}")),
            lin(e, one.and_then(peer_us)),
            opt(e, |x| format!("{:.0}×", x / a)),
            opt(r.dense_difference, |x| format!("{x:.1e}")),
            opt(r.peer_difference, |x| format!("{x:.1e}")),
        ));
    }
    s.push_str(ANALYSIS);
    s
}

/// The line after the table: where the figures are discussed.
const ANALYSIS: &str = "\nGoals, crossover and where a step goes: docs/runtime.md, \
                        \"Many bodies: the block-sparse solve\".\n";
