//! `simulate` keeps what it has: a run that diverges, or is interrupted with Ctrl-C (SIGINT), still
//! writes a complete, readable results file with the steps up to there and a summary status that
//! says how it ended; the process exits with a failure code and names the cause.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::results::read_results;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The tests of this file run in parallel threads. HDF5 opens its files without close-on-exec, so
/// a `simulate` child started by one test while another test's reduction has a body file open
/// inherits that descriptor and its lock ("unable to lock file"): reductions and child starts
/// take turns.
static REDUCE: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn block_file(dir: &Path) -> PathBuf {
    let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
    let out = dir.join("block.h5");
    let mesh = root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh");
    let req = ReduceRequest::new(
        mesh,
        &out,
        6,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    reduce(&req, &Silent).expect("reduce the coarse block");
    out
}

fn scene(dir: &Path, integrator: &str, step: f64, end: f64) -> PathBuf {
    scene_with(dir, integrator, step, end, "")
}

fn scene_with(dir: &Path, integrator: &str, step: f64, end: f64, extra: &str) -> PathBuf {
    let body = block_file(dir);
    let text = format!(
        r#"
[simulation]
end_time = {end}
step = {step}
integrator = "{integrator}"

[[body]]
name = "block"
formulation = "ffrf"
file = "{}"
angular_velocity = [0.0, 0.0, 50.0]
initial_modal_coordinates = [1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]

[[output]]
name = "corner"
at = "block#0"
quantity = "position"
{extra}
"#,
        body.display()
    );
    let path = dir.join("system.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn diverging_run_keeps_its_results_up_to_the_failure() {
    let dir = tempfile::tempdir().unwrap();
    // a load that jumps to 1e308 N at t = 0.05 s overflows the accelerations (RK4 beyond its
    // step limit, the earlier way to diverge, is now refused before the run)
    let blow_up = "[[force]]\nname = \"blow-up\"\nkind = \"point\"\nat = \"block#0\"\n\
                   table = [[0.0, 0.0, 0.0, 0.0], [0.05, 0.0, 0.0, 0.0], [0.0500001, 1e308, 1e308, 0.0]]\n";
    let scene = scene_with(dir.path(), "generalized-alpha", 1e-2, 1.0, blow_up);
    let out = dir.path().join("results.h5");
    let run = {
        let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
        Command::new(env!("CARGO_BIN_EXE_simulate"))
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap()
    };
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("not finite") && stderr.contains("'block'"),
        "{stderr}"
    );
    assert!(stderr.contains("the results up to t ="), "{stderr}");
    let file = read_results(&out).expect("a complete results file");
    assert!(
        file.summary.status.starts_with("failed at t = "),
        "{}",
        file.summary.status
    );
    let n = file.times.len();
    assert!((1..101).contains(&n), "{n} rows");
    let rows = &file.output("corner").unwrap().rows;
    assert!(
        rows.iter().all(|x| x.is_finite()),
        "only accepted, finite steps are kept"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        3,
        "no temporary left"
    );
}

#[test]
fn interrupted_run_writes_a_valid_truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    // long enough that SIGINT arrives during the integration
    let scene = scene(dir.path(), "generalized-alpha", 1e-5, 20.0);
    let out = dir.path().join("results.h5");
    let child = {
        let _turn = REDUCE.lock().unwrap_or_else(|e| e.into_inner());
        Command::new(env!("CARGO_BIN_EXE_simulate"))
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .arg("-q")
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
    };
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // the shell's builtin `kill`, so no procps binary is needed
    let kill = Command::new("sh")
        .arg("-c")
        .arg(format!("kill -INT {}", child.id()))
        .status()
        .unwrap();
    assert!(kill.success());
    let done = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted at t ="), "{stderr}");
    let file = read_results(&out).expect("a complete results file");
    assert!(
        file.summary.status.starts_with("interrupted at t = "),
        "{}",
        file.summary.status
    );
    let t_end = *file.times.last().unwrap();
    assert!(t_end > 0.0 && t_end < 20.0, "stopped early at {t_end}");
    assert_eq!(
        file.times.len(),
        file.output("corner").unwrap().rows.len() / 3
    );
}
