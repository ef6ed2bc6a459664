//! The two constant matrices of a co-rotated body, stored for O(nnz) products: a scalar
//! matrix M (N×N) acting as M ⊗ I₃ on triplets (the mass M̄ = M_s ⊗ I₃ of ACF, M_G =
//! (Sᵀ M_s S) ⊗ I₃ of GCMS), and a 3×3-block sparse matrix K (3N×3N, interleaved triplets:
//! K̄ of ACF, K_G of GCMS) whose blocks can be rotated, A K_bc Aᵀ.

use flexbody_io::body::Csr;
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::formulation::Triplets;

/// A scalar N×N matrix in CSR form, applied as M ⊗ I₃ to triplet vectors (3N).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarMatrix {
    n: usize,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
}

impl ScalarMatrix {
    /// From a square CSR matrix; `what` names it in the error.
    pub fn from_csr(csr: &Csr, what: &str) -> Result<ScalarMatrix, String> {
        if csr.nrows != csr.ncols {
            return Err(format!(
                "{what} is {}×{}, expected a square matrix",
                csr.nrows, csr.ncols
            ));
        }
        Ok(ScalarMatrix {
            n: csr.nrows,
            indptr: csr.indptr.clone(),
            indices: csr.indices.clone(),
            data: csr.data.clone(),
        })
    }

    /// From a dense N×N matrix (every entry stored).
    pub fn from_dense(m: &DMatrix<f64>) -> ScalarMatrix {
        let n = m.nrows();
        let mut indptr = Vec::with_capacity(n + 1);
        let mut indices = Vec::with_capacity(n * n);
        let mut data = Vec::with_capacity(n * n);
        indptr.push(0);
        for i in 0..n {
            for j in 0..n {
                indices.push(j);
                data.push(m[(i, j)]);
            }
            indptr.push(indices.len());
        }
        ScalarMatrix {
            n,
            indptr,
            indices,
            data,
        }
    }

    /// Dimension N.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Row sums M 1 (N).
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.data[self.indptr[i]..self.indptr[i + 1]].iter().sum())
            .collect()
    }

    /// `out += scale · (M ⊗ I₃) x` (x, out: 3N).
    pub fn apply3(&self, x: &[f64], scale: f64, out: &mut [f64]) {
        for i in 0..self.n {
            let mut acc = Vector3::zeros();
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k];
                acc += Vector3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2]) * self.data[k];
            }
            for a in 0..3 {
                out[3 * i + a] += scale * acc[a];
            }
        }
    }

    /// `M x` for a scalar vector x (N).
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                (self.indptr[i]..self.indptr[i + 1])
                    .map(|k| self.data[k] * x[self.indices[k]])
                    .sum()
            })
            .collect()
    }

    /// Appends `scale · M ⊗ I₃` with triplet row/column 3b + a at `offset + 3b + a`.
    pub fn push3(&self, offset: usize, scale: f64, out: &mut Triplets) {
        for i in 0..self.n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k];
                for a in 0..3 {
                    out.push(offset + 3 * i + a, offset + 3 * j + a, scale * self.data[k]);
                }
            }
        }
    }

    /// `out += scale · M ⊗ I₃` (3N×3N dense).
    pub fn add_dense3(&self, scale: f64, out: &mut DMatrix<f64>) {
        for i in 0..self.n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k];
                for a in 0..3 {
                    out[(3 * i + a, 3 * j + a)] += scale * self.data[k];
                }
            }
        }
    }
}

/// A 3N×3N matrix stored as sparse 3×3 blocks (block CSR), interleaved triplet order.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockMatrix {
    n: usize,
    indptr: Vec<usize>,
    cols: Vec<usize>,
    blocks: Vec<Matrix3<f64>>,
}

impl BlockMatrix {
    /// From a 3N×3N CSR matrix (entries of one 3×3 block may be missing: they are zero).
    pub fn from_csr(csr: &Csr, what: &str) -> Result<BlockMatrix, String> {
        if csr.nrows != csr.ncols || !csr.nrows.is_multiple_of(3) {
            return Err(format!(
                "{what} is {}×{}, expected 3N×3N (three DOFs per node)",
                csr.nrows, csr.ncols
            ));
        }
        let n = csr.nrows / 3;
        let mut slot = vec![usize::MAX; n];
        let mut indptr = Vec::with_capacity(n + 1);
        let mut cols = Vec::new();
        let mut blocks: Vec<Matrix3<f64>> = Vec::new();
        indptr.push(0);
        for i in 0..n {
            let start = cols.len();
            for a in 0..3 {
                let r = 3 * i + a;
                for k in csr.indptr[r]..csr.indptr[r + 1] {
                    let c = csr.indices[k];
                    let j = c / 3;
                    if slot[j] == usize::MAX {
                        slot[j] = cols.len();
                        cols.push(j);
                        blocks.push(Matrix3::zeros());
                    }
                    blocks[slot[j]][(a, c % 3)] += csr.data[k];
                }
            }
            for &j in &cols[start..] {
                slot[j] = usize::MAX;
            }
            indptr.push(cols.len());
        }
        Ok(BlockMatrix {
            n,
            indptr,
            cols,
            blocks,
        })
    }

    /// From a dense 3N×3N matrix (every block stored).
    pub fn from_dense(m: &DMatrix<f64>) -> BlockMatrix {
        let n = m.nrows() / 3;
        let mut indptr = vec![0];
        let mut cols = Vec::with_capacity(n * n);
        let mut blocks = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                cols.push(j);
                blocks.push(m.fixed_view::<3, 3>(3 * i, 3 * j).into_owned());
            }
            indptr.push(cols.len());
        }
        BlockMatrix {
            n,
            indptr,
            cols,
            blocks,
        }
    }

    /// Number of block rows N.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// `out += scale · K x` (x, out: 3N).
    pub fn apply(&self, x: &[f64], scale: f64, out: &mut [f64]) {
        for i in 0..self.n {
            let mut acc = Vector3::zeros();
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.cols[k];
                acc += self.blocks[k] * Vector3::new(x[3 * j], x[3 * j + 1], x[3 * j + 2]);
            }
            for a in 0..3 {
                out[3 * i + a] += scale * acc[a];
            }
        }
    }

    /// Appends `scale · A_bd K A_bdᵀ` (every block rotated, A K_bc Aᵀ) at `offset`.
    pub fn push_rotated(&self, a: &Matrix3<f64>, offset: usize, scale: f64, out: &mut Triplets) {
        for i in 0..self.n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.cols[k];
                let b = a * self.blocks[k] * a.transpose();
                for r in 0..3 {
                    for c in 0..3 {
                        out.push(offset + 3 * i + r, offset + 3 * j + c, scale * b[(r, c)]);
                    }
                }
            }
        }
    }

    /// `out += scale · A_bd K A_bdᵀ` (3N×3N dense).
    pub fn add_dense_rotated(&self, a: &Matrix3<f64>, scale: f64, out: &mut DMatrix<f64>) {
        for i in 0..self.n {
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.cols[k];
                let b = a * self.blocks[k] * a.transpose() * scale;
                let mut v = out.fixed_view_mut::<3, 3>(3 * i, 3 * j);
                v += b;
            }
        }
    }
}
