//! Rank-one ("good" Broyden) updates of modified Newton's kept iteration matrix between
//! refreshes (docs/theory.md §16.23).
//!
//! With the kept matrix's inverse H₀ = S_k⁻¹ and full steps s_j = −H_j F_j, Broyden's good
//! update B_(j+1) = B_j + F_(j+1) s_jᵀ / (s_jᵀ s_j) has, by Sherman–Morrison, the inverse
//! H_(j+1) = (I + a_j s_jᵀ) H_j with a_j = z / (s_jᵀ s_j − s_jᵀ z), z = −H_j F_(j+1), and the
//! next step s_(j+1) = z + a_j (s_jᵀ z) (Broyden 1965; Kelley, *Iterative Methods for Linear
//! and Nonlinear Equations*, SIAM 1995, section 7.3). Only the pairs (a_j, s_j) are stored: applying
//! k updates to a solve of the kept factor costs 4 n k flops. The updates are kept across
//! steps (a secant pair is formed only between two iterates of one step's residual) and
//! dropped when the matrix is refreshed or their number reaches the cap.

/// The stored updates of one kept factorisation.
#[derive(Debug, Clone, Default)]
pub(crate) struct BroydenUpdates {
    /// Largest number of updates before they are dropped (0: off).
    cap: usize,
    /// Unknowns n (coordinates and multipliers).
    dim: usize,
    /// The pairs (a_j, s_j), each `dim` long, one after the other.
    pairs: Vec<f64>,
    /// The last increment of the current attempt, if any: the s of the next secant pair.
    last: Vec<f64>,
    has_last: bool,
}

impl BroydenUpdates {
    /// Updates of at most `cap` pairs on `dim` unknowns (`cap` = 0: none are made).
    pub(crate) fn new(cap: usize, dim: usize) -> BroydenUpdates {
        BroydenUpdates {
            cap,
            dim,
            pairs: Vec::new(),
            last: vec![0.0; if cap > 0 { dim } else { 0 }],
            has_last: false,
        }
    }

    /// Whether updates are made at all.
    #[inline]
    pub(crate) fn enabled(&self) -> bool {
        self.cap > 0
    }

    /// Number of stored updates.
    pub(crate) fn len(&self) -> usize {
        self.pairs.len() / (2 * self.dim.max(1))
    }

    /// Drops every update (the kept matrix was refreshed) and the attempt's last increment.
    #[inline]
    pub(crate) fn clear(&mut self) {
        self.pairs.clear();
        self.has_last = false;
    }

    /// A new attempt begins: its residual is another function, so the previous increment forms
    /// no secant pair with its first iterate. The stored updates stay.
    #[inline]
    pub(crate) fn new_attempt(&mut self) {
        self.has_last = false;
    }

    /// Turns `delta` = −H₀ F (the kept factor's increment at the current iterate) into the
    /// updated increment −H F, forms the secant pair with the attempt's previous increment
    /// and returns whether a pair was added. A `delta` of another length than the stored
    /// pairs' (the system's rows changed) drops them first.
    pub(crate) fn update_increment(&mut self, delta: &mut [f64]) -> bool {
        if !self.enabled() {
            return false;
        }
        if delta.len() != self.dim {
            *self = BroydenUpdates::new(self.cap, delta.len());
        }
        let n = self.dim;
        // z = H_k (−F): the stored factors (I + a_j s_jᵀ) in the order they were made
        for pair in self.pairs.chunks_exact(2 * n) {
            let (a, s) = pair.split_at(n);
            let c = dot(s, delta);
            axpy(c, a, delta);
        }
        let mut added = false;
        if self.has_last {
            let s = &self.last;
            let ss = dot(s, s);
            let sz = dot(s, delta);
            let denom = ss - sz;
            // a nearly singular update (s_jᵀ H_j y_j ≈ 0) is skipped (Kelley, section 7.3: restart)
            if ss > 0.0 && denom.abs() > 1e-8 * ss {
                if self.len() >= self.cap {
                    // at the cap: back to the kept factor alone, whose increment `delta` is
                    // not, so it forms no pair with the next one either
                    self.pairs.clear();
                    self.has_last = false;
                    return false;
                } else {
                    let start = self.pairs.len();
                    self.pairs.extend(delta.iter().map(|z| z / denom));
                    self.pairs.extend_from_slice(s);
                    // the next increment s_(k+1) = z + a_k (s_kᵀ z) = z · ss / denom
                    let (a, _) = self.pairs[start..].split_at(n);
                    let c = sz;
                    for (d, a) in delta.iter_mut().zip(a) {
                        *d += c * a;
                    }
                    added = true;
                }
            }
        }
        self.last.copy_from_slice(delta);
        self.has_last = true;
        added
    }
}

/// aᵀb over four independent lanes (vectorised).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for ((s, x), y) in acc.iter_mut().zip(x).zip(y) {
            *s += x * y;
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn axpy(c: f64, a: &[f64], y: &mut [f64]) {
    for (y, a) in y.iter_mut().zip(a) {
        *y += c * a;
    }
}

#[cfg(test)]
mod tests {
    use super::BroydenUpdates;
    use nalgebra::{DMatrix, DVector};

    /// The stored product form equals the explicit Sherman–Morrison inverse of the good
    /// Broyden matrix, and the secant condition B_(k+1) s_k = y_k holds.
    #[test]
    fn product_form_equals_the_explicit_update() {
        let n = 5;
        let b0 = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                3.0
            } else {
                0.3 * (i + 2 * j) as f64 / n as f64
            }
        });
        let h0 = b0.clone().try_inverse().unwrap();
        // a mildly nonlinear F(x) = A x + 0.1 x³ − b with A ≠ B₀
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                4.0
            } else {
                0.5 * ((i * j) % 3) as f64
            }
        });
        let rhs = DVector::from_fn(n, |i, _| 1.0 + i as f64);
        let f = |x: &DVector<f64>| &a * x + x.map(|v| 0.1 * v * v * v) - &rhs;
        let mut up = BroydenUpdates::new(10, n);
        let mut x = DVector::zeros(n);
        let mut b = b0.clone();
        let mut prev: Option<(DVector<f64>, DVector<f64>)> = None; // (s, F before the step)
        for it in 0..12 {
            let fx = f(&x);
            if let Some((s, f_old)) = &prev {
                // explicit good Broyden: B += (y − B s) sᵀ / sᵀs
                let y = &fx - f_old;
                let corr = (&y - &b * s) * s.transpose() / s.dot(s);
                b += corr;
                let secant = (&b * s - &y).norm();
                assert!(secant < 1e-12 * y.norm().max(1.0), "secant {secant}");
            }
            let mut delta = -(&h0 * &fx);
            up.update_increment(delta.as_mut_slice());
            if it < 6 {
                // far from the root, where the two forms are well conditioned
                let explicit = -(b.clone().try_inverse().unwrap() * &fx);
                let d = (&delta - &explicit).norm();
                assert!(d < 1e-11 * explicit.norm(), "step {it} differs by {d}");
            }
            x += &delta;
            prev = Some((delta, fx));
        }
        // and it converges superlinearly (measured with the same data: 7e-12 after 12
        // iterations) where the kept matrix alone contracts by ≈ 0.97 per iteration
        assert!(f(&x).norm() < 1e-10, "residual {}", f(&x).norm());
        let mut kept = DVector::zeros(n);
        for _ in 0..12 {
            kept -= &h0 * f(&kept);
        }
        assert!(f(&kept).norm() > 0.5, "kept alone {}", f(&kept).norm());
    }

    #[test]
    fn a_new_attempt_forms_no_pair_and_the_cap_drops_all() {
        let mut up = BroydenUpdates::new(2, 3);
        let mut d = [1.0, 0.0, 0.0];
        assert!(!up.update_increment(&mut d));
        let mut d = [0.0, 1.0, 0.0];
        assert!(up.update_increment(&mut d));
        assert_eq!(up.len(), 1);
        up.new_attempt();
        let mut d = [0.0, 0.0, 1.0];
        assert!(!up.update_increment(&mut d));
        assert_eq!(up.len(), 1);
        let mut d = [0.5, 0.0, 0.5];
        assert!(up.update_increment(&mut d));
        assert_eq!(up.len(), 2);
        let mut d = [0.0, 2.0, 1.0];
        assert!(!up.update_increment(&mut d)); // at the cap: dropped
        assert_eq!(up.len(), 0);
        up.clear();
        assert_eq!(up.len(), 0);
    }
}
