//! The runtime as one object: a [`Simulation`] opens a scene (or takes a system built in code),
//! steps it, records its outputs, sets its inputs between steps, saves and restores its whole
//! state including the integrator's history, and writes the results files of `simulate`. The
//! Python package, the C interface (crates/capi) and co-simulation wrappers sit on this facade
//! so that none of them re-implements the run loop: it steps through the same code as
//! `simulate` ([`crate::run::run_partial`]), so its results equal `simulate`'s bit for bit
//! (docs/runtime.md, "The Simulation facade").
//!
//! ```no_run
//! use flexbody_runtime::simulation::Simulation;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut sim = Simulation::from_scene_file("data/scenes/pendulum.toml")?;
//! while sim.time() < 0.5 {
//!     sim.step()?;
//! }
//! let saved = sim.save()?;
//! sim.run_until(0.6, &mut |_| {})?;
//! sim.restore(&saved)?; // back at t = 0.5, the same next step again
//! let tip = sim.output("tip")?; // rows × [x, y, z] m
//! println!("{} rows, last {:?}", tip.rows(), tip.row(tip.rows() - 1));
//! sim.write_results("pendulum.results.h5")?;
//! # Ok(())
//! # }
//! ```

pub(crate) mod core;
mod error;
mod hand_built;
mod inputs;

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use flexbody_io::results::{Recorder, RunSummary, STATUS_COMPLETE};
use flexbody_io::spelling::did_you_mean;

use crate::integrator::{State, Stats};
use crate::run::BalanceSummary;
use crate::scene::Built;
use crate::system::System;
use core::{Progress, RunCore};
pub use error::SimulationError;
pub use inputs::{InputInfo, InputSource, LOAD_COMPONENTS};

/// Distinguishes simulations, so that a snapshot restores only the one it came from.
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// A scene (or a system built in code) being simulated step by step.
pub struct Simulation {
    built: Built,
    name: String,
    core: RunCore,
    inputs: inputs::Inputs,
    /// The failed step's start time and error, until a restore or a new state.
    failed: Option<(f64, String)>,
    /// Wall time spent in starting and stepping \[s\].
    wall: f64,
    id: u64,
}

/// Everything [`Simulation::restore`] needs to go back to a saved point: the state, the
/// integrator's history (accelerations, the α-history, the kept iteration matrix), the energy
/// balance and monitors, the number of recorded rows and the input values.
#[derive(Clone)]
pub struct Snapshot {
    owner: u64,
    progress: Progress,
    rows: usize,
    inputs: inputs::SavedInputs,
    failed: Option<(f64, String)>,
}

impl Snapshot {
    /// Time of the saved state \[s\].
    pub fn time(&self) -> f64 {
        self.progress.state.time
    }
}

/// The recorded rows of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputTable {
    /// Output name.
    pub name: String,
    /// Column names.
    pub columns: Vec<String>,
    /// Unit of the columns.
    pub unit: String,
    /// Recorded times \[s\], one per row.
    pub times: Vec<f64>,
    /// Values, row-major: `rows() × columns.len()`.
    pub values: Vec<f64>,
}

impl OutputTable {
    /// Number of recorded rows.
    pub fn rows(&self) -> usize {
        self.times.len()
    }

    /// Row `i` (one value per column).
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.columns.len();
        &self.values[i * w..(i + 1) * w]
    }
}

/// One scalar variable of a simulation (for co-simulation wrappers: an FMU's variable list).
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Name: `<load>.<component>` or `<joint>.<level>` for an input, `<output>.<column>` for an
    /// output.
    pub name: String,
    /// Unit (one unit: an output of mixed columns such as `joint_coordinates` gives each
    /// column its own).
    pub unit: String,
    /// True for an input (set by [`Simulation::set_input`]), false for an output column.
    pub input: bool,
}

impl Simulation {
    /// Opens scene file `path` (docs/scene-format.md): validated and built with the messages of
    /// `simulate`, at its initial state with consistent accelerations and the first row
    /// recorded.
    pub fn from_scene_file(path: impl AsRef<Path>) -> Result<Simulation, SimulationError> {
        let path = path.as_ref();
        let scene = flexbody_io::scene::load_scene(path)?;
        let built = crate::scene::build(&scene)?;
        Simulation::from_built(built, &path.display().to_string())
    }

    /// Opens the scene text `toml`; relative body file paths are relative to `base_dir`, and
    /// messages name the text as `<base_dir>/<scene text>`.
    pub fn from_scene_str(
        toml: &str,
        base_dir: impl AsRef<Path>,
    ) -> Result<Simulation, SimulationError> {
        let path = base_dir.as_ref().join("<scene text>");
        let scene = flexbody_io::scene::parse_scene(toml, &path)?;
        let built = crate::scene::build(&scene)?;
        Simulation::from_built(built, &path.display().to_string())
    }

    /// A simulation of `built` (from [`crate::scene::build`], or a system built in code with
    /// [`Built::from_system`]); `name` is the results files' scene name.
    pub fn from_built(mut built: Built, name: &str) -> Result<Simulation, SimulationError> {
        let started = Instant::now();
        let inputs = inputs::Inputs::of(&mut built.system);
        let mut core = RunCore::start(&built, name)?;
        core.flush(&built);
        Ok(Simulation {
            built,
            name: name.to_string(),
            core,
            inputs,
            failed: None,
            wall: started.elapsed().as_secs_f64(),
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
        })
    }

    /// Time of the present state \[s\].
    pub fn time(&self) -> f64 {
        self.core.at.state.time
    }

    /// Step size h \[s\] (`[simulation] step`).
    pub fn step_size(&self) -> f64 {
        self.built.settings.step
    }

    /// The scene's end time \[s\] (`[simulation] end_time`; stepping past it is allowed).
    pub fn end_time(&self) -> f64 {
        self.built.settings.end_time
    }

    /// Steps taken since t = 0 (the present time is this × h).
    pub fn steps_taken(&self) -> usize {
        self.core.at.k
    }

    /// The system (bodies, markers, joints, loads).
    pub fn system(&self) -> &System {
        &self.built.system
    }

    /// The built scene (settings, output plans).
    pub fn built(&self) -> &Built {
        &self.built
    }

    /// The error of the failed step, while the simulation is stopped by it.
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_ref().map(|(_, m)| m.as_str())
    }

    /// One step of h. After a failed step every further step is refused with
    /// [`SimulationError::Failed`] until [`Simulation::restore`] or [`Simulation::set_state`].
    /// Its row (if the step records one) is complete when it returns: the pending batch of
    /// modal stress rows is evaluated after every step (docs/theory.md §13.14).
    pub fn step(&mut self) -> Result<(), SimulationError> {
        let result = self.step_unflushed();
        self.core.flush(&self.built);
        result
    }

    /// [`Simulation::step`] that leaves the modal stress rows of a batch pending
    /// ([`RunCore::flush`] evaluates them).
    fn step_unflushed(&mut self) -> Result<(), SimulationError> {
        if let Some((time, message)) = &self.failed {
            return Err(SimulationError::Failed {
                time: *time,
                message: message.clone(),
            });
        }
        let started = Instant::now();
        let t0 = self.time();
        let result = self.core.step(&self.built);
        self.wall += started.elapsed().as_secs_f64();
        result.map_err(|e| {
            self.failed = Some((t0, e.to_string()));
            SimulationError::Runtime(e)
        })
    }

    /// Steps until the time reaches `t` \[s\] (the first grid time k·h ≥ t − 1e-9 h, as
    /// `simulate` rounds its end time); `progress` is called with the time after each step.
    /// A `t` before the present time or not finite is refused.
    pub fn run_until(
        &mut self,
        t: f64,
        progress: &mut dyn FnMut(f64),
    ) -> Result<(), SimulationError> {
        let h = self.step_size();
        if !t.is_finite() || t < self.time() - 1e-9 * h {
            return Err(SimulationError::BadValue {
                what: format!(
                    "run_until: t = {t} s is not a finite time at or after the present time {} s \
                     (restore a snapshot to go back)",
                    self.time()
                ),
            });
        }
        let target = (t / h - 1e-9).ceil().max(0.0) as usize;
        // the stress rows in batches of up to BATCH_ROWS rows, all evaluated before returning
        let mut result = Ok(());
        while self.core.at.k < target {
            result = self.step_unflushed();
            if result.is_err() {
                break;
            }
            progress(self.time());
        }
        self.core.flush(&self.built);
        result
    }

    /// Steps to the scene's end time ([`Simulation::end_time`]).
    pub fn run_to_end(&mut self, progress: &mut dyn FnMut(f64)) -> Result<(), SimulationError> {
        self.run_until(self.end_time(), progress)
    }

    /// The present state (time, coordinates, velocities, accelerations, scaled multipliers).
    pub fn state(&self) -> &State {
        &self.core.at.state
    }

    /// Restarts from coordinates `q` and velocities `v` at the present time: consistent
    /// accelerations are computed for them (docs/theory.md §16.4) and the integrator starts
    /// afresh (no history; use [`Simulation::save`] / [`Simulation::restore`] to continue bit
    /// for bit). Clears a failure. The energy balance starts again at this state.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<(), SimulationError> {
        let n = self.built.system.n_coordinates();
        if q.len() != n || v.len() != n {
            return Err(SimulationError::BadValue {
                what: format!(
                    "set_state: {} coordinates and {} velocities given, the system has {n} of each",
                    q.len(),
                    v.len()
                ),
            });
        }
        if let Some(i) = q.iter().chain(v).position(|x| !x.is_finite()) {
            let (what, k) = if i < n { ("q", i) } else { ("v", i - n) };
            return Err(SimulationError::BadValue {
                what: format!("set_state: {what}[{k}] is not finite; give finite values"),
            });
        }
        let mut state = self.core.at.state.clone();
        state.q.copy_from_slice(q);
        state.v.copy_from_slice(v);
        self.core.restart(&self.built, state)?;
        self.failed = None;
        Ok(())
    }

    /// A snapshot of the whole simulation now, for [`Simulation::restore`]. Refused while the
    /// mechanism passes a singular position (joint rows suspended).
    pub fn save(&mut self) -> Result<Snapshot, SimulationError> {
        if self.core.passing_singular_position() {
            return Err(SimulationError::SingularPassage {
                time: self.time(),
                action: "save a snapshot",
            });
        }
        Ok(Snapshot {
            owner: self.id,
            progress: self.core.at.clone(),
            rows: self.core.recorder.len(),
            inputs: self.inputs.save(&mut self.built.system),
            failed: self.failed.clone(),
        })
    }

    /// Goes back to `snapshot` (saved from this simulation): state, integrator history,
    /// balance, input values, and the recorded rows (later rows are dropped). The next step
    /// is then the one taken after the save, bit for bit.
    pub fn restore(&mut self, snapshot: &Snapshot) -> Result<(), SimulationError> {
        if snapshot.owner != self.id {
            return Err(SimulationError::ForeignSnapshot);
        }
        if self.core.passing_singular_position() {
            return Err(SimulationError::SingularPassage {
                time: self.time(),
                action: "restore a snapshot",
            });
        }
        self.core.at = snapshot.progress.clone();
        self.core.recorder.truncate(snapshot.rows);
        self.inputs
            .put_back(&mut self.built.system, &snapshot.inputs);
        self.failed = snapshot.failed.clone();
        Ok(())
    }

    /// The settable inputs (scalar): the point loads' components in load order, then the
    /// drives' set-points in joint order.
    pub fn inputs(&self) -> &[InputInfo] {
        &self.inputs.list
    }

    /// Sets input `name` (see [`Simulation::inputs`]) to `value` from the next step on; it is
    /// held over each step (generalized-α evaluates loads at the step's end). The first set of
    /// a load's component switches the load from its own value (its table) to held values; its
    /// other components keep the value the load has at the present time. A drive's set-point
    /// replaces its profile from the present time on: the value at the drive's level is held,
    /// the coordinate (and rate) continue from where the profile had them (
    /// docs/theory.md §14.9). Refused while joint rows are suspended at a singular position.
    pub fn set_input(&mut self, name: &str, value: f64) -> Result<(), SimulationError> {
        let i = self.inputs.find(name)?;
        if self.core.passing_singular_position() {
            return Err(SimulationError::SingularPassage {
                time: self.time(),
                action: "set the input",
            });
        }
        let t = self.time();
        self.inputs.set(&mut self.built.system, i, value, t)
    }

    /// The present value of input `name`: a load component (held, or the load's own value at
    /// the present time), or a drive's prescribed value at its level now.
    pub fn input(&mut self, name: &str) -> Result<f64, SimulationError> {
        let i = self.inputs.find(name)?;
        let t = self.time();
        Ok(self.inputs.value(&mut self.built.system, i, t))
    }

    /// The output names, in scene order.
    pub fn output_names(&self) -> Vec<&str> {
        self.built.outputs.iter().map(|o| o.name.as_str()).collect()
    }

    /// The recorded rows of output `name`.
    pub fn output(&self, name: &str) -> Result<OutputTable, SimulationError> {
        self.core
            .recorder
            .outputs()
            .find(|(o, _)| o.name == name)
            .map(|(o, values)| OutputTable {
                name: o.name.clone(),
                columns: o.columns.clone(),
                unit: o.unit.clone(),
                times: self.core.recorder.times().to_vec(),
                values: values.to_vec(),
            })
            .ok_or_else(|| SimulationError::UnknownOutput {
                name: name.to_string(),
                hint: did_you_mean(name, self.output_names()),
                outputs: self.output_names().join(", "),
            })
    }

    /// The last recorded row of output `name` (one value per column, no copy): what a
    /// co-simulation loop reads after each step.
    pub fn latest_row(&self, name: &str) -> Result<&[f64], SimulationError> {
        self.core
            .recorder
            .outputs()
            .find(|(o, _)| o.name == name)
            .map(|(o, values)| {
                let w = o.columns.len();
                &values[values.len().saturating_sub(w)..]
            })
            .ok_or_else(|| SimulationError::UnknownOutput {
                name: name.to_string(),
                hint: did_you_mean(name, self.output_names()),
                outputs: self.output_names().join(", "),
            })
    }

    /// The recorded rows of every output, in scene order.
    pub fn outputs(&self) -> Vec<OutputTable> {
        self.output_names()
            .iter()
            .filter_map(|n| self.output(n).ok())
            .collect()
    }

    /// The recorded times \[s\] (every `output_every` steps and the scene's end time).
    pub fn times(&self) -> &[f64] {
        self.core.recorder.times()
    }

    /// The recorder (outputs' specs and rows), e.g. for [`flexbody_io::results::write_csv`].
    pub fn recorder(&self) -> &Recorder {
        &self.core.recorder
    }

    /// The inputs and every output column as scalar variables with units.
    pub fn variables(&self) -> Vec<Variable> {
        let mut v: Vec<Variable> = self
            .inputs
            .list
            .iter()
            .map(|i| Variable {
                name: i.name.clone(),
                unit: i.unit.to_string(),
                input: true,
            })
            .collect();
        for o in &self.built.outputs {
            let units = column_units(&o.unit, o.columns.len());
            v.extend(o.columns.iter().zip(units).map(|(c, unit)| Variable {
                name: format!("{}.{c}", o.name),
                unit,
                input: false,
            }));
        }
        v
    }

    /// Starts again at t = 0 with the inputs as set now (allowed before the first step only):
    /// the consistent start (docs/theory.md §16.4) takes the loads and drive set-points given
    /// at t = 0, and the first row is recorded again — what a co-simulation master's
    /// initialization (inputs set, then the start) expects. Clears a failure.
    pub fn start_again(&mut self) -> Result<(), SimulationError> {
        if self.core.at.k != 0 {
            return Err(SimulationError::BadValue {
                what: format!(
                    "start_again: allowed at t = 0 before the first step only (the present \
                     time is {} s); open the scene again to start over",
                    self.time()
                ),
            });
        }
        let started = Instant::now();
        self.core = RunCore::start(&self.built, &self.name)?;
        self.core.flush(&self.built);
        self.failed = None;
        self.wall += started.elapsed().as_secs_f64();
        Ok(())
    }

    /// The integrator's counters so far.
    pub fn stats(&self) -> Stats {
        self.core.stats()
    }

    /// The energy balance at the present state.
    pub fn balance(&self) -> BalanceSummary {
        self.core.balance()
    }

    /// The run summary now (as in a results file): status `complete` once the end time is
    /// reached, `failed at t = … s: …` after a failed step, else `stopped at t = … s`.
    pub fn summary(&self) -> RunSummary {
        let status = match &self.failed {
            Some((t, m)) => format!("failed at t = {t} s: {m}"),
            None if self.core.at.k >= self.core.n_steps => STATUS_COMPLETE.to_string(),
            None => format!("stopped at t = {} s", self.time()),
        };
        self.core.summary(&self.built, self.wall, status)
    }

    /// Writes the recorded outputs and the summary as the HDF5 results file of `simulate`
    /// (docs/results-format.md).
    pub fn write_results(&self, path: impl AsRef<Path>) -> Result<(), SimulationError> {
        flexbody_io::results::write_hdf5(path.as_ref(), &self.core.recorder, &self.summary())?;
        Ok(())
    }

    /// Writes one CSV file per output into `dir`, as `simulate --csv`.
    pub fn write_csv(&self, dir: impl AsRef<Path>) -> Result<(), SimulationError> {
        flexbody_io::results::write_csv(dir.as_ref(), &self.core.recorder)?;
        Ok(())
    }

    /// The results files' scene name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

/// The unit of each of an output's `n` columns: its unit, or the comma-separated list of units
/// split over the columns (one per column, or blocks of equal width: `"m, rad"` over the six
/// joint coordinates gives m, m, m, rad, rad, rad).
fn column_units(unit: &str, n: usize) -> Vec<String> {
    let parts: Vec<&str> = unit.split(", ").collect();
    if parts.len() > 1 && n.is_multiple_of(parts.len()) {
        let w = n / parts.len();
        (0..n).map(|i| parts[i / w].to_string()).collect()
    } else {
        vec![unit.to_string(); n]
    }
}
