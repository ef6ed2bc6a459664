//! Logarithm of a rotation matrix and the inverse of the exponential map's left tangent.

use nalgebra::{Matrix3, Vector3};

use crate::rotation::{ep_from_rotation, skew};

/// Rotation vector φ \[rad\] with exp(φ~) = `r`, |φ| ∈ [0, π] (from the Euler parameters, so
/// accurate near 0 and near π; at exactly π the sign is arbitrary). `r` must be orthonormal.
pub fn log_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = ep_from_rotation(r);
    let (s, v) = (q[0], Vector3::new(q[1], q[2], q[3]));
    let n = v.norm();
    if n < 1e-8 {
        // 2 atan(n/s)/n = (2/s)(1 − n²/(3 s²) + …); the dropped term is below 1e-16 relative.
        v * (2.0 / s)
    } else {
        v * (2.0 * n.atan2(s) / n)
    }
}

/// Inverse of the left tangent operator ([`crate::rotation::exp_left_tangent`]):
/// T_l⁻¹(φ) = I − φ~/2 + β φ~², β = (1 − (a/2) cot(a/2)) / a², a = |φ| (series for small a);
/// singular at a = 2π.
pub fn inverse_left_tangent(phi: &Vector3<f64>) -> Matrix3<f64> {
    let a = phi.norm();
    let beta = if a < 1e-3 {
        1.0 / 12.0 + a * a / 720.0 + a.powi(4) / 30240.0
    } else {
        let half = 0.5 * a;
        (1.0 - half / half.tan()) / (a * a)
    };
    let s = skew(phi);
    Matrix3::identity() - s * 0.5 + s * s * beta
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{exp_left_tangent, exp_rotation};

    #[test]
    fn log_inverts_exp_over_the_whole_range() {
        let dir = Vector3::new(0.3, -0.9, 0.4).normalize();
        for a in [
            0.0,
            1e-12,
            1e-7,
            1e-3,
            0.5,
            2.0,
            3.0,
            std::f64::consts::PI - 1e-5,
        ] {
            let phi = dir * a;
            let back = log_rotation(&exp_rotation(&phi));
            assert!((back - phi).norm() < 1e-14 + 1e-12 * a, "a = {a}: {back}");
        }
    }

    #[test]
    fn inverse_left_tangent_inverts_the_left_tangent() {
        let dir = Vector3::new(-0.2, 0.5, 0.8).normalize();
        for a in [0.0, 1e-6, 9.99e-4, 1.001e-3, 0.7, 2.5, 3.1] {
            let phi = dir * a;
            let err =
                (inverse_left_tangent(&phi) * exp_left_tangent(&phi) - Matrix3::identity()).norm();
            // exp_left_tangent's closed form cancels to ~1e-13 just above its series threshold.
            assert!(err < 1e-12, "a = {a}: {err:.2e}");
        }
    }
}
