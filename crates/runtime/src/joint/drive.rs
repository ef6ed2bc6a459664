//! Driven joints (rheonomic constraints, docs/theory.md §14.4): a generic joint plus one row
//! g(q, t) = c(q) − s(t) that prescribes one of the coordinates the joint leaves free.
//!
//! c is the joint coordinate measured from the assembled configuration ([`JointAxis`]; angles
//! without wrapping: the row is the angle difference wrapped to (−π, π], smooth wherever the
//! drive holds, so a crank may turn any number of times), s(t) the prescribed [`Motion`].
//! ∂g/∂t = −ṡ(t) and ∂²g/∂t² = −s̈(t) are exact; the drive's reaction is the last row's
//! multiplier. A set-point given between steps ([`DrivenJoint::set_point`],
//! docs/theory.md §14.9) replaces s(t) from its time on.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::RwLock;

use nalgebra::Matrix3;

use super::coordinate::{evaluate as coordinate, JointAxis};
use super::error::JointError;
use super::generic::GenericJoint;
use super::profile::{Motion, SetPoint};
use crate::interaction::{Constraint, ConstraintEval};
use crate::marker::MarkerKinematics;

/// A joint with one driven coordinate: the rows of `joint`, then the drive row.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivenJoint {
    joint: GenericJoint,
    axis: JointAxis,
    motion: Motion,
    offset: f64,
    set_point: SetPointCell,
}

/// The set-point that replaces the motion from its time on, if one was given. Set through a
/// shared reference (the joint sits behind the run's shared constraint wrappers); a clone of
/// the joint gets its own copy.
#[derive(Debug, Default)]
struct SetPointCell {
    any: AtomicBool,
    value: RwLock<Option<SetPoint>>,
}

impl SetPointCell {
    fn get(&self) -> Option<SetPoint> {
        if !self.any.load(Ordering::Acquire) {
            return None;
        }
        *self.value.read().unwrap_or_else(|e| e.into_inner())
    }

    fn put(&self, v: Option<SetPoint>) {
        *self.value.write().unwrap_or_else(|e| e.into_inner()) = v;
        self.any.store(v.is_some(), Ordering::Release);
    }
}

impl Clone for SetPointCell {
    fn clone(&self) -> Self {
        let c = SetPointCell::default();
        c.put(self.get());
        c
    }
}

impl PartialEq for SetPointCell {
    fn eq(&self, other: &Self) -> bool {
        self.get() == other.get()
    }
}

impl DrivenJoint {
    /// `joint` with coordinate `axis` following `motion`; `offset` is the coordinate's value in
    /// the assembled configuration (m for a translation, measured as e_i0·(p1 − p0); 0 for an
    /// angle, whose joint frames coincide there). Error: the joint locks that coordinate.
    pub fn new(
        joint: GenericJoint,
        axis: JointAxis,
        motion: Motion,
        offset: f64,
    ) -> Result<DrivenJoint, JointError> {
        if joint.lock()[axis.index()] {
            return Err(JointError::DriveLocked { axis: axis.name() });
        }
        Ok(DrivenJoint {
            joint,
            axis,
            motion,
            offset,
            set_point: SetPointCell::default(),
        })
    }

    /// The driven coordinate.
    pub fn axis(&self) -> JointAxis {
        self.axis
    }

    /// The prescribed motion.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// Index of the drive row among this constraint's rows (the last one).
    pub fn drive_row(&self) -> usize {
        self.joint.rows()
    }

    /// The joint without the drive.
    pub fn joint(&self) -> &GenericJoint {
        &self.joint
    }

    /// The drive row g = c − s(t) (wrapped to (−π, π] for an angle) with its gradients, the
    /// velocity-product part of g̈ plus ∂²g/∂t², and ∂g/∂t, into row `row` of `out`.
    fn write_drive_row(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        let row = self.joint.rows();
        let (s, s_dot, s_ddot) = self.prescribed(t);
        let e = coordinate(
            self.axis,
            self.joint.frame0(),
            self.joint.frame1(),
            markers,
            s + self.offset,
        );
        out.residual[row] = e.row.residual;
        for k in 0..2 {
            for i in 0..3 {
                out.d_position[k][(row, i)] = e.row.d_position[k][i];
                out.d_rotation[k][(row, i)] = e.row.d_rotation[k][i];
            }
        }
        out.convective[row] = e.row.convective - s_ddot;
        out.time_derivative[row] = -s_dot;
    }

    /// The driven coordinate c(q) − offset and its rate ċ at the markers' state (the angle in
    /// (−π, π] relative to the assembled configuration; unwrap over time with the prescribed
    /// value, see [`DrivenJoint::prescribed`]).
    pub fn coordinate(&self, markers: [&MarkerKinematics; 2]) -> (f64, f64) {
        let e = coordinate(
            self.axis,
            self.joint.frame0(),
            self.joint.frame1(),
            markers,
            self.offset,
        );
        (e.row.residual, e.rate)
    }

    /// The prescribed (s, ṡ, s̈) at time `t` \[s\]: the motion's, or after the set-point's
    /// time the set-point's (docs/theory.md §14.9).
    pub fn prescribed(&self, t: f64) -> (f64, f64, f64) {
        match self.set_point.get() {
            Some(p) if p.holds_at(t) => p.at(t),
            _ => self.motion.at(t),
        }
    }

    /// Holds `value` at the drive's level (a coordinate in rad or m, a rate in rad/s or m/s,
    /// an acceleration in rad/s² or m/s², as the drive's profile) from time `t` \[s\] on; the
    /// prescribed coordinate (and rate) continue from their values at `t` (
    /// docs/theory.md §14.9). Takes effect for every holder of this joint (the run's constraint wrappers).
    pub fn set_point(&self, t: f64, value: f64) {
        let (s, s_dot, _) = self.prescribed(t);
        let p = SetPoint::new(self.motion.level(), t, (s, s_dot), value);
        self.set_point.put(Some(p));
    }

    /// The set-point in force, if any (for a snapshot, [`DrivenJoint::restore_set_point`]).
    pub fn current_set_point(&self) -> Option<SetPoint> {
        self.set_point.get()
    }

    /// Puts back a set-point saved by [`DrivenJoint::current_set_point`] (`None`: the motion
    /// again).
    pub fn restore_set_point(&self, p: Option<SetPoint>) {
        self.set_point.put(p);
    }
}

impl Constraint for DrivenJoint {
    fn rows(&self) -> usize {
        self.joint.rows() + 1
    }

    fn row_scale(&self, row: usize) -> f64 {
        if row < self.joint.rows() {
            self.joint.row_scale(row)
        } else if matches!(self.axis, JointAxis::Translation(_)) {
            self.joint.length_scale()
        } else {
            1.0
        }
    }

    fn evaluate(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.joint.evaluate(t, markers, out);
        self.write_drive_row(t, markers, out);
    }

    fn evaluate_position(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.joint.evaluate_position(t, markers, out);
        self.write_drive_row(t, markers, out);
    }

    fn row_name(&self, row: usize) -> String {
        if row < self.joint.rows() {
            self.joint.row_name(row)
        } else {
            "drive".to_string()
        }
    }

    fn joint_frames(&self) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        self.joint.joint_frames()
    }

    fn drive(&self) -> Option<&DrivenJoint> {
        Some(self)
    }
}
