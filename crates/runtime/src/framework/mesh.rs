//! The dense data of a small mesh the reference path works on: the constant FE matrices M̄ and
//! K̄, the undeformed nodes, the interfaces and, where a formulation needs them, the mode basis
//! and the GCMS fields — read raw from a body file, nothing derived by the production code
//! (docs/theory.md §2.4).

use std::path::Path;

use flexbody_io::body::{BodyReader, Csr};
use nalgebra::DMatrix;

use crate::error::RuntimeError;

/// A node set with weights (Σ w = 1) and its reference point, mesh coordinates \[m\].
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceInterface {
    /// Name of the interface.
    pub name: String,
    /// Node indices (rows of `/mesh/nodes`).
    pub nodes: Vec<usize>,
    /// Weights, one per node.
    pub weights: Vec<f64>,
    /// Reference point \[m\], mesh coordinates.
    pub point: [f64; 3],
}

/// Dense M_s, K̄ and geometry of a small mesh (n nodes; everything in mesh coordinates).
#[derive(Debug, Clone)]
pub struct ReferenceMesh {
    /// Undeformed nodes \[m\] (mesh coordinates).
    pub nodes: Vec<[f64; 3]>,
    /// Scalar mass M_s (n×n) \[kg\]; M̄ = M_s ⊗ I₃.
    pub mass_scalar: DMatrix<f64>,
    /// K̄ (3n×3n) \[N/m\], interleaved.
    pub stiffness: DMatrix<f64>,
    /// Interfaces of the body file.
    pub interfaces: Vec<ReferenceInterface>,
    /// Mode basis Ψ (3n×m), if the file has one.
    pub modes: Option<DMatrix<f64>>,
    /// GCMS fields S (n×s), if the file has them.
    pub gcms_fields: Option<DMatrix<f64>>,
    /// Origin of the floating frame in mesh coordinates \[m\] (`/invariants/ffrf`, else 0).
    pub frame_origin: [f64; 3],
}

fn dense(c: &Csr) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(c.nrows, c.ncols);
    for i in 0..c.nrows {
        for k in c.indptr[i]..c.indptr[i + 1] {
            m[(i, c.indices[k])] += c.data[k];
        }
    }
    m
}

impl ReferenceMesh {
    /// Reads `/fe`, `/mesh`, `/interfaces`, `/modes` and `/invariants/gcms` of a body file made
    /// `--for ffrf-full` (and `ffrf`, `gcms` for those formulations). Errors name the file.
    pub fn from_body_file(path: &Path) -> Result<ReferenceMesh, RuntimeError> {
        let bad = |what: String| RuntimeError::Body {
            body: "reference".into(),
            what: format!("{}: {what}", path.display()),
        };
        let r = BodyReader::open(path)?;
        let fe = r.fe()?.ok_or_else(|| {
            bad(
                "no /fe matrices; the reference path needs M_s and K̄ (`reduce … --for ffrf-full`)"
                    .into(),
            )
        })?;
        let n = r.node_count()?;
        if n > 2000 {
            return Err(bad(format!(
                "{n} nodes; the reference path forms dense 3n×3n matrices and is meant for small meshes (≤ 2000 nodes)"
            )));
        }
        let idx: Vec<u32> = (0..n as u32).collect();
        let nodes = r.node_coordinates(&idx)?;
        let interfaces = r
            .interfaces()?
            .into_iter()
            .map(|f| ReferenceInterface {
                name: f.name,
                nodes: f.nodes.iter().map(|&i| i as usize).collect(),
                weights: f.weights,
                point: f.reference_point,
            })
            .collect();
        let modes = r
            .modes()?
            .map(|m| DMatrix::from_row_slice(3 * n, m.n_modes, &m.basis));
        let gcms_fields = r
            .gcms()?
            .map(|g| DMatrix::from_row_slice(g.n_nodes, g.n_fields, &g.fields));
        let frame_origin = r
            .ffrf_invariants()?
            .map(|i| i.frame_origin)
            .unwrap_or([0.0; 3]);
        Ok(ReferenceMesh {
            nodes,
            mass_scalar: dense(&fe.mass_scalar),
            stiffness: dense(&fe.stiffness),
            interfaces,
            modes,
            gcms_fields,
            frame_origin,
        })
    }

    /// Number of nodes n.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// M̄ v for a nodal field v (3n).
    pub fn mass_times(&self, v: &[f64]) -> Vec<f64> {
        let n = self.n_nodes();
        let mut out = vec![0.0; 3 * n];
        for i in 0..n {
            for j in 0..n {
                let m = self.mass_scalar[(i, j)];
                if m != 0.0 {
                    for a in 0..3 {
                        out[3 * i + a] += m * v[3 * j + a];
                    }
                }
            }
        }
        out
    }

    /// K̄ v for a nodal field v (3n).
    pub fn stiffness_times(&self, v: &[f64]) -> Vec<f64> {
        (&self.stiffness * nalgebra::DVector::from_column_slice(v))
            .as_slice()
            .to_vec()
    }

    /// Row sums sᵢ = (M_s 1)ᵢ \[kg\] (the nodal masses of Φtᵀ M̄).
    pub fn nodal_masses(&self) -> Vec<f64> {
        self.mass_scalar.row_iter().map(|r| r.sum()).collect()
    }

    /// The interface `name`, or an error listing the interfaces.
    pub fn interface(&self, name: &str) -> Result<&ReferenceInterface, String> {
        self.interfaces
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.interfaces.iter().map(|f| f.name.as_str()).collect();
                format!(
                    "'{name}' is not an interface of the reference mesh{}; interfaces: {}",
                    flexbody_io::spelling::did_you_mean(name, &names),
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                )
            })
    }
}
