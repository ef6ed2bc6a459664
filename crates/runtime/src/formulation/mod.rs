//! Formulations of the unified equations of motion (docs/theory.md §2):
//! `M(q) q̈ = f(q, q̇, t) − Jᵀ λ`, with `M = Lᵀ M̄ L` and
//! `f = −Lᵀ M̄ L̇ q̇ − Pᵀ K̄ c̄_f − damping + Lᵀ f_gravity`.
//!
//! A body supplies its generalized mass, its forces without constraints and applied loads, the
//! tangent pieces Newton needs, its own internal constraints (the Euler-parameter norm) and the
//! kinematics of its markers: the core trait [`Formulation`]. What only large bodies offer is a
//! capability ([`capability`]): matrix-free products and triplet matrices ([`SparseBody`]) and a
//! rotated iteration block ([`RotatedBlock`]); a small dense body has none. Which linear solver
//! runs is decided on the integrator's side from these descriptions; bodies do not know it.

mod acf;
#[cfg(test)]
pub(crate) mod acf_tests;
pub mod capability;
mod corotated;
mod ffrf;
mod ffrf_full;
mod fncf;
#[cfg(test)]
mod fncf_tests;
mod frame_marker;
mod gcms;
#[cfg(test)]
mod gcms_tests;
mod inertia;
mod initial;
mod node_motion;
mod nonlinear;
pub mod registry;
mod rigid;
mod shared;
#[cfg(test)]
mod tests;
mod triplets;

use nalgebra::{DMatrix, DVector, Vector3};

use crate::error::RuntimeError;
use crate::marker::{MarkerFrameCache, MarkerJacobian, MarkerKinematics, MarkerSpec};

pub use capability::{BlockCorrection, FloatingFrameCoordinates, RotatedBlock, SparseBody};
pub use flexbody_io::formulation::FormulationKind;
pub use registry::{BodyEntry, BodyInput};

pub use acf::{AcfBody, AcfData};
pub use corotated::{
    BlockMatrix, CorotatedBody, InterfaceNodes, NodeMap, PolarFrame, RayleighDamping, ScalarMatrix,
    StiffnessOperator, TripletModel,
};
pub use ffrf::{
    AccelerationStiffening, CentrifugalStiffening, FfrfBody, FfrfData, InterfaceMarkerData,
    MarkerSource, NodeRows,
};
pub use ffrf_full::{FfrfFullBody, FfrfFullData, FullFrame, FullInterface, FullModel};
pub use fncf::{orthonormal_part, FncfBody};
pub use gcms::{GcmsBody, GcmsBodyData};
pub use inertia::{ModalDamping, ReducedInertia};
pub use initial::InitialState;
pub use node_motion::{NodeMotion, NodeMotionError};
pub use nonlinear::SvkElements;
pub use rigid::{rigid_body, rigid_body_with_source};
pub use triplets::{Storage, Triplets};

/// Energies of one body \[J\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyEnergy {
    /// Kinetic energy ½ q̇ᵀ M q̇.
    pub kinetic: f64,
    /// Elastic strain energy ½ c̄_fᵀ K̄ c̄_f.
    pub elastic: f64,
    /// Potential of gravity −gᵀ (m · r_com).
    pub gravity: f64,
}

/// Internal constraints of a body (e.g. the Euler-parameter normalisation) evaluated at (q, q̇).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyConstraintEval {
    /// Residual (rows), dimensionless.
    pub residual: DVector<f64>,
    /// Jacobian (rows × n_body).
    pub jacobian: DMatrix<f64>,
    /// g̈ − J q̈ (rows).
    pub convective: DVector<f64>,
}

/// One body of the unified EOM: its coordinates, mass, forces, tangent and energy (the core;
/// docs/theory.md §2.1). Coordinates q (n) and velocities q̇ (n) are slices of the system's
/// vectors; matrices are n×n views written in place (`set`) or accumulated (`add`) as each
/// method says. Every body also has its internal constraints ([`BodyConstraints`]) and its
/// markers ([`BodyMarkers`]), separate traits; what only some bodies offer is a capability
/// ([`capability`]).
pub trait Formulation: BodyConstraints + BodyMarkers + Send + Sync {
    /// Name of the body in the scene.
    fn name(&self) -> &str;
    /// Formulation (its name in messages: `kind().name()`).
    fn kind(&self) -> FormulationKind;
    /// Number of coordinates n.
    fn n_coordinates(&self) -> usize;
    /// The geometric stiffening this body applies, in words for the run summary (e.g.
    /// "centrifugal: 6 unit cases ωᵢωⱼ, 8×8 modal"); `None` when it has none.
    fn geometric_stiffening(&self) -> Option<String> {
        None
    }
    /// Matrix-free products and triplet matrices, for a body too large for n×n dense matrices
    /// (thousands of coordinates); the system then never calls [`Formulation::mass`] or
    /// [`Formulation::tangent`] of this body. `None` (the default): a small dense body.
    fn sparse(&self) -> Option<&dyn SparseBody> {
        None
    }
    /// Where a dense body keeps its floating-frame position and Euler parameters, if its mass
    /// matrix has the body-axes form of [`FloatingFrameCoordinates`]. Default: none.
    fn floating_frame(&self) -> Option<FloatingFrameCoordinates> {
        None
    }
    /// Sets `out` (n) to M(q) a − f(q, q̇) (the body's own forces, with `gravity` in m/s²), the
    /// dynamic part of the Newton residual. Default: M(q) a from [`SparseBody::mass_times`] (or
    /// the dense [`Formulation::mass`]) and [`Formulation::forces`].
    fn dynamic_residual(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let mut f = vec![0.0; out.len()];
        self.forces(q, v, gravity, &mut f);
        match self.sparse() {
            Some(s) => s.mass_times(q, a, out),
            None => capability::dense_mass_times(self, q, a, out),
        }
        for (o, fi) in out.iter_mut().zip(&f) {
            *o -= fi;
        }
    }
    /// Initial coordinates and velocities (set at construction from the initial pose).
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>);
    /// Characteristic magnitude of each coordinate for Newton's convergence test
    /// (docs/theory.md §16.3): L \[m\] for positions, with L the radius of gyration about the
    /// centre of mass √(tr I_com / m) for a floating-frame body (the mass-weighted RMS radius
    /// √(tr H̄ / m) for a co-rotated one), 1 for Euler parameters (and other dimensionless frame
    /// coordinates such as FNCF's vectors), L √m \[√kg·m\] for mass-normalised modal
    /// coordinates.
    fn coordinate_scales(&self) -> DVector<f64>;
    /// Sets `out` (n×n) to the generalized mass M(q).
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>);
    /// Sets `out` (n) to f = f_v − elastic − damping + gravity (no loads, no constraints) \[N, …\].
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]);
    /// Sets `mass` to M(q) and `forces` to f (as [`Formulation::mass`] and
    /// [`Formulation::forces`]) in one pass, sharing the configuration-dependent parts.
    fn mass_and_forces(
        &self,
        q: &[f64],
        v: &[f64],
        gravity: &Vector3<f64>,
        mass: &mut DMatrix<f64>,
        forces: &mut [f64],
    ) {
        self.mass(q, mass);
        self.forces(q, v, gravity, forces);
    }
    /// Adds the analytic tangent pieces at (q, q̇): `stiffness += ∂(−f)/∂q` for the terms the
    /// body differentiates analytically, `damping += −∂f/∂q̇` (gyroscopic and damping, exact).
    /// A body may leave out the q-derivatives of its inertial and gravity terms (small at the
    /// steps used; Newton then converges linearly, to the same solution); each implementation
    /// says what it contains, and the conformance test (tests/conformance.rs, `TangentScope`)
    /// checks exactly that against the reference's exact tangent.
    fn tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    );
    /// Modal coordinates ζ \[√kg·m for mass-normalised modes\] (empty for rigid bodies).
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64];
    /// Energies at (q, q̇).
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy;
    /// Power dissipated by the body's structural damping at (q, q̇), −q̇ᵀ f_damping \[W\]
    /// (≥ 0; exactly 0 for an undamped body; docs/theory.md §17). Used by the energy balance
    /// once per accepted step, never by Newton.
    fn damping_power(&self, q: &[f64], v: &[f64]) -> f64;
    /// Linear momentum \[N·s\] and angular momentum about the global origin \[N·m·s\], global.
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>);
    /// Reads once what [`Formulation::node_motion`] needs for the mesh nodes `nodes` (reduced
    /// FFRF and rigid bodies: their undeformed positions and mode rows from the body file).
    /// Default: nothing to prepare (full-order and GCMS bodies know every node).
    fn prepare_node_motion(&mut self, _nodes: &[usize]) -> Result<(), RuntimeError> {
        Ok(())
    }
    /// Motion of the mesh nodes `nodes` (rows of `/mesh/nodes`) at (q, q̇): global positions
    /// \[m\] and velocities \[m/s\], elastic displacement in body axes \[m\] — for full-order and
    /// GCMS bodies, and for reduced FFRF and rigid bodies after
    /// [`Formulation::prepare_node_motion`] of those nodes. Default:
    /// [`NodeMotionError::Unsupported`].
    fn node_motion(
        &self,
        _q: &[f64],
        _v: &[f64],
        _nodes: &[usize],
    ) -> Result<NodeMotion, NodeMotionError> {
        Err(NodeMotionError::Unsupported {
            kind: self.kind().name(),
        })
    }
    /// Elastic displacements of mesh nodes `nodes` in body axes \[m\], in the frame of
    /// [`BodyMarkers::marker_local_displacement`] (so a node output equals `displacement_local`
    /// at that node). Default: the `displacement_local` of [`Formulation::node_motion`].
    fn node_local_displacements(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<Vec<Vector3<f64>>, NodeMotionError> {
        self.node_motion(q, v, nodes).map(|m| m.displacement_local)
    }
    /// [`Formulation::node_local_displacements`] into `out` (cleared first; x y z of each node
    /// in turn) \[m\], the same values. Default: through
    /// [`Formulation::node_local_displacements`]; full-order bodies (ffrf-full, acf, linear)
    /// compute the nodes directly and allocate nothing once `out` has room.
    fn node_local_displacements_into(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
        out: &mut Vec<f64>,
    ) -> Result<(), NodeMotionError> {
        let u = self.node_local_displacements(q, v, nodes)?;
        out.clear();
        out.extend(u.iter().flat_map(|u| [u.x, u.y, u.z]));
        Ok(())
    }
}

/// The body-internal constraints g(q) = 0 of a formulation (the Euler-parameter norm, the
/// Buckens frame rows of `ffrf-full`, the orthonormality of FNCF's vectors): rows the system
/// puts before the joint rows, with multipliers as the joints (docs/theory.md §2.1).
pub trait BodyConstraints {
    /// Number of internal constraint rows.
    fn n_constraints(&self) -> usize;
    /// Internal constraints at (q, q̇) into `out` (rows = [`BodyConstraints::n_constraints`]).
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval);
    /// Puts the coordinates back on the internal position constraints (the Euler parameters on
    /// the unit sphere, radially). Used by the stabilized treatment of the internal constraints
    /// (its position correction is the closed-form GGL multiplier step); default: nothing.
    fn normalize_position(&self, _q: &mut [f64]) {}
    /// Pushes the entries (row, body coordinate, value) of ∂(J q̇)/∂q of the internal rows at
    /// (q, q̇) onto `out` and returns true when the body has them in closed form (the rate term
    /// of the velocity-level rows, docs/theory.md §16.7; units of the rows per unit coordinate
    /// and time). Default: false, and the system takes central differences of the Jacobian.
    fn rate_jacobian(&self, _q: &[f64], _v: &[f64], _out: &mut Vec<(usize, usize, f64)>) -> bool {
        false
    }
    /// Newton's view of the internal rows at (q, q̇) without a Jacobian for the caller: the
    /// residuals g into `residual` (rows), Jᵀλ for the rows' multipliers `lambda` added to
    /// `force` (n) and J q̇ into `jv` (rows). Default: through [`BodyConstraints::constraints`]
    /// into `scratch` (made for this body).
    #[allow(clippy::too_many_arguments)] // the state, the multipliers, a buffer and three outputs
    fn constraint_terms(
        &self,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
        scratch: &mut BodyConstraintEval,
        residual: &mut [f64],
        force: &mut [f64],
        jv: &mut [f64],
    ) {
        self.constraints(q, v, scratch);
        for k in 0..self.n_constraints() {
            residual[k] = scratch.residual[k];
            let (l, mut s) = (lambda[k], 0.0);
            for c in 0..q.len() {
                let jkc = scratch.jacobian[(k, c)];
                force[c] += jkc * l;
                s += jkc * v[c];
            }
            jv[k] = s;
        }
    }
}

/// One line per body that applies geometric stiffening, "<body>: <what and which cases>"
/// (the `geometric stiffening` rows of `simulate`'s summary); empty when none does.
pub fn geometric_stiffening_lines(bodies: &[Box<dyn Formulation>]) -> Vec<String> {
    bodies
        .iter()
        .filter_map(|b| Some(format!("{}: {}", b.name(), b.geometric_stiffening()?)))
        .collect()
}

/// Puts (q, q̇) of one body back onto its internal constraints, for an explicit integrator
/// (RK4): q by [`BodyConstraints::normalize_position`], then q̇ onto the tangent of g(q) = 0 by
/// the minimum-norm correction q̇ ← q̇ − Jᵀ (J Jᵀ)⁻¹ J q̇ of the body's constraint rows
/// (for Euler parameters θ̇ ← θ̇ − θ (θ·θ̇), for FNCF Ȧ ← A skew(AᵀȦ)). Nothing for a body
/// without internal constraints, or if J Jᵀ is singular.
pub fn project_on_internal_constraints<B: BodyConstraints + ?Sized>(
    body: &B,
    q: &mut [f64],
    v: &mut [f64],
) {
    let rows = body.n_constraints();
    if rows == 0 {
        return;
    }
    body.normalize_position(q);
    let n = q.len();
    let mut c = BodyConstraintEval {
        residual: DVector::zeros(rows),
        jacobian: DMatrix::zeros(rows, n),
        convective: DVector::zeros(rows),
    };
    body.constraints(q, v, &mut c);
    let jv = &c.jacobian * DVector::from_column_slice(v);
    let Some(y) = (&c.jacobian * c.jacobian.transpose()).lu().solve(&jv) else {
        return;
    };
    let dv = c.jacobian.transpose() * y;
    for (x, d) in v.iter_mut().zip(dv.iter()) {
        *x -= d;
    }
}

/// A global force \[N\] and torque \[N·m\] at one marker of a body
/// ([`BodyMarkers::add_markers_generalized_force`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerLoad {
    /// Marker index on the body.
    pub marker: usize,
    /// Global force \[N\].
    pub force: Vector3<f64>,
    /// Global torque \[N·m\].
    pub torque: Vector3<f64>,
}

/// The markers of a body: where joints and loads attach (docs/theory.md §14.1). A joint or load
/// sees only [`MarkerKinematics`]; the body supplies them with the Jacobians ∂p/∂q, ∂θ/∂q and
/// the load and velocity tangents the system chains with them.
pub trait BodyMarkers {
    /// Adds a marker; returns its index on this body. Errors name the body and the valid choices.
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError>;
    /// Kinematics and Jacobians of marker `id` at (q, q̇).
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    );
    /// Kinematics of marker `id` at (q, q̇) without its Jacobians (for outputs). The default
    /// evaluates [`BodyMarkers::marker`] into a scratch Jacobian.
    fn marker_kinematics_only(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        let mut jac = MarkerJacobian::zeros(q.len());
        self.marker(id, q, v, kin, &mut jac);
    }
    /// At least the global position \[m\] and velocity \[m/s\] of marker `id` at (q, q̇) into
    /// `kin` (the other fields may be left as they were), for loads that read no more
    /// ([`crate::interaction::Load::reads_translation_only`]). Default:
    /// [`BodyMarkers::marker_kinematics_only`].
    fn marker_translation(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.marker_kinematics_only(id, q, v, kin);
    }
    /// [`BodyMarkers::marker_translation`] sharing this body's frame quantities at (q, q̇) in
    /// `cache` with its other markers and with
    /// [`BodyMarkers::add_marker_generalized_force_shared`] at the same q
    /// (docs/theory.md §16.17); the same numbers. Default: [`BodyMarkers::marker_translation`],
    /// nothing kept.
    fn marker_translation_shared(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        _cache: &mut MarkerFrameCache,
        kin: &mut MarkerKinematics,
    ) {
        self.marker_translation(id, q, v, kin);
    }
    /// The global position \[m\] of marker `id` at (q, q̇) alone (position outputs). Default:
    /// the position of [`BodyMarkers::marker_translation`].
    fn marker_position(&self, id: usize, q: &[f64], v: &[f64]) -> Vector3<f64> {
        let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
        self.marker_translation(id, q, v, &mut kin);
        kin.position
    }
    /// The angular velocity \[rad/s\] (global axes) of marker `id` at (q, q̇) alone (angular
    /// velocity outputs). Default: that of [`BodyMarkers::marker_kinematics_only`].
    fn marker_angular_velocity(&self, id: usize, q: &[f64], v: &[f64]) -> Vector3<f64> {
        let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
        self.marker_kinematics_only(id, q, v, &mut kin);
        kin.angular_velocity
    }
    /// At least the global position \[m\] and rotation of marker `id` at q into `kin` (the
    /// other fields may be left as they were), for constraints that read no more
    /// ([`crate::interaction::Constraint::pose_only`]). Default:
    /// [`BodyMarkers::marker_kinematics_only`] at (q, q̇).
    fn marker_pose(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.marker_kinematics_only(id, q, v, kin);
    }
    /// Adds to `out` (n) the generalized force J_pᵀ F + J_θᵀ T of a global force F \[N\] and
    /// torque T \[N·m\] at marker `id` at q (Newton's constraint forces use it every
    /// iteration). Default: through the marker Jacobians of [`BodyMarkers::marker`].
    fn add_marker_generalized_force(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let n = q.len();
        let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
        let mut jac = MarkerJacobian::zeros(n);
        self.marker(id, q, &vec![0.0; n], &mut kin, &mut jac);
        for (c, o) in out.iter_mut().enumerate().take(n) {
            *o += jac.position.column(c).dot(force) + jac.rotation.column(c).dot(torque);
        }
    }
    /// [`BodyMarkers::add_marker_generalized_force`] with the frame quantities and the marker's
    /// local position kept in `cache` by [`BodyMarkers::marker_translation_shared`] at the same
    /// q (formed anew where `cache` has none); the same numbers. Default:
    /// [`BodyMarkers::add_marker_generalized_force`].
    fn add_marker_generalized_force_shared(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        _cache: &MarkerFrameCache,
        out: &mut [f64],
    ) {
        self.add_marker_generalized_force(id, q, force, torque, out);
    }
    /// Adds to `out` (n) the generalized force Σ_m (J_p,mᵀ F_m + J_θ,mᵀ T_m) of global forces
    /// F_m \[N\] and torques T_m \[N·m\] at several markers m of this body at q (Newton's
    /// constraint forces: one call per body and residual, all joints' markers on it at once).
    /// Default: [`BodyMarkers::add_marker_generalized_force`] per entry.
    fn add_markers_generalized_force(&self, loads: &[MarkerLoad], q: &[f64], out: &mut [f64]) {
        for l in loads {
            self.add_marker_generalized_force(l.marker, q, &l.force, &l.torque, out);
        }
    }
    /// Adds to `out` (n×n) the derivative ∂(J_pᵀ F + J_θᵀ T)/∂q of the generalized load of a
    /// fixed global force F \[N\] and torque T \[N·m\] at marker `id` (tangent to |θ| = 1).
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    );
    /// ∂ṗ/∂q and ∂ω/∂q of marker `id` at fixed q̇ (3 × n each, tangent to |θ| = 1): how the
    /// marker's velocity and angular velocity change with the configuration. Needed for the
    /// stiffness of velocity-dependent loads (dampers). Default: zero (no dependence).
    fn marker_velocity_tangent(
        &self,
        _id: usize,
        q: &[f64],
        _v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        (DMatrix::zeros(3, q.len()), DMatrix::zeros(3, q.len()))
    }
    /// Displacement of marker `id` in body axes relative to its undeformed place \[m\].
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64>;
}
