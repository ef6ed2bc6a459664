//! Constant joint frames: building them from a global axis and checking user-given ones.

use nalgebra::{Matrix3, Vector3};

use super::error::JointError;

/// Tolerance on ‖FᵀF − I‖ (Frobenius) for a matrix to count as a rotation.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// Check that `m` is a proper rotation (orthonormal, det = +1, finite); `which` names it in the
/// error.
pub fn check_rotation(m: &Matrix3<f64>, which: &'static str) -> Result<(), JointError> {
    let deviation = if m.iter().all(|x| x.is_finite()) {
        (m.transpose() * m - Matrix3::identity()).norm()
    } else {
        f64::NAN
    };
    if deviation.is_nan() || deviation > ORTHONORMAL_TOLERANCE {
        return Err(JointError::NotOrthonormal { which, deviation });
    }
    let determinant = m.determinant();
    if determinant < 0.0 {
        return Err(JointError::LeftHanded { which, determinant });
    }
    Ok(())
}

/// Constant local frames `(frame0, frame1)` for a joint whose z axis is `axis_global` at the
/// configuration where marker 0 has orientation `r0` and marker 1 has `r1`.
///
/// Both joint frames coincide there with the global frame E = [x y z], z = axis/|axis|, x the
/// unit vector orthogonal to z nearest the global axis least aligned with z, y = z × x; hence
/// frame0 = r0ᵀ E and frame1 = r1ᵀ E. Errors: zero or non-finite axis, non-rotation r0/r1.
pub fn joint_frames_for_axis(
    axis_global: &Vector3<f64>,
    r0: &Matrix3<f64>,
    r1: &Matrix3<f64>,
) -> Result<(Matrix3<f64>, Matrix3<f64>), JointError> {
    check_rotation(r0, "marker 0 rotation")?;
    check_rotation(r1, "marker 1 rotation")?;
    let length = axis_global.norm();
    if !(length.is_finite() && length > 0.0) {
        return Err(JointError::InvalidAxis {
            axis: [axis_global.x, axis_global.y, axis_global.z],
        });
    }
    let z = axis_global / length;
    let least_aligned = (0..3)
        .min_by(|&a, &b| z[a].abs().total_cmp(&z[b].abs()))
        .unwrap_or(0);
    let mut x = -z * z[least_aligned];
    x[least_aligned] += 1.0;
    let x = x.normalize();
    let y = z.cross(&x);
    let e = Matrix3::from_columns(&[x, y, z]);
    Ok((r0.transpose() * e, r1.transpose() * e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::exp_rotation;

    #[test]
    fn frames_put_joint_z_on_the_axis_for_both_markers() {
        let r0 = exp_rotation(&Vector3::new(0.3, -0.8, 1.1));
        let r1 = exp_rotation(&Vector3::new(-1.4, 0.2, 0.5));
        for axis in [
            Vector3::new(0.0, 0.0, 2.0),
            Vector3::new(1.0, -2.0, 0.5),
            Vector3::new(-1.0, 0.0, 0.0),
        ] {
            let (f0, f1) = joint_frames_for_axis(&axis, &r0, &r1).unwrap();
            let e0 = r0 * f0;
            let e1 = r1 * f1;
            assert!((e0 - e1).norm() < 1e-14);
            assert!((e0.column(2) - axis.normalize()).norm() < 1e-14);
            assert!(check_rotation(&f0, "frame0").is_ok());
            assert!(check_rotation(&f1, "frame1").is_ok());
        }
    }

    #[test]
    fn bad_axes_and_frames_are_rejected() {
        let i = Matrix3::identity();
        assert!(matches!(
            joint_frames_for_axis(&Vector3::zeros(), &i, &i),
            Err(JointError::InvalidAxis { .. })
        ));
        assert!(matches!(
            joint_frames_for_axis(&Vector3::new(f64::NAN, 0.0, 1.0), &i, &i),
            Err(JointError::InvalidAxis { .. })
        ));
        assert!(matches!(
            check_rotation(&(i * 2.0), "frame0"),
            Err(JointError::NotOrthonormal {
                which: "frame0",
                ..
            })
        ));
        assert!(matches!(
            check_rotation(
                &Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)),
                "frame1"
            ),
            Err(JointError::LeftHanded {
                which: "frame1",
                ..
            })
        ));
    }
}
