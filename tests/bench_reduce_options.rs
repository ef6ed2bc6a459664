//! `bench-reduce`'s refusals of the options added for issue 25 (`--peer-threads`,
//! `--dgemm-peak`, `--single --block-size`): a clear message and a failing exit status, before
//! anything is measured.

use std::process::Command;

/// Runs `bench-reduce` with `args`: (success, stderr).
fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_bench-reduce"))
        .args(args)
        .output()
        .expect("bench-reduce starts");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn zero_peer_threads_and_an_empty_dgemm_are_refused_with_their_reason() {
    let (ok, err) = run(&["--peer-threads", "0"]);
    assert!(
        !ok && err.contains("--peer-threads must be at least 1"),
        "{err}"
    );
    let (ok, err) = run(&["--dgemm-peak", "--size", "0"]);
    assert!(
        !ok && err.contains("--size and --repeat must be at least 1"),
        "{err}"
    );
    let (ok, err) = run(&["--dgemm-peak", "--bogus"]);
    assert!(!ok && err.contains("--bogus"), "{err}");
}

#[test]
fn a_block_size_outside_1_to_64_is_refused_before_the_mesh_is_read() {
    for b in ["0", "65"] {
        let (ok, err) = run(&[
            "--single",
            "no-such-mesh.msh",
            "--json",
            "no-such.json",
            "--block-size",
            b,
        ]);
        assert!(
            !ok && err.contains(&format!("--block-size {b}: give a block size from 1 to 64")),
            "{err}"
        );
    }
}
