//! A `[study]` whose only compared outputs are stress outputs (no `position` output): the
//! hinged hex8 block (`data/meshes/block_hex8.msh`, 99 nodes) with stress modes, loaded at its
//! tip, a whole-body `von_mises` and a `max_von_mises` output; reference ffrf with 12 modes,
//! variants with 4 and 8. The study's `error` (and `stress_error`, and each `error_<output>`)
//! equals the error computed here from separate runs of the same scenes, max over t of
//! |σ_variant(t) − σ_ref(t)| / max over t of |σ_ref(t)| (row norms; the `value` column of
//! `max_von_mises`), docs/scene-format.md "What is compared". A scene with neither positions
//! nor stresses is refused naming both.

use crate::support;

use std::path::Path;

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::study::{run_study_with, StudyError, StudyOptions};
use support::workspace_root;

/// The hex8 block, Craig–Bampton on `left`, 12 modes, with stress modes, into `dir/block.h5`.
fn body_file(dir: &Path) {
    let mut req = ReduceRequest::new(
        workspace_root().join("data/meshes/block_hex8.msh"),
        dir.join("block.h5"),
        12,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf];
    req.stress_modes = true;
    reduce(&req, &Silent).expect("reduce the hex8 block");
}

/// The swing with `modes` modes, outputs `outputs`, and the `[study]` table `study` (if any).
fn scene_text(modes: usize, outputs: &str, study: &str) -> String {
    format!(
        "[simulation]\nend_time = 0.02\nstep = 1e-3\ngravity = [0.0, -9.81, 0.0]\n\
         integrator = \"generalized-alpha\"\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = \"block.h5\"\nmodes = {modes}\n\n\
         [[joint]]\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm#53\"\n\
         table = [[0.0, 0.0, 0.0, 0.0], [0.01, 0.0, -2000.0, 1000.0], [0.02, 0.0, 500.0, 0.0]]\n\n\
         {outputs}\n{study}"
    )
}

const OUTPUTS: &str = "[[output]]\nname = \"vm\"\nat = \"arm\"\nquantity = \"von_mises\"\n\n\
     [[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\n\n\
     [[output]]\nname = \"modal\"\nat = \"arm\"\nquantity = \"modal_coordinates\"\n";

const STUDY: &str =
    "[study]\nmax_repeats = 1\nreference = { formulation = \"ffrf\", modes = 12 }\n\
     variants = [{ modes = [4, 8] }]\n";

/// The rows of output `name` of a plain run of `text` (scene file `dir/<file>`).
fn run_rows(dir: &Path, file: &str, text: &str, name: &str) -> Vec<Vec<f64>> {
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r = flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap();
    let (spec, values) = r.recorder.outputs().find(|(s, _)| s.name == name).unwrap();
    values
        .chunks(spec.columns.len())
        .map(|c| c.to_vec())
        .collect()
}

/// max_t |a(t) − b(t)| / max_t |a(t)| over the first `width` columns of each row.
fn relative_error(a: &[Vec<f64>], b: &[Vec<f64>], width: usize) -> f64 {
    assert_eq!(a.len(), b.len());
    let norm = |x: &mut dyn Iterator<Item = f64>| x.map(|v| v * v).sum::<f64>().sqrt();
    let (mut dev, mut peak) = (0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        dev = dev.max(norm(
            &mut x[..width].iter().zip(&y[..width]).map(|(p, q)| p - q),
        ));
        peak = peak.max(norm(&mut x[..width].iter().copied()));
    }
    dev / peak
}

#[test]
fn a_study_of_stress_outputs_alone_measures_their_error_against_the_peak() {
    let dir = tempfile::tempdir().unwrap();
    body_file(dir.path());
    let path = dir.path().join("system.toml");
    std::fs::write(&path, scene_text(12, OUTPUTS, STUDY)).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.compared, ["vm", "peak"]);
    assert!(report.still.is_empty(), "{:?}", report.still);
    let left: Vec<&str> = report.left_out.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(left, ["modal"]);
    let reference = |name| run_rows(dir.path(), "ref.toml", &scene_text(12, OUTPUTS, ""), name);
    let (vm_ref, peak_ref) = (reference("vm"), reference("peak"));
    let reference_row = report.reference.outcome.as_ref().unwrap();
    assert_eq!(reference_row.error, 0.0);
    assert_eq!(reference_row.stress_error, Some(0.0));
    assert_eq!(report.variants.len(), 2);
    for (row, modes) in report.variants.iter().zip([4, 8]) {
        let got = row.outcome.as_ref().unwrap_or_else(|e| panic!("{e}"));
        let text = scene_text(modes, OUTPUTS, "");
        let vm = run_rows(dir.path(), "variant.toml", &text, "vm");
        let peak = run_rows(dir.path(), "variant.toml", &text, "peak");
        let want_vm = relative_error(&vm_ref, &vm, vm_ref[0].len());
        let want_peak = relative_error(&peak_ref, &peak, 1);
        let want = want_vm.max(want_peak);
        println!(
            "{modes} modes: error {:.6e} (vm {want_vm:.6e}, peak {want_peak:.6e})",
            got.error
        );
        // a truncated basis has a stress error worth measuring
        assert!(want > 1e-4 && want < 1.0, "{want}");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        assert!(close(got.error, want), "{} vs {want}", got.error);
        assert!(close(got.stress_error.unwrap(), want), "{got:?}");
        assert!(close(got.output_errors[0], want_vm), "{got:?}");
        assert!(close(got.output_errors[1], want_peak), "{got:?}");
    }
    // the CSV has the error columns of the stress outputs
    let csv = flexbody_runtime::study::csv::study_csv(&report);
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",status,error_vm,error_peak"), "{header}");
}

#[test]
fn a_study_with_neither_positions_nor_stresses_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    body_file(dir.path());
    let path = dir.path().join("system.toml");
    let outputs = "[[output]]\nname = \"modal\"\nat = \"arm\"\nquantity = \"modal_coordinates\"\n";
    std::fs::write(&path, scene_text(12, outputs, STUDY)).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let e = run_study_with(&scene, &StudyOptions::default(), &mut |_| {}).unwrap_err();
    assert!(matches!(e, StudyError::NothingToCompare { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`position` outputs") && msg.contains("max_von_mises"),
        "{msg}"
    );
}
