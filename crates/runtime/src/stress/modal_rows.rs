//! The stress-mode rows of a probe's nodes packed node by node, and the one-pass kernel
//! σ_k = Σⱼ σ_kj ζⱼ over them (docs/theory.md §13.5, §13.12).
//!
//! Node k's block is its m × 6 values contiguous, mode j's six Voigt components at
//! `6m·k + 6j … 6m·k + 6j + 5` (the layout of a row of `/stress/modes`): one sequential read
//! of 48·m bytes per node, the six sums of a node in registers, no per-call allocation.

/// Precision in which the packed rows are kept (docs/theory.md §13.12, §13.14). The sums are
/// double precision either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowPrecision {
    /// The f64 values of the body file.
    Double,
    /// Each value rounded to the nearest f32 (half the bytes read per evaluation), widened
    /// exactly to f64 as it is loaded.
    Single,
}

/// The stored values of [`ModalRows`].
#[derive(Debug, Clone, PartialEq)]
enum Values {
    Double(Vec<f64>),
    Single(Vec<f32>),
}

/// A row value that cannot be kept in single precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OutOfSingleRange {
    /// The k-th node of the rows.
    pub(crate) node: usize,
    /// Mode j.
    pub(crate) mode: usize,
    /// Voigt component c (xx yy zz yz xz xy).
    pub(crate) component: usize,
    /// The value \[Pa, or 1 for strains, per unit modal coordinate\].
    pub(crate) value: f64,
}

/// Stress-mode (or strain-mode) rows of the nodes of one output, node-major (see the module
/// doc) \[Pa, or 1 for strains, per unit modal coordinate\], in f64 or f32.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ModalRows {
    /// Modal coordinates used, m.
    m: usize,
    /// Number of nodes.
    nodes: usize,
    /// nodes × m × 6 values.
    values: Values,
}

impl ModalRows {
    /// Rows of `nodes` nodes for `m` modes from `value(k, j, c)`: component c (xx yy zz yz xz
    /// xy) of mode j at the k-th node.
    pub(crate) fn from_fn(
        nodes: usize,
        m: usize,
        mut value: impl FnMut(usize, usize, usize) -> f64,
    ) -> ModalRows {
        let mut data = Vec::with_capacity(6 * m * nodes);
        for k in 0..nodes {
            for j in 0..m {
                data.extend((0..6).map(|c| value(k, j, c)));
            }
        }
        ModalRows::from_packed(m, nodes, data)
    }

    /// Rows of `nodes` nodes for `m` modes already in this layout (`nodes × m × 6` values,
    /// e.g. rows of `/stress/modes`).
    pub(crate) fn from_packed(m: usize, nodes: usize, data: Vec<f64>) -> ModalRows {
        assert_eq!(data.len(), 6 * m * nodes, "ModalRows: nodes × m × 6 values");
        ModalRows {
            m,
            nodes,
            values: Values::Double(data),
        }
    }

    /// The rows in `precision`: unchanged for double; for single every value rounded to the
    /// nearest f32 (|x̃ − x| ≤ 2⁻²⁴ |x| in f32's normal range, docs/theory.md §13.14). An
    /// error names the first finite value beyond f32's range (|x| > 3.4e38).
    pub(crate) fn in_precision(
        self,
        precision: RowPrecision,
    ) -> Result<ModalRows, OutOfSingleRange> {
        let data = match (precision, self.values) {
            (RowPrecision::Single, Values::Double(data)) => data,
            (_, values) => return Ok(ModalRows { values, ..self }),
        };
        let block = 6 * self.m.max(1);
        let mut single = Vec::with_capacity(data.len());
        for (e, &x) in data.iter().enumerate() {
            let s = x as f32;
            if s.is_infinite() && x.is_finite() {
                return Err(OutOfSingleRange {
                    node: e / block,
                    mode: e % block / 6,
                    component: e % 6,
                    value: x,
                });
            }
            single.push(s);
        }
        Ok(ModalRows {
            values: Values::Single(single),
            ..self
        })
    }

    /// The precision the rows are kept in.
    #[cfg(test)]
    fn precision(&self) -> RowPrecision {
        match self.values {
            Values::Double(_) => RowPrecision::Double,
            Values::Single(_) => RowPrecision::Single,
        }
    }

    /// Number of nodes.
    #[cfg(test)]
    fn nodes(&self) -> usize {
        self.nodes
    }

    /// Calls `f(k, σ_k)` for every node k in order with σ_k = Σⱼ σ_kj ζⱼ, `zeta` the first m
    /// modal coordinates (j in increasing order, the order of the column-major product it
    /// replaces; single-precision rows widened exactly to f64, the sums in f64). Four nodes
    /// per pass with AVX2 + FMA when the CPU has them (checked at run time: eight independent
    /// fused multiply-add chains), two per pass otherwise (twelve independent sums).
    #[inline]
    pub(crate) fn for_each_node(&self, zeta: &[f64], f: impl FnMut(usize, &[f64; 6])) {
        match &self.values {
            Values::Double(data) => sweep(data, self.m, self.nodes, zeta, f),
            Values::Single(data) => sweep(data, self.m, self.nodes, zeta, f),
        }
    }

    /// Bytes the kernel reads per call (the rows; ζ stays in L1).
    pub(crate) fn bytes(&self) -> usize {
        match &self.values {
            Values::Double(data) => std::mem::size_of_val(data.as_slice()),
            Values::Single(data) => std::mem::size_of_val(data.as_slice()),
        }
    }
}

/// A stored row value: f64, or f32 widened exactly to f64.
trait Entry: Copy {
    /// The value as f64 (exact).
    fn widen(self) -> f64;
    /// σ of four consecutive nodes (`quad`: 4 × m × 6 values, m = `zeta.len()`) with AVX2 +
    /// FMA.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    unsafe fn quad(quad: &[Self], zeta: &[f64]) -> [[f64; 6]; 4];
}

impl Entry for f64 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
    /// # Safety
    /// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
    /// `is_x86_feature_detected!`) before calling it.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn quad(quad: &[f64], zeta: &[f64]) -> [[f64; 6]; 4] {
        quad_avx2(quad, zeta)
    }
}

impl Entry for f32 {
    #[inline(always)]
    fn widen(self) -> f64 {
        f64::from(self)
    }
    /// # Safety
    /// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
    /// `is_x86_feature_detected!`) before calling it.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn quad(quad: &[f32], zeta: &[f64]) -> [[f64; 6]; 4] {
        quad_avx2_single(quad, zeta)
    }
}

/// [`ModalRows::for_each_node`] over the values `data` of `nodes` nodes and `m` modes.
#[inline(always)]
fn sweep<T: Entry>(
    data: &[T],
    m: usize,
    nodes: usize,
    zeta: &[f64],
    mut f: impl FnMut(usize, &[f64; 6]),
) {
    let zeta = &zeta[..m];
    if m == 0 {
        (0..nodes).for_each(|k| f(k, &[0.0; 6]));
        return;
    }
    let block = 6 * m;
    let mut k = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::kernels::has_avx2_fma() {
        for quad in data.chunks_exact(4 * block) {
            // SAFETY: the CPU supports the features the function is compiled for.
            let s = unsafe { T::quad(quad, zeta) };
            s.iter().for_each(|si| {
                f(k, si);
                k += 1;
            });
        }
    }
    let rest = &data[k * block..];
    let mut pairs = rest.chunks_exact(2 * block);
    for pair in pairs.by_ref() {
        let (a, b) = pair.split_at(block);
        let (mut sa, mut sb) = ([0.0; 6], [0.0; 6]);
        for ((ra, rb), &z) in a.chunks_exact(6).zip(b.chunks_exact(6)).zip(zeta) {
            axpy6(&mut sa, ra, z);
            axpy6(&mut sb, rb, z);
        }
        f(k, &sa);
        f(k + 1, &sb);
        k += 2;
    }
    let last = pairs.remainder();
    if !last.is_empty() {
        let mut s = [0.0; 6];
        for (r, &z) in last.chunks_exact(6).zip(zeta) {
            axpy6(&mut s, r, z);
        }
        f(k, &s);
    }
}

/// s += z r for the six components of one mode row `r`.
#[inline(always)]
fn axpy6<T: Entry>(s: &mut [f64; 6], r: &[T], z: f64) {
    for (sc, rc) in s.iter_mut().zip(r) {
        *sc += rc.widen() * z;
    }
}

/// σ of four consecutive nodes (`quad`: 4 × m × 6 values, m = `zeta.len()`): per node the
/// components xx…zz in one 256-bit and yz xz… in one 128-bit accumulator, one fused
/// multiply-add each per mode.
///
/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn quad_avx2(quad: &[f64], zeta: &[f64]) -> [[f64; 6]; 4] {
    use std::arch::x86_64::*;
    let block = 6 * zeta.len();
    assert_eq!(quad.len(), 4 * block, "quad_avx2: four node blocks");
    let p = quad.as_ptr();
    let mut a = [_mm256_setzero_pd(); 4];
    let mut b = [_mm_setzero_pd(); 4];
    // SAFETY: node n < 4, mode j < m: offsets n·block + 6j + 0…5 < 4·block = quad.len().
    for (j, &z) in zeta.iter().enumerate() {
        let (zv, zx) = (_mm256_set1_pd(z), _mm_set1_pd(z));
        for (n, (an, bn)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
            let r = p.add(n * block + 6 * j);
            *an = _mm256_fmadd_pd(_mm256_loadu_pd(r), zv, *an);
            *bn = _mm_fmadd_pd(_mm_loadu_pd(r.add(4)), zx, *bn);
        }
    }
    store_quad(a, b)
}

/// [`quad_avx2`] of single-precision rows: each mode row's six f32 values widened exactly to
/// f64 (`vcvtps2pd`) and summed as in the double kernel.
///
/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn quad_avx2_single(quad: &[f32], zeta: &[f64]) -> [[f64; 6]; 4] {
    use std::arch::x86_64::*;
    let block = 6 * zeta.len();
    assert_eq!(quad.len(), 4 * block, "quad_avx2_single: four node blocks");
    let p = quad.as_ptr();
    let mut a = [_mm256_setzero_pd(); 4];
    let mut b = [_mm_setzero_pd(); 4];
    // SAFETY: node n < 4, mode j < m: offsets n·block + 6j + 0…5 < 4·block = quad.len();
    // both loads are unaligned (loadu, loadl_epi64 reads with read_unaligned).
    for (j, &z) in zeta.iter().enumerate() {
        let (zv, zx) = (_mm256_set1_pd(z), _mm_set1_pd(z));
        for (n, (an, bn)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
            let r = p.add(n * block + 6 * j);
            let lo = _mm256_cvtps_pd(_mm_loadu_ps(r));
            let hi = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(r.add(4).cast())));
            *an = _mm256_fmadd_pd(lo, zv, *an);
            *bn = _mm_fmadd_pd(hi, zx, *bn);
        }
    }
    store_quad(a, b)
}

/// The four nodes' six sums out of their 256-bit (xx yy zz yz) and 128-bit (xz xy) halves.
///
/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn store_quad(
    a: [std::arch::x86_64::__m256d; 4],
    b: [std::arch::x86_64::__m128d; 4],
) -> [[f64; 6]; 4] {
    use std::arch::x86_64::*;
    let mut out = [[0.0; 6]; 4];
    for ((o, an), bn) in out.iter_mut().zip(a).zip(b) {
        _mm256_storeu_pd(o.as_mut_ptr(), an);
        _mm_storeu_pd(o.as_mut_ptr().add(4), bn);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row value of node k, mode j, component c for the tests (wide range of magnitudes, so
    /// the f32 rounding is not exact).
    fn value(k: usize, j: usize, c: usize) -> f64 {
        (((k * 31 + j * 7 + c) % 11) as f64 - 4.5)
            * (1.0 + 0.1 * (k + 3 * j + c) as f64).sqrt()
            * 1e7
    }

    fn zeta(m: usize) -> Vec<f64> {
        (0..=m)
            .map(|j| 0.5 + j as f64 * (-1.25f64).powi(j as i32))
            .collect()
    }

    const SHAPES: [(usize, usize); 7] = [(0, 3), (1, 3), (2, 3), (5, 3), (9, 16), (11, 1), (3, 0)];

    /// The kernel against the plain double sum, odd and even node counts.
    #[test]
    fn kernel_equals_the_plain_sum() {
        for (nodes, m) in SHAPES {
            let rows = ModalRows::from_fn(nodes, m, value);
            assert_eq!(rows.nodes(), nodes);
            assert_eq!(rows.precision(), RowPrecision::Double);
            let zeta = zeta(m);
            let mut seen = 0;
            rows.for_each_node(&zeta, |k, s| {
                for (c, got) in s.iter().enumerate() {
                    let want: f64 = (0..m).map(|j| value(k, j, c) * zeta[j]).sum();
                    let scale: f64 = (0..m).map(|j| (value(k, j, c) * zeta[j]).abs()).sum();
                    // fused multiply-adds round once per term instead of twice
                    assert!(
                        (got - want).abs() <= 1e-15 * scale,
                        "node {k} component {c}: {got} vs {want}"
                    );
                }
                assert_eq!(k, seen);
                seen += 1;
            });
            assert_eq!(seen, nodes);
            assert_eq!(rows.bytes(), 8 * 6 * m * nodes);
        }
    }

    /// The double path, bit for bit: fused multiply-adds in mode order from zero for the
    /// nodes of whole quads on an AVX2 + FMA CPU, plain products and sums for the rest (the
    /// evaluation this module had before single-precision rows); `in_precision(Double)`
    /// keeps the values.
    #[test]
    fn double_rows_sum_bit_for_bit_as_before() {
        for (nodes, m) in SHAPES {
            let rows = ModalRows::from_fn(nodes, m, value)
                .in_precision(RowPrecision::Double)
                .unwrap();
            let zeta = zeta(m);
            let fused_nodes = if crate::kernels::has_avx2_fma() {
                nodes / 4 * 4
            } else {
                0
            };
            rows.for_each_node(&zeta, |k, s| {
                for (c, got) in s.iter().enumerate() {
                    let want = (0..m).fold(0.0f64, |acc, j| {
                        if k < fused_nodes {
                            value(k, j, c).mul_add(zeta[j], acc)
                        } else {
                            acc + value(k, j, c) * zeta[j]
                        }
                    });
                    assert_eq!(got.to_bits(), want.to_bits(), "node {k} component {c}");
                }
            });
        }
    }

    /// Single-precision rows: half the bytes, and every component within the bound of
    /// docs/theory.md §13.14, (2⁻²⁴ + 2m·2⁻⁵³) Σⱼ|σ_kj ζⱼ|, of the double sum; the bound is
    /// reached to within a factor of ten (the rounding is not hidden by the test values).
    #[test]
    fn single_rows_stay_within_the_rounding_bound() {
        let mut worst = 0.0f64;
        for (nodes, m) in SHAPES {
            let double = ModalRows::from_fn(nodes, m, value);
            let single = double.clone().in_precision(RowPrecision::Single).unwrap();
            assert_eq!(single.precision(), RowPrecision::Single);
            assert_eq!(single.bytes(), 4 * 6 * m * nodes);
            let zeta = zeta(m);
            let mut want = vec![[0.0; 6]; nodes];
            double.for_each_node(&zeta, |k, s| want[k] = *s);
            single.for_each_node(&zeta, |k, s| {
                for (c, got) in s.iter().enumerate() {
                    let scale: f64 = (0..m).map(|j| (value(k, j, c) * zeta[j]).abs()).sum();
                    let bound = (2f64.powi(-24) + 2.0 * m as f64 * 2f64.powi(-53)) * scale;
                    let d = (got - want[k][c]).abs();
                    assert!(d <= bound, "node {k} component {c}: |Δ| {d} > {bound}");
                    if scale > 0.0 {
                        worst = worst.max(d / (2f64.powi(-24) * scale));
                    }
                }
            });
        }
        assert!(worst > 0.1, "the f32 rounding shows: {worst}");
    }

    /// A value beyond f32's range is refused, naming where it is.
    #[test]
    fn values_beyond_single_range_are_refused() {
        let rows = ModalRows::from_fn(
            3,
            2,
            |k, j, c| {
                if (k, j, c) == (2, 1, 4) {
                    1e39
                } else {
                    1.0
                }
            },
        );
        let e = rows.in_precision(RowPrecision::Single).unwrap_err();
        assert_eq!((e.node, e.mode, e.component, e.value), (2, 1, 4, 1e39));
    }
}
