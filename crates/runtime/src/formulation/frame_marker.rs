//! The marker of a floating-frame body, one definition for the reduced (`ffrf`, `rigid`,
//! `ffrf-lumped`), the unreduced (`ffrf-full`) and — for its local part — the natural-coordinate
//! (`fncf`) body (docs/theory.md §14.1, §6.1, §11.5).
//!
//! A marker is a body-frame point s with constant axes R_m, displaced by the body's deformation
//! coordinates x (the modal coordinates ζ, or the nodal coordinates q_f) through two linear maps
//! stored by column blocks: the translation u = T x and the least-squares small rotation of the
//! face φ = R x (R = W⁻¹ Σ wᵢ dᵢ~ Tᵢ, W = Σ wᵢ (|dᵢ|² I − dᵢ dᵢᵀ), [`crate::marker::interface_fit_inverse`]).
//! With the body frame (r₀, A = A(θ), w = G_b θ̇) and p = s + u:
//!
//! ```text
//! r = r₀ + A p                      ṙ = ṙ₀ + A (w × p + T ẋ)
//! R = A exp(φ~) R_m                 ω = A (w + T_L(φ) R ẋ)
//! γ_p = A (w × (w × p) + 2 w × T ẋ) γ_θ = A (w × T_L φ̇ + Ṫ_L(φ; φ̇) φ̇)
//! ```
//!
//! The maps decide only how their columns are stored ([`FloatingMarker`]): dense 3×m matrices
//! on ζ (ffrf.rs) or one 3×3 block per node on q_f (ffrf_full/markers.rs). The natural-coordinate
//! body shares the maps and the local part (p, φ) but has its own frame (A not orthonormal,
//! docs/theory.md §11.5). The polar-frame markers of the co-rotational bodies (acf, gcms,
//! linear) are a different definition (docs/runtime.md, "Two marker families").

use nalgebra::{DMatrix, Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};

use crate::marker::{MarkerFrameCache, MarkerJacobian, MarkerKinematics};
use crate::rotation::{
    ep_g_local, ep_g_local_transpose_derivative, ep_rotation, exp_left_tangent,
    exp_left_tangent_derivative, exp_rotation, skew,
};

/// First deformation coordinate of a floating-frame body: after r₀ (3) and θ (4).
pub(super) const FIRST_DEFORMATION: usize = 7;

/// The frame of a floating-frame body at (q, q̇), q = [r₀ (3), θ (4), x].
pub(super) use crate::marker::FrameState as FramePose;

impl FramePose {
    /// The frame of coordinates `q` and velocities `v`.
    pub(super) fn at(q: &[f64], v: &[f64]) -> FramePose {
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let gb = ep_g_local(&theta);
        FramePose {
            r0: Vector3::new(q[0], q[1], q[2]),
            r0_dot: Vector3::new(v[0], v[1], v[2]),
            a: ep_rotation(&theta),
            w: gb * Vector4::new(v[3], v[4], v[5], v[6]),
            gb,
        }
    }
}

/// A marker of a floating-frame body: its point, axes and the two column-block maps, with the
/// kinematics of the module doc as provided methods.
///
/// The provided `pose`, `evaluate` and `velocity_tangent` assume an Euler-parameter frame,
/// q = [r₀ (3), θ (4), x] ([`FramePose::at`], [`FIRST_DEFORMATION`]). A body with another frame
/// parametrisation uses only `local` and `displacement` (and the column writers) and writes its
/// own marker kinematics, Jacobians, load and velocity tangents from the module doc's equations
/// with its A(q) and frame rate, as the natural-coordinate body does (fncf.rs; docs/runtime.md
/// "Adding a formulation", step 3).
pub(super) trait FloatingMarker {
    /// Body-frame point s \[m\].
    fn point(&self) -> Vector3<f64>;
    /// Marker axes R_m in body axes.
    fn orientation(&self) -> Matrix3<f64>;
    /// T x \[m\] for deformation coordinates (or rates) x, `None` if the marker has no
    /// translation map.
    fn translation(&self, x: &[f64]) -> Option<Vector3<f64>>;
    /// (T x, T ẋ) in one pass over T, `None` without a translation map. Default: two
    /// [`FloatingMarker::translation`] calls.
    fn translation_and_rate(&self, x: &[f64], xd: &[f64]) -> Option<(Vector3<f64>, Vector3<f64>)> {
        Some((self.translation(x)?, self.translation(xd)?))
    }
    /// R x \[rad\], `None` if the marker has no rotation map.
    fn rotation(&self, x: &[f64]) -> Option<Vector3<f64>>;
    /// Sets the columns `first ..` of the 3-row `out` that T acts on to B T (nothing without T).
    fn write_translation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize);
    /// Sets the columns `first ..` of the 3-row `out` that R acts on to B R (nothing without R).
    fn write_rotation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize);

    /// Local position p = s + T x \[m\] and small rotation φ = R x \[rad\].
    fn local(&self, x: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let p = match self.translation(x) {
            Some(u) => self.point() + u,
            None => self.point(),
        };
        (p, self.rotation(x).unwrap_or_else(Vector3::zeros))
    }

    /// Displacement T x in body axes \[m\] (zero without a translation map).
    fn displacement(&self, x: &[f64]) -> Vector3<f64> {
        self.translation(x).unwrap_or_else(Vector3::zeros)
    }

    /// Position r₀ + A p \[m\] and axes A exp(φ~) R_m at q into `kin`, without velocities and
    /// convective terms (the other fields of `kin` are left as they were), for constraints
    /// that read only the pose: about half the work of [`FloatingMarker::evaluate`] on an
    /// interface marker with a deformation map.
    fn pose(&self, q: &[f64], kin: &mut MarkerKinematics) {
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let a = ep_rotation(&theta);
        let x = &q[FIRST_DEFORMATION..];
        let p = match self.translation(x) {
            Some(u) => self.point() + u,
            None => self.point(),
        };
        kin.position = Vector3::new(q[0], q[1], q[2]) + a * p;
        kin.rotation = match self.rotation(x) {
            Some(phi) => a * exp_rotation(&phi) * self.orientation(),
            None => a * self.orientation(),
        };
    }

    /// Position r₀ + A p \[m\] at q alone (a position output): the same numbers as the
    /// position of [`FloatingMarker::translation_kinematics`] without the velocity.
    fn position(&self, q: &[f64]) -> Vector3<f64> {
        let a = ep_rotation(&Vector4::new(q[3], q[4], q[5], q[6]));
        let p = match self.translation(&q[FIRST_DEFORMATION..]) {
            Some(u) => self.point() + u,
            None => self.point(),
        };
        Vector3::new(q[0], q[1], q[2]) + a * p
    }

    /// Angular velocity ω = A (w + T_L(φ) R ẋ) \[rad/s\] at (q, q̇) alone (an output): the
    /// same numbers as that of [`FloatingMarker::evaluate`] without the other kinematics.
    fn angular_velocity(&self, q: &[f64], v: &[f64]) -> Vector3<f64> {
        let f = FramePose::at(q, v);
        match self.rotation(&v[FIRST_DEFORMATION..]) {
            Some(phi_dot) => {
                let phi = self
                    .rotation(&q[FIRST_DEFORMATION..])
                    .unwrap_or_else(Vector3::zeros);
                f.a * (f.w + exp_left_tangent(&phi) * phi_dot)
            }
            None => f.a * f.w,
        }
    }

    /// Position r₀ + A p \[m\] and velocity ṙ₀ + A (w × p + T ẋ) \[m/s\] at (q, q̇) into `kin`
    /// (the other fields are left as they were), for loads that read no more
    /// ([`crate::interaction::Load::reads_translation_only`]): the same numbers as
    /// [`FloatingMarker::evaluate`] without the rotation part (R x, exp(φ~), its left tangent
    /// and their rates), which on an interface marker is most of its work.
    fn translation_kinematics(&self, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.translation_in_frame(&FramePose::at(q, v), q, v, kin);
    }

    /// [`FloatingMarker::translation_kinematics`] of marker `id` with the frame kept in `cache`
    /// (formed there if it is not), keeping the marker's local position p there for the
    /// mapping of its force (docs/theory.md §16.17); the same numbers.
    fn translation_kinematics_shared(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        cache: &mut MarkerFrameCache,
        kin: &mut MarkerKinematics,
    ) {
        let p = self.translation_in_frame(
            cache.frame_or_insert_with(|| FramePose::at(q, v)),
            q,
            v,
            kin,
        );
        cache.keep_point(id, p);
    }

    /// Position and velocity (as [`FloatingMarker::translation_kinematics`]) in the frame `f`
    /// of (q, q̇); returns the local position p \[m\].
    fn translation_in_frame(
        &self,
        f: &FramePose,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
    ) -> Vector3<f64> {
        let (x, xd) = (&q[FIRST_DEFORMATION..], &v[FIRST_DEFORMATION..]);
        let (p, ud) = match self.translation_and_rate(x, xd) {
            Some((u, ud)) => (self.point() + u, Some(ud)),
            None => (self.point(), None),
        };
        kin.position = f.r0 + f.a * p;
        let mut u_dot = f.w.cross(&p);
        if let Some(ud) = ud {
            u_dot += ud;
        }
        kin.velocity = f.r0_dot + f.a * u_dot;
        p
    }

    /// Kinematics at (q, q̇) = ([r₀, θ, x], [ṙ₀, θ̇, ẋ]) (module doc), and the Jacobians
    /// ∂r/∂q, ∂ω/∂q̇ when `jac` is given (cleared, then filled).
    fn evaluate(
        &self,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: Option<&mut MarkerJacobian>,
    ) {
        let f = FramePose::at(q, v);
        let (x, xd) = (&q[FIRST_DEFORMATION..], &v[FIRST_DEFORMATION..]);
        let (p, phi) = self.local(x);
        kin.position = f.r0 + f.a * p;
        let mut u_dot = f.w.cross(&p);
        let mut gamma_p = f.w.cross(&f.w.cross(&p));
        if let Some(ud) = self.translation(xd) {
            u_dot += ud;
            gamma_p += f.w.cross(&ud) * 2.0;
        }
        kin.velocity = f.r0_dot + f.a * u_dot;
        kin.acceleration_convective = f.a * gamma_p;
        // the rotation: the relative rotation's left tangent (if the marker rotates with x)
        let tl = match self.rotation(xd) {
            Some(phi_dot) => {
                let tl = exp_left_tangent(&phi);
                let rel = tl * phi_dot;
                kin.rotation = f.a * exp_rotation(&phi) * self.orientation();
                kin.angular_velocity = f.a * (f.w + rel);
                kin.angular_acceleration_convective =
                    f.a * (f.w.cross(&rel) + exp_left_tangent_derivative(&phi, &phi_dot) * phi_dot);
                Some(tl)
            }
            None => {
                kin.rotation = f.a * self.orientation();
                kin.angular_velocity = f.a * f.w;
                kin.angular_acceleration_convective = Vector3::zeros();
                None
            }
        };
        let Some(jac) = jac else {
            return;
        };
        jac.set_frame_columns(&f.a, &f.gb, &p);
        // deformation columns A T and A T_L R
        self.write_translation_columns(&f.a, &mut jac.position, FIRST_DEFORMATION);
        if let Some(tl) = tl {
            self.write_rotation_columns(&(f.a * tl), &mut jac.rotation, FIRST_DEFORMATION);
        }
    }

    /// ∂ṙ/∂q and ∂ω/∂q at fixed q̇ (3 × n each, n = q.len()): with u = w × p + T ẋ,
    /// ν = w + T_L(φ) R ẋ, ∂w/∂θ = −G_b(θ̇) and δ(A y) = −A y~ G_b δθ.
    fn velocity_tangent(&self, q: &[f64], v: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = q.len();
        let f = FramePose::at(q, v);
        let dw = -ep_g_local(&Vector4::new(v[3], v[4], v[5], v[6]));
        let (x, xd) = (&q[FIRST_DEFORMATION..], &v[FIRST_DEFORMATION..]);
        let (p, phi) = self.local(x);
        let mut u = f.w.cross(&p);
        if let Some(ud) = self.translation(xd) {
            u += ud;
        }
        let rate = self.rotation(xd);
        let mut nu = f.w;
        if let Some(r) = &rate {
            nu += exp_left_tangent(&phi) * r;
        }
        let mut dv = DMatrix::zeros(3, n);
        let mut dom = DMatrix::zeros(3, n);
        let dv_theta = -(f.a * skew(&u) * f.gb) + f.a * skew(&p) * (-dw);
        let dom_theta = -(f.a * skew(&nu) * f.gb) + f.a * dw;
        for i in 0..3 {
            for k in 0..4 {
                dv[(i, 3 + k)] = dv_theta[(i, k)];
                dom[(i, 3 + k)] = dom_theta[(i, k)];
            }
        }
        self.write_translation_columns(&(f.a * skew(&f.w)), &mut dv, FIRST_DEFORMATION);
        if let Some(r) = &rate {
            let dt = left_tangent_rate(&phi, r);
            self.write_rotation_columns(&(f.a * dt), &mut dom, FIRST_DEFORMATION);
        }
        (dv, dom)
    }
}

/// ∂Q_θ/∂θ (4×4) of the Euler-parameter load Q_θ = G_bᵀ (p × f + τ) of a fixed global force and
/// torque, with f, τ in body axes and p the marker's local position (docs/theory.md §14.1).
pub(super) fn euler_load_block(
    gb: &Matrix3x4<f64>,
    p: &Vector3<f64>,
    f: &Vector3<f64>,
    tau: &Vector3<f64>,
) -> Matrix4<f64> {
    ep_g_local_transpose_derivative(&(p.cross(f) + tau))
        + gb.transpose() * (skew(p) * skew(f) + skew(tau)) * gb
}

/// The matrix whose column c is ∂T_L(φ)/∂φ_c · r (3×3): the φ-derivative of T_L(φ) r.
pub(super) fn left_tangent_rate(phi: &Vector3<f64>, r: &Vector3<f64>) -> Matrix3<f64> {
    let mut dt = Matrix3::zeros();
    for col in 0..3 {
        let mut e = Vector3::zeros();
        e[col] = 1.0;
        dt.set_column(col, &(exp_left_tangent_derivative(phi, &e) * r));
    }
    dt
}

/// The matrix whose column c is (∂T_L(φ)/∂φ_c)ᵀ τ (3×3): the φ-derivative of T_L(φ)ᵀ τ.
pub(super) fn left_tangent_transpose_rate(phi: &Vector3<f64>, tau: &Vector3<f64>) -> Matrix3<f64> {
    let mut dt = Matrix3::zeros();
    for col in 0..3 {
        let mut e = Vector3::zeros();
        e[col] = 1.0;
        dt.set_column(
            col,
            &(exp_left_tangent_derivative(phi, &e).transpose() * tau),
        );
    }
    dt
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A marker with dense maps on two coordinates, for the finite-difference check.
    struct Dense {
        t: DMatrix<f64>,
        r: DMatrix<f64>,
    }

    impl FloatingMarker for Dense {
        fn point(&self) -> Vector3<f64> {
            Vector3::new(0.3, -0.2, 0.1)
        }
        fn orientation(&self) -> Matrix3<f64> {
            exp_rotation(&Vector3::new(0.1, 0.2, -0.3))
        }
        fn translation(&self, x: &[f64]) -> Option<Vector3<f64>> {
            let y = &self.t * nalgebra::DVector::from_column_slice(x);
            Some(Vector3::new(y[0], y[1], y[2]))
        }
        fn rotation(&self, x: &[f64]) -> Option<Vector3<f64>> {
            let y = &self.r * nalgebra::DVector::from_column_slice(x);
            Some(Vector3::new(y[0], y[1], y[2]))
        }
        fn write_translation_columns(
            &self,
            b: &Matrix3<f64>,
            out: &mut DMatrix<f64>,
            first: usize,
        ) {
            let bt = b * &self.t;
            out.view_mut((0, first), (3, self.t.ncols())).copy_from(&bt);
        }
        fn write_rotation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize) {
            let br = b * &self.r;
            out.view_mut((0, first), (3, self.r.ncols())).copy_from(&br);
        }
    }

    fn state() -> (Vec<f64>, Vec<f64>) {
        let th = Vector4::new(0.9, 0.1, -0.3, 0.2).normalize();
        let q = vec![0.1, 0.2, -0.1, th[0], th[1], th[2], th[3], 0.05, -0.08];
        // θ̇ tangent to |θ| = 1
        let td = Vector4::new(0.3, -0.5, 0.2, 0.4);
        let td = td - th * th.dot(&td);
        let v = vec![0.4, -0.3, 0.2, td[0], td[1], td[2], td[3], 0.7, -0.4];
        (q, v)
    }

    #[test]
    fn the_velocity_jacobian_and_the_velocity_tangent_match_finite_differences() {
        let m = Dense {
            t: DMatrix::from_row_slice(3, 2, &[0.2, -0.1, 0.05, 0.3, -0.2, 0.1]),
            r: DMatrix::from_row_slice(3, 2, &[0.4, 0.1, -0.3, 0.2, 0.1, -0.5]),
        };
        let (q, v) = state();
        let n = q.len();
        let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
        let mut jac = MarkerJacobian::zeros(n);
        m.evaluate(&q, &v, &mut kin, Some(&mut jac));
        let vd = nalgebra::DVector::from_column_slice(&v);
        // ṙ = J_p q̇ and ω = J_θ q̇
        assert!((&jac.position * &vd - kin.velocity).amax() < 1e-14);
        assert!((&jac.rotation * &vd - kin.angular_velocity).amax() < 1e-14);
        // ∂ṙ/∂q, ∂ω/∂q by central differences at fixed q̇, along directions tangent to |θ| = 1
        let (dv, dom) = m.velocity_tangent(&q, &v);
        let th = Vector4::new(q[3], q[4], q[5], q[6]);
        let h = 1e-6;
        for c in 0..n {
            let mut dir = vec![0.0; n];
            dir[c] = 1.0;
            let dt = Vector4::new(dir[3], dir[4], dir[5], dir[6]);
            let dt = dt - th * th.dot(&dt);
            dir[3..7].copy_from_slice(dt.as_slice());
            let shifted = |s: f64| {
                let mut qs = q.clone();
                for (x, d) in qs.iter_mut().zip(&dir) {
                    *x += s * d;
                }
                let mut k = kin.clone();
                m.evaluate(&qs, &v, &mut k, None);
                k
            };
            let (kp, km) = (shifted(h), shifted(-h));
            let fd_v = (kp.velocity - km.velocity) / (2.0 * h);
            let fd_w = (kp.angular_velocity - km.angular_velocity) / (2.0 * h);
            let d = nalgebra::DVector::from_column_slice(&dir);
            let (an_v, an_w) = (&dv * &d, &dom * &d);
            for i in 0..3 {
                assert!((fd_v[i] - an_v[i]).abs() < 1e-7, "∂ṙ/∂q[{i}] along {c}");
                assert!((fd_w[i] - an_w[i]).abs() < 1e-7, "∂ω/∂q[{i}] along {c}");
            }
        }
    }
}
