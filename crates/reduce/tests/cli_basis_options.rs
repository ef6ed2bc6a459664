//! `--fix` and `--basis cb` choose a mode basis: with a `--for` list that stores none (the
//! full-order formulations acf, ffrf-full, linear, nonlinear) they are refused, never ignored;
//! the summary's residual rows say what they measure.

use crate::cli_support::{mesh, reduce, stderr};

#[test]
fn basis_options_for_full_order_formulations_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.h5");
    let m = mesh("block_tet4.msh");
    let (ms, outs) = (m.to_str().unwrap(), out.to_str().unwrap());
    for uses in ["nonlinear", "acf", "ffrf-full", "linear", "acf,linear"] {
        let cases: [(Vec<&str>, Vec<&str>); 2] = [
            (
                vec!["--fix", "left"],
                vec![
                    "--fix left clamps the eigenmodes",
                    "drop --fix",
                    "kind = \"fixed\"",
                    "\"BODY:left\"",
                ],
            ),
            (
                vec!["--basis", "cb", "--interface", "left"],
                vec![
                    "--basis cb builds a Craig–Bampton mode basis",
                    "drop --basis cb",
                ],
            ),
        ];
        for (extra, needles) in cases {
            let mut args = vec![ms, "-o", outs, "--quiet", "--for", uses];
            args.extend(extra.iter());
            let o = reduce(&args);
            assert!(
                !o.status.success(),
                "--for {uses} {extra:?} must be refused"
            );
            let err = stderr(&o);
            assert!(err.contains(&format!("--for {uses} stores none")), "{err}");
            for n in needles {
                assert!(
                    err.contains(n),
                    "--for {uses} {extra:?}: '{n}' missing in: {err}"
                );
            }
            assert!(!out.exists(), "no file is written when refused");
        }
    }
    // with a mode basis next to the full-order data, --fix applies (clamped eigenmodes)
    let o = reduce(&[
        ms, "-o", outs, "--quiet", "--for", "ffrf,acf", "--fix", "left", "--modes", "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(summary.contains("clamped"), "{summary}");
    // the residual rows say what they measure
    assert!(
        summary.contains("--tol 1e-12 bounds the shift-inverted Ritz residual instead"),
        "{summary}"
    );
    let o = reduce(&[
        ms,
        "-o",
        outs,
        "--quiet",
        "--modes",
        "3",
        "--geometric-stiffness",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(
        summary.contains("static-solve residual ‖K̄u − f‖/‖f‖"),
        "{summary}"
    );
}
