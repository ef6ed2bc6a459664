//! `flexbody.reduce(source, output, **options)`: the `reduce` command line called in-process.
//! The keyword options are turned into the command's arguments (`modes=12` → `--modes 12`,
//! `for_="ffrf,acf"` → `--for ffrf,acf`, `interface=["left", "right:rbe3"]` → two
//! `--interface`, `stress_modes=True` → `--stress-modes`, `E=2e8` → `-E 2e8`) and parsed by the
//! command's own parser, so every option, default, check and message is the command's.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::Parser;
use flexbody_reduce::cli::{run, Args};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::body::{open_body, Body};
use crate::errors::{InputError, ReduceError};
use crate::external::MatrixFiles;

/// Reduce a mesh, or external FE matrices, to a body file and open it.
///
/// `source` is the mesh path (Gmsh .msh, Abaqus .inp, Nastran bulk data), or in-memory
/// matrices: a tuple `(mass, stiffness, nodes)` / `(mass, stiffness, nodes, node_sets)` or a
/// dict with those keys, where `mass` and `stiffness` are 3n×3n scipy sparse matrices or NumPy
/// arrays (M̄ in kg, K̄ in N/m, DOFs interleaved unless `dof_order="blocked"`), `nodes` an
/// (n, 3) array in m and `node_sets` a dict name → node indices (0-based) or
/// (indices, weights). `source=None` takes the external matrix files from the options
/// (`mass="M.mtx", stiffness="K.mtx", nodes="nodes.csv"`), as on the command line.
/// `output` is the body file to write. The options are `reduce --help`'s long options with
/// `_` for `-` (`for_` for `--for`, `E` for `-E`). Returns the opened `Body` with `summary`
/// set to the command's summary. Raises flexbody.ReduceError with the command's message.
#[pyfunction]
#[pyo3(signature = (source, output, **options))]
pub fn reduce(
    py: Python<'_>,
    source: Option<&Bound<'_, PyAny>>,
    output: PathBuf,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Body> {
    let mut argv: Vec<OsString> = vec!["reduce".into()];
    // kept alive until the reduction has read the files
    let mut written: Option<MatrixFiles> = None;
    match source {
        None => {}
        Some(s) if is_path(s)? => argv.push(s.extract::<PathBuf>()?.into()),
        Some(s) => {
            let files = MatrixFiles::write(s)?;
            argv.extend(files.arguments());
            written = Some(files);
        }
    }
    argv.push("--output".into());
    argv.push(output.clone().into());
    // quiet by default; `quiet=False` shows the command's progress bars on stderr
    let mut quiet = true;
    if let Some(opts) = options {
        for (key, value) in opts.iter() {
            let key: String = key.extract()?;
            if key == "quiet" {
                quiet = value.is_truthy()?;
                continue;
            }
            push_option(&mut argv, &key, &value)?;
        }
    }
    if quiet {
        argv.push("--quiet".into());
    }
    let args = Args::try_parse_from(&argv).map_err(|e| ReduceError::new_err(clap_message(&e)))?;
    let summary = py.detach(|| run(&args)).map_err(ReduceError::new_err)?;
    drop(written);
    open_body(py, output, Some(summary))
}

/// True for a str or an os.PathLike (a mesh or file path).
fn is_path(v: &Bound<'_, PyAny>) -> PyResult<bool> {
    if v.is_instance_of::<PyString>() {
        return Ok(true);
    }
    v.hasattr("__fspath__")
}

/// The command-line flag of a keyword option.
fn flag(key: &str) -> String {
    if key.chars().count() == 1 {
        format!("-{key}")
    } else {
        format!("--{}", key.trim_end_matches('_').replace('_', "-"))
    }
}

/// Appends keyword option `key=value` as arguments: True → the flag alone, False/None →
/// nothing, a list → the flag once per item (`for_` lists are joined with commas, as
/// `--for` takes one comma-separated list), anything else → the flag and `str(value)`.
fn push_option(argv: &mut Vec<OsString>, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    let name = flag(key);
    if value.is_none() {
        return Ok(());
    }
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        if b.is_true() {
            argv.push(name.into());
        }
        return Ok(());
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = value.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = value.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    match items {
        Some(items) if name == "--for" => {
            let names = items.iter().map(text).collect::<PyResult<Vec<String>>>()?;
            argv.push(name.into());
            argv.push(names.join(",").into());
        }
        Some(items) => {
            if items.is_empty() {
                return Err(InputError::new_err(format!(
                    "reduce: {key}=[] gives no {name} at all; leave {key} out instead"
                )));
            }
            for item in &items {
                argv.push(name.clone().into());
                argv.push(text(item)?.into());
            }
        }
        None => {
            argv.push(name.into());
            argv.push(text(value)?.into());
        }
    }
    Ok(())
}

/// `os.fspath(v)` for a path, else `str(v)`.
fn text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.hasattr("__fspath__")? {
        return Ok(v.extract::<PathBuf>()?.display().to_string());
    }
    Ok(v.str()?.to_string())
}

/// The parser's message without the usage lines (they describe the command line).
fn clap_message(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let kept: Vec<&str> = text
        .lines()
        .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
        // clap's hint on passing a value with `--` means nothing for keyword arguments
        .filter(|l| !l.trim_start().starts_with("tip: to pass"))
        .collect();
    let msg = kept.join("\n").trim().to_string();
    msg.strip_prefix("error: ").unwrap_or(&msg).to_string()
}
