//! The geometrically nonlinear formulation (`nonlinear`, docs/theory.md §10.2) in time, end to
//! end through scene files, on `data/meshes/block_hex8.msh` (99 nodes, steel), made once
//! `--for nonlinear,acf` with the interface `left`:
//!
//! - energy with ρ∞ = 1 and no damping: on a free tumbling block (spin about a non-principal
//!   axis: centrifugal stretching) the drift stays below 1e-5 (measured 3.3e-6); on a block
//!   swinging on a spherical joint under gravity it is 5.1e-4 for `nonlinear` and for `acf`
//!   alike (the same to 1e-2 of itself: the joint's share at ρ∞ = 1, not the body's);
//! - on a large-rotation, small-strain swing (past 121°), `nonlinear` and `acf` are the same
//!   motion to O(strain) (both are objective; they differ by the SVK terms quadratic in the
//!   strain; measured 3.3e-8 of the motion), while `linear` is far off (5.6);
//! - `nonlinear` is accepted as the `[study]` reference: a study of `acf` and `linear` against it
//!   runs (acf 2.3e-8, linear 0.21 on a 0.2 s swing).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::study::{run_study_with, StudyOptions};

use crate::hex8_block;
use hex8_block::{relative, run, TIP};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The body file (made once per run of the tests) of the block (`hex8_block`).
fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            hex8_block::reduce_block(
                1,
                vec![
                    FormulationKind::Acf,
                    FormulationKind::Linear,
                    FormulationKind::Nonlinear,
                ],
            )
        })
        .1
}

/// A scene on the block with `formulation`; `extra` goes into `[[body]]`, `rest` after it.
fn scene(formulation: &str, sim: &str, extra: &str, rest: &str) -> String {
    hex8_block::scene(body_file(), formulation, sim, extra, rest)
}

const SWING_BODY: &str = "angular_velocity = [0.0, 1.5, 0.0]";
const SWING_REST: &str = "[[joint]]\nname = \"ball\"\nkind = \"spherical\"\n\
    between = [\"ground\", \"arm:left\"]\n";

#[test]
fn energy_is_conserved_with_rho_inf_one() {
    let free = "end_time = 0.5\nstep = 1e-3\nrho_inf = 1.0\nnewton = { tolerance = 1e-12 }";
    let swing = "end_time = 0.5\nstep = 1e-3\nrho_inf = 1.0\ngravity = [0.0, -9.81, 0.0]\n\
                 newton = { tolerance = 1e-12 }";
    let mut drifts = Vec::new();
    for (what, text) in [
        (
            "free tumbling",
            scene("nonlinear", free, "angular_velocity = [0.5, 2.0, 3.0]", ""),
        ),
        (
            "spherical swing",
            scene("nonlinear", swing, SWING_BODY, SWING_REST),
        ),
        (
            "spherical swing (acf)",
            scene("acf", swing, SWING_BODY, SWING_REST),
        ),
    ] {
        let r = run(&text);
        println!(
            "nonlinear, {what}: energy drift {:.2e} ({:.2} Newton its/step, {:.2} s)",
            r.energy_drift, r.newton_per_step, r.wall
        );
        drifts.push((what, r.energy_drift));
    }
    // the free body keeps its energy; on the hinged swing the drift (5.1e-4 measured) is the
    // same for acf and nonlinear to 1e-3 of itself: it comes from the joint at ρ∞ = 1
    // (velocity-level rows and projection, docs/runtime.md), not from the body
    let (free, swing, swing_acf) = (drifts[0].1, drifts[1].1, drifts[2].1);
    assert!(free.is_finite() && free < 1e-5, "free tumbling: {free:.3e}");
    assert!(
        (swing - swing_acf).abs() <= 1e-2 * swing_acf,
        "hinged swing: nonlinear {swing:.3e} against acf {swing_acf:.3e}"
    );
}

#[test]
fn nonlinear_matches_acf_at_large_rotation_and_small_strain() {
    let sim = "end_time = 1.0\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let rest = format!(
        "{SWING_REST}\n[[force]]\nname = \"push\"\nkind = \"point\"\nat = \"arm#{TIP}\"\n\
         value = [0.0, -200.0, 0.0]\n"
    );
    let nl = run(&scene("nonlinear", sim, SWING_BODY, &rest));
    let acf = run(&scene("acf", sim, SWING_BODY, &rest));
    let linear = run(&scene("linear", sim, SWING_BODY, &rest));
    let pivot = [0.0, 0.05, 0.05];
    let dir = |p: &[f64; 3]| {
        let d = [p[0] - pivot[0], p[1] - pivot[1], p[2] - pivot[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let (a, b) = (dir(&nl.tip[0]), dir(nl.tip.last().unwrap()));
    let angle = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .acos()
        .to_degrees();
    let e_acf = relative(&acf, &nl);
    let e_lin = relative(&linear, &nl);
    println!(
        "swing past {angle:.0}°: acf vs nonlinear {e_acf:.2e}, linear vs nonlinear {e_lin:.2e} \
         (Newton its/step: nonlinear {:.2}, acf {:.2}; wall {:.2} / {:.2} s)",
        nl.newton_per_step, acf.newton_per_step, nl.wall, acf.wall
    );
    assert!(angle > 90.0, "the swing reached only {angle:.1}°");
    assert!(e_acf < 1e-3, "acf vs nonlinear: {e_acf:.3e}");
    assert!(e_lin > 0.3, "linear should be far off: {e_lin:.3e}");
}

#[test]
fn nonlinear_is_accepted_as_the_study_reference() {
    let dir = tempfile::tempdir().unwrap();
    let sim = "end_time = 0.2\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let text = format!(
        "{}\n[study]\nreference = {{ formulation = \"nonlinear\" }}\n\
         variants = [{{ formulation = \"acf\" }}, {{ formulation = \"linear\" }}]\n",
        scene("acf", sim, SWING_BODY, SWING_REST)
    );
    let path = dir.path().join("study.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", flexbody_runtime::study::csv::study_csv(&report));
    let fig = |i: usize| {
        report.variants[i]
            .outcome
            .clone()
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let (acf, linear) = (fig(0), fig(1));
    println!(
        "against the nonlinear reference: acf {:.3e}, linear {:.3e}",
        acf.error, linear.error
    );
    assert!(acf.error > 0.0 && acf.error < 1e-3, "acf: {}", acf.error);
    assert!(linear.error > 10.0 * acf.error, "linear: {}", linear.error);
}

#[test]
fn a_body_file_without_tables_and_the_damping_key_are_refused_with_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let acf_only = dir.path().join("acf.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &acf_only,
        1,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![FormulationKind::Acf];
    reduce(&req, &Silent).unwrap();
    let build = |text: String| {
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, text).unwrap();
        let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
        match flexbody_runtime::scene::build(&scene) {
            Ok(_) => panic!("the scene should be refused"),
            Err(e) => e.to_string(),
        }
    };
    let sim = "[simulation]\nend_time = 0.01\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n";
    let e = build(format!(
        "{sim}\n[[body]]\nname = \"arm\"\nformulation = \"nonlinear\"\nfile = {:?}\n",
        acf_only.display().to_string()
    ));
    println!("{e}");
    assert!(
        e.contains("has no /nonlinear element tables") && e.contains("--for nonlinear"),
        "{e}"
    );
    let e = build(format!(
        "{sim}\n[[body]]\nname = \"arm\"\nformulation = \"nonlinear\"\nfile = {:?}\n\
         damping = {{ rayleigh = [0.0, 1e-4] }}\n",
        body_file().display().to_string()
    ));
    println!("{e}");
    assert!(
        e.contains("'arm'") && e.contains("takes no `damping`") && e.contains("remove the key"),
        "{e}"
    );
}
