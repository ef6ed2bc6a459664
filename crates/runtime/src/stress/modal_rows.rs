//! The stress-mode rows of a probe's nodes packed node by node, and the one-pass kernel
//! σ_k = Σⱼ σ_kj ζⱼ over them (docs/theory.md §13.5, §13.12).
//!
//! Node k's block is its m × 6 values contiguous, mode j's six Voigt components at
//! `6m·k + 6j … 6m·k + 6j + 5` (the layout of a row of `/stress/modes`): one sequential read
//! of 48·m bytes per node, the six sums of a node in registers, no per-call allocation.

/// Stress-mode (or strain-mode) rows of the nodes of one output, node-major (see the module
/// doc) \[Pa, or 1 for strains, per unit modal coordinate\].
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ModalRows {
    /// Modal coordinates used, m.
    m: usize,
    /// Number of nodes.
    nodes: usize,
    /// nodes × m × 6 values.
    data: Vec<f64>,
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
        ModalRows { m, nodes, data }
    }

    /// Rows of `nodes` nodes for `m` modes already in this layout (`nodes × m × 6` values,
    /// e.g. rows of `/stress/modes`).
    pub(crate) fn from_packed(m: usize, nodes: usize, data: Vec<f64>) -> ModalRows {
        assert_eq!(data.len(), 6 * m * nodes, "ModalRows: nodes × m × 6 values");
        ModalRows { m, nodes, data }
    }

    /// Number of nodes.
    #[cfg(test)]
    fn nodes(&self) -> usize {
        self.nodes
    }

    /// Calls `f(k, σ_k)` for every node k in order with σ_k = Σⱼ σ_kj ζⱼ, `zeta` the first m
    /// modal coordinates (j in increasing order, the order of the column-major product it
    /// replaces). Four nodes per pass with AVX2 + FMA when the CPU has them (checked at run
    /// time: eight independent fused multiply-add chains), two per pass otherwise (twelve
    /// independent sums).
    #[inline]
    pub(crate) fn for_each_node(&self, zeta: &[f64], mut f: impl FnMut(usize, &[f64; 6])) {
        let m = self.m;
        let zeta = &zeta[..m];
        if m == 0 {
            (0..self.nodes).for_each(|k| f(k, &[0.0; 6]));
            return;
        }
        let block = 6 * m;
        let mut k = 0;
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::has_avx2_fma() {
            for quad in self.data.chunks_exact(4 * block) {
                // SAFETY: the CPU supports the features the function is compiled for.
                let s = unsafe { quad_avx2(quad, zeta) };
                s.iter().for_each(|si| {
                    f(k, si);
                    k += 1;
                });
            }
        }
        let rest = &self.data[k * block..];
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

    /// Bytes the kernel reads per call (the rows; ζ stays in L1).
    pub(crate) fn bytes(&self) -> usize {
        std::mem::size_of_val(self.data.as_slice())
    }
}

/// s += z r for the six components of one mode row `r`.
#[inline(always)]
fn axpy6(s: &mut [f64; 6], r: &[f64], z: f64) {
    for (sc, rc) in s.iter_mut().zip(r) {
        *sc += rc * z;
    }
}

/// σ of four consecutive nodes (`quad`: 4 × m × 6 values, m = `zeta.len()`): per node the
/// components xx…zz in one 256-bit and yz xz… in one 128-bit accumulator, one fused
/// multiply-add each per mode.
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

    /// The kernel against the plain double sum, odd and even node counts.
    #[test]
    fn kernel_equals_the_plain_sum() {
        for (nodes, m) in [(0, 3), (1, 3), (2, 3), (5, 3), (9, 16), (11, 1), (3, 0)] {
            let value = |k: usize, j: usize, c: usize| ((k * 31 + j * 7 + c) % 11) as f64 - 4.5;
            let rows = ModalRows::from_fn(nodes, m, value);
            assert_eq!(rows.nodes(), nodes);
            let zeta: Vec<f64> = (0..=m)
                .map(|j| 0.5 + j as f64 * (-1.25f64).powi(j as i32))
                .collect();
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
}
