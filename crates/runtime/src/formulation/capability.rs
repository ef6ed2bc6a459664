//! Optional capabilities of a body, beyond the core [`Formulation`]:
//!
//! - [`SparseBody`]: matrix-free products and triplet matrices of a body with thousands of
//!   coordinates (full-order formulations), which the system then uses exclusively;
//! - [`RotatedBlock`]: the structured part of such a body's iteration matrix, `R S₀ Rᵀ` with one
//!   rotation for every coordinate triple and a state-independent S₀, together with everything
//!   that must agree with it (where the block starts, its S₀, the entries outside it, the
//!   reference node of every triple);
//! - [`FloatingFrameCoordinates`]: where a small dense body keeps its frame position r₀ and its
//!   Euler parameters θ, so that the integrator can keep its iteration matrix in body axes
//!   (docs/theory.md §16.7).
//!
//! A capability only describes the body; the integrator derives its linear-solve plan from these
//! descriptions (integrator/linear/plan.rs). The dense fall-backs below give a body without
//! [`SparseBody`] the same products from its n×n matrices.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::{Formulation, Triplets};

/// Matrix-free products and triplet matrices of a large body. A body offering it (through
/// [`Formulation::sparse`]) never has its dense [`Formulation::mass`] or
/// [`Formulation::tangent`] called by the system.
pub trait SparseBody: Send + Sync {
    /// Sets `out` (n) to M(q) a.
    fn mass_times(&self, q: &[f64], a: &[f64], out: &mut [f64]);
    /// Appends `c_m M(q) + c_d C + c_k K` to `out` with the body's coordinate k at row and
    /// column `offset + k`, where `K = ∂(−f)/∂q` and `C = −∂f/∂q̇` are the analytic tangent
    /// pieces of [`Formulation::tangent`].
    fn iteration_matrix(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
        offset: usize,
        out: &mut Triplets,
    );
    /// As [`BodyMarkers::marker_load_tangent`], appended to `out` scaled by `scale` at rows and
    /// columns `offset + k`.
    #[allow(clippy::too_many_arguments)] // the load, where it goes and how it is scaled
    fn marker_load_tangent_triplets(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        offset: usize,
        scale: f64,
        out: &mut Triplets,
    );
    /// Coordinates (local) with dense rows or columns in the iteration matrix, or whose mass
    /// block alone is singular (Euler parameters). Default: none.
    fn dense_coordinates(&self) -> Vec<usize> {
        Vec::new()
    }
    /// The rotated iteration block, if the body has one.
    fn rotated_block(&self) -> Option<&dyn RotatedBlock> {
        None
    }
}

/// The block of coordinates `first()..n` of a body's iteration matrix that is `R S₀ Rᵀ` with
/// `R = I ⊗ A` (one rotation A for every coordinate triple, each triple one mesh node) and `S₀`
/// independent of the state — exactly (ACF, linear FEM: M̄ and A K̄ Aᵀ) or up to small terms
/// the modified Newton tolerates (`ffrf-full`: A = I, the nodal gyroscopic block left out while
/// it is small). Everything the linear solver must know of the block is here, so that it agrees.
pub trait RotatedBlock: Send + Sync {
    /// First coordinate (local) of the block; `n − first` is a multiple of 3.
    fn first(&self) -> usize;
    /// The reference position \[m\] of the node of every coordinate triple of the block, for
    /// the rigid-body near-null space of the iterative solver; `None` if some triples are not
    /// nodes (e.g. the master coordinates of a rigid face): the solver then uses translations
    /// only.
    fn nodes(&self) -> Option<Vec<Vector3<f64>>>;
    /// The rotation A at (q, q̇) for the coefficients `[c_m, c_d, c_k]`, or `None` if S₀ is not
    /// a good model of the block at this state (e.g. fast spin).
    fn rotation(&self, q: &[f64], v: &[f64], coeffs: [f64; 3]) -> Option<Matrix3<f64>>;
    /// Appends `S₀` for these coefficients (rows and columns `offset + first ..`).
    fn s0(&self, coeffs: [f64; 3], offset: usize, out: &mut Triplets);
    /// Appends the entries of [`SparseBody::iteration_matrix`] outside the block (a row or
    /// column before `first`).
    fn outside(&self, q: &[f64], v: &[f64], coeffs: [f64; 3], offset: usize, out: &mut Triplets);
    /// The state-dependent rest E of the block at (q, q̇), `block = R (S₀ + E) Rᵀ`, when S₀
    /// alone is not a good enough model but S₀ still preconditions the block well
    /// ([`BlockCorrection::bound`] < 1): the solver then solves `S₀ + E` exactly by iterating
    /// with S₀'s factor (docs/theory.md §16.12). Default: none (the block is `R S₀ Rᵀ`).
    fn correction(
        &self,
        _q: &[f64],
        _v: &[f64],
        _coeffs: [f64; 3],
    ) -> Option<Arc<dyn BlockCorrection>> {
        None
    }
}

/// The part E of a rotated block that its constant S₀ leaves out (block-local indices, in the
/// block's own axes, i.e. before the rotation R), as an operator, with a bound of its size
/// against S₀ (docs/theory.md §16.12).
pub trait BlockCorrection: Send + Sync + std::fmt::Debug {
    /// Adds `scale · E x` to `out` (both of the block's length).
    fn add_times(&self, scale: f64, x: &[f64], out: &mut [f64]);
    /// An upper bound of ‖S₀^(−1/2) E S₀^(−1/2)‖₂ (dimensionless): the contraction per
    /// iteration of `x ← S₀⁻¹ (b − E x)`.
    fn bound(&self) -> f64;
}

/// Where a dense floating-frame body (reduced FFRF, rigid) keeps its frame coordinates: the
/// global frame position r₀ (m, 3 coordinates from `position`) and the Euler parameters θ (4
/// from `euler`, the convention of [`crate::rotation::ep_rotation`]). Its mass matrix is then
/// `Tᵀ M̂(ζ) T` with `T = diag(Aᵀ, [G_b/2; θᵀ], I)` orthogonal and M̂ independent of the frame's
/// pose (docs/theory.md §16.7), which lets a kept iteration matrix follow the frame's rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FloatingFrameCoordinates {
    /// Local index of r₀'s first coordinate.
    pub position: usize,
    /// Local index of θ's first coordinate.
    pub euler: usize,
}

/// M(q) a (n) from the dense [`Formulation::mass`], for bodies without [`SparseBody`].
pub fn dense_mass_times<B: Formulation + ?Sized>(body: &B, q: &[f64], a: &[f64], out: &mut [f64]) {
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    body.mass(q, &mut m);
    let y = m * DVector::from_column_slice(a);
    out.copy_from_slice(y.as_slice());
}

/// `c_m M(q) + c_d C + c_k K` of a body as triplets at `offset`: [`SparseBody::iteration_matrix`]
/// if it has one, else from the dense `mass` and `tangent`.
pub fn iteration_triplets<B: Formulation + ?Sized>(
    body: &B,
    q: &[f64],
    v: &[f64],
    [c_m, c_d, c_k]: [f64; 3],
    offset: usize,
    out: &mut Triplets,
) {
    if let Some(s) = body.sparse() {
        return s.iteration_matrix(q, v, [c_m, c_d, c_k], offset, out);
    }
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    body.mass(q, &mut m);
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    body.tangent(q, v, &mut k, &mut c);
    let s = m * c_m + c * c_d + k * c_k;
    out.push_dense(offset, offset, &s, 1.0);
}

/// Adds `c_m M(q) + c_d C + c_k K` of a body without a [`SparseBody`] capability to the
/// leading n × n block of `out` (n = its coordinates), the same sums as
/// [`iteration_triplets`] without the triplets; false (nothing added) for a sparse body.
pub fn add_dense_iteration_matrix<B: Formulation + ?Sized>(
    body: &B,
    q: &[f64],
    v: &[f64],
    [c_m, c_d, c_k]: [f64; 3],
    out: &mut DMatrix<f64>,
) -> bool {
    if body.sparse().is_some() {
        return false;
    }
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    body.mass(q, &mut m);
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    body.tangent(q, v, &mut k, &mut c);
    // over contiguous column slices (the same sums as the triplets')
    let ld = out.nrows();
    let o = out.as_mut_slice();
    let (ms, cs, ks) = (m.as_slice(), c.as_slice(), k.as_slice());
    for col in 0..n {
        let (mc, cc, kc) = (
            &ms[col * n..(col + 1) * n],
            &cs[col * n..(col + 1) * n],
            &ks[col * n..(col + 1) * n],
        );
        for (r, x) in o[col * ld..col * ld + n].iter_mut().enumerate() {
            *x += mc[r] * c_m + cc[r] * c_d + kc[r] * c_k;
        }
    }
    true
}

/// [`BodyMarkers::marker_load_tangent`] as triplets scaled by `scale` at `offset`: the body's
/// [`SparseBody::marker_load_tangent_triplets`] if it has one, else from the dense matrix.
#[allow(clippy::too_many_arguments)] // the load, where it goes and how it is scaled
pub fn marker_load_tangent_triplets<B: Formulation + ?Sized>(
    body: &B,
    id: usize,
    q: &[f64],
    force: &Vector3<f64>,
    torque: &Vector3<f64>,
    offset: usize,
    scale: f64,
    out: &mut Triplets,
) {
    if let Some(s) = body.sparse() {
        return s.marker_load_tangent_triplets(id, q, force, torque, offset, scale, out);
    }
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    body.marker_load_tangent(id, q, force, torque, &mut m);
    out.push_dense(offset, offset, &m, scale);
}
