//! Errors raised while building a joint from user data.

use thiserror::Error;

/// The joint kinds by scene name, for the "did you mean" hint of an unknown one.
const KIND_NAMES: [&str; 7] = [
    "spherical",
    "revolute",
    "prismatic",
    "cylindrical",
    "universal",
    "fixed",
    "generic",
];

/// Why a joint could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum JointError {
    /// A frame matrix is not orthonormal (‖FᵀF − I‖ too large) or holds non-finite entries.
    #[error(
        "joint {which} is not a rotation matrix (‖FᵀF − I‖ = {deviation:.3e}); give orthonormal \
         columns (the frame axes) with finite entries"
    )]
    NotOrthonormal {
        /// Which matrix: "frame0", "frame1", "marker 0 rotation", "marker 1 rotation".
        which: &'static str,
        /// Frobenius norm of FᵀF − I (NaN for non-finite entries).
        deviation: f64,
    },
    /// A frame matrix is orthonormal but left-handed (det = −1).
    #[error("joint {which} is left-handed (det = {determinant:.3}); swap two axes or negate one")]
    LeftHanded {
        /// Which matrix (see [`JointError::NotOrthonormal`]).
        which: &'static str,
        /// Its determinant.
        determinant: f64,
    },
    /// The joint axis has zero length or non-finite components.
    #[error("joint axis {axis:?} has no direction; give a finite non-zero vector")]
    InvalidAxis {
        /// The axis as given (global).
        axis: [f64; 3],
    },
    /// The characteristic length for the position rows is not a positive finite number.
    #[error("joint length_scale must be a positive finite length in m, got {value}")]
    InvalidLengthScale {
        /// The value given \[m\].
        value: f64,
    },
    /// A joint kind name that is not known.
    #[error(
        "unknown joint kind \"{name}\"{}; use one of spherical, revolute, prismatic, \
         cylindrical, universal, fixed, generic",
        flexbody_io::spelling::did_you_mean(name, KIND_NAMES)
    )]
    UnknownKind {
        /// The name given.
        name: String,
    },
    /// A drive names a coordinate its joint locks.
    #[error(
        "the drive prescribes coordinate {axis}, which the joint locks; drive a coordinate the \
         joint leaves free"
    )]
    DriveLocked {
        /// The coordinate (x, y, z, rx, ry, rz).
        axis: &'static str,
    },
    /// A drive table that cannot be interpolated.
    #[error("{0}")]
    DriveTable(String),
    /// A drive profile with a bad parameter.
    #[error("drive profile: {0}")]
    DriveProfile(String),
}
