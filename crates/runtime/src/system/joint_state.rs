//! Joint coordinates and drive states of a [`System`] for outputs (docs/theory.md §14.4).

use super::System;
use crate::joint::coordinate::{evaluate as coordinate, JointAxis};

/// A driven joint at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveState {
    /// The driven coordinate from the assembled configuration, unwrapped (s(t) plus the drive
    /// row's residual) \[rad or m\].
    pub coordinate: f64,
    /// The prescribed s(t) \[rad or m\].
    pub prescribed: f64,
    /// The coordinate's rate measured from the bodies' velocities \[rad/s or m/s\].
    pub rate: f64,
    /// The prescribed rate ṡ(t), the profile's time derivative \[rad/s or m/s\].
    pub prescribed_rate: f64,
    /// The drive's reaction τ = −λ: the torque \[N·m\] or force \[N\] the drive applies to the
    /// body of marker 1 about / along the joint axis (marker 0's body receives −τ).
    pub reaction: f64,
    /// Its power τ·ṡ(t) on the bodies \[W\] (positive: the drive supplies energy).
    pub power: f64,
}

impl System {
    /// The six coordinates of joint `j` at (q, q̇): travel along the joint axes x y z of its
    /// frame on marker 0, e_i0·(p1 − p0) \[m\], and the angles about them (principal values in
    /// (−π, π], see [`JointAxis::Rotation`]) \[rad\]; `None` for a constraint without joint frames.
    pub fn joint_coordinates(&self, j: usize, q: &[f64], v: &[f64]) -> Option<[f64; 6]> {
        let joint = &self.joints[j];
        let (f0, f1) = joint.constraint.joint_frames()?;
        let m0 = self.marker_kinematics(&joint.markers[0], q, v);
        let m1 = self.marker_kinematics(&joint.markers[1], q, v);
        Some(std::array::from_fn(|k| {
            let axis = if k < 3 {
                JointAxis::Translation(k)
            } else {
                JointAxis::Rotation(k - 3)
            };
            coordinate(axis, &f0, &f1, [&m0, &m1], 0.0).row.residual
        }))
    }

    /// The state of joint `j`'s drive at time `t` for (q, q̇) and the scaled multipliers
    /// `lambda` of all constraint rows; `None` if the joint has no drive.
    pub fn drive_state(
        &self,
        j: usize,
        t: f64,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
    ) -> Option<DriveState> {
        let joint = &self.joints[j];
        let d = joint.constraint.drive()?;
        let m0 = self.marker_kinematics(&joint.markers[0], q, v);
        let m1 = self.marker_kinematics(&joint.markers[1], q, v);
        let (s, s_dot, _) = d.prescribed(t);
        let (_, rate) = d.coordinate([&m0, &m1]);
        let mut e = crate::interaction::ConstraintEval::zeros(joint.constraint.rows());
        joint.constraint.evaluate_position(t, [&m0, &m1], &mut e);
        // the drive row is the constraint's last row (kept last when redundant rows are removed)
        let k = joint.constraint.rows() - 1;
        let reaction = -lambda[self.joint_row(j) + k] / joint.constraint.row_scale(k);
        Some(DriveState {
            coordinate: s + e.residual[k],
            prescribed: s,
            rate,
            prescribed_rate: s_dot,
            reaction,
            power: reaction * s_dot,
        })
    }
}
