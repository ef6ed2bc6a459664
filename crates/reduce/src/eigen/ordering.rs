//! Nested-dissection fill-reducing ordering of the node graph (purely graph based).
//!
//! Recursive bisection: a BFS level structure from a pseudo-peripheral node, a level near the
//! median (the thinnest one in a balanced window) taken as the vertex separator, refined by
//! moving separator nodes that touch only one side into that side. Parts are numbered first,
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

/// Each side of a bisection keeps at least this fraction of the subgraph's nodes.
const MIN_SIDE_FRACTION: f64 = 0.35;

const UNSEEN: usize = usize::MAX;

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

/// BFS inside region `id`: returns the visit order and level starts (`levels[l]..levels[l+1]`).
fn bfs(g: &Graph<'_>, start: usize, id: usize, w: &mut Work) -> (Vec<usize>, Vec<usize>) {
    let mut visit = vec![start];
    let mut levels = vec![0];
    w.dist[start] = 0;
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
    let (mut visit, mut levels) = bfs(g, verts[0], id, w);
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
    // eccentricity grows
    for _ in 0..PERIPHERAL_PASSES {
        let last = &visit[levels[levels.len() - 2]..];
        let degree = |v: usize| g.ptr[v + 1] - g.ptr[v];
        let start = *last
            .iter()
            .min_by_key(|&&v| (degree(v), v))
            .expect("a BFS level is never empty");
        clear(&visit, w);
        let (v2, l2) = bfs(g, start, id, w);
        let grew = l2.len() > levels.len();
        visit = v2;
        levels = l2;
        if !grew {
            break;
        }
    }
    let height = levels.len() - 1;
    if height < 3 {
        clear(&visit, w);
        return None;
    }
    let total = visit.len();
    let min_side = (MIN_SIDE_FRACTION * total as f64) as usize;
    // thinnest level with both sides at least min_side; else the median level
    let mut best: Option<(usize, usize)> = None;
    for m in 1..height - 1 {
        let below = levels[m];
        let size = levels[m + 1] - levels[m];
        let above = total - levels[m + 1];
        if below >= min_side && above >= min_side && best.is_none_or(|(_, s)| size < s) {
            best = Some((m, size));
        }
    }
    let m = match best {
        Some((m, _)) => m,
        None => (1..height - 1)
            .find(|&m| levels[m + 1] >= total / 2)
            .unwrap_or(height / 2),
    };
    // refine: a separator node with no neighbour beyond goes to A; then one with no neighbour
    // in (the enlarged) A goes to B. Each pass only moves nodes towards a side it leaves fixed.
    let sep_level = &visit[levels[m]..levels[m + 1]];
    for &v in sep_level {
        let touches_b = g
            .neighbours(v)
            .iter()
            .any(|&u| w.region[u] == id && w.dist[u] == m + 1);
        if !touches_b {
            w.dist[v] = m - 1;
        }
    }
    for &v in sep_level {
        if w.dist[v] != m {
            continue;
        }
        let touches_a = g
            .neighbours(v)
            .iter()
            .any(|&u| w.region[u] == id && w.dist[u] < m);
        if !touches_a {
            w.dist[v] = m + 1;
        }
    }
    let (mut a, mut b, mut sep) = (Vec::new(), Vec::new(), Vec::new());
    for &v in &visit {
        match w.dist[v].cmp(&m) {
            std::cmp::Ordering::Less => a.push(v),
            std::cmp::Ordering::Greater => b.push(v),
            std::cmp::Ordering::Equal => sep.push(v),
        }
    }
    clear(&visit, w);
    if a.is_empty() || b.is_empty() {
        return None;
    }
    Some(Split { a, b, sep })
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
    let nnz = idx.len();
    let sub = faer::sparse::SymbolicSparseColMat::new_checked(nl, nl, ptr, None, idx);
    let mut perm = vec![0usize; nl];
    let mut perm_inv = vec![0usize; nl];
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(nl, nnz))
        .map_err(|_| FactorError::Faer("out of memory (nested dissection)".into()))?;
    amd::order(
        &mut perm,
        &mut perm_inv,
        sub.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))?;
    for (o, &p) in out.iter_mut().zip(&perm) {
        *o = verts[p];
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
}
