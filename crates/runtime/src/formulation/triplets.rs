//! Entries of a sparse matrix under assembly: (row, column, value) triplets, duplicates summed
//! when the matrix is built. Bodies with thousands of coordinates (full-order formulations)
//! write their Newton matrices this way instead of as dense n×n blocks.

use nalgebra::DMatrix;

/// How a body's matrices are stored in the system's Newton matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Storage {
    /// Small dense blocks (rigid, reduced FFRF, GCMS): `mass`, `tangent` fill n×n matrices.
    Dense,
    /// Large sparse bodies (ffrf-full, acf): the system never forms an n×n dense matrix; it
    /// calls `mass_times` and `iteration_matrix` instead.
    Sparse,
}

/// Triplets (row, column, value) of a sparse matrix; the same position may appear repeatedly
/// (the values are summed).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Triplets {
    /// Row indices.
    pub rows: Vec<usize>,
    /// Column indices.
    pub cols: Vec<usize>,
    /// Values.
    pub vals: Vec<f64>,
}

impl Triplets {
    /// No entries.
    pub fn new() -> Triplets {
        Triplets::default()
    }

    /// Number of triplets (not of distinct positions).
    pub fn len(&self) -> usize {
        self.vals.len()
    }

    /// True if there are no entries.
    pub fn is_empty(&self) -> bool {
        self.vals.is_empty()
    }

    /// Removes every entry (keeps the capacity).
    pub fn clear(&mut self) {
        self.rows.clear();
        self.cols.clear();
        self.vals.clear();
    }

    /// Appends the entry (i, j, v) (zeros are skipped).
    #[inline]
    pub fn push(&mut self, i: usize, j: usize, v: f64) {
        if v != 0.0 {
            self.rows.push(i);
            self.cols.push(j);
            self.vals.push(v);
        }
    }

    /// Appends `scale · block` with its (0, 0) entry at (row, col); zeros are skipped.
    pub fn push_dense(&mut self, row: usize, col: usize, block: &DMatrix<f64>, scale: f64) {
        for j in 0..block.ncols() {
            for i in 0..block.nrows() {
                self.push(row + i, col + j, scale * block[(i, j)]);
            }
        }
    }

    /// Appends `scale · block[rows_of, cols_of]` scattered to the given global rows and
    /// columns (block is |rows_of| × |cols_of|).
    pub fn push_scattered(
        &mut self,
        rows_of: &[usize],
        cols_of: &[usize],
        block: &DMatrix<f64>,
        scale: f64,
    ) {
        assert_eq!(block.shape(), (rows_of.len(), cols_of.len()));
        for (j, &c) in cols_of.iter().enumerate() {
            for (i, &r) in rows_of.iter().enumerate() {
                self.push(r, c, scale * block[(i, j)]);
            }
        }
    }

    /// The entries as a dense `n × n` matrix (duplicates summed); for tests and small checks.
    pub fn to_dense(&self, nrows: usize, ncols: usize) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(nrows, ncols);
        for ((&i, &j), &v) in self.rows.iter().zip(&self.cols).zip(&self.vals) {
            m[(i, j)] += v;
        }
        m
    }
}
