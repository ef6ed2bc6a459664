//! The run loop of a built scene, one step at a time: the integrator and everything a run
//! watches and records along the way (energy balance, linearity, redundant and singular joint
//! rows, continuous orientation outputs). [`crate::run::run_partial`] (`simulate`) and
//! [`super::Simulation`] both step through [`RunCore::step`], so that they take exactly the
//! same steps.

use crate::balance::EnergyBalance;
use crate::error::RuntimeError;
use crate::integrator::{
    initial_accelerations_with, struck_at_start_warning, GeneralizedAlpha, Rk4, State, Stats,
};
use crate::joint::redundancy::RedundancyMonitor;
use crate::joint::singular::SingularPassage;
use crate::linearity::{energy_drift_warning, LinearityMonitor};
use crate::run::{BalanceSummary, OutputHistory};
use crate::scene::Built;
use flexbody_io::results::{OutputSpec, Recorder, ResultsSpec, RunSummary};

/// The energy balance is checked against the energy every this many steps (an energy costs
/// about one residual evaluation); the work is booked on every accepted step.
const ENERGY_EVERY: usize = 10;

/// The integrator of a run.
#[derive(Clone)]
enum Stepper {
    Implicit(Box<GeneralizedAlpha>),
    Explicit(Rk4),
}

/// What a run keeps between steps besides the recorded rows; cloned by a snapshot.
#[derive(Clone)]
pub(crate) struct Progress {
    /// The state after the last accepted step.
    pub(crate) state: State,
    /// Steps taken (the state is at `k` · h).
    pub(crate) k: usize,
    stepper: Stepper,
    history: OutputHistory,
    balance: EnergyBalance,
    linearity: LinearityMonitor,
    redundant: RedundancyMonitor,
    singular: SingularPassage,
    /// The warning of a flexible body struck by the start's velocity projection.
    struck_at_start: Option<String>,
}

/// A run in progress: its [`Progress`] and the recorded outputs.
pub(crate) struct RunCore {
    pub(crate) at: Progress,
    pub(crate) recorder: Recorder,
    /// The scene's steps to its end time (a row is recorded at the last one).
    pub(crate) n_steps: usize,
}

/// The results layout of `built`'s outputs.
pub(crate) fn results_spec(built: &Built, scene_name: &str) -> ResultsSpec {
    ResultsSpec {
        created_by: format!("flexbody simulate {}", env!("CARGO_PKG_VERSION")),
        scene: scene_name.to_string(),
        outputs: built
            .outputs
            .iter()
            .map(|o| OutputSpec {
                name: o.name.clone(),
                quantity: o.quantity.clone(),
                at: o.at.clone(),
                columns: o.columns.clone(),
                unit: o.unit.clone(),
            })
            .collect(),
    }
}

impl RunCore {
    /// The run of `built` at its initial state (consistent accelerations,
    /// docs/theory.md §16.4), with the first row recorded.
    pub(crate) fn start(built: &Built, scene_name: &str) -> Result<RunCore, RuntimeError> {
        let sys = &built.system;
        let n_steps = (built.settings.end_time / built.settings.step - 1e-9)
            .ceil()
            .max(0.0) as usize;
        let recorder = Recorder::new(
            results_spec(built, scene_name),
            n_steps / built.output_every + 1,
        )
        .map_err(|e| RuntimeError::System(e.to_string()))?;
        let (q, v) = sys.initial_state();
        let given = v.clone();
        let state = initial_accelerations_with(sys, 0.0, q, v, built.settings.linear_solver)?;
        let struck_at_start = struck_at_start_warning(sys, &state, &given);
        let stepper = Self::stepper(built, &state)?;
        let balance = EnergyBalance::start(sys, &state);
        let mut linearity = LinearityMonitor::new(&built.linearity);
        linearity.observe(sys, &state);
        let mut core = RunCore {
            at: Progress {
                state,
                k: 0,
                stepper,
                history: OutputHistory::new(built.outputs.len()),
                balance,
                linearity,
                redundant: built.redundancy.monitor(),
                singular: built.redundancy.passage(),
                struck_at_start,
            },
            recorder,
            n_steps,
        };
        core.record(built);
        Ok(core)
    }

    fn stepper(built: &Built, state: &State) -> Result<Stepper, RuntimeError> {
        Ok(if built.explicit {
            Stepper::Explicit(Rk4::new(built.settings.clone(), &built.system)?)
        } else {
            Stepper::Implicit(Box::new(GeneralizedAlpha::new(
                built.settings.clone(),
                &built.system,
                state,
            )))
        })
    }

    /// Restarts the integrator and the energy balance from `state` (consistent accelerations
    /// are computed for its coordinates and velocities); the step count follows its time.
    pub(crate) fn restart(&mut self, built: &Built, state: State) -> Result<(), RuntimeError> {
        let sys = &built.system;
        let state = initial_accelerations_with(
            sys,
            state.time,
            state.q,
            state.v,
            built.settings.linear_solver,
        )?;
        self.at.stepper = Self::stepper(built, &state)?;
        self.at.balance = EnergyBalance::start(sys, &state);
        self.at.k = (state.time / built.settings.step).round().max(0.0) as usize;
        self.at.state = state;
        Ok(())
    }

    /// Records one row of every output at the current state (modal stress outputs keep
    /// their state for the batch, [`RunCore::flush`]).
    fn record(&mut self, built: &Built) {
        let (sys, s) = (&built.system, &self.at.state);
        let (history, balance) = (&mut self.at.history, &self.at.balance);
        // each output's row written straight into the recorder's storage
        history.record(sys, &built.outputs, s, &mut self.recorder, |row| {
            row.copy_from_slice(&balance.columns(sys, s))
        });
    }

    /// Evaluates the pending batch of modal stress rows into the recorder
    /// (docs/theory.md §13.14): before anything reads the recorder or the hot spots.
    pub(crate) fn flush(&mut self, built: &Built) {
        self.at.history.flush(&built.outputs, &mut self.recorder);
    }

    /// One step of `built.settings.step` onto the grid time (k + 1) h: the integrator's step,
    /// the energy balance, the monitors, a recorded row every `output_every` steps and at the
    /// scene's end time. On an error the state is where the failing check left it.
    pub(crate) fn step(&mut self, built: &Built) -> Result<(), RuntimeError> {
        let sys = &built.system;
        let at = &mut self.at;
        match &mut at.stepper {
            Stepper::Implicit(g) => at.singular.step(g, sys, &mut at.state)?,
            Stepper::Explicit(r) => r.step(sys, &mut at.state)?,
        }
        let k = at.k + 1;
        at.k = k;
        // the step grid is k·h exactly (sub-steps of halved steps add up to it)
        at.state.time = k as f64 * built.settings.step;
        at.balance.accept(sys, &at.state);
        at.linearity.observe(sys, &at.state);
        at.redundant.observe(sys, &at.state)?;
        if k.is_multiple_of(ENERGY_EVERY) || k == self.n_steps {
            let s = &at.state;
            at.balance
                .check(&sys.energy(s.time, s.q.as_slice(), s.v.as_slice()));
        }
        if k.is_multiple_of(built.output_every) || k == self.n_steps {
            self.record(built);
        }
        // renormalise drift of the Euler parameters is handled by the integrator; check finiteness
        let s = &self.at.state;
        if let Some(i) = s.q.iter().position(|x| !x.is_finite()) {
            let b = sys.body_of_coordinate(i);
            return Err(RuntimeError::NotFinite {
                time: s.time,
                body: sys.bodies()[b].name().to_string(),
                what: "a coordinate".to_string(),
                value: s.q[i],
            });
        }
        Ok(())
    }

    /// True while joint rows are suspended at a singular position (a snapshot is refused).
    pub(crate) fn passing_singular_position(&self) -> bool {
        self.at.singular.is_suspended()
    }

    /// The integrator's counters.
    pub(crate) fn stats(&self) -> Stats {
        match &self.at.stepper {
            Stepper::Implicit(g) => g.stats(),
            Stepper::Explicit(r) => r.stats(),
        }
    }

    /// The energy balance at the current state.
    pub(crate) fn balance(&self) -> BalanceSummary {
        let b = &self.at.balance;
        BalanceSummary {
            work: b.work(),
            initial_energy: b.initial_energy(),
            scale: b.scale(),
        }
    }

    /// The run's summary with `status`, after `wall` seconds of wall time.
    pub(crate) fn summary(&self, built: &Built, wall: f64, status: String) -> RunSummary {
        debug_assert_eq!(
            self.at.history.pending_rows(),
            0,
            "flush before the summary"
        );
        let stats = self.stats();
        let at = &self.at;
        let mut warnings = built.warnings.clone();
        warnings.extend(at.struck_at_start.iter().cloned());
        warnings.extend(at.redundant.warnings());
        warnings.extend(at.singular.warnings());
        warnings.extend(at.linearity.warnings());
        let rho_inf = (!built.explicit).then_some(built.settings.rho_inf);
        warnings.extend(energy_drift_warning(at.balance.drift(), rho_inf));
        RunSummary {
            steps: stats.steps,
            newton_iterations: stats.newton_iterations,
            rejected_steps: stats.rejected_steps,
            wall_time_s: wall,
            simulated_time_s: at.state.time,
            real_time_factor: at.state.time / wall.max(1e-12),
            energy_drift: at.balance.drift(),
            constraint_drift: stats.max_constraint,
            integrator: if built.explicit {
                "rk4".into()
            } else {
                format!("generalized-alpha(rho_inf={})", built.settings.rho_inf)
            },
            step: built.settings.step,
            status,
            linearity: at.linearity.figure(),
            warnings,
            hot_spots: at.history.hot_spots(&built.outputs),
        }
    }
}
