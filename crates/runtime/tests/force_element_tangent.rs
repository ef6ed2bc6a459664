//! The Newton tangents of the force elements — bushing, per-axis spring-damper
//! (docs/theory.md §15.5), spring-damper and rotational spring-damper (docs/theory.md §15.2) — through the
//! whole system against central differences, on the markers of every kind and of every
//! formulation: the interfaces "left" (RBE2) and "right" (RBE3), a mesh node and a frame
//! marker of a flexible block, frame markers (one with rotated axes) of a rigid link, and a
//! ground frame with rotated axes. Bushings in marker and in global axes with offsets and
//! preloads, one between two markers of the same flexible body, a per-axis bearing spring from
//! the ground.
//!
//! The reduced FFRF block (coarse tet10): as in tests/system_tangent.rs, (a) at rest without
//! gravity the whole stiffness, (b) at a moving deformed state with gravity the load part of
//! the stiffness (dampers on, so the marker-velocity terms are exercised) and the whole damping
//! matrix. Every other formulation (block_hex8, 99 nodes: ffrf-lumped, fncf, ffrf-full with
//! the Buckens frame and with the frame on the rigid RBE2 face, acf, gcms, linear): the load
//! part of the stiffness and of the damping at a moving deformed state — each body's own
//! tangent is that formulation's business (tests/conformance.rs), the elements' is checked here.
//! Run with `-- --nocapture` to see the measured errors.

use crate::fd_harness;

use std::path::Path;

use fd_harness::{block_file, block_file_for, damping_pairs, state, stiffness_pairs, worst, MODES};
use flexbody_runtime::force::{
    AxisSpringDamper, Bushing, BushingParameters, ElementAxes, RotationalSpringDamper, SpringDamper,
};
use flexbody_runtime::formulation::{
    rigid_body, Formulation, FormulationKind, InitialState, ModalDamping, RayleighDamping,
};
use flexbody_runtime::interaction::Load;
use flexbody_runtime::load::{load_ffrf_body, load_ffrf_body_with, FfrfRequest, InvariantSet};
use flexbody_runtime::load_ffrf_full::{
    load_ffrf_full_body, FfrfFullRequest, FrameChoice, ModelChoice,
};
use flexbody_runtime::load_fncf::load_fncf_body;
use flexbody_runtime::load_full::{
    load_acf_body, load_gcms_body, load_linear_body, FullRequest, GcmsRequest,
};
use flexbody_runtime::marker::MarkerSpec;
use flexbody_runtime::rotation::axis_angle;
use flexbody_runtime::system::{LoadEntry, MarkerRef, System};
use nalgebra::{Matrix3, Vector3};

/// Relative tolerance of every comparison.
const TOL: f64 = 1e-6;

/// The initial pose of the flexible block: moved and turned about a skew axis.
fn block_pose() -> InitialState {
    InitialState {
        position: Vector3::new(0.1, -0.05, 0.2),
        rotation: axis_angle(&Vector3::new(0.2, 0.4, 1.0), 0.3),
        ..InitialState::default()
    }
}

/// Rayleigh damping of the modal bodies.
fn modal_damping() -> ModalDamping {
    ModalDamping::Rayleigh {
        alpha: 0.5,
        beta: 1e-5,
    }
}

/// The system under test: the flexible block `block` (its node `node` a marker) and a rigid
/// link, joined by the force elements only.
fn system(block: Box<dyn Formulation>, node: usize, gravity: Vector3<f64>, dampers: f64) -> System {
    let link = rigid_body(
        "link",
        2.5,
        Vector3::new(0.15, 0.01, -0.02),
        Matrix3::new(0.01, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.035),
        &InitialState {
            position: Vector3::new(1.05, 0.35, 0.25),
            rotation: axis_angle(&Vector3::new(-0.3, 1.0, 0.2), 0.5),
            ..InitialState::default()
        },
    )
    .unwrap();
    let mut sys = System::new();
    sys.set_gravity(gravity);
    let b = sys.add_body(block).unwrap();
    let l = sys.add_body(Box::new(link)).unwrap();
    let right = sys
        .add_marker(b, &MarkerSpec::Interface("right".into()))
        .unwrap();
    let left = sys
        .add_marker(b, &MarkerSpec::Interface("left".into()))
        .unwrap();
    let node = sys.add_marker(b, &MarkerSpec::Node(node)).unwrap();
    let eye = sys
        .add_marker(
            b,
            &MarkerSpec::Frame {
                point: Vector3::new(0.6, 0.08, 0.02),
                orientation: axis_angle(&Vector3::new(0.5, 1.0, -0.2), 0.6),
            },
        )
        .unwrap();
    let frame =
        |point: Vector3<f64>, orientation: Matrix3<f64>| MarkerSpec::Frame { point, orientation };
    let pin = sys
        .add_marker(
            l,
            &frame(Vector3::new(-0.1, 0.02, 0.0), Matrix3::identity()),
        )
        .unwrap();
    let tilted = sys
        .add_marker(
            l,
            &frame(
                Vector3::new(0.2, -0.03, 0.05),
                axis_angle(&Vector3::new(1.0, -0.5, 0.3), 0.4),
            ),
        )
        .unwrap();
    let ground = MarkerRef::ground(
        Vector3::new(-0.2, 0.1, 0.3),
        axis_angle(&Vector3::new(0.3, 0.2, -1.0), 0.7),
    );
    let params = |scale: f64| BushingParameters {
        stiffness: [2e5, 3e5, 1e5, 1e3, 2e3, 3e3],
        damping: [300.0, 200.0, 100.0, 5.0, 6.0, 7.0].map(|c| c * dampers),
        offset: [0.01 * scale, -0.02, 0.03, 0.05, -0.04 * scale, 0.02],
        preload: [10.0, -20.0 * scale, 5.0, 1.0, 0.5, -2.0],
    };
    let bushing = |scale: f64, axes: ElementAxes| -> Box<dyn Load> {
        Box::new(Bushing::new(&params(scale), axes).unwrap())
    };
    let entries: Vec<(&str, Box<dyn Load>, Vec<MarkerRef>)> = vec![
        (
            "bushing-marker",
            bushing(1.0, ElementAxes::Marker),
            vec![right.clone(), tilted.clone()],
        ),
        (
            "bushing-global",
            bushing(-1.0, ElementAxes::Global),
            vec![tilted.clone(), node.clone()],
        ),
        (
            "bearing",
            Box::new(
                AxisSpringDamper::new(
                    Vector3::new(2e5, 2e5, 0.0),
                    Vector3::new(50.0, 80.0, 0.0) * dampers,
                    Vector3::new(0.01, 0.0, -0.02),
                    Vector3::zeros(),
                    ElementAxes::Global,
                )
                .unwrap(),
            ),
            vec![ground.clone(), left.clone()],
        ),
        (
            "mount",
            bushing(0.5, ElementAxes::Marker),
            vec![ground, pin.clone()],
        ),
        // both markers on the flexible block: the cross terms within one body
        (
            "across",
            bushing(0.3, ElementAxes::Marker),
            vec![left.clone(), right],
        ),
        (
            "spring",
            Box::new(SpringDamper::new(2e5, 300.0 * dampers, 0.2).unwrap()),
            vec![eye.clone(), pin.clone()],
        ),
        (
            "torsion",
            Box::new(
                RotationalSpringDamper::new(
                    Vector3::new(1e3, 2e3, 3e3),
                    Vector3::new(5.0, 6.0, 7.0) * dampers,
                )
                .unwrap(),
            ),
            vec![node, tilted],
        ),
        (
            "torsion-face",
            Box::new(
                RotationalSpringDamper::new(
                    Vector3::new(2e3, 1e3, 4e3),
                    Vector3::new(3.0, 8.0, 2.0) * dampers,
                )
                .unwrap(),
            ),
            vec![left, eye],
        ),
    ];
    for (name, load, markers) in entries {
        sys.add_load(LoadEntry {
            name: name.into(),
            load,
            markers,
        })
        .unwrap();
    }
    sys
}

/// The reduced FFRF block (coarse tet10, node 300) and the link.
fn ffrf_system(file: &Path, gravity: Vector3<f64>, dampers: f64) -> System {
    let req = FfrfRequest {
        modes: Some(MODES),
        damping: modal_damping(),
        initial: block_pose(),
    };
    let block = load_ffrf_body(file, "block", &req).expect("load the block");
    system(Box::new(block), 300, gravity, dampers)
}

#[test]
fn stiffness_at_rest_matches_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let sys = ffrf_system(&block_file(dir.path()), Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, false);
    let pairs = stiffness_pairs(&sys, &q, &v, false);
    worst(
        "ffrf: stiffness at rest, elastic + force elements",
        &pairs,
        TOL,
    );
}

#[test]
fn load_stiffness_and_damping_at_a_moving_state_match_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let file = block_file(dir.path());
    let g = Vector3::new(0.0, -9.81, 0.0);
    let sys = ffrf_system(&file, g, 1.0);
    let (q, v) = state(&sys, true);
    let pairs = stiffness_pairs(&sys, &q, &v, true);
    worst(
        "ffrf: stiffness of the elements with dampers, moving state",
        &pairs,
        TOL,
    );
    let pairs = damping_pairs(&sys, &q, &v, false);
    worst(
        "ffrf: damping, whole system at the moving state",
        &pairs,
        TOL,
    );
}

/// A rubber-like material for the hex8 block (E = 2e7 Pa, steel's density): its elastic
/// forces stay small, so that the load forces f − f_body lose no digits to the body's own.
fn soft() -> flexbody_reduce::material::Material {
    flexbody_reduce::material::Material {
        youngs_modulus: 2e7,
        poisson_ratio: 0.3,
        density: 7850.0,
    }
}

/// Node of block_hex8 used as a marker (inside the block, away from both faces).
const HEX8_NODE: usize = 50;

/// The flexible block of formulation `kind` from the block_hex8 file `file`; `interface_frame`:
/// ffrf-full with its frame on the rigid RBE2 face "left" (else the Buckens frame).
fn hex8_block(file: &Path, kind: FormulationKind, interface_frame: bool) -> Box<dyn Formulation> {
    let modal = FfrfRequest {
        modes: Some(MODES),
        damping: modal_damping(),
        initial: block_pose(),
    };
    let rayleigh = Some(RayleighDamping {
        alpha: 0.5,
        beta: 1e-5,
    });
    let full = FullRequest {
        initial: block_pose(),
        damping: rayleigh,
    };
    match kind {
        FormulationKind::FfrfLumped => Box::new(
            load_ffrf_body_with(file, "block", &modal, InvariantSet::Lumped).expect("ffrf-lumped"),
        ),
        FormulationKind::Fncf => Box::new(load_fncf_body(file, "block", &modal).expect("fncf")),
        FormulationKind::FfrfFull => {
            let model = if interface_frame {
                ModelChoice {
                    frame: Some(FrameChoice::Interface("left".into())),
                    rigid_rbe2: Some(true),
                }
            } else {
                ModelChoice::default()
            };
            let req = FfrfFullRequest {
                damping: modal_damping(),
                initial: block_pose(),
                model,
            };
            Box::new(load_ffrf_full_body(file, "block", &req).expect("ffrf-full"))
        }
        FormulationKind::Acf => Box::new(load_acf_body(file, "block", &full).expect("acf")),
        FormulationKind::Linear => {
            Box::new(load_linear_body(file, "block", &full).expect("linear"))
        }
        FormulationKind::Gcms => {
            let req = GcmsRequest {
                initial: block_pose(),
                damping: rayleigh,
            };
            Box::new(load_gcms_body(file, "block", &req).expect("gcms"))
        }
        other => panic!("no hex8 block of {other:?} in this test"),
    }
}

/// The load parts of the stiffness and of the damping at a moving deformed state, the force
/// elements on the markers of a `kind` block; returns the two worst relative errors.
fn check_elements_on(kind: FormulationKind, interface_frame: bool) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let uses = match kind {
        FormulationKind::Fncf => vec![FormulationKind::Ffrf],
        FormulationKind::FfrfLumped => vec![FormulationKind::Ffrf, FormulationKind::FfrfLumped],
        k => vec![k],
    };
    let file = block_file_for(dir.path(), "block_hex8.msh", soft(), uses);
    let block = hex8_block(&file, kind, interface_frame);
    let what = format!(
        "{}{}",
        block.kind().name(),
        if interface_frame {
            " (frame on the RBE2 face)"
        } else {
            ""
        }
    );
    let sys = system(block, HEX8_NODE, Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, true);
    let k = worst(
        &format!("{what}: stiffness of the elements with dampers, moving state"),
        &stiffness_pairs(&sys, &q, &v, true),
        TOL,
    );
    let c = worst(
        &format!("{what}: damping of the elements, moving state"),
        &damping_pairs(&sys, &q, &v, true),
        TOL,
    );
    (k, c)
}

#[test]
fn element_tangents_on_ffrf_lumped_markers() {
    check_elements_on(FormulationKind::FfrfLumped, false);
}

#[test]
fn element_tangents_on_fncf_markers() {
    check_elements_on(FormulationKind::Fncf, false);
}

#[test]
fn element_tangents_on_ffrf_full_markers_buckens_frame() {
    check_elements_on(FormulationKind::FfrfFull, false);
}

#[test]
fn element_tangents_on_ffrf_full_markers_frame_on_a_rigid_face() {
    check_elements_on(FormulationKind::FfrfFull, true);
}

#[test]
fn element_tangents_on_acf_markers() {
    check_elements_on(FormulationKind::Acf, false);
}

#[test]
fn element_tangents_on_gcms_markers() {
    check_elements_on(FormulationKind::Gcms, false);
}

#[test]
fn element_tangents_on_linear_markers() {
    check_elements_on(FormulationKind::Linear, false);
}
