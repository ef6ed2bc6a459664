//! Multilevel nested-dissection ordering of the node graph (METIS-style node bisection, pure Rust).
//!
//! Each bisection coarsens the subgraph by heavy-edge matching (vertex weight = fine nodes
//! merged, edge weight = fine edges merged) down to about [`COARSEST`] vertices, grows
//! [`INITIAL_TRIES`] greedy bisections there whose boundaries become vertex separators, keeps the
//! lightest after a vertex-separator Fiduccia–Mattheyses refinement, and refines the separator
//! again after each projection to a finer level. Parts are numbered first, the separator last;
//! subgraphs of at most [`LEAF_NODES`] nodes are ordered with AMD. Deterministic: a fixed-seed
//! generator drives the matching order and the growth seeds.

use std::collections::BinaryHeap;

use faer::sparse::SymbolicSparseColMatRef;

use super::rng::SplitMix64;
use super::shift_invert::FactorError;

/// Subgraphs with at most this many nodes are not bisected further (ordered with AMD).
const LEAF_NODES: usize = 200;

/// Coarsening stops at this many vertices.
const COARSEST: usize = 100;

/// Coarsening also stops when a level keeps more than this fraction of the vertices.
const STALL_RATIO: f64 = 0.9;

/// Greedy bisections grown on the coarsest graph; the lightest refined separator is kept.
const INITIAL_TRIES: usize = 4;

/// Subgraphs with at least this many nodes get [`MULTI_RUNS`] multilevel separators.
const MULTI_RUN_NODES: usize = 5000;

/// Multilevel separators computed for a large subgraph (from a shared partly coarsened graph).
const MULTI_RUNS: usize = 5;

/// Most refinement passes per level (a pass that does not lighten the separator ends it).
const REFINE_PASSES: usize = 3;

/// Heaviest part allowed, as a fraction of the subgraph's total vertex weight.
const MAX_PART_FRACTION: f64 = 0.6;

/// Most fruitless moves before a refinement pass gives up (also at most 2-3 × the separator size).
const LIMIT: usize = 100;

/// Fixed seed of the generator (same order on every run and platform).
const SEED: u64 = 0x005E_ED0F_0D15_5EC7;

/// `side` value of a separator vertex (parts are 0 and 1).
const SEP: u8 = 2;

const NONE: usize = usize::MAX;

/// Multilevel nested-dissection order of a symmetric graph (CSC of both triangles; diagonal
/// allowed). Returns `fwd` with `fwd[k]` = the node eliminated k-th.
pub(crate) fn multilevel_nested_dissection(
    graph: SymbolicSparseColMatRef<'_, usize>,
) -> Result<Vec<usize>, FactorError> {
    let n = graph.nrows();
    let mut ptr = Vec::with_capacity(n + 1);
    let mut adj = Vec::with_capacity(graph.compute_nnz());
    ptr.push(0);
    for v in 0..n {
        adj.extend(graph.row_idx_of_col_raw(v).iter().filter(|&&u| u != v));
        ptr.push(adj.len());
    }
    let root = Graph {
        ewgt: vec![1; adj.len()],
        vwgt: vec![1; n],
        ptr,
        adj,
    };
    let mut rng = SplitMix64::new(SEED);
    let mut order = vec![NONE; n];
    let mut stack = vec![(root, (0..n).collect::<Vec<usize>>(), 0usize)];
    while let Some((g, labels, lo)) = stack.pop() {
        let out = &mut order[lo..lo + g.n()];
        let side = if g.n() <= LEAF_NODES || g.adj.is_empty() {
            None
        } else {
            Some(separate(&g, &mut rng))
        };
        let Some(side) = side else {
            leaf_amd(&g, &labels, out)?;
            continue;
        };
        let pick = |s: u8| -> Vec<usize> { (0..g.n()).filter(|&v| side[v] == s).collect() };
        let (a, b, sep) = (pick(0), pick(1), pick(SEP));
        if a.is_empty() || b.is_empty() {
            // no useful split (nearly complete graph): minimum degree on the whole of it
            leaf_amd(&g, &labels, out)?;
            continue;
        }
        for (o, &v) in out[a.len() + b.len()..].iter_mut().zip(&sep) {
            *o = labels[v];
        }
        let child = |part: &[usize]| {
            (
                g.induced(part),
                part.iter().map(|&v| labels[v]).collect::<Vec<_>>(),
            )
        };
        let (gb, lb) = child(&b);
        let (ga, la) = child(&a);
        stack.push((gb, lb, lo + a.len()));
        stack.push((ga, la, lo));
    }
    debug_assert!(order.iter().all(|&v| v != NONE));
    Ok(order)
}

/// Weighted undirected graph in compressed adjacency form (no self loops).
struct Graph {
    ptr: Vec<usize>,
    adj: Vec<usize>,
    /// Edge weight: number of fine edges merged into it.
    ewgt: Vec<u32>,
    /// Vertex weight: number of fine nodes merged into it.
    vwgt: Vec<u32>,
}

impl Graph {
    fn n(&self) -> usize {
        self.vwgt.len()
    }

    fn neighbours(&self, v: usize) -> &[usize] {
        &self.adj[self.ptr[v]..self.ptr[v + 1]]
    }

    fn edge_weights(&self, v: usize) -> &[u32] {
        &self.ewgt[self.ptr[v]..self.ptr[v + 1]]
    }

    fn total_weight(&self) -> i64 {
        self.vwgt.iter().map(|&w| i64::from(w)).sum()
    }

    /// Subgraph induced by `verts` (vertex i of the result = `verts[i]`).
    fn induced(&self, verts: &[usize]) -> Graph {
        let mut local = vec![NONE; self.n()];
        for (i, &v) in verts.iter().enumerate() {
            local[v] = i;
        }
        let mut ptr = Vec::with_capacity(verts.len() + 1);
        let (mut adj, mut ewgt) = (Vec::new(), Vec::new());
        ptr.push(0);
        for &v in verts {
            for (&u, &w) in self.neighbours(v).iter().zip(self.edge_weights(v)) {
                if local[u] != NONE {
                    adj.push(local[u]);
                    ewgt.push(w);
                }
            }
            ptr.push(adj.len());
        }
        Graph {
            ptr,
            adj,
            ewgt,
            vwgt: verts.iter().map(|&v| self.vwgt[v]).collect(),
        }
    }
}

/// Vertex separator of `g`: `side[v]` is 0 or 1 (the two parts, never adjacent) or [`SEP`].
///
/// Graphs of at least [`MULTI_RUN_NODES`] vertices are first coarsened a few levels; the best of
/// [`MULTI_RUNS`] multilevel separators of that graph is then refined up to `g`.
fn separate(g: &Graph, rng: &mut SplitMix64) -> Vec<u8> {
    if g.n() < MULTI_RUN_NODES {
        return multilevel_separator(g, rng);
    }
    let (coarse, cmaps) = coarsen_levels(g, (g.n() / 30).max(COARSEST), 4, rng);
    let mid = coarse.last().unwrap_or(g);
    let mut best: Option<((i64, i64), Vec<u8>)> = None;
    for _ in 0..MULTI_RUNS {
        let side = multilevel_separator(mid, rng);
        let key = separator_key(mid, &side);
        if best.as_ref().is_none_or(|(k, _)| key < *k) {
            best = Some((key, side));
        }
    }
    let side = best.expect("at least one run").1;
    uncoarsen(g, &coarse, &cmaps, side)
}

/// One multilevel separator: coarsen to at most [`COARSEST`] vertices, separate there, refine
/// at every finer level.
fn multilevel_separator(g: &Graph, rng: &mut SplitMix64) -> Vec<u8> {
    let (coarse, cmaps) = coarsen_levels(g, (g.n() / 8).clamp(40, COARSEST), usize::MAX, rng);
    let side = initial_separator(coarse.last().unwrap_or(g), rng);
    uncoarsen(g, &coarse, &cmaps, side)
}

/// Coarsens `g` until at most `target` vertices remain, `max_levels` levels were made or matching
/// stalls. Returns the coarse graphs (level 1, 2, …) and the maps from each level to the next.
fn coarsen_levels(
    g: &Graph,
    target: usize,
    max_levels: usize,
    rng: &mut SplitMix64,
) -> (Vec<Graph>, Vec<Vec<usize>>) {
    let mut coarse: Vec<Graph> = Vec::new();
    let mut cmaps: Vec<Vec<usize>> = Vec::new();
    while coarse.len() < max_levels {
        let cur = coarse.last().unwrap_or(g);
        if cur.n() <= target {
            break;
        }
        let (next, cmap) = coarsen(cur, rng);
        if next.n() as f64 > STALL_RATIO * cur.n() as f64 {
            break;
        }
        coarse.push(next);
        cmaps.push(cmap);
    }
    (coarse, cmaps)
}

/// Projects the separator `side` of the coarsest level back to `g`, refining at every level.
fn uncoarsen(g: &Graph, coarse: &[Graph], cmaps: &[Vec<usize>], mut side: Vec<u8>) -> Vec<u8> {
    for level in (0..cmaps.len()).rev() {
        let fine = if level == 0 { g } else { &coarse[level - 1] };
        side = cmaps[level].iter().map(|&c| side[c]).collect();
        refine_separator(fine, &mut side, 0, REFINE_PASSES);
    }
    side
}

/// Comparison key of a separator: (its weight, part-weight difference).
fn separator_key(g: &Graph, side: &[u8]) -> (i64, i64) {
    let mut pw = [0i64; 3];
    for (v, &s) in side.iter().enumerate() {
        pw[s as usize] += i64::from(g.vwgt[v]);
    }
    (pw[2], (pw[0] - pw[1]).abs())
}

/// One level of heavy-edge matching: the coarse graph and the fine → coarse vertex map.
fn coarsen(g: &Graph, rng: &mut SplitMix64) -> (Graph, Vec<usize>) {
    let n = g.n();
    // visit in random order; cap merged weights so the coarsest graph stays balanced
    let mut visit: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        visit.swap(i, j);
    }
    let max_vwgt = ((1.5 * g.total_weight() as f64 / COARSEST as f64) as u32).max(1);
    let mut mate = vec![NONE; n];
    for &v in &visit {
        if mate[v] != NONE {
            continue;
        }
        let mut best = (NONE, 0u32);
        for (&u, &w) in g.neighbours(v).iter().zip(g.edge_weights(v)) {
            if mate[u] == NONE && w > best.1 && g.vwgt[v] + g.vwgt[u] <= max_vwgt {
                best = (u, w);
            }
        }
        let u = if best.0 == NONE { v } else { best.0 };
        mate[v] = u;
        mate[u] = v;
    }
    let mut cmap = vec![NONE; n];
    let mut reps = Vec::new();
    for v in 0..n {
        if cmap[v] == NONE {
            cmap[v] = reps.len();
            cmap[mate[v]] = reps.len();
            reps.push(v);
        }
    }
    let nc = reps.len();
    // merge the adjacency of each pair; `slot[c]` = position of coarse neighbour c in `adj`
    // (entries below the current list's start are stale from earlier vertices)
    let mut slot = vec![NONE; nc];
    let mut ptr = Vec::with_capacity(nc + 1);
    let (mut adj, mut ewgt) = (
        Vec::with_capacity(g.adj.len()),
        Vec::with_capacity(g.adj.len()),
    );
    let mut vwgt = Vec::with_capacity(nc);
    ptr.push(0);
    for (c, &v) in reps.iter().enumerate() {
        let start = adj.len();
        let pair = [v, mate[v]];
        let members = if mate[v] == v { &pair[..1] } else { &pair[..] };
        for &x in members {
            for (&u, &w) in g.neighbours(x).iter().zip(g.edge_weights(x)) {
                let cu = cmap[u];
                if cu == c {
                    continue;
                }
                if slot[cu] != NONE && slot[cu] >= start {
                    ewgt[slot[cu]] += w;
                } else {
                    slot[cu] = adj.len();
                    adj.push(cu);
                    ewgt.push(w);
                }
            }
        }
        vwgt.push(members.iter().map(|&x| g.vwgt[x]).sum());
        ptr.push(adj.len());
    }
    (
        Graph {
            ptr,
            adj,
            ewgt,
            vwgt,
        },
        cmap,
    )
}

/// Best of [`INITIAL_TRIES`] refined separators grown from random seeds on the coarsest graph.
fn initial_separator(g: &Graph, rng: &mut SplitMix64) -> Vec<u8> {
    let mut best: Option<((i64, i64), Vec<u8>)> = None;
    for _ in 0..INITIAL_TRIES {
        let seed = (rng.next_u64() % g.n() as u64) as usize;
        let mut side = grow_bisection(g, seed, rng);
        // the boundary vertices of both parts form a (wide) separator for the refinement to thin
        let boundary: Vec<usize> = (0..g.n())
            .filter(|&v| g.neighbours(v).iter().any(|&u| side[u] != side[v]))
            .collect();
        for v in boundary {
            side[v] = SEP;
        }
        refine_separator(g, &mut side, 1, 4);
        let key = separator_key(g, &side);
        if best.as_ref().is_none_or(|(k, _)| key < *k) {
            best = Some((key, side));
        }
    }
    best.expect("at least one try").1
}

/// Greedy graph-growing bisection: part 0 grows from `seed`, always absorbing the frontier vertex
/// that adds the least cut weight, until it holds half the weight. Returns `side` (0 or 1).
fn grow_bisection(g: &Graph, seed: usize, rng: &mut SplitMix64) -> Vec<u8> {
    let n = g.n();
    let half = g.total_weight() / 2;
    let mut side = vec![1u8; n];
    // to_part0[v] = edge weight from v to part 0; gain of absorbing v = 2·to_part0 − weighted degree
    let mut to_part0 = vec![0i64; n];
    let degree: Vec<i64> = (0..n)
        .map(|v| g.edge_weights(v).iter().map(|&w| i64::from(w)).sum())
        .collect();
    let mut heap: BinaryHeap<(i64, usize)> = BinaryHeap::new();
    let mut weight0 = 0i64;
    let mut next = Some(seed);
    while weight0 < half {
        let v = match next.take() {
            Some(v) => v,
            None => match pop_frontier(&mut heap, &side, &to_part0, &degree) {
                Some(v) => v,
                // disconnected: restart from a random vertex still in part 1
                None => {
                    let rest: Vec<usize> = (0..n).filter(|&v| side[v] == 1).collect();
                    rest[(rng.next_u64() % rest.len() as u64) as usize]
                }
            },
        };
        side[v] = 0;
        weight0 += i64::from(g.vwgt[v]);
        for (&u, &w) in g.neighbours(v).iter().zip(g.edge_weights(v)) {
            if side[u] == 1 {
                to_part0[u] += i64::from(w);
                heap.push((2 * to_part0[u] - degree[u], u));
            }
        }
    }
    side
}

/// Highest-gain vertex of part 1 on the frontier (lazy heap: stale entries are skipped).
fn pop_frontier(
    heap: &mut BinaryHeap<(i64, usize)>,
    side: &[u8],
    to_part0: &[i64],
    degree: &[i64],
) -> Option<usize> {
    while let Some((gain, v)) = heap.pop() {
        if side[v] == 1 && gain == 2 * to_part0[v] - degree[v] {
            return Some(v);
        }
    }
    None
}

/// Which moves a refinement pass may make.
#[derive(Clone, Copy)]
enum Moves {
    /// Separator vertices may move to either part (ties broken by the pass number's parity).
    TwoSided(usize),
    /// Separator vertices may only move into this part.
    Into(u8),
}

/// Vertex-separator Fiduccia–Mattheyses refinement: `two_sided` passes that move to either part,
/// then up to `one_sided` pairs of passes that move into one part at a time (the lighter first).
///
/// Moving separator vertex v to part `to` pulls its neighbours in the other part into the
/// separator; its gain is w(v) − w(those neighbours). A pass moves each vertex at most once, best
/// gain first, keeping both parts within [`MAX_PART_FRACTION`] of the weight, and rolls back to
/// the lightest separator seen (ties: the better balanced). Refinement stops at the first pass
/// (pair of passes) that does not lighten the separator.
fn refine_separator(g: &Graph, side: &mut [u8], two_sided: usize, one_sided: usize) {
    let n = g.n();
    let mut fm = NodeFm {
        g,
        max_part: (MAX_PART_FRACTION * g.total_weight() as f64) as i64,
        pw: [0; 3],
        part_weight: vec![[0i64; 2]; n],
        queued: vec![[i64::MIN; 2]; n],
        heaps: [BinaryHeap::new(), BinaryHeap::new()],
        locked: vec![false; n],
        moves: Vec::new(),
        pulled: Vec::new(),
    };
    for (v, &s) in side.iter().enumerate() {
        fm.pw[s as usize] += i64::from(g.vwgt[v]);
    }
    for pass in 0..two_sided {
        let before = fm.pw[2];
        fm.pass(side, Moves::TwoSided(pass));
        if fm.pw[2] >= before {
            break;
        }
    }
    for _ in 0..one_sided {
        let before = fm.pw[2];
        let lighter = u8::from(fm.pw[1] < fm.pw[0]);
        fm.pass(side, Moves::Into(lighter));
        fm.pass(side, Moves::Into(1 - lighter));
        if fm.pw[2] >= before {
            break;
        }
    }
}

/// Bookkeeping of a vertex-separator FM refinement.
struct NodeFm<'a> {
    g: &'a Graph,
    /// Heaviest part allowed.
    max_part: i64,
    /// Weights of part 0, part 1 and the separator.
    pw: [i64; 3],
    /// `part_weight[v][p]` = weight of the neighbours in part p of separator vertex v.
    part_weight: Vec<[i64; 2]>,
    /// `queued[v][to]` = highest gain of v queued for moving into `to` (`i64::MIN`: none).
    queued: Vec<[i64; 2]>,
    /// Lazy max-heaps of (gain, vertex) per target part.
    heaps: [BinaryHeap<(i64, usize)>; 2],
    /// Vertices moved in the current pass.
    locked: Vec<bool>,
    /// Moves of the current pass: (vertex, part it went to, end of its entries in `pulled`).
    moves: Vec<(usize, u8, usize)>,
    /// Vertices pulled into the separator by the moves, in order.
    pulled: Vec<usize>,
}

impl NodeFm<'_> {
    /// One FM pass, rolled back to its best state.
    fn pass(&mut self, side: &mut [u8], allowed: Moves) {
        let g = self.g;
        let sep: Vec<usize> = (0..g.n()).filter(|&v| side[v] == SEP).collect();
        if sep.is_empty() {
            return;
        }
        let (limit, patience) = match allowed {
            Moves::TwoSided(_) => ((2 * sep.len()).min(LIMIT), 2),
            Moves::Into(_) => ((3 * sep.len()).min(LIMIT), 3),
        };
        self.heaps[0].clear();
        self.heaps[1].clear();
        for &v in &sep {
            self.enter_separator(side, v, allowed);
        }
        let balance = |pw: &[i64; 3]| (pw[0] - pw[1]).abs();
        let mut best = ((self.pw[2], balance(&self.pw)), 0usize);
        self.moves.clear();
        self.pulled.clear();
        while let Some((to, v)) = self.choose(side, allowed) {
            let other = 1 - to;
            let wv = i64::from(g.vwgt[v]);
            self.locked[v] = true;
            side[v] = to;
            self.pw[2] -= wv;
            self.pw[to as usize] += wv;
            for &x in g.neighbours(v) {
                if side[x] == SEP {
                    self.part_weight[x][to as usize] += wv;
                }
            }
            for &u in g.neighbours(v) {
                if side[u] != other {
                    continue;
                }
                let wu = i64::from(g.vwgt[u]);
                side[u] = SEP;
                self.pw[other as usize] -= wu;
                self.pw[2] += wu;
                self.pulled.push(u);
                self.enter_separator(side, u, Moves::Into(to));
                // separator neighbours of u lost a neighbour in `other`: moving them to `to` gained
                for &x in g.neighbours(u) {
                    if side[x] == SEP && x != u {
                        self.part_weight[x][other as usize] -= wu;
                        self.requeue(x, to);
                    }
                }
            }
            self.moves.push((v, to, self.pulled.len()));
            let key = (self.pw[2], balance(&self.pw));
            if key < best.0 {
                best = (key, self.moves.len());
            } else {
                let idle = self.moves.len() - best.1;
                if idle > patience * limit || (idle > limit && 10 * self.pw[2] > 11 * best.0 .0) {
                    break;
                }
            }
        }
        // roll back the moves after the best state
        for i in (best.1..self.moves.len()).rev() {
            let (v, to, end) = self.moves[i];
            let begin = if i == 0 { 0 } else { self.moves[i - 1].2 };
            let other = 1 - to;
            for &u in &self.pulled[begin..end] {
                side[u] = other;
                self.pw[other as usize] += i64::from(g.vwgt[u]);
                self.pw[2] -= i64::from(g.vwgt[u]);
            }
            side[v] = SEP;
            self.pw[to as usize] -= i64::from(g.vwgt[v]);
            self.pw[2] += i64::from(g.vwgt[v]);
        }
        for &(v, _, _) in &self.moves {
            self.locked[v] = false;
        }
    }

    /// Next move (target part, vertex) allowed by `allowed` and the balance, if any.
    fn choose(&mut self, side: &[u8], allowed: Moves) -> Option<(u8, usize)> {
        let fits = |fm: &Self, to: u8, v: usize| {
            fm.pw[to as usize] + i64::from(fm.g.vwgt[v]) <= fm.max_part
        };
        match allowed {
            Moves::Into(to) => {
                let (_, v) = self.top(side, to)?;
                fits(self, to, v).then_some((to, v))
            }
            Moves::TwoSided(pass) => {
                let tops = [self.top(side, 0), self.top(side, 1)];
                let mut to = match (tops[0], tops[1]) {
                    (None, None) => return None,
                    (Some(_), None) => 0,
                    (None, Some(_)) => 1,
                    (Some((g0, _)), Some((g1, _))) => match g0.cmp(&g1) {
                        std::cmp::Ordering::Greater => 0,
                        std::cmp::Ordering::Less => 1,
                        std::cmp::Ordering::Equal => (pass % 2) as u8,
                    },
                };
                if !tops[to as usize].is_some_and(|(_, v)| fits(self, to, v)) {
                    to = 1 - to;
                }
                let (_, v) = tops[to as usize]?;
                fits(self, to, v).then_some((to, v))
            }
        }
    }

    /// Gain of moving separator vertex `v` to part `to`.
    fn gain(&self, v: usize, to: u8) -> i64 {
        i64::from(self.g.vwgt[v]) - self.part_weight[v][1 - to as usize]
    }

    /// `v` is (or just joined) the separator: count its neighbours per part and queue its
    /// `allowed` moves.
    fn enter_separator(&mut self, side: &[u8], v: usize, allowed: Moves) {
        let mut pw = [0i64; 2];
        for &u in self.g.neighbours(v) {
            if side[u] != SEP {
                pw[side[u] as usize] += i64::from(self.g.vwgt[u]);
            }
        }
        self.part_weight[v] = pw;
        self.queued[v] = [i64::MIN; 2];
        match allowed {
            Moves::TwoSided(_) => {
                self.requeue(v, 0);
                self.requeue(v, 1);
            }
            Moves::Into(to) => self.requeue(v, to),
        }
    }

    /// Queues `v`'s move to `to` if its gain rose above what is queued.
    fn requeue(&mut self, v: usize, to: u8) {
        if self.locked[v] {
            return;
        }
        let gain = self.gain(v, to);
        if gain > self.queued[v][to as usize] {
            self.queued[v][to as usize] = gain;
            self.heaps[to as usize].push((gain, v));
        }
    }

    /// Best valid move to `to`: skips vertices no longer in the separator or locked, re-queues
    /// entries whose gain fell.
    fn top(&mut self, side: &[u8], to: u8) -> Option<(i64, usize)> {
        let t = to as usize;
        while let Some(&(g, v)) = self.heaps[t].peek() {
            if side[v] != SEP || self.locked[v] {
                self.heaps[t].pop();
                continue;
            }
            let current = self.gain(v, to);
            if current != g {
                self.heaps[t].pop();
                if g == self.queued[v][t] {
                    self.queued[v][t] = current;
                    self.heaps[t].push((current, v));
                }
                continue;
            }
            return Some((g, v));
        }
        None
    }
}

/// AMD on a leaf subgraph; writes the global labels in elimination order into `out`.
fn leaf_amd(g: &Graph, labels: &[usize], out: &mut [usize]) -> Result<(), FactorError> {
    let n = g.n();
    let mut ptr = Vec::with_capacity(n + 1);
    let mut idx = Vec::with_capacity(g.adj.len());
    ptr.push(0);
    for v in 0..n {
        let start = idx.len();
        idx.extend_from_slice(g.neighbours(v));
        idx[start..].sort_unstable();
        ptr.push(idx.len());
    }
    super::ordering::amd_labels(ptr, idx, labels, out, "multilevel nested dissection")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eigen::ordering::factor_nnz;
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::amd;

    /// 27-point grid graph n × n × n (hexahedral-mesh node graph) with diagonal, both triangles.
    fn grid3(n: usize) -> faer::sparse::SymbolicSparseColMat<usize> {
        let id = |i: usize, j: usize, k: usize| i + n * (j + n * k);
        let mut ptr = vec![0];
        let mut idx = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    for kk in k.saturating_sub(1)..(k + 2).min(n) {
                        for jj in j.saturating_sub(1)..(j + 2).min(n) {
                            for ii in i.saturating_sub(1)..(i + 2).min(n) {
                                idx.push(id(ii, jj, kk));
                            }
                        }
                    }
                    ptr.push(idx.len());
                }
            }
        }
        let nn = n * n * n;
        faer::sparse::SymbolicSparseColMat::new_checked(nn, nn, ptr, None, idx)
    }

    fn order(g: &faer::sparse::SymbolicSparseColMat<usize>) -> Vec<usize> {
        multilevel_nested_dissection(g.as_ref()).unwrap_or_else(|_| panic!("ordering failed"))
    }

    fn node_amd(g: &faer::sparse::SymbolicSparseColMat<usize>) -> Vec<usize> {
        let n = g.nrows();
        let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
        let mut mem = MemBuffer::new(amd::order_scratch::<usize>(n, g.compute_nnz()));
        amd::order(
            &mut fwd,
            &mut inv,
            g.as_ref(),
            amd::Control::default(),
            MemStack::new(&mut mem),
        )
        .unwrap_or_else(|e| panic!("amd failed: {e:?}"));
        fwd
    }

    #[test]
    fn is_a_permutation_and_deterministic() {
        let g = grid3(14);
        let p = order(&g);
        let mut seen = vec![false; p.len()];
        for &v in &p {
            assert!(!seen[v], "node {v} twice");
            seen[v] = true;
        }
        assert!(seen.iter().all(|&s| s), "some node missing");
        assert_eq!(p, order(&g), "two runs differ");
    }

    #[test]
    fn disconnected_and_tiny_graphs_are_ordered() {
        // two separate 27-point grids side by side, plus the empty and a one-node graph
        let a = grid3(9);
        let n = a.nrows();
        let mut ptr = a.col_ptr().to_vec();
        let mut idx = a.row_idx().to_vec();
        let nnz = idx.len();
        for j in 0..n {
            ptr.push(nnz + a.col_ptr()[j + 1]);
        }
        idx.extend(a.row_idx().iter().map(|&r| r + n));
        let two = faer::sparse::SymbolicSparseColMat::new_checked(2 * n, 2 * n, ptr, None, idx);
        let mut p = order(&two);
        p.sort_unstable();
        assert_eq!(p, (0..2 * n).collect::<Vec<_>>());
        for m in [0usize, 1] {
            let g = faer::sparse::SymbolicSparseColMat::new_checked(
                m,
                m,
                (0..=m).collect(),
                None,
                (0..m).collect(),
            );
            assert_eq!(order(&g), (0..m).collect::<Vec<_>>());
        }
    }

    #[test]
    fn less_fill_than_node_amd_on_a_3d_grid() {
        let g = grid3(20);
        let fill_nd = factor_nnz(g.as_ref(), &order(&g)).unwrap_or_else(|_| panic!("fill"));
        let fill_amd = factor_nnz(g.as_ref(), &node_amd(&g)).unwrap_or_else(|_| panic!("fill"));
        println!("27-point 20³ grid: factor nnz multilevel ND {fill_nd}, node AMD {fill_amd}");
        // measured 1 435 374 against 2 014 181 (−29 %); demand a clear margin
        assert!(
            (fill_nd as f64) < 0.85 * fill_amd as f64,
            "fill {fill_nd} vs AMD {fill_amd}"
        );
    }
}
