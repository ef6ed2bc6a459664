//! Errors of the runtime: building a system from bodies and markers, and integrating it.

use thiserror::Error;

/// A runtime error, with the entity it concerns and what to do.
#[derive(Debug, Error)]
pub enum RuntimeError {
    /// A marker refers to something the body does not have.
    #[error("body '{body}': {what}")]
    Marker {
        /// Body name.
        body: String,
        /// What is wrong and the valid choices.
        what: String,
    },
    /// A body's data are inconsistent or unusable.
    #[error("body '{body}': {what}")]
    Body {
        /// Body name.
        body: String,
        /// What is wrong and what to do.
        what: String,
    },
    /// A body file could not be read.
    #[error(transparent)]
    BodyFile(#[from] flexbody_io::body::BodyError),
    /// The markers of a joint do not meet where the joint holds them together.
    #[error("joint '{joint}': its markers {marker0} and {marker1} are {distance:.3e} m apart in the directions it locks ({locked}; tolerance {tolerance:.1e} m at the initial state); place the bodies so that the two marker points coincide (give the joint's point on both bodies, or move a body), or choose a joint kind that leaves that direction free")]
    JointPlacement {
        /// Joint name.
        joint: String,
        /// Its first marker, named.
        marker0: String,
        /// Its second marker, named.
        marker1: String,
        /// Gap in the locked directions \[m\].
        distance: f64,
        /// The largest gap accepted \[m\].
        tolerance: f64,
        /// The locked translations of the joint frame, e.g. "x, y, z".
        locked: String,
    },
    /// The system cannot be built as described.
    #[error("{0}")]
    System(String),
    /// Newton failed to converge even after all step halvings.
    #[error("t = {time:.6e} s: Newton did not converge after {halvings} step halvings (step {step:.3e} s); last error {error:.3e} (tolerance 1), largest at {worst}. {hint}")]
    Divergence {
        /// Where the last Newton error was largest: a coordinate of a body or a constraint row
        /// (body-internal or joint), named.
        worst: String,
        /// Time of the start of the failing step \[s\].
        time: f64,
        /// Step size at the last attempt \[s\].
        step: f64,
        /// Number of halvings tried.
        halvings: u32,
        /// Last scaled Newton error.
        error: f64,
        /// What to try.
        hint: String,
    },
    /// The run reached a singular position of the mechanism (docs/theory.md §14.8) that it
    /// cannot pass: a lock-up (a drive asks for a position the linkage cannot reach, links
    /// stretched) or a bifurcation the motion does not settle.
    #[error(
        "t = {time} s: the mechanism locks or bifurcates at a singular position: {rows} became \
         dependent on the other joint rows (joints {joints}), and {why} (docs/theory.md §14.8) \
         — check the drives of the loop (a prescribed motion beyond the linkage's reach or \
         through a dead centre of the driven link), give the motion through that position a \
         direction (drive another link, or a flywheel), or change the link lengths so that the \
         links do not align"
    )]
    Singular {
        /// Time of the start of the step at which it was found \[s\].
        time: f64,
        /// The dependent rows, named.
        rows: String,
        /// Their joints, named.
        joints: String,
        /// What showed that the run cannot pass.
        why: String,
    },
    /// A non-finite number appeared in the state or the forces.
    #[error("t = {time:.6e} s: {what} of body '{body}' is not finite ({value}); the motion diverged — reduce the step, check stiffness and loads")]
    NotFinite {
        /// Time \[s\].
        time: f64,
        /// Body whose coordinates or forces went non-finite.
        body: String,
        /// Which quantity.
        what: String,
        /// The value found.
        value: f64,
    },
}
