//! The runtime embedded as a Rust library (docs/runtime.md, "Embedding as a Rust library"):
//! a point load set every step of a co-simulation loop, markers found by reference string,
//! the refused values and the joint placement check.

use std::path::Path;

use flexbody_io::scene::parse_scene;
use flexbody_runtime::force::{LoadError, LoadFrame, LoadValue, PointLoad, TimeTable};
use flexbody_runtime::formulation::{rigid_body, InitialState};
use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, State};
use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
use flexbody_runtime::marker::MarkerSpec;
use flexbody_runtime::nalgebra::{Matrix3, Vector3};
use flexbody_runtime::scene::{build, Built};
use flexbody_runtime::system::{JointEntry, LoadSetError, MarkerLookupError, MarkerRef, System};
use flexbody_runtime::RuntimeError;

/// The force table of the pendulum's tip \[s; N\].
const TABLE: [[f64; 4]; 3] = [
    [0.0, 0.0, 0.0, 0.0],
    [0.05, 3.0, 1.0, 0.5],
    [0.1, -2.0, 0.0, 1.0],
];

/// A rigid pendulum on a revolute joint with a global point force at its tip given by `force`
/// (a `table = ...` line), a ground frame and a spring.
fn scene(force: &str) -> Built {
    let text = format!(
        r#"
[simulation]
end_time = 0.1
step = 1e-3
integrator = "generalized-alpha"
rho_inf = 0.8
gravity = [0.0, -9.81, 0.0]

[[ground]]
name = "seat"
position = [2.0, 0.0, 0.0]

[[body]]
name = "bob"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]
markers = {{ tip = [1.0, 0.0, 0.0] }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "bob"]
axis = [0.0, 0.0, 1.0]

[[force]]
name = "push"
kind = "point"
at = "bob:tip"
{force}

[[force]]
name = "spring"
kind = "spring-damper"
between = ["ground:seat", "bob:tip"]
stiffness = 50.0

[[force]]
name = "weight"
kind = "point"
at = "bob"
value = [0.0, -1.0, 0.0]
"#
    );
    let scene = parse_scene(&text, Path::new("embedding.toml")).expect("valid scene");
    build(&scene).expect("builds")
}

fn table_text(rows: &[[f64; 4]]) -> String {
    let rows: Vec<String> = rows
        .iter()
        .map(|r| format!("[{:?}, {:?}, {:?}, {:?}]", r[0], r[1], r[2], r[3]))
        .collect();
    format!("table = [{}]", rows.join(", "))
}

/// Steps `built` `n` times, calling `before(system, t_next)` before each step (and before
/// the initial accelerations with t = 0); returns the states after each step.
fn run(mut built: Built, n: usize, mut before: impl FnMut(&mut System, f64)) -> Vec<State> {
    let h = built.settings.step;
    before(&mut built.system, 0.0);
    let (q, v) = built.system.initial_state();
    let mut state = initial_accelerations(&built.system, 0.0, q, v).unwrap();
    let mut ga = GeneralizedAlpha::new(built.settings.clone(), &built.system, &state);
    let mut states = Vec::new();
    for _ in 0..n {
        before(&mut built.system, state.time + h);
        ga.step(&built.system, &mut state).unwrap();
        states.push(state.clone());
    }
    assert_eq!(ga.stats().rejected_steps, 0);
    states
}

#[test]
fn a_load_set_every_step_equals_the_same_load_as_a_time_table() {
    let table = TimeTable::from_rows(&TABLE).unwrap();
    let reference = run(scene(&table_text(&TABLE)), 100, |_, _| {});
    // the co-simulation: a one-row table (no potential, so settable), set by name before each
    // step to the table's value at the step's end time, the only time a step evaluates it
    let mut handle = None;
    let cosim = run(
        scene(&table_text(&[[0.0, 9.0, 9.0, 9.0]])),
        100,
        |sys, t| {
            let h = *handle.get_or_insert_with(|| sys.point_load_handle("push").unwrap());
            sys.set_point_load(h, table.value(t), Vector3::zeros())
                .unwrap();
        },
    );
    let moved = (reference[99].q.clone() - reference[0].q.clone()).norm();
    assert!(moved > 1e-3, "the pendulum moved {moved:.3e}");
    for (a, b) in reference.iter().zip(&cosim) {
        assert_eq!(a.time, b.time);
        // bit for bit: the same values at the same times through the same integrator path
        assert_eq!(a.q, b.q, "t = {}", a.time);
        assert_eq!(a.v, b.v, "t = {}", a.time);
    }
}

#[test]
fn markers_are_found_by_the_scene_reference_strings() {
    let mut built = scene(&table_text(&TABLE));
    let sys = &mut built.system;
    let tip = sys.find_marker("bob:tip").unwrap();
    // the marker the scene made for the load is the one found
    assert_eq!(tip, sys.loads()[0].markers[0]);
    let (q, v) = sys.initial_state();
    let k = sys.marker_kinematics(&tip, q.as_slice(), v.as_slice());
    assert!((k.position - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
    let seat = sys.find_marker("ground:seat").unwrap();
    let ks = sys.marker_kinematics(&seat, q.as_slice(), v.as_slice());
    assert_eq!(ks.position, Vector3::new(2.0, 0.0, 0.0));
    let frame = sys.find_marker("bob").unwrap();
    assert_eq!(frame, sys.find_marker("bob").unwrap());
    assert!(matches!(
        sys.find_marker("ground").unwrap(),
        MarkerRef::Ground(_)
    ));
    let cases: [(&str, &str); 7] = [
        ("arm#3", r#"unknown body "arm" in "arm#3"; bodies: "bob""#),
        // misspelt: the closest spelling
        (
            "bobb#3",
            r#"unknown body "bobb" (did you mean "bob"?) in "bobb#3"; bodies: "bob""#,
        ),
        (
            "ground:sat",
            r#"unknown ground frame "sat" (did you mean "seat"?) in "ground:sat""#,
        ),
        (
            "ground:base",
            r#"unknown ground frame "base" in "ground:base"; ground frames: "seat""#,
        ),
        (
            "bob#x",
            "after '#' comes a 0-based mesh node index (an integer ≥ 0), found \"x\"",
        ),
        ("#2", r##"marker reference "#2": names no body"##),
        ("bob:", r#"has nothing after ':'; markers of "bob": "tip""#),
    ];
    for (reference, expected) in cases {
        let e = sys.find_marker(reference).unwrap_err().to_string();
        assert!(e.contains(expected), "{reference}: {e}");
    }
    // a rigid body has no interfaces: the body's own message, with the string
    let e = sys.find_marker("bob:left").unwrap_err();
    assert!(matches!(e, MarkerLookupError::Marker { .. }), "{e}");
    assert!(
        e.to_string().starts_with("marker reference \"bob:left\": "),
        "{e}"
    );
    let e = sys.find_marker("bob@[1, 0, 0]").unwrap_err().to_string();
    assert!(e.contains("name the node as \"bob#<node>\""), "{e}");
}

#[test]
fn refused_load_values_name_the_load_and_keep_its_value() {
    let mut built = scene(&table_text(&TABLE));
    let sys = &mut built.system;
    let push = sys.point_load_handle("push").unwrap();
    let e = sys
        .set_point_load(push, Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros())
        .unwrap_err();
    assert!(
        matches!(
            &e,
            LoadSetError::Value {
                source: LoadError::NonFiniteVector { .. },
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("load \"push\": point force [N] must have finite"),
        "{e}"
    );
    let e = sys
        .set_point_load(
            push,
            Vector3::zeros(),
            Vector3::new(0.0, f64::INFINITY, 0.0),
        )
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("point torque [N·m] must have finite"),
        "{e}"
    );
    // still the table: refused values change nothing
    let (q, v) = sys.initial_state();
    let m = sys.marker_kinematics(&sys.loads()[0].markers[0], q.as_slice(), v.as_slice());
    let mut out = flexbody_runtime::interaction::LoadEval::zeros(1);
    sys.loads()[0].load.evaluate(0.05, &[&m], &mut out);
    assert_eq!(out.force[0], Vector3::new(3.0, 1.0, 0.5));
    let e = sys.point_load_handle("gust").unwrap_err().to_string();
    assert_eq!(
        e,
        r#"unknown load "gust"; loads: "push", "spring", "weight""#
    );
    let e = sys.point_load_handle("psuh").unwrap_err().to_string();
    assert_eq!(
        e,
        r#"unknown load "psuh" (did you mean "push"?); loads: "push", "spring", "weight""#
    );
    let e = sys.point_load_handle("spring").unwrap_err().to_string();
    assert!(
        e.contains("\"spring\" is not a point force or torque"),
        "{e}"
    );
    let weight = sys.point_load_handle("weight").unwrap();
    let e = sys
        .set_point_load(weight, Vector3::zeros(), Vector3::zeros())
        .unwrap_err();
    assert!(
        matches!(
            &e,
            LoadSetError::Value {
                source: LoadError::HasPotential,
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string().contains("create it with LoadValue::External"),
        "{e}"
    );
}

/// A 2 kg rigid body at `position` with a marker at its frame origin.
fn body_at(position: Vector3<f64>) -> (System, MarkerRef) {
    let initial = InitialState {
        position,
        ..InitialState::default()
    };
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.1, 0.11));
    let bob = rigid_body("bob", 2.0, Vector3::zeros(), inertia, &initial).unwrap();
    let mut sys = System::new();
    let b = sys.add_body(Box::new(bob)).unwrap();
    let m = sys
        .add_marker(
            b,
            &MarkerSpec::Frame {
                point: Vector3::zeros(),
                orientation: Matrix3::identity(),
            },
        )
        .unwrap();
    (sys, m)
}

fn hinge(sys: &mut System, m: MarkerRef, joint: GenericJoint) -> Result<usize, RuntimeError> {
    sys.add_joint(JointEntry {
        name: "hinge".into(),
        constraint: Box::new(joint),
        markers: [MarkerRef::ground(Vector3::zeros(), Matrix3::identity()), m],
    })
}

#[test]
fn a_joint_whose_markers_do_not_meet_is_refused() {
    let (f0, f1) =
        joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &Matrix3::identity()).unwrap();
    let (mut sys, m) = body_at(Vector3::new(0.3, 0.0, 0.4));
    let e = hinge(&mut sys, m, GenericJoint::revolute(f0, f1, 0.5).unwrap()).unwrap_err();
    let RuntimeError::JointPlacement { distance, .. } = &e else {
        panic!("{e}")
    };
    assert!((distance - 0.5).abs() < 1e-15, "{distance}");
    let text = e.to_string();
    assert!(
        text.starts_with(
            "joint 'hinge': its markers ground at [0, 0, 0] m and marker 0 of body 'bob' are \
             5.000e-1 m apart in the directions it locks (x, y, z;"
        ),
        "{text}"
    );
    assert!(
        text.contains("place the bodies so that the two marker points coincide"),
        "{text}"
    );
    // a prismatic joint along z leaves z free: 0.4 m along the axis is accepted, 0.3 m across not
    let (mut sys, m) = body_at(Vector3::new(0.0, 0.0, 0.4));
    hinge(&mut sys, m, GenericJoint::prismatic(f0, f1, 0.5).unwrap()).unwrap();
    let (mut sys, m) = body_at(Vector3::new(0.3, 0.0, 0.4));
    let e = hinge(&mut sys, m, GenericJoint::prismatic(f0, f1, 0.5).unwrap()).unwrap_err();
    assert!(
        e.to_string()
            .contains("3.000e-1 m apart in the directions it locks (x, y;"),
        "{e}"
    );
    // within the tolerance (1e-5 of the system's size) it is accepted
    let (mut sys, m) = body_at(Vector3::new(1e-9, 0.0, 0.0));
    hinge(&mut sys, m, GenericJoint::revolute(f0, f1, 0.5).unwrap()).unwrap();
}

#[test]
fn a_point_load_added_in_code_is_set_through_its_handle() {
    let (mut sys, m) = body_at(Vector3::zeros());
    let load = PointLoad::force(LoadValue::External(Vector3::zeros()), LoadFrame::Global).unwrap();
    let h = sys.add_point_load("thrust", load, m.clone()).unwrap();
    assert_eq!(sys.point_load_handle("thrust").unwrap(), h);
    // free body, F = 4 N along x for 10 steps of 1 ms: x = F t² / (2 m) for a constant force
    // (generalized-α integrates a constant force exactly)
    let (q, v) = sys.initial_state();
    sys.set_point_load(h, Vector3::new(4.0, 0.0, 0.0), Vector3::zeros())
        .unwrap();
    let mut state = initial_accelerations(&sys, 0.0, q, v).unwrap();
    let settings = flexbody_runtime::integrator::Settings {
        step: 1e-3,
        ..Default::default()
    };
    let mut ga = GeneralizedAlpha::new(settings, &sys, &state);
    for _ in 0..10 {
        ga.step(&sys, &mut state).unwrap();
    }
    let x = sys
        .marker_kinematics(&m, state.q.as_slice(), state.v.as_slice())
        .position
        .x;
    let exact = 4.0 * 0.01f64.powi(2) / (2.0 * 2.0);
    assert!((x - exact).abs() < 1e-12 * exact.max(1.0), "{x} vs {exact}");
}
