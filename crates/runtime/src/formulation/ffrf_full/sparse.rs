//! The two sparse matrices of a full-order body: the scalar mass M_s (n×n, M̄ = M_s ⊗ I₃) and
//! the stiffness K̄ (3n×3n), in compressed rows, with the products the body needs in O(nnz).

use flexbody_io::body::Csr;

/// A square sparse matrix in compressed rows (values in the matrix's SI unit).
#[derive(Debug, Clone, PartialEq)]
pub struct SparseMatrix {
    n: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
}

impl SparseMatrix {
    /// Checks that `csr` is square of order `n` with finite values and well-formed rows, and
    /// takes it; the error says what is wrong (the caller names the file).
    pub fn from_csr(csr: Csr, n: usize, what: &str) -> Result<SparseMatrix, String> {
        if csr.nrows != n || csr.ncols != n {
            return Err(format!(
                "{what} is {}×{}, expected {n}×{n}",
                csr.nrows, csr.ncols
            ));
        }
        if csr.indptr.len() != n + 1
            || csr.indptr[0] != 0
            || csr.indptr[n] != csr.data.len()
            || csr.indices.len() != csr.data.len()
            || csr.indptr.windows(2).any(|w| w[1] < w[0])
            || csr.indices.iter().any(|&j| j >= n)
        {
            return Err(format!("{what} is not a well-formed compressed-row matrix"));
        }
        if let Some(x) = csr.data.iter().find(|x| !x.is_finite()) {
            return Err(format!("{what} holds the non-finite value {x}"));
        }
        Ok(SparseMatrix {
            n,
            indptr: csr.indptr,
            indices: csr.indices,
            data: csr.data,
        })
    }

    /// The stored entries (row, column, value) in row order.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.n).flat_map(move |i| {
            (self.indptr[i]..self.indptr[i + 1]).map(move |k| (i, self.indices[k], self.data[k]))
        })
    }

    /// Largest |A_ij − A_ji| relative to the largest |A_ij| (0 for a symmetric matrix).
    pub fn asymmetry(&self) -> f64 {
        let scale = self.data.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if scale == 0.0 {
            return 0.0;
        }
        let mut worst = 0.0f64;
        for (i, j, v) in self.entries() {
            worst = worst.max((v - self.get(j, i)).abs());
        }
        worst / scale
    }

    /// Entry (i, j) (0 if not stored), by binary search when the row is sorted.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (lo, hi) = (self.indptr[i], self.indptr[i + 1]);
        let cols = &self.indices[lo..hi];
        if cols.windows(2).all(|w| w[0] < w[1]) {
            cols.binary_search(&j).map_or(0.0, |k| self.data[lo + k])
        } else {
            cols.iter()
                .zip(&self.data[lo..hi])
                .filter(|(c, _)| **c == j)
                .map(|(_, v)| v)
                .sum()
        }
    }

    /// Order n.
    pub fn order(&self) -> usize {
        self.n
    }

    /// The compressed-row pattern (row pointers, column indices) and the values.
    pub fn parts(&self) -> (&[usize], &[usize], &[f64]) {
        (&self.indptr, &self.indices, &self.data)
    }

    /// Row sums A·1 (n).
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.data[self.indptr[i]..self.indptr[i + 1]].iter().sum())
            .collect()
    }

    /// `out = A x` (x, out of length n).
    pub fn times(&self, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.n) {
            let (lo, hi) = (self.indptr[i], self.indptr[i + 1]);
            *o = self.indices[lo..hi]
                .iter()
                .zip(&self.data[lo..hi])
                .map(|(&j, v)| v * x[j])
                .sum();
        }
    }

    /// `out = (A ⊗ I₃) x` for an interleaved nodal field x (3n): the scalar matrix applied to
    /// each component.
    pub fn times_field(&self, x: &[f64], out: &mut [f64]) {
        for i in 0..self.n {
            let (lo, hi) = (self.indptr[i], self.indptr[i + 1]);
            let mut acc = [0.0; 3];
            for (&j, v) in self.indices[lo..hi].iter().zip(&self.data[lo..hi]) {
                acc[0] += v * x[3 * j];
                acc[1] += v * x[3 * j + 1];
                acc[2] += v * x[3 * j + 2];
            }
            out[3 * i..3 * i + 3].copy_from_slice(&acc);
        }
    }
}

impl SparseMatrix {
    /// The square matrix of order `n` summing the entries (i, j, v) of `trip` (duplicates add
    /// up), rows sorted by column.
    pub fn from_triplets(n: usize, mut trip: Vec<(usize, usize, f64)>) -> SparseMatrix {
        trip.sort_unstable_by_key(|&(i, j, _)| (i, j));
        let mut indptr = vec![0usize; n + 1];
        let mut indices = Vec::with_capacity(trip.len());
        let mut data: Vec<f64> = Vec::with_capacity(trip.len());
        let mut last: Option<(usize, usize)> = None;
        for (i, j, v) in trip {
            if last == Some((i, j)) {
                *data.last_mut().expect("an entry was pushed") += v;
                continue;
            }
            last = Some((i, j));
            indptr[i + 1] += 1;
            indices.push(j);
            data.push(v);
        }
        for i in 0..n {
            indptr[i + 1] += indptr[i];
        }
        SparseMatrix {
            n,
            indptr,
            indices,
            data,
        }
    }
}
