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
    // the loop of `tile_sums`, written out: kept apart so that the accumulators stay in
    // registers up to the stores (measured: 30 → 23 GFLOP/s when called)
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

/// The accumulators of the register tile of `V` × 8 rows from `i` and `N` columns from `r`:
/// entry (i + 8v + e, r + q) in lane e of `[v][q]`, the fused chain of the module doc.
///
/// # Safety
/// AVX2 + FMA; rows i … i + 8V and columns r … r + N inside the checked shape (`a` holding
/// (m−1)·lda + i + 8V values and `z` (r + N)·m).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn tile_sums<const V: usize, const N: usize>(
    shape: PanelShape,
    a: &[f32],
    z: &[f32],
    i: usize,
    r: usize,
) -> [[std::arch::x86_64::__m256; N]; V] {
    use std::arch::x86_64::*;
    let (m, lda) = (shape.inner, shape.lda);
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
    acc
}

/// C = A Z as [`panel_product`], each f32 entry widened exactly to f64 and written into
/// `dst` (h × b, unit row stride, any column stride: e.g. a panel's rows of every recorded
/// row of the recorder's storage, docs/theory.md §13.22): the values of [`panel_product`] bit
/// for bit, without the f32 panel.
///
/// # Panics
/// If the slices are shorter than the shape needs, `dst` is not h × b, its row stride is not
/// 1, or the CPU lacks AVX2 + FMA (the caller checks [`has_avx2_fma`]).
pub(crate) fn panel_product_widened(
    shape: PanelShape,
    a: &[f32],
    z: &[f32],
    dst: faer::MatMut<'_, f64>,
) {
    let PanelShape {
        rows,
        inner,
        columns,
        lda,
    } = shape;
    assert_eq!(
        (dst.nrows(), dst.ncols()),
        (rows, columns),
        "panel_product_widened: dst"
    );
    if rows == 0 || columns == 0 {
        return;
    }
    assert_eq!(
        dst.row_stride(),
        1,
        "panel_product_widened: unit row stride"
    );
    assert!(
        lda >= rows,
        "panel_product_widened: column stride below the rows"
    );
    assert!(
        inner == 0 || a.len() >= (inner - 1) * lda + rows,
        "panel_product_widened: A too short"
    );
    assert!(
        z.len() >= inner * columns,
        "panel_product_widened: Z too short"
    );
    let ldc = dst.col_stride();
    assert!(
        ldc >= rows as isize,
        "panel_product_widened: column stride of dst"
    );
    let c = dst.as_ptr_mut();
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA; the lengths are checked above and `c`
            // addresses rows × columns values of column stride ldc ≥ rows (a MatMut).
            unsafe { widened_avx2(shape, a, z, c, ldc as usize) };
            return;
        }
    }
    panic!("panel_product_widened: the CPU lacks AVX2 + FMA");
}

/// [`panel_product_widened`] with AVX2 + FMA: the tiles of [`panel_product_avx2`], each
/// accumulator widened into two f64 vectors.
///
/// # Safety
/// AVX2 + FMA; the slices hold the shape, and `c` addresses h × b writable f64 values of
/// column stride `ldc` ≥ h.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn widened_avx2(shape: PanelShape, a: &[f32], z: &[f32], c: *mut f64, ldc: usize) {
    use std::arch::x86_64::*;
    let (h, b) = (shape.rows, shape.columns);
    let eight_rows = h / 8 * 8;
    let mut r = 0;
    // SAFETY (of the stores below): rows < h and columns < b of a matrix of stride ldc.
    let store = |acc: __m256, row: usize, col: usize| unsafe {
        let at = c.add(col * ldc + row);
        _mm256_storeu_pd(at, _mm256_cvtps_pd(_mm256_castps256_ps128(acc)));
        _mm256_storeu_pd(at.add(4), _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(acc)));
    };
    macro_rules! tiles {
        ($v:literal, $n:literal, $i:expr) => {{
            // SAFETY: rows i … i + 8V and columns r … r + N inside the checked shape.
            let acc = unsafe { tile_sums::<$v, $n>(shape, a, z, $i, r) };
            for q in 0..$n {
                for (v, row) in acc.iter().enumerate() {
                    store(row[q], $i + 8 * v, r + q);
                }
            }
        }};
    }
    while r < b {
        let n = TILE_COLUMNS.min(b - r);
        let mut i = 0;
        while i + TILE_ROWS <= h {
            match n {
                4 => tiles!(3, 4, i),
                3 => tiles!(3, 3, i),
                2 => tiles!(3, 2, i),
                _ => tiles!(3, 1, i),
            }
            i += TILE_ROWS;
        }
        while i < eight_rows {
            match n {
                4 => tiles!(1, 4, i),
                3 => tiles!(1, 3, i),
                2 => tiles!(1, 2, i),
                _ => tiles!(1, 1, i),
            }
            i += 8;
        }
        for i in eight_rows..h {
            for col in r..r + n {
                // SAFETY: row i < h, column col < b.
                unsafe { *c.add(col * ldc + i) = f64::from(entry(shape, a, z, i, col)) };
            }
        }
        r += n;
    }
}

/// The shape of a panel of `nodes` nodes stored component by component (row c·n + i of the
/// panel is component c, xx yy zz yz xz xy, of its node i; docs/theory.md §13.18).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NodePanel {
    /// Nodes n of the panel (its rows are 6n).
    pub(crate) nodes: usize,
    /// Inner dimension m.
    pub(crate) inner: usize,
    /// Columns b of Z.
    pub(crate) columns: usize,
    /// Column stride of A (≥ 6n).
    pub(crate) lda: usize,
}

impl NodePanel {
    /// The panel as a [`PanelShape`] of 6n rows.
    fn shape(self) -> PanelShape {
        PanelShape {
            rows: 6 * self.nodes,
            inner: self.inner,
            columns: self.columns,
            lda: self.lda,
        }
    }
}

/// Squared von Mises stress \[Pa²\] of every node i of a component-major panel and column r
/// of Z into `squared[r·n + i]`: the six entries of node i of C = A Z formed as the fused
/// chains of [`panel_product`] (f32), widened exactly to f64 and reduced by
/// [`crate::stress::von_mises_squared`] — the values of that function on the widened panel
/// product, bit for bit — without writing the 6n × b panel (docs/theory.md §13.22).
///
/// # Panics
/// If the slices are shorter than the shape needs or the CPU lacks AVX2 + FMA (the caller
/// checks [`has_avx2_fma`]).
pub(crate) fn panel_von_mises_squared(panel: NodePanel, a: &[f32], z: &[f32], squared: &mut [f64]) {
    let shape = panel.shape();
    if panel.nodes == 0 || panel.columns == 0 {
        return;
    }
    assert!(
        panel.lda >= shape.rows,
        "panel_von_mises_squared: column stride below the rows"
    );
    assert!(
        panel.inner == 0 || a.len() >= (panel.inner - 1) * panel.lda + shape.rows,
        "panel_von_mises_squared: A too short"
    );
    assert!(
        z.len() >= panel.inner * panel.columns,
        "panel_von_mises_squared: Z too short"
    );
    assert!(
        squared.len() >= panel.nodes * panel.columns,
        "panel_von_mises_squared: output too short"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if has_avx2_fma() {
            // SAFETY: the CPU supports AVX2 and FMA; the lengths are checked above.
            unsafe { von_mises_avx2(panel, a, z, squared) };
            return;
        }
    }
    panic!("panel_von_mises_squared: the CPU lacks AVX2 + FMA");
}

/// Squared von Mises stress of node i, column r of a component-major panel entry by entry
/// (the scalar chains, then [`crate::stress::von_mises_squared`]).
fn node_von_mises_squared(panel: NodePanel, a: &[f32], z: &[f32], i: usize, r: usize) -> f64 {
    let shape = panel.shape();
    let s = std::array::from_fn(|c| f64::from(entry(shape, a, z, c * panel.nodes + i, r)));
    crate::stress::von_mises_squared(&s)
}

/// [`panel_von_mises_squared`] node by node with scalar fused multiply–adds (the same values
/// as the AVX2 kernel, bit for bit).
#[cfg(test)]
fn von_mises_portable(panel: NodePanel, a: &[f32], z: &[f32], squared: &mut [f64]) {
    for r in 0..panel.columns {
        for i in 0..panel.nodes {
            squared[r * panel.nodes + i] = node_von_mises_squared(panel, a, z, i, r);
        }
    }
}

/// Columns of the fused von Mises tile (six components × 8 nodes × 2 columns: twelve
/// accumulators, the two broadcasts and one loaded vector in sixteen registers).
const VON_MISES_COLUMNS: usize = 2;

/// [`panel_von_mises_squared`] with AVX2 + FMA: tiles of 8 nodes × [`VON_MISES_COLUMNS`]
/// columns, the six components' chains in registers and reduced there; the nodes below a
/// multiple of 8 entry by entry.
///
/// # Safety
/// AVX2 + FMA, and the slices hold the shape ([`panel_von_mises_squared`] checks both).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn von_mises_avx2(panel: NodePanel, a: &[f32], z: &[f32], squared: &mut [f64]) {
    let (n, b) = (panel.nodes, panel.columns);
    let eight = n / 8 * 8;
    // node groups outside, columns inside: a group's 6·8·m values of A stay in L1 while
    // every column of Z passes by
    for i in (0..eight).step_by(8) {
        let mut r = 0;
        while r < b {
            let w = VON_MISES_COLUMNS.min(b - r);
            // SAFETY: nodes i … i + 8 and columns r … r + w inside the checked shape.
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
    for i in eight..n {
        for r in 0..b {
            squared[r * n + i] = node_von_mises_squared(panel, a, z, i, r);
        }
    }
}

/// Nodes of a full panel (the runtime's 64): its component stride is a constant of the tile,
/// so the six loads address one pointer plus fixed offsets.
const FULL_PANEL: usize = 64;

/// One fused tile: nodes i … i + 8, columns r … r + N; per column the six components'
/// accumulators widened to f64 (two halves of four nodes) and reduced with the operations of
/// [`crate::stress::von_mises_squared`] in its order (no fused multiply–add there). `S` the
/// panel's node count when known at compile time (0: `panel.nodes`).
///
/// # Safety
/// AVX2 + FMA; nodes i … i + 8 and columns r … r + N inside the checked shape.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn von_mises_tile<const N: usize, const S: usize>(
    panel: NodePanel,
    a: &[f32],
    z: &[f32],
    squared: &mut [f64],
    i: usize,
    r: usize,
) {
    use std::arch::x86_64::*;
    let (m, lda) = (panel.inner, panel.lda);
    let n = if S > 0 { S } else { panel.nodes };
    let mut acc = [[_mm256_setzero_ps(); N]; 6];
    let (pa, pz) = (a.as_ptr(), z.as_ptr());
    for j in 0..m {
        // SAFETY: j·lda + 5n + i + 8 ≤ (m−1)·lda + 6n ≤ a.len(); (r + N − 1)·m + j < z.len().
        unsafe {
            let col = pa.add(j * lda + i);
            let zb: [__m256; N] =
                std::array::from_fn(|q| _mm256_broadcast_ss(&*pz.add((r + q) * m + j)));
            for (c, accc) in acc.iter_mut().enumerate() {
                let av = _mm256_loadu_ps(col.add(c * n));
                for (x, &zq) in accc.iter_mut().zip(&zb) {
                    *x = _mm256_fmadd_ps(av, zq, *x);
                }
            }
        }
    }
    let (half, three) = (_mm256_set1_pd(0.5), _mm256_set1_pd(3.0));
    // per column its six components' accumulators
    let columns: [[__m256; 6]; N] = std::array::from_fn(|q| std::array::from_fn(|c| acc[c][q]));
    for (q, column) in columns.iter().enumerate() {
        for h in 0..2 {
            let s: [__m256d; 6] = std::array::from_fn(|c| {
                let x = column[c];
                let lanes = if h == 0 {
                    _mm256_castps256_ps128(x)
                } else {
                    _mm256_extractf128_ps::<1>(x)
                };
                _mm256_cvtps_pd(lanes)
            });
            let sq = |x: __m256d| _mm256_mul_pd(x, x);
            let d01 = sq(_mm256_sub_pd(s[0], s[1]));
            let d12 = sq(_mm256_sub_pd(s[1], s[2]));
            let d20 = sq(_mm256_sub_pd(s[2], s[0]));
            let d = _mm256_add_pd(_mm256_add_pd(d01, d12), d20);
            let shear = _mm256_add_pd(_mm256_add_pd(sq(s[3]), sq(s[4])), sq(s[5]));
            let value = _mm256_add_pd(_mm256_mul_pd(half, d), _mm256_mul_pd(three, shear));
            // SAFETY: (r + q)·n + i + 4h + 4 ≤ n·b ≤ squared.len().
            unsafe { _mm256_storeu_pd(squared.as_mut_ptr().add((r + q) * n + i + 4 * h), value) };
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

    /// The widened product equals the f32 kernel's values widened, bit for bit, into a matrix
    /// of column stride above its rows (the values around it untouched); the fused squared
    /// von Mises equals the scalar chains reduced by `von_mises_squared` and that function on
    /// the kernel's widened panel, bit for bit, at node counts with every remainder of 8 and
    /// odd and even column counts.
    #[test]
    fn widened_and_fused_von_mises_equal_the_kernel_bit_for_bit() {
        if !has_avx2_fma() {
            eprintln!("no AVX2 + FMA: the fused kernels are not used on this CPU");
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
            let mut single = vec![f32::NAN; rows * b];
            panel_product(shape, &a, &z, &mut single);
            let ldc = rows + 5;
            let mut wide = vec![-7.0f64; ldc * b];
            let dst =
                faer::MatMut::from_column_major_slice_with_stride_mut(&mut wide, rows, b, ldc);
            panel_product_widened(shape, &a, &z, dst);
            for r in 0..b {
                for i in 0..ldc {
                    let got = wide[r * ldc + i];
                    if i < rows {
                        let want = f64::from(single[r * rows + i]);
                        assert_eq!(got.to_bits(), want.to_bits(), "{nodes} nodes ({i}, {r})");
                    } else {
                        assert_eq!(got, -7.0, "{nodes} nodes: ({i}, {r}) outside the panel");
                    }
                }
            }
            let panel = NodePanel {
                nodes,
                inner: m,
                columns: b,
                lda,
            };
            let mut fused = vec![f64::NAN; nodes * b];
            panel_von_mises_squared(panel, &a, &z, &mut fused);
            let mut plain = vec![f64::NAN; nodes * b];
            von_mises_portable(panel, &a, &z, &mut plain);
            for r in 0..b {
                for i in 0..nodes {
                    let s = std::array::from_fn(|c| f64::from(single[r * rows + c * nodes + i]));
                    let want = crate::stress::von_mises_squared(&s);
                    let (x, y) = (fused[r * nodes + i], plain[r * nodes + i]);
                    assert_eq!(x.to_bits(), want.to_bits(), "{nodes} nodes ({i}, {r})");
                    assert_eq!(
                        y.to_bits(),
                        want.to_bits(),
                        "portable, {nodes} nodes ({i}, {r})"
                    );
                }
            }
        }
    }
}
