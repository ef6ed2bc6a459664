//! Unreduced nodal-based FFRF body `ffrf-full` (docs/theory.md §5): q = [r0 (3), θ (4 Euler
//! parameters), qf (3n, nodal deformation in body axes)], sparse throughout (O(nnz) per
//! residual and per Newton matrix; M̄ = M_s ⊗ I₃ is never expanded).
//!
//! The definitions are those of the reduced body ([`super::FfrfBody`]) with Ψζ replaced by
//! qf, so that the reduced body with all free-free modes is this body restricted to
//! qf = Ψζ: the same frame origin, Euler-parameter conventions, markers and exact gravity.
//!
//! Internal constraints (7 rows): the Euler-parameter norm |θ|² − 1 (as the reduced body)
//! and the six Buckens reference conditions [Φtᵀ M̄ qf ; x̄~ᵀ M̄ qf] = 0, scaled by 1/(m L)
//! and 1/(m L²) ([`frame`]). [`BodyConstraints::normalize_position`] puts θ back on the unit
//! sphere and qf on the Buckens conditions (M̄-orthogonal projection; the closed-form
//! position correction of these rows).
//!
//! Newton matrix: c_m M(q) + c_d C + c_k K with the exact mass and the exact gyroscopic and
//! damping matrix C = −∂f/∂q̇; K = K̄ on the qf block only — the q-derivatives of the inertial
//! terms (M q̈, f_v) and of gravity are left out, as in the reduced body.

mod faces;
mod frame;
mod geometric;
mod gyroscopic;
mod markers;
mod nodal;
mod sparse;

#[cfg(test)]
#[path = "ffrf_full_tests.rs"]
mod tests;

use flexbody_io::body::Csr;
use nalgebra::{DMatrix, DVector, Matrix3x4, Vector3, Vector4};
use std::borrow::Cow;
use std::sync::Arc;

pub use geometric::NodalStiffening;
pub use markers::FullInterface;

use super::{
    BodyConstraintEval, BodyEnergy, Formulation, FormulationKind, InitialState, ModalDamping,
    NodeMotion, NodeMotionError, RotatedBlock, SparseBody, Triplets,
};
use crate::error::RuntimeError;
use crate::formulation::frame_marker::FloatingMarker;
use crate::formulation::{BodyConstraints, BodyMarkers};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{ep_from_rotation, ep_g_local, ep_rotation};
use faces::{FaceMap, RigidFace};
use frame::{BuckensFrame, FrameRows};
use gyroscopic::{GyroscopicCorrection, NodalGyroscopic};
use markers::MarkerGeom;
use nodal::NodalInertia;
use sparse::SparseMatrix;

/// Everything an unreduced FFRF body needs besides its markers.
#[derive(Debug, Clone)]
pub struct FfrfFullData {
    /// Undeformed node positions relative to the frame origin \[m\] (n).
    pub nodes: Vec<Vector3<f64>>,
    /// Scalar mass matrix M_s \[kg\] (n×n, symmetric).
    pub mass_scalar: Csr,
    /// Stiffness K̄ \[N/m\] (3n×3n, interleaved DOFs, symmetric).
    pub stiffness: Csr,
    /// Damping of qf: [`ModalDamping::None`] or Rayleigh D̄ = α M̄ + β K̄ (modal ratios need
    /// eigenmodes and are rejected).
    pub damping: ModalDamping,
    /// Interfaces available as markers.
    pub interfaces: Vec<FullInterface>,
    /// Which body frame, and whether RBE2 interfaces are rigid (docs/theory.md §5.5).
    pub model: FullModel,
}

/// The body frame of a full-order body (docs/theory.md §4, §5.5).
#[derive(Debug, Clone, PartialEq)]
pub enum FullFrame {
    /// Buckens (mean-axis) conditions, six rows (docs/theory.md §4.1).
    Buckens,
    /// Attached to the named interface (docs/theory.md §4.2): a rigid face's nodes are clamped, an averaged
    /// face's weighted mean translation and rotation are zero (six rows).
    Interface(String),
    /// The nodes of a node set clamped (the frame of a clamped-eigenmode basis).
    Clamped {
        /// Node set name.
        name: String,
        /// Its nodes.
        nodes: Vec<usize>,
    },
}

/// The mechanical model of a full-order body beyond M̄ and K̄.
#[derive(Debug, Clone, PartialEq)]
pub struct FullModel {
    /// The body frame.
    pub frame: FullFrame,
    /// True: the nodes of every RBE2 interface follow its rigid motion (docs/theory.md §5.5); false: every
    /// interface is an averaging marker only.
    pub rigid_rbe2: bool,
}

impl FullModel {
    /// Buckens frame, interfaces as averaging markers (the model of a free-free basis).
    pub fn buckens() -> FullModel {
        FullModel {
            frame: FullFrame::Buckens,
            rigid_rbe2: false,
        }
    }

    /// In words, e.g. `frame attached to interface 'left'; RBE2 faces rigid`.
    pub fn describe(&self) -> String {
        let frame = match &self.frame {
            FullFrame::Buckens => "Buckens frame".to_string(),
            FullFrame::Interface(n) => format!("frame attached to interface '{n}'"),
            FullFrame::Clamped { name, .. } => format!("frame clamped at node set '{name}'"),
        };
        let faces = if self.rigid_rbe2 {
            "RBE2 faces rigid"
        } else {
            "interfaces averaged (no rigid faces)"
        };
        format!("{frame}; {faces}")
    }
}

/// An unreduced nodal-based FFRF body (kind `ffrf-full`).
pub struct FfrfFullBody {
    name: String,
    inertia: NodalInertia,
    stiffness: SparseMatrix,
    rayleigh: [f64; 2],
    buckens: BuckensFrame,
    faces: FaceMap,
    frame: Option<FrameRows>,
    mass_block: Option<SparseMatrix>,
    /// The nodal gyroscopic product (docs/theory.md §5.6), shared with the corrections handed
    /// to the linear solver.
    gyroscopic: Arc<NodalGyroscopic>,
    model: FullModel,
    interfaces: Vec<FullInterface>,
    markers: Vec<MarkerGeom>,
    q0: DVector<f64>,
    v0: DVector<f64>,
    length_scale: f64,
    /// Geometric stiffening by the inertial loads (docs/theory.md §5.7), off unless set.
    stiffening: Option<NodalStiffening>,
}

/// Relative asymmetry above which M_s or K̄ is rejected.
const SYMMETRY_TOL: f64 = 1e-9;

impl FfrfFullBody {
    /// A body named `name` from its data and initial pose; `initial.modal`, if given, is the
    /// initial qf (3n, body frame, m), projected onto the Buckens conditions.
    pub fn new(
        name: &str,
        data: FfrfFullData,
        initial: &InitialState,
    ) -> Result<FfrfFullBody, RuntimeError> {
        let bad = |what: String| RuntimeError::Body {
            body: name.to_string(),
            what,
        };
        let n = data.nodes.len();
        if n < 3 {
            return Err(bad(format!("{n} nodes; a flexible body needs at least 3")));
        }
        let mass_s =
            SparseMatrix::from_csr(data.mass_scalar, n, "the scalar mass M_s").map_err(&bad)?;
        let stiffness =
            SparseMatrix::from_csr(data.stiffness, 3 * n, "the stiffness K̄").map_err(&bad)?;
        for (m, what) in [(&mass_s, "M_s"), (&stiffness, "K̄")] {
            let asym = m.asymmetry();
            if asym > SYMMETRY_TOL {
                return Err(bad(format!(
                    "{what} is not symmetric (relative asymmetry {asym:.1e})"
                )));
            }
        }
        let row_sums = mass_s.row_sums();
        let mass: f64 = row_sums.iter().sum();
        if !(mass > 0.0 && mass.is_finite()) {
            return Err(bad(format!("mass {mass} is not positive")));
        }
        let xbar: Vec<f64> = data.nodes.iter().flat_map(|x| [x[0], x[1], x[2]]).collect();
        if let Some(x) = xbar.iter().find(|x| !x.is_finite()) {
            return Err(bad(format!("a node coordinate is not finite ({x})")));
        }
        let inertia = NodalInertia {
            mass_s,
            row_sums,
            mass,
            xbar,
        };
        let rayleigh = match &data.damping {
            ModalDamping::None => [0.0, 0.0],
            ModalDamping::Rayleigh { alpha, beta } => {
                if !(alpha.is_finite() && beta.is_finite() && *alpha >= 0.0 && *beta >= 0.0) {
                    return Err(bad(format!(
                        "Rayleigh damping [{alpha}, {beta}] must be finite and ≥ 0"
                    )));
                }
                [*alpha, *beta]
            }
            ModalDamping::Ratios(_) => {
                return Err(bad(
                    "modal damping ratios need eigenmodes; an ffrf-full body takes `damping = { rayleigh = [α, β] }`".into(),
                ))
            }
        };
        let (first, theta_o) = inertia.undeformed();
        let chi = first / mass;
        let theta_com = theta_o
            - (nalgebra::Matrix3::identity() * chi.dot(&chi) - chi * chi.transpose()) * mass;
        let length_scale = (theta_com.trace() / mass).sqrt().max(1e-6);
        let buckens = BuckensFrame::new(&inertia, length_scale).ok_or_else(|| {
            bad("the nodes lie on a line: the six rigid modes are dependent, no body frame".into())
        })?;
        let (faces, frame) = faces_and_frame(
            &data.interfaces,
            &data.model,
            &inertia.xbar,
            &buckens,
            length_scale,
        )
        .map_err(&bad)?;
        let stiffness = if faces.is_identity() {
            stiffness
        } else {
            faces.reduce_matrix(stiffness.entries())
        };
        let mass_block = (!faces.is_identity()).then(|| {
            faces.reduce_matrix(
                inertia
                    .mass_s
                    .entries()
                    .flat_map(|(i, j, v)| (0..3).map(move |c| (3 * i + c, 3 * j + c, v))),
            )
        });
        let nr = faces.n_reduced();
        if !initial.modal.is_empty() && (!faces.is_identity() || initial.modal.len() != 3 * n) {
            return Err(bad(format!(
                "{} initial coordinates given; an ffrf-full body takes none or, with the Buckens frame and no rigid faces, its 3n = {} nodal displacements ({})",
                initial.modal.len(),
                3 * n,
                data.model.describe()
            )));
        }
        let theta = ep_from_rotation(&initial.rotation);
        let a = ep_rotation(&theta);
        let wb = a.transpose() * initial.angular_velocity;
        let theta_dot = ep_g_local(&theta).transpose() * wb * 0.25;
        let mut q0 = DVector::zeros(7 + nr);
        let mut v0 = DVector::zeros(7 + nr);
        q0.rows_mut(0, 3).copy_from(&initial.position);
        q0.rows_mut(3, 4).copy_from(&theta);
        if !initial.modal.is_empty() {
            q0.rows_mut(7, nr).copy_from_slice(&initial.modal);
            if let Some(f) = &frame {
                f.project(&mut q0.as_mut_slice()[7..]);
            }
        }
        v0.rows_mut(0, 3).copy_from(&initial.velocity);
        v0.rows_mut(3, 4).copy_from(&theta_dot);
        let gyroscopic = Arc::new(NodalGyroscopic::new(
            inertia.mass_s.clone(),
            faces.clone(),
            n,
        ));
        Ok(FfrfFullBody {
            name: name.to_string(),
            inertia,
            stiffness,
            rayleigh,
            buckens,
            faces,
            frame,
            mass_block,
            gyroscopic,
            model: data.model,
            interfaces: data.interfaces,
            markers: Vec::new(),
            q0,
            v0,
            length_scale,
            stiffening: None,
        })
    }

    /// Switches on the geometric stiffening by the inertial loads (docs/theory.md §5.7) from
    /// the body file's `/geometric_stiffness_nodal` `data`: the centrifugal cases, and with
    /// `accelerations` (`geometric_stiffness = "all"`) also the angular- and
    /// translational-acceleration cases with gravity. An error text if the part does not fit
    /// the body.
    pub fn set_geometric_stiffness(
        &mut self,
        data: &flexbody_io::body::NodalGeometricStiffness,
        accelerations: bool,
    ) -> Result<(), String> {
        self.stiffening = Some(NodalStiffening::new(
            data,
            &self.faces,
            self.n_nodes(),
            accelerations,
        )?);
        Ok(())
    }

    /// The geometric stiffening, if switched on.
    pub fn geometric_stiffness(&self) -> Option<&NodalStiffening> {
        self.stiffening.as_ref()
    }

    /// Number of nodes n.
    pub fn n_nodes(&self) -> usize {
        self.inertia.n_nodes()
    }

    /// Total mass m \[kg\].
    pub fn mass_total(&self) -> f64 {
        self.inertia.mass
    }

    /// Characteristic length L \[m\] (radius of gyration about the centre of mass) used to
    /// scale the Buckens rows and the coordinates.
    pub fn length_scale(&self) -> f64 {
        self.length_scale
    }

    /// The frame and interface model of this body.
    pub fn model(&self) -> &FullModel {
        &self.model
    }

    /// Number of nodal coordinates q_r after the rigid and clamped faces are eliminated (3n
    /// without them).
    pub fn n_nodal_coordinates(&self) -> usize {
        self.faces.n_reduced()
    }

    /// The nodal deformation qf = P q_r (3n, body axes \[m\]) of the body coordinates q.
    pub fn nodal_deformation(&self, q: &[f64]) -> Vec<f64> {
        self.full_coords(q)[7..].to_vec()
    }

    /// The scaled Buckens residuals (6, dimensionless) at qf (3n).
    pub fn buckens_residual(&self, qf: &[f64]) -> [f64; 6] {
        let g = self.buckens.residual(qf);
        [g[0], g[1], g[2], g[3], g[4], g[5]]
    }

    /// [r0, θ, P q_r] for body coordinates (or rates) x = [r0, θ, q_r].
    fn full_coords<'a>(&self, x: &'a [f64]) -> Cow<'a, [f64]> {
        if self.faces.is_identity() {
            return Cow::Borrowed(x);
        }
        let mut out = vec![0.0; 7 + 3 * self.n_nodes()];
        out[..7].copy_from_slice(&x[..7]);
        self.faces.expand(&x[7..], &mut out[7..]);
        Cow::Owned(out)
    }

    /// out = [f[..7], Pᵀ f[7..]] for a generalized force f on [r0, θ, qf].
    fn contract_into(&self, f: &[f64], out: &mut [f64]) {
        out[..7].copy_from_slice(&f[..7]);
        self.faces.contract(&f[7..], &mut out[7..]);
    }

    /// The inertial part f_v + gravity on the body coordinates.
    fn inertial_forces(&self, q: &[f64], v: &[f64], g: &Vector3<f64>, out: &mut [f64]) {
        let (qx, vx) = (self.full_coords(q), self.full_coords(v));
        let pose = self.inertia.pose(&qx);
        if self.faces.is_identity() {
            self.inertia.quadratic_velocity(&pose, &vx, out);
            self.inertia.add_gravity(&pose, g, out);
        } else {
            let mut f = vec![0.0; qx.len()];
            self.inertia.quadratic_velocity(&pose, &vx, &mut f);
            self.inertia.add_gravity(&pose, g, &mut f);
            self.contract_into(&f, out);
        }
    }

    /// out = M̄_r x on the nodal block (M_s ⊗ I₃ without faces, Pᵀ M̄ P with them).
    fn nodal_mass_times(&self, x: &[f64], out: &mut [f64]) {
        match &self.mass_block {
            Some(m) => m.times(x, out),
            None => self.inertia.mass_s.times_field(x, out),
        }
    }

    fn forces_with(&self, q: &[f64], v: &[f64], g: &Vector3<f64>, out: &mut [f64]) {
        self.inertial_forces(q, v, g, out);
        let nf = self.faces.n_reduced();
        let mut tmp = vec![0.0; nf];
        self.stiffness.times(&q[7..], &mut tmp);
        let [alpha, beta] = self.rayleigh;
        if beta != 0.0 {
            let mut kv = vec![0.0; nf];
            self.stiffness.times(&v[7..], &mut kv);
            for (t, x) in tmp.iter_mut().zip(&kv) {
                *t += beta * x;
            }
        }
        if alpha != 0.0 {
            let mut mv = vec![0.0; nf];
            self.nodal_mass_times(&v[7..], &mut mv);
            for (t, x) in tmp.iter_mut().zip(&mv) {
                *t += alpha * x;
            }
        }
        for (o, t) in out[7..].iter_mut().zip(&tmp) {
            *o -= t;
        }
        if let Some(s) = &self.stiffening {
            s.add_forces(q, v, g, &mut out[7..]);
        }
    }

    /// Appends c_m M(q) + c_d C_gyro (the inertial part of the Newton matrix) at `offset`.
    fn push_inertia(
        &self,
        q: &[f64],
        v: &[f64],
        [c_m, c_d]: [f64; 2],
        offset: usize,
        out: &mut Triplets,
    ) {
        let (qx, vx) = (self.full_coords(q), self.full_coords(v));
        let pose = self.inertia.pose(&qx);
        let mo = self.inertia.moments(&pose);
        let mut full = Triplets::new();
        let (target, o) = if self.faces.is_identity() {
            (&mut *out, offset)
        } else {
            (&mut full, 0)
        };
        if c_m != 0.0 {
            self.inertia.push_mass(&pose, &mo, c_m, o, target);
        }
        if c_d != 0.0 {
            self.inertia
                .push_gyroscopic(&pose, &mo, &vx, c_d, o, target);
        }
        if !self.faces.is_identity() {
            self.faces.push_transformed(&full, offset, out);
        }
        if let (Some(g), true) = (&self.stiffening, c_m != 0.0) {
            // the acceleration cases' block N of the mass (docs/theory.md §5.7, §6.6)
            g.push_mass(q, c_m, offset, out);
        }
    }

    /// Appends c_d C + c_k K of the geometric stiffening (docs/theory.md §5.7), if on.
    fn push_stiffening(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 2],
        offset: usize,
        out: &mut Triplets,
    ) {
        if let Some(g) = &self.stiffening {
            g.push_tangent(q, v, coeffs, offset, out);
        }
    }

    /// out = M(q) a without the acceleration stiffening's block N (the kinetic part).
    fn inertia_times(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let (qx, ax) = (self.full_coords(q), self.full_coords(a));
        let pose = self.inertia.pose(&qx);
        if self.faces.is_identity() {
            self.inertia.mass_times(&pose, &ax, out);
        } else {
            let mut f = vec![0.0; qx.len()];
            self.inertia.mass_times(&pose, &ax, &mut f);
            self.contract_into(&f, out);
        }
    }

    fn marker_error(&self, what: String) -> RuntimeError {
        RuntimeError::Marker {
            body: self.name.clone(),
            what,
        }
    }

    /// Appends c_d (α M̄ + β K̄) + c_k K̄ on the qf block.
    fn push_elastic(&self, c_d: f64, c_k: f64, offset: usize, out: &mut Triplets) {
        let o = offset + 7;
        let [alpha, beta] = self.rayleigh;
        let ks = c_k + c_d * beta;
        if ks != 0.0 {
            for (i, j, v) in self.stiffness.entries() {
                out.push(o + i, o + j, ks * v);
            }
        }
        if alpha * c_d != 0.0 {
            self.push_nodal_mass(alpha * c_d, offset, out);
        }
    }

    /// Appends `scale` M̄_r on the nodal block.
    fn push_nodal_mass(&self, scale: f64, offset: usize, out: &mut Triplets) {
        let o = offset + 7;
        match &self.mass_block {
            Some(m) => {
                for (i, j, v) in m.entries() {
                    out.push(o + i, o + j, scale * v);
                }
            }
            None => {
                for (i, j, v) in self.inertia.mass_s.entries() {
                    for c in 0..3 {
                        out.push(o + 3 * i + c, o + 3 * j + c, scale * v);
                    }
                }
            }
        }
    }
}

/// The face map (rigid RBE2 faces, clamped frame nodes) and the frame rows of `data.model`
/// (docs/theory.md §5.2, §5.5) for `model`; `None` rows when the frame is fixed by clamped nodes.
fn faces_and_frame(
    interfaces: &[FullInterface],
    model: &FullModel,
    xbar: &[f64],
    buckens: &BuckensFrame,
    length: f64,
) -> Result<(FaceMap, Option<FrameRows>), String> {
    let find = |name: &str| {
        interfaces.iter().find(|f| f.name == name).ok_or_else(|| {
            let names: Vec<&str> = interfaces.iter().map(|f| f.name.as_str()).collect();
            format!(
                "frame = \"interface:{name}\": the body has no interface '{name}'{} (interfaces: \
                 {})",
                flexbody_io::spelling::did_you_mean(name, &names),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            )
        })
    };
    let frame_face = match &model.frame {
        FullFrame::Interface(name) => Some(find(name)?),
        _ => None,
    };
    let clamps_frame_face = frame_face.is_some_and(|f| f.rigid && model.rigid_rbe2);
    let mut clamped: Vec<usize> = match &model.frame {
        FullFrame::Clamped { nodes, .. } => nodes.clone(),
        _ => Vec::new(),
    };
    if clamps_frame_face {
        clamped.extend(frame_face.map(|f| f.nodes.clone()).unwrap_or_default());
    }
    let rigid: Vec<RigidFace> = interfaces
        .iter()
        .filter(|f| model.rigid_rbe2 && f.rigid)
        .filter(|f| !(clamps_frame_face && frame_face.is_some_and(|g| g.name == f.name)))
        .map(|f| RigidFace {
            name: f.name.clone(),
            nodes: f.nodes.clone(),
            point: f.point,
        })
        .collect();
    let faces = FaceMap::new(xbar, &rigid, &clamped)?;
    if !clamped.is_empty() {
        return Ok((faces, None));
    }
    let full_rows = match frame_face {
        Some(f) => MarkerGeom::interface(f, xbar)?.rows(xbar.len(), 1.0 / length),
        None => buckens.rows(),
    };
    let rows = full_rows
        .iter()
        .map(|r| {
            let mut out = vec![0.0; faces.n_reduced()];
            faces.contract(r, &mut out);
            out
        })
        .collect();
    let rigid_modes = faces
        .rigid_modes(xbar)
        .ok_or("internal: a clamped body has frame rows")?;
    let frame = FrameRows::new(rows, rigid_modes).ok_or_else(|| {
        format!(
            "the frame rows ({}) do not fix the rigid motion of the body",
            model.describe()
        )
    })?;
    Ok((faces, Some(frame)))
}

/// Largest ratio c_d·2|ω| / c_m at which the nodal gyroscopic block is left out of the
/// factorised Newton matrix (so that its symmetric part is factorised once per step size by
/// Cholesky instead of an LU per refresh).
const GYROSCOPIC_LEFT_OUT: f64 = 0.01;

/// The same ratio for a frame fixed by clamped nodes (a rigid frame face, a clamped set): none
/// is left out (docs/theory.md §18.10). Such a body's Newton matrix is nearly singular in the
/// direction "frame rotation δ, every free node rotated back by −δ": only the clamped nodes
/// (near the axis) and β'h² K̄ of the first element layer resist it, so the left-out block is
/// amplified by the inverse of that small eigenvalue. Measured on the soft hinged hex8 beam of
/// `crates/runtime/tests/study_beam.rs` (E = 0.2 GPa, frame at `left`, 200 steps): with the
/// block left out, modified Newton stalled from t ≈ 0.02 s on (ω ≈ 0.3 rad/s) and 27 steps were
/// rejected (1451 iterations); kept, none (1104 iterations, 3.0 → 2.1 s wall time).
const GYROSCOPIC_LEFT_OUT_CLAMPED: f64 = 0.0;

/// Largest ratio c_d·2|ω| / c_m at which a nodal gyroscopic block that is not left out is
/// solved by iterating with the factor of the constant S₀ (docs/theory.md §16.12): each
/// iteration contracts the error by at least this ratio, so ≤ 16 iterations reach round-off.
/// Faster spin factorises the whole nodal block by LU.
///
/// Off (negative, so no ratio qualifies): on the bundled pendulum's clamped-frame reference the
/// iteration took 246.5 s CPU against the LU path's 229.4 s, with identical Newton iterations and
/// results to 3e-14 of the tip's range, because each kept-LU solve becomes 3–7 solves with S₀'s
/// factor. The path stays tested (integrator/linear/corrected.rs) for the next step described in
/// docs/runtime.md (one S₀ solve per Newton iteration with only the frame-rotation coupling kept
/// exactly); set 0.1 here to use it.
const GYROSCOPIC_CORRECTED: f64 = -1.0;

impl FfrfFullBody {
    /// [`GYROSCOPIC_LEFT_OUT`] for a frame with rows (Buckens, averaged interface),
    /// [`GYROSCOPIC_LEFT_OUT_CLAMPED`] for a frame fixed by clamped nodes.
    fn gyroscopic_left_out(&self) -> f64 {
        if self.frame.is_some() {
            GYROSCOPIC_LEFT_OUT
        } else {
            GYROSCOPIC_LEFT_OUT_CLAMPED
        }
    }

    /// True if the nodal gyroscopic block at `ratio` (c_d·2|w| / c_m) is solved by iterating
    /// with S₀ (docs/theory.md §16.12): for a frame fixed by clamped nodes up to
    /// [`GYROSCOPIC_CORRECTED`]. A frame with rows keeps its earlier rule (left out up to
    /// [`GYROSCOPIC_LEFT_OUT`], LU above), whose runs the spin cases of the stability suite
    /// measured.
    fn corrects(&self, ratio: f64) -> bool {
        self.frame.is_none() && ratio <= GYROSCOPIC_CORRECTED
    }

    /// The body-frame angular velocity w = G_b θ̇ \[rad/s\] and the ratio c_d·2|w| / c_m of the
    /// nodal gyroscopic block to the mass block of the Newton matrix.
    fn gyroscopic_ratio(
        &self,
        q: &[f64],
        v: &[f64],
        [c_m, c_d, _]: [f64; 3],
    ) -> (Vector3<f64>, f64) {
        let gb = ep_g_local(&Vector4::new(q[3], q[4], q[5], q[6]));
        let w = gb * Vector4::new(v[3], v[4], v[5], v[6]);
        let gyroscopic = (c_d * 2.0 * w.norm()).abs();
        let ratio = if gyroscopic == 0.0 {
            0.0
        } else {
            gyroscopic / c_m.abs()
        };
        (w, ratio)
    }
}

impl Formulation for FfrfFullBody {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> FormulationKind {
        FormulationKind::FfrfFull
    }
    fn geometric_stiffening(&self) -> Option<String> {
        // the full-order unit cases H_c ⊗ I₃ of /geometric_stiffness_nodal: docs/theory.md §5.7
        let s = self.stiffening.as_ref()?;
        let order = format!(
            "full-order ({} nodes, sparse H_c ⊗ I₃; docs/theory.md §5.7)",
            self.n_nodes()
        );
        Some(match s.has_accelerations() {
            false => format!("centrifugal: 6 unit cases ωᵢωⱼ, {order}"),
            true => format!(
                "centrifugal (6 cases ωᵢωⱼ), angular and translational acceleration with \
                 gravity: 6 unit cases, {order}"
            ),
        })
    }
    fn sparse(&self) -> Option<&dyn SparseBody> {
        Some(self)
    }
    fn n_coordinates(&self) -> usize {
        7 + self.faces.n_reduced()
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        (self.q0.clone(), self.v0.clone())
    }
    fn coordinate_scales(&self) -> DVector<f64> {
        let l = self.length_scale;
        DVector::from_fn(self.n_coordinates(), |i, _| match i {
            3..=6 => 1.0,
            _ => l,
        })
    }
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        let mut t = Triplets::new();
        let zero = vec![0.0; q.len()];
        self.push_inertia(q, &zero, [1.0, 0.0], 0, &mut t);
        out.fill(0.0);
        for ((&i, &j), &v) in t.rows.iter().zip(&t.cols).zip(&t.vals) {
            out[(i, j)] += v;
        }
    }
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        self.forces_with(q, v, gravity, out);
    }
    fn tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        let mut c = Triplets::new();
        self.push_inertia(q, v, [0.0, 1.0], 0, &mut c);
        self.push_elastic(1.0, 0.0, 0, &mut c);
        let mut k = Triplets::new();
        self.push_elastic(0.0, 1.0, 0, &mut k);
        self.push_stiffening(q, v, [1.0, 0.0], 0, &mut c);
        self.push_stiffening(q, v, [0.0, 1.0], 0, &mut k);
        for (t, m) in [(&c, &mut *damping), (&k, &mut *stiffness)] {
            for ((&i, &j), &x) in t.rows.iter().zip(&t.cols).zip(&t.vals) {
                m[(i, j)] += x;
            }
        }
    }
    /// The nodal coordinates q_r (body axes, m): the nodal deformation qf (3n) without rigid
    /// or clamped faces; with them the free nodes' deformation followed by the six master
    /// coordinates (t, θ) of each rigid face (docs/theory.md §5.5).
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[7..]
    }
    /// q̇_fᵀ (α M̄ + β K̄) q̇_f: the Rayleigh damping acts on the nodal deformation rates.
    fn damping_power(&self, _q: &[f64], v: &[f64]) -> f64 {
        let [alpha, beta] = self.rayleigh;
        let vf = &v[7..];
        let dot = |x: &[f64]| vf.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
        let mut p = 0.0;
        if beta != 0.0 {
            let mut kv = vec![0.0; vf.len()];
            self.stiffness.times(vf, &mut kv);
            p += beta * dot(&kv);
        }
        if alpha != 0.0 {
            let mut mv = vec![0.0; vf.len()];
            self.nodal_mass_times(vf, &mut mv);
            p += alpha * dot(&mv);
        }
        p
    }
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy {
        let mut mv = vec![0.0; v.len()];
        self.inertia_times(q, v, &mut mv);
        let kinetic = 0.5 * v.iter().zip(&mv).map(|(a, b)| a * b).sum::<f64>();
        let mut kq = vec![0.0; self.faces.n_reduced()];
        self.stiffness.times(&q[7..], &mut kq);
        let elastic = 0.5 * q[7..].iter().zip(&kq).map(|(a, b)| a * b).sum::<f64>();
        let qx = self.full_coords(q);
        let pose = self.inertia.pose(&qx);
        let r0 = Vector3::new(q[0], q[1], q[2]);
        let moment = r0 * self.inertia.mass + pose.a * self.inertia.first_moment(&pose);
        BodyEnergy {
            kinetic,
            elastic,
            gravity: -gravity.dot(&moment),
        }
    }
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let (qx, vx) = (self.full_coords(q), self.full_coords(v));
        let pose = self.inertia.pose(&qx);
        let mut mv = vec![0.0; vx.len()];
        self.inertia.mass_times(&pose, &vx, &mut mv);
        let r0 = Vector3::new(q[0], q[1], q[2]);
        let linear = Vector3::new(mv[0], mv[1], mv[2]);
        // (M v)_θ = G_bᵀ h_b with G_b G_bᵀ = 4 I
        let gb: Matrix3x4<f64> = pose.gb;
        let h_b = gb * Vector4::new(mv[3], mv[4], mv[5], mv[6]) * 0.25;
        (linear, r0.cross(&linear) + pose.a * h_b)
    }
    /// Node i at r0 + A (x̄ᵢ + qfᵢ), velocity ṙ0 + A (w × (x̄ᵢ + qfᵢ) + q̇fᵢ) (as a node
    /// marker); the elastic displacement is qfᵢ in the body frame (qf = P q_r).
    fn node_motion(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<NodeMotion, NodeMotionError> {
        let n_nodes = self.n_nodes();
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let a = ep_rotation(&theta);
        let w = ep_g_local(&theta) * Vector4::new(v[3], v[4], v[5], v[6]);
        let (r0, r0_dot) = (
            Vector3::new(q[0], q[1], q[2]),
            Vector3::new(v[0], v[1], v[2]),
        );
        let (qx, vx) = (self.full_coords(q), self.full_coords(v));
        let (qf, vf) = (&qx[7..], &vx[7..]);
        let mut out = NodeMotion::with_capacity(nodes.len(), a);
        for &i in nodes {
            if i >= n_nodes {
                return Err(NodeMotionError::NoSuchNode { node: i, n_nodes });
            }
            let u = nodal::node(qf, i);
            let p = nodal::node(&self.inertia.xbar, i) + u;
            out.position.push(r0 + a * p);
            out.velocity
                .push(r0_dot + a * (w.cross(&p) + nodal::node(vf, i)));
            out.displacement_local.push(u);
        }
        Ok(out)
    }
    /// qfᵢ = (P q_r)ᵢ of each node alone, in the body frame: no expansion of the whole body,
    /// no allocation once `out` has room (the same values as [`Formulation::node_motion`]).
    fn node_local_displacements_into(
        &self,
        q: &[f64],
        _v: &[f64],
        nodes: &[usize],
        out: &mut Vec<f64>,
    ) -> Result<(), NodeMotionError> {
        let n_nodes = self.n_nodes();
        out.clear();
        for &i in nodes {
            if i >= n_nodes {
                return Err(NodeMotionError::NoSuchNode { node: i, n_nodes });
            }
            out.extend_from_slice(self.faces.node_of(&q[7..], i).as_slice());
        }
        Ok(())
    }
}

impl BodyConstraints for FfrfFullBody {
    fn n_constraints(&self) -> usize {
        if self.frame.is_some() {
            7
        } else {
            1
        }
    }
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval) {
        let t = Vector4::new(q[3], q[4], q[5], q[6]);
        let td = Vector4::new(v[3], v[4], v[5], v[6]);
        out.jacobian.fill(0.0);
        out.residual[0] = t.dot(&t) - 1.0;
        for k in 0..4 {
            out.jacobian[(0, 3 + k)] = 2.0 * t[k];
        }
        out.convective[0] = 2.0 * td.dot(&td);
        let Some(frame) = &self.frame else { return };
        let g = frame.residual(&q[7..]);
        for k in 0..6 {
            out.residual[1 + k] = g[k];
            out.convective[1 + k] = 0.0;
            for (c, x) in frame.row(k).iter().enumerate() {
                out.jacobian[(1 + k, 7 + c)] = *x;
            }
        }
    }
    fn normalize_position(&self, q: &mut [f64]) {
        let t = Vector4::new(q[3], q[4], q[5], q[6]).normalize();
        q[3..7].copy_from_slice(t.as_slice());
        if let Some(f) = &self.frame {
            f.project(&mut q[7..]);
        }
    }
}

impl BodyMarkers for FfrfFullBody {
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError> {
        let geom = match spec {
            MarkerSpec::Frame { point, orientation } => MarkerGeom::frame(*point, *orientation),
            MarkerSpec::Node(i) => {
                let n = self.n_nodes();
                if *i >= n {
                    return Err(self.marker_error(format!(
                        "node marker #{i}: the body has {n} nodes (0 … {})",
                        n - 1
                    )));
                }
                MarkerGeom::node(*i, nodal::node(&self.inertia.xbar, *i))
            }
            MarkerSpec::Interface(name) => {
                let Some(iface) = self.interfaces.iter().find(|f| &f.name == name) else {
                    let names: Vec<&str> =
                        self.interfaces.iter().map(|f| f.name.as_str()).collect();
                    return Err(self.marker_error(format!(
                        "'{name}' is neither a named marker nor an interface of the body; interfaces: {}",
                        if names.is_empty() {
                            "none (reduce with --interface NAME)".to_string()
                        } else {
                            names.join(", ")
                        }
                    )));
                };
                MarkerGeom::interface(iface, &self.inertia.xbar)
                    .map_err(|e| self.marker_error(e))?
            }
        };
        self.markers.push(geom.remapped(&self.faces));
        Ok(self.markers.len() - 1)
    }
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    ) {
        self.markers[id].evaluate(q, v, kin, Some(jac));
    }
    fn marker_kinematics_only(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.markers[id].evaluate(q, v, kin, None);
    }
    fn marker_pose(&self, id: usize, q: &[f64], _v: &[f64], kin: &mut MarkerKinematics) {
        self.markers[id].pose(q, kin);
    }
    fn marker_translation(&self, id: usize, q: &[f64], v: &[f64], kin: &mut MarkerKinematics) {
        self.markers[id].translation_kinematics(q, v, kin);
    }
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let mut t = Triplets::new();
        self.markers[id].push_load_tangent(q, force, torque, 0, 1.0, &mut t);
        for ((&i, &j), &x) in t.rows.iter().zip(&t.cols).zip(&t.vals) {
            out[(i, j)] += x;
        }
    }
    fn marker_velocity_tangent(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.markers[id].velocity_tangent(q, v)
    }
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64> {
        self.markers[id].displacement(&q[7..])
    }
}

impl SparseBody for FfrfFullBody {
    /// r0 and θ: dense rows and columns (M_tf, M_rf), and the Euler-parameter mass block has
    /// rank 3 of 4, so they cannot be in the sparse block.
    fn dense_coordinates(&self) -> Vec<usize> {
        (0..7).collect()
    }

    /// M(q) a, with the acceleration stiffening's N a when that term is on (docs/theory.md §5.7).
    fn mass_times(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        self.inertia_times(q, a, out);
        if let Some(g) = &self.stiffening {
            g.add_mass_times(q, a, &mut out[7..]);
        }
    }

    fn iteration_matrix(
        &self,
        q: &[f64],
        v: &[f64],
        [c_m, c_d, c_k]: [f64; 3],
        offset: usize,
        out: &mut Triplets,
    ) {
        self.push_inertia(q, v, [c_m, c_d], offset, out);
        self.push_elastic(c_d, c_k, offset, out);
        self.push_stiffening(q, v, [c_d, c_k], offset, out);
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
        self.markers[id].push_load_tangent(q, force, torque, offset, scale, out);
    }

    fn rotated_block(&self) -> Option<&dyn RotatedBlock> {
        Some(self)
    }
}

/// The nodal block (coordinates 7..) is S₀ = (c_m + c_d α) M̄ + (c_k + c_d β) K̄ with A = I;
/// with rigid faces S₀ is Pᵀ S₀ P (docs/theory.md §5.5).
impl RotatedBlock for FfrfFullBody {
    fn first(&self) -> usize {
        7
    }

    /// The undeformed node positions; `None` with rigid or clamped faces (the master
    /// coordinates of a rigid face are no node).
    fn nodes(&self) -> Option<Vec<Vector3<f64>>> {
        if !self.faces.is_identity() {
            return None;
        }
        Some(
            self.inertia
                .xbar
                .chunks_exact(3)
                .map(|x| Vector3::new(x[0], x[1], x[2]))
                .collect(),
        )
    }

    /// A = I while the nodal gyroscopic block c_d (M_s ⊗ 2 ω~) is either left out (below
    /// [`GYROSCOPIC_LEFT_OUT`] of c_m M̄ with frame rows; modified Newton then contracts by
    /// about that ratio per iteration) or, with a clamped frame, small enough to be solved by
    /// iterating with S₀ ([`GYROSCOPIC_CORRECTED`], [`RotatedBlock::correction`]); faster spin
    /// makes the block its own (LU) factorisation.
    fn rotation(&self, q: &[f64], v: &[f64], coeffs: [f64; 3]) -> Option<nalgebra::Matrix3<f64>> {
        let (_, ratio) = self.gyroscopic_ratio(q, v, coeffs);
        // the centrifugal geometric stiffness changes the nodal block with ω: no constant S₀
        // (docs/theory.md §5.7)
        if self.stiffening.as_ref().is_some_and(|g| g.spins(q, v)) {
            return None;
        }
        (ratio <= self.gyroscopic_left_out() || self.corrects(ratio))
            .then(nalgebra::Matrix3::identity)
    }

    /// The nodal gyroscopic block E = c_d Pᵀ (M_s ⊗ 2 w~) P of a clamped frame when it is at
    /// most [`GYROSCOPIC_CORRECTED`] of c_m M̄ (docs/theory.md §5.6, §16.12): the nodal block is then
    /// S₀ + E exactly (the centrifugal q-derivatives are left out of both paths alike).
    fn correction(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
    ) -> Option<Arc<dyn crate::formulation::BlockCorrection>> {
        let (w, ratio) = self.gyroscopic_ratio(q, v, coeffs);
        if ratio <= self.gyroscopic_left_out() || !self.corrects(ratio) {
            return None;
        }
        Some(Arc::new(GyroscopicCorrection::new(
            self.gyroscopic.clone(),
            w,
            coeffs[0],
            coeffs[1],
        )))
    }

    fn s0(&self, [c_m, c_d, c_k]: [f64; 3], offset: usize, out: &mut Triplets) {
        if c_m != 0.0 {
            self.push_nodal_mass(c_m, offset, out);
        }
        // (c_k + c_d β) K̄ + c_d α M̄
        self.push_elastic(c_d, c_k, offset, out);
    }

    fn outside(&self, q: &[f64], v: &[f64], coeffs: [f64; 3], offset: usize, out: &mut Triplets) {
        let mut all = Triplets::new();
        self.iteration_matrix(q, v, coeffs, offset, &mut all);
        for e in 0..all.len() {
            if all.rows[e] < offset + 7 || all.cols[e] < offset + 7 {
                out.push(all.rows[e], all.cols[e], all.vals[e]);
            }
        }
    }
}
