//! The energy balance of a run (docs/theory.md §17): the dissipated work W_diss(t) and the
//! external work W_ext(t), accumulated over the accepted steps, and the drift
//!
//! ```text
//!   max over t of |E(t) + W_diss(t) − W_ext(t) − E(0)| / scale,
//!   scale = max over t of max(T(t) + U(t), |V(t) − V(0)|, W_diss(t), |W_ext(t)|),
//! ```
//!
//! which, with the physical flows booked, is the integrator's own energy error in every scene
//! (T kinetic, U elastic energy, V = V_g + V_s the potentials of gravity and of the loads;
//! E = T + U + V). The scale is the largest energy seen in any one form or flow
//! (docs/theory.md §17.5).
//!
//! The work is the trapezoidal rule of the power over each accepted step on its end states,
//! W_{k+1} = W_k + (t_{k+1} − t_k)/2 · (P_k + P_{k+1}): second order, like the integrators'
//! energy error, so it does not hide nor add an error of lower order. Rejected (halved and
//! retried) steps never reach the balance: it sees only the states the run accepted.

use crate::integrator::State;
use crate::system::{Energy, Power, System};

/// Work done on the system since t = 0 \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Work {
    /// W_diss: energy removed by damping (bodies' structural damping, spring-dampers) \[J\].
    pub dissipated: f64,
    /// W_ext: energy supplied by the loads without a potential and by the drives \[J\].
    pub external: f64,
}

/// The running energy balance of a run.
#[derive(Debug, Clone)]
pub struct EnergyBalance {
    e0: f64,
    work: Work,
    power: Power,
    time: f64,
    max_error: f64,
    scale: f64,
    potential0: f64,
}

impl EnergyBalance {
    /// The balance at the initial state `start` (energy E(0), power P(0), no work yet).
    pub fn start(system: &System, start: &State) -> EnergyBalance {
        let (q, v) = (start.q.as_slice(), start.v.as_slice());
        let e = system.energy(start.time, q, v);
        EnergyBalance {
            e0: e.total(),
            work: Work::default(),
            power: state_power(system, start),
            time: start.time,
            max_error: 0.0,
            scale: (e.kinetic + e.elastic).abs(),
            potential0: potential(&e),
        }
    }

    /// Books the accepted step that ended in `state`: the trapezoidal rule of the power from the
    /// previous accepted state to this one.
    pub fn accept(&mut self, system: &System, state: &State) {
        let p = state_power(system, state);
        let half = 0.5 * (state.time - self.time);
        self.work.dissipated += half * (self.power.dissipated + p.dissipated);
        self.work.external += half * (self.power.external + p.external);
        self.power = p;
        self.time = state.time;
        self.scale = self
            .scale
            .max(self.work.dissipated.abs())
            .max(self.work.external.abs());
    }

    /// Compares the energy `e` of the last accepted state with the balance (updates the drift).
    pub fn check(&mut self, e: &Energy) {
        self.max_error = self.max_error.max(self.error(e.total()).abs());
        self.scale = self
            .scale
            .max((e.kinetic + e.elastic).abs())
            .max((potential(e) - self.potential0).abs());
    }

    /// E(t) + W_diss(t) − W_ext(t) − E(0) for the energy `total` = E(t) of the last accepted
    /// state \[J\] (zero for an exact integration).
    pub fn error(&self, total: f64) -> f64 {
        total + self.work.dissipated - self.work.external - self.e0
    }

    /// The work done up to the last accepted state.
    pub fn work(&self) -> Work {
        self.work
    }

    /// E(0) \[J\].
    pub fn initial_energy(&self) -> f64 {
        self.e0
    }

    /// The scale of the drift so far, max over t of max(T + U, |V − V(0)|, W_diss, |W_ext|)
    /// \[J\] (docs/theory.md §17.5).
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The largest |E + W_diss − W_ext − E(0)| over the checked states, divided by
    /// [`EnergyBalance::scale`]; NaN if the scale is 0 (nothing moves, nothing works).
    pub fn drift(&self) -> f64 {
        if self.scale > 0.0 {
            self.max_error / self.scale
        } else {
            f64::NAN
        }
    }

    /// The columns of a `work` output at the last accepted state `state`: W_diss, W_ext and
    /// E + W_diss − W_ext − E(0) \[J\].
    pub fn columns(&self, system: &System, state: &State) -> Vec<f64> {
        let e = system.energy(state.time, state.q.as_slice(), state.v.as_slice());
        vec![
            self.work.dissipated,
            self.work.external,
            self.error(e.total()),
        ]
    }
}

/// V = V_g + V_s: the potentials of gravity and of the loads in `e` \[J\] (their zero is
/// arbitrary, so the scale takes V − V(0)).
fn potential(e: &Energy) -> f64 {
    e.gravity + e.springs
}

/// The power flows at `state`, the drives' power (docs/theory.md §14.4) booked as external.
fn state_power(system: &System, state: &State) -> Power {
    let (q, v) = (state.q.as_slice(), state.v.as_slice());
    let mut p = system.power(state.time, q, v);
    p.external += system.drive_power(state.time, state.lambda.as_slice());
    p
}

/// Column names of a `work` output, in the order of [`EnergyBalance::columns`].
pub const WORK_COLUMNS: [&str; 3] = ["dissipated", "external", "balance"];
