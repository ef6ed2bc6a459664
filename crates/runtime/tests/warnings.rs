//! The run's warnings (docs/results-format.md, "Warnings"): a rigid pendulum released from
//! horizontal and integrated with ρ∞ = 0 at h = 0.1 s (T/16 of its small-swing period) loses most
//! of its energy to the integrator's numerical damping; `simulate` prints the energy-drift
//! warning with the figure in its summary (and on stderr with `-q`), and `/summary@warnings` holds
//! it. The same swing at h = 1 ms, ρ∞ = 1 (drift 3e-6) has no warning and no `warnings` attribute.
//! A rigid scene has no linearity figure (NaN).

use std::path::Path;
use std::process::Command;

use flexbody_runtime::linearity::ENERGY_DRIFT_LIMIT;

fn pendulum(step: f64, rho_inf: f64) -> String {
    format!(
        r#"[simulation]
end_time = 4.0
step = {step}
integrator = "generalized-alpha"
rho_inf = {rho_inf}
gravity = [0.0, -9.81, 0.0]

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

[[output]]
name = "tip"
at = "bob:tip"
quantity = "position"
"#
    )
}

/// Runs `simulate` on `text`; (stdout, stderr, the results file's summary).
fn simulate(
    dir: &Path,
    name: &str,
    text: &str,
    quiet: bool,
) -> (String, String, flexbody_io::results::RunSummary) {
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(format!("{name}.h5"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_simulate"));
    cmd.arg(&scene).arg("-o").arg(&out);
    if quiet {
        cmd.arg("-q");
    }
    let run = cmd.output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&run.stdout).to_string(),
        String::from_utf8_lossy(&run.stderr).to_string(),
    );
    assert!(run.status.success(), "{stdout}\n{stderr}");
    let summary = flexbody_io::results::read_results(&out).unwrap().summary;
    (stdout, stderr, summary)
}

#[test]
fn a_drifting_run_warns_with_its_figure_and_a_balanced_one_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let (stdout, _, s) = simulate(dir.path(), "coarse", &pendulum(0.1, 0.0), false);
    println!("{stdout}");
    assert!(s.energy_drift > ENERGY_DRIFT_LIMIT, "{}", s.energy_drift);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    let w = &s.warnings[0];
    assert!(
        w.starts_with(&format!(
            "energy drift {:.3e} above the limit {ENERGY_DRIFT_LIMIT}",
            s.energy_drift
        )),
        "{w}"
    );
    let cite = "docs/theory.md §17.3, §17.4";
    assert!(w.contains(cite), "{w}");
    // the coarse run has rho_inf = 0: the drift is said to include the chosen damping
    assert!(
        w.contains("rho_inf = 0 < 1") && w.contains("numerical dissipation"),
        "{w}"
    );
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("warning"))
        .unwrap_or_else(|| panic!("no warning line in\n{stdout}"));
    assert!(line.ends_with(w.as_str()), "{line}");
    assert!(
        s.linearity.is_nan(),
        "a rigid scene has no linearity figure"
    );
    assert!(
        !stdout.contains("linearity"),
        "no linearity row without flexible bodies:\n{stdout}"
    );

    // -q: the summary is not printed, the warning still is (stderr)
    let (stdout, stderr, _) = simulate(dir.path(), "quiet", &pendulum(0.1, 0.0), true);
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.contains(&format!("simulate: warning: {w}")),
        "{stderr}"
    );

    let (stdout, stderr, s) = simulate(dir.path(), "fine", &pendulum(1e-3, 1.0), false);
    assert!(s.energy_drift < 1e-4, "{}", s.energy_drift);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert!(!stdout.contains("warning") && !stderr.contains("warning"));
}
