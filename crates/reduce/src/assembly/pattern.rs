//! Sparsity patterns: node → element incidence, the scalar node-adjacency pattern of M_s and
//! its 3×3-block expansion for K̄.

use rayon::prelude::*;

use super::Elements;

/// Node → incident elements, CSR.
pub(super) struct Incidence {
    pub(super) ptr: Vec<usize>,
    pub(super) elements: Vec<u32>,
}

impl Incidence {
    pub(super) fn of(&self, node: usize) -> &[u32] {
        &self.elements[self.ptr[node]..self.ptr[node + 1]]
    }
}

pub(super) fn incidence(elements: &Elements, n: usize) -> Incidence {
    let mut ptr = vec![0usize; n + 1];
    for id in 0..elements.ids.len() {
        for &i in elements.nodes(id) {
            ptr[i as usize + 1] += 1;
        }
    }
    for i in 0..n {
        ptr[i + 1] += ptr[i];
    }
    let mut fill = ptr.clone();
    let mut list = vec![0u32; ptr[n]];
    for id in 0..elements.ids.len() {
        for &i in elements.nodes(id) {
            list[fill[i as usize]] = id as u32;
            fill[i as usize] += 1;
        }
    }
    Incidence {
        ptr,
        elements: list,
    }
}

/// Scalar CSC pattern (both triangles, sorted rows): column i holds every node sharing an
/// element with node i.
pub(super) fn node_pattern(
    elements: &Elements,
    incidence: &Incidence,
    n: usize,
) -> (Vec<usize>, Vec<usize>) {
    // per-thread marker: seen[j] == i + 1 once node j is recorded for column i
    let columns: Vec<Vec<u32>> = (0..n)
        .into_par_iter()
        .map_init(
            || vec![0u32; n],
            |seen, i| {
                let mut rows = Vec::new();
                for &id in incidence.of(i) {
                    for &j in elements.nodes(id as usize) {
                        if seen[j as usize] != i as u32 + 1 {
                            seen[j as usize] = i as u32 + 1;
                            rows.push(j);
                        }
                    }
                }
                rows.sort_unstable();
                rows
            },
        )
        .collect();
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    for c in &columns {
        col_ptr.push(col_ptr.last().unwrap() + c.len());
    }
    let mut row_idx = Vec::with_capacity(col_ptr[n]);
    for c in columns {
        row_idx.extend(c.iter().map(|&j| j as usize));
    }
    (col_ptr, row_idx)
}

/// 3×3-block expansion of the scalar pattern: column 3i+a holds rows 3j, 3j+1, 3j+2 for every
/// row j of scalar column i, so entry (3j+b, 3i+a) sits at 9·ptr[i] + 3·a·len_i + 3·p + b
/// (p = position of j in scalar column i).
pub(super) fn vector_pattern(col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n = col_ptr.len() - 1;
    let mut kptr = Vec::with_capacity(3 * n + 1);
    for i in 0..n {
        let len = col_ptr[i + 1] - col_ptr[i];
        for a in 0..3 {
            kptr.push(9 * col_ptr[i] + 3 * a * len);
        }
    }
    kptr.push(9 * col_ptr[n]);
    let mut krow = vec![0usize; 9 * row_idx.len()];
    // split the row array into the 9·len_i blocks of each scalar column, then fill in parallel
    let mut blocks = Vec::with_capacity(n);
    let mut rest = krow.as_mut_slice();
    for i in 0..n {
        let (head, tail) = rest.split_at_mut(9 * (col_ptr[i + 1] - col_ptr[i]));
        blocks.push((i, head));
        rest = tail;
    }
    blocks.into_par_iter().for_each(|(i, block)| {
        let rows = &row_idx[col_ptr[i]..col_ptr[i + 1]];
        for column in block.chunks_mut(3 * rows.len()) {
            for (dst, &j) in column.chunks_mut(3).zip(rows) {
                dst.copy_from_slice(&[3 * j, 3 * j + 1, 3 * j + 2]);
            }
        }
    });
    (kptr, krow)
}
