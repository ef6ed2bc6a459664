//! The inertial part of the Newton residual of a body in natural coordinates (FNCF,
//! docs/theory.md §11.9) in one pass: M(q) q̈ − f_v(q, q̇) − f_g(q) for
//! q = [r₀ (3), a₁, a₂, a₃ (9), ζ (m)], the same numbers as the FNCF mass times q̈ minus its
//! quadratic velocity vector and gravity (docs/theory.md §11.3, §11.4), with two products over
//! the Ψ–Ψ Grams S_ab\[k, j\] instead of three: P_j = Gram(x̄ + Ψζ, ψ_j) (9m × m), and the modal
//! rows' Σₖ ⟨E ζ̈ₖ + 2 W ζ̇ₖ, S[k, j]⟩ (m × 9m), which replaces the two products Gram(Ψζ̈, ψ_j)
//! and Gram(Ψζ̇, ψ_j); nothing is allocated.
//!
//! With A = [a₁ a₂ a₃], E = AᵀA, W = AᵀȦ, X = AᵀÄ, c = mχ + M_ΦtΨ ζ, G = Gram(p, p),
//! H = Σ P_j ζ̇_j, Z = Σ P_j ζ̈_j, ⟨C, D⟩ = tr(C D):
//!
//! ```text
//! r_r = m (r̈₀ − g) + Ä c + A Φζ̈ + 2 Ȧ Φζ̇
//! r_A = (r̈₀ − g) cᵀ + Ä Gᵀ + A Zᵀ + 2 Ȧ Hᵀ
//! r_j = Φ_jᵀ Aᵀ(r̈₀ − g) + ⟨X, P_j⟩ + Σ_k ⟨E ζ̈_k + 2 W ζ̇_k, S[k, j]⟩
//! ```

use std::cell::RefCell;
use std::sync::OnceLock;

use nalgebra::{Matrix3, Vector3};

use super::{gemv_columns, ReducedInertia};

thread_local! {
    /// Scratch for the Grams P (9m) and the weights (9m) of one evaluation, kept per thread.
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// First modal coordinate of a body in natural coordinates: after r₀ (3) and a₁, a₂, a₃ (9).
const FIRST_MODAL: usize = 12;

/// The Ψ–Ψ Grams arranged for the modal rows (m × 9m, column-major: row j, column 9k + ab
/// holds S_ab\[k, j\]), so that Σₖ ⟨Cₖ, S[k, j]⟩ for all j is one product with the 9m weights
/// Cₖ. Built on first use (only natural-coordinate bodies need it); derived from the other
/// invariants, so it takes no part in comparisons.
#[derive(Debug, Clone, Default)]
pub(super) struct NaturalGrams(OnceLock<Vec<f64>>);

impl PartialEq for NaturalGrams {
    fn eq(&self, _other: &NaturalGrams) -> bool {
        true
    }
}

/// [`NaturalGrams`] from the stacked Grams `combo` (9m × m, column k, row 9j + ab).
fn arrange(combo: &[f64], m: usize) -> Vec<f64> {
    let mut out = vec![0.0; 9 * m * m];
    for k in 0..m {
        for j in 0..m {
            for ab in 0..9 {
                out[(9 * k + ab) * m + j] = combo[k * 9 * m + 9 * j + ab];
            }
        }
    }
    out
}

/// The state of one body in natural coordinates for [`ReducedInertia::natural_residual`].
pub struct NaturalMotion<'a> {
    /// A = [a₁ a₂ a₃] (the frame vectors as columns; not necessarily orthonormal).
    pub a: &'a Matrix3<f64>,
    /// Ȧ \[1/s\].
    pub a_dot: &'a Matrix3<f64>,
    /// Modal coordinates ζ (m).
    pub zeta: &'a [f64],
    /// Modal velocities ζ̇ (m).
    pub zeta_dot: &'a [f64],
    /// Accelerations q̈ = [r̈₀, ä₁, ä₂, ä₃, ζ̈] (12 + m).
    pub acc: &'a [f64],
}

/// Row-major entries (3a + b) of Cᵀ scaled by `s`: C\[(b, a)\] · s.
fn transposed_row_major(c: &Matrix3<f64>, s: f64) -> [f64; 9] {
    let mut out = [0.0; 9];
    for a in 0..3 {
        for b in 0..3 {
            out[3 * a + b] = c[(b, a)] * s;
        }
    }
    out
}

impl ReducedInertia {
    /// Sets `out` (12 + m) to M(q) q̈ − f_v − f_g of the natural-coordinate body for gravity
    /// `gravity` \[m/s²\] (see the module doc; the elastic and damping forces are not included).
    pub fn natural_residual(&self, s: &NaturalMotion<'_>, gravity: &Vector3<f64>, out: &mut [f64]) {
        let m = self.n_modes();
        assert!(
            s.zeta.len() == m
                && s.zeta_dot.len() == m
                && s.acc.len() == FIRST_MODAL + m
                && out.len() == FIRST_MODAL + m,
            "natural_residual: {m} modes need ζ, ζ̇ of {m} and q̈, out of {}",
            FIRST_MODAL + m
        );
        let acc = s.acc;
        let lin = Vector3::new(acc[0], acc[1], acc[2]) - gravity;
        let a_acc = Matrix3::from_column_slice(&acc[3..FIRST_MODAL]);
        let za = &acc[FIRST_MODAL..];
        let at = s.a.transpose();
        let e = transposed_row_major(&(at * s.a), 1.0);
        let w2 = transposed_row_major(&(at * s.a_dot), 2.0);
        let x = transposed_row_major(&(at * a_acc), 1.0);
        let lin_body = at * lin;
        let rows = &mut out[FIRST_MODAL..];
        rows.fill(0.0);
        let stack = self.natural.0.get_or_init(|| arrange(&self.combo, m));
        // Σ_j P_j ζ_j, Σ_j P_j ζ̇_j, Σ_j P_j ζ̈_j and Σ_j x_j ζ_j (row-major 3×3 each)
        let (mut p_u, mut h, mut p_za, mut u_x) = ([0.0; 9], [0.0; 9], [0.0; 9], [0.0; 9]);
        let (mut phi_z, mut phi_zd, mut phi_za) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        SCRATCH.with_borrow_mut(|buf| {
            if buf.len() != 18 * m {
                buf.clear();
                buf.resize(18 * m, 0.0);
            }
            let (p, weights) = buf.split_at_mut(9 * m);
            // P_j = Gram(x̄, ψ_j) + Σₖ S[k, j] ζₖ (one 9m × m product)
            p.copy_from_slice(&self.x_flat);
            gemv_columns(&self.combo, s.zeta, p);
            // Σₖ ⟨E ζ̈ₖ + 2 W ζ̇ₖ, S[k, j]⟩ for all j (one m × 9m product)
            for ((wk, &zz), &zd) in weights.chunks_exact_mut(9).zip(za).zip(s.zeta_dot) {
                for ab in 0..9 {
                    wk[ab] = e[ab] * zz + w2[ab] * zd;
                }
            }
            gemv_columns(stack, weights, rows);
            // the per-mode sums over P_j
            let phit = self.phit_psi.as_slice().chunks_exact(3);
            for (j, (((pj, xj), r), phi)) in p
                .chunks_exact(9)
                .zip(self.x_flat.chunks_exact(9))
                .zip(rows.iter_mut())
                .zip(phit)
                .enumerate()
            {
                let phi = Vector3::new(phi[0], phi[1], phi[2]);
                let (z, zd, zz) = (s.zeta[j], s.zeta_dot[j], za[j]);
                phi_z += phi * z;
                phi_zd += phi * zd;
                phi_za += phi * zz;
                let mut inner = 0.0;
                for ab in 0..9 {
                    p_u[ab] += pj[ab] * z;
                    h[ab] += pj[ab] * zd;
                    p_za[ab] += pj[ab] * zz;
                    u_x[ab] += xj[ab] * z;
                    inner += pj[ab] * x[ab];
                }
                *r += phi.dot(&lin_body) + inner;
            }
        });
        let c = self.first_moment + phi_z;
        // G = Gram(p, p) = Gram(x̄, x̄) + Gram(u, x̄) + Gram(p, u), u = Ψζ
        let mut gpp = self.second_moment;
        for a in 0..3 {
            for b in 0..3 {
                gpp[(a, b)] += u_x[3 * b + a] + p_u[3 * a + b];
            }
        }
        let h = Matrix3::from_row_slice(&h);
        let p_za = Matrix3::from_row_slice(&p_za);
        let r_r = lin * self.mass + a_acc * c + s.a * phi_za + s.a_dot * phi_zd * 2.0;
        let r_a = lin * c.transpose()
            + a_acc * gpp.transpose()
            + s.a * p_za.transpose()
            + s.a_dot * h.transpose() * 2.0;
        out[..3].copy_from_slice(r_r.as_slice());
        out[3..FIRST_MODAL].copy_from_slice(r_a.as_slice());
    }
}
