//! Scene outputs through the whole chain (scene text → system → run → recorder): joint reaction
//! force against Newton's law for a rigid pendulum, marker position and system energy.

use std::path::Path;

use flexbody_io::scene::parse_scene;

const SCENE: &str = r#"
[simulation]
end_time = END
step = 2e-4
integrator = "generalized-alpha"
rho_inf = 1.0
gravity = [0.0, -9.81, 0.0]
newton = { tolerance = 1e-13 }

[[body]]
name = "bob"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]
orientation = { axis = [0.0, 0.0, 1.0], angle_deg = ANGLE }
markers = { tip = [1.0, 0.0, 0.0] }

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "bob"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "reaction"
at = "hinge"
quantity = "reaction_force"

[[output]]
name = "tip"
at = "bob:tip"
quantity = "position"

[[output]]
name = "energy"
at = "system"
quantity = "energy"
"#;

fn run(angle_deg: f64, end: f64) -> flexbody_runtime::run::RunResult {
    let text = SCENE
        .replace("ANGLE", &format!("{angle_deg:.1}"))
        .replace("END", &format!("{end:.3}"));
    let scene = parse_scene(&text, Path::new("outputs.toml")).unwrap();
    let built = flexbody_runtime::scene::build(&scene).unwrap();
    flexbody_runtime::run::run(&built, "outputs", &mut |_| {}).unwrap()
}

fn column(r: &flexbody_runtime::run::RunResult, name: &str) -> Vec<Vec<f64>> {
    let (spec, rows) = r.recorder.outputs().find(|(s, _)| s.name == name).unwrap();
    rows.chunks(spec.columns.len())
        .map(|c| c.to_vec())
        .collect()
}

#[test]
fn hanging_pendulum_carries_its_weight() {
    let r = run(-90.0, 0.01);
    for row in column(&r, "reaction") {
        assert!((row[1] - 2.0 * 9.81).abs() < 1e-9, "{row:?}");
        assert!(row[0].abs() < 1e-9 && row[2].abs() < 1e-9);
    }
    let tip = column(&r, "tip");
    assert!((tip[0][1] + 1.0).abs() < 1e-12 && tip[0][0].abs() < 1e-12);
}

#[test]
fn reaction_at_the_bottom_is_weight_plus_centripetal_force() {
    // released horizontally; at the bottom ω² = 2 m g d / I_hinge, the hinge pulls with
    // m g + m d ω² (the tangential force vanishes there)
    let (m, g, d) = (2.0, 9.81, 0.5);
    let i_hinge = 0.11 + m * d * d;
    let r = run(0.0, 0.6);
    let tip = column(&r, "tip");
    let reaction = column(&r, "reaction");
    // bottom = the sample where the tip's x is largest... the tip is at x = 0 when hanging
    let k = (1..tip.len())
        .find(|&k| tip[k - 1][0] > 0.0 && tip[k][0] <= 0.0)
        .expect("reaches the bottom");
    let t = |k: usize| k as f64 * 2e-4;
    let frac = tip[k - 1][0] / (tip[k - 1][0] - tip[k][0]);
    let fy = reaction[k - 1][1] + frac * (reaction[k][1] - reaction[k - 1][1]);
    let expected = m * g + m * d * 2.0 * m * g * d / i_hinge;
    let rel = (fy - expected).abs() / expected;
    println!(
        "bottom at t ≈ {:.5} s: F_y = {fy:.6} N, expected {expected:.6} N, rel {rel:.2e}",
        t(k - 1) + frac * 2e-4
    );
    assert!(rel < 1e-4, "reaction {fy} vs {expected}");
    // energy: total constant, kinetic at the bottom = m g d
    let e = column(&r, "energy");
    let drift = e
        .iter()
        .map(|row| (row[4] - e[0][4]).abs())
        .fold(0.0, f64::max)
        / (m * g * d);
    println!("energy drift {drift:.2e} of m g d");
    assert!(drift < 1e-6);
}
