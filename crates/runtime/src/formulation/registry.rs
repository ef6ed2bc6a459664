//! The constructor of every formulation, reached from its [`FormulationKind`]: one row of
//! [`CONSTRUCTORS`] per row of the kind table (`flexbody_io::formulation::KINDS`). The scene
//! build hands a body's scene entry to [`build`] and never names a formulation itself, so a
//! new formulation adds its constructor (next to its loader) and one row here.

use std::path::Path;

use flexbody_io::scene::{Damping, FfrfBody as ModalEntry, FullBody as FullEntry, RigidMass};

use super::{Formulation, FormulationKind, InitialState, ModalDamping, RayleighDamping};
use crate::error::RuntimeError;

/// What a scene's `[[body]]` entry gives a constructor.
pub struct BodyInput<'a> {
    /// Name of the body in the scene.
    pub name: &'a str,
    /// Initial pose and velocity (global, SI) and the scene's `initial_modal_coordinates`
    /// (`initial.modal`, empty if not given): the scene build fills it, the constructor passes it
    /// on to its body, and [`build`] refuses a body whose initial state does not carry the given
    /// modal coordinates.
    pub initial: InitialState,
    /// The formulation-specific part of the entry.
    pub entry: BodyEntry<'a>,
}

/// The formulation-specific keys of a `[[body]]` entry, by the shape the scene reader gave it.
#[derive(Clone, Copy)]
pub enum BodyEntry<'a> {
    /// A modal body (`modes`, modal or Rayleigh damping, initial modal coordinates).
    Modal(&'a ModalEntry),
    /// A full-order or GCMS body (Rayleigh damping, `frame`, `rbe2`).
    Full(&'a FullEntry),
    /// A rigid body (mass properties given or from a body file).
    Rigid(&'a RigidMass),
}

impl<'a> BodyInput<'a> {
    /// The modal keys, or an error naming the formulation if the entry is of another shape.
    pub fn modal(&self, kind: FormulationKind) -> Result<&'a ModalEntry, RuntimeError> {
        match self.entry {
            BodyEntry::Modal(m) => Ok(m),
            _ => Err(self.wrong_shape(kind)),
        }
    }

    /// The full-order keys, or an error naming the formulation if the entry is of another shape.
    pub fn full(&self, kind: FormulationKind) -> Result<&'a FullEntry, RuntimeError> {
        match self.entry {
            BodyEntry::Full(f) => Ok(f),
            _ => Err(self.wrong_shape(kind)),
        }
    }

    /// The rigid mass, or an error naming the formulation if the entry is of another shape.
    pub fn rigid(&self, kind: FormulationKind) -> Result<&'a RigidMass, RuntimeError> {
        match self.entry {
            BodyEntry::Rigid(r) => Ok(r),
            _ => Err(self.wrong_shape(kind)),
        }
    }

    /// The body file of the entry (`None` for a rigid body with given mass properties).
    pub fn file(&self) -> Option<&'a Path> {
        match self.entry {
            BodyEntry::Modal(m) => Some(&m.file.value),
            BodyEntry::Full(f) => Some(&f.file.value),
            BodyEntry::Rigid(RigidMass::FromFile(f)) => Some(&f.value),
            BodyEntry::Rigid(RigidMass::Given(_)) => None,
        }
    }

    /// The entry's formulation.
    pub fn kind(&self) -> FormulationKind {
        match self.entry {
            BodyEntry::Modal(m) => m.formulation,
            BodyEntry::Full(f) => f.formulation,
            BodyEntry::Rigid(_) => FormulationKind::Rigid,
        }
    }

    fn wrong_shape(&self, kind: FormulationKind) -> RuntimeError {
        RuntimeError::System(format!(
            "body '{}': formulation {kind} was given the keys of a {} body",
            self.name,
            match self.entry {
                BodyEntry::Modal(_) => "modal",
                BodyEntry::Full(_) => "full-order",
                BodyEntry::Rigid(_) => "rigid",
            }
        ))
    }
}

/// The modal damping of a modal body's `damping` key.
pub fn modal_damping(d: Option<&Damping>) -> ModalDamping {
    match d {
        None => ModalDamping::None,
        Some(Damping::Rayleigh { alpha, beta }) => ModalDamping::Rayleigh {
            alpha: *alpha,
            beta: *beta,
        },
        Some(Damping::ModalUniform(x)) => ModalDamping::Ratios(vec![*x]),
        Some(Damping::ModalPerMode(v)) => ModalDamping::Ratios(v.clone()),
    }
}

/// The Rayleigh factors (α \[1/s\], β \[s\]) of a full-order body's `damping` key, if any.
pub fn rayleigh_damping(f: &FullEntry) -> Option<RayleighDamping> {
    match f.damping.as_ref().map(|d| &d.value) {
        Some(Damping::Rayleigh { alpha, beta }) => Some(RayleighDamping {
            alpha: *alpha,
            beta: *beta,
        }),
        _ => None,
    }
}

/// A formulation's constructor: the body of a scene entry, or a typed error naming the body
/// file or the entry.
pub type Constructor = fn(&BodyInput) -> Result<Box<dyn Formulation>, RuntimeError>;

/// The constructor of every kind, in the order of the kind table (a slice: a new row needs no
/// length edit).
pub const CONSTRUCTORS: &[(FormulationKind, Constructor)] = &[
    (FormulationKind::Ffrf, crate::load::build_ffrf),
    (FormulationKind::FfrfLumped, crate::load::build_ffrf_lumped),
    (FormulationKind::Fncf, crate::load_fncf::build),
    (FormulationKind::FfrfFull, crate::load_ffrf_full::build),
    (FormulationKind::Acf, crate::load_full::build_acf),
    (FormulationKind::Gcms, crate::load_full::build_gcms),
    (FormulationKind::Linear, crate::load_full::build_linear),
    (FormulationKind::Rigid, crate::load::build_rigid),
    (
        FormulationKind::Nonlinear,
        crate::load_full::build_nonlinear,
    ),
];

/// The body of a scene entry, by the constructor of its kind; an error naming the body if the
/// scene gave initial modal coordinates that the constructed body does not start from.
pub fn build(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let kind = input.kind();
    let (_, constructor) = CONSTRUCTORS
        .iter()
        .find(|(k, _)| *k == kind)
        .ok_or_else(|| {
            RuntimeError::System(format!(
                "body '{}': formulation {kind} has no constructor",
                input.name
            ))
        })?;
    let body = constructor(input)?;
    check_initial_modal(input, body.as_ref())?;
    Ok(body)
}

/// Refuses a body that dropped the given initial modal coordinates (its constructor did not
/// pass `input.initial` on) or the scene's `initial_modal_velocities`: the body's initial
/// modal coordinates and their rates must equal them.
fn check_initial_modal(input: &BodyInput, body: &dyn Formulation) -> Result<(), RuntimeError> {
    let (q0, v0) = body.initial_state();
    let given = &input.initial.modal;
    let used = body.modal_coordinates(q0.as_slice());
    if !given.is_empty() && used != given.as_slice() {
        return Err(RuntimeError::System(format!(
            "body '{}': formulation {} was given {} initial modal coordinates but starts from \
             {:?}: its constructor must pass `BodyInput::initial` (or `load::modal_request`) \
             to the body",
            input.name,
            input.kind(),
            given.len(),
            used
        )));
    }
    let rates = match input.entry {
        BodyEntry::Modal(m) => m.initial_modal_velocities.as_ref(),
        _ => None,
    };
    let Some(rates) = rates else {
        return Ok(());
    };
    let used = body.modal_coordinates(v0.as_slice());
    if used == rates.value.as_slice() {
        return Ok(());
    }
    Err(RuntimeError::System(format!(
        "body '{}': formulation {} was given {} initial modal velocities \
         (`initial_modal_velocities`) but starts from {:?}: its constructor must set them \
         (`FfrfBody::set_initial_modal_velocities`)",
        input.name,
        input.kind(),
        rates.value.len(),
        used
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexbody_io::formulation::KINDS;

    #[test]
    fn every_kind_has_exactly_one_constructor_in_table_order() {
        let kinds: Vec<FormulationKind> = CONSTRUCTORS.iter().map(|(k, _)| *k).collect();
        let table: Vec<FormulationKind> = KINDS.iter().map(|k| k.kind).collect();
        assert_eq!(kinds, table);
    }

    #[test]
    fn a_constructor_given_the_wrong_entry_names_the_body_and_the_shape() {
        let rigid = RigidMass::Given(flexbody_io::scene::MassProperties {
            mass: 1.0,
            com: [0.0; 3],
            inertia: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        });
        let input = BodyInput {
            name: "arm",
            initial: InitialState::default(),
            entry: BodyEntry::Rigid(&rigid),
        };
        let e = crate::load_full::build_acf(&input).err().expect("refused");
        assert_eq!(
            e.to_string(),
            "body 'arm': formulation acf was given the keys of a rigid body"
        );
    }

    #[test]
    fn a_body_that_drops_the_initial_modal_coordinates_is_refused_by_name() {
        let given = flexbody_io::scene::MassProperties {
            mass: 2.0,
            com: [0.0; 3],
            inertia: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        let rigid = RigidMass::Given(given);
        let input = BodyInput {
            name: "arm",
            initial: InitialState {
                modal: vec![0.25, -0.5],
                ..InitialState::default()
            },
            entry: BodyEntry::Rigid(&rigid),
        };
        // a constructor that ignored `input.initial.modal`: the body starts undeformed
        let body = crate::formulation::rigid_body(
            "arm",
            2.0,
            nalgebra::Vector3::zeros(),
            nalgebra::Matrix3::identity(),
            &InitialState::default(),
        )
        .expect("rigid body");
        let e = check_initial_modal(&input, &body).expect_err("dropped coordinates refused");
        assert_eq!(
            e.to_string(),
            "body 'arm': formulation rigid was given 2 initial modal coordinates but starts from \
             []: its constructor must pass `BodyInput::initial` (or `load::modal_request`) to the body"
        );
        let kept = BodyInput {
            initial: InitialState::default(),
            ..input
        };
        assert!(check_initial_modal(&kept, &body).is_ok());
    }
}
