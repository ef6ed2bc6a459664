//! `bench-reduce`: assembly and eigen-solve timings of flexbody against scipy `eigsh` and NGSolve
//! on the same generated block meshes, measured in one run. Writes a Markdown table.
//!
//! ```text
//! cargo run --release --bin bench-reduce -- --out bench-out [--sizes 0.048,0.0163,0.009] [--modes 20]
//! ```
//! Each measurement runs in its own process so that its peak memory is its own.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{
    self, block_mesh, floats, peak_rss_mb, read_json, root, secs, Args, OptionError,
};
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::eigen::{free_free_modes, EigenOptions, FactorPrecision};
use flexbody_reduce::material::{Material, Materials};
use serde_json::{json, Value};

struct Opts {
    out: PathBuf,
    sizes: Vec<f64>,
    modes: usize,
    threads: Vec<usize>,
    python: PathBuf,
    peer_timeout: f64,
    skip_superlu_above: usize,
    skip_peers: bool,
}

const USAGE: &str = "usage: bench-reduce [--out DIR] [--sizes H1,H2,..] [--modes N] [--threads 1,2] [--python PY]\n\
                     \x20                   [--peer-timeout S] [--skip-superlu-above NDOF] [--skip-peers]\n\
                     \x20      bench-reduce --single MESH --json OUT [--modes N] [--threads T] [--factor double|single]";

/// What the command line asks for: the table, or one measured run (`--single`, the child).
enum Mode {
    Table(Opts),
    Single(Single),
}

/// The options of one `--single` run.
struct Single {
    mesh: PathBuf,
    out: PathBuf,
    modes: usize,
    threads: usize,
    factor: FactorPrecision,
}

fn main() {
    bench::main("bench-reduce", USAGE, parse, |mode| match mode {
        Mode::Table(o) => run(&o),
        Mode::Single(s) => {
            single(s);
            Ok(())
        }
    });
}

fn parse(args: &mut Args) -> Result<Mode, OptionError> {
    if args.take("--single") {
        return parse_single(args).map(Mode::Single);
    }
    let mut o = Opts {
        out: root().join("bench-out"),
        sizes: vec![0.048, 0.0163, 0.009],
        modes: 20,
        threads: vec![1, 2],
        python: bench::python(),
        peer_timeout: 1800.0,
        skip_superlu_above: 100_000,
        skip_peers: false,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--sizes" => o.sizes = args.list(&a)?,
            "--modes" => o.modes = args.parsed(&a)?,
            "--threads" => o.threads = args.list(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--skip-superlu-above" => o.skip_superlu_above = args.parsed(&a)?,
            "--skip-peers" => o.skip_peers = true,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    Ok(Mode::Table(o))
}

/// The options after `--single`.
fn parse_single(args: &mut Args) -> Result<Single, OptionError> {
    let mut mesh = None;
    let mut out = None;
    let mut modes = 20usize;
    let mut threads = 1usize;
    let mut factor = FactorPrecision::Double;
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--json" => out = Some(PathBuf::from(args.value(&a)?)),
            "--modes" => modes = args.parsed(&a)?,
            "--threads" => threads = args.parsed(&a)?,
            "--factor" => {
                factor = match args.value(&a)?.as_str() {
                    "double" => FactorPrecision::Double,
                    "single" => FactorPrecision::SingleRefined,
                    other => {
                        return Err(OptionError::Invalid(format!(
                            "--factor {other}: give double or single"
                        )))
                    }
                }
            }
            s if mesh.is_none() && !s.starts_with("--") => mesh = Some(PathBuf::from(s)),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    let (Some(mesh), Some(out)) = (mesh, out) else {
        return Err(OptionError::Invalid(
            "--single needs MESH and --json OUT".into(),
        ));
    };
    Ok(Single {
        mesh,
        out,
        modes,
        threads,
        factor,
    })
}

fn run(o: &Opts) -> Result<(), String> {
    let root = root();
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &h in &o.sizes {
        let mesh = block_mesh(&o.python, &o.out, h)?;
        let mut ours = Vec::new();
        for &t in &o.threads {
            let json_path = o.out.join(format!("ours_h{h}_t{t}.json"));
            eprintln!("flexbody, {t} thread(s): {}", mesh.display());
            let st = Command::new(&exe)
                .args(["--single"])
                .arg(&mesh)
                .arg("--json")
                .arg(&json_path)
                .args(["--modes", &o.modes.to_string(), "--threads", &t.to_string()])
                .status()
                .map_err(|e| e.to_string())?;
            if !st.success() {
                return Err(format!("flexbody run failed on {}", mesh.display()));
            }
            ours.push((t, read_json(&json_path)?));
        }
        let peers = if o.skip_peers {
            None
        } else {
            let json_path = o.out.join(format!("peers_h{h}.json"));
            eprintln!("peers (scipy eigsh, NGSolve): {}", mesh.display());
            let st = Command::new(&o.python)
                .arg(root.join("benches/peers/eigen_peers.py"))
                .arg(&mesh)
                .args(["--modes", &o.modes.to_string(), "--threads", "1"])
                .args(["--timeout", &o.peer_timeout.to_string()])
                .args(["--skip-superlu-above", &o.skip_superlu_above.to_string()])
                .arg("--json")
                .arg(&json_path)
                .status()
                .map_err(|e| format!("{}: {e}", o.python.display()))?;
            if !st.success() {
                return Err(format!("eigen_peers.py failed on {}", mesh.display()));
            }
            Some(read_json(&json_path)?)
        };
        rows.push((h, ours, peers));
    }
    let table = render(&rows, o.modes);
    let md = o.out.join("bench-reduce.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    print!("{table}");
    eprintln!("table written to {}", md.display());
    Ok(())
}

fn f(v: &Value) -> Option<f64> {
    v.as_f64()
}

fn peer_time(p: &Value) -> (Option<f64>, String) {
    match p["status"].as_str() {
        Some("ok") => (
            f(&p["wall_s"]),
            format!("{:.2}", f(&p["wall_s"]).unwrap_or(f64::NAN)),
        ),
        Some("timeout") => (
            None,
            format!("timeout > {:.0}", f(&p["timeout_s"]).unwrap_or(0.0)),
        ),
        Some("skipped") => (None, "skipped".into()),
        Some(other) => (None, other.to_string()),
        None => (None, "–".into()),
    }
}

fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

type Row = (f64, Vec<(usize, Value)>, Option<Value>);

fn render(rows: &[Row], modes: usize) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Free-free eigenmodes of the tet10 steel block 1.0×0.1×0.1 m, {modes} elastic modes (+6 rigid).\n\
         flexbody: assembly, then shift-invert block Krylov–Schur on faer's supernodal Cholesky.\n\
         Peers (1 thread): NGSolve assembly (order 2); scipy `eigsh` shift-invert with SuperLU; `eigsh` with\n\
         NGSolve's sparse Cholesky of K−σM as OPinv (the best peer path). Times in seconds, wall clock.\n\n"
    ));
    s.push_str("| H [m] | DOFs | flexbody assembly (1 thr) | flexbody eigen 1 thr (factor) | flexbody eigen 2 thr | flexbody peak RSS 1 thr | NGSolve assembly | scipy eigsh SuperLU | eigsh + NGSolve Cholesky (factor) | peer peak RSS | speed-up vs best peer (1 thr) | max rel. freq. diff |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (h, ours, peers) in rows {
        let o1 = ours.iter().find(|(t, _)| *t == 1).map(|(_, v)| v);
        let o2 = ours.iter().find(|(t, _)| *t == 2).map(|(_, v)| v);
        let any = o1.or(o2).expect("at least one flexbody run");
        let dofs = any["dofs"].as_u64().unwrap_or(0);
        let eig = |o: Option<&Value>| o.and_then(|v| f(&v["eigen_s"]));
        let fact = |o: Option<&Value>| o.and_then(|v| f(&v["factor_s"]));
        let (ng_asm, superlu, chol, peer_rss, best, diff) = match peers {
            Some(p) => {
                let ng_asm = f(&p["phases"]["assemble_K_s"])
                    .zip(f(&p["phases"]["assemble_M_s"]))
                    .map(|(a, b)| a + b);
                let sl = &p["peers"]["scipy_eigsh_superlu"];
                let ch = &p["peers"]["scipy_eigsh_ngsolve_cholesky"];
                let (slt, sls) = peer_time(sl);
                let (cht, chs) = peer_time(ch);
                let best = [slt, cht]
                    .into_iter()
                    .flatten()
                    .fold(None, |acc: Option<f64>, x| {
                        Some(acc.map_or(x, |a| a.min(x)))
                    });
                let rss = [f(&sl["peak_rss_mb"]), f(&ch["peak_rss_mb"])]
                    .into_iter()
                    .flatten()
                    .fold(0.0, f64::max);
                let ours_f = floats(&any["freqs_hz"]);
                let peer_f = floats(&ch["freqs_hz"]);
                let diff = if peer_f.is_empty() {
                    None
                } else {
                    Some(max_rel_diff(&ours_f, &peer_f))
                };
                (
                    secs(ng_asm),
                    sls,
                    format!("{chs} ({})", secs(f(&ch["factor_s"]))),
                    format!("{rss:.0} MiB"),
                    best,
                    diff,
                )
            }
            None => ("–".into(), "–".into(), "–".into(), "–".into(), None, None),
        };
        let speedup = match (best, eig(o1)) {
            (Some(b), Some(e)) => format!("{:.1}×", b / e),
            _ => "–".into(),
        };
        s.push_str(&format!(
            "| {h} | {dofs} | {} | {} ({}) | {} | {} | {ng_asm} | {superlu} | {chol} | {peer_rss} | {speedup} | {} |\n",
            secs(o1.and_then(|v| f(&v["assembly_s"]))),
            secs(eig(o1)),
            secs(fact(o1)),
            secs(eig(o2)),
            o1.and_then(|v| f(&v["peak_rss_mb"])).map(|x| format!("{x:.0} MiB")).unwrap_or_else(|| "–".into()),
            diff.map(|d| format!("{d:.1e}")).unwrap_or_else(|| "–".into()),
        ));
    }
    s
}

/// One measured flexbody run in this process: read, assemble, eigen; JSON to `--json`.
fn single(s: Single) {
    let Single {
        mesh,
        out,
        modes,
        threads,
        factor,
    } = s;
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    let fail = |e: String| -> ! {
        eprintln!("bench-reduce --single: {e}");
        std::process::exit(1)
    };
    let t = Instant::now();
    let m = flexbody_io::msh::read_msh(&mesh).unwrap_or_else(|e| fail(e.to_string()));
    let read_s = t.elapsed().as_secs_f64();
    let steel =
        Materials::uniform(Material::preset("steel").unwrap_or_else(|e| fail(e.to_string())));
    let t = Instant::now();
    let cpu0 = cpu_seconds();
    let fe = assemble(&m, &steel).unwrap_or_else(|e| fail(e.to_string()));
    let assembly_s = t.elapsed().as_secs_f64();
    let cpu1 = cpu_seconds();
    let assembly_peak_rss_mb = peak_rss_mb();
    let opts = EigenOptions {
        n_modes: modes,
        threads,
        factor_precision: factor,
        ..EigenOptions::default()
    };
    let t = Instant::now();
    let ev = free_free_modes(&fe.stiffness, &fe.mass_scalar, &opts)
        .unwrap_or_else(|e| fail(e.to_string()));
    let eigen_s = t.elapsed().as_secs_f64();
    let cpu2 = cpu_seconds();
    let st = &ev.stats;
    let freqs: Vec<f64> = ev.frequencies_hz().into_iter().take(modes).collect();
    let v = json!({
        "mesh": mesh.display().to_string(), "dofs": 3 * m.node_count(), "threads": threads,
        "read_s": read_s, "assembly_s": assembly_s, "eigen_s": eigen_s,
        "factor_s": st.symbolic_seconds + st.numeric_seconds + st.assemble_shifted_seconds,
        "solve_s": st.solve_seconds, "orthogonalisation_s": st.orthogonalisation_seconds,
        "factor_nnz": st.factor_nnz, "restarts": st.restarts, "operator_columns": st.operator_columns,
        "stiffness_nnz": fe.stiffness.compute_nnz(),
        "max_residual": ev.residuals.iter().cloned().fold(0.0, f64::max),
        "freqs_hz": freqs,
        "peak_rss_mb": peak_rss_mb(),
        "assembly_peak_rss_mb": assembly_peak_rss_mb,
        "factor_bytes": st.factor_bytes, "refinement_solves": st.refinement_solves,
        "numeric_s": st.numeric_seconds, "symbolic_s": st.symbolic_seconds,
        "factor_precision": format!("{factor:?}"),
        "mass_s": st.mass_seconds, "finalise_s": st.finalise_seconds,
        "assembly_cpu_s": cpu1 - cpu0, "eigen_cpu_s": cpu2 - cpu1,
        "split_balance": st.split_balance, "widest_supernode": st.widest_supernode,
        "numeric_threads": st.numeric_threads,
    });
    std::fs::write(&out, serde_json::to_string_pretty(&v).unwrap_or_default())
        .unwrap_or_else(|e| fail(format!("{}: {e}", out.display())));
}

/// User + system CPU seconds of this process so far, all threads (`/proc/self/stat`, Linux);
/// NaN elsewhere.
fn cpu_seconds() -> f64 {
    let ticks = std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            // fields after the command name in parentheses: utime, stime are the 12th and 13th
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some(f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?)
        });
    // the kernel's USER_HZ is 100 on Linux
    ticks.map_or(f64::NAN, |t| t / 100.0)
}
