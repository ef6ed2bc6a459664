//! The two kinds of scalar equations a generic joint is made of, with their gradients with
//! respect to the markers' positions p_k and global small rotations θ_k and the velocity-product
//! part of their second time derivative (δR = θ~ R, Ṙ = ω~ R, hence ė = ω × e for a frame axis).

use nalgebra::Vector3;

use crate::marker::MarkerKinematics;

/// One evaluated equation row g between markers 0 and 1.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Row {
    /// Residual g.
    pub residual: f64,
    /// ∂g/∂p_k (k = 0, 1).
    pub d_position: [Vector3<f64>; 2],
    /// ∂g/∂θ_k (k = 0, 1).
    pub d_rotation: [Vector3<f64>; 2],
    /// Part of g̈ that is quadratic in the velocities.
    pub convective: f64,
}

/// Translation row g = e·(p1 − p0) with `e` a global joint axis fixed on marker 0 [m].
///
/// ∂g/∂p1 = e, ∂g/∂p0 = −e, ∂g/∂θ0 = e × d (d = p1 − p0), ∂g/∂θ1 = 0;
/// convective = (ω0 × (ω0 × e))·d + 2 (ω0 × e)·(ṗ1 − ṗ0).
pub(crate) fn translation_row(
    e: &Vector3<f64>,
    m0: &MarkerKinematics,
    m1: &MarkerKinematics,
) -> Row {
    let d = m1.position - m0.position;
    let d_dot = m1.velocity - m0.velocity;
    let w0 = &m0.angular_velocity;
    let e_dot = w0.cross(e);
    Row {
        residual: e.dot(&d),
        d_position: [-e, *e],
        d_rotation: [e.cross(&d), Vector3::zeros()],
        convective: w0.cross(&e_dot).dot(&d) + 2.0 * e_dot.dot(&d_dot),
    }
}

/// Angle row g = a·b with `a` a global joint axis fixed on marker 0 and `b` one fixed on
/// marker 1 (dimensionless; zero when they are perpendicular).
///
/// With c = a × b: ∂g/∂θ0 = c, ∂g/∂θ1 = −c, ∂g/∂p = 0;
/// convective = (ω0 × (ω0 × a))·b + 2 (ω0 × a)·(ω1 × b) + a·(ω1 × (ω1 × b)).
pub(crate) fn angle_row(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    w0: &Vector3<f64>,
    w1: &Vector3<f64>,
) -> Row {
    let c = a.cross(b);
    let a_dot = w0.cross(a);
    let b_dot = w1.cross(b);
    Row {
        residual: a.dot(b),
        d_position: [Vector3::zeros(), Vector3::zeros()],
        d_rotation: [c, -c],
        convective: w0.cross(&a_dot).dot(b) + 2.0 * a_dot.dot(&b_dot) + a.dot(&w1.cross(&b_dot)),
    }
}
