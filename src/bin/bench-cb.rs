//! `bench-cb`: Craig–Bampton (Hurty) basis timings of flexbody against Exudyn's
//! `FEMinterface.ComputeHurtyCraigBamptonModes` on the same generated block meshes and the same
//! FE matrices, measured in one run; the frequencies of both bases, orthonormalised the same way,
//! are compared, so the benchmark doubles as a correctness check. Writes a Markdown table.
//!
//! ```text
//! cargo run --release --bin bench-cb -- --out bench-out [--sizes 0.048,0.0163] [--modes 16]
//!     [--kinds rbe2,rbe3] [--threads 1,2]
//! ```
//! Each measurement runs in its own process so that its peak memory is its own.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use flexbody::bench::{
    self, block_mesh, floats, peak_rss_mb, read_json, root, run_limited, secs, Args, OptionError,
};
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::interface::{interfaces_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::modes::craig_bampton::{craig_bampton, CbOptions};
use flexbody_reduce::reduced::{identity_defect, reduced_matrices};
use serde_json::{json, Value};

/// The two interfaces of the block (x = 0 and x = 1 faces); the first carries the body frame.
const INTERFACES: [&str; 2] = ["left", "right"];

struct Opts {
    out: PathBuf,
    sizes: Vec<f64>,
    modes: usize,
    threads: Vec<usize>,
    kinds: Vec<String>,
    python: PathBuf,
    peer_timeout: f64,
    skip_peers: bool,
}

const USAGE: &str = "usage: bench-cb [--out DIR] [--sizes H1,H2,..] [--modes N] [--threads 1,2] [--kinds rbe2,rbe3]\n\
                     \x20               [--python PY] [--peer-timeout S] [--skip-peers]\n\
                     \x20      bench-cb --single MESH --json OUT [--modes N] [--threads T] [--kind rbe2|rbe3]";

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
    kind_name: String,
    kind: InterfaceKind,
}

fn main() {
    bench::main("bench-cb", USAGE, parse, |mode| match mode {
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
        sizes: vec![0.048, 0.0163],
        modes: 16,
        threads: vec![1, 2],
        kinds: vec!["rbe2".into(), "rbe3".into()],
        python: bench::python(),
        peer_timeout: 1800.0,
        skip_peers: false,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--sizes" => o.sizes = args.list(&a)?,
            "--modes" => o.modes = args.parsed(&a)?,
            "--threads" => o.threads = args.list(&a)?,
            "--kinds" => {
                o.kinds = args.list(&a)?;
                if let Some(k) = o.kinds.iter().find(|k| kind(k).is_none()) {
                    return Err(OptionError::BadValue {
                        option: a,
                        value: k.clone(),
                    });
                }
            }
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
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
    let mut modes = 16usize;
    let mut threads = 1usize;
    let mut kind_name = "rbe2".to_string();
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--json" => out = Some(PathBuf::from(args.value(&a)?)),
            "--modes" => modes = args.parsed(&a)?,
            "--threads" => threads = args.parsed(&a)?,
            "--kind" => kind_name = args.value(&a)?,
            s if mesh.is_none() && !s.starts_with("--") => mesh = Some(PathBuf::from(s)),
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    let (Some(mesh), Some(out)) = (mesh, out) else {
        return Err(OptionError::Invalid(
            "--single needs MESH and --json OUT".into(),
        ));
    };
    let kind = kind(&kind_name).ok_or_else(|| OptionError::BadValue {
        option: "--kind".into(),
        value: kind_name.clone(),
    })?;
    Ok(Single {
        mesh,
        out,
        modes,
        threads,
        kind_name,
        kind,
    })
}

fn kind(name: &str) -> Option<InterfaceKind> {
    match name {
        "rbe2" => Some(InterfaceKind::Rbe2),
        "rbe3" => Some(InterfaceKind::Rbe3),
        _ => None,
    }
}

/// One table row: mesh size, interface kind, flexbody runs per thread count, the peer's record.
struct Row {
    h: f64,
    kind: String,
    ours: Vec<(usize, Value)>,
    peer: Option<Value>,
}

fn run(o: &Opts) -> Result<(), String> {
    let root = root();
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    for &h in &o.sizes {
        let mesh = block_mesh(&o.python, &o.out, h)?;
        for k in &o.kinds {
            let mut ours = Vec::new();
            for &t in &o.threads {
                let json_path = o.out.join(format!("cb_ours_h{h}_{k}_t{t}.json"));
                eprintln!("flexbody CB {k}, {t} thread(s): {}", mesh.display());
                let st = Command::new(&exe)
                    .arg("--single")
                    .arg(&mesh)
                    .arg("--json")
                    .arg(&json_path)
                    .args(["--modes", &o.modes.to_string(), "--threads", &t.to_string()])
                    .args(["--kind", k])
                    .status()
                    .map_err(|e| e.to_string())?;
                if !st.success() {
                    return Err(format!("flexbody CB run failed on {}", mesh.display()));
                }
                ours.push((t, read_json(&json_path)?));
            }
            let peer = if o.skip_peers {
                None
            } else {
                let json_path = o.out.join(format!("cb_peer_h{h}_{k}.json"));
                eprintln!("peer (Exudyn CB {k}): {}", mesh.display());
                let mut cmd = Command::new(&o.python);
                cmd.arg(root.join("benches/peers/cb_peers.py"))
                    .arg(&mesh)
                    .args([
                        "--kind",
                        k,
                        "--modes",
                        &o.modes.to_string(),
                        "--threads",
                        "1",
                    ])
                    .args(["--interfaces", &INTERFACES.join(",")])
                    .arg("--json")
                    .arg(&json_path);
                Some(run_limited(cmd, o.peer_timeout, &json_path)?)
            };
            rows.push(Row {
                h,
                kind: k.clone(),
                ours,
                peer,
            });
        }
    }
    let table = render(&rows, o.modes);
    let md = o.out.join("bench-cb.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    print!("{table}");
    eprintln!("table written to {}", md.display());
    Ok(())
}

fn mib(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.0} MiB"))
        .unwrap_or_else(|| "–".into())
}

/// max |a − b| / |b| over the common columns, and whether the column counts agree.
fn max_rel_diff(a: &[f64], b: &[f64]) -> (f64, bool) {
    let d = a
        .iter()
        .zip(b)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max);
    (d, a.len() == b.len())
}

fn render(rows: &[Row], modes: usize) -> String {
    let exudyn = rows
        .iter()
        .filter_map(|r| r.peer.as_ref()?["exudyn_version"].as_str())
        .next()
        .unwrap_or("?");
    let mut s = format!(
        "Craig–Bampton (Hurty) basis of the tet10 steel block 1.0×0.1×0.1 m with interfaces `left` (x = 0) and\n\
         `right` (x = 1), {modes} fixed-interface normal modes; interface 0's static modes left out (frame\n\
         attached to `left`), so 6 static + {modes} normal columns. Same FE matrices for both codes (flexbody's\n\
         assembly, exported for Exudyn). flexbody: `craig_bampton` (static modes, fixed-interface modes,\n\
         orthonormalisation by the small reduced eigenproblem) on the assembled matrices; assembly timed\n\
         separately. Exudyn {exudyn}: `FEMinterface.ComputeHurtyCraigBamptonModes` (scipy sparse path: SuperLU,\n\
         ARPACK), single-threaded (BLAS threads 1; SuperLU and ARPACK are sequential); its basis is then\n\
         orthonormalised the way flexbody does (time in its own column, not in the speed-up). RBE3: equal node\n\
         weights 1/n_B in both codes. Frequency difference: max over all columns of |f_flexbody − f_Exudyn| / f_Exudyn.\n\
         Peak RSS per process (Exudyn's includes the matrices it loads). Times in seconds, wall clock.\n\n"
    );
    s.push_str("| H [m] | DOFs | interfaces | flexbody assembly (1 thr) | flexbody CB 1 thr | flexbody CB 2 thr | flexbody peak RSS 1 / 2 thr | Exudyn CB (1 thr) | Exudyn orthonormalisation | Exudyn peak RSS | speed-up 1 thr | speed-up 2 thr | columns | max rel. freq. diff |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let by_t = |t: usize| r.ours.iter().find(|(n, _)| *n == t).map(|(_, v)| v);
        let (o1, o2) = (by_t(1), by_t(2));
        let Some(any) = o1.or(o2).or(r.ours.first().map(|(_, v)| v)) else {
            continue;
        };
        let cb = |o: Option<&Value>| o.and_then(|v| v["cb_s"].as_f64());
        let rss = |o: Option<&Value>| o.and_then(|v| v["peak_rss_mb"].as_f64());
        let ours_f = floats(&any["freqs_hz"]);
        let (peer_cb, peer_cell, ortho, peer_rss, diff, cols) = match &r.peer {
            Some(p) if p["status"].is_null() => {
                let t = p["exudyn_cb_s"].as_f64();
                let (d, same) = max_rel_diff(&ours_f, &floats(&p["freqs_hz"]));
                let cols = format!(
                    "{} / {}",
                    ours_f.len(),
                    p["freqs_hz"].as_array().map_or(0, Vec::len)
                );
                (
                    t,
                    secs(t),
                    secs(p["orthonormalise_s"].as_f64()),
                    mib(p["peak_rss_mb"].as_f64()),
                    if same {
                        format!("{d:.1e}")
                    } else {
                        format!("{d:.1e} (column counts differ)")
                    },
                    cols,
                )
            }
            Some(p) => {
                let cell = match p["status"].as_str() {
                    Some("timeout") => {
                        format!("timeout > {:.0}", p["timeout_s"].as_f64().unwrap_or(0.0))
                    }
                    Some(other) => other.to_string(),
                    None => "–".into(),
                };
                let c = format!("{} / –", ours_f.len());
                (None, cell, "–".into(), "–".into(), "–".into(), c)
            }
            None => (
                None,
                "–".into(),
                "–".into(),
                "–".into(),
                "–".into(),
                format!("{} / –", ours_f.len()),
            ),
        };
        let speedup = |o: Option<&Value>| match (peer_cb, cb(o)) {
            (Some(p), Some(c)) => format!("{:.1}×", p / c),
            _ => "–".into(),
        };
        s.push_str(&format!(
            "| {} | {} | {} ({}) | {} | {} | {} | {} / {} | {peer_cell} | {ortho} | {peer_rss} | {} | {} | {cols} | {diff} |\n",
            r.h,
            any["dofs"].as_u64().unwrap_or(0),
            INTERFACES.join(", "),
            r.kind,
            secs(o1.and_then(|v| v["assembly_s"].as_f64())),
            secs(cb(o1)),
            secs(cb(o2)),
            mib(rss(o1)),
            mib(rss(o2)),
            speedup(o1),
            speedup(o2),
        ));
    }
    s
}

/// One measured flexbody run in this process: read, assemble, interfaces, Craig–Bampton; JSON to
/// `--json`.
fn single(s: Single) {
    let Single {
        mesh,
        out,
        modes,
        threads,
        kind_name,
        kind: itf_kind,
    } = s;
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    let fail = |e: String| -> ! {
        eprintln!("bench-cb --single: {}: {e}", mesh.display());
        std::process::exit(1)
    };
    let t = Instant::now();
    let m = flexbody_io::msh::read_msh(&mesh).unwrap_or_else(|e| fail(e.to_string()));
    let read_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let specs: Vec<(String, InterfaceKind)> = INTERFACES
        .iter()
        .map(|n| (n.to_string(), itf_kind))
        .collect();
    let mut interfaces = interfaces_from_mesh(&m, &specs, WeightRule::default())
        .unwrap_or_else(|e| fail(e.to_string()));
    if itf_kind == InterfaceKind::Rbe3 {
        // Exudyn's RBE3 is compared with equal weights 1/n_B (RBE2 spans do not depend on weights)
        interfaces = interfaces
            .iter()
            .map(|i| Interface::equal_weights(&i.name, i.kind, i.nodes.clone(), &m.nodes))
            .collect();
    }
    let interfaces_s = t.elapsed().as_secs_f64();

    let steel =
        Materials::uniform(Material::preset("steel").unwrap_or_else(|e| fail(e.to_string())));
    let t = Instant::now();
    let fe = assemble(&m, &steel).unwrap_or_else(|e| fail(e.to_string()));
    let assembly_s = t.elapsed().as_secs_f64();

    let opts = CbOptions {
        threads,
        ..CbOptions::default()
    };
    let t = Instant::now();
    let cb = craig_bampton(&fe, &m.nodes, &interfaces, modes, &opts)
        .unwrap_or_else(|e| fail(e.to_string()));
    let cb_s = t.elapsed().as_secs_f64();

    // correctness evidence, not timed: max |ΨᵀM̄Ψ − I| and max |ΨᵀK̄Ψ − diag(λ)| / max λ
    let (m_red, k_red) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, cb.vectors.as_ref());
    let lam_max = cb.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let k_defect = (0..k_red.nrows())
        .flat_map(|i| (0..k_red.ncols()).map(move |j| (i, j)))
        .map(|(i, j)| {
            let d = if i == j { cb.eigenvalues[i] } else { 0.0 };
            (k_red[(i, j)] - d).abs()
        })
        .fold(0.0, f64::max)
        / lam_max;
    let v = json!({
        "mesh": mesh.display().to_string(), "dofs": 3 * m.node_count(), "threads": threads,
        "kind": kind_name, "interfaces": INTERFACES,
        "interface_nodes": interfaces.iter().map(|i| i.nodes.len()).collect::<Vec<_>>(),
        "n_normal": modes, "n_static": cb.n_static, "columns": cb.vectors.ncols(),
        "read_s": read_s, "interfaces_s": interfaces_s, "assembly_s": assembly_s, "cb_s": cb_s,
        "cond_before": cb.cond_before, "removed_dependent": cb.removed_dependent,
        "eigenvalues": cb.eigenvalues, "freqs_hz": cb.frequencies_hz(),
        "normal_eigenvalues": cb.normal_eigenvalues,
        "orthonormality_defect": identity_defect(m_red.as_ref()),
        "stiffness_diagonal_defect": k_defect,
        "stiffness_nnz": fe.stiffness.compute_nnz(),
        "peak_rss_mb": peak_rss_mb(),
    });
    std::fs::write(&out, serde_json::to_string_pretty(&v).unwrap_or_default())
        .unwrap_or_else(|e| fail(format!("{}: {e}", out.display())));
}
