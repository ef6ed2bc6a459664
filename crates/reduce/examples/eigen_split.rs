//! Measurement tool for the eigensolver: reads a mesh, assembles (steel), runs `free_free_modes`
//! and prints the split of [`EigenStats`] (best of `--repeat` runs by total time).
//!
//! ```text
//! cargo run --release -p flexbody-reduce --example eigen_split -- MESH.msh
//!     [--modes 20] [--block 4] [--threads 1] [--repeat 3] [--ordering auto|node-amd|dof-amd|nd|mlnd]
//!     [--export-graph FILE]     write the node graph (one line per node: neighbours, 0-based)
//!     [--deflate-rigid]         use free_free_modes_with_nodes (rigid motions locked from the start)
//!     [--perm FILE]             symbolic + numeric factor of K̄ + αM̄ with this node order
//!                               (one node index per line, the k-th line = node eliminated k-th)
//! ```
//!
//! `--perm` is for comparing an external ordering (e.g. METIS via `scripts/metis_order.py`) with
//! ours: it prints the factor nnz and the numeric factorisation time with faer directly.

use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
};
use faer::sparse::SparseColMat;
use faer::{Par, Side};
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::eigen::{
    free_free_modes, free_free_modes_with_nodes, EigenOptions, EigenStats, Ordering,
};
use flexbody_reduce::material::{Material, Materials};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Node adjacency lists (no self loops) from the pattern of K̄ (3n × 3n).
fn node_graph(k: &SparseColMat<usize, f64>) -> Vec<Vec<usize>> {
    let k = k.as_ref();
    let n = k.ncols() / 3;
    let mut adj = vec![Vec::new(); n];
    for (a, list) in adj.iter_mut().enumerate() {
        for c in 0..3 {
            list.extend(
                k.row_idx_of_col(3 * a + c)
                    .map(|r| r / 3)
                    .filter(|&b| b != a),
            );
        }
        list.sort_unstable();
        list.dedup();
    }
    adj
}

/// Lower triangle of K̄ + αM̄ (M̄ = M_s ⊗ I₃).
fn shifted_lower(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    alpha: f64,
) -> SparseColMat<usize, f64> {
    let (k, m) = (k.as_ref(), m.as_ref());
    let nd = k.ncols();
    let mut trip = Vec::new();
    for j in 0..nd {
        for (r, &v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            if r >= j {
                trip.push(faer::sparse::Triplet::new(r, j, v));
            }
        }
        for (b, &v) in m.row_idx_of_col(j / 3).zip(m.val_of_col(j / 3)) {
            let r = 3 * b + j % 3;
            if r >= j {
                trip.push(faer::sparse::Triplet::new(r, j, alpha * v));
            }
        }
    }
    SparseColMat::try_new_from_triplets(nd, nd, &trip).expect("valid triplets")
}

/// Factor nnz and numeric time of K̄ + αM̄ with the node order `node_order`.
fn factor_with_order(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    node_order: &[usize],
    alpha: f64,
) -> Res<(usize, f64, f64)> {
    let n = node_order.len();
    let mut fwd = vec![0usize; 3 * n];
    let mut inv = vec![0usize; 3 * n];
    for (i, &node) in node_order.iter().enumerate() {
        for c in 0..3 {
            fwd[3 * i + c] = 3 * node + c;
            inv[3 * node + c] = 3 * i + c;
        }
    }
    let a = shifted_lower(k, m, alpha);
    let t = Instant::now();
    let perm = faer::perm::PermRef::new_checked(&fwd, &inv, 3 * n);
    let sym = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Custom(perm),
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let t_sym = t.elapsed().as_secs_f64();
    let mut vals = vec![0.0; sym.len_val()];
    let par = Par::Seq;
    let req = sym.factorize_numeric_llt_scratch::<f64>(par, Default::default());
    let mut mem = MemBuffer::new(req);
    let t = Instant::now();
    sym.factorize_numeric_llt(
        &mut vals,
        a.as_ref(),
        Side::Lower,
        LltRegularization::default(),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|e| format!("{e:?}"))?;
    let t_num = t.elapsed().as_secs_f64();
    for b in [1usize, 2, 4, 8, 16, 32] {
        let mut rhs = faer::Mat::from_fn(3 * n, b, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
        let req = sym.solve_in_place_scratch::<f64>(b, Par::Seq);
        let mut mem = MemBuffer::new(req);
        let t = Instant::now();
        let reps = 3;
        for _ in 0..reps {
            faer::sparse::linalg::cholesky::LltRef::new(&sym, &vals).solve_in_place_with_conj(
                faer::Conj::No,
                rhs.as_mut(),
                Par::Seq,
                MemStack::new(&mut mem),
            );
        }
        let dt = t.elapsed().as_secs_f64() / reps as f64;
        println!(
            "  solve b = {b:2}: {:.1} ms per block, {:.2} ms per column",
            1e3 * dt,
            1e3 * dt / b as f64
        );
    }
    Ok((sym.len_val(), t_sym, t_num))
}

fn print_stats(label: &str, s: &EigenStats, max_res: f64, f_last: f64) {
    println!(
        "{label}: dofs {} nnz(L) {} | shifted {:.3} symb {:.3} num {:.3} solve {:.3} mass {:.3} orth {:.3} fin {:.3} | total {:.3} s | cols {} restarts {} b {} | max res {:.2e} f_last {:.6} Hz",
        s.dofs,
        s.factor_nnz,
        s.assemble_shifted_seconds,
        s.symbolic_seconds,
        s.numeric_seconds,
        s.solve_seconds,
        s.mass_seconds,
        s.orthogonalisation_seconds,
        s.finalise_seconds,
        s.total_seconds,
        s.operator_columns,
        s.restarts,
        s.block_size,
        max_res,
        f_last
    );
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut mesh = None;
    let (mut modes, mut block, mut threads, mut repeat) = (20usize, 4usize, 1usize, 3usize);
    let mut ordering = Ordering::Auto;
    let (mut export, mut perm) = (None, None);
    let mut deflate = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || it.next().cloned().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--modes" => modes = val()?.parse()?,
            "--block" => block = val()?.parse()?,
            "--threads" => threads = val()?.parse()?,
            "--repeat" => repeat = val()?.parse()?,
            "--ordering" => {
                ordering = match val()?.as_str() {
                    "auto" => Ordering::Auto,
                    "node-amd" => Ordering::NodeAmd,
                    "dof-amd" => Ordering::DofAmd,
                    "nd" => Ordering::NestedDissection,
                    "mlnd" => Ordering::MultilevelDissection,
                    o => return Err(format!("unknown ordering {o}").into()),
                }
            }
            "--export-graph" => export = Some(val()?),
            "--perm" => perm = Some(val()?),
            "--deflate-rigid" => deflate = true,
            s if mesh.is_none() && !s.starts_with("--") => mesh = Some(s.to_string()),
            s => return Err(format!("unknown argument {s}").into()),
        }
    }
    let mesh = mesh.ok_or("usage: eigen_split MESH.msh [options]")?;
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()?;
    let m = flexbody_io::msh::read_msh(Path::new(&mesh))?;
    let fe = assemble(&m, &Materials::uniform(Material::preset("steel")?))?;
    if let Some(path) = export {
        let adj = node_graph(&fe.stiffness);
        let mut w = BufWriter::new(std::fs::File::create(&path)?);
        for list in &adj {
            let s: Vec<String> = list.iter().map(|b| b.to_string()).collect();
            writeln!(w, "{}", s.join(" "))?;
        }
        w.flush()?;
        eprintln!("wrote the node graph ({} nodes) to {path}", adj.len());
        return Ok(());
    }
    if let Some(path) = perm {
        let text = std::fs::read_to_string(&path)?;
        let order: Vec<usize> = text
            .split_whitespace()
            .map(|s| s.parse())
            .collect::<Result<_, _>>()?;
        if order.len() != m.nodes.len() {
            return Err(format!(
                "{path}: {} entries for {} nodes",
                order.len(),
                m.nodes.len()
            )
            .into());
        }
        let opts = EigenOptions::default();
        // the same α as free_free_modes' automatic shift
        let probe = free_free_modes(
            &fe.stiffness,
            &fe.mass_scalar,
            &EigenOptions { n_modes: 1, ..opts },
        )?;
        let alpha = -probe.stats.shift;
        for r in 0..repeat {
            let (nnz, ts, tn) = factor_with_order(&fe.stiffness, &fe.mass_scalar, &order, alpha)?;
            println!("perm {path} run {r}: nnz(L) {nnz} symbolic {ts:.3} s numeric {tn:.3} s");
        }
        return Ok(());
    }
    let opts = EigenOptions {
        n_modes: modes,
        block_size: block,
        threads,
        ordering,
        ..EigenOptions::default()
    };
    let mut best: Option<EigenStats> = None;
    for r in 0..repeat {
        let ev = if deflate {
            free_free_modes_with_nodes(&fe.stiffness, &fe.mass_scalar, &m.nodes, &opts)?
        } else {
            free_free_modes(&fe.stiffness, &fe.mass_scalar, &opts)?
        };
        let max_res = ev.residuals.iter().cloned().fold(0.0, f64::max);
        let f = ev.frequencies_hz();
        print_stats(&format!("run {r}"), &ev.stats, max_res, f[modes - 1]);
        if best
            .as_ref()
            .is_none_or(|b| ev.stats.total_seconds < b.total_seconds)
        {
            best = Some(ev.stats.clone());
        }
        if r == 0 {
            let fs: Vec<String> = f.iter().map(|x| format!("{x:.4}")).collect();
            println!("freqs: {}", fs.join(" "));
        }
    }
    if let Some(b) = best {
        print_stats("best", &b, f64::NAN, f64::NAN);
    }
    Ok(())
}
