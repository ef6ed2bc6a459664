//! Generalized-α (Arnold & Brüls 2007, Chung–Hulbert parameters from ρ∞) for the index-3 DAE
//! `M(q) q̈ = f − J̃ᵀ λ̃`, `g̃(q) = 0`, with Newton on the unknowns (q̈_{n+1}, λ̃_{n+1}):
//!
//! ```text
//! q_{n+1} = q̂ + β' h² q̈_{n+1},   q̇_{n+1} = v̂ + γ' h q̈_{n+1},
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n
//! ```
//!
//! The constraint rows are divided by β' h², so the iteration matrix
//! `[M + γ' h C + β' h² K, J̃ᵀ; J̃, 0]` has O(1) blocks (THEORY §12.4). Modified Newton keeps the
//! factorised matrix across iterations and steps while the contraction is good, and refreshes it
//! otherwise; a step that still fails is redone as two half steps (recursively).

use nalgebra::{DMatrix, DVector};

use super::linear::{bordered_dense, Factor, SparseCache};

use super::{InternalConstraints, JacobianMode, Settings, State, Stats};
use crate::error::RuntimeError;
use crate::system::System;

/// Generalized-α integrator with its auxiliary acceleration and cached iteration matrix.
pub struct GeneralizedAlpha {
    settings: Settings,
    alpha_m: f64,
    alpha_f: f64,
    beta: f64,
    gamma: f64,
    aux: DVector<f64>,
    lu: Option<Factor>,
    sparse: SparseCache,
    lu_step: f64,
    scales: DVector<f64>,
    stats: Stats,
}

struct Failure {
    error: f64,
    not_finite: Option<(usize, f64, &'static str)>,
    /// Index of the largest Newton error: a coordinate (< n) or n + constraint row.
    worst: Option<usize>,
}

impl GeneralizedAlpha {
    /// An integrator for `system` starting at `start` (whose accelerations should be consistent,
    /// see [`super::initial_accelerations`]).
    pub fn new(settings: Settings, system: &System, start: &State) -> GeneralizedAlpha {
        let r = settings.rho_inf.clamp(0.0, 1.0);
        let alpha_m = (2.0 * r - 1.0) / (r + 1.0);
        let alpha_f = r / (r + 1.0);
        let gamma = 0.5 + alpha_f - alpha_m;
        let beta = 0.25 * (gamma + 0.5) * (gamma + 0.5);
        GeneralizedAlpha {
            settings,
            alpha_m,
            alpha_f,
            beta,
            gamma,
            aux: start.a.clone(),
            lu: None,
            sparse: SparseCache::default(),
            lu_step: 0.0,
            scales: system.coordinate_scales(),
            stats: Stats::default(),
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The parameters (α_m, α_f, β, γ).
    pub fn parameters(&self) -> (f64, f64, f64, f64) {
        (self.alpha_m, self.alpha_f, self.beta, self.gamma)
    }

    /// Advances `state` by one step of `settings.step` (halving internally if Newton fails).
    pub fn step(&mut self, system: &System, state: &mut State) -> Result<(), RuntimeError> {
        let h = self.settings.step;
        self.advance(system, state, h, 0)
    }

    fn advance(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
        depth: u32,
    ) -> Result<(), RuntimeError> {
        match self.attempt(system, state, h) {
            Ok((next, aux)) => {
                *state = next;
                self.aux = aux;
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
                        let body = system
                            .bodies()
                            .get(b)
                            .map_or("?".to_string(), |b| b.name().to_string());
                        return Err(RuntimeError::NotFinite {
                            time: state.time,
                            body,
                            what: what.to_string(),
                            value,
                        });
                    }
                    return Err(RuntimeError::Divergence {
                        worst: fail
                            .worst
                            .map_or("an unknown place".to_string(), |k| system.describe_unknown(k)),
                        time: state.time,
                        step: h,
                        halvings: depth,
                        error: fail.error,
                        hint: "Reduce the step, check that the joints do not over- or under-constrain a body, and that loads and stiffnesses are physical".to_string(),
                    });
                }
                self.advance(system, state, 0.5 * h, depth + 1)?;
                self.advance(system, state, 0.5 * h, depth + 1)
            }
        }
    }

    /// Factorises the iteration matrix `[M + γ' h C + β' h² K, J̃ᵀ; J̃, 0]` at the current
    /// iterate (sparse when a body is stored sparsely; the finite-difference Jacobian is
    /// available on dense systems only).
    #[allow(clippy::too_many_arguments)] // the Newton state of one attempt, passed as is
    fn factor(
        &mut self,
        system: &System,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        x: &DVector<f64>,
        h: f64,
        bp: f64,
        gp: f64,
    ) -> Option<Factor> {
        let c = system.constraints(t, q.as_slice(), v.as_slice());
        if system.is_sparse() {
            return self.sparse.factor(
                system,
                t,
                q.as_slice(),
                v.as_slice(),
                &c,
                [1.0, gp * h, bp * h * h],
            );
        }
        let n = system.n_coordinates();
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
        Some(Factor::Dense(bordered_dense(&s11, &c).lu()))
    }

    fn attempt(
        &mut self,
        system: &System,
        state: &State,
        h: f64,
    ) -> Result<(State, DVector<f64>), Failure> {
        let n = system.n_coordinates();
        let (am, af, b, g) = (self.alpha_m, self.alpha_f, self.beta, self.gamma);
        let c1 = (&state.a * af - &self.aux * am) / (1.0 - am);
        let qhat = &state.q + &state.v * h + &self.aux * (h * h * (0.5 - b)) + &c1 * (h * h * b);
        let vhat = &state.v + &self.aux * (h * (1.0 - g)) + &c1 * (h * g);
        let bp = b * (1.0 - af) / (1.0 - am);
        let gp = g * (1.0 - af) / (1.0 - am);
        let t1 = state.time + h;
        // predictor q̈_{n+1} = q̈_n (linear extrapolation was measured: no fewer iterations,
        // the predictor error is dominated by the numerically damped high modes)
        let mut x = state.a.clone();
        let mut lam = state.lambda.clone();
        let tol = self.settings.tolerance;
        let mut fresh = false;
        if self.lu.is_none() || self.lu_step != h || !self.settings.modified_newton {
            self.lu = None;
        }
        let mut prev_err = f64::INFINITY;
        let mut worst: Option<usize> = None;
        let sparse = system.is_sparse();
        // the dense path keeps M and f; the sparse one only the residual
        let mut m = DMatrix::zeros(if sparse { 0 } else { n }, if sparse { 0 } else { n });
        let mut f = vec![0.0; n];
        let mut work = system.constraint_work();
        let mut c = system.constraint_set();
        let nc = c.residual.len();
        let mut r = DVector::zeros(n + nc);
        let mut delta = DVector::zeros(n + nc);
        let stabilized = self.settings.internal_constraints == InternalConstraints::Stabilized;
        let nb = if stabilized {
            system.n_body_constraints()
        } else {
            0
        };
        let position = |x: &DVector<f64>| {
            let mut q = &qhat + x * (bp * h * h);
            if stabilized {
                system.normalize_positions(q.as_mut_slice());
            }
            q
        };
        for it in 0..self.settings.max_iterations {
            let q = position(&x);
            let v = &vhat + &x * (gp * h);
            if !sparse {
                system.mass_and_forces(t1, q.as_slice(), v.as_slice(), &mut m, &mut f);
            }
            system.constraints_into(t1, q.as_slice(), v.as_slice(), &mut work, &mut c);
            // r = [M q̈ − f + J̃ᵀ λ̃; g̃ / (β' h²)] (body rows: J̃ q̇ / (γ' h) when stabilized)
            {
                let mut r1 = r.rows_mut(0, n);
                if sparse {
                    system.dynamic_residual(t1, q.as_slice(), v.as_slice(), x.as_slice(), &mut f);
                    r1.copy_from_slice(&f);
                } else {
                    r1.gemv(1.0, &m, &x, 0.0);
                    for (ri, fi) in r1.iter_mut().zip(&f) {
                        *ri -= fi;
                    }
                }
                r1.gemv_tr(1.0, &c.jacobian, &lam, 1.0);
            }
            for k in 0..nc {
                r[n + k] = c.residual[k] / (bp * h * h);
            }
            let mut jv = vec![0.0; nb];
            for (i, jvi) in jv.iter_mut().enumerate() {
                *jvi = (0..n).map(|k| c.jacobian[(i, k)] * v[k]).sum::<f64>();
                r[n + i] = *jvi / (gp * h);
            }
            if let Some(k) = r.iter().position(|z| !z.is_finite()) {
                return Err(Failure {
                    error: f64::INFINITY,
                    worst: None,
                    not_finite: Some((
                        k.min(n.saturating_sub(1)),
                        r[k],
                        if k < n {
                            "the force or mass"
                        } else {
                            "a constraint"
                        },
                    )),
                });
            }
            if self.lu.is_none() {
                self.lu = self.factor(system, t1, &q, &v, &x, h, bp, gp);
                if self.lu.is_none() {
                    return Err(Failure {
                        error: f64::INFINITY,
                        not_finite: None,
                        worst: None,
                    });
                }
                self.lu_step = h;
                self.stats.factorizations += 1;
                fresh = true;
            }
            delta.copy_from(&r);
            delta.neg_mut();
            let solved = self.lu.as_ref().is_some_and(|lu| lu.solve_mut(&mut delta));
            if !solved {
                return Err(Failure {
                    error: f64::INFINITY,
                    not_finite: None,
                    worst: None,
                });
            }
            self.stats.newton_iterations += 1;
            let dx = delta.rows(0, n);
            x += &dx;
            lam += delta.rows(n, nc);
            let mut err = 0.0f64;
            let mut worst_at = 0;
            let mut note = |e: f64, at: usize| {
                if e > err {
                    err = e;
                    worst_at = at;
                }
            };
            for i in 0..n {
                note((bp * h * h * dx[i]).abs() / (tol * self.scales[i]), i);
            }
            for i in 0..nc {
                note(c.residual[i].abs() / tol, n + i);
            }
            for (i, jvi) in jv.iter().enumerate() {
                note((jvi * h).abs() / tol, n + i);
            }
            worst = Some(worst_at);
            if !err.is_finite() {
                return Err(Failure {
                    error: err,
                    not_finite: None,
                    worst,
                });
            }
            let rate = err / prev_err;
            // converged when the last increment is below the tolerance (measured: stopping on the
            // contraction estimate κ/(1−κ)·|Δ| ≤ tol saves 22 % of the iterations but lets Newton's
            // error spoil the integrator's second-order convergence in tests/free_flight.rs)
            let converged = err <= 1.0;
            if converged {
                let q = position(&x);
                let v = &vhat + &x * (gp * h);
                // drift measure: the residual of the last evaluation (before the final
                // increment, which is below the tolerance)
                let cmax = c.residual.amax();
                self.stats.max_constraint = self.stats.max_constraint.max(cmax);
                let aux = (&x * (1.0 - af) + &state.a * af - &self.aux * am) / (1.0 - am);
                return Ok((
                    State {
                        time: t1,
                        q,
                        v,
                        a: x,
                        lambda: lam,
                    },
                    aux,
                ));
            }
            if fresh && it > 1 && rate > 1.0 {
                return Err(Failure {
                    error: err,
                    not_finite: None,
                    worst,
                });
            }
            if !fresh && rate > 0.5 {
                // stale matrix converges too slowly: refresh on the next iteration
                self.lu = None;
            }
            prev_err = err;
        }
        Err(Failure {
            error: prev_err,
            not_finite: None,
            worst,
        })
    }
}
