//! Nested-dissection fill-reducing ordering of the node graph (purely graph based).
//!
//! Recursive bisection: BFS level structures from a pseudo-peripheral node and then from the whole
//! far level (flatter fronts); the thinnest level in a balanced window is chosen, and the
//! separator is a minimum vertex cover (König) of the edges between it and a neighbouring level,
//! which is never wider than the level itself. Parts are numbered first,
//! the separator last; leaves of at most [`LEAF_NODES`] nodes are ordered with AMD.
//! Deterministic; each recursion level costs O(nnz), so O(nnz log n) overall.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

use super::shift_invert::FactorError;

/// Subgraphs with at most this many nodes are not bisected further (ordered with AMD).
const LEAF_NODES: usize = 128;

/// Most BFS passes spent looking for a pseudo-peripheral start node.
const PERIPHERAL_PASSES: usize = 6;

/// BFS passes started from the whole far level of the previous pass.
const FAR_LEVEL_PASSES: usize = 3;

/// Each side of a bisection keeps at least this fraction of the subgraph's nodes.
const MIN_SIDE_FRACTION: f64 = 0.35;

const UNSEEN: usize = usize::MAX;
const SEPARATOR: usize = usize::MAX - 1;
const NONE: usize = usize::MAX;

/// Nested-dissection order of a symmetric graph (CSC of both triangles; diagonal allowed).
/// Returns `fwd` with `fwd[k]` = the node eliminated k-th.
pub(crate) fn nested_dissection(
    graph: SymbolicSparseColMatRef<'_, usize>,
) -> Result<Vec<usize>, FactorError> {
    let n = graph.nrows();
    let g = Graph {
        ptr: graph.col_ptr(),
        idx: graph.row_idx(),
    };
    let mut work = Work {
        region: vec![UNSEEN; n],
        dist: vec![UNSEEN; n],
        local: vec![0; n],
    };
    let mut order = vec![UNSEEN; n];
    let mut stack: Vec<(Vec<usize>, usize)> = vec![((0..n).collect(), 0)];
    let mut next_id = 0usize;
    while let Some((verts, lo)) = stack.pop() {
        let id = next_id;
        next_id += 1;
        for &v in &verts {
            work.region[v] = id;
        }
        let out = &mut order[lo..lo + verts.len()];
        let split = if verts.len() <= LEAF_NODES {
            None
        } else {
            bisect(&g, &verts, id, &mut work)
        };
        match split {
            None => leaf_amd(&g, &verts, id, &mut work, out)?,
            Some(Split { a, b, sep }) => {
                out[a.len() + b.len()..].copy_from_slice(&sep);
                let lo_b = lo + a.len();
                stack.push((b, lo_b));
                stack.push((a, lo));
            }
        }
    }
    debug_assert!(order.iter().all(|&v| v != UNSEEN));
    Ok(order)
}

/// Entries of the Cholesky factor L (diagonal included) of a matrix with the symmetric pattern
/// `graph` (CSC, both triangles, diagonal allowed) eliminated in the order `fwd` (`fwd[k]` = node
/// eliminated k-th): the sum of the column counts of its elimination tree.
pub(crate) fn factor_nnz(
    graph: SymbolicSparseColMatRef<'_, usize>,
    fwd: &[usize],
) -> Result<usize, FactorError> {
    let n = graph.nrows();
    let mut inv = vec![0usize; n];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    // upper triangle of P G Pᵀ (strict), column j = later-eliminated node, rows sorted
    let mut count = vec![0usize; n + 1];
    for a in 0..n {
        for &b in graph.row_idx_of_col_raw(a) {
            let (pa, pb) = (inv[a], inv[b]);
            if pb < pa {
                count[pa + 1] += 1;
            }
        }
    }
    for j in 0..n {
        count[j + 1] += count[j];
    }
    let ptr = count.clone();
    let mut next = count;
    let mut idx = vec![0usize; ptr[n]];
    for a in 0..n {
        for &b in graph.row_idx_of_col_raw(a) {
            let (pa, pb) = (inv[a], inv[b]);
            if pb < pa {
                idx[next[pa]] = pb;
                next[pa] += 1;
            }
        }
    }
    for j in 0..n {
        idx[ptr[j]..ptr[j + 1]].sort_unstable();
    }
    let upper = faer::sparse::SymbolicSparseColMat::new_checked(n, n, ptr, None, idx);
    let mut etree = vec![0isize; n];
    let mut col_counts = vec![0usize; n];
    let mut mem = MemBuffer::try_new(
        faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky_scratch::<usize>(
            n,
            upper.compute_nnz(),
        ),
    )
    .map_err(|_| FactorError::Faer("out of memory (fill count)".into()))?;
    faer::sparse::linalg::cholesky::simplicial::prefactorize_symbolic_cholesky(
        &mut etree,
        &mut col_counts,
        upper.as_ref(),
        MemStack::new(&mut mem),
    );
    Ok(col_counts.iter().sum())
}

/// Adjacency lists of the node graph.
struct Graph<'a> {
    ptr: &'a [usize],
    idx: &'a [usize],
}

impl Graph<'_> {
    fn neighbours(&self, v: usize) -> &[usize] {
        &self.idx[self.ptr[v]..self.ptr[v + 1]]
    }
}

/// Scratch arrays indexed by node.
struct Work {
    /// Id of the subproblem the node currently belongs to.
    region: Vec<usize>,
    /// BFS level (UNSEEN outside a search).
    dist: Vec<usize>,
    /// Local index inside a leaf.
    local: Vec<usize>,
}

/// Two parts and the separator between them (no edge joins `a` and `b`).
struct Split {
    a: Vec<usize>,
    b: Vec<usize>,
    sep: Vec<usize>,
}

/// BFS inside region `id` from the level-0 set `starts`: returns the visit order and level starts (`levels[l]..levels[l+1]`).
fn bfs(g: &Graph<'_>, starts: &[usize], id: usize, w: &mut Work) -> (Vec<usize>, Vec<usize>) {
    let mut visit = starts.to_vec();
    let mut levels = vec![0];
    for &s in starts {
        w.dist[s] = 0;
    }
    let mut head = 0;
    let mut level = 0;
    while head < visit.len() {
        let end = visit.len();
        levels.push(end);
        for i in head..end {
            let v = visit[i];
            for &u in g.neighbours(v) {
                if w.region[u] == id && w.dist[u] == UNSEEN {
                    w.dist[u] = level + 1;
                    visit.push(u);
                }
            }
        }
        head = end;
        level += 1;
    }
    (visit, levels)
}

fn clear(visit: &[usize], w: &mut Work) {
    for &v in visit {
        w.dist[v] = UNSEEN;
    }
}

/// Level-structure bisection of `verts` (region `id`), or `None` if it is too shallow to split.
fn bisect(g: &Graph<'_>, verts: &[usize], id: usize, w: &mut Work) -> Option<Split> {
    let (mut visit, mut levels) = bfs(g, &verts[..1], id, w);
    if visit.len() < verts.len() {
        // disconnected: one component against the rest, no separator needed
        let b: Vec<usize> = verts
            .iter()
            .copied()
            .filter(|&v| w.dist[v] == UNSEEN)
            .collect();
        clear(&visit, w);
        return Some(Split {
            a: visit,
            b,
            sep: Vec::new(),
        });
    }
    // pseudo-peripheral start: restart from a min-degree node of the last level while the
    // eccentricity grows; then also try the whole far level as the start set (flatter fronts).
    // Keep the level structure with the thinnest balanced separator level.
    let width = |c: Option<(usize, usize)>| c.map_or(usize::MAX, |c| c.1);
    let mut starts = verts[..1].to_vec();
    let mut best = (choose_level(&levels), starts.clone());
    for pass in 0..=PERIPHERAL_PASSES {
        let last = &visit[levels[levels.len() - 2]..];
        let next = if pass < PERIPHERAL_PASSES {
            let degree = |v: usize| g.ptr[v + 1] - g.ptr[v];
            vec![*last
                .iter()
                .min_by_key(|&&v| (degree(v), v))
                .expect("a BFS level is never empty")]
        } else {
            last.to_vec()
        };
        clear(&visit, w);
        let (v2, l2) = bfs(g, &next, id, w);
        let grew = l2.len() > levels.len();
        (visit, levels, starts) = (v2, l2, next);
        let cand = choose_level(&levels);
        if width(cand) < width(best.0) {
            best = (cand, starts.clone());
        }
        if !grew && pass < PERIPHERAL_PASSES {
            // a few more passes, each from the far level of the previous one
            for _ in 0..FAR_LEVEL_PASSES {
                let last = visit[levels[levels.len() - 2]..].to_vec();
                clear(&visit, w);
                let (v2, l2) = bfs(g, &last, id, w);
                (visit, levels, starts) = (v2, l2, last);
                let cand = choose_level(&levels);
                if width(cand) < width(best.0) {
                    best = (cand, starts.clone());
                }
            }
            break;
        }
    }
    let Some((m, _)) = best.0 else {
        clear(&visit, w);
        return None;
    };
    if starts != best.1 {
        clear(&visit, w);
        (visit, levels) = bfs(g, &best.1, id, w);
    }
    // narrow the wide separator: a minimum vertex cover of the edges between two consecutive
    // levels separates everything up to the lower level from everything beyond the upper one
    let level = |l: usize| &visit[levels[l]..levels[l + 1]];
    let mut pick: Option<(usize, Vec<usize>)> = None;
    for lower in [m - 1, m] {
        let cover = min_vertex_cover(g, level(lower), level(lower + 1), id, w);
        if pick.as_ref().is_none_or(|(_, c)| cover.len() < c.len()) {
            pick = Some((lower, cover));
        }
    }
    let (lower, cover) = pick.expect("level m always has a successor");
    for &v in &cover {
        w.dist[v] = SEPARATOR;
    }
    let (mut a, mut b, mut sep) = (Vec::new(), Vec::new(), Vec::new());
    for &v in &visit {
        if w.dist[v] == SEPARATOR {
            sep.push(v);
        } else if w.dist[v] <= lower {
            a.push(v);
        } else {
            b.push(v);
        }
    }
    clear(&visit, w);
    if a.is_empty() || b.is_empty() {
        return None;
    }
    Some(Split { a, b, sep })
}

/// Minimum vertex cover (König, from a maximum matching) of the bipartite graph of edges between
/// BFS levels `xs` (level l) and `ys` (level l+1); `w.dist` holds the levels.
fn min_vertex_cover(
    g: &Graph<'_>,
    xs: &[usize],
    ys: &[usize],
    id: usize,
    w: &mut Work,
) -> Vec<usize> {
    let upper = w.dist[ys[0]];
    for (j, &y) in ys.iter().enumerate() {
        w.local[y] = j;
    }
    let adj: Vec<Vec<usize>> = xs
        .iter()
        .map(|&x| {
            g.neighbours(x)
                .iter()
                .filter(|&&u| w.region[u] == id && w.dist[u] == upper)
                .map(|&u| w.local[u])
                .collect()
        })
        .collect();
    let (p, q) = (xs.len(), ys.len());
    let mut match_x = vec![NONE; p];
    let mut match_y = vec![NONE; q];
    for x in 0..p {
        if let Some(&y) = adj[x].iter().find(|&&y| match_y[y] == NONE) {
            match_x[x] = y;
            match_y[y] = x;
        }
    }
    // augmenting paths (Kuhn), iterative DFS; frames are (x, next edge, y it was reached by)
    let mut seen = vec![NONE; q];
    let mut stack: Vec<(usize, usize, usize)> = Vec::new();
    for x0 in 0..p {
        if match_x[x0] != NONE || adj[x0].is_empty() {
            continue;
        }
        stack.clear();
        stack.push((x0, 0, NONE));
        while let Some(top) = stack.last_mut() {
            let x = top.0;
            if top.1 == adj[x].len() {
                stack.pop();
                continue;
            }
            let y = adj[x][top.1];
            top.1 += 1;
            if seen[y] == x0 {
                continue;
            }
            seen[y] = x0;
            if match_y[y] == NONE {
                let mut y_cur = y;
                for &(fx, _, via) in stack.iter().rev() {
                    match_x[fx] = y_cur;
                    match_y[y_cur] = fx;
                    y_cur = via;
                }
                break;
            }
            stack.push((match_y[y], 0, y));
        }
    }
    // König: Z = reachable from free X by alternating paths; cover = (X \ Z) ∪ (Y ∩ Z)
    let mut vis_x = vec![false; p];
    let mut vis_y = vec![false; q];
    let mut queue: Vec<usize> = (0..p).filter(|&x| match_x[x] == NONE).collect();
    for &x in &queue {
        vis_x[x] = true;
    }
    let mut head = 0;
    while head < queue.len() {
        let x = queue[head];
        head += 1;
        for &y in &adj[x] {
            if !vis_y[y] {
                vis_y[y] = true;
                let x2 = match_y[y];
                if x2 != NONE && !vis_x[x2] {
                    vis_x[x2] = true;
                    queue.push(x2);
                }
            }
        }
    }
    let mut cover: Vec<usize> = (0..p).filter(|&x| !vis_x[x]).map(|x| xs[x]).collect();
    cover.extend((0..q).filter(|&y| vis_y[y]).map(|y| ys[y]));
    cover
}

/// Separator level `(m, |L_m|)` of a level structure: the thinnest level leaving at least
/// [`MIN_SIDE_FRACTION`] of the nodes on each side, else the median level; `None` if too shallow.
fn choose_level(levels: &[usize]) -> Option<(usize, usize)> {
    let height = levels.len() - 1;
    if height < 3 {
        return None;
    }
    let total = levels[height];
    let min_side = (MIN_SIDE_FRACTION * total as f64) as usize;
    let mut best: Option<(usize, usize)> = None;
    for m in 1..height - 1 {
        let below = levels[m];
        let size = levels[m + 1] - levels[m];
        let above = total - levels[m + 1];
        if below >= min_side && above >= min_side && best.is_none_or(|(_, s)| size < s) {
            best = Some((m, size));
        }
    }
    best.or_else(|| {
        let m = (1..height - 1)
            .find(|&m| levels[m + 1] >= total / 2)
            .unwrap_or(height / 2);
        Some((m, levels[m + 1] - levels[m]))
    })
}

/// AMD on the subgraph induced by `verts`; writes the global node order into `out`.
fn leaf_amd(
    g: &Graph<'_>,
    verts: &[usize],
    id: usize,
    w: &mut Work,
    out: &mut [usize],
) -> Result<(), FactorError> {
    let nl = verts.len();
    for (i, &v) in verts.iter().enumerate() {
        w.local[v] = i;
    }
    let mut ptr = Vec::with_capacity(nl + 1);
    let mut idx = Vec::new();
    ptr.push(0);
    for &v in verts {
        let start = idx.len();
        idx.extend(
            g.neighbours(v)
                .iter()
                .filter(|&&u| w.region[u] == id)
                .map(|&u| w.local[u]),
        );
        idx[start..].sort_unstable();
        ptr.push(idx.len());
    }
    amd_labels(ptr, idx, verts, out, "nested dissection")
}

/// AMD order of a subgraph given as CSC adjacency (`ptr`, `idx`: local indices, both triangles,
/// rows sorted), written to `out` as the `labels` of the local nodes in elimination order;
/// `what` names the ordering in an out-of-memory error.
pub(crate) fn amd_labels(
    ptr: Vec<usize>,
    idx: Vec<usize>,
    labels: &[usize],
    out: &mut [usize],
    what: &str,
) -> Result<(), FactorError> {
    let nl = ptr.len() - 1;
    let nnz = idx.len();
    let sub = faer::sparse::SymbolicSparseColMat::new_checked(nl, nl, ptr, None, idx);
    let mut perm = vec![0usize; nl];
    let mut perm_inv = vec![0usize; nl];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(nl, nnz))
        .map_err(|_| FactorError::Faer(format!("out of memory ({what})")))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        sub.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))?;
    for (o, &p) in out.iter_mut().zip(&perm) {
        *o = labels[p];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 5-point grid graph nx × ny with diagonal, both triangles.
    fn grid(nx: usize, ny: usize) -> faer::sparse::SymbolicSparseColMat<usize> {
        let id = |i: usize, j: usize| i + nx * j;
        let mut ptr = vec![0];
        let mut idx = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let mut c = vec![id(i, j)];
                if i > 0 {
                    c.push(id(i - 1, j));
                }
                if i + 1 < nx {
                    c.push(id(i + 1, j));
                }
                if j > 0 {
                    c.push(id(i, j - 1));
                }
                if j + 1 < ny {
                    c.push(id(i, j + 1));
                }
                c.sort_unstable();
                idx.extend(c);
                ptr.push(idx.len());
            }
        }
        faer::sparse::SymbolicSparseColMat::new_checked(nx * ny, nx * ny, ptr, None, idx)
    }

    #[test]
    fn is_a_permutation_and_deterministic() {
        let g = grid(60, 45);
        let p = nested_dissection(g.as_ref()).unwrap_or_else(|_| panic!("ordering failed"));
        let mut seen = vec![false; p.len()];
        for &v in &p {
            assert!(!seen[v], "node {v} twice");
            seen[v] = true;
        }
        assert!(seen.iter().all(|&s| s));
        let q = nested_dissection(g.as_ref()).unwrap_or_else(|_| panic!("ordering failed"));
        assert_eq!(p, q);
    }

    #[test]
    fn factor_nnz_matches_faer_symbolic() {
        use faer::sparse::linalg::cholesky::{
            factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering,
        };
        use faer::sparse::linalg::SupernodalThreshold;
        let g = grid(40, 31);
        let n = g.nrows();
        let natural: Vec<usize> = (0..n).collect();
        let dissection =
            nested_dissection(g.as_ref()).unwrap_or_else(|_| panic!("ordering failed"));
        let mut counts = Vec::new();
        for order in [&natural, &dissection] {
            let mut inv = vec![0usize; n];
            for (k, &v) in order.iter().enumerate() {
                inv[v] = k;
            }
            let perm = faer::perm::PermRef::new_checked(order, &inv, n);
            let sym = factorize_symbolic_cholesky(
                g.as_ref(),
                faer::Side::Lower,
                SymmetricOrdering::Custom(perm),
                CholeskySymbolicParams {
                    supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("symbolic failed: {e:?}"));
            let ours =
                factor_nnz(g.as_ref(), order).unwrap_or_else(|_| panic!("fill count failed"));
            assert_eq!(ours, sym.len_val());
            counts.push(ours);
        }
        // a banded 40 × 31 grid fills its band; the dissection must do better
        assert!(counts[1] < counts[0], "fill {counts:?}");
    }
}
