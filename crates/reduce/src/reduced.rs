//! Reduced matrices Ψᵀ M̄ Ψ and Ψᵀ K̄ Ψ of a mode basis, computed from the sparse FE matrices.

use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, MatRef, Par};

/// M̄ X for M̄ = M_s ⊗ I₃ applied through the scalar mass matrix `m_s` (n×n, kg) to the three
/// interleaved components of `x` (3n×k). Result 3n×k.
pub fn apply_mass(m_s: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let n = m_s.nrows();
    assert_eq!(
        x.nrows(),
        3 * n,
        "apply_mass: x must have 3n rows (interleaved DOFs)"
    );
    let k = x.ncols();
    // Gather component c of every column into an n×(3k) matrix, multiply once, scatter back.
    let mut comp = Mat::<f64>::zeros(n, 3 * k);
    for j in 0..k {
        for c in 0..3 {
            for i in 0..n {
                comp[(i, 3 * j + c)] = x[(3 * i + c, j)];
            }
        }
    }
    let mut prod = Mat::<f64>::zeros(n, 3 * k);
    sparse_dense_matmul(
        prod.as_mut(),
        Accum::Replace,
        m_s.as_ref(),
        comp.as_ref(),
        1.0,
        Par::Seq,
    );
    let mut out = Mat::<f64>::zeros(3 * n, k);
    for j in 0..k {
        for c in 0..3 {
            for i in 0..n {
                out[(3 * i + c, j)] = prod[(i, 3 * j + c)];
            }
        }
    }
    out
}

/// K̄ X for the sparse stiffness `k` (3n×3n, N/m) and a dense `x` (3n×m).
pub fn apply_stiffness(k: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    assert_eq!(k.ncols(), x.nrows(), "apply_stiffness: shape mismatch");
    let mut out = Mat::<f64>::zeros(k.nrows(), x.ncols());
    sparse_dense_matmul(out.as_mut(), Accum::Replace, k.as_ref(), x, 1.0, Par::Seq);
    out
}

/// Ψᵀ M̄ Ψ (dimensionless for mass-normalised modes) and Ψᵀ K̄ Ψ (rad²/s²), both m×m and
/// symmetrised (½(A + Aᵀ)).
pub fn reduced_matrices(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    psi: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>) {
    let mass = symmetrise(psi.transpose() * apply_mass(m_s, psi));
    let stiffness = symmetrise(psi.transpose() * apply_stiffness(k, psi));
    (mass, stiffness)
}

fn symmetrise(a: Mat<f64>) -> Mat<f64> {
    let m = a.nrows();
    Mat::from_fn(m, m, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// Largest absolute entry of A − I (A square): the orthonormality defect of a mass-normalised basis.
pub fn identity_defect(a: MatRef<'_, f64>) -> f64 {
    let mut worst = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((a[(i, j)] - target).abs());
        }
    }
    worst
}
