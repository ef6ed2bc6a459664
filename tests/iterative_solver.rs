//! End to end, the iterative linear solver (`[simulation.newton] linear_solver = "iterative"`:
//! AMG-preconditioned CG for the sparse block) against the direct one, on the bundled tet10
//! block (`data/meshes/block_tet10.msh`, 19770 DOF) swinging on a spherical joint at its `left`
//! face under gravity and 200 N on one tip node, for `acf` and `ffrf-full`.
//!
//! Checked per formulation: the scene's keys reach the integrator (CG iterations are counted,
//! none unconverged), the tip follows the direct run to 1e-6 of its travel (both stop at Newton's
//! tolerance 1e-10 of the body size, ≈ 3e-11 m; measured 3e-8 of the travel), and Newton needs no
//! more iterations than with the direct solve plus one per step.

use crate::common;

use std::path::Path;

use common::{block_body, point_load_scene, travel_and_difference};
use flexbody_reduce::pipeline::FormulationKind;

struct Outcome {
    tip: Vec<f64>,
    newton_iterations: u64,
    steps: u64,
    cg_iterations: u64,
    cg_unconverged: u64,
}

fn run(dir: &Path, body: &Path, formulation: &str, solver: &str) -> Outcome {
    let text = point_load_scene(body, formulation, 0.01, solver);
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let (_, tip) = r.recorder.outputs().next().unwrap();
    Outcome {
        tip: tip.to_vec(),
        newton_iterations: r.stats.newton_iterations,
        steps: r.stats.steps,
        cg_iterations: r.stats.linear_iterations,
        cg_unconverged: r.stats.linear_unconverged,
    }
}

#[test]
fn iterative_solver_reproduces_the_direct_runs_of_acf_and_ffrf_full() {
    let dir = tempfile::tempdir().unwrap();
    let body = block_body(
        dir.path(),
        vec![FormulationKind::Acf, FormulationKind::FfrfFull],
    );

    for formulation in ["acf", "ffrf-full"] {
        let direct = run(dir.path(), &body, formulation, "");
        let iterative = run(
            dir.path(),
            &body,
            formulation,
            "linear_solver = \"iterative\"\nlinear_tolerance = 1e-6",
        );
        let (travel, diff) = travel_and_difference(&direct.tip, &iterative.tip);
        let per_step = |o: &Outcome| o.newton_iterations as f64 / o.steps as f64;
        println!(
            "{formulation}: direct {:.2} Newton its/step; iterative {:.2} its/step, {:.1} CG its \
             per Newton it; tip difference {:.2e} of its travel {travel:.3e} m",
            per_step(&direct),
            per_step(&iterative),
            iterative.cg_iterations as f64 / iterative.newton_iterations as f64,
            diff / travel
        );
        assert_eq!(
            direct.cg_iterations, 0,
            "{formulation}: the direct run used CG"
        );
        assert!(
            iterative.cg_iterations > 0,
            "{formulation}: the iterative solver was not used"
        );
        assert_eq!(iterative.cg_unconverged, 0, "{formulation}");
        assert!(
            travel > 1e-4,
            "{formulation}: the tip hardly moved: {travel} m"
        );
        assert!(
            diff <= 1e-6 * travel,
            "{formulation}: the solvers give different motions: {diff} m of {travel} m"
        );
        assert!(
            per_step(&iterative) <= per_step(&direct) + 1.0,
            "{formulation}: Newton {:.2} its/step with the iterative solver, {:.2} direct",
            per_step(&iterative),
            per_step(&direct)
        );
    }
}
