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

/// `simulate --csv` of `scene` into `dir/<name>` (the folder's path).
fn csv_of(dir: &Path, name: &str, scene: &Path) -> PathBuf {
    let csv = dir.join(name);
    ok(&simulate(&[
        scene.as_os_str(),
        "-q".as_ref(),
        "-o".as_ref(),
        dir.join(format!("{name}.h5")).as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
    ]));
    csv
}

/// The FMI 2.0 state machine (calls out of order get fmi2Error naming the call and the state,
/// never an internal name), value-reference messages with their call, a missing body file of
/// an incomplete FMU, one load component set while the others follow the table (against the
/// scene with that component in its table), fmpy's `simulate_fmu(input=…)` one step late
/// (against the scene with the table delayed by h), and `output_every = 2` (the default
/// experiment's step is 2 h and fmpy's default run equals `simulate`).
#[test]
fn fmi_calls_in_order_component_inputs_and_output_every() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = root().join("data/scenes/driven_arm.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    let table = "table = [[0.0, 0.0, 0.0, 0.0], [0.2, 0.0, 5.0, 0.0]]";
    assert!(text.contains(table) && text.contains("rho_inf = 0.8\n"));
    let variant = |name: &str, from: &str, to: &str| {
        write(&d.join(format!("{name}.toml")), &text.replace(from, to))
    };
    let every2 = variant(
        "every2",
        "rho_inf = 0.8\n",
        "rho_inf = 0.8\noutput_every = 2\n",
    );
    let fx3 = variant(
        "fx3",
        table,
        "table = [[0.0, 3.0, 0.0, 0.0], [0.2, 3.0, 5.0, 0.0]]",
    );
    let delayed = variant(
        "delayed",
        table,
        "table = [[0.0, 0.0, 0.0, 0.0], [0.001, 0.0, 0.0, 0.0], [0.201, 0.0, 5.0, 0.0]]",
    );
    let (fmu, fmu2) = (d.join("arm.fmu"), d.join("every2.fmu"));
    ok(&simulate(&[
        scene.as_os_str(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
    ]));
    ok(&simulate(&[
        every2.as_os_str(),
        "--fmu".as_ref(),
        fmu2.as_os_str(),
    ]));
    let csv = [
        csv_of(d, "every2", &every2),
        csv_of(d, "fx3", &fx3),
        csv_of(d, "delayed", &delayed),
    ];
    let Some(py) = python_with_fmpy() else {
        return;
    };
    let out = Command::new(py)
        .arg(root().join("crates/runtime/tests/fmu/fmpy_calls.py"))
        .args([fmu.as_os_str(), fmu2.as_os_str()])
        .args(csv.iter().map(|c| c.as_os_str()))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "fmpy calls check failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    eprintln!("fmpy calls: {r}");
    let refused = |k: &str, what: &[&str]| {
        let m = r[k].as_str().unwrap();
        assert!(m.starts_with("FMICallException"), "{k}: {m}");
        for w in what {
            assert!(m.contains(w), "{k}: {m} lacks {w:?}");
        }
        for internal in ["start_again", "open the scene", "Simulation"] {
            assert!(!m.contains(internal), "{k}: {m} names {internal:?}");
        }
    };
    refused(
        "enter_before_setup",
        &[
            "fmi2EnterInitializationMode: not allowed while the FMU is instantiated",
            "call fmi2SetupExperiment",
        ],
    );
    refused(
        "get_before_init",
        &["fmi2GetReal: not allowed while the FMU is instantiated"],
    );
    refused(
        "step_before_init",
        &[
            "fmi2DoStep: not allowed while the FMU is set up",
            "call fmi2EnterInitializationMode and fmi2ExitInitializationMode first",
        ],
    );
    refused(
        "step_in_init",
        &[
            "fmi2DoStep: not allowed while the FMU is in initialization mode",
            "call fmi2ExitInitializationMode first",
        ],
    );
    assert_eq!(r["step"], "accepted");
    for k in ["enter_after_steps", "exit_after_steps", "setup_after_steps"] {
        refused(
            k,
            &[
                "while the FMU is in step mode",
                "call fmi2Reset to start over",
            ],
        );
    }
    refused(
        "set_999",
        &["fmi2SetReal: value reference 999 is out of range: the FMU has 16 variables"],
    );
    refused(
        "get_999",
        &["fmi2GetReal: value reference 999 is out of range"],
    );
    refused(
        "step_after_terminate",
        &[
            "fmi2DoStep: not allowed while the FMU is terminated",
            "call fmi2Reset to start over",
        ],
    );
    refused(
        "set_after_terminate",
        &["fmi2SetReal: not allowed while the FMU is terminated"],
    );
    assert_eq!(
        r["get_after_terminate"], "accepted",
        "outputs readable after fmi2Terminate"
    );
    refused(
        "step_after_reset",
        &["fmi2DoStep: not allowed while the FMU is instantiated (after fmi2Instantiate or fmi2Reset"],
    );
    let f = |k: &str| r[k].as_f64().unwrap();
    assert_eq!(
        f("after_reset_difference"),
        0.0,
        "a reset run repeats the first"
    );
    // 1e-12: the fx = 3 N rows of the table interpolate to 3 up to round-off (measured 4.4e-16)
    assert!(
        f("component_difference") <= 1e-12,
        "push.fx set, fy from the table: {}",
        f("component_difference")
    );
    assert_eq!(
        f("unset_fy_vs_table"),
        0.0,
        "the unset push.fy reads the table"
    );
    assert!(
        f("fmpy_input_vs_delayed") <= 1e-12,
        "fmpy input vs the delayed table: {}",
        f("fmpy_input_vs_delayed")
    );
    let m = r["missing_body"].as_str().unwrap();
    assert!(
        m.contains("the FMU is incomplete: resources/bodies/1_lost.h5")
            && m.contains("export the FMU again with `simulate <scene> --fmu <out.fmu>`")
            && !m.contains("write it with `reduce`"),
        "missing body: {m}"
    );
    assert_eq!(f("every2_step_size"), 2e-3);
    assert!(
        f("every2_difference") <= 1e-12,
        "fmpy's default run of output_every = 2: {}",
        f("every2_difference")
    );
}

/// The export summary lists the inputs by name and says why a constant global `value` load
/// is none.
#[test]
fn export_summary_names_the_inputs_and_a_constant_load() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("data/scenes/driven_arm.toml")).unwrap();
    let scene = write(
        &dir.path().join("constant.toml"),
        &text.replace(
            "table = [[0.0, 0.0, 0.0, 0.0], [0.2, 0.0, 5.0, 0.0]]",
            "value = [0.0, 5.0, 0.0]",
        ),
    );
    let fmu = dir.path().join("constant.fmu");
    let out = ok(&simulate(&[
        scene.as_os_str(),
        "--fmu".as_ref(),
        fmu.as_os_str(),
    ]));
    assert!(out.contains(": 1 input, 9 outputs, 0 body files"), "{out}");
    assert!(out.contains("\n  inputs: hinge.velocity\n"), "{out}");
    assert!(
        out.contains("load 'push' is no input: it has a constant global `value`")
            && out.contains("give it a `table`"),
        "{out}"
    );
}
