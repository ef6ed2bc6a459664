//! Compiles the C test programs crates/capi/tests/c/*.c with `cc` against the header
//! include/flexbody.h and this crate's shared library and runs them: pendulum.c on the bundled
//! flexible pendulum (with a settable tip force) — its values must equal `simulate`'s CSV files
//! bit for bit, and its error messages the CLI's; drive.c on the bundled driven arm — its drive
//! set-point set between steps must equal the `steps`-table scene bit for bit, and its error
//! messages the Rust facade's.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The folder holding libflexbody_capi.so (next to this test's binary, or one level up).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap().to_path_buf();
    for dir in [deps.clone(), deps.parent().unwrap().to_path_buf()] {
        if dir.join("libflexbody_capi.so").exists() {
            return dir;
        }
    }
    panic!(
        "libflexbody_capi.so not found next to {} (build the crate: cargo build --release -p flexbody-capi)",
        exe.display()
    );
}

/// The tip force of the C test: a table, so that it is a settable input (no potential).
const PUSH: &str = r#"
[[force]]
name = "push"
kind = "point"
at = "arm#525"
table = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]]
"#;

/// Compiles crates/capi/tests/c/`name`.c into `dir` (strict warnings) and returns the program.
fn compile(dir: &Path, name: &str) -> PathBuf {
    let lib = library_dir();
    let exe = dir.join(format!("{name}_c"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let compiled = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(root().join("include"))
        .arg(root().join(format!("crates/capi/tests/c/{name}.c")))
        .arg("-L")
        .arg(&lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lflexbody_capi", "-lm", "-o"])
        .arg(&exe)
        .output()
        .unwrap_or_else(|e| panic!("{cc} cannot be run: {e}"));
    assert!(
        compiled.status.success(),
        "{cc} failed:\n{}",
        String::from_utf8_lossy(&compiled.stderr)
    );
    exe
}

/// The command that runs C program `exe` with the library this test found: cargo's
/// `LD_LIBRARY_PATH` (which overrides the program's rpath) may name target/release first, where
/// an older `cargo build` may have left an older libflexbody_capi.so.
fn c_program(exe: &Path) -> Command {
    let mut cmd = Command::new(exe);
    let path = std::env::var_os("LD_LIBRARY_PATH").unwrap_or_default();
    let dirs = std::iter::once(library_dir()).chain(std::env::split_paths(&path));
    cmd.env("LD_LIBRARY_PATH", std::env::join_paths(dirs).unwrap());
    cmd
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_c_program_equals_simulate_and_checks_the_error_paths() {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("pendulum.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_tet10.msh"),
        &body,
        32,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).unwrap();
    let bundled = std::fs::read_to_string(root().join("data/scenes/pendulum.toml")).unwrap();
    let text = format!(
        "{}\n{PUSH}",
        bundled.replace("../../out/pendulum.h5", body.to_str().unwrap())
    );
    let scene = write(dir.path(), "pendulum.toml", &text);
    let failing = write(
        dir.path(),
        "failing.toml",
        &text.replace(
            "rho_inf = 0.8",
            "rho_inf = 0.8\nmax_step_halvings = 0\nnewton = { max_iterations = 1 }",
        ),
    );
    let typo = write(
        dir.path(),
        "typo.toml",
        &text.replace("rho_inf = 0.8", "rho_inf = 0.8\nrhoinf = 0.7"),
    );
    let missing = dir.path().join("missing.toml");
    // the reference: what `simulate SCENE --csv DIR` writes (its run and its CSV writer)
    let loaded = flexbody_io::scene::load_scene(&scene).unwrap();
    let built = flexbody_runtime::scene::build(&loaded).unwrap();
    let outcome = flexbody_runtime::run::run_partial(
        &built,
        &scene.display().to_string(),
        &mut |_| {},
        &mut |_, _, _| Ok(()),
        None,
    )
    .unwrap();
    assert!(outcome.error.is_none());
    let csv = dir.path().join("csv");
    flexbody_io::results::write_csv(&csv, &outcome.result.recorder).unwrap();

    let exe = compile(dir.path(), "pendulum");
    let run = c_program(&exe)
        .arg(&scene)
        .arg(&csv)
        .arg(&failing)
        .arg(&typo)
        .arg(&missing)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        run.status.success(),
        "C program failed:\n{stdout}\n{stderr}"
    );
    println!("{stdout}");
    // the messages are the CLI's (`simulate` prints "error: " and this text)
    let expect = |label: &str, path: &Path| {
        let e = flexbody_io::scene::load_scene(path)
            .err()
            .unwrap()
            .to_string();
        let line = stdout
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{label}: ")))
            .unwrap_or_default()
            .to_string();
        // the message may span lines: compare its first line and that it starts the text
        assert!(
            e.starts_with(&line) && !line.is_empty(),
            "{label}: C got {line:?}, the CLI says {e:?}"
        );
    };
    expect("MISSING", &missing);
    expect("TYPO", &typo);
    assert!(stdout.contains("all checks passed"));
}

/// The set-point changes of drive.c (`CHANGES`): (time \[s\], hinge.velocity \[rad/s\]).
const DRIVE_CHANGES: [(f64, f64); 3] = [(0.05, 3.0), (0.12, -1.0), (0.121, 0.5)];

/// The line of `stdout` that starts with `label: `, without the label.
fn labelled<'a>(stdout: &'a str, label: &str) -> &'a str {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix(&format!("{label}: ")))
        .unwrap_or_default()
}

#[test]
fn the_c_program_sets_a_drive_set_point_as_the_steps_table_does() {
    let dir = tempfile::tempdir().unwrap();
    let arm_text = std::fs::read_to_string(root().join("data/scenes/driven_arm.toml")).unwrap();
    let own = "drive = { velocity = 2.0 }         # rad/s";
    assert!(arm_text.contains(own), "the arm's drive line changed");
    // the set-points as a `steps` table at the grid times where drive.c sets them (h = 1 ms)
    let h = 1e-3;
    let rows: Vec<String> = std::iter::once("[0.0, 2.0]".to_string())
        .chain(
            DRIVE_CHANGES
                .iter()
                .map(|&(t, v)| format!("[{:?}, {v:?}]", (t / h).round() * h)),
        )
        .collect();
    let steps_text = arm_text.replace(
        own,
        &format!(
            "drive = {{ velocity = {{ profile = \"steps\", table = [{}] }} }}",
            rows.join(", ")
        ),
    );
    let arm = write(dir.path(), "driven_arm.toml", &arm_text);
    let steps = write(dir.path(), "driven_arm_steps.toml", &steps_text);
    let exe = compile(dir.path(), "drive");
    let run = c_program(&exe).arg(&arm).arg(&steps).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        run.status.success(),
        "C program failed:\n{stdout}\n{stderr}"
    );
    println!("{stdout}");
    // the messages are the Rust facade's (and so Python's)
    let mut sim =
        flexbody_runtime::simulation::Simulation::from_scene_str(&arm_text, dir.path()).unwrap();
    let facade = [
        ("NAN", sim.set_input("hinge.velocity", f64::NAN)),
        ("UNKNOWN", sim.set_input("hinge.position", 1.0)),
        ("MISSPELT", sim.input("hinge.velocty").map(|_| ())),
    ];
    for (label, result) in facade {
        let e = result.unwrap_err().to_string();
        assert_eq!(labelled(&stdout, label), e, "{label}");
    }
    assert!(stdout.contains("all checks passed"));
}
