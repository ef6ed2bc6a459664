//! The inverse's two substitutions of [`super::invert_with`], row by row ("left-looking"): each
//! row of X is kept in registers, a strip of up to 16 columns at a time, while the rows it
//! depends on are subtracted from it, instead of each update loading and storing the row
//! ("right-looking"). Every row receives the same fused multiply-adds in the same order as in
//! the right-looking loops (forward: k = 0, 1, … i − 1; backward: k = n − 1, … i + 1, then the
//! scaling), so the inverse is bit for bit the same; only the loads and stores are fewer.

use std::arch::x86_64::{
    __m256d, _mm256_fnmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setzero_pd,
    _mm256_storeu_pd,
};

/// X ← L⁻¹ X (unit lower L of the packed factor `lu`, n × n column-major) for X row-major with
/// rows of `ld` entries (`ld` a multiple of 4, at least n).
///
/// # Safety
/// The CPU must support AVX2 and FMA; `lu` holds n² and `x` n · ld entries.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn forward(n: usize, ld: usize, lu: &[f64], x: &mut [f64]) {
    assert!(lu.len() >= n * n && x.len() >= n * ld && ld.is_multiple_of(4));
    for i in 1..n {
        // row i − Σ_{k<i} L[i, k] row k, k ascending (the rows k < i are final)
        // SAFETY: the strips cover columns below ld of rows below n (lengths asserted)
        unsafe { strips::<false>(n, ld, lu.as_ptr(), x.as_mut_ptr(), i, 1.0) };
    }
}

/// X ← U⁻¹ X (upper U of the packed factor), X as in [`forward`].
///
/// # Safety
/// As [`forward`].
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn backward(n: usize, ld: usize, lu: &[f64], x: &mut [f64]) {
    assert!(lu.len() >= n * n && x.len() >= n * ld && ld.is_multiple_of(4));
    for i in (0..n).rev() {
        // (row i − Σ_{k>i} U[i, k] row k, k descending) / U[i, i]
        let inv = 1.0 / lu[i * n + i];
        // SAFETY: as in `forward`
        unsafe { strips::<true>(n, ld, lu.as_ptr(), x.as_mut_ptr(), i, inv) };
    }
}

/// Row `i` of X minus Σ_k c_k row k — forward (`BACK` false): k = 0 … i − 1, c_k = L[i, k];
/// backward: k = n − 1 … i + 1, c_k = U[i, k], then times `scale` — with zero c_k skipped, as
/// the right-looking loops skip them; strips of 16, 8, 4 columns.
///
/// # Safety
/// AVX2 and FMA; `lu` n² entries, `x` n · ld, i < n, ld a multiple of 4.
#[target_feature(enable = "avx2,fma")]
unsafe fn strips<const BACK: bool>(
    n: usize,
    ld: usize,
    lu: *const f64,
    x: *mut f64,
    i: usize,
    scale: f64,
) {
    let mut o = 0;
    // SAFETY: each strip reads and writes columns o .. o + 4C ≤ ld of rows below n
    unsafe {
        while o + 16 <= ld {
            strip::<4, BACK>(n, ld, lu, x, i, o, scale);
            o += 16;
        }
        if o + 8 <= ld {
            strip::<2, BACK>(n, ld, lu, x, i, o, scale);
            o += 8;
        }
        if o + 4 <= ld {
            strip::<1, BACK>(n, ld, lu, x, i, o, scale);
        }
    }
}

/// [`strips`] on the C chunks of 4 columns from column `o`, held in C registers.
///
/// # Safety
/// As [`strips`], with o + 4C ≤ ld.
#[target_feature(enable = "avx2,fma")]
#[inline]
#[allow(clippy::too_many_arguments)] // one row's strip: the factor, X and where
unsafe fn strip<const C: usize, const BACK: bool>(
    n: usize,
    ld: usize,
    lu: *const f64,
    x: *mut f64,
    i: usize,
    o: usize,
    scale: f64,
) {
    // SAFETY: row i's columns o .. o + 4C and those of every row k < n lie inside x, and
    // lu[k n + i] inside lu (caller's bounds)
    unsafe {
        let row = x.add(i * ld + o);
        let mut acc: [__m256d; C] = [_mm256_setzero_pd(); C];
        for (c, a) in acc.iter_mut().enumerate() {
            *a = _mm256_loadu_pd(row.add(4 * c));
        }
        let count = if BACK { n - 1 - i } else { i };
        for t in 0..count {
            let k = if BACK { n - 1 - t } else { t };
            let coef = *lu.add(k * n + i);
            if coef != 0.0 {
                let b = _mm256_set1_pd(coef);
                let src = x.add(k * ld + o);
                for (c, a) in acc.iter_mut().enumerate() {
                    *a = _mm256_fnmadd_pd(b, _mm256_loadu_pd(src.add(4 * c)), *a);
                }
            }
        }
        if BACK {
            let b = _mm256_set1_pd(scale);
            for a in acc.iter_mut() {
                *a = _mm256_mul_pd(*a, b);
            }
        }
        for (c, a) in acc.iter().enumerate() {
            _mm256_storeu_pd(row.add(4 * c), *a);
        }
    }
}
