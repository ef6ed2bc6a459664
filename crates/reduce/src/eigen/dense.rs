//! Small dense generalized eigenproblems: Rayleigh–Ritz clean-up of a computed subspace, residuals,
//! and the whole problem for tiny meshes.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Accum, Mat, MatRef, Par, Side};

use super::pencil::Pencil;
use super::EigenError;

/// Eigenpairs of the pencil restricted to a subspace, ascending, M̄-orthonormal.
pub(crate) struct Ritz {
    /// Ritz values λ (rad²/s²), ascending.
    pub eigenvalues: Vec<f64>,
    /// Ritz vectors (3n × k), M̄-orthonormal.
    pub vectors: Mat<f64>,
    /// ‖K̄φ − λM̄φ‖ / ‖K̄φ‖ per pair.
    pub residuals: Vec<f64>,
    /// ‖K̄φ − λM̄φ‖ / (‖K̄φ‖ + |λ|‖M̄φ‖) per pair (meaningful for λ ≈ 0).
    pub rigid_residuals: Vec<f64>,
}

/// Solves `A z = λ B z` for symmetric A and SPD B (small, dense): λ ascending, Zᵀ B Z = I.
pub(crate) fn generalized_eigen(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    par: Par,
) -> Result<(Vec<f64>, Mat<f64>), EigenError> {
    let k = a.nrows();
    let llt = b.llt(Side::Lower).map_err(|e| {
        EigenError::Dense(format!(
            "projected mass matrix is not positive definite ({e:?})"
        ))
    })?;
    let l = llt.L();
    // C = L⁻¹ A L⁻ᵀ
    let mut x = a.to_owned();
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), par);
    let c = Mat::from_fn(k, k, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let (vals, mut z) = super::jacobi::symmetric_eigen(&c);
    solve_upper_triangular_in_place(l.transpose(), z.as_mut(), par);
    Ok((vals, z))
}

/// Rayleigh–Ritz of (K̄, M̄) on the span of `phi` (3n × k); returns pairs with residuals.
pub(crate) fn rayleigh_ritz(
    pencil: &Pencil,
    phi: MatRef<'_, f64>,
    par: Par,
) -> Result<Ritz, EigenError> {
    let (n, k) = (phi.nrows(), phi.ncols());
    let mut kphi = Mat::zeros(n, k);
    let mut mphi = Mat::zeros(n, k);
    pencil.apply_stiffness(phi, kphi.as_mut());
    pencil.apply_mass(phi, mphi.as_mut());
    // the tall (3n × k) products run sequentially: faer's threads made them ≈5× slower
    // (measured 0.57 s vs 0.1 s for k = 27 at 60k DOF)
    let seq = Par::Seq;
    let kr = tall_product(phi.transpose(), kphi.as_ref(), seq);
    let mr = tall_product(phi.transpose(), mphi.as_ref(), seq);
    let kr = Mat::from_fn(k, k, |i, j| 0.5 * (kr[(i, j)] + kr[(j, i)]));
    let mr = Mat::from_fn(k, k, |i, j| 0.5 * (mr[(i, j)] + mr[(j, i)]));
    let (vals, z) = generalized_eigen(kr.as_ref(), mr.as_ref(), par)?;
    let vectors = tall_product(phi, z.as_ref(), seq);
    let kv = tall_product(kphi.as_ref(), z.as_ref(), seq);
    let mv = tall_product(mphi.as_ref(), z.as_ref(), seq);
    let (residuals, rigid_residuals) = residuals(&vals, kv.as_ref(), mv.as_ref());
    Ok(Ritz {
        eigenvalues: vals,
        vectors,
        residuals,
        rigid_residuals,
    })
}

/// a · b as a new matrix.
fn tall_product(a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(c.as_mut(), Accum::Replace, a, b, 1.0, par);
    c
}

fn residuals(vals: &[f64], kv: MatRef<'_, f64>, mv: MatRef<'_, f64>) -> (Vec<f64>, Vec<f64>) {
    let mut res = Vec::with_capacity(vals.len());
    let mut rig = Vec::with_capacity(vals.len());
    for (j, &l) in vals.iter().enumerate() {
        let (kc, mc) = (kv.col(j), mv.col(j));
        let (mut r2, mut k2, mut m2) = (0.0, 0.0, 0.0);
        for i in 0..kv.nrows() {
            let r = kc[i] - l * mc[i];
            r2 += r * r;
            k2 += kc[i] * kc[i];
            m2 += mc[i] * mc[i];
        }
        let (r, kn, mn) = (r2.sqrt(), k2.sqrt(), m2.sqrt());
        res.push(if kn > 0.0 { r / kn } else { r });
        let d = kn + l.abs() * mn;
        rig.push(if d > 0.0 { r / d } else { r });
    }
    (res, rig)
}

/// All eigenpairs of a tiny problem, densely (used when the Krylov window would not fit).
pub(crate) fn all_modes(pencil: &Pencil, par: Par) -> Result<Ritz, EigenError> {
    let n = pencil.dofs();
    let eye = Mat::<f64>::identity(n, n);
    let mut kd = Mat::zeros(n, n);
    let mut md = Mat::zeros(n, n);
    pencil.apply_stiffness(eye.as_ref(), kd.as_mut());
    pencil.apply_mass(eye.as_ref(), md.as_mut());
    let kd = Mat::from_fn(n, n, |i, j| 0.5 * (kd[(i, j)] + kd[(j, i)]));
    let md = Mat::from_fn(n, n, |i, j| 0.5 * (md[(i, j)] + md[(j, i)]));
    let (vals, z) = generalized_eigen(kd.as_ref(), md.as_ref(), par)?;
    let kv = &kd * &z;
    let mv = &md * &z;
    let (residuals, rigid_residuals) = residuals(&vals, kv.as_ref(), mv.as_ref());
    Ok(Ritz {
        eigenvalues: vals,
        vectors: z,
        residuals,
        rigid_residuals,
    })
}
