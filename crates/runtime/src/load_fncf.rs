//! Loading an FNCF body (docs/theory.md §11) from a body file: exactly what a reduced FFRF body
//! reads (`/invariants/ffrf`, `/reduced`, node and interface rows on demand), with the frame
//! then carried by natural coordinates.

use std::path::Path;

use crate::error::RuntimeError;
use crate::formulation::registry::BodyInput;
use crate::formulation::{FncfBody, Formulation, FormulationKind};
use crate::load::{load_ffrf_body, modal_request, FfrfRequest};

/// An FNCF body `name` from the body file `path` with the keys of an ffrf body (`modes`,
/// damping, initial modal coordinates). Errors are those of [`load_ffrf_body`], saying that
/// `fncf` reads the file's FFRF data.
pub fn load_fncf_body(
    path: &Path,
    name: &str,
    req: &FfrfRequest,
) -> Result<FncfBody, RuntimeError> {
    let ffrf = load_ffrf_body(path, name, req).map_err(|e| match e {
        RuntimeError::Body { body, what } => RuntimeError::Body {
            body,
            what: format!(
                "{what} (formulation \"fncf\" uses the reduced FFRF data of the body file)"
            ),
        },
        other => other,
    })?;
    Ok(FncfBody::new(ffrf))
}

/// Constructor of `fncf` (formulation/registry.rs): the keys of a modal entry.
pub(crate) fn build(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let req = modal_request(input, FormulationKind::Fncf)?;
    let entry = input.modal(FormulationKind::Fncf)?;
    let mut body = load_fncf_body(&entry.file.value, input.name, &req)?;
    if let Some(rates) = &entry.initial_modal_velocities {
        body.set_initial_modal_velocities(&rates.value)?;
    }
    Ok(Box::new(body))
}
