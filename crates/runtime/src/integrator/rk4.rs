//! Classical explicit Runge–Kutta 4 on `q̈ = a(q, q̇)` for systems without joints (the
//! Euler-parameter norm rows are enforced at acceleration level, and θ is projected back to the
//! unit sphere after each step). Only for non-stiff systems: h < 2.8/ω_max.

use nalgebra::DVector;

use super::start::constrained_accelerations;
use super::{Settings, State, Stats};
use crate::error::RuntimeError;
use crate::system::System;

/// Explicit RK4 integrator.
pub struct Rk4 {
    settings: Settings,
    stats: Stats,
}

impl Rk4 {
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
        let (a, lambda) = constrained_accelerations(system, t, q, v)
            .ok_or_else(|| RuntimeError::System(format!("t = {t:.6e} s: singular mass matrix")))?;
        let x = &a;
        if let Some(k) = x.iter().position(|z| !z.is_finite()) {
            let b = system.body_of_coordinate(k.min(n - 1));
            return Err(RuntimeError::NotFinite {
                time: t,
                body: system.bodies()[b].name().to_string(),
                what: "the acceleration".to_string(),
                value: x[k],
            });
        }
        Ok((a, lambda))
    }

    /// Advances `state` by one step.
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
        for (i, b) in system.bodies().iter().enumerate() {
            let o = system.offset(i);
            let nb = b.n_coordinates();
            b.project(
                &mut qn.as_mut_slice()[o..o + nb],
                &mut vn.as_mut_slice()[o..o + nb],
            );
        }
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
