//! `stress_threads = 2` gives the recorded values of one thread bit for bit
//! (docs/theory.md §13.24): on the small hex8 block (`data/meshes/block_hex8.msh`, 99 nodes: two panels of 64
//! and 35 nodes, so two groups) reduced to a Craig–Bampton body with stress modes, hinged at
//! `left` and swinging under gravity and a tip load for 100 steps (one full batch of 64 rows
//! and a partial one), `stress`, `von_mises` and `max_von_mises` (with its hot-spot table)
//! of the whole body in both precisions: every recorded value, the hot spots' nodes, peaks and
//! times, on one thread and on two.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

use crate::support::workspace_root;

fn body_file(dir: &Path) -> PathBuf {
    let out = dir.join("block_cb.h5");
    let mut req = ReduceRequest::new(
        workspace_root().join("data/meshes/block_hex8.msh"),
        &out,
        12,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf];
    req.stress_modes = true;
    reduce(&req, &Silent).expect("reduce");
    out
}

/// The outputs of the test at `threads` threads with precision key `precision`.
fn outputs(precision: &str, threads: usize) -> String {
    ["stress", "von_mises", "max_von_mises"]
        .iter()
        .map(|q| {
            let spots = if *q == "max_von_mises" {
                "hot_spots = 6\n"
            } else {
                ""
            };
            format!(
                "[[output]]\nname = \"{q}\"\nat = \"arm\"\nquantity = \"{q}\"\n{precision}\
                 stress_threads = {threads}\n{spots}\n"
            )
        })
        .collect()
}

fn run(dir: &Path, file: &Path, outputs: &str) -> flexbody_runtime::run::RunResult {
    let text = format!(
        "[simulation]\nend_time = 0.1\nstep = 1e-3\ngravity = [0.0, -9.81, 0.0]\nintegrator = \"generalized-alpha\"\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = {file:?}\n\n\
         [[joint]]\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm#53\"\ntable = [[0.0, 0.0, 0.0, 0.0], [0.01, 0.0, -2000.0, 1000.0], [0.02, 0.0, 500.0, 0.0]]\n\n\
         {outputs}",
        file = file.display().to_string()
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn two_stress_threads_record_the_values_of_one_bit_for_bit() {
    let cite = "docs/theory.md §13.24";
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path());
    for precision in ["", "stress_precision = \"single\"\n"] {
        let one = run(dir.path(), &file, &outputs(precision, 1));
        let two = run(dir.path(), &file, &outputs(precision, 2));
        assert_eq!(one.recorder.times(), two.recorder.times());
        assert!(
            one.recorder.times().len() > 64,
            "a full batch and a partial one"
        );
        let mut compared = 0;
        for ((a, va), (b, vb)) in one.recorder.outputs().zip(two.recorder.outputs()) {
            assert_eq!(a.name, b.name);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(va), bits(vb), "{cite}: output {} {precision}", a.name);
            assert!(va.iter().any(|x| *x != 0.0), "output {} moves", a.name);
            compared += va.len();
        }
        assert!(
            compared > 100 * 99 * 7,
            "all three outputs: {compared} values"
        );
        let spots = |r: &flexbody_runtime::run::RunResult| {
            r.summary.hot_spots[0]
                .rows
                .iter()
                .map(|h| (h.node, h.peak.to_bits(), h.time.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(spots(&one).len(), 6);
        assert_eq!(spots(&one), spots(&two), "{cite}: hot spots {precision}");
    }
}
