//! Sparse Cholesky of K̄ − σM̄ (faer supernodal) and block solves: the shift-invert operator.
//! The factor is stored in double precision, or in single precision with every solve refined
//! in double precision against K̄ − σM̄ (docs/theory.md §13.13).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering as AtomicOrdering};
use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, MatRef, Par, Side};

use super::factor_cost;
use super::pencil::Pencil;
use super::subtree_factor;
use super::supernodal_solve::SupernodalFactor;
use super::tree_split::{self, TreeSplit};
use super::{EigenPhase, EigenStats};

/// Fill-reducing ordering of the factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    /// AMD on the n×n node graph, expanded to the 3 DOFs of each node (cheaper ordering, DOF
    /// triplets stay together in supernodes).
    NodeAmd,
    /// faer's AMD on the full 3n×3n pattern.
    DofAmd,
    /// Nested dissection (recursive BFS level-structure bisection with minimum-vertex-cover
    /// separators) of the node graph, AMD on the leaves, expanded to the 3 DOFs of each node.
    /// Less fill than node AMD on large 3-D meshes (≈300k DOF), more on small slender ones.
    NestedDissection,
    /// Multilevel nested dissection of the node graph (heavy-edge-matching coarsening, greedy
    /// initial bisections, vertex-separator Fiduccia–Mattheyses refinement at every level, AMD on
    /// the leaves), expanded to the 3 DOFs of each node. METIS-like quality.
    MultilevelDissection,
    /// Node AMD and the BFS nested dissection, and from 50k nodes on also the multilevel one;
    /// keeps the one with the smallest factor, counted on the node graph (costs the extra
    /// orderings and one elimination-tree pass each). Default.
    #[default]
    Auto,
}

/// Precision of the stored Cholesky factor of K̄ − σM̄.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorPrecision {
    /// Double precision (8 bytes per entry of L). Default.
    #[default]
    Double,
    /// Single precision (4 bytes per entry: half the factor's memory, a faster factorisation);
    /// every solve is conjugate gradients on K̄ − σM̄ in double precision preconditioned by it,
    /// until the update is below 1e-10 of the solution for the Krylov iteration's columns and at
    /// round-off of double precision for kept solutions (docs/theory.md §13.13, §13.19), so the
    /// frequencies are those of the double-precision factor. A solve that does not converge in 40 steps is reported as an error. When the single-precision Cholesky itself
    /// fails (K̄ − σM̄ numerically singular in single precision, e.g. a hex8 block at the automatic
    /// shift) the factor is made in double precision instead ([`super::EigenStats::factor_bytes`]
    /// says which).
    SingleRefined,
}

impl FactorPrecision {
    /// The name used by `reduce --factor-precision` and the body file's
    /// `/modes@factor_precision`: `double` or `single`.
    pub fn name(self) -> &'static str {
        match self {
            FactorPrecision::Double => "double",
            FactorPrecision::SingleRefined => "single",
        }
    }

    /// The precision named `double` or `single` ([`Self::name`]); `None` for anything else.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "double" => Some(FactorPrecision::Double),
            "single" => Some(FactorPrecision::SingleRefined),
            _ => None,
        }
    }
}

/// Entries of L from which the numeric factorisation runs on more than one thread: measured at
/// 60k DOF (31 M entries) two threads took longer than one (faer's threads inside small dense
/// blocks), at 300k DOF (299 M) they paid; the limit lies between the two (BENCHMARKS.md,
/// issue 25).
const PARALLEL_FACTOR_MIN_ENTRIES: usize = 100_000_000;

/// Most conjugate-gradient steps of one solve with a single-precision factor.
const MAX_REFINEMENTS: usize = 40;

/// A refinement of a given right-hand side (the static modes) has converged when its
/// correction is below this multiple of double-precision round-off relative to the solution
/// (column-wise, max norm).
const REFINED_TOL: f64 = 8.0 * f64::EPSILON;

/// The same for the columns of the shift-invert operator in the Krylov iteration
/// (docs/theory.md §13.19).
const OPERATOR_TOL: f64 = 1e-10;

/// A column whose last correction is above this relative size after [`MAX_REFINEMENTS`] steps
/// is a failed refinement.
const UNREFINED_LIMIT: f64 = 1e-10;

/// Why the factorisation failed.
#[derive(Debug)]
pub(crate) enum FactorError {
    /// A non-positive pivot.
    NotPositiveDefinite,
    /// Out of memory / index overflow.
    Faer(String),
}

/// The stored entries of L.
enum Values {
    Double(Vec<f64>),
    Single(Vec<f32>),
}

/// The Cholesky factor of K̄ − σM̄ with its symbolic structure.
pub(crate) struct ShiftInvert<'p> {
    symbolic: SymbolicCholesky<usize>,
    values: Values,
    /// Fill-reducing permutation (`perm[k]` = row eliminated k-th), for the supernodal solve.
    perm: Vec<usize>,
    /// K̄ and M̄ for the residuals of the refinement (single precision only).
    pencil: &'p Pencil<'p>,
    sigma: f64,
    /// Refinement solves made (each one more pass over L).
    refinements: AtomicUsize,
    /// Passes over the stored entries of L made by the row-packed solves (forward and backward
    /// each count one).
    passes: AtomicUsize,
    /// Largest relative correction left when a refinement stopped converging, as f64 bits
    /// (0: every solve converged).
    unrefined: AtomicUsize,
    refine_failed: AtomicBool,
    /// Convergence record of the operator columns' refinement (docs/theory.md §13.21).
    profile: std::sync::Mutex<RefinementProfile>,
    /// Most CG steps per solve ([`MAX_REFINEMENTS`]).
    max_steps: usize,
    /// Subtree groups of the elimination tree solved on two threads (docs/theory.md §13.15);
    /// `None` with one thread or a tree without two balanced independent subtrees.
    split: Option<TreeSplit>,
}

impl<'p> ShiftInvert<'p> {
    /// Builds K̄ − σM̄, orders, and factorises it in `precision`; `phase` is told when the
    /// numeric factorisation starts.
    pub(crate) fn new(
        pencil: &'p Pencil<'p>,
        sigma: f64,
        ordering: Ordering,
        precision: FactorPrecision,
        par: Par,
        stats: &mut EigenStats,
        phase: &dyn Fn(EigenPhase),
    ) -> Result<Self, FactorError> {
        let t = Instant::now();
        let a = pencil.shifted_lower(sigma);
        stats.assemble_shifted_seconds += t.elapsed().as_secs_f64();

        let t = Instant::now();
        let (symbolic, ordering_seconds) = symbolic_factor(pencil, &a, ordering, par)?;
        stats.symbolic_seconds += t.elapsed().as_secs_f64();
        stats.ordering_seconds += ordering_seconds;

        phase(EigenPhase::Factorising);
        let t = Instant::now();
        // independent subtrees on the threads of the pool, and the chain above the first fork
        // with threads inside its dense kernels only for a large factor (docs/theory.md §13.15,
        // §13.16)
        let subtrees = par.degree() > 1;
        let numeric_par = if symbolic.len_val() >= PARALLEL_FACTOR_MIN_ENTRIES {
            par
        } else {
            Par::Seq
        };
        stats.numeric_threads = if subtrees {
            par.degree()
        } else {
            numeric_par.degree()
        };
        let par_solve = par;
        let par = numeric_par;
        // a supernodal factor reads the lower triangle in elimination order, built from K̄ and
        // M̄ once the unpermuted one is freed (one copy of it at a time, none inside faer)
        let a = match (symbolic.raw(), symbolic.perm()) {
            (SymbolicCholeskyRaw::Supernodal(_), Some(p)) => {
                drop(a);
                let (fwd, inv) = p.arrays();
                pencil.shifted_lower_in_order(sigma, Some((fwd, inv)))
            }
            _ => a,
        };
        let values = match precision {
            FactorPrecision::Double => {
                Values::Double(numeric_any::<f64>(&symbolic, &a, subtrees, par)?)
            }
            FactorPrecision::SingleRefined => {
                // the lower triangle in single precision; the double one is not needed after it
                let single = SparseColMat::new(
                    a.symbolic()
                        .to_owned()
                        .map_err(|e| FactorError::Faer(format!("{e:?}")))?,
                    a.val().iter().map(|&v| v as f32).collect(),
                );
                match numeric_any::<f32>(&symbolic, &single, subtrees, par) {
                    Ok(v) => Values::Single(v),
                    // K̄ − σM̄ is too close to singular for a single-precision Cholesky (the
                    // near-rigid modes at σ): the double factor, as if asked for
                    Err(FactorError::NotPositiveDefinite) => {
                        drop(single);
                        Values::Double(numeric_any::<f64>(&symbolic, &a, subtrees, par)?)
                    }
                    Err(e) => return Err(e),
                }
            }
        };
        drop(a);
        stats.numeric_seconds += t.elapsed().as_secs_f64();
        stats.factor_nnz = match &values {
            Values::Double(v) => v.len(),
            Values::Single(v) => v.len(),
        };
        stats.factor_bytes = match &values {
            Values::Double(v) => 8 * v.len(),
            Values::Single(v) => 4 * v.len(),
        };
        stats.factor_precision = Some(match &values {
            Values::Double(_) => FactorPrecision::Double,
            Values::Single(_) => FactorPrecision::SingleRefined,
        });
        let perm = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..symbolic.nrows()).collect(),
        };
        let tree = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sym) => tree_split::find(sym),
            _ => None,
        };
        let split = tree.filter(|_| par_solve.degree() > 1);
        stats.split_balance = split.map(|s| s.balance);
        if let SymbolicCholeskyRaw::Supernodal(sym) = symbolic.raw() {
            stats.widest_supernode = (0..sym.n_supernodes())
                .map(|s| sym.supernode_end()[s] - sym.supernode_begin()[s])
                .max()
                .unwrap_or(0);
            stats.factor_flops = factor_cost::factor_flops(sym);
            stats.factor_critical_flops = subtree_factor::critical_path_flops(sym);
            stats.subtree_flops = tree.map(|t| {
                [
                    factor_cost::range_flops(sym, 0..t.a),
                    factor_cost::range_flops(sym, t.a..t.b),
                    factor_cost::range_flops(sym, t.b..sym.n_supernodes()),
                ]
            });
        }
        Ok(Self {
            symbolic,
            values,
            perm,
            pencil,
            sigma,
            refinements: AtomicUsize::new(0),
            passes: AtomicUsize::new(0),
            unrefined: AtomicUsize::new(0),
            refine_failed: AtomicBool::new(false),
            profile: std::sync::Mutex::new(RefinementProfile::default()),
            max_steps: MAX_REFINEMENTS,
            split,
        })
    }

    /// Refinement solves made so far (0 with a double-precision factor).
    pub(crate) fn refinement_solves(&self) -> usize {
        self.refinements.load(AtomicOrdering::Relaxed)
    }

    /// Passes over the stored entries of L made by the supernodal solves so far (a forward and a
    /// backward substitution are two; 0 for a simplicial factor).
    pub(crate) fn factor_passes(&self) -> usize {
        self.passes.load(AtomicOrdering::Relaxed)
    }

    /// How the refinement of the operator columns converged so far (docs/theory.md §13.21).
    pub(crate) fn refinement_profile(&self) -> RefinementProfile {
        *self.profile.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The largest relative correction a refinement stopped at without converging, if any.
    pub(crate) fn unrefined(&self) -> Option<f64> {
        self.refine_failed
            .load(AtomicOrdering::Relaxed)
            .then(|| f64::from_bits(self.unrefined.load(AtomicOrdering::Relaxed) as u64))
    }

    /// rhs ← (K̄ − σM̄)⁻¹ rhs for a block of right-hand sides; with a single-precision factor,
    /// conjugate gradients on K̄ − σM̄ in double precision preconditioned by that factor, one
    /// recurrence per column (docs/theory.md §13.13).
    pub(crate) fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        if matches!(self.values, Values::Double(_)) {
            self.solve_factor(rhs);
            return;
        }
        self.refined_solve(rhs, OPERATOR_TOL);
    }

    /// rhs ← (K̄ − σM̄)⁻¹ rhs to double-precision round-off (given right-hand sides whose
    /// solutions are kept, e.g. the static modes): with a single-precision factor the
    /// refinement stops at [`REFINED_TOL`] instead of [`OPERATOR_TOL`].
    pub(crate) fn solve_exact_in_place(&self, rhs: MatMut<'_, f64>) {
        if matches!(self.values, Values::Double(_)) {
            self.solve_factor(rhs);
            return;
        }
        self.refined_solve(rhs, REFINED_TOL);
    }

    /// q = (K̄ − σM̄) p, `mp` scratch for M̄ p.
    fn apply_shifted(&self, p: MatRef<'_, f64>, mut q: MatMut<'_, f64>, mp: &mut Mat<f64>) {
        self.pencil.apply_stiffness(p, q.rb_mut());
        self.pencil.apply_mass(p, mp.as_mut());
        for j in 0..p.ncols() {
            let qj = col_mut(q.rb_mut(), j);
            for (qi, &mi) in qj.iter_mut().zip(mp.col_as_slice(j)) {
                *qi -= self.sigma * mi;
            }
        }
    }

    /// Preconditioned CG per column, started from x₀ = (L Lᵀ)⁻¹ b, until the update of each
    /// column is below `tol` of it (max norms); only the columns not yet converged are solved
    /// and multiplied at each step. A column that does not get there in [`MAX_REFINEMENTS`]
    /// steps is recorded ([`Self::unrefined`]). The refinement counter counts column solves.
    fn refined_solve(&self, mut rhs: MatMut<'_, f64>, tol: f64) {
        let (n, k) = (rhs.nrows(), rhs.ncols());
        let b = rhs.to_owned();
        let mut x = b.clone();
        self.solve_factor(x.as_mut());
        let mut active: Vec<usize> = (0..k).collect();
        let mut mp = Mat::<f64>::zeros(n, k);
        // r = b − A x, z = (L Lᵀ)⁻¹ r, p = z, for the active columns packed side by side
        let mut q = Mat::<f64>::zeros(n, k);
        self.apply_shifted(x.as_ref(), q.as_mut(), &mut mp);
        let mut r = b;
        r -= &q;
        let mut z = r.clone();
        self.solve_factor(z.as_mut());
        self.refinements.fetch_add(k, AtomicOrdering::Relaxed);
        let mut p = z.clone();
        let mut rz: Vec<f64> = (0..k)
            .map(|c| dot(r.col_as_slice(c), z.col_as_slice(c)))
            .collect();
        let mut change = vec![f64::INFINITY; k];
        // first correction and steps of each column, for the profile
        let mut first = vec![0.0f64; k];
        let mut steps = vec![0usize; k];
        for _ in 0..self.max_steps {
            let na = active.len();
            self.apply_shifted(
                p.as_ref().subcols(0, na),
                q.as_mut().subcols_mut(0, na),
                &mut mp,
            );
            let mut keep = Vec::with_capacity(na);
            for (c, &j) in active.iter().enumerate() {
                let pq = dot(p.col_as_slice(c), q.col_as_slice(c));
                let alpha = rz[c] / pq;
                if !(alpha.is_finite() && pq > 0.0) {
                    // nothing left to reduce (r = 0) or breakdown: keep x as it is
                    if rz[c] == 0.0 {
                        change[j] = 0.0;
                    }
                    continue;
                }
                let xj = col_mut(x.as_mut(), j);
                let (dx, xm) = axpy_max(alpha, p.col_as_slice(c), xj);
                let rc = col_mut(r.as_mut(), c);
                for (ri, &qi) in rc.iter_mut().zip(q.col_as_slice(c)) {
                    *ri -= alpha * qi;
                }
                change[j] = if xm > 0.0 { dx / xm } else { 0.0 };
                if steps[j] == 0 {
                    first[j] = change[j];
                }
                steps[j] += 1;
                if change[j] > tol {
                    keep.push(c);
                }
            }
            if keep.is_empty() {
                break;
            }
            // pack the columns still refining to the front (keep is ascending, keep[i] ≥ i)
            for (i, &c) in keep.iter().enumerate() {
                if i != c {
                    for m in [&mut r, &mut p] {
                        let (front, back) = m.as_mut().split_at_col_mut(c);
                        col_mut(front, i).copy_from_slice(col_mut(back, 0));
                    }
                    rz[i] = rz[c];
                }
            }
            active = keep.iter().map(|&c| active[c]).collect();
            let na = active.len();
            // a block of 2^m columns is one pass over L (3 columns would be 2 + 1): the solve
            // is rounded up to a power of two, the extra columns are not used
            let width = na.next_power_of_two().min(k);
            z.as_mut()
                .subcols_mut(0, na)
                .copy_from(r.as_ref().subcols(0, na));
            self.solve_factor(z.as_mut().subcols_mut(0, width));
            self.refinements.fetch_add(na, AtomicOrdering::Relaxed);
            for (c, rz_c) in rz.iter_mut().enumerate().take(na) {
                let rz_new = dot(r.col_as_slice(c), z.col_as_slice(c));
                let beta = rz_new / *rz_c;
                *rz_c = rz_new;
                let pc = col_mut(p.as_mut(), c);
                for (pi, &zi) in pc.iter_mut().zip(z.col_as_slice(c)) {
                    *pi = zi + beta * *pi;
                }
            }
        }
        rhs.copy_from(&x);
        if tol == OPERATOR_TOL {
            let mut prof = self.profile.lock().unwrap_or_else(|e| e.into_inner());
            prof.record(&first, &change, &steps);
        }
        let worst = change.iter().cloned().fold(0.0, f64::max);
        if worst > UNREFINED_LIMIT {
            self.refine_failed.store(true, AtomicOrdering::Relaxed);
            let old = f64::from_bits(self.unrefined.load(AtomicOrdering::Relaxed) as u64);
            if worst > old {
                self.unrefined
                    .store(worst.to_bits() as usize, AtomicOrdering::Relaxed);
            }
        }
    }

    /// rhs ← (L Lᵀ)⁻¹ rhs with the stored factor, for a block of right-hand sides.
    ///
    /// A supernodal factor goes through the row-packed kernels of [`super::supernodal_solve`]
    /// (at 60k DOF, b = 4: ≈ 50 ms per block against 93 ms with faer's multi-right-hand-side
    /// solve, whose threads did not help either), on two threads when the elimination tree has
    /// two balanced independent subtrees (docs/theory.md §13.15); a simplicial one (small
    /// problems) through faer.
    fn solve_factor(&self, rhs: MatMut<'_, f64>) {
        if let SymbolicCholeskyRaw::Supernodal(sym) = self.symbolic.raw() {
            self.passes.fetch_add(
                super::supernodal_solve::passes_for(rhs.ncols()),
                AtomicOrdering::Relaxed,
            );
            match &self.values {
                Values::Double(values) => SupernodalFactor {
                    symbolic: sym,
                    values,
                    perm: &self.perm,
                    split: self.split,
                }
                .solve_in_place(rhs),
                Values::Single(values) => SupernodalFactor {
                    symbolic: sym,
                    values,
                    perm: &self.perm,
                    split: self.split,
                }
                .solve_in_place(rhs),
            }
            return;
        }
        self.solve_in_place_faer(rhs);
    }

    /// rhs ← (K̄ − σM̄)⁻¹ rhs with faer's own solve (any factor kind).
    fn solve_in_place_faer(&self, mut rhs: MatMut<'_, f64>) {
        let k = rhs.ncols();
        match &self.values {
            Values::Double(values) => {
                let req = self.symbolic.solve_in_place_scratch::<f64>(k, Par::Seq);
                let mut mem = MemBuffer::new(req);
                LltRef::new(&self.symbolic, values).solve_in_place_with_conj(
                    Conj::No,
                    rhs,
                    Par::Seq,
                    MemStack::new(&mut mem),
                );
            }
            Values::Single(values) => {
                // a simplicial (small) factor: solve in single precision on a copy
                let mut single = Mat::<f32>::from_fn(rhs.nrows(), k, |i, j| rhs[(i, j)] as f32);
                let req = self.symbolic.solve_in_place_scratch::<f32>(k, Par::Seq);
                let mut mem = MemBuffer::new(req);
                LltRef::new(&self.symbolic, values).solve_in_place_with_conj(
                    Conj::No,
                    single.as_mut(),
                    Par::Seq,
                    MemStack::new(&mut mem),
                );
                for j in 0..k {
                    for i in 0..rhs.nrows() {
                        rhs[(i, j)] = f64::from(single[(i, j)]);
                    }
                }
            }
        }
    }
}

/// Convergence record of the refined operator columns (docs/theory.md §13.21): per column the
/// relative size of the first CG correction (≈ the relative error e of the single-precision
/// solve x₀) and the mean contraction per step from it to the last one.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct RefinementProfile {
    /// Columns recorded.
    pub columns: usize,
    /// Σ ln(first correction) over the columns with a non-zero one.
    sum_ln_first: f64,
    /// Columns with a non-zero first correction.
    first_columns: usize,
    /// Σ ln(last / first) / (steps − 1) over the columns with two or more steps.
    sum_ln_rate: f64,
    /// Columns with two or more steps and non-zero corrections.
    rate_columns: usize,
    /// Largest first correction.
    pub max_first: f64,
}

impl RefinementProfile {
    /// Adds the columns with first corrections `first`, last corrections `last` and CG steps
    /// `steps`.
    fn record(&mut self, first: &[f64], last: &[f64], steps: &[usize]) {
        for ((&f, &l), &k) in first.iter().zip(last).zip(steps) {
            self.columns += 1;
            if f > 0.0 && f.is_finite() {
                self.sum_ln_first += f.ln();
                self.first_columns += 1;
                self.max_first = self.max_first.max(f);
                if k >= 2 && l > 0.0 && l.is_finite() {
                    self.sum_ln_rate += (l / f).ln() / (k - 1) as f64;
                    self.rate_columns += 1;
                }
            }
        }
    }

    /// Geometric mean of the first corrections relative to the column (≈ e), if any.
    pub(crate) fn first_correction(&self) -> Option<f64> {
        (self.first_columns > 0).then(|| (self.sum_ln_first / self.first_columns as f64).exp())
    }

    /// Geometric mean of the contraction of the correction per CG step (≈ ρ), if any.
    pub(crate) fn rate(&self) -> Option<f64> {
        (self.rate_columns > 0).then(|| (self.sum_ln_rate / self.rate_columns as f64).exp())
    }
}

/// The numeric Cholesky factor on `symbolic` in precision `T`: a supernodal one from `a`, the
/// lower triangle in elimination order, by [`subtree_factor`] (independent subtrees at the same
/// time when `subtrees`); a simplicial one by faer from the unpermuted lower triangle `a`.
fn numeric_any<T>(
    symbolic: &SymbolicCholesky<usize>,
    a: &SparseColMat<usize, T>,
    subtrees: bool,
    par: Par,
) -> Result<Vec<T>, FactorError>
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    let SymbolicCholeskyRaw::Supernodal(sym) = symbolic.raw() else {
        return numeric(symbolic, a, par);
    };
    let values = subtree_factor::factorize(sym, a.as_ref(), subtrees, par)?;
    if values.iter().any(|v| !T::is_finite_impl(v)) {
        return Err(FactorError::NotPositiveDefinite);
    }
    Ok(values)
}

/// The numeric Cholesky factor of `a` (lower triangle) on `symbolic`, in precision `T`.
fn numeric<T>(
    symbolic: &SymbolicCholesky<usize>,
    a: &SparseColMat<usize, T>,
    par: Par,
) -> Result<Vec<T>, FactorError>
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    let mut values = Vec::new();
    values
        .try_reserve_exact(symbolic.len_val())
        .map_err(|_| FactorError::Faer("out of memory for the Cholesky factor".into()))?;
    values.resize(symbolic.len_val(), T::zero_impl());
    let req = symbolic.factorize_numeric_llt_scratch::<T>(par, Default::default());
    let mut mem =
        MemBuffer::try_new(req).map_err(|_| FactorError::Faer("out of memory (scratch)".into()))?;
    symbolic
        .factorize_numeric_llt(
            &mut values,
            a.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|_| FactorError::NotPositiveDefinite)?;
    if values.iter().any(|v| !T::is_finite_impl(v)) {
        return Err(FactorError::NotPositiveDefinite);
    }
    Ok(values)
}

/// Node count from which [`Ordering::Auto`] also tries the multilevel nested dissection
/// (≈ 150k DOF; the 60k-DOF block has 20k nodes, the 300k one 100k).
const MULTILEVEL_MIN_NODES: usize = 50_000;

/// Fill-reducing ordering and symbolic Cholesky of `a` (lower triangle of K̄ − σM̄).
///
/// [`Ordering::Auto`] computes its candidate node orders on one node graph and keeps the one with the
/// smallest node-level factor (exactly 9 × its strict lower part + 6n entries at DOF level, before
/// supernode relaxation), so only one DOF-level symbolic factorisation is done (≈ 0.12 s at 60k).
fn symbolic_factor(
    pencil: &Pencil,
    a: &SparseColMat<usize, f64>,
    ordering: Ordering,
    par: Par,
) -> Result<(SymbolicCholesky<usize>, f64), FactorError> {
    let t = Instant::now();
    let nd = pencil.dofs();
    let node_order = match ordering {
        Ordering::DofAmd => None,
        Ordering::NodeAmd => Some(node_amd(pencil.node_graph().as_ref())?),
        Ordering::NestedDissection => Some(super::ordering::nested_dissection(
            pencil.node_graph().as_ref(),
        )?),
        Ordering::MultilevelDissection => Some(super::multilevel::multilevel_nested_dissection(
            pencil.node_graph().as_ref(),
        )?),
        Ordering::Auto => Some(auto_order(pencil, par)?),
    };
    let ordering_seconds = t.elapsed().as_secs_f64();
    let node_perm = node_order.map(|o| expand_to_dofs(&o));
    let ord = match &node_perm {
        None => SymmetricOrdering::Amd,
        Some((fwd, inv)) => {
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, inv, nd))
        }
    };
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        ord,
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))?;
    Ok((symbolic, ordering_seconds))
}

/// The [`Ordering::Auto`] choice: node AMD, the BFS nested dissection and, from
/// [`MULTILEVEL_MIN_NODES`] on, the multilevel one; the smallest node-level factor wins, ties go
/// to the earlier of that list. With two threads or more the multilevel dissection (the longest)
/// runs beside the other two; the result is the same as on one thread.
fn auto_order(pencil: &Pencil, par: Par) -> Result<Vec<usize>, FactorError> {
    let g = pencil.node_graph();
    let g = g.as_ref();
    let with_fill = |order: Vec<usize>| -> Result<(usize, Vec<usize>), FactorError> {
        Ok((super::ordering::factor_nnz(g, &order)?, order))
    };
    // the multilevel dissection only on large graphs, where it pays for its ordering time
    // (measured, eigen_split: 300k DOF fill −16.5 % against the BFS dissection, numeric factor
    // 53 → 36 s, total 78.6 → 60.2 s; 60k DOF fill −5.9 % against AMD but 0.3 s more ordering
    // for 0.03 s less factor)
    let multilevel = || -> Result<Option<(usize, Vec<usize>)>, FactorError> {
        if g.nrows() >= MULTILEVEL_MIN_NODES {
            Ok(Some(with_fill(
                super::multilevel::multilevel_nested_dissection(g)?,
            )?))
        } else {
            Ok(None)
        }
    };
    let others = || -> Result<[(usize, Vec<usize>); 2], FactorError> {
        Ok([
            with_fill(node_amd(g)?)?,
            with_fill(super::ordering::nested_dissection(g)?)?,
        ])
    };
    let (ml, [amd, bfs]) = if par.degree() > 1 {
        let (ml, others) = rayon::join(multilevel, others);
        (ml?, others?)
    } else {
        let others = others()?;
        (multilevel()?, others)
    };
    // preference on ties: AMD, multilevel, BFS dissection
    let mut best = amd;
    for cand in ml.into_iter().chain([bfs]) {
        if cand.0 < best.0 {
            best = cand;
        }
    }
    Ok(best.1)
}

/// AMD order of the node graph `g` (`fwd[k]` = node eliminated k-th).
fn node_amd(g: SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>, FactorError> {
    let n = g.nrows();
    let mut fwd = vec![0usize; n];
    let mut inv = vec![0usize; n];
    let nnz = g.compute_nnz();
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(n, nnz))
        .map_err(|_| FactorError::Faer("out of memory (ordering)".into()))?;
    amd::order(
        &mut fwd,
        &mut inv,
        g,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))?;
    Ok(fwd)
}

/// Node permutation (`fwd[k]` = k-th node) to (forward, inverse) DOF permutations.
fn expand_to_dofs(fwd: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n = fwd.len();
    let mut fwd3 = vec![0usize; 3 * n];
    let mut inv3 = vec![0usize; 3 * n];
    for (k, &node) in fwd.iter().enumerate() {
        for c in 0..3 {
            fwd3[3 * k + c] = 3 * node + c;
            inv3[3 * node + c] = 3 * k + c;
        }
    }
    (fwd3, inv3)
}

/// Column `j` of a column-major matrix with contiguous columns (every matrix of the
/// refinement is an owned `Mat`).
fn col_mut(m: MatMut<'_, f64>, j: usize) -> &mut [f64] {
    m.col_mut(j)
        .try_as_col_major_mut()
        .expect("owned matrices have contiguous columns")
        .as_slice_mut()
}

/// aᵀb.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // four partial sums: the loop vectorises
    let mut acc = [0.0f64; 4];
    let (ac, ar) = a.split_at(a.len() / 4 * 4);
    let (bc, br) = b.split_at(ac.len());
    for (x, y) in ac.chunks_exact(4).zip(bc.chunks_exact(4)) {
        for ((s, &xl), &yl) in acc.iter_mut().zip(x).zip(y) {
            *s += xl * yl;
        }
    }
    let tail: f64 = ar.iter().zip(br).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// x ← x + α p; returns (max|α p|, max|x|) after the update.
fn axpy_max(alpha: f64, p: &[f64], x: &mut [f64]) -> (f64, f64) {
    let (mut dx, mut xm) = (0.0f64, 0.0f64);
    for (xi, &pi) in x.iter_mut().zip(p) {
        let step = alpha * pi;
        *xi += step;
        dx = dx.max(step.abs());
        xm = xm.max(xi.abs());
    }
    (dx, xm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    /// A chain of `n` nodes, springs of stiffness 1e3 between neighbours in each direction and
    /// 1 to ground at node 0; unit nodal masses (K̄ SPD).
    fn chain(n: usize) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
        let mut t = Vec::new();
        for a in 0..n {
            for d in 0..3 {
                let i = 3 * a + d;
                let mut diag = if a == 0 { 1.0 } else { 0.0 };
                if a > 0 {
                    diag += 1e3;
                    t.push(Triplet::new(i, i - 3, -1e3));
                }
                if a + 1 < n {
                    diag += 1e3;
                    t.push(Triplet::new(i, i + 3, -1e3));
                }
                t.push(Triplet::new(i, i, diag));
            }
        }
        let k = SparseColMat::try_new_from_triplets(3 * n, 3 * n, &t).unwrap();
        let m: Vec<_> = (0..n).map(|a| Triplet::new(a, a, 1.0)).collect();
        (k, SparseColMat::try_new_from_triplets(n, n, &m).unwrap())
    }

    fn solve(si: &ShiftInvert, n: usize) -> Mat<f64> {
        let mut x = Mat::from_fn(3 * n, 3, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        si.solve_in_place(x.as_mut());
        x
    }

    /// The profile's means by hand: a column 1e-3 → 1e-9 in 4 steps contracts by 1e-2 per step.
    #[test]
    fn refinement_profile_means_by_hand() {
        let mut p = RefinementProfile::default();
        p.record(&[1e-3, 1e-5], &[1e-9, 1e-11], &[4, 1]);
        assert_eq!(p.columns, 2);
        assert!((p.first_correction().unwrap() - 1e-4).abs() < 1e-16);
        assert!((p.rate().unwrap() - 1e-2).abs() < 1e-14);
        assert_eq!(p.max_first, 1e-3);
    }

    #[test]
    fn refined_single_solve_is_the_double_one_and_a_stalled_one_is_recorded() {
        let n = 40;
        let (k, m) = chain(n);
        let pencil = Pencil::new(&k, &m);
        let mut stats = EigenStats::default();
        let new = |p, stats: &mut EigenStats| {
            ShiftInvert::new(
                &pencil,
                -0.5,
                Ordering::NodeAmd,
                p,
                Par::Seq,
                stats,
                &|_| {},
            )
            .ok()
            .unwrap()
        };
        let double = new(FactorPrecision::Double, &mut stats);
        let mut single = new(FactorPrecision::SingleRefined, &mut stats);
        let (xd, xs) = (solve(&double, n), solve(&single, n));
        // an operator column: refined until the correction is below OPERATOR_TOL of it, so
        // its error is the next, smaller correction
        let diff = (&xd - &xs).norm_max() / xd.norm_max();
        assert!(diff < OPERATOR_TOL, "{diff:e}");
        assert!(single.refinement_solves() > 0);
        assert_eq!(single.unrefined(), None);
        // the three operator columns are in the profile, with a first correction of the size
        // of single-precision round-off (docs/theory.md §13.21) and a contraction below 1
        let prof = single.refinement_profile();
        assert_eq!(prof.columns, 3);
        let e = prof.first_correction().unwrap();
        assert!(e > 1e-12 && e < 1e-3, "{e:e}");
        assert!(prof.rate().is_none_or(|r| r < 1.0));
        assert_eq!(double.refinement_profile().columns, 0);
        // a given right-hand side: refined to double-precision round-off
        let mut xe = Mat::from_fn(3 * n, 3, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0);
        single.solve_exact_in_place(xe.as_mut());
        let diff = (&xd - &xe).norm_max() / xd.norm_max();
        assert!(diff < 1e-13, "{diff:e}");
        assert_eq!(single.unrefined(), None);
        // no CG step allowed: the single-precision solve alone is recorded as not refined
        single.max_steps = 0;
        let _ = solve(&single, n);
        let left = single.unrefined().expect("a stalled solve is recorded");
        assert!(left > 1e-10, "{left:e}");
        let msg = super::super::unrefined_error(left).to_string();
        assert!(
            msg.contains("does not refine to double precision")
                && msg.contains("use the double-precision factor"),
            "{msg}"
        );
    }
}
