//! A scene joint's `drive = { ... }` as a [`DrivenJoint`] (docs/theory.md §14.4).

use flexbody_io::scene::{Drive, DriveLevel as SceneLevel, DriveProfile};
use nalgebra::{Matrix3, Vector3};

use crate::interaction::Constraint;
use crate::joint::{
    DriveLevel, DrivenJoint, GenericJoint, JointAxis, JointError, Motion, NaturalSpline, Profile,
    StepTable,
};

/// `joint` driven as `drive` says; `p0`, `p1` \[m\] and `r0` are marker 0's and 1's initial
/// positions and marker 0's rotation, from which a driven travel's initial value is taken.
pub(super) fn driven(
    joint: GenericJoint,
    drive: &Drive,
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    r0: &Matrix3<f64>,
) -> Result<Box<dyn Constraint>, JointError> {
    let axis = if drive.coordinate < 3 {
        JointAxis::Translation(drive.coordinate)
    } else {
        JointAxis::Rotation(drive.coordinate - 3)
    };
    let offset = match axis {
        JointAxis::Translation(i) => (r0 * joint.frame0()).column(i).dot(&(p1 - p0)),
        JointAxis::Rotation(_) => 0.0,
    };
    let level = match drive.level {
        SceneLevel::Position => DriveLevel::Position,
        SceneLevel::Velocity => DriveLevel::Velocity,
        SceneLevel::Acceleration { initial_velocity } => DriveLevel::Acceleration {
            initial_rate: initial_velocity,
        },
    };
    let motion = Motion::new(level, time_profile(&drive.profile)?)?;
    Ok(Box::new(DrivenJoint::new(joint, axis, motion, offset)?))
}

/// A scene's time profile (a drive's, or a point load's factor) as the runtime's [`Profile`].
pub(super) fn time_profile(profile: &DriveProfile) -> Result<Profile, JointError> {
    Ok(match profile {
        DriveProfile::Constant(value) => Profile::Constant { value: *value },
        DriveProfile::Ramp { value, duration } => Profile::Ramp {
            value: *value,
            duration: *duration,
        },
        DriveProfile::SpinUp { value, duration } => Profile::SpinUp {
            value: *value,
            duration: *duration,
        },
        DriveProfile::Harmonic {
            amplitude,
            frequency,
            phase,
        } => Profile::Harmonic {
            amplitude: *amplitude,
            frequency: *frequency,
            phase: *phase,
        },
        DriveProfile::Table(rows) => {
            let rows: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
            Profile::Table(NaturalSpline::new(&rows)?)
        }
        DriveProfile::Steps(rows) => {
            let rows: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[1])).collect();
            Profile::Steps(StepTable::new(&rows)?)
        }
    })
}
