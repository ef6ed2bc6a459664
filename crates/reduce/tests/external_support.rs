//! Test-only helpers for the external_* tests: mesh loading with steel, bitwise matrix
//! comparison and a dense reference eigensolver. Included with `#[path]`.
#![allow(dead_code)]

use std::path::PathBuf;

use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::sparse::SparseColMat;
use faer::{Mat, Par, Side};
use flexbody_io::mesh::Mesh;
use flexbody_io::msh::read_msh;
use flexbody_reduce::assembly::{assemble, FeMatrices};
use flexbody_reduce::material::{Material, Materials};

/// Reads `data/meshes/<name>` and assembles it with steel.
pub fn load(name: &str) -> (Mesh, FeMatrices) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    let mesh = read_msh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let steel = Material::preset("steel").expect("steel preset");
    let fe = assemble(&mesh, &Materials::uniform(steel)).expect("assembly");
    (mesh, fe)
}

/// Number of stored entries whose position or bit pattern differs (plus a pattern-size mismatch).
pub fn bit_differences(a: &SparseColMat<usize, f64>, b: &SparseColMat<usize, f64>) -> usize {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()), "shapes");
    let (sa, sb) = (a.symbolic(), b.symbolic());
    if sa.col_ptr() != sb.col_ptr() {
        return usize::MAX;
    }
    sa.row_idx()
        .iter()
        .zip(sb.row_idx())
        .zip(a.val().iter().zip(b.val()))
        .filter(|((ra, rb), (va, vb))| ra != rb || va.to_bits() != vb.to_bits())
        .count()
}

/// Dense M̄ = M_s ⊗ I₃.
pub fn dense_mass_bar(m_s: &SparseColMat<usize, f64>) -> Mat<f64> {
    let ms = m_s.as_ref().to_dense();
    let n = ms.nrows();
    Mat::from_fn(3 * n, 3 * n, |i, j| {
        if i % 3 == j % 3 {
            ms[(i / 3, j / 3)]
        } else {
            0.0
        }
    })
}

/// All eigenvalues of K x = λ M x (dense; Cholesky transform and faer's symmetric EVD), ascending.
pub fn dense_eigenvalues(k: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    let n = k.nrows();
    let l = m.llt(Side::Lower).expect("M SPD").L().to_owned();
    let mut x = k.clone();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let mut v = c.self_adjoint_eigenvalues(Side::Lower).expect("eig");
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

/// max_i |a_i − b_i| / max(|b_i|) over paired entries.
pub fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(1e-300))
        .fold(0.0, f64::max)
}
