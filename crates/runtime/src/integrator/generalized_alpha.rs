//! Generalized-α (Arnold & Brüls 2007, Chung–Hulbert parameters from ρ∞) for the index-3 DAE
//! `M(q) q̈ = f − J̃ᵀ λ̃`, `g̃(q) = 0`, with Newton on the unknowns (q̈_{n+1}, λ̃_{n+1}):
//!
//! ```text
//! q_{n+1} = q̂ + β' h² q̈_{n+1},   q̇_{n+1} = v̂ + γ' h q̈_{n+1},
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n
//! ```
//!
//! The constraint rows are divided by β' h², so the iteration matrix
//! `[M + γ' h C + β' h² K, J̃ᵀ; J̃, 0]` has O(1) blocks (docs/theory.md §16.3). Modified Newton
//! keeps the factorised matrix across iterations and steps while the contraction is good, and
//! refreshes it otherwise; a step that still fails is redone as two half steps (recursively).

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use super::amg::MAX_CG_ITERATIONS;
use super::broyden::BroydenUpdates;
use super::dense_lu::DenseLu;
use super::linear::{
    body_blocks_first, bordered_dense, system_solve, BodyAxes, Factor, SolvePath, SparseCache,
};
use super::refresh::stale_matrix_refresh;

use super::{InternalConstraints, JacobianMode, Settings, State, Stats};
use crate::error::RuntimeError;
use crate::system::{ConstraintSet, ConstraintWork, System};

/// Contraction of a kept (stale) dense iteration matrix above which it is refreshed. Measured on
/// the bundled pendulum (instructions of the whole run, 16 modes): 0.5 → 4.04 Newton iterations
/// per step and 19 factorisations; 0.1 → 3.40 and 41, 14 % fewer instructions (a refresh of the
/// 29 × 29 matrix costs about three iterations; 0.02 → 2.95 and 118, no gain).
const REFRESH_RATE_DENSE: f64 = 0.1;

/// The same for the sparse (bordered) solve, whose refresh is a sparse LU of the FE-sized block,
/// and for dense systems above [`DENSE_SMALL`] unknowns: kept as long as it still contracts by
/// half per iteration.
const REFRESH_RATE_SPARSE: f64 = 0.5;

/// Dense iteration matrices up to this many unknowns are refreshed at [`REFRESH_RATE_DENSE`];
/// larger ones (a GCMS body: hundreds of coordinates, an O(n³) LU and inverse per refresh) at
/// [`REFRESH_RATE_SPARSE`]. Measured on the bundled pendulum with a 99-field GCMS body (≈ 300
/// unknowns with the joint rows, 1000 steps): 0.1 → 735 refreshes, 3.66 Newton iterations per step, 8.8 s; 0.5 →
/// 281, 4.47, 3.7 s; 0.9 → 197, 5.07 and 8 rejected steps, 2.8 s.
const DENSE_SMALL: usize = 100;

/// Generalized-α integrator with its auxiliary acceleration and cached iteration matrix.
///
/// A clone is a snapshot of the integrator's history: the auxiliary accelerations a_n (the
/// α-history), the kept factorised iteration matrix (shared, it is never changed in place) and
/// the step it was made for, the coordinates before the last step (the extrapolating
/// predictor) and the counters. Stepping a clone from a clone of the same state gives the same
/// step bit for bit (crate::simulation's save and restore).
pub struct GeneralizedAlpha {
    settings: Settings,
    alpha_m: f64,
    alpha_f: f64,
    beta: f64,
    gamma: f64,
    aux: DVector<f64>,
    lu: Option<Arc<Factor>>,
    sparse: SparseCache,
    lu_step: f64,
    scales: DVector<f64>,
    stats: Stats,
    work: Option<Work>,
    /// Coordinates q_{n−1} before the last accepted step and that step's size (s), for the
    /// position-extrapolating predictor.
    previous: Option<(DVector<f64>, f64)>,
    /// Rank-one updates of the kept matrix (docs/theory.md §16.23), dropped at each refresh.
    broyden: BroydenUpdates,
}

impl Clone for GeneralizedAlpha {
    fn clone(&self) -> Self {
        GeneralizedAlpha {
            settings: self.settings.clone(),
            alpha_m: self.alpha_m,
            alpha_f: self.alpha_f,
            beta: self.beta,
            gamma: self.gamma,
            aux: self.aux.clone(),
            lu: self.lu.clone(),
            sparse: self.sparse.detached(),
            lu_step: self.lu_step,
            scales: self.scales.clone(),
            stats: self.stats,
            // scratch buffers only: every field is written before it is read in a step
            work: None,
            previous: self.previous.clone(),
            broyden: self.broyden.clone(),
        }
    }
}

struct Failure {
    error: f64,
    not_finite: Option<(usize, f64, &'static str)>,
    /// Index of the largest Newton error: a coordinate (< n) or n + constraint row.
    worst: Option<usize>,
    /// The attempt used a kept matrix only (no refresh): worth one retry with a fresh one.
    stale: bool,
}

impl GeneralizedAlpha {
    /// An integrator for `system` starting at `start` (whose accelerations should be consistent,
    /// see [`super::initial_accelerations`]).
    pub fn new(settings: Settings, system: &System, start: &State) -> GeneralizedAlpha {
        let solver = settings.linear_solver;
        let r = settings.rho_inf.clamp(0.0, 1.0);
        let alpha_m = (2.0 * r - 1.0) / (r + 1.0);
        let alpha_f = r / (r + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        let broyden = BroydenUpdates::new(
            settings.broyden_updates,
            system.n_coordinates() + system.n_constraints(),
        );
        GeneralizedAlpha {
            settings,
            alpha_m,
            alpha_f,
            beta,
            gamma,
            aux: start.a.clone(),
            lu: None,
            sparse: SparseCache::new(solver),
            lu_step: 0.0,
            scales: system.coordinate_scales(),
            stats: Stats::default(),
            work: None,
            previous: None,
            broyden,
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> Stats {
        let (iterations, _, unconverged) = self.sparse.cg_counts();
        Stats {
            linear_iterations: iterations,
            linear_unconverged: unconverged,
            ..self.stats
        }
    }

    /// The parameters (α_m, α_f, β, γ).
    pub fn parameters(&self) -> (f64, f64, f64, f64) {
        (self.alpha_m, self.alpha_f, self.beta, self.gamma)
    }

    /// Advances `state` by one step of `settings.step` (halving internally if Newton fails).
    /// It does not read `settings.end_time`: it steps past it if called (the caller stops).
    pub fn step(&mut self, system: &System, state: &mut State) -> Result<(), RuntimeError> {
        let h = self.settings.step;
        self.advance(system, state, h, 0)
    }

    /// One attempt of a whole step, without halving: `state` is unchanged if it fails
    /// (crate::joint::singular checks a failed attempt for a singular position).
    pub fn try_step(&mut self, system: &System, state: &mut State) -> Result<(), RuntimeError> {
        let h = self.settings.step;
        self.advance(system, state, h, self.settings.max_halvings)
    }

    /// Whether a failed step may be halved (`max_step_halvings` > 0).
    pub fn can_halve(&self) -> bool {
        self.settings.max_halvings > 0
    }

    /// The step after a failed [`GeneralizedAlpha::try_step`]: two half steps, halving further
    /// as [`GeneralizedAlpha::step`] does.
    pub fn step_halved(&mut self, system: &System, state: &mut State) -> Result<(), RuntimeError> {
        let h = 0.5 * self.settings.step;
        self.advance(system, state, h, 1)?;
        self.advance(system, state, h, 1)
    }

    /// The settings of the run.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The system's constraint rows changed (rows suspended or restored at a singular
    /// position): the kept matrix and the buffers are dropped.
    pub fn rows_changed(&mut self) {
        self.lu = None;
        self.work = None;
        self.sparse = SparseCache::new(self.settings.linear_solver);
    }

    fn advance(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
        depth: u32,
    ) -> Result<(), RuntimeError> {
        let mut w = match self.work.take() {
            Some(w) if w.fits(system) => w,
            _ => Work::new(system),
        };
        let mut result = self.attempt(system, state, h, &mut w);
        if result.as_ref().is_err_and(|f| f.stale) {
            // a kept matrix that did not converge is no reason to halve the step: retry it with
            // a fresh matrix first (docs/theory.md §18.11)
            self.lu = None;
            result = self.attempt(system, state, h, &mut w);
        }
        if result.is_ok() {
            if w.has_linear_predictor {
                match &mut self.previous {
                    Some((q, hp)) if q.len() == state.q.len() => {
                        q.copy_from(&state.q);
                        *hp = h;
                    }
                    _ => self.previous = Some((state.q.clone(), h)),
                }
            }
            state.time += h;
            state.q.copy_from(&w.q);
            state.v.copy_from(&w.v);
            state.a.copy_from(&w.x);
            state.lambda.copy_from(&w.lam);
            self.aux.copy_from(&w.aux);
        }
        self.work = Some(w);
        match result {
            Ok(()) => {
                self.stats.steps += 1;
                Ok(())
            }
            Err(fail) => {
                self.stats.rejected_steps += 1;
                self.lu = None;
                if depth >= self.settings.max_halvings {
                    if let Some((k, value, what)) = fail.not_finite {
                        let b = system
                            .body_of_coordinate(k.min(system.n_coordinates().saturating_sub(1)));
                        let body = system.body_name(b).to_string();
                        return Err(RuntimeError::NotFinite {
                            time: state.time,
                            body,
                            what: what.to_string(),
                            value,
                        });
                    }
                    return Err(RuntimeError::Divergence {
                        worst: fail.worst.map_or("an unknown place".to_string(), |k| {
                            system.describe_unknown(k)
                        }),
                        time: state.time,
                        step: h,
                        halvings: depth,
                        error: fail.error,
                        hint: match self.sparse.cg_counts() {
                            (_, _, u) if u > 0 => format!(
                                "{u} iterative linear solves stopped above their tolerance \
                                 (CG iteration limit {MAX_CG_ITERATIONS}): set \
                                 [simulation.newton] linear_solver = \"direct\", or reduce the step"
                            ),
                            _ => super::stall_hint::divergence_hint(
                                fail.error,
                                self.settings.tolerance,
                            ),
                        },
                    });
                }
                self.advance(system, state, 0.5 * h, depth + 1)?;
                self.advance(system, state, 0.5 * h, depth + 1)
            }
        }
    }

    /// Factorises the iteration matrix `[M + γ' h C + β' h² K, J̃ᵀ; J̃, 0]` at the current
    /// iterate (bordered sparse when a body is stored sparsely, block-sparse for systems of
    /// many small bodies, `linear::plan::system_solve`; the finite-difference Jacobian is
    /// available on dense systems only, and keeps them dense). `c` holds the scaled
    /// constraints at (t, q, q̇).
    #[allow(clippy::too_many_arguments)] // the Newton state of one attempt, passed as is
    fn factor(
        &mut self,
        system: &System,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        x: &DVector<f64>,
        c: &ConstraintSet,
        h: f64,
        bp: f64,
        gp: f64,
    ) -> Option<Factor> {
        let path = system_solve(system, self.settings.system_solve);
        let n = system.n_coordinates();
        // the velocity-level body rows J q̇ / (γ'h) also move with q = q̂ + β'h² x
        // (docs/theory.md §16.7)
        let rate: Vec<(usize, usize, f64)> = if path != SolvePath::Bordered
            && self.settings.body_axes
            && self.settings.internal_constraints == InternalConstraints::Stabilized
        {
            system
                .body_rate_jacobian(q.as_slice(), v.as_slice())
                .into_iter()
                .map(|(row, col, d)| (n + row, col, d * bp * h / gp))
                .collect()
        } else {
            Vec::new()
        };
        let analytic = self.settings.jacobian == JacobianMode::Analytic;
        let in_body_axes = self.settings.body_axes && !system.body_axes_frames().is_empty();
        if analytic && body_blocks_first(system, self.settings.system_solve, in_body_axes) {
            let f = self.sparse.factor_body_blocks(
                system,
                t,
                q.as_slice(),
                v.as_slice(),
                c,
                [1.0, gp * h, bp * h * h],
                &rate,
            );
            if f.is_some() {
                return f;
            }
        }
        if path == SolvePath::BlockSparse && analytic {
            return self.sparse.factor_block_sparse(
                system,
                t,
                q.as_slice(),
                v.as_slice(),
                c,
                [1.0, gp * h, bp * h * h],
                &rate,
            );
        }
        if path == SolvePath::Bordered {
            return self.sparse.factor(
                system,
                t,
                q.as_slice(),
                v.as_slice(),
                c,
                [1.0, gp * h, bp * h * h],
            );
        }
        let s11 = match self.settings.jacobian {
            JacobianMode::Analytic => {
                let mut m = DMatrix::zeros(n, n);
                system.mass(q.as_slice(), &mut m);
                let mut k = DMatrix::zeros(n, n);
                let mut cm = DMatrix::zeros(n, n);
                system.tangent(t, q.as_slice(), v.as_slice(), &mut k, &mut cm);
                m + cm * (gp * h) + k * (bp * h * h)
            }
            JacobianMode::FiniteDifference => {
                // ∂/∂q̈ of M(q(q̈)) q̈ − f(q(q̈), q̇(q̈)) by central differences.
                let mut out = DMatrix::zeros(n, n);
                let r1 = |dx: &DVector<f64>| {
                    let xx = x + dx;
                    let qq = q + &xx * (bp * h * h) - x * (bp * h * h);
                    let vv = v + &xx * (gp * h) - x * (gp * h);
                    let mut m = DMatrix::zeros(n, n);
                    system.mass(qq.as_slice(), &mut m);
                    let mut f = vec![0.0; n];
                    system.forces(t, qq.as_slice(), vv.as_slice(), &mut f);
                    m * &xx - DVector::from_vec(f)
                };
                for j in 0..n {
                    let eps = 1e-6 * (1.0 + x[j].abs());
                    let mut d = DVector::zeros(n);
                    d[j] = eps;
                    let col = (r1(&d) - r1(&(-&d))) / (2.0 * eps);
                    out.set_column(j, &col);
                }
                out
            }
        };
        let mut s = bordered_dense(&s11, c);
        for &(row, col, d) in &rate {
            s[(row, col)] += d;
        }
        let lu = DenseLu::new(&s).with_inverse();
        // kept in body axes where the bodies allow it (docs/theory.md §16.7)
        match BodyAxes::new(&system.body_axes_frames(), q.as_slice()) {
            Some(axes) if self.settings.body_axes => Some(Factor::DenseBodyAxes(lu, axes)),
            _ => Some(Factor::Dense(lu)),
        }
    }

    /// One step of size `h` from `state`; on success the new state is in the workspace (`w.q`,
    /// `w.v`, `w.x` = q̈, `w.lam`, `w.aux`). Phases: predictor, Newton iterations (evaluate,
    /// factorise when needed, solve, increment and convergence test), finish.
    fn attempt(
        &mut self,
        system: &System,
        state: &State,
        h: f64,
        w: &mut Work,
    ) -> Result<(), Failure> {
        let (am, af) = (self.alpha_m, self.alpha_f);
        let bp = self.beta * (1.0 - af) / (1.0 - am);
        let gp = self.gamma * (1.0 - af) / (1.0 - am);
        self.predict(state, h, w);
        // a kept matrix whose refresh is cheap (rotated S₀ of acf / linear bodies: only the
        // rotations and the border) is refreshed at every step: measured on the 5k bench-full
        // scene, 4.5 instead of 6.4 Newton iterations per step (the rotation and constraint
        // Jacobian of an older step slow the modified Newton)
        let cheap = self.lu.as_deref().is_some_and(Factor::refreshes_cheaply);
        if self.lu.is_none() || self.lu_step != h || !self.settings.modified_newton || cheap {
            self.lu = None;
        }
        self.broyden.new_attempt();
        let pass = self.pass(
            system,
            state.time + h,
            bp * h * h,
            gp * h,
            w.c.residual.len(),
        );
        let mut linear_residual = self.extrapolated_residual(system, state, h, w, &pass);
        let n = system.n_coordinates();
        let sparse = system.is_sparse();
        let mut fresh = false;
        let mut prev_err = f64::INFINITY;
        let mut prev_rate = 0.0;
        let mut prev_residual = f64::INFINITY;
        let mut worst: Option<usize> = None;
        for it in 0..self.settings.max_iterations {
            w.evaluate(system, &pass);
            if let Some(linear) = linear_residual.take() {
                if linear < w.r.norm() {
                    w.x.copy_from(&w.x_linear);
                    w.evaluate(system, &pass);
                    self.stats.linear_predictors += 1;
                }
            }
            not_finite_residual(w, n).map_err(|f| Failure { stale: !fresh, ..f })?;
            if self.lu.is_none() {
                // the constraint Jacobian of the iterate, in the attempt's own buffers
                system.constraints_into(
                    pass.t,
                    w.q.as_slice(),
                    w.v.as_slice(),
                    &mut w.cwork,
                    &mut w.c,
                );
                self.lu = self
                    .factor(system, pass.t, &w.q, &w.v, &w.x, &w.c, h, bp, gp)
                    .map(Arc::new);
                if self.lu.is_none() {
                    return Err(Failure {
                        error: f64::INFINITY,
                        not_finite: None,
                        worst: None,
                        stale: false,
                    });
                }
                self.lu_step = h;
                self.stats.factorizations += 1;
                self.broyden.clear();
                fresh = true;
            }
            self.solve_increment(w, n)
                .map_err(|f| Failure { stale: !fresh, ..f })?;
            if self.broyden.enabled() {
                self.broyden.update_increment(w.delta.as_mut_slice());
            }
            self.stats.newton_iterations += 1;
            let (err, worst_at) = self.apply_increment(w, &pass, n, h);
            worst = Some(worst_at);
            if !err.is_finite() {
                return Err(Failure {
                    error: err,
                    not_finite: None,
                    worst,
                    stale: !fresh,
                });
            }
            let rate = err / prev_err;
            // converged when the last increment is below the tolerance (measured: stopping on the
            // contraction estimate κ/(1−κ)·|Δ| ≤ tol saves 22 % of the iterations but lets Newton's
            // error spoil the integrator's second-order convergence in tests/free_flight.rs; using
            // it after the second increment only saved 0.5 % on the bundled pendulum and let the
            // reduced-vs-full free flight of ffrf_full_tests.rs differ by 3.5e-7 instead of 4e-15;
            // on the slider-crank and the chain it saves iterations only by accepting a larger
            // Newton error, at equal accuracy none: docs/theory.md §16.16)
            if err <= 1.0 {
                self.finish(system, state, w, &pass);
                return Ok(());
            }
            // a fresh matrix whose increment grows diverges only if the residual it came from
            // grew too: increments can grow while the residual still falls by orders of
            // magnitude when the matrix is nearly singular in one direction (a frame attached
            // to a clamped face, rotated against the elastic coordinates,
            // docs/theory.md §18.10; measured on the 64-mode soft hinged beam of
            // crates/runtime/tests/study_beam.rs: increments 1.6e3 → 1.8e3 tolerances while the
            // residual fell 0.21 → 2.5e-4; the step then converged instead of being halved)
            let residual = w.r.norm();
            let residual_grew = residual >= prev_residual;
            prev_residual = residual;
            if fresh && it > 1 && rate > 1.0 && residual_grew {
                return Err(Failure {
                    error: err,
                    not_finite: None,
                    worst,
                    stale: !fresh,
                });
            }
            let refresh_at = if sparse || w.r.len() > DENSE_SMALL {
                REFRESH_RATE_SPARSE
            } else {
                REFRESH_RATE_DENSE
            };
            let remaining = self.settings.max_iterations.saturating_sub(it + 1);
            if !fresh && stale_matrix_refresh(err, [rate, prev_rate], refresh_at, remaining) {
                // stale matrix converges too slowly, or too slowly to finish within this
                // attempt (docs/theory.md §18.11): refresh on the next iteration
                self.lu = None;
            }
            prev_err = err;
            prev_rate = rate;
        }
        Err(Failure {
            error: prev_err,
            not_finite: None,
            worst,
            stale: !fresh,
        })
    }

    /// The predictor q̂, v̂ of the step and Newton's start q̈_{n+1} = q̈_n, λ̃_{n+1} = λ̃_n
    /// (linear extrapolation was measured: no fewer iterations, the predictor error is
    /// dominated by the numerically damped high modes).
    fn predict(&self, state: &State, h: f64, w: &mut Work) {
        let (am, af, b, g) = (self.alpha_m, self.alpha_f, self.beta, self.gamma);
        let (q, v, a) = (state.q.as_slice(), state.v.as_slice(), state.a.as_slice());
        let (qhat, vhat) = (w.qhat.as_mut_slice(), w.vhat.as_mut_slice());
        let outs = qhat.iter_mut().zip(vhat.iter_mut());
        let ins = q.iter().zip(v).zip(a.iter().zip(self.aux.as_slice()));
        for ((qh, vh), ((q, v), (a, aux))) in outs.zip(ins) {
            let c1 = (a * af - aux * am) / (1.0 - am);
            *qh = q + v * h + aux * (h * h * (0.5 - b)) + c1 * (h * h * b);
            *vh = v + aux * (h * (1.0 - g)) + c1 * (h * g);
        }
        w.x.copy_from(&state.a);
        w.lam.copy_from(&state.lambda);
    }

    /// What the residual evaluations of one attempt share, for `nc` constraint rows.
    fn pass(&self, system: &System, t: f64, bh2: f64, gh: f64, nc: usize) -> Pass {
        let stabilized = self.settings.internal_constraints == InternalConstraints::Stabilized;
        let n_body = system.n_body_constraints();
        // at ρ∞ = 1 the joint rows are solved on velocity level too (index 2) and their
        // positions projected after the step: index-3 rows are not damped there, and their
        // multipliers grew without bound over long runs (docs/stability.md, long-hinged-pendulum)
        let velocity_joints = stabilized && self.settings.rho_inf >= 1.0 && nc > n_body;
        let nb = if velocity_joints {
            nc
        } else if stabilized {
            n_body
        } else {
            0
        };
        Pass {
            t,
            bh2,
            gh,
            stabilized,
            velocity_joints,
            nb,
            n_body,
        }
    }

    // Newton starts at q̈_{n+1} = q̈_n (constant acceleration), except that the absolute nodal
    // coordinates of acf / linear FEM bodies start at the positions extrapolated from the
    // last two steps, q_{n+1} = q_n + (h / h_{n−1}) (q_n − q_{n−1}) (q_n + h q̇_n in the first
    // step), when that start has the smaller residual (one more residual evaluation per
    // step). The stiffest local modes of a solid mesh ring under a suddenly applied load:
    // their positions stay near the static response, but generalized-α's accelerations and
    // velocities of them change sign from step to step, so constant acceleration (or
    // q_n + h q̇_n) puts a point-loaded node centimetres off, and acf's co-rotated force
    // converges slowly from there. Measured (docs/runtime.md, bench-full, 200 N on one tip
    // node): acf 60k DOF 150 → 30 Newton iterations in 10 steps and 13 → 0 rejected substeps
    // (q_n + h q̇_n: 94 and 5); 5k 140 → 90 in 30 steps. The smooth swing of
    // tests/formulations.rs keeps its 2.1 per step (the extrapolated start always: 3.0).
    // For ffrf-full (elastic coordinates in the body frame) it never helped (bench-full
    // 96 → 97, spinning block 5.7 → 5.9 per step), so it is not offered there.
    /// Sets `w.x_linear` to that start and returns its residual norm, if it is offered.
    fn extrapolated_residual(
        &self,
        system: &System,
        state: &State,
        h: f64,
        w: &mut Work,
        pass: &Pass,
    ) -> Option<f64> {
        if !(w.has_linear_predictor && self.settings.extrapolated_predictor) {
            return None;
        }
        let n = state.q.len();
        let prev = self.previous.as_ref().filter(|(q, _)| q.len() == n);
        for i in 0..n {
            w.x_linear[i] = if w.linear_mask[i] {
                let target = match prev {
                    Some((qp, hp)) => state.q[i] + (state.q[i] - qp[i]) * (h / hp),
                    None => state.q[i] + state.v[i] * h,
                };
                (target - w.qhat[i]) / pass.bh2
            } else {
                state.a[i]
            };
        }
        std::mem::swap(&mut w.x, &mut w.x_linear);
        w.evaluate(system, pass);
        let r = w.r.norm();
        std::mem::swap(&mut w.x, &mut w.x_linear);
        Some(r)
    }

    /// Solves the kept matrix for the increment `w.delta` = −[S J̃ᵀ; J̃ 0]⁻¹ r.
    fn solve_increment(&self, w: &mut Work, n: usize) -> Result<(), Failure> {
        for (d, r) in w.delta.as_mut_slice().iter_mut().zip(w.r.as_slice()) {
            *d = -r;
        }
        let solved = self
            .lu
            .as_ref()
            .is_some_and(|lu| lu.solve_at(w.q.as_slice(), &mut w.delta));
        if solved {
            return Ok(());
        }
        let column = self.lu.as_deref().and_then(Factor::non_finite_column);
        Err(Failure {
            error: f64::INFINITY,
            not_finite: column.map(|k| {
                let what = if k < n {
                    "the iteration matrix (mass, forces' derivatives)"
                } else {
                    "the iteration matrix (constraint Jacobian)"
                };
                (k.min(n.saturating_sub(1)), f64::INFINITY, what)
            }),
            worst: column,
            stale: false,
        })
    }

    /// Adds the increment to q̈ and λ̃ and returns Newton's error (≤ 1: converged) and where it
    /// is largest: the increment mapped to the coordinates (β'h² Δq̈) against `tolerance ×
    /// scale`, the scaled position residuals and J̃ q̇ of the velocity-level rows.
    fn apply_increment(&self, w: &mut Work, pass: &Pass, n: usize, h: f64) -> (f64, usize) {
        let tol = self.settings.tolerance;
        let mut err = 0.0f64;
        let mut worst_at = 0;
        let inv_tol = 1.0 / tol;
        let (x, delta) = (w.x.as_mut_slice(), &w.delta.as_slice()[..n]);
        for (i, ((x, dx), s)) in x
            .iter_mut()
            .zip(delta)
            .zip(self.scales.as_slice())
            .enumerate()
        {
            *x += dx;
            let e = (pass.bh2 * dx).abs() * inv_tol / s;
            if e > err {
                err = e;
                worst_at = i;
            }
        }
        let nc = w.lam.len();
        for (l, d) in w
            .lam
            .as_mut_slice()
            .iter_mut()
            .zip(&w.delta.as_slice()[n..n + nc])
        {
            *l += d;
        }
        // velocity-level joint rows are projected after the step: their positions are not tested
        let tested = if pass.velocity_joints {
            pass.n_body
        } else {
            nc
        };
        for (i, g) in w.g[..tested].iter().enumerate() {
            let e = g.abs() / tol;
            if e > err {
                err = e;
                worst_at = n + i;
            }
        }
        for (i, jv) in w.jv[..pass.nb].iter().enumerate() {
            let e = (jv * h).abs() / tol;
            if e > err {
                err = e;
                worst_at = n + i;
            }
        }
        (err, worst_at)
    }

    /// The converged step: positions and velocities from q̈, the drift measure, the joint
    /// projection of velocity-level rows, the auxiliary acceleration.
    fn finish(&mut self, system: &System, state: &State, w: &mut Work, pass: &Pass) {
        let (am, af) = (self.alpha_m, self.alpha_f);
        w.set_position(system, pass.bh2, pass.gh, pass.stabilized);
        // drift measure: the residual of the last evaluation (before the final increment, which
        // is below the tolerance)
        let cmax = w.g.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        self.stats.max_constraint = self.stats.max_constraint.max(cmax);
        if pass.velocity_joints {
            w.project_joints(system, pass.t, pass.n_body, &self.scales);
        }
        let (aux, x, a) = (w.aux.as_mut_slice(), w.x.as_slice(), state.a.as_slice());
        for (((y, x), a), old) in aux.iter_mut().zip(x).zip(a).zip(self.aux.as_slice()) {
            *y = (x * (1.0 - af) + a * af - old * am) / (1.0 - am);
        }
    }
}

/// A non-finite residual ends the attempt, naming the coordinate or constraint row.
fn not_finite_residual(w: &Work, n: usize) -> Result<(), Failure> {
    let Some(k) = w.r.as_slice().iter().position(|z| !z.is_finite()) else {
        return Ok(());
    };
    Err(Failure {
        error: f64::INFINITY,
        worst: None,
        stale: false,
        not_finite: Some((
            k.min(n.saturating_sub(1)),
            w.r[k],
            if k < n {
                "the force or mass"
            } else {
                "a constraint"
            },
        )),
    })
}

/// What one Newton attempt's residual evaluations share.
struct Pass {
    /// Time t_{n+1}, s.
    t: f64,
    /// β' h² and γ' h.
    bh2: f64,
    gh: f64,
    stabilized: bool,
    velocity_joints: bool,
    /// Constraint rows solved on velocity level.
    nb: usize,
    /// Body-internal constraint rows (they come first).
    n_body: usize,
}

/// The buffers of one Newton solve, sized for one system and reused across steps.
pub(crate) struct Work {
    /// Predicted coordinates and velocities q̂, v̂.
    qhat: DVector<f64>,
    vhat: DVector<f64>,
    /// Iterate q, q̇ (from q̈ = x).
    q: DVector<f64>,
    v: DVector<f64>,
    /// Accelerations q̈ and scaled multipliers λ̃ being solved for.
    x: DVector<f64>,
    lam: DVector<f64>,
    /// Auxiliary acceleration of the converged step.
    aux: DVector<f64>,
    /// Residual and increment (n + constraint rows).
    r: DVector<f64>,
    delta: DVector<f64>,
    /// Scaled constraint residuals g̃ of the iterate (rows).
    g: Vec<f64>,
    /// J̃ q̇ of the iterate (rows; used by the velocity-level rows).
    jv: Vec<f64>,
    cwork: ConstraintWork,
    c: ConstraintSet,
    /// Coordinates with a second, position-extrapolating predictor: those of bodies with
    /// absolute nodal coordinates (acf, linear FEM) outside their borders.
    linear_mask: Vec<bool>,
    /// Whether any coordinate is in `linear_mask`.
    has_linear_predictor: bool,
    /// The position-extrapolating predictor of q̈_{n+1}.
    x_linear: DVector<f64>,
}

impl Work {
    fn new(system: &System) -> Work {
        let n = system.n_coordinates();
        let nc = system.n_constraints();
        let linear_mask = system.absolute_nodal_coordinates();
        Work {
            qhat: DVector::zeros(n),
            vhat: DVector::zeros(n),
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            x: DVector::zeros(n),
            lam: DVector::zeros(nc),
            aux: DVector::zeros(n),
            r: DVector::zeros(n + nc),
            delta: DVector::zeros(n + nc),
            g: vec![0.0; nc],
            jv: vec![0.0; nc],
            cwork: system.constraint_work(),
            c: system.constraint_set(),
            has_linear_predictor: linear_mask.iter().any(|&m| m),
            x_linear: DVector::zeros(n),
            linear_mask,
        }
    }

    /// Whether the buffers fit `system`.
    fn fits(&self, system: &System) -> bool {
        self.q.len() == system.n_coordinates() && self.lam.len() == system.n_constraints()
    }

    /// Moves q onto the joint constraints g̃(q) = 0 (rows `n_body..`) by one Gauss–Newton step
    /// of least change in the coordinate scales W = diag(scale²): Δq = −W J̃ᵀ (J̃ W J̃ᵀ)⁻¹ g̃,
    /// then renormalises the Euler parameters. The step's drift is O(h³), so one step leaves
    /// O(drift²).
    fn project_joints(&mut self, system: &System, t: f64, n_body: usize, scales: &DVector<f64>) {
        let n = self.q.len();
        system.constraints_into(
            t,
            self.q.as_slice(),
            self.v.as_slice(),
            &mut self.cwork,
            &mut self.c,
        );
        let rows: Vec<usize> = (n_body..self.c.residual.len()).collect();
        let k = rows.len();
        let jac = &self.c.jacobian;
        let mut a = DMatrix::zeros(k, k);
        for (p, &i) in rows.iter().enumerate() {
            for (r, &j) in rows.iter().enumerate() {
                a[(p, r)] = (0..n)
                    .map(|c| jac[(i, c)] * scales[c] * scales[c] * jac[(j, c)])
                    .sum::<f64>();
            }
        }
        let mut mu: Vec<f64> = rows.iter().map(|&i| self.c.residual[i]).collect();
        if !DenseLu::new(&a).solve_mut(&mut mu) {
            return; // dependent rows: leave q as Newton left it
        }
        for c in 0..n {
            let s2 = scales[c] * scales[c];
            let dq: f64 = rows.iter().zip(&mu).map(|(&i, m)| jac[(i, c)] * m).sum();
            self.q[c] -= s2 * dq;
        }
        system.normalize_positions(self.q.as_mut_slice());
    }

    /// The Newton residual r = [M q̈ − f + J̃ᵀ λ̃; g̃ / (β' h²)] of the iterate x (body rows
    /// J̃ q̇ / (γ' h) when stabilized), with q, q̇ set from x.
    fn evaluate(&mut self, system: &System, p: &Pass) {
        let n = self.qhat.len();
        self.set_position(system, p.bh2, p.gh, p.stabilized);
        {
            // M(q) q̈ − f, matrix-free where the bodies have it (no M per iteration), then
            // J̃ᵀ λ̃, g̃ and J̃ q̇ without forming J̃ (it is formed at refreshes only)
            let r1 = &mut self.r.as_mut_slice()[..n];
            system.dynamic_residual(
                p.t,
                self.q.as_slice(),
                self.v.as_slice(),
                self.x.as_slice(),
                r1,
            );
            system.constraint_terms(
                p.t,
                self.q.as_slice(),
                self.v.as_slice(),
                self.lam.as_slice(),
                &mut self.cwork,
                &mut self.g,
                r1,
                &mut self.jv,
                p.velocity_joints,
            );
        }
        let rc = &mut self.r.as_mut_slice()[n..];
        for (r, g) in rc.iter_mut().zip(&self.g) {
            *r = g / p.bh2;
        }
        for (r, jv) in rc[..p.nb].iter_mut().zip(&self.jv) {
            *r = jv / p.gh;
        }
    }

    /// q = q̂ + β'h² x (normalised when stabilized), q̇ = v̂ + γ'h x.
    fn set_position(&mut self, system: &System, bh2: f64, gh: f64, stabilized: bool) {
        let (q, v) = (self.q.as_mut_slice(), self.v.as_mut_slice());
        let (qhat, vhat, x) = (
            self.qhat.as_slice(),
            self.vhat.as_slice(),
            self.x.as_slice(),
        );
        for ((((q, v), qh), vh), x) in q.iter_mut().zip(v).zip(qhat).zip(vhat).zip(x) {
            *q = qh + x * bh2;
            *v = vh + x * gh;
        }
        if stabilized {
            system.normalize_positions(self.q.as_mut_slice());
        }
    }
}
