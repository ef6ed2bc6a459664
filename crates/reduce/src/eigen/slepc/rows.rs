//! The block of rows of K̄ and M̄ = M_s ⊗ I₃ that one MPI rank hands to PETSc (CSR, global
//! column indices, sorted within each row).
//!
//! Rows are split by nodes, so a rank owns whole 3×3 node blocks: rank r of N owns the nodes
//! `⌊r·n/N⌋ .. ⌊(r+1)·n/N⌋` and their 3 DOFs each (interleaved order, docs/theory.md §1.1).

use faer::sparse::SparseColMat;

use super::library::PetscInt;
use super::SlepcError;

/// First and one-past-last node of `rank` among `size` ranks for `n` nodes.
pub(crate) fn node_range(n: usize, rank: usize, size: usize) -> (usize, usize) {
    (n * rank / size, n * (rank + 1) / size)
}

/// Local rows in PETSc's CSR form: `row_ptr` (local rows + 1), global `cols`, `vals`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CsrRows {
    /// Offsets into `cols`/`vals`, one per local row plus one.
    pub row_ptr: Vec<PetscInt>,
    /// Global column of each entry, ascending within a row.
    pub cols: Vec<PetscInt>,
    /// Entry values (K̄: N/m, M̄: kg).
    pub vals: Vec<f64>,
}

fn index(value: usize, what: &'static str) -> Result<PetscInt, SlepcError> {
    PetscInt::try_from(value).map_err(|_| SlepcError::IndexOverflow { what, value })
}

/// Rows `3·lo .. 3·hi` of the symmetric K̄ (both triangles stored in CSC, so column j is row j).
pub(crate) fn stiffness_rows(
    k: &SparseColMat<usize, f64>,
    (lo, hi): (usize, usize),
) -> Result<CsrRows, SlepcError> {
    index(k.ncols(), "DOFs")?;
    let (ptr, idx, val) = (k.col_ptr(), k.row_idx(), k.val());
    let mut out = CsrRows {
        row_ptr: vec![0],
        cols: Vec::new(),
        vals: Vec::new(),
    };
    let mut row: Vec<(usize, f64)> = Vec::new();
    for j in 3 * lo..3 * hi {
        row.clear();
        row.extend((ptr[j]..ptr[j + 1]).map(|p| (idx[p], val[p])));
        row.sort_unstable_by_key(|e| e.0);
        for &(c, v) in &row {
            out.cols.push(c as PetscInt);
            out.vals.push(v);
        }
        out.row_ptr.push(index(out.cols.len(), "local non-zeros")?);
    }
    Ok(out)
}

/// Rows `3·lo .. 3·hi` of M̄ = M_s ⊗ I₃ from the scalar mass M_s (n×n, symmetric, CSC).
pub(crate) fn mass_rows(
    m_s: &SparseColMat<usize, f64>,
    (lo, hi): (usize, usize),
) -> Result<CsrRows, SlepcError> {
    index(3 * m_s.ncols(), "DOFs")?;
    let (ptr, idx, val) = (m_s.col_ptr(), m_s.row_idx(), m_s.val());
    let mut out = CsrRows {
        row_ptr: vec![0],
        cols: Vec::new(),
        vals: Vec::new(),
    };
    let mut row: Vec<(usize, f64)> = Vec::new();
    for a in lo..hi {
        row.clear();
        row.extend((ptr[a]..ptr[a + 1]).map(|p| (idx[p], val[p])));
        row.sort_unstable_by_key(|e| e.0);
        for c in 0..3 {
            for &(b, v) in &row {
                out.cols.push((3 * b + c) as PetscInt);
                out.vals.push(v);
            }
            out.row_ptr.push(index(out.cols.len(), "local non-zeros")?);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    fn sym(n: usize, entries: &[(usize, usize, f64)]) -> SparseColMat<usize, f64> {
        let mut t = Vec::new();
        for &(i, j, v) in entries {
            t.push(Triplet::new(i, j, v));
            if i != j {
                t.push(Triplet::new(j, i, v));
            }
        }
        SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
    }

    #[test]
    fn node_ranges_cover_all_nodes_once() {
        for (n, size) in [(10, 3), (7, 2), (2, 2), (5, 1)] {
            let mut next = 0;
            for r in 0..size {
                let (lo, hi) = node_range(n, r, size);
                assert_eq!(lo, next);
                next = hi;
            }
            assert_eq!(next, n);
        }
    }

    /// The row blocks of all ranks, stacked, are the dense M̄ = M_s ⊗ I₃ and K̄.
    #[test]
    fn row_blocks_stack_to_the_matrices() {
        let m_s = sym(3, &[(0, 0, 2.0), (1, 1, 3.0), (2, 2, 4.0), (0, 2, 0.5)]);
        let k = sym(
            9,
            &[
                (0, 0, 5.0),
                (1, 1, 6.0),
                (8, 8, 7.0),
                (0, 8, -1.0),
                (3, 4, 2.5),
            ],
        );
        let mut dense_m = vec![vec![0.0; 9]; 9];
        let mut dense_k = vec![vec![0.0; 9]; 9];
        for rank in 0..2 {
            let range = node_range(3, rank, 2);
            for (rows, dense) in [
                (mass_rows(&m_s, range).unwrap(), &mut dense_m),
                (stiffness_rows(&k, range).unwrap(), &mut dense_k),
            ] {
                for local in 0..rows.row_ptr.len() - 1 {
                    let (a, b) = (
                        rows.row_ptr[local] as usize,
                        rows.row_ptr[local + 1] as usize,
                    );
                    assert!(rows.cols[a..b].windows(2).all(|w| w[0] < w[1]));
                    for p in a..b {
                        dense[3 * range.0 + local][rows.cols[p] as usize] = rows.vals[p];
                    }
                }
            }
        }
        for i in 0..9 {
            for j in 0..9 {
                let m = if i % 3 == j % 3 {
                    m_s.get(i / 3, j / 3).copied().unwrap_or(0.0)
                } else {
                    0.0
                };
                assert_eq!(dense_m[i][j], m, "M̄ ({i}, {j})");
                assert_eq!(dense_k[i][j], k.get(i, j).copied().unwrap_or(0.0));
            }
        }
    }
}
