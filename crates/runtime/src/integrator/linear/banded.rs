//! Banded LU with partial pivoting for the joint-row Schur complement Σ of a chain-like body
//! graph (docs/theory.md §16.14): Gaussian elimination restricted to a band of `kl` rows below
//! and `ku` columns above the diagonal, with row exchanges inside the band (the upper band of
//! U then grows to `kl + ku`, as in LAPACK's `dgbtrf`; Golub and Van Loan, Matrix
//! Computations, 4th ed., section 4.3). A solve is O(n (2 kl + ku)) instead of the O(n²) of a dense
//! inverse and without the per-column overhead of a general sparse triangular solve.

/// The LU factors of an n × n band matrix, stored by rows: row i holds columns
/// `i − kl ..= i + kl + ku` (the first `kl` for L's multipliers, the rest for U).
pub(crate) struct BandedLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Entries per stored row, 2 kl + ku + 1.
    width: usize,
    a: Vec<f64>,
    /// L's multipliers of column k, rows k + 1 ..= k + kl, at `k kl ..` (contiguous for the
    /// forward substitution).
    l: Vec<f64>,
    /// The row exchanged with row k at step k.
    pivots: Vec<usize>,
}

impl BandedLu {
    /// The lower and upper bandwidths of `entries` (row, column, value) of an n × n matrix.
    pub(crate) fn bandwidths(entries: &[(usize, usize, f64)]) -> (usize, usize) {
        entries.iter().fold((0, 0), |(kl, ku), &(r, c, _)| {
            (kl.max(r.saturating_sub(c)), ku.max(c.saturating_sub(r)))
        })
    }

    /// Factorises the n × n matrix of `entries` (duplicates summed), all inside the band
    /// (`kl`, `ku`) of [`BandedLu::bandwidths`]. `None` if a pivot is zero or not finite.
    pub(crate) fn factor(
        n: usize,
        kl: usize,
        ku: usize,
        entries: &[(usize, usize, f64)],
    ) -> Option<BandedLu> {
        let width = 2 * kl + ku + 1;
        let mut lu = BandedLu {
            n,
            kl,
            ku,
            width,
            a: vec![0.0; n * width],
            l: vec![0.0; n * kl],
            pivots: vec![0; n],
        };
        for &(r, c, x) in entries {
            debug_assert!(
                r < n && c < n && r <= c + kl && c <= r + ku,
                "entry outside the band"
            );
            let k = lu.at(r, c);
            lu.a[k] += x;
        }
        for k in 0..n {
            let last_row = (k + kl).min(n - 1);
            let last_col = (k + kl + ku).min(n - 1);
            // the largest entry of column k on or below the diagonal
            let mut p = k;
            for i in k + 1..=last_row {
                if lu.a[lu.at(i, k)].abs() > lu.a[lu.at(p, k)].abs() {
                    p = i;
                }
            }
            lu.pivots[k] = p;
            if p != k {
                for j in k..=last_col {
                    let (x, y) = (lu.at(k, j), lu.at(p, j));
                    lu.a.swap(x, y);
                }
            }
            let pivot = lu.a[lu.at(k, k)];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            for i in k + 1..=last_row {
                let ik = lu.at(i, k);
                let l = lu.a[ik] / pivot;
                lu.a[ik] = l;
                lu.l[k * kl + (i - k - 1)] = l;
                if l == 0.0 {
                    continue;
                }
                // row i −= l · row k over the columns k + 1 ..= last_col (row k is stored first)
                let (row_k, row_i) = (lu.at(k, k + 1), lu.at(i, k + 1));
                let len = last_col - k;
                let (head, tail) = lu.a.split_at_mut(row_i);
                for (x, y) in tail[..len].iter_mut().zip(&head[row_k..row_k + len]) {
                    *x -= l * y;
                }
            }
        }
        Some(lu)
    }

    /// Index of entry (i, j) in `a` (j in i − kl ..= i + kl + ku).
    #[inline(always)]
    fn at(&self, i: usize, j: usize) -> usize {
        i * self.width + (j + self.kl - i)
    }

    /// Solves A x = b in place; false if the solution is not finite.
    pub(crate) fn solve_mut(&self, b: &mut [f64]) -> bool {
        let (n, kl) = (self.n, self.kl);
        debug_assert_eq!(b.len(), n);
        for k in 0..n {
            let p = self.pivots[k];
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            let count = kl.min(n - 1 - k);
            if bk != 0.0 && count > 0 {
                let l = &self.l[k * kl..k * kl + count];
                for (bi, li) in b[k + 1..k + 1 + count].iter_mut().zip(l) {
                    *bi -= li * bk;
                }
            }
        }
        for k in (0..n).rev() {
            let len = (kl + self.ku).min(n - 1 - k);
            let row = self.at(k, k);
            let u = &self.a[row + 1..row + 1 + len];
            let x = &b[k + 1..k + 1 + len];
            // four partial sums (the dot product vectorises)
            let mut acc = [0.0; 4];
            let (u4, x4) = (u.chunks_exact(4), x.chunks_exact(4));
            let (ur, xr) = (u4.remainder(), x4.remainder());
            for (uc, xc) in u4.zip(x4) {
                for t in 0..4 {
                    acc[t] += uc[t] * xc[t];
                }
            }
            let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for (ui, xi) in ur.iter().zip(xr) {
                s += ui * xi;
            }
            b[k] = (b[k] - s) / self.a[row];
        }
        b.iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// A random band matrix (kl, ku) whose diagonal is small, so that pivoting is needed (a
    /// one-sided band: a dominant diagonal): the banded solve equals nalgebra's dense LU solve
    /// to round-off.
    #[test]
    fn banded_solve_equals_the_dense_lu_with_pivoting() {
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (n, kl, ku) in [
            (1, 0, 0),
            (7, 2, 1),
            (30, 3, 5),
            (80, 9, 9),
            (12, 0, 4),
            (12, 4, 0),
        ] {
            let mut entries = Vec::new();
            let mut dense = DMatrix::zeros(n, n);
            for i in 0..n {
                for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                    // a small diagonal needs exchanges; a one-sided band keeps a large one
                    // (triangular with a small diagonal is too ill-conditioned to compare)
                    let x = match (i == j, kl > 0 && ku > 0) {
                        (true, true) => 1e-3 * next(),
                        (true, false) => 2.0 + next(),
                        _ => next(),
                    };
                    entries.push((i, j, x));
                    dense[(i, j)] += x;
                }
            }
            assert_eq!(BandedLu::bandwidths(&entries), (kl, ku));
            let lu = BandedLu::factor(n, kl, ku, &entries).expect("regular");
            let b = DVector::from_fn(n, |_, _| next());
            let mut x = b.as_slice().to_vec();
            assert!(lu.solve_mut(&mut x));
            let expected = dense.clone().lu().solve(&b).expect("regular");
            let scale = expected.amax().max(1.0);
            for i in 0..n {
                assert!(
                    (x[i] - expected[i]).abs() < 1e-10 * scale,
                    "n {n} kl {kl} ku {ku} row {i}: {} vs {}",
                    x[i],
                    expected[i]
                );
            }
            // and the residual is round-off
            let r = &dense * DVector::from_column_slice(&x) - &b;
            assert!(r.amax() < 1e-11 * scale, "residual {}", r.amax());
        }
    }

    /// A zero pivot column is reported, not divided by.
    #[test]
    fn a_singular_band_matrix_is_refused() {
        let entries = [(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 4.0)];
        assert!(BandedLu::factor(2, 1, 1, &entries).is_none());
    }
}
