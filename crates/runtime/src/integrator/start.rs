//! Consistent initial accelerations and multipliers: solve
//! `[M J̃ᵀ; J̃ 0] [q̈; λ̃] = [f; −(J̃̇ q̇)]` at the initial state.

use nalgebra::{DMatrix, DVector};

use super::linear::{bordered_dense, Factor, SparseCache};
use super::State;
use crate::error::RuntimeError;
use crate::system::System;

/// Accelerations and scaled multipliers at (t, q, q̇) from the acceleration-level system
/// `[M J̃ᵀ; J̃ 0] [q̈; λ̃] = [f; −γ]`, or `None` if it is singular.
pub(crate) fn constrained_accelerations(
    system: &System,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = system.n_coordinates();
    let c = system.constraints(t, q.as_slice(), v.as_slice());
    let nc = c.residual.len();
    let mut rhs = DVector::zeros(n + nc);
    let mut f = vec![0.0; n];
    system.forces(t, q.as_slice(), v.as_slice(), &mut f);
    rhs.rows_mut(0, n).copy_from_slice(&f);
    rhs.rows_mut(n, nc).copy_from(&(-&c.convective));
    let factor = if system.is_sparse() {
        SparseCache::default().factor(system, t, q.as_slice(), v.as_slice(), &c, [1.0, 0.0, 0.0])?
    } else {
        let mut m = DMatrix::zeros(n, n);
        system.mass(q.as_slice(), &mut m);
        Factor::Dense(bordered_dense(&m, &c).lu())
    };
    let mut x = rhs;
    if !factor.solve_mut(&mut x) {
        return None;
    }
    Some((x.rows(0, n).into_owned(), x.rows(n, nc).into_owned()))
}

/// The state at `time` with consistent accelerations and multipliers for (q, q̇).
pub fn initial_accelerations(
    system: &System,
    time: f64,
    q: DVector<f64>,
    v: DVector<f64>,
) -> Result<State, RuntimeError> {
    let (a, lambda) = constrained_accelerations(system, time, &q, &v).ok_or_else(|| {
        RuntimeError::System(
            "the initial mass matrix with the constraints is singular: a body is not held \
             (check joints for redundant or missing constraints)"
                .to_string(),
        )
    })?;
    Ok(State {
        time,
        q,
        v,
        a,
        lambda,
    })
}
