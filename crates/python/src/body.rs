//! `flexbody.Body`: a body file read by `flexbody_io::body::read_body` (checked as the runtime
//! checks it), its datasets as NumPy arrays. Each array takes over the buffer the reader filled
//! (no copy) when the stored element type is NumPy's; index arrays stored as `usize` (CSR) are
//! converted to int64. The arrays are read-only: a body file is data, not state.

use std::collections::BTreeMap;
use std::path::PathBuf;

use flexbody_io::body::{
    read_body, BodyFile, FeMatrices, FfrfInvariantsData, InterfaceData, ModeBasis,
};
use numpy::{Element, PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;

/// A reduced flexible body file (docs/body-format.md) read into NumPy arrays.
///
/// Open one with `Body.open(path)`; `flexbody.reduce` returns one too (with `summary` set).
/// Units are SI; DOFs are interleaved (x0 y0 z0 x1 …), so row 3k + c of `modes` is
/// component c of node k.
#[pyclass(module = "flexbody", frozen, name = "Body")]
pub struct Body {
    /// Path of the body file.
    #[pyo3(get)]
    path: PathBuf,
    /// The `reduce` summary when the body was made by `flexbody.reduce`, else None.
    #[pyo3(get)]
    summary: Option<String>,
    /// Program that wrote the file (root attribute `created_by`).
    #[pyo3(get)]
    created_by: String,
    /// Formulations the file was made for (`uses`), e.g. ["ffrf"].
    #[pyo3(get)]
    uses: Vec<String>,
    /// SHA-256 of the source file(s).
    #[pyo3(get)]
    source_sha256: String,
    /// Name of the source (mesh path, or nodes file of external matrices).
    #[pyo3(get)]
    source_name: String,
    /// Node coordinates, (n, 3) float64 [m].
    #[pyo3(get)]
    nodes: Py<PyAny>,
    /// Node labels of the source file, (n,) int64.
    #[pyo3(get)]
    node_tags: Py<PyAny>,
    /// Boundary triangles for drawing, (t, 3) uint32 node indices.
    #[pyo3(get)]
    surface: Py<PyAny>,
    /// Volume elements by kind name ("tet10", …): (e, k) uint32 connectivity.
    #[pyo3(get)]
    elements: Py<PyDict>,
    /// Node sets by name: sorted unique uint32 node indices.
    #[pyo3(get)]
    node_sets: Py<PyDict>,
    /// Materials by region: {"E": Pa, "nu": -, "rho": kg/m³}.
    #[pyo3(get)]
    materials: Py<PyDict>,
    /// Interfaces by name: {"kind", "nodes", "weights", "reference_point" [m], "area" [m²],
    /// "weight_rule"}.
    #[pyo3(get)]
    interfaces: Py<PyDict>,
    /// The mode basis Ψ, (3n, m) float64 [1/√kg], or None (`--for acf` …).
    #[pyo3(get)]
    modes: Option<Py<PyAny>>,
    /// Eigenvalues of the stored columns, (m,) [1/s²], or None.
    #[pyo3(get)]
    eigenvalues: Option<Py<PyAny>>,
    /// Frequencies of the stored columns, (m,) [Hz], or None.
    #[pyo3(get)]
    frequencies: Option<Py<PyAny>>,
    /// Residual ‖K̄φ − λM̄φ‖/‖K̄φ‖ of each stored column, (m,), or None.
    #[pyo3(get)]
    residuals: Option<Py<PyAny>>,
    /// Kind of basis: "free-free", "clamped" or "craig-bampton", or None.
    #[pyo3(get)]
    basis_kind: Option<String>,
    /// Label of each stored column (what it is), or None.
    #[pyo3(get)]
    mode_labels: Option<Vec<String>>,
    /// Reduced matrices {"mass": (m, m), "stiffness": (m, m), "damping": (m, m) or None}, or None.
    #[pyo3(get)]
    reduced: Option<Py<PyDict>>,
    /// FFRF invariants (`/invariants/ffrf`): {"mass" [kg], "first_moment" (3,),
    /// "second_moment" (3, 3), "inertia" (3, 3), "phit_psi" (3, m), "x_psi" (9, m),
    /// "psi_psi" (9, m, m), "frame_origin" (3,)}, or None.
    #[pyo3(get)]
    invariants: Option<Py<PyDict>>,
    /// Lumped-mass FFRF invariants (`/invariants/ffrf_lumped`): the keys of `invariants` plus
    /// "lumping" and "nodal_masses" (n,) [kg], or None.
    #[pyo3(get)]
    invariants_lumped: Option<Py<PyDict>>,
    /// FE matrices (`/fe`) as CSR parts {"mass_scalar": (data, indices, indptr, shape),
    /// "stiffness": …, "mass_kind"}, or None (`scipy.sparse.csr_array(parts[:3], shape=parts[3])`).
    #[pyo3(get)]
    fe: Option<Py<PyDict>>,
}

#[pymethods]
impl Body {
    /// Read and check the body file at `path` (str or os.PathLike).
    ///
    /// Raises flexbody.BodyFileError with the reader's message (path, dataset, what to do).
    #[staticmethod]
    fn open(py: Python<'_>, path: PathBuf) -> PyResult<Body> {
        open_body(py, path, None)
    }

    /// Number of mesh nodes.
    #[getter]
    fn n_nodes(&self, py: Python<'_>) -> PyResult<usize> {
        self.nodes.bind(py).len()
    }

    /// Number of stored mode columns (0 without a basis).
    #[getter]
    fn n_modes(&self, py: Python<'_>) -> PyResult<usize> {
        match &self.frequencies {
            Some(f) => f.bind(py).len(),
            None => Ok(0),
        }
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "Body('{}', nodes={}, modes={}, uses={:?})",
            self.path.display(),
            self.n_nodes(py)?,
            self.n_modes(py)?,
            self.uses
        ))
    }
}

/// Reads the body file at `path` into a [`Body`]; `summary` is the `reduce` summary if any.
pub fn open_body(py: Python<'_>, path: PathBuf, summary: Option<String>) -> PyResult<Body> {
    let file = py.detach(|| read_body(&path)).map_err(errors::body_file)?;
    Body::from_file(py, path, summary, file)
}

impl Body {
    fn from_file(
        py: Python<'_>,
        path: PathBuf,
        summary: Option<String>,
        f: BodyFile,
    ) -> PyResult<Body> {
        let n = f.mesh.nodes.len();
        let t = f.mesh.surface.len();
        let mut elements = BTreeMap::new();
        for (kind, conn) in f.mesh.elements {
            let k = kind.node_count();
            let e = conn.len().checked_div(k).unwrap_or(0);
            elements.insert(kind.name().to_string(), array(py, conn, &[e, k])?);
        }
        let node_sets: BTreeMap<String, Py<PyAny>> = f
            .mesh
            .node_sets
            .into_iter()
            .map(|(name, v)| {
                let len = v.len();
                Ok((name, array(py, v, &[len])?))
            })
            .collect::<PyResult<_>>()?;
        let materials = PyDict::new(py);
        for m in &f.materials {
            let d = PyDict::new(py);
            d.set_item("E", m.youngs_modulus)?;
            d.set_item("nu", m.poisson_ratio)?;
            d.set_item("rho", m.density)?;
            materials.set_item(&m.region, d)?;
        }
        let modes = f.modes.map(|b| ModeArrays::new(py, b, n)).transpose()?;
        let reduced = match f.reduced {
            None => None,
            Some(r) => {
                let d = PyDict::new(py);
                d.set_item("mass", array(py, r.mass, &[r.m, r.m])?)?;
                d.set_item("stiffness", array(py, r.stiffness, &[r.m, r.m])?)?;
                let damping = r.damping.map(|c| array(py, c, &[r.m, r.m])).transpose()?;
                d.set_item("damping", damping)?;
                Some(d.unbind())
            }
        };
        let invariants = f
            .ffrf_invariants
            .map(|i| invariants_dict(py, i).map(Bound::unbind))
            .transpose()?;
        let invariants_lumped = match f.ffrf_lumped {
            None => None,
            Some(l) => {
                let d = invariants_dict(py, l.invariants)?;
                d.set_item("lumping", l.lumping)?;
                let len = l.nodal_masses.len();
                d.set_item("nodal_masses", array(py, l.nodal_masses, &[len])?)?;
                Some(d.unbind())
            }
        };
        let fe = f.fe.map(|m| fe_dict(py, m)).transpose()?;
        Ok(Body {
            path,
            summary,
            created_by: f.meta.created_by,
            uses: f.meta.uses,
            source_sha256: f.meta.source_sha256,
            source_name: f.meta.source_name,
            nodes: array(py, f.mesh.nodes.into_flattened(), &[n, 3])?,
            node_tags: array(py, f.mesh.node_tags, &[n])?,
            surface: array(py, f.mesh.surface.into_flattened(), &[t, 3])?,
            elements: dict_of(py, elements)?,
            node_sets: dict_of(py, node_sets)?,
            materials: materials.unbind(),
            interfaces: interfaces_dict(py, f.interfaces)?,
            basis_kind: modes.as_ref().map(|m| m.kind.clone()),
            mode_labels: modes.as_ref().map(|m| m.labels.clone()),
            eigenvalues: modes.as_ref().map(|m| m.eigenvalues.clone_ref(py)),
            frequencies: modes.as_ref().map(|m| m.frequencies.clone_ref(py)),
            residuals: modes.as_ref().map(|m| m.residuals.clone_ref(py)),
            modes: modes.map(|m| m.basis),
            reduced,
            invariants,
            invariants_lumped,
            fe,
        })
    }
}

/// The arrays of `/modes`.
struct ModeArrays {
    basis: Py<PyAny>,
    eigenvalues: Py<PyAny>,
    frequencies: Py<PyAny>,
    residuals: Py<PyAny>,
    kind: String,
    labels: Vec<String>,
}

impl ModeArrays {
    fn new(py: Python<'_>, b: ModeBasis, n_nodes: usize) -> PyResult<ModeArrays> {
        let m = b.n_modes;
        let labels = b
            .table
            .iter()
            .map(|row| row.label.clone().unwrap_or_else(|| row.kind.clone()))
            .collect();
        Ok(ModeArrays {
            basis: array(py, b.basis, &[3 * n_nodes, m])?,
            eigenvalues: array(py, b.eigenvalues, &[m])?,
            frequencies: array(py, b.frequencies_hz, &[m])?,
            residuals: array(py, b.residuals, &[m])?,
            kind: b.basis_kind.as_str().to_string(),
            labels,
        })
    }
}

fn invariants_dict<'py>(py: Python<'py>, i: FfrfInvariantsData) -> PyResult<Bound<'py, PyDict>> {
    let m = i.m;
    let d = PyDict::new(py);
    d.set_item("mass", i.mass)?;
    d.set_item("first_moment", array(py, i.first_moment, &[3])?)?;
    d.set_item("second_moment", array(py, i.second_moment, &[3, 3])?)?;
    d.set_item("inertia", array(py, i.inertia, &[3, 3])?)?;
    d.set_item("phit_psi", array(py, i.phit_psi, &[3, m])?)?;
    d.set_item("x_psi", array(py, i.x_psi, &[9, m])?)?;
    d.set_item("psi_psi", array(py, i.psi_psi, &[9, m, m])?)?;
    d.set_item("frame_origin", array(py, i.frame_origin.to_vec(), &[3])?)?;
    Ok(d)
}

fn interfaces_dict(py: Python<'_>, interfaces: Vec<InterfaceData>) -> PyResult<Py<PyDict>> {
    let out = PyDict::new(py);
    for i in interfaces {
        let d = PyDict::new(py);
        d.set_item("kind", i.kind.as_str())?;
        let k = i.nodes.len();
        d.set_item("nodes", array(py, i.nodes, &[k])?)?;
        d.set_item("weights", array(py, i.weights, &[k])?)?;
        d.set_item(
            "reference_point",
            array(py, i.reference_point.to_vec(), &[3])?,
        )?;
        d.set_item("area", i.area)?;
        d.set_item("weight_rule", i.weight_rule)?;
        out.set_item(i.name, d)?;
    }
    Ok(out.unbind())
}

fn fe_dict(py: Python<'_>, fe: FeMatrices) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    for (name, a) in [("mass_scalar", fe.mass_scalar), ("stiffness", fe.stiffness)] {
        let nnz = a.data.len();
        let rows = a.indptr.len();
        let to_i64 = |v: Vec<usize>| v.into_iter().map(|x| x as i64).collect::<Vec<i64>>();
        let parts = PyList::empty(py);
        parts.append(array(py, a.data, &[nnz])?)?;
        parts.append(array(py, to_i64(a.indices), &[nnz])?)?;
        parts.append(array(py, to_i64(a.indptr), &[rows])?)?;
        parts.append((a.nrows, a.ncols))?;
        d.set_item(name, parts.to_tuple())?;
    }
    d.set_item("mass_kind", fe.mass_kind.as_str())?;
    Ok(d.unbind())
}

fn dict_of(py: Python<'_>, map: BTreeMap<String, Py<PyAny>>) -> PyResult<Py<PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in map {
        d.set_item(k, v)?;
    }
    Ok(d.unbind())
}

/// A read-only NumPy array of `shape` that owns `data` (row-major; no copy).
pub fn array<T: Element>(py: Python<'_>, data: Vec<T>, shape: &[usize]) -> PyResult<Py<PyAny>> {
    let flat = PyArray1::from_vec(py, data);
    let shaped = flat.reshape(shape.to_vec())?;
    read_only(shaped.as_any())?;
    Ok(shaped.into_any().unbind())
}

/// Clears the WRITEABLE flag of a NumPy array.
pub fn read_only(a: &Bound<'_, PyAny>) -> PyResult<()> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(())
}
