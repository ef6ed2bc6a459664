//! Global evaluations of a [`System`]: mass, forces, scaled constraints, Newton tangents,
//! marker kinematics, reactions, energy and momentum.

use nalgebra::{DMatrix, DVector, Vector3};

use super::{MarkerRef, System};
use crate::formulation::{BodyConstraintEval, MarkerLoad};
use crate::interaction::{ConstraintEval, LoadEval};
use crate::marker::{MarkerJacobian, MarkerKinematics};

/// Scaled constraints of the whole system: body-internal rows first, then each joint's rows.
#[derive(Debug, Clone)]
pub struct ConstraintSet {
    /// g̃ = g / s (rows), dimensionless.
    pub residual: DVector<f64>,
    /// J̃ = ∂g̃/∂q (rows × n).
    pub jacobian: DMatrix<f64>,
    /// g̃̈ − J̃ q̈ (rows): velocity products, marker convective terms and ∂²g̃/∂t² parts.
    pub convective: DVector<f64>,
    /// ∂g̃/∂t (rows): non-zero for driven joint rows only (docs/theory.md §14.4); the velocity
    /// constraints are J̃ q̇ + ∂g̃/∂t = 0.
    pub time_derivative: DVector<f64>,
    /// Row scale s of each row.
    pub scale: DVector<f64>,
}

/// Reusable buffers of [`System::constraints_into`].
pub struct ConstraintWork {
    bodies: Vec<BodyConstraintEval>,
    joints: Vec<([MarkerEval; 2], ConstraintEval)>,
    /// The row scales of the joint being evaluated (scratch of [`System::constraint_terms`]).
    scales: Vec<f64>,
    /// The weights λ̃/s of the joint's rows (scratch of [`System::constraint_terms`]).
    weights: Vec<f64>,
    /// Per body, the joints' marker forces of one evaluation, mapped to the body's coordinates
    /// in one call after all joints (scratch of [`System::constraint_terms`]).
    marker_loads: Vec<Vec<MarkerLoad>>,
}

/// Energies of the system \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Elastic strain energy of the flexible bodies.
    pub elastic: f64,
    /// Potential of gravity.
    pub gravity: f64,
    /// Potential energy of the springs.
    pub springs: f64,
}

impl Energy {
    /// Sum of all parts.
    pub fn total(&self) -> f64 {
        self.kinetic + self.elastic + self.gravity + self.springs
    }
}

/// What a marker evaluation must give.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum MarkerNeed {
    /// Kinematics and Jacobians.
    Jacobian,
    /// Kinematics (positions, velocities, convective terms) without Jacobians.
    Kinematics,
    /// Position and rotation only.
    Pose,
}

/// Kinematics and Jacobian of one marker (the Jacobian has the owning body's columns; ground
/// markers have none).
pub(crate) struct MarkerEval {
    pub kin: MarkerKinematics,
    pub jac: MarkerJacobian,
    pub body: Option<usize>,
}

impl System {
    /// Number of constraint rows (body-internal + joints).
    pub fn n_constraints(&self) -> usize {
        self.bodies.iter().map(|b| b.n_constraints()).sum::<usize>()
            + self
                .joints
                .iter()
                .map(|j| j.constraint.rows())
                .sum::<usize>()
    }

    /// Number of body-internal constraint rows (they come first).
    pub fn n_body_constraints(&self) -> usize {
        self.bodies.iter().map(|b| b.n_constraints()).sum()
    }

    /// Applies every body's [`crate::formulation::BodyConstraints::normalize_position`].
    pub fn normalize_positions(&self, q: &mut [f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            b.normalize_position(&mut q[r]);
        }
    }

    /// Puts every body back onto its internal constraints
    /// ([`crate::formulation::project_on_internal_constraints`]; explicit integrators).
    pub fn project(&self, q: &mut [f64], v: &mut [f64]) {
        for i in 0..self.bodies.len() {
            let r = self.range(i);
            crate::formulation::project_on_internal_constraints(
                self.bodies[i].as_ref(),
                &mut q[r.clone()],
                &mut v[r],
            );
        }
    }

    /// Initial coordinates and velocities of all bodies.
    pub fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        let mut q = DVector::zeros(self.n);
        let mut v = DVector::zeros(self.n);
        for (b, &o) in self.bodies.iter().zip(&self.offsets) {
            let (qb, vb) = b.initial_state();
            q.rows_mut(o, qb.len()).copy_from(&qb);
            v.rows_mut(o, vb.len()).copy_from(&vb);
        }
        (q, v)
    }

    /// Characteristic magnitude of each coordinate (for Newton's convergence test).
    pub fn coordinate_scales(&self) -> DVector<f64> {
        let mut s = DVector::zeros(self.n);
        for (b, &o) in self.bodies.iter().zip(&self.offsets) {
            let sb = b.coordinate_scales();
            s.rows_mut(o, sb.len()).copy_from(&sb);
        }
        s
    }

    /// The length scale s \[m\] of the position rows of a joint between `markers` (g̃ = g / s,
    /// docs/theory.md §16.10): the largest displacement of one of its markers that a change of
    /// one coordinate of the marker's body by that coordinate's scale w_k makes at the initial
    /// state, s = max over both markers and the body's coordinates k of |∂p/∂q_k| w_k (a ground
    /// marker contributes nothing), kept within \[1e-3, 10\] m. It is what the convergence test
    /// of the coordinates already allows the joint's residual to be, so |g̃| ≤ tol asks of the
    /// joint what the coordinates' test asks of them. The scene builder gives it to every joint;
    /// a system built in code scales its joints the same, and so takes the same steps bit for
    /// bit, by passing it as the `length_scale` of [`crate::joint::GenericJoint`] (after adding
    /// the bodies and markers).
    pub fn joint_length_scale(&self, markers: &[MarkerRef; 2]) -> f64 {
        let (q, v) = self.initial_state();
        let mut s = 0.0f64;
        for m in markers {
            let e = self.marker_eval(m, q.as_slice(), v.as_slice());
            let Some(b) = e.body else {
                continue;
            };
            let scales = self.bodies[b].coordinate_scales();
            for (col, w) in e.jac.position.column_iter().zip(scales.iter()) {
                s = s.max(col.norm() * w);
            }
        }
        s.clamp(1e-3, 10.0)
    }

    pub(crate) fn range(&self, i: usize) -> std::ops::Range<usize> {
        let o = self.offsets[i];
        o..o + self.bodies[i].n_coordinates()
    }

    /// Kinematics of a marker at (q, q̇).
    pub(crate) fn marker_eval(&self, m: &MarkerRef, q: &[f64], v: &[f64]) -> MarkerEval {
        match m {
            MarkerRef::Ground(k) => MarkerEval {
                kin: (**k).clone(),
                jac: MarkerJacobian::zeros(0),
                body: None,
            },
            MarkerRef::Body { body, marker } => {
                let r = self.range(*body);
                let mut kin =
                    MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
                let mut jac = MarkerJacobian::zeros(r.len());
                self.bodies[*body].marker(*marker, &q[r.clone()], &v[r], &mut kin, &mut jac);
                MarkerEval {
                    kin,
                    jac,
                    body: Some(*body),
                }
            }
        }
    }

    /// Global kinematics of a marker at (q, q̇).
    pub fn marker_kinematics(&self, m: &MarkerRef, q: &[f64], v: &[f64]) -> MarkerKinematics {
        match m {
            MarkerRef::Ground(k) => (**k).clone(),
            MarkerRef::Body { body, marker } => {
                let r = self.range(*body);
                let mut kin =
                    MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
                self.bodies[*body].marker_kinematics_only(*marker, &q[r.clone()], &v[r], &mut kin);
                kin
            }
        }
    }

    /// Global position and velocity of a marker at (q, q̇), the other fields as cheaply as the
    /// body allows ([`crate::formulation::BodyMarkers::marker_translation`]; a ground marker's
    /// are all given), for loads and outputs that read no more.
    pub fn marker_translation(&self, m: &MarkerRef, q: &[f64], v: &[f64]) -> MarkerKinematics {
        match m {
            MarkerRef::Ground(k) => (**k).clone(),
            MarkerRef::Body { body, marker } => {
                let r = self.range(*body);
                let mut kin =
                    MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
                self.bodies[*body].marker_translation(*marker, &q[r.clone()], &v[r], &mut kin);
                kin
            }
        }
    }

    /// Sets `out` (n×n) to the mass matrix M(q).
    pub fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        out.as_mut_slice().fill(0.0);
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let nb = r.len();
            if self.bodies.len() == 1 {
                b.mass(q, out);
            } else {
                let mut mb = DMatrix::zeros(nb, nb);
                b.mass(&q[r.clone()], &mut mb);
                out.view_mut((r.start, r.start), (nb, nb)).copy_from(&mb);
            }
        }
    }

    /// Sets `mass` (n×n) to M(q) and `out` (n) to f(t, q, q̇) in one pass.
    pub fn mass_and_forces(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        mass: &mut DMatrix<f64>,
        out: &mut [f64],
    ) {
        // a single body writes its whole block; several leave the coupling blocks at zero
        if self.bodies.len() != 1 {
            mass.as_mut_slice().fill(0.0);
        }
        out.fill(0.0);
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let nb = r.len();
            if self.bodies.len() == 1 {
                b.mass_and_forces(q, v, &self.gravity, mass, out);
            } else {
                let mut mb = DMatrix::zeros(nb, nb);
                b.mass_and_forces(
                    &q[r.clone()],
                    &v[r.clone()],
                    &self.gravity,
                    &mut mb,
                    &mut out[r.clone()],
                );
                mass.view_mut((r.start, r.start), (nb, nb)).copy_from(&mb);
            }
        }
        self.add_loads(t, q, v, out);
    }

    /// Sets `out` (n) to the generalized forces f(t, q, q̇) of bodies and loads.
    pub fn forces(&self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            b.forces(&q[r.clone()], &v[r.clone()], &self.gravity, &mut out[r]);
        }
        self.add_loads(t, q, v, out);
    }

    /// True if the system has loads (forces, springs, dampers) besides the bodies' own forces.
    pub(crate) fn has_loads(&self) -> bool {
        !self.loads.is_empty()
    }

    pub(crate) fn add_loads(&self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        for l in &self.loads {
            let evals: Vec<MarkerEval> = l
                .markers
                .iter()
                .map(|m| self.marker_eval(m, q, v))
                .collect();
            let kins: Vec<&MarkerKinematics> = evals.iter().map(|e| &e.kin).collect();
            let mut le = LoadEval::zeros(l.load.markers());
            l.load.evaluate(t, &kins, &mut le);
            for (k, e) in evals.iter().enumerate() {
                if let Some(b) = e.body {
                    let o = self.offsets[b];
                    let qf =
                        e.jac.position.tr_mul(&le.force[k]) + e.jac.rotation.tr_mul(&le.torque[k]);
                    for (j, x) in qf.iter().enumerate() {
                        out[o + j] += x;
                    }
                }
            }
        }
    }

    /// Scaled constraints at (t, q, q̇).
    pub fn constraints(&self, t: f64, q: &[f64], v: &[f64]) -> ConstraintSet {
        let mut work = self.constraint_work();
        let mut set = self.constraint_set();
        self.constraints_into(t, q, v, &mut work, &mut set);
        set
    }

    /// Buffers for [`System::constraints_into`], sized for this system.
    pub fn constraint_work(&self) -> ConstraintWork {
        let marker = |m: &MarkerRef| {
            let n = match m {
                MarkerRef::Ground(_) => 0,
                MarkerRef::Body { body, .. } => self.bodies[*body].n_coordinates(),
            };
            MarkerEval {
                kin: MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity()),
                jac: MarkerJacobian::zeros(n),
                body: None,
            }
        };
        ConstraintWork {
            bodies: self
                .bodies
                .iter()
                .map(|b| BodyConstraintEval {
                    residual: DVector::zeros(b.n_constraints()),
                    jacobian: DMatrix::zeros(b.n_constraints(), b.n_coordinates()),
                    convective: DVector::zeros(b.n_constraints()),
                })
                .collect(),
            joints: self
                .joints
                .iter()
                .map(|j| {
                    (
                        [marker(&j.markers[0]), marker(&j.markers[1])],
                        ConstraintEval::zeros(j.constraint.rows()),
                    )
                })
                .collect(),
            scales: Vec::new(),
            weights: Vec::new(),
            marker_loads: vec![Vec::new(); self.bodies.len()],
        }
    }

    /// A zeroed [`ConstraintSet`] sized for this system.
    pub fn constraint_set(&self) -> ConstraintSet {
        let rows = self.n_constraints();
        ConstraintSet {
            residual: DVector::zeros(rows),
            jacobian: DMatrix::zeros(rows, self.n),
            convective: DVector::zeros(rows),
            time_derivative: DVector::zeros(rows),
            scale: DVector::from_element(rows, 1.0),
        }
    }

    /// Kinematics of a marker at (q, q̇) into `out` as much as `what` asks (the rest of `out`
    /// is left as it was).
    fn marker_eval_into(
        &self,
        m: &MarkerRef,
        q: &[f64],
        v: &[f64],
        out: &mut MarkerEval,
        what: MarkerNeed,
    ) {
        match m {
            MarkerRef::Ground(k) => {
                out.kin = (**k).clone();
                out.body = None;
            }
            MarkerRef::Body { body, marker } => {
                let r = self.range(*body);
                let (b, qb, vb) = (&self.bodies[*body], &q[r.clone()], &v[r]);
                match what {
                    MarkerNeed::Jacobian => b.marker(*marker, qb, vb, &mut out.kin, &mut out.jac),
                    MarkerNeed::Kinematics => {
                        b.marker_kinematics_only(*marker, qb, vb, &mut out.kin)
                    }
                    MarkerNeed::Pose => b.marker_pose(*marker, qb, vb, &mut out.kin),
                }
                out.body = Some(*body);
            }
        }
    }

    /// Scaled constraints at (t, q, q̇) into `set`, reusing the buffers of `work` (both made
    /// for this system by [`System::constraint_work`] and [`System::constraint_set`]).
    pub fn constraints_into(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        work: &mut ConstraintWork,
        set: &mut ConstraintSet,
    ) {
        set.jacobian.as_mut_slice().fill(0.0);
        let mut row = 0;
        for (i, b) in self.bodies.iter().enumerate() {
            let nc = b.n_constraints();
            if nc == 0 {
                continue;
            }
            let r = self.range(i);
            let e = &mut work.bodies[i];
            b.constraints(&q[r.clone()], &v[r.clone()], e);
            for k in 0..nc {
                set.scale[row + k] = 1.0;
                set.residual[row + k] = e.residual[k];
                set.convective[row + k] = e.convective[k];
                set.time_derivative[row + k] = 0.0;
                for c in 0..r.len() {
                    set.jacobian[(row + k, r.start + c)] = e.jacobian[(k, c)];
                }
            }
            row += nc;
        }
        for (j, (ms, e)) in self.joints.iter().zip(work.joints.iter_mut()) {
            let nr = j.constraint.rows();
            let [m0, m1] = ms;
            self.marker_eval_into(&j.markers[0], q, v, m0, MarkerNeed::Jacobian);
            self.marker_eval_into(&j.markers[1], q, v, m1, MarkerNeed::Jacobian);
            j.constraint.evaluate(t, [&m0.kin, &m1.kin], e);
            for k in 0..nr {
                let s = j.constraint.row_scale(k);
                set.scale[row + k] = s;
                set.residual[row + k] = e.residual[k] / s;
                let mut conv = e.convective[k];
                for (side, m) in [&*m0, &*m1].into_iter().enumerate() {
                    let dp = [0, 1, 2].map(|i| e.d_position[side][(k, i)]);
                    let dr = [0, 1, 2].map(|i| e.d_rotation[side][(k, i)]);
                    for i in 0..3 {
                        conv += dp[i] * m.kin.acceleration_convective[i]
                            + dr[i] * m.kin.angular_acceleration_convective[i];
                    }
                    if let Some(b) = m.body {
                        let o = self.offsets[b];
                        // column-major 3×n: column c is the contiguous triple 3c..3c+3
                        let jp = m.jac.position.as_slice().chunks_exact(3);
                        let jr = m.jac.rotation.as_slice().chunks_exact(3);
                        for (c, (p, r)) in jp.zip(jr).enumerate() {
                            let x = dp[0] * p[0]
                                + dp[1] * p[1]
                                + dp[2] * p[2]
                                + dr[0] * r[0]
                                + dr[1] * r[1]
                                + dr[2] * r[2];
                            set.jacobian[(row + k, o + c)] += x / s;
                        }
                    }
                }
                set.convective[row + k] = conv / s;
                set.time_derivative[row + k] = e.time_derivative[k] / s;
            }
            row += nr;
        }
    }

    /// Newton's view of the constraints at (t, q, q̇) without forming J̃: the scaled residuals g̃
    /// into `residual` (rows), the generalized constraint forces J̃ᵀλ̃ added to `force` (n), and
    /// J̃ q̇ + ∂g̃/∂t into `jv` (rows; for joint rows only with `joint_rates`, else they are set to 0:
    /// Newton needs them only where joints are solved on velocity level). A joint gives its
    /// rows and the marker forces Σ_r (λ̃_r/s_r) ∂g_r/∂p and torques of its multipliers in one
    /// pass ([`crate::interaction::Constraint::position_forces`], docs/theory.md §16.20), and
    /// each body maps its markers' forces once; velocity-level rows take the gradients and the
    /// marker Jacobians. Same buffers as [`System::constraints_into`]; the convective terms are
    /// not computed.
    #[allow(clippy::too_many_arguments)] // the state, the multipliers and the three outputs
    pub fn constraint_terms(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
        work: &mut ConstraintWork,
        residual: &mut [f64],
        force: &mut [f64],
        jv: &mut [f64],
        joint_rates: bool,
    ) {
        let mut row = 0;
        for (i, b) in self.bodies.iter().enumerate() {
            let nc = b.n_constraints();
            if nc == 0 {
                continue;
            }
            let r = self.range(i);
            let rows = row..row + nc;
            b.constraint_terms(
                &q[r.clone()],
                &v[r.clone()],
                &lambda[rows.clone()],
                &mut work.bodies[i],
                &mut residual[rows.clone()],
                &mut force[r],
                &mut jv[rows],
            );
            row += nc;
        }
        let ConstraintWork {
            joints,
            scales,
            weights,
            marker_loads,
            ..
        } = work;
        for (j, (ms, e)) in self.joints.iter().zip(joints.iter_mut()) {
            let nr = j.constraint.rows();
            let [m0, m1] = ms;
            // the rates need the Jacobians; a pose-only joint's rows need the poses only
            let need = if joint_rates {
                MarkerNeed::Jacobian
            } else if j.constraint.pose_only() {
                MarkerNeed::Pose
            } else {
                MarkerNeed::Kinematics
            };
            self.marker_eval_into(&j.markers[0], q, v, m0, need);
            self.marker_eval_into(&j.markers[1], q, v, m1, need);
            // each row's scale once (one call through the joint's switch)
            scales.clear();
            j.constraint.row_scales(scales);
            let sc = &scales[..nr];
            if !joint_rates {
                // g̃ and the marker forces of λ̃ straight from the joint's rows (no gradient
                // matrices); the body maps its markers' forces itself, once for all joints on
                // it (below), a marker on several joints once
                weights.clear();
                weights.extend(lambda[row..row + nr].iter().zip(sc).map(|(l, s)| l / s));
                let mut mf = [Vector3::zeros(); 4];
                let g = &mut residual[row..row + nr];
                j.constraint
                    .position_forces(t, [&m0.kin, &m1.kin], weights, e, g, &mut mf);
                for ((g, s), jv) in g.iter_mut().zip(sc).zip(&mut jv[row..row + nr]) {
                    *g /= s;
                    *jv = 0.0;
                }
                for (side, m) in [&*m0, &*m1].into_iter().enumerate() {
                    if let (Some(b), MarkerRef::Body { marker, .. }) = (m.body, &j.markers[side]) {
                        let (f, tq) = (mf[2 * side], mf[2 * side + 1]);
                        add_marker_load(&mut marker_loads[b], *marker, f, tq);
                    }
                }
                row += nr;
                continue;
            }
            j.constraint.evaluate_position(t, [&m0.kin, &m1.kin], e);
            let rows = row..row + nr;
            self.joint_rate_terms(
                e,
                [&*m0, &*m1],
                &lambda[rows.clone()],
                sc,
                v,
                force,
                &mut residual[rows.clone()],
                &mut jv[rows],
            );
            row += nr;
        }
        for (b, loads) in marker_loads.iter_mut().enumerate() {
            if loads.is_empty() {
                continue;
            }
            let r = self.range(b);
            self.bodies[b].add_markers_generalized_force(loads, &q[r.clone()], &mut force[r]);
            loads.clear();
        }
    }

    /// One joint's rows on velocity level from its evaluation `e` (gradients and ∂g/∂t) and
    /// its markers' Jacobians: g̃ into `residual`, J̃ q̇ + ∂g̃/∂t into `jv` (the joint's rows),
    /// J̃ᵀλ̃ added to `force` (n) through the marker Jacobians (`sc`: the rows' scales).
    #[allow(clippy::too_many_arguments)] // one joint's evaluation, its rows and the outputs
    fn joint_rate_terms(
        &self,
        e: &ConstraintEval,
        markers: [&MarkerEval; 2],
        lambda: &[f64],
        sc: &[f64],
        v: &[f64],
        force: &mut [f64],
        residual: &mut [f64],
        jv: &mut [f64],
    ) {
        let nr = sc.len();
        let rows = residual.iter_mut().zip(jv.iter_mut()).zip(sc).enumerate();
        for (k, ((g, jv), s)) in rows {
            *g = e.residual[k] / s;
            // velocity-level joint rows are J̃ q̇ + ∂g̃/∂t = 0 (a drive's ∂g/∂t, docs/theory.md §14.4)
            *jv = e.time_derivative[k] / s;
        }
        for (side, m) in markers.into_iter().enumerate() {
            let Some(b) = m.body else {
                continue;
            };
            let o = self.offsets[b];
            // the gradients are rows × 3, column-major
            let (dp, dr) = (&e.d_position[side], &e.d_rotation[side]);
            let stride = dp.nrows();
            let (dp, dr) = (dp.as_slice(), dr.as_slice());
            // marker force and torque of the multipliers, and the marker rates J q̇
            let (mut f, mut tq) = ([0.0; 3], [0.0; 3]);
            for k in 0..nr {
                let c = lambda[k] / sc[k];
                for i in 0..3 {
                    f[i] += c * dp[i * stride + k];
                    tq[i] += c * dr[i * stride + k];
                }
            }
            let jp = m.jac.position.as_slice().chunks_exact(3);
            let jr = m.jac.rotation.as_slice().chunks_exact(3);
            for (c, (p, r)) in jp.zip(jr).enumerate() {
                force[o + c] += p[0] * f[0]
                    + p[1] * f[1]
                    + p[2] * f[2]
                    + r[0] * tq[0]
                    + r[1] * tq[1]
                    + r[2] * tq[2];
            }
            let (mut pv, mut rv) = ([0.0; 3], [0.0; 3]);
            let jp = m.jac.position.as_slice().chunks_exact(3);
            let jr = m.jac.rotation.as_slice().chunks_exact(3);
            for (c, (p, r)) in jp.zip(jr).enumerate() {
                let vc = v[o + c];
                for i in 0..3 {
                    pv[i] += p[i] * vc;
                    rv[i] += r[i] * vc;
                }
            }
            for k in 0..nr {
                let mut s = 0.0;
                for i in 0..3 {
                    s += dp[i * stride + k] * pv[i] + dr[i * stride + k] * rv[i];
                }
                jv[k] += s / sc[k];
            }
        }
    }

    /// Adds the Newton tangent pieces: `stiffness += ∂(−f)/∂q`, `damping += −∂f/∂q̇` (analytic:
    /// elastic, damping and gyroscopic terms of the bodies; loads with their marker Jacobians and
    /// the geometric term of the marker Jacobians).
    pub fn tangent(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let nb = r.len();
            let mut kb = DMatrix::zeros(nb, nb);
            let mut cb = DMatrix::zeros(nb, nb);
            b.tangent(&q[r.clone()], &v[r.clone()], &mut kb, &mut cb);
            let mut ks = stiffness.view_mut((r.start, r.start), (nb, nb));
            ks += &kb;
            let mut cs = damping.view_mut((r.start, r.start), (nb, nb));
            cs += &cb;
        }
        self.load_tangents(
            t,
            q,
            v,
            &mut super::sparse::TangentSink::Dense { stiffness, damping },
        );
    }

    /// Reaction of joint `j` on its marker 1 (global force \[N\] and torque \[N·m\]) for the scaled
    /// multipliers `lambda_scaled` of that joint's rows (body equations M q̈ = f − J̃ᵀ λ̃).
    pub fn reaction(
        &self,
        j: usize,
        t: f64,
        q: &[f64],
        v: &[f64],
        lambda_scaled: &[f64],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let joint = &self.joints[j];
        let nr = joint.constraint.rows();
        let mut e = ConstraintEval::zeros(nr);
        if joint.constraint.pose_only() {
            // the gradients need the markers' poses only: no marker Jacobians, no velocities
            // (the same gradients as `evaluate`'s, Constraint::evaluate_position)
            let pose = |m: &MarkerRef| {
                let mut out = MarkerEval {
                    kin: MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity()),
                    jac: MarkerJacobian::zeros(0),
                    body: None,
                };
                self.marker_eval_into(m, q, v, &mut out, MarkerNeed::Pose);
                out
            };
            let (m0, m1) = (pose(&joint.markers[0]), pose(&joint.markers[1]));
            joint
                .constraint
                .evaluate_position(t, [&m0.kin, &m1.kin], &mut e);
        } else {
            let m0 = self.marker_eval(&joint.markers[0], q, v);
            let m1 = self.marker_eval(&joint.markers[1], q, v);
            joint.constraint.evaluate(t, [&m0.kin, &m1.kin], &mut e);
        }
        // F = −(∂g/∂p₁)ᵀ λ, T = −(∂g/∂θ₁)ᵀ λ on the rows × 3 column-major gradients (no
        // temporaries)
        let (dp, dr) = (e.d_position[1].as_slice(), e.d_rotation[1].as_slice());
        let (mut f, mut tq) = (Vector3::zeros(), Vector3::zeros());
        for (k, l) in lambda_scaled.iter().enumerate().take(nr) {
            let lam = l / joint.constraint.row_scale(k);
            for i in 0..3 {
                f[i] -= dp[i * nr + k] * lam;
                tq[i] -= dr[i * nr + k] * lam;
            }
        }
        (f, tq)
    }

    /// Names Newton unknown `k`: coordinate k of the body that owns it (k < n), or constraint
    /// row k − n (a body's internal constraint or a joint's row), for error messages.
    pub fn describe_unknown(&self, k: usize) -> String {
        if k < self.n {
            let b = self.body_of_coordinate(k);
            return format!(
                "coordinate {} of body '{}' ({})",
                k - self.offsets[b],
                self.bodies[b].name(),
                self.bodies[b].kind()
            );
        }
        let mut row = k - self.n;
        for b in &self.bodies {
            if row < b.n_constraints() {
                return format!("internal constraint {row} of body '{}'", b.name());
            }
            row -= b.n_constraints();
        }
        for j in &self.joints {
            if row < j.constraint.rows() {
                return format!("row {row} of joint '{}'", j.name);
            }
            row -= j.constraint.rows();
        }
        format!("unknown {k}")
    }

    /// First constraint row of joint `j` in the constraint vector.
    pub fn joint_row(&self, j: usize) -> usize {
        self.bodies.iter().map(|b| b.n_constraints()).sum::<usize>()
            + self.joints[..j]
                .iter()
                .map(|x| x.constraint.rows())
                .sum::<usize>()
    }

    /// Energies at (t, q, q̇).
    pub fn energy(&self, t: f64, q: &[f64], v: &[f64]) -> Energy {
        let mut e = Energy::default();
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let be = b.energy(&q[r.clone()], &v[r], &self.gravity);
            e.kinetic += be.kinetic;
            e.elastic += be.elastic;
            e.gravity += be.gravity;
        }
        self.for_each_load_kinematics(self.loads.iter(), q, v, |l, k| {
            e.springs += l.load.potential(t, k);
        });
        e
    }

    /// Total linear \[N·s\] and angular momentum about the origin \[N·m·s\].
    pub fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let mut p = Vector3::zeros();
        let mut h = Vector3::zeros();
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let (pb, hb) = b.momentum(&q[r.clone()], &v[r]);
            p += pb;
            h += hb;
        }
        (p, h)
    }
}

/// Adds the force `f` \[N\] and torque `t` \[N·m\] at `marker` to a body's marker loads (to
/// the marker's entry if it has one).
fn add_marker_load(loads: &mut Vec<MarkerLoad>, marker: usize, f: Vector3<f64>, t: Vector3<f64>) {
    match loads.iter_mut().find(|l| l.marker == marker) {
        Some(l) => {
            l.force += f;
            l.torque += t;
        }
        None => loads.push(MarkerLoad {
            marker,
            force: f,
            torque: t,
        }),
    }
}
