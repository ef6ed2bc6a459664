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

use super::amg::{AmgCg, CgCounts};
use super::sparse_factor::{is_symmetric, SparseFactor, SymbolicCache};
use super::LinearSolver;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut};
use nalgebra::{DMatrix, DVector, Dyn, Matrix3, Vector3, LU};
use std::sync::Arc;

use super::dense_lu::DenseLu;
use crate::formulation::{Storage, Triplets};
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
    /// A is the rotated S₀ of bodies that are wholly rotated (acf, linear): a refresh costs
    /// only the rotations and the border.
    cheap: bool,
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

    /// True if refreshing costs only the border and the rotations (the sparse block is a
    /// cached, rotated S₀): cheap enough to refresh at every step.
    pub(crate) fn refreshes_cheaply(&self) -> bool {
        matches!(self, Factor::Sparse(b) if b.cheap)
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

/// Reuses the symbolic analysis of the factorisation of A while its pattern recurs, and the
/// factorisation of the constant S₀ of rotated bodies while the coefficients stay the same.
#[derive(Default)]
pub(crate) struct SparseCache {
    /// How S₀ is solved.
    solver: LinearSolver,
    /// CG iterations of the iterative S₀ solves.
    cg_counts: Arc<CgCounts>,
    symbolic: SymbolicCache,
    triplets: Triplets,
    /// S₀ of the last [`ROTATED_KEPT`] step sizes (a halved step and the step it returns to
    /// each keep theirs).
    rotated: Vec<RotatedS0>,
}

/// The factorisation of S₀ for one set of coefficients.
struct RotatedS0 {
    coeffs: [f64; 3],
    /// Global index of each A unknown.
    a_index: Vec<usize>,
    /// Largest |diagonal entry| of S₀ (the scale of [`NEGLIGIBLE_LOAD`]).
    diag_max: f64,
    factor: std::sync::Arc<SparseFactor>,
    /// S₀⁻¹ (w ⊗ I₃) of the last translation-like border (node weights w), see
    /// [`structured_border`].
    border: Option<(Vec<f64>, Mat<f64>)>,
}

/// Load-tangent entries inside the block of rotated bodies that are smaller than this fraction
/// of S₀'s largest diagonal entry are left out of the iteration matrix (e.g. the frame part
/// F·lever of a force on an averaging interface), so that the block keeps its rotated form;
/// modified Newton converges to the same solution. Larger ones make A its own factorisation.
const NEGLIGIBLE_LOAD: f64 = 1e-9;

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

/// The unknowns split into the sparse block and the border: `place[j]` = Ok(index in A) or
/// Err(index in the border), with the global index of each A and border unknown.
struct Partition {
    place: Vec<Result<usize, usize>>,
    a_index: Vec<usize>,
    b_index: Vec<usize>,
}

impl Partition {
    /// A partition from a predicate on the n coordinates; the dim − n multipliers go to the
    /// border.
    fn new(n: usize, dim: usize, in_a: impl Fn(usize) -> bool) -> Partition {
        let mut place = Vec::with_capacity(dim);
        let (mut a_index, mut b_index) = (Vec::new(), Vec::new());
        for j in 0..dim {
            if j < n && in_a(j) {
                place.push(Ok(a_index.len()));
                a_index.push(j);
            } else {
                place.push(Err(b_index.len()));
                b_index.push(j);
            }
        }
        Partition {
            place,
            a_index,
            b_index,
        }
    }
}

/// A rotated iteration block: (first global index, number of coordinates, rotation A, whether
/// the block is the whole body).
type RotatedBlock = (usize, usize, Matrix3<f64>, bool);

/// The rotated iteration blocks of the bodies
/// ([`crate::formulation::Formulation::iteration_rotation`]) as (first global index, number of
/// coordinates, rotation A, whether the block is the whole body); `None` if a sparse body has
/// none (it then needs its own factorisation).
fn rotations(system: &System, q: &[f64], v: &[f64], coeffs: [f64; 3]) -> Option<Vec<RotatedBlock>> {
    let mut out = Vec::new();
    for (i, b) in system.bodies().iter().enumerate() {
        let o = system.offset(i);
        let nb = b.n_coordinates();
        let r = o..o + nb;
        match b.iteration_rotation(&q[r.clone()], &v[r], coeffs) {
            Some((first, a)) if first <= nb && (nb - first) % 3 == 0 => {
                out.push((o + first, nb - first, a, first == 0))
            }
            Some(_) => return None,
            None if b.storage() == Storage::Sparse => return None,
            None => {}
        }
    }
    Some(out)
}

/// The reference position of every coordinate triple of A (the bodies' rotated blocks `rot`),
/// for the near-null space of the iterative solver; `None` if a body does not give them.
fn block_nodes(
    system: &System,
    part: &Partition,
    rot: &[RotatedBlock],
) -> Option<Vec<nalgebra::Vector3<f64>>> {
    let mut out = vec![nalgebra::Vector3::zeros(); part.a_index.len() / 3];
    let mut filled = 0;
    for (i, b) in system.bodies().iter().enumerate() {
        let o = system.offset(i);
        let nb = b.n_coordinates();
        let Some(&(first, len, _, _)) = rot.iter().find(|r| (o..o + nb).contains(&r.0)) else {
            continue;
        };
        let nodes = b.rotated_block_nodes()?;
        if nodes.len() * 3 != len {
            return None;
        }
        for (t, x) in nodes.into_iter().enumerate() {
            let k = part.place[first + 3 * t].ok()?;
            if !k.is_multiple_of(3) {
                return None;
            }
            out[k / 3] = x;
            filled += 1;
        }
    }
    (filled * 3 == part.a_index.len()).then_some(out)
}

/// The rotation of each coordinate triple of A (first index in A, rotation).
fn rotation_blocks(rot: &[RotatedBlock], part: &Partition) -> Option<Vec<(usize, Matrix3<f64>)>> {
    rot.iter()
        .flat_map(|&(o, nb, a, _)| (o..o + nb).step_by(3).map(move |k| (k, a)))
        .map(|(k, a)| {
            let first = part.place[k].ok()?;
            let whole = (1..3).all(|d| part.place[k + d] == Ok(first + d));
            whole.then_some((first, a))
        })
        .collect()
}

impl SparseCache {
    /// A cache whose rotated S₀ blocks are solved by `solver`.
    pub(crate) fn new(solver: LinearSolver) -> SparseCache {
        SparseCache {
            solver,
            ..Default::default()
        }
    }

    /// (CG iterations, solves, unconverged solves) of the iterative S₀ solves so far.
    pub(crate) fn cg_counts(&self) -> (u64, u64, u64) {
        self.cg_counts.get()
    }

    /// The solver of S₀ (`mat`, the A block of the bodies `rot`): AMG-CG with the bodies'
    /// reference node positions if asked for and S₀ is symmetric, else its factorisation.
    fn s0_solver(
        &mut self,
        system: &System,
        part: &Partition,
        rot: &[RotatedBlock],
        mat: &SparseColMat<usize, f64>,
    ) -> Option<SparseFactor> {
        if let LinearSolver::Iterative { tolerance } = self.solver {
            if is_symmetric(mat) {
                let nodes = block_nodes(system, part, rot);
                if let Some(amg) =
                    AmgCg::new(mat, nodes.as_deref(), tolerance, self.cg_counts.clone())
                {
                    return Some(SparseFactor::Iterative(Box::new(amg)));
                }
            }
        }
        self.symbolic.factor(mat)
    }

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
        let rot = rotations(system, q, v, coeffs);
        if let Some(f) = rot
            .as_deref()
            .and_then(|rot| self.refresh_rotated(system, t, q, v, c, coeffs, rot))
        {
            return Some(f);
        }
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
        // the nodal coordinates of rotated bodies stay in A however many neighbours a node
        // has (a tet10 vertex of high valence has ≈ 660 entries per column)
        for &(o, nb, _, _) in rot.iter().flatten() {
            count[o..o + nb].iter_mut().for_each(|x| *x = 0);
        }
        let limit = (dim / DENSE_FRACTION).max(DENSE_MIN);
        let part = Partition::new(n, dim, |j| !border[j] && count[j] <= limit);
        let na = part.a_index.len();
        let mut cheap = false;
        let mut kept = None;
        let lu_a = if na == 0 {
            None
        } else if let Some((s0, blocks, whole, k)) = rot
            .as_deref()
            .and_then(|rot| self.rotated_s0(system, t, q, v, coeffs, &part, rot))
        {
            cheap = whole;
            kept = Some(k);
            Some(ASolve::Rotated { lu: s0, blocks })
        } else {
            let tr = &self.triplets;
            let a_entries: Vec<Triplet<usize, usize, f64>> = (0..tr.len())
                .filter_map(|e| match (part.place[tr.rows[e]], part.place[tr.cols[e]]) {
                    (Ok(r), Ok(s)) => Some(Triplet::new(r, s, tr.vals[e])),
                    _ => None,
                })
                .collect();
            let mat = SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &a_entries).ok()?;
            Some(ASolve::Own(Box::new(self.symbolic.factor(&mat)?)))
        };
        match kept {
            // the rotated S₀'s kept border solve serves this factorisation too
            Some(k) => {
                let border = &mut self.rotated[k].border;
                finish_solved(&self.triplets, part, lu_a, cheap, |lu_a, b| match lu_a {
                    Some(ASolve::Rotated { lu, blocks }) => {
                        structured_border(lu, blocks, border, b)
                    }
                    Some(lu) => lu.solve_in_place(b),
                    None => {}
                })
            }
            None => finish(&self.triplets, part, lu_a, cheap),
        }
    }

    /// The cheap refresh of a system whose sparse block is the rotated S₀ of an earlier
    /// factorisation at the same coefficients: only the rotations and the border are recomputed
    /// (the bodies' sparse matrices are not assembled again); `None` if that does not apply.
    #[allow(clippy::too_many_arguments)] // the state and the rotated blocks of one factorisation
    fn refresh_rotated(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
        rot: &[RotatedBlock],
    ) -> Option<Factor> {
        if rot.is_empty() {
            return None;
        }
        let n = system.n_coordinates();
        let dim = n + c.residual.len();
        let mut in_a = vec![false; n];
        for &(o, nb, _, _) in rot {
            in_a[o..o + nb].iter_mut().for_each(|x| *x = true);
        }
        let part = Partition::new(n, dim, |j| in_a[j]);
        let cached = self
            .rotated
            .iter()
            .position(|r| r.coeffs == coeffs && r.a_index == part.a_index)?;
        let (s0, diag_max) = (
            self.rotated[cached].factor.clone(),
            self.rotated[cached].diag_max,
        );
        self.triplets.clear();
        for (i, b) in system.bodies().iter().enumerate() {
            let o = system.offset(i);
            let nb = b.n_coordinates();
            let (qb, vb) = (&q[o..o + nb], &v[o..o + nb]);
            if (o..o + nb).any(|k| in_a[k]) {
                b.iteration_border(qb, vb, coeffs, o, &mut self.triplets);
            } else {
                b.iteration_matrix(qb, vb, coeffs, o, &mut self.triplets);
            }
        }
        system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut self.triplets);
        push_constraints(&mut self.triplets, c, n);
        let tr = &self.triplets;
        let inside = |e: usize| part.place[tr.rows[e]].is_ok() && part.place[tr.cols[e]].is_ok();
        if (0..tr.len()).any(|e| inside(e) && tr.vals[e].abs() > NEGLIGIBLE_LOAD * diag_max) {
            return None;
        }
        let blocks = rotation_blocks(rot, &part)?;
        let cheap = rot.iter().all(|r| r.3);
        let border = &mut self.rotated[cached].border;
        finish_solved(
            &self.triplets,
            part,
            Some(ASolve::Rotated { lu: s0, blocks }),
            cheap,
            |lu_a, b| {
                if let Some(ASolve::Rotated { lu, blocks }) = lu_a {
                    structured_border(lu, blocks, border, b);
                }
            },
        )
    }

    /// S₀'s factorisation, the rotation blocks, whether the blocks are whole bodies and S₀'s
    /// index in the cache, if every A unknown belongs to a body with a rotated iteration block
    /// and the loads add at most negligible entries to A (S₀ cached per coefficients).
    #[allow(clippy::type_complexity, clippy::too_many_arguments)] // one rotated factorisation
    fn rotated_s0(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
        part: &Partition,
        rot: &[RotatedBlock],
    ) -> Option<(
        std::sync::Arc<SparseFactor>,
        Vec<(usize, Matrix3<f64>)>,
        bool,
        usize,
    )> {
        let covered: usize = rot.iter().map(|&(_, nb, _, _)| nb).sum();
        if covered != part.a_index.len() {
            return None;
        }
        let blocks = rotation_blocks(rot, part)?;
        let found = self
            .rotated
            .iter()
            .position(|r| r.coeffs == coeffs && r.a_index == part.a_index);
        let k = match found {
            Some(k) => k,
            None => {
                let mut s0 = Triplets::new();
                for (i, b) in system.bodies().iter().enumerate() {
                    let o = system.offset(i);
                    let nb = b.n_coordinates();
                    if rot.iter().any(|&(ro, _, _, _)| (o..o + nb).contains(&ro))
                        && !b.rotated_iteration_matrix(&q[o..o + nb], coeffs, o, &mut s0)
                    {
                        return None;
                    }
                }
                let mut diag_max = 0.0f64;
                let mut entries = Vec::with_capacity(s0.len());
                for e in 0..s0.len() {
                    let (r, c) = (part.place[s0.rows[e]].ok()?, part.place[s0.cols[e]].ok()?);
                    if r == c {
                        diag_max = diag_max.max(s0.vals[e].abs());
                    }
                    entries.push(Triplet::new(r, c, s0.vals[e]));
                }
                let na = part.a_index.len();
                let mat =
                    SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &entries).ok()?;
                let factor = std::sync::Arc::new(self.s0_solver(system, part, rot, &mat)?);
                if self.rotated.len() >= ROTATED_KEPT {
                    self.rotated.remove(0);
                }
                self.rotated.push(RotatedS0 {
                    coeffs,
                    a_index: part.a_index.clone(),
                    diag_max,
                    factor,
                    border: None,
                });
                self.rotated.len() - 1
            }
        };
        let r = &self.rotated[k];
        let mut loads = Triplets::new();
        system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut loads);
        let limit = NEGLIGIBLE_LOAD * r.diag_max;
        let inside = |e: usize| {
            part.place[loads.rows[e]].is_ok()
                && part.place[loads.cols[e]].is_ok()
                && loads.vals[e].abs() > limit
        };
        if (0..loads.len()).any(inside) {
            return None;
        }
        Some((r.factor.clone(), blocks, rot.iter().all(|r| r.3), k))
    }
}

/// The bordered factorisation from the iteration triplets `tr` (entries inside A are already
/// in `lu_a`): B, C, D, A⁻¹ B and the LU of the Schur complement Σ = D − C A⁻¹ B.
fn finish(tr: &Triplets, part: Partition, lu_a: Option<ASolve>, cheap: bool) -> Option<Factor> {
    finish_solved(tr, part, lu_a, cheap, |lu_a, b| {
        if let Some(lu) = lu_a {
            lu.solve_in_place(b);
        }
    })
}

/// [`finish`] with A⁻¹ B computed in place by `solve` (given A's solve and B).
fn finish_solved(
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

/// A⁻¹ B in place for A = R S₀ Rᵀ (the rotated block: `lu` = S₀, `blocks` = the rotation of
/// each coordinate triple of A). When every triple t of B is w_t C (one 3×k block C; e.g. the
/// constant J̃ᵀ rows w ⊗ I₃ of a joint on an averaging marker) and all triples share one
/// rotation A, then A⁻¹ B = R S₀⁻¹ (w ⊗ I₃) Aᵀ C, and S₀⁻¹ (w ⊗ I₃) is kept in `cache` for the
/// next refresh with the same weights: a cheap refresh then solves nothing (measured on the
/// 60k bench-full acf scene: 87 ms of a 290 ms step). Otherwise the general rotated solve.
fn structured_border(
    lu: &SparseFactor,
    blocks: &[(usize, Matrix3<f64>)],
    cache: &mut Option<(Vec<f64>, Mat<f64>)>,
    mut b: MatMut<'_, f64>,
) {
    let (na, k) = (b.nrows(), b.ncols());
    let general = |mut b: MatMut<'_, f64>| {
        rotate(&mut b, blocks, true);
        lu.solve_in_place(b.as_mut());
        rotate(&mut b, blocks, false);
    };
    let Some(&(_, a)) = blocks.first() else {
        return general(b);
    };
    if k == 0 || blocks.len() * 3 != na || blocks.iter().any(|(_, r)| *r != a) {
        return general(b);
    }
    // C = the largest triple block, w_t = <B_t, C> / |C|²
    let block_norm = |s: usize| -> f64 {
        (0..3)
            .map(|d| (0..k).map(|c| b[(s + d, c)].powi(2)).sum::<f64>())
            .sum()
    };
    let (mut top, mut top_norm) = (blocks[0].0, 0.0f64);
    for &(s, _) in blocks {
        let x = block_norm(s);
        if x > top_norm {
            (top, top_norm) = (s, x);
        }
    }
    if top_norm == 0.0 {
        return; // B = 0: A⁻¹ B = 0
    }
    let cmat = DMatrix::from_fn(3, k, |d, c| b[(top + d, c)]);
    let mut w = Vec::with_capacity(blocks.len());
    for &(s, _) in blocks {
        let dot: f64 = (0..3)
            .map(|d| (0..k).map(|c| b[(s + d, c)] * cmat[(d, c)]).sum::<f64>())
            .sum();
        let wt = dot / top_norm;
        let off: f64 = (0..3)
            .map(|d| {
                (0..k)
                    .map(|c| (b[(s + d, c)] - wt * cmat[(d, c)]).powi(2))
                    .sum::<f64>()
            })
            .sum();
        if off > 1e-26 * top_norm {
            return general(b);
        }
        w.push(wt);
    }
    let y = match cache {
        Some((cw, y)) if *cw == w => y,
        _ => {
            let mut y = Mat::<f64>::zeros(na, 3);
            for (&(s, _), &wt) in blocks.iter().zip(&w) {
                for d in 0..3 {
                    y[(s + d, d)] = wt;
                }
            }
            lu.solve_in_place(y.as_mut());
            if !(0..3).all(|c| (0..na).all(|r| y[(r, c)].is_finite())) {
                *cache = None;
                return general(b);
            }
            &cache.insert((w, y)).1
        }
    };
    let atc = a.transpose() * cmat;
    for &(s, _) in blocks {
        let yt = Matrix3::from_fn(|r, c| y[(s + r, c)]);
        let ay = a * yt;
        for c in 0..k {
            let v = ay * Vector3::new(atc[(0, c)], atc[(1, c)], atc[(2, c)]);
            for d in 0..3 {
                b[(s + d, c)] = v[d];
            }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formulation::acf_tests::{acf, deformed};
    use crate::joint::GenericJoint;
    use crate::marker::MarkerSpec;
    use crate::system::{JointEntry, MarkerRef};

    /// The synthetic 8-node ACF body on a spherical joint to ground at its `flange` interface.
    fn system() -> System {
        let mut sys = System::new();
        let b = sys.add_body(Box::new(acf(None))).unwrap();
        let m = sys
            .add_marker(b, &MarkerSpec::Interface("flange".into()))
            .unwrap();
        let i = Matrix3::identity();
        sys.add_joint(JointEntry {
            name: "ball".into(),
            constraint: Box::new(GenericJoint::spherical(i, i, 1.0).unwrap()),
            markers: [MarkerRef::ground(Vector3::zeros(), i), m],
        })
        .unwrap();
        sys
    }

    /// x = [S J̃ᵀ; J̃ 0]⁻¹ b from the dense matrix of the same triplets.
    fn dense_solve(sys: &System, q: &[f64], coeffs: [f64; 3], b: &DVector<f64>) -> DVector<f64> {
        let n = sys.n_coordinates();
        let v = vec![0.0; n];
        let mut t = Triplets::new();
        sys.iteration_triplets(0.0, q, &v, coeffs, &mut t);
        let mut s = DMatrix::zeros(n, n);
        for e in 0..t.len() {
            s[(t.rows[e], t.cols[e])] += t.vals[e];
        }
        let c = sys.constraints(0.0, q, &v);
        let mut x = b.clone();
        assert!(DenseLu::new(&bordered_dense(&s, &c)).solve_mut(x.as_mut_slice()));
        x
    }

    #[test]
    fn cheap_rotated_refresh_solves_like_the_dense_matrix() {
        let sys = system();
        let n = sys.n_coordinates();
        let v = vec![0.0; n];
        let coeffs = [1.0, 2e-4, 3e-7];
        let (q0, _) = sys.initial_state();
        let q1 = deformed(&acf(None), 21); // rotated by 130° and strained
        let mut cache = SparseCache::default();
        let c0 = sys.constraints(0.0, q0.as_slice(), &v);
        let first = cache
            .factor(&sys, 0.0, q0.as_slice(), &v, &c0, coeffs)
            .unwrap();
        assert!(first.refreshes_cheaply(), "the ACF block is the rotated S₀");
        let c1 = sys.constraints(0.0, &q1, &v);
        let refreshed = cache.factor(&sys, 0.0, &q1, &v, &c1, coeffs).unwrap();
        assert!(refreshed.refreshes_cheaply());
        let dim = n + c1.residual.len();
        let b = DVector::from_fn(dim, |i, _| ((i * 37) % 11) as f64 - 5.0);
        let mut x = b.clone();
        assert!(refreshed.solve_mut(&mut x));
        let reference = dense_solve(&sys, &q1, coeffs, &b);
        let err = (&x - &reference).norm() / reference.norm();
        println!("cheap refresh vs dense solve: {err:.3e}");
        assert!(
            err < 1e-10,
            "cheap refresh differs from the dense solve: {err:.3e}"
        );
        // the joint's J̃ᵀ rows are w ⊗ I₃ (averaging marker): the border solve S₀⁻¹ (w ⊗ I₃) is
        // kept, and a refresh at another pose reuses it and still solves like the dense matrix
        assert!(
            cache.rotated.iter().any(|r| r.border.is_some()),
            "the structured border solve was not taken"
        );
        let q2 = deformed(&acf(None), 5);
        let c2 = sys.constraints(0.0, &q2, &v);
        let again = cache.factor(&sys, 0.0, &q2, &v, &c2, coeffs).unwrap();
        let mut x2 = b.clone();
        assert!(again.solve_mut(&mut x2));
        let reference2 = dense_solve(&sys, &q2, coeffs, &b);
        let err2 = (&x2 - &reference2).norm() / reference2.norm();
        println!("cheap refresh with the kept border solve vs dense solve: {err2:.3e}");
        assert!(err2 < 1e-10, "kept border solve differs: {err2:.3e}");
        // a fresh cache at the same state takes the full path and agrees as well
        let mut y = b.clone();
        let full = SparseCache::default()
            .factor(&sys, 0.0, &q1, &v, &c1, coeffs)
            .unwrap();
        assert!(full.solve_mut(&mut y));
        assert!((&y - &reference).norm() <= 1e-10 * reference.norm());
    }
}
