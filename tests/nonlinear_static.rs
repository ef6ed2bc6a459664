//! Static checks of the geometrically nonlinear formulation (`nonlinear`, docs/theory.md §10.2)
//! on the bundled tet4 block (1 × 0.1 × 0.1 m steel, 1074 nodes), clamped at the face `left`
//! (every DOF of its nodes), a dead load P in −y spread equally over the nodes of `right`.
//! The static equilibrium f_int(u) = f_ext is solved here by Newton's method with the body's own
//! internal force (`Formulation::forces`) and tangent (`SparseBody::iteration_matrix` with
//! c_k = 1), in load increments, to an update below 1e-11 of the displacement.
//!
//! - **Large deflection against NGSolve** (`tests/reference/svk_cantilever_ngsolve.py` through
//!   `FLEXBODY_PYTHON`): NGSolve's own SVK hyperelastic energy, linearisation and Newton on the
//!   same mesh (tet4: F is constant per element, so the quadrature cannot differ), P = 5 MN,
//!   tip deflection 0.566 m on the 1 m block. Nodal displacements agree to 1e-6 of the largest
//!   (measured 7.9e-16).
//! - **Small loads reduce to linear FEM to O(P²)**: against u_lin = K̄⁻¹ f (K̄ from `/fe`), the
//!   difference |u − u_lin| is second order in P: doubling P multiplies it by 4.0 (measured
//!   4.002, order 2.0007, at P = 10 and 20 kN: max |u − u_lin| = 1.54e-6 and 6.17e-6 m, i.e.
//!   9.6e-4 and 1.9e-3 of max |u_lin|, first order in the deflection ratio |u|/L).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use flexbody_io::body::BodyReader;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::{AcfBody, Formulation, InitialState};
use flexbody_runtime::load_full::{load_nonlinear_body, FullRequest};
use nalgebra::Vector3;

const MESH: &str = "block_tet4.msh";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `dir/block.h5` made `--for nonlinear` from the tet4 block.
fn body_file(dir: &Path) -> PathBuf {
    let out = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes").join(MESH),
        &out,
        1,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.uses = vec![FormulationKind::Nonlinear];
    reduce(&req, &Silent).expect("reduce");
    out
}

/// The clamped block: free DOF numbering and the unit load (total 1 N in −y over `right`).
struct Problem {
    free: Vec<Option<usize>>,
    n_free: usize,
    unit_load: Vec<f64>,
    tags: Vec<i64>,
}

fn problem(file: &Path) -> Problem {
    let mesh = BodyReader::open(file).unwrap().mesh().unwrap();
    let left = &mesh.node_sets["left"];
    let right = &mesh.node_sets["right"];
    let n = mesh.node_count();
    let mut free = vec![None; 3 * n];
    let mut n_free = 0;
    for i in (0..n).filter(|i| left.binary_search(&(*i as u32)).is_err()) {
        for c in 0..3 {
            free[3 * i + c] = Some(n_free);
            n_free += 1;
        }
    }
    let mut unit_load = vec![0.0; 3 * n];
    for &i in right {
        unit_load[3 * i as usize + 1] = -1.0 / right.len() as f64;
    }
    Problem {
        free,
        n_free,
        unit_load,
        tags: mesh.node_tags,
    }
}

fn factor(p: &Problem, entries: impl Iterator<Item = (usize, usize, f64)>) -> Llt<usize, f64> {
    let t: Vec<Triplet<usize, usize, f64>> = entries
        .filter_map(|(r, c, v)| Some(Triplet::new(p.free[r]?, p.free[c]?, v)))
        .collect();
    let a = SparseColMat::try_new_from_triplets(p.n_free, p.n_free, &t).unwrap();
    let sym = SymbolicLlt::try_new(a.symbolic(), Side::Lower).unwrap();
    Llt::try_new_with_symbolic(sym, a.as_ref(), Side::Lower).expect("positive definite")
}

fn solve(p: &Problem, f: &Llt<usize, f64>, rhs: &[f64]) -> Vec<f64> {
    let mut b = Mat::<f64>::zeros(p.n_free, 1);
    for (k, slot) in p.free.iter().enumerate() {
        if let Some(j) = slot {
            b[(*j, 0)] = rhs[k];
        }
    }
    f.solve_in_place_with_conj(faer::Conj::No, b.as_mut());
    p.free
        .iter()
        .map(|s| s.map_or(0.0, |j| b[(j, 0)]))
        .collect()
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |s, v| s.max(v.abs()))
}

/// Static equilibrium of the nonlinear body under P · unit_load, in `steps` increments.
fn nonlinear_static(body: &AcfBody, p: &Problem, load: f64, steps: usize) -> Vec<f64> {
    let n = body.n_coordinates();
    let sparse = body.sparse().expect("nonlinear is sparse");
    let zero = vec![0.0; n];
    let mut q = zero.clone();
    let mut f = vec![0.0; n];
    for s in 1..=steps {
        let lambda = load * s as f64 / steps as f64;
        let mut converged = false;
        for _ in 0..20 {
            // residual of f_ext − f_int; `forces` is −f_int without gravity
            body.forces(&q, &zero, &Vector3::zeros(), &mut f);
            let r: Vec<f64> = f
                .iter()
                .zip(&p.unit_load)
                .map(|(fi, l)| fi + lambda * l)
                .collect();
            let mut t = flexbody_runtime::formulation::Triplets::new();
            sparse.iteration_matrix(&q, &zero, [0.0, 0.0, 1.0], 0, &mut t);
            let k = factor(p, (0..t.len()).map(|i| (t.rows[i], t.cols[i], t.vals[i])));
            let du = solve(p, &k, &r);
            for (qi, d) in q.iter_mut().zip(&du) {
                *qi += d;
            }
            // 1e-11 of the displacement: far below the O(P²) differences measured (≥ 1e-2 of
            // |u| at the smallest load), above the round-off floor of the solve (≈ cond · ε)
            if max_abs(&du) <= 1e-11 * max_abs(&q) {
                converged = true;
                break;
            }
        }
        assert!(converged, "Newton did not converge in load step {s}");
    }
    q
}

fn nonlinear_body(file: &Path) -> AcfBody {
    let req = FullRequest {
        initial: InitialState::default(),
        damping: None,
    };
    load_nonlinear_body(file, "block", &req).expect("nonlinear body")
}

#[test]
fn large_deflection_matches_ngsolve_svk_on_the_same_mesh() {
    const LOAD: f64 = 5.0e6;
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path());
    let p = problem(&file);
    let body = nonlinear_body(&file);
    let u = nonlinear_static(&body, &p, LOAD, 5);

    let py = std::env::var_os("FLEXBODY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let json = dir.path().join("ngsolve.json");
    let status = std::process::Command::new(&py)
        .arg(root().join("tests/reference/svk_cantilever_ngsolve.py"))
        .arg(root().join("data/meshes").join(MESH))
        .args(["--load", &LOAD.to_string(), "--steps", "5", "-o"])
        .arg(&json)
        .status()
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e}; set FLEXBODY_PYTHON to a python with ngsolve",
                py.display()
            )
        });
    assert!(status.success(), "svk_cantilever_ngsolve.py failed");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let tags: Vec<i64> = serde_json::from_value(v["node_tags"].clone()).unwrap();
    let ng_u: Vec<[f64; 3]> = serde_json::from_value(v["displacement_m"].clone()).unwrap();
    let row: HashMap<i64, usize> = p.tags.iter().enumerate().map(|(i, t)| (*t, i)).collect();
    assert_eq!(tags.len(), p.tags.len(), "NGSolve has every node");
    let mut worst = 0.0f64;
    let mut peak = 0.0f64;
    for (t, un) in tags.iter().zip(&ng_u) {
        let i = row[t];
        for c in 0..3 {
            worst = worst.max((u[3 * i + c] - un[c]).abs());
            peak = peak.max(un[c].abs());
        }
    }
    let tip = max_abs(&u);
    println!(
        "P = {LOAD:e} N: max |u| = {tip:.6} m (NGSolve {peak:.6} m), max |u − u_NGSolve| / max |u| = {:.2e}",
        worst / peak
    );
    assert!(peak > 0.3, "a large deflection: {peak}");
    assert!(worst < 1e-6 * peak, "{:e}", worst / peak);
}

#[test]
fn small_loads_reduce_to_linear_fem_to_second_order() {
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path());
    let p = problem(&file);
    let body = nonlinear_body(&file);
    let kbar = BodyReader::open(&file)
        .unwrap()
        .fe()
        .unwrap()
        .expect("/fe")
        .stiffness;
    let k_lin = factor(
        &p,
        (0..kbar.nrows).flat_map(|r| {
            let kbar = &kbar;
            (kbar.indptr[r]..kbar.indptr[r + 1]).map(move |k| (r, kbar.indices[k], kbar.data[k]))
        }),
    );
    let mut diffs = Vec::new();
    for load in [1.0e4, 2.0e4] {
        let u = nonlinear_static(&body, &p, load, 1);
        let f: Vec<f64> = p.unit_load.iter().map(|l| load * l).collect();
        let u_lin = solve(&p, &k_lin, &f);
        let d: Vec<f64> = u.iter().zip(&u_lin).map(|(a, b)| a - b).collect();
        let rel = max_abs(&d) / max_abs(&u_lin);
        println!(
            "P = {load:e} N: max |u_lin| = {:.3e} m, max |u − u_lin| = {:.3e} m ({rel:.2e} relative)",
            max_abs(&u_lin),
            max_abs(&d)
        );
        // first order in the deflection ratio |u|/L (1.6e-3 and 3.2e-3 here)
        assert!(rel < 5e-3, "small load, small difference: {rel:e}");
        diffs.push(max_abs(&d));
    }
    let order = (diffs[1] / diffs[0]).log2();
    println!(
        "difference ×{:.4} for the doubled load: order {order:.4}",
        diffs[1] / diffs[0]
    );
    assert!((order - 2.0).abs() < 0.01, "order {order}");
}
