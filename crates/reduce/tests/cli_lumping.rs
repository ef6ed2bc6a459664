//! `reduce --for ffrf-lumped [--lumping hrz|row-sum]` on the command line: the groups written,
//! the summary rows, and every refusal (row-sum where it gives non-positive nodal masses, HRZ
//! without elements, `--lumping` without `ffrf-lumped`), each message tested.

use crate::cli_support::{mesh, reduce, stderr};
use flexbody_io::body::BodyReader;

#[test]
fn both_invariant_sets_are_written_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("body.h5");
    let m = mesh("block_hex20.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "4",
        "--for",
        "ffrf-lumped,ffrf",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for key in [
        "for                           ffrf, ffrf-lumped",
        "lumped FFRF invariants        hrz: mass 7.850000e1 kg",
        "lumped modal mass",
        "/invariants/ffrf_lumped",
    ] {
        assert!(text.contains(key), "summary lacks '{key}':\n{text}");
    }
    let r = BodyReader::open(&out).unwrap();
    assert_eq!(r.uses().unwrap(), ["ffrf", "ffrf-lumped"]);
    let lumped = r.ffrf_lumped().unwrap().expect("lumped group");
    assert_eq!(lumped.lumping, "hrz");
    assert_eq!(lumped.nodal_masses.len(), 321);
    assert!(lumped.nodal_masses.iter().all(|&m| m > 0.0));
    assert!(r.ffrf_invariants().unwrap().is_some());

    // ffrf-lumped alone: modes and the lumped group, no consistent invariants
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "4",
        "--for",
        "ffrf-lumped",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = BodyReader::open(&out).unwrap();
    assert!(r.ffrf_invariants().unwrap().is_none());
    assert!(r.ffrf_lumped().unwrap().is_some() && r.modes().unwrap().is_some());
}

#[test]
fn row_sum_on_quadratic_elements_is_refused_before_the_eigen_solve() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("body.h5");
    for (file, count, nodes) in [
        ("block_coarse_tet10_gmsh_41_ascii.msh", None, 999),
        ("block_hex20.msh", Some(99), 321),
    ] {
        let m = mesh(file);
        let o = reduce(&[
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "4",
            "--for",
            "ffrf,ffrf-lumped",
            "--lumping",
            "row-sum",
            "--quiet",
        ]);
        assert_eq!(o.status.code(), Some(2), "{file}");
        let e = stderr(&o);
        assert!(
            e.contains("lumped mass for --for ffrf-lumped: --lumping row-sum gives")
                && e.contains("nodes a zero or negative mass")
                && e.contains(&format!(" of {nodes} nodes"))
                && e.contains("use --lumping hrz"),
            "{e}"
        );
        if let Some(c) = count {
            // every corner node of the serendipity hexahedra (the 99 nodes of the hex8 grid)
            assert!(e.contains(&format!("gives {c} of {nodes}")), "{e}");
        }
        assert!(!out.exists(), "no body file after a refusal");
    }
    // hex8: row-sum is positive and accepted
    let m = mesh("block_hex8.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "4",
        "--for",
        "ffrf-lumped",
        "--lumping",
        "row-sum",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lumped = BodyReader::open(&out)
        .unwrap()
        .ffrf_lumped()
        .unwrap()
        .unwrap();
    assert_eq!(lumped.lumping, "row-sum");
}

#[test]
fn lumping_needs_ffrf_lumped_and_hrz_needs_elements() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("body.h5");
    let m = mesh("block_hex8.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lumping",
        "hrz",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("--lumping hrz chooses the lumped mass of --for ffrf-lumped, which --for ffrf does not name"),
        "{e}"
    );
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--lumping",
        "diagonal",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("diagonal"), "{}", stderr(&o));

    // external matrices: no elements, so HRZ is refused and row-sum works
    let fe = dir.path().join("fe");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "2",
        "--export-matrices",
        fe.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let external = |rule: &str| {
        reduce(&[
            "--mass",
            fe.join("mass.mtx").to_str().unwrap(),
            "--stiffness",
            fe.join("stiffness.mtx").to_str().unwrap(),
            "--nodes",
            fe.join("nodes.csv").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "2",
            "--for",
            "ffrf-lumped",
            "--lumping",
            rule,
            "--quiet",
        ])
    };
    let o = external("hrz");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--lumping hrz scales the diagonal of each element's mass matrix, and external matrices come without elements: use --lumping row-sum"),
        "{}",
        stderr(&o)
    );
    let o = external("row-sum");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn help_names_the_lumping_rules() {
    let o = reduce(&["--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for key in ["ffrf-lumped", "--lumping", "hrz", "row-sum"] {
        assert!(text.contains(key), "--help lacks {key}");
    }
}
