//! Inertia of a floating-frame body from the FFRF invariants (docs/theory.md §6.2–§6.4): the
//! generalized mass, the quadratic velocity vector and the exact gravity load in O(m²) per
//! evaluation, for Euler parameters. A rigid body is the case m = 0.
//!
//! Coordinates q = [r0 (3, m), θ (4), ζ (m)]. Everything rests on M̄ = M_s ⊗ I₃; the invariants
//! are scalar component Grams, so Ψ and M̄ are never needed here.

use flexbody_io::body::FfrfInvariantsData;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector4};

pub(crate) use crate::kernels::gemv_columns;
use crate::rotation::{ep_g_local, ep_rotation, skew};

mod natural;
mod residual;
pub use natural::NaturalMotion;
pub use residual::BodyMotion;

/// FFRF invariants of a body with m modes (units as in `docs/body-format.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedInertia {
    /// Total mass m \[kg\].
    pub mass: f64,
    /// First moment m χ \[kg·m\] (χ = centre of mass, body frame).
    pub first_moment: Vector3<f64>,
    /// Second moments x̄^(a)ᵀ M_s x̄^(b) \[kg·m²\].
    pub second_moment: Matrix3<f64>,
    /// M_ΦtΨ (3×m).
    pub phit_psi: DMatrix<f64>,
    /// x̄–Ψ Grams: `x_psi[3a+b][j]` = x̄^(a)ᵀ M_s ψ_j^(b) (9 vectors of m).
    pub x_psi: Vec<DVector<f64>>,
    /// Ψ–Ψ Grams S_ab = Ψ^(a)ᵀ M_s Ψ^(b) (9 blocks m×m, index 3a+b).
    pub psi_psi: Vec<DMatrix<f64>>,
    /// The same Grams stacked for one matrix–vector product (9m × m): row 9j + ab, column k
    /// holds S_ab\[k, j\], so `combo · α` gives Gram(Ψα, ψ_j) for every j at once.
    combo: Vec<f64>,
    /// `x_psi` interleaved (9m): entry 9j + ab = x_psi\[ab\]\[j\].
    x_flat: Vec<f64>,
    /// M_ΨΨ = Σ_a S_aa (m×m).
    mass_ff: DMatrix<f64>,
    /// Antisymmetric parts for `tilde_plain` of Gram(Ψα, ψ_j), column-major (3m × m): row
    /// 3j + c, column k = (S_{c2 c1} − S_{c1 c2})\[k, j\] with (c1, c2) = (1,2), (2,0), (0,1).
    anti: Vec<f64>,
    /// The same Grams for the modal rows of a natural-coordinate body (built on first use).
    natural: natural::NaturalGrams,
}

fn stack_grams(psi_psi: &[DMatrix<f64>]) -> (Vec<f64>, DMatrix<f64>) {
    let m = psi_psi.first().map_or(0, |b| b.nrows());
    // column-major (9m × m): column k is contiguous, so combo·α is m axpys of length 9m
    let mut combo = vec![0.0; 9 * m * m];
    for k in 0..m {
        for j in 0..m {
            for ab in 0..9 {
                combo[k * 9 * m + 9 * j + ab] = psi_psi[ab][(k, j)];
            }
        }
    }
    let mass_ff = if m == 0 {
        DMatrix::zeros(0, 0)
    } else {
        &psi_psi[0] + &psi_psi[4] + &psi_psi[8]
    };
    (combo, mass_ff)
}

/// The 9 vectors x_psi\[ab\] (m each) interleaved: entry 9j + ab.
fn interleave(x_psi: &[DVector<f64>]) -> Vec<f64> {
    let m = x_psi.first().map_or(0, |x| x.len());
    let mut flat = vec![0.0; 9 * m];
    for (ab, x) in x_psi.iter().enumerate() {
        for (j, v) in x.iter().enumerate() {
            flat[9 * j + ab] = *v;
        }
    }
    flat
}

fn stack_antisymmetric(psi_psi: &[DMatrix<f64>]) -> Vec<f64> {
    let m = psi_psi.first().map_or(0, |b| b.nrows());
    let pairs = [(1, 2), (2, 0), (0, 1)];
    let mut anti = vec![0.0; 3 * m * m];
    for k in 0..m {
        for j in 0..m {
            for (c, &(c1, c2)) in pairs.iter().enumerate() {
                anti[k * 3 * m + 3 * j + c] =
                    psi_psi[3 * c2 + c1][(k, j)] - psi_psi[3 * c1 + c2][(k, j)];
            }
        }
    }
    anti
}

/// ζ-dependent Grams of the deformed positions p = x̄ + Ψζ.
#[derive(Debug, Clone)]
pub struct Deformed {
    /// c = mχ + M_ΦtΨ ζ \[kg·m\].
    pub first_moment: Vector3<f64>,
    /// P_j = Gram(p, ψ_j) (m of them): `P_j[(a,b)]` = p^(a)ᵀ M_s ψ_j^(b).
    pub p_psi: Vec<Matrix3<f64>>,
    /// J(ζ) = p~ᵀ M̄ p~, inertia tensor about the frame origin \[kg·m²\].
    pub inertia: Matrix3<f64>,
    /// b_j = p~ᵀ M̄ ψ_j (m of them).
    pub p_tilde_psi: Vec<Vector3<f64>>,
}

/// `u~ᵀ M̄ v~` from a component Gram C: tr(C) I − Cᵀ.
fn tilde_tilde(c: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * c.trace() - c.transpose()
}

/// `u~ᵀ M̄ v` from a component Gram C: (·)_c = −ε_cab C_ab.
fn tilde_plain(c: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        c[(2, 1)] - c[(1, 2)],
        c[(0, 2)] - c[(2, 0)],
        c[(1, 0)] - c[(0, 1)],
    )
}

impl ReducedInertia {
    /// Invariants of the first `k` modes of a body file's `/invariants/ffrf` (k ≤ m of the file).
    pub fn from_data(data: &FfrfInvariantsData, k: usize) -> ReducedInertia {
        let m = data.m;
        assert!(k <= m, "ReducedInertia: {k} modes requested, {m} stored");
        let first_moment = Vector3::from_column_slice(&data.first_moment);
        let second_moment = Matrix3::from_row_slice(&data.second_moment);
        let phit_psi = DMatrix::from_fn(3, k, |a, j| data.phit_psi[a * m + j]);
        let x_psi: Vec<DVector<f64>> = (0..9)
            .map(|ab| DVector::from_fn(k, |j, _| data.x_psi[ab * m + j]))
            .collect();
        let psi_psi: Vec<DMatrix<f64>> = (0..9)
            .map(|ab| DMatrix::from_fn(k, k, |r, c| data.psi_psi[(ab * m + r) * m + c]))
            .collect();
        let (combo, mass_ff) = stack_grams(&psi_psi);
        let anti = stack_antisymmetric(&psi_psi);
        let x_flat = interleave(&x_psi);
        ReducedInertia {
            mass: data.mass,
            first_moment,
            second_moment,
            phit_psi,
            x_psi,
            psi_psi,
            combo,
            x_flat,
            mass_ff,
            anti,
            natural: natural::NaturalGrams::default(),
        }
    }

    /// A rigid body: mass \[kg\], centre of mass χ (body frame, m) and inertia tensor about the
    /// centre of mass in body axes \[kg·m²\].
    pub fn rigid(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> ReducedInertia {
        // Θ = tr(S) I − S with S = ∫ρ x xᵀ dV ⇒ S = ½ tr(Θ) I − Θ; shift to the frame origin.
        let s_com = Matrix3::identity() * (0.5 * inertia_com.trace()) - inertia_com;
        ReducedInertia {
            mass,
            first_moment: com * mass,
            second_moment: s_com + com * com.transpose() * mass,
            phit_psi: DMatrix::zeros(3, 0),
            x_psi: vec![DVector::zeros(0); 9],
            psi_psi: vec![DMatrix::zeros(0, 0); 9],
            combo: Vec::new(),
            x_flat: Vec::new(),
            mass_ff: DMatrix::zeros(0, 0),
            anti: Vec::new(),
            natural: natural::NaturalGrams::default(),
        }
    }

    /// M_ΦtΨ α (3) for coefficients α (m).
    fn phit_psi_times(&self, alpha: &[f64]) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for (c, a) in self.phit_psi.as_slice().chunks_exact(3).zip(alpha) {
            out[0] += c[0] * a;
            out[1] += c[1] * a;
            out[2] += c[2] * a;
        }
        out
    }

    /// Number of modes m.
    pub fn n_modes(&self) -> usize {
        self.phit_psi.ncols()
    }

    /// Inertia tensor about the frame origin of the undeformed body Θ \[kg·m²\].
    pub fn inertia_undeformed(&self) -> Matrix3<f64> {
        tilde_tilde(&self.second_moment)
    }

    /// Gram(Ψα, ψ_j) for all j: the m matrices `Σ_k α_k S_ab[k, j]`.
    pub fn combination_psi(&self, alpha: &[f64]) -> Vec<Matrix3<f64>> {
        let m = self.n_modes();
        assert_eq!(alpha.len(), m, "combination_psi: one coefficient per mode");
        let mut acc = vec![0.0; 9 * m];
        gemv_columns(&self.combo, alpha, &mut acc);
        acc.chunks_exact(9).map(Matrix3::from_row_slice).collect()
    }

    /// `tilde_plain(Gram(Ψα, ψ_j))` = (Ψα)~ᵀ M̄ ψ_j for all j, from the antisymmetric parts only
    /// (a third of the work of [`ReducedInertia::combination_psi`]).
    pub fn tilde_plain_combination(&self, alpha: &[f64]) -> Vec<Vector3<f64>> {
        let m = self.n_modes();
        let mut acc = vec![0.0; 3 * m];
        gemv_columns(&self.anti, alpha, &mut acc);
        acc.chunks_exact(3)
            .map(Vector3::from_column_slice)
            .collect()
    }

    /// The ζ-dependent Grams at modal coordinates ζ (m).
    pub fn deformed(&self, zeta: &[f64]) -> Deformed {
        let m = self.n_modes();
        assert_eq!(
            zeta.len(),
            m,
            "ReducedInertia: one modal coordinate per mode"
        );
        let first_moment = self.first_moment + self.phit_psi_times(zeta);
        // P_j = Gram(x̄, ψ_j) + Gram(Ψζ, ψ_j), row-major 3×3 at 9j
        let mut acc = self.x_flat.clone();
        gemv_columns(&self.combo, zeta, &mut acc);
        // Gram(p, p) = Gram(x̄, x̄) + Gram(u, x̄) + Gram(p, u), u = Ψζ
        let (mut u_x, mut p_u) = ([0.0; 9], [0.0; 9]);
        for ((x, p), z) in self
            .x_flat
            .chunks_exact(9)
            .zip(acc.chunks_exact(9))
            .zip(zeta)
        {
            for ab in 0..9 {
                u_x[ab] += x[ab] * z;
                p_u[ab] += p[ab] * z;
            }
        }
        let mut gpp = self.second_moment;
        for a in 0..3 {
            for b in 0..3 {
                gpp[(a, b)] += u_x[3 * b + a] + p_u[3 * a + b];
            }
        }
        let p_psi: Vec<Matrix3<f64>> = acc.chunks_exact(9).map(Matrix3::from_row_slice).collect();
        let p_tilde_psi = p_psi.iter().map(tilde_plain).collect();
        Deformed {
            first_moment,
            p_psi,
            inertia: tilde_tilde(&gpp),
            p_tilde_psi,
        }
    }

    /// Sets the (7+m)×(7+m) block of `out` at (`at`, `at`) to M(q) = Lᵀ M̄ L (docs/theory.md §6.3).
    pub fn mass_matrix(
        &self,
        theta: &Vector4<f64>,
        d: &Deformed,
        out: &mut DMatrix<f64>,
        at: usize,
    ) {
        let m = self.n_modes();
        let ld = out.nrows();
        assert!(
            at + 7 + m <= ld && at + 7 + m <= out.ncols(),
            "mass_matrix: block outside"
        );
        let a = ep_rotation(theta);
        let g = ep_g_local(theta);
        let m_tr = -(a * skew(&d.first_moment) * g);
        let m_rr = g.transpose() * d.inertia * g;
        let o = out.as_mut_slice();
        // column-major: entry (i, j) of the block at o[(at + j) * ld + at + i]
        let mut set = |i: usize, j: usize, v: f64| o[(at + j) * ld + at + i] = v;
        for i in 0..3 {
            for j in 0..3 {
                set(i, j, if i == j { self.mass } else { 0.0 });
            }
        }
        for i in 0..3 {
            for k in 0..4 {
                set(i, 3 + k, m_tr[(i, k)]);
                set(3 + k, i, m_tr[(i, k)]);
            }
        }
        for k in 0..4 {
            for l in 0..4 {
                set(3 + k, 3 + l, m_rr[(k, l)]);
            }
        }
        let gt = g.transpose();
        for (j, c) in self.phit_psi.as_slice().chunks_exact(3).enumerate() {
            let tf = a * Vector3::new(c[0], c[1], c[2]);
            let rf = -(gt * d.p_tilde_psi[j]);
            for i in 0..3 {
                set(i, 7 + j, tf[i]);
                set(7 + j, i, tf[i]);
            }
            for k in 0..4 {
                set(3 + k, 7 + j, rf[k]);
                set(7 + j, 3 + k, rf[k]);
            }
        }
        for (j, col) in self.mass_ff.as_slice().chunks_exact(m.max(1)).enumerate() {
            let start = (at + 7 + j) * ld + at + 7;
            o[start..start + m].copy_from_slice(col);
        }
    }

    /// `out` (7+m) = M(q) a for a = [r̈₀, θ̈, ζ̈] without forming M (the blocks of
    /// [`ReducedInertia::mass_matrix`] applied directly; O(m²) for M_ΨΨ ζ̈, O(m) for the rest).
    pub fn mass_times(&self, theta: &Vector4<f64>, d: &Deformed, acc: &[f64], out: &mut [f64]) {
        let m = self.n_modes();
        assert_eq!(
            acc.len(),
            7 + m,
            "mass_times: one acceleration per coordinate"
        );
        let a = ep_rotation(theta);
        let g = ep_g_local(theta);
        let ar = Vector3::new(acc[0], acc[1], acc[2]);
        let at = Vector4::new(acc[3], acc[4], acc[5], acc[6]);
        let af = &acc[7..];
        // body-frame quantities: Aᵀ r̈₀, G θ̈, Φ ζ̈ and Σ b_j ζ̈_j
        let ar_body = a.transpose() * ar;
        let w_dot = g * at;
        let phi_af = self.phit_psi_times(af);
        let mut b_af = Vector3::zeros();
        for (b, z) in d.p_tilde_psi.iter().zip(af) {
            b_af += b * *z;
        }
        let c = d.first_moment;
        // translation: m r̈₀ − A c~ G θ̈ + A Φ ζ̈
        let ft = ar * self.mass + a * (phi_af - c.cross(&w_dot));
        // rotation: (−A c~ G)ᵀ r̈₀ + Gᵀ J G θ̈ − Gᵀ Σ b_j ζ̈_j
        let fr = g.transpose() * (c.cross(&ar_body) + d.inertia * w_dot - b_af);
        out[..3].copy_from_slice(ft.as_slice());
        out[3..7].copy_from_slice(fr.as_slice());
        // modal: Φ_jᵀ Aᵀ r̈₀ − b_j · G θ̈ + (M_ΨΨ ζ̈)_j
        let mf = &mut out[7..7 + m];
        for ((o, phi), b) in mf
            .iter_mut()
            .zip(self.phit_psi.as_slice().chunks_exact(3))
            .zip(&d.p_tilde_psi)
        {
            *o = phi[0] * ar_body[0] + phi[1] * ar_body[1] + phi[2] * ar_body[2] - b.dot(&w_dot);
        }
        for (col, z) in self.mass_ff.as_slice().chunks_exact(m.max(1)).zip(af) {
            for (o, mij) in mf.iter_mut().zip(col) {
                *o += mij * z;
            }
        }
    }

    /// Quadratic velocity vector f_v = −Lᵀ M̄ L̇ q̇ (7+m) at (θ, θ̇, ζ, ζ̇); Euler parameters have
    /// Ġ_b θ̇ = 0, so no Ġ terms. Written to `out` (length 7+m).
    pub fn quadratic_velocity(
        &self,
        theta: &Vector4<f64>,
        theta_dot: &Vector4<f64>,
        d: &Deformed,
        zeta_dot: &[f64],
        out: &mut [f64],
    ) {
        let m = self.n_modes();
        let a = ep_rotation(theta);
        let g = ep_g_local(theta);
        let w = g * theta_dot;
        let rate = self.phit_psi_times(zeta_dot);
        let body = w.cross(&d.first_moment.cross(&w)) + rate.cross(&w) * 2.0;
        let ft = a * body;
        let mut h = Matrix3::zeros();
        for (pj, zj) in d.p_psi.iter().zip(zeta_dot) {
            h += pj * *zj;
        }
        let torque = -w.cross(&(d.inertia * w)) - tilde_tilde(&h) * w * 2.0;
        let fr = g.transpose() * torque;
        out[..3].copy_from_slice(ft.as_slice());
        out[3..7].copy_from_slice(fr.as_slice());
        if m > 0 {
            let w2 = w.dot(&w);
            let v_psi = self.tilde_plain_combination(zeta_dot);
            for j in 0..m {
                let pj = &d.p_psi[j];
                let centrifugal = pj.trace() * w2 - w.dot(&(pj * w));
                let coriolis = w.dot(&v_psi[j]);
                out[7 + j] = centrifugal + 2.0 * coriolis;
            }
        }
    }

    /// Subtracts ∂f_v/∂q̇ (the gyroscopic damping, (7+m)×(7+m), columns of ṙ₀ zero) from the
    /// block of `out` at (`at`, `at`): the analytic derivative of
    /// [`ReducedInertia::quadratic_velocity`] with w = G θ̇,
    ///
    /// ```text
    /// f_t = A [w×(c×w) + 2 (Φζ̇)×w],  f_r = Gᵀ [−w×(J w) − 2 tt(H) w],  H = Σ P_j ζ̇_j,
    /// f_j = tr(P_j)|w|² − w·P_j w + 2 w·v_j(ζ̇),
    /// ```
    ///
    /// O(m²) (was 2(4+m) evaluations of f_v; tests/system_tangent.rs checks it against finite
    /// differences).
    #[allow(clippy::too_many_arguments)] // the state of one body, passed as is
    pub fn sub_quadratic_velocity_rate_jacobian(
        &self,
        theta: &Vector4<f64>,
        theta_dot: &Vector4<f64>,
        d: &Deformed,
        zeta_dot: &[f64],
        out: &mut DMatrix<f64>,
        at: usize,
    ) {
        let m = self.n_modes();
        let a = ep_rotation(theta);
        let g = ep_g_local(theta);
        let gt = g.transpose();
        let w = g * theta_dot;
        let rate = self.phit_psi_times(zeta_dot);
        let c = d.first_moment;
        let mut h = Matrix3::zeros();
        for (pj, zj) in d.p_psi.iter().zip(zeta_dot) {
            h += pj * *zj;
        }
        let sw = skew(&w);
        // translation rows
        let bw = -skew(&c.cross(&w)) + sw * skew(&c) + skew(&rate) * 2.0;
        let ft_theta = a * bw * g;
        // rotation rows
        let jw = d.inertia * w;
        let tw = skew(&jw) - sw * d.inertia - tilde_tilde(&h) * 2.0;
        let fr_theta = gt * tw * g;
        for k in 0..4 {
            for i in 0..3 {
                out[(at + i, at + 3 + k)] -= ft_theta[(i, k)];
            }
            for l in 0..4 {
                out[(at + 3 + l, at + 3 + k)] -= fr_theta[(l, k)];
            }
        }
        if m == 0 {
            return;
        }
        let v_psi = self.tilde_plain_combination(zeta_dot);
        let a_sw = a * sw;
        for (j, pj) in d.p_psi.iter().enumerate() {
            // ∂f/∂ζ̇_j: translation −2 A (w~) Φ_j, rotation −2 Gᵀ tt(P_j) w
            let phi = self.phit_psi.column(j);
            let ft = a_sw * Vector3::new(phi[0], phi[1], phi[2]) * -2.0;
            let fr = gt * (tilde_tilde(pj) * w) * -2.0;
            for i in 0..3 {
                out[(at + i, at + 7 + j)] -= ft[i];
            }
            for l in 0..4 {
                out[(at + 3 + l, at + 7 + j)] -= fr[l];
            }
            // modal row j against θ̇: (2 tr(P_j) w − (P_j + P_jᵀ) w + 2 v_j)ᵀ G
            let dw = w * (2.0 * pj.trace()) - (pj + pj.transpose()) * w + v_psi[j] * 2.0;
            let row = gt * dw;
            for k in 0..4 {
                out[(at + 7 + j, at + 3 + k)] -= row[k];
            }
        }
        // modal rows against ζ̇_k: 2 w · (coefficient of ζ̇_k in v_j)
        for k in 0..m {
            let col = &self.anti[k * 3 * m..(k + 1) * 3 * m];
            for j in 0..m {
                let e = &col[3 * j..3 * j + 3];
                out[(at + 7 + j, at + 7 + k)] -= 2.0 * (w[0] * e[0] + w[1] * e[1] + w[2] * e[2]);
            }
        }
    }

    /// Exact gravity load Lᵀ M̄ Φt g (7+m) = [m g; G_bᵀ c~ Aᵀ g; M_ΦtΨᵀ Aᵀ g]
    /// (docs/theory.md §6.4), added to `out`. With `frame_only_rotation` the rotational row uses mχ instead of
    /// c = mχ + M_ΦtΨ ζ (Exudyn's approximation; for peer comparisons only).
    pub fn add_gravity(
        &self,
        theta: &Vector4<f64>,
        d: &Deformed,
        gravity: &Vector3<f64>,
        frame_only_rotation: bool,
        out: &mut [f64],
    ) {
        let a = ep_rotation(theta);
        let g = ep_g_local(theta);
        let gb = a.transpose() * gravity;
        for i in 0..3 {
            out[i] += self.mass * gravity[i];
        }
        let c = if frame_only_rotation {
            self.first_moment
        } else {
            d.first_moment
        };
        let fr = g.transpose() * c.cross(&gb);
        for k in 0..4 {
            out[3 + k] += fr[k];
        }
        for (j, o) in out[7..7 + self.n_modes()].iter_mut().enumerate() {
            let c = self.phit_psi.column(j);
            *o += c[0] * gb[0] + c[1] * gb[1] + c[2] * gb[2];
        }
    }
}

impl ReducedInertia {
    /// M_ΨΨ = Σ_a S_aa (m×m).
    pub fn modal_mass(&self) -> DMatrix<f64> {
        self.mass_ff.clone()
    }

    /// Inertia tensor about the centre of mass, body axes \[kg·m²\].
    pub fn inertia_about_com(&self) -> Matrix3<f64> {
        let chi = self.first_moment / self.mass;
        self.inertia_undeformed()
            - (Matrix3::identity() * chi.dot(&chi) - chi * chi.transpose()) * self.mass
    }
}

/// Damping of the modal coordinates of a flexible body.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ModalDamping {
    /// No damping.
    #[default]
    None,
    /// Rayleigh D = α M_ΨΨ + β K_ΨΨ (α in 1/s, β in s).
    Rayleigh {
        /// Mass-proportional factor α \[1/s\].
        alpha: f64,
        /// Stiffness-proportional factor β \[s\].
        beta: f64,
    },
    /// Modal damping ratios ξ_i (one, or one per mode): D = M Φ diag(2 ξ_i ω_i) Φᵀ M with
    /// the eigenpairs (ω_i², Φ) of (K_ΨΨ, M_ΨΨ).
    Ratios(Vec<f64>),
}

impl ModalDamping {
    /// The damping matrix (m×m) for the given reduced mass and stiffness.
    pub fn matrix(
        &self,
        mass: &DMatrix<f64>,
        stiffness: &DMatrix<f64>,
    ) -> Result<DMatrix<f64>, String> {
        let m = mass.nrows();
        match self {
            ModalDamping::None => Ok(DMatrix::zeros(m, m)),
            ModalDamping::Rayleigh { alpha, beta } => {
                if !(alpha.is_finite() && beta.is_finite() && *alpha >= 0.0 && *beta >= 0.0) {
                    return Err(format!(
                        "Rayleigh damping [{alpha}, {beta}] must be finite and ≥ 0"
                    ));
                }
                Ok(mass * *alpha + stiffness * *beta)
            }
            ModalDamping::Ratios(r) => {
                if r.len() != 1 && r.len() != m {
                    return Err(format!(
                        "modal damping has {} ratios; give one for all modes or one per mode ({m})",
                        r.len()
                    ));
                }
                if let Some(x) = r.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                    return Err(format!("modal damping ratio {x} must be finite and ≥ 0"));
                }
                if m == 0 {
                    return Ok(DMatrix::zeros(0, 0));
                }
                // Whiten with the Cholesky factor of M: K̃ = L⁻¹ K L⁻ᵀ = Q Ω² Qᵀ.
                let chol = mass
                    .clone()
                    .cholesky()
                    .ok_or("the reduced mass matrix is not positive definite")?;
                let l = chol.l();
                let linv = l
                    .clone()
                    .try_inverse()
                    .ok_or("the reduced mass matrix is singular")?;
                let kt = &linv * stiffness * linv.transpose();
                let kt = (&kt + kt.transpose()) * 0.5;
                let eig = kt.symmetric_eigen();
                // ratio k belongs to the k-th lowest eigenfrequency (eigen output is unsorted)
                let mut order: Vec<usize> = (0..m).collect();
                order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
                let mut diag = DMatrix::zeros(m, m);
                for (k, &i) in order.iter().enumerate() {
                    let xi = if r.len() == 1 { r[0] } else { r[k] };
                    diag[(i, i)] = 2.0 * xi * eig.eigenvalues[i].max(0.0).sqrt();
                }
                let lq = &l * &eig.eigenvectors;
                Ok(&lq * diag * lq.transpose())
            }
        }
    }
}
