//! `simulate` on bad input: every case ends with exit code 1 (never a panic, code 101), a message
//! on stderr that names the file, and no results file under the output name.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn simulate(scene: &Path, out: &Path) -> (Option<i32>, String) {
    let run = {
        let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
        Command::new(env!("CARGO_BIN_EXE_simulate"))
            .arg(scene)
            .arg("-o")
            .arg(out)
            .arg("-q")
            .output()
            .unwrap()
    };
    (
        run.status.code(),
        String::from_utf8_lossy(&run.stderr).to_string(),
    )
}

fn scene_with_body(dir: &Path, body: &Path) -> PathBuf {
    let text = format!(
        r#"[simulation]
end_time = 0.01
step = 1e-3
integrator = "generalized-alpha"

[[body]]
name = "arm"
formulation = "ffrf"
file = "{}"
"#,
        body.display()
    );
    let p = dir.join("system.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn expect_clean_failure(scene: &Path, dir: &Path, needles: &[&str]) {
    let out = dir.join("results.h5");
    let (code, stderr) = simulate(scene, &out);
    assert_eq!(code, Some(1), "exit code (101 would be a panic): {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for n in needles {
        assert!(stderr.contains(n), "missing {n:?} in: {stderr}");
    }
    assert!(!out.exists(), "no results file may be left: {stderr}");
}

#[test]
fn missing_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("nothing.toml");
    expect_clean_failure(&scene, dir.path(), &["nothing.toml"]);
}

#[test]
fn broken_toml() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("broken.toml");
    std::fs::write(&scene, "[simulation\nend_time = 1\n").unwrap();
    expect_clean_failure(&scene, dir.path(), &["broken.toml:1:"]);
}

#[test]
fn body_file_that_is_not_hdf5() {
    let dir = tempfile::tempdir().unwrap();
    let not_h5 = root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh");
    let scene = scene_with_body(dir.path(), &not_h5);
    expect_clean_failure(
        &scene,
        dir.path(),
        &["system.toml:", "block_coarse_tet10_gmsh_41_ascii.msh"],
    );
}

#[test]
fn hdf5_file_that_is_not_a_body() {
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("other.h5");
    // a valid HDF5 file of another kind: a results file
    let spec = flexbody_io::results::ResultsSpec {
        created_by: "test".into(),
        scene: "none".into(),
        outputs: vec![],
    };
    let rec = flexbody_io::results::Recorder::new(spec, 1).unwrap();
    let summary = flexbody_io::results::RunSummary {
        steps: 0,
        newton_iterations: 0,
        rejected_steps: 0,
        wall_time_s: 0.0,
        simulated_time_s: 0.0,
        real_time_factor: 0.0,
        energy_drift: 0.0,
        constraint_drift: 0.0,
        integrator: "none".into(),
        step: 1.0,
        status: "complete".into(),
        linearity: f64::NAN,
        warnings: Vec::new(),
        hot_spots: Vec::new(),
    };
    flexbody_io::results::write_hdf5(&h5, &rec, &summary).unwrap();
    let scene = scene_with_body(dir.path(), &h5);
    expect_clean_failure(&scene, dir.path(), &["system.toml:", "other.h5"]);
}

/// The tests of this file run in parallel threads. HDF5 opens its files without close-on-exec, so
/// a `simulate` child started by one test while another test's reduction has a body file open
/// inherits that descriptor and its lock ("unable to lock file"): reductions and child starts
/// take turns.
static REDUCE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn coarse_body(body: &Path) {
    let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
    let mesh = root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh");
    let req = flexbody_reduce::pipeline::ReduceRequest::new(
        mesh,
        body,
        4,
        flexbody_reduce::material::Materials::uniform(
            flexbody_reduce::material::Material::preset("steel").unwrap(),
        ),
    );
    flexbody_reduce::pipeline::reduce(&req, &flexbody_reduce::pipeline::Silent).unwrap();
}

/// The venv's python (h5py) to damage a body file; skipped with a notice unless
/// `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).
fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => root().join(".venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{} not found, but FLEXBODY_REQUIRE_PYTHON=1", py.display());
    }
    eprintln!(
        "NOTICE: {} not found: NaN body-file case skipped",
        py.display()
    );
    None
}

#[test]
fn nan_in_a_body_file_is_named_not_simulated() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("block.h5");
    coarse_body(&body);
    let damage = "import h5py, numpy as np, sys\n\
                  f = h5py.File(sys.argv[1], 'r+'); d = f['invariants/ffrf/psi_psi']\n\
                  a = d[...]; a.flat[5] = np.nan; d[...] = a; f.close()\n";
    let st = {
        let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
        Command::new(py)
            .arg("-c")
            .arg(damage)
            .arg(&body)
            .status()
            .unwrap()
    };
    assert!(st.success());
    let scene = scene_with_body(dir.path(), &body);
    expect_clean_failure(
        &scene,
        dir.path(),
        &["system.toml:", "/invariants/ffrf/psi_psi", "entry 5 is NaN"],
    );
}

#[test]
fn truncated_body_file() {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("block.h5");
    coarse_body(&body);
    let bytes = std::fs::read(&body).unwrap();
    std::fs::write(&body, &bytes[..bytes.len() / 2]).unwrap();
    let scene = scene_with_body(dir.path(), &body);
    expect_clean_failure(&scene, dir.path(), &["system.toml:", "block.h5"]);
}
