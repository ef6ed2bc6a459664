//! The double-precision panel product C = A Z of the batched stress evaluation and its fused
//! von Mises pass (docs/theory.md §13.24): the register tiles of [`super::panel_kernel`] in
//! f64, four values per AVX2 vector. A is a panel of the stress-mode rows (h × m,
//! column-major, column stride `lda`), Z the modal coordinates of a batch (m × b,
//! column-major), C the panel's product (h × b, unit row stride, any column stride: a
//! contiguous panel or the panel's rows of every recorded row of the recorder). Every entry
//! is one fused multiply–add chain over j = 0 … m−1 in that order,
//! c = fma(a_{m−1}, z_{m−1}, … fma(a₀, z₀, 0)), on every path of this module (AVX2 + FMA,
//! checked by the caller; scalar fused multiply–adds for the rows below a multiple of four).

use faer::MatMut;

use super::panel_kernel::{NodePanel, PanelShape};
use crate::kernels::has_avx2_fma;

/// Rows of C per register tile (three vectors of four f64).
const TILE_ROWS: usize = 12;

/// Columns of C per register tile (twelve accumulators).
const TILE_COLUMNS: usize = 4;

/// Entry (i, r) of C = A Z: the fused chain over j in order (module doc).
#[inline(always)]
fn entry(shape: PanelShape, a: &[f64], z: &[f64], i: usize, r: usize) -> f64 {
    let zr = &z[r * shape.inner..(r + 1) * shape.inner];
    zr.iter()
        .enumerate()
        .fold(0.0f64, |s, (j, &x)| a[j * shape.lda + i].mul_add(x, s))
}

/// C = A Z in f64 (module doc) into `dst` (h × b, unit row stride, column stride ≥ h).
///
/// # Panics
/// If the slices are shorter than the shape needs, `dst` is not h × b or its row stride is
/// not 1, or the CPU lacks AVX2 + FMA (the caller checks [`has_avx2_fma`]).
pub(crate) fn panel_product(shape: PanelShape, a: &[f64], z: &[f64], dst: MatMut<'_, f64>) {
    let PanelShape {
        rows,
        inner,
        columns,
        lda,
    } = shape;
    assert_eq!(
        (dst.nrows(), dst.ncols()),
        (rows, columns),
        "f64 panel: dst"
    );
    if rows == 0 || columns == 0 {
        return;
    }
    assert_eq!(dst.row_stride(), 1, "f64 panel: unit row stride");
    assert!(lda >= rows, "f64 panel: column stride below the rows");
    assert!(
        inner == 0 || a.len() >= (inner - 1) * lda + rows,
        "f64 panel: A too short"
    );
    assert!(z.len() >= inner * columns, "f64 panel: Z too short");
    let ldc = dst.col_stride();
    assert!(ldc >= rows as isize, "f64 panel: column stride of dst");
    let c = dst.as_ptr_mut();
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA; the lengths are checked above and `c`
            // addresses rows × columns values of column stride ldc ≥ rows (a MatMut).
            unsafe { product_avx2(shape, a, z, c, ldc as usize) };
            return;
        }
    }
    panic!("f64 panel: the CPU lacks AVX2 + FMA");
}

/// The accumulators of the register tile of `V` × 4 rows from `i` and `N` columns from `r`:
/// entry (i + 4v + e, r + q) in lane e of `[v][q]`, the fused chain of the module doc.
///
/// # Safety
/// AVX2 + FMA; rows i … i + 4V and columns r … r + N inside the checked shape.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile_sums<const V: usize, const N: usize>(
    shape: PanelShape,
    a: &[f64],
    z: &[f64],
    i: usize,
    r: usize,
) -> [[std::arch::x86_64::__m256d; N]; V] {
    use std::arch::x86_64::*;
    let (m, lda) = (shape.inner, shape.lda);
    let mut acc = [[_mm256_setzero_pd(); N]; V];
    let (pa, pz) = (a.as_ptr(), z.as_ptr());
    for j in 0..m {
        // SAFETY: (j·lda + i + 4V) ≤ (m−1)·lda + h ≤ a.len(); (r + N − 1)·m + j < z.len().
        unsafe {
            let col = pa.add(j * lda + i);
            let av: [__m256d; V] = std::array::from_fn(|v| _mm256_loadu_pd(col.add(4 * v)));
            for q in 0..N {
                let zb = _mm256_broadcast_sd(&*pz.add((r + q) * m + j));
                for (accv, &avv) in acc.iter_mut().zip(&av) {
                    accv[q] = _mm256_fmadd_pd(avv, zb, accv[q]);
                }
            }
        }
    }
    acc
}

/// [`panel_product`] with AVX2 + FMA: tiles of [`TILE_ROWS`] × [`TILE_COLUMNS`] (and of 4 ×
/// [`TILE_COLUMNS`] below them), the remaining rows by scalar chains.
///
/// # Safety
/// AVX2 + FMA; the slices hold the shape, and `c` addresses h × b writable f64 values of
/// column stride `ldc` ≥ h.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn product_avx2(shape: PanelShape, a: &[f64], z: &[f64], c: *mut f64, ldc: usize) {
    use std::arch::x86_64::*;
    let (h, b) = (shape.rows, shape.columns);
    let four_rows = h / 4 * 4;
    macro_rules! tiles {
        ($v:literal, $n:literal, $i:expr, $r:expr) => {{
            // SAFETY: rows i … i + 4V and columns r … r + N inside the checked shape; the
            // stores address rows < h and columns < b of a matrix of stride ldc.
            unsafe {
                let acc = tile_sums::<$v, $n>(shape, a, z, $i, $r);
                for q in 0..$n {
                    for (v, row) in acc.iter().enumerate() {
                        _mm256_storeu_pd(c.add(($r + q) * ldc + $i + 4 * v), row[q]);
                    }
                }
            }
        }};
    }
    let mut r = 0;
    while r < b {
        let n = TILE_COLUMNS.min(b - r);
        let mut i = 0;
        while i + TILE_ROWS <= h {
            match n {
                4 => tiles!(3, 4, i, r),
                3 => tiles!(3, 3, i, r),
                2 => tiles!(3, 2, i, r),
                _ => tiles!(3, 1, i, r),
            }
            i += TILE_ROWS;
        }
        while i < four_rows {
            match n {
                4 => tiles!(1, 4, i, r),
                3 => tiles!(1, 3, i, r),
                2 => tiles!(1, 2, i, r),
                _ => tiles!(1, 1, i, r),
            }
            i += 4;
        }
        for i in four_rows..h {
            for col in r..r + n {
                // SAFETY: row i < h, column col < b.
                unsafe { *c.add(col * ldc + i) = entry(shape, a, z, i, col) };
            }
        }
        r += n;
    }
}

/// Squared von Mises stress \[Pa²\] of every node i of a component-major panel and column r
/// of Z into `squared[r·n + i]`: the six entries of node i of C = A Z formed as the fused
/// chains of [`panel_product`] and reduced by [`crate::stress::von_mises_squared`] — that
/// function on the panel product, bit for bit — without writing the 6n × b panel.
///
/// # Panics
/// If the slices are shorter than the shape needs or the CPU lacks AVX2 + FMA (the caller
/// checks [`has_avx2_fma`]).
pub(crate) fn panel_von_mises_squared(panel: NodePanel, a: &[f64], z: &[f64], squared: &mut [f64]) {
    let rows = 6 * panel.nodes;
    if panel.nodes == 0 || panel.columns == 0 {
        return;
    }
    assert!(
        panel.lda >= rows,
        "f64 von Mises: column stride below the rows"
    );
    assert!(
        panel.inner == 0 || a.len() >= (panel.inner - 1) * panel.lda + rows,
        "f64 von Mises: A too short"
    );
    assert!(
        z.len() >= panel.inner * panel.columns,
        "f64 von Mises: Z too short"
    );
    assert!(
        squared.len() >= panel.nodes * panel.columns,
        "f64 von Mises: output too short"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA; the lengths are checked above.
            unsafe { von_mises_avx2(panel, a, z, squared) };
            return;
        }
    }
    panic!("f64 von Mises: the CPU lacks AVX2 + FMA");
}

/// Squared von Mises stress of node i, column r of a component-major panel entry by entry
/// (the scalar chains, then [`crate::stress::von_mises_squared`]).
fn node_von_mises_squared(panel: NodePanel, a: &[f64], z: &[f64], i: usize, r: usize) -> f64 {
    let shape = PanelShape {
        rows: 6 * panel.nodes,
        inner: panel.inner,
        columns: panel.columns,
        lda: panel.lda,
    };
    let s = std::array::from_fn(|c| entry(shape, a, z, c * panel.nodes + i, r));
    crate::stress::von_mises_squared(&s)
}

/// Columns of the fused von Mises tile (six components × 4 nodes × 2 columns: twelve
/// accumulators, the two broadcasts and one loaded vector in sixteen registers).
const VON_MISES_COLUMNS: usize = 2;

/// Nodes of a full panel (the runtime's 64): its component stride is a constant of the tile.
const FULL_PANEL: usize = 64;

/// [`panel_von_mises_squared`] with AVX2 + FMA: tiles of 4 nodes × [`VON_MISES_COLUMNS`]
/// columns reduced in registers; the nodes below a multiple of 4 entry by entry.
///
/// # Safety
/// AVX2 + FMA, and the slices hold the shape ([`panel_von_mises_squared`] checks both).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn von_mises_avx2(panel: NodePanel, a: &[f64], z: &[f64], squared: &mut [f64]) {
    let (n, b) = (panel.nodes, panel.columns);
    let four = n / 4 * 4;
    for i in (0..four).step_by(4) {
        let mut r = 0;
        while r < b {
            let w = VON_MISES_COLUMNS.min(b - r);
            // SAFETY: nodes i … i + 4 and columns r … r + w inside the checked shape.
            unsafe {
                match (w, n) {
                    (2, FULL_PANEL) => von_mises_tile::<2, FULL_PANEL>(panel, a, z, squared, i, r),
                    (2, _) => von_mises_tile::<2, 0>(panel, a, z, squared, i, r),
                    (_, FULL_PANEL) => von_mises_tile::<1, FULL_PANEL>(panel, a, z, squared, i, r),
                    _ => von_mises_tile::<1, 0>(panel, a, z, squared, i, r),
                }
            }
            r += w;
        }
    }
    for i in four..n {
        for r in 0..b {
            squared[r * n + i] = node_von_mises_squared(panel, a, z, i, r);
        }
    }
}

/// One fused tile: nodes i … i + 4, columns r … r + N; per column the six components'
/// accumulators reduced with the operations of [`crate::stress::von_mises_squared`] in its
/// order (no fused multiply–add there). `S` the panel's node count when known at compile
/// time (0: `panel.nodes`).
///
/// # Safety
/// AVX2 + FMA; nodes i … i + 4 and columns r … r + N inside the checked shape.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn von_mises_tile<const N: usize, const S: usize>(
    panel: NodePanel,
    a: &[f64],
    z: &[f64],
    squared: &mut [f64],
    i: usize,
    r: usize,
) {
    use std::arch::x86_64::*;
    let (m, lda) = (panel.inner, panel.lda);
    let n = if S > 0 { S } else { panel.nodes };
    let mut acc = [[_mm256_setzero_pd(); N]; 6];
    let (pa, pz) = (a.as_ptr(), z.as_ptr());
    for j in 0..m {
        // SAFETY: j·lda + 5n + i + 4 ≤ (m−1)·lda + 6n ≤ a.len(); (r + N − 1)·m + j < z.len().
        unsafe {
            let col = pa.add(j * lda + i);
            let zb: [__m256d; N] =
                std::array::from_fn(|q| _mm256_broadcast_sd(&*pz.add((r + q) * m + j)));
            for (c, accc) in acc.iter_mut().enumerate() {
                let av = _mm256_loadu_pd(col.add(c * n));
                for (x, &zq) in accc.iter_mut().zip(&zb) {
                    *x = _mm256_fmadd_pd(av, zq, *x);
                }
            }
        }
    }
    let (half, three) = (_mm256_set1_pd(0.5), _mm256_set1_pd(3.0));
    // per column its six components' accumulators
    let columns: [[__m256d; 6]; N] = std::array::from_fn(|q| std::array::from_fn(|c| acc[c][q]));
    for (q, s) in columns.iter().enumerate() {
        let sq = |x: __m256d| _mm256_mul_pd(x, x);
        let d01 = sq(_mm256_sub_pd(s[0], s[1]));
        let d12 = sq(_mm256_sub_pd(s[1], s[2]));
        let d20 = sq(_mm256_sub_pd(s[2], s[0]));
        let d = _mm256_add_pd(_mm256_add_pd(d01, d12), d20);
        let shear = _mm256_add_pd(_mm256_add_pd(sq(s[3]), sq(s[4])), sq(s[5]));
        let value = _mm256_add_pd(_mm256_mul_pd(half, d), _mm256_mul_pd(three, shear));
        // SAFETY: (r + q)·n + i + 4 ≤ n·b ≤ squared.len().
        unsafe { _mm256_storeu_pd(squared.as_mut_ptr().add((r + q) * n + i), value) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values of many magnitudes and both signs, so that every rounding shows.
    fn values(n: usize, seed: usize) -> Vec<f64> {
        (0..n)
            .map(|e| {
                let k = e * 7919 + seed * 104_729;
                ((k % 1013) as f64 / 1013.0 - 0.43) * (1.0 + (k % 7) as f64 * 0.37).powi(3)
            })
            .collect()
    }

    /// The tiles equal the plain fused chain bit for bit at shapes with every remainder of
    /// rows and columns, a column stride above the rows (values around the panel untouched)
    /// and m = 0; every entry is within 2γ_m(2⁻⁵³) Σ|a z| of the plain f64 sum (both sums
    /// within γ_m Σ|a z| of the exact one).
    #[test]
    fn the_f64_kernel_equals_the_fused_chain_and_stays_within_the_sum_bound() {
        if !has_avx2_fma() {
            eprintln!("no AVX2 + FMA: the f64 kernels are not used on this CPU");
            return;
        }
        let u = 2f64.powi(-53);
        for (h, m, b, extra) in [
            (384, 22, 64, 5616),
            (6, 22, 64, 0),
            (30, 16, 7, 3),
            (46, 3, 5, 1),
            (384, 1, 1, 0),
            (5, 0, 3, 0),
            (12, 32, 4, 0),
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
            let ldc = h + 3;
            let mut wide = vec![-7.0f64; ldc * b];
            let dst = MatMut::from_column_major_slice_with_stride_mut(&mut wide, h, b, ldc);
            panel_product(shape, &a, &z, dst);
            for r in 0..b {
                for i in 0..ldc {
                    let got = wide[r * ldc + i];
                    if i >= h {
                        assert_eq!(got, -7.0, "h {h}: ({i}, {r}) outside the panel");
                        continue;
                    }
                    assert_eq!(
                        got.to_bits(),
                        entry(shape, &a, &z, i, r).to_bits(),
                        "h {h} m {m} b {b} ({i}, {r})"
                    );
                    let terms = (0..m).map(|j| a[j * lda + i] * z[r * m + j]);
                    let (plain, scale) = terms.fold((0.0, 0.0), |(s, t), x| (s + x, t + x.abs()));
                    // both sums within γ_m Σ|terms| of the exact one
                    let gamma = 2.0 * (m as f64 * u / (1.0 - m as f64 * u));
                    let d = (got - plain).abs();
                    assert!(
                        d <= gamma * scale + 1e-300,
                        "h {h} m {m} ({i}, {r}): {d} > {}",
                        gamma * scale
                    );
                }
            }
        }
    }

    /// The fused squared von Mises equals `von_mises_squared` of the kernel's panel product
    /// bit for bit, at node counts with every remainder of 4, a full panel, and odd and
    /// even column counts.
    #[test]
    fn the_fused_f64_von_mises_equals_the_kernel_bit_for_bit() {
        if !has_avx2_fma() {
            eprintln!("no AVX2 + FMA: the f64 kernels are not used on this CPU");
            return;
        }
        for (nodes, m, b, extra) in [
            (64, 22, 64, 5616),
            (64, 5, 3, 0),
            (40, 16, 7, 0),
            (13, 22, 5, 3),
            (1, 3, 1, 0),
            (8, 0, 2, 0),
            (71, 1, 4, 6),
            (6, 4, 2, 0),
        ] {
            let rows = 6 * nodes;
            let lda = rows + extra;
            let a = values(m.max(1) * lda, 3);
            let z = values(m * b, 4);
            let shape = PanelShape {
                rows,
                inner: m,
                columns: b,
                lda,
            };
            let mut c = vec![f64::NAN; rows * b];
            panel_product(
                shape,
                &a,
                &z,
                MatMut::from_column_major_slice_mut(&mut c, rows, b),
            );
            let panel = NodePanel {
                nodes,
                inner: m,
                columns: b,
                lda,
            };
            let mut fused = vec![f64::NAN; nodes * b];
            panel_von_mises_squared(panel, &a, &z, &mut fused);
            for r in 0..b {
                for i in 0..nodes {
                    let s = std::array::from_fn(|k| c[r * rows + k * nodes + i]);
                    let want = crate::stress::von_mises_squared(&s);
                    let got = fused[r * nodes + i];
                    assert_eq!(got.to_bits(), want.to_bits(), "{nodes} nodes ({i}, {r})");
                }
            }
        }
    }
}
