//! Where to cut the spectrum without splitting a (near-)degenerate cluster.

/// Decision at the cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cut {
    /// Keep eigenpairs `[0, end)`: `λ_{end-1}` and `λ_end` are separated.
    At(usize),
    /// The cluster reaches the last computed eigenvalue: compute this many more and decide again.
    NeedMore(usize),
}

/// `a` and `b` are equal to the relative tolerance `tol`.
pub(crate) fn same(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

/// Extends the cut `cut` (number of eigenpairs kept, counted from the lowest) past every eigenvalue
/// equal to `λ_{cut-1}` within `tol`. `eigenvalues` are ascending and must hold at least `cut + 1`
/// entries so that the gap after the cut is seen.
pub(crate) fn cut_after_cluster(eigenvalues: &[f64], cut: usize, tol: f64) -> Cut {
    let mut end = cut;
    while end < eigenvalues.len() && same(eigenvalues[end - 1], eigenvalues[end], tol) {
        end += 1;
    }
    if end >= eigenvalues.len() {
        Cut::NeedMore(2)
    } else {
        Cut::At(end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separated_cut_stays() {
        assert_eq!(cut_after_cluster(&[1.0, 2.0, 3.0], 2, 1e-8), Cut::At(2));
    }

    #[test]
    fn pair_at_cut_is_kept_whole() {
        assert_eq!(
            cut_after_cluster(&[1.0, 2.0, 2.0 * (1.0 + 1e-12), 3.0], 2, 1e-8),
            Cut::At(3)
        );
    }

    #[test]
    fn cluster_at_end_needs_more() {
        assert_eq!(
            cut_after_cluster(&[1.0, 2.0, 2.0], 2, 1e-8),
            Cut::NeedMore(2)
        );
    }
}
