//! Reduced nodal-based FFRF body (docs/theory.md §6) with Euler parameters and their normalisation
//! constraint; a rigid body is the same with zero modes. q = [r0 (3), θ (4), ζ (m)].
//!
//! Markers are all of one form: a body-frame point s with a constant orientation, plus the
//! modal translation Ψ_p (3×m) and modal small rotation T (3×m) of the point: p = s + Ψ_p ζ,
//! R = A exp((Tζ)~) R_m. A frame point has Ψ_p = T = 0, a mesh node Ψ_p = Ψ_i, T = 0; an
//! interface the weighted mean Ψ_p = Σ wᵢ Ψᵢ and the least-squares rotation
//! T = W⁻¹ Σ wᵢ (x̄ᵢ − s)~ Ψᵢ, W = Σ wᵢ (|dᵢ|² I − dᵢ dᵢᵀ) (exact for rigid interface motions).
//! The kinematics are those of every floating-frame marker ([`super::frame_marker`]); this
//! body's maps are dense 3×m matrices on ζ.

pub(super) mod geometric;
pub(super) mod geometric_accel;
mod modal_map;
mod nodes;

pub use geometric::CentrifugalStiffening;
pub use geometric_accel::AccelerationStiffening;

use std::collections::BTreeMap;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x4, Vector3, Vector4};

use super::frame_marker::{euler_load_block, left_tangent_transpose_rate, FloatingMarker};
use super::inertia::{gemv_columns, BodyMotion, Deformed, ModalDamping, ReducedInertia};
use super::shared::Pool;
use super::{
    BodyConstraintEval, BodyEnergy, FloatingFrameCoordinates, Formulation, FormulationKind,
    InitialState,
};
use crate::error::RuntimeError;
use crate::formulation::{BodyConstraints, BodyMarkers, MarkerLoad};
use crate::marker::{MarkerFrameCache, MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{ep_from_rotation, ep_g_local, ep_rotation, exp_left_tangent, skew};
use modal_map::ModalMap;

/// Modal kinematics of an interface marker, in body coordinates relative to the frame origin.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfaceMarkerData {
    /// Reference point s \[m\].
    pub point: Vector3<f64>,
    /// Translation of the reference point per modal coordinate Ψ_p (3×m).
    pub translation_modes: DMatrix<f64>,
    /// Small rotation of the interface per modal coordinate T (3×m) \[rad per unit ζ\].
    pub rotation_modes: DMatrix<f64>,
}

/// Undeformed position x̄ᵢ \[m\] (relative to the frame origin) and mode rows Ψᵢ (3×m) of a node.
pub type NodeRows = (Vector3<f64>, DMatrix<f64>);

/// Where a flexible body finds the data of node and interface markers (a body file, or
/// memory in tests). Coordinates are relative to the body-frame origin.
pub trait MarkerSource: Send + Sync {
    /// Undeformed position x̄ᵢ \[m\] and mode rows Ψᵢ (3×m) of mesh node `index`.
    fn node(&self, index: usize) -> Result<(Vector3<f64>, DMatrix<f64>), String>;
    /// [`MarkerSource::node`] for many nodes at once (one file access); default: one by one.
    fn nodes(&self, indices: &[usize]) -> Result<Vec<NodeRows>, String> {
        indices.iter().map(|&i| self.node(i)).collect()
    }
    /// The interface `name` as an averaged marker.
    fn interface(&self, name: &str) -> Result<InterfaceMarkerData, String>;
}

/// Everything a reduced FFRF body needs besides its markers.
#[derive(Debug, Clone)]
pub struct FfrfData {
    /// Invariants of the kept modes.
    pub inertia: ReducedInertia,
    /// K_ΨΨ (m×m) \[N/m per unit ζ²\], symmetric.
    pub stiffness: DMatrix<f64>,
    /// Damping of the modal coordinates.
    pub damping: ModalDamping,
}

/// A marker of a modal body: body-frame point s, axes R_m, and its modal translation Ψ_p and
/// small rotation T (3×m each, `None` when zero). Shared with the FNCF body (fncf.rs).
#[derive(Debug, Clone)]
pub(super) struct MarkerGeom {
    pub(super) point: Vector3<f64>,
    pub(super) orientation: Matrix3<f64>,
    pub(super) translation: Option<DMatrix<f64>>,
    pub(super) rotation: Option<DMatrix<f64>>,
    /// `translation` packed for the products of every residual (set by `FfrfBody::add_geom`).
    packed: Option<ModalMap>,
}

impl FloatingMarker for MarkerGeom {
    fn point(&self) -> Vector3<f64> {
        self.point
    }
    fn orientation(&self) -> Matrix3<f64> {
        self.orientation
    }
    fn translation(&self, zeta: &[f64]) -> Option<Vector3<f64>> {
        self.packed.as_ref().map(|t| t.apply(zeta))
    }
    fn translation_and_rate(
        &self,
        zeta: &[f64],
        zeta_dot: &[f64],
    ) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.packed.as_ref().map(|t| t.apply_pair(zeta, zeta_dot))
    }
    fn rotation(&self, zeta: &[f64]) -> Option<Vector3<f64>> {
        self.rotation.as_ref().map(|t| mat_vec3(t, zeta))
    }
    fn write_translation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize) {
        if let Some(t) = &self.translation {
            write_rotated_columns(b, t, out, first);
        }
    }
    fn write_rotation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize) {
        if let Some(t) = &self.rotation {
            write_rotated_columns(b, t, out, first);
        }
    }
}

impl MarkerGeom {
    /// Adds Ψ_pᵀ f to `out` (m) for a force f in body axes (nothing without Ψ_p).
    pub(super) fn add_translation_transpose(&self, f: &Vector3<f64>, out: &mut [f64]) {
        if let Some(t) = &self.translation {
            add_transposed(t, f, out);
        }
    }

    /// Adds Tᵀ τ to `out` (m) for a (tangent-mapped) torque τ in body axes (nothing without T).
    pub(super) fn add_rotation_transpose(&self, tau: &Vector3<f64>, out: &mut [f64]) {
        if let Some(t) = &self.rotation {
            add_transposed(t, tau, out);
        }
    }
}

/// `out += Tᵀ y` for a 3×m matrix T (column-major) and y (3).
fn add_transposed(t: &DMatrix<f64>, y: &Vector3<f64>, out: &mut [f64]) {
    for (o, col) in out.iter_mut().zip(t.as_slice().chunks_exact(3)) {
        *o += col[0] * y[0] + col[1] * y[1] + col[2] * y[2];
    }
}

/// A reduced FFRF body (or a rigid body when it has no modes).
pub struct FfrfBody {
    name: String,
    kind: FormulationKind,
    /// The invariants, stiffness and damping, one copy for all bodies with equal ones
    /// (`shared.rs`: bodies of one body file read the same data).
    inertia: Arc<ReducedInertia>,
    stiffness: Arc<DMatrix<f64>>,
    damping: Arc<DMatrix<f64>>,
    damped: bool,
    q0: DVector<f64>,
    v0: DVector<f64>,
    markers: Vec<MarkerGeom>,
    source: Option<Box<dyn MarkerSource>>,
    frame_only_gravity: bool,
    length_scale: f64,
    /// Undeformed position and mode rows of the nodes prepared for [`Formulation::node_motion`].
    node_cache: BTreeMap<usize, NodeRows>,
    /// Centrifugal geometric stiffening (docs/theory.md §6.5), off unless set.
    geometric: Option<CentrifugalStiffening>,
    /// Geometric stiffening by the frame's accelerations and gravity (docs/theory.md §6.6),
    /// off unless set.
    geometric_acceleration: Option<AccelerationStiffening>,
}

/// The kept invariants and modal matrices of every FFRF body (`shared.rs`).
static INERTIAS: Pool<ReducedInertia> = Pool::new();
static MATRICES: Pool<DMatrix<f64>> = Pool::new();

/// Split of a body's coordinates.
struct Coords<'a> {
    r0: Vector3<f64>,
    theta: Vector4<f64>,
    zeta: &'a [f64],
}

fn split(q: &[f64]) -> Coords<'_> {
    Coords {
        r0: Vector3::new(q[0], q[1], q[2]),
        theta: Vector4::new(q[3], q[4], q[5], q[6]),
        zeta: &q[7..],
    }
}

/// The frame's angular velocity in body axes ω = G_b(θ) θ̇ \[rad/s\] (docs/theory.md §3.2).
fn body_angular_velocity(theta: &Vector4<f64>, v: &[f64]) -> Vector3<f64> {
    ep_g_local(theta) * Vector4::new(v[3], v[4], v[5], v[6])
}

pub(super) fn mat_vec3(m: &DMatrix<f64>, x: &[f64]) -> Vector3<f64> {
    debug_assert_eq!(m.shape(), (3, x.len()));
    let mut out = [0.0; 3];
    for (col, xj) in m.as_slice().chunks_exact(3).zip(x) {
        out[0] += col[0] * xj;
        out[1] += col[1] * xj;
        out[2] += col[2] * xj;
    }
    Vector3::from(out)
}

/// Columns `first..` of the 3-row `out` set to R T (R 3×3, T 3×m column-major), without
/// temporaries.
pub(super) fn write_rotated_columns(
    r: &Matrix3<f64>,
    t: &DMatrix<f64>,
    out: &mut DMatrix<f64>,
    first: usize,
) {
    for (j, col) in t.as_slice().chunks_exact(3).enumerate() {
        for i in 0..3 {
            out[(i, first + j)] = r[(i, 0)] * col[0] + r[(i, 1)] * col[1] + r[(i, 2)] * col[2];
        }
    }
}

impl FfrfBody {
    /// A reduced FFRF body named `name` (`kind` "ffrf") from its data and initial state;
    /// `source` provides node and interface markers (None: only frame markers).
    pub fn new(
        name: &str,
        data: FfrfData,
        initial: &InitialState,
        source: Option<Box<dyn MarkerSource>>,
    ) -> Result<FfrfBody, RuntimeError> {
        let m = data.inertia.n_modes();
        let bad = |what: String| RuntimeError::Body {
            body: name.to_string(),
            what,
        };
        if data.stiffness.shape() != (m, m) {
            return Err(bad(format!(
                "stiffness is {}×{}, expected {m}×{m}",
                data.stiffness.nrows(),
                data.stiffness.ncols()
            )));
        }
        if !(data.inertia.mass > 0.0 && data.inertia.mass.is_finite()) {
            return Err(bad(format!("mass {} is not positive", data.inertia.mass)));
        }
        let mass_ff = data.inertia.modal_mass();
        let damping = data
            .damping
            .matrix(&mass_ff, &data.stiffness)
            .map_err(bad)?;
        if !initial.modal.is_empty() && initial.modal.len() != m {
            return Err(bad(format!(
                "{} initial modal coordinates given, the body has {m} modes",
                initial.modal.len()
            )));
        }
        let theta = ep_from_rotation(&initial.rotation);
        let a = ep_rotation(&theta);
        let wb = a.transpose() * initial.angular_velocity;
        let theta_dot = ep_g_local(&theta).transpose() * wb * 0.25;
        let mut q0 = DVector::zeros(7 + m);
        let mut v0 = DVector::zeros(7 + m);
        q0.rows_mut(0, 3).copy_from(&initial.position);
        q0.rows_mut(3, 4).copy_from(&theta);
        if !initial.modal.is_empty() {
            q0.rows_mut(7, m).copy_from_slice(&initial.modal);
        }
        v0.rows_mut(0, 3).copy_from(&initial.velocity);
        v0.rows_mut(3, 4).copy_from(&theta_dot);
        let inertia_com = data.inertia.inertia_about_com();
        let length_scale = (inertia_com.trace() / data.inertia.mass).sqrt().max(1e-6);
        Ok(FfrfBody {
            name: name.to_string(),
            kind: if m == 0 {
                FormulationKind::Rigid
            } else {
                FormulationKind::Ffrf
            },
            inertia: INERTIAS.share(data.inertia),
            stiffness: MATRICES.share(data.stiffness),
            damped: damping.iter().any(|x| *x != 0.0),
            damping: MATRICES.share(damping),
            q0,
            v0,
            markers: Vec::new(),
            source,
            frame_only_gravity: false,
            length_scale,
            node_cache: BTreeMap::new(),
            geometric: None,
            geometric_acceleration: None,
        })
    }

    /// Names the body's formulation as reported in messages and outputs (`ffrf` by default,
    /// `ffrf-lumped` for a body with lumped-mass invariants).
    pub fn set_kind(&mut self, kind: FormulationKind) {
        self.kind = kind;
    }

    /// Use Exudyn's gravity approximation (rotational row without the modal part M_ΦtΨ ζ,
    /// docs/theory.md §6.4). Off by default; only for comparisons with that peer.
    pub fn set_frame_only_gravity(&mut self, on: bool) {
        self.frame_only_gravity = on;
    }

    /// Sets the initial modal velocities ζ̇(0) (one per mode, in the units of ζ per second; the
    /// scene's `initial_modal_velocities`); an error naming the body if their number is not the
    /// body's mode count.
    pub fn set_initial_modal_velocities(&mut self, rates: &[f64]) -> Result<(), RuntimeError> {
        let m = self.inertia.n_modes();
        if rates.len() != m {
            return Err(RuntimeError::Body {
                body: self.name.clone(),
                what: format!(
                    "{} initial modal velocities given, the body has {m} modes",
                    rates.len()
                ),
            });
        }
        self.v0.rows_mut(7, m).copy_from_slice(rates);
        Ok(())
    }

    /// Adds the centrifugal geometric stiffening −Σ_c λ_c(ω) K_G,c ζ to the modal forces
    /// (docs/theory.md §6.5); `None` switches it off (the default).
    pub fn set_geometric_stiffness(&mut self, term: Option<CentrifugalStiffening>) {
        self.geometric = term;
    }

    /// The centrifugal geometric stiffening, if switched on.
    pub fn geometric_stiffness(&self) -> Option<&CentrifugalStiffening> {
        self.geometric.as_ref()
    }

    /// Adds the geometric stiffening by the frame's angular and translational accelerations and
    /// gravity, Σ_k λ_k(q̈, g) K_G,k ζ, to the modal residual rows (docs/theory.md §6.6): its q̈
    /// part as the non-symmetric mass block N of [`Formulation::mass`], its gravity part as a
    /// force; `None` switches it off (the default).
    pub fn set_acceleration_stiffness(&mut self, term: Option<AccelerationStiffening>) {
        self.geometric_acceleration = term;
    }

    /// The acceleration geometric stiffening, if switched on.
    pub fn acceleration_stiffness(&self) -> Option<&AccelerationStiffening> {
        self.geometric_acceleration.as_ref()
    }

    /// Adds to `stiffness` (n×n) the q-derivative at (q, q̈) under `gravity` of the
    /// acceleration stiffening (docs/theory.md §6.6), which [`Formulation::tangent`] leaves
    /// out because it sees neither q̈ nor g; nothing when that term is off.
    pub fn add_acceleration_stiffness_tangent(
        &self,
        q: &[f64],
        a: &[f64],
        gravity: &Vector3<f64>,
        stiffness: &mut DMatrix<f64>,
    ) {
        if let Some(g) = &self.geometric_acceleration {
            let c = split(q);
            g.add_stiffness(&c.theta, c.zeta, a, gravity, stiffness);
        }
    }

    /// The invariants this body evaluates.
    pub fn inertia(&self) -> &ReducedInertia {
        &self.inertia
    }

    /// Reduced stiffness K_ΨΨ (m×m).
    pub fn stiffness(&self) -> &DMatrix<f64> {
        &self.stiffness
    }

    /// Reduced damping D_ΨΨ (m×m) \[1/s for mass-normalised modes\].
    pub fn damping(&self) -> &DMatrix<f64> {
        &self.damping
    }

    fn n_modes(&self) -> usize {
        self.inertia.n_modes()
    }

    /// The geometry of marker `id` (for the FNCF body, which shares this body's markers).
    pub(super) fn marker_geom(&self, id: usize) -> &MarkerGeom {
        &self.markers[id]
    }

    /// Undeformed position and mode rows of node `i` if [`FfrfBody::prepare_nodes`] read it.
    pub(super) fn node_rows(&self, i: usize) -> Option<&NodeRows> {
        self.node_cache.get(&i)
    }

    fn add_geom(&mut self, mut g: MarkerGeom) -> usize {
        g.packed = g.translation.as_ref().map(ModalMap::new);
        self.markers.push(g);
        self.markers.len() - 1
    }

    fn marker_error(&self, what: String) -> RuntimeError {
        RuntimeError::Marker {
            body: self.name.clone(),
            what,
        }
    }

    fn quadratic_velocity_only(
        &self,
        theta: &Vector4<f64>,
        d: &Deformed,
        v: &[f64],
        out: &mut [f64],
    ) {
        let theta_dot = Vector4::new(v[3], v[4], v[5], v[6]);
        self.inertia
            .quadratic_velocity(theta, &theta_dot, d, &v[7..], out);
    }

    fn forces_with(
        &self,
        c: &Coords,
        d: &Deformed,
        v: &[f64],
        gravity: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let m = self.n_modes();
        self.quadratic_velocity_only(&c.theta, d, v, out);
        self.inertia
            .add_gravity(&c.theta, d, gravity, self.frame_only_gravity, out);
        if m > 0 {
            // −K ζ − D ζ̇ as axpys over the (contiguous) columns
            let zd = &v[7..];
            let f = &mut out[7..7 + m];
            for (col, zk) in self.stiffness.as_slice().chunks_exact(m).zip(c.zeta) {
                for (o, kjk) in f.iter_mut().zip(col) {
                    *o -= kjk * zk;
                }
            }
            if self.damped {
                for (col, zk) in self.damping.as_slice().chunks_exact(m).zip(zd) {
                    for (o, djk) in f.iter_mut().zip(col) {
                        *o -= djk * zk;
                    }
                }
            }
            if let Some(g) = &self.geometric {
                // −Σ λ_c(ω) K_G,c ζ (docs/theory.md §6.5)
                let mut kz = vec![0.0; m];
                g.add_product(&body_angular_velocity(&c.theta, v), c.zeta, &mut kz);
                for (o, x) in f.iter_mut().zip(kz) {
                    *o -= x;
                }
            }
            if let Some(g) = &self.geometric_acceleration {
                // −Σ_k (−Aᵀ g)_k K_G,a,k ζ (docs/theory.md §6.6)
                g.add_gravity_force(&c.theta, gravity, c.zeta, f);
            }
        }
    }

    /// Adds the acceleration stiffening's mass block N (docs/theory.md §6.6) to the body's
    /// `mass` (n×n), if that term is on.
    fn add_acceleration_mass(&self, c: &Coords, mass: &mut DMatrix<f64>) {
        if let Some(g) = &self.geometric_acceleration {
            g.add_mass(&c.theta, c.zeta, mass);
        }
    }
}

impl FfrfBody {
    /// Sets `out` (n) to M(q) a without forming M (O(m²), `ReducedInertia::mass_times`), with
    /// the acceleration stiffening's block N a when that term is on (docs/theory.md §6.6).
    pub fn mass_times(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        self.inertia.mass_times(&c.theta, &d, a, out);
        if let Some(g) = &self.geometric_acceleration {
            g.add_residual(&c.theta, a, &Vector3::zeros(), c.zeta, &mut out[7..]);
        }
    }
}

impl Formulation for FfrfBody {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> FormulationKind {
        self.kind
    }
    fn geometric_stiffening(&self) -> Option<String> {
        // the centrifugal cases: docs/theory.md §6.5; the acceleration and gravity cases: docs/theory.md §6.6
        let m = self.inertia().n_modes();
        match (&self.geometric, &self.geometric_acceleration) {
            (None, None) => None,
            (Some(_), None) => Some(format!(
                "centrifugal: 6 unit cases ωᵢωⱼ, {m}×{m} modal (docs/theory.md §6.5)"
            )),
            (c, Some(_)) => Some(format!(
                "{}angular and translational acceleration with gravity: 6 unit cases, {m}×{m} \
                 modal (docs/theory.md §6.5, §6.6)",
                if c.is_some() {
                    "centrifugal (6 cases ωᵢωⱼ), "
                } else {
                    ""
                }
            )),
        }
    }

    fn floating_frame(&self) -> Option<FloatingFrameCoordinates> {
        // q = [r₀, θ, ζ] (docs/theory.md §6.1)
        Some(FloatingFrameCoordinates {
            position: 0,
            euler: 3,
        })
    }

    fn n_coordinates(&self) -> usize {
        7 + self.n_modes()
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        (self.q0.clone(), self.v0.clone())
    }
    fn coordinate_scales(&self) -> DVector<f64> {
        let m = self.n_modes();
        let l = self.length_scale;
        let zeta = l * self.inertia.mass.sqrt();
        DVector::from_fn(7 + m, |i, _| match i {
            0..=2 => l,
            3..=6 => 1.0,
            _ => zeta,
        })
    }
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        self.inertia.mass_matrix(&c.theta, &d, out, 0);
        self.add_acceleration_mass(&c, out);
    }
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        self.forces_with(&c, &d, v, gravity, out);
    }
    fn mass_and_forces(
        &self,
        q: &[f64],
        v: &[f64],
        gravity: &Vector3<f64>,
        mass: &mut DMatrix<f64>,
        forces: &mut [f64],
    ) {
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        self.inertia.mass_matrix(&c.theta, &d, mass, 0);
        self.add_acceleration_mass(&c, mass);
        self.forces_with(&c, &d, v, gravity, forces);
    }
    fn dynamic_residual(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        gravity: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let c = split(q);
        let theta_dot = Vector4::new(v[3], v[4], v[5], v[6]);
        let zeta_dot = &v[7..];
        let motion = BodyMotion {
            theta: &c.theta,
            theta_dot: &theta_dot,
            zeta: c.zeta,
            zeta_dot,
            acc: a,
        };
        self.inertia
            .inertial_residual(&motion, gravity, self.frame_only_gravity, out);
        if self.n_modes() > 0 {
            // + K ζ + D ζ̇ (the elastic and damping forces are −K ζ − D ζ̇)
            gemv_columns(self.stiffness.as_slice(), c.zeta, &mut out[7..]);
            if self.damped {
                gemv_columns(self.damping.as_slice(), zeta_dot, &mut out[7..]);
            }
            if let Some(g) = &self.geometric {
                // + Σ λ_c(ω) K_G,c ζ (docs/theory.md §6.5)
                g.add_product(&body_angular_velocity(&c.theta, v), c.zeta, &mut out[7..]);
            }
            if let Some(g) = &self.geometric_acceleration {
                // + Σ_k λ_k(q̈, g) K_G,k ζ (docs/theory.md §6.6)
                g.add_residual(&c.theta, a, gravity, c.zeta, &mut out[7..]);
            }
        }
    }
    fn tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        let m = self.n_modes();
        let n = 7 + m;
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        for r in 0..m {
            for s in 0..m {
                stiffness[(7 + r, 7 + s)] += self.stiffness[(r, s)];
                damping[(7 + r, 7 + s)] += self.damping[(r, s)];
            }
        }
        let theta_dot = Vector4::new(v[3], v[4], v[5], v[6]);
        if let Some(g) = &self.geometric {
            g.add_tangent(&c.theta, &theta_dot, c.zeta, stiffness, damping);
        }
        self.inertia.sub_quadratic_velocity_rate_jacobian(
            &c.theta,
            &theta_dot,
            &d,
            &v[7..n],
            damping,
            0,
        );
    }
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[7..]
    }
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy {
        // matrix-free: ½ q̇ᵀ (M q̇) with the Grams of one `deformed`
        let c = split(q);
        let d = self.inertia.deformed(c.zeta);
        let mut mv = vec![0.0; self.n_coordinates()];
        self.inertia.mass_times(&c.theta, &d, v, &mut mv);
        let kinetic = 0.5 * v.iter().zip(&mv).map(|(x, y)| x * y).sum::<f64>();
        let z = DVector::from_column_slice(c.zeta);
        let elastic = 0.5 * z.dot(&(&*self.stiffness * &z));
        let a = ep_rotation(&c.theta);
        let moment = c.r0 * self.inertia.mass + a * d.first_moment;
        BodyEnergy {
            kinetic,
            elastic,
            gravity: -gravity.dot(&moment),
        }
    }
    /// ζ̇ᵀ D ζ̇: the modal (or Rayleigh) damping acts on the modal coordinates only.
    fn damping_power(&self, _q: &[f64], v: &[f64]) -> f64 {
        if !self.damped {
            return 0.0;
        }
        let zeta_dot = &v[7..];
        let mut dz = vec![0.0; zeta_dot.len()];
        gemv_columns(self.damping.as_slice(), zeta_dot, &mut dz);
        zeta_dot.iter().zip(&dz).map(|(a, b)| a * b).sum()
    }
    fn prepare_node_motion(&mut self, nodes: &[usize]) -> Result<(), RuntimeError> {
        self.prepare_nodes(nodes)
    }
    fn node_motion(
        &self,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<super::NodeMotion, super::NodeMotionError> {
        self.prepared_node_motion(q, v, nodes)
    }
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.n_coordinates();
        let mut mm = DMatrix::zeros(n, n);
        self.mass(q, &mut mm);
        let mv = mm * DVector::from_column_slice(v);
        let c = split(q);
        let linear = Vector3::new(mv[0], mv[1], mv[2]);
        // (M v)_θ = G_bᵀ h_b with G_b G_bᵀ = 4 I
        let gb: Matrix3x4<f64> = ep_g_local(&c.theta);
        let h_b = gb * Vector4::new(mv[3], mv[4], mv[5], mv[6]) * 0.25;
        let angular = c.r0.cross(&linear) + ep_rotation(&c.theta) * h_b;
        (linear, angular)
    }
}

impl BodyConstraints for FfrfBody {
    fn n_constraints(&self) -> usize {
        1
    }
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval) {
        let t = Vector4::new(q[3], q[4], q[5], q[6]);
        let td = Vector4::new(v[3], v[4], v[5], v[6]);
        out.residual[0] = t.dot(&t) - 1.0;
        out.jacobian.fill(0.0);
        for k in 0..4 {
            out.jacobian[(0, 3 + k)] = 2.0 * t[k];
        }
        out.convective[0] = 2.0 * td.dot(&td);
    }
    /// The Euler-parameter row g = θᵀθ − 1 with J = [0, 2θᵀ, 0] written out: Jᵀλ touches θ's
    /// four entries only (the same sums as the default, without the zero columns).
    fn constraint_terms(
        &self,
        q: &[f64],
        v: &[f64],
        lambda: &[f64],
        _scratch: &mut BodyConstraintEval,
        residual: &mut [f64],
        force: &mut [f64],
        jv: &mut [f64],
    ) {
        let t = Vector4::new(q[3], q[4], q[5], q[6]);
        residual[0] = t.dot(&t) - 1.0;
        let mut s = 0.0;
        for k in 0..4 {
            let jk = 2.0 * t[k];
            force[3 + k] += jk * lambda[0];
            s += jk * v[3 + k];
        }
        jv[0] = s;
    }
    /// The Euler-parameter row J q̇ = 2 θᵀθ̇ has ∂(J q̇)/∂θ = 2 θ̇ᵀ (docs/theory.md §16.7).
    fn rate_jacobian(&self, _q: &[f64], v: &[f64], out: &mut Vec<(usize, usize, f64)>) -> bool {
        out.extend((0..4).map(|k| (0, 3 + k, 2.0 * v[3 + k])));
        true
    }
    fn normalize_position(&self, q: &mut [f64]) {
        let t = Vector4::new(q[3], q[4], q[5], q[6]).normalize();
        q[3..7].copy_from_slice(t.as_slice());
    }
}

impl FfrfBody {
    /// Adds the generalized force of the marker `loads` at modal coordinates `zeta` to `out`
    /// (n) with the frame's A(θ) =
    /// `a` and G_b(θ) = `gb`, a marker's local position from `kept` where it has one
    /// ([`BodyMarkers::add_markers_generalized_force`]).
    fn map_marker_loads(
        &self,
        loads: &[MarkerLoad],
        zeta: &[f64],
        a: &Matrix3<f64>,
        gb: &Matrix3x4<f64>,
        kept: impl Fn(usize) -> Option<Vector3<f64>>,
        out: &mut [f64],
    ) {
        // the transposed columns of the marker Jacobians (frame_marker.rs): [I, −A p~ G_b, A Ψ_p]
        // and [0, A G_b, A T_L T] applied to (F, T) in body axes; the frame's rows summed over
        // the markers first, so G_bᵀ once per call
        let at = a.transpose();
        let (frame, modal) = out.split_at_mut(7);
        let modal = &mut modal[..self.n_modes()];
        let mut total = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for l in loads {
            let g = &self.markers[l.marker];
            let p = kept(l.marker).unwrap_or_else(|| match g.translation(zeta) {
                Some(u) => g.point + u,
                None => g.point,
            });
            let fb = at * l.force;
            let tb = at * l.torque;
            total += l.force;
            moment += p.cross(&fb) + tb;
            g.add_translation_transpose(&fb, modal);
            // a force without torque (a spring-damper's) adds nothing through the rotation map
            if l.torque != Vector3::zeros() {
                if let Some(phi) = g.rotation(zeta) {
                    g.add_rotation_transpose(&(exp_left_tangent(&phi).transpose() * tb), modal);
                }
            }
        }
        let q_theta = gb.transpose() * moment;
        for i in 0..3 {
            frame[i] += total[i];
        }
        for k in 0..4 {
            frame[3 + k] += q_theta[k];
        }
    }
}

impl BodyMarkers for FfrfBody {
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError> {
        let m = self.n_modes();
        match spec {
            MarkerSpec::Frame { point, orientation } => Ok(self.add_geom(MarkerGeom {
                point: *point,
                orientation: *orientation,
                translation: None,
                rotation: None,
                packed: None,
            })),
            MarkerSpec::Node(i) => {
                let Some(src) = &self.source else {
                    return Err(self.marker_error(format!(
                        "node marker #{i}: a {} body has no mesh nodes; use a named body-frame point",
                        self.kind
                    )));
                };
                let (x, rows) = src.node(*i).map_err(|e| self.marker_error(e))?;
                assert_eq!(rows.shape(), (3, m), "node rows must be 3×m");
                Ok(self.add_geom(MarkerGeom {
                    point: x,
                    orientation: Matrix3::identity(),
                    translation: (m > 0).then_some(rows),
                    rotation: None,
                    packed: None,
                }))
            }
            MarkerSpec::Interface(name) => {
                let Some(src) = &self.source else {
                    return Err(self.marker_error(format!(
                        "marker '{name}': a {} body has no interfaces; named points are given in its `markers` table",
                        self.kind
                    )));
                };
                let data = src.interface(name).map_err(|e| self.marker_error(e))?;
                assert_eq!(data.translation_modes.shape(), (3, m));
                assert_eq!(data.rotation_modes.shape(), (3, m));
                let nonzero = |t: &DMatrix<f64>| t.iter().any(|x| *x != 0.0);
                let translation =
                    nonzero(&data.translation_modes).then_some(data.translation_modes);
                let rotation = nonzero(&data.rotation_modes).then_some(data.rotation_modes);
                Ok(self.add_geom(MarkerGeom {
                    point: data.point,
                    orientation: Matrix3::identity(),
                    translation,
                    rotation,
                    packed: None,
                }))
            }
        }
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
    fn marker_position(&self, id: usize, q: &[f64], _v: &[f64]) -> Vector3<f64> {
        self.markers[id].position(q)
    }
    fn marker_angular_velocity(&self, id: usize, q: &[f64], v: &[f64]) -> Vector3<f64> {
        self.markers[id].angular_velocity(q, v)
    }
    fn marker_translation_shared(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        cache: &mut MarkerFrameCache,
        kin: &mut MarkerKinematics,
    ) {
        self.markers[id].translation_kinematics_shared(id, q, v, cache, kin);
    }
    fn add_marker_generalized_force(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut [f64],
    ) {
        let load = MarkerLoad {
            marker: id,
            force: *force,
            torque: *torque,
        };
        self.add_markers_generalized_force(&[load], q, out);
    }
    fn add_marker_generalized_force_shared(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        cache: &MarkerFrameCache,
        out: &mut [f64],
    ) {
        let load = MarkerLoad {
            marker: id,
            force: *force,
            torque: *torque,
        };
        match cache.frame() {
            Some(f) => {
                let zeta = &q[7..];
                self.map_marker_loads(&[load], zeta, &f.a, &f.gb, |m| cache.point(m), out)
            }
            None => self.add_markers_generalized_force(&[load], q, out),
        }
    }
    fn add_markers_generalized_force(&self, loads: &[MarkerLoad], q: &[f64], out: &mut [f64]) {
        let c = split(q);
        let (a, gb) = (ep_rotation(&c.theta), ep_g_local(&c.theta));
        self.map_marker_loads(loads, c.zeta, &a, &gb, |_| None, out);
    }
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let g = &self.markers[id];
        let c = split(q);
        let a = ep_rotation(&c.theta);
        let gb = ep_g_local(&c.theta);
        let (p, phi) = g.local(c.zeta);
        let f = a.transpose() * force;
        let tau = a.transpose() * torque;
        let m = self.n_modes();
        // Q_θ = G_bᵀ (p × f + τ)
        let d_theta_theta = euler_load_block(&gb, &p, &f, &tau);
        for k in 0..4 {
            for l in 0..4 {
                out[(3 + k, 3 + l)] += d_theta_theta[(k, l)];
            }
        }
        if m == 0 {
            return;
        }
        let mut q_zeta_theta = DMatrix::<f64>::zeros(m, 4);
        if let Some(t) = &g.translation {
            let d_theta_zeta = gb.transpose() * (-skew(&f)) * t;
            for k in 0..4 {
                for j in 0..m {
                    out[(3 + k, 7 + j)] += d_theta_zeta[(k, j)];
                }
            }
            q_zeta_theta += t.transpose() * (skew(&f) * gb);
        }
        if let Some(t) = &g.rotation {
            let tl = exp_left_tangent(&phi);
            q_zeta_theta += t.transpose() * (tl.transpose() * skew(&tau) * gb);
            let dt = left_tangent_transpose_rate(&phi, &tau);
            let zz = t.transpose() * dt * t;
            for r in 0..m {
                for s in 0..m {
                    out[(7 + r, 7 + s)] += zz[(r, s)];
                }
            }
        }
        for j in 0..m {
            for k in 0..4 {
                out[(7 + j, 3 + k)] += q_zeta_theta[(j, k)];
            }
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
