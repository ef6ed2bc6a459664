//! The frame part of the exact elastic tangent of the co-rotated kernel.
//!
//! U(R) = ½ yᵀ K y with y_b = Aᵀ (R_b − τ_b r_c) − ȳ_b and A = polar(H), H = Σ_b R_b c_bᵀ = J_H R.
//! Read U as F(R, H) with A a function of H alone; then (K annihilating rigid translations)
//!
//! ```text
//!   ∂²U/∂R² = A_bd K A_bdᵀ + X D J_H + J_Hᵀ Dᵀ Xᵀ + J_Hᵀ Y J_H = A_bd K A_bdᵀ + V C Vᵀ,
//!   V = [J_Hᵀ | X] (3N × 12),   C = [Y Dᵀ; D 0] (12 × 12),
//! ```
//!
//! with D = ∂φ/∂H (3 × 9: the body-axes rotation of A, φ₁ = T_m⁻¹ axial(AᵀdH − dHᵀA)),
//! X = Πᵀ (A_bd K P_p − [A z_b~]_b) (3N × 3: P_p = [p_b~]_b, z = K y, Πᵀ v_k = v_k −
//! ρ_k Σ_b τ_b v_b) and Y = ∂²F/∂H² = Dᵀ G D + ∂²(μ·φ₂)/∂H²,
//! G = P_pᵀ K P_p + Σ_b (½ (z_b p_bᵀ + p_b z_bᵀ) − (z_b·p_b) I), μ = Σ_b z_b × p_b, where φ₂ is
//! the second-order part of the rotation: T_m φ₂ = −axial(φ₁~E − (φ₁~E)ᵀ) + ½ axial(φ₁~²S −
//! (φ₁~²S)ᵀ), E = AᵀdH. The rotated stiffness A_bd K A_bdᵀ is what the iteration matrix holds;
//! V C Vᵀ is dense but of rank ≤ 12, O(strain) and is what slows Newton when it is left out.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::{axial_of_difference, Corotated, StiffnessOperator, TripletModel};
use crate::rotation::skew;

/// Rank of the frame term per body: 9 (J_H) + 3 (X).
const FRAME_RANK: usize = 12;

/// Unit matrix of the H entry `h` (row h / 3, column h % 3).
fn unit(h: usize) -> Matrix3<f64> {
    let mut e = Matrix3::zeros();
    e[(h / 3, h % 3)] = 1.0;
    e
}

fn triplet(x: &[f64], b: usize) -> Vector3<f64> {
    Vector3::new(x[3 * b], x[3 * b + 1], x[3 * b + 2])
}

impl TripletModel {
    /// The frame term of the elastic tangent at the triplets `r` (3N): (V, C) with
    /// ∂²U/∂R² = A_bd K A_bdᵀ + V C Vᵀ, V: 3N × [`FRAME_RANK`], C symmetric \[N/m per unit of
    /// the V columns\]. Costs three stiffness products.
    pub fn frame_tangent(
        &self,
        r: &[f64],
        k: &dyn StiffnessOperator,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let c = self.corotate(r);
        let n = self.len();
        let mut z = vec![0.0; 3 * n];
        k.apply_stiffness(&c.displacement, &mut z);
        let a = c.frame.rotation;
        let at = a.transpose();
        // D: φ₁ for each of the nine H directions
        let d: Vec<Vector3<f64>> = (0..9)
            .map(|h| c.frame.t_inv * axial_of_difference(&(at * unit(h))))
            .collect();
        // P_p columns and K P_p
        let mut pp = vec![vec![0.0; 3 * n]; 3];
        for (m, col) in pp.iter_mut().enumerate() {
            let e = Vector3::ith(m, 1.0);
            for (b, p) in c.local.iter().enumerate() {
                col[3 * b..3 * b + 3].copy_from_slice(p.cross(&e).as_slice());
            }
        }
        let kp: Vec<Vec<f64>> = pp
            .iter()
            .map(|col| {
                let mut out = vec![0.0; 3 * n];
                k.apply_stiffness(col, &mut out);
                out
            })
            .collect();
        let mut v = DMatrix::zeros(3 * n, FRAME_RANK);
        for h in 0..9 {
            let (i, j) = (h / 3, h % 3);
            for b in 0..n {
                v[(3 * b + i, h)] = self.weights[b][j];
            }
        }
        for m in 0..3 {
            let e = Vector3::ith(m, 1.0);
            let mut col = vec![Vector3::zeros(); n];
            let mut carried = Vector3::zeros();
            for (b, cb) in col.iter_mut().enumerate() {
                let x = a * (triplet(&kp[m], b) - triplet(&z, b).cross(&e));
                carried += x * self.translation[b];
                *cb = x;
            }
            for (b, x) in col.iter().enumerate() {
                let x = x - carried * self.centre[b];
                for i in 0..3 {
                    v[(3 * b + i, 9 + m)] = x[i];
                }
            }
        }
        let g = self.frame_curvature(&c, &z, &pp, &kp);
        let mu = c
            .local
            .iter()
            .enumerate()
            .fold(Vector3::zeros(), |s, (b, p)| s + triplet(&z, b).cross(p));
        let second = |e: &Matrix3<f64>| mu.dot(&second_order_rotation(&c, e));
        let mut cm = DMatrix::zeros(FRAME_RANK, FRAME_RANK);
        for i in 0..9 {
            for j in 0..9 {
                let quad = if i == j {
                    2.0 * second(&unit(i))
                } else {
                    second(&(unit(i) + unit(j))) - second(&unit(i)) - second(&unit(j))
                };
                cm[(i, j)] = d[i].dot(&(g * d[j])) + quad;
            }
            for m in 0..3 {
                cm[(i, 9 + m)] = d[i][m];
                cm[(9 + m, i)] = d[i][m];
            }
        }
        // symmetric by construction up to round-off of the polarisation
        let cs = (&cm + cm.transpose()) * 0.5;
        (v, cs)
    }

    /// G = P_pᵀ K P_p + Σ_b (½ (z_b p_bᵀ + p_b z_bᵀ) − (z_b·p_b) I): the Hessian of F in the
    /// body-axes rotation φ at φ = 0.
    fn frame_curvature(
        &self,
        c: &Corotated,
        z: &[f64],
        pp: &[Vec<f64>],
        kp: &[Vec<f64>],
    ) -> Matrix3<f64> {
        let mut g = Matrix3::zeros();
        for m in 0..3 {
            for l in 0..3 {
                g[(m, l)] = pp[m].iter().zip(&kp[l]).map(|(x, y)| x * y).sum::<f64>();
            }
        }
        for (b, p) in c.local.iter().enumerate() {
            let zb = triplet(z, b);
            g += (zb * p.transpose() + p * zb.transpose()) * 0.5 - Matrix3::identity() * zb.dot(p);
        }
        (g + g.transpose()) * 0.5
    }
}

/// φ₂(dH): the second-order part of the body-axes rotation of polar(H + dH) relative to A.
fn second_order_rotation(c: &Corotated, dh: &Matrix3<f64>) -> Vector3<f64> {
    let e = c.frame.rotation.transpose() * dh;
    let phi1 = c.frame.t_inv * axial_of_difference(&e);
    let w = skew(&phi1);
    c.frame.t_inv
        * (-axial_of_difference(&(w * e)) + axial_of_difference(&(w * w * c.frame.stretch)) * 0.5)
}
