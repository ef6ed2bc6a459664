//! Geometric stiffening of a reduced FFRF body by the frame's accelerations and gravity
//! (docs/theory.md §6.6): the six unit load cases `alpha_x … accel_z` of the body file
//! (`/geometric_stiffness`, docs/theory.md §13.11) combined with the load factors
//! λ = (α, a), α = G_b(θ) θ̈ the frame's angular acceleration and a = Aᵀ(r̈₀ − g) the frame
//! origin's acceleration minus gravity, both in body axes. The residual term
//! Σ_k λ_k K_G,k ζ is linear in q̈: its q̈ part is a non-symmetric block N(q, ζ) of the
//! generalized mass (rows ζ, columns r₀ and θ), its gravity part a force.

use flexbody_io::body::GeometricStiffnessData;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x4, Vector3, Vector4};

use super::geometric::{add_combined_product, CENTRIFUGAL_CASES};
use crate::rotation::{ep_g_local, ep_rotation};

/// Number of acceleration cases (angular x, y, z, then translational x, y, z).
pub const ACCELERATION_CASES: usize = 6;

/// The six acceleration modal geometric stiffnesses K_G,k (m × m each): the first three in
/// N/m per rad/s², the last three in N/m per m/s².
#[derive(Debug, Clone)]
pub struct AccelerationStiffening {
    matrices: Vec<DMatrix<f64>>,
}

/// The frame's accelerations seen by the unit cases: α = G_b(θ) θ̈ \[rad/s²\] and
/// a = Aᵀ(r̈₀ − g) \[m/s²\], body axes (docs/theory.md §6.6).
pub fn load_factors(
    theta: &Vector4<f64>,
    acc: &[f64],
    gravity: &Vector3<f64>,
) -> [f64; ACCELERATION_CASES] {
    let alpha = ep_g_local(theta) * Vector4::new(acc[3], acc[4], acc[5], acc[6]);
    let r_dd = Vector3::new(acc[0], acc[1], acc[2]);
    let a = ep_rotation(theta).transpose() * (r_dd - gravity);
    [alpha[0], alpha[1], alpha[2], a[0], a[1], a[2]]
}

/// ∂(Aᵀ(θ) x)/∂θ (3×4) for a global vector x, exact for any θ: A is quadratic in θ, so the
/// central difference with unit steps is its derivative.
pub(crate) fn rotation_transpose_derivative(
    theta: &Vector4<f64>,
    x: &Vector3<f64>,
) -> Matrix3x4<f64> {
    let mut d = Matrix3x4::zeros();
    for k in 0..4 {
        let mut e = Vector4::zeros();
        e[k] = 1.0;
        let diff: Matrix3<f64> = ep_rotation(&(theta + e)) - ep_rotation(&(theta - e));
        d.set_column(k, &(diff.transpose() * x * 0.5));
    }
    d
}

impl AccelerationStiffening {
    /// The acceleration cases of `data` cut to the leading `m` modes; an error text if the
    /// file's matrices have fewer modes or cases.
    pub fn from_data(data: &GeometricStiffnessData, m: usize) -> Result<Self, String> {
        let cases = CENTRIFUGAL_CASES + ACCELERATION_CASES;
        if data.n_modes < m || data.matrices.len() < cases {
            return Err(format!(
                "/geometric_stiffness holds {} cases for {} modes; the acceleration cases need \
                 {cases} cases for the body's {m} modes",
                data.matrices.len(),
                data.n_modes
            ));
        }
        let lead = data.leading(m);
        Ok(AccelerationStiffening {
            matrices: lead.matrices[CENTRIFUGAL_CASES..cases]
                .iter()
                .map(|a| DMatrix::from_row_slice(m, m, a))
                .collect(),
        })
    }

    /// Σ_k λ_k K_G,k (m × m) for the load factors `lambda` (α, a).
    pub fn combined(&self, lambda: &[f64; ACCELERATION_CASES]) -> DMatrix<f64> {
        let m = self.matrices[0].nrows();
        let mut k = DMatrix::zeros(m, m);
        for (kc, l) in self.matrices.iter().zip(lambda) {
            if *l != 0.0 {
                k += kc * *l;
            }
        }
        k
    }

    /// The columns K_G,k ζ: B_α (m × 3, angular cases) and B_a (m × 3, translational cases).
    fn columns(&self, zeta: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let m = zeta.len();
        let z = DVector::from_column_slice(zeta);
        let mut b_alpha = DMatrix::zeros(m, 3);
        let mut b_a = DMatrix::zeros(m, 3);
        for k in 0..3 {
            b_alpha.set_column(k, &(&self.matrices[k] * &z));
            b_a.set_column(k, &(&self.matrices[3 + k] * &z));
        }
        (b_alpha, b_a)
    }

    /// `out` (m) += Σ_k λ_k K_G,k ζ with λ from (θ, q̈, g): the term of the modal residual rows.
    pub fn add_residual(
        &self,
        theta: &Vector4<f64>,
        acc: &[f64],
        gravity: &Vector3<f64>,
        zeta: &[f64],
        out: &mut [f64],
    ) {
        add_combined_product(
            &self.matrices,
            &load_factors(theta, acc, gravity),
            zeta,
            out,
        );
    }

    /// `f` (m) += Σ_k (Aᵀ g)_k K_G,a,k ζ: the gravity part of the term as a force (the
    /// residual's value at q̈ = 0, negated).
    pub fn add_gravity_force(
        &self,
        theta: &Vector4<f64>,
        gravity: &Vector3<f64>,
        zeta: &[f64],
        f: &mut [f64],
    ) {
        // the residual at q̈ = 0 is Σ_k λ_k K_G,k ζ with λ = (0, −Aᵀ g); its negative
        let lambda = load_factors(theta, &[0.0; 7], &-gravity);
        add_combined_product(&self.matrices, &lambda, zeta, f);
    }

    /// Adds the mass block N = ∂(Σ λ_k K_G,k ζ)/∂q̈ to `mass` (rows of ζ from 7):
    /// N_ζr₀ = B_a Aᵀ, N_ζθ = B_α G_b(θ).
    pub fn add_mass(&self, theta: &Vector4<f64>, zeta: &[f64], mass: &mut DMatrix<f64>) {
        let (b_alpha, b_a) = self.columns(zeta);
        let at = ep_rotation(theta).transpose();
        let n_r = &b_a * at;
        let n_theta = &b_alpha * ep_g_local(theta);
        for r in 0..zeta.len() {
            for k in 0..3 {
                mass[(7 + r, k)] += n_r[(r, k)];
            }
            for k in 0..4 {
                mass[(7 + r, 3 + k)] += n_theta[(r, k)];
            }
        }
    }

    /// Adds the full q-derivative of the residual term at (θ, ζ, q̈, g) to `stiffness`:
    /// K_ζζ += Σ_k λ_k K_G,k, K_ζθ += −B_α G_b(θ̈) + B_a ∂(Aᵀ(r̈₀ − g))/∂θ. Its q̈- and
    /// g-dependence keeps it out of [`crate::formulation::Formulation::tangent`] (which sees
    /// neither); docs/theory.md §6.6 says what Newton does without it.
    pub fn add_stiffness(
        &self,
        theta: &Vector4<f64>,
        zeta: &[f64],
        acc: &[f64],
        gravity: &Vector3<f64>,
        stiffness: &mut DMatrix<f64>,
    ) {
        let m = zeta.len();
        let lambda = load_factors(theta, acc, gravity);
        let kc = self.combined(&lambda);
        let mut sk = stiffness.view_mut((7, 7), (m, m));
        sk += &kc;
        let (b_alpha, b_a) = self.columns(zeta);
        let theta_dd = Vector4::new(acc[3], acc[4], acc[5], acc[6]);
        let rel = Vector3::new(acc[0], acc[1], acc[2]) - gravity;
        let k_theta =
            -(&b_alpha * ep_g_local(&theta_dd)) + &b_a * rotation_transpose_derivative(theta, &rel);
        for r in 0..m {
            for k in 0..4 {
                stiffness[(7 + r, 3 + k)] += k_theta[(r, k)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rotation_derivative_is_exact() {
        let t = Vector4::new(0.9, 0.2, -0.3, 0.4);
        let x = Vector3::new(0.3, -1.2, 2.0);
        let d = rotation_transpose_derivative(&t, &x);
        for k in 0..4 {
            let h = 1e-6;
            let mut e = Vector4::zeros();
            e[k] = h;
            let fd = (ep_rotation(&(t + e)).transpose() * x
                - ep_rotation(&(t - e)).transpose() * x)
                / (2.0 * h);
            assert!((d.column(k) - fd).norm() < 1e-9, "column {k}");
        }
    }
}
