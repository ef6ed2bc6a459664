//! Rigid-mode detection for free-free solves.
//!
//! Rule: let `λ_ref` be the lowest computed eigenvalue above the round-off floor
//! `NOISE · s`, `s = max_i K̄_ii / M̄_ii` (≈ the mesh's highest eigenvalue). An eigenvalue is rigid
//! when `|λ| < rigid_tol · λ_ref` (default 1e-6, i.e. a frequency below 1e-3 of the first elastic
//! one) or when `|λ| < NOISE · s`.
//!
//! Justification: a rigid mode's computed eigenvalue is round-off, `|λ| ≈ ε·s·O(10) ≈ 1e-15·s`
//! (Rayleigh quotient of an exact null vector with a rounded K̄). Physical elastic modes have
//! `λ_1 / λ_max` far above 1e-10 (that would be ω_max/ω_1 > 1e5 on one mesh), so the two classes are
//! separated by many orders of magnitude and both thresholds sit in the gap. `λ_ref` is the first
//! elastic eigenvalue λ_7 for a connected free body; when every computed eigenvalue is round-off
//! (e.g. two disconnected parts and few modes wanted) the floor alone classifies them all as rigid.

/// Relative round-off floor (times `max K̄_ii/M̄_ii`) below which an eigenvalue is zero.
pub const NOISE: f64 = 1e-10;

/// Number of rigid (zero) eigenvalues among the ascending `eigenvalues`; `scale` = max K̄_ii/M̄_ii.
pub fn count_rigid(eigenvalues: &[f64], rigid_tol: f64, scale: f64) -> usize {
    let floor = NOISE * scale;
    let reference = eigenvalues.iter().copied().find(|&l| l > floor);
    eigenvalues
        .iter()
        .filter(|&&l| l.abs() < floor || reference.is_some_and(|r| l.abs() < rigid_tol * r))
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_zeros_then_elastic() {
        let mut l = vec![1e-3, -2e-3, 5e-4, 1e-3, 0.0, 2e-3];
        l.extend([1e6, 2e6]);
        assert_eq!(count_rigid(&l, 1e-6, 1e12), 6);
    }

    #[test]
    fn all_round_off_counts_all() {
        let l = vec![1e-4; 9];
        assert_eq!(count_rigid(&l, 1e-6, 1e12), 9);
    }

    #[test]
    fn soft_but_elastic_is_not_rigid() {
        assert_eq!(count_rigid(&[0.0, 10.0, 1e6], 1e-6, 1e8), 1);
    }
}
