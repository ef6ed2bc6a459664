//! Left-looking supernodal numeric Cholesky on faer's symbolic structure, with independent
//! subtrees of the elimination tree factorised at the same time (docs/theory.md §13.16).
//!
//! Supernode `s` is assembled from the columns of `A` (lower triangle, already in the
//! elimination order), updated by every earlier supernode `d` whose row pattern meets the
//! columns of `s` (`L_s ← L_s − L_d,rows L_d,colsᵀ`, one dense product scattered through the
//! row map of `s`), then its diagonal block is factorised and the rows below it solved — the
//! same steps as faer's own supernodal factorisation. A supernode reads only its descendants,
//! so two disjoint subtrees can be factorised at the same time (they read and write only their
//! own values); their common ancestors run after them.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::sparse::SparseColMatRef;
use faer::{Accum, MatMut, MatRef, Par};

use super::shift_invert::FactorError;

const NONE: usize = usize::MAX;

thread_local! {
    /// Row map of the supernode being factorised on this thread (global row → local row, else
    /// [`NONE`]); kept between calls so that a small forest does not fill a new n-vector.
    static LOCAL_ROWS: std::cell::RefCell<Vec<usize>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The earlier supernodes that update each supernode (`d` is listed under `s` when the row
/// pattern of `d` holds a column of `s`), ascending.
pub(crate) fn descendants(sym: &SymbolicSupernodalCholesky<usize>) -> Vec<Vec<usize>> {
    let ns = sym.n_supernodes();
    let begin = sym.supernode_begin();
    let end = sym.supernode_end();
    let n = if ns == 0 { 0 } else { end[ns - 1] };
    let mut sn_of_col = vec![0usize; n];
    for s in 0..ns {
        sn_of_col[begin[s]..end[s]].fill(s);
    }
    let mut out = vec![Vec::new(); ns];
    for d in 0..ns {
        let mut last = NONE;
        for &r in pattern(sym, d) {
            let s = sn_of_col[r];
            if s != last {
                out[s].push(d);
                last = s;
            }
        }
    }
    out
}

/// Row pattern of supernode `s` below its diagonal block (ascending).
fn pattern(sym: &SymbolicSupernodalCholesky<usize>, s: usize) -> &[usize] {
    let p = sym.col_ptr_for_row_idx();
    &sym.row_idx()[p[s]..p[s + 1]]
}

/// Forests with less work than this (flop) are factorised on one thread without splitting.
const GRAIN_FLOPS: f64 = 2e7;

/// Deepest nesting of parallel splits (bounds the stack; deeper forests run sequentially).
const MAX_DEPTH: usize = 48;

/// Values of L (`sym.len_val()` entries, supernode by supernode, column-major) of the lower
/// triangle `a` of an SPD matrix in the elimination order of `sym`. With `parallel`, the
/// independent subtrees of the elimination tree are factorised at the same time on rayon's
/// pool (each sequentially inside), recursively: a forest of two or more trees is cut between
/// its trees into two halves of about equal work (docs/theory.md §13.16) and the halves are
/// joined; a forest of one tree factors the forest of its root's children first and the root
/// after it. The chain of supernodes above the first fork runs last on `par`.
pub(crate) fn factorize<T>(
    sym: &SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'_, usize, T>,
    parallel: bool,
    par: Par,
) -> Result<Vec<T>, FactorError>
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    factorize_with_grain(sym, a, parallel, par, GRAIN_FLOPS)
}

/// [`factorize`] with forests below `grain` flop not split.
fn factorize_with_grain<T>(
    sym: &SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'_, usize, T>,
    parallel: bool,
    par: Par,
    grain: f64,
) -> Result<Vec<T>, FactorError>
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    let mut values = Vec::new();
    values
        .try_reserve_exact(sym.len_val())
        .map_err(|_| FactorError::Faer("out of memory for the Cholesky factor".into()))?;
    values.resize(sym.len_val(), T::zero_impl());
    let desc = descendants(sym);
    let ns = sym.n_supernodes();
    let first = first_descendants(sym);
    let mut work = Vec::with_capacity(ns + 1);
    work.push(0.0f64);
    for s in 0..ns {
        work.push(work[s] + super::factor_cost::supernode_flops(sym, s));
    }
    let job = Job {
        sym,
        a,
        desc: &desc,
        plan: Plan {
            first: &first,
            work: &work,
            grain,
        },
    };
    if parallel {
        job.forest(&mut values, 0, ns, par, true, 0)?;
    } else {
        job.run(&mut values, 0, 0..ns, par)?;
    }
    Ok(values)
}

/// The critical path of the subtree schedule of [`factorize`] in flop: the work left on the
/// longest chain of dependent steps however many threads run (docs/theory.md §13.16); with
/// the total flop F, two threads need at least max(F/2, span) flop-times.
pub(crate) fn critical_path_flops(sym: &SymbolicSupernodalCholesky<usize>) -> f64 {
    let ns = sym.n_supernodes();
    let first = first_descendants(sym);
    let mut work = Vec::with_capacity(ns + 1);
    work.push(0.0f64);
    for s in 0..ns {
        work.push(work[s] + super::factor_cost::supernode_flops(sym, s));
    }
    let plan = Plan {
        first: &first,
        work: &work,
        grain: GRAIN_FLOPS,
    };
    plan.span(0, ns, 0)
}

/// The first supernode of the subtree of each supernode (postorder: the subtree of `s` is
/// `first[s]..=s`).
fn first_descendants(sym: &SymbolicSupernodalCholesky<usize>) -> Vec<usize> {
    let ns = sym.n_supernodes();
    let begin = sym.supernode_begin();
    let end = sym.supernode_end();
    let mut first: Vec<usize> = (0..ns).collect();
    // the parent of d is the supernode of its first pattern row; children come before parents
    let n = if ns == 0 { 0 } else { end[ns - 1] };
    let mut sn_of_col = vec![0usize; n];
    for s in 0..ns {
        sn_of_col[begin[s]..end[s]].fill(s);
    }
    for d in 0..ns {
        if let Some(&r) = pattern(sym, d).first() {
            let p = sn_of_col[r];
            first[p] = first[p].min(first[d]);
        }
    }
    first
}

/// The schedule of the subtree factorisation: subtree extents, work and grain.
struct Plan<'a> {
    /// First supernode of each supernode's subtree.
    first: &'a [usize],
    /// Prefix sums of the supernodes' flop counts (`work[s]` = flop of supernodes `0..s`).
    work: &'a [f64],
    /// Forests with less work (flop) run sequentially.
    grain: f64,
}

impl Plan<'_> {
    /// The chain of single roots `chain..hi` at the end of the forest `lo..hi` (factorised
    /// after the rest) and the cut `lo..cut`, `cut..chain` between two trees of the rest that
    /// leaves the two halves closest to equal work (`None` when the forest is one chain).
    fn cut(&self, lo: usize, hi: usize) -> (usize, Option<usize>) {
        let mut chain = hi;
        while chain > lo && self.first[chain - 1] == lo {
            chain -= 1;
        }
        // the roots of lo..chain, from the last: each tree is first[root]..=root
        let mut roots = Vec::new();
        let mut r = chain;
        while r > lo {
            roots.push(r - 1);
            r = self.first[r - 1];
        }
        if roots.len() < 2 {
            return (chain, None);
        }
        let total = self.work[chain] - self.work[lo];
        let gap = |x: usize| (self.work[x] - self.work[lo] - 0.5 * total).abs();
        // cut after a root other than the last one (roots[0] is the last)
        let cut = roots[1..]
            .iter()
            .map(|&r| r + 1)
            .min_by(|&x, &y| gap(x).total_cmp(&gap(y)));
        (chain, cut)
    }

    /// Critical path of [`Self::forest`] on `lo..hi` in flop (the work that no number of
    /// threads shortens: each chain plus the longer of the two halves below it).
    fn span(&self, lo: usize, hi: usize, depth: usize) -> f64 {
        if hi <= lo {
            return 0.0;
        }
        if self.work[hi] - self.work[lo] < self.grain || depth >= MAX_DEPTH {
            return self.work[hi] - self.work[lo];
        }
        let (chain, cut) = self.cut(lo, hi);
        let below = match cut {
            Some(c) => self
                .span(lo, c, depth + 1)
                .max(self.span(c, chain, depth + 1)),
            None => 0.0,
        };
        below + self.work[hi] - self.work[chain]
    }
}

/// What every range of supernodes is factorised from.
struct Job<'a, T> {
    sym: &'a SymbolicSupernodalCholesky<usize>,
    a: SparseColMatRef<'a, usize, T>,
    desc: &'a [Vec<usize>],
    plan: Plan<'a>,
}

impl<T> Job<'_, T>
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    /// Factorises the forest of complete subtrees `lo..hi` (`vals` holds its values), its
    /// independent trees at the same time; `top`: nothing else runs beside it, so the chain
    /// above its first fork uses `par`.
    fn forest(
        &self,
        vals: &mut [T],
        lo: usize,
        hi: usize,
        par: Par,
        top: bool,
        depth: usize,
    ) -> Result<(), FactorError> {
        if hi <= lo {
            return Ok(());
        }
        let inner = if top { par } else { Par::Seq };
        let plan = &self.plan;
        if plan.work[hi] - plan.work[lo] < plan.grain || depth >= MAX_DEPTH {
            return self.run(vals, lo, lo..hi, inner);
        }
        let (chain, cut) = plan.cut(lo, hi);
        let vp = self.sym.col_ptr_for_val();
        if let Some(cut) = cut {
            let below = &mut vals[..vp[chain] - vp[lo]];
            let (left, right) = below.split_at_mut(vp[cut] - vp[lo]);
            let (r1, r2) = rayon::join(
                || self.forest(left, lo, cut, Par::Seq, false, depth + 1),
                || self.forest(right, cut, chain, Par::Seq, false, depth + 1),
            );
            r1?;
            r2?;
        }
        self.run(vals, lo, chain..hi, inner)
    }

    /// Factorises the supernodes `range`; `vals` holds the values of supernodes `lo..`
    /// (`vals[0]` is the first entry of supernode `lo`), and every descendant of `range` is at
    /// least `lo`.
    fn run(
        &self,
        vals: &mut [T],
        lo: usize,
        range: std::ops::Range<usize>,
        par: Par,
    ) -> Result<(), FactorError> {
        let off = self.sym.col_ptr_for_val()[lo];
        let n = self.sym.nrows();
        LOCAL_ROWS.with(|cell| {
            let mut local = cell.borrow_mut();
            if local.len() < n {
                local.resize(n, NONE);
            }
            self.run_with(vals, off, range, par, &mut local[..n])
        })
    }

    /// [`Self::run`] with the row map `local` (all [`NONE`] on entry and on return).
    fn run_with(
        &self,
        vals: &mut [T],
        off: usize,
        range: std::ops::Range<usize>,
        par: Par,
        local: &mut [usize],
    ) -> Result<(), FactorError> {
        let sym = self.sym;
        let vp = sym.col_ptr_for_val();
        let begin = sym.supernode_begin();
        let end = sym.supernode_end();
        let widest = range.clone().map(|s| end[s] - begin[s]).max().unwrap_or(0);
        let mut mem = MemBuffer::try_new(cholesky_in_place_scratch::<T>(
            widest,
            par,
            Default::default(),
        ))
        .map_err(|_| FactorError::Faer("out of memory (scratch)".into()))?;
        let mut tmp: Vec<T> = Vec::new();
        let mut rmap: Vec<usize> = Vec::new();
        for s in range {
            let (s0, s1) = (begin[s], end[s]);
            let s_pat = pattern(sym, s);
            let (nc, nr) = (s1 - s0, s1 - s0 + s_pat.len());
            for (i, &r) in s_pat.iter().enumerate() {
                local[r] = nc + i;
            }
            let (head, tail) = vals.split_at_mut(vp[s] - off);
            let head: &[T] = head;
            // supernode s, column-major nr × nc
            let lsv = &mut tail[..vp[s + 1] - vp[s]];
            // columns of A
            for j in s0..s1 {
                let a = self.a;
                let col = &mut lsv[(j - s0) * nr..(j - s0 + 1) * nr];
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if i < j {
                        continue;
                    }
                    let ix = if i >= s1 { local[i] } else { i - s0 };
                    col[ix] += v;
                }
            }
            // updates from the descendants
            for &d in &self.desc[s] {
                debug_assert!(vp[d] >= off);
                let d_pat = pattern(sym, d);
                let dn = end[d] - begin[d];
                let ld = MatRef::from_column_major_slice(
                    &head[vp[d] - off..vp[d + 1] - off],
                    dn + d_pat.len(),
                    dn,
                );
                let first = d_pat.partition_point(|&r| r < s0);
                let mid = d_pat[first..].partition_point(|&r| r < s1);
                let rows = d_pat.len() - first;
                let below = ld.subrows(dn + first, rows);
                let ld_mid = below.subrows(0, mid);
                tmp.resize(rows * mid, T::zero_impl());
                let mut t = MatMut::from_column_major_slice_mut(&mut tmp[..], rows, mid);
                let (t_mid, t_bot) = t.rb_mut().split_at_row_mut(mid);
                triangular::matmul(
                    t_mid,
                    BlockStructure::TriangularLower,
                    Accum::Replace,
                    ld_mid,
                    BlockStructure::Rectangular,
                    ld_mid.transpose(),
                    BlockStructure::Rectangular,
                    T::one_impl(),
                    Par::Seq,
                );
                faer::linalg::matmul::matmul(
                    t_bot,
                    Accum::Replace,
                    below.subrows(mid, rows - mid),
                    ld_mid.transpose(),
                    T::one_impl(),
                    par,
                );
                // the rows of the update in supernode s (the first `mid` are its columns)
                rmap.clear();
                rmap.extend(d_pat[first..first + mid].iter().map(|&r| r - s0));
                rmap.extend(d_pat[first + mid..].iter().map(|&r| local[r]));
                subtract_update(lsv, nr, &tmp[..rows * mid], &rmap);
            }
            let ls = MatMut::from_column_major_slice_mut(lsv, nr, nc);
            let (mut top, mut bot) = ls.split_at_row_mut(nc);
            let pivots = cholesky_in_place(
                top.rb_mut(),
                Default::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            );
            if pivots.is_ok() {
                solve_lower_triangular_in_place(top.rb(), bot.rb_mut().transpose_mut(), par);
            }
            for &r in s_pat {
                local[r] = NONE;
            }
            if pivots.is_err() {
                return Err(FactorError::NotPositiveDefinite);
            }
        }
        Ok(())
    }
}

/// Subtracts the lower trapezoid of the update `t` (column-major, `rmap.len()` rows × `mid`
/// columns, `mid` ≤ rows) from the supernode `ls` (column-major with `nr` rows): row `ii` of `t`
/// goes to row `rmap[ii]` of `ls` and column `jj` to column `rmap[jj]` (the first `mid` rows of the
/// update are columns of the supernode), for `ii ≥ jj`. Each entry is subtracted once, in the same
/// order as an entry-by-entry scatter; a run of consecutive target rows is one slice loop.
fn subtract_update<T>(ls: &mut [T], nr: usize, t: &[T], rmap: &[usize])
where
    T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
{
    let rows = rmap.len();
    if rows == 0 {
        return;
    }
    let mid = t.len() / rows;
    // both patterns ascend, so the target rows are consecutive iff the span equals the count
    let consecutive = rmap[rows - 1] - rmap[0] == rows - 1;
    for jj in 0..mid {
        let dst = &mut ls[rmap[jj] * nr..(rmap[jj] + 1) * nr];
        let src = &t[jj * rows + jj..(jj + 1) * rows];
        if consecutive {
            let r0 = rmap[jj];
            for (x, &v) in dst[r0..r0 + src.len()].iter_mut().zip(src) {
                *x -= v;
            }
        } else {
            for (&r, &v) in rmap[jj..].iter().zip(src) {
                dst[r] -= v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::MemBuffer;
    use faer::linalg::cholesky::llt::factor::LltRegularization;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, supernodal, CholeskySymbolicParams, SymbolicCholesky,
        SymbolicCholeskyRaw, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::Side;

    /// `subtract_update` equals the entry-by-entry scatter of the lower trapezoid bit for bit,
    /// with consecutive and with scattered target rows.
    #[test]
    fn update_subtraction_equals_the_entrywise_scatter() {
        let (nr, nc) = (11usize, 3usize);
        // rows of the update: columns 1, 2 of the supernode, then rows below it (≥ nc)
        for rmap in [vec![1usize, 2, 3, 4, 5, 6], vec![1, 2, 5, 7, 8, 10]] {
            let (rows, mid) = (rmap.len(), 2usize);
            let t: Vec<f64> = (0..rows * mid)
                .map(|k| 0.1 + (k as f64 * 0.7).sin())
                .collect();
            let ls0: Vec<f64> = (0..nr * nc).map(|k| 1.0 / (k as f64 + 1.5)).collect();
            let mut expected = ls0.clone();
            for jj in 0..mid {
                for (ii, &r) in rmap.iter().enumerate().skip(jj) {
                    expected[rmap[jj] * nr + r] -= t[jj * rows + ii];
                }
            }
            let mut got = ls0.clone();
            subtract_update(&mut got, nr, &t, &rmap);
            assert_eq!(got, expected, "rows {rmap:?}");
            assert_ne!(got, ls0);
        }
    }

    /// Lower triangle of a 3-D grid Laplacian (m³ nodes, 7-point stencil, diagonally dominant)
    /// with pseudo-random off-diagonal weights.
    fn grid_lower(m: usize) -> SparseColMat<usize, f64> {
        let id = |i: usize, j: usize, k: usize| (i * m + j) * m + k;
        let n = m * m * m;
        let mut t = Vec::new();
        let mut diag = vec![0.1f64; n];
        let mut w = 7u64;
        for i in 0..m {
            for j in 0..m {
                for k in 0..m {
                    let a = id(i, j, k);
                    for b in [
                        (i + 1 < m).then(|| id(i + 1, j, k)),
                        (j + 1 < m).then(|| id(i, j + 1, k)),
                        (k + 1 < m).then(|| id(i, j, k + 1)),
                    ]
                    .into_iter()
                    .flatten()
                    {
                        w = w
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        let v = 0.5 + (w >> 40) as f64 / (1u64 << 24) as f64;
                        t.push(Triplet::new(b, a, -v));
                        diag[a] += v;
                        diag[b] += v;
                    }
                }
            }
        }
        for (a, d) in diag.iter().enumerate() {
            t.push(Triplet::new(a, a, *d));
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    /// The symbolic factor of `a` (AMD order, forced supernodal) and the lower triangle of `a`
    /// permuted into its elimination order.
    fn ordered(
        a: &SparseColMat<usize, f64>,
    ) -> (SymbolicCholesky<usize>, SparseColMat<usize, f64>) {
        let n = a.nrows();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let sym =
            factorize_symbolic_cholesky(a.symbolic(), Side::Lower, SymmetricOrdering::Amd, params)
                .unwrap();
        let (_, inv) = sym.perm().unwrap().arrays();
        let mut t = Vec::new();
        for j in 0..n {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                let (pi, pj) = (inv[i], inv[j]);
                t.push(Triplet::new(pi.max(pj), pi.min(pj), v));
            }
        }
        let ap = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
        (sym, ap)
    }

    /// faer's own sequential supernodal factor of `ap` on `sym` (the reference values).
    fn faers_factor<T>(
        sym: &SymbolicSupernodalCholesky<usize>,
        ap: SparseColMatRef<'_, usize, T>,
    ) -> Vec<T>
    where
        T: faer::traits::ComplexField<Real = T> + faer::traits::RealField + Copy,
    {
        let mut values = vec![T::zero_impl(); sym.len_val()];
        let req = supernodal::factorize_supernodal_numeric_llt_scratch::<usize, T>(
            sym,
            Par::Seq,
            Default::default(),
        );
        let mut mem = MemBuffer::new(req);
        supernodal::factorize_supernodal_numeric_llt(
            &mut values,
            ap,
            LltRegularization::default(),
            sym,
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .unwrap();
        values
    }

    /// `ap` rounded to single precision, on the same pattern.
    fn single(ap: &SparseColMat<usize, f64>) -> SparseColMat<usize, f32> {
        SparseColMat::new(
            ap.symbolic().to_owned().unwrap(),
            ap.val().iter().map(|&v| v as f32).collect(),
        )
    }

    /// The factor equals faer's own supernodal factor of the same permuted matrix to round-off,
    /// on one thread and with the subtrees on two threads (every forest split: grain 0), and
    /// the two schedules give the same values.
    #[test]
    fn equals_faers_supernodal_factor_sequential_and_by_subtrees() {
        let a = grid_lower(9);
        let (sym0, ap) = ordered(&a);
        let SymbolicCholeskyRaw::Supernodal(sym) = sym0.raw() else {
            panic!("forced supernodal");
        };
        assert!(sym.n_supernodes() > 20);
        // the critical path is part of the work, and the whole work when nothing is split
        let total = super::super::factor_cost::factor_flops(sym);
        let span = critical_path_flops(sym);
        assert!(
            span > 0.0 && span <= total * (1.0 + 1e-12),
            "{span} {total}"
        );
        let reference = faers_factor(sym, ap.as_ref());
        let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = |x: &[f64]| {
            x.iter()
                .zip(&reference)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
                / scale
        };
        let seq = factorize_with_grain(sym, ap.as_ref(), false, Par::Seq, 0.0).unwrap();
        assert!(diff(&seq) < 1e-13, "{:e}", diff(&seq));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let by_subtrees = pool
            .install(|| factorize_with_grain(sym, ap.as_ref(), true, Par::rayon(2), 0.0))
            .unwrap();
        assert!(diff(&by_subtrees) < 1e-13, "{:e}", diff(&by_subtrees));
        let same = seq
            .iter()
            .zip(&by_subtrees)
            .all(|(x, y)| (x - y).abs() <= 1e-14 * scale);
        assert!(same);
    }

    /// In single precision the factor equals faer's own single-precision supernodal factor of
    /// the same matrix to single-precision round-off, the two schedules give the same values,
    /// and it is the double-precision factor to the accuracy single precision allows.
    #[test]
    fn single_precision_factor_equals_faers_single_factor() {
        let a = grid_lower(9);
        let (sym0, ap) = ordered(&a);
        let SymbolicCholeskyRaw::Supernodal(sym) = sym0.raw() else {
            panic!("forced supernodal");
        };
        let ap32 = single(&ap);
        let reference = faers_factor(sym, ap32.as_ref());
        let scale = reference.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let diff = |x: &[f32]| {
            x.iter()
                .zip(&reference)
                .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()))
                / scale
        };
        let seq = factorize_with_grain(sym, ap32.as_ref(), false, Par::Seq, 0.0).unwrap();
        // a few units of f32 round-off (6e-8) per entry, accumulated over the updates
        assert!(diff(&seq) < 2e-6, "{:e}", diff(&seq));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let by_subtrees = pool
            .install(|| factorize_with_grain(sym, ap32.as_ref(), true, Par::rayon(2), 0.0))
            .unwrap();
        assert_eq!(seq, by_subtrees);
    }

    /// The entries of L in `values`, supernode by supernode, as a dense n × n matrix in the
    /// elimination order: the lower trapezoid of each supernode only (the strictly upper part of
    /// a diagonal block is storage that the dense Cholesky kernel uses as scratch, not part of
    /// L, and no solve reads it).
    fn dense_l<T: Copy + Into<f64>>(
        sym: &SymbolicSupernodalCholesky<usize>,
        values: &[T],
    ) -> Vec<f64> {
        let n = sym.nrows();
        let vp = sym.col_ptr_for_val();
        let mut l = vec![0.0f64; n * n];
        for s in 0..sym.n_supernodes() {
            let (s0, s1) = (sym.supernode_begin()[s], sym.supernode_end()[s]);
            let pat = pattern(sym, s);
            let nr = s1 - s0 + pat.len();
            for j in 0..s1 - s0 {
                for i in j..nr {
                    let row = if i < s1 - s0 {
                        s0 + i
                    } else {
                        pat[i - (s1 - s0)]
                    };
                    l[row * n + s0 + j] = values[vp[s] + j * nr + i].into();
                }
            }
        }
        l
    }

    /// The strictly upper entries of the diagonal blocks (the storage that is not L) set to `v`.
    fn with_upper<T: Copy>(sym: &SymbolicSupernodalCholesky<usize>, values: &[T], v: T) -> Vec<T> {
        let vp = sym.col_ptr_for_val();
        let mut out = values.to_vec();
        for s in 0..sym.n_supernodes() {
            let nc = sym.supernode_end()[s] - sym.supernode_begin()[s];
            let nr = nc + pattern(sym, s).len();
            for j in 0..nc {
                for i in 0..j {
                    out[vp[s] + j * nr + i] = v;
                }
            }
        }
        out
    }

    /// max |L Lᵀ − A| / max |A| for the dense factor `l` and the lower triangle `ap` (both in
    /// the elimination order): the backward error of the factorisation.
    fn backward_error(l: &[f64], ap: &SparseColMat<usize, f64>) -> f64 {
        let n = ap.nrows();
        let mut a = vec![0.0f64; n * n];
        for j in 0..n {
            for (&i, &v) in ap.row_idx_of_col_raw(j).iter().zip(ap.val_of_col(j)) {
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for i in 0..n {
            for j in 0..=i {
                let llt: f64 = (0..=j).map(|k| l[i * n + k] * l[j * n + k]).sum();
                worst = worst.max((llt - a[i * n + j]).abs());
            }
        }
        worst / scale
    }

    /// x = A⁻¹ b through the block solve of the shift-invert iteration with the factor `values`,
    /// and the relative residual max |b − A x| / (max |A| · max |x|) for the unpermuted lower
    /// triangle `a`.
    fn solve_residual<V: super::super::supernodal_solve::Entry>(
        sym: &SymbolicSupernodalCholesky<usize>,
        values: &[V],
        perm: &[usize],
        a: &SparseColMat<usize, f64>,
        b: &[f64],
    ) -> (Vec<f64>, f64) {
        let n = a.nrows();
        let mut x = faer::Mat::<f64>::from_fn(n, 1, |i, _| b[i]);
        super::super::supernodal_solve::SupernodalFactor {
            symbolic: sym,
            values,
            perm,
            split: None,
        }
        .solve_in_place(x.as_mut());
        let x: Vec<f64> = (0..n).map(|i| x[(i, 0)]).collect();
        let mut ax = vec![0.0f64; n];
        let mut scale = 0.0f64;
        for j in 0..n {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                scale = scale.max(v.abs());
                ax[i] += v * x[j];
                if i != j {
                    ax[j] += v * x[i];
                }
            }
        }
        let r = (0..n).fold(0.0f64, |m, i| m.max((b[i] - ax[i]).abs()));
        let xm = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (x, r / (scale * xm))
    }

    /// The single-precision factor against the double-precision one of the same matrix
    /// (docs/theory.md §13.21). On the entries of L they agree to single-precision round-off
    /// times the conditioning; both factors have the backward error of their precision
    /// (max |L Lᵀ − P A Pᵀ| / max |A|), and so have their solves. The stored strictly upper part
    /// of the diagonal blocks is the dense kernel's scratch, which differs between the two
    /// precisions (this made a comparison of all stored values differ by 1.6e-1): the solve does
    /// not read it (set to NaN, the solution is the same bit for bit).
    #[test]
    fn single_precision_factor_against_double() {
        let a = grid_lower(9);
        let (sym0, ap) = ordered(&a);
        let SymbolicCholeskyRaw::Supernodal(sym) = sym0.raw() else {
            panic!("forced supernodal");
        };
        let ap32 = single(&ap);
        let l32 = factorize_with_grain(sym, ap32.as_ref(), false, Par::Seq, 0.0).unwrap();
        let l64 = factorize_with_grain(sym, ap.as_ref(), false, Par::Seq, 0.0).unwrap();
        let (d32, d64) = (dense_l(sym, &l32), dense_l(sym, &l64));
        let scale = d64.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let to_double = d32
            .iter()
            .zip(&d64)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
            / scale;
        // f32 round-off (6e-8) amplified by the conditioning (≈ 200), and really single
        assert!(to_double < 2e-6 && to_double > 1e-9, "{to_double:e}");
        let (e32, e64) = (backward_error(&d32, &ap), backward_error(&d64, &ap));
        assert!(e64 < 1e-14, "double backward error {e64:e}");
        assert!(e32 < 1e-6 && e32 > 1e-9, "single backward error {e32:e}");

        let n = a.nrows();
        let perm = sym0.perm().unwrap().arrays().0.to_vec();
        let mut w = 11u64;
        let b: Vec<f64> = (0..n)
            .map(|_| {
                w = w
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (w >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let (x64, r64) = solve_residual(sym, &l64, &perm, &a, &b);
        let (x32, r32) = solve_residual(sym, &l32, &perm, &a, &b);
        assert!(r64 < 1e-14, "double solve residual {r64:e}");
        assert!(r32 < 1e-6 && r32 > 1e-10, "single solve residual {r32:e}");
        // the scratch part of the storage is not read by the solve
        let (y64, _) = solve_residual(sym, &with_upper(sym, &l64, f64::NAN), &perm, &a, &b);
        let (y32, _) = solve_residual(sym, &with_upper(sym, &l32, f32::NAN), &perm, &a, &b);
        assert_eq!(x64, y64);
        assert_eq!(x32, y32);
    }

    /// An indefinite matrix is reported as not positive definite, on either schedule, and a
    /// good matrix factorised after it on the same threads gives the same values as before.
    #[test]
    fn indefinite_matrix_is_an_error() {
        let good = grid_lower(5);
        let (sym_good, ap_good) = ordered(&good);
        let SymbolicCholeskyRaw::Supernodal(sg) = sym_good.raw() else {
            panic!("forced supernodal");
        };
        let before = factorize_with_grain(sg, ap_good.as_ref(), false, Par::Seq, 0.0).unwrap();
        let mut a = good.clone();
        let n = a.nrows();
        // flip the sign of the last diagonal entry
        let last = a
            .row_idx_of_col_raw(n - 1)
            .iter()
            .position(|&r| r == n - 1)
            .unwrap();
        let col_start = a.symbolic().col_ptr()[n - 1];
        a.val_mut()[col_start + last] *= -1.0;
        let (sym0, ap) = ordered(&a);
        let SymbolicCholeskyRaw::Supernodal(sym) = sym0.raw() else {
            panic!("forced supernodal");
        };
        for parallel in [false, true] {
            let r = factorize_with_grain(sym, ap.as_ref(), parallel, Par::Seq, 0.0);
            assert!(matches!(r, Err(FactorError::NotPositiveDefinite)));
            let after =
                factorize_with_grain(sg, ap_good.as_ref(), parallel, Par::Seq, 0.0).unwrap();
            assert_eq!(before, after);
        }
    }
}
