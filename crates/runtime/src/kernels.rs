//! Small dense kernels of the per-iteration work: the column-major matrix–vector product used
//! by the FFRF Gram products and by the kept inverse of the Newton matrix (AVX2 + FMA when the
//! CPU has them, checked at run time; portable code otherwise).

/// True when the CPU has AVX2 and FMA, so the `*_avx2` kernels of the runtime may run (checked
/// at run time; the standard library caches the answer). The one CPU check of the crate.
#[inline(always)]
pub(crate) fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// True when the CPU has AVX (the `*_avx` kernels may run), checked at run time.
#[inline(always)]
pub(crate) fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `out += A α` for A stored column-major with `out.len()` rows (columns contiguous): one axpy
/// per column. Uses AVX2+FMA when the CPU has it (checked at run time), else portable code.
pub(crate) fn gemv_columns(a: &[f64], alpha: &[f64], out: &mut [f64]) {
    let rows = out.len();
    if rows == 0 {
        return;
    }
    assert_eq!(a.len(), rows * alpha.len(), "gemv_columns: shape");
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { gemv_columns_avx2(a, alpha, out) };
            return;
        }
    }
    gemv_columns_portable(a, alpha, out);
}

#[inline(always)]
fn gemv_columns_portable(a: &[f64], alpha: &[f64], out: &mut [f64]) {
    let rows = out.len();
    // four columns per pass over `out` (a quarter of its loads and stores)
    let quads = alpha.len() / 4;
    for (cols, x) in a
        .chunks_exact(4 * rows)
        .zip(alpha.chunks_exact(4))
        .take(quads)
    {
        let (c0, rest) = cols.split_at(rows);
        let (c1, rest) = rest.split_at(rows);
        let (c2, c3) = rest.split_at(rows);
        for ((((o, a0), a1), a2), a3) in out.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *o += a0 * x[0] + a1 * x[1] + a2 * x[2] + a3 * x[3];
        }
    }
    for (col, x) in a.chunks_exact(rows).zip(alpha).skip(4 * quads) {
        for (o, c) in out.iter_mut().zip(col) {
            *o += c * x;
        }
    }
}

/// Register-blocked `out += A α`: 48 (then 16, 8, 4) rows of `out` stay in registers while
/// every column is added to them, so each entry of A is loaded once, `out` only once per block
/// and each α_k broadcast once per block.
///
/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn gemv_columns_avx2(a: &[f64], alpha: &[f64], out: &mut [f64]) {
    use std::arch::x86_64::*;
    let rows = out.len();
    let cols = alpha.len();
    debug_assert_eq!(a.len(), rows * cols);
    let ap = a.as_ptr();
    let op = out.as_mut_ptr();
    let mut r = 0;
    // SAFETY: every access is at row r + i < rows of a column k < cols, i.e. inside
    // a (rows·cols entries, asserted by the caller) and out (rows entries).
    // 48 rows in twelve registers: one broadcast of α_k per 48 rows instead of per 16 (the
    // stacked Gram products of the floating-frame bodies, 9m and 3m rows); each row's sum runs
    // over the columns in the same order as in the smaller blocks, so the result is the same
    while r + 48 <= rows {
        let mut c = [_mm256_setzero_pd(); 12];
        for (i, ci) in c.iter_mut().enumerate() {
            *ci = _mm256_loadu_pd(op.add(r + 4 * i));
        }
        let mut col = ap.add(r);
        for &x in alpha {
            let b = _mm256_set1_pd(x);
            for (i, ci) in c.iter_mut().enumerate() {
                *ci = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4 * i)), b, *ci);
            }
            col = col.add(rows);
        }
        for (i, ci) in c.iter().enumerate() {
            _mm256_storeu_pd(op.add(r + 4 * i), *ci);
        }
        r += 48;
    }
    while r + 16 <= rows {
        let mut c0 = _mm256_loadu_pd(op.add(r));
        let mut c1 = _mm256_loadu_pd(op.add(r + 4));
        let mut c2 = _mm256_loadu_pd(op.add(r + 8));
        let mut c3 = _mm256_loadu_pd(op.add(r + 12));
        let mut col = ap.add(r);
        for &x in alpha {
            let b = _mm256_set1_pd(x);
            c0 = _mm256_fmadd_pd(_mm256_loadu_pd(col), b, c0);
            c1 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4)), b, c1);
            c2 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(8)), b, c2);
            c3 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(12)), b, c3);
            col = col.add(rows);
        }
        _mm256_storeu_pd(op.add(r), c0);
        _mm256_storeu_pd(op.add(r + 4), c1);
        _mm256_storeu_pd(op.add(r + 8), c2);
        _mm256_storeu_pd(op.add(r + 12), c3);
        r += 16;
    }
    // 8 rows (the modal blocks of an 8-mode body) in two registers
    if r + 8 <= rows {
        let mut c0 = _mm256_loadu_pd(op.add(r));
        let mut c1 = _mm256_loadu_pd(op.add(r + 4));
        let mut col = ap.add(r);
        for &x in alpha {
            let b = _mm256_set1_pd(x);
            c0 = _mm256_fmadd_pd(_mm256_loadu_pd(col), b, c0);
            c1 = _mm256_fmadd_pd(_mm256_loadu_pd(col.add(4)), b, c1);
            col = col.add(rows);
        }
        _mm256_storeu_pd(op.add(r), c0);
        _mm256_storeu_pd(op.add(r + 4), c1);
        r += 8;
    }
    while r + 4 <= rows {
        let mut c0 = _mm256_loadu_pd(op.add(r));
        let mut col = ap.add(r);
        for &x in alpha {
            c0 = _mm256_fmadd_pd(_mm256_loadu_pd(col), _mm256_set1_pd(x), c0);
            col = col.add(rows);
        }
        _mm256_storeu_pd(op.add(r), c0);
        r += 4;
    }
    for i in r..rows {
        let mut s = out[i];
        for (k, &x) in alpha.iter().enumerate() {
            s += a[k * rows + i] * x;
        }
        out[i] = s;
    }
}

#[cfg(test)]
mod tests {
    use super::{gemv_columns, gemv_columns_portable};

    /// The SIMD kernel (register-blocked) and the portable one equal a plain double loop for
    /// every shape around the block sizes 48, 16, 8 and 4.
    #[test]
    fn gemv_columns_equals_a_plain_loop() {
        let mut seed = 1u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for rows in [
            0usize, 1, 3, 4, 5, 8, 9, 12, 15, 16, 17, 24, 27, 36, 47, 48, 49, 64, 90, 96, 144, 147,
        ] {
            for cols in [0usize, 1, 2, 3, 4, 5, 16, 17] {
                let a: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
                let x: Vec<f64> = (0..cols).map(|_| next()).collect();
                let y0: Vec<f64> = (0..rows).map(|_| next()).collect();
                let mut expected = y0.clone();
                for (i, e) in expected.iter_mut().enumerate() {
                    for (k, xk) in x.iter().enumerate() {
                        *e += a[k * rows + i] * xk;
                    }
                }
                let mut fast = y0.clone();
                gemv_columns(&a, &x, &mut fast);
                let mut portable = y0.clone();
                if rows > 0 {
                    gemv_columns_portable(&a, &x, &mut portable);
                }
                for i in 0..rows {
                    let tol = 1e-14 * (1.0 + expected[i].abs()) * (cols as f64 + 1.0);
                    assert!(
                        (fast[i] - expected[i]).abs() <= tol,
                        "rows {rows} cols {cols} row {i}: {} vs {}",
                        fast[i],
                        expected[i]
                    );
                    assert!((portable[i] - expected[i]).abs() <= tol);
                }
            }
        }
    }

    /// The 48-row register block gives each row exactly the sum of the 16-row block (the same
    /// fused multiply-adds over the columns in the same order): a product over 147 rows equals,
    /// bit for bit, the products over its 16-row slices and its 3-row tail.
    #[test]
    fn the_48_row_block_sums_like_the_16_row_block() {
        let (rows, cols) = (147usize, 17usize);
        let a: Vec<f64> = (0..rows * cols)
            .map(|i| ((i * 7919) % 1013) as f64 / 97.0 - 5.0)
            .collect();
        let x: Vec<f64> = (0..cols).map(|k| (k as f64 * 0.37).sin()).collect();
        let y0: Vec<f64> = (0..rows).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut whole = y0.clone();
        gemv_columns(&a, &x, &mut whole);
        let mut start = 0;
        while start < rows {
            let len = (rows - start).min(16);
            let slice: Vec<f64> = (0..cols)
                .flat_map(|k| a[k * rows + start..k * rows + start + len].iter().copied())
                .collect();
            let mut part = y0[start..start + len].to_vec();
            gemv_columns(&slice, &x, &mut part);
            for (i, p) in part.iter().enumerate() {
                assert_eq!(p.to_bits(), whole[start + i].to_bits(), "row {}", start + i);
            }
            start += len;
        }
    }
}
