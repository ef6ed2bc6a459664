//! Classical explicit Runge–Kutta 4 on `q̈ = a(q, q̇)` for systems without joints (the
//! Euler-parameter norm rows are enforced at acceleration level, and θ is projected back to the
//! unit sphere after each step). Only for non-stiff systems: h < 2√2/ω_max
//! ([`Rk4::STABILITY_LIMIT`]); [`Rk4::highest_frequency`] estimates ω_max of a system.

use nalgebra::DVector;

use super::start::constrained_accelerations;
use super::{LinearSolver, Settings, State, Stats};
use crate::error::RuntimeError;
use crate::system::System;

/// Power iterations of [`Rk4::highest_frequency`] at most, and its relative stopping change.
const POWER_ITERATIONS: usize = 300;
const POWER_TOLERANCE: f64 = 1e-4;

/// Explicit RK4 integrator.
#[derive(Debug, Clone)]
pub struct Rk4 {
    settings: Settings,
    stats: Stats,
}

impl Rk4 {
    /// RK4 is stable for an undamped mode of angular frequency ω while ω h ≤ 2√2 ≈ 2.83 (the end
    /// of its stability region on the imaginary axis); the largest stable step is this over ω_max.
    pub const STABILITY_LIMIT: f64 = 2.0 * std::f64::consts::SQRT_2;

    /// An RK4 integrator; errors if the system has joints (use generalized-α for those).
    pub fn new(settings: Settings, system: &System) -> Result<Rk4, RuntimeError> {
        if !system.joints().is_empty() {
            return Err(RuntimeError::System(format!(
                "integrator \"rk4\" handles systems without joints only; this one has {} (e.g. '{}'): use integrator = \"generalized-alpha\"",
                system.joints().len(),
                system.joints()[0].name
            )));
        }
        Ok(Rk4 {
            settings,
            stats: Stats::default(),
        })
    }

    /// Highest natural angular frequency ω_max \[rad/s\] of the system linearised at (t, q, q̇),
    /// and the body whose coordinates carry that mode: power iteration on the stiffness part of
    /// the acceleration operator, x ↦ −(q̈(q + εx) − q̈(q − εx))/(2ε) (central differences of the
    /// constrained accelerations, in coordinates scaled by [`System::coordinate_scales`]).
    /// Converges from below; `None` if the system has no stiffness (rigid bodies only) or its
    /// mass matrix is singular.
    pub fn highest_frequency(
        system: &System,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Option<(f64, usize)> {
        let n = system.n_coordinates();
        let scales = system.coordinate_scales().map(|s| s.max(1e-12));
        let eps = 1e-7;
        let apply = |y: &DVector<f64>| -> Option<DVector<f64>> {
            let dx = y.component_mul(&scales) * eps;
            let (ap, _) =
                constrained_accelerations(system, t, &(q + &dx), v, LinearSolver::Direct)?;
            let (am, _) =
                constrained_accelerations(system, t, &(q - &dx), v, LinearSolver::Direct)?;
            Some((am - ap).component_div(&scales) / (2.0 * eps))
        };
        // deterministic start with a component along every coordinate
        let mut y = DVector::from_fn(n, |i, _| 1.0 + 0.5 * ((i as f64) * 0.618_034).sin());
        y /= y.norm();
        let mut lambda = 0.0f64;
        for _ in 0..POWER_ITERATIONS {
            let z = apply(&y)?;
            let next = z.norm();
            if !next.is_finite() {
                return None;
            }
            if next == 0.0 {
                return None;
            }
            y = z / next;
            let done = (next - lambda).abs() <= POWER_TOLERANCE * next;
            lambda = next;
            if done {
                break;
            }
        }
        // ω² = |λ| ≥ the rigid-body and gravity terms (≈ g/L): below 1e-6 of a 1 rad/s mode there
        // is no stiffness to speak of
        if lambda < 1e-6 {
            return None;
        }
        let k = y.iamax();
        Some((lambda.sqrt(), system.body_of_coordinate(k)))
    }

    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    fn acceleration(
        system: &System,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Result<(DVector<f64>, DVector<f64>), RuntimeError> {
        let n = system.n_coordinates();
        let (a, lambda) = constrained_accelerations(system, t, q, v, LinearSolver::Direct)
            .ok_or_else(|| RuntimeError::System(format!("t = {t:.6e} s: singular mass matrix")))?;
        let x = &a;
        if let Some(k) = x.iter().position(|z| !z.is_finite()) {
            let b = system.body_of_coordinate(k.min(n - 1));
            return Err(RuntimeError::NotFinite {
                time: t,
                body: system.body_name(b).to_string(),
                what: "the acceleration".to_string(),
                value: x[k],
            });
        }
        Ok((a, lambda))
    }

    /// Advances `state` by one step. It does not read `Settings::end_time` (the caller stops).
    pub fn step(&mut self, system: &System, state: &mut State) -> Result<(), RuntimeError> {
        let h = self.settings.step;
        let t = state.time;
        let (q, v) = (&state.q, &state.v);
        let (a1, _) = Self::acceleration(system, t, q, v)?;
        let (q2, v2) = (q + v * (0.5 * h), v + &a1 * (0.5 * h));
        let (a2, _) = Self::acceleration(system, t + 0.5 * h, &q2, &v2)?;
        let (q3, v3) = (q + &v2 * (0.5 * h), v + &a2 * (0.5 * h));
        let (a3, _) = Self::acceleration(system, t + 0.5 * h, &q3, &v3)?;
        let (q4, v4) = (q + &v3 * h, v + &a3 * h);
        let (a4, _) = Self::acceleration(system, t + h, &q4, &v4)?;
        let mut qn = q + (v + &v2 * 2.0 + &v3 * 2.0 + &v4) * (h / 6.0);
        let mut vn = v + (&a1 + &a2 * 2.0 + &a3 * 2.0 + &a4) * (h / 6.0);
        system.project(qn.as_mut_slice(), vn.as_mut_slice());
        let (an, lam) = Self::acceleration(system, t + h, &qn, &vn)?;
        *state = State {
            time: t + h,
            q: qn,
            v: vn,
            a: an,
            lambda: lam,
        };
        self.stats.steps += 1;
        let c = system.constraints(state.time, state.q.as_slice(), state.v.as_slice());
        self.stats.max_constraint = self.stats.max_constraint.max(c.residual.amax());
        Ok(())
    }
}
