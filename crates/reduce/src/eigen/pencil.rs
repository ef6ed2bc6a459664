//! The matrix pencil (K̄, M̄ = M_s ⊗ I₃): products, the shifted matrix K̄ − σM̄ and the node graph.

use faer::reborrow::ReborrowMut;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{MatMut, MatRef};
use rayon::prelude::*;

use super::EigenError;

/// Columns of X multiplied per pass over M_s in [`Pencil::apply_mass`].
const MASS_CHUNK: usize = 4;
/// Rows (nodes) of M_s X per parallel task in [`Pencil::apply_mass`].
const MASS_ROWS_PER_TASK: usize = 4096;
/// Columns of X multiplied per pass over K̄ in [`Pencil::apply_stiffness`].
const STIFFNESS_CHUNK: usize = 8;
/// Rows of K̄ X per parallel task in [`Pencil::apply_stiffness`].
const STIFFNESS_ROWS_PER_TASK: usize = 4096;

/// K̄ (3n×3n, both triangles) and the scalar mass M_s (n×n), interleaved DOFs.
pub(crate) struct Pencil<'a> {
    k: &'a SparseColMat<usize, f64>,
    m_s: &'a SparseColMat<usize, f64>,
}

impl<'a> Pencil<'a> {
    /// Wraps the two matrices (shapes already checked).
    pub(crate) fn new(k: &'a SparseColMat<usize, f64>, m_s: &'a SparseColMat<usize, f64>) -> Self {
        Self { k, m_s }
    }

    /// K̄ (3n×3n, N/m, both triangles).
    pub(crate) fn stiffness(&self) -> &'a SparseColMat<usize, f64> {
        self.k
    }

    /// The scalar mass M_s (n×n, kg).
    pub(crate) fn mass_scalar(&self) -> &'a SparseColMat<usize, f64> {
        self.m_s
    }

    /// Number of DOFs 3n.
    pub(crate) fn dofs(&self) -> usize {
        self.k.nrows()
    }

    /// Number of nodes n.
    pub(crate) fn nodes(&self) -> usize {
        self.m_s.nrows()
    }

    /// max_i K̄_ii / M̄_ii (rad²/s²): a Rayleigh quotient, so a lower bound of λ_max and in practice
    /// within a small factor of it. Used as the scale of the problem.
    pub(crate) fn diagonal_ratio_max(&self) -> f64 {
        let mut best = 0.0f64;
        for j in 0..self.dofs() {
            let kd = diag_entry(self.k, j);
            let md = diag_entry(self.m_s, j / 3);
            if md > 0.0 {
                best = best.max(kd / md);
            }
        }
        best
    }

    /// Y = M̄ X for a block X (3n×b).
    ///
    /// M_s is read once per [`MASS_CHUNK`] columns, whose rows are packed node by node
    /// (3 · chunk contiguous values), so that each entry of M_s meets contiguous data; each entry
    /// of Y is summed in the same order as a column-by-column product.
    pub(crate) fn apply_mass(&self, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
        let nc = x.ncols();
        let mut c0 = 0;
        while c0 < nc {
            let w = MASS_CHUNK.min(nc - c0);
            let xs = x.subcols(c0, w);
            let ys = y.rb_mut().subcols_mut(c0, w);
            match w {
                1 => self.apply_mass_chunk::<3>(xs, ys),
                2 => self.apply_mass_chunk::<6>(xs, ys),
                3 => self.apply_mass_chunk::<9>(xs, ys),
                _ => self.apply_mass_chunk::<12>(xs, ys),
            }
            c0 += w;
        }
    }

    /// Y = M̄ X for W/3 columns (W = 3 · columns, the packed row length).
    fn apply_mass_chunk<const W: usize>(&self, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
        let m = self.m_s.as_ref();
        let n = self.nodes();
        let w = W / 3;
        let mut xt = vec![[0.0f64; W]; n];
        for c in 0..w {
            let col = x.col(c);
            for (b, row) in xt.iter_mut().enumerate() {
                for d in 0..3 {
                    row[3 * c + d] = col[3 * b + d];
                }
            }
        }
        let mut yt = vec![[0.0f64; W]; n];
        // rows in chunks on rayon's threads: each row is summed in the same order on any count
        yt.par_chunks_mut(MASS_ROWS_PER_TASK)
            .enumerate()
            .for_each(|(task, rows)| {
                let a0 = task * MASS_ROWS_PER_TASK;
                for (la, out) in rows.iter_mut().enumerate() {
                    let a = a0 + la;
                    let mut acc = [0.0f64; W];
                    for (&b, &v) in m.row_idx_of_col_raw(a).iter().zip(m.val_of_col(a)) {
                        for (s, &xv) in acc.iter_mut().zip(&xt[b]) {
                            *s += v * xv;
                        }
                    }
                    *out = acc;
                }
            });
        for c in 0..w {
            let mut col = y.rb_mut().col_mut(c);
            for (a, row) in yt.iter().enumerate() {
                for d in 0..3 {
                    col[3 * a + d] = row[3 * c + d];
                }
            }
        }
    }

    /// Y = K̄ X for a block X (3n×b) (K̄ symmetric: column i is row i).
    ///
    /// K̄ is read once per [`STIFFNESS_CHUNK`] columns of X (packed row-major), and row ranges are
    /// shared among rayon's threads. Each entry is summed in the same order as a plain column-by-
    /// column product, so the result does not depend on the thread count.
    pub(crate) fn apply_stiffness(&self, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
        let k = self.k.as_ref();
        let nd = self.dofs();
        let nc = x.ncols();
        let mut c0 = 0;
        while c0 < nc {
            let w = STIFFNESS_CHUNK.min(nc - c0);
            let mut xt = vec![0.0; nd * w];
            for c in 0..w {
                let col = x.col(c0 + c);
                for i in 0..nd {
                    xt[i * w + c] = col[i];
                }
            }
            let mut yt = vec![0.0; nd * w];
            yt.par_chunks_mut(w * STIFFNESS_ROWS_PER_TASK)
                .enumerate()
                .for_each(|(task, out)| {
                    let r0 = task * STIFFNESS_ROWS_PER_TASK;
                    for (li, o) in out.chunks_mut(w).enumerate() {
                        let i = r0 + li;
                        let mut acc = [0.0f64; STIFFNESS_CHUNK];
                        for (&r, &v) in k.row_idx_of_col_raw(i).iter().zip(k.val_of_col(i)) {
                            let xr = &xt[r * w..r * w + w];
                            for (a, &xv) in acc.iter_mut().zip(xr) {
                                *a += v * xv;
                            }
                        }
                        o.copy_from_slice(&acc[..w]);
                    }
                });
            for c in 0..w {
                let mut col = y.rb_mut().col_mut(c0 + c);
                for i in 0..nd {
                    col[i] = yt[i * w + c];
                }
            }
            c0 += w;
        }
    }

    /// `|x_j|ᵀ |K̄| |x_j|` per column of X (3n×b), entry-wise absolute values (rad²/s² for M̄-unit
    /// columns): the rounding bound of each column's Rayleigh quotient ([`super::rigid::abs_quotients`]).
    pub(crate) fn abs_quotients(&self, x: MatRef<'_, f64>) -> Vec<f64> {
        super::rigid::abs_quotients(self.k, x)
    }

    /// Lower triangle of K̄ − σM̄ as one sparse matrix (patterns merged, duplicates summed).
    pub(crate) fn shifted_lower(&self, sigma: f64) -> SparseColMat<usize, f64> {
        self.shifted_lower_in_order(sigma, None)
    }

    /// Lower triangle of P (K̄ − σM̄) Pᵀ, `order = (fwd, inv)` with `fwd[k]` the DOF eliminated
    /// k-th and `inv` its inverse (`None`: P = I); patterns merged, duplicates summed, rows
    /// ascending. Built from both stored triangles of K̄, so no unpermuted copy is needed.
    pub(crate) fn shifted_lower_in_order(
        &self,
        sigma: f64,
        order: Option<(&[usize], &[usize])>,
    ) -> SparseColMat<usize, f64> {
        let k = self.k.as_ref();
        let m = self.m_s.as_ref();
        let nd = self.dofs();
        let mut col_ptr = Vec::with_capacity(nd + 1);
        let mut row_idx = Vec::with_capacity(k.compute_nnz() / 2 + nd);
        let mut val = Vec::with_capacity(k.compute_nnz() / 2 + nd);
        let mut buf: Vec<(usize, f64)> = Vec::new();
        col_ptr.push(0usize);
        let old = |j: usize| order.map_or(j, |(fwd, _)| fwd[j]);
        let new = |r: usize| order.map_or(r, |(_, inv)| inv[r]);
        for j in 0..nd {
            buf.clear();
            let jo = old(j);
            let (a, c) = (jo / 3, jo % 3);
            for (&r, &v) in k.row_idx_of_col_raw(jo).iter().zip(k.val_of_col(jo)) {
                let r = new(r);
                if r >= j {
                    buf.push((r, v));
                }
            }
            if sigma != 0.0 {
                for (&b, &v) in m.row_idx_of_col_raw(a).iter().zip(m.val_of_col(a)) {
                    let r = new(3 * b + c);
                    if r >= j {
                        buf.push((r, -sigma * v));
                    }
                }
            }
            buf.sort_unstable_by_key(|e| e.0);
            let mut last = usize::MAX;
            for &(r, v) in buf.iter() {
                if r == last {
                    *val.last_mut().expect("an entry was pushed") += v;
                } else {
                    row_idx.push(r);
                    val.push(v);
                    last = r;
                }
            }
            col_ptr.push(row_idx.len());
        }
        let symbolic = SymbolicSparseColMat::new_checked(nd, nd, col_ptr, None, row_idx);
        SparseColMat::new(symbolic, val)
    }

    /// Symmetric node adjacency (n×n, both triangles, sorted, diagonal included): nodes a and b are
    /// adjacent when K̄ or M_s couples any of their DOFs.
    pub(crate) fn node_graph(&self) -> SymbolicSparseColMat<usize> {
        let k = self.k.as_ref();
        let m = self.m_s.as_ref();
        let n = self.nodes();
        let mut mark = vec![usize::MAX; n];
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx: Vec<usize> = Vec::with_capacity(m.compute_nnz() + n);
        col_ptr.push(0);
        for a in 0..n {
            let start = row_idx.len();
            let mut push = |b: usize, row_idx: &mut Vec<usize>| {
                if mark[b] != a {
                    mark[b] = a;
                    row_idx.push(b);
                }
            };
            push(a, &mut row_idx);
            for c in 0..3 {
                for &r in k.row_idx_of_col_raw(3 * a + c) {
                    push(r / 3, &mut row_idx);
                }
            }
            for &b in m.row_idx_of_col_raw(a) {
                push(b, &mut row_idx);
            }
            row_idx[start..].sort_unstable();
            col_ptr.push(row_idx.len());
        }
        // make it structurally symmetric (K̄ and M_s should be; do not assume)
        symmetrise_pattern(n, &col_ptr, &row_idx)
    }
}

fn symmetrise_pattern(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> SymbolicSparseColMat<usize> {
    let mut cols: Vec<Vec<usize>> = (0..n)
        .map(|a| row_idx[col_ptr[a]..col_ptr[a + 1]].to_vec())
        .collect();
    let mut needs = false;
    for a in 0..n {
        for &b in &row_idx[col_ptr[a]..col_ptr[a + 1]] {
            if row_idx[col_ptr[b]..col_ptr[b + 1]]
                .binary_search(&a)
                .is_err()
            {
                cols[b].push(a);
                needs = true;
            }
        }
    }
    let mut ptr = Vec::with_capacity(n + 1);
    let mut idx = Vec::with_capacity(row_idx.len());
    ptr.push(0);
    for mut c in cols {
        if needs {
            c.sort_unstable();
            c.dedup();
        }
        idx.extend_from_slice(&c);
        ptr.push(idx.len());
    }
    SymbolicSparseColMat::new_checked(n, n, ptr, None, idx)
}

fn diag_entry(a: &SparseColMat<usize, f64>, j: usize) -> f64 {
    let a = a.as_ref();
    a.row_idx_of_col_raw(j)
        .iter()
        .zip(a.val_of_col(j))
        .filter(|(r, _)| **r == j)
        .map(|(_, &v)| v)
        .sum()
}

/// Checks that every stored value is finite; names the matrix and the entry otherwise.
pub(crate) fn check_finite(
    a: &SparseColMat<usize, f64>,
    name: &'static str,
) -> Result<(), EigenError> {
    let a = a.as_ref();
    for j in 0..a.ncols() {
        for (&r, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            if !v.is_finite() {
                return Err(EigenError::NonFinite {
                    matrix: name,
                    row: r,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Checks that the diagonal of M_s is positive (a necessary condition for SPD).
pub(crate) fn check_mass_diagonal(m_s: &SparseColMat<usize, f64>) -> Result<(), EigenError> {
    for a in 0..m_s.nrows() {
        let d = diag_entry(m_s, a);
        if d.is_nan() || d <= 0.0 {
            return Err(EigenError::MassNotPositive { node: a, value: d });
        }
    }
    Ok(())
}
