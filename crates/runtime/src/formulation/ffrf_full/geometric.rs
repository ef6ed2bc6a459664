//! Geometric stiffening of the unreduced FFRF body by its inertial loads (docs/theory.md §5.7):
//! the full-order unit-case matrices K_G,c = H_c ⊗ I₃ of the body file's
//! `/geometric_stiffness_nodal` (docs/theory.md §13.11), on the body's nodal coordinates
//! q_r (K_G,c,r = Pᵀ K_G,c P with rigid or clamped faces, docs/theory.md §5.5), combined at run
//! time exactly as the reduced body combines its projected ones (docs/theory.md §6.5, §6.6):
//!
//!   r_f += Σ_c λ_c(ω) K_G,c q_r                 (centrifugal, ω = G_b(θ) θ̇)
//!        + Σ_k α_k K_G,α_k q_r + Σ_k a_k K_G,a_k q_r   (`"all"`: α = G_b θ̈, a = Aᵀ(r̈₀ − g))
//!
//! with the exact tangents of the centrifugal part and the mass block N of the acceleration
//! part.

use flexbody_io::body::{Csr, NodalGeometricStiffness};
use nalgebra::{DMatrix, Matrix3x4, Vector3, Vector4};

use super::faces::FaceMap;
use super::sparse::SparseMatrix;
use crate::formulation::ffrf::geometric::{load_factor_gradient, load_factors, CENTRIFUGAL_CASES};
use crate::formulation::ffrf::geometric_accel::{
    load_factors as acceleration_factors, ACCELERATION_CASES,
};
use crate::formulation::Triplets;
use crate::rotation::{ep_g_local, ep_rotation};

/// Unit-case matrices on the nodal coordinates q_r sharing one compressed-row pattern:
/// `values[e * cases + c]` is entry e of case c. `field`: the scalar n × n form, applied as
/// H ⊗ I₃ (no rigid or clamped faces); otherwise the 3n_r × 3n_r matrices Pᵀ (H ⊗ I₃) P.
#[derive(Debug, Clone)]
pub struct CaseMatrices {
    field: bool,
    n: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    values: Vec<f64>,
    cases: usize,
}

impl CaseMatrices {
    /// The cases `matrices` (scalar n × n each, n = `n_nodes`) on the coordinates of `faces`;
    /// an error text if a case is malformed or the cases do not share one pattern.
    fn new(matrices: &[Csr], faces: &FaceMap, n_nodes: usize) -> Result<CaseMatrices, String> {
        let field = faces.is_identity();
        let mut all = Vec::with_capacity(matrices.len());
        for (c, m) in matrices.iter().enumerate() {
            let what = format!("/geometric_stiffness_nodal case {c}");
            let s = SparseMatrix::from_csr(m.clone(), n_nodes, &what)?;
            let s = if field {
                s
            } else {
                faces.reduce_matrix(
                    s.entries()
                        .flat_map(|(i, j, v)| (0..3).map(move |d| (3 * i + d, 3 * j + d, v))),
                )
            };
            all.push(s);
        }
        let first = all
            .first()
            .ok_or("/geometric_stiffness_nodal has no cases")?;
        let (indptr, indices, _) = first.parts();
        let (indptr, indices) = (indptr.to_vec(), indices.to_vec());
        let cases = all.len();
        let mut values = vec![0.0; indices.len() * cases];
        for (c, s) in all.iter().enumerate() {
            let (p, i, v) = s.parts();
            if p != indptr.as_slice() || i != indices.as_slice() {
                return Err(format!(
                    "/geometric_stiffness_nodal: case {} does not have the pattern of case {} \
                     (the cases of one body share one node graph; rewrite the file with \
                     `reduce … --for ffrf-full --geometric-stiffness`)",
                    flexbody_io::body::GEOMETRIC_CASES[c],
                    flexbody_io::body::GEOMETRIC_CASES[0]
                ));
            }
            for (e, x) in v.iter().enumerate() {
                values[e * cases + c] = *x;
            }
        }
        Ok(CaseMatrices {
            field,
            n: first.order(),
            indptr,
            indices,
            values,
            cases,
        })
    }

    /// `out` += Σ_c λ_c A_c x (x, out: the nodal coordinates q_r).
    fn add_combined_times(&self, lambda: &[f64], x: &[f64], out: &mut [f64]) {
        if lambda.iter().all(|l| *l == 0.0) {
            return;
        }
        let c = self.cases;
        for i in 0..self.n {
            let mut acc = [0.0; 3];
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k];
                let h: f64 = self.values[k * c..(k + 1) * c]
                    .iter()
                    .zip(lambda)
                    .map(|(v, l)| v * l)
                    .sum();
                if self.field {
                    for (d, a) in acc.iter_mut().enumerate() {
                        *a += h * x[3 * j + d];
                    }
                } else {
                    acc[0] += h * x[j];
                }
            }
            if self.field {
                for (d, a) in acc.iter().enumerate() {
                    out[3 * i + d] += a;
                }
            } else {
                out[i] += acc[0];
            }
        }
    }

    /// The columns A_c x of every case (one vector per case).
    fn case_products(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let mut out = vec![vec![0.0; x.len()]; self.cases];
        let mut unit = vec![0.0; self.cases];
        for (c, o) in out.iter_mut().enumerate() {
            unit.iter_mut().for_each(|u| *u = 0.0);
            unit[c] = 1.0;
            self.add_combined_times(&unit, x, o);
        }
        out
    }

    /// Appends `scale` Σ_c λ_c A_c at row and column `offset` (the first nodal coordinate).
    fn push_combined(&self, lambda: &[f64], scale: f64, offset: usize, out: &mut Triplets) {
        let c = self.cases;
        for i in 0..self.n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k];
                let h: f64 = self.values[k * c..(k + 1) * c]
                    .iter()
                    .zip(lambda)
                    .map(|(v, l)| v * l)
                    .sum::<f64>()
                    * scale;
                if self.field {
                    for d in 0..3 {
                        out.push(offset + 3 * i + d, offset + 3 * j + d, h);
                    }
                } else {
                    out.push(offset + i, offset + j, h);
                }
            }
        }
    }
}

/// The six case columns `cols` (six vectors of one length) as rows of six values.
fn by_rows(cols: &[Vec<f64>]) -> Vec<[f64; 6]> {
    let n = cols.first().map_or(0, Vec::len);
    (0..n)
        .map(|r| std::array::from_fn(|k| cols[k][r]))
        .collect()
}

/// The geometric stiffening of an `ffrf-full` body: the centrifugal cases always, the
/// acceleration cases with `geometric_stiffness = "all"`.
#[derive(Debug, Clone)]
pub struct NodalStiffening {
    centrifugal: CaseMatrices,
    acceleration: Option<CaseMatrices>,
}

/// The body-axes angular velocity ω = G_b(θ) θ̇ of coordinates q and rates v \[rad/s\].
fn omega(q: &[f64], v: &[f64]) -> Vector3<f64> {
    ep_g_local(&Vector4::new(q[3], q[4], q[5], q[6])) * Vector4::new(v[3], v[4], v[5], v[6])
}

impl NodalStiffening {
    /// The term from the body file's `data` on the nodal coordinates of `faces` (`n_nodes`
    /// nodes); with `accelerations` also the six acceleration cases. An error text if the part
    /// is malformed.
    pub fn new(
        data: &NodalGeometricStiffness,
        faces: &FaceMap,
        n_nodes: usize,
        accelerations: bool,
    ) -> Result<NodalStiffening, String> {
        let cases = CENTRIFUGAL_CASES + ACCELERATION_CASES;
        if data.matrices.len() != cases {
            return Err(format!(
                "/geometric_stiffness_nodal holds {} cases; expected {cases}",
                data.matrices.len()
            ));
        }
        let centrifugal = CaseMatrices::new(&data.matrices[..CENTRIFUGAL_CASES], faces, n_nodes)?;
        let acceleration = match accelerations {
            true => Some(CaseMatrices::new(
                &data.matrices[CENTRIFUGAL_CASES..],
                faces,
                n_nodes,
            )?),
            false => None,
        };
        Ok(NodalStiffening {
            centrifugal,
            acceleration,
        })
    }

    /// True if the acceleration cases are on (`"all"`).
    pub fn has_accelerations(&self) -> bool {
        self.acceleration.is_some()
    }

    /// True if the centrifugal stiffness Σ λ_c(ω) K_G,c is not zero at (q, v): the frame spins.
    pub fn spins(&self, q: &[f64], v: &[f64]) -> bool {
        omega(q, v) != Vector3::zeros()
    }

    /// `out` (q_r rows) −= Σ_c λ_c(ω) K_G,c q_r, and with the acceleration cases
    /// += Σ_k (Aᵀ g)_k K_G,a_k q_r (the gravity part of −N q̈ − …, a force): the term's part of
    /// the body's forces f(q, q̇).
    pub fn add_forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        let qr = &q[7..];
        let mut r = vec![0.0; qr.len()];
        self.centrifugal
            .add_combined_times(&load_factors(&omega(q, v)), qr, &mut r);
        for (o, x) in out.iter_mut().zip(&r) {
            *o -= x;
        }
        if let Some(acc) = &self.acceleration {
            // f += Σ_k λ_k K_k q_r with λ = (0, Aᵀ g): the residual at q̈ = 0, negated
            let theta = Vector4::new(q[3], q[4], q[5], q[6]);
            let lambda = acceleration_factors(&theta, &[0.0; 7], &-gravity);
            acc.add_combined_times(&lambda, qr, out);
        }
    }

    /// `out` (q_r rows) += N a = Σ_k λ_k(a) K_G,k q_r with λ = (G_b a_θ, Aᵀ a_t): the
    /// acceleration cases' block of the generalized mass times the acceleration `a` (nothing
    /// without them).
    pub fn add_mass_times(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        let Some(acc) = &self.acceleration else {
            return;
        };
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let lambda = acceleration_factors(&theta, a, &Vector3::zeros());
        acc.add_combined_times(&lambda, &q[7..], out);
    }

    /// Appends `scale` N (rows of q_r, columns r₀ and θ; docs/theory.md §6.6):
    /// N_fr₀ = B_a Aᵀ, N_fθ = B_α G_b(θ), B = [K_G,k q_r] (n_r × 3); nothing without the
    /// acceleration cases.
    pub fn push_mass(&self, q: &[f64], scale: f64, offset: usize, out: &mut Triplets) {
        let Some(acc) = &self.acceleration else {
            return;
        };
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let cols = acc.case_products(&q[7..]);
        let at = ep_rotation(&theta).transpose();
        let gb = ep_g_local(&theta);
        for (r, row) in by_rows(&cols).iter().enumerate() {
            let b_alpha = Vector3::new(row[0], row[1], row[2]);
            let b_a = Vector3::new(row[3], row[4], row[5]);
            let n_r = at.transpose() * b_a; // (B_a Aᵀ)_r = (A b_a)ᵀ
            let n_t = gb.transpose() * b_alpha;
            for k in 0..3 {
                out.push(offset + 7 + r, offset + k, scale * n_r[k]);
            }
            for k in 0..4 {
                out.push(offset + 7 + r, offset + 3 + k, scale * n_t[k]);
            }
        }
    }

    /// Appends c_k K + c_d C of the centrifugal term (docs/theory.md §5.7, as docs/theory.md §6.5):
    /// K_ff += Σ λ_c K_G,c; K_fθ += D (−G_b(θ̇)); C_fθ̇ += D G_b(θ), with
    /// D = Σ_c (K_G,c q_r) ⊗ ∂λ_c/∂ω (n_r × 3). The acceleration cases' q-tangent is not
    /// included (it depends on q̈ and g, docs/theory.md §6.6, §18.14).
    pub fn push_tangent(
        &self,
        q: &[f64],
        v: &[f64],
        [c_d, c_k]: [f64; 2],
        offset: usize,
        out: &mut Triplets,
    ) {
        let w = omega(q, v);
        if w == Vector3::zeros() {
            return; // λ and ∂λ/∂ω vanish
        }
        if c_k != 0.0 {
            self.centrifugal
                .push_combined(&load_factors(&w), c_k, offset + 7, out);
        }
        let theta = Vector4::new(q[3], q[4], q[5], q[6]);
        let theta_dot = Vector4::new(v[3], v[4], v[5], v[6]);
        let grad = load_factor_gradient(&w);
        if grad.iter().all(|g| g.iter().all(|x| *x == 0.0)) {
            return;
        }
        let cols = self.centrifugal.case_products(&q[7..]);
        let kt: Matrix3x4<f64> = -ep_g_local(&theta_dot) * c_k + ep_g_local(&theta) * c_d;
        for (r, row) in by_rows(&cols).iter().enumerate() {
            let mut d = Vector3::zeros();
            for (x, g) in row.iter().zip(&grad) {
                d += Vector3::from(*g) * *x;
            }
            let row = kt.transpose() * d;
            for k in 0..4 {
                out.push(offset + 7 + r, offset + 3 + k, row[k]);
            }
        }
    }

    /// The dense form of [`NodalStiffening::push_tangent`] for stiffness (c_k = 1) and damping
    /// (c_d = 1).
    pub fn add_tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        for (coeffs, m) in [([0.0, 1.0], stiffness), ([1.0, 0.0], damping)] {
            let mut t = Triplets::new();
            self.push_tangent(q, v, coeffs, 0, &mut t);
            for ((&i, &j), &x) in t.rows.iter().zip(&t.cols).zip(&t.vals) {
                m[(i, j)] += x;
            }
        }
    }
}
