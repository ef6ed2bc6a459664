//! Nodal stress recovery (`/stress_recovery`, docs/theory.md §13.7) on the static solution of
//! a clamped steel block (1 × 0.1 × 0.1 m, E = 2.1e11 Pa, ν = 0.3) under a tip load P = 1000 N
//! in −y, spread equally over the corner nodes of the `right` face; every DOF of `left` fixed.
//! The static solution is solved here on the body file's K̄ (dense Cholesky on the free DOFs),
//! and σ_nodal = S u with S read from the body file.
//!
//! - Euler–Bernoulli: σxx on the top surface (y = 0.1) at mid-span (x = 0.5) is
//!   M·c/I = P·0.5·0.05 / (0.1·0.1³/12) = 3.0e6 Pa (Saint-Venant: exact in elasticity away
//!   from the ends); the mean over the top nodes of that section is within the stated
//!   discretisation error (measured 1.3e-4 and 4.8e-4, asserted below 1e-3 and 2e-3) for hex20 (`block_hex20.msh`, 40 elements) and tet10
//!   (`block_coarse_tet10_gmsh_41_ascii.msh`, 434 elements);
//! - NGSolve (`tests/reference/stress_ngsolve.py`, through `FLEXBODY_PYTHON`): the same static
//!   problem on the same tet10 mesh, its own assembly, solve and nodal averaging; the nodal
//!   stresses agree to 1e-6 of the peak (measured 1.7e-11; displacements 1.1e-11).

use std::path::{Path, PathBuf};

use faer::linalg::solvers::Solve;
use faer::Mat;
use flexbody_io::body::{BodyMesh, BodyReader, Csr};
use flexbody_io::mesh::ElementKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

const LOAD: f64 = 1000.0;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `dir/block.h5` from `mesh`: the full-order matrices and the recovery operators only.
fn body(dir: &Path, mesh: &str) -> PathBuf {
    let out = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes").join(mesh),
        &out,
        1,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.basis = BasisChoice::Free;
    req.uses = vec![FormulationKind::FfrfFull];
    req.stress_modes = true;
    reduce(&req, &Silent).expect("reduce");
    out
}

/// y = A x for CSR A.
fn csr_times(a: &Csr, x: &[f64]) -> Vec<f64> {
    (0..a.nrows)
        .map(|r| {
            (a.indptr[r]..a.indptr[r + 1])
                .map(|k| a.data[k] * x[a.indices[k]])
                .sum()
        })
        .collect()
}

/// Corner nodes of the volume elements (the first 4 of a tet, 8 of a hex).
fn corners(mesh: &BodyMesh) -> Vec<bool> {
    let mut out = vec![false; mesh.node_count()];
    for (kind, conn) in &mesh.elements {
        let (k, c) = match kind {
            ElementKind::Tet10 | ElementKind::Tet4 => (kind.node_count(), 4),
            ElementKind::Hex20 | ElementKind::Hex8 => (kind.node_count(), 8),
            other => panic!("unexpected element kind {other:?}"),
        };
        for e in conn.chunks(k) {
            for &i in &e[..c] {
                out[i as usize] = true;
            }
        }
    }
    out
}

/// The static solution u (3n, m) and the nodal stress S u (6n, Pa) of the clamped block.
fn static_stress(file: &Path) -> (BodyMesh, Vec<f64>, Vec<f64>) {
    let r = BodyReader::open(file).unwrap();
    let mesh = r.mesh().unwrap();
    let k = r.fe().unwrap().expect("/fe").stiffness;
    let rec = r.stress_recovery().unwrap().expect("/stress_recovery");
    let n = mesh.node_count();
    let mut fixed = vec![false; 3 * n];
    for &i in &mesh.node_sets["left"] {
        for d in 0..3 {
            fixed[3 * i as usize + d] = true;
        }
    }
    let corner = corners(&mesh);
    let loaded: Vec<usize> = mesh.node_sets["right"]
        .iter()
        .map(|&i| i as usize)
        .filter(|&i| corner[i])
        .collect();
    let free: Vec<usize> = (0..3 * n).filter(|&d| !fixed[d]).collect();
    let mut index = vec![usize::MAX; 3 * n];
    for (p, &d) in free.iter().enumerate() {
        index[d] = p;
    }
    let nf = free.len();
    let mut kff = Mat::<f64>::zeros(nf, nf);
    for (p, &row) in free.iter().enumerate() {
        for e in k.indptr[row]..k.indptr[row + 1] {
            let c = index[k.indices[e]];
            if c != usize::MAX {
                kff[(p, c)] = k.data[e];
            }
        }
    }
    let mut f = Mat::<f64>::zeros(nf, 1);
    for &i in &loaded {
        f[(index[3 * i + 1], 0)] -= LOAD / loaded.len() as f64;
    }
    let llt = kff
        .llt(faer::Side::Lower)
        .expect("K_ff is positive definite");
    let x = llt.solve(&f);
    let mut u = vec![0.0; 3 * n];
    for (p, &d) in free.iter().enumerate() {
        u[d] = x[(p, 0)];
    }
    let sigma = csr_times(&rec.stress, &u);
    (mesh, u, sigma)
}

/// Mean σxx over the nodes of the top surface at mid-span, Pa.
fn mid_span_top(mesh: &BodyMesh, sigma: &[f64]) -> f64 {
    let picked: Vec<usize> = (0..mesh.node_count())
        .filter(|&i| {
            let x = mesh.nodes[i];
            (x[0] - 0.5).abs() < 1e-9 && (x[1] - 0.1).abs() < 1e-9
        })
        .collect();
    assert!(picked.len() >= 3, "{} top nodes at mid-span", picked.len());
    picked.iter().map(|&i| sigma[6 * i]).sum::<f64>() / picked.len() as f64
}

/// M·c/I at mid-span on the top surface, Pa.
fn euler_bernoulli() -> f64 {
    let (b, h) = (0.1f64, 0.1f64);
    LOAD * 0.5 * (h / 2.0) / (b * h.powi(3) / 12.0)
}

#[test]
fn hex20_mid_span_bending_stress_matches_euler_bernoulli() {
    let dir = tempfile::tempdir().unwrap();
    let (mesh, _, sigma) = static_stress(&body(dir.path(), "block_hex20.msh"));
    let got = mid_span_top(&mesh, &sigma);
    let rel = (got - euler_bernoulli()).abs() / euler_bernoulli();
    eprintln!(
        "hex20: sigma_xx top mid-span {got:.6e} Pa, M c / I {:.6e} Pa, rel {rel:.3e}",
        euler_bernoulli()
    );
    // discretisation error of 40 hex20 (two through the height) with nodal averaging: measured
    // 1.3e-4
    assert!(
        rel < 1e-3,
        "hex20: {got:.6e} Pa against {:.6e} Pa ({rel:.3e})",
        euler_bernoulli()
    );
}

#[test]
fn tet10_mid_span_bending_stress_matches_euler_bernoulli_and_ngsolve() {
    let dir = tempfile::tempdir().unwrap();
    let mesh_name = "block_coarse_tet10_gmsh_41_ascii.msh";
    let (mesh, u, sigma) = static_stress(&body(dir.path(), mesh_name));
    let got = mid_span_top(&mesh, &sigma);
    let rel = (got - euler_bernoulli()).abs() / euler_bernoulli();
    eprintln!(
        "tet10: sigma_xx top mid-span {got:.6e} Pa, M c / I {:.6e} Pa, rel {rel:.3e}",
        euler_bernoulli()
    );
    // discretisation error of 434 tet10 (about two through the height) with nodal averaging:
    // measured 4.8e-4
    assert!(
        rel < 2e-3,
        "tet10: {got:.6e} Pa against {:.6e} Pa ({rel:.3e})",
        euler_bernoulli()
    );

    let py = std::env::var_os("FLEXBODY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let json = dir.path().join("ngsolve.json");
    let status = std::process::Command::new(&py)
        .arg(root().join("tests/reference/stress_ngsolve.py"))
        .arg(root().join("data/meshes").join(mesh_name))
        .args(["--load", &LOAD.to_string(), "-o"])
        .arg(&json)
        .status()
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e}; set FLEXBODY_PYTHON to a python with ngsolve",
                py.display()
            )
        });
    assert!(status.success(), "stress_ngsolve.py failed");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let tags: Vec<i64> = serde_json::from_value(v["node_tags"].clone()).unwrap();
    let ng_sigma: Vec<[f64; 6]> = serde_json::from_value(v["stress_pa"].clone()).unwrap();
    let ng_u: Vec<[f64; 3]> = serde_json::from_value(v["displacement_m"].clone()).unwrap();
    let row: std::collections::HashMap<i64, usize> = mesh
        .node_tags
        .iter()
        .enumerate()
        .map(|(i, &t)| (t, i))
        .collect();
    let peak = ng_sigma
        .iter()
        .flatten()
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let upeak = ng_u.iter().flatten().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut ds, mut du) = (0.0f64, 0.0f64);
    for (k, t) in tags.iter().enumerate() {
        let i = row[t];
        for c in 0..6 {
            ds = ds.max((sigma[6 * i + c] - ng_sigma[k][c]).abs());
        }
        for d in 0..3 {
            du = du.max((u[3 * i + d] - ng_u[k][d]).abs());
        }
    }
    eprintln!("tet10 against NGSolve: max |du| / peak {:.3e}, max |dsigma| / peak {:.3e} (peak {peak:.4e} Pa)", du / upeak, ds / peak);
    assert_eq!(tags.len(), mesh.node_count());
    assert!(
        du < 1e-8 * upeak,
        "displacements differ by {du:.3e} m (peak {upeak:.3e} m)"
    );
    assert!(
        ds < 1e-6 * peak,
        "stresses differ by {ds:.3e} Pa (peak {peak:.3e} Pa)"
    );
}
