//! A body whose coordinates are triplet displacements q = R − R̄ with a constant mass
//! M ⊗ I₃ and the co-rotated strain energy of the kernel: ACF (triplets = nodes, sparse M̄, K̄)
//! and GCMS (triplets = field coefficients, dense M_G, K_G); with the frame switched off it is
//! small-displacement linear FEM about the initial pose (A ≡ A₀, force −A₀K A₀ᵀ (q − q₀),
//! docs/theory.md §10.1).
//!
//! Newton matrix: c_m M + (c_k + c_d β) A_bd K A_bdᵀ + c_d α M. The frame-derivative terms of
//! the elastic tangent (low rank, O(|strain|) relative to A_bd K A_bdᵀ) and the frame terms of
//! the damping tangent are left out, so Newton converges linearly near a solution — the same
//! solution.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use std::sync::Arc;

use super::markers::{FrameSet, Marker};
use super::ops::{BlockMatrix, ScalarMatrix};
use super::{PolarFrame, TripletModel};
use crate::error::RuntimeError;
use crate::formulation::nonlinear::SvkElements;
use crate::formulation::{
    BodyConstraintEval, BodyEnergy, Formulation, FormulationKind, InitialState, NodeMotion,
    NodeMotionError, RotatedBlock, SparseBody, Storage, Triplets,
};
use crate::formulation::{BodyConstraints, BodyMarkers};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};

/// Co-rotated Rayleigh damping D̄ = α M̄ + β K̄, applied as Pᵀ D̄ P q̇ (docs/theory.md §15.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayleighDamping {
    /// Mass-proportional coefficient α \[1/s\].
    pub alpha: f64,
    /// Stiffness-proportional coefficient β \[s\].
    pub beta: f64,
}

/// A named node set with weights (an interface of the body file).
#[derive(Debug, Clone, PartialEq)]
pub struct InterfaceNodes {
    /// Interface name.
    pub name: String,
    /// Node indices (rows of `/mesh/nodes`).
    pub nodes: Vec<usize>,
    /// Node weights (any positive scale; normalised to Σ = 1 on use).
    pub weights: Vec<f64>,
}

/// How mesh node i's position follows from the triplets: r_i = Σ_b S_ib R_b.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeMap {
    /// Triplet i is node i (ACF, linear FEM).
    Nodes,
    /// r_i = Σ_b S_ib R_b with S (n×s, row-major) the GCMS scalar fields.
    Fields {
        /// Number of nodes n.
        n_nodes: usize,
        /// Number of fields s.
        n_fields: usize,
        /// S row-major.
        rows: Vec<f64>,
    },
}

impl NodeMap {
    /// Non-zero (triplet, coefficient) pairs of node `i`, or None if out of range.
    pub(super) fn row(&self, i: usize, n_triplets: usize) -> Option<Vec<(usize, f64)>> {
        match self {
            NodeMap::Nodes => (i < n_triplets).then(|| vec![(i, 1.0)]),
            NodeMap::Fields {
                n_nodes,
                n_fields,
                rows,
            } => (i < *n_nodes).then(|| {
                rows[i * n_fields..(i + 1) * n_fields]
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(b, v)| (b, *v))
                    .collect()
            }),
        }
    }
}

/// Everything a [`CorotatedBody`] is made of (built by the ACF / GCMS constructors).
pub(crate) struct CorotatedParts {
    pub name: String,
    pub kind: FormulationKind,
    pub storage: Storage,
    pub frame_on: bool,
    pub model: TripletModel,
    pub mass: ScalarMatrix,
    pub stiffness: BlockMatrix,
    pub damping: Option<RayleighDamping>,
    pub total_mass: f64,
    pub node_map: NodeMap,
    pub node_positions: Vec<Vector3<f64>>,
    pub interfaces: Vec<InterfaceNodes>,
    /// The total-Lagrangian SVK elements of `nonlinear` (docs/theory.md §10.2): the elastic
    /// force is theirs instead of Pᵀ K̄ y, the tangent their exact K_T(q); `None` for the
    /// co-rotated kinds.
    pub nonlinear: Option<Arc<SvkElements>>,
}

/// ACF, GCMS or linear-FEM body (see the module documentation); q = R − R̄ (3N).
pub struct CorotatedBody {
    pub(super) p: CorotatedParts,
    pub(super) reference: Vec<f64>,
    pub(super) frames: Vec<FrameSet>,
    pub(super) markers: Vec<Marker>,
    q0: DVector<f64>,
    v0: DVector<f64>,
    length: f64,
    /// Linear FEM (frame off): the initial orientation A₀ about which the body is linearised
    /// (docs/theory.md §10); identity with the frame on (unused there).
    pub(super) pose0: Matrix3<f64>,
    /// Linear FEM: the initial triplets R₀ = A₀ R̄ + τ r₀, the configuration the elastic
    /// displacement u = R − R₀ and the linearised marker rotations are measured from.
    pub(super) origin: Vec<f64>,
}

impl CorotatedBody {
    /// Builds the body at the initial pose: R_b = A₀ R̄_b + τ_b r₀, Ṙ_b = τ_b v₀ + ω₀ × A₀ R̄_b.
    pub(crate) fn assemble(
        parts: CorotatedParts,
        initial: &InitialState,
    ) -> Result<CorotatedBody, RuntimeError> {
        let bad = |what: String| RuntimeError::Body {
            body: parts.name.clone(),
            what,
        };
        let n = parts.model.len();
        if parts.mass.dim() != n || parts.stiffness.dim() != n {
            return Err(bad(format!(
                "mass is {}×{} and stiffness {}×{} blocks for {n} triplets",
                parts.mass.dim(),
                parts.mass.dim(),
                parts.stiffness.dim(),
                parts.stiffness.dim()
            )));
        }
        if !initial.modal.is_empty() {
            return Err(bad(format!(
                "{} initial modal coordinates given; a {} body has none (remove them)",
                initial.modal.len(),
                parts.kind
            )));
        }
        if !(parts.total_mass > 0.0 && parts.total_mass.is_finite()) {
            return Err(bad(format!(
                "total mass {} is not positive",
                parts.total_mass
            )));
        }
        let reference: Vec<f64> = parts
            .model
            .reference
            .iter()
            .flat_map(|r| r.iter().copied())
            .collect();
        let h0 = parts.model.frame_matrix(&reference);
        let frame0 = PolarFrame::of(&h0);
        if !frame0.t_inv.iter().all(|x| x.is_finite())
            || (frame0.rotation - Matrix3::identity()).norm() > 1e-8
        {
            return Err(bad(
                "the reference configuration has no unique best-fit frame (nodes collinear or weights inconsistent); check the mesh".into(),
            ));
        }
        let length = (h0.trace() / parts.total_mass).sqrt().max(1e-6);
        let mut q0 = DVector::zeros(3 * n);
        let mut v0 = DVector::zeros(3 * n);
        for b in 0..n {
            let rb = parts.model.reference[b];
            let tau = parts.model.translation[b];
            let ar = initial.rotation * rb;
            let r = ar + initial.position * tau;
            let rd = initial.velocity * tau + initial.angular_velocity.cross(&ar);
            for i in 0..3 {
                q0[3 * b + i] = r[i] - rb[i];
                v0[3 * b + i] = rd[i];
            }
        }
        let body_weights = parts.model.weights.iter().copied().enumerate().collect();
        let frames = vec![FrameSet::new(body_weights, &reference)];
        let origin = reference
            .iter()
            .zip(q0.iter())
            .map(|(r, u)| r + u)
            .collect();
        let pose0 = if parts.frame_on {
            Matrix3::identity()
        } else {
            initial.rotation
        };
        Ok(CorotatedBody {
            p: parts,
            reference,
            frames,
            markers: Vec::new(),
            q0,
            v0,
            length,
            pose0,
            origin,
        })
    }

    /// The triplet model (reference, weights, translation and centre shares).
    pub fn model(&self) -> &TripletModel {
        &self.p.model
    }

    /// Triplets R = q + R̄ (3N) of the coordinates q.
    pub fn triplets(&self, q: &[f64]) -> Vec<f64> {
        q.iter().zip(&self.reference).map(|(a, b)| a + b).collect()
    }

    /// Strain energy U \[J\] and its gradient ∂U/∂q (3N) at q.
    pub fn elastic(&self, q: &[f64]) -> (f64, Vec<f64>) {
        if let Some(svk) = &self.p.nonlinear {
            let mut g = vec![0.0; q.len()];
            let u = svk.add_forces(q, 1.0, &mut g);
            return (u, g);
        }
        if self.p.frame_on {
            let (u, g, _) = self
                .p
                .model
                .energy_gradient(&self.triplets(q), &self.p.stiffness);
            (u, g)
        } else {
            let u: Vec<f64> = q.iter().zip(self.q0.iter()).map(|(a, b)| a - b).collect();
            let mut g = vec![0.0; q.len()];
            self.linear_stiffness(&u, 1.0, &mut g);
            (0.5 * dot(&u, &g), g)
        }
    }

    /// Linear FEM: `out += scale · K₀ x` with K₀ = A₀ K̄ A₀ᵀ (A₀ on every node's block), the
    /// stiffness of the mesh in its initial orientation (docs/theory.md §10.1).
    fn linear_stiffness(&self, x: &[f64], scale: f64, out: &mut [f64]) {
        let a0 = &self.pose0;
        if *a0 == Matrix3::identity() {
            self.p.stiffness.apply(x, scale, out);
            return;
        }
        let mut body = vec![0.0; x.len()];
        for (xb, bb) in x.chunks_exact(3).zip(body.chunks_exact_mut(3)) {
            let y = a0.transpose() * Vector3::new(xb[0], xb[1], xb[2]);
            bb.copy_from_slice(y.as_slice());
        }
        let mut kb = vec![0.0; x.len()];
        self.p.stiffness.apply(&body, 1.0, &mut kb);
        for (kv, ob) in kb.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
            let y = a0 * Vector3::new(kv[0], kv[1], kv[2]) * scale;
            for i in 0..3 {
                ob[i] += y[i];
            }
        }
    }

    /// Frame rotation A at q (with the frame off: the constant initial orientation A₀ about
    /// which linear FEM is linearised).
    pub fn frame_rotation(&self, q: &[f64]) -> Matrix3<f64> {
        if self.p.frame_on {
            PolarFrame::of(&self.p.model.frame_matrix(&self.triplets(q))).rotation
        } else {
            self.pose0
        }
    }

    fn gravity_into(&self, g: &Vector3<f64>, out: &mut [f64]) {
        for (b, rho) in self.p.model.centre.iter().enumerate() {
            for i in 0..3 {
                out[3 * b + i] += self.p.total_mass * rho * g[i];
            }
        }
    }
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Formulation for CorotatedBody {
    fn name(&self) -> &str {
        &self.p.name
    }
    fn kind(&self) -> FormulationKind {
        self.p.kind
    }
    fn geometric_stiffening(&self) -> Option<String> {
        (self.p.kind == FormulationKind::Nonlinear).then(|| {
            "exact: the Green–Lagrange strain stiffens it under any prestress \
             (docs/theory.md §10.2)"
                .to_string()
        })
    }
    /// acf and linear FEM (nodal positions, sparse); not GCMS, whose triples are field
    /// coefficients of a dense reduced body.
    fn sparse(&self) -> Option<&dyn SparseBody> {
        (self.p.storage == Storage::Sparse).then_some(self as &dyn SparseBody)
    }
    /// M̄ a (M̄ = M_s ⊗ I₃ or M_G ⊗ I₃, constant) without forming it, minus the forces.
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
        self.mass_times(q, a, out);
        for (o, fi) in out.iter_mut().zip(&f) {
            *o -= fi;
        }
    }
    fn n_coordinates(&self) -> usize {
        3 * self.p.model.len()
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        (self.q0.clone(), self.v0.clone())
    }
    /// The body size L = √(tr H̄ / m) (the mass-weighted RMS radius about the centre) \[m\] for
    /// every coordinate.
    fn coordinate_scales(&self) -> DVector<f64> {
        DVector::from_element(self.n_coordinates(), self.length)
    }
    fn mass(&self, _q: &[f64], out: &mut DMatrix<f64>) {
        out.fill(0.0);
        self.p.mass.add_dense3(1.0, out);
    }
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        out.fill(0.0);
        let damping = self.p.damping;
        if let Some(svk) = &self.p.nonlinear {
            // docs/theory.md §10.2: −∂U/∂q of the SVK elements (q = nodal displacements)
            svk.add_forces(q, -1.0, out);
        } else if self.p.frame_on {
            let model = &self.p.model;
            let c = model.corotate(&self.triplets(q));
            let mut z = vec![0.0; q.len()];
            self.p.stiffness.apply(&c.displacement, 1.0, &mut z);
            if let Some(d) = damping {
                let yd = model.rate(&c, v);
                self.p.mass.apply3(&yd, d.alpha, &mut z);
                self.p.stiffness.apply(&yd, d.beta, &mut z);
            }
            model.pullback(&c, &z, -1.0, out);
        } else {
            // linear FEM about the initial pose: −K₀ (q − q₀) − (α M̄ + β K₀) q̇
            let u: Vec<f64> = q.iter().zip(self.q0.iter()).map(|(a, b)| a - b).collect();
            self.linear_stiffness(&u, -1.0, out);
            if let Some(d) = damping {
                self.p.mass.apply3(v, -d.alpha, out);
                self.linear_stiffness(v, -d.beta, out);
            }
        }
        self.gravity_into(gravity, out);
    }
    fn tangent(
        &self,
        q: &[f64],
        _v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        if let Some(svk) = &self.p.nonlinear {
            svk.for_each_assembled_block(q, &mut |a, b, m| {
                let mut v = stiffness.fixed_view_mut::<3, 3>(3 * a, 3 * b);
                v += m;
            });
            return;
        }
        let a = self.frame_rotation(q);
        self.p.stiffness.add_dense_rotated(&a, 1.0, stiffness);
        if let Some(d) = self.p.damping {
            self.p.mass.add_dense3(d.alpha, damping);
            self.p.stiffness.add_dense_rotated(&a, d.beta, damping);
        }
    }
    fn modal_coordinates<'a>(&self, _q: &'a [f64]) -> &'a [f64] {
        &[]
    }
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy {
        let mut mv = vec![0.0; v.len()];
        self.p.mass.apply3(v, 1.0, &mut mv);
        let (elastic, _) = self.elastic(q);
        let rc = self.p.model.centre_of(&self.triplets(q));
        BodyEnergy {
            kinetic: 0.5 * dot(v, &mv),
            elastic,
            gravity: -gravity.dot(&rc) * self.p.total_mass,
        }
    }
    /// −q̇ᵀ f_d with f_d = −Pᵀ D̄ ẏ the co-rotated damping force exactly as [`Formulation::forces`]
    /// applies it (without the frame: q̇ᵀ (α M̄ + β K̄) q̇).
    fn damping_power(&self, q: &[f64], v: &[f64]) -> f64 {
        let Some(d) = self.p.damping else {
            return 0.0;
        };
        let mut f = vec![0.0; q.len()];
        if self.p.frame_on {
            let model = &self.p.model;
            let c = model.corotate(&self.triplets(q));
            let yd = model.rate(&c, v);
            let mut z = vec![0.0; q.len()];
            self.p.mass.apply3(&yd, d.alpha, &mut z);
            self.p.stiffness.apply(&yd, d.beta, &mut z);
            model.pullback(&c, &z, -1.0, &mut f);
        } else {
            self.p.mass.apply3(v, -d.alpha, &mut f);
            self.linear_stiffness(v, -d.beta, &mut f);
        }
        -dot(v, &f)
    }
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let r = self.triplets(q);
        let mut mv = vec![0.0; v.len()];
        self.p.mass.apply3(v, 1.0, &mut mv);
        let linear = self.p.model.centre_of(v) * self.p.total_mass;
        let mut angular = Vector3::zeros();
        for b in 0..self.p.model.len() {
            let rb = Vector3::new(r[3 * b], r[3 * b + 1], r[3 * b + 2]);
            let pb = Vector3::new(mv[3 * b], mv[3 * b + 1], mv[3 * b + 2]);
            angular += rb.cross(&pb);
        }
        (linear, angular)
    }
    /// Node i at rᵢ = Σ_b S_ib R_b (ACF, linear: R_i), velocity Σ_b S_ib Ṙ_b; the elastic
    /// displacement is Aᵀ (rᵢ − r_c) − (x̄ᵢ − x_c) in the mass-weighted best-fit frame (A, r_c)
    /// of the triplets — for `linear` too, although its dynamics use no frame.
    fn node_motion(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<NodeMotion, NodeMotionError> {
        let model = &self.p.model;
        let n_nodes = self.p.node_positions.len();
        let r = self.triplets(q);
        let a = PolarFrame::of(&model.frame_matrix(&r)).rotation;
        let rc = model.centre_of(&r);
        let xc = model.reference_centre;
        let mut out = NodeMotion::with_capacity(nodes.len(), a);
        for &i in nodes {
            let row = self
                .p
                .node_map
                .row(i, model.len())
                .filter(|_| i < n_nodes)
                .ok_or(NodeMotionError::NoSuchNode { node: i, n_nodes })?;
            let (mut pos, mut vel) = (Vector3::zeros(), Vector3::zeros());
            for (b, s) in row {
                pos += Vector3::new(r[3 * b], r[3 * b + 1], r[3 * b + 2]) * s;
                vel += Vector3::new(v[3 * b], v[3 * b + 1], v[3 * b + 2]) * s;
            }
            out.displacement_local
                .push(a.transpose() * (pos - rc) - (self.p.node_positions[i] - xc));
            out.position.push(pos);
            out.velocity.push(vel);
        }
        Ok(out)
    }
    /// As the markers' `displacement_local`: in the best-fit frame (ACF, GCMS), or for `linear`
    /// (frame held at its initial orientation A₀) relative to the translated reference in that
    /// orientation, A₀ᵀ (rᵢ − r_c) − (x̄ᵢ − x_c).
    fn node_local_displacements(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<Vec<Vector3<f64>>, NodeMotionError> {
        let m = self.node_motion(q, v, nodes)?;
        if self.p.frame_on {
            return Ok(m.displacement_local);
        }
        let rc = self.p.model.centre_of(&self.triplets(q));
        let xc = self.p.model.reference_centre;
        let a0t = self.pose0.transpose();
        Ok(m.position
            .iter()
            .zip(nodes)
            .map(|(r, &i)| a0t * (r - rc) - (self.p.node_positions[i] - xc))
            .collect())
    }
    /// The values of [`Formulation::node_local_displacements`], node by node from the
    /// triplets R_b = q_b + reference_b as they are needed (no 3N vector, no allocation once
    /// `out` has room).
    fn node_local_displacements_into(
        &self,
        q: &[f64],
        _v: &[f64],
        nodes: &[usize],
        out: &mut Vec<f64>,
    ) -> Result<(), NodeMotionError> {
        let model = &self.p.model;
        let n_nodes = self.p.node_positions.len();
        let reference = &self.reference;
        let r = |b: usize| {
            Vector3::new(
                q[3 * b] + reference[3 * b],
                q[3 * b + 1] + reference[3 * b + 1],
                q[3 * b + 2] + reference[3 * b + 2],
            )
        };
        let at = if self.p.frame_on {
            PolarFrame::of(&model.frame_matrix_by(r))
                .rotation
                .transpose()
        } else {
            self.pose0.transpose()
        };
        let rc = model.centre_by(r);
        let xc = model.reference_centre;
        out.clear();
        for &i in nodes {
            let row = self
                .p
                .node_map
                .row(i, model.len())
                .filter(|_| i < n_nodes)
                .ok_or(NodeMotionError::NoSuchNode { node: i, n_nodes })?;
            let mut pos = Vector3::zeros();
            for (b, s) in row {
                pos += r(b) * s;
            }
            let u = at * (pos - rc) - (self.p.node_positions[i] - xc);
            out.extend_from_slice(u.as_slice());
        }
        Ok(())
    }
}

impl BodyConstraints for CorotatedBody {
    fn n_constraints(&self) -> usize {
        0
    }
    fn constraints(&self, _q: &[f64], _v: &[f64], _out: &mut BodyConstraintEval) {}
}

impl BodyMarkers for CorotatedBody {
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError> {
        self.add_marker_spec(spec)
    }
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    ) {
        self.marker_kinematics(id, q, v, kin, jac);
    }
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        self.load_tangent(id, q, force, torque, usize::MAX, &mut |b, c, m| {
            let mut v = out.fixed_view_mut::<3, 3>(3 * b, 3 * c);
            v += m;
        });
    }
    fn marker_velocity_tangent(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.velocity_tangent(id, q, v)
    }
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64> {
        self.local_displacement(id, q)
    }
}

impl SparseBody for CorotatedBody {
    fn mass_times(&self, _q: &[f64], a: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        self.p.mass.apply3(a, 1.0, out);
    }

    fn iteration_matrix(
        &self,
        q: &[f64],
        _v: &[f64],
        [c_m, c_d, c_k]: [f64; 3],
        offset: usize,
        out: &mut Triplets,
    ) {
        let (alpha, beta) = self.p.damping.map_or((0.0, 0.0), |d| (d.alpha, d.beta));
        self.p.mass.push3(offset, c_m + c_d * alpha, out);
        if let Some(svk) = &self.p.nonlinear {
            // the exact SVK tangent K_T(q) (material + geometric part, docs/theory.md §10.2)
            svk.for_each_assembled_block(q, &mut |a, b, m| {
                for i in 0..3 {
                    for j in 0..3 {
                        out.push(offset + 3 * a + i, offset + 3 * b + j, c_k * m[(i, j)]);
                    }
                }
            });
            return;
        }
        let a = self.frame_rotation(q);
        self.p
            .stiffness
            .push_rotated(&a, offset, c_k + c_d * beta, out);
    }

    fn marker_load_tangent_triplets(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        offset: usize,
        scale: f64,
        out: &mut Triplets,
    ) {
        let limit = match self.p.storage {
            Storage::Dense => usize::MAX,
            Storage::Sparse => super::markers::DENSE_FRAME_TANGENT_LIMIT,
        };
        self.load_tangent(id, q, force, torque, limit, &mut |b, c, m| {
            for i in 0..3 {
                for j in 0..3 {
                    out.push(offset + 3 * b + i, offset + 3 * c + j, scale * m[(i, j)]);
                }
            }
        });
    }

    /// The whole body is the rotated block (nodal positions turned by the frame as a whole);
    /// none for `nonlinear`, whose tangent K_T(q) is not a rotated constant matrix.
    fn rotated_block(&self) -> Option<&dyn RotatedBlock> {
        match self.p.nonlinear {
            Some(_) => None,
            None => Some(self),
        }
    }
}

/// The block is the whole body: A_bd S₀ A_bdᵀ with S₀ = (c_m + c_d α) M̄ + (c_k + c_d β) K̄
/// (A_bd M̄ A_bdᵀ = M̄), only for the nodal (sparse) bodies.
impl RotatedBlock for CorotatedBody {
    fn first(&self) -> usize {
        0
    }

    fn nodes(&self) -> Option<Vec<Vector3<f64>>> {
        Some(self.p.model.reference.clone())
    }

    fn rotation(&self, q: &[f64], _v: &[f64], _coeffs: [f64; 3]) -> Option<Matrix3<f64>> {
        Some(self.frame_rotation(q))
    }

    fn s0(&self, [c_m, c_d, c_k]: [f64; 3], offset: usize, out: &mut Triplets) {
        let (alpha, beta) = self.p.damping.map_or((0.0, 0.0), |d| (d.alpha, d.beta));
        self.p.mass.push3(offset, c_m + c_d * alpha, out);
        self.p
            .stiffness
            .push_rotated(&Matrix3::identity(), offset, c_k + c_d * beta, out);
    }

    fn outside(&self, _q: &[f64], _v: &[f64], _c: [f64; 3], _offset: usize, _out: &mut Triplets) {}
}
