//! The offline pipeline behind `reduce`: mesh → M̄, K̄ → eigenmodes → body file.
//!
//! Library form so that tests, benchmarks and embedding code run exactly what the binary runs.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use faer::Mat;
use flexbody_io::body::{
    write_body, BasisKind, BodyError, BodyFile, BodyMesh, BodyMeta, ModeBasis, ModeRow,
    ReducedMatrices, RegionMaterial,
};
use flexbody_io::msh::{read_msh, MshError};
use flexbody_io::{topology, Mesh};
use sha2::{Digest, Sha256};

use crate::assembly::{assemble, AssemblyError};
use crate::eigen::{
    clamped_modes, free_free_modes, EigenError, EigenOptions, EigenProgress, Eigenmodes,
};
use crate::material::Materials;
use crate::reduced::{identity_defect, reduced_matrices};

/// Region name stored for volume elements that belong to no physical group.
pub const UNNAMED_REGION: &str = "default";

/// What to reduce and how.
#[derive(Debug, Clone)]
pub struct ReduceRequest {
    /// Input Gmsh mesh.
    pub mesh_path: PathBuf,
    /// Output body file.
    pub output: PathBuf,
    /// Elastic modes wanted.
    pub n_modes: usize,
    /// Materials per region.
    pub materials: Materials,
    /// Node set to clamp (clamped modes) or `None` (free-free modes).
    pub fix: Option<String>,
    /// Factor converting mesh coordinates to metres (1 for m, 1e-3 for mm).
    pub length_scale: f64,
    /// Convergence target of the shift-inverted Ritz pairs (`EigenOptions::tol`, default 1e-12).
    pub tol: f64,
    /// Threads for assembly and factorisation (0 = all).
    pub threads: usize,
}

/// Phase hooks for progress display (no-ops by default).
pub trait Observer: Sync {
    /// A phase starts.
    fn begin(&self, _phase: &'static str) {}
    /// Eigen-solver progress.
    fn eigen(&self, _p: EigenProgress) {}
    /// The phase ends.
    fn end(&self, _phase: &'static str, _time: Duration) {}
}

/// An observer that shows nothing.
pub struct Silent;
impl Observer for Silent {}

/// Everything `reduce` measured, for the summary table.
#[derive(Debug, Clone)]
pub struct ReduceOutcome {
    /// The mesh as read (after unit conversion).
    pub mesh: Mesh,
    /// Total mass ∑ M_s (kg) and volume (m³).
    pub mass: f64,
    /// Volume of the mesh (m³).
    pub volume: f64,
    /// Non-zeros of K̄.
    pub stiffness_nnz: usize,
    /// The eigen solution (vectors included).
    pub modes: Eigenmodes,
    /// max |ΨᵀM̄Ψ − I|.
    pub orthonormality_defect: f64,
    /// Timed phases in order.
    pub phases: Vec<(&'static str, Duration)>,
    /// Bytes written.
    pub file_size: u64,
}

/// Why a reduction failed. Each message names the file or entity and what to do.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    /// The mesh could not be read.
    #[error(transparent)]
    Mesh(#[from] MshError),
    /// A requested node set does not exist.
    #[error("node set '{name}' is not in {mesh}; node sets (physical surface groups) there: {available}")]
    UnknownNodeSet {
        /// The name asked for.
        name: String,
        /// Mesh file.
        mesh: String,
        /// Comma-separated names that exist.
        available: String,
    },
    /// Assembly failed (inverted element, bad material, …).
    #[error("{mesh}: {source}")]
    Assembly {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: AssemblyError,
    },
    /// The eigen solve failed.
    #[error("{mesh}: eigen solve failed: {source}")]
    Eigen {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: EigenError,
    },
    /// The body file could not be written.
    #[error(transparent)]
    Body(#[from] BodyError),
    /// Reading the mesh file for its checksum failed.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

/// Run the whole offline pipeline and write the body file.
pub fn reduce(req: &ReduceRequest, obs: &dyn Observer) -> Result<ReduceOutcome, ReduceError> {
    let mut phases = Vec::new();
    let mesh_name = req.mesh_path.display().to_string();
    let timed = |name: &'static str, phases: &mut Vec<(&'static str, Duration)>, t: Instant| {
        let d = t.elapsed();
        obs.end(name, d);
        phases.push((name, d));
    };

    obs.begin("read mesh");
    let t = Instant::now();
    let mut mesh = read_msh(&req.mesh_path)?;
    if req.length_scale != 1.0 {
        mesh.scale(req.length_scale);
    }
    let sha = sha256_of(&req.mesh_path)?;
    let fixed_nodes = match &req.fix {
        Some(name) => Some(node_set(&mesh, name, &mesh_name)?),
        None => None,
    };
    timed("read mesh", &mut phases, t);

    obs.begin("assemble");
    let t = Instant::now();
    let fe = assemble(&mesh, &req.materials).map_err(|source| ReduceError::Assembly {
        mesh: mesh_name.clone(),
        source,
    })?;
    timed("assemble", &mut phases, t);

    obs.begin("eigenmodes");
    let t = Instant::now();
    let progress = |p: EigenProgress| obs.eigen(p);
    let opts = EigenOptions {
        n_modes: req.n_modes,
        tol: req.tol,
        threads: req.threads,
        progress: Some(&progress),
        ..EigenOptions::default()
    };
    let modes = match &fixed_nodes {
        Some(nodes) => clamped_modes(&fe.stiffness, &fe.mass_scalar, nodes, &opts),
        None => free_free_modes(&fe.stiffness, &fe.mass_scalar, &opts),
    }
    .map_err(|source| ReduceError::Eigen {
        mesh: mesh_name.clone(),
        source,
    })?;
    timed("eigenmodes", &mut phases, t);

    obs.begin("reduced matrices");
    let t = Instant::now();
    let (m_red, k_red) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, modes.vectors.as_ref());
    let orthonormality_defect = identity_defect(m_red.as_ref());
    timed("reduced matrices", &mut phases, t);

    obs.begin("write body file");
    let t = Instant::now();
    let body = body_file(req, &mesh, &sha, &modes, &m_red, &k_red);
    let file_size = write_body(&req.output, &body)?;
    timed("write body file", &mut phases, t);

    Ok(ReduceOutcome {
        mass: fe.mass,
        volume: fe.volume,
        stiffness_nnz: fe.stiffness.compute_nnz(),
        mesh,
        modes,
        orthonormality_defect,
        phases,
        file_size,
    })
}

fn node_set(mesh: &Mesh, name: &str, mesh_name: &str) -> Result<Vec<u32>, ReduceError> {
    match mesh.node_sets.get(name) {
        Some(nodes) => Ok(nodes.clone()),
        None => Err(ReduceError::UnknownNodeSet {
            name: name.to_string(),
            mesh: mesh_name.to_string(),
            available: if mesh.node_sets.is_empty() {
                "none (add physical surface groups in gmsh)".to_string()
            } else {
                mesh.node_sets
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        }),
    }
}

fn sha256_of(path: &Path) -> Result<String, ReduceError> {
    let bytes = std::fs::read(path).map_err(|source| ReduceError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let digest = Sha256::digest(&bytes);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

fn row_major(a: &Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(a.nrows() * a.ncols());
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            v.push(a[(i, j)]);
        }
    }
    v
}

fn body_file(
    req: &ReduceRequest,
    mesh: &Mesh,
    sha: &str,
    modes: &Eigenmodes,
    m_red: &Mat<f64>,
    k_red: &Mat<f64>,
) -> BodyFile {
    let freqs = modes.frequencies_hz();
    let m = freqs.len();
    let mut elements: Vec<(flexbody_io::ElementKind, Vec<u32>)> = Vec::new();
    for block in &mesh.volumes {
        match elements.iter_mut().find(|(k, _)| *k == block.kind) {
            Some((_, conn)) => conn.extend_from_slice(&block.connectivity),
            None => elements.push((block.kind, block.connectivity.clone())),
        }
    }
    let materials = mesh
        .region_names()
        .into_iter()
        .map(|region| {
            let mat = req.materials.for_region(&region);
            RegionMaterial {
                // A volume in no physical group has the region name "" in the mesh.
                region: if region.is_empty() {
                    UNNAMED_REGION.to_string()
                } else {
                    region
                },
                youngs_modulus: mat.youngs_modulus,
                poisson_ratio: mat.poisson_ratio,
                density: mat.density,
            }
        })
        .collect();
    let clamped = req.fix.is_some();
    BodyFile {
        meta: BodyMeta {
            created_by: format!("flexbody-reduce {}", env!("CARGO_PKG_VERSION")),
            source_sha256: sha.to_string(),
            source_name: req
                .mesh_path
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| "mesh".to_string()),
        },
        mesh: BodyMesh {
            nodes: mesh.nodes.clone(),
            node_tags: mesh.node_tags.clone(),
            surface: topology::boundary_faces(mesh),
            elements,
            node_sets: mesh.node_sets.clone(),
        },
        materials,
        fe: None,
        modes: Some(ModeBasis {
            n_dofs: modes.vectors.nrows(),
            n_modes: m,
            basis: row_major(&modes.vectors),
            eigenvalues: modes.eigenvalues.clone(),
            frequencies_hz: freqs.clone(),
            residuals: modes.residuals.clone(),
            table: freqs
                .iter()
                .map(|&f| ModeRow {
                    kind: "elastic".to_string(),
                    interface: None,
                    dof: None,
                    freq_hz: f,
                })
                .collect(),
            basis_kind: if clamped {
                BasisKind::Clamped
            } else {
                BasisKind::FreeFree
            },
            fixed_node_set: req.fix.clone(),
            rigid_modes_removed: if clamped {
                0
            } else {
                modes.rigid_eigenvalues.len() as u32
            },
        }),
        reduced: Some(ReducedMatrices {
            m,
            mass: row_major(m_red),
            stiffness: row_major(k_red),
            damping: None,
        }),
    }
}
