//! End-to-end: `reduce` on the committed steel block meshes against NGSolve (same mesh, same
//! element space) and against Timoshenko beam theory. References: tests/reference/*.json.

use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceOutcome, ReduceRequest, Silent};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn reference(name: &str) -> Value {
    let path = root().join("tests/reference").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("reference JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").expect("steel preset"))
}

fn run(mesh: &str, fix: Option<&str>, n_modes: usize, out: &Path) -> ReduceOutcome {
    let mut req = ReduceRequest::new(root().join("data/meshes").join(mesh), out, n_modes, steel());
    req.fix = fix.map(str::to_string);
    reduce(&req, &Silent).unwrap_or_else(|e| panic!("reduce {mesh}: {e}"))
}

fn frequencies(out: &ReduceOutcome) -> Vec<f64> {
    out.basis
        .as_ref()
        .expect("basis")
        .table
        .iter()
        .map(|r| r.freq_hz)
        .collect()
}

fn sha256_hex(path: &Path) -> String {
    use sha2::{Digest, Sha256};
    let d = Sha256::digest(std::fs::read(path).expect("mesh"));
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Frequencies agree with NGSolve's to `tol` relative, mode by mode; modes are clean.
fn check_against_ngsolve(mesh: &str, json: &str, fix: Option<&str>, key: &str, tol: f64) {
    let refj = reference(json);
    assert_eq!(
        refj["mesh_sha256"].as_str().expect("sha"),
        sha256_hex(&root().join("data/meshes").join(mesh)),
        "{json} was made from another version of {mesh}: run `make reference`"
    );
    let want = floats(&refj[key]);
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run(mesh, fix, want.len(), &dir.path().join("body.h5"));
    let got = frequencies(&out);
    assert!(got.len() >= want.len());
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        let rel = (g - w).abs() / w;
        println!("{mesh} {key} mode {i}: flexbody {g:.9} Hz, NGSolve {w:.9} Hz, rel {rel:.2e}");
        assert!(
            rel < tol,
            "{mesh} {key} mode {i}: {g} vs NGSolve {w} (rel {rel:.2e})"
        );
    }
    let defect = out.orthonormality_defect.expect("defect");
    assert!(defect < 1e-10, "ΨᵀM̄Ψ − I = {defect:.2e}");
    let basis = out.basis.as_ref().expect("basis");
    let worst = basis.residuals.iter().cloned().fold(0.0, f64::max);
    assert!(worst < 1e-8, "max residual {worst:.2e}");
    if fix.is_none() {
        assert_eq!(basis.rigid_removed, 6);
    }
    assert!((out.mass - 78.5).abs() < 1e-9 * 78.5, "mass {}", out.mass);
}

#[test]
fn tet10_free_free_matches_ngsolve() {
    check_against_ngsolve(
        "block_tet10.msh",
        "ngsolve_block_tet10.json",
        None,
        "free_free_hz",
        1e-6,
    );
}

#[test]
fn tet10_clamped_matches_ngsolve() {
    check_against_ngsolve(
        "block_tet10.msh",
        "ngsolve_block_tet10.json",
        Some("left"),
        "clamped_hz",
        1e-6,
    );
}

#[test]
fn tet4_free_free_matches_ngsolve() {
    check_against_ngsolve(
        "block_tet4.msh",
        "ngsolve_block_tet4.json",
        None,
        "free_free_hz",
        1e-6,
    );
}

#[test]
fn tet4_clamped_matches_ngsolve() {
    check_against_ngsolve(
        "block_tet4.msh",
        "ngsolve_block_tet4.json",
        Some("left"),
        "clamped_hz",
        1e-6,
    );
}

/// Clamped tet10 frequencies against Timoshenko beam theory (bending pairs), Saint-Venant torsion
/// and the axial rod. Measured: the FE values lie 0.3–0.6 % above beam theory — discretisation
/// (the FE solution converges from above) plus the warping and Poisson restraint at the clamp,
/// which beam theory ignores. The bound 1 % states that; tet4 (bending locking) is ≈ 10 % high.
#[test]
fn tet10_clamped_matches_beam_theory() {
    let beam = &reference("beam_theory_block.json")["cases"]["clamped-free"];
    let timo = floats(&beam["bending_timoshenko_hz"]["values"]);
    let torsion = floats(&beam["torsion_saint_venant_hz"]["values"])[0];
    let axial = floats(&beam["axial_rod_hz"]["values"])[0];
    let dir = tempfile::tempdir().expect("tempdir");
    let out = run(
        "block_tet10.msh",
        Some("left"),
        8,
        &dir.path().join("body.h5"),
    );
    let f = frequencies(&out);
    // Modes 0,1: first bending pair; 2,3: second bending pair; 4: torsion; 5: axial.
    let pairs = [
        (0, timo[0]),
        (1, timo[0]),
        (2, timo[1]),
        (3, timo[1]),
        (4, torsion),
        (5, axial),
    ];
    for (i, theory) in pairs {
        let rel = (f[i] - theory) / theory;
        println!(
            "clamped mode {i}: FE {:.3} Hz, beam theory {theory:.3} Hz, rel {rel:+.4}",
            f[i]
        );
        assert!(
            rel > 0.0 && rel < 0.01,
            "mode {i}: FE {} vs beam theory {theory} ({rel:+.4})",
            f[i]
        );
    }
}

/// The written file holds what the summary said: the basis read back equals the solver's.
#[test]
fn body_file_round_trip_of_a_reduction() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("body.h5");
    let out = run("block_tet4.msh", None, 6, &path);
    let reader = BodyReader::open(&path).expect("open body");
    let modes = reader.modes().expect("modes").expect("modes present");
    assert_eq!(modes.n_dofs, 3 * out.mesh.node_count());
    let basis = out.basis.as_ref().expect("basis");
    assert_eq!(modes.n_modes, basis.eigenvalues.len());
    for j in 0..modes.n_modes {
        for i in (0..modes.n_dofs).step_by(97) {
            assert_eq!(modes.at(i, j), basis.vectors[(i, j)]);
        }
    }
    let mesh = reader.mesh().expect("mesh");
    assert_eq!(mesh.nodes, out.mesh.nodes);
    assert!(mesh.node_sets.contains_key("left"));
    assert!(!mesh.surface.is_empty());
    let red = reader.reduced().expect("reduced").expect("reduced present");
    for j in 0..red.m {
        let lam = red.stiffness[j * red.m + j];
        assert!((lam - basis.eigenvalues[j]).abs() < 1e-8 * lam);
    }
}

/// The committed NGSolve JSON is reproducible: where NGSolve is installed (the venv of `make test`),
/// re-run the reference script on the tet4 mesh and compare with the committed values.
#[test]
fn ngsolve_reference_is_reproducible() {
    let python = std::env::var_os("FLEXBODY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"));
    let has_ngsolve = std::process::Command::new(&python)
        .args(["-c", "import ngsolve"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !has_ngsolve {
        assert!(
            std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() != Ok("1"),
            "NGSolve is required (FLEXBODY_REQUIRE_PYTHON=1) but {} cannot import it",
            python.display()
        );
        eprintln!("NGSolve not installed: reference not re-run (committed JSON used)");
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("tet4.json");
    let st = std::process::Command::new(&python)
        .arg(root().join("tests/reference/ngsolve_block.py"))
        .arg(root().join("data/meshes/block_tet4.msh"))
        .args(["--order", "1", "-o"])
        .arg(&out)
        .current_dir(root())
        .output()
        .expect("run ngsolve_block.py");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let fresh: Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("json")).expect("json");
    let committed = reference("ngsolve_block_tet4.json");
    for key in ["free_free_hz", "clamped_hz"] {
        for (a, b) in floats(&fresh[key]).iter().zip(floats(&committed[key])) {
            assert!(
                (a - b).abs() < 1e-9 * b,
                "{key}: re-run {a} vs committed {b}"
            );
        }
    }
}
