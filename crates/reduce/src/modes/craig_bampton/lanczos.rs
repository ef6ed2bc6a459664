//! Block Lanczos with full M̄-reorthogonalisation for the largest eigenvalues θ = 1/λ of an
//! M̄-self-adjoint operator (the constrained inverse `K̄_c⁻¹ M̄` of [`super::constrained`]).
//!
//! No restarts: the Krylov basis grows by one block per step (classical Gram–Schmidt twice
//! against the whole basis, then Cholesky-QR twice in the M̄-inner product) until the wanted
//! Ritz pairs of `H = Vᵀ M̄ OP V` meet `‖OP x − θx‖_M = ‖B s_last‖ ≤ tol·θ + 100 ε θ_max`.
//! A degenerate cluster is never split at the cut (relative gap `cluster_tol`).

use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::sparse::SparseColMat;
use faer::{Mat, MatRef, Par, Side};

use crate::reduced::apply_mass;

use super::CbError;

/// Settings of [`lowest_modes`].
pub(super) struct LanczosParams {
    /// Modes wanted (before cluster extension).
    pub n_wanted: usize,
    /// Block size.
    pub block: usize,
    /// Relative residual target.
    pub tol: f64,
    /// Relative gap below which two eigenvalues are one cluster.
    pub cluster_tol: f64,
    /// Dimension of the constrained space (upper bound of the Krylov basis).
    pub dofs: usize,
}

/// The Ritz vectors (3n × m, M̄-orthonormal, θ descending) of the `n_wanted` (plus cluster)
/// largest eigenvalues of `op`.
pub(super) fn lowest_modes(
    op: &dyn Fn(MatRef<'_, f64>) -> Mat<f64>,
    m_s: &SparseColMat<usize, f64>,
    p: &LanczosParams,
) -> Result<Mat<f64>, CbError> {
    let dim = 3 * m_s.nrows();
    let b = p.block;
    let cap = (8 * (p.n_wanted + 1) + 4 * b).max(160).min(p.dofs) / b * b;
    if p.n_wanted + 1 > cap {
        return Err(CbError::Shape(format!(
            "{} fixed-interface modes asked for, but the constrained problem has only {} DOFs",
            p.n_wanted, p.dofs
        )));
    }
    let mut v = Mat::<f64>::zeros(dim, cap + b);
    let mut h = Mat::<f64>::zeros(cap + b, cap + b);
    let mut rng = 0x5EED_C0DE_CB03_0001u64;
    let start = Mat::from_fn(dim, b, |_, _| next_signed(&mut rng));
    let (q0, _) = m_orthonormalise(op(start.as_ref()), m_s).ok_or(CbError::KrylovBreakdown)?;
    v.as_mut().subcols_mut(0, b).copy_from(&q0);
    let mut m = b;
    let mut n_keep = p.n_wanted;
    loop {
        let mut w = op(v.as_ref().subcols(m - b, b));
        let mut hc = Mat::<f64>::zeros(m, b);
        for _pass in 0..2 {
            let mw = apply_mass(m_s, w.as_ref());
            let c = v.as_ref().subcols(0, m).transpose() * &mw;
            w -= v.as_ref().subcols(0, m) * &c;
            hc += &c;
        }
        for i in 0..m {
            for j in 0..b {
                h[(i, m - b + j)] = hc[(i, j)];
                h[(m - b + j, i)] = hc[(i, j)];
            }
        }
        let (q, bm) = m_orthonormalise(w, m_s).ok_or(CbError::KrylovBreakdown)?;
        if m > n_keep {
            let hm = h.as_ref().submatrix(0, 0, m, m).to_owned();
            let hm = Mat::from_fn(m, m, |i, j| 0.5 * (hm[(i, j)] + hm[(j, i)]));
            let evd = hm
                .self_adjoint_eigen(Side::Lower)
                .map_err(|e| CbError::Shape(format!("Krylov projection: {e:?}")))?;
            let theta: Vec<f64> = (0..m).rev().map(|i| evd.S()[i]).collect();
            let s = evd.U();
            let tmax = theta[0];
            let converged = |j: usize| {
                let col = m - 1 - j;
                let last = s.submatrix(m - b, col, b, 1);
                let r = (&bm * last).norm_l2();
                r <= p.tol * theta[j] + 100.0 * f64::EPSILON * tmax
            };
            let lam = |j: usize| 1.0 / theta[j];
            // extend the cut over a cluster
            while n_keep < m - 1
                && (lam(n_keep) - lam(n_keep - 1)).abs() <= p.cluster_tol * lam(n_keep).abs()
            {
                n_keep += 1;
            }
            if n_keep < m && (0..=n_keep).all(converged) {
                let cols: Vec<usize> = (0..n_keep).map(|j| m - 1 - j).collect();
                let sk = Mat::from_fn(m, n_keep, |i, c| s[(i, cols[c])]);
                return Ok(v.as_ref().subcols(0, m) * sk);
            }
        }
        if m + b > cap {
            return Err(CbError::NotConverged {
                wanted: n_keep,
                basis: m,
            });
        }
        v.as_mut().subcols_mut(m, b).copy_from(&q);
        for i in 0..b {
            for j in 0..b {
                h[(m + i, m - b + j)] = bm[(i, j)];
                h[(m - b + j, m + i)] = bm[(i, j)];
            }
        }
        m += b;
    }
}

/// Cholesky-QR twice in the M̄-inner product: `w = Q B`, `QᵀM̄Q = I`; None on breakdown (the
/// block is numerically dependent on the basis).
fn m_orthonormalise(w: Mat<f64>, m_s: &SparseColMat<usize, f64>) -> Option<(Mat<f64>, Mat<f64>)> {
    let b = w.ncols();
    let scale = {
        let mw = apply_mass(m_s, w.as_ref());
        (0..b)
            .map(|j| (0..w.nrows()).map(|i| w[(i, j)] * mw[(i, j)]).sum::<f64>())
            .fold(0.0f64, f64::max)
    };
    let mut q = w;
    let mut r = Mat::<f64>::identity(b, b);
    for _pass in 0..2 {
        let mq = apply_mass(m_s, q.as_ref());
        let g = q.transpose() * &mq;
        let g = Mat::from_fn(b, b, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
        let llt = g.llt(Side::Lower).ok()?;
        let l = llt.L();
        if (0..b)
            .any(|i| (l[(i, i)] * l[(i, i)]).is_nan() || l[(i, i)] * l[(i, i)] <= 1e-24 * scale)
        {
            return None;
        }
        let mut qt = q.transpose().to_owned();
        solve_lower_triangular_in_place(l, qt.as_mut(), Par::Seq);
        q = qt.transpose().to_owned();
        r = l.transpose() * &r;
    }
    Some((q, r))
}

fn next_signed(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}
