//! The inertial part of a floating-frame body's Newton residual in one pass:
//! M(q) q̈ − f_v(q, q̇) − f_g(q) (generalized mass times accelerations, minus the quadratic
//! velocity vector and the exact gravity load), the same numbers as
//! [`ReducedInertia::mass_times`], [`ReducedInertia::quadratic_velocity`] and
//! [`ReducedInertia::add_gravity`] together, but with the ζ-Grams formed once, A and G_b
//! formed once and no allocation: it is evaluated in every Newton iteration.
//!
//! With P_j = Gram(x̄ + Ψζ, ψ_j) (3×3, from one 9m×m product), V_j = (Ψζ̇)~ᵀ M̄ ψ_j (from one
//! 3m×m product), w = G_b θ̇, ẇ = G_b θ̈ and c = mχ + M_ΦtΨ ζ:
//!
//! ```text
//! r_t = m (r̈₀ − g) + A [Φζ̈ − c×ẇ − w×(c×w) − 2 (Φζ̇)×w]
//! r_θ = G_bᵀ [c×Aᵀr̈₀ + J ẇ − b(ζ̈) + w×(J w) + 2 tt(H) w − c×Aᵀg]
//! r_j = Φ_jᵀ Aᵀ(r̈₀ − g) − ⟨P_j, B(ẇ) + |w|² I − w wᵀ⟩ + (M_ΨΨ ζ̈)_j − 2 w·V_j
//! ```
//!
//! where b(ζ̈) = Σ b_j ζ̈_j = tp(Σ P_j ζ̈_j), H = Σ P_j ζ̇_j, J = tt(Gram(p, p)), tt(C) = tr(C) I − Cᵀ,
//! tp(C) = (C₂₁ − C₁₂, C₀₂ − C₂₀, C₁₀ − C₀₁) and ⟨P, B(ẇ)⟩ = ẇ·tp(P).

use std::cell::RefCell;

use nalgebra::{Matrix3, Vector3, Vector4};

use super::{gemv_columns, tilde_plain, tilde_tilde, ReducedInertia};
use crate::rotation::{ep_g_local, ep_rotation};

thread_local! {
    /// Scratch for the Grams P (9m) and V (3m) of one evaluation, kept per thread.
    static SCRATCH: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

/// The state of one body for [`ReducedInertia::inertial_residual`]: coordinates, velocities
/// and accelerations split as q = [r₀, θ, ζ].
pub struct BodyMotion<'a> {
    /// Euler parameters θ (4).
    pub theta: &'a Vector4<f64>,
    /// Their rates θ̇ (4).
    pub theta_dot: &'a Vector4<f64>,
    /// Modal coordinates ζ (m).
    pub zeta: &'a [f64],
    /// Modal velocities ζ̇ (m).
    pub zeta_dot: &'a [f64],
    /// Accelerations q̈ = [r̈₀, θ̈, ζ̈] (7 + m).
    pub acc: &'a [f64],
}

impl ReducedInertia {
    /// Sets `out` (7 + m) to M(q) q̈ − f_v − f_g for gravity `gravity` \[m/s²\] (see the module
    /// doc; `frame_only_rotation` as in [`ReducedInertia::add_gravity`]).
    pub fn inertial_residual(
        &self,
        s: &BodyMotion<'_>,
        gravity: &Vector3<f64>,
        frame_only_rotation: bool,
        out: &mut [f64],
    ) {
        let m = self.n_modes();
        assert!(
            s.zeta.len() == m
                && s.zeta_dot.len() == m
                && s.acc.len() == 7 + m
                && out.len() == 7 + m,
            "inertial_residual: {m} modes need ζ, ζ̇ of {m} and q̈, out of {}",
            7 + m
        );
        if m == 0 {
            return self.rigid_residual(s, gravity, out);
        }
        self.flexible_residual(s, gravity, frame_only_rotation, out);
    }

    /// [`ReducedInertia::inertial_residual`] with the modal sums (any m, also m = 0).
    fn flexible_residual(
        &self,
        s: &BodyMotion<'_>,
        gravity: &Vector3<f64>,
        frame_only_rotation: bool,
        out: &mut [f64],
    ) {
        let m = self.n_modes();
        let a = ep_rotation(s.theta);
        let gl = ep_g_local(s.theta);
        let w = gl * s.theta_dot;
        let acc = s.acc;
        let ar = Vector3::new(acc[0], acc[1], acc[2]);
        let w_dot = gl * Vector4::new(acc[3], acc[4], acc[5], acc[6]);
        let af = &acc[7..];
        let ar_body = a.transpose() * ar;
        let g_body = a.transpose() * gravity;
        let lin_body = ar_body - g_body;
        let phi = self.phit_psi.as_slice();
        let (mut phi_af, mut rate, mut phi_z) =
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for ((col, (&x, &z)), &zd) in phi
            .chunks_exact(3)
            .zip(af.iter().zip(s.zeta))
            .zip(s.zeta_dot)
        {
            let col = Vector3::new(col[0], col[1], col[2]);
            phi_af += col * x;
            phi_z += col * z;
            rate += col * zd;
        }
        let c = self.first_moment + phi_z;
        // weights of ⟨P_j, ·⟩ in the modal rows: B(ẇ) (from ẇ · tp(P)) + |w|² I − w wᵀ, row-major
        let w2 = w.dot(&w);
        let mut weight = [0.0; 9];
        for i in 0..3 {
            for j in 0..3 {
                weight[3 * i + j] = if i == j { w2 } else { 0.0 } - w[i] * w[j];
            }
        }
        // ẇ·tp(P) = ẇ₀(P₂₁ − P₁₂) + ẇ₁(P₀₂ − P₂₀) + ẇ₂(P₁₀ − P₀₁)
        weight[7] += w_dot[0];
        weight[5] -= w_dot[0];
        weight[2] += w_dot[1];
        weight[6] -= w_dot[1];
        weight[3] += w_dot[2];
        weight[1] -= w_dot[2];
        // Σ_j P_j ζ_j, Σ_j P_j ζ̇_j, Σ_j P_j ζ̈_j and Σ_j x_j ζ_j (row-major 3×3 each)
        let (mut p_u, mut h, mut p_af, mut u_x) = ([0.0; 9], [0.0; 9], [0.0; 9], [0.0; 9]);
        SCRATCH.with_borrow_mut(|buf| {
            if buf.len() != 12 * m {
                buf.clear();
                buf.resize(12 * m, 0.0);
            }
            let (p, v) = buf.split_at_mut(9 * m);
            p.copy_from_slice(&self.x_flat);
            v.fill(0.0);
            gemv_columns(&self.combo, s.zeta, p);
            gemv_columns(&self.anti, s.zeta_dot, v);
            let rows = &mut out[7..];
            let sums = ModalSums {
                p,
                v,
                x: &self.x_flat,
                phi,
                zeta: s.zeta,
                zeta_dot: s.zeta_dot,
                zeta_acc: af,
                weight: &weight,
                lin_body: lin_body.into(),
                w: w.into(),
            };
            sums.run(rows, [&mut p_u, &mut h, &mut p_af, &mut u_x]);
        });
        gemv_columns(self.mass_ff.as_slice(), af, &mut out[7..]);
        let mut gpp = self.second_moment;
        for i in 0..3 {
            for j in 0..3 {
                gpp[(i, j)] += u_x[3 * j + i] + p_u[3 * i + j];
            }
        }
        let inertia = tilde_tilde(&gpp);
        let h = Matrix3::from_row_slice(&h);
        let b_af = tilde_plain(&Matrix3::from_row_slice(&p_af));
        let rt = (ar - gravity) * self.mass
            + a * (phi_af - c.cross(&w_dot) - w.cross(&c.cross(&w)) - rate.cross(&w) * 2.0);
        let c_gravity = if frame_only_rotation {
            self.first_moment
        } else {
            c
        };
        let jw = inertia * w;
        let torque =
            c.cross(&ar_body) + inertia * w_dot - b_af + w.cross(&jw) + tilde_tilde(&h) * w * 2.0
                - c_gravity.cross(&g_body);
        let rr = gl.transpose() * torque;
        out[..3].copy_from_slice(rt.as_slice());
        out[3..7].copy_from_slice(rr.as_slice());
    }
}

impl ReducedInertia {
    /// [`ReducedInertia::inertial_residual`] of a body with no modes (a rigid body): the frame
    /// rows with the modal sums left out (they are exact zeros there: c = mχ, J = tt(Gram(x̄, x̄)),
    /// H = 0, b(ζ̈) = 0), the same operations in the same order otherwise, so the same numbers
    /// up to the sign of a zero.
    fn rigid_residual(&self, s: &BodyMotion<'_>, gravity: &Vector3<f64>, out: &mut [f64]) {
        let a = ep_rotation(s.theta);
        let gl = ep_g_local(s.theta);
        let w = gl * s.theta_dot;
        let acc = s.acc;
        let ar = Vector3::new(acc[0], acc[1], acc[2]);
        let w_dot = gl * Vector4::new(acc[3], acc[4], acc[5], acc[6]);
        let ar_body = a.transpose() * ar;
        let g_body = a.transpose() * gravity;
        let c = self.first_moment;
        let inertia = tilde_tilde(&self.second_moment);
        let rt = (ar - gravity) * self.mass + a * (-c.cross(&w_dot) - w.cross(&c.cross(&w)));
        let jw = inertia * w;
        let torque = c.cross(&ar_body) + inertia * w_dot + w.cross(&jw) - c.cross(&g_body);
        let rr = gl.transpose() * torque;
        out[..3].copy_from_slice(rt.as_slice());
        out[3..7].copy_from_slice(rr.as_slice());
    }
}

/// The per-mode pass of [`ReducedInertia::inertial_residual`]: the modal rows without their
/// M_ΨΨ ζ̈ part, and the sums Σ P_j ζ_j, Σ P_j ζ̇_j, Σ P_j ζ̈_j, Σ x_j ζ_j.
struct ModalSums<'a> {
    p: &'a [f64],
    v: &'a [f64],
    x: &'a [f64],
    phi: &'a [f64],
    zeta: &'a [f64],
    zeta_dot: &'a [f64],
    zeta_acc: &'a [f64],
    weight: &'a [f64; 9],
    lin_body: [f64; 3],
    w: [f64; 3],
}

impl ModalSums<'_> {
    /// Writes the rows and adds the four sums to `sums` (row-major 3×3 each). Uses AVX2+FMA
    /// when the CPU has it (checked at run time).
    fn run(&self, rows: &mut [f64], sums: [&mut [f64; 9]; 4]) {
        #[cfg(target_arch = "x86_64")]
        {
            if crate::kernels::has_avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { self.run_avx2(rows, sums) };
                return;
            }
        }
        self.run_portable(rows, sums);
    }

    /// [`ModalSums::run_portable`] with the 3×3 Grams as two 4-lanes and one scalar.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
    /// `is_x86_feature_detected!`) before calling it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn run_avx2(&self, rows: &mut [f64], sums: [&mut [f64; 9]; 4]) {
        use std::arch::x86_64::*;
        let m = rows.len();
        let (p, x) = (&self.p[..9 * m], &self.x[..9 * m]);
        let (phi, v) = (&self.phi[..3 * m], &self.v[..3 * m]);
        let (lb, w, wt) = (self.lin_body, self.w, self.weight);
        let zero = _mm256_setzero_pd();
        let (mut u0, mut u1, mut h0, mut h1) = (zero, zero, zero, zero);
        let (mut a0, mut a1, mut x0, mut x1) = (zero, zero, zero, zero);
        let (mut u8, mut h8, mut a8, mut x8) = (0.0, 0.0, 0.0, 0.0);
        // SAFETY: every load reads 4 entries inside the 9-entry block of mode j (checked
        // slices above: p and x hold 9m entries).
        let wt0 = _mm256_loadu_pd(wt.as_ptr());
        let wt1 = _mm256_loadu_pd(wt.as_ptr().add(4));
        for j in 0..m {
            let pj = p.as_ptr().add(9 * j);
            let xj = x.as_ptr().add(9 * j);
            let (p0, p1, p8) = (
                _mm256_loadu_pd(pj),
                _mm256_loadu_pd(pj.add(4)),
                p[9 * j + 8],
            );
            let (q0, q1, q8) = (
                _mm256_loadu_pd(xj),
                _mm256_loadu_pd(xj.add(4)),
                x[9 * j + 8],
            );
            let (z, zd, za) = (self.zeta[j], self.zeta_dot[j], self.zeta_acc[j]);
            let (vz, vzd, vza) = (_mm256_set1_pd(z), _mm256_set1_pd(zd), _mm256_set1_pd(za));
            u0 = _mm256_fmadd_pd(p0, vz, u0);
            u1 = _mm256_fmadd_pd(p1, vz, u1);
            h0 = _mm256_fmadd_pd(p0, vzd, h0);
            h1 = _mm256_fmadd_pd(p1, vzd, h1);
            a0 = _mm256_fmadd_pd(p0, vza, a0);
            a1 = _mm256_fmadd_pd(p1, vza, a1);
            x0 = _mm256_fmadd_pd(q0, vz, x0);
            x1 = _mm256_fmadd_pd(q1, vz, x1);
            u8 += p8 * z;
            h8 += p8 * zd;
            a8 += p8 * za;
            x8 += q8 * z;
            let d = _mm256_fmadd_pd(p1, wt1, _mm256_mul_pd(p0, wt0));
            let d2 = _mm_add_pd(_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1));
            let inner = _mm_cvtsd_f64(_mm_add_sd(d2, _mm_unpackhi_pd(d2, d2))) + p8 * wt[8];
            rows[j] = modal_row(&phi[3 * j..3 * j + 3], &v[3 * j..3 * j + 3], lb, w, inner);
        }
        let [s_u, s_h, s_af, s_x] = sums;
        for (out, lo, hi, last) in [
            (s_u, u0, u1, u8),
            (s_h, h0, h1, h8),
            (s_af, a0, a1, a8),
            (s_x, x0, x1, x8),
        ] {
            let mut t = [0.0; 8];
            _mm256_storeu_pd(t.as_mut_ptr(), lo);
            _mm256_storeu_pd(t.as_mut_ptr().add(4), hi);
            for ab in 0..8 {
                out[ab] += t[ab];
            }
            out[8] += last;
        }
    }

    #[inline(always)]
    fn run_portable(&self, rows: &mut [f64], sums: [&mut [f64; 9]; 4]) {
        let m = rows.len();
        let (mut p_u, mut h, mut p_af, mut u_x) = ([0.0; 9], [0.0; 9], [0.0; 9], [0.0; 9]);
        let (p, x) = (&self.p[..9 * m], &self.x[..9 * m]);
        let (phi, v) = (&self.phi[..3 * m], &self.v[..3 * m]);
        let (lb, w, wt) = (self.lin_body, self.w, self.weight);
        for j in 0..m {
            let pj: &[f64; 9] = p[9 * j..9 * j + 9].try_into().expect("9 entries");
            let xj: &[f64; 9] = x[9 * j..9 * j + 9].try_into().expect("9 entries");
            let (z, zd, za) = (self.zeta[j], self.zeta_dot[j], self.zeta_acc[j]);
            let mut inner = 0.0;
            for ab in 0..9 {
                p_u[ab] += pj[ab] * z;
                h[ab] += pj[ab] * zd;
                p_af[ab] += pj[ab] * za;
                u_x[ab] += xj[ab] * z;
                inner += pj[ab] * wt[ab];
            }
            rows[j] = modal_row(&phi[3 * j..3 * j + 3], &v[3 * j..3 * j + 3], lb, w, inner);
        }
        let [s_u, s_h, s_af, s_x] = sums;
        for ab in 0..9 {
            s_u[ab] += p_u[ab];
            s_h[ab] += h[ab];
            s_af[ab] += p_af[ab];
            s_x[ab] += u_x[ab];
        }
    }
}

/// Modal row j without its M_ΨΨ ζ̈ part: Φ_j·Aᵀ(r̈₀ − g) − ⟨P_j, ·⟩ − 2 w·V_j.
#[inline(always)]
fn modal_row(phi_j: &[f64], v_j: &[f64], lin_body: [f64; 3], w: [f64; 3], inner: f64) -> f64 {
    phi_j[0] * lin_body[0] + phi_j[1] * lin_body[1] + phi_j[2] * lin_body[2]
        - inner
        - 2.0 * (w[0] * v_j[0] + w[1] * v_j[1] + w[2] * v_j[2])
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix3, Vector3, Vector4};

    use super::{BodyMotion, ReducedInertia};

    /// A rigid body's residual without the modal sums equals the general pass's (whose modal
    /// sums are exact zeros at m = 0) bit for bit, up to the sign of a zero.
    #[test]
    fn the_rigid_residual_equals_the_general_pass() {
        let inertia = Matrix3::new(2.0, 0.1, -0.2, 0.1, 3.0, 0.05, -0.2, 0.05, 1.5);
        let body = ReducedInertia::rigid(4.5, Vector3::new(0.3, -0.1, 0.2), inertia);
        let theta = Vector4::new(0.9, 0.1, -0.3, 0.2).normalize();
        let theta_dot = Vector4::new(0.4, -1.1, 0.7, 2.0);
        let acc = [1.0, -2.0, 0.5, 3.0, -0.7, 1.9, -4.0];
        let s = BodyMotion {
            theta: &theta,
            theta_dot: &theta_dot,
            zeta: &[],
            zeta_dot: &[],
            acc: &acc,
        };
        let g = Vector3::new(0.3, -9.81, 1.2);
        for frame_only in [false, true] {
            let (mut fast, mut general) = ([0.0; 7], [0.0; 7]);
            body.inertial_residual(&s, &g, frame_only, &mut fast);
            body.flexible_residual(&s, &g, frame_only, &mut general);
            assert_eq!(fast, general, "frame-only gravity {frame_only}");
            assert!(fast.iter().all(|x| x.is_finite() && *x != 0.0));
        }
    }
}
