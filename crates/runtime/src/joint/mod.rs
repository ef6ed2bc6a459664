//! Joints: index-3 constraints between two markers.
//!
//! One [`GenericJoint`] locks any subset of the six relative degrees of freedom (x y z rx ry rz)
//! expressed in a joint frame attached to marker 0; the named kinds ([`JointKind`]: spherical,
//! revolute, prismatic, cylindrical, universal, fixed) are lock patterns of it.
//! [`joint_frames_for_axis`] builds its constant frames from a global joint axis, and
//! [`reaction`] turns multipliers into the force and torque the joint exerts on marker 1.
//! A [`DrivenJoint`] adds one rheonomic row that prescribes a coordinate the joint leaves free
//! ([`JointAxis`], [`Motion`]: a [`Profile`] at a [`DriveLevel`]).
//! [`reaction`] turns multipliers into the force and torque the joint exerts on marker 1;
//! [`redundancy`] removes joint rows that depend on others (docs/theory.md §14.6);
//! [`singular`] suspends rows that become dependent during a run (docs/theory.md §14.8).

pub mod coordinate;
pub mod drive;
pub mod error;
pub mod frames;
pub mod generic;
pub mod kind;
pub mod profile;
pub mod reaction;
pub mod redundancy;
mod rows;
pub mod singular;
pub mod spline;
pub mod steps;

#[cfg(test)]
pub(crate) mod test_support;

pub use coordinate::JointAxis;
pub use drive::DrivenJoint;
pub use error::JointError;
pub use frames::joint_frames_for_axis;
pub use generic::GenericJoint;
pub use kind::JointKind;
pub use profile::{DriveLevel, Motion, Profile, SetPoint};
pub use reaction::{reaction, reaction_on};
pub use spline::NaturalSpline;
pub use steps::StepTable;

#[cfg(test)]
mod tests;

#[cfg(test)]
mod drive_tests;
