//! The linear systems of the integrators, `[S J̃ᵀ; J̃ 0] [x; λ̃] = r` with
//! `S = c_m M + c_d C + c_k K`: dense LU for systems of small bodies; for systems with a sparsely
//! stored body a **bordered** solve that never densifies:
//!
//! ```text
//! [A  B] [x_A]   [r_A]      A: the coordinates whose columns are sparse (sparse LU, faer),
//! [C  D] [x_B] = [r_B]      border: the dense coordinate columns (the rigid-frame coordinates
//!                           of `ffrf-full`: M_tf, M_rf) and every constraint row / multiplier,
//! ```
//!
//! solved by the Schur complement `Σ = D − C A⁻¹ B` (k × k dense, k = border size, a few tens):
//! `y = A⁻¹ r_A`, `x_B = Σ⁻¹ (r_B − C y)`, `x_A = y − (A⁻¹ B) x_B`. A is a principal block of
//! `M + γ'h C + β'h² K` (positive definite mass), so it is regular without the saddle-point rows,
//! and its factor has the fill of the sparse FE matrices alone: dense rows and columns would fill
//! the whole factor (measured: 9 s per Newton iteration at 19770 DOF before this split). A is
//! factorised by supernodal Cholesky where it is symmetric (`sparse_factor.rs`), by LU otherwise;
//! the symbolic analysis is reused while its pattern recurs.
//!
//! By concern: the plan (which unknowns go to the block, and how the block is solved, derived
//! from the bodies' capabilities as the system describes them: `plan.rs`), the bordered solve
//! (`bordered.rs`), the rotated block `R S₀ Rᵀ` with its kept factorisations of S₀
//! (`rotated.rs`) and its state-dependent rest E solved by iterating with S₀'s factor
//! (`corrected.rs`); the dense LU is `../dense_lu.rs`.

mod banded;
mod block_sparse;
mod body_axes;
mod body_blocks;
mod bordered;
mod corrected;
mod plan;
mod rotated;
#[cfg(test)]
mod tests;

use nalgebra::{DMatrix, DVector};

use super::dense_lu::DenseLu;
use crate::system::ConstraintSet;
use block_sparse::BlockSparse;
pub(crate) use body_axes::BodyAxes;
use body_blocks::BodyBlocks;
use bordered::Bordered;
pub use plan::BLOCK_SPARSE_MIN;
pub(crate) use plan::{body_blocks_first, system_solve, SolvePath, SparseCache};

/// A factorised iteration matrix.
pub(crate) enum Factor {
    /// Dense LU with partial pivoting.
    Dense(DenseLu),
    /// Dense LU kept in the body axes of the floating frames at its factorisation
    /// (docs/theory.md §16.7): solved at a later state through the frames' rotations.
    DenseBodyAxes(DenseLu, BodyAxes),
    /// Bordered sparse solve.
    Sparse(Box<Bordered>),
    /// Sparse LU of the whole saddle-point matrix of a system of many small bodies
    /// (`block_sparse.rs`).
    BlockSparse(Box<BlockSparse>),
    /// Body blocks eliminated first, then the joint-row Schur complement (`body_blocks.rs`).
    BodyBlocks(Box<BodyBlocks>),
}

impl Factor {
    /// The first column of a dense matrix with an infinite or NaN entry.
    pub(crate) fn non_finite_column(&self) -> Option<usize> {
        match self {
            Factor::Dense(lu) | Factor::DenseBodyAxes(lu, _) => lu.non_finite_column(),
            Factor::Sparse(_) | Factor::BlockSparse(_) | Factor::BodyBlocks(_) => None,
        }
    }

    /// True if refreshing costs only the border and the rotations (the sparse block is a
    /// cached, rotated S₀): cheap enough to refresh at every step.
    pub(crate) fn refreshes_cheaply(&self) -> bool {
        matches!(self, Factor::Sparse(b) if b.cheap)
    }

    /// Solves in place; false if the matrix was singular. A matrix kept in body axes is solved
    /// at the state of its factorisation (use [`Factor::solve_at`] at a later state).
    pub(crate) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        match self {
            Factor::Dense(lu) | Factor::DenseBodyAxes(lu, _) => lu.solve_mut(x.as_mut_slice()),
            Factor::Sparse(b) => b.solve_mut(x),
            Factor::BlockSparse(b) => b.solve_mut(x),
            Factor::BodyBlocks(b) => b.solve_mut(x),
        }
    }

    /// Solves in place at the state q: a matrix kept in body axes is first moved to the
    /// frames' current rotation, `S⁻¹ r ≈ P S_k⁻¹ Pᵀ r` (docs/theory.md §16.7); others as
    /// [`Factor::solve_mut`].
    pub(crate) fn solve_at(&self, q: &[f64], x: &mut DVector<f64>) -> bool {
        match self {
            Factor::DenseBodyAxes(lu, axes) => {
                axes.solve_at(q, x.as_mut_slice(), |y| lu.solve_mut(y))
            }
            _ => self.solve_mut(x),
        }
    }
}

/// Dense `[S J̃ᵀ; J̃ 0]` from the n×n block S.
pub(crate) fn bordered_dense(s11: &DMatrix<f64>, c: &ConstraintSet) -> DMatrix<f64> {
    let n = s11.nrows();
    let nc = c.residual.len();
    let mut s = DMatrix::zeros(n + nc, n + nc);
    s.view_mut((0, 0), (n, n)).copy_from(s11);
    s.view_mut((0, n), (n, nc))
        .copy_from(&c.jacobian.transpose());
    s.view_mut((n, 0), (nc, n)).copy_from(&c.jacobian);
    s
}
