//! What a new user meets in a study of a square-section block: a `modes` that keeps one mode of
//! a degenerate bending pair is warned about (in the run's summary warnings and in the study's,
//! naming the body, N, the pair's frequencies and what to choose instead), and `--csv DIR` with
//! `--study` gives the reference's and (with `--keep-variants`) each variant's outputs as CSV,
//! the same values as their results files bit for bit.

use crate::support::workspace_root as root;

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::body::BodyReader;
use flexbody_io::results::{read_csv, read_results};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::scene::degenerate::{split_group, DEGENERATE_TOLERANCE};
use flexbody_runtime::study::{run_study_with, StudyOptions};

/// HDF5 opens files without close-on-exec (see tests/study.rs): the tests of this file that
/// start `simulate` take turns with each other.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The hex8 block 1 × 0.1 × 0.1 m (square section), Craig–Bampton on "left", 12 columns, into
/// `dir/block.h5`; its column frequencies.
fn block(dir: &Path) -> Vec<f64> {
    let body = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &body,
        12,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).expect("reduce the hex8 block");
    BodyReader::open(&body)
        .unwrap()
        .mode_frequencies_hz()
        .unwrap()
        .expect("a mode basis")
}

/// The block hinged at "left" swinging under gravity with `modes`, its tip position and
/// displacement recorded, and `study`.
fn scene(dir: &Path, modes: usize, study: &str) -> PathBuf {
    let text = format!(
        r#"[simulation]
end_time = 0.02
step = 1e-3
integrator = "generalized-alpha"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "arm"
formulation = "ffrf"
file = "block.h5"
modes = {modes}
orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = 20.0 }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "arm@~[1.0, 0.05, 0.05]"
quantity = "position"

[[output]]
name = "tip_disp"
at = "arm@~[1.0, 0.05, 0.05]"
quantity = "displacement"

[study]
{study}
"#
    );
    let path = dir.join("system.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The first mode count that splits a pair, and the first that does not, of `freqs`.
fn split_and_whole(freqs: &[f64]) -> (usize, usize) {
    let split = (1..freqs.len())
        .find(|&n| split_group(freqs, n).is_some())
        .expect("the square section has degenerate bending pairs");
    let whole = (1..freqs.len())
        .find(|&n| split_group(freqs, n).is_none())
        .unwrap();
    (split, whole)
}

#[test]
fn a_mode_count_inside_a_degenerate_pair_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let freqs = block(dir.path());
    let (n, whole) = split_and_whole(&freqs);
    let (f1, f2) = (freqs[n - 1], freqs[n]);
    let gap = (f2 - f1).abs() / f2;
    println!("frequencies {freqs:?}; modes = {n} splits {f1} / {f2} (gap {gap:.1e})");
    // the pairs of the square section are equal to round-off, far inside the tolerance
    assert!(gap < 1e-3 * DEGENERATE_TOLERANCE, "gap {gap:e}");

    // a plain run: the warning is in the summary's warnings (what simulate prints)
    let path = scene(dir.path(), n, "variants = [{ modes = 2 }]");
    let s = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&s).unwrap_or_else(|e| panic!("{e}"));
    let warning = built
        .warnings
        .iter()
        .find(|w| w.contains("degenerate"))
        .unwrap_or_else(|| panic!("no warning for modes = {n}: {:?}", built.warnings));
    println!("{warning}");
    let (first, last) = split_group(&freqs, n).unwrap();
    for part in [
        "body 'arm'".to_string(),
        format!("`modes = {n}` keeps"),
        format!("modes {first}–{last} of block.h5"),
        format!("{} Hz", flexbody_io::results::significant(f1, 10)),
        format!("`modes = {last}`"),
    ] {
        assert!(warning.contains(&part), "{part:?} not in {warning}");
    }
    let path = scene(dir.path(), whole, "variants = [{ modes = 2 }]");
    let s = flexbody_io::scene::load_scene(&path).unwrap();
    let built = flexbody_runtime::scene::build(&s).unwrap();
    assert!(
        !built.warnings.iter().any(|w| w.contains("degenerate")),
        "modes = {whole} keeps every pair whole: {:?}",
        built.warnings
    );

    // a study: the runs that split a pair, by id; the scene's own count (12) splits none
    let study = format!(
        "max_repeats = 1\nreference = {{ modes = 12 }}\nvariants = [{{ modes = [{n}, {whole}] }}]"
    );
    let path = scene(dir.path(), 12, &study);
    let s = flexbody_io::scene::load_scene(&path).unwrap();
    let options = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&s, &options, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.warnings.len(), 1, "{:?}", report.warnings);
    assert!(
        report.warnings[0].starts_with(&format!("v1: body 'arm': `modes = {n}` keeps")),
        "{:?}",
        report.warnings
    );
}

#[test]
fn a_study_writes_its_runs_as_csv_with_the_values_of_its_results_files() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let freqs = block(dir.path());
    let (n, _) = split_and_whole(&freqs);
    let study = format!(
        "max_repeats = 1\nreference = {{ modes = 12 }}\nvariants = [{{ modes = [{n}, 8] }}]"
    );
    let path = scene(dir.path(), 12, &study);
    let out = dir.path().join("out");
    let csv = dir.path().join("csv");
    let run = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&path)
        .args(["--study", "--keep-variants", "--csv"])
        .arg(&csv)
        .arg("-o")
        .arg(out.join("results.h5"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    println!("{stdout}");
    assert!(
        run.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&run.stderr)
    );
    // the study's warning, in its summary
    assert!(
        stdout.contains(&format!(
            "  warning               v1: body 'arm': `modes = {n}` keeps"
        )),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("{}/reference", csv.display())),
        "{stdout}"
    );
    // the scene's own run as before, then every run of the study in its own folder, each
    // output the values of that run's results file (shortest round-trip: bit for bit)
    for (folder, h5) in [
        (csv.clone(), out.join("results.h5")),
        (csv.join("reference"), out.join("reference.h5")),
        (csv.join("v1"), out.join("v1.h5")),
        (csv.join("v2"), out.join("v2.h5")),
    ] {
        let results = read_results(&h5).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(results.outputs.len(), 2);
        for o in &results.outputs {
            let file = folder.join(format!("{}.csv", o.spec.name));
            let table = read_csv(&file).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(table.columns, o.spec.columns, "{}", file.display());
            assert_eq!(table.times, results.times, "{}", file.display());
            assert_eq!(table.rows, o.rows, "{}", file.display());
        }
    }
    // v1 and v2 differ (another mode count): the folders are not copies of one run
    let a = read_csv(&csv.join("v1/tip.csv")).unwrap();
    let b = read_csv(&csv.join("v2/tip.csv")).unwrap();
    assert_ne!(a.rows, b.rows);
    // without --keep-variants only the reference's
    let csv2 = dir.path().join("csv2");
    let run = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&path)
        .args(["--study", "-q", "--csv"])
        .arg(&csv2)
        .arg("-o")
        .arg(dir.path().join("out2/results.h5"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(csv2.join("reference/tip_disp.csv").is_file());
    assert!(!csv2.join("v1").exists());
    // -q: the warning on stderr
    assert!(
        stderr.contains(&format!(
            "simulate: warning: study v1: body 'arm': `modes = {n}`"
        )),
        "{stderr}"
    );
}
