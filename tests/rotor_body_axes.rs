//! The kept iteration matrix in body axes (docs/theory.md §16.7) on a spinning body: the
//! bundled rotor shaft (`data/meshes/rotor_hex8.msh`, free-free, 8 modes) on two per-axis
//! spring-dampers, spinning at 50 Hz, 200 steps of h = 1e-4 s. Against the earlier global-axes
//! matrix (`Settings::body_axes = false`) of the same run: the refreshes fall from nearly every
//! step to the first one and the Newton iterations per step from 4 to 2, while the motion is the
//! same to round-off at a tight Newton tolerance; and a rigid body on a hinge (a joint: the
//! body keeps the global form) is unaffected.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};
use flexbody_runtime::run::RunResult;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The rotor body file (made once per test binary).
fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let out = dir.path().join("rotor.h5");
            let mut req = ReduceRequest::new(
                root().join("data/meshes/rotor_hex8.msh"),
                &out,
                8,
                Materials::uniform(Material::preset("steel").expect("steel preset")),
            );
            req.interfaces = vec![
                ("left".to_string(), InterfaceKind::Rbe3),
                ("right".to_string(), InterfaceKind::Rbe3),
            ];
            reduce(&req, &Silent).unwrap();
            (dir, out)
        })
        .1
}

/// The bundled rotor scene with this test's body file, 200 steps and `newton` settings.
fn rotor_scene(newton: &str) -> String {
    let text = std::fs::read_to_string(root().join("data/scenes/rotor.toml")).unwrap();
    let file = body_file().to_str().unwrap();
    text.lines()
        .map(|l| match l.split('=').next().unwrap_or("").trim() {
            "file" => format!("file = {file:?}"),
            "end_time" => "end_time = 0.02".to_string(),
            "step" => format!("{l}\nnewton = {{ {newton} }}"),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn run(text: &str, body_axes: bool) -> RunResult {
    let scene =
        flexbody_io::scene::parse_scene(text, &root().join("data/scenes/rotor.toml")).unwrap();
    let mut built = flexbody_runtime::scene::build(&scene).unwrap();
    built.settings.body_axes = body_axes;
    flexbody_runtime::run::run(&built, "rotor", &mut |_| {}).unwrap()
}

/// Rows of output `name`.
fn output(r: &RunResult, name: &str) -> Vec<f64> {
    r.recorder
        .outputs()
        .find(|(s, _)| s.name == name)
        .map(|(_, rows)| rows.to_vec())
        .unwrap_or_else(|| panic!("no output {name}"))
}

/// Largest difference of two 3-column outputs relative to the first one's range of motion.
fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let mut range = 0.0f64;
    for d in 0..3 {
        let col = a.iter().skip(d).step_by(3);
        let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
        range = range.max(hi - lo);
    }
    assert!(range > 0.0);
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max)
        / range
}

#[test]
fn spinning_rotor_keeps_its_matrix_and_its_motion() {
    let text = rotor_scene("tolerance = 1e-10");
    let (new, old) = (run(&text, true), run(&text, false));
    let steps = new.summary.steps as f64;
    let (new_its, old_its) = (
        new.summary.newton_iterations as f64 / steps,
        old.summary.newton_iterations as f64 / steps,
    );
    eprintln!(
        "body axes: {} factorisations, {new_its:.2} its/step; global axes: {} factorisations, \
         {old_its:.2} its/step",
        new.stats.factorizations, old.stats.factorizations
    );
    assert!(new.stats.factorizations as f64 <= 0.1 * steps);
    assert!(old.stats.factorizations as f64 >= 0.5 * steps);
    assert!(new_its <= 2.5 && old_its >= 3.5);
    assert_eq!(new.summary.rejected_steps, 0);
    // the same solution: at a tight tolerance the difference is round-off (1e-15 m on a
    // 3e-6 m motion of the mid-span node)
    let tight = rotor_scene("tolerance = 1e-13");
    let (a, b) = (run(&tight, true), run(&tight, false));
    for name in ["centre", "rim"] {
        let d = relative_difference(&output(&a, name), &output(&b, name));
        eprintln!("{name}: {d:.2e} of its range");
        assert!(d < 1e-8, "{name}: {d:.2e}");
    }
}

#[test]
fn a_jointed_body_keeps_the_global_form() {
    // the rotor hinged at its left face: its iteration matrix is not kept in body axes, and the
    // two settings differ only by the velocity rows' rate term (same refresh rule)
    let text = rotor_scene("tolerance = 1e-13").replace(
        "[[force]]\nname = \"bearing_left\"",
        "[[joint]]\nname = \"hinge\"\nkind = \"revolute\"\nbetween = [\"ground:seat_left\", \
         \"rotor:left\"]\naxis = [0.0, 0.0, 1.0]\n\n[[force]]\nname = \"bearing_left\"",
    );
    assert!(text.contains("[[joint]]"));
    let (a, b) = (run(&text, true), run(&text, false));
    eprintln!(
        "hinged: {} and {} factorisations in {} steps",
        a.stats.factorizations, b.stats.factorizations, a.summary.steps
    );
    // the global form refreshes as the hinged body turns (body axes would keep one matrix)
    assert!(a.stats.factorizations as f64 >= 0.5 * a.summary.steps as f64);
    let d = relative_difference(&output(&a, "centre"), &output(&b, "centre"));
    assert!(d < 1e-8, "{d:.2e}");
}
