//! Zero-eigenvalue (rigid-mode, mechanism) detection.
//!
//! Rule ([`count_zero_modes`]): an eigenpair `(λ, φ)`, `φᵀM̄φ = 1`, is zero when
//! `|λ| ≤ ROUND_OFF_FACTOR · ε · b`, `b` the rounding bound of the computed Rayleigh quotient of
//! that same pair, i.e. when its strain energy is below the floating-point uncertainty of its own
//! computation. An eigenvalue is also zero when `|λ| < rigid_tol · λ_ref`, `λ_ref` = the lowest
//! computed positive eigenvalue not at round-off (default `rigid_tol` 1e-6, i.e. a frequency below
//! 1e-3 of the first elastic one).
//!
//! * **Sparse solves** (free-free and clamped, [`crate::eigen`]): `b = |φ|ᵀ|K̄||φ|`
//!   ([`abs_quotients`], entry-wise absolute values; for a clamped solve `K̄` is the restricted
//!   `K_ff`). For a rigid motion or a mechanism `r` the exact quotient is 0 and the computed one
//!   is pure round-off, which `ε·|r|ᵀ|K̄||r|` bounds (up to the length of a row's dot product).
//! * **Reduced bases** (Craig–Bampton, `λ` from the dense problem `(ΨᵀK̄Ψ)V = (ΨᵀM̄Ψ)VΛ`):
//!   `b = |v_j|ᵀ (|Ψ|ᵀ|K̄||Ψ|) |v_j| + max_k |λ_k|` ([`abs_gram`]): the rounding of the entries of
//!   `ΨᵀK̄Ψ` carried to column `j` by its coefficients `v_j`, plus the backward error of the dense
//!   symmetric eigensolver (`ε ‖ΨᵀK̄Ψ‖` in the M̄-orthonormal coordinates).
//!
//! Measured on tet10 beams (in units of `ε·b`): rigid quotients are 0.02–0.04, `λ₁` of a free
//! 1:1000 beam (λ₁/λ_max ≈ 6e-13) is 2500–4000 and of the same beam clamped at one end
//! (λ₁/λ_max ≈ 2e-14) 67. The factor 2 sits near the geometric middle of 0.03 and 67, leaving
//! 1.5–1.8 decades on either side for the clamped 1:1000 beam (a factor 10 would leave 0.8 above).
//! The rule follows each vector's own round-off, not the mesh's highest
//! eigenvalue (the former a-priori floor `1e-10 · max K̄ᵢᵢ/M̄ᵢᵢ` assumed `λ₁/λ_max > 1e-10`, which
//! swallowed the bending modes of slender bodies, free or clamped), so it separates the classes
//! down to `λ₁/λ_max ≈ 1e-15`, where the first bending mode itself is at round-off. A
//! disconnected body's extra zero modes (relative rigid motions of its parts) and a clamped
//! body's mechanisms are exact null vectors too and are caught the same way; a supported body
//! has no vector at round-off.
//!
//! When every computed eigenvalue is zero (e.g. two disconnected parts and few modes wanted) all
//! are counted, so the count is a lower bound.

use faer::reborrow::ReborrowMut;
use faer::sparse::SparseColMat;
use faer::{Mat, MatMut, MatRef};
use rayon::prelude::*;

/// Multiple of `ε · b` (b the rounding bound of the pair's Rayleigh quotient, rad²/s²) below
/// which an eigenvalue is zero in [`count_zero_modes`].
pub const ROUND_OFF_FACTOR: f64 = 2.0;

/// Rows of `|K̄||X|` per parallel task in [`abs_gram`].
const ROWS_PER_TASK: usize = 4096;

/// Number of zero eigenvalues among the ascending `eigenvalues` (rad²/s²) of M̄-unit vectors,
/// judged against their own round-off: `bounds[i]` is the rounding bound `b` of pair `i`'s
/// Rayleigh quotient (rad²/s², see the module documentation), `rigid_tol` the relative threshold.
pub fn count_zero_modes(eigenvalues: &[f64], bounds: &[f64], rigid_tol: f64) -> usize {
    let at_round_off: Vec<bool> = eigenvalues
        .iter()
        .zip(bounds)
        .map(|(l, b)| l.abs() <= ROUND_OFF_FACTOR * f64::EPSILON * b)
        .collect();
    let reference = eigenvalues
        .iter()
        .zip(&at_round_off)
        .find(|(&l, &zero)| !zero && l > 0.0)
        .map(|(&l, _)| l);
    eigenvalues
        .iter()
        .zip(&at_round_off)
        .filter(|(&l, &zero)| zero || reference.is_some_and(|r| l.abs() < rigid_tol * r))
        .count()
}

/// Columns of X per pass over K̄ in [`abs_quotients`].
const QUOTIENT_CHUNK: usize = 8;

/// `|X|ᵀ |K̄| |X|` (b×b) for a block X (N×b) and a symmetric sparse `k` (N×N, both triangles
/// stored), with entry-wise absolute values (N/m times the squared units of X; rad²/s² for
/// M̄-unit columns). `ε` times entry (i, j) bounds the rounding error of `x_iᵀ K̄ x_j`.
///
/// Rows are shared among rayon's threads in fixed chunks and the partial products added in
/// order, so the result does not depend on the thread count.
pub fn abs_gram(k: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Mat<f64> {
    let k = k.as_ref();
    let (nd, b) = (x.nrows(), x.ncols());
    let ax = Mat::from_fn(nd, b, |i, j| x[(i, j)].abs());
    // |X| packed row by row, so that one pass over K̄ serves all b columns (each entry of
    // |K̄||X| is summed in the order of a column-by-column product)
    let mut packed = vec![0.0f64; nd * b];
    for c in 0..b {
        for (i, &v) in ax.col(c).iter().enumerate() {
            packed[i * b + c] = v;
        }
    }
    let partial: Vec<Mat<f64>> = (0..nd.div_ceil(ROWS_PER_TASK))
        .into_par_iter()
        .map(|task| {
            let start = task * ROWS_PER_TASK;
            let rows = ROWS_PER_TASK.min(nd - start);
            // |K̄| |X| on this chunk of rows (column i of a symmetric K̄ = row i)
            let mut y = Mat::<f64>::zeros(rows, b);
            let mut acc = vec![0.0f64; b];
            for (li, i) in (start..start + rows).enumerate() {
                acc.fill(0.0);
                for (&r, v) in k.row_idx_of_col_raw(i).iter().zip(k.val_of_col(i)) {
                    let va = v.abs();
                    for (a, &xv) in acc.iter_mut().zip(&packed[r * b..r * b + b]) {
                        *a += va * xv;
                    }
                }
                for (c, &a) in acc.iter().enumerate() {
                    y[(li, c)] = a;
                }
            }
            let mut g = Mat::<f64>::zeros(b, b);
            faer::linalg::matmul::matmul(
                g.as_mut(),
                faer::Accum::Replace,
                ax.as_ref().subrows(start, rows).transpose(),
                y.as_ref(),
                1.0,
                faer::Par::Seq,
            );
            g
        })
        .collect();
    let mut g = Mat::<f64>::zeros(b, b);
    for p in partial {
        g += &p;
    }
    g
}

/// Columns `c0 .. c0 + w` of X packed row by row (`out[i·w + c] = f(X[i, c0 + c])`), so that a
/// pass over K̄'s row i reads the w values of each of its entries' rows together.
fn packed_rows(x: MatRef<'_, f64>, c0: usize, w: usize, f: impl Fn(f64) -> f64) -> Vec<f64> {
    let nd = x.nrows();
    let mut out = vec![0.0f64; nd * w];
    for c in 0..w {
        let col = x.col(c0 + c);
        for i in 0..nd {
            out[i * w + c] = f(col[i]);
        }
    }
    out
}

/// Adds the row tasks' partial sums into `q` in task order (thread-count independent).
fn add_partial_sums(q: &mut [f64], partial: &[[f64; QUOTIENT_CHUNK]]) {
    for p in partial {
        for (s, &v) in q.iter_mut().zip(p) {
            *s += v;
        }
    }
}

/// `|x_j|ᵀ |K̄| |x_j|` per column of X: the diagonal of [`abs_gram`] (same units).
///
/// Only the diagonal is formed: K̄ is read once per [`QUOTIENT_CHUNK`] columns of X (packed row
/// by row), not once per column (at 60k DOF, 27 columns: the full Gram took ≈ 0.15 s). Row chunks
/// are shared among rayon's threads and their partial sums added in order (thread-count
/// independent).
pub fn abs_quotients(k: &SparseColMat<usize, f64>, x: MatRef<'_, f64>) -> Vec<f64> {
    let k = k.as_ref();
    let (nd, b) = (x.nrows(), x.ncols());
    let mut q = vec![0.0; b];
    let mut c0 = 0;
    while c0 < b {
        let w = QUOTIENT_CHUNK.min(b - c0);
        let ax = packed_rows(x, c0, w, f64::abs);
        let partial: Vec<[f64; QUOTIENT_CHUNK]> = (0..nd.div_ceil(ROWS_PER_TASK))
            .into_par_iter()
            .map(|task| {
                let start = task * ROWS_PER_TASK;
                let end = (start + ROWS_PER_TASK).min(nd);
                let mut sum = [0.0f64; QUOTIENT_CHUNK];
                for i in start..end {
                    // (|K̄| |X|)_i, column i of a symmetric K̄ = row i
                    let mut acc = [0.0f64; QUOTIENT_CHUNK];
                    for (&r, v) in k.row_idx_of_col_raw(i).iter().zip(k.val_of_col(i)) {
                        let (va, xr) = (v.abs(), &ax[r * w..r * w + w]);
                        for (a, &xv) in acc.iter_mut().zip(xr) {
                            *a += va * xv;
                        }
                    }
                    for (c, s) in sum.iter_mut().enumerate().take(w) {
                        *s += ax[i * w + c] * acc[c];
                    }
                }
                sum
            })
            .collect();
        add_partial_sums(&mut q[c0..c0 + w], &partial);
        c0 += w;
    }
    q
}

/// `Y = K̄ X` and the rounding bounds `|x_j|ᵀ|K̄||x_j|` of [`abs_quotients`] (rad²/s² for
/// M̄-unit columns) in one pass over `k` per [`QUOTIENT_CHUNK`] columns of X (N×b), for the
/// Rayleigh–Ritz residuals, which need both (docs/theory.md §13.23). Every entry of Y is summed in
/// the order of a column-by-column product and every bound in the order of [`abs_quotients`], so
/// both equal the separate products bit for bit on any thread count.
pub(crate) fn stiffness_and_abs_quotients(
    k: &SparseColMat<usize, f64>,
    x: MatRef<'_, f64>,
    mut y: MatMut<'_, f64>,
) -> Vec<f64> {
    let k = k.as_ref();
    let (nd, b) = (x.nrows(), x.ncols());
    let mut q = vec![0.0; b];
    let mut c0 = 0;
    while c0 < b {
        let w = QUOTIENT_CHUNK.min(b - c0);
        let xt = packed_rows(x, c0, w, |v| v);
        let mut yt = vec![0.0f64; nd * w];
        let partial: Vec<[f64; QUOTIENT_CHUNK]> = yt
            .par_chunks_mut(w * ROWS_PER_TASK)
            .enumerate()
            .map(|(task, out)| {
                let r0 = task * ROWS_PER_TASK;
                let mut sum = [0.0f64; QUOTIENT_CHUNK];
                for (li, o) in out.chunks_mut(w).enumerate() {
                    let i = r0 + li;
                    // row i of K̄ X and of |K̄||X| (column i of a symmetric K̄ = row i)
                    let (mut acc, mut abs) = ([0.0f64; QUOTIENT_CHUNK], [0.0f64; QUOTIENT_CHUNK]);
                    for (&r, &v) in k.row_idx_of_col_raw(i).iter().zip(k.val_of_col(i)) {
                        let (va, xr) = (v.abs(), &xt[r * w..r * w + w]);
                        for ((a, s), &xv) in acc.iter_mut().zip(abs.iter_mut()).zip(xr) {
                            *a += v * xv;
                            *s += va * xv.abs();
                        }
                    }
                    o.copy_from_slice(&acc[..w]);
                    for (c, s) in sum.iter_mut().enumerate().take(w) {
                        *s += xt[i * w + c].abs() * abs[c];
                    }
                }
                sum
            })
            .collect();
        add_partial_sums(&mut q[c0..c0 + w], &partial);
        for c in 0..w {
            let mut col = y.rb_mut().col_mut(c0 + c);
            for i in 0..nd {
                col[i] = yt[i * w + c];
            }
        }
        c0 += w;
    }
    q
}

/// Rounding bounds `b_j = |v_j|ᵀ E |v_j| + max_k |λ_k|` (rad²/s²) of the eigenvalues `λ_j` of a
/// reduced problem with coefficients `v` (m0×r, columns `v_j`), `E = |Ψ|ᵀ|K̄||Ψ|` the
/// [`abs_gram`] of the m0 basis columns (see the module documentation).
pub fn reduced_bounds(
    abs_gram: &Mat<f64>,
    coefficients: MatRef<'_, f64>,
    eigenvalues: &[f64],
) -> Vec<f64> {
    let dense = eigenvalues.iter().fold(0.0f64, |a, l| a.max(l.abs()));
    let av = Mat::from_fn(coefficients.nrows(), coefficients.ncols(), |i, j| {
        coefficients[(i, j)].abs()
    });
    let ev = abs_gram * &av;
    (0..av.ncols())
        .map(|j| {
            let q: f64 = (0..av.nrows()).map(|i| av[(i, j)] * ev[(i, j)]).sum();
            q + dense
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    /// Figures of the 1:1000 tet10 beam: rigid quotients ≈ 1e-2, bound ε·|φ|ᵀ|K̄||φ| ≈ 0.3–0.4,
    /// λ₁ ≈ 1.1e3: six zero modes, the bending pairs kept.
    #[test]
    fn slender_beam_figures_give_six() {
        let l = [-8e-3, -3e-3, 2e-3, 5e-3, 5e-3, 9e-3, 1116.0, 1116.0, 8480.0];
        let q = [
            1.3e15, 1.3e15, 1.3e15, 2e15, 1.3e15, 5.7e14, 1.5e15, 1.5e15, 1.5e15,
        ];
        assert_eq!(count_zero_modes(&l, &q, 1e-6), 6);
    }

    #[test]
    fn round_off_rule_counts_all_when_all_are_zero() {
        let l = [1e-4; 9];
        assert_eq!(count_zero_modes(&l, &[1e12; 9], 1e-6), 9);
    }

    #[test]
    fn round_off_rule_keeps_soft_elastic_modes() {
        // 10 rad²/s² is 4.5e3 times ε·|φ|ᵀ|K̄||φ| for |φ|ᵀ|K̄||φ| = 1e13
        assert_eq!(count_zero_modes(&[0.0, 10.0, 1e6], &[1e13; 3], 1e-6), 1);
        // a slightly negative value far below the first elastic one is zero even above the bound
        assert_eq!(count_zero_modes(&[-1e-7, 10.0, 1e6], &[1.0; 3], 1e-6), 1);
    }

    #[test]
    fn no_zero_mode_in_a_supported_spectrum() {
        assert_eq!(
            count_zero_modes(&[28.0, 1.1e3, 8.5e3], &[1.5e15; 3], 1e-6),
            0
        );
    }

    /// A 2×2 spring `[[2, −1], [−1, 2]]` and X = [[1, −1], [2, 0]] (column-wise):
    /// |X|ᵀ|K||X| computed by hand.
    #[test]
    fn abs_gram_by_hand() {
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(
            2,
            2,
            &[
                Triplet::new(0, 0, 2.0),
                Triplet::new(1, 0, -1.0),
                Triplet::new(0, 1, -1.0),
                Triplet::new(1, 1, 2.0),
            ],
        )
        .unwrap();
        let x = faer::mat![[1.0, -1.0], [2.0, 0.0]];
        let g = abs_gram(&k, x.as_ref());
        // |K||X| = [[2+2, 2], [1+4, 1]] = [[4, 2], [5, 1]]; |X|ᵀ· = [[4+10, 2+2], [4, 2]]
        let expected = [[14.0, 4.0], [4.0, 2.0]];
        for i in 0..2 {
            for j in 0..2 {
                assert_eq!(g[(i, j)], expected[i][j], "({i}, {j})");
            }
        }
        assert_eq!(abs_quotients(&k, x.as_ref()), vec![14.0, 2.0]);
        // one coefficient column (1, −1): |v|ᵀE|v| = 14 + 4 + 4 + 2 = 24, plus max |λ| = 3
        let v = faer::mat![[1.0], [-1.0]];
        assert_eq!(reduced_bounds(&g, v.as_ref(), &[3.0]), vec![27.0]);
    }

    /// The fused pass equals the separate products bit for bit: K̄X against
    /// `Pencil::apply_stiffness`, the bounds against [`abs_quotients`], on one and two threads
    /// (9 000 rows: three row tasks; 11 columns: a full chunk and a partial one).
    #[test]
    fn fused_stiffness_and_bounds_equal_the_separate_products() {
        let nodes = 3000;
        let nd = 3 * nodes;
        let mut rng = super::super::rng::SplitMix64::new(7);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let mut t = Vec::new();
        for i in 0..nd {
            t.push(Triplet::new(i, i, 4.0 + uniform()));
            for d in [1, 5, 97, 4099] {
                if i + d < nd {
                    let v = uniform();
                    t.push(Triplet::new(i, i + d, v));
                    t.push(Triplet::new(i + d, i, v));
                }
            }
        }
        let k = SparseColMat::<usize, f64>::try_new_from_triplets(nd, nd, &t).unwrap();
        let m_s = SparseColMat::<usize, f64>::try_new_from_triplets(
            nodes,
            nodes,
            &(0..nodes)
                .map(|i| Triplet::new(i, i, 1.0))
                .collect::<Vec<_>>(),
        )
        .unwrap();
        let x = Mat::from_fn(nd, 11, |_, _| uniform());
        let pencil = super::super::pencil::Pencil::new(&k, &m_s);
        let mut kx = Mat::zeros(nd, 11);
        pencil.apply_stiffness(x.as_ref(), kx.as_mut());
        let bounds = abs_quotients(&k, x.as_ref());
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut y = Mat::zeros(nd, 11);
            let q = pool.install(|| stiffness_and_abs_quotients(&k, x.as_ref(), y.as_mut()));
            assert_eq!(q, bounds, "{threads} thread(s)");
            for j in 0..11 {
                for i in 0..nd {
                    assert_eq!(y[(i, j)].to_bits(), kx[(i, j)].to_bits(), "({i}, {j})");
                }
            }
        }
    }
}
