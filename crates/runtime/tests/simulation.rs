//! The `Simulation` facade (docs/runtime.md, "The Simulation facade"): the bundled flexible
//! pendulum stepped by it equals `simulate`'s results file bit for bit; save → step → restore →
//! step repeats the step bit for bit; an input set every step of a co-simulation loop equals
//! the same load as a table; bad input gives the CLI's message or a typed error.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use flexbody_io::results::read_results;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::simulation::{Simulation, SimulationError};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Craig–Bampton body of the bundled pendulum (data/meshes/block_tet10.msh, interface
/// "left", 32 modes: `make demo`'s out/pendulum.h5), reduced once per run of the tests.
fn pendulum_body() -> &'static Path {
    static BODY: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &BODY
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let body = dir.path().join("pendulum.h5");
            let mut req = ReduceRequest::new(
                root().join("data/meshes/block_tet10.msh"),
                &body,
                32,
                Materials::uniform(Material::preset("steel").expect("steel preset")),
            );
            req.basis = BasisChoice::CraigBampton;
            req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
            reduce(&req, &Silent).unwrap();
            (dir, body)
        })
        .1
}

/// The bundled pendulum scene's text with its body file pointed at [`pendulum_body`] and
/// `extra` appended.
fn pendulum_text(extra: &str) -> String {
    let text = std::fs::read_to_string(root().join("data/scenes/pendulum.toml")).unwrap();
    let body = pendulum_body().to_str().unwrap();
    format!("{}\n{extra}", text.replace("../../out/pendulum.h5", body))
}

fn write_scene(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("pendulum.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn stepping_the_pendulum_equals_simulate_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), &pendulum_text(""));
    let by_cli = dir.path().join("cli.results.h5");
    let status = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&scene)
        .arg("-o")
        .arg(&by_cli)
        .arg("-q")
        .status()
        .unwrap();
    assert!(status.success());
    let mut sim = Simulation::from_scene_file(&scene).unwrap();
    // step by step to half the end time, then run_until the end
    while sim.time() < 0.5 {
        sim.step().unwrap();
    }
    assert_eq!(sim.steps_taken(), 500);
    let mut calls = 0;
    sim.run_until(sim.end_time(), &mut |_| calls += 1).unwrap();
    assert_eq!(calls, 500);
    let by_facade = dir.path().join("facade.results.h5");
    sim.write_results(&by_facade).unwrap();
    let (a, b) = (
        read_results(&by_cli).unwrap(),
        read_results(&by_facade).unwrap(),
    );
    assert_eq!(a.times.len(), 1001);
    assert_eq!(bits(&a.times), bits(&b.times));
    assert_eq!(a.outputs.len(), 2);
    for (x, y) in a.outputs.iter().zip(&b.outputs) {
        assert_eq!(x.spec, y.spec);
        assert_eq!(bits(&x.rows), bits(&y.rows), "output {}", x.spec.name);
    }
    assert_eq!(a.summary.steps, b.summary.steps);
    assert_eq!(a.summary.newton_iterations, b.summary.newton_iterations);
    assert_eq!(
        a.summary.energy_drift.to_bits(),
        b.summary.energy_drift.to_bits()
    );
    assert_eq!(b.summary.status, "complete");
    // the tip swung: the comparison is of a motion, not of a resting state
    let tip = sim.output("tip").unwrap();
    assert_eq!(tip.columns, ["x", "y", "z"]);
    let drop = (0..tip.rows())
        .map(|i| tip.row(0)[1] - tip.row(i)[1])
        .fold(0.0f64, f64::max);
    assert!(drop > 0.1, "the tip fell {drop} m");
}

#[test]
fn save_step_restore_step_repeats_the_step_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path(), &pendulum_text(""));
    let mut sim = Simulation::from_scene_file(&scene).unwrap();
    sim.run_until(0.2, &mut |_| {}).unwrap();
    let saved = sim.save().unwrap();
    assert_eq!(saved.time(), sim.time());
    let rows = sim.times().len();
    let mut first = Vec::new();
    for _ in 0..20 {
        sim.step().unwrap();
        first.push(sim.state().clone());
    }
    let tip_first = sim.output("tip").unwrap();
    let iterations = sim.stats().newton_iterations;
    sim.restore(&saved).unwrap();
    assert_eq!(sim.time(), saved.time());
    assert_eq!(sim.times().len(), rows, "later rows dropped");
    for s in &first {
        sim.step().unwrap();
        let now = sim.state();
        assert_eq!(now.time.to_bits(), s.time.to_bits());
        assert_eq!(
            bits(now.q.as_slice()),
            bits(s.q.as_slice()),
            "q at {}",
            s.time
        );
        assert_eq!(
            bits(now.v.as_slice()),
            bits(s.v.as_slice()),
            "v at {}",
            s.time
        );
        assert_eq!(
            bits(now.a.as_slice()),
            bits(s.a.as_slice()),
            "a at {}",
            s.time
        );
        assert_eq!(bits(now.lambda.as_slice()), bits(s.lambda.as_slice()));
    }
    // the same Newton iterations (the kept matrix was restored too) and the same rows
    assert_eq!(sim.stats().newton_iterations, iterations);
    let tip_again = sim.output("tip").unwrap();
    assert_eq!(bits(&tip_first.values), bits(&tip_again.values));
    // and the run goes on to the same end as one without the detour
    sim.run_to_end(&mut |_| {}).unwrap();
    let mut straight = Simulation::from_scene_file(&scene).unwrap();
    straight.run_to_end(&mut |_| {}).unwrap();
    assert_eq!(
        bits(&straight.output("tip").unwrap().values),
        bits(&sim.output("tip").unwrap().values)
    );
}

/// A tip force given by a table (so settable: no potential).
const PUSH: &str = r#"
[[force]]
name = "push"
kind = "point"
at = "arm#525"
table = [[0.0, 0.0, 0.0, 0.0], [0.05, 30.0, 10.0, 5.0], [0.1, -20.0, 0.0, 10.0]]
"#;

#[test]
fn an_input_set_every_step_equals_the_same_load_as_a_table() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = pendulum_text(PUSH).replace("end_time = 1.0", "end_time = 0.1");
    let reference_scene = write_scene(dir.path(), &text);
    let mut reference = Simulation::from_scene_file(&reference_scene).unwrap();
    reference.run_to_end(&mut |_| {}).unwrap();
    // the co-simulation: another table (the same value at t = 0 only), overridden by the
    // reference table's value at the end of each step, the one time a step evaluates a load
    text = text.replace(
        "table = [[0.0, 0.0, 0.0, 0.0], [0.05, 30.0, 10.0, 5.0], [0.1, -20.0, 0.0, 10.0]]",
        "table = [[0.0, 0.0, 0.0, 0.0], [1.0, 500.0, 500.0, 500.0]]",
    );
    let mut cosim = Simulation::from_scene_str(&text, dir.path()).unwrap();
    let names: Vec<&str> = cosim.inputs().iter().map(|i| i.name.as_str()).collect();
    assert_eq!(
        names,
        ["push.fx", "push.fy", "push.fz", "push.tx", "push.ty", "push.tz"]
    );
    assert_eq!(cosim.inputs()[0].unit, "N");
    assert_eq!(cosim.inputs()[3].unit, "N*m");
    let table = flexbody_runtime::force::TimeTable::from_rows(&[
        [0.0, 0.0, 0.0, 0.0],
        [0.05, 30.0, 10.0, 5.0],
        [0.1, -20.0, 0.0, 10.0],
    ])
    .unwrap();
    while cosim.time() < cosim.end_time() - 1e-12 {
        let f = table.value(cosim.time() + cosim.step_size());
        cosim.set_input("push.fx", f.x).unwrap();
        cosim.set_input("push.fy", f.y).unwrap();
        cosim.set_input("push.fz", f.z).unwrap();
        assert_eq!(cosim.input("push.fy").unwrap(), f.y);
        cosim.step().unwrap();
    }
    let (a, b) = (
        reference.output("tip").unwrap(),
        cosim.output("tip").unwrap(),
    );
    assert_eq!(bits(&a.values), bits(&b.values));
    // the load mattered: without it the tip is elsewhere
    let mut free = Simulation::from_scene_str(
        &pendulum_text("").replace("end_time = 1.0", "end_time = 0.1"),
        dir.path(),
    )
    .unwrap();
    free.run_to_end(&mut |_| {}).unwrap();
    let c = free.output("tip").unwrap();
    let last = a.rows() - 1;
    assert!((a.row(last)[0] - c.row(last)[0]).abs() > 1e-6);
    // the variables listing of a co-simulation wrapper: 6 inputs, then the output columns
    let vars = cosim.variables();
    assert_eq!(vars.len(), 6 + 3 + 3);
    assert!(vars[..6].iter().all(|v| v.input));
    assert_eq!(vars[6].name, "tip.x");
    assert_eq!(vars[6].unit, "m");
}

#[test]
fn bad_input_gives_the_cli_message_or_a_typed_error() {
    let dir = tempfile::tempdir().unwrap();
    // a missing file and an unknown key: the messages of `simulate`
    let missing = dir.path().join("nothing.toml");
    let e = Simulation::from_scene_file(&missing).err().unwrap();
    let cli = flexbody_io::scene::load_scene(&missing).err().unwrap();
    assert_eq!(e.to_string(), cli.to_string());
    assert!(e.to_string().contains("nothing.toml"), "{e}");
    let typo = pendulum_text("").replace("rho_inf = 0.8", "rho_inf = 0.8\nrhoinf = 0.7");
    let path = write_scene(dir.path(), &typo);
    let e = Simulation::from_scene_file(&path).err().unwrap();
    let cli = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&path)
        .arg("-q")
        .output()
        .unwrap();
    let printed = String::from_utf8_lossy(&cli.stderr);
    assert_eq!(printed.trim_end(), format!("error: {e}"));
    assert!(e.to_string().contains("rhoinf"), "{e}");
    // NaN input, unknown input and output, a time in the past
    let mut sim = Simulation::from_scene_str(&pendulum_text(PUSH), dir.path()).unwrap();
    let e = sim.set_input("push.fy", f64::NAN).err().unwrap();
    assert!(matches!(e, SimulationError::BadValue { .. }), "{e}");
    assert!(e.to_string().contains("push.fy") && e.to_string().contains("not finite"));
    let e = sim.set_input("pull.fy", 1.0).err().unwrap();
    assert!(e.to_string().contains("push.fx, push.fy"), "{e}");
    let e = sim.output("toe").err().unwrap();
    assert!(
        e.to_string().contains("outputs: tip, tip_deflection"),
        "{e}"
    );
    sim.step().unwrap();
    let e = sim.run_until(0.0, &mut |_| {}).err().unwrap();
    assert!(e.to_string().contains("restore a snapshot"), "{e}");
    let e = sim.run_until(f64::NAN, &mut |_| {}).err().unwrap();
    assert!(matches!(e, SimulationError::BadValue { .. }));
    // a snapshot of another simulation
    let mut other = Simulation::from_scene_str(&pendulum_text(""), dir.path()).unwrap();
    let foreign = other.save().unwrap();
    assert!(matches!(
        sim.restore(&foreign),
        Err(SimulationError::ForeignSnapshot)
    ));
}

#[test]
fn a_call_after_a_failed_step_is_refused_until_a_restore() {
    let dir = tempfile::tempdir().unwrap();
    // one Newton iteration and no halving: the first step cannot converge
    let text = pendulum_text("").replace(
        "rho_inf = 0.8",
        "rho_inf = 0.8\nmax_step_halvings = 0\nnewton = { max_iterations = 1 }",
    );
    let mut sim = Simulation::from_scene_str(&text, dir.path()).unwrap();
    let saved = sim.save().unwrap();
    let e = sim.step().err().unwrap();
    assert!(matches!(e, SimulationError::Runtime(_)), "{e}");
    assert!(e.to_string().contains("Newton did not converge"), "{e}");
    assert!(sim.failure().is_some());
    let again = sim.step().err().unwrap();
    assert!(matches!(again, SimulationError::Failed { .. }), "{again}");
    assert!(again.to_string().contains("Newton did not converge"));
    assert!(sim.summary().status.starts_with("failed at t = 0 s"));
    // the outputs up to the failure stay readable
    assert_eq!(sim.output("tip").unwrap().rows(), 1);
    sim.restore(&saved).unwrap();
    assert!(sim.failure().is_none());
    // set_state clears it too (and checks its input)
    let _ = sim.step();
    let (q, v) = (sim.state().q.clone(), sim.state().v.clone());
    assert!(sim.set_state(&q.as_slice()[1..], v.as_slice()).is_err());
    let mut bad = q.clone();
    bad[0] = f64::INFINITY;
    assert!(sim.set_state(bad.as_slice(), v.as_slice()).is_err());
    sim.set_state(q.as_slice(), v.as_slice()).unwrap();
    assert!(sim.failure().is_none());
}

/// A rigid pendulum (2 kg, centre of mass 0.5 m along x, hinged at the origin about z).
const RIGID_PENDULUM: &str = r#"
[simulation]
end_time = 0.3
step = 1e-3
integrator = "generalized-alpha"
rho_inf = 0.8
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "bob"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]
angular_velocity = [0.0, 0.0, 1.0]
markers = { tip = [1.0, 0.0, 0.0] }

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "bob"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "bob:tip"
quantity = "position"
"#;

#[test]
fn a_hand_built_pendulum_equals_the_scene_bit_for_bit() {
    use flexbody_runtime::formulation::{rigid_body, InitialState};
    use flexbody_runtime::integrator::Settings;
    use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
    use flexbody_runtime::marker::MarkerSpec;
    use flexbody_runtime::nalgebra::{Matrix3, Vector3};
    use flexbody_runtime::scene::Built;
    use flexbody_runtime::system::{JointEntry, MarkerRef, System};

    let dir = tempfile::tempdir().unwrap();
    let mut scene = Simulation::from_scene_str(RIGID_PENDULUM, dir.path()).unwrap();
    scene.run_to_end(&mut |_| {}).unwrap();
    // the same pendulum from the documented pieces only (docs/runtime.md, docs/theory.md §16.10)
    let mut system = System::new();
    system.set_gravity(Vector3::new(0.0, -9.81, 0.0));
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.1, 0.11));
    let initial = InitialState {
        angular_velocity: Vector3::new(0.0, 0.0, 1.0),
        ..InitialState::default()
    };
    let bob = rigid_body("bob", 2.0, Vector3::new(0.5, 0.0, 0.0), inertia, &initial).unwrap();
    let b = system.add_body(Box::new(bob)).unwrap();
    system
        .name_marker_point(b, "tip", Vector3::new(1.0, 0.0, 0.0))
        .unwrap();
    let pin = system
        .add_marker(
            b,
            &MarkerSpec::Frame {
                point: Vector3::zeros(),
                orientation: Matrix3::identity(),
            },
        )
        .unwrap();
    let (f0, f1) =
        joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &Matrix3::identity()).unwrap();
    let markers = [
        MarkerRef::ground(Vector3::zeros(), Matrix3::identity()),
        pin,
    ];
    let scale = system.joint_length_scale(&markers);
    system
        .add_joint(JointEntry {
            name: "hinge".into(),
            constraint: Box::new(GenericJoint::revolute(f0, f1, scale).unwrap()),
            markers,
        })
        .unwrap();
    let settings = Settings {
        step: 1e-3,
        end_time: 0.3,
        ..Settings::default()
    };
    let mut built = Built::from_system(system, settings).unwrap();
    built
        .add_marker_output("tip", "bob:tip", "position")
        .unwrap();
    let e = built
        .add_marker_output("tip2", "bob:toe", "position")
        .err()
        .unwrap();
    assert!(e.to_string().contains("toe"), "{e}");
    let e = built
        .add_marker_output("tip3", "bob:tip", "modal_coordinates")
        .err()
        .unwrap();
    assert!(e.to_string().contains("does not apply to a marker"), "{e}");
    let mut by_hand = Simulation::from_built(built, "hand-built pendulum").unwrap();
    by_hand.run_to_end(&mut |_| {}).unwrap();
    let (a, b) = (scene.output("tip").unwrap(), by_hand.output("tip").unwrap());
    assert_eq!(a.rows(), 301);
    assert_eq!(a.columns, b.columns);
    assert_eq!(bits(&a.values), bits(&b.values));
    assert_eq!(
        bits(scene.state().q.as_slice()),
        bits(by_hand.state().q.as_slice())
    );
    assert_eq!(
        scene.stats().newton_iterations,
        by_hand.stats().newton_iterations
    );
    // it swung
    assert!((a.row(300)[1] - a.row(0)[1]).abs() > 0.05);
    // and it writes the same results file as the scene would
    let file = dir.path().join("hand.results.h5");
    by_hand.write_results(&file).unwrap();
    let back = read_results(&file).unwrap();
    assert_eq!(bits(&back.output("tip").unwrap().rows), bits(&b.values));
}
