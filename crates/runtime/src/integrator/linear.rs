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

use super::sparse_factor::{SparseFactor, SymbolicCache};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut};
use nalgebra::{DMatrix, DVector, Dyn, Matrix3, Vector3, LU};

use super::dense_lu::DenseLu;
use crate::formulation::Triplets;
use crate::system::{ConstraintSet, System};

/// The sparse block and its Schur complement.
pub(crate) struct Bordered {
    /// Global index of each A unknown.
    a_index: Vec<usize>,
    /// Global index of each border unknown.
    b_index: Vec<usize>,
    /// How A is solved (None if A is empty).
    lu_a: Option<ASolve>,
    /// A⁻¹ B (|A| × k).
    a_inv_b: Mat<f64>,
    /// C (k × |A|) as triplets (row in border, column in A, value).
    c: Vec<(usize, usize, f64)>,
    /// LU of Σ = D − C A⁻¹ B.
    schur: LU<f64, Dyn, Dyn>,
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
    },
}

impl ASolve {
    /// Solves `A x = b` in place for the columns of `b` (|A| × k).
    fn solve_in_place(&self, mut b: MatMut<'_, f64>) {
        match self {
            ASolve::Own(f) => f.solve_in_place(b),
            ASolve::Rotated { lu, blocks } => {
                // x = R S₀⁻¹ Rᵀ b
                rotate(&mut b, blocks, true);
                lu.solve_in_place(b.as_mut());
                rotate(&mut b, blocks, false);
            }
        }
    }
}

/// Applies Rᵀ (`transpose`) or R to every column of `b`, triple by triple.
fn rotate(b: &mut MatMut<'_, f64>, blocks: &[(usize, Matrix3<f64>)], transpose: bool) {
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

/// A factorised iteration matrix.
pub(crate) enum Factor {
    /// Dense LU with partial pivoting.
    Dense(DenseLu),
    /// Bordered sparse solve.
    Sparse(Box<Bordered>),
}

impl Factor {
    /// The first column of a dense matrix with an infinite or NaN entry.
    pub(crate) fn non_finite_column(&self) -> Option<usize> {
        match self {
            Factor::Dense(lu) => lu.non_finite_column(),
            Factor::Sparse(_) => None,
        }
    }

    /// Solves in place; false if the matrix was singular.
    pub(crate) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        match self {
            Factor::Dense(lu) => lu.solve_mut(x.as_mut_slice()),
            Factor::Sparse(b) => b.solve_mut(x),
        }
    }
}

impl Bordered {
    fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        if !self.solve_columns(x.as_mut_slice(), 1) {
            return false;
        }
        x.iter().all(|v| v.is_finite())
    }

    /// Solves the bordered system for the `m` columns of `x` (column major, dim × m) in place;
    /// false if the Schur complement is singular or the result not finite.
    fn solve_columns(&self, x: &mut [f64], m: usize) -> bool {
        let na = self.a_index.len();
        let k = self.b_index.len();
        let dim = x.len() / m;
        let mut y = Mat::<f64>::zeros(na, m);
        for c in 0..m {
            let xc = &x[c * dim..(c + 1) * dim];
            for (r, &g) in self.a_index.iter().enumerate() {
                y[(r, c)] = xc[g];
            }
        }
        if let Some(lu) = &self.lu_a {
            lu.solve_in_place(y.as_mut());
        }
        let mut z = DMatrix::from_fn(k, m, |i, c| x[c * dim + self.b_index[i]]);
        for &(i, j, v) in &self.c {
            for c in 0..m {
                z[(i, c)] -= v * y[(j, c)];
            }
        }
        // (nalgebra's LU solve does not take 0 × 0 systems: no border, nothing to solve)
        if k > 0 && !self.schur.solve_mut(&mut z) {
            return false;
        }
        for c in 0..m {
            let xc = &mut x[c * dim..(c + 1) * dim];
            for (r, &g) in self.a_index.iter().enumerate() {
                let mut s = y[(r, c)];
                for j in 0..k {
                    s -= self.a_inv_b[(r, j)] * z[(j, c)];
                }
                xc[g] = s;
            }
            for (j, &g) in self.b_index.iter().enumerate() {
                xc[g] = z[(j, c)];
            }
        }
        x.iter().all(|v| v.is_finite())
    }
}

/// Reuses the symbolic analysis of the factorisation of A while its pattern recurs, and the
/// factorisation of the constant S₀ of rotated bodies while the coefficients stay the same.
#[derive(Default)]
pub(crate) struct SparseCache {
    symbolic: SymbolicCache,
    triplets: Triplets,
    /// (coefficients, |A|, LU of S₀) of the last [`ROTATED_KEPT`] step sizes (a halved step
    /// and the step it returns to each keep theirs).
    rotated: Vec<RotatedLu>,
}

/// The factorisation of S₀ for (coefficients, |A|).
type RotatedLu = ([f64; 3], usize, std::sync::Arc<SparseFactor>);

/// S₀ in A indices and the rotation of each coordinate triple (first index in A).
type RotatedForm = (Vec<Triplet<usize, usize, f64>>, Vec<(usize, Matrix3<f64>)>);

/// The rotated form of A if every coordinate of A belongs to a body with a
/// [`crate::formulation::Formulation::rotated_iteration_matrix`] and no load adds to A:
/// (S₀ triplets in A indices, the rotation of each coordinate triple).
#[allow(clippy::too_many_arguments)] // the state and the partition of one factorisation
fn rotated_form(
    system: &System,
    t: f64,
    q: &[f64],
    v: &[f64],
    coeffs: [f64; 3],
    place: &[Result<usize, usize>],
    na: usize,
) -> Option<RotatedForm> {
    let mut loads = Triplets::new();
    system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut loads);
    if (0..loads.len()).any(|e| place[loads.rows[e]].is_ok() && place[loads.cols[e]].is_ok()) {
        return None;
    }
    let mut s0 = Triplets::new();
    let mut blocks = Vec::new();
    let mut covered = 0;
    for (i, b) in system.bodies().iter().enumerate() {
        let o = system.offset(i);
        let nb = b.n_coordinates();
        let in_a = (o..o + nb).filter(|&k| place[k].is_ok()).count();
        if in_a == 0 {
            continue;
        }
        if in_a != nb || nb % 3 != 0 {
            return None;
        }
        let r = o..o + nb;
        let a = b.rotated_iteration_matrix(&q[r.clone()], coeffs, o, &mut s0)?;
        for k in (o..o + nb).step_by(3) {
            blocks.push((place[k].ok()?, a));
        }
        covered += nb;
    }
    if covered != na {
        return None;
    }
    let entries = (0..s0.len())
        .map(|e| {
            Some(Triplet::new(
                place[s0.rows[e]].ok()?,
                place[s0.cols[e]].ok()?,
                s0.vals[e],
            ))
        })
        .collect::<Option<Vec<_>>>()?;
    Some((entries, blocks))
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

/// Coordinates whose column has more entries than this fraction of the dimension (and at
/// least [`DENSE_MIN`]) go to the border.
const DENSE_FRACTION: usize = 8;
/// Smallest entry count of a border column.
const DENSE_MIN: usize = 500;
/// Factorisations of S₀ kept for different step sizes.
const ROTATED_KEPT: usize = 3;

impl SparseCache {
    /// Factorises `[c_m M + c_d C + c_k K, J̃ᵀ; J̃, 0]` of `system` at (t, q, q̇) by the bordered
    /// sparse solve; `None` if it is singular.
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
        // the border: what the bodies name, dense coordinate columns and every multiplier
        let mut border = vec![false; n];
        for (i, b) in system.bodies().iter().enumerate() {
            let o = system.offset(i);
            for k in b.border_coordinates() {
                border[o + k] = true;
            }
        }
        let mut count = vec![0usize; n];
        for &j in &self.triplets.cols {
            if j < n {
                count[j] += 1;
            }
        }
        let limit = (dim / DENSE_FRACTION).max(DENSE_MIN);
        // position of each unknown: Ok(index in A) or Err(index in the border)
        let mut place: Vec<Result<usize, usize>> = Vec::with_capacity(dim);
        let (mut a_index, mut b_index) = (Vec::new(), Vec::new());
        for (j, &cnt) in count.iter().enumerate() {
            if border[j] || cnt > limit {
                place.push(Err(b_index.len()));
                b_index.push(j);
            } else {
                place.push(Ok(a_index.len()));
                a_index.push(j);
            }
        }
        for j in n..dim {
            place.push(Err(b_index.len()));
            b_index.push(j);
        }
        let (na, k) = (a_index.len(), b_index.len());
        let tr = &self.triplets;
        let mut a_entries = Vec::with_capacity(tr.len());
        let mut b = Mat::<f64>::zeros(na, k);
        let mut cc = Vec::new();
        let mut d = DMatrix::<f64>::zeros(k, k);
        for e in 0..tr.len() {
            let (i, j, x) = (tr.rows[e], tr.cols[e], tr.vals[e]);
            match (place[i], place[j]) {
                (Ok(r), Ok(s)) => a_entries.push(Triplet::new(r, s, x)),
                (Ok(r), Err(s)) => b[(r, s)] += x,
                (Err(r), Ok(s)) => cc.push((r, s, x)),
                (Err(r), Err(s)) => d[(r, s)] += x,
            }
        }
        let rotated = if na > 0 {
            rotated_form(system, t, q, v, coeffs, &place, na)
        } else {
            None
        };
        let lu_a = if let Some((s0, blocks)) = rotated {
            let cached = self
                .rotated
                .iter()
                .find(|(c, n, _)| *c == coeffs && *n == na)
                .map(|(_, _, lu)| lu.clone());
            let lu = match cached {
                Some(lu) => lu,
                None => {
                    let mat =
                        SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &s0).ok()?;
                    let lu = std::sync::Arc::new(self.symbolic.factor(&mat)?);
                    if self.rotated.len() >= ROTATED_KEPT {
                        self.rotated.remove(0);
                    }
                    self.rotated.push((coeffs, na, lu.clone()));
                    lu
                }
            };
            Some(ASolve::Rotated { lu, blocks })
        } else if na > 0 {
            let mat = SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &a_entries).ok()?;
            Some(ASolve::Own(Box::new(self.symbolic.factor(&mat)?)))
        } else {
            None
        };
        // A⁻¹ B and Σ = D − C A⁻¹ B
        let mut a_inv_b = b;
        if let Some(lu) = &lu_a {
            lu.solve_in_place(a_inv_b.as_mut());
        }
        if !(0..k).all(|c| (0..na).all(|r| a_inv_b[(r, c)].is_finite())) {
            return None;
        }
        for &(r, s, x) in &cc {
            for col in 0..k {
                d[(r, col)] -= x * a_inv_b[(s, col)];
            }
        }
        Some(Factor::Sparse(Box::new(Bordered {
            a_index,
            b_index,
            lu_a,
            a_inv_b,
            c: cc,
            schur: d.lu(),
        })))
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
