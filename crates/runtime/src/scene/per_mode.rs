//! Per-mode lists of a modal body (`ffrf`, `ffrf-lumped`, `fncf`) that uses every mode of its
//! file (`modes` absent): the
//! scene reader cannot count them, so they are checked here against the file's mode count,
//! and an error points at the list (`damping.modal`, `initial_modal_coordinates`,
//! `initial_modal_velocities`), not at `file`.

use flexbody_io::body::BodyReader;
use flexbody_io::scene::{Damping, FfrfBody, Formulation, Scene};

use super::at;
use crate::error::RuntimeError;
use crate::load::ffrf_mode_count;

/// Checks the lengths of the per-mode lists of the modal body `name` (`ffrf`, `ffrf-lumped`
/// or `fncf`, named in the messages) when it uses all modes of its file; with `modes` given
/// the scene reader has checked them already.
pub(super) fn check(scene: &Scene, name: &str, f: &FfrfBody) -> Result<(), RuntimeError> {
    if f.modes.is_some() {
        return Ok(());
    }
    let ratios = f.damping.as_ref().and_then(|d| match &d.value {
        Damping::ModalPerMode(v) => Some((v.len(), &d.span)),
        _ => None,
    });
    let lists = [
        ("initial_modal_coordinates", &f.initial_modal_coordinates),
        ("initial_modal_velocities", &f.initial_modal_velocities),
    ];
    let initial: Vec<_> = lists
        .iter()
        .filter_map(|(key, z)| z.as_ref().map(|z| (*key, z.value.len(), &z.span)))
        .collect();
    if ratios.is_none() && initial.is_empty() {
        return Ok(());
    }
    let m = mode_count(f).map_err(|e| at(scene, &f.file.span, e))?;
    let file = f.file.value.display();
    let kind = f.formulation.name();
    if let Some((n, span)) = ratios.filter(|(n, _)| *n != m) {
        return Err(at(
            scene,
            span,
            format!(
                "{kind} body '{name}': `damping.modal` has {n} ratios but the body uses all \
                 {m} modes of {file} (no `modes` key); give {m} ratios, one for all (`modal = ratio`), \
                 or set `modes = {n}`"
            ),
        ));
    }
    if let Some((key, n, span)) = initial.into_iter().find(|(_, n, _)| *n != m) {
        return Err(at(
            scene,
            span,
            format!(
                "{kind} body '{name}': `{key}` has {n} entries but the body \
                 uses all {m} modes of {file} (no `modes` key); give {m}, or set `modes = {n}`"
            ),
        ));
    }
    Ok(())
}

/// The number of modes in the invariants the body's formulation reads: `/invariants/ffrf_lumped`
/// for `ffrf-lumped`, `/invariants/ffrf` for `ffrf` and `fncf`.
fn mode_count(f: &FfrfBody) -> Result<usize, RuntimeError> {
    let path = &f.file.value;
    if f.formulation != Formulation::FfrfLumped {
        return ffrf_mode_count(path);
    }
    BodyReader::open(path)?
        .ffrf_lumped()?
        .map(|l| l.invariants.m)
        .ok_or_else(|| {
            RuntimeError::System(format!(
                "{} has no /invariants/ffrf_lumped (formulation \"ffrf-lumped\"); make it with \
                 `reduce … --for ffrf-lumped`",
                path.display()
            ))
        })
}
