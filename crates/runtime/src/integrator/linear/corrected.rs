//! The rotated block with a state-dependent rest, `A = R (S₀ + E) Rᵀ` (docs/theory.md §16.12):
//! S₀ is factorised once per set of coefficients, and `(S₀ + E) x = b` is solved by the fixed
//! point `x ← S₀⁻¹ (b − E x)` with that factor, to round-off. The bodies bound
//! `ρ = ‖S₀^(−1/2) E S₀^(−1/2)‖₂ < 1` ([`BlockCorrection::bound`]), which is the contraction of
//! every iteration in the S₀ norm; for `ffrf-full`'s nodal gyroscopic block (skew-symmetric, E
//! against S₀ ⪰ c_m M̄) ρ ≤ 2 c_d |ω| / c_m, a few 1e-3 on the bundled pendulum.

use std::sync::Arc;

use faer::{Mat, MatMut};

use super::super::sparse_factor::SparseFactor;
use super::plan::Partition;
use crate::formulation::BlockCorrection;
use crate::system::RotatedAt;

/// Largest bound ρ that is iterated (a body asks for at most 0.1); above it the block is not
/// solved this way.
const BOUND_MAX: f64 = 0.2;

/// Relative error (largest entry of each column) at which the iteration stops: the error left
/// after a change d of the iterate is at most ρ/(1 − ρ) d (a contraction by ρ per iteration),
/// so the iteration stops when ρ/(1 − ρ) d ≤ this, i.e. at round-off.
const ERROR_TOL: f64 = 1e-16;

/// A relative change larger than this fraction of the previous one means that the iterates
/// differ by the round-off of the solves with S₀ (κ(S₀) ε), no longer by the contraction: the
/// iteration stops there.
const ROUND_OFF_CONTRACTION: f64 = 0.9;

/// Iterations at most (ρ ≤ 0.2 reaches 1e-16 in 23).
const MAX_ITERATIONS: usize = 40;

/// The corrections of the rotated blocks of one factorisation, by their place in A.
#[derive(Debug, Clone)]
pub(crate) struct Correction {
    /// (first index in A, length, E) of each corrected block.
    parts: Vec<(usize, usize, Arc<dyn BlockCorrection>)>,
}

impl Correction {
    /// The corrections of the blocks `rot` placed by `part`: `Ok(None)` if no block has one,
    /// `Err(())` if a corrected block is not contiguous in A or its bound is not below
    /// [`BOUND_MAX`] (the caller then factorises A itself).
    pub(super) fn of(rot: &[RotatedAt], part: &Partition) -> Result<Option<Correction>, ()> {
        let mut parts = Vec::new();
        for r in rot {
            let Some(e) = &r.correction else { continue };
            let Ok(start) = part.place[r.first] else {
                return Err(());
            };
            let contiguous = (0..r.len).all(|t| part.place[r.first + t] == Ok(start + t));
            // (a NaN bound is refused too)
            let contracting = e.bound() < BOUND_MAX;
            if !contiguous || !contracting {
                return Err(());
            }
            parts.push((start, r.len, e.clone()));
        }
        Ok((!parts.is_empty()).then_some(Correction { parts }))
    }

    /// The largest bound ρ of the parts (they act on disjoint blocks).
    fn bound(&self) -> f64 {
        self.parts
            .iter()
            .map(|(_, _, e)| e.bound())
            .fold(0.0, f64::max)
    }

    /// Solves `(S₀ + E) x = b` in place for every column of `b` (in the blocks' own axes):
    /// `x₀ = S₀⁻¹ b`, `x_(k+1) = S₀⁻¹ (b − E x_k)`, until the error bound ρ/(1 − ρ) of every
    /// column's change is at most [`ERROR_TOL`] of its largest entry. Returns the iterations
    /// taken.
    pub(super) fn solve_in_place(&self, s0: &SparseFactor, mut b: MatMut<'_, f64>) -> usize {
        let (na, k) = (b.nrows(), b.ncols());
        let rho = self.bound();
        let error_factor = rho / (1.0 - rho);
        let rhs = Mat::<f64>::from_fn(na, k, |i, j| b[(i, j)]);
        s0.solve_in_place(b.as_mut());
        let mut x = vec![0.0; na];
        let mut ex = vec![0.0; na];
        let mut last = f64::INFINITY;
        for it in 1..=MAX_ITERATIONS {
            let mut next = rhs.clone();
            for c in 0..k {
                x.iter_mut().enumerate().for_each(|(i, v)| *v = b[(i, c)]);
                ex.iter_mut().for_each(|v| *v = 0.0);
                for (start, len, e) in &self.parts {
                    let range = *start..start + len;
                    e.add_times(1.0, &x[range.clone()], &mut ex[range]);
                }
                for (i, v) in ex.iter().enumerate() {
                    next[(i, c)] -= v;
                }
            }
            s0.solve_in_place(next.as_mut());
            let mut converged = true;
            let mut worst = 0.0f64;
            for c in 0..k {
                let (mut change, mut size) = (0.0f64, 0.0f64);
                for i in 0..na {
                    change = change.max((next[(i, c)] - b[(i, c)]).abs());
                    size = size.max(next[(i, c)].abs());
                }
                converged &= error_factor * change <= ERROR_TOL * size;
                if size > 0.0 {
                    worst = worst.max(change / size);
                }
            }
            b.copy_from(&next);
            // a change that no longer contracts is the round-off of the solves with S₀
            if converged || worst > ROUND_OFF_CONTRACTION * last {
                return it;
            }
            last = worst;
        }
        MAX_ITERATIONS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrator::sparse_factor::SymbolicCache;
    use faer::sparse::{SparseColMat, Triplet};
    use nalgebra::{DMatrix, DVector, Matrix3};

    /// A dense skew E scaled so that its bound against S₀ is `rho`.
    #[derive(Debug)]
    struct DenseSkew(DMatrix<f64>, f64);

    impl BlockCorrection for DenseSkew {
        fn add_times(&self, scale: f64, x: &[f64], out: &mut [f64]) {
            let y = &self.0 * DVector::from_column_slice(x) * scale;
            out.iter_mut().zip(y.iter()).for_each(|(o, v)| *o += v);
        }
        fn bound(&self) -> f64 {
            self.1
        }
    }

    /// S₀ = a 1D Laplacian (stiffness) + 2 I (mass), n unknowns; E skew with
    /// ‖S₀^(−1/2) E S₀^(−1/2)‖₂ = rho exactly.
    fn problem(n: usize, rho: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let s0 = DMatrix::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => 4.0,
            1 => -1.0,
            _ => 0.0,
        });
        let g = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) as f64).sin());
        let skew = &g - g.transpose();
        let l = s0.clone().cholesky().unwrap().l();
        let k = &l.clone().try_inverse().unwrap() * &skew * l.transpose().try_inverse().unwrap();
        let norm = k.singular_values().max();
        (s0, skew * (rho / norm))
    }

    fn sparse(m: &DMatrix<f64>) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                if m[(i, j)] != 0.0 {
                    t.push(Triplet::new(i, j, m[(i, j)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(m.nrows(), m.ncols(), &t).unwrap()
    }

    #[test]
    fn iterating_with_s0_solves_s0_plus_e_to_round_off() {
        for rho in [1e-5, 5e-3, 0.1, 0.2] {
            let n = 60;
            let (s0, e) = problem(n, rho);
            let factor = SymbolicCache::default().factor(&sparse(&s0)).unwrap();
            assert!(factor.is_cholesky());
            let corr = Correction {
                parts: vec![(0, n, Arc::new(DenseSkew(e.clone(), rho)))],
            };
            let b = Mat::<f64>::from_fn(n, 3, |i, j| (i as f64 * 0.37 + j as f64).cos());
            let mut x = b.clone();
            let its = corr.solve_in_place(&factor, x.as_mut());
            let lu = (&s0 + &e).lu();
            let mut worst = 0.0f64;
            for c in 0..3 {
                let rhs = DVector::from_fn(n, |i, _| b[(i, c)]);
                let exact = lu.solve(&rhs).unwrap();
                let got = DVector::from_fn(n, |i, _| x[(i, c)]);
                worst = worst.max((got - &exact).amax() / exact.amax());
            }
            // iterations: the error falls by ρ per iteration from ρ after x₀ (plus one that
            // shows it)
            let expected = (1e-16f64.ln() / rho.ln()).ceil() as usize + 1;
            println!("ρ = {rho:.0e}: {its} iterations, relative error {worst:.2e}");
            assert!(worst <= 1e-14, "ρ = {rho}: error {worst:.2e}");
            assert!(
                its <= expected + 1,
                "ρ = {rho}: {its} > {expected} + 1 iterations"
            );
        }
    }

    #[test]
    fn a_block_that_is_not_contiguous_or_not_contracting_is_refused() {
        let n = 6;
        let rot = |rho: f64| RotatedAt {
            body: 0,
            first: 0,
            len: n,
            rotation: Matrix3::identity(),
            whole: true,
            correction: Some(Arc::new(DenseSkew(DMatrix::zeros(n, n), rho))),
        };
        let in_order = Partition::new(n, n, |_| true);
        assert!(matches!(
            Correction::of(&[rot(0.1)], &in_order),
            Ok(Some(_))
        ));
        assert!(Correction::of(&[rot(0.3)], &in_order).is_err());
        // coordinate 2 in the border: the block is not contiguous in A
        let split = Partition::new(n, n, |j| j != 2);
        assert!(Correction::of(&[rot(0.1)], &split).is_err());
        let mut plain = rot(0.1);
        plain.correction = None;
        assert!(matches!(Correction::of(&[plain], &split), Ok(None)));
    }
}
