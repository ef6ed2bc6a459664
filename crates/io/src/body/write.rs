//! Writing a body file: validate, write to a temporary file next to the output, rename.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use hdf5::{File, Group};

use super::error::BodyError;
use super::h5write::{array_attr, dataset_1d, dataset_2d, scalar_attr, str_attr, strings_1d};
use super::names::*;
use super::parts_write::write_parts;
use super::schema::*;
use super::validate::validate;

/// Writes `body` to `path` (HDF5, schema v1) and returns the file size in bytes.
///
/// The body is validated first (shapes, index ranges, finite values); an invalid body gives
/// [`BodyError::Invalid`] naming the dataset and nothing is written. The data go to a
/// temporary file `.<name>.tmp-<pid>-<n>` in the output's directory, which is renamed onto
/// `path` only when complete; on any error the temporary file is removed and `path` is
/// left as it was.
pub fn write_body(path: &Path, body: &BodyFile) -> Result<u64, BodyError> {
    validate(body).map_err(|p| BodyError::Invalid {
        dataset: p.dataset,
        reason: p.reason,
    })?;
    let tmp = temp_path(path)?;
    let result = write_then_rename(&tmp, path, body);
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Serial number of temporary files written by this process.
static TEMP_SERIAL: AtomicU64 = AtomicU64::new(0);

fn temp_path(path: &Path) -> Result<PathBuf, BodyError> {
    let name = path.file_name().ok_or_else(|| BodyError::Io {
        path: path.to_path_buf(),
        action: "cannot write a body file here (the output path has no file name)",
        source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
    })?;
    let serial = TEMP_SERIAL.fetch_add(1, Ordering::Relaxed);
    let tmp_name = format!(
        ".{}.tmp-{}-{serial}",
        name.to_string_lossy(),
        std::process::id()
    );
    Ok(path.with_file_name(tmp_name))
}

fn write_then_rename(tmp: &Path, path: &Path, body: &BodyFile) -> Result<u64, BodyError> {
    let h5 = |dataset: &str| {
        let dataset = dataset.to_string();
        move |source| BodyError::Hdf5 {
            path: path.to_path_buf(),
            dataset,
            source,
        }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(BodyError::Io {
                path: path.to_path_buf(),
                action: "cannot write the body file",
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("directory {} does not exist", dir.display()),
                ),
            });
        }
    }
    let file = crate::h5file::create(tmp).map_err(h5("/"))?;
    write_all(&file, body).map_err(|(dataset, source)| BodyError::Hdf5 {
        path: path.to_path_buf(),
        dataset,
        source,
    })?;
    file.flush().map_err(h5("/"))?;
    file.close().map_err(h5("/"))?;
    std::fs::rename(tmp, path).map_err(|source| BodyError::Io {
        path: path.to_path_buf(),
        action: "cannot move the finished body file into place",
        source,
    })?;
    let size = std::fs::metadata(path).map_err(|source| BodyError::Io {
        path: path.to_path_buf(),
        action: "cannot read the size of the written body file",
        source,
    })?;
    Ok(size.len())
}

/// An HDF5 failure with the path of the object being written.
pub(super) type WriteResult = Result<(), (String, hdf5::Error)>;

pub(super) fn at(dataset: impl Into<String>) -> impl FnOnce(hdf5::Error) -> (String, hdf5::Error) {
    let dataset = dataset.into();
    move |e| (dataset, e)
}

fn write_all(file: &File, body: &BodyFile) -> WriteResult {
    write_root(file, &body.meta)?;
    write_mesh(file, &body.mesh)?;
    write_materials(file, &body.materials)?;
    if let Some(fe) = &body.fe {
        write_fe(file, fe)?;
    }
    if let Some(modes) = &body.modes {
        write_modes(file, modes)?;
    }
    if let Some(reduced) = &body.reduced {
        write_reduced(file, reduced)?;
    }
    write_parts(file, body)
}

fn write_root(file: &File, meta: &BodyMeta) -> WriteResult {
    let strings = [
        (ATTR_FORMAT, FORMAT_NAME),
        (ATTR_UNITS, UNITS),
        (ATTR_DOF_ORDER, DOF_ORDER),
        (ATTR_CREATED_BY, meta.created_by.as_str()),
        (ATTR_SOURCE_SHA256, meta.source_sha256.as_str()),
        (ATTR_SOURCE_NAME, meta.source_name.as_str()),
    ];
    for (name, value) in strings {
        str_attr(file, name, value).map_err(at(format!("/@{name}")))?;
    }
    if let Some(kind) = &meta.mass_kind {
        str_attr(file, ATTR_MASS_KIND, kind).map_err(at(format!("/@{ATTR_MASS_KIND}")))?;
    }
    if !meta.added_masses.is_empty() {
        str_attr(file, ATTR_ADDED_MASSES, &meta.added_masses.join(";"))
            .map_err(at(format!("/@{ATTR_ADDED_MASSES}")))?;
    }
    if !meta.uses.is_empty() {
        str_attr(file, ATTR_USES, &meta.uses.join(",")).map_err(at(format!("/@{ATTR_USES}")))?;
    }
    scalar_attr(file, ATTR_VERSION, FORMAT_VERSION).map_err(at(format!("/@{ATTR_VERSION}")))
}

pub(super) fn create_group(
    parent: &Group,
    name: &str,
    abs: &str,
) -> Result<Group, (String, hdf5::Error)> {
    parent.create_group(name).map_err(at(abs))
}

fn write_mesh(file: &File, mesh: &BodyMesh) -> WriteResult {
    let g = create_group(file, MESH, "/mesh")?;
    let n = mesh.node_count();
    dataset_2d(&g, NODES, mesh.nodes.as_flattened(), n, 3, None).map_err(at("/mesh/nodes"))?;
    dataset_1d(&g, NODE_TAGS, &mesh.node_tags).map_err(at("/mesh/node_tags"))?;
    let t = mesh.surface.len();
    dataset_2d(&g, SURFACE, mesh.surface.as_flattened(), t, 3, None)
        .map_err(at("/mesh/surface"))?;
    let elements = create_group(&g, ELEMENTS, "/mesh/elements")?;
    for (kind, conn) in &mesh.elements {
        let k = kind.node_count();
        let abs = format!("/mesh/elements/{}", kind.name());
        dataset_2d(&elements, kind.name(), conn, conn.len() / k, k, None).map_err(at(abs))?;
    }
    let sets = create_group(&g, NODE_SETS, "/mesh/node_sets")?;
    for (name, set) in &mesh.node_sets {
        dataset_1d(&sets, name, set).map_err(at(format!("/mesh/node_sets/{name}")))?;
    }
    Ok(())
}

fn write_materials(file: &File, materials: &[RegionMaterial]) -> WriteResult {
    let g = create_group(file, MATERIAL, "/material")?;
    for mat in materials {
        let abs = format!("/material/{}", mat.region);
        let r = create_group(&g, &mat.region, &abs)?;
        for (name, value) in [
            (ATTR_E, mat.youngs_modulus),
            (ATTR_NU, mat.poisson_ratio),
            (ATTR_RHO, mat.density),
        ] {
            scalar_attr(&r, name, value).map_err(at(format!("{abs}@{name}")))?;
        }
    }
    Ok(())
}

fn to_u64(values: &[usize]) -> Vec<u64> {
    values.iter().map(|&v| v as u64).collect()
}

/// Writes `csr` as the CSR group `name` of `parent` (absolute path `parent_abs`, e.g. `/fe`).
pub(super) fn write_csr(parent: &Group, parent_abs: &str, name: &str, csr: &Csr) -> WriteResult {
    let abs = format!("{parent_abs}/{name}");
    let g = create_group(parent, name, &abs)?;
    array_attr(&g, ATTR_SHAPE, &[csr.nrows as u64, csr.ncols as u64])
        .map_err(at(format!("{abs}@{ATTR_SHAPE}")))?;
    dataset_1d(&g, INDPTR, &to_u64(&csr.indptr)).map_err(at(format!("{abs}/{INDPTR}")))?;
    dataset_1d(&g, INDICES, &to_u64(&csr.indices)).map_err(at(format!("{abs}/{INDICES}")))?;
    dataset_1d(&g, DATA, &csr.data).map_err(at(format!("{abs}/{DATA}")))?;
    Ok(())
}

fn write_fe(file: &File, fe: &FeMatrices) -> WriteResult {
    let g = create_group(file, FE, "/fe")?;
    str_attr(&g, ATTR_MASS_KIND, fe.mass_kind.as_str()).map_err(at("/fe@mass_kind"))?;
    write_csr(&g, "/fe", MASS_SCALAR, &fe.mass_scalar)?;
    write_csr(&g, "/fe", STIFFNESS, &fe.stiffness)
}

fn write_modes(file: &File, modes: &ModeBasis) -> WriteResult {
    let g = create_group(file, MODES, "/modes")?;
    let (rows, m) = (modes.n_dofs, modes.n_modes);
    dataset_2d(&g, BASIS, &modes.basis, rows, m, Some(BASIS_CHUNK_ROWS))
        .map_err(at("/modes/basis"))?;
    dataset_1d(&g, EIGENVALUES, &modes.eigenvalues).map_err(at("/modes/eigenvalues"))?;
    dataset_1d(&g, FREQUENCIES_HZ, &modes.frequencies_hz).map_err(at("/modes/frequencies_hz"))?;
    dataset_1d(&g, RESIDUALS, &modes.residuals).map_err(at("/modes/residuals"))?;
    write_table(&g, &modes.table)?;
    str_attr(&g, ATTR_BASIS_KIND, modes.basis_kind.as_str()).map_err(at("/modes@basis_kind"))?;
    if let Some(set) = &modes.fixed_node_set {
        str_attr(&g, ATTR_FIXED_NODE_SET, set).map_err(at("/modes@fixed_node_set"))?;
    }
    scalar_attr(&g, ATTR_RIGID_MODES_REMOVED, modes.rigid_modes_removed)
        .map_err(at("/modes@rigid_modes_removed"))?;
    if let Some(p) = &modes.factor_precision {
        str_attr(&g, ATTR_FACTOR_PRECISION, p).map_err(at("/modes@factor_precision"))?;
    }
    if let Some(cb) = &modes.craig_bampton {
        super::modes_cb::write_cb(&g, cb, m)?;
    }
    Ok(())
}

fn write_table(modes: &Group, table: &[ModeRow]) -> WriteResult {
    let g = create_group(modes, TABLE, "/modes/table")?;
    let kinds: Vec<&str> = table.iter().map(|r| r.kind.as_str()).collect();
    strings_1d(&g, TABLE_KIND, &kinds).map_err(at("/modes/table/kind"))?;
    let interfaces: Vec<&str> = table
        .iter()
        .map(|r| r.interface.as_deref().unwrap_or(""))
        .collect();
    strings_1d(&g, TABLE_INTERFACE, &interfaces).map_err(at("/modes/table/interface"))?;
    let dofs: Vec<i32> = table.iter().map(|r| r.dof.unwrap_or(-1)).collect();
    dataset_1d(&g, TABLE_DOF, &dofs).map_err(at("/modes/table/dof"))?;
    let freqs: Vec<f64> = table.iter().map(|r| r.freq_hz).collect();
    dataset_1d(&g, TABLE_FREQ_HZ, &freqs).map_err(at("/modes/table/freq_hz"))?;
    if table.iter().any(|r| r.label.is_some()) {
        let labels: Vec<&str> = table
            .iter()
            .map(|r| r.label.as_deref().unwrap_or(""))
            .collect();
        strings_1d(&g, TABLE_LABEL, &labels).map_err(at("/modes/table/label"))?;
    }
    Ok(())
}

fn write_reduced(file: &File, reduced: &ReducedMatrices) -> WriteResult {
    let g = create_group(file, REDUCED, "/reduced")?;
    let m = reduced.m;
    dataset_2d(&g, MASS, &reduced.mass, m, m, None).map_err(at("/reduced/mass"))?;
    dataset_2d(&g, STIFFNESS, &reduced.stiffness, m, m, None).map_err(at("/reduced/stiffness"))?;
    if let Some(d) = &reduced.damping {
        dataset_2d(&g, DAMPING, d, m, m, None).map_err(at("/reduced/damping"))?;
    }
    Ok(())
}
