//! Valid scenes parse to exactly the values written, with defaults filled in and spans kept.

use super::{line_of, Folder};
use crate::scene::{
    BodyModel, Damping, ForceFrame, ForceKind, Formulation, Integrator, JacobianKind, JointKind,
    LinearSolverKind, LoadHistory, MarkerRef, Orientation, OutputTarget, Quantity, RigidMass,
};

const FULL: &str = r#"# every feature once
[simulation]
end_time = 2.5
step = 5e-4
integrator = "rk4"
rho_inf = 0.6
gravity = [0.0, -9.81, 0.0]
newton = { tolerance = 1e-8, max_iterations = 20, jacobian = "finite-difference", modified = false, linear_solver = "iterative", linear_tolerance = 1e-6 }
max_step_halvings = 3
output_every = 10

[[body]]
name = "arm"
formulation = "ffrf"
file = "arm.h5"
modes = 3
position = [1.0, 2.0, 3.0]
orientation = { axis = [0.0, 0.0, 2.0], angle_deg = 90.0 }
velocity = [0.5, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 1.5]
initial_modal_coordinates = [1e-3, 0.0, -2e-3]
initial_modal_velocities = [0.5, -0.25, 0.0]
damping = { modal = [0.01, 0.02, 0.03] }
markers = { tip = [1.0, 0.05, 0.0] }

[[body]]
name = "crank"
formulation = "rigid"
mass = 2.0
com = [0.05, 0.0, 0.0]
inertia = [[1e-3, 0, 0], [0, 4e-3, 1e-4], [0, 1e-4, 4e-3]]
orientation = { euler_parameters = [0.0, 0.6000003, 0.0, 0.8000004] }
markers = { pin = [0.1, 0.0, 0.0], hub = [0.0, 0.0, 0.0] }

[[body]]
name = "link_2"
formulation = "rigid"
file = "arm.h5"
orientation = { matrix = [[0, -1, 0], [1, 0, 0], [0, 0, 1]] }

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 3.0]
position = [0.0, 0.0, 0.0]

[[joint]]
kind = "spherical"
between = ["arm:tip", "crank:pin"]

[[joint]]
kind = "generic"
between = ["crank", "link_2#17"]
lock = [true, true, true, false, false, true]

[[force]]
name = "push"
kind = "point"
at = "arm:right"
table = [[0.0, 0.0, 0.0, 0.0], [0.5, 0.0, -10.0, 0.0], [1.0, 0.0, -10.0, 0.0]]

[[force]]
kind = "torque"
at = "crank:hub"
value = [0.0, 0.0, 2.0]
frame = "marker"

[[force]]
name = "spring"
kind = "spring-damper"
between = ["ground", "crank:pin"]
stiffness = 1e4
damping = 5
length = 0.2

[[force]]
kind = "rotational-spring-damper"
between = ["crank", "link_2"]
stiffness = [1.0, 2.0, 3.0]
damping = 0.5

[[output]]
name = "tip.position"
at = "arm#4"
quantity = "position"

[[output]]
name = "hinge_force"
at = "hinge"
quantity = "reaction_force"

[[output]]
name = "q"
at = "arm"
quantity = "modal_coordinates"

[[output]]
name = "energy"
at = "system"
quantity = "energy"

[[output]]
name = "crank_energy"
at = "crank"
quantity = "energy"

[[output]]
name = "frame_omega"
at = "link_2"
quantity = "angular_velocity"
"#;

#[test]
fn full_scene_parses_to_the_values_written() {
    let f = Folder::new();
    let scene = f.parse(FULL).unwrap_or_else(|e| panic!("{e}"));

    let s = &scene.simulation;
    assert_eq!(
        (s.end_time, s.step, s.integrator),
        (2.5, 5e-4, Integrator::Rk4)
    );
    assert_eq!((s.rho_inf, s.gravity), (0.6, [0.0, -9.81, 0.0]));
    assert_eq!(s.newton.tolerance, 1e-8);
    assert_eq!(s.newton.max_iterations, 20);
    assert_eq!(s.newton.jacobian, JacobianKind::FiniteDifference);
    assert!(!s.newton.modified);
    assert_eq!(
        (s.newton.linear_solver, s.newton.linear_tolerance),
        (LinearSolverKind::Iterative, 1e-6)
    );
    assert_eq!((s.max_step_halvings, s.output_every), (3, 10));

    let arm = scene.body("arm").expect("arm");
    assert_eq!(arm.formulation(), Formulation::Ffrf);
    assert_eq!(arm.position, [1.0, 2.0, 3.0]);
    assert_eq!(arm.velocity, [0.5, 0.0, 0.0]);
    assert_eq!(arm.angular_velocity, [0.0, 0.0, 1.5]);
    match &arm.orientation {
        Orientation::AxisAngle { axis, angle } => {
            assert_eq!(*axis, [0.0, 0.0, 1.0]);
            assert!((angle - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        }
        other => panic!("axis-angle expected, got {other:?}"),
    }
    let BodyModel::Ffrf(ffrf) = &arm.model else {
        panic!("ffrf expected")
    };
    assert_eq!(ffrf.file.value, f.path().join("arm.h5"));
    assert_eq!(
        scene.locate(&ffrf.file.span),
        format!(
            "{}:{}:8",
            f.scene_path().display(),
            line_of(FULL, "file = \"arm.h5\"")
        )
    );
    assert_eq!(ffrf.modes.as_ref().map(|m| m.value), Some(3));
    assert_eq!(
        ffrf.initial_modal_coordinates.as_ref().unwrap().value,
        vec![1e-3, 0.0, -2e-3]
    );
    assert_eq!(
        ffrf.initial_modal_velocities.as_ref().unwrap().value,
        vec![0.5, -0.25, 0.0]
    );
    assert_eq!(
        ffrf.damping.as_ref().unwrap().value,
        Damping::ModalPerMode(vec![0.01, 0.02, 0.03])
    );
    assert_eq!(arm.marker("tip").unwrap().point.value, [1.0, 0.05, 0.0]);

    let crank = scene.body("crank").expect("crank");
    let BodyModel::Rigid(RigidMass::Given(m)) = &crank.model else {
        panic!("given mass expected")
    };
    assert_eq!((m.mass, m.com), (2.0, [0.05, 0.0, 0.0]));
    assert_eq!(
        m.inertia,
        [[1e-3, 0.0, 0.0], [0.0, 4e-3, 1e-4], [0.0, 1e-4, 4e-3]]
    );
    let Orientation::EulerParameters(e) = crank.orientation else {
        panic!("Euler parameters")
    };
    assert!(
        (e[1] - 0.6).abs() < 1e-15 && (e[3] - 0.8).abs() < 1e-15 && e[0] == 0.0 && e[2] == 0.0,
        "{e:?}"
    );
    let names: Vec<&str> = crank.markers.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["hub", "pin"]);

    let link = scene.body("link_2").expect("link_2");
    assert_eq!(
        link.file().map(|p| p.value.clone()),
        Some(f.path().join("arm.h5"))
    );
    assert!(matches!(
        link.model,
        BodyModel::Rigid(RigidMass::FromFile(_))
    ));
    assert_eq!(
        link.orientation,
        Orientation::Matrix([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    );

    let names: Vec<&str> = scene.joints.iter().map(|j| j.name.value.as_str()).collect();
    assert_eq!(names, ["hinge", "joint2", "joint3"]);
    let hinge = scene.joint("hinge").unwrap();
    assert_eq!(
        hinge.kind,
        JointKind::Revolute {
            axis: [0.0, 0.0, 1.0]
        }
    );
    assert_eq!(hinge.between[0].value, MarkerRef::Ground);
    assert_eq!(
        hinge.between[1].value,
        MarkerRef::Named {
            body: "arm".into(),
            name: "left".into()
        }
    );
    assert_eq!(hinge.position.as_ref().map(|p| p.value), Some([0.0; 3]));
    assert_eq!(scene.joints[1].kind, JointKind::Spherical);
    assert_eq!(scene.joints[1].position, None);
    assert_eq!(
        scene.joints[2].kind,
        JointKind::Generic {
            lock: [true, true, true, false, false, true]
        }
    );
    assert_eq!(
        scene.joints[2].between[0].value,
        MarkerRef::Frame {
            body: "crank".into()
        }
    );
    assert_eq!(
        scene.joints[2].between[1].value,
        MarkerRef::Node {
            body: "link_2".into(),
            index: 17
        }
    );
    assert_eq!(
        scene.locate(&scene.joints[1].name.span),
        format!(
            "{}:{}:1",
            f.scene_path().display(),
            line_of(FULL, "[[joint]]\nkind = \"spherical\"")
        )
    );

    let ForceKind::Point(push) = &scene.forces[0].kind else {
        panic!("point force")
    };
    assert_eq!(scene.forces[0].name.value, "push");
    assert_eq!(push.frame, ForceFrame::Global);
    assert_eq!(
        push.history,
        LoadHistory::Table(vec![
            [0.0, 0.0, 0.0, 0.0],
            [0.5, 0.0, -10.0, 0.0],
            [1.0, 0.0, -10.0, 0.0]
        ])
    );
    let ForceKind::Torque(torque) = &scene.forces[1].kind else {
        panic!("torque")
    };
    assert_eq!(scene.forces[1].name.value, "force2");
    assert_eq!(
        (torque.frame, &torque.history),
        (ForceFrame::Marker, &LoadHistory::Constant([0.0, 0.0, 2.0]))
    );
    let ForceKind::SpringDamper(spring) = &scene.forces[2].kind else {
        panic!("spring")
    };
    assert_eq!(
        (spring.stiffness, spring.damping, spring.length),
        (1e4, 5.0, Some(0.2))
    );
    let ForceKind::RotationalSpringDamper(rot) = &scene.forces[3].kind else {
        panic!("rotational")
    };
    assert_eq!((rot.stiffness, rot.damping), ([1.0, 2.0, 3.0], [0.5; 3]));

    let outputs: Vec<(&str, &OutputTarget, Quantity)> = scene
        .outputs
        .iter()
        .map(|o| (o.name.value.as_str(), &o.target.value, o.quantity))
        .collect();
    assert_eq!(
        outputs,
        [
            (
                "tip.position",
                &OutputTarget::Marker(MarkerRef::Node {
                    body: "arm".into(),
                    index: 4
                }),
                Quantity::Position
            ),
            (
                "hinge_force",
                &OutputTarget::Joint("hinge".into()),
                Quantity::ReactionForce
            ),
            (
                "q",
                &OutputTarget::Body("arm".into()),
                Quantity::ModalCoordinates
            ),
            ("energy", &OutputTarget::System, Quantity::Energy),
            (
                "crank_energy",
                &OutputTarget::Body("crank".into()),
                Quantity::Energy
            ),
            (
                "frame_omega",
                &OutputTarget::Marker(MarkerRef::Frame {
                    body: "link_2".into()
                }),
                Quantity::AngularVelocity
            ),
        ]
    );
}

/// `formulation = "fncf"` is a modal body with exactly the keys of ffrf.
#[test]
fn fncf_takes_the_keys_of_ffrf() {
    let f = Folder::new();
    let text = FULL.replacen("formulation = \"ffrf\"", "formulation = \"fncf\"", 1);
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    let arm = scene.body("arm").expect("arm");
    assert_eq!(arm.formulation(), Formulation::Fncf);
    assert!(Formulation::Fncf.is_modal() && Formulation::Ffrf.is_modal());
    assert!(!Formulation::Acf.is_modal() && !Formulation::Rigid.is_modal());
    let BodyModel::Ffrf(b) = &arm.model else {
        panic!("a modal body expected")
    };
    assert_eq!(b.formulation, Formulation::Fncf);
    assert_eq!(b.modes.as_ref().map(|m| m.value), Some(3));
    assert_eq!(
        b.initial_modal_coordinates
            .as_ref()
            .map(|z| z.value.clone()),
        Some(vec![1e-3, 0.0, -2e-3])
    );
    assert_eq!(
        b.damping.as_ref().map(|d| d.value.clone()),
        Some(Damping::ModalPerMode(vec![0.01, 0.02, 0.03]))
    );
    assert!(scene.body("arm").unwrap().file().is_some());
    // a mass property is refused naming the formulation
    let text = text.replacen("modes = 3", "modes = 3\nmass = 2.0", 1);
    let err = f
        .parse(&text)
        .expect_err("mass on an fncf body")
        .to_string();
    assert!(
        err.contains("an fncf body (its mass comes from its file)"),
        "{err}"
    );
}

#[test]
fn defaults_are_filled_in() {
    let f = Folder::new();
    let scene = f.parse(super::BASE).unwrap_or_else(|e| panic!("{e}"));
    let s = &scene.simulation;
    assert_eq!(
        (s.rho_inf, s.gravity, s.max_step_halvings, s.output_every),
        (0.8, [0.0; 3], 8, 1)
    );
    assert_eq!((s.newton.tolerance, s.newton.max_iterations), (1e-10, 12));
    assert_eq!(
        (s.newton.jacobian, s.newton.modified),
        (JacobianKind::Analytic, true)
    );
    assert_eq!(
        (s.newton.linear_solver, s.newton.linear_tolerance),
        (LinearSolverKind::Direct, 1e-6)
    );
    let arm = scene.body("arm").unwrap();
    assert_eq!(
        arm.orientation,
        Orientation::EulerParameters([1.0, 0.0, 0.0, 0.0])
    );
    assert_eq!(
        (arm.position, arm.velocity, arm.angular_velocity),
        ([0.0; 3], [0.0; 3], [0.0; 3])
    );
    let BodyModel::Ffrf(ffrf) = &arm.model else {
        panic!("ffrf")
    };
    assert!(
        ffrf.modes.is_none() && ffrf.damping.is_none() && ffrf.initial_modal_coordinates.is_none()
    );
    let ForceKind::Point(p) = &scene.forces[0].kind else {
        panic!("point")
    };
    assert_eq!(p.frame, ForceFrame::Global);
}

/// The bundled example (data/scenes/pendulum.toml) is valid once its body file exists, and the
/// user documentation shows exactly the same text.
#[test]
fn bundled_pendulum_example_is_valid_and_documented() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("data/scenes/pendulum.toml")).expect("example");
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("data/scenes")).unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    std::fs::write(dir.path().join("out/pendulum.h5"), b"stand-in").unwrap();
    let scene_path = dir.path().join("data/scenes/pendulum.toml");
    let scene = crate::scene::parse_scene(&text, &scene_path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.simulation.end_time, 1.0);
    assert_eq!(scene.simulation.step, 1e-3);
    assert_eq!(scene.simulation.gravity, [0.0, -9.81, 0.0]);
    let arm = scene.body("arm").unwrap();
    assert_eq!(
        arm.file().unwrap().value,
        dir.path().join("data/scenes/../../out/pendulum.h5")
    );
    let hinge = &scene.joints[0];
    assert_eq!(
        hinge.kind,
        JointKind::Revolute {
            axis: [0.0, 0.0, 1.0]
        }
    );
    assert_eq!(
        hinge.between[1].value,
        MarkerRef::Named {
            body: "arm".into(),
            name: "left".into()
        }
    );
    assert_eq!(
        scene.outputs[0].target.value,
        OutputTarget::Marker(MarkerRef::Node {
            body: "arm".into(),
            index: 525
        })
    );

    let docs = std::fs::read_to_string(root.join("docs/scene-format.md")).expect("docs");
    let start = docs
        .find("```toml\n# Flexible pendulum")
        .expect("pendulum example in the docs")
        + "```toml\n".len();
    let end = start + docs[start..].find("```").expect("end of the example");
    assert_eq!(
        &docs[start..end],
        text,
        "docs/scene-format.md and data/scenes/pendulum.toml differ"
    );
}

#[test]
fn work_is_an_output_of_the_system() {
    let f = Folder::new();
    let text = super::with(
        FULL,
        "name = \"energy\"\nat = \"system\"\nquantity = \"energy\"",
        "name = \"work\"\nat = \"system\"\nquantity = \"work\"",
    );
    let scene = f.parse(&text).unwrap();
    let work = scene
        .outputs
        .iter()
        .find(|o| o.name.value == "work")
        .expect("the work output");
    assert_eq!(work.quantity, Quantity::Work);
    assert_eq!(work.target.value, OutputTarget::System);
    assert_eq!(Quantity::Work.name(), "work");
}
