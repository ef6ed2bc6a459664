//! A marker's 3×m modal translation map Ψ_p packed for the products of every residual
//! (docs/theory.md §16.19): u = Ψ_p ζ and u̇ = Ψ_p ζ̇. The columns are kept padded to four
//! lanes, so that with AVX each mode is one packed multiply and add per product. Each sum is
//! formed in the order of the plain loop over the column-major matrix (mode by mode), with a
//! separate multiply and add (no fused multiply-add), so the numbers are bitwise those of the
//! plain loop, which runs where the CPU has no AVX.

use nalgebra::{DMatrix, Vector3};

/// Ψ_p (3 × m) of one marker, packed by columns.
#[derive(Debug, Clone)]
pub(crate) struct ModalMap {
    /// Column j as [Ψ_xj, Ψ_yj, Ψ_zj, 0].
    columns: Vec<[f64; 4]>,
}

impl ModalMap {
    /// The packed copy of the column-major 3×m matrix `t`.
    pub(crate) fn new(t: &DMatrix<f64>) -> ModalMap {
        assert_eq!(t.nrows(), 3, "a marker's modal map has 3 rows");
        let m = t.ncols();
        let columns = (0..m)
            .map(|j| [t[(0, j)], t[(1, j)], t[(2, j)], 0.0])
            .collect();
        ModalMap { columns }
    }

    /// Number of modes m.
    pub(crate) fn n_modes(&self) -> usize {
        self.columns.len()
    }

    /// Ψ_p x \[m\] for modal coordinates x (m).
    pub(crate) fn apply(&self, x: &[f64]) -> Vector3<f64> {
        debug_assert_eq!(x.len(), self.n_modes());
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::has_avx() {
            // SAFETY: the CPU has AVX (checked above).
            return unsafe { self.apply_avx(x) };
        }
        let mut out = [0.0; 3];
        for (c, xj) in self.columns.iter().zip(x) {
            out[0] += c[0] * xj;
            out[1] += c[1] * xj;
            out[2] += c[2] * xj;
        }
        Vector3::from(out)
    }

    /// (Ψ_p x, Ψ_p y) in one pass over Ψ_p, each as [`ModalMap::apply`] forms it.
    pub(crate) fn apply_pair(&self, x: &[f64], y: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        debug_assert_eq!(x.len(), self.n_modes());
        debug_assert_eq!(y.len(), self.n_modes());
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::has_avx() {
            // SAFETY: the CPU has AVX (checked above).
            return unsafe { self.apply_pair_avx(x, y) };
        }
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        for ((c, xj), yj) in self.columns.iter().zip(x).zip(y) {
            a[0] += c[0] * xj;
            a[1] += c[1] * xj;
            a[2] += c[2] * xj;
            b[0] += c[0] * yj;
            b[1] += c[1] * yj;
            b[2] += c[2] * yj;
        }
        (Vector3::from(a), Vector3::from(b))
    }

    /// [`ModalMap::apply`] with one packed multiply and add per mode.
    ///
    /// # Safety
    /// The CPU must support AVX (`crate::kernels::has_avx`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn apply_avx(&self, x: &[f64]) -> Vector3<f64> {
        use std::arch::x86_64::*;
        let mut a = _mm256_setzero_pd();
        for (c, xj) in self.columns.iter().zip(x) {
            // SAFETY: `c` is four contiguous f64.
            let col = unsafe { _mm256_loadu_pd(c.as_ptr()) };
            a = _mm256_add_pd(a, _mm256_mul_pd(col, _mm256_set1_pd(*xj)));
        }
        let mut out = [0.0; 4];
        // SAFETY: `out` holds four f64.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), a) };
        Vector3::new(out[0], out[1], out[2])
    }

    /// [`ModalMap::apply_pair`] with one packed multiply and add per mode and product.
    ///
    /// # Safety
    /// The CPU must support AVX (`crate::kernels::has_avx`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn apply_pair_avx(&self, x: &[f64], y: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        use std::arch::x86_64::*;
        let (mut a, mut b) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        for ((c, xj), yj) in self.columns.iter().zip(x).zip(y) {
            // SAFETY: `c` is four contiguous f64.
            let col = unsafe { _mm256_loadu_pd(c.as_ptr()) };
            a = _mm256_add_pd(a, _mm256_mul_pd(col, _mm256_set1_pd(*xj)));
            b = _mm256_add_pd(b, _mm256_mul_pd(col, _mm256_set1_pd(*yj)));
        }
        let (mut oa, mut ob) = ([0.0; 4], [0.0; 4]);
        // SAFETY: `oa` and `ob` hold four f64 each.
        unsafe {
            _mm256_storeu_pd(oa.as_mut_ptr(), a);
            _mm256_storeu_pd(ob.as_mut_ptr(), b);
        }
        (
            Vector3::new(oa[0], oa[1], oa[2]),
            Vector3::new(ob[0], ob[1], ob[2]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The packed products equal the plain loop over the column-major matrix bit for bit, for
    /// mode counts around the lane width.
    #[test]
    fn packed_products_equal_the_plain_loop_bitwise() {
        for m in [0usize, 1, 3, 4, 5, 8, 11] {
            let t = DMatrix::from_fn(3, m, |i, j| ((i * 7 + j * 3) as f64 * 0.37).sin() * 1e-3);
            let x: Vec<f64> = (0..m).map(|j| (j as f64 * 1.3).cos()).collect();
            let y: Vec<f64> = (0..m)
                .map(|j| (j as f64 * 0.7 + 0.2).sin() * 300.0)
                .collect();
            let map = ModalMap::new(&t);
            let (mut a, mut b) = ([0.0f64; 3], [0.0f64; 3]);
            for ((col, xj), yj) in t.as_slice().chunks_exact(3).zip(&x).zip(&y) {
                for ((ai, bi), c) in a.iter_mut().zip(b.iter_mut()).zip(col) {
                    *ai += c * xj;
                    *bi += c * yj;
                }
            }
            let (pa, pb) = map.apply_pair(&x, &y);
            assert_eq!(pa.as_slice(), &a, "m = {m}");
            assert_eq!(pb.as_slice(), &b, "m = {m}");
            assert_eq!(map.apply(&x).as_slice(), &a, "m = {m}");
            assert_eq!(map.n_modes(), m);
        }
    }
}
