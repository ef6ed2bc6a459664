//! Coarsening of one multigrid level: the strength graph between nodes (coordinate blocks),
//! their aggregation (Vaněk, Mandel & Brezina 1996: roots with wholly free neighbourhoods, then
//! attachment of the rest to the most strongly connected aggregate, then aggregates of what is
//! left), and the tentative prolongator: the near-null space (rigid-body modes) orthonormalised
//! on every aggregate, P̂ = blockdiag(Q_a), B_coarse = stack(R_a).

use super::csr::Csr;

/// The strong node-to-node connections of a level (compressed rows, no self-loops).
pub(crate) struct NodeGraph {
    /// Start of each node's neighbours in `adj` / `weight`.
    pub ptr: Vec<usize>,
    /// Strongly connected neighbours.
    pub adj: Vec<u32>,
    /// Connection strength ‖A_IJ‖_F / √(‖A_II‖_F ‖A_JJ‖_F).
    pub weight: Vec<f64>,
}

/// Strength graph of `a` whose unknowns are grouped into nodes (`blocks[i]..blocks[i+1]` are
/// node i's rows): I–J is strong if ‖A_IJ‖_F ≥ `theta` √(‖A_II‖_F ‖A_JJ‖_F).
pub(crate) fn strength(a: &Csr, blocks: &[usize], theta: f64) -> NodeGraph {
    let nodes = blocks.len() - 1;
    let mut node_of = vec![0u32; a.nrows];
    for i in 0..nodes {
        node_of[blocks[i]..blocks[i + 1]].fill(i as u32);
    }
    // squared Frobenius norms of every block row
    let mut marker = vec![usize::MAX; nodes];
    let mut acc = vec![0.0f64; nodes];
    let mut cols: Vec<u32> = Vec::new();
    let mut rows: Vec<Vec<(u32, f64)>> = Vec::with_capacity(nodes);
    let mut self_norm = vec![0.0f64; nodes];
    for i in 0..nodes {
        cols.clear();
        for r in blocks[i]..blocks[i + 1] {
            for k in a.ptr[r]..a.ptr[r + 1] {
                let j = node_of[a.idx[k] as usize] as usize;
                if marker[j] != i {
                    marker[j] = i;
                    acc[j] = 0.0;
                    cols.push(j as u32);
                }
                acc[j] += a.val[k] * a.val[k];
            }
        }
        let mut row = Vec::with_capacity(cols.len());
        for &j in &cols {
            let v = acc[j as usize].sqrt();
            if j as usize == i {
                self_norm[i] = v;
            } else {
                row.push((j, v));
            }
        }
        rows.push(row);
    }
    let mut ptr = Vec::with_capacity(nodes + 1);
    ptr.push(0);
    let (mut adj, mut weight) = (Vec::new(), Vec::new());
    for (i, row) in rows.into_iter().enumerate() {
        for (j, v) in row {
            let scale = (self_norm[i] * self_norm[j as usize]).sqrt();
            let w = if scale > 0.0 { v / scale } else { 0.0 };
            if w > 0.0 && w >= theta {
                adj.push(j);
                weight.push(w);
            }
        }
        ptr.push(adj.len());
    }
    NodeGraph { ptr, adj, weight }
}

/// Aggregates of the nodes of `g`: `(aggregate of each node, number of aggregates)`; every node
/// belongs to exactly one.
pub(crate) fn aggregate(g: &NodeGraph) -> (Vec<usize>, usize) {
    const FREE: usize = usize::MAX;
    let nodes = g.ptr.len() - 1;
    let mut agg = vec![FREE; nodes];
    let mut count = 0;
    let nbrs = |i: usize| g.ptr[i]..g.ptr[i + 1];
    // 1: roots whose neighbourhood is wholly free
    for i in 0..nodes {
        if agg[i] != FREE || g.adj[nbrs(i)].iter().any(|&j| agg[j as usize] != FREE) {
            continue;
        }
        agg[i] = count;
        for &j in &g.adj[nbrs(i)] {
            agg[j as usize] = count;
        }
        count += 1;
    }
    // 2: the rest joins the neighbouring phase-1 aggregate it is most strongly connected to
    let phase1 = agg.clone();
    for (i, a) in agg.iter_mut().enumerate() {
        if *a != FREE {
            continue;
        }
        let best = nbrs(i)
            .filter(|&k| phase1[g.adj[k] as usize] != FREE)
            .max_by(|&a, &b| g.weight[a].total_cmp(&g.weight[b]));
        if let Some(k) = best {
            *a = phase1[g.adj[k] as usize];
        }
    }
    // 3: what is left forms aggregates with its free neighbours
    for i in 0..nodes {
        if agg[i] != FREE {
            continue;
        }
        agg[i] = count;
        for &j in &g.adj[nbrs(i)] {
            if agg[j as usize] == FREE {
                agg[j as usize] = count;
            }
        }
        count += 1;
    }
    (agg, count)
}

/// The tentative prolongator of a level and the next level's near-null space.
pub(crate) struct Tentative {
    /// P̂ (fine unknowns × coarse unknowns), orthonormal columns.
    pub p: Csr,
    /// Near-null space of the coarse level (coarse unknowns × `nb`, row-major).
    pub coarse_null: Vec<f64>,
    /// Coarse node blocks (an aggregate's coarse unknowns are one node).
    pub coarse_blocks: Vec<usize>,
}

/// Relative norm below which an orthogonalised near-null-space column of an aggregate counts as
/// dependent (e.g. the rotation about the line through a two-node aggregate) and is dropped.
const RANK_TOL: f64 = 1e-9;

/// P̂ from the aggregates `agg` (of the nodes `blocks`) and the fine near-null space `null`
/// (fine unknowns × `nb`, row-major): per aggregate the thin QR B_a = Q_a R_a by modified
/// Gram–Schmidt (twice), dependent columns dropped.
pub(crate) fn tentative(
    blocks: &[usize],
    agg: &[usize],
    n_agg: usize,
    null: &[f64],
    nb: usize,
) -> Tentative {
    let nodes = blocks.len() - 1;
    let n = blocks[nodes];
    assert_eq!(
        null.len(),
        n * nb,
        "near-null space: {n} rows × {nb} expected"
    );
    // the unknowns of every aggregate
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n_agg];
    for i in 0..nodes {
        members[agg[i]].extend(blocks[i]..blocks[i + 1]);
    }
    let mut row_cols: Vec<(usize, usize)> = vec![(0, 0); n]; // (first coarse column, count)
    let mut q_rows: Vec<f64> = vec![0.0; n * nb];
    let mut coarse_null = Vec::new();
    let mut coarse_blocks = vec![0usize];
    let mut offset = 0;
    for rows in &members {
        let r = rows.len();
        // B_a column-major (r × nb)
        let mut b: Vec<f64> = Vec::with_capacity(r * nb);
        for c in 0..nb {
            b.extend(rows.iter().map(|&i| null[i * nb + c]));
        }
        let mut q: Vec<Vec<f64>> = Vec::new();
        let mut rmat: Vec<Vec<f64>> = Vec::new(); // rows of R (k × nb)
        for c in 0..nb {
            let mut v = b[c * r..(c + 1) * r].to_vec();
            let norm0 = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let mut coef = vec![0.0; q.len()];
            for _ in 0..2 {
                for (m, qm) in q.iter().enumerate() {
                    let d: f64 = qm.iter().zip(&v).map(|(a, b)| a * b).sum();
                    coef[m] += d;
                    v.iter_mut().zip(qm).for_each(|(x, y)| *x -= d * y);
                }
            }
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            for (m, cm) in coef.iter().enumerate() {
                rmat[m][c] = *cm;
            }
            if norm0 > 0.0 && norm > RANK_TOL * norm0 {
                v.iter_mut().for_each(|x| *x /= norm);
                q.push(v);
                let mut row = vec![0.0; nb];
                row[c] = norm;
                rmat.push(row);
            }
        }
        let k = q.len();
        for (l, &i) in rows.iter().enumerate() {
            row_cols[i] = (offset, k);
            for (m, qm) in q.iter().enumerate() {
                q_rows[i * nb + m] = qm[l];
            }
        }
        for row in &rmat {
            coarse_null.extend_from_slice(row);
        }
        offset += k;
        coarse_blocks.push(offset);
    }
    let mut ptr = Vec::with_capacity(n + 1);
    ptr.push(0);
    let (mut idx, mut val) = (Vec::new(), Vec::new());
    for (i, &(first, k)) in row_cols.iter().enumerate() {
        for m in 0..k {
            idx.push((first + m) as u32);
            val.push(q_rows[i * nb + m]);
        }
        ptr.push(idx.len());
    }
    Tentative {
        p: Csr {
            nrows: n,
            ncols: offset,
            ptr,
            idx,
            val,
        },
        coarse_null,
        coarse_blocks,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 1-D Laplacian of `n` scalar nodes.
    fn laplacian(n: usize) -> Csr {
        let mut ptr = vec![0];
        let (mut idx, mut val) = (Vec::new(), Vec::new());
        for i in 0..n {
            if i > 0 {
                idx.push(i as u32 - 1);
                val.push(-1.0);
            }
            idx.push(i as u32);
            val.push(2.0);
            if i + 1 < n {
                idx.push(i as u32 + 1);
                val.push(-1.0);
            }
            ptr.push(idx.len());
        }
        Csr {
            nrows: n,
            ncols: n,
            ptr,
            idx,
            val,
        }
    }

    #[test]
    fn every_node_is_aggregated_and_the_tentative_prolongator_reproduces_the_null_space() {
        let n = 10;
        let a = laplacian(n);
        let blocks: Vec<usize> = (0..=n).collect();
        let g = strength(&a, &blocks, 0.0);
        let (agg, count) = aggregate(&g);
        assert!(agg.iter().all(|&x| x < count));
        // chains aggregate in threes: 0-1-2 rooted at 0? roots at 0 (with 1), 2 (with 1 taken)…
        assert!(count >= n / 3 && count <= n / 2 + 1, "{count} aggregates");
        // null space: constant and linear
        let null: Vec<f64> = (0..n).flat_map(|i| [1.0, i as f64]).collect();
        let t = tentative(&blocks, &agg, count, &null, 2);
        // P̂ B_c = B
        let mut max_err = 0.0f64;
        for c in 0..2 {
            let bc: Vec<f64> = (0..t.p.ncols).map(|j| t.coarse_null[j * 2 + c]).collect();
            let mut y = vec![0.0; n];
            t.p.mul(&bc, &mut y);
            for i in 0..n {
                max_err = max_err.max((y[i] - null[i * 2 + c]).abs());
            }
        }
        assert!(max_err < 1e-12, "{max_err}");
        // orthonormal columns: P̂ᵀP̂ = I
        let ptp = t.p.transpose().matmul(&t.p);
        for i in 0..ptp.nrows {
            for k in ptp.ptr[i]..ptp.ptr[i + 1] {
                let e = if ptp.idx[k] as usize == i { 1.0 } else { 0.0 };
                assert!((ptp.val[k] - e).abs() < 1e-12);
            }
        }
    }
}
