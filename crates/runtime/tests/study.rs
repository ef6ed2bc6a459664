//! `simulate --study` end to end on a pendulum-like scene: a coarse steel block, Craig–Bampton
//! body hinged at its interface "left", swinging under gravity for a short time. Reference:
//! reduced FFRF with 12 modes; variants: FFRF with 1, 2, 4, 8 modes, 8 modes at half the step,
//! and a GCMS variant the body file cannot serve (no /invariants/gcms, or no GCMS in this
//! build): that row fails, the others run. Checked: the CSV columns and rows, errors that
//! fall monotonically with the mode count, the failed row naming its variant, the SVG (parsed
//! as XML by Python's ElementTree: series names, axis titles, one marker per drawn variant),
//! and the refusals (output times that do not match, a reference that cannot run).

use crate::support;

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::study::{repeats, run_study, run_study_with, StudyError, StudyOptions};
use serde_json::Value;
use support::{python, workspace_root as root};

/// HDF5 opens files without close-on-exec: a `simulate` child started while another test has a
/// body file open inherits its lock. The tests of this file take turns.
static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());

const MODES: usize = 12;

/// Reduces the coarse block (CB on "left", 12 modes) into `dir`; returns the tip node (the
/// surface node farthest along x).
fn body_file(dir: &Path) -> u32 {
    let body = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &body,
        MODES,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).expect("reduce the coarse block");
    let mesh = BodyReader::open(&body).unwrap().mesh().unwrap();
    mesh.surface
        .iter()
        .flatten()
        .copied()
        .max_by(|a, b| mesh.nodes[*a as usize][0].total_cmp(&mesh.nodes[*b as usize][0]))
        .unwrap()
}

/// Writes `system.toml` with the given `[study]` table; returns its path.
fn scene(dir: &Path, tip: u32, study: &str) -> PathBuf {
    let text = format!(
        r#"
[simulation]
end_time = 0.04
step = 1e-3
integrator = "generalized-alpha"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "arm"
formulation = "ffrf"
file = "block.h5"
modes = {MODES}
orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = 20.0 }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "arm#{tip}"
quantity = "position"

[[output]]
name = "tip_deflection"
at = "arm#{tip}"
quantity = "displacement_local"

[[output]]
name = "right"
at = "arm#0"
quantity = "position"

[[output]]
name = "pivot"
at = "arm:left"
quantity = "position"

[[output]]
name = "tip_speed"
at = "arm#{tip}"
quantity = "velocity"

[study]
{study}
"#
    );
    let path = dir.join("system.toml");
    std::fs::write(&path, text).unwrap();
    path
}

const STUDY: &str = r#"max_repeats = 1
reference = { formulation = "ffrf", modes = 12 }
variants = [
  { formulation = "ffrf", modes = [1, 2, 4, 8] },
  { formulation = "gcms" },
  { modes = 8, step = 5e-4 },
]"#;

/// Parses an SVG with ElementTree; prints its circles, texts and polyline count as JSON.
const SVG_PROBE: &str = r#"
import sys, json
import xml.etree.ElementTree as ET
ns = "{http://www.w3.org/2000/svg}"
root = ET.parse(sys.argv[1]).getroot()
print(json.dumps({
    "circles": [[e.get("fill"), float(e.get("r")), float(e.get("cx"))] for e in root.iter(ns + "circle")],
    "texts": ["".join(e.itertext()).strip() for e in root.iter(ns + "text")],
    "polylines": len(list(root.iter(ns + "polyline"))),
}))
"#;

#[test]
fn study_writes_table_and_plot_and_errors_fall_with_modes() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let scene = scene(dir.path(), tip, STUDY);
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&scene)
        .arg("--study")
        .arg("-o")
        .arg(out_dir.join("results.h5"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    println!("{stdout}");
    assert!(
        run.status.success(),
        "simulate --study failed:\n{stderr}\n{stdout}"
    );
    assert!(
        out_dir.join("results.h5").is_file(),
        "the main run is written too"
    );

    // the table
    let csv = std::fs::read_to_string(out_dir.join("study.csv")).unwrap();
    println!("{csv}");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "variant,formulation,modes,file,model,step,rho_inf,wall_time_s,repeats,steps,rejected_steps,\
         newton_iterations,energy_drift,linearity,error,stress_error,status,error_tip,error_right"
    );
    assert_eq!(lines.len(), 1 + 1 + 6, "header, reference, 6 variants");
    let rows: Vec<Vec<String>> = lines[1..].iter().map(|l| split_csv(l)).collect();
    let col = |name: &str| {
        split_csv(lines[0])
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (id, f, m, h, wall, steps, newton, err, stress, status) = (
        col("variant"),
        col("formulation"),
        col("modes"),
        col("step"),
        col("wall_time_s"),
        col("steps"),
        col("newton_iterations"),
        col("error"),
        col("stress_error"),
        col("status"),
    );
    assert_eq!(rows[0][id], "reference");
    assert_eq!(rows[0][err], "0", "the reference against itself");
    assert_eq!(rows[0][m], "12");
    let ids: Vec<&str> = rows.iter().map(|r| r[id].as_str()).collect();
    assert_eq!(ids, ["reference", "v1", "v2", "v3", "v4", "v5", "v6"]);
    for r in rows.iter().filter(|r| r[status] == "ok") {
        assert_eq!(r[f], "ffrf");
        assert!(r[wall].parse::<f64>().unwrap() > 0.0);
        assert!(r[newton].parse::<u64>().unwrap() >= r[steps].parse::<u64>().unwrap());
        assert_eq!(r[stress], "", "no stress outputs in this scene");
        assert_eq!(r[col("repeats")], "1", "max_repeats = 1");
        assert_eq!(r[col("rejected_steps")], "0", "a smooth swing: {r:?}");
        let drift: f64 = r[col("energy_drift")].parse().unwrap();
        assert!(drift.is_finite() && drift < 1e-2, "energy drift {drift}");
        let linearity: f64 = r[col("linearity")].parse().unwrap();
        assert!(
            linearity > 0.0 && linearity < flexbody_runtime::linearity::LINEARITY_LIMIT,
            "a steel block swinging under gravity deforms little: linearity {linearity}"
        );
        assert_eq!(r[col("file")], "", "no body file named");
        assert_eq!(
            r[col("model")],
            "arm: frame attached to interface 'left'; RBE2 faces rigid",
            "the model the CB basis implies"
        );
    }
    assert_eq!(rows[1][steps], "40");
    assert_eq!(rows[6][steps], "80", "the variant at half the step");
    assert_eq!(rows[6][h], "0.0005");
    // the GCMS variant fails with a message naming it; the study went on
    assert_eq!(rows[5][f], "gcms");
    assert!(
        rows[5][status].starts_with("failed: variant v5 ("),
        "{}",
        rows[5][status]
    );
    assert!(
        rows[5][status].contains("system.toml:"),
        "{}",
        rows[5][status]
    );
    assert!(rows[5][status].contains("gcms"), "{}", rows[5][status]);
    assert_eq!(rows[5][err], "");
    // errors fall monotonically with the mode count
    let errors: Vec<f64> = rows[1..5]
        .iter()
        .map(|r| {
            assert_eq!(r[status], "ok", "{r:?}");
            r[err].parse().unwrap()
        })
        .collect();
    let modes: Vec<&str> = rows[1..5].iter().map(|r| r[m].as_str()).collect();
    assert_eq!(modes, ["1", "2", "4", "8"]);
    println!("errors for 1, 2, 4, 8 modes: {errors:?}");
    assert!(errors.iter().all(|e| e.is_finite() && *e > 0.0));
    assert!(
        errors.windows(2).all(|w| w[1] < w[0]),
        "errors must fall with the mode count: {errors:?}"
    );
    // the max over outputs is the overall error
    for r in rows[1..5].iter() {
        let e: f64 = r[err].parse().unwrap();
        let per: Vec<f64> = [col("error_tip"), col("error_right")]
            .iter()
            .map(|c| r[*c].parse().unwrap())
            .collect();
        assert_eq!(e, per.iter().cloned().fold(0.0, f64::max));
    }
    assert!(
        stdout.contains("pivot"),
        "the still pivot is named as not compared"
    );
    for (name, why) in [
        ("tip_deflection", "body frame"),
        ("tip_speed", "positions and displacements only"),
    ] {
        assert!(
            stdout.contains(&format!("not compared: {name}: ")) && stdout.contains(why),
            "{name} is named as left out, with why: {stdout}"
        );
    }

    // the plot
    let svg = out_dir.join("study.svg");
    assert!(svg.is_file());
    let Some(py) = python() else { return };
    let out = Command::new(py)
        .arg("-c")
        .arg(SVG_PROBE)
        .arg(&svg)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let texts: Vec<&str> = v["texts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    println!("svg texts: {texts:?}");
    for needle in [
        flexbody_runtime::study::svg::X_TITLE,
        flexbody_runtime::study::svg::Y_TITLE,
        "ffrf",
        "ffrf, h = 5e-4 s",
        "reference (ffrf)",
        "ffrf 1 mode",
        "ffrf 8 modes",
        "ffrf 8 modes, h = 5e-4 s",
    ] {
        assert!(
            texts.contains(&needle),
            "svg lacks text {needle:?}: {texts:?}"
        );
    }
    assert!(!texts.contains(&"gcms"), "the failed variant has no series");
    // the plot is left of the legend panel, whose entries show each series' marker
    let plot_width = f64::from(flexbody_runtime::study::svg::PLOT_WIDTH);
    let (plot, legend): (Vec<&Value>, Vec<&Value>) = v["circles"]
        .as_array()
        .unwrap()
        .iter()
        .partition(|c| c[2].as_f64().unwrap() < plot_width);
    assert_eq!(plot.len(), 5, "one marker per variant that ran");
    assert_eq!(legend.len(), 2, "one marker per series in the legend");
    assert!(texts.contains(&"v5: failed"), "the failed variant is named");
}

/// `-q` leaves out the progress, the notes and the summaries, not the study's results: one
/// line per run, the reference first.
#[test]
fn quiet_study_still_prints_one_result_line_per_run() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let study = "max_repeats = 1\nreference = { formulation = \"ffrf\", modes = 4 }\n\
                 variants = [{ modes = [1, 2] }]";
    let scene = scene(dir.path(), tip, study);
    let run = Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(&scene)
        .arg("--study")
        .arg("-q")
        .arg("-o")
        .arg(dir.path().join("results.h5"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    println!("{stdout}");
    assert!(run.status.success(), "{stderr}\n{stdout}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3, "one line per run, nothing else: {stdout}");
    for (line, id) in lines.iter().zip(["reference", "v1", "v2"]) {
        assert!(
            line.starts_with(&format!("study  {id} ffrf")) && line.contains(", error "),
            "{line}"
        );
    }
    assert!(
        stderr.is_empty(),
        "no progress or notes on stderr: {stderr}"
    );
}

/// Splits one CSV line (RFC 4180 quotes).
fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

#[test]
fn output_times_that_do_not_match_are_refused_before_any_run() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let path = scene(
        dir.path(),
        tip,
        "reference = { modes = 12 }\nvariants = [{ modes = 4 }, { modes = 4, step = 3e-4 }]",
    );
    let scene = flexbody_io::scene::load_scene(&path).unwrap();
    let mut ran = 0;
    let err = run_study(&scene, &mut |_| ran += 1).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, StudyError::Times { .. }), "{msg}");
    assert_eq!(ran, 0, "nothing ran");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text[..text.find("step = 3e-4").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert!(
        msg.starts_with(&format!("{}:{line}:", path.display())),
        "{msg}"
    );
    assert!(
        msg.contains("variant v2") && msg.contains("do not match"),
        "{msg}"
    );
}

#[test]
fn a_reference_that_cannot_run_stops_the_study_with_its_reason() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    // default reference: the full-order body, which this body file (reduced only) cannot give
    let path = scene(dir.path(), tip, "variants = [{ modes = 4 }]");
    let loaded = flexbody_io::scene::load_scene(&path).unwrap();
    let err = run_study(&loaded, &mut |_| {}).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, StudyError::Reference { .. }), "{msg}");
    assert!(msg.contains("ffrf-full") || msg.contains("/fe"), "{msg}");
    assert!(msg.starts_with(&format!("{}:", path.display())), "{msg}");
    // a reference that exceeds the file's modes: the loader's message, at the study's line
    let path = scene(
        dir.path(),
        tip,
        "reference = { modes = 40 }\nvariants = [{ modes = 4 }]",
    );
    let loaded = flexbody_io::scene::load_scene(&path).unwrap();
    let msg = run_study(&loaded, &mut |_| {}).unwrap_err().to_string();
    println!("{msg}");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text[..text.find("modes = 40").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert!(
        msg.starts_with(&format!("{}:{line}:", path.display())),
        "{msg}"
    );
    assert!(
        msg.contains("modes = 40") && msg.contains("12 modes"),
        "{msg}"
    );
}

/// The small hex8 block (99 nodes) reduced for every formulation (`--for ffrf,gcms,acf,ffrf-full`)
/// with `basis` on the RBE2 interface "left" and 12 modes, written to `dir/name`.
fn every_use_body(dir: &Path, name: &str, basis: BasisChoice) -> PathBuf {
    use flexbody_reduce::pipeline::FormulationKind;
    let path = dir.join(name);
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &path,
        MODES,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = basis;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::Gcms,
        FormulationKind::Acf,
        FormulationKind::FfrfFull,
    ];
    reduce(&req, &Silent).expect("reduce the hex8 block");
    path
}

/// Every output quantity of the scene format, at the places it applies to (node 53 of
/// block_hex8 is the tip at (1, 0.05, 0.05) m).
const EVERY_OUTPUT: &str = r#"
[[output]]
name = "tip"
at = "arm#53"
quantity = "position"

[[output]]
name = "pivot"
at = "arm:left"
quantity = "position"

[[output]]
name = "tip_speed"
at = "arm#53"
quantity = "velocity"

[[output]]
name = "tip_motion"
at = "arm#53"
quantity = "displacement"

[[output]]
name = "tip_deflection"
at = "arm#53"
quantity = "displacement_local"

[[output]]
name = "pivot_frame"
at = "arm:left"
quantity = "rotation"

[[output]]
name = "spin"
at = "arm#53"
quantity = "angular_velocity"

[[output]]
name = "arm_modal"
at = "arm"
quantity = "modal_coordinates"

[[output]]
name = "hinge_force"
at = "hinge"
quantity = "reaction_force"

[[output]]
name = "arm_energy"
at = "arm"
quantity = "energy"

[[output]]
name = "total_energy"
at = "system"
quantity = "energy"
"#;

/// A hinged swing of the hex8 block with every output kind, and `study`.
fn every_output_scene(dir: &Path, study: &str) -> PathBuf {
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
modes = {MODES}
orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = 20.0 }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]
{EVERY_OUTPUT}
[study]
{study}
"#
    );
    let path = dir.join("every_output.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Every output kind × every formulation change (ffrf modes, another body file, acf, gcms,
/// linear, ffrf-full, rigid): no panic, and every row either runs or fails with its own
/// message; the rigid switch keeps the hinge interface, and its swing is close to the 12-mode
/// one (a stiff steel block: the elastic part of the tip motion is small).
#[test]
fn every_output_kind_with_every_formulation_change() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    every_use_body(dir.path(), "block.h5", BasisChoice::CraigBampton);
    every_use_body(dir.path(), "free.h5", BasisChoice::Free);
    let path = every_output_scene(
        dir.path(),
        r#"reference = { formulation = "ffrf", modes = 12 }
variants = [
  { modes = [2, 4] },
  { file = "free.h5", modes = [4, 8] },
  { formulation = "acf" },
  { formulation = "gcms" },
  { formulation = "linear" },
  { formulation = "ffrf-full" },
  { formulation = "rigid" },
  { modes = 40 },
]"#,
    );
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let csv = flexbody_runtime::study::csv::study_csv(&report);
    println!("{csv}");
    // the global displacement is compared as the motion it is (docs/scene-format.md)
    assert_eq!(
        report.compared,
        ["tip", "tip_motion"],
        "pivot sits on the hinge"
    );
    assert_eq!(report.still, ["pivot"]);
    let left: Vec<&str> = report.left_out.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        left,
        [
            "tip_speed",
            "tip_deflection",
            "pivot_frame",
            "spin",
            "arm_modal",
            "hinge_force",
            "arm_energy",
            "total_energy"
        ]
    );
    let modal = &report.left_out[4].reason;
    println!("arm_modal: {modal}");
    assert!(modal.contains("mode count"), "{modal}");
    for (id, f) in [
        ("v5", "acf"),
        ("v6", "gcms"),
        ("v7", "linear"),
        ("v8", "ffrf-full"),
        ("v9", "rigid"),
    ] {
        assert!(
            modal.contains(&format!("{id} (body 'arm' is {f} here")),
            "{modal}"
        );
    }
    let ids: Vec<&str> = report.variants.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        ["v1", "v2", "v3", "v4", "v5", "v6", "v7", "v8", "v9", "v10"]
    );
    for row in &report.variants {
        match &row.outcome {
            Ok(r) => {
                assert!(r.error.is_finite() && r.error > 0.0, "{row:?}");
                assert_eq!(r.steps, 20, "{row:?}");
            }
            Err(why) => {
                let prefix = format!("variant {} ({}:", row.id, path.display());
                assert!(why.starts_with(&prefix), "{why}");
                assert!(why.len() > prefix.len() + 20, "a message says why: {why}");
                assert!(!why.contains("outputs are not the reference's"), "{why}");
            }
        }
    }
    // these must run: the same file's modes, the other basis, and the switches whose body
    // file has what they need
    let ok = |i: usize| {
        report.variants[i]
            .outcome
            .as_ref()
            .unwrap_or_else(|e| panic!("{e}"))
    };
    for i in 0..9 {
        // the tip's displacement and position are one motion from two origins: one error, to
        // the round-off of positions of 1 m against deviations of 1e-9 m (acf: 2.2e-8 relative)
        let e = &ok(i).output_errors;
        assert!(
            (e[0] - e[1]).abs() <= 1e-6 * e[0],
            "v{}: position {} and displacement {} errors",
            i + 1,
            e[0],
            e[1]
        );
    }
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with("error_tip,error_tip_motion"),
        "{csv}"
    );
    // more modes than the file has: the variant's own failure, the loader's message
    let why = report.variants[9].outcome.as_ref().unwrap_err();
    assert!(
        why.contains("modes = 40") && why.contains("12 modes"),
        "{why}"
    );
    assert_eq!(report.variants[2].file.as_deref(), Some("free.h5"));
    assert_eq!(report.labels[2], "ffrf 4 modes, free.h5");
    assert_eq!(report.series[2], "ffrf, free.h5");
    assert_eq!(report.labels[4], "acf");
    assert_eq!(report.labels[8], "rigid");
    assert!(csv.lines().nth(4).unwrap().contains(",free.h5,"), "{csv}");
    let rigid = ok(8).error;
    println!("rigid error {rigid:.3e}, 2 modes {:.3e}", ok(0).error);
    assert!(
        rigid < 5e-3,
        "the rigid swing follows the flexible one: {rigid}"
    );
    // the builder itself refuses modal coordinates of a body that has none (the study drops
    // them before): an error naming the output, not a panic in the recorder
    let acf =
        flexbody_runtime::study::apply(&scene, &scene.study.as_ref().unwrap().variants[4]).unwrap();
    let e = flexbody_runtime::scene::build(&acf)
        .err()
        .expect("no modal coordinates");
    let e = e.to_string();
    assert!(
        e.contains("output 'arm_modal'") && e.contains("acf body without modal coordinates"),
        "{e}"
    );
    // the study writes its files for these rows too
    let [_, svg] = flexbody_runtime::study::write_study(&dir.path().join("out"), &report).unwrap();
    let text = std::fs::read_to_string(svg).unwrap();
    for label in ["rigid", "acf", "ffrf 4 modes, free.h5", "ffrf 2 modes"] {
        assert!(
            text.lines().any(|l| l.trim() == label),
            "study.svg lacks the label {label:?}"
        );
    }
}

/// `linear` on the swing tilted 20° (docs/theory.md §10.1: linearised about its initial pose)
/// against the full-order `ffrf-full` reference and `acf` on the same hex8 block: its error is
/// that of a small rotation (the swing turns by ≈ 3e-3 rad in 20 ms), not the tilt seen as
/// strain (was 40× the range of motion, energy drift 0.87), and its energy balance holds.
#[test]
fn linear_on_a_tilted_swing_agrees_with_the_full_order_formulations() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    every_use_body(dir.path(), "block.h5", BasisChoice::CraigBampton);
    let path = every_output_scene(
        dir.path(),
        r#"reference = { formulation = "ffrf-full" }
variants = [{ formulation = "acf" }, { formulation = "linear" }]"#,
    );
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", flexbody_runtime::study::csv::study_csv(&report));
    let fig = |i: usize| {
        report.variants[i]
            .outcome
            .clone()
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let (acf, linear) = (fig(0), fig(1));
    println!(
        "acf: error {:.3e}, drift {:.2e}; linear: error {:.3e}, drift {:.2e}",
        acf.error, acf.energy_drift, linear.error, linear.energy_drift
    );
    assert!(acf.error < 1e-4, "acf = ffrf-full: {}", acf.error);
    assert!(
        linear.error < 1e-2,
        "linear on a 3e-3 rad swing: {}",
        linear.error
    );
    assert!(
        linear.energy_drift < 1e-4,
        "linear energy: {}",
        linear.energy_drift
    );
}

/// A modally damped body: the default `ffrf-full` reference cannot damp it alike
/// (docs/theory.md §18.7), so the study stops before any run, saying what the reference does
/// and what to write instead; with that (`reference = { modes = 12 }`, the file's modes) it
/// runs: `acf` fails its row saying the ratios do not carry over, `rigid` runs (no elastic
/// motion to damp: the damping is dropped, as scene-format.md says) and 6 modes are closer to
/// the reference than the rigid body.
#[test]
fn modal_damping_in_a_study_refuses_the_full_order_reference_and_drops_for_rigid() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    every_use_body(dir.path(), "block.h5", BasisChoice::CraigBampton);
    let damped = |study: &str| {
        let path = every_output_scene(dir.path(), study);
        let text = std::fs::read_to_string(&path).unwrap().replacen(
            &format!("modes = {MODES}\n"),
            &format!("modes = {MODES}\ndamping = {{ modal = 0.05 }}\n"),
            1,
        );
        std::fs::write(&path, text).unwrap();
        flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"))
    };
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let default = damped(r#"variants = [{ modes = 6 }]"#);
    let mut runs = 0;
    let e = run_study_with(&default, &one, &mut |_| runs += 1).unwrap_err();
    let e = e.to_string();
    println!("{e}");
    assert_eq!(runs, 0, "refused before any run");
    assert!(
        matches!(
            run_study_with(&default, &one, &mut |_| {}),
            Err(StudyError::Reference { .. })
        ) && e.contains("body 'arm'")
            && e.contains("\"ffrf-full\"")
            && e.contains("Rayleigh damping only")
            && e.contains("reference = { modes = N }"),
        "{e}"
    );
    let scene = damped(
        r#"reference = { modes = 12 }
variants = [{ formulation = "acf" }, { formulation = "rigid" }, { modes = 6 }]"#,
    );
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", flexbody_runtime::study::csv::study_csv(&report));
    let acf = report.variants[0].outcome.as_ref().unwrap_err();
    assert!(
        acf.contains("do not carry over") && acf.contains("\"acf\""),
        "{acf}"
    );
    let rigid = report.variants[1]
        .outcome
        .as_ref()
        .unwrap_or_else(|e| panic!("{e}"));
    let six = report.variants[2]
        .outcome
        .as_ref()
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(six.error < rigid.error, "{rigid:?} {six:?}");
    let rigid_scene =
        flexbody_runtime::study::apply(&scene, &scene.study.as_ref().unwrap().variants[1]).unwrap();
    assert_eq!(rigid_scene.bodies[0].formulation().name(), "rigid");
}

/// Best of N through the API: a 20 ms run under a 0.3 s budget is repeated (capped at 4), its
/// wall time the best of them; with the cap at 1 it runs once.
#[test]
fn short_runs_are_repeated_and_the_best_kept() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let path = scene(
        dir.path(),
        tip,
        "reference = { modes = 12 }\nvariants = [{ modes = 4 }]",
    );
    let loaded = flexbody_io::scene::load_scene(&path).unwrap();
    let options = StudyOptions {
        point_budget_s: 0.3,
        max_repeats: 4,
        ..StudyOptions::default()
    };
    let mut seen = Vec::new();
    let report = run_study_with(&loaded, &options, &mut |r| seen.push(r.id.clone())).unwrap();
    assert_eq!(seen, ["reference", "v1"]);
    for row in report.rows() {
        let r = row.outcome.as_ref().unwrap();
        println!(
            "{}: {} repeats, best {:.4} s",
            row.id, r.repeats, r.wall_time_s
        );
        let expected = repeats::count(r.wall_time_s, &options);
        // the count follows the first run, which is no faster than the best
        assert!(
            (2..=4).contains(&r.repeats) || r.wall_time_s >= 0.15,
            "{} repeats for {} s",
            r.repeats,
            r.wall_time_s
        );
        assert!(r.repeats <= expected, "{} > {expected}", r.repeats);
    }
    let once = StudyOptions {
        max_repeats: 1,
        ..options
    };
    let report = run_study_with(&loaded, &once, &mut |_| {}).unwrap();
    assert!(report
        .rows()
        .all(|r| r.outcome.as_ref().unwrap().repeats == 1));
}
