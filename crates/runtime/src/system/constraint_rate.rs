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
    /// `0..n_body_constraints()`, global columns) at (q, q̇), by central differences of each
    /// body's Jacobian along its own coordinates; entries below 1e-14 of the row's largest are
    /// left out.
    pub(crate) fn body_rate_jacobian(&self, q: &[f64], v: &[f64]) -> Vec<(usize, usize, f64)> {
        let mut out = Vec::new();
        let mut row = 0;
        for (i, b) in self.bodies.iter().enumerate() {
            let nc = b.n_constraints();
            if nc == 0 {
                continue;
            }
            let r = self.range(i);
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
