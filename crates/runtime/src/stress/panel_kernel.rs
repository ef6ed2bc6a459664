//! The single-precision panel product C = A Z of the batched stress evaluation
//! (docs/theory.md §13.20): A a panel of the stress-mode rows (h × m, column-major, column
//! stride `lda`), Z the modal coordinates of a batch (m × b, column-major), C the panel's
//! product (h × b, column-major). The inner dimension m is small (the body's modes, ≤ a few
//! dozen), so a register tile of 24 rows × 4 columns of C stays in twelve AVX registers while
//! the m columns of A pass by; every entry is one fused multiply–add chain over j = 0 … m−1
//! in that order, c = fma(a_{m−1}, z_{m−1}, … fma(a₀, z₀, 0)), the same sum on every path of
//! this module (AVX2 + FMA when the CPU has them, checked at run time; scalar fused
//! multiply–adds otherwise).

use crate::kernels::has_avx2_fma;

/// Rows of C per register tile (three vectors of eight f32).
const TILE_ROWS: usize = 24;

/// Columns of C per register tile.
const TILE_COLUMNS: usize = 4;

/// The shape of one panel product.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PanelShape {
    /// Rows h of A and C.
    pub rows: usize,
    /// Inner dimension m (columns of A, rows of Z).
    pub inner: usize,
    /// Columns b of Z and C.
    pub columns: usize,
    /// Column stride of A (≥ rows).
    pub lda: usize,
}

/// C = A Z in f32 (module doc), `a` starting at the panel's first row, `c` h × b contiguous.
///
/// # Panics
/// If the slices are shorter than the shape needs (a programming error of the caller).
pub fn panel_product(shape: PanelShape, a: &[f32], z: &[f32], c: &mut [f32]) {
    let PanelShape {
        rows,
        inner,
        columns,
        lda,
    } = shape;
    if rows == 0 || columns == 0 {
        return;
    }
    assert!(lda >= rows, "panel_product: column stride below the rows");
    assert!(
        inner == 0 || a.len() >= (inner - 1) * lda + rows,
        "panel_product: A too short"
    );
    assert!(z.len() >= inner * columns, "panel_product: Z too short");
    assert!(c.len() >= rows * columns, "panel_product: C too short");
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA; the lengths are checked above.
            unsafe { panel_product_avx2(shape, a, z, c) };
            return;
        }
    }
    panel_product_portable(shape, a, z, c);
}

/// Entry (i, r) of C = A Z: the fused chain over j in order (module doc).
#[inline(always)]
fn entry(shape: PanelShape, a: &[f32], z: &[f32], i: usize, r: usize) -> f32 {
    let zr = &z[r * shape.inner..(r + 1) * shape.inner];
    zr.iter()
        .enumerate()
        .fold(0.0f32, |s, (j, &x)| a[j * shape.lda + i].mul_add(x, s))
}

/// [`panel_product`] entry by entry with scalar fused multiply–adds (the same values as the
/// AVX2 kernel, bit for bit).
pub(crate) fn panel_product_portable(shape: PanelShape, a: &[f32], z: &[f32], c: &mut [f32]) {
    for r in 0..shape.columns {
        for i in 0..shape.rows {
            c[r * shape.rows + i] = entry(shape, a, z, i, r);
        }
    }
}

/// [`panel_product`] with AVX2 + FMA: tiles of [`TILE_ROWS`] × [`TILE_COLUMNS`] (and of 8 ×
/// [`TILE_COLUMNS`] below them), the remaining rows and columns by narrower tiles and scalar
/// chains.
///
/// # Safety
/// The CPU must support AVX2 and FMA, and the slices must hold the shape
/// ([`panel_product`] checks both).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn panel_product_avx2(shape: PanelShape, a: &[f32], z: &[f32], c: &mut [f32]) {
    let (h, b) = (shape.rows, shape.columns);
    let full_rows = h / TILE_ROWS * TILE_ROWS;
    let eight_rows = full_rows + (h - full_rows) / 8 * 8;
    let mut r = 0;
    while r < b {
        let n = TILE_COLUMNS.min(b - r);
        let mut i = 0;
        while i < full_rows {
            // SAFETY: rows i … i+24 and columns r … r+n lie inside the checked shape.
            unsafe { tile_dispatch::<3>(shape, a, z, c, i, r, n) };
            i += TILE_ROWS;
        }
        while i < eight_rows {
            // SAFETY: as above, rows i … i+8.
            unsafe { tile_dispatch::<1>(shape, a, z, c, i, r, n) };
            i += 8;
        }
        for i in eight_rows..h {
            for col in r..r + n {
                c[col * h + i] = entry(shape, a, z, i, col);
            }
        }
        r += n;
    }
}

/// One tile of `V` vectors of rows from row `i` and `n` ≤ 4 columns from column `r`.
///
/// # Safety
/// AVX2 + FMA; rows i … i + 8V and columns r … r + n inside the checked shape.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile_dispatch<const V: usize>(
    shape: PanelShape,
    a: &[f32],
    z: &[f32],
    c: &mut [f32],
    i: usize,
    r: usize,
    n: usize,
) {
    // SAFETY: forwarded from the caller.
    unsafe {
        match n {
            4 => tile::<V, 4>(shape, a, z, c, i, r),
            3 => tile::<V, 3>(shape, a, z, c, i, r),
            2 => tile::<V, 2>(shape, a, z, c, i, r),
            _ => tile::<V, 1>(shape, a, z, c, i, r),
        }
    }
}

/// The register tile: `V` × 8 rows from `i`, `N` columns from `r`, V·N accumulators.
///
/// # Safety
/// AVX2 + FMA; rows i … i + 8V and columns r … r + N inside the checked shape.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile<const V: usize, const N: usize>(
    shape: PanelShape,
    a: &[f32],
    z: &[f32],
    c: &mut [f32],
    i: usize,
    r: usize,
) {
    use std::arch::x86_64::*;
    let (m, lda, h) = (shape.inner, shape.lda, shape.rows);
    let mut acc = [[_mm256_setzero_ps(); N]; V];
    let (pa, pz) = (a.as_ptr(), z.as_ptr());
    for j in 0..m {
        // SAFETY: (j·lda + i + 8V) ≤ (m−1)·lda + h ≤ a.len(); (r + N − 1)·m + j < z.len().
        unsafe {
            let col = pa.add(j * lda + i);
            let av: [__m256; V] = std::array::from_fn(|v| _mm256_loadu_ps(col.add(8 * v)));
            for q in 0..N {
                let zb = _mm256_broadcast_ss(&*pz.add((r + q) * m + j));
                for (accv, &avv) in acc.iter_mut().zip(&av) {
                    accv[q] = _mm256_fmadd_ps(avv, zb, accv[q]);
                }
            }
        }
    }
    for q in 0..N {
        for (v, row) in acc.iter().enumerate() {
            // SAFETY: (r + q)·h + i + 8V ≤ h·b ≤ c.len().
            unsafe { _mm256_storeu_ps(c.as_mut_ptr().add((r + q) * h + i + 8 * v), row[q]) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of many magnitudes and both signs, so that every rounding shows.
    fn values(n: usize, seed: usize) -> Vec<f32> {
        (0..n)
            .map(|e| {
                let k = e * 7919 + seed * 104_729;
                ((k % 1013) as f32 / 1013.0 - 0.43) * (1.0 + (k % 7) as f32 * 0.37).powi(3)
            })
            .collect()
    }

    /// Every path equals the plain fused chain bit for bit, at shapes with every remainder
    /// of rows (multiples of 6 as the panels have, and others) and columns, a column stride
    /// above the rows, and m = 0; and the f32 product is within γ_m(2⁻²⁴) Σ|a z| of the f64
    /// sum of the same f32 values (plus that sum's own γ_m(2⁻⁵³) Σ|a z|).
    #[test]
    fn the_kernel_equals_the_fused_chain_and_stays_within_the_sum_bound() {
        let u = 2f64.powi(-24);
        for (h, m, b, extra) in [
            (384, 22, 64, 5616),
            (6, 22, 64, 0),
            (30, 16, 7, 3),
            (46, 3, 5, 1),
            (384, 1, 1, 0),
            (5, 0, 3, 0),
            (24, 32, 4, 0),
            (0, 4, 4, 0),
        ] {
            let lda = h + extra;
            let a = values(m.max(1) * lda, 1);
            let z = values(m * b, 2);
            let shape = PanelShape {
                rows: h,
                inner: m,
                columns: b,
                lda,
            };
            let mut fast = vec![f32::NAN; h * b];
            panel_product(shape, &a, &z, &mut fast);
            let mut plain = vec![f32::NAN; h * b];
            panel_product_portable(shape, &a, &z, &mut plain);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&plain), "h {h} m {m} b {b}");
            for r in 0..b {
                for i in 0..h {
                    let terms = (0..m).map(|j| f64::from(a[j * lda + i]) * f64::from(z[r * m + j]));
                    let (exact, scale) = terms.fold((0.0, 0.0), |(s, t), x| (s + x, t + x.abs()));
                    let gamma = |u: f64| m as f64 * u / (1.0 - m as f64 * u);
                    let gamma = gamma(u) + gamma(2f64.powi(-53));
                    let d = (f64::from(fast[r * h + i]) - exact).abs();
                    assert!(d <= gamma * scale + 1e-300, "h {h} m {m} ({i}, {r}): {d}");
                }
            }
        }
    }
}
