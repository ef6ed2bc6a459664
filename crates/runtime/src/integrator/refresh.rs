//! When modified Newton refreshes its kept iteration matrix (docs/theory.md §18.11).
//!
//! A kept (stale) matrix converges linearly: each increment is about θ times the last. Besides
//! the contraction threshold of the caller (θ above 0.1 or 0.5), the matrix is refreshed when
//! the iteration cannot converge within the attempt's remaining iterations at the rate it
//! shows: ‖Δ_k‖ θ^(k_max − k − 1) > tol (the test of simplified Newton in Hairer & Wanner,
//! *Solving Ordinary Differential Equations II*, §IV.8). Without it a stale matrix contracting
//! steadily at θ ≈ 0.2 … 0.4 (below the threshold 0.5) ran out of iterations at a tight
//! tolerance and the step was halved, although a fresh matrix converged in three iterations.

/// Whether a kept matrix should be refreshed before the next iteration.
///
/// `error` is the last increment in tolerances (converged at ≤ 1), `rates` the contractions
/// of the last two increments (the larger counts: the rates of a constrained mechanism
/// alternate from one iteration to the next), `threshold` the caller's contraction threshold,
/// `remaining` the iterations the attempt still has after this one.
pub(crate) fn stale_matrix_refresh(
    error: f64,
    rates: [f64; 2],
    threshold: f64,
    remaining: usize,
) -> bool {
    let theta = rates[0].max(rates[1]);
    if theta > threshold {
        return true;
    }
    // error after the remaining iterations at rate θ (θ ≥ 1 is caught by the threshold)
    let exponent = i32::try_from(remaining).unwrap_or(i32::MAX);
    error * theta.powi(exponent) > 1.0
}

#[cfg(test)]
mod tests {
    use super::stale_matrix_refresh;

    #[test]
    fn a_slow_contraction_is_refreshed() {
        assert!(stale_matrix_refresh(10.0, [0.6, 0.1], 0.5, 10));
        assert!(!stale_matrix_refresh(10.0, [0.4, 0.1], 0.5, 10));
    }

    #[test]
    fn a_contraction_that_cannot_finish_in_time_is_refreshed() {
        // the measured case of docs/theory.md §18.11: 7.7e5 tolerances left, θ = 0.38, nine
        // iterations to go → 0.38⁹ · 7.7e5 = 124 > 1
        assert!(stale_matrix_refresh(7.74e5, [0.379, 0.18], 0.5, 9));
        // the same rate with a small error finishes in time
        assert!(!stale_matrix_refresh(50.0, [0.379, 0.18], 0.5, 9));
        // the last iteration: no budget left for anything but convergence now
        assert!(stale_matrix_refresh(1.5, [0.01, 0.01], 0.5, 0));
        assert!(!stale_matrix_refresh(0.5, [0.01, 0.01], 0.5, 0));
    }
}
