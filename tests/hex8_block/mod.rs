//! Helpers shared by the end-to-end tests that run scenes on the small steel block
//! `data/meshes/block_hex8.msh` (99 nodes, 297 DOF) with a rigid `left` interface.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

/// Tip node of block_hex8 at (1, 0.05, 0.05) m.
pub const TIP: usize = 53;

/// A temporary folder holding `block.h5`: the steel block reduced free-free with `modes`
/// modes and the data of the formulations `uses` (keep the folder alive while the file is used).
pub fn reduce_block(modes: usize, uses: Vec<FormulationKind>) -> (tempfile::TempDir, PathBuf) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("block.h5");
    let mut req = ReduceRequest::new(
        root.join("data/meshes/block_hex8.msh"),
        &out,
        modes,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::Free;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = uses;
    reduce(&req, &Silent).unwrap();
    (dir, out)
}

/// A scene on the block file `file` with `formulation`: `sim` goes into `[simulation]`,
/// `extra` into `[[body]]`, `rest` after it; one output, the tip position.
pub fn scene(file: &Path, formulation: &str, sim: &str, extra: &str, rest: &str) -> String {
    format!(
        "[simulation]\n{sim}\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"arm\"\n\
         formulation = \"{formulation}\"\nfile = {file:?}\n{extra}\n{rest}\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{TIP}\"\nquantity = \"position\"\n",
        file = file.display().to_string()
    )
}

/// What a run of [`scene`] gives.
pub struct Run {
    /// Tip position per recorded row \[m\].
    pub tip: Vec<[f64; 3]>,
    /// The run's energy drift (docs/theory.md §17.3).
    pub energy_drift: f64,
    /// Newton iterations per step.
    pub newton_per_step: f64,
    /// Wall time of the run \[s\].
    pub wall: f64,
}

/// Runs scene text `text` (written to a temporary file) and returns its tip motion and figures.
pub fn run(text: &str) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let (_, tip) = r.recorder.outputs().next().unwrap();
    Run {
        tip: tip.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        energy_drift: r.summary.energy_drift,
        newton_per_step: r.summary.newton_iterations as f64 / r.summary.steps as f64,
        wall: r.summary.wall_time_s,
    }
}

/// Max |a(t) − b(t)| over time relative to b's range of motion max |b(t) − b(0)|.
pub fn relative(a: &Run, b: &Run) -> f64 {
    assert_eq!(a.tip.len(), b.tip.len());
    let (mut d, mut range) = (0.0f64, 0.0f64);
    for (x, y) in a.tip.iter().zip(&b.tip) {
        for c in 0..3 {
            d = d.max((x[c] - y[c]).abs());
            range = range.max((y[c] - b.tip[0][c]).abs());
        }
    }
    d / range
}
