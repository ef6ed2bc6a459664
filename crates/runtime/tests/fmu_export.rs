//! `simulate --fmu` (docs/embedding-fmu.md): the FMU of the bundled driven arm
//! (data/scenes/driven_arm.toml) checked with a real importer, fmpy — `validate_fmu` finds no
//! problem, `simulate_fmu` equals `simulate --csv` to 1e-12, a co-simulation loop on fmpy's
//! FMU2Slave that sets the drive's set-point mid-run equals the scene whose drive is the
//! equivalent `steps` table to 1e-12, and bad calls (NaN input, unknown value reference, a bad
//! communication step, a call after an error, a missing scene file) get an error status with
//! the facade's message — and the packaging errors (missing library, bad scene) leave no file.
//!
//! Needs the shared library next to `simulate` (`cargo build --release -p flexbody-fmu`; `make
//! test` builds the workspace) and Python with fmpy (`$FLEXBODY_PYTHON`, else `.venv/bin/python`;
//! `make test` installs it). Without fmpy the importer check prints a notice and passes, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn simulate(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "simulate failed: {err}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Python with fmpy, or `None` after a notice when absent and not required.
fn python_with_fmpy() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => root().join(".venv/bin/python"),
    };
    let has = Command::new(&py)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if has {
        return Some(py);
    }
    let notice = format!(
        "{} cannot import fmpy: the FMU importer check is skipped",
        py.display()
    );
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1 (make test installs fmpy)");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

fn write(path: &Path, text: &str) -> PathBuf {
    std::fs::write(path, text).unwrap();
    path.to_path_buf()
}

#[test]
fn fmpy_validates_and_simulates_the_fmu_as_simulate_does() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("data/scenes/driven_arm.toml");
    let fmu = dir.path().join("arm.fmu");
    let text = ok(&simulate(&[
        scene.as_os_str(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
    ]));
    assert!(text.contains("7 inputs, 9 outputs"), "{text}");
    // the reference: simulate's CSV of the same scene
    let ref_csv = dir.path().join("ref");
    ok(&simulate(&[
        scene.as_os_str(),
        "-q".as_ref(),
        "-o".as_ref(),
        dir.path().join("ref.h5").as_os_str(),
        "--csv".as_ref(),
        ref_csv.as_os_str(),
    ]));
    // the steps scene of the co-simulation: hinge.velocity 2 → 3.5 rad/s before step 60
    let (k1, u1, h) = (60, 3.5, 1e-3);
    let steps = write(
        &dir.path().join("steps.toml"),
        &std::fs::read_to_string(&scene).unwrap().replace(
            "drive = { velocity = 2.0 }",
            &format!(
                "drive = {{ velocity = {{ profile = \"steps\", table = [[0.0, 2.0], [{:?}, \
                 {u1:?}]] }} }} #",
                k1 as f64 * h
            ),
        ),
    );
    let steps_csv = dir.path().join("steps");
    ok(&simulate(&[
        steps.as_os_str(),
        "-q".as_ref(),
        "-o".as_ref(),
        dir.path().join("steps.h5").as_os_str(),
        "--csv".as_ref(),
        steps_csv.as_os_str(),
    ]));
    let Some(py) = python_with_fmpy() else {
        return;
    };
    let out = Command::new(py)
        .arg(root().join("crates/runtime/tests/fmu/fmpy_check.py"))
        .args([fmu.as_os_str(), ref_csv.as_os_str(), steps_csv.as_os_str()])
        .args([k1.to_string(), u1.to_string()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "fmpy check failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    eprintln!("fmpy check: {r}");
    assert_eq!(
        r["problems"],
        serde_json::json!([]),
        "validate_fmu: {}",
        r["problems"]
    );
    assert_eq!(r["units"]["hinge.velocity"], "rad/s");
    assert_eq!(r["units"]["motor.reaction"], "N*m");
    assert_eq!(r["causality"]["push.fy"], "input");
    assert_eq!(r["causality"]["tip.x"], "output");
    let rows = &r["simulate_rows"];
    assert_eq!(rows[0], rows[1], "rows of simulate_fmu and of the CSV");
    let f = |k: &str| r[k].as_f64().unwrap();
    assert!(f("simulate_time_difference") < 1e-12);
    assert!(
        f("simulate_difference") <= 1e-12,
        "simulate_fmu vs simulate: {}",
        f("simulate_difference")
    );
    assert!(
        f("cosim_difference") <= 1e-12,
        "co-simulation vs steps scene: {}",
        f("cosim_difference")
    );
    assert!(
        f("cosim_vs_plain") > 1e-3,
        "the set-point changed the motion"
    );
    let refused = |k: &str, what: &str| {
        let m = r[k].as_str().unwrap();
        assert!(
            m.starts_with("FMICallException") && m.contains(what),
            "{k}: {m}"
        );
    };
    refused("nan_input", "not finite; give a finite value in rad/s");
    refused("bad_reference", "value reference 99999 is out of range");
    refused(
        "bad_step",
        "is not a positive whole number of the scene's step",
    );
    assert_eq!(
        r["after_error"], "accepted",
        "the FMU goes on after a refused call"
    );
    let m = r["missing_scene"].as_str().unwrap();
    assert!(m.contains("scene.toml"), "missing scene: {m}");
}

#[test]
fn packaging_errors_name_what_to_do_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("data/scenes/driven_arm.toml");
    let fmu = dir.path().join("arm.fmu");
    let out = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .args([scene.as_os_str(), "--fmu".as_ref(), fmu.as_os_str()])
        .env("FLEXBODY_FMU_LIBRARY", dir.path().join("missing.so"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains(
            "missing.so does not exist; build it with `cargo build --release -p flexbody-fmu`"
        ),
        "{err}"
    );
    // a scene whose body file is missing: the CLI's message, no FMU and no temporary file
    let bad = write(
        &dir.path().join("bad.toml"),
        &std::fs::read_to_string(root().join("data/scenes/pendulum.toml")).unwrap(),
    );
    let out = simulate(&[bad.as_os_str(), "--fmu".as_ref(), fmu.as_os_str()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("pendulum.h5"),
        "{err}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(
        left,
        vec![std::ffi::OsString::from("bad.toml")],
        "files left: {left:?}"
    );
}
