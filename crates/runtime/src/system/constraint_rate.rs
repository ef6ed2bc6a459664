//! The q-derivative of the body-internal velocity rows J(q) q̇, which the stabilized rows of
//! generalized-α solve on velocity level (docs/theory.md §16.2). Newton's unknown x = q̈ moves
//! both q = q̂ + β'h² x and q̇ = v̂ + γ'h x, so the exact derivative of the scaled row
//! J(q) q̇ / (γ'h) is `J + (β'h²/γ'h) ∂(J q̇)/∂q`; the second part is what this module gives
//! (docs/theory.md §16.7: for the Euler-parameter row 2θᵀθ̇ it is 2θ̇ᵀ, of relative size
//! (β'/γ') h |θ̇| — 8e-3 on a rotor spinning at 50 Hz with h = 1e-4 s, where leaving it out made
//! every step take a third Newton iteration).

use super::System;
use crate::formulation::BodyConstraintEval;
use nalgebra::{DMatrix, DVector};

/// Relative step of the central differences (the Euler-parameter row is linear in q, so they
/// are exact up to round-off there).
const STEP: f64 = 1e-6;

impl System {
    /// Entries `(row, column, value)` of ∂(J q̇)/∂q for the body-internal rows (rows
    /// `0..n_body_constraints()`, global columns) at (q, q̇): in closed form where the body
    /// gives it ([`crate::formulation::BodyConstraints::rate_jacobian`]: the Euler-parameter
    /// row, 2θ̇ᵀ), else by central differences of the body's Jacobian along its own
    /// coordinates; entries below 1e-14 of the row's largest are left out. (The differences
    /// cost 1.3e5 instructions per refresh on the slider-crank, 4 % of its run.)
    pub(crate) fn body_rate_jacobian(&self, q: &[f64], v: &[f64]) -> Vec<(usize, usize, f64)> {
        let mut out = Vec::new();
        let mut row = 0;
        let mut own = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            let nc = b.n_constraints();
            if nc == 0 {
                continue;
            }
            let r = self.range(i);
            own.clear();
            if b.rate_jacobian(&q[r.clone()], &v[r.clone()], &mut own) {
                for k in 0..nc {
                    let top = own
                        .iter()
                        .filter(|e| e.0 == k)
                        .fold(0.0f64, |a, e| a.max(e.2.abs()));
                    out.extend(
                        own.iter()
                            .filter(|e| e.0 == k && e.2.abs() > 1e-14 * top)
                            .map(|&(rk, c, d)| (row + rk, r.start + c, d)),
                    );
                }
                row += nc;
                continue;
            }
            let n = r.len();
            let vb = &v[r.clone()];
            let mut qb = q[r.clone()].to_vec();
            let mut eval = BodyConstraintEval {
                residual: DVector::zeros(nc),
                jacobian: DMatrix::zeros(nc, n),
                convective: DVector::zeros(nc),
            };
            let rate = |qb: &[f64], eval: &mut BodyConstraintEval| -> DVector<f64> {
                b.constraints(qb, vb, eval);
                &eval.jacobian * DVector::from_column_slice(vb)
            };
            let mut d = DMatrix::zeros(nc, n);
            for c in 0..n {
                let x = qb[c];
                let eps = STEP * (1.0 + x.abs());
                qb[c] = x + eps;
                let plus = rate(&qb, &mut eval);
                qb[c] = x - eps;
                let minus = rate(&qb, &mut eval);
                qb[c] = x;
                d.set_column(c, &((plus - minus) / (2.0 * eps)));
            }
            for k in 0..nc {
                let top = d.row(k).amax();
                for c in 0..n {
                    if d[(k, c)].abs() > 1e-14 * top {
                        out.push((row + k, r.start + c, d[(k, c)]));
                    }
                }
            }
            row += nc;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formulation::{rigid_body, BodyConstraints, Formulation, InitialState};
    use nalgebra::{Matrix3, Vector3};

    /// The rigid body's closed-form 2θ̇ᵀ equals central differences of J(q) q̇ at a spinning,
    /// off-normalised state.
    #[test]
    fn closed_form_euler_rate_matches_differences() {
        let initial = InitialState {
            angular_velocity: Vector3::new(3.0, -1.0, 7.0),
            ..InitialState::default()
        };
        let body = rigid_body(
            "b",
            2.0,
            Vector3::new(0.1, 0.0, 0.0),
            Matrix3::identity(),
            &initial,
        )
        .unwrap();
        let (mut q, v) = body.initial_state();
        q[3] = 0.9;
        q[4] = 0.2;
        q[5] = -0.3;
        q[6] = 0.25;
        let mut own = Vec::new();
        assert!(body.rate_jacobian(q.as_slice(), v.as_slice(), &mut own));
        let n = q.len();
        let mut eval = BodyConstraintEval {
            residual: DVector::zeros(1),
            jacobian: DMatrix::zeros(1, n),
            convective: DVector::zeros(1),
        };
        let mut rate = |qq: &DVector<f64>| {
            body.constraints(qq.as_slice(), v.as_slice(), &mut eval);
            (&eval.jacobian * &v)[0]
        };
        for c in 0..n {
            let eps = 1e-6;
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[c] += eps;
            qm[c] -= eps;
            let fd = (rate(&qp) - rate(&qm)) / (2.0 * eps);
            let closed: f64 = own.iter().filter(|e| e.1 == c).map(|e| e.2).sum();
            assert!(
                (fd - closed).abs() <= 1e-8 * (1.0 + fd.abs()),
                "column {c}: differences {fd}, closed form {closed}"
            );
        }
        assert!(
            own.iter().any(|e| e.2 != 0.0),
            "a spinning body has a rate term"
        );
    }
}
