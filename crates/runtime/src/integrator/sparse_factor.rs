//! Factorisation of the sparse block A of the bordered solve: faer's supernodal Cholesky (AMD
//! ordering) when A is symmetric positive definite, as it is for `acf`, `linear` and every body
//! without gyroscopic coupling in A (`c_m M + c_d (αM + βK) + c_k K`), and faer's sparse LU
//! otherwise (`ffrf-full`'s nodal block carries the non-symmetric gyroscopic terms).
//!
//! Cholesky stores one triangle and needs no pivoting: at 60k DOF its factor is ≈ 10× cheaper
//! to compute than the LU of the same matrix and its solves read half the entries. The symbolic
//! analyses are kept per sparsity pattern and reused while the pattern recurs.

use super::amg::AmgCg;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::SparseColMat;
use faer::{MatMut, Side};

/// A factorised square sparse matrix.
pub(crate) enum SparseFactor {
    /// Supernodal Cholesky L Lᵀ of a symmetric positive definite matrix.
    Cholesky(Llt<usize, f64>),
    /// LU with partial pivoting.
    Lu(Box<Lu<usize, f64>>),
    /// Not a factor: AMG-preconditioned conjugate gradients ([`super::LinearSolver::Iterative`]).
    Iterative(Box<AmgCg>),
}

impl SparseFactor {
    /// Solves `A x = b` in place for every column of `b`.
    pub(crate) fn solve_in_place(&self, b: MatMut<'_, f64>) {
        match self {
            SparseFactor::Cholesky(f) => f.solve_in_place_with_conj(faer::Conj::No, b),
            SparseFactor::Lu(f) => f.solve_in_place_with_conj(faer::Conj::No, b),
            SparseFactor::Iterative(f) => f.solve_in_place(b),
        }
    }

    /// True for the Cholesky variant.
    #[cfg(test)]
    pub(crate) fn is_cholesky(&self) -> bool {
        matches!(self, SparseFactor::Cholesky(_))
    }
}

/// Symbolic analyses of the patterns seen so far (at most [`PATTERNS_KEPT`]).
#[derive(Default)]
pub(crate) struct SymbolicCache {
    entries: Vec<Entry>,
}

/// One pattern and its analyses.
struct Entry {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    cholesky: Option<SymbolicLlt<usize>>,
    lu: Option<SymbolicLu<usize>>,
}

/// Distinct patterns whose analyses are kept (the rotated S₀ and the plain block A).
const PATTERNS_KEPT: usize = 2;

/// Relative asymmetry up to which A counts as symmetric (round-off of the assembly).
const SYMMETRY_TOL: f64 = 1e-13;

impl SymbolicCache {
    /// Factorises `mat`: Cholesky if it is symmetric and the factorisation succeeds (positive
    /// definite), LU otherwise; `None` if both fail (singular).
    pub(crate) fn factor(&mut self, mat: &SparseColMat<usize, f64>) -> Option<SparseFactor> {
        let e = self.entry(mat);
        if is_symmetric(mat) {
            if e.cholesky.is_none() {
                e.cholesky = SymbolicLlt::try_new(mat.symbolic(), Side::Lower).ok();
            }
            if let Some(sym) = e.cholesky.clone() {
                if let Ok(f) = Llt::try_new_with_symbolic(sym, mat.as_ref(), Side::Lower) {
                    return Some(SparseFactor::Cholesky(f));
                }
            }
        }
        if e.lu.is_none() {
            e.lu = SymbolicLu::try_new(mat.symbolic()).ok();
        }
        let sym = e.lu.clone()?;
        Lu::try_new_with_symbolic(sym, mat.as_ref())
            .ok()
            .map(|f| SparseFactor::Lu(Box::new(f)))
    }

    /// Factorises `mat` by sparse LU with partial pivoting (no Cholesky attempt: for matrices
    /// known to be indefinite, such as the saddle-point matrix of `linear/block_sparse.rs`);
    /// `None` if it is singular.
    pub(crate) fn factor_lu(&mut self, mat: &SparseColMat<usize, f64>) -> Option<SparseFactor> {
        let e = self.entry(mat);
        if e.lu.is_none() {
            e.lu = SymbolicLu::try_new(mat.symbolic()).ok();
        }
        let sym = e.lu.clone()?;
        Lu::try_new_with_symbolic(sym, mat.as_ref())
            .ok()
            .map(|f| SparseFactor::Lu(Box::new(f)))
    }

    /// The entry of `mat`'s pattern, created (and the oldest dropped) if it is new.
    fn entry(&mut self, mat: &SparseColMat<usize, f64>) -> &mut Entry {
        let (cp, ri) = (mat.symbolic().col_ptr(), mat.symbolic().row_idx());
        let found = self
            .entries
            .iter()
            .position(|e| e.col_ptr.as_slice() == cp && e.row_idx.as_slice() == ri);
        let i = match found {
            Some(i) => i,
            None => {
                if self.entries.len() >= PATTERNS_KEPT {
                    self.entries.remove(0);
                }
                self.entries.push(Entry {
                    col_ptr: cp.to_vec(),
                    row_idx: ri.to_vec(),
                    cholesky: None,
                    lu: None,
                });
                self.entries.len() - 1
            }
        };
        &mut self.entries[i]
    }
}

/// True if `mat` equals its transpose up to [`SYMMETRY_TOL`] of its largest entry (same
/// pattern and values). O(nnz).
pub(crate) fn is_symmetric(mat: &SparseColMat<usize, f64>) -> bool {
    if mat.nrows() != mat.ncols() {
        return false;
    }
    let Ok(t) = mat.as_ref().transpose().to_col_major() else {
        return false;
    };
    let (a, b) = (mat.symbolic(), t.symbolic());
    if a.col_ptr() != b.col_ptr() || a.row_idx() != b.row_idx() {
        return false;
    }
    let (va, vb) = (mat.val(), t.val());
    let scale = va.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    va.iter()
        .zip(vb)
        .all(|(x, y)| (x - y).abs() <= SYMMETRY_TOL * scale)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;
    use faer::Mat;

    /// A 1D Laplacian plus `shift` on the diagonal, with `skew` added antisymmetrically
    /// to the first off-diagonal pair.
    fn tridiagonal(n: usize, shift: f64, skew: f64) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.0 + shift));
            if i + 1 < n {
                let s = if i == 0 { skew } else { 0.0 };
                t.push(Triplet::new(i, i + 1, -1.0 + s));
                t.push(Triplet::new(i + 1, i, -1.0 - s));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    fn residual(a: &SparseColMat<usize, f64>, f: &SparseFactor) -> f64 {
        let n = a.nrows();
        let b = Mat::<f64>::from_fn(n, 2, |i, j| (i as f64 + 1.0).sin() + j as f64);
        let mut x = b.clone();
        f.solve_in_place(x.as_mut());
        let r = a * &x - &b;
        r.norm_max()
    }

    #[test]
    fn symmetric_positive_definite_uses_cholesky_and_solves() {
        let a = tridiagonal(50, 0.1, 0.0);
        let mut cache = SymbolicCache::default();
        let f = cache.factor(&a).unwrap();
        assert!(f.is_cholesky());
        assert!(residual(&a, &f) < 1e-12);
        // the analysis is reused for the same pattern with other values
        let b = tridiagonal(50, 0.5, 0.0);
        let g = cache.factor(&b).unwrap();
        assert!(g.is_cholesky());
        assert!(residual(&b, &g) < 1e-12);
        assert_eq!(cache.entries.len(), 1);
    }

    #[test]
    fn unsymmetric_or_indefinite_falls_back_to_lu() {
        let a = tridiagonal(40, 0.1, 0.3);
        assert!(!is_symmetric(&a));
        let mut cache = SymbolicCache::default();
        let f = cache.factor(&a).unwrap();
        assert!(!f.is_cholesky());
        assert!(residual(&a, &f) < 1e-12);
        // symmetric but indefinite (shift −3 puts eigenvalues below zero): Cholesky fails, LU works
        let b = tridiagonal(40, -3.0, 0.0);
        assert!(is_symmetric(&b));
        let g = cache.factor(&b).unwrap();
        assert!(!g.is_cholesky());
        assert!(residual(&b, &g) < 1e-10);
    }
}
