//! The errors of the [`super::Simulation`] facade.

use thiserror::Error;

use crate::error::RuntimeError;
use crate::system::LoadSetError;

/// Why a [`super::Simulation`] call was refused or failed. The messages of a bad scene are the
/// ones `simulate` prints (file, line, entry and what to do).
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The scene file cannot be read or is not valid.
    #[error(transparent)]
    Scene(#[from] flexbody_io::scene::SceneError),
    /// The scene cannot be built, or the run failed (divergence, non-finite state, …).
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// The results cannot be written.
    #[error(transparent)]
    Results(#[from] flexbody_io::results::ResultsError),
    /// An earlier step failed; the simulation does not go on from the state it left.
    #[error(
        "the simulation failed at t = {time} s ({message}); to go on, restore a snapshot saved \
         before the failure, or (Rust, Python) set a new state"
    )]
    Failed {
        /// Time of the failed step's start \[s\].
        time: f64,
        /// The error of that step.
        message: String,
    },
    /// No input of that name.
    #[error("unknown input {name:?}{hint}; inputs: {inputs}")]
    UnknownInput {
        /// The name given.
        name: String,
        /// The closest valid spellings, ` (did you mean "…"?)`, or empty.
        hint: String,
        /// The simulation's inputs.
        inputs: String,
    },
    /// No output of that name.
    #[error("unknown output {name:?}{hint}; outputs: {outputs}")]
    UnknownOutput {
        /// The name given.
        name: String,
        /// The closest valid spellings, ` (did you mean "…"?)`, or empty.
        hint: String,
        /// The simulation's outputs.
        outputs: String,
    },
    /// A value refused (NaN or ∞, a time before the present one, …).
    #[error("{what}")]
    BadValue {
        /// What was wrong and what to do.
        what: String,
    },
    /// Setting a load's value was refused.
    #[error(transparent)]
    Load(#[from] LoadSetError),
    /// A snapshot of another simulation.
    #[error(
        "the snapshot was saved from another simulation (a snapshot restores the simulation \
         it was saved from only)"
    )]
    ForeignSnapshot,
    /// Joint rows are suspended at a singular position: no snapshot and no input set there.
    #[error(
        "t = {time} s: the mechanism is passing a singular position (joint rows suspended, \
         docs/theory.md §14.8); {action} before or after the passage"
    )]
    SingularPassage {
        /// Time \[s\].
        time: f64,
        /// What to do instead, e.g. "save a snapshot".
        action: &'static str,
    },
}
