//! Loading an unreduced FFRF body (`ffrf-full`) from a body file: `/fe` (M_s and K̄),
//! `/mesh/nodes`, `/interfaces` and the frame origin of `/invariants/ffrf` (the same origin as
//! the reduced body of that file; the coordinate origin of `/mesh/nodes` if the file has no
//! FFRF invariants). Never reads the mode basis.

use std::path::Path;

use flexbody_io::body::{BasisKind, BodyReader, InterfaceKind};
use flexbody_io::scene::{FrameKey, FullBody as FullEntry, GeometricCases, Rbe2Key};
use nalgebra::Vector3;

use crate::error::RuntimeError;
use crate::formulation::registry::{rayleigh_damping, BodyInput};
use crate::formulation::{
    FfrfFullBody, FfrfFullData, Formulation, FormulationKind, FullFrame, FullInterface, FullModel,
    InitialState, ModalDamping,
};

/// What to take from a body file for an `ffrf-full` body.
#[derive(Debug, Clone, PartialEq)]
pub struct FfrfFullRequest {
    /// Damping of the nodal deformation (none or Rayleigh).
    pub damping: ModalDamping,
    /// Initial state (`modal`: none, or the 3n initial nodal displacements).
    pub initial: InitialState,
    /// Frame and interface choices; unset parts follow the body file's basis.
    pub model: ModelChoice,
}

/// The scene's choice of frame and interface treatment for a full-order body
/// (docs/scene-format.md `frame`, `rbe2`); `None` = what the body file's basis implies.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelChoice {
    /// `Some(Buckens)` or `Some(Interface(name))`; `None`: the basis's frame.
    pub frame: Option<FrameChoice>,
    /// `Some(true)`: RBE2 faces rigid; `Some(false)`: averaged; `None`: rigid exactly for a
    /// Craig–Bampton basis.
    pub rigid_rbe2: Option<bool>,
}

/// A frame named in a scene.
#[derive(Debug, Clone, PartialEq)]
pub enum FrameChoice {
    /// The Buckens (mean-axis) frame.
    Buckens,
    /// Attached to the named interface.
    Interface(String),
}

/// The model of a body read from `r` with the scene's choices `choice` applied to the model
/// its basis implies ([`basis_model`]).
pub fn chosen_model(r: &BodyReader, choice: &ModelChoice) -> Result<FullModel, RuntimeError> {
    let mut model = basis_model(r)?;
    match &choice.frame {
        Some(FrameChoice::Buckens) => model.frame = FullFrame::Buckens,
        Some(FrameChoice::Interface(n)) => model.frame = FullFrame::Interface(n.clone()),
        None => {}
    }
    if let Some(rigid) = choice.rigid_rbe2 {
        model.rigid_rbe2 = rigid;
    }
    Ok(model)
}

/// The model the body file's basis implies (docs/theory.md §4.4, §5.5): a Craig–Bampton basis
/// has rigid RBE2 faces and its frame attached to `@frame_interface` (Buckens with
/// `--keep-all-static`); a clamped-eigenmode basis the fixed node set clamped; free-free
/// eigenmodes, or no basis, the Buckens frame with averaging interfaces.
pub fn basis_model(r: &BodyReader) -> Result<FullModel, RuntimeError> {
    let Some(m) = r.mode_count()? else {
        return Ok(FullModel::buckens());
    };
    let modes = r.leading_modes(m.min(1))?;
    Ok(match modes.basis_kind {
        BasisKind::CraigBampton => FullModel {
            frame: match modes.craig_bampton.and_then(|cb| cb.frame_interface) {
                Some(name) => FullFrame::Interface(name),
                None => FullFrame::Buckens,
            },
            rigid_rbe2: true,
        },
        BasisKind::Clamped => match modes.fixed_node_set {
            Some(name) => FullModel {
                frame: FullFrame::Clamped {
                    nodes: r.node_set(&name)?.iter().map(|&i| i as usize).collect(),
                    name,
                },
                rigid_rbe2: false,
            },
            None => FullModel::buckens(),
        },
        _ => FullModel::buckens(),
    })
}

/// An `ffrf-full` body `name` from the body file `path`. Errors name the file and say what to
/// do (`reduce … --for ffrf-full` when the file has no `/fe`).
pub fn load_ffrf_full_body(
    path: &Path,
    name: &str,
    req: &FfrfFullRequest,
) -> Result<FfrfFullBody, RuntimeError> {
    let r = BodyReader::open(path)?;
    let bad = |what: String| RuntimeError::Body {
        body: name.to_string(),
        what,
    };
    let fe = r.fe()?.ok_or_else(|| {
        bad(format!(
            "{} has no full-order matrices /fe for formulation ffrf-full; make it with `reduce … --for ffrf-full` (or `--for ffrf,ffrf-full`)",
            path.display()
        ))
    })?;
    let origin = match r.ffrf_invariants()? {
        Some(inv) => Vector3::from(inv.frame_origin),
        None => Vector3::zeros(),
    };
    let n = r.node_count()?;
    let all: Vec<u32> = (0..n)
        .map(|i| {
            u32::try_from(i)
                .map_err(|_| bad(format!("{} has too many nodes ({n})", path.display())))
        })
        .collect::<Result<_, _>>()?;
    let nodes = r
        .node_coordinates(&all)?
        .into_iter()
        .map(|x| Vector3::from(x) - origin)
        .collect();
    let interfaces = r
        .interfaces()?
        .into_iter()
        .map(|f| FullInterface {
            name: f.name,
            nodes: f.nodes.iter().map(|&i| i as usize).collect(),
            weights: f.weights,
            point: Vector3::from(f.reference_point) - origin,
            rigid: f.kind == InterfaceKind::Rbe2,
        })
        .collect();
    let model = chosen_model(&r, &req.model)?;
    let data = FfrfFullData {
        nodes,
        mass_scalar: fe.mass_scalar,
        stiffness: fe.stiffness,
        damping: req.damping.clone(),
        interfaces,
        model,
    };
    FfrfFullBody::new(name, data, &req.initial).map_err(|e| match e {
        RuntimeError::Body { body, what } => RuntimeError::Body {
            body,
            what: format!("{}: {what}", path.display()),
        },
        other => other,
    })
}

/// The `frame` and `rbe2` choices of a full-order body's scene entry.
pub fn model_choice(f: &FullEntry) -> ModelChoice {
    ModelChoice {
        frame: f.frame.as_ref().map(|k| match &k.value {
            FrameKey::Buckens => FrameChoice::Buckens,
            FrameKey::Interface(n) => FrameChoice::Interface(n.clone()),
        }),
        rigid_rbe2: f.rbe2.as_ref().map(|k| k.value == Rbe2Key::Rigid),
    }
}

/// Constructor of `ffrf-full` (formulation/registry.rs): Rayleigh damping of the nodal
/// deformation, the scene's frame and RBE2 choices.
pub(crate) fn build(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let f = input.full(FormulationKind::FfrfFull)?;
    let req = FfrfFullRequest {
        model: model_choice(f),
        damping: rayleigh_damping(f).map_or(ModalDamping::None, |d| ModalDamping::Rayleigh {
            alpha: d.alpha,
            beta: d.beta,
        }),
        initial: input.initial.clone(),
    };
    let mut body = load_ffrf_full_body(&f.file.value, input.name, &req)?;
    let cases = f
        .geometric_stiffness
        .as_ref()
        .map_or(GeometricCases::Off, |g| g.value);
    if cases.centrifugal() {
        enable_geometric_stiffness(&f.file.value, &mut body, cases.accelerations())?;
    }
    Ok(Box::new(body))
}

/// Switches on the geometric stiffening of the ffrf-full `body` (docs/theory.md §5.7) from the
/// body file `path`'s `/geometric_stiffness_nodal`: the centrifugal cases, with
/// `accelerations` also the acceleration cases. Refused with what to do when the file has none.
pub fn enable_geometric_stiffness(
    path: &Path,
    body: &mut FfrfFullBody,
    accelerations: bool,
) -> Result<(), RuntimeError> {
    let name = body.name().to_string();
    let bad = |what: String| RuntimeError::Body {
        body: name.clone(),
        what,
    };
    let data = BodyReader::open(path)?
        .nodal_geometric_stiffness()?
        .ok_or_else(|| {
            bad(format!(
                "`geometric_stiffness` is set, but {} has no /geometric_stiffness_nodal (the \
                 full-order unit-case geometric stiffness of ffrf-full): make it with `reduce … \
                 --for ffrf-full --geometric-stiffness` (with ffrf in --for as well if needed), \
                 or drop the key",
                path.display()
            ))
        })?;
    body.set_geometric_stiffness(&data, accelerations)
        .map_err(|e| bad(format!("{}: {e}", path.display())))
}
