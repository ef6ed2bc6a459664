//! Co-rotated best-fit-frame kernel shared by ACF and GCMS (docs/theory.md §4.3, §8, §9).
//!
//! A body is described by N "triplets" R_b (3-vectors: the nodal positions for ACF, the
//! coefficient triples Q̂_b of the scalar fields for GCMS) with constant weights c_b. The frame
//! is the polar factor A of H = Σ_b R_b c_bᵀ (for the mass-weighted weights this is the exact
//! best-fit / Buckens frame, docs/theory.md §4.3), its centre r_c = Σ_b ρ_b R_b. The co-rotated
//! displacement of triplet b is
//!
//! ```text
//!   y_b = Aᵀ (R_b − τ_b r_c) − (R̄_b − τ_b x_c),   x_c = Σ_b ρ_b R̄_b,
//! ```
//!
//! (τ_b = how much of a translation triplet b carries: 1 for nodes, the field-"1" indicator for
//! GCMS), which equals c̄_f = A_bdᵀ (r − Φt r0) − x̄ of docs/theory.md §8.1 with r0 = r_c − A x_c.
//! The strain energy is U = ½ yᵀ K y and its exact gradient (the improved variant, P exact) is
//!
//! ```text
//!   ∂U/∂R_k = A z_k − ρ_k A Σ_b τ_b z_b + A ((T_m⁻¹ μ) × c_k),   z = K y,   μ = Σ_b z_b × p_b,
//! ```
//!
//! p_b = Aᵀ (R_b − τ_b r_c), T_m = tr(S) I − S, S = AᵀH: the same pull-back Pᵀ v serves the
//! elastic force (v = K y) and the co-rotated Rayleigh damping (v = D̄ ẏ). The frame
//! derivative is δθ = T_m⁻¹ Σ_b c_b × (Aᵀ δR_b) (body axes, δA = A δθ~).

mod body;
mod markers;
mod ops;

use nalgebra::{Matrix3, Vector3};

pub(crate) use body::CorotatedParts;
pub use body::{CorotatedBody, InterfaceNodes, NodeMap, RayleighDamping};
pub use ops::{BlockMatrix, ScalarMatrix};

use crate::rotation::skew;

/// Something that applies a constant stiffness K (3N×3N) to a triplet vector.
pub trait StiffnessOperator {
    /// `out += K x` (x, out: 3N).
    fn apply_stiffness(&self, x: &[f64], out: &mut [f64]);
}

impl StiffnessOperator for BlockMatrix {
    fn apply_stiffness(&self, x: &[f64], out: &mut [f64]) {
        self.apply(x, 1.0, out);
    }
}

impl StiffnessOperator for nalgebra::DMatrix<f64> {
    fn apply_stiffness(&self, x: &[f64], out: &mut [f64]) {
        let y = self * nalgebra::DVector::from_column_slice(x);
        for (o, v) in out.iter_mut().zip(y.iter()) {
            *o += v;
        }
    }
}

/// `axial(X − Xᵀ)`: the vector of the skew matrix X − Xᵀ (for X = u cᵀ it is c × u).
pub fn axial_of_difference(x: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        x[(2, 1)] - x[(1, 2)],
        x[(0, 2)] - x[(2, 0)],
        x[(1, 0)] - x[(0, 1)],
    )
}

/// The polar frame of H: rotation A, symmetric stretch S = AᵀH and T_m⁻¹, T_m = tr(S) I − S.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolarFrame {
    /// A (body → global), the rotation closest to H.
    pub rotation: Matrix3<f64>,
    /// S = Aᵀ H, symmetric \[unit of H\].
    pub stretch: Matrix3<f64>,
    /// T_m⁻¹ \[1/unit of H\]; NaN if T_m is singular (degenerate or inverted configuration).
    pub t_inv: Matrix3<f64>,
}

impl PolarFrame {
    /// Polar decomposition of H by SVD, H = U Σ Vᵀ, A = U diag(1, 1, det(U Vᵀ)) Vᵀ.
    pub fn of(h: &Matrix3<f64>) -> PolarFrame {
        let svd = h.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            let nan = Matrix3::from_element(f64::NAN);
            return PolarFrame {
                rotation: nan,
                stretch: nan,
                t_inv: nan,
            };
        };
        let d = (u * vt).determinant().signum();
        let rotation = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * vt;
        let s = rotation.transpose() * h;
        let stretch = (s + s.transpose()) * 0.5;
        let t = Matrix3::identity() * stretch.trace() - stretch;
        let t_inv = t
            .try_inverse()
            .unwrap_or_else(|| Matrix3::from_element(f64::NAN));
        PolarFrame {
            rotation,
            stretch,
            t_inv,
        }
    }

    /// Body-frame angular velocity Ω (Ȧ = A Ω~) for the rate Ḣ: T_m⁻¹ axial(AᵀḢ − ḢᵀA).
    pub fn body_rate(&self, h_dot: &Matrix3<f64>) -> Vector3<f64> {
        self.t_inv * axial_of_difference(&(self.rotation.transpose() * h_dot))
    }

    /// Convective part of Ω̇ (the part not from Ḧ) at the rate Ḣ with Ω = `body_rate(Ḣ)`:
    /// T_m⁻¹ (axial(G − Gᵀ) − Ṫ_m Ω), G = −Ω~ AᵀḢ, Ṫ_m = tr(Ṡ) I − Ṡ, Ṡ = −Ω~ S + AᵀḢ.
    pub fn body_rate_convective(&self, h_dot: &Matrix3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
        let ah = self.rotation.transpose() * h_dot;
        let g = -skew(omega) * ah;
        let s_dot = -skew(omega) * self.stretch + ah;
        let t_dot = Matrix3::identity() * s_dot.trace() - s_dot;
        self.t_inv * (axial_of_difference(&g) - t_dot * omega)
    }

    /// ∂θ/∂R_b in body axes for the weight c: T_m⁻¹ c~ Aᵀ.
    pub fn theta_block(&self, c: &Vector3<f64>) -> Matrix3<f64> {
        self.t_inv * skew(c) * self.rotation.transpose()
    }
}

/// The triplet description of a co-rotated body (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct TripletModel {
    /// Reference triplets R̄_b \[m\].
    pub reference: Vec<Vector3<f64>>,
    /// Frame weights c_b (H = Σ R_b c_bᵀ) \[kg·m\].
    pub weights: Vec<Vector3<f64>>,
    /// Share τ_b of a rigid translation carried by triplet b \[-\].
    pub translation: Vec<f64>,
    /// Centre weights ρ_b (r_c = Σ ρ_b R_b, Σ ρ_b τ_b = 1) \[-\].
    pub centre: Vec<f64>,
    /// x_c = Σ ρ_b R̄_b \[m\].
    pub reference_centre: Vector3<f64>,
}

/// The co-rotated state of a configuration R.
#[derive(Debug, Clone, PartialEq)]
pub struct Corotated {
    /// Frame at R.
    pub frame: PolarFrame,
    /// Centre r_c \[m\].
    pub centre: Vector3<f64>,
    /// p_b = Aᵀ (R_b − τ_b r_c) (N) \[m\].
    pub local: Vec<Vector3<f64>>,
    /// y (3N) \[m\].
    pub displacement: Vec<f64>,
}

fn triplet(x: &[f64], b: usize) -> Vector3<f64> {
    Vector3::new(x[3 * b], x[3 * b + 1], x[3 * b + 2])
}

impl TripletModel {
    /// A model from its reference triplets, weights and translation/centre shares; checks the
    /// lengths and computes x_c.
    pub fn new(
        reference: Vec<Vector3<f64>>,
        weights: Vec<Vector3<f64>>,
        translation: Vec<f64>,
        centre: Vec<f64>,
    ) -> TripletModel {
        let n = reference.len();
        assert!(weights.len() == n && translation.len() == n && centre.len() == n);
        let reference_centre = reference
            .iter()
            .zip(&centre)
            .fold(Vector3::zeros(), |s, (r, w)| s + r * *w);
        TripletModel {
            reference,
            weights,
            translation,
            centre,
            reference_centre,
        }
    }

    /// Number of triplets N.
    pub fn len(&self) -> usize {
        self.reference.len()
    }

    /// True if there are no triplets.
    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// H = Σ_b R_b c_bᵀ of the triplets `r` (3N).
    pub fn frame_matrix(&self, r: &[f64]) -> Matrix3<f64> {
        self.frame_matrix_by(|b| triplet(r, b))
    }

    /// [`TripletModel::frame_matrix`] of the triplets R_b = `r(b)` (no 3N vector needed).
    pub fn frame_matrix_by(&self, r: impl Fn(usize) -> Vector3<f64>) -> Matrix3<f64> {
        self.weights
            .iter()
            .enumerate()
            .fold(Matrix3::zeros(), |h, (b, c)| h + r(b) * c.transpose())
    }

    /// r_c = Σ ρ_b R_b of `r` (3N).
    pub fn centre_of(&self, r: &[f64]) -> Vector3<f64> {
        self.centre_by(|b| triplet(r, b))
    }

    /// [`TripletModel::centre_of`] of the triplets R_b = `r(b)`.
    pub fn centre_by(&self, r: impl Fn(usize) -> Vector3<f64>) -> Vector3<f64> {
        self.centre
            .iter()
            .enumerate()
            .fold(Vector3::zeros(), |s, (b, w)| s + r(b) * *w)
    }

    /// Frame, centre, local positions and co-rotated displacement y of the triplets `r` (3N).
    pub fn corotate(&self, r: &[f64]) -> Corotated {
        let frame = PolarFrame::of(&self.frame_matrix(r));
        let centre = self.centre_of(r);
        let at = frame.rotation.transpose();
        let mut local = Vec::with_capacity(self.len());
        let mut displacement = vec![0.0; 3 * self.len()];
        for b in 0..self.len() {
            let tau = self.translation[b];
            let p = at * (triplet(r, b) - centre * tau);
            let y = p - (self.reference[b] - self.reference_centre * tau);
            displacement[3 * b..3 * b + 3].copy_from_slice(y.as_slice());
            local.push(p);
        }
        Corotated {
            frame,
            centre,
            local,
            displacement,
        }
    }

    /// ẏ = P Ṙ = Aᵀ (Ṙ_b − τ_b ṙ_c) − Ω × p_b for the rate Ṙ (3N).
    pub fn rate(&self, c: &Corotated, r_dot: &[f64]) -> Vec<f64> {
        let h_dot = self.frame_matrix(r_dot);
        let omega = c.frame.body_rate(&h_dot);
        let vc = self.centre_of(r_dot);
        let at = c.frame.rotation.transpose();
        let mut out = vec![0.0; 3 * self.len()];
        for b in 0..self.len() {
            let y = at * (triplet(r_dot, b) - vc * self.translation[b]) - omega.cross(&c.local[b]);
            out[3 * b..3 * b + 3].copy_from_slice(y.as_slice());
        }
        out
    }

    /// `out += scale · Pᵀ v` with P = ∂y/∂R (v, out: 3N): A v_k − ρ_k A Σ τ_b v_b +
    /// A ((T_m⁻¹ μ) × c_k), μ = Σ v_b × p_b.
    pub fn pullback(&self, c: &Corotated, v: &[f64], scale: f64, out: &mut [f64]) {
        let a = c.frame.rotation;
        let mut mu = Vector3::zeros();
        let mut carried = Vector3::zeros();
        for b in 0..self.len() {
            let vb = triplet(v, b);
            mu += vb.cross(&c.local[b]);
            carried += vb * self.translation[b];
        }
        let lambda = c.frame.t_inv * mu;
        for k in 0..self.len() {
            let g = a * (triplet(v, k) - carried * self.centre[k] + lambda.cross(&self.weights[k]));
            for i in 0..3 {
                out[3 * k + i] += scale * g[i];
            }
        }
    }

    /// Strain energy U = ½ yᵀ K y \[J\] and its gradient ∂U/∂R (3N) at the triplets `r`.
    pub fn energy_gradient(
        &self,
        r: &[f64],
        k: &dyn StiffnessOperator,
    ) -> (f64, Vec<f64>, Corotated) {
        let c = self.corotate(r);
        let mut z = vec![0.0; r.len()];
        k.apply_stiffness(&c.displacement, &mut z);
        let u = 0.5
            * z.iter()
                .zip(&c.displacement)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let mut g = vec![0.0; r.len()];
        self.pullback(&c, &z, 1.0, &mut g);
        (u, g, c)
    }
}
