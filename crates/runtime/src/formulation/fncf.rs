//! Flexible natural coordinates formulation (FNCF, docs/theory.md §11): the reduced body of
//! docs/theory.md §6 with the frame carried by a point and three vectors instead of Euler parameters,
//! q = [r₀ (3), a₁ (3), a₂ (3), a₃ (3), ζ (m)], A = [a₁ a₂ a₃], r = Φt r₀ + A_bd (x̄ + Ψζ).
//!
//! L is linear in q, so L̇ q̇ = 2 Ȧ_bd Ψ ζ̇ and a frame without modal velocity has no quadratic
//! velocity vector. Six internal constraints ½(aᵢ·aᵢ − 1) = 0, aᵢ·aⱼ = 0 keep A orthonormal.
//! Everything is evaluated from the FFRF invariants of the body file (inertia.rs); the body's
//! data, markers and node rows are those of the reduced FFRF body it is built from, which it
//! keeps (`FfrfBody`), so the two read identical files in identical ways.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::ffrf::{mat_vec3, FfrfBody};
use super::frame_marker::{left_tangent_rate, left_tangent_transpose_rate, FloatingMarker};
use super::inertia::{gemv_columns, Deformed, NaturalMotion, ReducedInertia};
use super::{
    BodyConstraintEval, BodyEnergy, Formulation, FormulationKind, NodeMotion, NodeMotionError,
};
use crate::error::RuntimeError;
use crate::formulation::{BodyConstraints, BodyMarkers};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{
    ep_g_local, ep_rotation, exp_left_tangent, exp_left_tangent_derivative, exp_rotation, skew,
};

/// First modal coordinate: after r₀ (3) and a₁, a₂, a₃ (9).
const FIRST_MODAL: usize = 12;

/// Pairs (i, j) of the three orthogonality rows aᵢ·aⱼ = 0, in row order 3, 4, 5.
const PAIRS: [(usize, usize); 3] = [(1, 2), (2, 0), (0, 1)];

/// A reduced flexible body in natural coordinates.
pub struct FncfBody {
    ffrf: FfrfBody,
    q0: DVector<f64>,
    v0: DVector<f64>,
    damped: bool,
}

/// Split of the coordinates (or of velocities, accelerations: the same layout).
struct Split<'a> {
    r0: Vector3<f64>,
    a: Matrix3<f64>,
    zeta: &'a [f64],
}

fn split(q: &[f64]) -> Split<'_> {
    Split {
        r0: Vector3::new(q[0], q[1], q[2]),
        a: Matrix3::from_column_slice(&q[3..FIRST_MODAL]),
        zeta: &q[FIRST_MODAL..],
    }
}

/// The rotation nearest to A (its polar factor A (AᵀA)^(-1/2)), by Newton's iteration
/// X ← ½ (X + X⁻ᵀ) (quadratic near an orthonormal X; docs/theory.md §11.5). A itself when it is
/// orthonormal to rounding, or singular (then nothing better exists).
pub fn orthonormal_part(a: &Matrix3<f64>) -> Matrix3<f64> {
    let defect = |x: &Matrix3<f64>| (x.transpose() * x - Matrix3::identity()).amax();
    let mut x = *a;
    for _ in 0..60 {
        if defect(&x) <= 4.0 * f64::EPSILON {
            return x;
        }
        let Some(inv) = x.try_inverse() else {
            return x;
        };
        let next = (x + inv.transpose()) * 0.5;
        let change = (next - x).amax();
        x = next;
        if change <= 4.0 * f64::EPSILON {
            break;
        }
    }
    x
}

/// Gram(p, p) = ½ tr(J) I − J from the inertia J = tt(Gram(p, p)) about the frame origin
/// (Gram(p, p) is symmetric).
fn gram_pp(d: &Deformed) -> Matrix3<f64> {
    Matrix3::identity() * (0.5 * d.inertia.trace()) - d.inertia
}

/// Σ_j P_j αⱼ (3×3).
fn weighted_p(d: &Deformed, alpha: &[f64]) -> Matrix3<f64> {
    let mut h = Matrix3::zeros();
    for (pj, z) in d.p_psi.iter().zip(alpha) {
        h += pj * *z;
    }
    h
}

/// Σ_ab X_ab Y_ba = tr(X Y).
fn trace_product(x: &Matrix3<f64>, y: &Matrix3<f64>) -> f64 {
    x.component_mul(&y.transpose()).sum()
}

/// ½ Σ_k a_k × ȧ_k: the angular velocity of an orthonormal frame A (global, rad/s).
fn frame_angular_velocity(a: &Matrix3<f64>, ad: &Matrix3<f64>) -> Vector3<f64> {
    (0..3)
        .map(|k| a.column(k).cross(&ad.column(k)))
        .sum::<Vector3<f64>>()
        * 0.5
}

impl FncfBody {
    /// The FNCF body of the reduced FFRF body `ffrf` (same data, markers and initial state):
    /// A = A(θ₀), Ȧ = A w~ with w = G_b θ̇₀. Markers may be added to either before or after.
    pub fn new(ffrf: FfrfBody) -> FncfBody {
        let (q, v) = ffrf.initial_state();
        let m = q.len() - 7;
        let theta = nalgebra::Vector4::new(q[3], q[4], q[5], q[6]);
        let theta_dot = nalgebra::Vector4::new(v[3], v[4], v[5], v[6]);
        let a = ep_rotation(&theta);
        let ad = a * skew(&(ep_g_local(&theta) * theta_dot));
        let mut q0 = DVector::zeros(FIRST_MODAL + m);
        let mut v0 = DVector::zeros(FIRST_MODAL + m);
        for i in 0..3 {
            q0[i] = q[i];
            v0[i] = v[i];
        }
        q0.rows_mut(3, 9).copy_from_slice(a.as_slice());
        v0.rows_mut(3, 9).copy_from_slice(ad.as_slice());
        q0.rows_mut(FIRST_MODAL, m).copy_from(&q.rows(7, m));
        v0.rows_mut(FIRST_MODAL, m).copy_from(&v.rows(7, m));
        let damped = ffrf.damping().iter().any(|x| *x != 0.0);
        FncfBody {
            ffrf,
            q0,
            v0,
            damped,
        }
    }

    fn inertia(&self) -> &ReducedInertia {
        self.ffrf.inertia()
    }

    fn n_modes(&self) -> usize {
        self.inertia().n_modes()
    }

    /// Mass matrix (docs/theory.md §11.3) into `out` (n×n).
    fn mass_into(&self, s: &Split, d: &Deformed, out: &mut DMatrix<f64>) {
        let inr = self.inertia();
        let m = self.n_modes();
        out.fill(0.0);
        let gpp = gram_pp(d);
        let c = d.first_moment;
        for i in 0..3 {
            out[(i, i)] = inr.mass;
            for k in 0..3 {
                let ak = 3 + 3 * k + i;
                out[(i, ak)] = c[k];
                out[(ak, i)] = c[k];
                for l in 0..3 {
                    out[(ak, 3 + 3 * l + i)] = gpp[(k, l)];
                }
            }
        }
        for j in 0..m {
            let col = FIRST_MODAL + j;
            let tf = s.a * inr.phit_psi.column(j);
            let pj = &d.p_psi[j];
            for i in 0..3 {
                out[(i, col)] = tf[i];
                out[(col, i)] = tf[i];
            }
            for k in 0..3 {
                let rk = s.a * pj.row(k).transpose();
                for i in 0..3 {
                    out[(3 + 3 * k + i, col)] = rk[i];
                    out[(col, 3 + 3 * k + i)] = rk[i];
                }
            }
        }
        if m > 0 {
            let e = s.a.transpose() * s.a;
            let mut ff = out.view_mut((FIRST_MODAL, FIRST_MODAL), (m, m));
            for a in 0..3 {
                for b in 0..3 {
                    ff += &inr.psi_psi[3 * a + b] * e[(a, b)];
                }
            }
        }
    }

    /// M q̈ by blocks (docs/theory.md §11.3) at the split `s` with its Grams `d`.
    fn mass_times_with(&self, s: &Split, d: &Deformed, acc: &[f64], out: &mut [f64]) {
        let inr = self.inertia();
        let m = self.n_modes();
        let sa = split(acc);
        let c = d.first_moment;
        let gpp = gram_pp(d);
        let hz = weighted_p(d, sa.zeta);
        let rz = mat_vec3(&inr.phit_psi, sa.zeta);
        let out_r = sa.r0 * inr.mass + sa.a * c + s.a * rz;
        let out_a = sa.r0 * c.transpose() + sa.a * gpp + s.a * hz.transpose();
        out[..3].copy_from_slice(out_r.as_slice());
        out[3..FIRST_MODAL].copy_from_slice(out_a.as_slice());
        if m == 0 {
            return;
        }
        let x = s.a.transpose() * sa.a;
        let e = s.a.transpose() * s.a;
        let rb = s.a.transpose() * sa.r0;
        let vj = inr.combination_psi(sa.zeta);
        for (j, (o, phi)) in out[FIRST_MODAL..]
            .iter_mut()
            .zip(inr.phit_psi.as_slice().chunks_exact(3))
            .enumerate()
        {
            *o = phi[0] * rb[0]
                + phi[1] * rb[1]
                + phi[2] * rb[2]
                + trace_product(&x, &d.p_psi[j])
                + trace_product(&e, &vj[j]);
        }
    }

    /// f_v − K ζ − D ζ̇ + Lᵀ M̄ Φt g (docs/theory.md §11.3, §11.4) into `out`.
    fn forces_with(&self, s: &Split, d: &Deformed, v: &[f64], g: &Vector3<f64>, out: &mut [f64]) {
        let inr = self.inertia();
        let m = self.n_modes();
        let sd = split(v);
        let rho = mat_vec3(&inr.phit_psi, sd.zeta);
        let fr = sd.a * rho * -2.0 + g * inr.mass;
        let h = weighted_p(d, sd.zeta);
        let fa = sd.a * h.transpose() * -2.0 + g * d.first_moment.transpose();
        out[..3].copy_from_slice(fr.as_slice());
        out[3..FIRST_MODAL].copy_from_slice(fa.as_slice());
        if m == 0 {
            return;
        }
        let w = s.a.transpose() * sd.a;
        let gb = s.a.transpose() * g;
        let vj = inr.combination_psi(sd.zeta);
        let fz = &mut out[FIRST_MODAL..];
        for (j, (o, phi)) in fz
            .iter_mut()
            .zip(inr.phit_psi.as_slice().chunks_exact(3))
            .enumerate()
        {
            *o =
                -2.0 * trace_product(&w, &vj[j]) + phi[0] * gb[0] + phi[1] * gb[1] + phi[2] * gb[2];
        }
        // −K ζ − D ζ̇
        let mut kz = vec![0.0; m];
        gemv_columns(self.ffrf.stiffness().as_slice(), s.zeta, &mut kz);
        if self.damped {
            gemv_columns(self.ffrf.damping().as_slice(), sd.zeta, &mut kz);
        }
        for (o, k) in fz.iter_mut().zip(&kz) {
            *o -= k;
        }
    }

    /// Marker kinematics (docs/theory.md §11.5), and the Jacobians when `jac` is given.
    fn marker_with(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: Option<&mut MarkerJacobian>,
    ) {
        let g = self.ffrf.marker_geom(id);
        let s = split(q);
        let sd = split(v);
        let (p, phi) = g.local(s.zeta);
        let ud = g.displacement(sd.zeta);
        kin.position = s.r0 + s.a * p;
        kin.velocity = sd.r0 + sd.a * p + s.a * ud;
        kin.acceleration_convective = sd.a * ud * 2.0;
        let omega = frame_angular_velocity(&s.a, &sd.a);
        let ra = orthonormal_part(&s.a);
        let tl = match g.rotation(sd.zeta) {
            Some(phi_dot) => {
                let tl = exp_left_tangent(&phi);
                let rel = ra * (tl * phi_dot);
                kin.rotation = ra * exp_rotation(&phi) * g.orientation;
                kin.angular_velocity = omega + rel;
                kin.angular_acceleration_convective = omega.cross(&rel)
                    + ra * (exp_left_tangent_derivative(&phi, &phi_dot) * phi_dot);
                Some(tl)
            }
            None => {
                kin.rotation = ra * g.orientation;
                kin.angular_velocity = omega;
                kin.angular_acceleration_convective = Vector3::zeros();
                None
            }
        };
        let Some(jac) = jac else {
            return;
        };
        jac.position.as_mut_slice().fill(0.0);
        jac.rotation.as_mut_slice().fill(0.0);
        for k in 0..3 {
            let half_ak = skew(&s.a.column(k).into_owned()) * 0.5;
            for i in 0..3 {
                jac.position[(i, i)] = 1.0;
                jac.position[(i, 3 + 3 * k + i)] = p[k];
                for r in 0..3 {
                    jac.rotation[(r, 3 + 3 * k + i)] = half_ak[(r, i)];
                }
            }
        }
        g.write_translation_columns(&s.a, &mut jac.position, FIRST_MODAL);
        if let Some(tl) = tl {
            g.write_rotation_columns(&(ra * tl), &mut jac.rotation, FIRST_MODAL);
        }
    }
}

impl FncfBody {
    /// Sets the initial modal velocities ζ̇(0) (as [`FfrfBody::set_initial_modal_velocities`]);
    /// an error naming the body if their number is not the body's mode count.
    pub fn set_initial_modal_velocities(&mut self, rates: &[f64]) -> Result<(), RuntimeError> {
        let m = self.v0.len() - FIRST_MODAL;
        if rates.len() != m {
            return Err(RuntimeError::Body {
                body: self.name().to_string(),
                what: format!(
                    "{} initial modal velocities given, the body has {m} modes",
                    rates.len()
                ),
            });
        }
        self.v0.rows_mut(FIRST_MODAL, m).copy_from_slice(rates);
        Ok(())
    }

    /// M(q) q̈ (n) by blocks (docs/theory.md §11.3), without forming M (for the energy and
    /// the momentum).
    pub fn mass_times(&self, q: &[f64], acc: &[f64], out: &mut [f64]) {
        let s = split(q);
        let d = self.inertia().deformed(s.zeta);
        self.mass_times_with(&s, &d, acc, out);
    }
}

impl Formulation for FncfBody {
    fn name(&self) -> &str {
        self.ffrf.name()
    }
    fn kind(&self) -> FormulationKind {
        FormulationKind::Fncf
    }
    fn n_coordinates(&self) -> usize {
        FIRST_MODAL + self.n_modes()
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        (self.q0.clone(), self.v0.clone())
    }
    /// L (radius of gyration) for r₀, 1 for the dimensionless aᵢ (a change δa moves a point at
    /// distance L by L·δa, as an Euler parameter does), L√m for the modal coordinates.
    fn coordinate_scales(&self) -> DVector<f64> {
        let s = self.ffrf.coordinate_scales();
        DVector::from_fn(self.n_coordinates(), |i, _| match i {
            0..=2 => s[i],
            3..=11 => 1.0,
            _ => s[i - 5],
        })
    }
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        let s = split(q);
        let d = self.inertia().deformed(s.zeta);
        self.mass_into(&s, &d, out);
    }
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        let s = split(q);
        let d = self.inertia().deformed(s.zeta);
        self.forces_with(&s, &d, v, gravity, out);
    }
    fn mass_and_forces(
        &self,
        q: &[f64],
        v: &[f64],
        gravity: &Vector3<f64>,
        mass: &mut DMatrix<f64>,
        forces: &mut [f64],
    ) {
        let s = split(q);
        let d = self.inertia().deformed(s.zeta);
        self.mass_into(&s, &d, mass);
        self.forces_with(&s, &d, v, gravity, forces);
    }
    /// M q̈ − f in one pass over the modal Grams (docs/theory.md §11.9), then + K ζ + D ζ̇.
    fn dynamic_residual(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let s = split(q);
        let sd = split(v);
        let motion = NaturalMotion {
            a: &s.a,
            a_dot: &sd.a,
            zeta: s.zeta,
            zeta_dot: sd.zeta,
            acc: a,
        };
        self.inertia().natural_residual(&motion, gravity, out);
        if self.n_modes() > 0 {
            // + K ζ + D ζ̇ (the elastic and damping forces are −K ζ − D ζ̇)
            gemv_columns(
                self.ffrf.stiffness().as_slice(),
                s.zeta,
                &mut out[FIRST_MODAL..],
            );
            if self.damped {
                gemv_columns(
                    self.ffrf.damping().as_slice(),
                    sd.zeta,
                    &mut out[FIRST_MODAL..],
                );
            }
        }
    }
    /// C = −∂f_v/∂q̇ + D exactly (docs/theory.md §11.6); K = K_ΨΨ on the modal block (the
    /// q-derivatives of M q̈, f_v and gravity are left out, as for ffrf).
    fn tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        let inr = self.inertia();
        let m = self.n_modes();
        let s = split(q);
        let sd = split(v);
        let d = inr.deformed(s.zeta);
        let rho = mat_vec3(&inr.phit_psi, sd.zeta);
        let h = weighted_p(&d, sd.zeta);
        for i in 0..3 {
            for l in 0..3 {
                damping[(i, 3 + 3 * l + i)] += 2.0 * rho[l];
                for k in 0..3 {
                    damping[(3 + 3 * k + i, 3 + 3 * l + i)] += 2.0 * h[(k, l)];
                }
            }
        }
        if m == 0 {
            return;
        }
        let vj = inr.combination_psi(sd.zeta);
        for (j, (pj, vjj)) in d.p_psi.iter().zip(&vj).enumerate() {
            let col = FIRST_MODAL + j;
            let tf = sd.a * inr.phit_psi.column(j) * 2.0;
            for i in 0..3 {
                damping[(i, col)] += tf[i];
            }
            for k in 0..3 {
                let rk = sd.a * pj.row(k).transpose() * 2.0;
                let zk = s.a * vjj.row(k).transpose() * 2.0;
                for i in 0..3 {
                    damping[(3 + 3 * k + i, col)] += rk[i];
                    damping[(col, 3 + 3 * k + i)] += zk[i];
                }
            }
        }
        let w = s.a.transpose() * sd.a;
        let mut ff = damping.view_mut((FIRST_MODAL, FIRST_MODAL), (m, m));
        for a in 0..3 {
            for b in 0..3 {
                ff += &inr.psi_psi[3 * a + b] * (2.0 * w[(a, b)]);
            }
        }
        ff += self.ffrf.damping();
        let mut kf = stiffness.view_mut((FIRST_MODAL, FIRST_MODAL), (m, m));
        kf += self.ffrf.stiffness();
    }
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[FIRST_MODAL..]
    }
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy {
        let mut mv = vec![0.0; self.n_coordinates()];
        self.mass_times(q, v, &mut mv);
        let kinetic = 0.5 * v.iter().zip(&mv).map(|(x, y)| x * y).sum::<f64>();
        let s = split(q);
        let mut kz = vec![0.0; self.n_modes()];
        gemv_columns(self.ffrf.stiffness().as_slice(), s.zeta, &mut kz);
        let elastic = 0.5 * s.zeta.iter().zip(&kz).map(|(a, b)| a * b).sum::<f64>();
        let inr = self.inertia();
        let c = inr.first_moment + mat_vec3(&inr.phit_psi, s.zeta);
        let moment = s.r0 * inr.mass + s.a * c;
        BodyEnergy {
            kinetic,
            elastic,
            gravity: -gravity.dot(&moment),
        }
    }
    fn damping_power(&self, _q: &[f64], v: &[f64]) -> f64 {
        if !self.damped {
            return 0.0;
        }
        let zd = &v[FIRST_MODAL..];
        let mut dz = vec![0.0; zd.len()];
        gemv_columns(self.ffrf.damping().as_slice(), zd, &mut dz);
        zd.iter().zip(&dz).map(|(a, b)| a * b).sum()
    }
    /// Linear momentum (M q̇)_r₀; angular momentum about the origin r₀ × (M q̇)_r₀ + Σₖ aₖ ×
    /// (M q̇)_aₖ (docs/theory.md §11.4), exact for any A.
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let mut mv = vec![0.0; self.n_coordinates()];
        self.mass_times(q, v, &mut mv);
        let s = split(q);
        let linear = Vector3::new(mv[0], mv[1], mv[2]);
        let mut angular = s.r0.cross(&linear);
        for k in 0..3 {
            let h = Vector3::new(mv[3 + 3 * k], mv[4 + 3 * k], mv[5 + 3 * k]);
            angular += s.a.column(k).cross(&h);
        }
        (linear, angular)
    }
    fn prepare_node_motion(&mut self, nodes: &[usize]) -> Result<(), RuntimeError> {
        self.ffrf.prepare_nodes(nodes)
    }
    /// rᵢ = r₀ + A pᵢ, ṙᵢ = ṙ₀ + Ȧ pᵢ + A Ψᵢ ζ̇, uᵢ = Ψᵢ ζ in the frame R_A (the polar factor).
    fn node_motion(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<NodeMotion, NodeMotionError> {
        let s = split(q);
        let sd = split(v);
        let mut out = NodeMotion::with_capacity(nodes.len(), orthonormal_part(&s.a));
        for &i in nodes {
            let Some((x, rows)) = self.ffrf.node_rows(i) else {
                return Err(NodeMotionError::Unsupported {
                    kind: FormulationKind::Fncf.name(),
                });
            };
            let (u, du) = if rows.ncols() == 0 {
                (Vector3::zeros(), Vector3::zeros())
            } else {
                (mat_vec3(rows, s.zeta), mat_vec3(rows, sd.zeta))
            };
            let p = x + u;
            out.position.push(s.r0 + s.a * p);
            out.velocity.push(sd.r0 + sd.a * p + s.a * du);
            out.displacement_local.push(u);
        }
        Ok(out)
    }
}

impl BodyConstraints for FncfBody {
    fn n_constraints(&self) -> usize {
        6
    }
    /// ½(aᵢ·aᵢ − 1) (rows 0–2) and aᵢ·aⱼ for (i, j) = (1,2), (2,0), (0,1) (rows 3–5), all with
    /// unit-length Jacobian rows (docs/theory.md §11.2).
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval) {
        let a = split(q).a;
        let ad = split(v).a;
        out.jacobian.fill(0.0);
        for i in 0..3 {
            out.residual[i] = 0.5 * (a.column(i).norm_squared() - 1.0);
            out.convective[i] = ad.column(i).norm_squared();
            for c in 0..3 {
                out.jacobian[(i, 3 + 3 * i + c)] = a[(c, i)];
            }
        }
        for (r, &(i, j)) in PAIRS.iter().enumerate() {
            let row = 3 + r;
            out.residual[row] = a.column(i).dot(&a.column(j));
            out.convective[row] = 2.0 * ad.column(i).dot(&ad.column(j));
            for c in 0..3 {
                out.jacobian[(row, 3 + 3 * i + c)] = a[(c, j)];
                out.jacobian[(row, 3 + 3 * j + c)] = a[(c, i)];
            }
        }
    }
    /// A → its polar factor A (AᵀA)^(-1/2) = A S (S symmetric): a correction along the rows of
    /// the constraint Jacobian (δaᵢ = Σⱼ Sᵢⱼ aⱼ), the analogue of the radial Euler-parameter
    /// normalisation (docs/theory.md §11.2).
    fn normalize_position(&self, q: &mut [f64]) {
        let a = orthonormal_part(&split(q).a);
        q[3..FIRST_MODAL].copy_from_slice(a.as_slice());
    }
}

impl BodyMarkers for FncfBody {
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError> {
        self.ffrf.add_marker(spec)
    }
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    ) {
        self.marker_with(id, q, v, kin, Some(jac));
    }
    fn marker_kinematics_only(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.marker_with(id, q, v, kin, None);
    }
    fn add_marker_generalized_force(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut [f64],
    ) {
        // the transposed Jacobian columns of `marker_with`: [I, pₖ I, A Ψ_p] and
        // [0, ½ aₖ~, R_A T_l T]
        let g = self.ffrf.marker_geom(id);
        let s = split(q);
        let (p, phi) = g.local(s.zeta);
        for i in 0..3 {
            out[i] += force[i];
        }
        for k in 0..3 {
            let qa = force * p[k] + torque.cross(&s.a.column(k)) * 0.5;
            for i in 0..3 {
                out[3 + 3 * k + i] += qa[i];
            }
        }
        let modal = &mut out[FIRST_MODAL..];
        if g.translation.is_some() {
            g.add_translation_transpose(&(s.a.transpose() * force), modal);
        }
        if g.rotation.is_some() {
            let ra = orthonormal_part(&s.a);
            let tt = exp_left_tangent(&phi).transpose() * (ra.transpose() * torque);
            g.add_rotation_transpose(&tt, modal);
        }
    }
    /// ∂(J_pᵀ F + J_θᵀ T)/∂q (docs/theory.md §11.6): exact for the frame and translation
    /// parts; the modal rotation part uses δR_A = (½ Σ aₖ × δaₖ)~ R_A (exact on AᵀA = I).
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let g = self.ffrf.marker_geom(id);
        let s = split(q);
        let m = self.n_modes();
        let (_, phi) = g.local(s.zeta);
        let half_t = skew(torque) * 0.5;
        for k in 0..3 {
            for i in 0..3 {
                for c in 0..3 {
                    out[(3 + 3 * k + i, 3 + 3 * k + c)] += half_t[(i, c)];
                }
            }
        }
        if m == 0 {
            return;
        }
        if let Some(t) = &g.translation {
            for j in 0..m {
                for k in 0..3 {
                    let x = t[(k, j)];
                    for i in 0..3 {
                        out[(3 + 3 * k + i, FIRST_MODAL + j)] += x * force[i];
                        out[(FIRST_MODAL + j, 3 + 3 * k + i)] += x * force[i];
                    }
                }
            }
        }
        if let Some(t) = &g.rotation {
            let ra = orthonormal_part(&s.a);
            let tl = exp_left_tangent(&phi);
            let tb = ra.transpose() * torque;
            // ∂/∂aₖ of Tᵀ T_lᵀ R_Aᵀ τ: Tᵀ T_lᵀ R_Aᵀ τ~ (½ aₖ~)
            let left = tl.transpose() * ra.transpose() * skew(torque);
            for k in 0..3 {
                let blk = left * skew(&s.a.column(k).into_owned()) * 0.5;
                let rows = t.transpose() * DMatrix::from_column_slice(3, 3, blk.as_slice());
                for j in 0..m {
                    for i in 0..3 {
                        out[(FIRST_MODAL + j, 3 + 3 * k + i)] += rows[(j, i)];
                    }
                }
            }
            let dt = left_tangent_transpose_rate(&phi, &tb);
            let zz = t.transpose() * DMatrix::from_column_slice(3, 3, dt.as_slice()) * t;
            let mut blk = out.view_mut((FIRST_MODAL, FIRST_MODAL), (m, m));
            blk += zz;
        }
    }
    fn marker_velocity_tangent(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        // ṗ = ṙ₀ + Ȧ p + A Ψ_p ζ̇,  ω = ½ Σ aₖ × ȧₖ + R_A T_l(φ) T ζ̇
        let g = self.ffrf.marker_geom(id);
        let n = q.len();
        let m = self.n_modes();
        let s = split(q);
        let sd = split(v);
        let (_, phi) = g.local(s.zeta);
        let mut dv = DMatrix::zeros(3, n);
        let mut dom = DMatrix::zeros(3, n);
        let ud = g.displacement(sd.zeta);
        let (rel, rate) = match g.rotation(sd.zeta) {
            Some(rate) => (
                orthonormal_part(&s.a) * (exp_left_tangent(&phi) * rate),
                rate,
            ),
            None => (Vector3::zeros(), Vector3::zeros()),
        };
        let rel_t = skew(&rel);
        for k in 0..3 {
            let blk = -(skew(&sd.a.column(k).into_owned()) * 0.5)
                - rel_t * skew(&s.a.column(k).into_owned()) * 0.5;
            for i in 0..3 {
                dv[(i, 3 + 3 * k + i)] = ud[k];
                for r in 0..3 {
                    dom[(r, 3 + 3 * k + i)] = blk[(r, i)];
                }
            }
        }
        if m > 0 {
            g.write_translation_columns(&sd.a, &mut dv, FIRST_MODAL);
            if g.rotation.is_some() {
                let dt = left_tangent_rate(&phi, &rate);
                g.write_rotation_columns(&(orthonormal_part(&s.a) * dt), &mut dom, FIRST_MODAL);
            }
        }
        (dv, dom)
    }
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64> {
        self.ffrf.marker_geom(id).displacement(&q[FIRST_MODAL..])
    }
}
