//! Reaction force and torque of a joint from its Lagrange multipliers.

use nalgebra::{DVector, Vector3};

use crate::interaction::ConstraintEval;

/// Global force \[N\] and torque \[N·m\] the joint exerts on marker `marker` (0 or 1) for
/// multipliers `lambda` (one per row): F = −(∂g/∂p_k)ᵀ λ, T = −(∂g/∂θ_k)ᵀ λ.
///
/// Sign convention: the body equations are M q̈ = f − Jᵀλ, so −Jᵀλ is the generalized
/// reaction, which the marker Jacobians split into this force and torque. `lambda` must have
/// `eval.residual.len()` entries and `marker` must be 0 or 1 (programming errors panic).
pub fn reaction_on(
    marker: usize,
    eval: &ConstraintEval,
    lambda: &DVector<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let f = -eval.d_position[marker].tr_mul(lambda);
    let t = -eval.d_rotation[marker].tr_mul(lambda);
    (
        Vector3::new(f[0], f[1], f[2]),
        Vector3::new(t[0], t[1], t[2]),
    )
}

/// Reaction `(force_on_1, torque_on_1)` at marker 1, global: −(∂g/∂p1)ᵀλ, −(∂g/∂θ1)ᵀλ
/// (see [`reaction_on`] for the sign convention).
pub fn reaction(eval: &ConstraintEval, lambda: &DVector<f64>) -> (Vector3<f64>, Vector3<f64>) {
    reaction_on(1, eval, lambda)
}
