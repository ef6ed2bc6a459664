//! Named joint kinds: lock patterns of the generic joint.

use std::str::FromStr;

use super::error::JointError;

/// A named joint kind; [`JointKind::lock`] gives the locked relative DOFs (x y z rx ry rz) in
/// the joint frame. The joint axis of revolute, prismatic and cylindrical joints is joint z.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Translations locked, rotations free (ball joint).
    Spherical,
    /// All locked but the rotation about joint z (hinge).
    Revolute,
    /// All locked but the translation along joint z (slider).
    Prismatic,
    /// Translation along and rotation about joint z free.
    Cylindrical,
    /// Translations locked and the twist about joint z locked (Cardan / Hooke joint: cross axes
    /// joint x on marker 0 and joint y on marker 1); rx, ry free.
    Universal,
    /// All six locked (weld).
    Fixed,
}

impl JointKind {
    /// Locked relative DOFs [x, y, z, rx, ry, rz] of this kind.
    pub fn lock(self) -> [bool; 6] {
        match self {
            JointKind::Spherical => [true, true, true, false, false, false],
            JointKind::Revolute => [true, true, true, true, true, false],
            JointKind::Prismatic => [true, true, false, true, true, true],
            JointKind::Cylindrical => [true, true, false, true, true, false],
            JointKind::Universal => [true, true, true, false, false, true],
            JointKind::Fixed => [true; 6],
        }
    }

    /// The scene-file name of this kind.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Spherical => "spherical",
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Cylindrical => "cylindrical",
            JointKind::Universal => "universal",
            JointKind::Fixed => "fixed",
        }
    }
}

impl FromStr for JointKind {
    type Err = JointError;

    /// Parse a scene-file name (`"generic"` is not a named kind: give the lock pattern instead).
    fn from_str(s: &str) -> Result<JointKind, JointError> {
        [
            JointKind::Spherical,
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Cylindrical,
            JointKind::Universal,
            JointKind::Fixed,
        ]
        .into_iter()
        .find(|k| k.name() == s)
        .ok_or_else(|| JointError::UnknownKind {
            name: s.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_is_an_error() {
        for k in [
            JointKind::Spherical,
            JointKind::Revolute,
            JointKind::Prismatic,
            JointKind::Cylindrical,
            JointKind::Universal,
            JointKind::Fixed,
        ] {
            assert_eq!(k.name().parse::<JointKind>().unwrap(), k);
        }
        let err = "hinge".parse::<JointKind>().unwrap_err();
        assert!(err.to_string().contains("\"hinge\""));
        assert!(!err.to_string().contains("did you mean"), "{err}");
        let err = "sperical".parse::<JointKind>().unwrap_err().to_string();
        assert!(
            err.starts_with("unknown joint kind \"sperical\" (did you mean \"spherical\"?); use"),
            "{err}"
        );
        assert_eq!(JointKind::Revolute.lock().iter().filter(|&&l| l).count(), 5);
    }
}
