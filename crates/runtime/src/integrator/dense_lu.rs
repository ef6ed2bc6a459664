//! LU with partial pivoting of the small dense iteration matrices (a few tens of unknowns: rigid
//! and reduced bodies with their constraint rows), column-major, with every inner loop an axpy
//! over a contiguous column (no reductions, so the compiler vectorises them).
//!
//! Same contract as nalgebra's `LU::solve_mut`, which it replaces on the per-iteration path: the
//! solve reports failure when a pivot is exactly zero (a structurally singular matrix).

use nalgebra::DMatrix;

#[cfg(target_arch = "x86_64")]
mod left_looking;

/// P A = L U of an n×n matrix; L unit lower and U upper share `lu` (column-major).
#[derive(Debug, Clone)]
pub(crate) struct DenseLu {
    n: usize,
    lu: Vec<f64>,
    /// Row interchanges in LAPACK order: at step k, rows k and `swaps[k]` were exchanged.
    swaps: Vec<usize>,
    singular: bool,
    /// First column whose pivot candidates were not finite (inf/NaN entries), if any.
    non_finite: Option<usize>,
    /// A⁻¹ (column-major, columns padded to a multiple of 4 rows), when formed by
    /// [`DenseLu::with_inverse`].
    inverse: Option<Vec<f64>>,
}

impl DenseLu {
    /// Factorises the square matrix `a`.
    pub(crate) fn new(a: &DMatrix<f64>) -> DenseLu {
        let n = a.nrows();
        assert_eq!(a.ncols(), n, "DenseLu: square matrix");
        let mut lu = a.as_slice().to_vec();
        let mut swaps: Vec<usize> = (0..n).collect();
        let non_finite = (0..n).find(|&j| lu[j * n..(j + 1) * n].iter().any(|v| !v.is_finite()));
        // like nalgebra's LU, non-finite entries are not refused here: they propagate into the
        // solution, where the integrators report them with the body they belong to
        let singular = if avx2() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { factor_in_place_avx2(n, &mut lu, &mut swaps) }
        } else {
            factor_in_place(n, &mut lu, &mut swaps)
        };
        DenseLu {
            n,
            lu,
            swaps,
            singular,
            non_finite,
            inverse: None,
        }
    }

    /// The first column of A with an infinite or NaN entry (the factor is then unusable).
    pub(crate) fn non_finite_column(&self) -> Option<usize> {
        self.non_finite
    }

    /// Also forms A⁻¹ (n solves), so that each later solve is one matrix–vector product: for a
    /// matrix kept over many Newton iterations (modified Newton), where a solve with the packed
    /// factor costs several times more on tens of unknowns (short, unvectorisable triangular
    /// loops). The increments of Newton only need to be accurate to the matrix's own error.
    pub(crate) fn with_inverse(mut self) -> DenseLu {
        if self.singular {
            return self;
        }
        let (n, lu, swaps) = (self.n, &self.lu, &self.swaps);
        let inv = if avx2() {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { invert_avx2(n, lu, swaps) }
        } else {
            invert(n, lu, swaps)
        };
        self.inverse = Some(inv);
        self
    }

    /// A⁻¹ when [`DenseLu::with_inverse`] formed it: column-major, each column padded with
    /// zeros to a multiple of 4 rows.
    pub(crate) fn inverse(&self) -> Option<&[f64]> {
        self.inverse.as_deref()
    }

    /// Solves A x = b in place (`y` holds b on entry); false if a pivot was zero.
    pub(crate) fn solve_mut(&self, y: &mut [f64]) -> bool {
        let n = self.n;
        assert_eq!(y.len(), n, "DenseLu: right-hand side length");
        if self.singular {
            return false;
        }
        if let Some(inv) = &self.inverse {
            apply_inverse(n, inv, y);
            return true;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if crate::kernels::has_avx2_fma() {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { substitute_avx2(n, &self.lu, &self.swaps, y) };
                return true;
            }
        }
        substitute(n, &self.lu, &self.swaps, y);
        true
    }
}

/// P A = L U in place (column-major `lu`, LAPACK-order `swaps`); true if a pivot was zero.
#[inline(always)]
fn factor_in_place(n: usize, lu: &mut [f64], swaps: &mut [usize]) -> bool {
    let mut singular = false;
    for k in 0..n {
        let col = &lu[k * n..(k + 1) * n];
        let (mut p, mut best) = (k, col[k].abs());
        for (i, v) in col.iter().enumerate().skip(k + 1) {
            if v.abs() > best {
                p = i;
                best = v.abs();
            }
        }
        if best == 0.0 {
            singular = true;
            continue;
        }
        swaps[k] = p;
        if p != k {
            for j in 0..n {
                lu.swap(j * n + k, j * n + p);
            }
        }
        let (left, right) = lu.split_at_mut((k + 1) * n);
        let lcol = &mut left[k * n..];
        let inv = 1.0 / lcol[k];
        for l in &mut lcol[k + 1..] {
            *l *= inv;
        }
        let lcol = &lcol[k + 1..];
        for col in right.chunks_exact_mut(n) {
            let u = col[k];
            if u != 0.0 {
                for (c, l) in col[k + 1..].iter_mut().zip(lcol) {
                    *c -= l * u;
                }
            }
        }
    }
    singular
}

/// Rows rounded up to whole 4-lane chunks: the padded loops then have no scalar remainder.
fn padded(n: usize) -> usize {
    n.div_ceil(4) * 4
}

/// y ← y − a x over whole 4-lane chunks (one vector operation each with AVX2).
#[inline(always)]
fn axpy_chunks(y: &mut [f64], a: f64, x: &[f64]) {
    for (yc, xc) in y.chunks_exact_mut(4).zip(x.chunks_exact(4)) {
        // all loads before the stores: the chunk is one vector operation even where the
        // compiler cannot prove that `y` and `x` do not overlap
        let xv = [xc[0], xc[1], xc[2], xc[3]];
        let yv = [yc[0], yc[1], yc[2], yc[3]];
        let r = [
            yv[0] - a * xv[0],
            yv[1] - a * xv[1],
            yv[2] - a * xv[2],
            yv[3] - a * xv[3],
        ];
        yc.copy_from_slice(&r);
    }
}

/// y ← y − a x over whole 4-lane chunks with AVX2/FMA intrinsics (the compiler does not
/// vectorise the portable loop reliably: measured 11 instructions per chunk). The
/// right-looking inverse with it is the reference of the left-looking one's test.
///
/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(all(target_arch = "x86_64", test))]
#[target_feature(enable = "avx2,fma")]
unsafe fn axpy_chunks_avx2(y: &mut [f64], a: f64, x: &[f64]) {
    use std::arch::x86_64::{_mm256_fnmadd_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_storeu_pd};
    let len = y.len().min(x.len()) / 4 * 4;
    let va = _mm256_set1_pd(a);
    let mut i = 0;
    while i < len {
        // SAFETY: i + 4 ≤ len ≤ both lengths; unaligned loads and stores
        unsafe {
            let xv = _mm256_loadu_pd(x.as_ptr().add(i));
            let yv = _mm256_loadu_pd(y.as_ptr().add(i));
            _mm256_storeu_pd(y.as_mut_ptr().add(i), _mm256_fnmadd_pd(va, xv, yv));
        }
        i += 4;
    }
}

/// A⁻¹ from the packed factor, column-major with columns padded to [`padded`]`(n)` rows.
#[inline(always)]
fn invert(n: usize, lu: &[f64], swaps: &[usize]) -> Vec<f64> {
    invert_with(n, lu, swaps, axpy_chunks)
}

/// [`invert`] with the given chunked axpy (right-looking: each update of a row is one axpy).
#[inline(always)]
fn invert_with(
    n: usize,
    lu: &[f64],
    swaps: &[usize],
    axpy_chunks: impl Fn(&mut [f64], f64, &[f64]),
) -> Vec<f64> {
    let ld = padded(n);
    // X = A⁻¹ by substitution on all n right-hand sides at once, X row-major with rows of ld
    // entries: every update is an axpy over whole rows (the padding stays zero)
    let mut x = permuted_identity(n, swaps);
    for k in 0..n {
        let (top, bottom) = x.split_at_mut((k + 1) * ld);
        let row_k = &top[k * ld..];
        for (i, row_i) in bottom.chunks_exact_mut(ld).enumerate() {
            let l = lu[k * n + k + 1 + i];
            if l != 0.0 {
                axpy_chunks(row_i, l, row_k);
            }
        }
    }
    for k in (0..n).rev() {
        let (top, rest) = x.split_at_mut(k * ld);
        let row_k = &mut rest[..ld];
        let inv = 1.0 / lu[k * n + k];
        for v in row_k.iter_mut() {
            *v *= inv;
        }
        for (i, row_i) in top.chunks_exact_mut(ld).enumerate() {
            let u = lu[k * n + i];
            if u != 0.0 {
                axpy_chunks(row_i, u, row_k);
            }
        }
    }
    column_major(n, &x)
}

/// P I, row-major with rows of [`padded`]`(n)` entries (the padding zero): the right-hand
/// sides of the inverse's substitutions.
fn permuted_identity(n: usize, swaps: &[usize]) -> Vec<f64> {
    let ld = padded(n);
    let mut x = vec![0.0; n * ld];
    for i in 0..n {
        x[i * ld + i] = 1.0;
    }
    for (k, &p) in swaps.iter().enumerate() {
        if p != k {
            for j in 0..ld {
                x.swap(k * ld + j, p * ld + j);
            }
        }
    }
    x
}

/// The row-major X (rows of [`padded`]`(n)`) transposed to column-major, columns of
/// [`padded`]`(n)` rows (padding zero).
fn column_major(n: usize, x: &[f64]) -> Vec<f64> {
    let ld = padded(n);
    let mut inv = vec![0.0; n * ld];
    for i in 0..n {
        for j in 0..n {
            inv[j * ld + i] = x[i * ld + j];
        }
    }
    inv
}

/// True when the CPU has AVX2 and FMA (the `*_avx2` variants may run).
#[inline(always)]
fn avx2() -> bool {
    crate::kernels::has_avx2_fma()
}

/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn factor_in_place_avx2(n: usize, lu: &mut [f64], swaps: &mut [usize]) -> bool {
    factor_in_place(n, lu, swaps)
}

/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn invert_avx2(n: usize, lu: &[f64], swaps: &[usize]) -> Vec<f64> {
    // the same fused operations in the same order as the right-looking
    // `invert_with(n, lu, swaps, axpy_chunks_avx2)`, with each row held in registers
    let mut x = permuted_identity(n, swaps);
    // SAFETY: this function runs only where AVX2 and FMA are available; x holds n rows of
    // padded(n) entries and lu n² entries
    unsafe {
        left_looking::forward(n, padded(n), lu, &mut x);
        left_looking::backward(n, padded(n), lu, &mut x);
    }
    column_major(n, &x)
}

/// # Safety
/// None: on other architectures this stand-in is never called (`has_avx2_fma()` is false there).
#[cfg(not(target_arch = "x86_64"))]
unsafe fn factor_in_place_avx2(n: usize, lu: &mut [f64], swaps: &mut [usize]) -> bool {
    factor_in_place(n, lu, swaps)
}

/// # Safety
/// None: on other architectures this stand-in is never called (`has_avx2_fma()` is false there).
#[cfg(not(target_arch = "x86_64"))]
unsafe fn invert_avx2(n: usize, lu: &[f64], swaps: &[usize]) -> Vec<f64> {
    invert(n, lu, swaps)
}

/// y ← A⁻¹ y, one axpy per (contiguous, padded) column of A⁻¹.
fn apply_inverse(n: usize, inv: &[f64], y: &mut [f64]) {
    let ld = padded(n);
    // only the `ld` entries used are zeroed (the whole 512-byte array was, at every solve)
    let mut out = [std::mem::MaybeUninit::<f64>::uninit(); 64];
    let mut heap = Vec::new();
    let out: &mut [f64] = if ld <= out.len() {
        let out = &mut out[..ld];
        for o in out.iter_mut() {
            o.write(0.0);
        }
        // SAFETY: every entry of `out` was initialised just above.
        unsafe { &mut *(out as *mut [std::mem::MaybeUninit<f64>] as *mut [f64]) }
    } else {
        heap.resize(ld, 0.0);
        &mut heap
    };
    // out = A⁻¹ y over the padded columns (register-blocked: `out` stays in registers)
    crate::kernels::gemv_columns(inv, y, out);
    y.copy_from_slice(&out[..n]);
}

/// Forward and back substitution with the packed factor (column-major `lu`).
#[inline(always)]
fn substitute(n: usize, lu: &[f64], swaps: &[usize], y: &mut [f64]) {
    for (k, &p) in swaps.iter().enumerate() {
        y.swap(k, p);
    }
    // L y = P b: column k of L eliminates y[k] from the rows below
    for k in 0..n {
        let yk = y[k];
        if yk != 0.0 {
            let col = &lu[k * n + k + 1..(k + 1) * n];
            for (yi, l) in y[k + 1..].iter_mut().zip(col) {
                *yi -= l * yk;
            }
        }
    }
    // U x = y: column k of U eliminates x[k] from the rows above
    for k in (0..n).rev() {
        let col = &lu[k * n..k * n + k + 1];
        let xk = y[k] / col[k];
        y[k] = xk;
        for (yi, u) in y[..k].iter_mut().zip(&col[..k]) {
            *yi -= u * xk;
        }
    }
}

/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn substitute_avx2(n: usize, lu: &[f64], swaps: &[usize], y: &mut [f64]) {
    substitute(n, lu, swaps, y);
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    #[test]
    fn solves_like_nalgebra() {
        let n = 29;
        // a saddle-point matrix like the iteration matrix: SPD block and constraint rows
        let mut a = DMatrix::from_fn(n, n, |i, j| {
            if i < 23 && j < 23 {
                1.0 / (1.0 + i as f64 + j as f64) + if i == j { 2.0 } else { 0.0 }
            } else if i >= 23 && j >= 23 {
                0.0
            } else {
                ((i * 7 + j * 3) % 11) as f64 - 5.0
            }
        });
        a[(0, 0)] = 0.0; // forces a pivot exchange in the first column
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        let mut x = b.as_slice().to_vec();
        assert!(DenseLu::new(&a).solve_mut(&mut x));
        let mut y = b.clone();
        assert!(a.clone().lu().solve_mut(&mut y));
        let scale = y.amax();
        for (u, v) in x.iter().zip(y.iter()) {
            assert!((u - v).abs() <= 1e-12 * scale, "{u} vs {v}");
        }
        let r = &a * DVector::from_vec(x) - b;
        assert!(r.amax() < 1e-12, "residual {}", r.amax());
    }

    #[test]
    fn inverse_solves_like_the_factor() {
        for n in [3, 29, 70] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                ((i * 13 + j * 7) % 17) as f64 - 8.0 + if i == j { 30.0 } else { 0.0 }
            });
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
            let lu = DenseLu::new(&a);
            let (mut x, mut y) = (b.clone(), b.clone());
            assert!(lu.solve_mut(&mut x));
            assert!(lu.with_inverse().solve_mut(&mut y));
            for (u, v) in x.iter().zip(&y) {
                assert!(
                    (u - v).abs() <= 1e-13 * (1.0 + u.abs()),
                    "n = {n}: {u} vs {v}"
                );
            }
        }
    }

    /// The left-looking AVX2 inverse equals the right-looking one (one axpy per update) bit
    /// for bit, with and without pivot exchanges and zero multipliers, on sizes around the
    /// strips of 16, 8 and 4 columns.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn left_looking_inverse_equals_the_right_looking_one_bitwise() {
        if !avx2() {
            return;
        }
        for n in [1, 3, 4, 5, 8, 12, 17, 18, 20, 29, 33, 70] {
            let mut a = DMatrix::from_fn(n, n, |i, j| {
                let v = ((i * 13 + j * 7) % 17) as f64 - 8.0 + 0.37 * (i as f64 - j as f64).sin();
                if (i + 2 * j) % 5 == 0 && i != j {
                    0.0 // zero multipliers in L and U
                } else if i == j {
                    v + 12.0
                } else {
                    v
                }
            });
            if n > 1 {
                a[(0, 0)] = 0.0; // a pivot exchange in the first column
            }
            let lu = DenseLu::new(&a);
            // SAFETY: AVX2 and FMA checked above
            let left = unsafe { invert_avx2(n, &lu.lu, &lu.swaps) };
            let right = invert_with(n, &lu.lu, &lu.swaps, |y, s, x| unsafe {
                axpy_chunks_avx2(y, s, x)
            });
            assert_eq!(left.len(), right.len());
            for (k, (l, r)) in left.iter().zip(&right).enumerate() {
                assert_eq!(l.to_bits(), r.to_bits(), "n = {n}, entry {k}: {l} vs {r}");
            }
            // and it is the inverse
            let ld = padded(n);
            let inv = DMatrix::from_fn(n, n, |i, j| left[j * ld + i]);
            let err = (&a * inv - DMatrix::<f64>::identity(n, n)).amax();
            assert!(err < 1e-10, "n = {n}: ‖A A⁻¹ − I‖ = {err}");
        }
    }

    #[test]
    fn singular_matrix_is_reported() {
        let mut a = DMatrix::<f64>::identity(4, 4);
        a[(2, 2)] = 0.0;
        let mut x = vec![1.0; 4];
        assert!(!DenseLu::new(&a).solve_mut(&mut x));
        assert!(!DenseLu::new(&a).with_inverse().solve_mut(&mut x));
        assert!(DenseLu::new(&DMatrix::<f64>::zeros(0, 0)).solve_mut(&mut []));
    }
}
