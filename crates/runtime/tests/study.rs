//! `simulate --study` end to end on a pendulum-like scene: a coarse steel block, Craig–Bampton
//! body hinged at its interface "left", swinging under gravity for a short time. Reference:
//! reduced FFRF with 12 modes; variants: FFRF with 1, 2, 4, 8 modes, 8 modes at half the step,
//! and a GCMS variant the body file cannot serve (no /invariants/gcms, or no GCMS in this
//! build): that row fails, the others run. Checked: the CSV columns and rows, errors that
//! fall monotonically with the mode count, the failed row naming its variant, the SVG (parsed
//! as XML by Python's ElementTree: series names, axis titles, one marker per drawn variant),
//! and the refusals (output times that do not match, a reference that cannot run).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::study::{run_study, StudyError};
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

const STUDY: &str = r#"reference = { formulation = "ffrf", modes = 12 }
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
    "circles": [[e.get("fill"), float(e.get("r"))] for e in root.iter(ns + "circle")],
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
        "variant,formulation,modes,step,rho_inf,wall_time_s,steps,newton_iterations,error,\
         stress_error,status,error_tip,error_right"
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
        "reference (ffrf)",
        "1 mode",
        "8 modes",
        "8 modes, h = 5e-4 s",
    ] {
        assert!(
            texts.contains(&needle),
            "svg lacks text {needle:?}: {texts:?}"
        );
    }
    assert!(!texts.contains(&"gcms"), "the failed variant has no series");
    let circles = v["circles"].as_array().unwrap().len();
    assert_eq!(circles, 5, "one marker per variant that ran");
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
