//! Where a reduction's FE matrices come from: a mesh (Gmsh, Abaqus or Nastran; assembled here) or
//! external matrices (MatrixMarket or Abaqus `*MATRIX GENERATE` output, with a node CSV or an
//! Abaqus `.inp`, in any combination; [`super::external_files`]), plus added point masses and the
//! optional export of the matrices.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use flexbody_io::bdf::read_bdf_mesh;
use flexbody_io::inp_mesh::read_inp_mesh;
use flexbody_io::msh::read_msh;
use flexbody_io::Mesh;
use sha2::{Digest, Sha256};

use crate::assembly::{assemble, FeMatrices};
use crate::external::{
    add_point_mass, export_matrices, import_external, parse_added_mass, resolve_added_mass,
    AddedMass, CheckTolerances, DofMap, DofOrder, MassKind, StructureChecks,
};

use super::external_files::{
    check_label_order, read_matrix_file, read_nodes, InputError, MatrixFile, NodesRead,
};
use super::{Observer, ReduceError, ReduceRequest};

/// External matrices given instead of a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalInput {
    /// Mass matrix file: MatrixMarket coordinate (3n×3n) or Abaqus `*MATRIX GENERATE`
    /// coordinate output, told apart by the first line (`%%MatrixMarket` or not).
    pub mass: PathBuf,
    /// Stiffness matrix file, either format (independently of `mass`).
    pub stiffness: PathBuf,
    /// Node coordinates: a node CSV (`x,y,z`, optional label column) or an Abaqus `.inp`
    /// (`*Node`, `*Nset`), by the extension `.inp`.
    pub nodes: PathBuf,
    /// Node-set CSV files (`name,node[,weight]` or one set `node[,weight]` named after the
    /// file); nodes are labels when the nodes file has labels, else 0-based rows.
    pub node_sets: Vec<PathBuf>,
    /// DOF order of the MatrixMarket files (`None`: not given, interleaved). Abaqus
    /// coordinate files map by label and DOF.
    pub dof_order: Option<DofOrder>,
}

impl ExternalInput {
    fn files(&self) -> Vec<&Path> {
        let mut v = vec![
            self.mass.as_path(),
            self.stiffness.as_path(),
            self.nodes.as_path(),
        ];
        v.extend(self.node_sets.iter().map(PathBuf::as_path));
        v
    }
}

/// The FE problem of a reduction, whatever its source.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// Nodes and node sets (and, from a mesh, elements and surfaces).
    pub mesh: Mesh,
    /// M_s and K̄.
    pub fe: FeMatrices,
    /// SHA-256 of the source file(s) (concatenated bytes, in the order mesh | M, K, nodes, sets).
    pub sha256: String,
    /// Consistent or lumped mass.
    pub mass_kind: MassKind,
    /// Structure-check figures of external matrices.
    pub checks: Option<StructureChecks>,
    /// Point masses added with `--add-mass`.
    pub added_masses: Vec<AddedMass>,
    /// What of an Abaqus/Nastran input was not used (materials, boundary conditions, …).
    pub notes: Vec<String>,
    /// Node weights of the sets read with a weight column (as written, aligned with
    /// `mesh.node_sets[name]`).
    pub set_weights: BTreeMap<String, Vec<f64>>,
    /// External input files as `(role, "path (format)")`, for the summary; empty for a mesh.
    pub inputs: Vec<(String, String)>,
}

/// Read (and assemble, or import and check) the FE problem of `req`; apply added masses; export
/// the matrices if asked.
/// `obs` is told the steps (`read mesh`, `assemble M̄, K̄`).
pub fn load(
    req: &ReduceRequest,
    source_name: &str,
    obs: &dyn Observer,
) -> Result<Loaded, ReduceError> {
    let mut loaded = match &req.external {
        None => from_mesh(req, source_name, obs)?,
        Some(x) => from_matrices(x)?,
    };
    for spec in &req.added_masses {
        let err = |source| ReduceError::External {
            source_name: source_name.to_string(),
            source,
        };
        let (target, kg) = parse_added_mass(spec).map_err(err)?;
        let mesh = (!loaded.mesh.surfaces.is_empty()).then_some(&loaded.mesh);
        let added = resolve_added_mass(
            &target,
            kg,
            loaded.mesh.node_count(),
            &loaded.mesh.node_sets,
            &loaded.set_weights,
            mesh,
        )
        .map_err(err)?;
        loaded.fe.mass_scalar = add_point_mass(&loaded.fe.mass_scalar, &added);
        loaded.fe.mass += added.mass;
        loaded.added_masses.push(added);
    }
    if let Some(dir) = &req.export_matrices {
        export_matrices(dir, &loaded.fe, &loaded.mesh.nodes, &loaded.mesh.node_sets).map_err(
            |source| ReduceError::External {
                source_name: source_name.to_string(),
                source,
            },
        )?;
    }
    Ok(loaded)
}

/// The mesh format of a file, by its extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Gmsh MSH 4.1/2.2 (`.msh` and any other extension).
    Gmsh,
    /// Abaqus input file (`.inp`).
    Abaqus,
    /// Nastran bulk data (`.bdf`, `.nas`, `.dat`, `.fem`).
    Nastran,
}

impl MeshFormat {
    /// The format of `path` by its extension.
    pub fn of(path: &Path) -> MeshFormat {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "inp" => MeshFormat::Abaqus,
            "bdf" | "nas" | "dat" | "fem" => MeshFormat::Nastran,
            _ => MeshFormat::Gmsh,
        }
    }
}

/// Read the mesh at `path` in the format of its extension; returns the notes of what an
/// Abaqus/Nastran file holds that the mesh does not carry.
pub fn read_mesh(path: &Path) -> Result<(Mesh, Vec<String>), ReduceError> {
    Ok(match MeshFormat::of(path) {
        MeshFormat::Gmsh => (read_msh(path)?, Vec::new()),
        MeshFormat::Abaqus => {
            let m = read_inp_mesh(path)?;
            (m.mesh, m.notes)
        }
        MeshFormat::Nastran => {
            let m = read_bdf_mesh(path)?;
            (m.mesh, m.notes)
        }
    })
}

fn from_mesh(
    req: &ReduceRequest,
    source_name: &str,
    obs: &dyn Observer,
) -> Result<Loaded, ReduceError> {
    obs.step("read mesh");
    let (mut mesh, notes) = read_mesh(&req.mesh_path)?;
    if req.length_scale != 1.0 {
        mesh.scale(req.length_scale);
    }
    let sha256 = sha256_of(&[req.mesh_path.as_path()])?;
    obs.step("assemble M̄, K̄");
    let fe = assemble(&mesh, &req.materials).map_err(|source| ReduceError::Assembly {
        mesh: source_name.to_string(),
        source,
    })?;
    Ok(Loaded {
        mesh,
        fe,
        sha256,
        mass_kind: MassKind::Consistent,
        checks: None,
        added_masses: Vec::new(),
        notes,
        set_weights: BTreeMap::new(),
        inputs: Vec::new(),
    })
}

fn from_matrices(x: &ExternalInput) -> Result<Loaded, ReduceError> {
    let sha256 = sha256_of(&x.files())?;
    let nodes = read_nodes(&x.nodes, &x.node_sets)?;
    let mass = read_matrix_file(&x.mass)?;
    let stiffness = read_matrix_file(&x.stiffness)?;
    let indexed = |m: &MatrixFile| matches!(m, MatrixFile::MatrixMarket(_));
    if let (Some(order), false) = (x.dof_order, indexed(&mass) || indexed(&stiffness)) {
        return Err(InputError::DofOrderUnused {
            order: order.name(),
            mass: x.mass.display().to_string(),
            stiffness: x.stiffness.display().to_string(),
        }
        .into());
    }
    check_label_order(&nodes, &[(&x.mass, &mass), (&x.stiffness, &stiffness)])?;
    let inputs = describe_inputs(x, &nodes, &mass, &stiffness);
    let n = nodes.data.coords.len();
    let tags: Vec<i64> = match &nodes.data.labels {
        Some(l) => l.clone(),
        None => (0..n as i64).collect(),
    };
    let tol = CheckTolerances::default();
    let dof_map = DofMap::of_order(x.dof_order.unwrap_or_default(), n);
    let body = import_external(
        mass.entries(),
        stiffness.entries(),
        nodes.data,
        &dof_map,
        &tol,
    )
    .map_err(|source| ReduceError::ExternalInputs {
        inputs: inputs
            .iter()
            .map(|(role, what)| format!("{role} {what}"))
            .collect::<Vec<_>>()
            .join(", "),
        source,
    })?;
    let fe = body.fe_matrices();
    let mesh = Mesh {
        nodes: body.nodes.clone(),
        node_tags: tags,
        volumes: Vec::new(),
        surfaces: Vec::new(),
        node_sets: body.node_sets.clone(),
    };
    Ok(Loaded {
        mesh,
        fe,
        sha256,
        mass_kind: body.mass_kind,
        checks: Some(body.checks),
        added_masses: body.added_masses,
        notes: Vec::new(),
        set_weights: body.set_weights,
        inputs,
    })
}

/// `(role, "path (format)")` of every external input file.
fn describe_inputs(
    x: &ExternalInput,
    nodes: &NodesRead,
    mass: &MatrixFile,
    stiffness: &MatrixFile,
) -> Vec<(String, String)> {
    let order = |m: &MatrixFile| match (m, x.dof_order.unwrap_or_default()) {
        (MatrixFile::MatrixMarket(_), o) => format!(", {} DOFs", o.name()),
        _ => String::new(),
    };
    let mut v = vec![
        (
            "mass".to_string(),
            format!("{} ({}{})", x.mass.display(), mass.format(), order(mass)),
        ),
        (
            "stiffness".to_string(),
            format!(
                "{} ({}{})",
                x.stiffness.display(),
                stiffness.format(),
                order(stiffness)
            ),
        ),
        (
            "nodes".to_string(),
            format!("{} ({})", x.nodes.display(), nodes.format),
        ),
    ];
    for (p, how) in &nodes.set_files {
        v.push(("node sets".to_string(), format!("{} ({how})", p.display())));
    }
    v
}

fn sha256_of(paths: &[&Path]) -> Result<String, ReduceError> {
    let mut h = Sha256::new();
    for p in paths {
        let bytes = std::fs::read(p).map_err(|source| ReduceError::Io {
            path: p.display().to_string(),
            source,
        })?;
        h.update(&bytes);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}
