//! GCMS at ρ∞ = 1 on a soft hinged beam (docs/theory.md §18.11): the 50 × 2 × 2 hex8 beam of
//! data/meshes/beam_hex8.msh (1 × 0.02 × 0.02 m, E = 1e8 Pa, ρ = 1000 kg/m³) as a GCMS body
//! built from a Craig–Bampton basis (RBE2 `left`, `right`, 9 fixed-interface modes: 41 fields),
//! hinged at `left` about z and released from horizontal under gravity, Newton tolerance 1e-13.
//!
//! Before the refresh rule of integrator/refresh.rs the kept iteration matrix contracted
//! steadily by 0.2 … 0.4 per iteration (below the refresh threshold 0.5 of dense matrices above
//! 100 unknowns), ran out of its 12 iterations and the step was halved: 67 rejected steps in
//! 2 s (7.60 Newton iterations per step), although a fresh matrix converged in three. Now: no
//! rejected step, the same motion as Newton with a matrix refreshed at every step, and the
//! energy kept.

use std::path::{Path, PathBuf};

use flexbody_io::scene::parse_scene;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::run::RunResult;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The soft beam with GCMS fields from 9 Craig–Bampton modes.
fn beam(dir: &Path) -> PathBuf {
    let path = dir.join("beam_gcms.h5");
    let soft = Material {
        youngs_modulus: 1e8,
        poisson_ratio: 0.3,
        density: 1000.0,
    };
    let mut req = ReduceRequest::new(
        root().join("data/meshes/beam_hex8.msh"),
        &path,
        9,
        Materials::uniform(soft),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe2),
        ("right".to_string(), InterfaceKind::Rbe2),
    ];
    req.uses = vec![FormulationKind::Gcms];
    reduce(&req, &Silent).expect("reduce the hex8 beam");
    path
}

/// The hinged GCMS beam for 1 s at ρ∞ = 1; `modified`: modified Newton (the default) or a
/// matrix refreshed at every step.
fn run(file: &Path, modified: bool) -> RunResult {
    let text = format!(
        r#"
[simulation]
end_time = 1.0
step = 1e-3
integrator = "generalized-alpha"
rho_inf = 1.0
gravity = [0.0, -9.81, 0.0]
newton = {{ tolerance = 1e-13, modified = {modified} }}

[[body]]
name = "beam"
formulation = "gcms"
file = {file:?}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "beam:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "beam:right"
quantity = "position"
"#
    );
    let scene = parse_scene(&text, &file.with_extension("toml")).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    flexbody_runtime::run::run(&built, "gcms-rho1", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn tip(r: &RunResult) -> Vec<f64> {
    let (_, rows) = r
        .recorder
        .outputs()
        .find(|(s, _)| s.name == "tip")
        .expect("tip output");
    rows.to_vec()
}

#[test]
fn soft_gcms_beam_at_rho_one_rejects_no_step_and_keeps_its_energy() {
    let dir = tempfile::tempdir().unwrap();
    let file = beam(dir.path());
    let kept = run(&file, true);
    let fresh = run(&file, false);
    let (k, f) = (kept.stats, fresh.stats);
    println!(
        "kept matrix: {} iterations, {} factorisations, {} rejected; refreshed every step: {} \
         iterations, {} rejected; energy drift {:.3e} / {:.3e}",
        k.newton_iterations,
        k.factorizations,
        k.rejected_steps,
        f.newton_iterations,
        f.rejected_steps,
        kept.summary.energy_drift,
        fresh.summary.energy_drift
    );
    assert_eq!(k.rejected_steps, 0, "kept matrix: {k:?}");
    assert_eq!(f.rejected_steps, 0, "fresh matrix: {f:?}");
    // the trapezoidal rule's O(h²) energy error through the unresolved fields (measured
    // 1.10e-5, the same with a fresh matrix at every step)
    assert!(
        kept.summary.energy_drift < 2e-5,
        "{}",
        kept.summary.energy_drift
    );
    assert!(
        (kept.summary.energy_drift - fresh.summary.energy_drift).abs() < 1e-7,
        "{} vs {}",
        kept.summary.energy_drift,
        fresh.summary.energy_drift
    );
    // the same motion as Newton with a fresh matrix, to its tolerance: the tip falls by ≈ 1 m
    let (a, b) = (tip(&kept), tip(&fresh));
    assert_eq!(a.len(), b.len());
    let range = b
        .chunks(3)
        .map(|p| p[1])
        .fold(f64::INFINITY, f64::min)
        .abs();
    assert!(range > 0.5, "the tip fell by {range} m");
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    println!("tip: kept against fresh matrix {diff:.3e} m of {range:.3} m");
    assert!(diff < 1e-8 * range, "{diff:e}");
}
