//! Test-only helpers of the `reduce` command-line tests: the bundled meshes and a run of the
//! `reduce` binary with its captured output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The bundled mesh `data/meshes/<name>`.
pub fn mesh(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name)
}

/// Runs the `reduce` binary with `args` and returns its exit status and output.
pub fn reduce(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_reduce"))
        .args(args)
        .output()
        .expect("run reduce")
}

/// Its standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
