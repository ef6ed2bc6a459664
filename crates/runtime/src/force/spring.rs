//! Linear translational spring-damper between the positions of two markers.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::error::{check_non_negative, LoadError};
use crate::interaction::{Load, LoadEval, LoadPower};
use crate::marker::MarkerKinematics;

/// Below this distance \[m\] between the markers the spring direction is undefined and the
/// fallback direction (global x) is used.
pub const MIN_SPRING_LENGTH: f64 = 1e-12;

/// Spring-damper along the line from marker 0 to marker 1: with d = p1 − p0, l = |d|, n = d/l
/// and l̇ = n·(ṗ1 − ṗ0), the tension s = k (l − L0) + c l̇ gives F1 = −s n on marker 1 and
/// F0 = +s n on marker 0; no torques; potential ½ k (l − L0)².
///
/// d_pose and d_twist are exact for l ≥ [`MIN_SPRING_LENGTH`]. Below it (markers on top of each
/// other) n is taken as the global x axis and held fixed: the force stays finite and balanced,
/// and the tangent is that of a spring with that frozen direction.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringDamper {
    stiffness: f64,
    damping: f64,
    free_length: f64,
}

impl SpringDamper {
    /// Spring of stiffness k \[N/m\], damping c \[N·s/m\] and free length L0 \[m\], all finite ≥ 0.
    pub fn new(stiffness: f64, damping: f64, free_length: f64) -> Result<SpringDamper, LoadError> {
        check_non_negative("spring stiffness [N/m]", stiffness)?;
        check_non_negative("spring damping [N·s/m]", damping)?;
        check_non_negative("spring free length [m]", free_length)?;
        Ok(SpringDamper {
            stiffness,
            damping,
            free_length,
        })
    }

    /// Stiffness k \[N/m\].
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Damping c \[N·s/m\].
    pub fn damping(&self) -> f64 {
        self.damping
    }

    /// Free length L0 \[m\].
    pub fn free_length(&self) -> f64 {
        self.free_length
    }
}

/// Fill the four 3×3 translational blocks of a two-marker tangent from a = ∂(s n)/∂d.
fn set_pair_blocks(m: &mut DMatrix<f64>, a: &Matrix3<f64>) {
    // ∂F1/∂x1 = −a, ∂F1/∂x0 = a, ∂F0/∂x1 = a, ∂F0/∂x0 = −a (x = p or ṗ).
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&-a);
    m.fixed_view_mut::<3, 3>(0, 6).copy_from(a);
    m.fixed_view_mut::<3, 3>(6, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(6, 6).copy_from(&-a);
}

impl Load for SpringDamper {
    fn markers(&self) -> usize {
        2
    }

    fn state_dependent(&self) -> bool {
        true
    }

    fn evaluate(&self, _t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        let (m0, m1) = (markers[0], markers[1]);
        let d = m1.position - m0.position;
        let u = m1.velocity - m0.velocity;
        let l = d.norm();
        // n and ∂n/∂d = (I − n nᵀ)/l (zero for the frozen fallback direction).
        let (n, dn_dd) = if l >= MIN_SPRING_LENGTH {
            let n = d / l;
            (n, (Matrix3::identity() - n * n.transpose()) / l)
        } else {
            (Vector3::x(), Matrix3::zeros())
        };
        let (k, c) = (self.stiffness, self.damping);
        let stretch = l - self.free_length;
        let tension = k * stretch + c * n.dot(&u);
        out.force[0] = n * tension;
        out.force[1] = -n * tension;
        out.torque[0] = Vector3::zeros();
        out.torque[1] = Vector3::zeros();
        // ∂(s n)/∂d = n (k n + c ∂n/∂dᵀ u)ᵀ + s ∂n/∂d.
        let a = n * (n * k + dn_dd * u * c).transpose() + dn_dd * tension;
        out.d_pose.fill(0.0);
        set_pair_blocks(&mut out.d_pose, &a);
        out.d_twist.fill(0.0);
        set_pair_blocks(&mut out.d_twist, &(n * n.transpose() * c));
        out.potential = 0.5 * k * stretch * stretch;
    }

    /// ½ k (l − L0)², as in [`Load::evaluate`].
    fn potential(&self, _t: f64, markers: &[&MarkerKinematics]) -> f64 {
        let stretch = (markers[1].position - markers[0].position).norm() - self.free_length;
        0.5 * self.stiffness * stretch * stretch
    }

    /// The element reads the markers' positions and velocities only.
    fn reads_translation_only(&self) -> bool {
        true
    }

    /// The damper dissipates c l̇² (docs/theory.md §17); the spring force has the potential
    /// ½ k (l − L0)², so nothing is non-conservative.
    fn power(&self, _t: f64, markers: &[&MarkerKinematics]) -> LoadPower {
        let (m0, m1) = (markers[0], markers[1]);
        let d = m1.position - m0.position;
        let l = d.norm();
        let n = if l >= MIN_SPRING_LENGTH {
            d / l
        } else {
            Vector3::x()
        };
        let rate = n.dot(&(m1.velocity - m0.velocity));
        LoadPower {
            dissipated: self.damping * rate * rate,
            nonconservative: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::test_support::{load_tangents_fd, power_split_error, relative_error, Lcg};

    fn evaluate(s: &SpringDamper, m: &[MarkerKinematics]) -> LoadEval {
        let mut out = LoadEval::zeros(2);
        s.evaluate(0.0, &[&m[0], &m[1]], &mut out);
        out
    }

    #[test]
    fn tangents_match_central_differences() {
        let mut rng = Lcg::new(31337);
        for (k, c, l0) in [
            (1e4, 30.0, 0.8),
            (2.0e3, 0.0, 0.0),
            (0.0, 5.0, 0.3),
            (5e2, 1.0, 3.0),
        ] {
            let spring = SpringDamper::new(k, c, l0).unwrap();
            let m = [rng.marker(), rng.marker()];
            let e = evaluate(&spring, &m);
            let (d_pose, d_twist) = load_tangents_fd(&spring, 0.0, &m, 1e-6);
            let (ep, et) = (
                relative_error(&e.d_pose, &d_pose),
                relative_error(&e.d_twist, &d_twist),
            );
            assert!(ep < 1e-6 && et < 1e-6, "k {k} c {c}: {ep:.2e} {et:.2e}");
            assert!((e.force[0] + e.force[1]).norm() < 1e-12 * e.force[0].norm());
            assert!(
                e.force[1].cross(&(m[1].position - m[0].position)).norm()
                    < 1e-9 * e.force[1].norm()
            );
        }
    }

    #[test]
    fn potential_gradient_is_the_spring_force() {
        let mut rng = Lcg::new(8);
        let spring = SpringDamper::new(1234.0, 0.0, 0.7).unwrap();
        let m = [rng.marker(), rng.marker()];
        let e = evaluate(&spring, &m);
        let h = 1e-6;
        for k in 0..2 {
            let grad = Vector3::from_fn(|i, _| {
                let (mut p, mut q) = (m.clone(), m.clone());
                p[k].position[i] += h;
                q[k].position[i] -= h;
                (evaluate(&spring, &p).potential - evaluate(&spring, &q).potential) / (2.0 * h)
            });
            assert!(
                (grad + e.force[k]).norm() < 1e-7 * e.force[k].norm(),
                "marker {k}"
            );
        }
        // Stretched spring pulls marker 1 towards marker 0.
        let d = m[1].position - m[0].position;
        assert_eq!(e.force[1].dot(&d) < 0.0, d.norm() > 0.7);
    }

    #[test]
    fn power_is_minus_potential_rate_minus_c_times_stretch_rate_squared() {
        let mut rng = Lcg::new(808);
        for (k, c, l0) in [(1e4, 30.0, 0.8), (2.0e3, 0.0, 0.0), (0.0, 5.0, 0.3)] {
            let spring = SpringDamper::new(k, c, l0).unwrap();
            let m = [rng.marker(), rng.marker()];
            let (err, split) = power_split_error(&spring, 0.0, &m, 1e-6);
            assert!(err < 1e-8, "k {k}, c {c}: {err:.2e}");
            let d = m[1].position - m[0].position;
            let rate = d.normalize().dot(&(m[1].velocity - m[0].velocity));
            assert!((split.dissipated - c * rate * rate).abs() <= 1e-12 * split.dissipated);
            assert_eq!(split.nonconservative, 0.0);
        }
    }

    #[test]
    fn coincident_markers_give_finite_balanced_forces() {
        let spring = SpringDamper::new(100.0, 2.0, 0.5).unwrap();
        let mut rng = Lcg::new(1);
        let m0 = rng.marker();
        let mut m1 = rng.marker();
        m1.position = m0.position;
        let u = m1.velocity - m0.velocity;
        let e = evaluate(&spring, &[m0, m1]);
        assert!(e.force[1]
            .iter()
            .chain(e.d_pose.iter())
            .all(|x| x.is_finite()));
        assert_eq!(e.force[0] + e.force[1], Vector3::zeros());
        // Fallback direction +x: tension k (0 − L0) + c (x·u), F1 = −tension x.
        let tension = 100.0 * -0.5 + 2.0 * u.x;
        assert_eq!(e.force[1], Vector3::new(-tension, 0.0, 0.0));
        assert_eq!(e.potential, 0.5 * 100.0 * 0.25);
        assert!(matches!(
            SpringDamper::new(-1.0, 0.0, 0.0),
            Err(LoadError::InvalidParameter { .. })
        ));
        assert!(SpringDamper::new(1.0, f64::NAN, 0.0)
            .unwrap_err()
            .to_string()
            .contains("damping"));
    }
}
