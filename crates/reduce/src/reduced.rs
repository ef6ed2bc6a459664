//! Reduced matrices Ψᵀ M̄ Ψ and Ψᵀ K̄ Ψ of a mode basis, computed from the sparse FE matrices.

use faer::linalg::matmul::matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, MatRef, Par};

/// M̄ X for M̄ = M_s ⊗ I₃ applied through the scalar mass matrix `m_s` (n×n, kg) to the three
/// interleaved components of `x` (3n×k). Result 3n×k.
///
/// One pass over M_s for all k columns: the rows of X are packed node by node (3k contiguous
/// values per node) and each stored entry of M_s adds its multiple of one packed row
/// ([`packed_product`]).
pub fn apply_mass(m_s: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let n = m_s.nrows();
    assert_eq!(
        x.nrows(),
        3 * n,
        "apply_mass: x must have 3n rows (interleaved DOFs)"
    );
    // node i's packed row is x[3i..3i+3, :] row by row: the row-major layout of x itself
    let k = x.ncols();
    let width = 3 * k;
    let mut packed = vec![0.0; n * width];
    for j in 0..k {
        for (r, &v) in x.col(j).iter().enumerate() {
            packed[(r / 3) * width + (r % 3) * k + j] = v;
        }
    }
    let prod = packed_product(m_s, &packed, width);
    Mat::from_fn(3 * n, k, |r, j| prod[(r / 3) * width + (r % 3) * k + j])
}

/// K̄ X for the sparse stiffness `k` (3n×3n, N/m) and a dense `x` (3n×m).
///
/// One pass over K̄ for all m columns (rows of X packed, [`packed_product`]) instead of one per
/// column (measured in BENCHMARKS.md, issue 25, "Craig–Bampton with one factor").
pub fn apply_stiffness(k: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    assert_eq!(k.ncols(), x.nrows(), "apply_stiffness: shape mismatch");
    let m = x.ncols();
    let mut packed = vec![0.0; x.nrows() * m];
    for j in 0..m {
        for (r, &v) in x.col(j).iter().enumerate() {
            packed[r * m + j] = v;
        }
    }
    let prod = packed_product(k, &packed, m);
    Mat::from_fn(k.nrows(), m, |r, j| prod[r * m + j])
}

/// A X for a sparse A (CSC) and X stored row-major (`width` values per row), result row-major:
/// every stored entry A_rc adds A_rc · X[c, :] to row r, column after column of A, so A is read
/// once and each output entry is summed in the order of a column-by-column product.
fn packed_product(a: &SparseColMat<usize, f64>, x: &[f64], width: usize) -> Vec<f64> {
    let a = a.as_ref();
    let mut y = vec![0.0; a.nrows() * width];
    if width == 0 {
        return y;
    }
    for c in 0..a.ncols() {
        let xc = &x[c * width..(c + 1) * width];
        for (&r, &v) in a.row_idx_of_col_raw(c).iter().zip(a.val_of_col(c)) {
            let yr = &mut y[r * width..(r + 1) * width];
            for (yv, &xv) in yr.iter_mut().zip(xc) {
                *yv += v * xv;
            }
        }
    }
    y
}

/// Aᵀ B for two tall matrices (N × p, N × q), sequentially: faer's threads made such thin
/// products slower (see [`crate::eigen`]'s Rayleigh–Ritz clean-up).
pub fn tall_gram(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.ncols(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a.transpose(), b, 1.0, Par::Seq);
    c
}

/// A B for a tall A (N × p) and a small B (p × q), sequentially (see [`tall_gram`]).
pub fn tall_times_small(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, Par::Seq);
    c
}

/// Ψᵀ M̄ Ψ (dimensionless for mass-normalised modes) and Ψᵀ K̄ Ψ (rad²/s²), both m×m and
/// symmetrised (½(A + Aᵀ)).
pub fn reduced_matrices(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    psi: MatRef<'_, f64>,
) -> (Mat<f64>, Mat<f64>) {
    let mass = symmetrise(tall_gram(psi, apply_mass(m_s, psi).as_ref()));
    let stiffness = symmetrise(tall_gram(psi, apply_stiffness(k, psi).as_ref()));
    (mass, stiffness)
}

/// ½(A + Aᵀ) of a square A.
pub fn symmetrise(a: Mat<f64>) -> Mat<f64> {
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
