//! `flexbody.Scene`: a scene validated by flexbody-io's scene reader, from a TOML file or from a
//! Python dict of the same schema (docs/scene-format.md). A dict is written as TOML text and
//! read by the same reader, so its keys, checks and messages are the file's; each message of a
//! dict names the line of that text and repeats the line.

use std::path::PathBuf;

use flexbody_io::scene::{load_scene, parse_scene, SceneError as IoSceneError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{InputError, SceneError};

/// A validated scene: bodies, joints, forces, outputs and integrator settings.
///
/// `Scene.from_toml(path)` reads a scene file; `Scene.from_dict(d, base_dir=".")` takes the
/// same tables as nested dicts and lists (`{"simulation": {...}, "body": [{...}], ...}`).
/// Body file paths are relative to the scene file's folder (or `base_dir`). Raises
/// flexbody.SceneError with `file:line:col: what is wrong and the valid choices`.
#[pyclass(module = "flexbody", frozen, name = "Scene")]
pub struct Scene {
    /// The validated scene.
    pub scene: flexbody_io::scene::Scene,
    /// The TOML text it was read from.
    text: String,
}

#[pymethods]
impl Scene {
    /// Read and validate the scene file at `path`.
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Scene> {
        let scene = load_scene(&path).map_err(|e| SceneError::new_err(e.to_string()))?;
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        Ok(Scene { scene, text })
    }

    /// Validate a scene given as a dict of the scene-file schema. `base_dir` is the folder
    /// that relative body file paths start from (default: the current directory).
    #[staticmethod]
    #[pyo3(signature = (d, base_dir = None))]
    fn from_dict(d: &Bound<'_, PyDict>, base_dir: Option<PathBuf>) -> PyResult<Scene> {
        let table = table_of(d, "")?;
        let text = toml::to_string(&table).map_err(|e| {
            InputError::new_err(format!("scene dict: cannot be written as TOML: {e}"))
        })?;
        let base = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let name = base.join("<dict>");
        let scene =
            parse_scene(&text, &name).map_err(|e| SceneError::new_err(dict_message(&e, &text)))?;
        Ok(Scene { scene, text })
    }

    /// The path the scene was read from (`<base_dir>/<dict>` for a dict).
    #[getter]
    fn path(&self) -> PathBuf {
        self.scene.path().to_path_buf()
    }

    /// The TOML text of the scene (for a dict: the text written from it).
    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }

    /// End time of the run [s].
    #[getter]
    fn end_time(&self) -> f64 {
        self.scene.simulation.end_time
    }

    /// Names of the bodies, in scene order.
    #[getter]
    fn bodies(&self) -> Vec<String> {
        self.scene
            .bodies
            .iter()
            .map(|b| b.name.value.clone())
            .collect()
    }

    /// Names of the joints, in scene order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.scene
            .joints
            .iter()
            .map(|j| j.name.value.clone())
            .collect()
    }

    /// Names of the forces and force elements, in scene order.
    #[getter]
    fn forces(&self) -> Vec<String> {
        self.scene
            .forces
            .iter()
            .map(|f| f.name.value.clone())
            .collect()
    }

    /// Names of the outputs, in scene order.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.scene
            .outputs
            .iter()
            .map(|o| o.name.value.clone())
            .collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene('{}', bodies={:?}, outputs={:?})",
            self.scene.path().display(),
            self.bodies(),
            self.outputs()
        )
    }
}

/// The reader's message for a dict: each problem as the file's (`<dict>:line:col: …`),
/// followed by the line of the TOML text written from the dict.
fn dict_message(e: &IoSceneError, text: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    if e.problems().is_empty() {
        return e.to_string();
    }
    e.problems()
        .iter()
        .map(|p| {
            let line = lines.get(p.location.line.wrapping_sub(1)).unwrap_or(&"");
            format!(
                "{p}\n    (line {} of the TOML written from the dict: {})",
                p.location.line,
                line.trim()
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A dict as a TOML table; `at` is the key path for messages.
fn table_of(d: &Bound<'_, PyDict>, at: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            InputError::new_err(format!(
                "scene dict: {}: keys must be str, found {}",
                shown(at),
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let path = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        t.insert(key, value_of(&v, &path)?);
    }
    Ok(t)
}

fn shown(at: &str) -> &str {
    if at.is_empty() {
        "the top level"
    } else {
        at
    }
}

/// A Python value as a TOML value: bool, int, float, str, os.PathLike, dict, list/tuple,
/// NumPy scalars and arrays (through `.tolist()`).
fn value_of(v: &Bound<'_, PyAny>, at: &str) -> PyResult<toml::Value> {
    use toml::Value as V;
    if v.is_none() {
        return Err(InputError::new_err(format!(
            "scene dict: {at} is None; leave the key out to take its default"
        )));
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(V::Boolean(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| {
            InputError::new_err(format!(
                "scene dict: {at}: integer {v} does not fit in 64 bits"
            ))
        })?;
        return Ok(V::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(V::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(V::String(s.to_string()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(V::Table(table_of(d, at)?));
    }
    let items: Option<Vec<Bound<'_, PyAny>>> = if let Ok(l) = v.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = v.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    };
    if let Some(items) = items {
        return items
            .iter()
            .enumerate()
            .map(|(i, x)| value_of(x, &format!("{at}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(V::Array);
    }
    if v.hasattr("__fspath__")? {
        let p: PathBuf = v.extract()?;
        return Ok(V::String(p.display().to_string()));
    }
    if v.hasattr("tolist")? {
        return value_of(&v.call_method0("tolist")?, at);
    }
    Err(InputError::new_err(format!(
        "scene dict: {at}: a {} cannot be written into a scene; use str, int, float, bool, list or dict",
        v.get_type().name()?
    )))
}
