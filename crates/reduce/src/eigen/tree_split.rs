//! Two disjoint groups of subtrees of the supernodal elimination tree, for triangular solves on
//! two threads (docs/theory.md §13.15).
//!
//! In a postordered elimination tree the subtree of a supernode is the contiguous range of
//! supernodes ending at it. Below the top chain (the root and its single-child ancestors down to
//! the first supernode with two or more children — the top separators of a nested dissection)
//! the children's subtrees are consecutive ranges; they are cut into two consecutive groups of
//! about equal factor entries. A supernode of one group updates only rows of its own group and
//! of the top, so the two groups can be substituted at the same time.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// Supernodes `0..a` (first group), `a..b` (second group), `b..` (the top, ancestors of both);
/// `col_a`, `col_b` are the first columns (permuted rows) of the second group and of the top.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TreeSplit {
    pub a: usize,
    pub b: usize,
    pub col_a: usize,
    pub col_b: usize,
    /// Share of the entries of L in the smaller group (0..0.5), for reports.
    pub balance: f64,
}

/// The split of `sym`'s tree, or `None` when it has no two independent subtrees worth running
/// in parallel (a chain, or fewer than 10 % of the entries in the smaller group) or when its
/// supernodes are not postordered (checked on every pattern row).
pub(crate) fn find(sym: &SymbolicSupernodalCholesky<usize>) -> Option<TreeSplit> {
    let ns = sym.n_supernodes();
    if ns < 3 {
        return None;
    }
    let begin = sym.supernode_begin();
    let end = sym.supernode_end();
    let n = end[ns - 1];
    let mut sn_of_col = vec![0usize; n];
    for s in 0..ns {
        sn_of_col[begin[s]..end[s]].fill(s);
    }
    let pattern = |s: usize| {
        let p = sym.col_ptr_for_row_idx();
        &sym.row_idx()[p[s]..p[s + 1]]
    };
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); ns];
    let mut roots = Vec::new();
    for s in 0..ns {
        match pattern(s).first() {
            Some(&row) => children[sn_of_col[row]].push(s),
            None => roots.push(s),
        }
    }
    // the supernode whose children are split, and where the top starts
    let (kids, top) = if roots.len() >= 2 {
        (roots, ns)
    } else {
        let mut r = *roots.first()?;
        if r != ns - 1 {
            return None;
        }
        while children[r].len() == 1 {
            r = children[r][0];
        }
        (std::mem::take(&mut children[r]), r)
    };
    if kids.len() < 2 {
        return None;
    }
    let work = |s0: usize, s1: usize| sym.col_ptr_for_val()[s1] - sym.col_ptr_for_val()[s0];
    let below = work(0, top) as f64;
    // cut after child m: group one = supernodes 0..=kids[m]
    let (mut best, mut best_gap) = (0usize, f64::INFINITY);
    for &c in &kids[..kids.len() - 1] {
        let gap = (work(0, c + 1) as f64 - 0.5 * below).abs();
        if gap < best_gap {
            best = c + 1;
            best_gap = gap;
        }
    }
    let a = best;
    let col_a = begin[a];
    let col_b = if top < ns { begin[top] } else { n };
    // postorder check: group one touches only its rows and the top, group two only its own and
    // the top
    let ok_one = (0..a).all(|s| pattern(s).iter().all(|&r| r < col_a || r >= col_b));
    let ok_two = (a..top).all(|s| pattern(s).iter().all(|&r| r >= col_a));
    if !(ok_one && ok_two) {
        return None;
    }
    let total = work(0, ns) as f64;
    let balance = (work(0, a).min(work(a, top))) as f64 / total.max(1.0);
    if balance < 0.1 {
        return None;
    }
    Some(TreeSplit {
        a,
        b: top,
        col_a,
        col_b,
        balance,
    })
}
