//! A study run as a transformation of the parsed scene: clone it, override the step, ρ∞ and the
//! targeted bodies' body file, formulation and modes. No new build path: the result is built
//! like any scene. [`with_formulation`] is the one place that knows how a body changes
//! formulation, [`drop_unrecordable`] which outputs a changed body can no longer give.

use flexbody_io::formulation::KINDS;
use std::path::PathBuf;

use flexbody_io::scene::{
    Body, BodyModel, Damping, FfrfBody, Formulation, FullBody, Located, OutputTarget, Quantity,
    RigidMass, Scene, StudyRun,
};

use super::error::VariantError;

/// The scene of one study run: `scene` with the overrides of `run` applied.
pub fn apply(scene: &Scene, run: &StudyRun) -> Result<Scene, VariantError> {
    let mut out = scene.clone();
    if let Some(h) = &run.step {
        out.simulation.step = h.value;
    }
    if let Some(r) = &run.rho_inf {
        out.simulation.rho_inf = r.value;
    }
    if run.keeps_bodies() {
        return Ok(out);
    }
    let targets = targets(scene, run);
    for body in out.bodies.iter_mut() {
        if !targets.contains(&body.name.value) {
            continue;
        }
        let name = match &run.formulation {
            Some(f) => f.value.clone(),
            None => body.formulation().name().to_string(),
        };
        let mut changed = body.clone();
        if let Some(file) = &run.file {
            with_file(&mut changed, file.clone());
        }
        *body = with_formulation(&changed, &name, run.modes.clone())?;
        with_model_keys(body, run)?;
    }
    Ok(out)
}

/// The run's `frame` and `rbe2` applied to `body`, which must be ffrf-full.
fn with_model_keys(body: &mut Body, run: &StudyRun) -> Result<(), VariantError> {
    let key = match (&run.frame, &run.rbe2) {
        (None, None) => return Ok(()),
        (Some(_), _) => "frame",
        (None, Some(_)) => "rbe2",
    };
    let formulation = body.formulation();
    match &mut body.model {
        BodyModel::Full(f) if f.formulation == Formulation::FfrfFull => {
            if let Some(k) = &run.frame {
                f.frame = Some(k.clone());
            }
            if let Some(k) = &run.rbe2 {
                f.rbe2 = Some(k.clone());
            }
            Ok(())
        }
        _ => Err(VariantError::ModelKeyNotApplicable {
            body: body.name.value.clone(),
            key,
            formulation: formulation.name().to_string(),
        }),
    }
}

/// `body` reading `file` instead of its own body file (a rigid body with mass properties in
/// the scene then takes them from `file`).
fn with_file(body: &mut Body, file: Located<PathBuf>) {
    match &mut body.model {
        BodyModel::Ffrf(f) => f.file = file,
        BodyModel::Full(f) => f.file = file,
        BodyModel::Rigid(r) => *r = RigidMass::FromFile(file),
    }
}

/// Removes from `scene` the outputs its bodies cannot give as they are in this run, and says
/// which and why: `modal_coordinates` of a body that is not `ffrf`, `ffrf-lumped` or `fncf` here (rigid, full order,
/// ACF, GCMS: no modal coordinates). Returns (output name, reason).
pub fn drop_unrecordable(scene: &mut Scene) -> Vec<(String, String)> {
    let mut dropped = Vec::new();
    let bodies = scene.bodies.clone();
    scene.outputs.retain(|o| {
        let OutputTarget::Body(name) = &o.target.value else {
            return true;
        };
        if o.quantity != Quantity::ModalCoordinates {
            return true;
        }
        match bodies.iter().find(|b| &b.name.value == name) {
            Some(b) if !b.formulation().is_modal() => {
                dropped.push((
                    o.name.value.clone(),
                    format!(
                        "body '{name}' is {} here and has no modal coordinates",
                        b.formulation().name()
                    ),
                ));
                false
            }
            _ => true,
        }
    });
    dropped
}

/// Names of the bodies whose file / formulation / modes `run` changes: those it names, else every
/// flexible (non-rigid) body of `scene`.
pub fn targets(scene: &Scene, run: &StudyRun) -> Vec<String> {
    match &run.bodies {
        Some(names) => names.iter().map(|n| n.value.clone()).collect(),
        None => scene
            .bodies
            .iter()
            .filter(|b| is_flexible(b))
            .map(|b| b.name.value.clone())
            .collect(),
    }
}

/// True if the body deforms (every formulation but rigid).
pub fn is_flexible(body: &Body) -> bool {
    match body.model {
        BodyModel::Ffrf(_) | BodyModel::Full(_) => true,
        BodyModel::Rigid(_) => false,
    }
}

/// The mode count a body uses as written (`None`: all of its file, or not modal).
pub fn body_modes(body: &Body) -> Option<usize> {
    match &body.model {
        BodyModel::Ffrf(f) => f.modes.as_ref().map(|m| m.value),
        BodyModel::Full(_) | BodyModel::Rigid(_) => None,
    }
}

/// `body` switched to formulation `name` (as written in scene files) with `modes` (`None`:
/// keep the body's mode count). The body file, initial state and markers are kept; initial
/// modal coordinates are cut or zero-padded to the new mode count, per-mode damping ratios cut.
/// Switching to a full-order or GCMS formulation keeps Rayleigh damping (modal ratios do not
/// carry over: [`VariantError::ModalDamping`]). A switch to rigid drops the body's damping of
/// either kind: it acts on elastic motion, which a rigid body has none of.
/// Names that this build does not implement are [`VariantError::NotAvailable`].
pub fn with_formulation(
    body: &Body,
    name: &str,
    modes: Option<Located<usize>>,
) -> Result<Body, VariantError> {
    let who = || body.name.value.clone();
    let Some(formulation) = KINDS.iter().find(|k| k.name == name).map(|k| k.kind) else {
        return Err(VariantError::NotAvailable {
            body: who(),
            formulation: name.to_string(),
            available: Formulation::names(),
        });
    };
    if let Some(m) = &modes {
        if !formulation.is_modal() {
            return Err(VariantError::ModesNotApplicable {
                body: who(),
                formulation: name.to_string(),
                modes: m.value,
            });
        }
    }
    let file = || {
        body.file().cloned().ok_or_else(|| VariantError::NoFile {
            body: who(),
            formulation: name.to_string(),
        })
    };
    let model = match (formulation, &body.model) {
        (Formulation::Rigid, BodyModel::Rigid(r)) => BodyModel::Rigid(r.clone()),
        (Formulation::Rigid, _) => BodyModel::Rigid(RigidMass::FromFile(file()?)),
        (f, BodyModel::Ffrf(b)) if f.is_modal() => BodyModel::Ffrf(FfrfBody {
            formulation: f,
            ..with_modes(body, b, modes)?
        }),
        (f, _) if f.is_modal() => BodyModel::Ffrf(FfrfBody {
            formulation: f,
            file: file()?,
            modes,
            initial_modal_coordinates: None,
            initial_modal_velocities: None,
            damping: rayleigh(body, name)?,
            geometric_stiffness: None,
        }),
        (_, old) => {
            // an ffrf-full body keeps its frame, RBE2 and geometric stiffness choices
            let (frame, rbe2, geometric_stiffness) = match old {
                BodyModel::Full(f) if f.formulation == formulation => (
                    f.frame.clone(),
                    f.rbe2.clone(),
                    f.geometric_stiffness.clone(),
                ),
                _ => (None, None, None),
            };
            BodyModel::Full(FullBody {
                formulation,
                file: file()?,
                damping: rayleigh(body, name)?,
                frame,
                rbe2,
                geometric_stiffness,
            })
        }
    };
    Ok(Body {
        model,
        ..body.clone()
    })
}

/// The body's damping if it carries over to formulation `name` (Rayleigh, or none).
fn rayleigh(body: &Body, name: &str) -> Result<Option<Located<Damping>>, VariantError> {
    let damping = match &body.model {
        BodyModel::Ffrf(f) => f.damping.as_ref(),
        BodyModel::Full(f) => f.damping.as_ref(),
        BodyModel::Rigid(_) => None,
    };
    match damping {
        Some(d) if !matches!(d.value, Damping::Rayleigh { .. }) => {
            Err(VariantError::ModalDamping {
                body: body.name.value.clone(),
                formulation: name.to_string(),
            })
        }
        d => Ok(d.cloned()),
    }
}

/// An FFRF body with another mode count (`None`: unchanged).
fn with_modes(
    body: &Body,
    f: &FfrfBody,
    modes: Option<Located<usize>>,
) -> Result<FfrfBody, VariantError> {
    let Some(k) = modes else {
        return Ok(f.clone());
    };
    let cut = |z: &Located<Vec<f64>>| {
        let mut v = z.value.clone();
        v.resize(k.value, 0.0);
        Located::new(v, z.span.clone())
    };
    let initial = f.initial_modal_coordinates.as_ref().map(cut);
    let initial_rates = f.initial_modal_velocities.as_ref().map(cut);
    let damping = match &f.damping {
        Some(d) => match &d.value {
            Damping::ModalPerMode(z) if z.len() < k.value => {
                return Err(VariantError::DampingRatios {
                    body: body.name.value.clone(),
                    given: z.len(),
                    modes: k.value,
                })
            }
            Damping::ModalPerMode(z) => Some(Located::new(
                Damping::ModalPerMode(z[..k.value].to_vec()),
                d.span.clone(),
            )),
            _ => Some(d.clone()),
        },
        None => None,
    };
    Ok(FfrfBody {
        formulation: f.formulation,
        file: f.file.clone(),
        modes: Some(k),
        initial_modal_coordinates: initial,
        initial_modal_velocities: initial_rates,
        damping,
        geometric_stiffness: f.geometric_stiffness.clone(),
    })
}
