//! The `reduce` binary: exit codes, one-line errors naming the entity, the summary, no partial files.

use crate::cli_support::{mesh, reduce, stderr};
use std::path::Path;

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn help_explains_every_option() {
    let o = reduce(&["--help"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for opt in [
        "--output",
        "--modes",
        "--material",
        "--youngs-modulus",
        "--nu",
        "--rho",
        "--fix",
        "--region-material",
        "--length-unit",
        "--threads",
        "--tol",
    ] {
        assert!(text.contains(opt), "--help does not mention {opt}");
    }
}

#[test]
fn clamped_run_writes_the_file_and_a_summary() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("body.h5");
    let m = mesh("block_tet4.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--modes",
        "4",
        "--fix",
        "left",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for key in [
        "nodes / DOFs",
        "1074 / 3222",
        "3566 tet4",
        "frequencies [Hz]",
        "time: mode basis",
        "peak memory",
        "body file",
    ] {
        assert!(text.contains(key), "summary lacks '{key}':\n{text}");
    }
    // the material used is stated, here the default preset (the mesh holds no material)
    let material = text
        .lines()
        .find(|l| l.trim_start().starts_with("material"))
        .unwrap_or_else(|| panic!("summary lacks the material row:\n{text}"));
    assert!(
        material.contains("E = 2.1e11 Pa")
            && material.contains("ρ = 7850")
            && material.contains("(steel)"),
        "{material}"
    );
    assert_eq!(files_in(dir.path()), vec!["body.h5".to_string()]);
}

#[test]
fn a_set_name_in_another_case_gets_a_did_you_mean_hint() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("body.h5");
    let m = mesh("block_tet4.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--fix",
        "LEFT",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("node set 'LEFT' is not in") && e.contains("did you mean 'left'?"),
        "{e}"
    );
    assert!(
        files_in(dir.path()).is_empty(),
        "no output may be left behind"
    );
}

#[test]
fn unknown_node_set_lists_the_available_ones() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("body.h5");
    let m = mesh("block_tet4.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--fix",
        "clamp",
        // the progress lines of the steps done before the error stay out of the way
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("'clamp'") && e.contains("left, right, top"),
        "{e}"
    );
    assert_eq!(e.trim().lines().count(), 1, "one-line error expected: {e}");
    assert!(
        files_in(dir.path()).is_empty(),
        "no output may be left behind"
    );
}

#[test]
fn bad_inputs_fail_with_a_reason() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("body.h5");
    let outs = out.to_str().unwrap();
    let good = mesh("block_tet4.msh");
    let goods = good.to_str().unwrap();
    let missing = dir.path().join("nothing.msh");
    let junk = dir.path().join("junk.msh");
    std::fs::write(&junk, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2 1").expect("write");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![missing.to_str().unwrap(), "-o", outs], "nothing.msh"),
        (vec![junk.to_str().unwrap(), "-o", outs], "junk.msh"),
        (
            vec![goods, "-o", outs, "--material", "unobtainium"],
            "steel",
        ),
        (vec![goods, "-o", outs, "--nu", "0.5"], "nu"),
        (vec![goods, "-o", outs, "--modes", "0"], "--modes"),
        (
            vec![goods, "-o", outs, "--region-material", "block"],
            "REGION=PRESET",
        ),
    ];
    for (args, needle) in cases {
        let o = reduce(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.starts_with("reduce: error:") && e.contains(needle),
            "{args:?}: message lacks '{needle}': {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
    let left: Vec<String> = files_in(dir.path())
        .into_iter()
        .filter(|f| !f.ends_with(".msh"))
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// `--for` decides the content: ffrf → modes, reduced, FFRF invariants, no GCMS, no FE matrices;
/// gcms → GCMS data, no FFRF invariants; acf → FE matrices and no modes at all.
#[test]
fn for_option_decides_what_is_stored() {
    use flexbody_io::body::BodyReader;
    let dir = tempfile::tempdir().expect("tempdir");
    let m = mesh("block_tet4.msh");
    let run = |uses: &str, name: &str| {
        let out = dir.path().join(name);
        let o = reduce(&[
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "6",
            "--for",
            uses,
            "--interface",
            "left",
            "--quiet",
        ]);
        assert!(o.status.success(), "--for {uses}: {}", stderr(&o));
        (
            BodyReader::open(&out).expect("open"),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (ffrf, text) = run("ffrf", "ffrf.h5");
    assert_eq!(ffrf.uses().unwrap(), vec!["ffrf".to_string()]);
    assert!(ffrf.modes().unwrap().is_some() && ffrf.reduced().unwrap().is_some());
    assert!(ffrf.ffrf_invariants().unwrap().is_some());
    assert!(ffrf.gcms().unwrap().is_none() && ffrf.fe().unwrap().is_none());
    assert_eq!(ffrf.interfaces().unwrap().len(), 1);
    assert!(
        text.contains("/invariants/ffrf")
            && !text.contains("/invariants/gcms")
            && !text.contains("/fe ")
    );

    let (gcms, text) = run("gcms", "gcms.h5");
    assert!(gcms.gcms().unwrap().is_some());
    assert!(gcms.ffrf_invariants().unwrap().is_none() && gcms.fe().unwrap().is_none());
    assert!(text.contains("/invariants/gcms") && !text.contains("/invariants/ffrf"));

    let (acf, text) = run("acf", "acf.h5");
    assert!(acf.fe().unwrap().is_some());
    assert!(
        acf.modes().unwrap().is_none()
            && acf.ffrf_invariants().unwrap().is_none()
            && acf.gcms().unwrap().is_none()
    );
    assert!(text.contains("none (not needed"));
    assert!(!acf.has_stress_recovery());
}

/// `--stress-modes` without a basis (`--for acf`): the recovery operators only, 6n × 3n, listed
/// in the summary; with a basis also the stress modes, which are S·Ψ.
#[test]
fn stress_modes_store_the_recovery_operators_for_any_formulation() {
    use flexbody_io::body::BodyReader;
    let dir = tempfile::tempdir().expect("tempdir");
    let m = mesh("block_hex8.msh");
    let run = |uses: &str, name: &str| {
        let out = dir.path().join(name);
        let o = reduce(&[
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "6",
            "--for",
            uses,
            "--stress-modes",
        ]);
        assert!(o.status.success(), "--for {uses}: {}", stderr(&o));
        (
            BodyReader::open(&out).expect("open"),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (acf, text) = run("acf", "acf.h5");
    let rec = acf.stress_recovery().unwrap().expect("/stress_recovery");
    assert!(acf.stress().unwrap().is_none() && acf.modes().unwrap().is_none());
    assert_eq!((rec.stress.nrows, rec.stress.ncols), (6 * 99, 3 * 99));
    assert_eq!((rec.strain.nrows, rec.strain.ncols), (6 * 99, 3 * 99));
    assert!(text.contains("/stress_recovery"), "{text}");

    let (ffrf, _) = run("ffrf", "ffrf.h5");
    let rec = ffrf.stress_recovery().unwrap().unwrap();
    let modes = ffrf.modes().unwrap().unwrap();
    let stress = ffrf.stress().unwrap().unwrap();
    let peak = stress.data.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for j in 0..modes.n_modes {
        for r in 0..rec.stress.nrows {
            let s: f64 = (rec.stress.indptr[r]..rec.stress.indptr[r + 1])
                .map(|k| {
                    rec.stress.data[k] * modes.basis[rec.stress.indices[k] * modes.n_modes + j]
                })
                .sum();
            assert!((s - stress.at(r / 6, j, r % 6)).abs() <= 1e-12 * peak);
        }
    }
}

#[test]
fn bad_interface_names_list_the_available_sets() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("body.h5");
    let m = mesh("block_tet4.msh");
    for spec in ["hinge", "left:rbe9"] {
        let o = reduce(&[
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--basis",
            "cb",
            "--interface",
            spec,
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{spec}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        if spec == "hinge" {
            assert!(
                e.contains("hinge")
                    && e.contains("left")
                    && e.contains("right")
                    && e.contains("top"),
                "{e}"
            );
        } else {
            assert!(
                e.contains("rbe9") && e.contains("rbe2") && e.contains("rbe3"),
                "{e}"
            );
        }
    }
    assert!(files_in(dir.path()).is_empty());
}

/// A Craig–Bampton file: the mode table names the dominant origin of every column (constraint
/// modes with their interface and DOF, fixed-interface normal modes), interfaces are stored, and
/// the basis is M̄-orthonormal with one frequency per column.
#[test]
fn craig_bampton_file_has_a_complete_mode_table() {
    use flexbody_io::body::{BasisKind, BodyReader};
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("cb.h5");
    let m = mesh("block_tet4.msh");
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--basis",
        "cb",
        "--interface",
        "left",
        "--interface",
        "right:rbe3",
        "--modes",
        "12",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r = BodyReader::open(&out).expect("open");
    let modes = r.modes().unwrap().expect("modes");
    assert_eq!(modes.basis_kind, BasisKind::CraigBampton);
    assert_eq!(
        modes.n_modes,
        6 + 12,
        "6 static modes of 'right' + 12 normal modes"
    );
    let constraint: Vec<_> = modes
        .table
        .iter()
        .filter(|r| r.kind == "constraint")
        .collect();
    let normal = modes
        .table
        .iter()
        .filter(|r| r.kind == "fixed-interface")
        .count();
    assert_eq!(constraint.len() + normal, modes.n_modes);
    assert!(!constraint.is_empty() && normal > 0);
    assert!(constraint
        .iter()
        .all(|r| r.interface.as_deref() == Some("right") && r.dof.is_some()));
    assert!(modes.frequencies_hz.windows(2).all(|w| w[0] <= w[1]));
    let names: Vec<String> = r
        .interfaces()
        .unwrap()
        .into_iter()
        .map(|i| i.name)
        .collect();
    assert_eq!(names, vec!["left".to_string(), "right".to_string()]);
    let red = r.reduced().unwrap().expect("reduced");
    for i in 0..red.m {
        for j in 0..red.m {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((red.mass[i * red.m + j] - want).abs() < 1e-10);
        }
    }
}

/// `--export-matrices` then `--mass/--stiffness/--nodes/--node-sets`: the re-imported body has
/// the same frequencies and invariants; `--add-mass` raises the total mass by exactly its value.
#[test]
fn exported_matrices_reimport_to_the_same_body() {
    use flexbody_io::body::BodyReader;
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let m = mesh("block_tet4.msh");
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        &p("mesh.h5"),
        "--modes",
        "6",
        "--export-matrices",
        &p("fe"),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let external = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "--mass".to_string(),
            p("fe/mass.mtx"),
            "--stiffness".into(),
            p("fe/stiffness.mtx"),
            "--nodes".into(),
            p("fe/nodes.csv"),
            "--node-sets".into(),
            p("fe/sets.csv"),
            "-o".into(),
            p(out),
            "--modes".into(),
            "6".into(),
            "--quiet".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = reduce(&refs);
        assert!(o.status.success(), "{}", stderr(&o));
        BodyReader::open(&d.join(out)).expect("open")
    };
    let a = BodyReader::open(&d.join("mesh.h5")).expect("open");
    let b = external("ext.h5", &[]);
    let fa = a.modes().unwrap().unwrap().frequencies_hz;
    let fb = b.modes().unwrap().unwrap().frequencies_hz;
    for (x, y) in fa.iter().zip(&fb) {
        assert!((x - y).abs() < 1e-12 * x, "{x} vs {y}");
    }
    let (ia, ib) = (
        a.ffrf_invariants().unwrap().unwrap(),
        b.ffrf_invariants().unwrap().unwrap(),
    );
    assert!((ia.mass - ib.mass).abs() < 1e-12 * ia.mass);
    for (x, y) in ia.inertia.iter().zip(&ib.inertia) {
        assert!((x - y).abs() < 1e-12 * ia.inertia[0].abs());
    }
    let c = external("added.h5", &["--add-mass", "5:0.1"]);
    // the same matrices in blocked DOF order (x…, y…, z…) with --dof-order blocked
    let n_nodes = a.node_count().unwrap();
    for name in ["mass", "stiffness"] {
        let text = std::fs::read_to_string(d.join(format!("fe/{name}.mtx"))).expect("read");
        let mut size_seen = false;
        let out: Vec<String> = text
            .lines()
            .map(|l| {
                if l.starts_with('%') || !size_seen {
                    size_seen |= !l.starts_with('%');
                    return l.to_string();
                }
                let f: Vec<&str> = l.split_whitespace().collect();
                let blocked = |i: &str| {
                    let i: usize = i.parse::<usize>().unwrap() - 1;
                    (i % 3) * n_nodes + i / 3 + 1
                };
                format!("{} {} {}", blocked(f[0]), blocked(f[1]), f[2])
            })
            .collect();
        std::fs::write(
            d.join(format!("fe/{name}_blocked.mtx")),
            out.join("\n") + "\n",
        )
        .expect("write");
    }
    let o = reduce(&[
        "--mass",
        &p("fe/mass_blocked.mtx"),
        "--stiffness",
        &p("fe/stiffness_blocked.mtx"),
        "--nodes",
        &p("fe/nodes.csv"),
        "--dof-order",
        "blocked",
        "-o",
        &p("blocked.h5"),
        "--modes",
        "6",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fbl = BodyReader::open(&d.join("blocked.h5"))
        .unwrap()
        .modes()
        .unwrap()
        .unwrap()
        .frequencies_hz;
    for (x, y) in fa.iter().zip(&fbl) {
        assert!((x - y).abs() < 1e-12 * x, "blocked: {x} vs {y}");
    }
    let meta = c.meta().unwrap();
    assert_eq!(meta.added_masses, vec!["5:0.1".to_string()]);
    assert_eq!(meta.mass_kind.as_deref(), Some("consistent"));
    let ic = c.ffrf_invariants().unwrap().unwrap();
    assert!(
        (ic.mass - ia.mass - 0.1).abs() < 1e-12 * ia.mass,
        "{} vs {}",
        ic.mass,
        ia.mass
    );
    // structure checks refuse a stiffness with a support spring
    let text = std::fs::read_to_string(d.join("fe/stiffness.mtx")).expect("read");
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let first_entry = lines
        .iter()
        .position(|l| !l.starts_with('%'))
        .expect("size line")
        + 1;
    let parts: Vec<&str> = lines[first_entry].split_whitespace().collect();
    let (i, j, v): (usize, usize, f64) = (
        parts[0].parse().unwrap(),
        parts[1].parse().unwrap(),
        parts[2].parse().unwrap(),
    );
    assert_eq!(i, j, "first stored entry is a diagonal one");
    lines[first_entry] = format!("{i} {j} {:e}", v * 1.5);
    std::fs::write(d.join("fe/stiffness.mtx"), lines.join("\n") + "\n").expect("write");
    let o = reduce(&[
        "--mass",
        &p("fe/mass.mtx"),
        "--stiffness",
        &p("fe/stiffness.mtx"),
        "--nodes",
        &p("fe/nodes.csv"),
        "-o",
        &p("bad.h5"),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("rigid") && !e.contains("panicked"), "{e}");
    assert!(!d.join("bad.h5").exists());
}
