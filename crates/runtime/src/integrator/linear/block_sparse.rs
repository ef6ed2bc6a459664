//! The block-sparse solve of a system of small (dense) bodies: the whole saddle-point iteration
//! matrix `[S J̃ᵀ; J̃ 0]` (bodies as dense diagonal blocks of S, loads coupling the blocks of the
//! bodies they connect, joints as the constraint rows J̃ that couple their two bodies) assembled
//! as one sparse matrix and factorised by faer's sparse LU with partial pivoting and a
//! fill-reducing column order (COLAMD) — the same machinery as the sparse block of full-order
//! bodies (`../sparse_factor.rs`), with its symbolic analysis reused while the pattern recurs.
//!
//! Why this and not the dense LU (`../dense_lu.rs`): the dense factor and its inverse cost
//! O(n³) per refresh and O(n²) per Newton iteration for n = Σ (bodies' coordinates + rows); the
//! body graph of a chain or a loop is a path or a cycle, whose elimination in a fill-reducing
//! order keeps the factor O(N) blocks for N bodies (docs/theory.md §16.8). The zero block of the
//! multipliers needs pivoting, which the LU has (an LDLᵀ without pivoting, or a Cholesky, does
//! not apply: the matrix is indefinite). The rows are the scaled index-3 rows of
//! docs/theory.md §16.3, O(1) against the mass blocks, so partial pivoting picks them only where
//! the elimination needs them.

use faer::sparse::{SparseColMat, Triplet};
use faer::MatMut;
use nalgebra::DVector;

use super::super::sparse_factor::SparseFactor;
use super::bordered::push_constraints;
use super::plan::SparseCache;
use super::Factor;
use crate::system::{ConstraintSet, System};

/// The factorised saddle-point matrix of a block-sparse system.
pub(crate) struct BlockSparse {
    lu: SparseFactor,
    /// Unknowns (coordinates and multipliers).
    dim: usize,
}

impl BlockSparse {
    /// Solves in place; false if the solution is not finite (a singular matrix).
    pub(super) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        debug_assert_eq!(x.len(), self.dim);
        let n = x.len();
        self.lu
            .solve_in_place(MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, 1));
        x.iter().all(|v| v.is_finite())
    }
}

impl SparseCache {
    /// Factorises `[c_m M + c_d C + c_k K, J̃ᵀ; J̃, 0]` of a system of dense bodies at (t, q, q̇)
    /// as one sparse matrix (bodies' blocks, load couplings, the constraint rows `c`) by sparse
    /// LU; `None` if it is singular. `extra` holds further entries (row, column, value) of the
    /// whole matrix, added to the assembled ones (the rate term of the velocity-level body rows,
    /// docs/theory.md §16.7, so that this matrix is the dense path's).
    #[allow(clippy::too_many_arguments)] // the Newton state of one factorisation, passed as is
    pub(crate) fn factor_block_sparse(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
        extra: &[(usize, usize, f64)],
    ) -> Option<Factor> {
        let n = system.n_coordinates();
        let dim = n + c.residual.len();
        self.triplets.clear();
        system.iteration_triplets(t, q, v, coeffs, &mut self.triplets);
        push_constraints(&mut self.triplets, c, n);
        let tr = &self.triplets;
        let entries: Vec<Triplet<usize, usize, f64>> = (0..tr.len())
            .map(|e| Triplet::new(tr.rows[e], tr.cols[e], tr.vals[e]))
            .chain(extra.iter().map(|&(r, col, val)| Triplet::new(r, col, val)))
            .collect();
        let mat = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &entries).ok()?;
        let lu = self.symbolic.factor_lu(&mat)?;
        Some(Factor::BlockSparse(Box::new(BlockSparse { lu, dim })))
    }
}
