//! Drive set-points as co-simulation inputs (docs/theory.md §14.9): the bundled rigid driven arm
//! (data/scenes/driven_arm.toml) with its input `hinge.velocity` set between steps equals the
//! scene whose drive is the equivalent `steps` table — bit for bit at velocity and position
//! level, to round-off at acceleration level; setting the profile's own value reproduces the
//! scene to round-off; snapshots keep the set-points; bad values are refused.

use std::path::PathBuf;

use flexbody_runtime::simulation::{InputSource, Simulation, SimulationError};

fn scene_text() -> String {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    std::fs::read_to_string(root.join("data/scenes/driven_arm.toml")).unwrap()
}

/// The arm's scene with its drive replaced by `drive` (the text after `drive = `).
fn with_drive(drive: &str) -> String {
    scene_text().replace(
        "drive = { velocity = 2.0 }         # rad/s",
        &format!("drive = {drive}"),
    )
}

fn open(text: &str) -> Simulation {
    Simulation::from_scene_str(text, std::env::temp_dir()).unwrap()
}

/// Runs `sim` to its end, calling `before_step` with it before each step.
fn run(mut sim: Simulation, mut before_step: impl FnMut(&mut Simulation)) -> Simulation {
    while sim.time() < sim.end_time() - 1e-9 {
        before_step(&mut sim);
        sim.step().unwrap();
    }
    sim
}

/// All recorded values of all outputs, in order.
fn values(sim: &Simulation) -> Vec<f64> {
    sim.outputs().into_iter().flat_map(|o| o.values).collect()
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Asserts that `a` and `b` record the same rows bit for bit, naming the first difference.
fn assert_same(a: &Simulation, b: &Simulation) {
    for (x, y) in a.outputs().iter().zip(b.outputs()) {
        let w = x.columns.len();
        if let Some(i) =
            (0..x.values.len()).find(|&i| x.values[i].to_bits() != y.values[i].to_bits())
        {
            panic!(
                "output {} column {} at t = {}: {} vs {}",
                x.name,
                x.columns[i % w],
                x.times[i / w],
                x.values[i],
                y.values[i]
            );
        }
    }
}

/// Per output column, the largest |a − b| / (1 + |a|), as "output.column" and the figure.
fn column_differences(a: &Simulation, b: &Simulation) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    for (x, y) in a.outputs().iter().zip(b.outputs()) {
        let w = x.columns.len();
        for (c, name) in x.columns.iter().enumerate() {
            let col = |v: &[f64]| v.iter().skip(c).step_by(w).copied().collect::<Vec<f64>>();
            out.push((
                format!("{}.{name}", x.name),
                max_rel(&col(&x.values), &col(&y.values)),
            ));
        }
    }
    out
}

/// Largest |a − b| / (1 + |a|).
fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + x.abs()))
        .fold(0.0, f64::max)
}

/// The step at which each (time, value) of `changes` is set: the first step with t ≥ time.
fn set_at(sim: &mut Simulation, name: &str, changes: &[(f64, f64)]) {
    let (t, h) = (sim.time(), sim.step_size());
    for &(at, v) in changes {
        if (t - at).abs() < 0.5 * h {
            sim.set_input(name, v).unwrap();
        }
    }
}

/// The `steps` table rows of a base value from t = 0 and `changes` at the grid times of `sim`.
fn steps_rows(base: f64, changes: &[(f64, f64)], h: f64) -> String {
    let mut rows = vec![format!("[0.0, {base:?}]")];
    for &(t, v) in changes {
        let k = (t / h).round();
        rows.push(format!("[{:?}, {v:?}]", k * h));
    }
    rows.join(", ")
}

#[test]
fn the_drive_is_an_input_with_its_level_and_unit() {
    let sim = open(&scene_text());
    let names: Vec<&str> = sim.inputs().iter().map(|i| i.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "push.fx",
            "push.fy",
            "push.fz",
            "push.tx",
            "push.ty",
            "push.tz",
            "hinge.velocity"
        ]
    );
    let drive = &sim.inputs()[6];
    assert_eq!(drive.unit, "rad/s");
    assert_eq!(
        drive.source,
        InputSource::Drive {
            joint: "hinge".into(),
            level: "velocity"
        }
    );
    let vars = sim.variables();
    let unit = |n: &str| vars.iter().find(|v| v.name == n).unwrap().unit.clone();
    assert_eq!(unit("hinge.velocity"), "rad/s");
    assert_eq!(unit("motor.coordinate"), "rad");
    assert_eq!(unit("motor.reaction"), "N*m");
    assert_eq!(unit("motor.power"), "W");
    let travel = open(
        &with_drive("{ acceleration = 1.0 }")
            .replace("kind = \"revolute\"", "kind = \"prismatic\""),
    );
    let i = travel.inputs().last().unwrap();
    assert_eq!((i.name.as_str(), i.unit), ("hinge.acceleration", "m/s^2"));
}

#[test]
fn setting_the_profiles_own_value_reproduces_the_scene_to_round_off() {
    let reference = run(open(&scene_text()), |_| {});
    let cosim = run(open(&scene_text()), |s| {
        let own = s.input("hinge.velocity").unwrap();
        assert_eq!(own, 2.0);
        s.set_input("hinge.velocity", own).unwrap();
    });
    let (a, b) = (values(&reference), values(&cosim));
    let d = max_rel(&a, &b);
    // s = s(tₙ) + 2 (t − tₙ) instead of 2 t: the coordinate differs in its last bits only
    assert!(d < 1e-13, "largest relative difference {d:e}");
    // and the set-point did something: a different value moves the arm elsewhere
    let other = run(open(&scene_text()), |s| {
        s.set_input("hinge.velocity", 2.5).unwrap()
    });
    assert!(max_rel(&a, &values(&other)) > 1e-3);
}

#[test]
fn a_velocity_set_point_changed_mid_run_equals_a_steps_table_bit_for_bit() {
    let changes = [(0.05, 3.0), (0.12, -1.0), (0.121, 0.5)];
    let cosim = run(open(&scene_text()), |s| {
        set_at(s, "hinge.velocity", &changes)
    });
    let rows = steps_rows(2.0, &changes, 1e-3);
    let table = open(&with_drive(&format!(
        "{{ velocity = {{ profile = \"steps\", table = [{rows}] }} }}"
    )));
    assert!(table.inputs().iter().any(|i| i.name == "hinge.velocity"));
    let reference = run(table, |_| {});
    assert_same(&cosim, &reference);
    // the drive followed the set-points: rate column of the motor output at the end
    let motor = cosim.output("motor").unwrap();
    let last = motor.row(motor.rows() - 1);
    assert!((last[2] - 0.5).abs() < 1e-4, "rate {}", last[2]);
}

#[test]
fn position_and_acceleration_set_points_equal_their_steps_tables() {
    // position: held at 0, then stepped by 0.02 rad and back (bit for bit)
    let changes = [(0.05, 0.02), (0.15, 0.0)];
    let base = with_drive("{ position = 0.0 }");
    let cosim = run(open(&base), |s| set_at(s, "hinge.position", &changes));
    let rows = steps_rows(0.0, &changes, 1e-3);
    let reference = run(
        open(&with_drive(&format!(
            "{{ position = {{ profile = \"steps\", table = [{rows}] }} }}"
        ))),
        |_| {},
    );
    assert_same(&cosim, &reference);
    let motor = cosim.output("motor").unwrap();
    let at = |t: f64| {
        motor.row(
            motor
                .times
                .iter()
                .position(|x| (x - t).abs() < 1e-9)
                .unwrap(),
        )[0]
    };
    assert!((at(0.1) - 0.02).abs() < 1e-9 && at(0.2).abs() < 1e-9);
    // acceleration with an initial rate: s = s₀ + ṡ₀ τ + u τ²/2 against v₀ t + ∫∫f (round-off)
    let changes = [(0.07, -4.0), (0.14, 1.5)];
    let base = with_drive("{ acceleration = 1.0, initial_velocity = 0.5 }");
    let cosim = run(open(&base), |s| set_at(s, "hinge.acceleration", &changes));
    let rows = steps_rows(1.0, &changes, 1e-3);
    let reference = run(
        open(&with_drive(&format!(
            "{{ acceleration = {{ profile = \"steps\", table = [{rows}] }}, initial_velocity = \
             0.5 }}"
        ))),
        |_| {},
    );
    // measured: coordinates 1e-16, the rate 1e-13, the motor torque and power 1e-10 (the
    // multiplier is the second difference of the coordinate over h²: its round-off × 1e6)
    for (column, d) in column_differences(&cosim, &reference) {
        let limit = if column.ends_with("reaction") || column.ends_with("power") {
            1e-9
        } else {
            1e-12
        };
        assert!(d < limit, "{column}: largest relative difference {d:e}");
    }
}

#[test]
fn snapshots_keep_set_points_and_a_start_again_takes_them_at_t0() {
    let mut sim = open(&scene_text());
    sim.run_until(0.05, &mut |_| {}).unwrap();
    let saved = sim.save().unwrap();
    sim.set_input("hinge.velocity", 4.0).unwrap();
    sim.run_to_end(&mut |_| {}).unwrap();
    let changed = values(&sim);
    sim.restore(&saved).unwrap();
    assert_eq!(sim.input("hinge.velocity").unwrap(), 2.0);
    sim.run_to_end(&mut |_| {}).unwrap();
    let plain = run(open(&scene_text()), |_| {});
    assert_same(&sim, &plain);
    assert_ne!(bits(&changed), bits(&values(&plain)));
    // set at t = 0 and started again: the consistent start takes the set-point
    let mut sim = open(&scene_text());
    sim.set_input("hinge.velocity", 3.0).unwrap();
    sim.start_again().unwrap();
    let sim = run(sim, |_| {});
    let three = run(open(&with_drive("{ velocity = 3.0 }")), |_| {});
    assert_same(&sim, &three);
}

#[test]
fn bad_drive_inputs_are_refused_with_a_message() {
    let mut sim = open(&scene_text());
    let e = sim.set_input("hinge.velocity", f64::NAN).unwrap_err();
    assert!(matches!(e, SimulationError::BadValue { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("not finite; give a finite value in rad/s"),
        "{e}"
    );
    assert_eq!(sim.input("hinge.velocity").unwrap(), 2.0);
    let e = sim.set_input("hinge.position", 1.0).unwrap_err();
    assert!(e.to_string().contains("hinge.velocity"), "{e}");
    // a misspelt input or output names the closest spelling
    let e = sim.set_input("hinge.velocty", 1.0).unwrap_err();
    assert!(matches!(e, SimulationError::UnknownInput { .. }), "{e}");
    assert!(
        e.to_string().starts_with(
            "unknown input \"hinge.velocty\" (did you mean \"hinge.velocity\"?); inputs: \
             push.fx, "
        ),
        "{e}"
    );
    let e = sim.input("push.fq").unwrap_err().to_string();
    assert!(
        e.contains("(did you mean \"push.fx\", \"push.fy\" or \"push.fz\"?)"),
        "{e}"
    );
    let e = sim.output("motr").err().unwrap().to_string();
    assert_eq!(
        e,
        "unknown output \"motr\" (did you mean \"motor\"?); outputs: tip, motor"
    );
    let e = sim.latest_row("colour").unwrap_err().to_string();
    assert_eq!(e, "unknown output \"colour\"; outputs: tip, motor");
    sim.step().unwrap();
    let e = sim.start_again().unwrap_err();
    assert!(e.to_string().contains("before the first step only"), "{e}");
    // a steps table with no rows is refused where it is written
    let text = with_drive("{ velocity = { profile = \"steps\", table = [] } }");
    let e = Simulation::from_scene_str(&text, std::env::temp_dir())
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("needs at least 1 row [t, value]"),
        "{e}"
    );
}
