//! The energy balance of a run (docs/theory.md §17) through the whole chain (scene text →
//! system → run → summary and `work` output): with the dissipated work (structural damping,
//! spring-dampers) and the external work (time-table and follower loads) booked, the drift
//! max |E + W_diss − W_ext − E(0)| / scale is the integrator's own error (≤ 1e-6 at the steps
//! chosen here, ρ∞ = 1, Newton tolerance 1e-13), whereas |E − E(0)| / scale alone is far larger;
//! and W_diss, W_ext agree with closed-form integrals of an oscillator and of free bodies.

use std::path::{Path, PathBuf};

use flexbody_io::scene::parse_scene;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::run::RunResult;

/// Largest balance error the accounted runs may have (relative to the drift's scale).
const BALANCE: f64 = 1e-6;

fn run_text(text: &str, name: &str) -> RunResult {
    let scene = parse_scene(text, &std::env::temp_dir().join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{name}: {e}"));
    flexbody_runtime::run::run(&built, name, &mut |_| {}).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn output(r: &RunResult, name: &str) -> Vec<Vec<f64>> {
    let (spec, rows) = r
        .recorder
        .outputs()
        .find(|(s, _)| s.name == name)
        .unwrap_or_else(|| panic!("no output {name}"));
    rows.chunks(spec.columns.len())
        .map(|c| c.to_vec())
        .collect()
}

/// What the drift would be without the work terms: max |E − E(0)| over the `energy` output
/// rows (total in column 4), over the same scale as the summary's drift.
fn drift_without_work(r: &RunResult) -> f64 {
    let e = output(r, "energy");
    let e0 = e[0][4];
    e.iter().map(|row| (row[4] - e0).abs()).fold(0.0, f64::max) / r.balance.scale
}

/// The `work` output agrees with the summary: its last row is the run's work, and its
/// `balance` column, over the scale, never exceeds the drift (it is sampled at the output
/// times, the drift at every 10th step; here every step is output).
fn check_work_output(r: &RunResult, name: &str) {
    let w = output(r, "work");
    let last = w.last().unwrap();
    assert_eq!(last[0], r.balance.work.dissipated, "{name}");
    assert_eq!(last[1], r.balance.work.external, "{name}");
    assert_eq!(w[0], vec![0.0, 0.0, 0.0], "{name}");
    let e = output(r, "energy");
    for (k, (wr, er)) in w.iter().zip(&e).enumerate() {
        let expected = er[4] + wr[0] - wr[1] - r.balance.initial_energy;
        assert!(
            (wr[2] - expected).abs() <= 1e-12 * r.balance.scale,
            "{name}, row {k}: balance {} vs E + W_diss − W_ext − E0 = {expected}",
            wr[2]
        );
        if k % 10 == 0 {
            assert!(wr[2].abs() / r.balance.scale <= r.summary.energy_drift * (1.0 + 1e-12));
        }
    }
}

const OUTPUTS: &str = r#"
[[output]]
name = "energy"
at = "system"
quantity = "energy"

[[output]]
name = "work"
at = "system"
quantity = "work"
"#;

/// A rigid pendulum (2 kg, centre of mass 0.5 m from the hinge, tip marker at 1 m) hinged
/// about z at (1, 0, 0), released horizontally under gravity; `extra` adds forces.
fn rigid_pendulum(end: f64, step: f64, extra: &str) -> String {
    format!(
        r#"
[simulation]
end_time = {end}
step = {step}
integrator = "generalized-alpha"
rho_inf = 1.0
gravity = [0.0, -9.81, 0.0]
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "bob"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]
position = [1.0, 0.0, 0.0]
markers = {{ tip = [1.0, 0.0, 0.0] }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "bob"]
axis = [0.0, 0.0, 1.0]
{extra}
{OUTPUTS}"#
    )
}

fn report(name: &str, r: &RunResult, without: f64) {
    println!(
        "{name}: drift {:.2e} (without work terms {without:.2e}), W_diss {:.6e} J, W_ext {:.6e} J, \
         scale {:.4e} J, {} steps",
        r.summary.energy_drift,
        r.balance.work.dissipated,
        r.balance.work.external,
        r.balance.scale,
        r.summary.steps
    );
}

/// Checks an accounted run: drift ≤ [`BALANCE`], the same figure without the work terms at
/// least 1000 × larger (so the work terms are what makes it small), the `work` output.
fn check_accounted(name: &str, r: &RunResult) {
    let without = drift_without_work(r);
    report(name, r, without);
    assert!(
        r.summary.energy_drift <= BALANCE,
        "{name}: drift {:.2e} > {BALANCE:e}",
        r.summary.energy_drift
    );
    assert!(
        without > 1e3 * r.summary.energy_drift.max(1e-12) && without > 1e-3,
        "{name}: without the work terms the figure is only {without:.2e}"
    );
    check_work_output(r, name);
}

#[test]
fn spring_damper_pendulum_balances_its_dissipation() {
    // translational: from the ground origin to the tip (2 m at release, free length 1.2 m)
    let spring = r#"
[[force]]
name = "spring"
kind = "spring-damper"
between = ["ground", "bob:tip"]
stiffness = 40.0
damping = 3.0
length = 1.2
"#;
    let r = run_text(&rigid_pendulum(2.0, 2e-4, spring), "spring");
    check_accounted("spring-damper pendulum, h = 2e-4 s, rho_inf = 1", &r);
    // rotational on the hinge: isotropic, so its spring part has a potential
    let rotational = r#"
[[force]]
name = "hinge-damper"
kind = "rotational-spring-damper"
between = ["ground", "bob"]
stiffness = 5.0
damping = 0.8
"#;
    let r = run_text(&rigid_pendulum(2.0, 2e-4, rotational), "rotational");
    check_accounted(
        "rotational spring-damper pendulum, h = 2e-4 s, rho_inf = 1",
        &r,
    );
}

#[test]
fn pendulum_under_a_time_table_force_balances_its_external_work() {
    // a force at the tip from a table (ramp up, reverse, off), global and following the tip
    for frame in ["global", "marker"] {
        let force = format!(
            r#"
[[force]]
name = "push"
kind = "point"
at = "bob:tip"
frame = "{frame}"
table = [[0.0, 0.0, 0.0, 0.0], [0.4, 0.0, -30.0, 0.0], [0.9, 10.0, 25.0, 0.0], [1.2, 0.0, 0.0, 0.0]]

[[force]]
name = "twist"
kind = "torque"
at = "bob"
frame = "{frame}"
value = [0.0, 0.0, 2.0]
"#
        );
        let r = run_text(&rigid_pendulum(1.5, 1e-4, &force), "table");
        check_accounted(
            &format!("pendulum under a {frame} table force, h = 1e-4 s, rho_inf = 1"),
            &r,
        );
        assert!(r.balance.work.dissipated == 0.0 && r.balance.work.external.abs() > 1.0);
    }
}

/// `dir/soft.h5`: block_hex8 (1 × 0.1 × 0.1 m, 99 nodes), steel with E / 1e4 (first bending
/// mode ≈ 6 Hz, so a 1e-3 s step resolves it), 6 free-free modes, interface `left` (RBE2), for
/// the formulations `uses`.
fn soft_block(dir: &Path, uses: Vec<FormulationKind>) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = dir.join("soft.h5");
    let mut steel = Material::preset("steel").expect("steel preset");
    steel.youngs_modulus *= 1e-4;
    let mut req = ReduceRequest::new(
        root.join("data/meshes/block_hex8.msh"),
        &out,
        6,
        Materials::uniform(steel),
    );
    req.basis = BasisChoice::Free;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = uses;
    reduce(&req, &Silent).expect("reduce block_hex8");
    out
}

fn flexible_pendulum(file: &Path, damping: &str, step: f64) -> String {
    body_pendulum(file, "ffrf", damping, step, 1.0)
}

fn body_pendulum(file: &Path, formulation: &str, damping: &str, step: f64, end: f64) -> String {
    format!(
        r#"
[simulation]
end_time = {end}
step = {step}
integrator = "generalized-alpha"
rho_inf = 1.0
gravity = [0.0, -9.81, 0.0]
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "arm"
formulation = "{formulation}"
file = {file:?}
damping = {damping}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]
{OUTPUTS}"#,
        file = file.display().to_string()
    )
}

#[test]
fn damped_flexible_pendulum_balances_its_structural_damping() {
    let dir = tempfile::tempdir().unwrap();
    let file = soft_block(dir.path(), vec![FormulationKind::Ffrf]);
    for (damping, what) in [
        ("{ modal = 0.05 }", "modal damping 5 %"),
        (
            "{ rayleigh = [0.5, 2e-3] }",
            "Rayleigh damping α 0.5/s, β 2e-3 s",
        ),
    ] {
        let r = run_text(&flexible_pendulum(&file, damping, 2.5e-4), "flexible");
        check_accounted(
            &format!("soft flexible pendulum, {what}, h = 2.5e-4 s, rho_inf = 1"),
            &r,
        );
    }
}

/// A free 2 kg rigid body (isotropic inertia 0.1 kg·m², no gravity) at `position` with
/// `extra` loads; ρ∞ = 1, Newton tolerance 1e-13.
fn free_body(end: f64, step: f64, position: &str, extra: &str) -> String {
    format!(
        r#"
[simulation]
end_time = {end}
step = {step}
integrator = "generalized-alpha"
rho_inf = 1.0
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "mass"
formulation = "rigid"
mass = 2.0
com = [0.0, 0.0, 0.0]
inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]
position = {position}
{extra}
{OUTPUTS}"#
    )
}

#[test]
fn damped_oscillator_dissipates_the_analytic_work() {
    // m ẍ + c ẋ + k (x − L0) = 0 along x: the spring from the ground origin to the body at
    // x(0) = 1.1 m, L0 = 1 m; ω0 = 10 rad/s, ζ = c / (2 m ω0) = 0.05
    let (m, k, c, l0, x0): (f64, f64, f64, f64, f64) = (2.0, 200.0, 2.0, 1.0, 1.1);
    let spring = format!(
        "[[force]]\nname = \"spring\"\nkind = \"spring-damper\"\nbetween = [\"ground\", \"mass\"]\n\
         stiffness = {k}\ndamping = {c}\nlength = {l0}\n"
    );
    let (end, h) = (2.0, 1e-4);
    let r = run_text(&free_body(end, h, "[1.1, 0.0, 0.0]", &spring), "oscillator");
    let omega0 = (k / m).sqrt();
    let zeta = c / (2.0 * m * omega0);
    let omega_d = omega0 * (1.0 - zeta * zeta).sqrt();
    let (a, b) = (x0 - l0, zeta * omega0 * (x0 - l0) / omega_d);
    // exact energy of the closed-form solution; W_diss(t) = ∫ c ẋ² = E(0) − E(t)
    let energy = |t: f64| {
        let (s, co, ex) = (
            (omega_d * t).sin(),
            (omega_d * t).cos(),
            (-zeta * omega0 * t).exp(),
        );
        let u = ex * (a * co + b * s);
        let du = ex * (-zeta * omega0 * (a * co + b * s) + omega_d * (-a * s + b * co));
        0.5 * m * du * du + 0.5 * k * u * u
    };
    let e0 = energy(0.0);
    let times = r.recorder.times().to_vec();
    let work = output(&r, "work");
    let worst = times
        .iter()
        .zip(&work)
        .map(|(&t, w)| (w[0] - (e0 - energy(t))).abs())
        .fold(0.0, f64::max)
        / e0;
    let exact_end = e0 - energy(end);
    println!(
        "damped oscillator, h = {h} s, rho_inf = 1: W_diss({end} s) = {:.9} J, analytic {exact_end:.9} J, \
         largest difference over the run {worst:.2e} of E(0) = {e0} J; drift {:.2e}",
        r.balance.work.dissipated, r.summary.energy_drift
    );
    assert!(
        worst < 1e-6,
        "W_diss off the analytic integral by {worst:.2e} of E(0)"
    );
    assert!(exact_end > 0.8 * e0, "the run dissipates most of E(0)");
    check_accounted("damped oscillator", &r);
}

#[test]
fn free_body_under_table_force_and_follower_torque_receives_the_analytic_work() {
    // F(t) global at the centre of mass from a table, τ = 0.5 N·m about the body z axis
    // (follower, a principal axis): v(t) = ∫ F / m, ω(t) = τ t / I, W_ext = ½ m v² + ½ I ω²
    let (m, inertia, tau) = (2.0, 0.1, 0.5);
    let rows = [[0.0, 0.0, 0.0], [1.0, 6.0, 0.0], [2.0, 6.0, -3.0]];
    let loads = format!(
        "[[force]]\nname = \"push\"\nkind = \"point\"\nat = \"mass\"\n\
         table = [[0.0, 0.0, 0.0, 0.0], [1.0, 6.0, 0.0, 0.0], [2.0, 6.0, -3.0, 0.0]]\n\n\
         [[force]]\nname = \"spin\"\nkind = \"torque\"\nat = \"mass\"\nframe = \"marker\"\n\
         value = [0.0, 0.0, {tau}]\n"
    );
    let (end, h) = (2.5, 2.5e-4);
    let r = run_text(&free_body(end, h, "[0.0, 0.0, 0.0]", &loads), "free");
    // ∫₀ᵗ F: trapezoids of the piecewise-linear table, constant after its last row
    let impulse = |t: f64| {
        let mut j = [0.0f64; 2];
        for w in rows.windows(2) {
            let (t0, t1) = (w[0][0], w[1][0]);
            if t <= t0 {
                break;
            }
            let te = t.min(t1);
            for (i, ji) in j.iter_mut().enumerate() {
                let f0 = w[0][i + 1];
                let slope = (w[1][i + 1] - f0) / (t1 - t0);
                *ji += f0 * (te - t0) + 0.5 * slope * (te - t0).powi(2);
            }
        }
        let last = rows[rows.len() - 1];
        if t > last[0] {
            for (i, ji) in j.iter_mut().enumerate() {
                *ji += last[i + 1] * (t - last[0]);
            }
        }
        j
    };
    let exact = |t: f64| {
        let j = impulse(t);
        let w = tau * t / inertia;
        0.5 * (j[0] * j[0] + j[1] * j[1]) / m + 0.5 * inertia * w * w
    };
    let times = r.recorder.times().to_vec();
    let work = output(&r, "work");
    let scale = exact(end);
    let worst = times
        .iter()
        .zip(&work)
        .map(|(&t, w)| (w[1] - exact(t)).abs())
        .fold(0.0, f64::max)
        / scale;
    println!(
        "free body under a table force and a follower torque, h = {h} s, rho_inf = 1: W_ext({end} s) \
         = {:.9} J, analytic {scale:.9} J, largest difference over the run {worst:.2e} of it; drift {:.2e}",
        r.balance.work.external, r.summary.energy_drift
    );
    assert!(worst < 1e-6, "W_ext off the analytic work by {worst:.2e}");
    check_accounted("free body under loads", &r);
}

#[test]
fn simulate_prints_the_balance_and_a_real_time_factor_with_three_significant_digits() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("spring.toml");
    let spring = "[[force]]\nname = \"spring\"\nkind = \"spring-damper\"\n\
                  between = [\"ground\", \"bob:tip\"]\nstiffness = 40.0\ndamping = 3.0\nlength = 1.2\n";
    std::fs::write(&scene, rigid_pendulum(0.2, 1e-3, spring)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&scene)
        .output()
        .expect("run simulate");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rtf = text
        .lines()
        .find_map(|l| l.split("real-time factor ").nth(1))
        .unwrap_or_else(|| panic!("no real-time factor in\n{text}"));
    let value: f64 = rtf.trim().parse().unwrap_or_else(|_| panic!("{rtf:?}"));
    assert_eq!(
        rtf.trim(),
        flexbody_io::results::significant(value, 3),
        "{text}"
    );
    let digits = rtf
        .trim()
        .split('e')
        .next()
        .unwrap()
        .replace(['.', '-'], "");
    assert!(
        digits.trim_start_matches('0').len() >= 3,
        "fewer than 3 significant digits: {rtf:?}"
    );
    assert!(
        text.contains("energy drift")
            && text
                .contains("max |E + W_diss − W_ext − E0| / max(T + U, |V − V0|, W_diss, |W_ext|)"),
        "{text}"
    );
    let work = text
        .lines()
        .find(|l| l.trim_start().starts_with("work"))
        .unwrap();
    assert!(
        work.contains("dissipated") && work.contains("external 0.0000e0 J"),
        "{work}"
    );
}

#[test]
fn full_order_and_gcms_bodies_balance_their_rayleigh_damping() {
    let dir = tempfile::tempdir().unwrap();
    let file = soft_block(
        dir.path(),
        vec![
            FormulationKind::Ffrf,
            FormulationKind::FfrfFull,
            FormulationKind::Acf,
            FormulationKind::Gcms,
        ],
    );
    let damping = "{ rayleigh = [0.5, 2e-3] }";
    for formulation in ["ffrf-full", "acf", "gcms"] {
        let text = body_pendulum(&file, formulation, damping, 2.5e-4, 0.5);
        let r = run_text(&text, formulation);
        check_accounted(
            &format!("soft {formulation} pendulum, Rayleigh α 0.5/s, β 2e-3 s, h = 2.5e-4 s, rho_inf = 1"),
            &r,
        );
        assert!(r.balance.work.dissipated > 0.0);
    }
    // the linear (small-displacement) body, free, pushed at its tip node from a table: the
    // frame-less damping branch and external work on a flexible body
    let text = format!(
        r#"
[simulation]
end_time = 0.3
step = 1e-4
integrator = "generalized-alpha"
rho_inf = 1.0
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "arm"
formulation = "linear"
file = {file:?}
damping = {damping}

[[force]]
name = "push"
kind = "point"
at = "arm#53"
table = [[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 50.0, 0.0], [0.2, 0.0, 0.0, 0.0]]
{OUTPUTS}"#,
        file = file.display().to_string()
    );
    let r = run_text(&text, "linear");
    check_accounted(
        "soft linear body pushed at its tip, Rayleigh α 0.5/s, β 2e-3 s, h = 1e-4 s, rho_inf = 1",
        &r,
    );
    assert!(r.balance.work.dissipated > 0.0 && r.balance.work.external > 0.0);
}

/// Generalized-α (Arnold–Brüls, a₀ = q̈₀) on m q̈ + k q = F for `steps` steps from rest: the
/// kinetic and strain energies after each step, for the scalar equation solved in closed form.
fn scalar_generalized_alpha(rho: f64, omega_h: f64, steps: usize) -> Vec<(f64, f64)> {
    let am = (2.0 * rho - 1.0) / (rho + 1.0);
    let af = rho / (rho + 1.0);
    let g = 0.5 + af - am;
    let b = 0.25 * (g + 0.5) * (g + 0.5);
    let (h, w2, f) = (1.0, omega_h * omega_h, 1.0);
    let (mut q, mut v, mut qdd) = (0.0, 0.0, f);
    let mut a = qdd;
    let mut out = Vec::new();
    for _ in 0..steps {
        let c = h * h * b * (1.0 - af) / (1.0 - am);
        let pred = q + h * v + h * h * ((0.5 - b) * a + b * (af * qdd - am * a) / (1.0 - am));
        let qdd1 = (f - w2 * pred) / (1.0 + w2 * c);
        let a1 = ((1.0 - af) * qdd1 + af * qdd - am * a) / (1.0 - am);
        q += h * v + h * h * ((0.5 - b) * a + b * a1);
        v += h * ((1.0 - g) * a + g * a1);
        (qdd, a) = (qdd1, a1);
        out.push((0.5 * v * v, 0.5 * w2 * q * q));
    }
    out
}

/// A load applied suddenly at t = 0 to a mode the step does not resolve (ω h = 100: a 1 kg
/// slider on a 1e10 N/m spring, h = 1e-3 s, ρ∞ = 0) gets a kinetic energy of about
/// (ω h)²/16 times its static strain energy F²/(2k) in the first step, and none in the second:
/// generalized-α's own velocity overshoot, from the consistent initial acceleration F/m of that
/// mode (docs/theory.md §18.8). The run's figures are those of the scalar recurrence; a load
/// that rises over the first step instead (a table) has no overshoot.
#[test]
fn a_sudden_load_on_an_unresolved_mode_overshoots_as_generalized_alpha_does() {
    let (k, f, h): (f64, f64, f64) = (1e10, 1.0, 1e-3);
    let scene = |load: &str| {
        format!(
            r#"
[simulation]
end_time = {end}
step = {h}
integrator = "generalized-alpha"
rho_inf = 0.0
newton = {{ tolerance = 1e-13 }}

[[body]]
name = "slider"
formulation = "rigid"
mass = 1.0
com = [0.0, 0.0, 0.0]
inertia = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]

[[joint]]
name = "guide"
kind = "prismatic"
between = ["ground", "slider"]
axis = [1.0, 0.0, 0.0]

[[force]]
name = "spring"
kind = "spring-damper"
between = ["ground", "slider"]
stiffness = {k}
length = 0.0

[[force]]
name = "push"
kind = "point"
at = "slider"
{load}

[[output]]
name = "energy"
at = "slider"
quantity = "energy"
"#,
            end = 2.0 * h
        )
    };
    let static_energy = f * f / (2.0 * k);
    let sudden = run_text(&scene("value = [1.0, 0.0, 0.0]"), "sudden");
    let e = output(&sudden, "energy");
    let expected = scalar_generalized_alpha(0.0, k.sqrt() * h, 2);
    for (step, (row, (ke, _))) in e[1..].iter().zip(&expected).enumerate() {
        let (ke_run, ke_model) = (row[0] / static_energy, ke * 2.0 * k * h * h);
        println!(
            "step {}: kinetic / static strain energy {ke_run:.4e} (scalar model {ke_model:.4e})",
            step + 1
        );
        assert!(
            (ke_run - ke_model).abs() <= 1e-6 * ke_model.max(1.0),
            "{ke_run} vs {ke_model}"
        );
    }
    let first = e[1][0] / static_energy;
    assert!(
        (first / (1e4 / 16.0) - 1.0).abs() < 0.01,
        "≈ (ω h)²/16 = 625: {first}"
    );
    let ramped = run_text(
        &scene(&format!(
            "table = [[0.0, 0.0, 0.0, 0.0], [{h}, 1.0, 0.0, 0.0]]"
        )),
        "ramped",
    );
    let e = output(&ramped, "energy");
    let first = e[1][0] / static_energy;
    println!("load rising over the first step: kinetic / static strain energy {first:.3e}");
    assert!(first < 1.0, "{first}");
}

/// A rigid mass (3 kg) on a bushing to the ground, damped at ζ = 0.1 on every axis, released
/// from an offset and a turn at rest (the bushing relaxed where the frames coincide), ρ∞ = 1,
/// 0.05 s at step `h`.
fn damped_bushing(h: f64) -> String {
    let (m, inertia, k): (f64, [f64; 3], [f64; 6]) = (
        3.0,
        [0.02, 0.05, 0.06],
        [1e5, 2e5, 4e5, 300.0, 500.0, 700.0],
    );
    let mut c = [0.0; 6];
    for i in 0..3 {
        c[i] = 0.2 * (k[i] * m).sqrt();
        c[i + 3] = 0.2 * (k[i + 3] * inertia[i]).sqrt();
    }
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    free_body(0.05, h, "[0.0, 0.0, 0.0]", "")
        .replace(
            "mass = 2.0",
            &format!(
                "mass = {m}\norientation = {{ axis = [0.3, -0.5, 0.8], angle_deg = 4.0 }}\n\
                 velocity = [0.0, 0.0, 0.0]"
            ),
        )
        .replace(
            "inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.1]]",
            &format!(
                "inertia = [[{}, 0, 0], [0, {}, 0], [0, 0, {}]]",
                inertia[0], inertia[1], inertia[2]
            ),
        )
        .replace(
            "position = [0.0, 0.0, 0.0]",
            "position = [0.004, -0.003, 0.002]",
        )
        + &format!(
            "\n[[force]]\nname = \"mount\"\nkind = \"bushing\"\nbetween = [\"ground\", \"mass\"]\n\
             stiffness = [{}]\ndamping = [{}]\noffset = [0, 0, 0, 0, 0, 0]\n",
            list(&k),
            list(&c)
        )
}

/// The drift's scale (docs/theory.md §17.5) recomputed from the `energy` and `work` outputs at
/// the rows the balance checks (every 10th step and the last; every step is output):
/// max(T + U, |V − V(0)|, W_diss, |W_ext|), V = gravity + springs columns; and the scale without
/// the potentials, max(T + U, W_diss, |W_ext|).
fn scales_from_outputs(r: &RunResult) -> (f64, f64) {
    let (e, w) = (output(r, "energy"), output(r, "work"));
    let v0 = e[0][2] + e[0][3];
    let last = e.len() - 1;
    let (mut with, mut without) = (0.0f64, 0.0f64);
    for (k, (er, wr)) in e.iter().zip(&w).enumerate() {
        let flows = (er[0] + er[1]).abs().max(wr[0].abs()).max(wr[1].abs());
        without = without.max(flows);
        if k % 10 == 0 || k == last {
            with = with.max(flows).max((er[2] + er[3] - v0).abs());
        }
    }
    (with, without)
}

#[test]
fn damped_bushing_drift_counts_the_potentials_and_falls_with_the_step_squared() {
    let steps = [1e-3, 5e-4, 2.5e-4];
    let mut drifts = Vec::new();
    for h in steps {
        let r = run_text(&damped_bushing(h), "damped_bushing");
        let (with, without) = scales_from_outputs(&r);
        let worst_balance = output(&r, "work")
            .iter()
            .map(|w| w[2].abs())
            .fold(0.0, f64::max);
        println!(
            "damped bushing, h = {h:e} s: drift {:.3e} (scale {:.4e} J; over the scale without \
             the potentials {:.4e} J it would be {:.3e}), W_diss {:.4e} J, E(0) {:.4e} J",
            r.summary.energy_drift,
            r.balance.scale,
            without,
            worst_balance / without,
            r.balance.work.dissipated,
            r.balance.initial_energy
        );
        assert!(
            (r.balance.scale - with).abs() <= 1e-12 * with,
            "scale {} vs recomputed {with}",
            r.balance.scale
        );
        check_work_output(&r, "damped bushing");
        drifts.push(r.summary.energy_drift);
    }
    for pair in drifts.windows(2) {
        let ratio = pair[0] / pair[1];
        println!("drift ratio per step halving {ratio:.3}");
        assert!(
            (3.5..4.5).contains(&ratio),
            "drift ratio {ratio:.3}: not the second order of the integrator"
        );
    }
    assert!(drifts[2] < 1e-3, "drift {:.2e} at h = 2.5e-4 s", drifts[2]);
}
