//! Compressed sparse rows for the multigrid hierarchy: product with a vector, transpose and the
//! sparse–sparse product (Gustavson), all O(nnz) in memory. Column indices are `u32` (12 bytes
//! per entry read by a product instead of 16).

use faer::sparse::SparseColMat;

/// A sparse matrix in compressed rows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Csr {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// Start of each row in `idx` / `val` (nrows + 1).
    pub ptr: Vec<usize>,
    /// Column of each entry, increasing within a row.
    pub idx: Vec<u32>,
    /// Value of each entry.
    pub val: Vec<f64>,
}

impl Csr {
    /// The rows of a symmetric matrix given by columns (its compressed columns are its
    /// compressed rows); `None` if it is too large for `u32` column indices.
    pub(crate) fn from_symmetric(a: &SparseColMat<usize, f64>) -> Option<Csr> {
        let n = a.nrows();
        if n != a.ncols() || n > u32::MAX as usize {
            return None;
        }
        let (ri, vals) = (a.symbolic().row_idx(), a.val());
        let mut ptr = Vec::with_capacity(n + 1);
        ptr.push(0);
        let (mut idx, mut val) = (Vec::new(), Vec::new());
        for j in 0..n {
            for k in a.symbolic().col_range(j) {
                idx.push(ri[k] as u32);
                val.push(vals[k]);
            }
            ptr.push(idx.len());
        }
        Some(Csr {
            nrows: n,
            ncols: n,
            ptr,
            idx,
            val,
        })
    }

    /// Entries.
    pub(crate) fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// y = A x.
    pub(crate) fn mul(&self, x: &[f64], y: &mut [f64]) {
        debug_assert_eq!(x.len(), self.ncols);
        debug_assert_eq!(y.len(), self.nrows);
        for (i, yi) in y.iter_mut().enumerate() {
            let (s, e) = (self.ptr[i], self.ptr[i + 1]);
            let mut acc = 0.0;
            for (&j, &v) in self.idx[s..e].iter().zip(&self.val[s..e]) {
                acc += v * x[j as usize];
            }
            *yi = acc;
        }
    }

    /// y = b − A x.
    pub(crate) fn residual(&self, b: &[f64], x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let (s, e) = (self.ptr[i], self.ptr[i + 1]);
            let mut acc = b[i];
            for (&j, &v) in self.idx[s..e].iter().zip(&self.val[s..e]) {
                acc -= v * x[j as usize];
            }
            *yi = acc;
        }
    }

    /// The diagonal (zero where a row has no diagonal entry).
    pub(crate) fn diagonal(&self) -> Vec<f64> {
        (0..self.nrows)
            .map(|i| {
                let (s, e) = (self.ptr[i], self.ptr[i + 1]);
                self.idx[s..e]
                    .iter()
                    .position(|&j| j as usize == i)
                    .map_or(0.0, |k| self.val[s + k])
            })
            .collect()
    }

    /// Aᵀ.
    pub(crate) fn transpose(&self) -> Csr {
        let mut count = vec![0usize; self.ncols + 1];
        for &j in &self.idx {
            count[j as usize + 1] += 1;
        }
        for j in 0..self.ncols {
            count[j + 1] += count[j];
        }
        let ptr = count.clone();
        let mut next = count;
        let mut idx = vec![0u32; self.nnz()];
        let mut val = vec![0.0; self.nnz()];
        for i in 0..self.nrows {
            for k in self.ptr[i]..self.ptr[i + 1] {
                let j = self.idx[k] as usize;
                idx[next[j]] = i as u32;
                val[next[j]] = self.val[k];
                next[j] += 1;
            }
        }
        Csr {
            nrows: self.ncols,
            ncols: self.nrows,
            ptr,
            idx,
            val,
        }
    }

    /// A B (Gustavson's row-by-row product; columns sorted within each row).
    pub(crate) fn matmul(&self, b: &Csr) -> Csr {
        assert_eq!(self.ncols, b.nrows, "matmul: inner dimensions differ");
        let mut marker = vec![usize::MAX; b.ncols];
        let mut acc = vec![0.0; b.ncols];
        let mut ptr = Vec::with_capacity(self.nrows + 1);
        ptr.push(0);
        let mut idx: Vec<u32> = Vec::new();
        let mut val = Vec::new();
        let mut cols: Vec<u32> = Vec::new();
        for i in 0..self.nrows {
            cols.clear();
            for k in self.ptr[i]..self.ptr[i + 1] {
                let (m, a) = (self.idx[k] as usize, self.val[k]);
                for l in b.ptr[m]..b.ptr[m + 1] {
                    let j = b.idx[l] as usize;
                    if marker[j] != i {
                        marker[j] = i;
                        acc[j] = 0.0;
                        cols.push(j as u32);
                    }
                    acc[j] += a * b.val[l];
                }
            }
            cols.sort_unstable();
            for &j in &cols {
                idx.push(j);
                val.push(acc[j as usize]);
            }
            ptr.push(idx.len());
        }
        Csr {
            nrows: self.nrows,
            ncols: b.ncols,
            ptr,
            idx,
            val,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    fn dense(a: &Csr) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; a.ncols]; a.nrows];
        for (i, row) in d.iter_mut().enumerate() {
            for k in a.ptr[i]..a.ptr[i + 1] {
                row[a.idx[k] as usize] += a.val[k];
            }
        }
        d
    }

    fn sample(n: usize, m: usize, seed: u64) -> Csr {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 33) as usize
        };
        let mut ptr = vec![0];
        let (mut idx, mut val) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let mut cols: Vec<u32> = (0..3).map(|_| (rnd() % m) as u32).collect();
            cols.sort_unstable();
            cols.dedup();
            for c in cols {
                idx.push(c);
                val.push((rnd() % 100) as f64 / 10.0 - 5.0);
            }
            ptr.push(idx.len());
        }
        Csr {
            nrows: n,
            ncols: m,
            ptr,
            idx,
            val,
        }
    }

    #[test]
    fn product_transpose_and_matmul_equal_the_dense_ones() {
        let (a, b) = (sample(7, 5, 1), sample(5, 6, 2));
        let (da, db) = (dense(&a), dense(&b));
        let c = dense(&a.matmul(&b));
        for i in 0..7 {
            for j in 0..6 {
                let e: f64 = (0..5).map(|k| da[i][k] * db[k][j]).sum();
                assert!((c[i][j] - e).abs() < 1e-12);
            }
        }
        let t = dense(&a.transpose());
        for i in 0..7 {
            for j in 0..5 {
                assert_eq!(t[j][i], da[i][j]);
            }
        }
        let x: Vec<f64> = (0..5).map(|k| k as f64 - 1.5).collect();
        let mut y = vec![0.0; 7];
        a.mul(&x, &mut y);
        for i in 0..7 {
            let e: f64 = (0..5).map(|k| da[i][k] * x[k]).sum();
            assert!((y[i] - e).abs() < 1e-12);
        }
    }

    #[test]
    fn block_rows_multiply_like_the_rows() {
        let a = sample(9, 9, 3);
        let b = Bsr3::from_csr(&a).unwrap();
        let x: Vec<f64> = (0..9).map(|k| (k as f64).cos()).collect();
        let rhs: Vec<f64> = (0..9).map(|k| k as f64).collect();
        let (mut y0, mut y1) = (vec![0.0; 9], vec![0.0; 9]);
        a.residual(&rhs, &x, &mut y0);
        b.apply(Some(&rhs), &x, &mut y1);
        for (u, v) in y0.iter().zip(&y1) {
            assert!((u - v).abs() < 1e-12);
        }
        a.mul(&x, &mut y0);
        b.apply(None, &x, &mut y1);
        for (u, v) in y0.iter().zip(&y1) {
            assert!((u - v).abs() < 1e-12);
        }
        assert!(Bsr3::from_csr(&sample(8, 8, 1)).is_none());
    }

    #[test]
    fn rows_of_a_symmetric_faer_matrix() {
        let t = [
            Triplet::new(0, 0, 2.0),
            Triplet::new(1, 0, -1.0),
            Triplet::new(0, 1, -1.0),
            Triplet::new(1, 1, 3.0),
            Triplet::new(2, 2, 1.0),
        ];
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(3, 3, &t).unwrap();
        let a = Csr::from_symmetric(&m).unwrap();
        assert_eq!(
            dense(&a),
            vec![
                vec![2.0, -1.0, 0.0],
                vec![-1.0, 3.0, 0.0],
                vec![0.0, 0.0, 1.0]
            ]
        );
        assert_eq!(a.diagonal(), vec![2.0, 3.0, 1.0]);
    }
}

/// A matrix of 3×3 blocks (block compressed rows) for the products with the finest level,
/// whose unknowns are coordinate triples: one column index per 9 values, so a product reads
/// ≈ 8.4 bytes per entry instead of 12.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bsr3 {
    /// Block rows (= rows / 3).
    nb: usize,
    /// Start of each block row in `idx` / `val`.
    ptr: Vec<usize>,
    /// Block column of each block.
    idx: Vec<u32>,
    /// Each block, row-major.
    val: Vec<[f64; 9]>,
}

impl Bsr3 {
    /// The blocks of a square matrix with 3k rows (missing entries of a block are zeros);
    /// `None` otherwise.
    pub(crate) fn from_csr(a: &Csr) -> Option<Bsr3> {
        if a.nrows != a.ncols || !a.nrows.is_multiple_of(3) {
            return None;
        }
        let nb = a.nrows / 3;
        let mut slot = vec![usize::MAX; nb];
        let mut ptr = Vec::with_capacity(nb + 1);
        ptr.push(0);
        let (mut idx, mut val): (Vec<u32>, Vec<[f64; 9]>) = (Vec::new(), Vec::new());
        for bi in 0..nb {
            let start = idx.len();
            for d in 0..3 {
                let r = 3 * bi + d;
                for k in a.ptr[r]..a.ptr[r + 1] {
                    let c = a.idx[k] as usize;
                    let bj = c / 3;
                    if slot[bj] == usize::MAX || slot[bj] < start {
                        slot[bj] = idx.len();
                        idx.push(bj as u32);
                        val.push([0.0; 9]);
                    }
                    val[slot[bj]][3 * d + c % 3] += a.val[k];
                }
            }
            ptr.push(idx.len());
        }
        Some(Bsr3 { nb, ptr, idx, val })
    }

    /// y = b − A x (`b` = None: y = A x).
    pub(crate) fn apply(&self, b: Option<&[f64]>, x: &[f64], y: &mut [f64]) {
        debug_assert_eq!(x.len(), 3 * self.nb);
        debug_assert_eq!(y.len(), 3 * self.nb);
        for bi in 0..self.nb {
            let mut acc = [0.0f64; 3];
            for k in self.ptr[bi]..self.ptr[bi + 1] {
                let j = 3 * self.idx[k] as usize;
                let (x0, x1, x2) = (x[j], x[j + 1], x[j + 2]);
                let v = &self.val[k];
                acc[0] += v[0] * x0 + v[1] * x1 + v[2] * x2;
                acc[1] += v[3] * x0 + v[4] * x1 + v[5] * x2;
                acc[2] += v[6] * x0 + v[7] * x1 + v[8] * x2;
            }
            let out = &mut y[3 * bi..3 * bi + 3];
            match b {
                Some(b) => {
                    for d in 0..3 {
                        out[d] = b[3 * bi + d] - acc[d];
                    }
                }
                None => out.copy_from_slice(&acc),
            }
        }
    }
}
