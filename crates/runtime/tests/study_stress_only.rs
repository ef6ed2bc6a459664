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
        msg.contains("`position`")
            && msg.contains("`displacement` outputs")
            && msg.contains("max_von_mises"),
        "{msg}"
    );
}

/// The tip's position and the two stress outputs: a scene with positions, where the stress
/// outputs enter `stress_error` only.
const MIXED: &str = "[[output]]\nname = \"tip\"\nat = \"arm#53\"\nquantity = \"position\"\n\n\
     [[output]]\nname = \"vm\"\nat = \"arm\"\nquantity = \"von_mises\"\n\n\
     [[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\n";

/// The rows of every output of a results file, by name.
fn kept_rows(path: &Path, name: &str) -> Vec<Vec<f64>> {
    let f = flexbody_io::results::read_results(path).unwrap_or_else(|e| panic!("{e}"));
    let d = f.outputs.iter().find(|d| d.spec.name == name).unwrap();
    (0..f.times.len()).map(|i| d.row(i).to_vec()).collect()
}

/// A study with a position output and stress outputs, the scene's body without `modes` (all of
/// its file): every stress output has its `error_<output>` column, equal to its error from
/// separate runs; `modes` of a run using all of its file is the file's basis column count (the
/// count a run with that `modes` makes the same motion with); the reference's results are kept
/// as `reference.h5`, equal to a plain run of it, and the variants' only when asked.
#[test]
fn stress_columns_file_modes_and_kept_reference_results() {
    let dir = tempfile::tempdir().unwrap();
    body_file(dir.path());
    let all = flexbody_io::body::BodyReader::open(&dir.path().join("block.h5"))
        .unwrap()
        .mode_count()
        .unwrap()
        .unwrap();
    let all_modes = |text: String| text.replace("modes = 12\n", "");
    let study = "[study]\nmax_repeats = 1\nreference = { formulation = \"ffrf\", modes = 8 }\n\
                 variants = [{ modes = 4 }, { file = \"block.h5\" }]\n";
    let path = dir.path().join("system.toml");
    std::fs::write(&path, all_modes(scene_text(12, MIXED, study))).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let out = dir.path().join("out");
    let options = StudyOptions {
        max_repeats: 1,
        results_dir: Some(out.clone()),
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &options, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.compared, ["tip"]);
    assert_eq!(report.stress_columns, ["vm", "peak"]);
    let csv = flexbody_runtime::study::csv::study_csv(&report);
    println!("{csv}");
    let header = csv.lines().next().unwrap();
    assert!(
        header.ends_with(",status,error_tip,error_vm,error_peak"),
        "{header}"
    );
    // (b) the modes column: 8 and 4 as written, the file's count for the file variant
    let modes_of = |line: &str| line.split(',').nth(2).unwrap().to_string();
    let lines: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(
        lines.iter().map(|l| modes_of(l)).collect::<Vec<_>>(),
        ["8".to_string(), "4".to_string(), all.to_string()]
    );
    assert_eq!(report.variants[1].modes, Some(all));
    let explicit = run_rows(dir.path(), "n.toml", &scene_text(all, MIXED, ""), "tip");
    let implicit = run_rows(
        dir.path(),
        "a.toml",
        &all_modes(scene_text(12, MIXED, "")),
        "tip",
    );
    assert_eq!(explicit, implicit, "all of the file is {all} modes");
    // (d) each stress output's column against separate runs
    let reference = |name| run_rows(dir.path(), "ref.toml", &scene_text(8, MIXED, ""), name);
    let (vm_ref, peak_ref) = (reference("vm"), reference("peak"));
    let v1 = report.variants[0].outcome.as_ref().unwrap();
    let text = scene_text(4, MIXED, "");
    let vm = run_rows(dir.path(), "v1.toml", &text, "vm");
    let peak = run_rows(dir.path(), "v1.toml", &text, "peak");
    let (want_vm, want_peak) = (
        relative_error(&vm_ref, &vm, vm_ref[0].len()),
        relative_error(&peak_ref, &peak, 1),
    );
    println!("4 modes: vm {want_vm:.6e}, peak {want_peak:.6e}");
    assert!(want_vm > 1e-4 && want_peak > 1e-4, "{want_vm} {want_peak}");
    let fields: Vec<f64> = lines[1]
        .split(',')
        .rev()
        .take(2)
        .map(|f| f.parse().unwrap())
        .collect();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
    assert!(
        close(fields[1], want_vm) && close(fields[0], want_peak),
        "{fields:?}"
    );
    assert!(
        close(v1.stress_error.unwrap(), want_vm.max(want_peak)),
        "{v1:?}"
    );
    // (e) the reference's results, bit for bit those of a plain run; no variant's
    for name in ["tip", "vm", "peak"] {
        assert_eq!(
            kept_rows(&out.join("reference.h5"), name),
            reference(name),
            "{name}"
        );
    }
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    files.sort();
    assert_eq!(
        files,
        ["reference.h5"],
        "no variant's file, no temporary file"
    );
    // asked for: every variant's results too
    let keep = StudyOptions {
        keep_variants: true,
        ..options.clone()
    };
    run_study_with(&scene, &keep, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(kept_rows(&out.join("v1.h5"), "vm"), vm);
    assert_eq!(kept_rows(&out.join("v2.h5"), "tip"), implicit);
    // a results folder that cannot be made: the study stops naming it, after the reference
    let blocked = dir.path().join("blocked");
    std::fs::write(&blocked, "a file").unwrap();
    let bad = StudyOptions {
        results_dir: Some(blocked.join("out")),
        ..options
    };
    let e = run_study_with(&scene, &bad, &mut |_| {}).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("reference run: cannot keep its results") && msg.contains("blocked"),
        "{msg}"
    );
}
