//! Rigid bodies: the floating-frame body with no modes (q = [r0, θ], Euler parameters).

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::ffrf::{FfrfBody, FfrfData, MarkerSource};
use super::inertia::{ModalDamping, ReducedInertia};
use super::InitialState;
use crate::error::RuntimeError;

/// A rigid body named `name` of mass `mass` \[kg\] with centre of mass `com` (body frame, m)
/// and inertia tensor `inertia_com` about the centre of mass in body axes \[kg·m²\]; the body
/// frame origin starts at `initial.position`.
pub fn rigid_body(
    name: &str,
    mass: f64,
    com: Vector3<f64>,
    inertia_com: Matrix3<f64>,
    initial: &InitialState,
) -> Result<FfrfBody, RuntimeError> {
    rigid_body_with_source(name, mass, com, inertia_com, initial, None)
}

/// [`rigid_body`] whose mesh nodes and interfaces come from `source` (a body file read with
/// zero modes: node and interface markers move rigidly with the body frame).
pub fn rigid_body_with_source(
    name: &str,
    mass: f64,
    com: Vector3<f64>,
    inertia_com: Matrix3<f64>,
    initial: &InitialState,
    source: Option<Box<dyn MarkerSource>>,
) -> Result<FfrfBody, RuntimeError> {
    let bad = |what: String| RuntimeError::Body {
        body: name.to_string(),
        what,
    };
    if !(mass > 0.0 && mass.is_finite()) {
        return Err(bad(format!("mass {mass} kg must be positive and finite")));
    }
    let sym = (inertia_com - inertia_com.transpose()).norm();
    let eig = ((inertia_com + inertia_com.transpose()) * 0.5).symmetric_eigen();
    let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    let triangle = {
        let e = &eig.eigenvalues;
        e[0] + e[1] >= e[2] * (1.0 - 1e-12)
            && e[1] + e[2] >= e[0] * (1.0 - 1e-12)
            && e[0] + e[2] >= e[1] * (1.0 - 1e-12)
    };
    if sym > 1e-9 * hi.abs().max(1e-300) || lo.is_nan() || lo <= 0.0 || !triangle {
        return Err(bad(format!(
            "inertia tensor must be symmetric positive definite and satisfy the triangle inequality (principal values {:?} kg·m²)",
            eig.eigenvalues.as_slice()
        )));
    }
    let data = FfrfData {
        inertia: ReducedInertia::rigid(mass, com, inertia_com),
        stiffness: DMatrix::zeros(0, 0),
        damping: ModalDamping::None,
    };
    FfrfBody::new(name, data, initial, source)
}
