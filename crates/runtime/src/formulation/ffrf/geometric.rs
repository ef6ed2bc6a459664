//! Centrifugal geometric stiffening of a reduced FFRF body (docs/theory.md §6.5): the modal
//! force −Σ_c λ_c(ω) K_G,c ζ of the six centrifugal unit load cases of the body file
//! (`/geometric_stiffness`, docs/theory.md §13.11), with the load factors
//! λ = (ω_x², ω_y², ω_z², ω_yω_z, ω_xω_z, ω_xω_y) of the frame's angular velocity ω = G_b(θ) θ̇
//! in body axes, and its exact tangents.

use flexbody_io::body::GeometricStiffnessData;
use nalgebra::{DMatrix, Matrix3x4, Vector3, Vector4};

use crate::rotation::ep_g_local;

/// Number of centrifugal cases (the first six of the file's twelve).
pub const CENTRIFUGAL_CASES: usize = 6;

/// The six centrifugal modal geometric stiffnesses K_G,c (m × m each, N/m per (rad/s)²).
#[derive(Debug, Clone)]
pub struct CentrifugalStiffening {
    matrices: Vec<DMatrix<f64>>,
}

/// Load factors λ_c(ω) of the centrifugal cases (rad²/s²).
pub fn load_factors(w: &Vector3<f64>) -> [f64; CENTRIFUGAL_CASES] {
    [
        w[0] * w[0],
        w[1] * w[1],
        w[2] * w[2],
        w[1] * w[2],
        w[0] * w[2],
        w[0] * w[1],
    ]
}

/// ∂λ_c/∂ω (row c, rad/s).
pub(crate) fn load_factor_gradient(w: &Vector3<f64>) -> [[f64; 3]; CENTRIFUGAL_CASES] {
    [
        [2.0 * w[0], 0.0, 0.0],
        [0.0, 2.0 * w[1], 0.0],
        [0.0, 0.0, 2.0 * w[2]],
        [0.0, w[2], w[1]],
        [w[2], 0.0, w[0]],
        [w[1], w[0], 0.0],
    ]
}

/// `out` += Σ_c λ_c K_c ζ over the column-major m × m matrices `matrices` (axpys over
/// contiguous columns; cases with λ_c = 0 skipped).
pub(super) fn add_combined_product(
    matrices: &[DMatrix<f64>],
    lambda: &[f64],
    zeta: &[f64],
    out: &mut [f64],
) {
    let m = zeta.len();
    for (kc, &l) in matrices.iter().zip(lambda) {
        if l == 0.0 {
            continue;
        }
        for (col, z) in kc.as_slice().chunks_exact(m).zip(zeta) {
            let lz = l * z;
            for (o, k) in out[..m].iter_mut().zip(col) {
                *o += lz * k;
            }
        }
    }
}

impl CentrifugalStiffening {
    /// The centrifugal cases of `data` cut to the leading `m` modes; an error text if the file's
    /// matrices have fewer modes.
    pub fn from_data(data: &GeometricStiffnessData, m: usize) -> Result<Self, String> {
        if data.n_modes < m || data.matrices.len() < CENTRIFUGAL_CASES {
            return Err(format!(
                "/geometric_stiffness holds {} cases for {} modes; the body uses {m} modes",
                data.matrices.len(),
                data.n_modes
            ));
        }
        let lead = data.leading(m);
        Ok(CentrifugalStiffening {
            matrices: lead.matrices[..CENTRIFUGAL_CASES]
                .iter()
                .map(|a| DMatrix::from_row_slice(m, m, a))
                .collect(),
        })
    }

    /// Σ_c λ_c(ω) K_G,c (m × m) for the body-axes angular velocity `w` \[rad/s\].
    pub fn combined(&self, w: &Vector3<f64>) -> DMatrix<f64> {
        let lambda = load_factors(w);
        let m = self.matrices[0].nrows();
        let mut k = DMatrix::zeros(m, m);
        for (kc, l) in self.matrices.iter().zip(lambda) {
            if l != 0.0 {
                k += kc * l;
            }
        }
        k
    }

    /// `out` += Σ_c λ_c(ω) K_G,c ζ (the stiffening part of the residual; the force is its
    /// negative) for the body-axes angular velocity `w`.
    pub fn add_product(&self, w: &Vector3<f64>, zeta: &[f64], out: &mut [f64]) {
        add_combined_product(&self.matrices, &load_factors(w), zeta, out);
    }

    /// Adds the tangents of the force −Σ λ_c(ω) K_G,c ζ, ω = G_b(θ) θ̇, to the body's
    /// stiffness K = −∂f/∂q and damping C = −∂f/∂q̇ (q = [r₀, θ, ζ], rows and columns of ζ from
    /// 7): K_ζζ += Σ λ_c K_G,c; K_ζθ += Σ_c (K_G,c ζ) ∂λ_c/∂ω · (−G_b(θ̇));
    /// C_ζθ̇ += Σ_c (K_G,c ζ) ∂λ_c/∂ω · G_b(θ).
    pub fn add_tangent(
        &self,
        theta: &Vector4<f64>,
        theta_dot: &Vector4<f64>,
        zeta: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        let gb: Matrix3x4<f64> = ep_g_local(theta);
        let w = gb * theta_dot;
        let m = zeta.len();
        let kc = self.combined(&w);
        let mut sk = stiffness.view_mut((7, 7), (m, m));
        sk += &kc;
        // ∂(Σ λ_c K_c ζ)/∂ω, m × 3
        let grad = load_factor_gradient(&w);
        let mut d_w = DMatrix::<f64>::zeros(m, 3);
        let z = nalgebra::DVector::from_column_slice(zeta);
        for (k, g) in self.matrices.iter().zip(grad) {
            if g.iter().all(|x| *x == 0.0) {
                continue;
            }
            let kz = k * &z;
            for (d, gd) in g.iter().enumerate() {
                if *gd != 0.0 {
                    d_w.column_mut(d).axpy(*gd, &kz, 1.0);
                }
            }
        }
        let dw_dtheta = -ep_g_local(theta_dot);
        let k_theta = &d_w * dw_dtheta;
        let c_theta = &d_w * gb;
        for r in 0..m {
            for k in 0..4 {
                stiffness[(7 + r, 3 + k)] += k_theta[(r, k)];
                damping[(7 + r, 3 + k)] += c_theta[(r, k)];
            }
        }
    }
}
