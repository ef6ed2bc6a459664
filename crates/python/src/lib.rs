//! The Python package `flexbody` (module `flexbody._flexbody`): a thin layer over the Rust
//! crates — `reduce` (the `reduce` command in-process), `Body` (body files as NumPy arrays),
//! `Scene` (scene files and dicts) and `Simulation` (stepping a scene). Every number comes from
//! flexbody-io, flexbody-reduce and flexbody-runtime; this crate only converts. Documentation:
//! docs/python.md.

mod body;
mod errors;
mod external;
mod reduce;
mod scene;
mod simulation;

use pyo3::prelude::*;

/// flexbody: reduced flexible bodies (reduce), body files, scenes and simulations.
#[pymodule]
fn _flexbody(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<body::Body>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<simulation::PySnapshot>()?;
    m.add_function(wrap_pyfunction!(reduce::reduce, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
