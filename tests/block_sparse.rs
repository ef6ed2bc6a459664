//! The block-sparse system solve (crates/runtime/src/integrator/linear/block_sparse.rs: sparse
//! LU of the whole saddle-point matrix over the body graph) and the body-block solve
//! (linear/body_blocks.rs: body blocks eliminated first, then the joint rows' Schur complement)
//! give the dense LU's motion: every output of the same scene run with `SystemSolve::Dense`
//! and `SystemSolve::BlockSparse` or `SystemSolve::BodyBlocks` agrees to 1e-10 of its range, on a chain of 4 flexible links (src/chain.rs) and on a closed loop
//! (a four-bar: rigid crank and rocker, the flexible hex8 link as coupler). The two paths
//! factorise the same matrix (assembled once densely, once as triplets), so the Newton
//! iterates differ by round-off only; the iteration counts must be equal too.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody::chain::ChainScene;
use flexbody_io::scene::parse_scene;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::integrator::SystemSolve;
use flexbody_runtime::run::RunResult;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Young's modulus of the test links \[Pa\]: a hundredth of steel's, so that the elastic
/// deflections (≈ 1e-4 m) stand well above the round-off of the 1 m coordinates.
const SOFT_E: f64 = 2.1e9;

/// The link: the hex8 block as a Craig–Bampton body on `left` and `right` (RBE2), 16
/// fixed-interface modes, steel of Young's modulus [`SOFT_E`] (made once per test binary).
fn link_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let out = dir.path().join("link.h5");
            let mut req = ReduceRequest::new(
                root().join("data/meshes/block_hex8.msh"),
                &out,
                16,
                Materials::uniform(Material {
                    youngs_modulus: SOFT_E,
                    ..Material::preset("steel").expect("steel preset")
                }),
            );
            req.basis = BasisChoice::CraigBampton;
            req.interfaces = vec![
                ("left".to_string(), InterfaceKind::Rbe2),
                ("right".to_string(), InterfaceKind::Rbe2),
            ];
            reduce(&req, &Silent).expect("reduce the hex8 link");
            (dir, out)
        })
        .1
}

/// Runs `text` with the system solve `solve`.
fn run(text: &str, solve: SystemSolve) -> RunResult {
    let scene = parse_scene(text, &root().join("tests/block_sparse.toml")).expect("scene");
    let mut built = flexbody_runtime::scene::build(&scene).expect("build");
    built.settings.system_solve = solve;
    flexbody_runtime::run::run(&built, "block_sparse", &mut |_| {}).expect("run")
}

/// Per output (name, quantity): max over times of |a − b| / (range of b's output).
fn differences(a: &RunResult, b: &RunResult) -> Vec<(String, String, f64)> {
    assert_eq!(a.recorder.times(), b.recorder.times());
    let rows = a.recorder.times().len();
    a.recorder
        .outputs()
        .zip(b.recorder.outputs())
        .map(|((sa, va), (sb, vb))| {
            assert_eq!(sa.name, sb.name);
            assert_eq!(va.len(), vb.len());
            let width = va.len() / rows;
            let mut range = 0.0f64;
            for c in 0..width {
                let col = vb.iter().skip(c).step_by(width);
                let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                    (l.min(x), h.max(x))
                });
                range = range.max(hi - lo);
            }
            assert!(range > 0.0, "output {} does not move", sa.name);
            let d = va
                .iter()
                .zip(vb)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            eprintln!(
                "  {}: range {range:.3e}, max difference {d:.3e} ({:.2e} of the range)",
                sa.name,
                d / range
            );
            (sa.name.clone(), sa.quantity.clone(), d / range)
        })
        .collect()
}

/// Allowed difference of an output, relative to its range: 1e-10 for motion outputs; 1e-9 for
/// reactions, which come from the multipliers of the index-3 rows g̃ / (β'h²): a round-off
/// of ε ≈ 1e-16 m in a 1 m coordinate is a residual of ε / (β'h²) ≈ 4e-10 there, so the
/// multipliers of any two factorisations of the same matrix differ at ≈ 1e-10 of their range
/// after a few hundred steps (measured here: 1.5e-10 on the chain, 9e-11 on the four-bar).
fn allowed(quantity: &str) -> f64 {
    if quantity.starts_with("reaction") {
        1e-9
    } else {
        1e-10
    }
}

/// The dense run and one run with each of `solves`: every output agrees to [`allowed`] of its
/// range and Newton took the same path.
fn check(text: &str, what: &str, solves: &[SystemSolve]) {
    let dense = run(text, SystemSolve::Dense);
    for &solve in solves {
        let other = run(text, solve);
        let diffs = differences(&other, &dense);
        eprintln!(
            "{what}: Newton iterations {solve:?} / dense {} / {}",
            other.stats.newton_iterations, dense.stats.newton_iterations
        );
        assert!(diffs.len() >= 3);
        for (name, quantity, d) in &diffs {
            assert!(
                *d <= allowed(quantity),
                "{what}: output {name} ({quantity}) of the {solve:?} run differs from the dense \
                 run by {d:e} of its range"
            );
        }
        assert_eq!(other.stats.steps, dense.stats.steps, "{what}: steps");
        assert_eq!(
            other.stats.newton_iterations, dense.stats.newton_iterations,
            "{what}: Newton iterations"
        );
    }
}

/// The two factorisations of systems of dense bodies besides the dense LU.
const BOTH: [SystemSolve; 2] = [SystemSolve::BlockSparse, SystemSolve::BodyBlocks];

#[test]
fn chain_of_four_equals_dense() {
    let text = ChainScene {
        links: 4,
        body_file: link_file().display().to_string(),
        modes: 16,
        step: 1e-3,
        steps: 300,
        tolerance: 1e-12,
    }
    .text();
    check(&text, "chain of 4", &BOTH);
}

/// 13 links: 65 joint rows, above `SIGMA_DENSE_MAX`, so the body-block solve factorises its
/// joint-row Schur complement as a band matrix (kl = ku = 9, within `SIGMA_BAND_MAX`).
#[test]
fn chain_of_thirteen_body_blocks_equal_dense() {
    let text = ChainScene {
        links: 13,
        body_file: link_file().display().to_string(),
        modes: 16,
        step: 1e-3,
        steps: 150,
        tolerance: 1e-12,
    }
    .text();
    check(&text, "chain of 13", &[SystemSolve::BodyBlocks]);
}

/// A four-bar in the x-y plane (all joint axes global z): ground pivots A = (0.15, −0.25, 0.05) m
/// and D = (0.8, −0.35, 0.05) m, a rigid crank A → B, the flexible link as coupler from B = its
/// `left` face centre (0, 0.05, 0.05) to C = its `right` face centre (1, 0.05, 0.05), a rigid
/// rocker D → C; crank and rocker lean, so gravity moves the loop from rest.
fn four_bar(body: &Path) -> String {
    format!(
        r#"
[simulation]
end_time = 0.3
step = 1e-3
integrator = "generalized-alpha"
rho_inf = 0.8
gravity = [0.0, -9.81, 0.0]
newton = {{ tolerance = 1e-12 }}

[[body]]
name = "crank"
formulation = "rigid"
mass = 2.0
com = [-0.075, 0.15, 0.0]
inertia = [[1.5e-2, 0.0, 0.0], [0.0, 4e-3, 0.0], [0.0, 0.0, 1.9e-2]]
position = [0.15, -0.25, 0.05]
markers = {{ pivot = [0.0, 0.0, 0.0], pin = [-0.15, 0.3, 0.0] }}

[[body]]
name = "coupler"
formulation = "ffrf"
file = "{body}"
modes = 16

[[body]]
name = "rocker"
formulation = "rigid"
mass = 3.0
com = [0.1, 0.2, 0.0]
inertia = [[4e-2, 0.0, 0.0], [0.0, 1e-2, 0.0], [0.0, 0.0, 5e-2]]
position = [0.8, -0.35, 0.05]
markers = {{ pivot = [0.0, 0.0, 0.0], pin = [0.2, 0.4, 0.0] }}

[[joint]]
name = "A"
kind = "revolute"
between = ["ground", "crank:pivot"]
axis = [0.0, 0.0, 1.0]

[[joint]]
name = "B"
kind = "revolute"
between = ["crank:pin", "coupler:left"]
axis = [0.0, 0.0, 1.0]

[[joint]]
name = "C"
kind = "revolute"
between = ["coupler:right", "rocker:pin"]
axis = [0.0, 0.0, 1.0]

[[joint]]
name = "D"
kind = "revolute"
between = ["ground", "rocker:pivot"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "coupler_mid"
at = "coupler#53"
quantity = "position"

[[output]]
name = "coupler_deflection"
at = "coupler#53"
quantity = "displacement_local"

[[output]]
name = "A"
at = "A"
quantity = "reaction_force"
"#,
        body = body.display()
    )
}

#[test]
fn four_bar_loop_equals_dense() {
    check(&four_bar(link_file()), "four-bar", &BOTH);
}

/// data/scenes/chain.toml is the generator's text for 16 links, 200 steps (its body file is
/// made by the `reduce` command of its header; the tests above run the generator's text).
#[test]
fn bundled_chain_scene_is_the_generated_one() {
    let path = root().join("data/scenes/chain.toml");
    let bundled = std::fs::read_to_string(&path).expect("data/scenes/chain.toml");
    let generated = ChainScene {
        links: 16,
        body_file: "../../out/chain_link.h5".to_string(),
        modes: 16,
        step: 1e-3,
        steps: 200,
        tolerance: 1e-10,
    }
    .text();
    assert_eq!(
        bundled, generated,
        "regenerate data/scenes/chain.toml from src/chain.rs"
    );
}
