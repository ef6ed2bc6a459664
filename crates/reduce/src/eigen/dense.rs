//! Small dense generalized eigenproblems: Rayleigh–Ritz clean-up of a computed subspace, residuals,
//! and the whole problem for tiny meshes.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par, Side};

use super::krylov_schur::{times_add, transpose_times, Tall};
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
    /// Rounding bound `|φ|ᵀ|K̄||φ|` of each pair's Rayleigh quotient (rad²/s²,
    /// [`super::rigid::abs_quotients`]), for the zero-mode rule.
    pub abs_quotients: Vec<f64>,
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

/// Columns of the 3n-row products formed at a time in [`rayleigh_ritz`] (its temporaries are
/// 3n × this, not 3n × k).
const RITZ_CHUNK: usize = 8;

/// Rayleigh–Ritz of (K̄, M̄) on the span of `phi` (3n × k); returns pairs with residuals and
/// the rounding bounds of their Rayleigh quotients.
///
/// K̄Φ and M̄Φ are formed [`RITZ_CHUNK`] columns at a time (projected into ΦᵀK̄Φ, ΦᵀM̄Φ), and
/// the residuals from K̄φ and M̄φ of the Ritz vectors, again a chunk at a time, so that the
/// only 3n × k matrix made besides `phi` is the result (docs/theory.md §13.16: the finalising
/// phase held five of them and set the run's peak memory). The bounds `|φ|ᵀ|K̄||φ|` are summed in
/// the same pass over K̄ as K̄φ (docs/theory.md §13.23).
pub(crate) fn rayleigh_ritz(
    pencil: &Pencil,
    phi: MatRef<'_, f64>,
    par: Par,
) -> Result<Ritz, EigenError> {
    let (n, k) = (phi.nrows(), phi.ncols());
    // the tall (3n × k) products run sequentially: faer's threads made them ≈5× slower
    // (measured 0.57 s vs 0.1 s for k = 27 at 60k DOF); with two threads or more each product
    // is split in two halves of the rows, one per thread (as in the Krylov iteration)
    let how = || Tall {
        par: Par::Seq,
        split: par.degree() > 1,
    };
    let mut kr = Mat::<f64>::zeros(k, k);
    let mut mr = Mat::<f64>::zeros(k, k);
    let mut kc = Mat::<f64>::zeros(n, RITZ_CHUNK.min(k));
    let mut mc = Mat::<f64>::zeros(n, RITZ_CHUNK.min(k));
    for c0 in (0..k).step_by(RITZ_CHUNK) {
        let w = RITZ_CHUNK.min(k - c0);
        let x = phi.subcols(c0, w);
        pencil.apply_stiffness(x, kc.as_mut().subcols_mut(0, w));
        pencil.apply_mass(x, mc.as_mut().subcols_mut(0, w));
        kr.as_mut().subcols_mut(c0, w).copy_from(transpose_times(
            phi,
            kc.as_ref().subcols(0, w),
            how(),
        ));
        mr.as_mut().subcols_mut(c0, w).copy_from(transpose_times(
            phi,
            mc.as_ref().subcols(0, w),
            how(),
        ));
    }
    let kr = Mat::from_fn(k, k, |i, j| 0.5 * (kr[(i, j)] + kr[(j, i)]));
    let mr = Mat::from_fn(k, k, |i, j| 0.5 * (mr[(i, j)] + mr[(j, i)]));
    let (vals, z) = generalized_eigen(kr.as_ref(), mr.as_ref(), par)?;
    let mut vectors = Mat::zeros(n, z.ncols());
    times_add(vectors.as_mut(), phi, z.as_ref(), 1.0, how());
    let (mut residuals, mut rigid_residuals) = (Vec::new(), Vec::new());
    let mut abs_quotients = Vec::with_capacity(vals.len());
    for c0 in (0..vals.len()).step_by(RITZ_CHUNK) {
        let w = RITZ_CHUNK.min(vals.len() - c0);
        let x = vectors.as_ref().subcols(c0, w);
        abs_quotients.extend(super::rigid::stiffness_and_abs_quotients(
            pencil.stiffness(),
            x,
            kc.as_mut().subcols_mut(0, w),
        ));
        pencil.apply_mass(x, mc.as_mut().subcols_mut(0, w));
        let (r, g) = self::residuals(
            &vals[c0..c0 + w],
            kc.as_ref().subcols(0, w),
            mc.as_ref().subcols(0, w),
        );
        residuals.extend(r);
        rigid_residuals.extend(g);
    }
    Ok(Ritz {
        eigenvalues: vals,
        vectors,
        residuals,
        rigid_residuals,
        abs_quotients,
    })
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
    let abs_quotients = pencil.abs_quotients(z.as_ref());
    Ok(Ritz {
        eigenvalues: vals,
        vectors: z,
        residuals,
        rigid_residuals,
        abs_quotients,
    })
}
