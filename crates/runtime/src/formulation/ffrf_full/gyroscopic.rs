//! The nodal gyroscopic block of an `ffrf-full` body, `c_d Pᵀ (M_s ⊗ 2 w~) P`
//! (docs/theory.md §5.6), as an operator: the part of the nodal Newton block that depends on the
//! body-frame angular velocity w, left out of the constant S₀ and solved by iterating with S₀'s
//! factor (docs/theory.md §16.12).

use std::sync::Arc;

use nalgebra::Vector3;

use super::faces::FaceMap;
use super::sparse::SparseMatrix;
use crate::formulation::BlockCorrection;

/// The constant pieces of the nodal gyroscopic product: the scalar mass M_s (n×n, kg) and the
/// face map P (rigid and clamped faces, docs/theory.md §5.5).
#[derive(Debug)]
pub struct NodalGyroscopic {
    mass_s: SparseMatrix,
    faces: FaceMap,
    n_nodes: usize,
}

impl NodalGyroscopic {
    /// The operator of a body with scalar mass `mass_s` (n nodes) and face map `faces`.
    pub fn new(mass_s: SparseMatrix, faces: FaceMap, n_nodes: usize) -> NodalGyroscopic {
        NodalGyroscopic {
            mass_s,
            faces,
            n_nodes,
        }
    }

    /// Adds `Pᵀ (M_s ⊗ u~) P x` to `out` (x, out: the reduced nodal coordinates q_r; u in
    /// rad/s times the caller's scale). `(M_s ⊗ u~) y = u × (M_s ⊗ I₃) y` node by node, since
    /// u~ acts on each node's triple and M_s mixes the nodes.
    pub fn add_times(&self, u: &Vector3<f64>, x: &[f64], out: &mut [f64]) {
        let n3 = 3 * self.n_nodes;
        let mut z = vec![0.0; n3];
        if self.faces.is_identity() {
            self.mass_s.times_field(x, &mut z);
        } else {
            let mut xf = vec![0.0; n3];
            self.faces.expand(x, &mut xf);
            self.mass_s.times_field(&xf, &mut z);
        }
        for zi in z.chunks_exact_mut(3) {
            let y = u.cross(&Vector3::new(zi[0], zi[1], zi[2]));
            zi.copy_from_slice(y.as_slice());
        }
        if self.faces.is_identity() {
            out.iter_mut().zip(&z).for_each(|(o, y)| *o += y);
        } else {
            let mut r = vec![0.0; out.len()];
            self.faces.contract(&z, &mut r);
            out.iter_mut().zip(&r).for_each(|(o, y)| *o += y);
        }
    }
}

/// The gyroscopic part `E = c_d Pᵀ (M_s ⊗ 2 w~) P` of the nodal Newton block at one state,
/// with its bound against `S₀ ⪰ c_m Pᵀ M̄ P`: `‖S₀^(−1/2) E S₀^(−1/2)‖₂ ≤ 2 |c_d| |w| / c_m`
/// (docs/theory.md §16.12).
#[derive(Debug)]
pub struct GyroscopicCorrection {
    op: Arc<NodalGyroscopic>,
    /// 2 c_d w (rad/s · s = dimensionless per unit c_m).
    u: Vector3<f64>,
    bound: f64,
}

impl GyroscopicCorrection {
    /// The correction for the body-frame angular velocity `w` (rad/s) and the coefficients
    /// `c_m` (of the mass, > 0) and `c_d` (of the damping and gyroscopic terms, s).
    pub fn new(op: Arc<NodalGyroscopic>, w: Vector3<f64>, c_m: f64, c_d: f64) -> Self {
        let u = w * (2.0 * c_d);
        let bound = u.norm() / c_m.abs();
        GyroscopicCorrection { op, u, bound }
    }
}

impl BlockCorrection for GyroscopicCorrection {
    fn add_times(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        self.op.add_times(&(self.u * scale), x, out);
    }

    fn bound(&self) -> f64 {
        self.bound
    }
}
