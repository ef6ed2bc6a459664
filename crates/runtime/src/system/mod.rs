//! The multibody system: bodies stacked block-diagonally, markers, joints (constraint rows)
//! and loads, evaluated as the global quantities of the unified EOM
//! `M(q) q̈ = f(t, q, q̇) − J̃ᵀ λ̃`, `g̃(q, t) = 0`.
//!
//! Constraint rows are scaled by their characteristic magnitude (`g̃ = g / s`,
//! docs/theory.md §16.3), so every row is dimensionless and O(1); λ̃ = s λ then carries force units times s.

mod acceleration;
mod blocks;
mod constraint_rate;
mod eval;
mod joint_state;
mod load_forces;
mod load_handle;
mod lookup;
mod placement;
mod power;
mod sparse;

use nalgebra::{Matrix3, Vector3};

use crate::error::RuntimeError;
use crate::formulation::Formulation;
use crate::interaction::{Constraint, Load};
use crate::marker::{MarkerKinematics, MarkerSpec};

pub(crate) use blocks::RotatedAt;
pub use eval::{ConstraintSet, ConstraintWork, Energy};
pub use joint_state::DriveState;
pub use load_handle::{LoadSetError, PointLoadHandle};
pub use lookup::MarkerLookupError;
pub use placement::JOINT_PLACEMENT_TOLERANCE;
pub use power::Power;

/// A marker of the system: fixed in the ground, or marker `marker` of body `body`.
#[derive(Debug, Clone, PartialEq)]
pub enum MarkerRef {
    /// A ground marker with constant kinematics.
    Ground(Box<MarkerKinematics>),
    /// Marker index `marker` on body index `body`.
    Body {
        /// Body index.
        body: usize,
        /// Marker index on that body.
        marker: usize,
    },
}

impl MarkerRef {
    /// A ground marker at `position` \[m\] with orientation `rotation`.
    pub fn ground(position: Vector3<f64>, rotation: Matrix3<f64>) -> MarkerRef {
        MarkerRef::Ground(Box::new(MarkerKinematics::at_rest(position, rotation)))
    }
}

/// A named joint: a constraint between two markers.
pub struct JointEntry {
    /// Name (for outputs and messages).
    pub name: String,
    /// The constraint equations.
    pub constraint: Box<dyn Constraint>,
    /// Markers 0 and 1.
    pub markers: [MarkerRef; 2],
}

/// A named load on one or two markers.
pub struct LoadEntry {
    /// Name (for messages).
    pub name: String,
    /// The load.
    pub load: Box<dyn Load>,
    /// Its markers (as many as `load.markers()`).
    pub markers: Vec<MarkerRef>,
}

/// Bodies, joints, loads and gravity.
pub struct System {
    bodies: Vec<Box<dyn Formulation>>,
    offsets: Vec<usize>,
    n: usize,
    joints: Vec<JointEntry>,
    loads: Vec<LoadEntry>,
    gravity: Vector3<f64>,
    /// Named ground frames `"ground:<name>"` (lookup.rs).
    ground_frames: Vec<(String, MarkerKinematics)>,
    /// Named points `"<body>:<name>"`: body index, name, point in body coordinates \[m\].
    marker_names: Vec<(usize, String, Vector3<f64>)>,
    /// Markers already found by reference string.
    marker_cache: std::collections::HashMap<String, MarkerRef>,
}

impl Default for System {
    fn default() -> Self {
        System::new()
    }
}

impl System {
    /// An empty system without gravity.
    pub fn new() -> System {
        System {
            bodies: Vec::new(),
            offsets: Vec::new(),
            n: 0,
            joints: Vec::new(),
            loads: Vec::new(),
            gravity: Vector3::zeros(),
            ground_frames: Vec::new(),
            marker_names: Vec::new(),
            marker_cache: std::collections::HashMap::new(),
        }
    }

    /// Sets the gravitational acceleration \[m/s²\], global.
    pub fn set_gravity(&mut self, g: Vector3<f64>) {
        self.gravity = g;
    }

    /// Gravitational acceleration \[m/s²\].
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// Adds a body; returns its index. Body names must be unique.
    pub fn add_body(&mut self, body: Box<dyn Formulation>) -> Result<usize, RuntimeError> {
        if self.bodies.iter().any(|b| b.name() == body.name()) {
            return Err(RuntimeError::System(format!(
                "two bodies are named '{}'",
                body.name()
            )));
        }
        self.offsets.push(self.n);
        self.n += body.n_coordinates();
        self.bodies.push(body);
        Ok(self.bodies.len() - 1)
    }

    /// Adds a marker on body `body` and returns its reference.
    pub fn add_marker(
        &mut self,
        body: usize,
        spec: &MarkerSpec,
    ) -> Result<MarkerRef, RuntimeError> {
        let marker = self.bodies[body].add_marker(spec)?;
        Ok(MarkerRef::Body { body, marker })
    }

    /// Prepares the motion of mesh nodes `nodes` of body `body` for [`System::node_motion`].
    pub fn prepare_node_motion(
        &mut self,
        body: usize,
        nodes: &[usize],
    ) -> Result<(), RuntimeError> {
        self.bodies[body].prepare_node_motion(nodes)
    }

    /// Motion of mesh nodes `nodes` of body `body` at the system state (q, q̇): global positions
    /// \[m\], velocities \[m/s\] and elastic displacements in body axes \[m\].
    pub fn node_motion(
        &self,
        body: usize,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<crate::formulation::NodeMotion, crate::formulation::NodeMotionError> {
        let o = self.offsets[body];
        let n = self.bodies[body].n_coordinates();
        self.bodies[body].node_motion(&q[o..o + n], &v[o..o + n], nodes)
    }

    /// Elastic displacements in body axes of mesh nodes `nodes` of body `body` (the frame of
    /// its markers' `displacement_local`) \[m\].
    pub fn node_local_displacements(
        &self,
        body: usize,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
    ) -> Result<Vec<nalgebra::Vector3<f64>>, crate::formulation::NodeMotionError> {
        let o = self.offsets[body];
        let n = self.bodies[body].n_coordinates();
        self.bodies[body].node_local_displacements(&q[o..o + n], &v[o..o + n], nodes)
    }

    /// [`System::node_local_displacements`] into `out` (cleared; 3 values per node, x y z)
    /// \[m\]: reuses `out`'s memory, and full-order bodies allocate nothing.
    pub fn node_local_displacements_into(
        &self,
        body: usize,
        q: &[f64],
        v: &[f64],
        nodes: &[usize],
        out: &mut Vec<f64>,
    ) -> Result<(), crate::formulation::NodeMotionError> {
        let o = self.offsets[body];
        let n = self.bodies[body].n_coordinates();
        self.bodies[body].node_local_displacements_into(&q[o..o + n], &v[o..o + n], nodes, out)
    }

    /// Adds a joint; returns its index. Its markers must meet, at the initial state, in the
    /// directions the joint locks (within [`JOINT_PLACEMENT_TOLERANCE`] of the system's size),
    /// else [`RuntimeError::JointPlacement`] names them and the gap.
    pub fn add_joint(&mut self, joint: JointEntry) -> Result<usize, RuntimeError> {
        if let [MarkerRef::Ground(_), MarkerRef::Ground(_)] = &joint.markers {
            return Err(RuntimeError::System(format!(
                "joint '{}' connects the ground with the ground",
                joint.name
            )));
        }
        self.check_joint_placement(&joint)?;
        self.add_joint_unchecked(joint)
    }

    /// [`System::add_joint`] without the placement check: for the scene builder, whose
    /// redundancy analysis (docs/theory.md §14.6) reports joints that cannot be assembled,
    /// naming the violated rows (crate::joint::redundancy), and for systems that are only
    /// evaluated (residuals and tangents at states where the joint is not assembled). A joint
    /// that is not assembled at the initial state makes the first step's Newton iteration fail.
    pub fn add_joint_unchecked(&mut self, joint: JointEntry) -> Result<usize, RuntimeError> {
        if let [MarkerRef::Ground(_), MarkerRef::Ground(_)] = &joint.markers {
            return Err(RuntimeError::System(format!(
                "joint '{}' connects the ground with the ground",
                joint.name
            )));
        }
        self.joints.push(joint);
        Ok(self.joints.len() - 1)
    }

    /// Adds a load; returns its index.
    pub fn add_load(&mut self, load: LoadEntry) -> Result<usize, RuntimeError> {
        if load.markers.len() != load.load.markers() {
            return Err(RuntimeError::System(format!(
                "load '{}' needs {} markers, {} given",
                load.name,
                load.load.markers(),
                load.markers.len()
            )));
        }
        self.loads.push(load);
        Ok(self.loads.len() - 1)
    }

    /// Number of coordinates n.
    pub fn n_coordinates(&self) -> usize {
        self.n
    }

    /// The bodies, in the order added.
    pub fn bodies(&self) -> &[Box<dyn Formulation>] {
        &self.bodies
    }

    /// Index of body `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name() == name)
    }

    /// First coordinate of body `i` in q.
    pub fn offset(&self, i: usize) -> usize {
        self.offsets[i]
    }

    /// The joints, in the order added.
    pub fn joints(&self) -> &[JointEntry] {
        &self.joints
    }

    /// The constraint of joint `j`, to replace it (redundant rows, crate::joint::redundancy).
    pub(crate) fn joint_constraint_mut(&mut self, j: usize) -> &mut Box<dyn Constraint> {
        &mut self.joints[j].constraint
    }

    /// Index of joint `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The loads.
    pub fn loads(&self) -> &[LoadEntry] {
        &self.loads
    }

    /// Body owning coordinate `k` of q.
    pub fn body_of_coordinate(&self, k: usize) -> usize {
        self.offsets.iter().rposition(|&o| o <= k).unwrap_or(0)
    }
}
