//! Translational spring-damper with stiffness and damping per axis, in global axes or in the
//! axes of the first marker (the translational part of a bushing; docs/theory.md §15.5).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::error::{check_non_negative, LoadError};
use crate::interaction::{Load, LoadEval, LoadPower};
use crate::marker::MarkerKinematics;
use crate::rotation::skew;

/// The axes in which a force element's per-axis stiffness and damping act.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementAxes {
    /// Global axes: fixed in space, whatever the bodies do.
    Global,
    /// The axes of the element's first marker (marker 0), moving with it.
    Marker,
}

/// Per-axis translational spring-damper from marker 0 to marker 1 (docs/theory.md §15.5).
///
/// With d = p1 − p0 and the axes E (E = I for [`ElementAxes::Global`], E = R0 for
/// [`ElementAxes::Marker`]) the deflection is u = Eᵀ d and its rate u̇ = ḋ (global) or
/// u̇ = R0ᵀ (ḋ − ω0 × d) (marker axes, the rate seen from marker 0). The force on marker 1 is
/// F1 = E f, f = −K (u − u₀) − C u̇ + f_p with K = diag(k), C = diag(c), the offset u₀ \[m\] and
/// the preload f_p \[N\] (force on marker 1 at u = u₀, axes E). Marker 0 takes F0 = −F1 and, in
/// marker axes, the torque T0 = −d × F1 (so the element's wrench is balanced about any point);
/// no torque in global axes. Potential ½ (u − u₀)ᵀ K (u − u₀) − f_pᵀ u, exact in both axes;
/// dissipation u̇ᵀ C u̇. d_pose and d_twist are exact.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSpringDamper {
    stiffness: Vector3<f64>,
    damping: Vector3<f64>,
    offset: Vector3<f64>,
    preload: Vector3<f64>,
    axes: ElementAxes,
}

impl AxisSpringDamper {
    /// Stiffness \[N/m\] and damping \[N·s/m\] per axis (finite, ≥ 0), the offset u₀ \[m\] and the
    /// preload f_p \[N\] (finite), in `axes`.
    pub fn new(
        stiffness: Vector3<f64>,
        damping: Vector3<f64>,
        offset: Vector3<f64>,
        preload: Vector3<f64>,
        axes: ElementAxes,
    ) -> Result<AxisSpringDamper, LoadError> {
        for k in stiffness.iter() {
            check_non_negative("per-axis spring stiffness [N/m]", *k)?;
        }
        for c in damping.iter() {
            check_non_negative("per-axis spring damping [N·s/m]", *c)?;
        }
        for (what, v) in [
            ("spring offset [m]", offset),
            ("spring preload [N]", preload),
        ] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(LoadError::NonFiniteVector {
                    what,
                    value: [v.x, v.y, v.z],
                });
            }
        }
        Ok(AxisSpringDamper {
            stiffness,
            damping,
            offset,
            preload,
            axes,
        })
    }

    /// The deflection u = Eᵀ (p1 − p0) \[m\] of two markers (what the default offset is made of).
    pub fn deflection(
        axes: ElementAxes,
        m0: &MarkerKinematics,
        m1: &MarkerKinematics,
    ) -> Vector3<f64> {
        let d = m1.position - m0.position;
        match axes {
            ElementAxes::Global => d,
            ElementAxes::Marker => m0.rotation.transpose() * d,
        }
    }

    /// The force F₁ \[N\] on the second marker and d = p₁ − p₀ \[m\] (as in [`Load::evaluate`]).
    fn force(&self, m0: &MarkerKinematics, m1: &MarkerKinematics) -> (Vector3<f64>, Vector3<f64>) {
        let (e, u, u_rate, _) = self.state(m0, m1);
        let stretch = u - self.offset;
        let kf = self.stiffness.component_mul(&stretch);
        let cf = self.damping.component_mul(&u_rate);
        (e * (-kf - cf + self.preload), m1.position - m0.position)
    }

    /// The axes E (I or R0), u, u̇ and the rate vector s = ḋ − ω0 × d (marker axes) of two markers.
    fn state(
        &self,
        m0: &MarkerKinematics,
        m1: &MarkerKinematics,
    ) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let d = m1.position - m0.position;
        let dd = m1.velocity - m0.velocity;
        match self.axes {
            ElementAxes::Global => (Matrix3::identity(), d, dd, dd),
            ElementAxes::Marker => {
                let e = m0.rotation;
                let s = dd - m0.angular_velocity.cross(&d);
                (e, e.transpose() * d, e.transpose() * s, s)
            }
        }
    }
}

impl Load for AxisSpringDamper {
    fn markers(&self) -> usize {
        2
    }

    fn state_dependent(&self) -> bool {
        true
    }

    fn evaluate_forces(&self, _t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        let (f1, d) = self.force(markers[0], markers[1]);
        out.force[0] = -f1;
        out.force[1] = f1;
        out.torque[0] = if self.axes == ElementAxes::Marker {
            -d.cross(&f1)
        } else {
            Vector3::zeros()
        };
        out.torque[1] = Vector3::zeros();
    }

    fn evaluate(&self, _t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        let (m0, m1) = (markers[0], markers[1]);
        let (e, u, u_rate, s) = self.state(m0, m1);
        let (k, c) = (
            Matrix3::from_diagonal(&self.stiffness),
            Matrix3::from_diagonal(&self.damping),
        );
        let stretch = u - self.offset;
        let f1 = e * (-(k * stretch) - c * u_rate + self.preload);
        let d = m1.position - m0.position;
        let marker_axes = self.axes == ElementAxes::Marker;
        out.force[0] = -f1;
        out.force[1] = f1;
        out.torque[0] = if marker_axes {
            -d.cross(&f1)
        } else {
            Vector3::zeros()
        };
        out.torque[1] = Vector3::zeros();
        // ∂F1 by pose [p0, θ0, p1] and twist [ṗ0, ω0, ṗ1] (docs/theory.md §15.5).
        let a = e * k * e.transpose();
        let b = e * c * e.transpose();
        let (dp1, dth0, dv1, dw0) = if marker_axes {
            let w0 = skew(&m0.angular_velocity);
            (
                -a + b * w0,
                -skew(&f1) - a * skew(&d) - b * skew(&s),
                -b,
                -b * skew(&d),
            )
        } else {
            (-a, Matrix3::zeros(), -b, Matrix3::zeros())
        };
        out.d_pose.fill(0.0);
        out.d_twist.fill(0.0);
        // columns: p0 = 0, θ0 = 3, p1 = 6 (θ1 = 9 does not enter); F1 rows 6, F0 = −F1 rows 0.
        let pose = [(0, -dp1), (3, dth0), (6, dp1)];
        let twist = [(0, -dv1), (3, dw0), (6, dv1)];
        for (target, cols) in [(&mut out.d_pose, pose), (&mut out.d_twist, twist)] {
            for (col, df1) in cols {
                target.fixed_view_mut::<3, 3>(6, col).copy_from(&df1);
                target.fixed_view_mut::<3, 3>(0, col).copy_from(&-df1);
            }
        }
        if marker_axes {
            // T0 = −d × F1: ∂T0 = F1~ ∂d − d~ ∂F1, ∂d/∂p1 = I, ∂d/∂p0 = −I.
            set_couple_rows(&mut out.d_pose, &d, &f1, true);
            set_couple_rows(&mut out.d_twist, &d, &f1, false);
        }
        out.potential = 0.5 * stretch.dot(&(k * stretch)) - self.preload.dot(&u);
    }

    /// ½ (u − u₀)ᵀ K (u − u₀) − f_pᵀ u, as in [`Load::evaluate`].
    fn potential(&self, _t: f64, markers: &[&MarkerKinematics]) -> f64 {
        let u = Self::deflection(self.axes, markers[0], markers[1]);
        let stretch = u - self.offset;
        let k = Matrix3::from_diagonal(&self.stiffness);
        0.5 * stretch.dot(&(k * stretch)) - self.preload.dot(&u)
    }

    /// In global axes the element reads the markers' positions and velocities only.
    fn reads_translation_only(&self) -> bool {
        self.axes == ElementAxes::Global
    }

    /// The damper dissipates u̇ᵀ C u̇; the spring and the preload have the potential of
    /// [`AxisSpringDamper`], so nothing is non-conservative (docs/theory.md §17).
    fn power(&self, _t: f64, markers: &[&MarkerKinematics]) -> LoadPower {
        let (_, _, u_rate, _) = self.state(markers[0], markers[1]);
        LoadPower {
            dissipated: u_rate.dot(&self.damping.component_mul(&u_rate)),
            nonconservative: 0.0,
        }
    }
}

/// Rows 3..6 (T0 = −d × F1) of a two-marker tangent from its F1 rows 6..9; `pose` adds the
/// F1~ ∂d/∂p terms.
fn set_couple_rows(m: &mut DMatrix<f64>, d: &Vector3<f64>, f1: &Vector3<f64>, pose: bool) {
    let dt = skew(d);
    for col in [0, 3, 6, 9] {
        let df1 = m.fixed_view::<3, 3>(6, col).into_owned();
        let mut dt0 = -dt * df1;
        if pose && col == 0 {
            dt0 -= skew(f1);
        }
        if pose && col == 6 {
            dt0 += skew(f1);
        }
        m.fixed_view_mut::<3, 3>(3, col).copy_from(&dt0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::test_support::{load_tangents_fd, power_split_error, relative_error, Lcg};

    fn springs() -> Vec<AxisSpringDamper> {
        let k = Vector3::new(2e3, 5e2, 0.0);
        let c = Vector3::new(3.0, 0.0, 7.0);
        let u0 = Vector3::new(0.1, -0.2, 0.05);
        let fp = Vector3::new(4.0, -1.0, 2.5);
        [ElementAxes::Global, ElementAxes::Marker]
            .into_iter()
            .flat_map(|axes| {
                [
                    AxisSpringDamper::new(k, c, u0, fp, axes).unwrap(),
                    AxisSpringDamper::new(
                        k,
                        Vector3::zeros(),
                        Vector3::zeros(),
                        Vector3::zeros(),
                        axes,
                    )
                    .unwrap(),
                ]
            })
            .collect()
    }

    fn evaluate(s: &AxisSpringDamper, m: &[MarkerKinematics]) -> LoadEval {
        let mut out = LoadEval::zeros(2);
        s.evaluate(0.0, &[&m[0], &m[1]], &mut out);
        out
    }

    /// The forces-only path of Newton's residual gives the forces and torques of `evaluate`.
    #[test]
    fn forces_only_match_evaluate() {
        let mut rng = Lcg::new(17);
        for s in springs() {
            let m = [rng.marker(), rng.marker()];
            let e = evaluate(&s, &m);
            let mut f = LoadEval::zeros(2);
            s.evaluate_forces(0.0, &[&m[0], &m[1]], &mut f);
            for k in 0..2 {
                let scale = e.force[1].norm().max(1.0);
                assert!(
                    (f.force[k] - e.force[k]).norm() <= 1e-14 * scale,
                    "{:?}",
                    s.axes
                );
                assert!(
                    (f.torque[k] - e.torque[k]).norm() <= 1e-14 * scale,
                    "{:?}",
                    s.axes
                );
            }
        }
    }

    #[test]
    fn tangents_match_central_differences() {
        let mut rng = Lcg::new(4711);
        for s in springs() {
            for _ in 0..3 {
                let m = [rng.marker(), rng.marker()];
                let e = evaluate(&s, &m);
                let (d_pose, d_twist) = load_tangents_fd(&s, 0.0, &m, 1e-6);
                let (ep, et) = (
                    relative_error(&e.d_pose, &d_pose),
                    relative_error(&e.d_twist, &d_twist),
                );
                assert!(ep < 1e-6 && et < 1e-6, "{:?}: {ep:.2e} {et:.2e}", s.axes);
                // balanced: forces sum to zero, and in marker axes the moments too
                assert!((e.force[0] + e.force[1]).norm() == 0.0);
                if s.axes == ElementAxes::Marker {
                    let moment = e.torque[0]
                        + e.torque[1]
                        + m[0].position.cross(&e.force[0])
                        + m[1].position.cross(&e.force[1]);
                    assert!(moment.norm() < 1e-12 * e.force[1].norm().max(1.0));
                }
            }
        }
    }

    #[test]
    fn power_is_minus_potential_rate_minus_dissipation() {
        let mut rng = Lcg::new(77);
        for s in springs() {
            let m = [rng.marker(), rng.marker()];
            let (err, split) = power_split_error(&s, 0.0, &m, 1e-6);
            assert!(err < 1e-8, "{:?}: {err:.2e}", s.axes);
            assert_eq!(split.nonconservative, 0.0);
        }
    }

    #[test]
    fn global_axes_give_minus_k_times_displacement_per_axis() {
        let k = Vector3::new(2e8, 2e8, 0.0);
        let s = AxisSpringDamper::new(
            k,
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            ElementAxes::Global,
        )
        .unwrap();
        let mut rng = Lcg::new(5);
        let m0 = rng.marker();
        let mut m1 = rng.marker();
        m1.position = m0.position + Vector3::new(1e-6, -2e-6, 3e-3);
        let e = evaluate(&s, &[m0, m1]);
        // (p0 + δ) − p0 loses digits of δ to round-off: 1e-9 relative
        assert!((e.force[1] - Vector3::new(-200.0, 400.0, 0.0)).norm() < 1e-9 * 447.0);
        assert_eq!(e.torque[0], Vector3::zeros());
        let err = AxisSpringDamper::new(
            Vector3::new(1.0, -1.0, 0.0),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            ElementAxes::Global,
        )
        .unwrap_err();
        assert!(err.to_string().contains("stiffness"), "{err}");
    }
}
