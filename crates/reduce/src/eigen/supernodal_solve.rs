//! Multi-right-hand-side triangular solves `L Lᵀ x = b` with faer's supernodal Cholesky factor,
//! tuned for the thin blocks (b ≤ 8 columns) of the block Krylov iteration.
//!
//! faer's own solve runs one small GEMM per supernode on column-major right-hand sides; for b = 4
//! that ran at ≈ 5 GFlop/s, twice the time of streaming L once from memory (measured at 60k DOF:
//! 93 ms per 4-column block against 49 ms for a single column). Here the right-hand sides are
//! packed row-major (`[f64; B]` per row, B a compile-time width), so each entry of L is loaded once
//! and used for B fused multiply-adds on contiguous values, four columns of a supernode at a time.
//! The kernels are compiled twice: for the baseline target and, chosen at run time, for AVX2+FMA.

use faer::reborrow::ReborrowMut;
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::MatMut;

use super::tree_split::TreeSplit;

/// Most columns of a supernode processed together (their L columns are streamed side by side).
const GROUP: usize = 8;
// the group split (full groups, then remainders of 4, 2, 1 columns) is written for 8
const _: () = assert!(GROUP == 8);

/// Widest right-hand-side block solved in one pass over L; wider blocks are split.
pub(crate) const MAX_WIDTH: usize = 8;

/// A stored entry of L: double, or single precision widened to double as it is loaded (the
/// right-hand sides and all arithmetic stay in double precision).
pub(crate) trait Entry: Copy + Send + Sync {
    /// The value in double precision.
    fn widen(self) -> f64;
}

impl Entry for f64 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
}

impl Entry for f32 {
    #[inline(always)]
    fn widen(self) -> f64 {
        f64::from(self)
    }
}

/// A supernodal factor `P A Pᵀ = L Lᵀ` ready for block solves.
pub(crate) struct SupernodalFactor<'a, V: Entry = f64> {
    /// Symbolic structure (supernode ranges, row patterns, value offsets).
    pub symbolic: &'a SymbolicSupernodalCholesky<usize>,
    /// Values of L, supernode by supernode, column-major (diagonal block on top).
    pub values: &'a [V],
    /// Fill-reducing permutation: `perm[k]` = original row eliminated k-th.
    pub perm: &'a [usize],
    /// Two independent subtree groups solved on two threads of rayon's pool, docs/theory.md §13.15
    /// (`None`: one thread).
    pub split: Option<TreeSplit>,
}

/// Passes over L that [`SupernodalFactor::solve_in_place`] makes for `b` right-hand sides: one
/// forward and one backward pass per block of width 1, 2, 4 or 8 it is split into.
pub(crate) fn passes_for(b: usize) -> usize {
    let (mut c0, mut blocks) = (0, 0);
    while c0 < b {
        c0 += pow2_at_most((b - c0).min(MAX_WIDTH));
        blocks += 1;
    }
    2 * blocks
}

impl<V: Entry> SupernodalFactor<'_, V> {
    /// rhs ← A⁻¹ rhs (rhs: n × b, any b).
    pub(crate) fn solve_in_place(&self, mut rhs: MatMut<'_, f64>) {
        let b = rhs.ncols();
        let mut c0 = 0;
        while c0 < b {
            // widths 1, 2, 4, 8 (a block of 6 is solved as 4 + 2)
            let w = pow2_at_most((b - c0).min(MAX_WIDTH));
            let block = rhs.rb_mut().subcols_mut(c0, w);
            match w {
                1 => self.solve_width::<1>(block),
                2 => self.solve_width::<2>(block),
                4 => self.solve_width::<4>(block),
                _ => self.solve_width::<8>(block),
            }
            c0 += w;
        }
    }

    fn solve_width<const B: usize>(&self, mut rhs: MatMut<'_, f64>) {
        let n = self.perm.len();
        let mut y = vec![[0.0f64; B]; n];
        let longest = (0..self.symbolic.n_supernodes())
            .map(|s| {
                self.symbolic.col_ptr_for_row_idx()[s + 1] - self.symbolic.col_ptr_for_row_idx()[s]
            })
            .max()
            .unwrap_or(0);
        let mut tmp = vec![[0.0f64; B]; longest];
        for (k, row) in y.iter_mut().enumerate() {
            let i = self.perm[k];
            for (j, v) in row.iter_mut().enumerate() {
                *v = rhs[(i, j)];
            }
        }
        let all = 0..self.symbolic.n_supernodes();
        match self.split {
            None => {
                self.pass(&mut y, &mut tmp, all.clone(), Pass::Forward);
                self.pass(&mut y, &mut tmp, all, Pass::Backward);
            }
            Some(split) => self.solve_split(&mut y, &mut tmp, split),
        }
        for (k, row) in y.iter().enumerate() {
            let i = self.perm[k];
            for (j, &v) in row.iter().enumerate() {
                rhs[(i, j)] = v;
            }
        }
    }
}

impl<V: Entry + Sync> SupernodalFactor<'_, V> {
    /// Forward and backward substitution with the two subtree groups of `split` on two threads
    /// (docs/theory.md §13.15): the second group works on its own copy `yb` of its rows and of
    /// the top rows (zero in the forward pass), whose top rows are added afterwards.
    fn solve_split<const B: usize>(&self, y: &mut [[f64; B]], tmp: &mut [[f64; B]], sp: TreeSplit) {
        let n = y.len();
        let ns = self.symbolic.n_supernodes();
        let mut yb = vec![[0.0f64; B]; n];
        let mut tmp_b = vec![[0.0f64; B]; tmp.len()];
        yb[sp.col_a..sp.col_b].copy_from_slice(&y[sp.col_a..sp.col_b]);
        rayon::join(
            || self.pass(y, tmp, 0..sp.a, Pass::Forward),
            || self.pass(&mut yb, &mut tmp_b, sp.a..sp.b, Pass::Forward),
        );
        y[sp.col_a..sp.col_b].copy_from_slice(&yb[sp.col_a..sp.col_b]);
        for (yr, br) in y[sp.col_b..].iter_mut().zip(&yb[sp.col_b..]) {
            for j in 0..B {
                yr[j] += br[j];
            }
        }
        self.pass(y, tmp, sp.b..ns, Pass::Forward);
        self.pass(y, tmp, sp.b..ns, Pass::Backward);
        yb[sp.col_b..].copy_from_slice(&y[sp.col_b..]);
        rayon::join(
            || self.pass(y, tmp, 0..sp.a, Pass::Backward),
            || self.pass(&mut yb, &mut tmp_b, sp.a..sp.b, Pass::Backward),
        );
        y[sp.col_a..sp.col_b].copy_from_slice(&yb[sp.col_a..sp.col_b]);
    }
}

/// Direction of a substitution pass.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pass {
    /// L y = b over the supernodes in ascending order.
    Forward,
    /// Lᵀ x = y over the supernodes in descending order.
    Backward,
}

impl<V: Entry> SupernodalFactor<'_, V> {
    /// One pass over the supernodes `range`, with the AVX2+FMA kernel where the CPU has it.
    fn pass<const B: usize>(
        &self,
        y: &mut [[f64; B]],
        tmp: &mut [[f64; B]],
        range: std::ops::Range<usize>,
        dir: Pass,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { pass_avx2_fma::<B, V>(self, y, tmp, range, dir) };
                return;
            }
        }
        pass_rows::<B, Plain, V>(self, y, tmp, range, dir);
    }
}

/// `a · b + c`, either rounded twice or fused.
trait MulAdd {
    fn mul_add(a: f64, b: f64, c: f64) -> f64;
}

/// Separate multiply and add (any target).
struct Plain;
impl MulAdd for Plain {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a * b + c
    }
}

/// Fused multiply-add (only used where the CPU has FMA).
#[cfg(target_arch = "x86_64")]
struct Fused;
#[cfg(target_arch = "x86_64")]
impl MulAdd for Fused {
    #[inline(always)]
    fn mul_add(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// # Safety
/// The CPU must support AVX2 and FMA: callers check `has_avx2_fma()` (or
/// `is_x86_feature_detected!`) before calling it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pass_avx2_fma<const B: usize, V: Entry>(
    f: &SupernodalFactor<'_, V>,
    y: &mut [[f64; B]],
    tmp: &mut [[f64; B]],
    range: std::ops::Range<usize>,
    dir: Pass,
) {
    pass_rows::<B, Fused, V>(f, y, tmp, range, dir);
}

/// Largest power of two ≤ `k` (k ≥ 1).
fn pow2_at_most(k: usize) -> usize {
    1 << (usize::BITS - 1 - k.leading_zeros())
}

/// Forward or backward substitution over the supernodes `range` on the permuted, row-packed
/// right-hand sides `y`; `tmp` holds the rows of one supernode's pattern (gathered, so that the
/// updates of all its column groups go to contiguous memory and the scattered rows of `y` are
/// touched once per supernode).
#[inline(always)]
fn pass_rows<const B: usize, F: MulAdd, V: Entry>(
    f: &SupernodalFactor<'_, V>,
    y: &mut [[f64; B]],
    tmp: &mut [[f64; B]],
    range: std::ops::Range<usize>,
    dir: Pass,
) {
    if dir == Pass::Backward {
        backward_rows::<B, F, V>(f, y, tmp, range);
        return;
    }
    for s in range {
        let sn = supernode(f, s);
        let t = &mut tmp[..sn.pattern.len()];
        t.fill([0.0; B]);
        let mut c0 = 0;
        while c0 < sn.width {
            let g = pow2_at_most((sn.width - c0).min(GROUP));
            match g {
                1 => forward_group::<B, 1, F, V>(y, t, &sn, c0),
                2 => forward_group::<B, 2, F, V>(y, t, &sn, c0),
                4 => forward_group::<B, 4, F, V>(y, t, &sn, c0),
                _ => forward_group::<B, 8, F, V>(y, t, &sn, c0),
            }
            c0 += g;
        }
        for (&row, tq) in sn.pattern.iter().zip(t.iter()) {
            let yr = &mut y[row];
            for j in 0..B {
                yr[j] -= tq[j];
            }
        }
    }
}

/// The backward pass of [`pass_rows`].
#[inline(always)]
fn backward_rows<const B: usize, F: MulAdd, V: Entry>(
    f: &SupernodalFactor<'_, V>,
    y: &mut [[f64; B]],
    tmp: &mut [[f64; B]],
    range: std::ops::Range<usize>,
) {
    for s in range.rev() {
        let sn = supernode(f, s);
        let t = &mut tmp[..sn.pattern.len()];
        for (&row, tq) in sn.pattern.iter().zip(t.iter_mut()) {
            *tq = y[row];
        }
        // groups from the last column backwards, the same split as the forward pass: groups of
        // GROUP columns, then the remainder in descending powers of two
        let full = sn.width / GROUP * GROUP;
        let mut end = sn.width;
        for g in [1usize, 2, 4] {
            if (sn.width - full) & g != 0 {
                end -= g;
                match g {
                    1 => backward_group::<B, 1, F, V>(y, t, &sn, end),
                    2 => backward_group::<B, 2, F, V>(y, t, &sn, end),
                    _ => backward_group::<B, 4, F, V>(y, t, &sn, end),
                }
            }
        }
        while end > 0 {
            end -= GROUP;
            backward_group::<B, GROUP, F, V>(y, t, &sn, end);
        }
    }
}

/// One supernode of L: columns `start..start + width`, off-diagonal rows `pattern`, values
/// column-major with leading dimension `width + pattern.len()` (diagonal block on top).
struct Supernode<'a, V> {
    start: usize,
    width: usize,
    pattern: &'a [usize],
    block: &'a [V],
}

impl<V: Entry> Supernode<'_, V> {
    fn ld(&self) -> usize {
        self.width + self.pattern.len()
    }

    /// L(row, col), local indices, row ≥ col.
    #[inline(always)]
    fn at(&self, row: usize, col: usize) -> f64 {
        self.block[col * self.ld() + row].widen()
    }

    /// Column `col` from local row `row0` to the end.
    #[inline(always)]
    fn col_from(&self, col: usize, row0: usize) -> &[V] {
        let ld = self.ld();
        &self.block[col * ld + row0..(col + 1) * ld]
    }
}

#[inline(always)]
fn supernode<'a, V: Entry>(f: &SupernodalFactor<'a, V>, s: usize) -> Supernode<'a, V> {
    let sym = f.symbolic;
    let start = sym.supernode_begin()[s];
    let end = sym.supernode_end()[s];
    let p0 = sym.col_ptr_for_row_idx()[s];
    let p1 = sym.col_ptr_for_row_idx()[s + 1];
    let v0 = sym.col_ptr_for_val()[s];
    let v1 = sym.col_ptr_for_val()[s + 1];
    Supernode {
        start,
        width: end - start,
        pattern: &sym.row_idx()[p0..p1],
        block: &f.values[v0..v1],
    }
}

/// Forward substitution of the G columns `c0..c0 + G` of a supernode: their triangle, then the
/// rows below them (the rest of the supernode in `y`, the pattern rows accumulated in `t`).
#[inline(always)]
fn forward_group<const B: usize, const G: usize, F: MulAdd, V: Entry>(
    y: &mut [[f64; B]],
    t: &mut [[f64; B]],
    sn: &Supernode<'_, V>,
    c0: usize,
) {
    let mut x = [[0.0f64; B]; G];
    for k in 0..G {
        let c = c0 + k;
        let mut v = y[sn.start + c];
        for (kk, xk) in x.iter().enumerate().take(k) {
            let l = sn.at(c, c0 + kk);
            for j in 0..B {
                v[j] = F::mul_add(-l, xk[j], v[j]);
            }
        }
        let d = sn.at(c, c);
        for vj in v.iter_mut() {
            *vj /= d;
        }
        x[k] = v;
        y[sn.start + c] = v;
    }
    let r0 = c0 + G;
    let cols: [&[V]; G] = std::array::from_fn(|k| sn.col_from(c0 + k, r0));
    let inner = sn.width - r0;
    let below = &mut y[sn.start + r0..sn.start + sn.width];
    for (r, yr) in below.iter_mut().enumerate() {
        let l: [f64; G] = std::array::from_fn(|k| cols[k][r].widen());
        subtract_combination::<B, G, F>(yr, &l, &x);
    }
    for (q, tq) in t.iter_mut().enumerate() {
        let l: [f64; G] = std::array::from_fn(|k| cols[k][inner + q].widen());
        // t accumulates what is subtracted from the pattern rows later
        add_combination::<B, G, F>(tq, &l, &x);
    }
}

/// y_r ← y_r − Σ_k l_k x_k.
#[inline(always)]
fn subtract_combination<const B: usize, const G: usize, F: MulAdd>(
    yr: &mut [f64; B],
    l: &[f64; G],
    x: &[[f64; B]; G],
) {
    for j in 0..B {
        let mut v = yr[j];
        for k in 0..G {
            v = F::mul_add(-l[k], x[k][j], v);
        }
        yr[j] = v;
    }
}

/// t_q ← t_q + Σ_k l_k x_k.
#[inline(always)]
fn add_combination<const B: usize, const G: usize, F: MulAdd>(
    tq: &mut [f64; B],
    l: &[f64; G],
    x: &[[f64; B]; G],
) {
    for j in 0..B {
        let mut v = tq[j];
        for k in 0..G {
            v = F::mul_add(l[k], x[k][j], v);
        }
        tq[j] = v;
    }
}

/// Backward substitution (Lᵀ) of the G columns `c0..c0 + G` of a supernode, the rows below them
/// already solved (the rest of the supernode in `y`, the pattern rows gathered in `t`).
#[inline(always)]
fn backward_group<const B: usize, const G: usize, F: MulAdd, V: Entry>(
    y: &mut [[f64; B]],
    t: &[[f64; B]],
    sn: &Supernode<'_, V>,
    c0: usize,
) {
    let r0 = c0 + G;
    let cols: [&[V]; G] = std::array::from_fn(|k| sn.col_from(c0 + k, r0));
    let inner = sn.width - r0;
    let mut acc = [[0.0f64; B]; G];
    for (r, yr) in y[sn.start + r0..sn.start + sn.width].iter().enumerate() {
        let l: [f64; G] = std::array::from_fn(|k| cols[k][r].widen());
        accumulate_dots::<B, G, F>(&mut acc, &l, yr);
    }
    for (q, tq) in t.iter().enumerate() {
        let l: [f64; G] = std::array::from_fn(|k| cols[k][inner + q].widen());
        accumulate_dots::<B, G, F>(&mut acc, &l, tq);
    }
    for k in (0..G).rev() {
        let c = c0 + k;
        let mut v = y[sn.start + c];
        for j in 0..B {
            v[j] -= acc[k][j];
        }
        for kk in k + 1..G {
            let l = sn.at(c0 + kk, c);
            let xk = y[sn.start + c0 + kk];
            for j in 0..B {
                v[j] = F::mul_add(-l, xk[j], v[j]);
            }
        }
        let d = sn.at(c, c);
        for vj in v.iter_mut() {
            *vj /= d;
        }
        y[sn.start + c] = v;
    }
}

/// acc_k ← acc_k + l_k y_r.
#[inline(always)]
fn accumulate_dots<const B: usize, const G: usize, F: MulAdd>(
    acc: &mut [[f64; B]; G],
    l: &[f64; G],
    yr: &[f64; B],
) {
    for k in 0..G {
        for j in 0..B {
            acc[k][j] = F::mul_add(l[k], yr[j], acc[k][j]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::cholesky::llt::factor::LltRegularization;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
        SymbolicCholeskyRaw, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::{SparseColMat, Triplet};
    use faer::{Conj, Mat, Par, Side};

    /// The symbolic Cholesky factor of `a` (lower triangle) in `ordering`, forced supernodal.
    fn forced_supernodal(
        a: &SparseColMat<usize, f64>,
        ordering: SymmetricOrdering<'_, usize>,
    ) -> SymbolicCholesky<usize> {
        factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .expect("symbolic factorisation")
    }

    /// The numeric values of the L Lᵀ factor of `a` on `symbolic`, on one thread.
    fn factor_numeric(
        symbolic: &SymbolicCholesky<usize>,
        a: &SparseColMat<usize, f64>,
    ) -> Vec<f64> {
        let mut values = vec![0.0; symbolic.len_val()];
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        let mut mem = MemBuffer::new(req);
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .expect("SPD");
        values
    }

    /// Lower triangle of a 3-D 7-point Laplacian (n³ unknowns) plus a varying diagonal shift:
    /// SPD, with supernodes of all widths after AMD.
    fn laplacian(n: usize) -> SparseColMat<usize, f64> {
        let id = |i: usize, j: usize, k: usize| i + n * (j + n * k);
        let mut t = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    let a = id(i, j, k);
                    t.push(Triplet::new(a, a, 6.5 + (a % 7) as f64 * 0.1));
                    if i + 1 < n {
                        t.push(Triplet::new(id(i + 1, j, k), a, -1.0));
                    }
                    if j + 1 < n {
                        t.push(Triplet::new(id(i, j + 1, k), a, -1.0));
                    }
                    if k + 1 < n {
                        t.push(Triplet::new(id(i, j, k + 1), a, -1.0));
                    }
                }
            }
        }
        SparseColMat::try_new_from_triplets(n * n * n, n * n * n, &t).expect("valid triplets")
    }

    /// The pieces of `solve_in_place` (widths 8, 4, 2, 1), two passes each.
    #[test]
    fn passes_count_the_pieces_of_a_block() {
        for (b, pieces) in [
            (0, 0),
            (1, 1),
            (4, 1),
            (6, 2),
            (8, 1),
            (11, 3),
            (16, 2),
            (27, 5),
        ] {
            assert_eq!(passes_for(b), 2 * pieces, "b = {b}");
        }
    }

    #[test]
    fn matches_faer_solve_for_all_widths() {
        let a = laplacian(11);
        let nd = a.nrows();
        let symbolic = forced_supernodal(&a, SymmetricOrdering::Amd);
        let values = factor_numeric(&symbolic, &a);
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            panic!("a supernodal factor was forced");
        };
        let widths: Vec<usize> = (0..sn.n_supernodes())
            .map(|s| sn.supernode_end()[s] - sn.supernode_begin()[s])
            .collect();
        assert!(
            widths.iter().any(|&w| w >= 16),
            "no wide supernode: {widths:?}"
        );
        let perm = symbolic
            .perm()
            .expect("AMD permutation")
            .arrays()
            .0
            .to_vec();
        let factor = SupernodalFactor {
            symbolic: sn,
            values: &values,
            perm: &perm,
            split: None,
        };
        for b in [1usize, 2, 3, 4, 5, 6, 7, 8, 9, 13] {
            let rhs = Mat::from_fn(nd, b, |i, j| ((i * 31 + j * 17) % 23) as f64 - 11.0);
            let mut ours = rhs.clone();
            factor.solve_in_place(ours.as_mut());
            let mut theirs = rhs.clone();
            let req = symbolic.solve_in_place_scratch::<f64>(b, Par::Seq);
            let mut mem = MemBuffer::new(req);
            LltRef::new(&symbolic, &values).solve_in_place_with_conj(
                Conj::No,
                theirs.as_mut(),
                Par::Seq,
                MemStack::new(&mut mem),
            );
            let diff = (&ours - &theirs).norm_max();
            let scale = theirs.norm_max();
            assert!(
                diff <= 1e-13 * scale,
                "b = {b}: max difference {diff:e} (solution size {scale:e})"
            );
        }
    }

    /// The grid of [`laplacian`] ordered by one nested-dissection cut: the nodes below the
    /// middle plane k = n/2, those above it, then the plane (the top separator).
    fn plane_cut_order(n: usize) -> (Vec<usize>, Vec<usize>) {
        let id = |i: usize, j: usize, k: usize| i + n * (j + n * k);
        let mut fwd = Vec::new();
        let mid = n / 2;
        for part in [0..mid, mid + 1..n, mid..mid + 1] {
            for k in part {
                for j in 0..n {
                    for i in 0..n {
                        fwd.push(id(i, j, k));
                    }
                }
            }
        }
        let mut inv = vec![0; fwd.len()];
        for (pos, &node) in fwd.iter().enumerate() {
            inv[node] = pos;
        }
        (fwd, inv)
    }

    #[test]
    fn two_thread_subtree_solve_matches_the_one_thread_solve() {
        let n = 9;
        let a = laplacian(n);
        let nd = a.nrows();
        let (fwd, inv) = plane_cut_order(n);
        let symbolic = forced_supernodal(
            &a,
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&fwd, &inv, nd)),
        );
        let values = factor_numeric(&symbolic, &a);
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            panic!("a supernodal factor was forced");
        };
        let perm = symbolic.perm().expect("custom order").arrays().0.to_vec();
        let split = super::super::tree_split::find(sn).expect("two halves below the plane");
        assert!(split.balance > 0.2, "{split:?}");
        let one = SupernodalFactor {
            symbolic: sn,
            values: &values,
            perm: &perm,
            split: None,
        };
        let two = SupernodalFactor {
            split: Some(split),
            ..one
        };
        for b in [1usize, 4, 8] {
            let rhs = Mat::from_fn(nd, b, |i, j| ((i * 13 + j * 7) % 19) as f64 - 9.0);
            let mut x1 = rhs.clone();
            one.solve_in_place(x1.as_mut());
            let mut x2 = rhs.clone();
            two.solve_in_place(x2.as_mut());
            let diff = (&x1 - &x2).norm_max();
            assert!(diff <= 1e-13 * x1.norm_max(), "b = {b}: {diff:e}");
        }
    }

    #[test]
    fn a_chain_has_no_split() {
        // tridiagonal matrix in natural order: the elimination tree is a path
        let n = 200;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 2.5));
            if i + 1 < n {
                t.push(Triplet::new(i + 1, i, -1.0));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &t).expect("valid");
        let ident: Vec<usize> = (0..n).collect();
        let symbolic = forced_supernodal(
            &a,
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(&ident, &ident, n)),
        );
        let SymbolicCholeskyRaw::Supernodal(sn) = symbolic.raw() else {
            panic!("a supernodal factor was forced");
        };
        assert_eq!(super::super::tree_split::find(sn), None);
    }
}
