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
use flexbody_reduce::eigen::{free_free_modes, EigenOptions, EigenProgress, FactorPrecision};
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
    /// Threads of the peer run (NGSolve's task manager, BLAS).
    peer_threads: usize,
}

const USAGE: &str = "usage: bench-reduce [--out DIR] [--sizes H1,H2,..] [--modes N] [--threads 1,2] [--python PY]\n\
                     \x20                   [--peer-timeout S] [--skip-superlu-above NDOF] [--skip-peers] [--peer-threads N]\n\
                     \x20      bench-reduce --single MESH --json OUT [--modes N] [--threads T] [--factor double|single] [--block-size B]\n\
                     \x20      bench-reduce --dgemm-peak [--size N] [--repeat R]";

/// What the command line asks for: the table, or one measured run (`--single`, the child).
enum Mode {
    Table(Opts),
    Single(Single),
    DgemmPeak { size: usize, repeat: usize },
}

/// The options of one `--single` run.
struct Single {
    mesh: PathBuf,
    out: PathBuf,
    modes: usize,
    threads: usize,
    factor: FactorPrecision,
    /// Block size of the Krylov iteration (columns per operator application).
    block_size: usize,
}

fn main() {
    bench::main("bench-reduce", USAGE, parse, |mode| match mode {
        Mode::Table(o) => run(&o),
        Mode::Single(s) => {
            single(s);
            Ok(())
        }
        Mode::DgemmPeak { size, repeat } => {
            dgemm_peak(size, repeat);
            read_bandwidth(repeat);
            Ok(())
        }
    });
}

fn parse(args: &mut Args) -> Result<Mode, OptionError> {
    if args.take("--single") {
        return parse_single(args).map(Mode::Single);
    }
    if args.take("--dgemm-peak") {
        let (mut size, mut repeat) = (2048usize, 5usize);
        while let Some(a) = args.next_arg() {
            match a.as_str() {
                "--size" => size = args.parsed(&a)?,
                "--repeat" => repeat = args.parsed(&a)?,
                _ => return Err(OptionError::Unknown(a)),
            }
        }
        if size == 0 || repeat == 0 {
            return Err(OptionError::Invalid(
                "--dgemm-peak: --size and --repeat must be at least 1".into(),
            ));
        }
        return Ok(Mode::DgemmPeak { size, repeat });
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
        peer_threads: 1,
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
            "--peer-threads" => o.peer_threads = args.parsed(&a)?,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.peer_threads == 0 {
        return Err(OptionError::Invalid(
            "--peer-threads must be at least 1".into(),
        ));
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
    let mut block_size = EigenOptions::default().block_size;
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--json" => out = Some(PathBuf::from(args.value(&a)?)),
            "--modes" => modes = args.parsed(&a)?,
            "--threads" => threads = args.parsed(&a)?,
            "--block-size" => block_size = args.parsed(&a)?,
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
    if !(1..=64).contains(&block_size) {
        return Err(OptionError::Invalid(format!(
            "--block-size {block_size}: give a block size from 1 to 64 (default 4)"
        )));
    }
    Ok(Single {
        mesh,
        out,
        modes,
        threads,
        factor,
        block_size,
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
            eprintln!(
                "peers (scipy eigsh, NGSolve), {} thread(s): {}",
                o.peer_threads,
                mesh.display()
            );
            let st = Command::new(&o.python)
                .arg(root.join("benches/peers/eigen_peers.py"))
                .arg(&mesh)
                .args(["--modes", &o.modes.to_string()])
                .args(["--threads", &o.peer_threads.to_string()])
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
    let table = render(&rows, o.modes, o.peer_threads);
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

fn render(rows: &[Row], modes: usize, peer_threads: usize) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Free-free eigenmodes of the tet10 steel block 1.0×0.1×0.1 m, {modes} elastic modes (+6 rigid).\n\
         flexbody: assembly, then shift-invert block Krylov–Schur on faer's supernodal Cholesky.\n\
         Peers ({peer_threads} thread(s)): NGSolve assembly (order 2); scipy `eigsh` shift-invert with SuperLU; `eigsh` with\n\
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
        block_size,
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
    // the process's peak and current resident memory when each phase starts (the peak at the
    // start of a phase is the peak up to the end of the one before)
    // start, and the process's CPU time then (CPU per phase: differences; under load the
    // wall time is not the work)
    let memory = std::sync::Mutex::new(Vec::<(String, f64, f64, f64)>::new());
    let record = |p: EigenProgress| {
        let mut m = memory.lock().unwrap_or_else(|e| e.into_inner());
        let name = format!("{:?}", p.phase);
        if m.last().is_none_or(|(last, ..)| *last != name) {
            m.push((name, peak_rss_mb(), current_rss_mb(), cpu_seconds()));
        }
    };
    let opts = EigenOptions {
        n_modes: modes,
        threads,
        factor_precision: factor,
        block_size,
        progress: Some(&record),
        ..EigenOptions::default()
    };
    let t = Instant::now();
    let ev = free_free_modes(&fe.stiffness, &fe.mass_scalar, &opts)
        .unwrap_or_else(|e| fail(e.to_string()));
    let eigen_s = t.elapsed().as_secs_f64();
    let cpu2 = cpu_seconds();
    let st = &ev.stats;
    let mut memory = memory.into_inner().unwrap_or_else(|e| e.into_inner());
    memory.push(("End".into(), peak_rss_mb(), current_rss_mb(), cpu_seconds()));
    let phase_cpu = |from: &str, to: &str| {
        let at = |name: &str| memory.iter().find(|m| m.0 == name).map(|m| m.3);
        at(from).zip(at(to)).map(|(a, b)| b - a)
    };
    let numeric_cpu_s = phase_cpu("Factorising", "Iterating");
    let iterating_cpu_s = phase_cpu("Iterating", "Finalising");
    let finalising_cpu_s = phase_cpu("Finalising", "End");
    let ordering_cpu_s = phase_cpu("Ordering", "Factorising");
    let memory: Vec<Value> = memory
        .iter()
        .map(|(p, hwm, rss, cpu)| {
            json!({"phase_start": p, "peak_rss_mb": hwm, "rss_mb": rss, "cpu_s": cpu})
        })
        .collect();
    let freqs: Vec<f64> = ev.frequencies_hz().into_iter().take(modes).collect();
    let mut v = json!({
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
        "refinement_first_correction": st.refinement_first_correction,
        "refinement_first_correction_max": st.refinement_first_correction_max,
        "refinement_rate": st.refinement_rate, "shift": st.shift,
        "numeric_s": st.numeric_seconds, "symbolic_s": st.symbolic_seconds,
        "factor_precision": format!("{factor:?}"),
        "mass_s": st.mass_seconds, "finalise_s": st.finalise_seconds,
        "assembly_cpu_s": cpu1 - cpu0, "eigen_cpu_s": cpu2 - cpu1,
        "split_balance": st.split_balance, "widest_supernode": st.widest_supernode,
        "numeric_threads": st.numeric_threads,
        "ordering_s": st.ordering_seconds,
        "memory_by_phase": memory,
        "factor_flops": st.factor_flops,
        "factor_critical_flops": st.factor_critical_flops,
        "subtree_flops": st.subtree_flops,
        "numeric_gflops": st.factor_flops / st.numeric_seconds / 1e9,
        "numeric_cpu_s": numeric_cpu_s,
        "numeric_gflops_per_cpu_s": numeric_cpu_s.map(|c| st.factor_flops / c / 1e9),
    });
    // the CPU seconds of the phases around the factor and the solves' passes over L
    for (key, value) in [
        ("ordering_symbolic_cpu_s", json!(ordering_cpu_s)),
        ("iterating_cpu_s", json!(iterating_cpu_s)),
        ("finalising_cpu_s", json!(finalising_cpu_s)),
        ("block_size", json!(st.block_size)),
        ("passes_over_factor", json!(st.factor_passes)),
    ] {
        v[key] = value;
    }
    eprintln!(
        "numeric factor: {:.3e} flop in {:.2} s on {} thread(s): {:.1} GFlop/s",
        st.factor_flops,
        st.numeric_seconds,
        st.numeric_threads,
        st.factor_flops / st.numeric_seconds / 1e9
    );
    std::fs::write(&out, serde_json::to_string_pretty(&v).unwrap_or_default())
        .unwrap_or_else(|e| fail(format!("{}: {e}", out.display())));
}

/// Resident memory of this process now (MiB, `VmRSS` of `/proc/self/status`, Linux); NaN
/// elsewhere.
fn current_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let l = s.lines().find(|l| l.starts_with("VmRSS:"))?;
            l.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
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

/// The machine's read bandwidth: the sum of a 512 MiB vector of doubles on 1 and 2 threads
/// (halves on rayon's pool), best of `repeat`, printed in GB/s (the floor of a pass over L in the
/// triangular solves).
fn read_bandwidth(repeat: usize) {
    let v: Vec<f64> = (0..64usize << 20).map(|i| (i % 1000) as f64).collect();
    for threads in [1usize, 2] {
        let (mut best, mut best_cpu, mut sum) = (f64::INFINITY, f64::INFINITY, 0.0);
        for _ in 0..repeat {
            let (t, cpu) = (Instant::now(), cpu_seconds());
            sum = if threads == 1 {
                v.iter().sum::<f64>()
            } else {
                let (a, b) = v.split_at(v.len() / 2);
                let (x, y) = rayon::join(|| a.iter().sum::<f64>(), || b.iter().sum::<f64>());
                x + y
            };
            best = best.min(t.elapsed().as_secs_f64());
            best_cpu = best_cpu.min(cpu_seconds() - cpu);
        }
        let bytes = (8 * v.len()) as f64;
        println!(
            "read {:.0} MiB, {threads} thread(s): {:.1} GB/s wall (best of {repeat}: {:.4} s, {:.2} s CPU; sum {sum:.3e})",
            bytes / (1 << 20) as f64,
            bytes / best / 1e9,
            best,
            best_cpu
        );
    }
}

/// The machine's dense matrix-product rate: C ← C − A B with faer on `size × size` matrices and
/// with a rank-128 panel (`size × 128` times `128 × size`, the shape of the supernodal
/// updates), on 1 and 2 threads; best of `repeat`, printed in GFlop/s (2 m n k flop a product).
fn dgemm_peak(size: usize, repeat: usize) {
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build_global();
    for threads in [1usize, 2] {
        let par = if threads == 1 {
            Par::Seq
        } else {
            Par::rayon(threads)
        };
        for k in [size, 128.min(size)] {
            let a = Mat::<f64>::from_fn(size, k, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
            let b = Mat::<f64>::from_fn(k, size, |i, j| ((i * 5 + j * 3) % 11) as f64 - 5.0);
            let mut c = Mat::<f64>::zeros(size, size);
            let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
            for _ in 0..repeat {
                let (t, cpu) = (Instant::now(), cpu_seconds());
                matmul(c.as_mut(), Accum::Add, a.as_ref(), b.as_ref(), -1.0, par);
                best = best.min(t.elapsed().as_secs_f64());
                best_cpu = best_cpu.min(cpu_seconds() - cpu);
            }
            let flop = 2.0 * (size * size * k) as f64;
            println!(
                "dgemm {size}×{k}·{k}×{size}, {threads} thread(s): {:.1} GFlop/s wall, {:.1} GFlop/s per CPU second (best of {repeat}: {:.4} s wall, {:.2} s CPU; checksum {:.3e})",
                flop / best / 1e9,
                flop / best_cpu / 1e9,
                best,
                best_cpu,
                c[(size / 2, size / 3)]
            );
        }
    }
}
