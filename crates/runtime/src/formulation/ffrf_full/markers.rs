//! Markers of the unreduced FFRF body, with the definitions of the reduced body (ffrf.rs) with
//! the modes replaced by the nodal coordinates: a marker is a body-frame point s with a
//! constant orientation R_m plus a sparse translation map u = Σₖ Tₖ qf_{nₖ} and a small
//! rotation map φ = Σₖ Rₖ qf_{nₖ}; p = s + u, position r0 + A p, rotation A exp(φ~) R_m.
//! A frame point has no blocks, a mesh node i the single block Tᵢ = I, an interface the
//! weighted mean Tᵢ = wᵢ I and the least-squares rotation Rᵢ = W⁻¹ wᵢ dᵢ~,
//! W = Σ wᵢ (|dᵢ|² I − dᵢ dᵢᵀ), dᵢ = x̄ᵢ − s (exact for rigid interface motions). The
//! kinematics are those of every floating-frame marker ([`crate::formulation::frame_marker`]);
//! this body's maps are 3×3 blocks on the nodes (or face blocks) they act on.

use nalgebra::{DMatrix, Matrix3, Matrix3x4, Matrix4x3, Vector3, Vector4};

use super::faces::FaceMap;
use super::nodal::node;
use crate::formulation::frame_marker::{
    euler_load_block, left_tangent_transpose_rate, FloatingMarker,
};
use crate::formulation::Triplets;
use crate::rotation::{ep_g_local, ep_rotation, exp_left_tangent, skew};

/// An interface of a full-order body: nodes, weights and reference point (body frame).
#[derive(Debug, Clone, PartialEq)]
pub struct FullInterface {
    /// Name (node set of the body file).
    pub name: String,
    /// Node indices (rows of `/mesh/nodes`).
    pub nodes: Vec<usize>,
    /// Weights, aligned with `nodes` (Σ = 1).
    pub weights: Vec<f64>,
    /// Reference point s relative to the frame origin \[m\].
    pub point: Vector3<f64>,
    /// True for an RBE2 (rigid) interface, false for RBE3 (averaging).
    pub rigid: bool,
}

/// One marker: point, orientation and its sparse nodal maps.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerGeom {
    /// Body-frame point s \[m\].
    pub point: Vector3<f64>,
    /// Marker axes in body axes.
    pub orientation: Matrix3<f64>,
    /// Nodes the maps act on.
    pub nodes: Vec<usize>,
    /// Translation blocks Tₖ (one per node).
    pub translation: Vec<Matrix3<f64>>,
    /// Small-rotation blocks Rₖ \[1/m\] (one per node), or `None` (no rotation).
    pub rotation: Option<Vec<Matrix3<f64>>>,
}

impl MarkerGeom {
    /// A body-frame point with axes `orientation`.
    pub fn frame(point: Vector3<f64>, orientation: Matrix3<f64>) -> MarkerGeom {
        MarkerGeom {
            point,
            orientation,
            nodes: Vec::new(),
            translation: Vec::new(),
            rotation: None,
        }
    }

    /// Mesh node `i` at x̄ᵢ (body-frame axes).
    pub fn node(i: usize, x: Vector3<f64>) -> MarkerGeom {
        MarkerGeom {
            point: x,
            orientation: Matrix3::identity(),
            nodes: vec![i],
            translation: vec![Matrix3::identity()],
            rotation: None,
        }
    }

    /// The averaged interface marker; `xbar` (3n) are the undeformed positions. Errors if the
    /// nodes are collinear (no rotation defined).
    pub fn interface(iface: &FullInterface, xbar: &[f64]) -> Result<MarkerGeom, String> {
        let s = iface.point;
        let mut offsets = Vec::with_capacity(iface.nodes.len());
        let mut b = Vec::with_capacity(iface.nodes.len());
        for (&i, &w) in iface.nodes.iter().zip(&iface.weights) {
            let d = node(xbar, i) - s;
            offsets.push((d, w));
            b.push(skew(&d) * w);
        }
        let rotation = if b.iter().all(|m| m.iter().all(|x| *x == 0.0)) {
            None
        } else {
            let inv = crate::marker::interface_fit_inverse(&iface.name, offsets)?;
            Some(b.iter().map(|bi| inv * bi).collect())
        };
        Ok(MarkerGeom {
            point: s,
            orientation: Matrix3::identity(),
            nodes: iface.nodes.clone(),
            translation: iface
                .weights
                .iter()
                .map(|w| Matrix3::identity() * *w)
                .collect(),
            rotation,
        })
    }

    /// The same marker on the reduced coordinates q_r of `faces` (qf = P q_r): each block
    /// Tₖ on node nₖ becomes Tₖ Fₗ on the blocks of q_r that node follows (summed per block).
    pub fn remapped(self, faces: &FaceMap) -> MarkerGeom {
        if faces.is_identity() {
            return self;
        }
        let mut blocks: Vec<usize> = Vec::new();
        let mut trans: Vec<Matrix3<f64>> = Vec::new();
        let mut rot: Vec<Matrix3<f64>> = Vec::new();
        for (k, &n) in self.nodes.iter().enumerate() {
            for (b, f) in faces.node_blocks(n) {
                let at = match blocks.iter().position(|&x| x == b) {
                    Some(at) => at,
                    None => {
                        blocks.push(b);
                        trans.push(Matrix3::zeros());
                        rot.push(Matrix3::zeros());
                        blocks.len() - 1
                    }
                };
                trans[at] += self.translation[k] * f;
                if let Some(r) = &self.rotation {
                    rot[at] += r[k] * f;
                }
            }
        }
        MarkerGeom {
            point: self.point,
            orientation: self.orientation,
            nodes: blocks,
            translation: trans,
            rotation: self.rotation.is_some().then_some(rot),
        }
    }

    /// The six rows [translation map scaled by `scale_t`; rotation map] over coordinates of
    /// length `len`: for an interface marker the weighted mean translation and rotation of its
    /// nodes (the RBE3 rows of docs/theory.md §13.2), the frame rows of a frame attached to it.
    pub fn rows(&self, len: usize, scale_t: f64) -> Vec<Vec<f64>> {
        let mut rows = vec![vec![0.0; len]; 6];
        for (k, &n) in self.nodes.iter().enumerate() {
            for a in 0..3 {
                for c in 0..3 {
                    rows[a][3 * n + c] += scale_t * self.translation[k][(a, c)];
                    if let Some(r) = &self.rotation {
                        rows[3 + a][3 * n + c] += r[k][(a, c)];
                    }
                }
            }
        }
        rows
    }

    /// Appends `scale · ∂(J_pᵀ F + J_θᵀ T)/∂q` (global force F, torque T) at `offset`.
    pub fn push_load_tangent(
        &self,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        offset: usize,
        scale: f64,
        out: &mut Triplets,
    ) {
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let a = ep_rotation(&theta);
        let gb = ep_g_local(&theta);
        let (p, phi) = self.local(&q[7..]);
        let f = a.transpose() * force;
        let tau = a.transpose() * torque;
        let o = offset;
        // Q_θ = G_bᵀ (p × f + τ)
        let tt = euler_load_block(&gb, &p, &f, &tau);
        for k in 0..4 {
            for l in 0..4 {
                out.push(o + 3 + k, o + 3 + l, scale * tt[(k, l)]);
            }
        }
        let theta_f: Matrix4x3<f64> = gb.transpose() * (-skew(&f));
        let f_theta = skew(&f) * gb;
        for (&n, t) in self.nodes.iter().zip(&self.translation) {
            let tz = theta_f * t;
            let zt = t.transpose() * f_theta;
            push_block_4x3(out, o + 3, o + 7 + 3 * n, &tz, scale);
            push_block_3x4(out, o + 7 + 3 * n, o + 3, &zt, scale);
        }
        let Some(r) = &self.rotation else { return };
        if torque.iter().all(|x| *x == 0.0) {
            return;
        }
        let tl = exp_left_tangent(&phi);
        let r_theta = tl.transpose() * skew(&tau) * gb;
        let dt = left_tangent_transpose_rate(&phi, &tau);
        for (&n, rk) in self.nodes.iter().zip(r) {
            let zt = rk.transpose() * r_theta;
            push_block_3x4(out, o + 7 + 3 * n, o + 3, &zt, scale);
            let left = rk.transpose() * dt;
            for (&m, rl) in self.nodes.iter().zip(r) {
                let blk = left * rl;
                for i in 0..3 {
                    for j in 0..3 {
                        out.push(o + 7 + 3 * n + i, o + 7 + 3 * m + j, scale * blk[(i, j)]);
                    }
                }
            }
        }
    }
}

impl FloatingMarker for MarkerGeom {
    fn point(&self) -> Vector3<f64> {
        self.point
    }
    fn orientation(&self) -> Matrix3<f64> {
        self.orientation
    }
    /// Σₖ Tₖ x_{nₖ} for a nodal field x (3n); `None` for a frame point (no blocks).
    fn translation(&self, x: &[f64]) -> Option<Vector3<f64>> {
        (!self.nodes.is_empty()).then(|| {
            self.nodes
                .iter()
                .zip(&self.translation)
                .fold(Vector3::zeros(), |acc, (&i, t)| acc + t * node(x, i))
        })
    }
    /// Σₖ Rₖ x_{nₖ}, `None` without rotation blocks.
    fn rotation(&self, x: &[f64]) -> Option<Vector3<f64>> {
        self.rotation.as_ref().map(|r| {
            self.nodes
                .iter()
                .zip(r)
                .fold(Vector3::zeros(), |acc, (&i, t)| acc + t * node(x, i))
        })
    }
    fn write_translation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize) {
        for (&n, t) in self.nodes.iter().zip(&self.translation) {
            out.view_mut((0, first + 3 * n), (3, 3)).copy_from(&(b * t));
        }
    }
    fn write_rotation_columns(&self, b: &Matrix3<f64>, out: &mut DMatrix<f64>, first: usize) {
        if let Some(r) = &self.rotation {
            for (&n, rk) in self.nodes.iter().zip(r) {
                out.view_mut((0, first + 3 * n), (3, 3))
                    .copy_from(&(b * rk));
            }
        }
    }
}

fn push_block_4x3(out: &mut Triplets, row: usize, col: usize, b: &Matrix4x3<f64>, scale: f64) {
    for i in 0..4 {
        for j in 0..3 {
            out.push(row + i, col + j, scale * b[(i, j)]);
        }
    }
}

fn push_block_3x4(out: &mut Triplets, row: usize, col: usize, b: &Matrix3x4<f64>, scale: f64) {
    for i in 0..3 {
        for j in 0..4 {
            out.push(row + i, col + j, scale * b[(i, j)]);
        }
    }
}
