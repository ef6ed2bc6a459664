//! The set-up warning for geometric stiffening whose unit load cases were solved for a free body
//! (a free-free basis under inertia relief, docs/theory.md §13.11) on a body that a joint holds
//! at a point (`fixed`, `revolute`, `spherical`, a `generic` joint locking x, y and z): the joint
//! reacts the body's inertial loads, inertia relief replaces that reaction by a uniform
//! acceleration, so the prestress misses the tension the joint puts in and the body is
//! under-stiffened (docs/scene-format.md, "Geometric stiffening of a rotating blade: which
//! basis": a blade held at its hub, first flap frequency 8.6 % low at Ω = 3 ω₀).

use flexbody_io::body::{
    is_free_support, BodyReader, GEOMETRIC_STIFFNESS, GEOMETRIC_STIFFNESS_NODAL,
};
use flexbody_io::scene::{self, BodyModel, Formulation, GeometricCases, JointKind, Scene};

use crate::error::RuntimeError;

/// The measured under-stiffening the warning quotes: first flap frequency of a blade held at
/// its hub with a free-free basis against a Craig–Bampton basis at Ω = 3 ω₀ \[%\]
/// (docs/scene-format.md).
pub const FREE_BASIS_ERROR_PERCENT: f64 = 8.6;

/// True if joint kind `kind` holds its markers' points together in all three directions.
fn holds_a_point(kind: &JointKind) -> bool {
    match kind {
        JointKind::Spherical | JointKind::Revolute { .. } | JointKind::Fixed => true,
        JointKind::Generic { lock } => lock[..3].iter().all(|&l| l),
        JointKind::Prismatic { .. } | JointKind::Cylindrical { .. } => false,
    }
}

/// The geometric-stiffness group a stiffened body reads (`/geometric_stiffness` for the modal
/// formulations, `/geometric_stiffness_nodal` for ffrf-full) with its body file; `None` for a
/// body without stiffening.
fn stiffened_part(body: &scene::Body) -> Option<(&'static str, &std::path::Path)> {
    let on = |g: &Option<scene::Located<GeometricCases>>| {
        g.as_ref().is_some_and(|g| g.value.centrifugal())
    };
    match &body.model {
        BodyModel::Ffrf(f) if on(&f.geometric_stiffness) => {
            Some((GEOMETRIC_STIFFNESS, f.file.value.as_path()))
        }
        BodyModel::Full(f)
            if f.formulation == Formulation::FfrfFull && on(&f.geometric_stiffness) =>
        {
            Some((GEOMETRIC_STIFFNESS_NODAL, f.file.value.as_path()))
        }
        _ => None,
    }
}

/// The first joint of `scene` that holds `body` at a point, with the marker it holds.
fn holding_joint<'a>(scene: &'a Scene, body: &str) -> Option<(&'a scene::Joint, String)> {
    scene
        .joints
        .iter()
        .filter(|j| holds_a_point(&j.kind))
        .find_map(|j| {
            j.between
                .iter()
                .find(|m| m.value.body() == Some(body))
                .map(|m| (j, m.value.to_string()))
        })
}

/// One warning per stiffened body of `scene` whose unit cases were solved for a free body and
/// that a joint holds at a point (module docs); reads only the `@support` text of the body
/// file's geometric-stiffness group.
pub(crate) fn free_support_warnings(scene: &Scene) -> Result<Vec<String>, RuntimeError> {
    let mut out = Vec::new();
    for body in &scene.bodies {
        let Some((part, file)) = stiffened_part(body) else {
            continue;
        };
        let name = &body.name.value;
        let Some((joint, marker)) = holding_joint(scene, name) else {
            continue;
        };
        let Some(support) = BodyReader::open(file)?.geometric_support(part)? else {
            continue;
        };
        if is_free_support(&support) {
            out.push(warning(name, &joint.name.value, &marker, file));
        }
    }
    Ok(out)
}

fn warning(body: &str, joint: &str, marker: &str, file: &std::path::Path) -> String {
    format!(
        "body '{body}': `geometric_stiffness` uses unit load cases solved for a free body under \
         inertia relief ({} was reduced with a free-free basis, or none), but joint '{joint}' holds it at '{marker}': \
         the prestress lacks the tension the joint's reaction puts in, so the body is \
         under-stiffened (a blade held at its hub: first flap frequency \
         {FREE_BASIS_ERROR_PERCENT} % low at 3 × its first bending frequency). Make the body \
         file with `reduce --basis cb --interface <the face at the joint> --geometric-stiffness` \
         (docs/scene-format.md, \"Geometric stiffening of a rotating blade: which basis\")",
        file.display()
    )
}
