//! Motion of mesh nodes for drawing (VTU animation of full-order and GCMS bodies): global
//! positions and velocities and the elastic displacement in the body frame, one entry per
//! node asked for.

use nalgebra::{Matrix3, Vector3};

/// Motion of a list of mesh nodes of one body at (q, q̇), aligned with the node list.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeMotion {
    /// Global positions r_i \[m\].
    pub position: Vec<Vector3<f64>>,
    /// Global velocities ṙ_i \[m/s\].
    pub velocity: Vec<Vector3<f64>>,
    /// Elastic displacement of each node in body axes \[m\]: its position in the body frame
    /// minus its undeformed position (which frame: see the implementing formulation).
    pub displacement_local: Vec<Vector3<f64>>,
    /// Rotation A (body → global) of the frame in which `displacement_local` is expressed.
    pub frame_rotation: Matrix3<f64>,
}

impl NodeMotion {
    /// An empty motion with room for `n` nodes and the frame rotation `a`.
    pub fn with_capacity(n: usize, a: Matrix3<f64>) -> NodeMotion {
        NodeMotion {
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            displacement_local: Vec::with_capacity(n),
            frame_rotation: a,
        }
    }
}

/// Why a body cannot give the motion of mesh nodes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NodeMotionError {
    /// The formulation has no nodal coordinates (rigid and reduced FFRF bodies are drawn from
    /// the body file's mesh and modes instead).
    #[error("formulation {kind} does not give mesh-node motion (it is drawn from the body file's modes)")]
    Unsupported {
        /// The formulation's name.
        kind: &'static str,
    },
    /// A node index is out of range.
    #[error("node #{node} does not exist; the body has {n_nodes} nodes (0 … {})", n_nodes.saturating_sub(1))]
    NoSuchNode {
        /// The node asked for.
        node: usize,
        /// Number of mesh nodes of the body.
        n_nodes: usize,
    },
}
