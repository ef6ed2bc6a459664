//! End to end, Newton's extrapolated predictor on a point-loaded full-order `acf` body: the
//! bundled tet10 block (`data/meshes/block_tet10.msh`, 19770 DOF) on a spherical joint at its
//! `left` face, gravity and 200 N suddenly applied to one node of the tip face. The node's
//! stiffest local modes ring (generalized-α's accelerations of them change sign every step), so
//! Newton started at constant acceleration begins centimetres off there; the positions
//! extrapolated from the last two steps start next to the solution.
//!
//! Checked: both predictors give the same motion (to 1e-3 of the tip's travel: the
//! constant-acceleration run halves some steps, so the two runs differ by that much
//! discretisation — measured 1.8e-4), and the extrapolated one needs clearly fewer Newton
//! iterations, without rejected steps.

use crate::common;

use common::{block_body, point_load_scene, travel_and_difference, TIP};
use flexbody_reduce::pipeline::FormulationKind;

struct Outcome {
    tip: Vec<f64>,
    newton_iterations: u64,
    steps: u64,
    rejected: u64,
    extrapolated_starts: u64,
}

fn run(dir: &std::path::Path, body: &std::path::Path, extrapolated: bool) -> Outcome {
    let text = point_load_scene(body, "acf", 0.02, "");
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    built.settings.extrapolated_predictor = extrapolated;
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let (_, tip) = r.recorder.outputs().next().unwrap();
    Outcome {
        tip: tip.to_vec(),
        newton_iterations: r.stats.newton_iterations,
        steps: r.stats.steps,
        rejected: r.stats.rejected_steps,
        extrapolated_starts: r.stats.linear_predictors,
    }
}

#[test]
fn extrapolated_predictor_cuts_acf_newton_iterations_under_a_point_load() {
    let dir = tempfile::tempdir().unwrap();
    let body = block_body(dir.path(), vec![FormulationKind::Acf]);

    let old = run(dir.path(), &body, false);
    let new = run(dir.path(), &body, true);
    let per_step = |o: &Outcome| o.newton_iterations as f64 / o.steps as f64;
    let (travel, diff) = travel_and_difference(&old.tip, &new.tip);
    println!(
        "acf, 200 N on node {TIP}: constant-acceleration start {:.2} Newton its/step ({} rejected), \
         extrapolated {:.2} ({} rejected, chosen in {} of {} attempts); tip difference {:.2e} of its \
         travel {travel:.3e} m",
        per_step(&old),
        old.rejected,
        per_step(&new),
        new.rejected,
        new.extrapolated_starts,
        new.steps + new.rejected,
        diff / travel
    );
    assert!(travel > 1e-4, "the tip hardly moved: {travel} m");
    assert!(
        diff <= 1e-3 * travel,
        "the predictors give different motions: {diff} m"
    );
    assert_eq!(old.extrapolated_starts, 0);
    assert!(
        new.extrapolated_starts > 0,
        "the extrapolated start was never chosen"
    );
    assert_eq!(
        new.rejected, 0,
        "steps were rejected with the extrapolated start"
    );
    assert!(
        per_step(&new) < 0.8 * per_step(&old),
        "no clear gain: {:.2} against {:.2} Newton iterations per step",
        per_step(&new),
        per_step(&old)
    );
}
