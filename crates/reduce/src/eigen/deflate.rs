//! Exact rigid-body space of a free body from its node coordinates, for deflation.
//!
//! The six rigid motions (three translations, three small rotations about the centroid) span the
//! null space of K̄ for any connected, unsupported FE body. Handing them to the Krylov iteration as
//! already locked vectors keeps every start vector and new block M̄-orthogonal to them, so no
//! operator column is spent on re-discovering them. The checks stay those of the undeflated solve:
//! the Rayleigh–Ritz over [R, elastic pairs] classifies the rigid eigenvalues, so a supported body
//! (R not in the null space: fewer than six zeros) and a disconnected one (further zeros found by
//! the iteration: more than six) are still detected.

use faer::{Mat, Par, Side};

use super::pencil::Pencil;
use super::EigenError;

/// M̄-orthonormal rigid-body basis `R` (3n × 6) and `M̄R`.
pub(crate) struct RigidSpace {
    /// Rigid motions, M̄-orthonormal (1/√kg).
    pub basis: Mat<f64>,
    /// M̄ · basis.
    pub mass_times_basis: Mat<f64>,
}

/// Rigid motions of the nodes `nodes` (m), M̄-orthonormalised (two Cholesky–Gram passes).
pub(crate) fn rigid_space(pencil: &Pencil, nodes: &[[f64; 3]]) -> Result<RigidSpace, EigenError> {
    let n = nodes.len();
    if n != pencil.nodes() {
        return Err(EigenError::Shape {
            what: format!(
                "{} node coordinates given for a mass matrix of {} nodes",
                n,
                pencil.nodes()
            ),
        });
    }
    if let Some((a, _)) = nodes
        .iter()
        .enumerate()
        .find(|(_, p)| p.iter().any(|c| !c.is_finite()))
    {
        return Err(EigenError::Option(format!(
            "node {a} has a non-finite coordinate"
        )));
    }
    let mut c = [0.0; 3];
    for p in nodes {
        for d in 0..3 {
            c[d] += p[d] / n as f64;
        }
    }
    let len = nodes
        .iter()
        .map(|p| (0..3).map(|d| (p[d] - c[d]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut r = Mat::<f64>::zeros(3 * n, 6);
    for (a, p) in nodes.iter().enumerate() {
        let x = [
            (p[0] - c[0]) / len,
            (p[1] - c[1]) / len,
            (p[2] - c[2]) / len,
        ];
        for d in 0..3 {
            r[(3 * a + d, d)] = 1.0;
        }
        // rotation about axis e_k: e_k × x
        r[(3 * a + 1, 3)] = -x[2];
        r[(3 * a + 2, 3)] = x[1];
        r[(3 * a, 4)] = x[2];
        r[(3 * a + 2, 4)] = -x[0];
        r[(3 * a, 5)] = -x[1];
        r[(3 * a + 1, 5)] = x[0];
    }
    let mut mr = Mat::zeros(3 * n, 6);
    for _ in 0..2 {
        pencil.apply_mass(r.as_ref(), mr.as_mut());
        let g = r.transpose() * &mr;
        let g = Mat::from_fn(6, 6, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
        let llt = g.as_ref().llt(Side::Lower).map_err(|_| {
            EigenError::Option(
                "the node coordinates do not span three dimensions (all nodes on a line?)".into(),
            )
        })?;
        // R ← R L⁻ᵀ
        let mut rt = r.transpose().to_owned();
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(
            llt.L(),
            rt.as_mut(),
            Par::Seq,
        );
        r = rt.transpose().to_owned();
    }
    pencil.apply_mass(r.as_ref(), mr.as_mut());
    Ok(RigidSpace {
        basis: r,
        mass_times_basis: mr,
    })
}
