//! In-memory external matrices for `flexbody.reduce`: M̄, K̄ (scipy sparse or NumPy), node
//! positions and node sets are written by flexbody-io's own writers (MatrixMarket with 17
//! significant digits and node CSV, both read back bit for bit) into a temporary folder, which
//! `reduce` then reads as `--mass/--stiffness/--nodes/--node-sets` — so the structure checks,
//! DOF mapping and messages are those of the command line (docs/external-matrices.md).

use std::ffi::OsString;
use std::fmt::Write as _;
use std::path::PathBuf;

use flexbody_io::matrix_market::{write_matrix_market, CooMatrix, MmSymmetry};
use flexbody_io::nodes_csv::write_nodes_csv;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::errors::InputError;

/// The temporary files of one `reduce` call; removed when dropped.
pub struct MatrixFiles {
    dir: tempfile::TempDir,
    sets: Vec<PathBuf>,
}

/// The parts of an in-memory source, as given.
struct Parts<'py> {
    mass: Bound<'py, PyAny>,
    stiffness: Bound<'py, PyAny>,
    nodes: Bound<'py, PyAny>,
    node_sets: Option<Bound<'py, PyAny>>,
}

impl MatrixFiles {
    /// Writes the matrices, nodes and node sets of `source` (a tuple or dict, see
    /// `flexbody.reduce`) into a new temporary folder.
    pub fn write(source: &Bound<'_, PyAny>) -> PyResult<MatrixFiles> {
        let parts = parts(source)?;
        let dir = tempfile::Builder::new()
            .prefix("flexbody-matrices-")
            .tempdir()
            .map_err(|e| {
                InputError::new_err(format!(
                    "reduce: cannot make a temporary folder for the matrices: {e}"
                ))
            })?;
        let nodes = node_rows(&parts.nodes)?;
        for (what, m) in [("mass", &parts.mass), ("stiffness", &parts.stiffness)] {
            let coo = coo_of(what, m)?;
            let path = dir.path().join(format!("{what}.mtx"));
            write_matrix_market(
                &path,
                &coo,
                MmSymmetry::General,
                &[&format!("{what} matrix given to flexbody.reduce")],
            )
            .map_err(|e| InputError::new_err(e.to_string()))?;
        }
        write_nodes_csv(&dir.path().join("nodes.csv"), &nodes)
            .map_err(|e| InputError::new_err(e.to_string()))?;
        let mut sets = Vec::new();
        if let Some(s) = &parts.node_sets {
            sets = write_sets(dir.path(), s)?;
        }
        Ok(MatrixFiles { dir, sets })
    }

    /// The command-line arguments that name the files.
    pub fn arguments(&self) -> Vec<OsString> {
        let p = |name: &str| self.dir.path().join(name).into_os_string();
        let mut v = vec![
            "--mass".into(),
            p("mass.mtx"),
            "--stiffness".into(),
            p("stiffness.mtx"),
            "--nodes".into(),
            p("nodes.csv"),
        ];
        for s in &self.sets {
            v.push("--node-sets".into());
            v.push(s.clone().into_os_string());
        }
        v
    }
}

fn parts<'py>(source: &Bound<'py, PyAny>) -> PyResult<Parts<'py>> {
    let usage = "reduce: give the mesh path, or the matrices as (mass, stiffness, nodes), \
                 (mass, stiffness, nodes, node_sets) or a dict with the keys mass, stiffness, \
                 nodes and optionally node_sets";
    if let Ok(d) = source.cast::<PyDict>() {
        let known = ["mass", "stiffness", "nodes", "node_sets"];
        for k in d.keys() {
            let k: String = k.extract()?;
            if !known.contains(&k.as_str()) {
                return Err(InputError::new_err(format!(
                    "reduce: unknown key '{k}' in the matrices dict; valid keys: {}",
                    known.join(", ")
                )));
            }
        }
        let get = |k: &str| -> PyResult<Bound<'py, PyAny>> {
            d.get_item(k)?.ok_or_else(|| {
                InputError::new_err(format!("reduce: the matrices dict has no '{k}'; {usage}"))
            })
        };
        return Ok(Parts {
            mass: get("mass")?,
            stiffness: get("stiffness")?,
            nodes: get("nodes")?,
            node_sets: d.get_item("node_sets")?.filter(|v| !v.is_none()),
        });
    }
    let items: Vec<Bound<'py, PyAny>> = if let Ok(t) = source.cast::<PyTuple>() {
        t.iter().collect()
    } else if let Ok(l) = source.cast::<PyList>() {
        l.iter().collect()
    } else {
        return Err(InputError::new_err(format!(
            "{usage}; got {}",
            source.get_type().name()?
        )));
    };
    if !(3..=4).contains(&items.len()) {
        return Err(InputError::new_err(format!(
            "{usage}; got {} items",
            items.len()
        )));
    }
    let mut it = items.into_iter();
    Ok(Parts {
        mass: it.next().expect("checked length"),
        stiffness: it.next().expect("checked length"),
        nodes: it.next().expect("checked length"),
        node_sets: it.next().filter(|v| !v.is_none()),
    })
}

/// `np.ascontiguousarray(v, dtype)`.
fn contiguous<'py>(v: &Bound<'py, PyAny>, dtype: &str) -> PyResult<Bound<'py, PyAny>> {
    let np = v.py().import("numpy")?;
    let kw = PyDict::new(v.py());
    kw.set_item("dtype", dtype)?;
    np.call_method("ascontiguousarray", (v,), Some(&kw))
}

/// A 3n×3n matrix as coordinate entries: scipy sparse (anything with `tocoo`) or a 2-D array.
/// Non-finite entries are refused here, with the matrix position as given.
fn coo_of(what: &str, m: &Bound<'_, PyAny>) -> PyResult<CooMatrix> {
    let coo = if m.hasattr("tocoo")? {
        let c = m.call_method0("tocoo")?;
        let (nrows, ncols): (usize, usize) = c.getattr("shape")?.extract()?;
        let rows = contiguous(&c.getattr("row")?, "int64")?;
        let cols = contiguous(&c.getattr("col")?, "int64")?;
        let data = contiguous(&c.getattr("data")?, "float64")?;
        let rows: PyReadonlyArray1<i64> = rows.extract()?;
        let cols: PyReadonlyArray1<i64> = cols.extract()?;
        let data: PyReadonlyArray1<f64> = data.extract()?;
        let (rows, cols) = (rows.as_slice()?, cols.as_slice()?);
        if let Some(k) = (0..rows.len()).find(|&k| rows[k] < 0 || cols[k] < 0) {
            return Err(InputError::new_err(format!(
                "reduce: {what} matrix has a negative index ({}, {})",
                rows[k], cols[k]
            )));
        }
        let entries = rows
            .iter()
            .zip(cols)
            .zip(data.as_slice()?)
            .map(|((&i, &j), &v)| (i as usize, j as usize, v))
            .collect();
        CooMatrix {
            nrows,
            ncols,
            entries,
        }
    } else {
        let a = contiguous(m, "float64")?;
        let a: PyReadonlyArray2<f64> = a.extract().map_err(|_| {
            InputError::new_err(format!(
                "reduce: the {what} matrix must be a 2-D array or a scipy sparse matrix"
            ))
        })?;
        let [nrows, ncols] = [a.shape()[0], a.shape()[1]];
        let view = a.as_array();
        let mut entries = Vec::new();
        for ((i, j), &v) in view.indexed_iter() {
            if v != 0.0 {
                entries.push((i, j, v));
            }
        }
        CooMatrix {
            nrows,
            ncols,
            entries,
        }
    };
    if let Some(&(i, j, v)) = coo.entries.iter().find(|e| !e.2.is_finite()) {
        return Err(InputError::new_err(format!(
            "reduce: {what} matrix entry ({i}, {j}) is {v}: every entry must be finite"
        )));
    }
    Ok(coo)
}

/// The node positions, an (n, 3) array [m].
fn node_rows(nodes: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let a = contiguous(nodes, "float64")?;
    let a: PyReadonlyArray2<f64> = a.extract().map_err(|_| {
        InputError::new_err("reduce: nodes must be an (n, 3) array of positions in m")
    })?;
    if a.shape()[1] != 3 {
        return Err(InputError::new_err(format!(
            "reduce: nodes must be an (n, 3) array of positions in m; got shape ({}, {})",
            a.shape()[0],
            a.shape()[1]
        )));
    }
    let flat = a.as_slice()?;
    let rows: Vec<[f64; 3]> = flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    if let Some(k) = rows.iter().position(|r| r.iter().any(|x| !x.is_finite())) {
        return Err(InputError::new_err(format!(
            "reduce: node {k} has a non-finite position {:?}",
            rows[k]
        )));
    }
    Ok(rows)
}

/// Writes the node sets (name → indices, or name → (indices, weights)) as `sets.csv`
/// (`name,node`) and `weighted_sets.csv` (`name,node,weight`); returns the files written.
fn write_sets(dir: &std::path::Path, sets: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    let d = sets.cast::<PyDict>().map_err(|_| {
        InputError::new_err(
            "reduce: node_sets must be a dict name → node indices or (indices, weights)",
        )
    })?;
    let mut plain = String::from("name,node\n");
    let mut weighted = String::from("name,node,weight\n");
    for (name, value) in d.iter() {
        let name: String = name.extract()?;
        if name.is_empty() || name.contains([',', '\n', '\r', '"']) {
            return Err(InputError::new_err(format!(
                "reduce: node set name {name:?} must be non-empty and contain no comma, quote or line break"
            )));
        }
        let (indices, weights) = match value.cast::<PyTuple>() {
            Ok(t) if t.len() == 2 => (t.get_item(0)?, Some(t.get_item(1)?)),
            _ => (value.clone(), None),
        };
        let idx: PyReadonlyArray1<i64> =
            contiguous(&indices, "int64")?.extract().map_err(|_| {
                InputError::new_err(format!(
                    "reduce: node set '{name}': give a 1-D array of node indices"
                ))
            })?;
        let idx = idx.as_slice()?;
        match weights {
            None => {
                for i in idx {
                    let _ = writeln!(plain, "{name},{i}");
                }
            }
            Some(w) => {
                let w: PyReadonlyArray1<f64> =
                    contiguous(&w, "float64")?.extract().map_err(|_| {
                        InputError::new_err(format!(
                            "reduce: node set '{name}': give the weights as a 1-D array"
                        ))
                    })?;
                let w = w.as_slice()?;
                if w.len() != idx.len() {
                    return Err(InputError::new_err(format!(
                        "reduce: node set '{name}' has {} nodes but {} weights",
                        idx.len(),
                        w.len()
                    )));
                }
                for (i, x) in idx.iter().zip(w) {
                    let _ = writeln!(weighted, "{name},{i},{x:.16e}");
                }
            }
        }
    }
    let mut files = Vec::new();
    for (file, text) in [("sets.csv", plain), ("weighted_sets.csv", weighted)] {
        if text.lines().count() > 1 {
            let path = dir.join(file);
            std::fs::write(&path, text)
                .map_err(|e| InputError::new_err(format!("{}: {e}", path.display())))?;
            files.push(path);
        }
    }
    Ok(files)
}
