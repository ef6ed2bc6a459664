//! The linear systems of the integrators, `[S J̃ᵀ; J̃ 0] [x; λ̃] = r` with
//! `S = c_m M + c_d C + c_k K`: dense LU for systems of small bodies, sparse LU (faer, fill-reducing
//! column ordering, symbolic analysis reused while the pattern stays the same) when a body is
//! stored sparsely. The sparse path never forms an n×n dense matrix, so its cost follows nnz.

use faer::sparse::linalg::solvers::{Lu as SparseLu, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::MatMut;
use nalgebra::{DMatrix, DVector, Dyn, LU};

use crate::formulation::Triplets;
use crate::system::{ConstraintSet, System};

/// A factorised iteration matrix.
pub(crate) enum Factor {
    /// Dense LU with partial pivoting.
    Dense(LU<f64, Dyn, Dyn>),
    /// Sparse LU.
    Sparse(Box<SparseLu<usize, f64>>),
}

impl Factor {
    /// Solves in place; false if the matrix was singular.
    pub(crate) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        match self {
            Factor::Dense(lu) => lu.solve_mut(x),
            Factor::Sparse(lu) => {
                use faer::linalg::solvers::SolveCore;
                let n = x.len();
                let mat = MatMut::from_column_major_slice_mut(x.as_mut_slice(), n, 1);
                lu.solve_in_place_with_conj(faer::Conj::No, mat);
                x.iter().all(|z| z.is_finite())
            }
        }
    }
}

/// Reuses the symbolic analysis of the sparse LU while the pattern does not change.
#[derive(Default)]
pub(crate) struct SparseCache {
    pattern: Option<(Vec<usize>, Vec<usize>)>,
    symbolic: Option<SymbolicLu<usize>>,
    triplets: Triplets,
}

/// Appends the constraint blocks J̃ and J̃ᵀ (non-zeros only) of `c` to `t` for a system
/// of n coordinates.
fn push_constraints(t: &mut Triplets, c: &ConstraintSet, n: usize) {
    let nc = c.residual.len();
    for j in 0..n {
        for i in 0..nc {
            let x = c.jacobian[(i, j)];
            if x != 0.0 {
                t.push(n + i, j, x);
                t.push(j, n + i, x);
            }
        }
    }
}

impl SparseCache {
    /// Factorises `[c_m M + c_d C + c_k K, J̃ᵀ; J̃, 0]` of `system` at (t, q, q̇) sparsely.
    pub(crate) fn factor(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
    ) -> Option<Factor> {
        let n = system.n_coordinates();
        let dim = n + c.residual.len();
        self.triplets.clear();
        system.iteration_triplets(t, q, v, coeffs, &mut self.triplets);
        push_constraints(&mut self.triplets, c, n);
        let tr = &self.triplets;
        let entries: Vec<Triplet<usize, usize, f64>> = (0..tr.len())
            .map(|k| Triplet::new(tr.rows[k], tr.cols[k], tr.vals[k]))
            .collect();
        let mat = SparseColMat::<usize, f64>::try_new_from_triplets(dim, dim, &entries).ok()?;
        let same = self.pattern.as_ref().is_some_and(|(cp, ri)| {
            cp.as_slice() == mat.symbolic().col_ptr() && ri.as_slice() == mat.symbolic().row_idx()
        });
        if !same || self.symbolic.is_none() {
            self.symbolic = Some(SymbolicLu::try_new(mat.symbolic()).ok()?);
            self.pattern = Some((
                mat.symbolic().col_ptr().to_vec(),
                mat.symbolic().row_idx().to_vec(),
            ));
        }
        let symbolic = self.symbolic.clone()?;
        SparseLu::try_new_with_symbolic(symbolic, mat.as_ref())
            .ok()
            .map(|lu| Factor::Sparse(Box::new(lu)))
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
