//! Block Krylov–Schur (thick-restart block Lanczos) with locking, in the M̄-inner product, for the
//! largest eigenvalues θ = 1/(λ − σ) of OP = (K̄ − σM̄)⁻¹ M̄.
//!
//! Invariant kept between steps (exact up to round-off):
//! `OP V = V H + Q S`, with `V` (3n × m) the active M̄-orthonormal basis, `H` = Vᵀ M̄ OP V (m × m,
//! symmetric), `Q` (3n × b) the next block and `S` (b × m) its coupling — the last block's `B` after
//! an expansion, a full spike after a restart. Converged Ritz vectors are locked into `X` and every new
//! block is M̄-orthogonalised against `X` and `V` by block classical Gram–Schmidt, twice.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatMut, MatRef, Par};

use super::pencil::Pencil;
use super::rng::SplitMix64;
use super::shift_invert::ShiftInvert;
use super::{EigenError, EigenStats};

/// Iteration parameters.
#[derive(Clone, Copy)]
pub(crate) struct KsParams {
    /// Block size b.
    pub block: usize,
    /// Convergence: ‖OP x − θx‖_M ≤ tol·θ.
    pub tol: f64,
    /// Restart limit.
    pub max_restarts: usize,
    /// Parallelism of the tall block products (3n rows).
    pub par: Par,
    /// Split the rows of the tall block products between two threads (rayon::join, each half
    /// sequential; docs/theory.md §13.15).
    pub split_rows: bool,
}

/// Fixed seed of the start block (determinism).
const SEED: u64 = 0x5EED_F1E7_B0D1_0001;

/// Iteration state.
pub(crate) struct KrylovSchur<'a> {
    op: &'a ShiftInvert<'a>,
    pencil: &'a Pencil<'a>,
    p: KsParams,
    n: usize,
    /// Locked (converged) vectors and their M̄ products.
    x: Mat<f64>,
    mx: Mat<f64>,
    nlocked: usize,
    /// Active basis (capacity window + b) and M̄ V.
    v: Mat<f64>,
    mv: Mat<f64>,
    h: Mat<f64>,
    m: usize,
    window: usize,
    restarts: usize,
    started: bool,
    rng: SplitMix64,
}

impl<'a> KrylovSchur<'a> {
    /// New iteration on `op` for a problem of dimension `n`; `window` = active basis size.
    pub(crate) fn new(
        op: &'a ShiftInvert<'a>,
        pencil: &'a Pencil<'a>,
        p: KsParams,
        n: usize,
        window: usize,
    ) -> Self {
        let b = p.block;
        Self {
            op,
            pencil,
            p,
            n,
            x: Mat::zeros(n, 0),
            mx: Mat::zeros(n, 0),
            nlocked: 0,
            v: Mat::zeros(n, window + b),
            mv: Mat::zeros(n, window + b),
            h: Mat::zeros(window + b, window + b),
            m: 0,
            window,
            restarts: 0,
            started: false,
            rng: SplitMix64::new(SEED),
        }
    }

    /// Active window size needed for `nev` wanted pairs with block size `b` (before capping to n).
    pub(crate) fn window_for(nev: usize, b: usize) -> usize {
        let w = (2 * nev).max(nev + 4 * b);
        w.div_ceil(b) * b
    }

    /// Locks known M̄-orthonormal eigenvectors `x` (with `mx` = M̄x) before the iteration starts,
    /// so that the Krylov space is kept M̄-orthogonal to them (deflation).
    pub(crate) fn lock_known(&mut self, x: MatRef<'_, f64>, mx: MatRef<'_, f64>) {
        self.x = x.to_owned();
        self.mx = mx.to_owned();
        self.nlocked = x.ncols();
    }

    /// The first `k` locked (converged) vectors, θ descending (λ ascending).
    pub(crate) fn locked(&self, k: usize) -> MatRef<'_, f64> {
        self.x.as_ref().subcols(0, k)
    }

    /// Frees the active basis V and M̄V (the Rayleigh–Ritz clean-up needs only the locked
    /// vectors; docs/theory.md §13.16: it was the peak memory of the run). A later [`Self::run`]
    /// starts a new Krylov space M̄-orthogonal to the locked vectors.
    pub(crate) fn release_active(&mut self) {
        self.v = Mat::zeros(0, 0);
        self.mv = Mat::zeros(0, 0);
        self.m = 0;
        self.started = false;
    }

    /// Iterates until `nev` pairs are locked.
    pub(crate) fn run(
        &mut self,
        nev: usize,
        stats: &mut EigenStats,
        progress: &dyn Fn(usize, usize),
    ) -> Result<(), EigenError> {
        let b = self.p.block;
        if !self.started {
            if self.v.nrows() != self.n {
                // released by `release_active`: a new space beside the locked vectors
                self.v = Mat::zeros(self.n, self.window + b);
                self.mv = Mat::zeros(self.n, self.window + b);
                self.h.fill(0.0);
            }
            let w = self.rng.block(self.n, b);
            self.install_start_block(w, stats);
            self.started = true;
        }
        while self.nlocked < nev {
            while self.m + b <= self.window {
                self.expand(stats);
                // stop filling the window as soon as every wanted pair has converged
                // (a Jacobi solve of the small projected matrix: saves 8 of 100 operator columns
                // at 60k DOF, 20 modes, compared with always filling the window)
                if self.m >= nev - self.nlocked {
                    let t = Instant::now();
                    let done = self.leading_converged(nev) + self.nlocked >= nev;
                    stats.orthogonalisation_seconds += t.elapsed().as_secs_f64();
                    if done {
                        break;
                    }
                }
            }
            let t = Instant::now();
            self.restart(nev);
            stats.orthogonalisation_seconds += t.elapsed().as_secs_f64();
            self.restarts += 1;
            stats.restarts = self.restarts;
            progress(self.restarts, self.nlocked);
            if self.nlocked < nev && self.restarts >= self.p.max_restarts {
                return Err(EigenError::NotConverged {
                    converged: self.nlocked,
                    wanted: nev,
                    restarts: self.restarts,
                });
            }
        }
        Ok(())
    }

    fn install_start_block(&mut self, mut w: Mat<f64>, stats: &mut EigenStats) {
        let b = self.p.block;
        let mut c = Mat::zeros(0, b);
        let (mw, _) = self.orthonormalise(&mut w, 0, &mut c, stats);
        self.v.as_mut().subcols_mut(0, b).copy_from(&w);
        self.mv.as_mut().subcols_mut(0, b).copy_from(&mw);
        self.m = 0;
    }

    /// One block step: W = OP Q, orthonormalise, append.
    fn expand(&mut self, stats: &mut EigenStats) {
        let (b, m) = (self.p.block, self.m);
        let cur = m + b;
        let t = Instant::now();
        let mut w = self.mv.as_ref().subcols(m, b).to_owned();
        self.op.solve_in_place(w.as_mut());
        stats.solve_seconds += t.elapsed().as_secs_f64();
        stats.operator_columns += b;
        let mut c = Mat::zeros(cur, b);
        let (mw, bb) = self.orthonormalise(&mut w, cur, &mut c, stats);
        let t = Instant::now();
        self.h.as_mut().submatrix_mut(0, m, cur, b).copy_from(&c);
        self.h.as_mut().submatrix_mut(cur, m, b, b).copy_from(&bb);
        self.v.as_mut().subcols_mut(cur, b).copy_from(&w);
        self.mv.as_mut().subcols_mut(cur, b).copy_from(&mw);
        self.m = cur;
        stats.orthogonalisation_seconds += t.elapsed().as_secs_f64();
    }

    /// M̄-orthogonalises the block `w` against X and V[:, ..cur] (coefficients on V added to `c`),
    /// then M̄-orthonormalises it in place: w_in = X(..) + V c + w_out B. Returns (M̄ w_out, B).
    fn orthonormalise(
        &mut self,
        w: &mut Mat<f64>,
        cur: usize,
        c: &mut Mat<f64>,
        stats: &mut EigenStats,
    ) -> (Mat<f64>, Mat<f64>) {
        let b = w.ncols();
        let mut mw = Mat::zeros(self.n, b);
        let t = Instant::now();
        // squared M̄-norms of the projections on X and V (both passes), for the norm before
        let mut projected = vec![0.0f64; b];
        for _ in 0..2 {
            self.project_out(w.as_mut(), cur, Some(c.as_mut()), Some(&mut projected));
        }
        stats.orthogonalisation_seconds += t.elapsed().as_secs_f64();
        let t = Instant::now();
        self.pencil.apply_mass(w.as_ref(), mw.as_mut());
        stats.mass_seconds += t.elapsed().as_secs_f64();
        let t = Instant::now();
        // ‖w_in‖_M from w_in = X a + V c + w with X, V M̄-orthonormal and w M̄-orthogonal to
        // both (Pythagoras, docs/theory.md §13.23): no M̄ product of w_in
        let before: Vec<f64> = (0..b)
            .map(|j| {
                let r = m_norm(w.as_ref(), mw.as_ref(), j);
                (projected[j] + r * r).sqrt()
            })
            .collect();
        let mut bb = Mat::zeros(b, b);
        for j in 0..b {
            for _ in 0..2 {
                intra_block_project(w.as_mut(), mw.as_mut(), j, Some(bb.as_mut()));
            }
            let nrm = m_norm(w.as_ref(), mw.as_ref(), j);
            if nrm > 1e-12 * before[j] && nrm > 0.0 {
                scale_col(w.as_mut(), mw.as_mut(), j, 1.0 / nrm);
                bb[(j, j)] = nrm;
            } else {
                // the Krylov space is (numerically) exhausted in this direction: continue with a
                // fresh deterministic random direction orthogonal to everything so far
                self.replace_with_random(w, &mut mw, j, cur);
                bb[(j, j)] = 0.0;
            }
        }
        stats.orthogonalisation_seconds += t.elapsed().as_secs_f64();
        (mw, bb)
    }

    fn replace_with_random(&mut self, w: &mut Mat<f64>, mw: &mut Mat<f64>, j: usize, cur: usize) {
        for _attempt in 0..8 {
            let mut r = self.rng.block(self.n, 1);
            for _ in 0..2 {
                self.project_out(r.as_mut(), cur, None, None);
            }
            w.as_mut().col_mut(j).copy_from(r.col(0));
            let mut mr = Mat::zeros(self.n, 1);
            self.pencil.apply_mass(r.as_ref(), mr.as_mut());
            mw.as_mut().col_mut(j).copy_from(mr.col(0));
            let before = m_norm(w.as_ref(), mw.as_ref(), j);
            for _ in 0..2 {
                intra_block_project(w.as_mut(), mw.as_mut(), j, None);
            }
            let nrm = m_norm(w.as_ref(), mw.as_ref(), j);
            if nrm > 1e-8 * before {
                scale_col(w.as_mut(), mw.as_mut(), j, 1.0 / nrm);
                return;
            }
        }
        // the whole space is spanned (cannot happen when window + locked < n)
        w.as_mut().col_mut(j).fill(0.0);
        mw.as_mut().col_mut(j).fill(0.0);
    }

    /// w ← w − X (MXᵀ w) − V (MVᵀ w) over the active columns V[:, ..cur]; adds V coefficients to
    /// c, and the squared coefficients of each column on X and V to `squares`.
    fn project_out(
        &self,
        mut w: MatMut<'_, f64>,
        cur: usize,
        c: Option<MatMut<'_, f64>>,
        mut squares: Option<&mut [f64]>,
    ) {
        let par = self.tall();
        let mut add_squares = |coef: &Mat<f64>| {
            if let Some(sq) = squares.as_deref_mut() {
                for (j, s) in sq.iter_mut().enumerate() {
                    *s += coef.col(j).squared_norm_l2();
                }
            }
        };
        if self.nlocked > 0 {
            let x = self.x.as_ref().subcols(0, self.nlocked);
            let mx = self.mx.as_ref().subcols(0, self.nlocked);
            let cx = transpose_times(mx, w.rb(), par);
            times_add(w.rb_mut(), x, cx.as_ref(), -1.0, par);
            add_squares(&cx);
        }
        if cur > 0 {
            let v = self.v.as_ref().subcols(0, cur);
            let mv = self.mv.as_ref().subcols(0, cur);
            let cv = transpose_times(mv, w.rb(), par);
            times_add(w.rb_mut(), v, cv.as_ref(), -1.0, par);
            add_squares(&cv);
            if let Some(mut c) = c {
                c += &cv;
            }
        }
    }

    /// How the tall products run: faer's parallelism, or the two-way row split.
    fn tall(&self) -> Tall {
        Tall {
            par: self.p.par,
            split: self.p.split_rows,
        }
    }

    /// Ritz pairs of the active basis, θ descending: (θ, Y, S Y) with S the coupling of the next
    /// block, so that column j of S Y is the residual of pair j.
    fn ritz(&self) -> (Vec<f64>, Mat<f64>, Mat<f64>) {
        let (b, m) = (self.p.block, self.m);
        let hs = Mat::from_fn(m, m, |i, j| 0.5 * (self.h[(i, j)] + self.h[(j, i)]));
        let (s, u) = super::jacobi::symmetric_eigen(&hs);
        let theta: Vec<f64> = (0..m).map(|i| s[m - 1 - i]).collect();
        let y = Mat::from_fn(m, m, |i, j| u[(i, m - 1 - j)]);
        let spike = self.h.as_ref().submatrix(m, 0, b, m).to_owned();
        let sy = &spike * &y; // b × m
        (theta, y, sy)
    }

    /// Number of leading Ritz pairs of the active basis that are converged (at most nev − locked).
    fn leading_converged(&self, nev: usize) -> usize {
        let (theta, _, sy) = self.ritz();
        self.count_converged(&theta, &sy, nev)
    }

    fn count_converged(&self, theta: &[f64], sy: &Mat<f64>, nev: usize) -> usize {
        let m = theta.len();
        let mut k = 0;
        while k < m && self.nlocked + k < nev && sy.col(k).norm_l2() <= self.p.tol * theta[k].abs()
        {
            k += 1;
        }
        k
    }

    /// Rayleigh–Ritz on the active basis, locking of converged leading pairs, thick restart.
    fn restart(&mut self, nev: usize) {
        let (b, m) = (self.p.block, self.m);
        let (theta, y, sy) = self.ritz();
        let k = self.count_converged(&theta, &sy, nev);
        let rem = nev - self.nlocked - k;
        let keep = (rem + (self.window.saturating_sub(rem)) / 2)
            .max(rem + 1)
            .min(self.window - b)
            .min(m - k);
        let ysel = y.as_ref().subcols(0, k + keep);
        let split = self.p.split_rows;
        let (n, nl) = (self.n, self.nlocked);
        // V Y and M̄V Y formed in place, a block of rows at a time (no n × (k + keep)
        // temporary, docs/theory.md §13.16): the first k columns are locked, the next keep are
        // the new basis, followed by the last block
        for (basis, locked) in [(&mut self.v, &mut self.x), (&mut self.mv, &mut self.mx)] {
            locked.resize_with(n, nl + k, |_, _| 0.0);
            let new_locked = locked.as_mut().subcols_mut(nl, k);
            let basis = basis.as_mut().subcols_mut(0, m + b);
            if split && n >= SPLIT_MIN_ROWS {
                let h = n / 2;
                let (b0, b1) = basis.split_at_row_mut(h);
                let (l0, l1) = new_locked.split_at_row_mut(h);
                rayon::join(
                    || restart_rows(b0, l0, ysel, k, keep),
                    || restart_rows(b1, l1, ysel, k, keep),
                );
            } else {
                restart_rows(basis, new_locked, ysel, k, keep);
            }
        }
        self.nlocked += k;
        self.h.fill(0.0);
        for i in 0..keep {
            self.h[(i, i)] = theta[k + i];
        }
        self.h
            .as_mut()
            .submatrix_mut(keep, 0, b, keep)
            .copy_from(sy.as_ref().subcols(k, keep));
        self.m = keep;
    }
}

fn m_norm(w: MatRef<'_, f64>, mw: MatRef<'_, f64>, j: usize) -> f64 {
    let d = w.col(j).transpose() * mw.col(j);
    d.max(0.0).sqrt()
}

fn scale_col(mut w: MatMut<'_, f64>, mut mw: MatMut<'_, f64>, j: usize, s: f64) {
    for x in w.rb_mut().col_mut(j).iter_mut() {
        *x *= s;
    }
    for x in mw.rb_mut().col_mut(j).iter_mut() {
        *x *= s;
    }
}

/// Column j of the block against the already orthonormal columns 0..j (M̄-inner product, MGS).
fn intra_block_project(
    mut w: MatMut<'_, f64>,
    mut mw: MatMut<'_, f64>,
    j: usize,
    mut bb: Option<MatMut<'_, f64>>,
) {
    for i in 0..j {
        let r = mw.rb().col(i).transpose() * w.rb().col(j);
        if let Some(bb) = bb.as_mut() {
            bb[(i, j)] += r;
        }
        let (wi, mut wj) = w.rb_mut().two_cols_mut(i, j);
        wj += faer::Scale(-r) * wi.rb();
        let (mwi, mut mwj) = mw.rb_mut().two_cols_mut(i, j);
        mwj += faer::Scale(-r) * mwi.rb();
    }
}

/// How a tall product runs: with faer's parallelism `par`, or (`split`) as two sequential
/// halves of the rows on two threads.
#[derive(Clone, Copy)]
pub(crate) struct Tall {
    pub par: Par,
    pub split: bool,
}

/// Rows of the basis restarted at a time by [`restart_rows`].
const RESTART_ROWS: usize = 1024;

/// The restart of the rows of `basis` (columns `0..m` the active basis, `m..m + b` the last
/// block, m = `y.nrows()`), in place, [`RESTART_ROWS`] rows at a time: `locked` ← (basis Y)
/// columns `0..k`, basis columns `0..keep` ← (basis Y) columns `k..k + keep`, and the last block
/// moved to columns `keep..keep + b`.
fn restart_rows(
    mut basis: MatMut<'_, f64>,
    mut locked: MatMut<'_, f64>,
    y: MatRef<'_, f64>,
    k: usize,
    keep: usize,
) {
    let (rows, m) = (basis.nrows(), y.nrows());
    let b = basis.ncols() - m;
    let mut t = Mat::<f64>::zeros(RESTART_ROWS.min(rows), k + keep);
    let mut q = Mat::<f64>::zeros(RESTART_ROWS.min(rows), b);
    let mut r0 = 0;
    while r0 < rows {
        let r = RESTART_ROWS.min(rows - r0);
        let mut block = basis.rb_mut().subrows_mut(r0, r);
        let mut tr = t.as_mut().subrows_mut(0, r);
        matmul(
            tr.rb_mut(),
            Accum::Replace,
            block.rb().subcols(0, m),
            y,
            1.0,
            Par::Seq,
        );
        let mut qr = q.as_mut().subrows_mut(0, r);
        qr.copy_from(block.rb().subcols(m, b));
        locked
            .rb_mut()
            .subrows_mut(r0, r)
            .copy_from(tr.rb().subcols(0, k));
        block
            .rb_mut()
            .subcols_mut(0, keep)
            .copy_from(tr.rb().subcols(k, keep));
        block.rb_mut().subcols_mut(keep, b).copy_from(qr.rb());
        r0 += r;
    }
}

/// Fewest rows for which a tall product is split between two threads.
const SPLIT_MIN_ROWS: usize = 4096;

/// aᵀ w for tall a (n×p) and w (n×k): p×k; split: the two halves' products summed.
pub(crate) fn transpose_times(a: MatRef<'_, f64>, w: MatRef<'_, f64>, how: Tall) -> Mat<f64> {
    let mut c = Mat::zeros(a.ncols(), w.ncols());
    let n = a.nrows();
    if how.split && n >= SPLIT_MIN_ROWS {
        let h = n / 2;
        let (a0, a1) = a.split_at_row(h);
        let (w0, w1) = w.split_at_row(h);
        let mut c1 = Mat::zeros(a.ncols(), w.ncols());
        rayon::join(
            || {
                matmul(
                    c.as_mut(),
                    Accum::Replace,
                    a0.transpose(),
                    w0,
                    1.0,
                    Par::Seq,
                )
            },
            || {
                matmul(
                    c1.as_mut(),
                    Accum::Replace,
                    a1.transpose(),
                    w1,
                    1.0,
                    Par::Seq,
                )
            },
        );
        c += &c1;
        return c;
    }
    matmul(c.as_mut(), Accum::Replace, a.transpose(), w, 1.0, how.par);
    c
}

/// y ← y + alpha · a c for tall a (n×p), c (p×k), y (n×k); split: each half of the rows on
/// its own thread.
pub(crate) fn times_add(
    y: MatMut<'_, f64>,
    a: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
    alpha: f64,
    how: Tall,
) {
    let n = a.nrows();
    if how.split && n >= SPLIT_MIN_ROWS {
        let h = n / 2;
        let (y0, y1) = y.split_at_row_mut(h);
        let (a0, a1) = a.split_at_row(h);
        rayon::join(
            || matmul(y0, Accum::Add, a0, c, alpha, Par::Seq),
            || matmul(y1, Accum::Add, a1, c, alpha, Par::Seq),
        );
        return;
    }
    matmul(y, Accum::Add, a, c, alpha, how.par);
}
