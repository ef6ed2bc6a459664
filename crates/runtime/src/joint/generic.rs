//! The generic joint: locks any subset of the six relative DOFs in a joint frame on marker 0.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::error::JointError;
use super::frames::check_rotation;
use super::kind::JointKind;
use super::rows::{angle_row, translation_row, Row};
use crate::interaction::{Constraint, ConstraintEval};
use crate::marker::MarkerKinematics;

/// Angle-row axis pairs (axis of frame 0, axis of frame 1) that lock rx, ry, rz when all three
/// rotations are locked: e_y0·e_z1, e_z0·e_x1, e_x0·e_y1.
const CROSS_PAIRS: [(usize, usize); 3] = [(1, 2), (2, 0), (0, 1)];

/// A joint locking the relative DOFs flagged in `lock` = [x, y, z, rx, ry, rz], expressed in
/// the joint frame E0 = R0·frame0 on marker 0; marker 1 carries E1 = R1·frame1. The frames must
/// coincide (E0 = E1) in the assembled configuration for rotations to be locked at zero.
///
/// Rows, in this order:
/// * each locked translation i: g = e_i0·(p1 − p0) \[m\];
/// * three locked rotations: e_y0·e_z1, e_z0·e_x1, e_x0·e_y1 (all ≈ −φ_i for a small relative
///   rotation φ, valid for relative rotations below 90°);
/// * two locked rotations, k free: e_i0·e_k1 for i ≠ k (ascending i) — exactly zero for any
///   angle about the joint axis k, so a revolute joint is valid for all turns;
/// * one locked rotation k: the universal-joint row of that axis (locked rz → e_x0·e_y1 = 0,
///   rx → e_y0·e_z1, ry → e_z0·e_x1). It locks the Cardan twist between the cross axes; its
///   gradient vanishes, and the joint becomes singular, when the bend between the two
///   remaining joint axes reaches 90°, so it is valid for bends well below 90°.
#[derive(Debug, Clone, PartialEq)]
pub struct GenericJoint {
    lock: [bool; 6],
    frame0: Matrix3<f64>,
    frame1: Matrix3<f64>,
    length_scale: f64,
    translation_axes: Vec<usize>,
    angle_pairs: Vec<(usize, usize)>,
}

impl GenericJoint {
    /// A joint locking `lock` = [x, y, z, rx, ry, rz] in the joint frame; `frame0`, `frame1` are
    /// the constant joint axes in marker 0 / marker 1 coordinates (columns, proper rotations);
    /// `length_scale` \[m\] is the characteristic size of the position rows (e.g. the body
    /// size), used to scale them against the angle rows.
    pub fn new(
        lock: [bool; 6],
        frame0: Matrix3<f64>,
        frame1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        check_rotation(&frame0, "frame0")?;
        check_rotation(&frame1, "frame1")?;
        if !(length_scale.is_finite() && length_scale > 0.0) {
            return Err(JointError::InvalidLengthScale {
                value: length_scale,
            });
        }
        let translation_axes = (0..3).filter(|&i| lock[i]).collect();
        let locked_rotations: Vec<usize> = (0..3).filter(|&i| lock[3 + i]).collect();
        let angle_pairs = match locked_rotations.len() {
            2 => {
                let free = (0..3).find(|&k| !lock[3 + k]).unwrap_or(2);
                locked_rotations.iter().map(|&i| (i, free)).collect()
            }
            _ => locked_rotations.iter().map(|&i| CROSS_PAIRS[i]).collect(),
        };
        Ok(GenericJoint {
            lock,
            frame0,
            frame1,
            length_scale,
            translation_axes,
            angle_pairs,
        })
    }

    /// A joint of a named kind (see [`JointKind`]); arguments as in [`GenericJoint::new`].
    pub fn of_kind(
        kind: JointKind,
        frame0: Matrix3<f64>,
        frame1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::new(kind.lock(), frame0, frame1, length_scale)
    }

    /// Spherical joint (translations locked).
    pub fn spherical(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Spherical, f0, f1, length_scale)
    }

    /// Revolute joint about joint z.
    pub fn revolute(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Revolute, f0, f1, length_scale)
    }

    /// Prismatic joint along joint z.
    pub fn prismatic(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Prismatic, f0, f1, length_scale)
    }

    /// Cylindrical joint along and about joint z.
    pub fn cylindrical(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Cylindrical, f0, f1, length_scale)
    }

    /// Universal (Cardan) joint: translations and the twist about joint z locked.
    pub fn universal(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Universal, f0, f1, length_scale)
    }

    /// Fixed joint (all six locked).
    pub fn fixed(
        f0: Matrix3<f64>,
        f1: Matrix3<f64>,
        length_scale: f64,
    ) -> Result<GenericJoint, JointError> {
        GenericJoint::of_kind(JointKind::Fixed, f0, f1, length_scale)
    }

    /// Locked relative DOFs [x, y, z, rx, ry, rz].
    pub fn lock(&self) -> [bool; 6] {
        self.lock
    }

    /// Constant joint axes in marker 0 coordinates (columns).
    pub fn frame0(&self) -> &Matrix3<f64> {
        &self.frame0
    }

    /// Constant joint axes in marker 1 coordinates (columns).
    pub fn frame1(&self) -> &Matrix3<f64> {
        &self.frame1
    }

    /// Characteristic length of the position rows \[m\].
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }

    /// Number of position rows (they come first).
    pub fn translation_rows(&self) -> usize {
        self.translation_axes.len()
    }
}

fn set_row(m: &mut DMatrix<f64>, row: usize, v: &Vector3<f64>) {
    for (j, x) in v.iter().enumerate() {
        m[(row, j)] = *x;
    }
}

fn write_row(out: &mut ConstraintEval, row: usize, r: &Row) {
    out.residual[row] = r.residual;
    for k in 0..2 {
        set_row(&mut out.d_position[k], row, &r.d_position[k]);
        set_row(&mut out.d_rotation[k], row, &r.d_rotation[k]);
    }
    out.convective[row] = r.convective;
    out.time_derivative[row] = 0.0;
}

/// Row `row` of a rows×3 column-major gradient set to `v`.
fn put_row(m: &mut DMatrix<f64>, row: usize, v: &Vector3<f64>) {
    let rows = m.nrows();
    let s = m.as_mut_slice();
    s[row] = v[0];
    s[rows + row] = v[1];
    s[2 * rows + row] = v[2];
}

impl Constraint for GenericJoint {
    fn evaluate_position(
        &self,
        _t: f64,
        markers: [&MarkerKinematics; 2],
        out: &mut ConstraintEval,
    ) {
        // the rows of `translation_row` and `angle_row` without their convective parts
        let [m0, m1] = markers;
        let e0 = m0.rotation * self.frame0;
        let e1 = m1.rotation * self.frame1;
        let d = m1.position - m0.position;
        let mut row = 0;
        for &i in &self.translation_axes {
            let e = e0.column(i).into_owned();
            out.residual[row] = e.dot(&d);
            put_row(&mut out.d_position[0], row, &-e);
            put_row(&mut out.d_position[1], row, &e);
            put_row(&mut out.d_rotation[0], row, &e.cross(&d));
            put_row(&mut out.d_rotation[1], row, &Vector3::zeros());
            row += 1;
        }
        for &(a, b) in &self.angle_pairs {
            let (ea, eb) = (e0.column(a).into_owned(), e1.column(b).into_owned());
            let c = ea.cross(&eb);
            out.residual[row] = ea.dot(&eb);
            put_row(&mut out.d_position[0], row, &Vector3::zeros());
            put_row(&mut out.d_position[1], row, &Vector3::zeros());
            put_row(&mut out.d_rotation[0], row, &c);
            put_row(&mut out.d_rotation[1], row, &-c);
            row += 1;
        }
        for r in 0..row {
            out.time_derivative[r] = 0.0;
        }
    }

    /// The rows of `evaluate_position` contracted with the weights as they are formed: a
    /// translation row adds −c e to F₀, c e to F₁ and c (e × d) to T₀, an angle row c (a × b)
    /// to T₀ and −c (a × b) to T₁ (docs/theory.md §16.20); the same products and sums in the
    /// same row order as the default, without the zero gradients.
    fn position_forces(
        &self,
        _t: f64,
        markers: [&MarkerKinematics; 2],
        c: &[f64],
        _scratch: &mut ConstraintEval,
        residual: &mut [f64],
        forces: &mut [Vector3<f64>; 4],
    ) {
        let [m0, m1] = markers;
        let e0 = m0.rotation * self.frame0;
        let e1 = m1.rotation * self.frame1;
        let d = m1.position - m0.position;
        let [f0, t0, f1, t1] = forces;
        let nt = self.translation_axes.len();
        for ((&i, r), &ck) in self.translation_axes.iter().zip(&mut *residual).zip(c) {
            let e = e0.column(i).into_owned();
            *r = e.dot(&d);
            // c·(−e) and c·e as the default's c times the stored gradient, bit for bit
            *f0 += -e * ck;
            *f1 += e * ck;
            *t0 += e.cross(&d) * ck;
        }
        let rest = residual[nt..].iter_mut().zip(&c[nt..]);
        for (&(a, b), (r, &ck)) in self.angle_pairs.iter().zip(rest) {
            let (ea, eb) = (e0.column(a).into_owned(), e1.column(b).into_owned());
            let n = ea.cross(&eb);
            *r = ea.dot(&eb);
            *t0 += n * ck;
            *t1 += -n * ck;
        }
    }

    fn joint_frames(&self) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        Some((self.frame0, self.frame1))
    }

    fn pose_only(&self) -> bool {
        true
    }

    fn rows(&self) -> usize {
        self.translation_axes.len() + self.angle_pairs.len()
    }

    fn row_scale(&self, row: usize) -> f64 {
        if row < self.translation_axes.len() {
            self.length_scale
        } else {
            1.0
        }
    }

    fn row_scales(&self, out: &mut Vec<f64>) {
        let nt = self.translation_axes.len();
        out.extend(std::iter::repeat_n(self.length_scale, nt));
        out.extend(std::iter::repeat_n(1.0, self.angle_pairs.len()));
    }

    /// The locked relative DOF of the row in the joint frame: `x`, `y`, `z` (translations) or
    /// `rx`, `ry`, `rz` (rotations).
    fn row_name(&self, row: usize) -> String {
        const AXES: [&str; 3] = ["x", "y", "z"];
        let nt = self.translation_axes.len();
        if row < nt {
            return AXES[self.translation_axes[row]].to_string();
        }
        let locked: Vec<usize> = (0..3).filter(|&i| self.lock[3 + i]).collect();
        match locked.get(row - nt) {
            Some(&i) => format!("r{}", AXES[i]),
            None => row.to_string(),
        }
    }

    fn evaluate(&self, _t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        let [m0, m1] = markers;
        let e0 = m0.rotation * self.frame0;
        let e1 = m1.rotation * self.frame1;
        let mut row = 0;
        for &i in &self.translation_axes {
            write_row(
                out,
                row,
                &translation_row(&e0.column(i).into_owned(), m0, m1),
            );
            row += 1;
        }
        for &(a, b) in &self.angle_pairs {
            let r = angle_row(
                &e0.column(a).into_owned(),
                &e1.column(b).into_owned(),
                &m0.angular_velocity,
                &m1.angular_velocity,
            );
            write_row(out, row, &r);
            row += 1;
        }
    }
}
