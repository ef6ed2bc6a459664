//! `reduce --factor-precision` (the same frequencies as the double factor, recorded in the body
//! file; bad values and options it cannot apply to refused) and the progress on stderr (nothing
//! with `--quiet`, plain phase lines when stderr is not a terminal).

use crate::cli_support::{mesh, reduce, stderr};
use flexbody_io::body::read_body;

#[test]
fn single_factor_gives_the_double_frequencies_and_is_recorded() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = mesh("block_tet10.msh");
    let mut bodies = Vec::new();
    for precision in ["double", "single"] {
        let out = dir.path().join(format!("{precision}.h5"));
        let o = reduce(&[
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "12",
            "--factor-precision",
            precision,
            "--quiet",
        ]);
        assert!(o.status.success(), "{precision}: {}", stderr(&o));
        let summary = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            summary.contains(&format!("({precision} precision")),
            "{precision}: the eigen solver row names the factor: {summary}"
        );
        let body = read_body(&out).expect("body file");
        let modes = body.modes.expect("modes");
        assert_eq!(modes.factor_precision.as_deref(), Some(precision));
        bodies.push(modes.frequencies_hz);
    }
    let (double, single) = (&bodies[0], &bodies[1]);
    assert_eq!(double.len(), single.len());
    let diff = double
        .iter()
        .zip(single)
        .map(|(d, s)| (d - s).abs() / d)
        .fold(0.0, f64::max);
    println!("max relative frequency difference single vs double factor: {diff:.2e}");
    // docs/theory.md §13.13: the refined solves give the double-precision solution to round-off
    assert!(diff < 1e-10, "{diff:e}");
}

#[test]
fn bad_factor_precision_and_options_it_cannot_apply_to_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.h5");
    let m = mesh("block_tet4.msh");
    let (ms, outs) = (m.to_str().unwrap(), out.to_str().unwrap());
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--factor-precision", "half"],
            vec!["'half'", "--factor-precision", "double", "single"],
        ),
        (
            vec!["--factor-precision", "single", "--engine", "slepc"],
            vec!["--engine slepc factorises with MUMPS", "drop one of them"],
        ),
        (
            vec!["--factor-precision", "single", "--for", "acf"],
            vec!["--for acf needs no mode basis", "drop --factor-precision"],
        ),
        (
            vec![
                "--factor-precision",
                "single",
                "--basis",
                "cb",
                "--interface",
                "left:rbe3",
            ],
            vec!["interface(s) 'left' are RBE3", "give them as NAME:rbe2"],
        ),
    ];
    for (extra, needles) in cases {
        let mut args = vec![ms, "-o", outs, "--quiet"];
        args.extend(&extra);
        let o = reduce(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {e}");
        for n in needles {
            assert!(e.contains(n), "{extra:?}: message lacks '{n}': {e}");
        }
        assert!(!out.exists(), "{extra:?}: no body file may be written");
    }
}

#[test]
fn quiet_prints_nothing_and_a_log_gets_phase_lines() {
    let dir = tempfile::tempdir().expect("tempdir");
    let m = mesh("block_tet10.msh");
    let out = dir.path().join("b.h5");
    let base = [
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "8",
    ];
    let mut quiet = base.to_vec();
    quiet.push("--quiet");
    let o = reduce(&quiet);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "--quiet prints nothing on stderr");

    // stderr is a pipe here, not a terminal: plain lines as each step and phase ends
    let o = reduce(&base);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    println!("{e}");
    for line in [
        "reduce: read mesh and assemble: read mesh done in ",
        "reduce: read mesh and assemble: assemble M̄, K̄ done in ",
        "reduce: read mesh and assemble done in ",
        "reduce: mode basis: ordering + symbolic factor of K̄ − σM̄ done in ",
        "reduce: mode basis: numeric factor done in ",
        "eigenpairs converged, ETA",
        "reduce: mode basis: eigen iterations done in ",
        "reduce: mode basis done in ",
        "reduce: write body file done in ",
    ] {
        assert!(e.contains(line), "stderr lacks '{line}':\n{e}");
    }
    assert!(
        e.lines().all(|l| l.starts_with("reduce: ")),
        "only plain lines, no bar drawing:\n{e}"
    );
    // the converged count reaches the wanted pairs (6 rigid + 8 + 1 look-ahead, more if a
    // degenerate pair sits at the cut)
    let counts: Vec<(usize, usize)> = e
        .lines()
        .filter_map(|l| {
            let head = l.split(" eigenpairs converged").next()?;
            let (a, b) = head.rsplit(' ').next()?.split_once('/')?;
            Some((a.parse().ok()?, b.parse().ok()?))
        })
        .collect();
    let last = counts.last().expect("a converged-count line");
    assert!(last.0 == last.1 && last.1 >= 15, "{counts:?}\n{e}");
}
