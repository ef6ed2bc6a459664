//! End to end, the formulations of the unified EOM against each other on the small block
//! `data/meshes/block_hex8.msh` (99 nodes, 297 DOF), reduced once with every free-free mode
//! (291) and the data of every formulation (`reduce --modes 291 --for ffrf,gcms,acf,ffrf-full`):
//!
//! - reduced FFRF with all modes = `ffrf-full` (same Buckens frame, a linear change of
//!   coordinates): 1e-8 of the motion;
//! - `acf` = `ffrf-full` on a large-rotation, small-strain scene (a block on a spherical joint
//!   swinging past 90° under gravity, a spin and a tip load): 1e-3; the linear FEM run of the same
//!   scene is far off (negative control);
//! - `gcms` with all modes (all 99 scalar fields kept) = `acf`: 1e-6;
//! - energy with ρ∞ = 1 and no damping: drift < 1e-5 of the kinetic + elastic energy for every
//!   formulation on a free tumbling scene (spin about a non-principal axis, centrifugal
//!   stretching).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_reduce::pipeline::FormulationKind;

use crate::hex8_block;
use hex8_block::{relative, run, Run};

/// The body file (made once per run of the tests) of the block (`hex8_block`).
fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            hex8_block::reduce_block(
                291,
                vec![
                    FormulationKind::Ffrf,
                    FormulationKind::Gcms,
                    FormulationKind::Acf,
                    FormulationKind::FfrfFull,
                ],
            )
        })
        .1
}

/// A scene on the block with `formulation`; `extra` goes into `[[body]]`, `rest` after it.
fn scene(formulation: &str, sim: &str, extra: &str, rest: &str) -> String {
    hex8_block::scene(body_file(), formulation, sim, extra, rest)
}

const SWING_SIM: &str = "end_time = 1.0\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
const SWING_BODY: &str = "angular_velocity = [0.0, 1.5, 0.0]";
const SWING_REST: &str = "[[joint]]\nname = \"ball\"\nkind = \"spherical\"\n\
    between = [\"ground\", \"arm:left\"]\n\n[[force]]\nname = \"push\"\nkind = \"point\"\n\
    at = \"arm#53\"\nvalue = [0.0, -200.0, 0.0]\n";

fn swing(formulation: &str) -> Run {
    run(&scene(formulation, SWING_SIM, SWING_BODY, SWING_REST))
}

#[test]
fn reduced_ffrf_with_all_modes_reproduces_ffrf_full() {
    let sim = "end_time = 0.3\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n\
               newton = { tolerance = 1e-12 }";
    let full = run(&scene("ffrf-full", sim, SWING_BODY, SWING_REST));
    let reduced = run(&scene("ffrf", sim, SWING_BODY, SWING_REST));
    let e = relative(&reduced, &full);
    println!(
        "ffrf (291 modes) vs ffrf-full: {e:.2e} of the motion; {:.2} / {:.2} Newton its/step, \
         {:.2} s / {:.2} s",
        reduced.newton_per_step, full.newton_per_step, reduced.wall, full.wall
    );
    assert!(
        e < 1e-8,
        "reduced FFRF with all modes differs from ffrf-full by {e:.3e}"
    );
}

#[test]
fn acf_matches_ffrf_full_past_90_degrees_and_linear_fem_does_not() {
    let full = swing("ffrf-full");
    let acf = swing("acf");
    let linear = swing("linear");
    // the arm swings past 90°: the angle between the initial and the final arm direction
    // (pivot at the left face centre (0, 0.05, 0.05))
    let pivot = [0.0, 0.05, 0.05];
    let dir = |p: &[f64; 3]| {
        let d = [p[0] - pivot[0], p[1] - pivot[1], p[2] - pivot[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let (a, b) = (dir(&full.tip[0]), dir(full.tip.last().unwrap()));
    let angle = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .acos()
        .to_degrees();
    let e_acf = relative(&acf, &full);
    let e_lin = relative(&linear, &full);
    println!(
        "swing past {angle:.0}°: acf vs ffrf-full {e_acf:.2e}, linear FEM vs ffrf-full {e_lin:.2e} \
         (Newton its/step: ffrf-full {:.2}, acf {:.2}, linear {:.2}; wall {:.2} / {:.2} / {:.2} s)",
        full.newton_per_step,
        acf.newton_per_step,
        linear.newton_per_step,
        full.wall,
        acf.wall,
        linear.wall
    );
    assert!(
        angle > 90.0,
        "the scene must rotate past 90°, it reached {angle:.1}°"
    );
    assert!(e_acf < 1e-3, "acf differs from ffrf-full by {e_acf:.3e}");
    assert!(
        e_lin > 0.3,
        "linear FEM should be far off at large rotation: {e_lin:.3e}"
    );
}

#[test]
fn gcms_with_all_modes_reproduces_acf() {
    let meta = flexbody_io::body::BodyReader::open(body_file())
        .unwrap()
        .gcms()
        .unwrap()
        .unwrap();
    assert_eq!(
        meta.n_fields, meta.n_nodes,
        "all scalar fields are kept (the span is every nodal field)"
    );
    let acf = swing("acf");
    let gcms = swing("gcms");
    let e = relative(&gcms, &acf);
    println!(
        "gcms (99 fields) vs acf: {e:.2e} of the motion ({:.2} / {:.2} Newton its/step, {:.2} s / {:.2} s)",
        gcms.newton_per_step, acf.newton_per_step, gcms.wall, acf.wall
    );
    assert!(e < 1e-6, "gcms differs from acf by {e:.3e}");
}

#[test]
fn energy_is_conserved_with_rho_inf_one() {
    let sim = "end_time = 1.0\nstep = 1e-3\nrho_inf = 1.0\nnewton = { tolerance = 1e-12 }";
    let body = "angular_velocity = [0.5, 2.0, 3.0]";
    for f in ["ffrf", "ffrf-full", "acf", "gcms", "linear"] {
        let r = run(&scene(f, sim, body, ""));
        println!(
            "{f}: energy drift {:.2e} ({:.2} Newton its/step, {:.2} s)",
            r.energy_drift, r.newton_per_step, r.wall
        );
        assert!(
            r.energy_drift.is_finite() && r.energy_drift < 1e-5,
            "{f}: energy drift {:.3e}",
            r.energy_drift
        );
    }
}
