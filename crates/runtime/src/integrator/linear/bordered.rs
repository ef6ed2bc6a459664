//! The bordered solve `[A B; C D]` by the Schur complement Σ = D − C A⁻¹ B (linear/mod.rs),
//! and the solve with the sparse block A (its own factorisation, or the rotated S₀).

use faer::{Mat, MatMut};
use nalgebra::{DMatrix, DVector, Dyn, Matrix3, Vector3, LU};

use super::super::sparse_factor::SparseFactor;
use super::corrected::Correction;
use super::plan::Partition;
use super::Factor;
use crate::formulation::Triplets;
use crate::system::ConstraintSet;

/// The sparse block and its Schur complement.
pub(crate) struct Bordered {
    /// Global index of each A unknown.
    pub(super) a_index: Vec<usize>,
    /// Global index of each border unknown.
    pub(super) b_index: Vec<usize>,
    /// How A is solved (None if A is empty).
    pub(super) lu_a: Option<ASolve>,
    /// A⁻¹ B (|A| × k).
    pub(super) a_inv_b: Mat<f64>,
    /// C (k × |A|) as triplets (row in border, column in A, value).
    pub(super) c: Vec<(usize, usize, f64)>,
    /// LU of Σ = D − C A⁻¹ B.
    pub(super) schur: LU<f64, Dyn, Dyn>,
    /// A is the rotated S₀ of bodies that are wholly rotated (acf, linear): a refresh costs
    /// only the rotations and the border.
    pub(super) cheap: bool,
}

/// The solve with the sparse block A.
pub(crate) enum ASolve {
    /// Its own sparse factorisation (Cholesky if A is symmetric positive definite, else LU).
    Own(Box<SparseFactor>),
    /// `A = R S₀ Rᵀ` with the factorisation of the constant S₀ (shared across refreshes) and the
    /// rotation of each coordinate triple (first index in A, rotation).
    Rotated {
        lu: std::sync::Arc<SparseFactor>,
        blocks: Vec<(usize, Matrix3<f64>)>,
        /// The state-dependent rest E of the blocks, `A = R (S₀ + E) Rᵀ`, solved by iterating
        /// with S₀'s factor (`corrected.rs`, docs/theory.md §16.12).
        correction: Option<Correction>,
    },
}

impl ASolve {
    /// Solves `A x = b` in place for the columns of `b` (|A| × k).
    pub(super) fn solve_in_place(&self, mut b: MatMut<'_, f64>) {
        match self {
            ASolve::Own(f) => f.solve_in_place(b),
            ASolve::Rotated {
                lu,
                blocks,
                correction,
            } => {
                // x = R S₀⁻¹ Rᵀ b, or R (S₀ + E)⁻¹ Rᵀ b
                rotate(&mut b, blocks, true);
                match correction {
                    Some(e) => {
                        e.solve_in_place(lu, b.as_mut());
                    }
                    None => lu.solve_in_place(b.as_mut()),
                }
                rotate(&mut b, blocks, false);
            }
        }
    }
}

/// Applies Rᵀ (`transpose`) or R to every column of `b`, triple by triple.
pub(super) fn rotate(b: &mut MatMut<'_, f64>, blocks: &[(usize, Matrix3<f64>)], transpose: bool) {
    for c in 0..b.ncols() {
        for (start, a) in blocks {
            let x = Vector3::new(b[(*start, c)], b[(start + 1, c)], b[(start + 2, c)]);
            let y = if transpose { a.tr_mul(&x) } else { a * x };
            for d in 0..3 {
                b[(start + d, c)] = y[d];
            }
        }
    }
}

impl Bordered {
    pub(super) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        let na = self.a_index.len();
        let k = self.b_index.len();
        let mut y: Vec<f64> = self.a_index.iter().map(|&g| x[g]).collect();
        if let Some(lu) = &self.lu_a {
            lu.solve_in_place(MatMut::from_column_major_slice_mut(&mut y, na, 1));
        }
        let mut z = DVector::from_iterator(k, self.b_index.iter().map(|&g| x[g]));
        for &(i, j, v) in &self.c {
            z[i] -= v * y[j];
        }
        // (nalgebra's LU solve does not take 0 × 0 systems: no border, nothing to solve)
        if k > 0 && !self.schur.solve_mut(&mut z) {
            return false;
        }
        for (r, &g) in self.a_index.iter().enumerate() {
            let mut s = y[r];
            for c in 0..k {
                s -= self.a_inv_b[(r, c)] * z[c];
            }
            x[g] = s;
        }
        for (c, &g) in self.b_index.iter().enumerate() {
            x[g] = z[c];
        }
        x.iter().all(|v| v.is_finite())
    }
}

/// Appends the constraint blocks J̃ and J̃ᵀ (non-zeros only) of `c` to `t` for a system
/// of n coordinates.
pub(super) fn push_constraints(t: &mut Triplets, c: &ConstraintSet, n: usize) {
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

/// The bordered factorisation from the iteration triplets `tr` (entries inside A are already
/// in `lu_a`): B, C, D, A⁻¹ B and the LU of the Schur complement Σ = D − C A⁻¹ B.
pub(super) fn finish(
    tr: &Triplets,
    part: Partition,
    lu_a: Option<ASolve>,
    cheap: bool,
) -> Option<Factor> {
    finish_solved(tr, part, lu_a, cheap, |lu_a, b| {
        if let Some(lu) = lu_a {
            lu.solve_in_place(b);
        }
    })
}

/// [`finish`] with A⁻¹ B computed in place by `solve` (given A's solve and B).
pub(super) fn finish_solved(
    tr: &Triplets,
    part: Partition,
    lu_a: Option<ASolve>,
    cheap: bool,
    solve: impl FnOnce(Option<&ASolve>, MatMut<'_, f64>),
) -> Option<Factor> {
    let (na, k) = (part.a_index.len(), part.b_index.len());
    let mut b = Mat::<f64>::zeros(na, k);
    let mut cc = Vec::new();
    let mut d = DMatrix::<f64>::zeros(k, k);
    for e in 0..tr.len() {
        let (i, j, x) = (tr.rows[e], tr.cols[e], tr.vals[e]);
        match (part.place[i], part.place[j]) {
            (Ok(_), Ok(_)) => {}
            (Ok(r), Err(s)) => b[(r, s)] += x,
            (Err(r), Ok(s)) => cc.push((r, s, x)),
            (Err(r), Err(s)) => d[(r, s)] += x,
        }
    }
    let mut a_inv_b = b;
    solve(lu_a.as_ref(), a_inv_b.as_mut());
    if !(0..k).all(|c| (0..na).all(|r| a_inv_b[(r, c)].is_finite())) {
        return None;
    }
    for &(r, s, x) in &cc {
        for col in 0..k {
            d[(r, col)] -= x * a_inv_b[(s, col)];
        }
    }
    Some(Factor::Sparse(Box::new(Bordered {
        a_index: part.a_index,
        b_index: part.b_index,
        lu_a,
        a_inv_b,
        c: cc,
        schur: d.lu(),
        cheap,
    })))
}
