//! Conjugate gradients preconditioned by smoothed-aggregation algebraic multigrid (Vaněk,
//! Mandel & Brezina 1996) for the symmetric positive definite sparse block of the Newton matrix
//! (`c_m M̄ + c_k K̄`, the rotated S₀ of acf, linear and ffrf-full bodies): memory and work per
//! solve O(nnz), where a direct factor of a 3-D mesh grows like n^1.6.
//!
//! Setup: the strength graph on nodes (coordinate triples), aggregation, the tentative
//! prolongator from the six rigid-body modes of the nodes' reference positions (three
//! translations where no positions are given), one damped-Jacobi smoothing of it,
//! P = (I − ω D⁻¹A) P̂ with ω = 4 / (3 ρ(D⁻¹A)), and the Galerkin coarse matrix PᵀAP, until
//! at most [`COARSE_MAX`] unknowns are left; those are solved by dense Cholesky. One V-cycle
//! with Chebyshev–Jacobi smoothing (the same polynomial before and after the coarse
//! correction, so the preconditioner is symmetric) preconditions each CG iteration.

mod aggregate;
mod csr;

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use csr::{Bsr3, Csr};
use faer::sparse::SparseColMat;
use faer::MatMut;
use nalgebra::{DMatrix, Vector3};

/// Largest coarsest level, solved by dense Cholesky \[unknowns\].
const COARSE_MAX: usize = 1500;
/// Levels at most.
const MAX_LEVELS: usize = 12;
/// Strength threshold θ of the finest node graph: tet10 couplings between a vertex and the far
/// mid-edge nodes are weak, and aggregating across them (θ = 0) coarsens 36:1 at 60k DOF and
/// needs 29 CG iterations against 13 (measured on the bench-full blocks, 5k and 60k DOF).
const THETA_FINE: f64 = 0.1;
/// θ of the coarser levels.
const THETA_COARSE: f64 = 0.02;
/// Degree of the Chebyshev smoother (3: 13 iterations at 60k DOF; 2: more iterations for less
/// work each, slower overall).
const CHEBYSHEV_DEGREE: usize = 3;
/// Lower end of the smoother's interval, as a fraction of ρ(D⁻¹A).
const CHEBYSHEV_LOWER: f64 = 1.0 / 30.0;
/// Upper end of the smoother's interval, as a multiple of the estimated ρ(D⁻¹A).
const CHEBYSHEV_UPPER: f64 = 1.1;
/// Power iterations for ρ(D⁻¹A).
const POWER_ITERATIONS: usize = 15;
/// Restarts of CG from the true residual when the recurred one met the tolerance but it did not.
const RESTARTS: usize = 2;
/// CG iterations per solve at most.
pub(crate) const MAX_CG_ITERATIONS: usize = 500;

/// A level's matrix for the products of the solve.
enum Operator {
    /// Compressed rows.
    Rows(Csr),
    /// 3×3 blocks (the finest level of coordinate triples).
    Blocks(Bsr3),
}

impl Operator {
    /// The rows of `a`, as blocks where its unknowns are coordinate triples.
    fn new(a: Csr, triples: bool) -> Operator {
        match triples.then(|| Bsr3::from_csr(&a)).flatten() {
            Some(b) => Operator::Blocks(b),
            None => Operator::Rows(a),
        }
    }

    /// y = A x.
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        match self {
            Operator::Rows(a) => a.mul(x, y),
            Operator::Blocks(a) => a.apply(None, x, y),
        }
    }

    /// y = b − A x.
    fn residual(&self, b: &[f64], x: &[f64], y: &mut [f64]) {
        match self {
            Operator::Rows(a) => a.residual(b, x, y),
            Operator::Blocks(a) => a.apply(Some(b), x, y),
        }
    }
}

/// One level of the hierarchy.
struct Level {
    /// The level's matrix.
    a: Operator,
    /// Rows and stored entries of the level's matrix.
    #[cfg(test)]
    size: (usize, usize),
    /// 1 / diag(A).
    inv_diag: Vec<f64>,
    /// Estimated ρ(D⁻¹A).
    rho: f64,
    /// Prolongator to this level from the next coarser one, and its transpose.
    p: Csr,
    r: Csr,
}

/// An AMG-preconditioned CG solver for one SPD matrix.
pub(crate) struct AmgCg {
    levels: Vec<Level>,
    /// The finest matrix when there is no coarser level (then `levels` is empty; else it is
    /// `levels[0].a`).
    fine: Option<Operator>,
    /// Unknowns and stored entries of the finest matrix.
    fine_size: (usize, usize),
    /// Cholesky factor of the coarsest matrix.
    coarse: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    /// Relative residual at which CG stops.
    tolerance: f64,
    /// Where the iterations are counted (shared with the owner's other solvers).
    counts: Arc<CgCounts>,
}

/// Counters of CG solves.
#[derive(Debug, Default)]
pub(crate) struct CgCounts {
    /// CG iterations (all right-hand sides).
    pub iterations: AtomicU64,
    /// Right-hand sides solved.
    pub solves: AtomicU64,
    /// Solves that stopped at [`MAX_CG_ITERATIONS`] (or a breakdown) above the tolerance.
    pub unconverged: AtomicU64,
}

impl CgCounts {
    /// (iterations, solves, unconverged solves).
    pub(crate) fn get(&self) -> (u64, u64, u64) {
        (
            self.iterations.load(Ordering::Relaxed),
            self.solves.load(Ordering::Relaxed),
            self.unconverged.load(Ordering::Relaxed),
        )
    }
}

/// Size of the hierarchy, for reports.
#[cfg(test)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Complexity {
    /// Unknowns per level, finest first (the last is solved densely).
    pub unknowns: Vec<usize>,
    /// Σ nnz(A_l) / nnz(A_0).
    pub operator: f64,
}

impl AmgCg {
    /// The hierarchy of the symmetric positive definite `a`; `nodes`: the reference position
    /// \[m\] of every coordinate triple (rows 3i..3i+3), for the rigid-body near-null space.
    /// `None` if `a` is not square or its diagonal not positive, or the coarse matrix is not
    /// positive definite.
    pub(crate) fn new(
        a: &SparseColMat<usize, f64>,
        nodes: Option<&[Vector3<f64>]>,
        tolerance: f64,
        counts: Arc<CgCounts>,
    ) -> Option<AmgCg> {
        let mut current = Csr::from_symmetric(a)?;
        let n = current.nrows;
        let fine_size = (n, current.nnz());
        let (mut blocks, mut null, nb) = near_null_space(n, nodes);
        let triples = blocks.windows(2).all(|w| w[1] - w[0] == 3);
        let mut levels: Vec<Level> = Vec::new();
        while current.nrows > COARSE_MAX && levels.len() < MAX_LEVELS {
            let inv_diag = inverse_diagonal(&current)?;
            let rho = spectral_radius(&current, &inv_diag);
            let g = aggregate::strength(
                &current,
                &blocks,
                if levels.is_empty() {
                    THETA_FINE
                } else {
                    THETA_COARSE
                },
            );
            let (agg, count) = aggregate::aggregate(&g);
            let t = aggregate::tentative(&blocks, &agg, count, &null, nb);
            if t.p.ncols >= current.nrows {
                break; // no coarsening
            }
            let p = smooth_prolongator(&current, &inv_diag, rho, &t.p);
            let r = p.transpose();
            let coarse = r.matmul(&current.matmul(&p));
            let finest = levels.is_empty();
            levels.push(Level {
                #[cfg(test)]
                size: (current.nrows, current.nnz()),
                a: Operator::new(std::mem::replace(&mut current, coarse), triples && finest),
                inv_diag,
                rho,
                p,
                r,
            });
            blocks = t.coarse_blocks;
            null = t.coarse_null;
        }
        let m = current.nrows;
        let mut dense = DMatrix::<f64>::zeros(m, m);
        for i in 0..m {
            for k in current.ptr[i]..current.ptr[i + 1] {
                dense[(i, current.idx[k] as usize)] += current.val[k];
            }
        }
        let dense = (&dense + dense.transpose()) * 0.5;
        let coarse = nalgebra::Cholesky::new(dense)?;
        let fine = levels.is_empty().then(|| Operator::new(current, triples));
        Some(AmgCg {
            levels,
            fine,
            fine_size,
            coarse,
            tolerance,
            counts,
        })
    }

    /// Unknowns per level and operator complexity.
    #[cfg(test)]
    pub(crate) fn complexity(&self) -> Complexity {
        let mut unknowns: Vec<usize> = self.levels.iter().map(|l| l.size.0).collect();
        unknowns.push(self.coarse.l_dirty().nrows());
        let nnz0 = self.fine_size.1 as f64;
        let mut total: f64 = self.levels.iter().map(|l| l.size.1 as f64).sum();
        let m = self.coarse.l_dirty().nrows();
        total += (m * m) as f64;
        if self.levels.is_empty() {
            total = nnz0;
        }
        Complexity {
            unknowns,
            operator: total / nnz0,
        }
    }

    /// (CG iterations, solves, unconverged solves) so far, of every solver sharing the counts.
    #[cfg(test)]
    pub(crate) fn counts(&self) -> (u64, u64, u64) {
        self.counts.get()
    }

    /// Solves `A x = b` in place for every column of `b` (CG from x = 0 to the tolerance; also
    /// the border columns A⁻¹B of the bordered solve: solving them to 1e-10 instead gave the same
    /// Newton iterations and motion to 4e-15 m on the 5k bench-full scene, for a longer first
    /// step, ffrf-full 0.65 → 1.02 s).
    pub(crate) fn solve_in_place(&self, mut b: MatMut<'_, f64>) {
        let n = self.fine_size.0;
        let tolerance = self.tolerance;
        assert_eq!(
            b.nrows(),
            n,
            "AMG solve: {} rows for {n} unknowns",
            b.nrows()
        );
        let mut rhs = vec![0.0; n];
        for c in 0..b.ncols() {
            for (i, x) in rhs.iter_mut().enumerate() {
                *x = b[(i, c)];
            }
            let x = self.cg(&rhs, tolerance);
            for (i, v) in x.iter().enumerate() {
                b[(i, c)] = *v;
            }
        }
    }

    /// The finest matrix.
    fn fine(&self) -> &Operator {
        match (&self.fine, self.levels.first()) {
            (Some(a), _) => a,
            (None, Some(l)) => &l.a,
            (None, None) => unreachable!("a hierarchy has a finest matrix"),
        }
    }

    /// Preconditioned CG for one right-hand side.
    fn cg(&self, b: &[f64], tolerance: f64) -> Vec<f64> {
        let n = b.len();
        let mut x = vec![0.0; n];
        let bnorm = norm(b);
        self.counts.solves.fetch_add(1, Ordering::Relaxed);
        if bnorm == 0.0 || !bnorm.is_finite() {
            if !bnorm.is_finite() {
                x.copy_from_slice(b);
            }
            return x;
        }
        let mut r = b.to_vec();
        let mut z = vec![0.0; n];
        self.precondition(&r, &mut z);
        let mut p = z.clone();
        let mut ap = vec![0.0; n];
        let mut rz = dot(&r, &z);
        let target = tolerance * bnorm;
        let mut its = 0;
        let mut converged = false;
        let mut restarts = 0;
        while its < MAX_CG_ITERATIONS {
            self.fine().mul(&p, &mut ap);
            let pap = dot(&p, &ap);
            if pap <= 0.0 || !pap.is_finite() {
                break;
            }
            let alpha = rz / pap;
            axpy(alpha, &p, &mut x);
            axpy(-alpha, &ap, &mut r);
            its += 1;
            if norm(&r) <= target {
                // the recurred residual drifts from b − A x in round-off: confirm, else go on
                // from the true residual, at most [`RESTARTS`] times (below ≈ ε κ(A) the true
                // residual cannot follow)
                self.fine().residual(b, &x, &mut ap);
                if norm(&ap) <= target || restarts == RESTARTS {
                    converged = true;
                    break;
                }
                restarts += 1;
                r.copy_from_slice(&ap);
                self.precondition(&r, &mut z);
                rz = dot(&r, &z);
                p.copy_from_slice(&z);
                continue;
            }
            self.precondition(&r, &mut z);
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            for (pi, zi) in p.iter_mut().zip(&z) {
                *pi = zi + beta * *pi;
            }
        }
        self.counts
            .iterations
            .fetch_add(its as u64, Ordering::Relaxed);
        if !converged {
            self.counts.unconverged.fetch_add(1, Ordering::Relaxed);
        }
        x
    }

    /// z = V-cycle(r) (z = A_c⁻¹ r without coarser levels).
    fn precondition(&self, r: &[f64], z: &mut [f64]) {
        if self.levels.is_empty() {
            z.copy_from_slice(r);
            self.coarse_solve(z);
            return;
        }
        self.vcycle(0, r, z);
    }

    fn coarse_solve(&self, x: &mut [f64]) {
        let mut v = nalgebra::DVector::from_column_slice(x);
        self.coarse.solve_mut(&mut v);
        x.copy_from_slice(v.as_slice());
    }

    /// x = V-cycle approximation of A_l⁻¹ b on level `l`.
    fn vcycle(&self, l: usize, b: &[f64], x: &mut [f64]) {
        let level = &self.levels[l];
        let n = b.len();
        x.fill(0.0);
        let mut res = b.to_vec();
        chebyshev(level, x, &mut res, true);
        // coarse correction
        let m = level.p.ncols;
        let mut bc = vec![0.0; m];
        level.r.mul(&res, &mut bc);
        let mut xc = vec![0.0; m];
        if l + 1 < self.levels.len() {
            self.vcycle(l + 1, &bc, &mut xc);
        } else {
            xc.copy_from_slice(&bc);
            self.coarse_solve(&mut xc);
        }
        let mut corr = vec![0.0; n];
        level.p.mul(&xc, &mut corr);
        axpy(1.0, &corr, x);
        level.a.residual(b, x, &mut res);
        chebyshev(level, x, &mut res, false);
    }
}

/// Chebyshev–Jacobi smoothing of `A x = b` on `level`, `res` = b − A x on entry; on return
/// `res` is the new residual if `keep_residual`.
fn chebyshev(level: &Level, x: &mut [f64], res: &mut [f64], keep_residual: bool) {
    let upper = CHEBYSHEV_UPPER * level.rho;
    let lower = CHEBYSHEV_LOWER * level.rho;
    let theta = 0.5 * (upper + lower);
    let delta = 0.5 * (upper - lower);
    let sigma = theta / delta;
    let mut rho_k = 1.0 / sigma;
    let n = x.len();
    let mut d: Vec<f64> = (0..n).map(|i| level.inv_diag[i] * res[i] / theta).collect();
    let mut ad = vec![0.0; n];
    for k in 0..CHEBYSHEV_DEGREE {
        axpy(1.0, &d, x);
        let last = k + 1 == CHEBYSHEV_DEGREE;
        if last && !keep_residual {
            break;
        }
        level.a.mul(&d, &mut ad);
        axpy(-1.0, &ad, res);
        if last {
            break;
        }
        let rho_new = 1.0 / (2.0 * sigma - rho_k);
        let (c1, c2) = (rho_new * rho_k, 2.0 * rho_new / delta);
        for i in 0..n {
            d[i] = c1 * d[i] + c2 * level.inv_diag[i] * res[i];
        }
        rho_k = rho_new;
    }
}

/// The node blocks and near-null space (row-major, unknowns × modes) of the finest level:
/// translations and rotations about the centroid of `nodes` (scaled by their RMS radius), or
/// the three translations of coordinate triples without positions, or the constant for a
/// system that is not made of triples.
fn near_null_space(n: usize, nodes: Option<&[Vector3<f64>]>) -> (Vec<usize>, Vec<f64>, usize) {
    match nodes {
        Some(x) if x.len() * 3 == n && !x.is_empty() => {
            let c = x.iter().sum::<Vector3<f64>>() / x.len() as f64;
            let rms = (x.iter().map(|p| (p - c).norm_squared()).sum::<f64>() / x.len() as f64)
                .sqrt()
                .max(f64::MIN_POSITIVE);
            let mut null = vec![0.0; n * 6];
            for (i, p) in x.iter().enumerate() {
                let d = (p - c) / rms;
                for k in 0..3 {
                    null[(3 * i + k) * 6 + k] = 1.0;
                }
                // rotations e_k × d
                let rows = [
                    [0.0, d.z, -d.y], // x-row: (e_x×d).x = 0, (e_y×d).x = d.z, (e_z×d).x = −d.y
                    [-d.z, 0.0, d.x],
                    [d.y, -d.x, 0.0],
                ];
                for (k, row) in rows.iter().enumerate() {
                    for (m, v) in row.iter().enumerate() {
                        null[(3 * i + k) * 6 + 3 + m] = *v;
                    }
                }
            }
            ((0..=n / 3).map(|i| 3 * i).collect(), null, 6)
        }
        _ if n.is_multiple_of(3) && n > 0 => {
            let mut null = vec![0.0; n * 3];
            for i in 0..n {
                null[i * 3 + i % 3] = 1.0;
            }
            ((0..=n / 3).map(|i| 3 * i).collect(), null, 3)
        }
        _ => ((0..=n).collect(), vec![1.0; n], 1),
    }
}

/// 1 / diag(A); `None` if a diagonal entry is not positive.
fn inverse_diagonal(a: &Csr) -> Option<Vec<f64>> {
    a.diagonal()
        .into_iter()
        .map(|d| (d > 0.0 && d.is_finite()).then(|| 1.0 / d))
        .collect()
}

/// ρ(D⁻¹A) by power iteration on the symmetric D^{-1/2} A D^{-1/2} (a slight underestimate,
/// covered by [`CHEBYSHEV_UPPER`]).
fn spectral_radius(a: &Csr, inv_diag: &[f64]) -> f64 {
    let n = a.nrows;
    let s: Vec<f64> = inv_diag.iter().map(|d| d.sqrt()).collect();
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i * 7919) % 101) as f64 / 101.0)
        .collect();
    let mut w = vec![0.0; n];
    let mut lambda = 1.0;
    for _ in 0..POWER_ITERATIONS {
        let nv = norm(&v);
        v.iter_mut().for_each(|x| *x /= nv);
        let sv: Vec<f64> = v.iter().zip(&s).map(|(a, b)| a * b).collect();
        a.mul(&sv, &mut w);
        w.iter_mut().zip(&s).for_each(|(x, b)| *x *= b);
        lambda = dot(&v, &w);
        std::mem::swap(&mut v, &mut w);
    }
    lambda
}

/// P = (I − ω D⁻¹ A) P̂, ω = 4 / (3ρ).
fn smooth_prolongator(a: &Csr, inv_diag: &[f64], rho: f64, p_hat: &Csr) -> Csr {
    let omega = 4.0 / (3.0 * rho);
    let mut ap = a.matmul(p_hat);
    for (i, d) in inv_diag.iter().enumerate() {
        let s = -omega * d;
        ap.val[ap.ptr[i]..ap.ptr[i + 1]]
            .iter_mut()
            .for_each(|v| *v *= s);
    }
    // P̂ + (−ω D⁻¹ A P̂), row by row (both sorted)
    let mut ptr = vec![0];
    let (mut idx, mut val) = (Vec::new(), Vec::new());
    for i in 0..ap.nrows {
        let (mut k, ke) = (p_hat.ptr[i], p_hat.ptr[i + 1]);
        let (mut l, le) = (ap.ptr[i], ap.ptr[i + 1]);
        while k < ke || l < le {
            let (jk, jl) = (
                if k < ke { p_hat.idx[k] } else { u32::MAX },
                if l < le { ap.idx[l] } else { u32::MAX },
            );
            if jk == jl {
                idx.push(jk);
                val.push(p_hat.val[k] + ap.val[l]);
                k += 1;
                l += 1;
            } else if jk < jl {
                idx.push(jk);
                val.push(p_hat.val[k]);
                k += 1;
            } else {
                idx.push(jl);
                val.push(ap.val[l]);
                l += 1;
            }
        }
        ptr.push(idx.len());
    }
    Csr {
        nrows: ap.nrows,
        ncols: ap.ncols,
        ptr,
        idx,
        val,
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.iter_mut().zip(x).for_each(|(yi, xi)| *yi += alpha * xi);
}

#[cfg(test)]
mod tests;
