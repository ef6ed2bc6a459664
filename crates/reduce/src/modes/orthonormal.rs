//! Orthonormalisation of a combined mode basis by the small eigenproblem (docs/theory.md §13.6,
//! §18.1): remove numerically dependent directions on the normalised Gram, then solve
//! `(ΨᵀK̄Ψ) V = (ΨᵀM̄Ψ) V Λ`, so that `ΨV` is M̄-orthonormal and K̄-diagonal and every column has
//! a frequency. Shared by the Craig–Bampton and the static-mode bases.

use faer::{Mat, MatRef};

use crate::assembly::FeMatrices;
use crate::reduced::reduced_matrices;

use super::symmetric_eigen;

/// Result of [`orthonormalise`].
#[derive(Debug, Clone)]
pub struct Orthonormalisation {
    /// Coefficients V (m0 × r): ΨV is M̄-orthonormal and K̄-diagonal.
    pub coefficients: Mat<f64>,
    /// λ = ω² (rad²/s²) per column of ΨV, ascending.
    pub eigenvalues: Vec<f64>,
    /// Diagonal of ΨᵀM̄Ψ of the input columns (kg × [Ψ]²).
    pub gram_diag: Vec<f64>,
    /// Condition number of the normalised Gram `D ΨᵀM̄Ψ D`, `D = diag(G)^{-1/2}` (∞ if singular).
    pub cond_before: f64,
    /// Directions dropped as numerically dependent.
    pub removed: usize,
}

/// A basis column with zero mass norm (an all-zero mode); the index of the column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZeroColumn(pub usize);

/// Orthonormalises `psi` (3n × m0): eigen-decompose the normalised Gram, drop directions with
/// eigenvalue ≤ `dependence_tol`·max, then solve `(ΨᵀK̄Ψ)V = (ΨᵀM̄Ψ)VΛ` on the rest.
pub fn orthonormalise(
    fe: &FeMatrices,
    psi: MatRef<'_, f64>,
    dependence_tol: f64,
) -> Result<Orthonormalisation, ZeroColumn> {
    let (g, kr) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, psi);
    orthonormalise_gram(&g, &kr, dependence_tol)
}

/// [`orthonormalise`] from the reduced matrices of the input columns: `g = ΨᵀM̄Ψ` and
/// `kr = ΨᵀK̄Ψ` (m0 × m0, symmetric), for a caller that has formed `K̄Ψ` and `M̄Ψ` anyway.
pub fn orthonormalise_gram(
    g: &Mat<f64>,
    kr: &Mat<f64>,
    dependence_tol: f64,
) -> Result<Orthonormalisation, ZeroColumn> {
    let m0 = g.nrows();
    let gram_diag: Vec<f64> = (0..m0).map(|i| g[(i, i)]).collect();
    if let Some(i) = gram_diag.iter().position(|&d| d.is_nan() || d <= 0.0) {
        return Err(ZeroColumn(i));
    }
    let d: Vec<f64> = gram_diag.iter().map(|x| 1.0 / x.sqrt()).collect();
    let gn = Mat::from_fn(m0, m0, |i, j| d[i] * g[(i, j)] * d[j]);
    let (sig, q) = symmetric_eigen(&gn);
    let smax = sig.last().copied().unwrap_or(0.0);
    let smin = sig.first().copied().unwrap_or(0.0);
    let cond_before = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let keep: Vec<usize> = (0..m0)
        .filter(|&k| sig[k] > dependence_tol * smax)
        .collect();
    // B = D Q_k Σ_k^{-1/2}: Ψ B is M̄-orthonormal (up to round-off).
    let b = Mat::from_fn(m0, keep.len(), |i, c| {
        d[i] * q[(i, keep[c])] / sig[keep[c]].sqrt()
    });
    let kt = b.transpose() * kr * &b;
    let (eigenvalues, w) = symmetric_eigen(&kt);
    Ok(Orthonormalisation {
        coefficients: &b * &w,
        eigenvalues,
        gram_diag,
        cond_before,
        removed: m0 - keep.len(),
    })
}

/// M̄-norm shares of the original columns in every combination column of the coefficients `v`
/// (m0 × r): entry (k, j) = `(v_kj)² G_kk / Σ_l (v_lj)² G_ll` (each column sums to 1; a share,
/// not an exact decomposition, since the original columns are not M̄-orthogonal;
/// docs/theory.md §13.6).
pub fn participation(v: &Mat<f64>, gram_diag: &[f64]) -> Mat<f64> {
    let mut p = Mat::from_fn(v.nrows(), v.ncols(), |k, j| {
        v[(k, j)] * v[(k, j)] * gram_diag[k]
    });
    for j in 0..p.ncols() {
        let total: f64 = (0..p.nrows()).map(|k| p[(k, j)]).sum();
        if total > 0.0 {
            for k in 0..p.nrows() {
                p[(k, j)] /= total;
            }
        }
    }
    p
}

/// Index and M̄-norm share (0..1] of the dominant original column of combination column `j`
/// of the coefficients `v`, given the input columns' squared M̄-norms `gram_diag`.
pub fn dominant(v: &Mat<f64>, gram_diag: &[f64], j: usize) -> (usize, f64) {
    let parts: Vec<f64> = (0..v.nrows())
        .map(|k| v[(k, j)] * v[(k, j)] * gram_diag[k])
        .collect();
    let total: f64 = parts.iter().sum();
    let (k, best) = parts.iter().enumerate().fold(
        (0, -1.0),
        |acc, (k, &p)| if p > acc.1 { (k, p) } else { acc },
    );
    (k, if total > 0.0 { best / total } else { 0.0 })
}
