//! The iteration matrix of a system of small (dense) bodies solved by eliminating each body's
//! block first: a Schur complement over the joint rows along the body graph
//! (docs/theory.md §16.11).
//!
//! Ordered by bodies, the saddle-point matrix `[S J̃ᵀ; J̃ 0]` is
//!
//! ```text
//! [B  C] [x_B]   [r_B]     B = diag(B_b),  B_b = [S_b  J̃_bᵀ; J̃_b + R_b  0]: body b's coordinates
//! [D  0] [x_J] = [r_J]     and its internal rows (R_b: their rate term, docs/theory.md §16.7), regular;
//!                          D, C = the joint rows J̃_J and their transposes, each joint touching
//!                          the blocks of its (at most two) bodies.
//! ```
//!
//! Σ = −D B⁻¹ C = −Σ_b D_b B_b⁻¹ C_b is joints × joints, with an entry only between joints that
//! share a body (a chain: block tridiagonal). Solve: y = B⁻¹ r_B body by body,
//! x_J = Σ⁻¹ (r_J − D y), x_B = y − (B⁻¹ C) x_J. Each B_b is factorised densely with its
//! inverse (tens of unknowns), B_b⁻¹ C_b is kept, and Σ is factorised densely (with its
//! inverse) up to [`SIGMA_DENSE_MAX`] joint rows; above, as a band matrix when its band in the
//! joint order is narrow ([`SIGMA_BAND_MAX`]: a chain, docs/theory.md §16.14), by sparse LU
//! otherwise. A factorisation costs
//! O(Σ n_b³ + joints) instead of the O(n³) of the dense LU, a solve O(Σ n_b²) with dense,
//! vectorised products instead of the sparse triangular solves of the block-sparse LU.
//! Applies when S is block diagonal over the bodies (no load couples two bodies' coordinates)
//! and every extra entry sits in a body's own rows; otherwise [`SparseCache::factor_body_blocks`]
//! returns `None` and the integrator keeps the other paths.

#[cfg(test)]
mod tests;

use std::ops::Range;
use std::sync::Mutex;

use faer::sparse::{SparseColMat, Triplet};
use faer::MatMut;
use nalgebra::{DMatrix, DVector};

use crate::kernels::gemv_columns;

use super::super::dense_lu::DenseLu;
use super::super::sparse_factor::{SparseFactor, SymbolicCache};
use super::banded::BandedLu;
use super::plan::SparseCache;
use super::Factor;
use crate::formulation::capability;
use crate::system::{ConstraintSet, MarkerRef, System};

/// Joint rows up to which Σ is factorised densely with its inverse (one Σ⁻¹ product per solve);
/// above, by sparse LU over its joint-graph pattern. The slider-crank has 20 joint rows, the
/// chain 5 per link.
pub const SIGMA_DENSE_MAX: usize = 60;

/// Above [`SIGMA_DENSE_MAX`], Σ is factorised as a band matrix (banded LU with partial
/// pivoting, docs/theory.md §16.14) when its band in the joint order, 2 kl + ku + 1 entries per
/// row, is at most this wide (a chain of links with 5-row hinges: 28); by sparse LU otherwise.
pub const SIGMA_BAND_MAX: usize = 48;

/// One body's block B_b and its coupling to the joint rows.
struct Block {
    /// Global coordinates of the body.
    coords: Range<usize>,
    /// Its internal constraint rows (indices into the constraint vector).
    rows: Range<usize>,
    /// LU (with inverse) of B_b, (n_b + r_b)².
    lu: DenseLu,
    /// Joint rows (0-based among the joint rows) that touch the body.
    links: Vec<usize>,
    /// D_b: those rows of J̃ on the body's coordinates, links × n_b (column-major), its rows
    /// padded with zeros to a multiple of 4 ([`padded`]) so that each product with it runs in
    /// whole vector registers.
    d: DMatrix<f64>,
    /// B_b⁻¹ C_b, (n_b + r_b) × links, its rows padded with zeros like `d`.
    w: DMatrix<f64>,
}

/// `k` rounded up to a multiple of 4 (the rows of one AVX register of f64).
fn padded(k: usize) -> usize {
    k.div_ceil(4) * 4
}

/// How Σ is solved.
enum Sigma {
    Dense(DenseLu),
    Banded(BandedLu),
    Sparse(SparseFactor),
}

/// The factorised iteration matrix by body blocks and the joint-row Schur complement.
pub(crate) struct BodyBlocks {
    blocks: Vec<Block>,
    sigma: Sigma,
    /// Coordinates n, body-internal rows, and all unknowns.
    n: usize,
    n_body: usize,
    dim: usize,
    /// The solve's work space (r_J, each block's padded y_b, a padded scratch), kept so that a
    /// Newton solve allocates nothing (a mutex, not a cell, so that a simulation stays `Sync`
    /// for the Python layer, which steps it with the GIL released).
    work: Mutex<Vec<f64>>,
}

impl BodyBlocks {
    /// Solves in place; false if the solution is not finite (a singular block or Σ).
    pub(super) fn solve_mut(&self, x: &mut DVector<f64>) -> bool {
        debug_assert_eq!(x.len(), self.dim);
        let (n, nb) = (self.n, self.n_body);
        let nj = self.dim - n - nb;
        let x = x.as_mut_slice();
        // one buffer: r_J, then each block's padded y_b, then a padded scratch of the largest
        // coupling (`work_len`)
        let mut buf = self
            .work
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let sizes = buf.len() - nj - self.scratch_len();
        let (rj, rest) = buf.split_at_mut(nj);
        let (ys, scratch) = rest.split_at_mut(sizes);
        rj.copy_from_slice(&x[n + nb..]);
        let mut at = 0;
        for b in &self.blocks {
            let (nbc, m, k) = (b.coords.len(), b.coords.len() + b.rows.len(), b.links.len());
            let y = &mut ys[at..at + padded(m)];
            y[..nbc].copy_from_slice(&x[b.coords.clone()]);
            y[nbc..m].copy_from_slice(&x[n + b.rows.start..n + b.rows.end]);
            if !b.lu.solve_mut(&mut y[..m]) {
                return false;
            }
            // r_J −= D_b y_b (coordinate part)
            let t = &mut scratch[..padded(k)];
            t.fill(0.0);
            gemv_columns(b.d.as_slice(), &y[..nbc], t);
            for (&l, ti) in b.links.iter().zip(t.iter()) {
                rj[l] -= ti;
            }
            at += padded(m);
        }
        let solved = match &self.sigma {
            Sigma::Dense(lu) => lu.solve_mut(rj),
            Sigma::Banded(lu) => lu.solve_mut(rj),
            Sigma::Sparse(f) => {
                f.solve_in_place(MatMut::from_column_major_slice_mut(rj, nj, 1));
                true
            }
        };
        if !solved {
            return false;
        }
        let mut at = 0;
        for b in &self.blocks {
            // x_b = y_b − (B_b⁻¹ C_b) x_J
            let (nbc, m, k) = (b.coords.len(), b.coords.len() + b.rows.len(), b.links.len());
            let y = &mut ys[at..at + padded(m)];
            let t = &mut scratch[..k];
            for (ti, &l) in t.iter_mut().zip(&b.links) {
                *ti = -rj[l];
            }
            gemv_columns(b.w.as_slice(), t, y);
            x[b.coords.clone()].copy_from_slice(&y[..nbc]);
            x[n + b.rows.start..n + b.rows.end].copy_from_slice(&y[nbc..m]);
            at += padded(m);
        }
        x[n + nb..].copy_from_slice(rj);
        all_finite(x)
    }

    /// Length of the solve's scratch: the largest coupling, padded.
    fn scratch_len(&self) -> usize {
        padded(self.blocks.iter().map(|b| b.links.len()).max().unwrap_or(0))
    }

    /// Length of the solve's work space: r_J, every block's padded y_b and the scratch.
    fn work_len(&self) -> usize {
        let nj = self.dim - self.n - self.n_body;
        let sizes: usize = self
            .blocks
            .iter()
            .map(|b| padded(b.coords.len() + b.rows.len()))
            .sum();
        nj + sizes + self.scratch_len()
    }
}

/// True if every entry of `x` is finite: Σ 0·xᵢ over four independent lanes (vectorised, no
/// branch per entry) is 0 exactly when no xᵢ is infinite or NaN (0·∞ and 0·NaN are NaN).
fn all_finite(x: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = x.chunks_exact(4);
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += 0.0 * v;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|v| 0.0 * v).sum();
    acc[0] + acc[1] + acc[2] + acc[3] + tail == 0.0
}

/// The bodies each joint row touches: for joint rows `0..`, the bodies of the joint's markers.
fn joint_row_bodies(system: &System) -> Vec<[Option<usize>; 2]> {
    let body = |m: &MarkerRef| match m {
        MarkerRef::Body { body, .. } => Some(*body),
        MarkerRef::Ground(_) => None,
    };
    let mut out = Vec::new();
    for j in system.joints() {
        let pair = [body(&j.markers[0]), body(&j.markers[1])];
        out.extend(std::iter::repeat_n(pair, j.constraint.rows()));
    }
    out
}

impl SparseCache {
    /// Factorises `[c_m M + c_d C + c_k K, J̃ᵀ; J̃, 0]` of a system of dense bodies at (t, q, q̇)
    /// by body blocks and the joint-row Schur complement (module doc); `extra` as in
    /// [`SparseCache::factor_block_sparse`]. `None` if the matrix does not have that structure
    /// (a load coupling two bodies, an extra entry outside a body's rows) or a block or Σ is
    /// singular.
    #[allow(clippy::too_many_arguments)] // the Newton state of one factorisation, passed as is
    pub(crate) fn factor_body_blocks(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
        extra: &[(usize, usize, f64)],
    ) -> Option<Factor> {
        let n = system.n_coordinates();
        let nc = c.residual.len();
        let n_body = system.n_body_constraints();
        let mut blocks = self.body_blocks(system, t, q, v, c, coeffs, extra, n, n_body)?;
        let nj = nc - n_body;
        let bodies_of = joint_row_bodies(system);
        if bodies_of.len() != nj {
            return None;
        }
        for (i, b) in blocks.iter_mut().enumerate() {
            b.links = (0..nj)
                .filter(|&l| bodies_of[l].contains(&Some(i)))
                .collect();
            couple(b, c, n_body)?;
        }
        let sigma = schur(&blocks, nj, &mut self.sigma_symbolic)?;
        let mut f = BodyBlocks {
            blocks,
            sigma,
            n,
            n_body,
            dim: n + nc,
            work: Mutex::new(Vec::new()),
        };
        f.work = Mutex::new(vec![0.0; f.work_len()]);
        Some(Factor::BodyBlocks(Box::new(f)))
    }

    /// The factorised block B_b of every body (empty couplings), or `None` if S couples two
    /// bodies or an extra entry lies outside a body's own rows and coordinates.
    #[allow(clippy::too_many_arguments)]
    fn body_blocks(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
        extra: &[(usize, usize, f64)],
        n: usize,
        n_body: usize,
    ) -> Option<Vec<Block>> {
        let mut mats = Vec::with_capacity(system.bodies().len());
        let mut ranges = Vec::with_capacity(system.bodies().len());
        let mut row = 0;
        for (i, b) in system.bodies().iter().enumerate() {
            let o = system.offset(i);
            let (nbc, r) = (b.n_coordinates(), b.n_constraints());
            ranges.push((o..o + nbc, row..row + r));
            let mut m = DMatrix::zeros(nbc + r, nbc + r);
            // the internal rows J̃_b and their transposes
            for k in 0..r {
                for col in 0..nbc {
                    let x = c.jacobian[(row + k, o + col)];
                    m[(nbc + k, col)] = x;
                    m[(col, nbc + k)] = x;
                }
            }
            mats.push(m);
            row += r;
        }
        if row != n_body {
            return None;
        }
        // each dense body's c_m M + c_d C + c_k K straight into its block, then the loads (and
        // any sparse body) as triplets: the same sums in the same order as all by triplets
        self.triplets.clear();
        for (i, (b, m)) in system.bodies().iter().zip(mats.iter_mut()).enumerate() {
            let r = system.range(i);
            let (qb, vb) = (&q[r.clone()], &v[r.clone()]);
            if !capability::add_dense_iteration_matrix(b.as_ref(), qb, vb, coeffs, m) {
                capability::iteration_triplets(
                    b.as_ref(),
                    qb,
                    vb,
                    coeffs,
                    r.start,
                    &mut self.triplets,
                );
            }
        }
        system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut self.triplets);
        let owner = |j: usize| ranges.iter().position(|(cr, _)| cr.contains(&j));
        let tr = &self.triplets;
        for e in 0..tr.len() {
            let (r, col) = (tr.rows[e], tr.cols[e]);
            let b = owner(r)?;
            if !ranges[b].0.contains(&col) {
                return None; // a load couples two bodies
            }
            let o = ranges[b].0.start;
            mats[b][(r - o, col - o)] += tr.vals[e];
        }
        for &(r, col, val) in extra {
            // the rate term of a body's internal rows: row n + k of body b, its own columns
            let k = r.checked_sub(n)?;
            let b = ranges.iter().position(|(_, rr)| rr.contains(&k))?;
            let (cr, rr) = &ranges[b];
            if !cr.contains(&col) {
                return None;
            }
            mats[b][(cr.len() + k - rr.start, col - cr.start)] += val;
        }
        mats.into_iter()
            .zip(ranges)
            .map(|(m, (coords, rows))| {
                let lu = DenseLu::new(&m).with_inverse();
                lu.non_finite_column().is_none().then_some(Block {
                    coords,
                    rows,
                    lu,
                    links: Vec::new(),
                    d: DMatrix::zeros(0, 0),
                    w: DMatrix::zeros(0, 0),
                })
            })
            .collect()
    }
}

/// D_b and B_b⁻¹ C_b of block `b` for its `links` (joint rows of J̃ start at `n_body`).
fn couple(b: &mut Block, c: &ConstraintSet, n_body: usize) -> Option<()> {
    let (nbc, m, k) = (b.coords.len(), b.coords.len() + b.rows.len(), b.links.len());
    b.d = DMatrix::zeros(padded(k), nbc);
    b.w = DMatrix::zeros(padded(m), k);
    let mut col = vec![0.0; padded(m)];
    let rows = padded(m);
    for (i, &l) in b.links.iter().enumerate() {
        col.fill(0.0);
        for (j, cj) in col.iter_mut().take(nbc).enumerate() {
            let x = c.jacobian[(n_body + l, b.coords.start + j)];
            b.d[(i, j)] = x;
            *cj = x;
        }
        let w = &mut b.w.as_mut_slice()[i * rows..(i + 1) * rows];
        match b.lu.inverse() {
            // B_b⁻¹ C_b's column straight into W_b (its padding rows stay zero)
            Some(inv) => gemv_columns(inv, &col[..m], w),
            None => {
                if !b.lu.solve_mut(&mut col[..m]) {
                    return None;
                }
                w.copy_from_slice(&col);
            }
        }
    }
    Some(())
}

/// Σ = −Σ_b D_b (B_b⁻¹ C_b)[coordinates] as a dense `nj` × `nj` matrix: each column of a
/// body's product one register-blocked product with the padded D_b, added into Σ's columns.
fn dense_schur(blocks: &[Block], nj: usize) -> DMatrix<f64> {
    let mut s = DMatrix::zeros(nj, nj);
    let kmax = blocks.iter().map(|b| b.links.len()).max().unwrap_or(0);
    let mut t = vec![0.0; padded(kmax)];
    for b in blocks {
        let (nbc, k) = (b.coords.len(), b.links.len());
        let rows = b.w.nrows();
        let t = &mut t[..padded(k)];
        for (c, &ls) in b.links.iter().enumerate() {
            t.fill(0.0);
            let w = &b.w.as_slice()[c * rows..c * rows + nbc];
            gemv_columns(b.d.as_slice(), w, t);
            for (&lp, x) in b.links.iter().zip(t.iter()) {
                s[(lp, ls)] -= x;
            }
        }
    }
    s
}

/// Σ = −Σ_b D_b (B_b⁻¹ C_b)[coordinates] over the `nj` joint rows, factorised.
fn schur(blocks: &[Block], nj: usize, symbolic: &mut SymbolicCache) -> Option<Sigma> {
    if nj <= SIGMA_DENSE_MAX {
        let lu = DenseLu::new(&dense_schur(blocks, nj)).with_inverse();
        return lu.non_finite_column().is_none().then_some(Sigma::Dense(lu));
    }
    let mut entries: Vec<(usize, usize, f64)> = Vec::new();
    for b in blocks {
        let (nbc, k) = (b.coords.len(), b.links.len());
        let dw = b.d.rows(0, k) * b.w.rows(0, nbc);
        for (s, &ls) in b.links.iter().enumerate() {
            for (p, &lp) in b.links.iter().enumerate() {
                entries.push((lp, ls, -dw[(p, s)]));
            }
        }
    }
    let (kl, ku) = BandedLu::bandwidths(&entries);
    if 2 * kl + ku < SIGMA_BAND_MAX {
        return BandedLu::factor(nj, kl, ku, &entries).map(Sigma::Banded);
    }
    let trip: Vec<Triplet<usize, usize, f64>> = entries
        .into_iter()
        .map(|(r, col, x)| Triplet::new(r, col, x))
        .collect();
    let mat = SparseColMat::<usize, f64>::try_new_from_triplets(nj, nj, &trip).ok()?;
    symbolic.factor_lu(&mat).map(Sigma::Sparse)
}

#[cfg(test)]
mod finite_tests {
    use super::all_finite;

    #[test]
    fn a_non_finite_entry_anywhere_is_found() {
        let mut x: Vec<f64> = (0..11).map(|i| i as f64 * 1e300).collect();
        assert!(all_finite(&x));
        assert!(all_finite(&[]));
        for k in 0..x.len() {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let keep = x[k];
                x[k] = bad;
                assert!(!all_finite(&x), "entry {k} = {bad}");
                x[k] = keep;
            }
        }
    }
}
