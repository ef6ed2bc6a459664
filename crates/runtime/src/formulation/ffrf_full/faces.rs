//! Rigid (RBE2) faces and clamped frame faces of the unreduced FFRF body by elimination
//! (docs/theory.md §5.5): the nodal deformation is qf = P q_r with
//!
//! * a free node: its own three coordinates (a block of q_r);
//! * a node j of a rigid face B: qf_j = t_B + θ_B × r_j, r_j = x̄_j − p_B, with the face's six
//!   master coordinates (t_B, θ_B) as two blocks of q_r (the MSC Nastran RBE2 definition: the
//!   dependent DOFs follow the rigid motion of the independent grid);
//! * a node of the face the frame is attached to, or of a clamped node set: qf_j = 0.
//!
//! Every block of q_r has three coordinates, so the body's coordinate layout [r0, θ, q_r] keeps
//! the shape of the nodal one. With no rigid and no clamped face P is the identity and nothing
//! is mapped.

use nalgebra::{Matrix3, Vector3};

use super::nodal::node;
use super::sparse::SparseMatrix;
use crate::formulation::Triplets;
use crate::rotation::skew;

/// How one mesh node's deformation follows q_r.
#[derive(Debug, Clone, Copy, PartialEq)]
enum NodeMap {
    /// Its own block (index of the 3-block in q_r).
    Free(usize),
    /// Zero deformation (frame face or clamped set).
    Clamped,
    /// Rigid face: qf = t + θ × arm, t and θ the blocks `t` and `t + 1`.
    Rigid { t: usize, arm: Vector3<f64> },
}

/// A rigid face: node indices, reference point \[m\], name.
#[derive(Debug, Clone)]
pub struct RigidFace {
    /// Interface name.
    pub name: String,
    /// Mesh nodes of the face.
    pub nodes: Vec<usize>,
    /// Reference point p_B (body frame) \[m\].
    pub point: Vector3<f64>,
}

/// The linear map qf = P q_r of a body with rigid and clamped faces.
#[derive(Debug, Clone)]
pub struct FaceMap {
    map: Vec<NodeMap>,
    n_blocks: usize,
    identity: bool,
    /// First block of each rigid face's master coordinates, with the face's reference point.
    masters: Vec<(usize, Vector3<f64>)>,
}

impl FaceMap {
    /// The map of the nodes at `xbar` (3n, body frame \[m\]) with the faces `rigid` (RBE2,
    /// rigid) and the nodes `clamped` (zero deformation). Errors name a node that is in two
    /// faces.
    pub fn new(xbar: &[f64], rigid: &[RigidFace], clamped: &[usize]) -> Result<FaceMap, String> {
        let n = xbar.len() / 3;
        let mut owner: Vec<Option<String>> = vec![None; n];
        let mut map = vec![NodeMap::Free(0); n];
        let mut claim = |i: usize, who: &str, how: NodeMap| -> Result<(), String> {
            if i >= n {
                return Err(format!(
                    "{who}: node {i} is not a mesh node (0 … {})",
                    n - 1
                ));
            }
            if let Some(o) = &owner[i] {
                return Err(format!(
                    "node {i} is in both {o} and {who}; a node can follow only one rigid face"
                ));
            }
            owner[i] = Some(who.to_string());
            map[i] = how;
            Ok(())
        };
        for &i in clamped {
            claim(i, "the frame's clamped nodes", NodeMap::Clamped)?;
        }
        for (k, f) in rigid.iter().enumerate() {
            for &i in &f.nodes {
                let arm = Vector3::new(0.0, 0.0, 0.0);
                claim(
                    i,
                    &format!("rigid face '{}'", f.name),
                    NodeMap::Rigid { t: k, arm },
                )?;
            }
        }
        let mut n_blocks = 0;
        for (i, m) in map.iter_mut().enumerate() {
            if *m == NodeMap::Free(0) && owner[i].is_none() {
                *m = NodeMap::Free(n_blocks);
                n_blocks += 1;
            }
        }
        let mut masters = Vec::with_capacity(rigid.len());
        for f in rigid {
            masters.push((n_blocks, f.point));
            n_blocks += 2;
        }
        for (i, m) in map.iter_mut().enumerate() {
            if let NodeMap::Rigid { t, arm } = m {
                let (first, p) = masters[*t];
                *arm = node(xbar, i) - p;
                *t = first;
            }
        }
        let identity = rigid.is_empty() && clamped.is_empty();
        Ok(FaceMap {
            map,
            n_blocks,
            identity,
            masters,
        })
    }

    /// True if qf = q_r (no rigid or clamped face).
    pub fn is_identity(&self) -> bool {
        self.identity
    }

    /// Number of reduced coordinates 3 · blocks.
    pub fn n_reduced(&self) -> usize {
        3 * self.n_blocks
    }

    /// qf = P q_r (3n from 3 n_blocks).
    pub fn expand(&self, qr: &[f64], qf: &mut [f64]) {
        for (i, m) in self.map.iter().enumerate() {
            let u = Self::follow(*m, qr);
            qf[3 * i..3 * i + 3].copy_from_slice(u.as_slice());
        }
    }

    /// Node i's three entries of qf = P q_r alone \[m\] (the same values as
    /// [`FaceMap::expand`]; q_r itself when P is the identity).
    pub fn node_of(&self, qr: &[f64], i: usize) -> Vector3<f64> {
        if self.identity {
            return node(qr, i);
        }
        Self::follow(self.map[i], qr)
    }

    /// The deformation of a node mapped by `m` from q_r.
    #[inline(always)]
    fn follow(m: NodeMap, qr: &[f64]) -> Vector3<f64> {
        match m {
            NodeMap::Free(b) => node(qr, b),
            NodeMap::Clamped => Vector3::zeros(),
            NodeMap::Rigid { t, arm } => node(qr, t) + node(qr, t + 1).cross(&arm),
        }
    }

    /// out = Pᵀ f (3 n_blocks from 3n).
    pub fn contract(&self, f: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        for (i, m) in self.map.iter().enumerate() {
            let fi = node(f, i);
            match *m {
                NodeMap::Free(b) => out[3 * b..3 * b + 3].copy_from_slice(fi.as_slice()),
                NodeMap::Clamped => {}
                NodeMap::Rigid { t, arm } => {
                    // ∂(θ × r)/∂θ = −r~, so the moment is (−r~)ᵀ f = r × f
                    let mom = arm.cross(&fi);
                    for c in 0..3 {
                        out[3 * t + c] += fi[c];
                        out[3 * (t + 1) + c] += mom[c];
                    }
                }
            }
        }
    }

    /// The reduced coordinates (and coefficients) that nodal DOF `3i + c` depends on.
    fn dof(&self, k: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let (i, c) = (k / 3, k % 3);
        match self.map[i] {
            NodeMap::Free(b) => out.push((3 * b + c, 1.0)),
            NodeMap::Clamped => {}
            NodeMap::Rigid { t, arm } => {
                out.push((3 * t + c, 1.0));
                let r = -skew(&arm);
                for d in 0..3 {
                    if r[(c, d)] != 0.0 {
                        out.push((3 * (t + 1) + d, r[(c, d)]));
                    }
                }
            }
        }
    }

    /// Appends Tᵀ-style transformed triplets: every entry (i, j, v) of `full` (coordinates
    /// [r0, θ, qf], rows/cols < 7 unchanged) becomes Σ P_ia P_jb v at (a, b) of [r0, θ, q_r],
    /// shifted by `offset`.
    pub fn push_transformed(&self, full: &Triplets, offset: usize, out: &mut Triplets) {
        let mut ri = Vec::new();
        let mut cj = Vec::new();
        for e in 0..full.len() {
            self.coordinate(full.rows[e], &mut ri);
            self.coordinate(full.cols[e], &mut cj);
            for &(a, pa) in &ri {
                for &(b, pb) in &cj {
                    out.push(offset + a, offset + b, pa * pb * full.vals[e]);
                }
            }
        }
    }

    fn coordinate(&self, k: usize, out: &mut Vec<(usize, f64)>) {
        if k < 7 {
            out.clear();
            out.push((k, 1.0));
        } else {
            self.dof(k - 7, out);
            for x in out.iter_mut() {
                x.0 += 7;
            }
        }
    }

    /// Pᵀ A P of a nodal matrix A (3n×3n, entries `entries`) as a compressed-row matrix of
    /// order 3 n_blocks.
    pub fn reduce_matrix(
        &self,
        entries: impl Iterator<Item = (usize, usize, f64)>,
    ) -> SparseMatrix {
        let mut trip: Vec<(usize, usize, f64)> = Vec::new();
        let mut ri = Vec::new();
        let mut cj = Vec::new();
        for (i, j, v) in entries {
            self.dof(i, &mut ri);
            self.dof(j, &mut cj);
            for &(a, pa) in &ri {
                for &(b, pb) in &cj {
                    trip.push((a, b, pa * pb * v));
                }
            }
        }
        SparseMatrix::from_triplets(self.n_reduced(), trip)
    }

    /// The six rigid motions R_r in reduced coordinates, P R_r = [Φt, x̄~] (column k < 3: the
    /// translation e_k; k ≥ 3: d(x̄) = x̄ × e_{k−3}), or `None` if a node is clamped (a clamped
    /// body has no rigid motion in q_r, and its frame needs no rows).
    pub fn rigid_modes(&self, xbar: &[f64]) -> Option<Vec<Vec<f64>>> {
        let mut cols = vec![vec![0.0; self.n_reduced()]; 6];
        for (k, col) in cols.iter_mut().enumerate() {
            let mut e = Vector3::zeros();
            e[k % 3] = 1.0;
            let motion = |x: Vector3<f64>| if k < 3 { e } else { x.cross(&e) };
            for (i, m) in self.map.iter().enumerate() {
                if let NodeMap::Free(b) = *m {
                    col[3 * b..3 * b + 3].copy_from_slice(motion(node(xbar, i)).as_slice());
                } else if *m == NodeMap::Clamped {
                    return None;
                }
            }
            for &(t, p) in &self.masters {
                col[3 * t..3 * t + 3].copy_from_slice(motion(p).as_slice());
                let rot = if k < 3 { Vector3::zeros() } else { -e };
                col[3 * (t + 1)..3 * (t + 1) + 3].copy_from_slice(rot.as_slice());
            }
        }
        Some(cols)
    }

    /// The reduced blocks (with 3×3 factors) that node `i`'s deformation is made of:
    /// qf_i = Σ F_k q_r,block_k.
    pub fn node_blocks(&self, i: usize) -> Vec<(usize, Matrix3<f64>)> {
        match self.map[i] {
            NodeMap::Free(b) => vec![(b, Matrix3::identity())],
            NodeMap::Clamped => Vec::new(),
            NodeMap::Rigid { t, arm } => vec![(t, Matrix3::identity()), (t + 1, -skew(&arm))],
        }
    }
}
