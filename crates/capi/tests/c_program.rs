//! Compiles the C test program crates/capi/tests/c/pendulum.c with `cc` against the header
//! include/flexbody.h and this crate's shared library, and runs it on the bundled flexible
//! pendulum (with a settable tip force): its values must equal `simulate`'s CSV files bit for
//! bit, and its error messages the CLI's.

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

    let lib = library_dir();
    let exe = dir.path().join("pendulum_c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_string());
    let compiled = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(root().join("include"))
        .arg(root().join("crates/capi/tests/c/pendulum.c"))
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
    let run = Command::new(&exe)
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
