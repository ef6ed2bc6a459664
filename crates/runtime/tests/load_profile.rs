//! A point force scaled by a time profile (`profile = { ... }` on a `[[force]]`) against the
//! closed-form motion of a free rigid mass: from rest, x(t) = (F/m)·F₂(t) with F₂ the second
//! antiderivative of the factor f(t), written out here independently of the runtime's profile
//! code (a smooth step, whose F₂ is a polynomial plus a sine, and a harmonic). Generalized-α is
//! second-order accurate, so halving the step must cut the error about four times.

use std::path::Path;

use flexbody_io::scene::parse_scene;
use flexbody_runtime::run::RunResult;
use std::f64::consts::PI;

const MASS: f64 = 3.0;
const FORCE_Z: f64 = -30.0;
const END: f64 = 0.2;

fn scene(profile: &str, step: f64) -> String {
    format!(
        r#"
[simulation]
end_time = {END}
step = {step:e}
integrator = "generalized-alpha"
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "mass"
formulation = "rigid"
mass = {MASS}
com = [0.0, 0.0, 0.0]
inertia = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]

[[force]]
name = "push"
kind = "point"
at = "mass"
value = [0.0, 0.0, {FORCE_Z}]
profile = {profile}

[[output]]
name = "p"
at = "mass"
quantity = "position"

[[output]]
name = "f"
at = "push"
quantity = "force"
"#
    )
}

fn run(text: &str) -> RunResult {
    let scene = parse_scene(text, Path::new("load_profile.toml")).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    flexbody_runtime::run::run(&built, "load_profile", &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"))
}

/// (time, column `col` of output `name`) of every recorded row.
fn series(r: &RunResult, name: &str, col: usize) -> Vec<(f64, f64)> {
    let (spec, data) = r.recorder.outputs().find(|(s, _)| s.name == name).unwrap();
    let times = r.recorder.times();
    data.chunks(spec.columns.len())
        .zip(times)
        .map(|(c, t)| (*t, c[col]))
        .collect()
}

/// The smooth step f = (t − T/(2π)·sin(2πt/T))/T for t < T, then 1: its value and its second
/// antiderivative from 0.
fn smooth_step(t: f64, d: f64) -> (f64, f64) {
    let w = 2.0 * PI / d;
    if t < d {
        let f = (t - (w * t).sin() / w) / d;
        let f2 = (t.powi(3) / 6.0 - (t - (w * t).sin() / w) / (w * w)) / d;
        (f, f2)
    } else {
        let f2_end = d * d / 6.0 - d * d / (4.0 * PI * PI);
        let s = t - d;
        (1.0, f2_end + d / 2.0 * s + s * s / 2.0)
    }
}

/// The largest |x_z(t) − (F/m)·F₂(t)| over the run, and the largest |F_z(t) − F·f(t)|.
fn errors(r: &RunResult, exact: impl Fn(f64) -> (f64, f64)) -> (f64, f64) {
    let z = series(r, "p", 2);
    let f = series(r, "f", 2);
    let dz = z
        .iter()
        .map(|(t, x)| (x - FORCE_Z / MASS * exact(*t).1).abs())
        .fold(0.0, f64::max);
    let df = f
        .iter()
        .map(|(t, v)| (v - FORCE_Z * exact(*t).0).abs())
        .fold(0.0, f64::max);
    (dz, df)
}

/// Runs `profile` at h = 1 ms and 0.5 ms and checks the recorded force (F·f(t) to round-off),
/// the motion at 1 ms (within `tolerance` of the travel) and the second order of the error.
fn check_against_closed_form(
    profile: &str,
    exact: impl Fn(f64) -> (f64, f64) + Copy,
    tolerance: f64,
) {
    let travel = (FORCE_Z / MASS * exact(END).1).abs();
    let (coarse, force_err) = errors(&run(&scene(profile, 1e-3)), exact);
    let (fine, _) = errors(&run(&scene(profile, 5e-4)), exact);
    assert!(
        force_err <= 1e-12 * FORCE_Z.abs(),
        "the recorded force is F·f(t): off by {force_err:e} N"
    );
    assert!(
        coarse < tolerance * travel,
        "h = 1 ms: {coarse:e} m of {travel:e} m"
    );
    let order = (coarse / fine).log2();
    assert!(
        order > 1.8,
        "second order expected: errors {coarse:e} → {fine:e} (order {order:.2})"
    );
}

#[test]
fn a_smooth_step_load_moves_a_free_mass_as_the_closed_form_says() {
    let d = 0.05;
    let profile = format!("{{ profile = \"smooth-step\", duration = {d} }}");
    check_against_closed_form(&profile, |t| smooth_step(t, d), 1e-4);
}

#[test]
fn a_harmonic_factor_gives_the_forced_motion_of_a_free_mass() {
    let nu = 10.0;
    let w = 2.0 * PI * nu;
    let profile = format!("{{ profile = \"harmonic\", amplitude = 1.0, frequency = {nu} }}");
    // f = sin(ωt): F₂ = t/ω − sin(ωt)/ω²
    check_against_closed_form(
        &profile,
        |t| ((w * t).sin(), t / w - (w * t).sin() / (w * w)),
        1e-2,
    );
}
