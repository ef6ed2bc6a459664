//! Floating-point operation count of a supernodal Cholesky factorisation (docs/theory.md §13.16).
//!
//! A supernode of `c` columns whose columns have `p` rows below the supernode's diagonal block
//! is a dense `(c + p) × c` trapezoid; its column `j` (0-based) has `η_j + 1 = c − j + p` stored
//! rows. Eliminating that column costs one square root, `η_j` divisions and the rank-one update
//! of the `η_j (η_j + 1) / 2` entries below and right of it (a multiply and an add each), so
//! `(η_j + 1)²` flop in all, and the supernode `Σ_{k=p+1}^{p+c} k²` flop, whether its updates are
//! applied left- or right-looking. The count is on the stored (relaxed) pattern, i.e. the work
//! the dense kernels do, explicit zeros included.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// Flop of the numeric factorisation of supernode `s` (see the module doc).
pub(crate) fn supernode_flops(sym: &SymbolicSupernodalCholesky<usize>, s: usize) -> f64 {
    let c = (sym.supernode_end()[s] - sym.supernode_begin()[s]) as f64;
    let p = (sym.col_ptr_for_row_idx()[s + 1] - sym.col_ptr_for_row_idx()[s]) as f64;
    squares_up_to(p + c) - squares_up_to(p)
}

/// Flop of the numeric factorisation of the supernodes `range`.
pub(crate) fn range_flops(
    sym: &SymbolicSupernodalCholesky<usize>,
    range: std::ops::Range<usize>,
) -> f64 {
    range.map(|s| supernode_flops(sym, s)).sum()
}

/// Flop of the whole numeric factorisation of `sym`.
pub(crate) fn factor_flops(sym: &SymbolicSupernodalCholesky<usize>) -> f64 {
    range_flops(sym, 0..sym.n_supernodes())
}

/// `Σ_{k=1}^{m} k² = m (m + 1) (2m + 1) / 6`.
fn squares_up_to(m: f64) -> f64 {
    m * (m + 1.0) * (2.0 * m + 1.0) / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
    };
    use faer::sparse::{SparseColMat, Triplet};
    use faer::Side;

    /// The count of a dense `n × n` matrix (one supernode, p = 0) is the textbook
    /// `n³/3 + n²/2 + n/6`, and a column-by-column count on the stored pattern of a sparse
    /// factor (Σ over columns of the squared stored column length) gives the same total.
    #[test]
    fn dense_count_is_the_textbook_one_and_sparse_counts_match_columnwise() {
        for n in [1usize, 2, 7, 40] {
            let nf = n as f64;
            let expected = nf * nf * nf / 3.0 + nf * nf / 2.0 + nf / 6.0;
            assert!((squares_up_to(nf) - expected).abs() < 1e-9 * expected);
        }
        // a 2-D grid Laplacian (12 × 12 nodes), forced supernodal
        let m = 12usize;
        let n = m * m;
        let mut t = Vec::new();
        for i in 0..m {
            for j in 0..m {
                let a = i * m + j;
                t.push(Triplet::new(a, a, 4.5));
                if i + 1 < m {
                    t.push(Triplet::new(a + m, a, -1.0));
                }
                if j + 1 < m {
                    t.push(Triplet::new(a + 1, a, -1.0));
                }
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold:
                faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let sym =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
                .unwrap();
        let SymbolicCholeskyRaw::Supernodal(sym) = sym.raw() else {
            panic!("forced supernodal");
        };
        let mut columnwise = 0.0;
        for s in 0..sym.n_supernodes() {
            let (b, e) = (sym.supernode_begin()[s], sym.supernode_end()[s]);
            let p = sym.col_ptr_for_row_idx()[s + 1] - sym.col_ptr_for_row_idx()[s];
            for j in b..e {
                let len = (e - j + p) as f64;
                columnwise += len * len;
            }
        }
        let total = factor_flops(sym);
        assert!(total > 0.0);
        assert!(
            (total - columnwise).abs() < 1e-9 * total,
            "{total} {columnwise}"
        );
        let ns = sym.n_supernodes();
        let split = range_flops(sym, 0..ns / 2) + range_flops(sym, ns / 2..ns);
        assert!((split - total).abs() < 1e-9 * total);
    }
}
