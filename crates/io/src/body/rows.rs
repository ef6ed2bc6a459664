//! Selective reads of single nodes: coordinates and mode-basis rows of a few nodes, without
//! reading `/mesh/nodes` or `/modes/basis` whole (markers and node outputs of the runtime).

use super::error::BodyError;
use super::names::*;
use super::read::BodyReader;

impl BodyReader {
    /// Coordinates \[m\] of the given nodes (rows of `/mesh/nodes`); an index out of range is an
    /// error naming the node count.
    pub fn node_coordinates(&self, nodes: &[u32]) -> Result<Vec<[f64; 3]>, BodyError> {
        let n = self.node_count()?;
        let ctx = &self.ctx;
        let g = ctx.group(&self.file, MESH, "/mesh")?;
        let ds = ctx.dataset(&g, NODES, "/mesh/nodes")?;
        let mut out = Vec::with_capacity(nodes.len());
        for &i in nodes {
            let i = i as usize;
            if i >= n {
                return Err(ctx.bad(
                    "/mesh/nodes",
                    format!(
                        "has no node {i}: node indices are 0 … {}",
                        n.saturating_sub(1)
                    ),
                ));
            }
            let a = ds
                .read_slice_2d::<f64, _>((i..i + 1, 0..3))
                .map_err(ctx.h5("/mesh/nodes"))?;
            out.push([a[(0, 0)], a[(0, 1)], a[(0, 2)]]);
        }
        Ok(out)
    }

    /// Rows 3i, 3i+1, 3i+2 of the first `k` columns of `/modes/basis` for each node i: a
    /// (3·nodes.len()) × k row-major block \[per unit modal coordinate\].
    pub fn mode_rows(&self, nodes: &[u32], k: usize) -> Result<Vec<f64>, BodyError> {
        let ctx = &self.ctx;
        let g = ctx.group(&self.file, MODES, "/modes")?;
        let ds = ctx.dataset(&g, BASIS, "/modes/basis")?;
        let shape = ctx.shape(&ds, 2, "/modes/basis")?;
        let (n_dofs, m) = (shape[0], shape[1]);
        if k > m {
            return Err(BodyError::TooFewModes {
                path: self.path().to_path_buf(),
                requested: k,
                available: m,
            });
        }
        let mut out = Vec::with_capacity(3 * nodes.len() * k);
        if k == 0 {
            return Ok(out);
        }
        for &i in nodes {
            let r = 3 * i as usize;
            if r + 3 > n_dofs {
                return Err(ctx.bad(
                    "/modes/basis",
                    format!(
                        "has no rows for node {i}: {n_dofs} rows = {} nodes",
                        n_dofs / 3
                    ),
                ));
            }
            let a = ds
                .read_slice_2d::<f64, _>((r..r + 3, 0..k))
                .map_err(ctx.h5("/modes/basis"))?;
            out.extend(a.as_standard_layout().iter().copied());
        }
        Ok(out)
    }
}
