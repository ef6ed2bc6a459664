//! The Python exceptions of `flexbody`: one base class `flexbody.Error` and one subclass per
//! stage, each carrying the Rust crates' message unchanged (file, line, entity and what to do).

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    flexbody,
    Error,
    PyException,
    "Base class of every error flexbody raises; the message is the command-line tools' message."
);
create_exception!(
    flexbody,
    SceneError,
    Error,
    "A scene file or scene dict is not valid (unknown key, wrong type, missing file …): \
     `file:line:col: what is wrong and the valid choices`, one problem per line."
);
create_exception!(
    flexbody,
    BodyFileError,
    Error,
    "A body file cannot be read or is inconsistent (path, dataset and what to do)."
);
create_exception!(
    flexbody,
    ReduceError,
    Error,
    "`reduce` refused its input or failed: the message `reduce` prints after `reduce: error:`."
);
create_exception!(
    flexbody,
    SimulationError,
    Error,
    "Building or integrating a system failed (bad reference, divergence, non-finite state …)."
);
create_exception!(
    flexbody,
    InputError,
    Error,
    "A value given from Python is not usable (NaN, wrong length, unknown output or load name)."
);
create_exception!(
    flexbody,
    StateError,
    Error,
    "A call on a simulation that can no longer step because an earlier step failed."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("BodyFileError", py.get_type::<BodyFileError>())?;
    m.add("ReduceError", py.get_type::<ReduceError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("StateError", py.get_type::<StateError>())?;
    Ok(())
}

/// A body-file error as `flexbody.BodyFileError`.
pub fn body_file(e: flexbody_io::body::BodyError) -> PyErr {
    BodyFileError::new_err(e.to_string())
}

/// An error of building a system from a validated scene (a body file that does not fit the
/// scene, a reference the body does not have, a joint that cannot be assembled) as
/// `flexbody.SceneError`; an unreadable body file as `flexbody.BodyFileError`.
pub fn build(e: flexbody_runtime::RuntimeError) -> PyErr {
    match e {
        flexbody_runtime::RuntimeError::BodyFile(b) => body_file(b),
        other => SceneError::new_err(other.to_string()),
    }
}

/// An error while integrating (divergence, non-finite state, a singular position) as
/// `flexbody.SimulationError`.
pub fn step(e: flexbody_runtime::RuntimeError) -> PyErr {
    SimulationError::new_err(e.to_string())
}
