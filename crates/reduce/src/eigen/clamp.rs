//! Clamping: removal of all three DOFs of fixed nodes, and padding of the vectors back to 3n rows.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, MatRef};

use super::EigenError;

/// Node-level restriction to the free nodes (all 3 DOFs of a fixed node are removed, so the
/// reduced mass keeps the form M_s,ff ⊗ I₃).
pub(crate) struct Reduction {
    /// new index of each old node, `usize::MAX` for fixed nodes.
    new_of_old: Vec<usize>,
    free: Vec<usize>,
}

impl Reduction {
    /// Restriction for `n` nodes with the given fixed nodes (duplicates allowed).
    pub(crate) fn new(n: usize, fixed_nodes: &[u32]) -> Result<Self, EigenError> {
        let mut fixed = vec![false; n];
        for &f in fixed_nodes {
            let f_us = f as usize;
            if f_us >= n {
                return Err(EigenError::FixedNode {
                    node: f,
                    n_nodes: n,
                });
            }
            fixed[f_us] = true;
        }
        let mut new_of_old = vec![usize::MAX; n];
        let mut free = Vec::with_capacity(n);
        for (a, &is_fixed) in fixed.iter().enumerate() {
            if !is_fixed {
                new_of_old[a] = free.len();
                free.push(a);
            }
        }
        if free.is_empty() {
            return Err(EigenError::Option(
                "every node is fixed: nothing left to vibrate".into(),
            ));
        }
        Ok(Self { new_of_old, free })
    }

    /// (K_ff, M_s,ff).
    pub(crate) fn reduce(
        &self,
        k: &SparseColMat<usize, f64>,
        m_s: &SparseColMat<usize, f64>,
    ) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let nf = self.free.len();
        let dof_new = |old: usize| {
            let a = self.new_of_old[old / 3];
            if a == usize::MAX {
                usize::MAX
            } else {
                3 * a + old % 3
            }
        };
        let kff = restrict(
            k,
            3 * nf,
            (0..3 * nf).map(|j| 3 * self.free[j / 3] + j % 3),
            dof_new,
        );
        let mff = restrict(m_s, nf, self.free.iter().copied(), |old| {
            self.new_of_old[old]
        });
        (kff, mff)
    }

    /// The rows of the free DOFs of full-length vectors (3n × m → 3n_f × m, free-node order):
    /// the inverse of [`Self::pad`] on vectors that are zero at the fixed DOFs.
    pub(crate) fn restrict_rows(&self, v: MatRef<'_, f64>) -> Mat<f64> {
        Mat::from_fn(3 * self.free.len(), v.ncols(), |r, j| {
            v[(3 * self.free[r / 3] + r % 3, j)]
        })
    }

    /// Pads reduced vectors (3n_f × m) with zero rows for the fixed DOFs (3n × m).
    pub(crate) fn pad(&self, v: MatRef<'_, f64>) -> Mat<f64> {
        let n = self.new_of_old.len();
        let mut out = Mat::zeros(3 * n, v.ncols());
        for j in 0..v.ncols() {
            for (new, &old) in self.free.iter().enumerate() {
                for c in 0..3 {
                    out[(3 * old + c, j)] = v[(3 * new + c, j)];
                }
            }
        }
        out
    }
}

fn restrict(
    a: &SparseColMat<usize, f64>,
    size: usize,
    old_cols: impl Iterator<Item = usize>,
    new_row: impl Fn(usize) -> usize,
) -> SparseColMat<usize, f64> {
    let a = a.as_ref();
    let mut col_ptr = vec![0usize];
    let mut row_idx = Vec::new();
    let mut val = Vec::new();
    let mut buf: Vec<(usize, f64)> = Vec::new();
    for old in old_cols {
        buf.clear();
        for (&r, &v) in a.row_idx_of_col_raw(old).iter().zip(a.val_of_col(old)) {
            let nr = new_row(r);
            if nr != usize::MAX {
                buf.push((nr, v));
            }
        }
        buf.sort_unstable_by_key(|e| e.0);
        for &(r, v) in &buf {
            row_idx.push(r);
            val.push(v);
        }
        col_ptr.push(row_idx.len());
    }
    let symbolic = SymbolicSparseColMat::new_checked(size, size, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, val)
}
