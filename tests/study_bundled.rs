//! The `[study]` of the bundled scene (data/scenes/pendulum.toml, the file itself, unchanged) on
//! a body of the kind `make demo` makes (Craig–Bampton on "left", 32 modes, and M_s, K̄ for its
//! full-order `ffrf-full` reference), through the library (`study::run_study`,
//! `study::write_study`): study.csv has the reference and every variant of the scene's table,
//! all runs succeed, the FFRF errors fall strictly with the mode count, and study.svg parses as
//! XML (Python's ElementTree) with the axis titles, the series, the point labels and one marker
//! per variant.
//!
//! The fast case takes the body of the coarser data/meshes/block_tet4.msh (1074 nodes, 3222 DOF:
//! the full-order reference runs in ≈ 6 s of CPU); the demo's own body, of block_tet10.msh (6590
//! nodes, 19770 DOF, ≈ 180 s), is the long tier (`#[ignore]`, run by `make test-long`). The scene's
//! outputs name mesh node 525, which both meshes have.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::scene::load_scene;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::study::{run_study, svg, write_study};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Parses an SVG with ElementTree; prints its circles' x and its texts as JSON.
const SVG_PROBE: &str = r#"
import sys, json
import xml.etree.ElementTree as ET
ns = "{http://www.w3.org/2000/svg}"
root = ET.parse(sys.argv[1]).getroot()
print(json.dumps({
    "circles": [float(e.get("cx")) for e in root.iter(ns + "circle")],
    "texts": ["".join(e.itertext()).strip() for e in root.iter(ns + "text")],
}))
"#;

fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => root().join(".venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    let notice = format!("{} not found: SVG parse skipped", py.display());
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

/// A body file of `mesh` (in data/meshes) as the demo makes it of block_tet10.msh (Makefile
/// `demo`: `reduce … --basis cb --interface left --modes 32 --for ffrf,ffrf-full`).
fn demo_body(mesh: &str, path: &Path) {
    let mut req = ReduceRequest::new(
        root().join("data/meshes").join(mesh),
        path,
        32,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).expect("reduce the bundled block");
}

#[test]
fn bundled_scene_study_writes_all_rows_and_errors_fall_with_modes() {
    bundled_scene_study("block_tet4.msh");
}

#[test]
#[ignore = "long tier (≈ 180 s): `make test-long`"]
fn bundled_scene_study_on_the_demo_body() {
    bundled_scene_study("block_tet10.msh");
}

/// The bundled scene's study on the body of `mesh`, with every check of the module doc.
fn bundled_scene_study(mesh: &str) {
    // the bundled scene, byte for byte, in a tree where its relative body path resolves
    let text = std::fs::read_to_string(root().join("data/scenes/pendulum.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("data/scenes")).unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let scene_path = dir.path().join("data/scenes/pendulum.toml");
    std::fs::write(&scene_path, &text).unwrap();
    demo_body(mesh, &dir.path().join("out/pendulum.h5"));

    let scene = load_scene(&scene_path).unwrap_or_else(|e| panic!("{e}"));
    let study = scene
        .study
        .as_ref()
        .expect("the bundled scene has a [study]");
    let variants = study.variants.len();
    assert!(variants >= 3, "a study worth plotting: {variants} variants");
    let mut ran = 0;
    let report = run_study(&scene, &mut |_| ran += 1).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ran, 1 + variants, "the reference and every variant ran");
    let out = dir.path().join("out/pendulum-study");
    let [csv_path, svg_path] = write_study(&out, &report).unwrap();

    // the table: header, the reference, one row per variant, all ok
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    println!("{csv}");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 1 + variants, "header, reference, variants");
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|c| *c == name)
            .unwrap_or_else(|| panic!("no column {name}: {header:?}"))
    };
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    let (id, f, m, err, status, steps) = (
        col("variant"),
        col("formulation"),
        col("modes"),
        col("error"),
        col("status"),
        col("steps"),
    );
    assert_eq!(rows[0][id], "reference");
    assert_eq!(rows[0][err], "0", "the reference against itself");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "row {k}: {r:?}");
        assert_eq!(r[status], "ok", "row {k}: {r:?}");
        assert_eq!(r[steps], "1000", "1 s at 1 ms: {r:?}");
        if k > 0 {
            assert_eq!(r[id], format!("v{k}"));
        }
    }

    // FFRF errors fall strictly with the mode count (same step and ρ∞ as the reference)
    let mut ffrf: Vec<(usize, f64)> = rows[1..]
        .iter()
        .filter(|r| r[f] == "ffrf" && !r[m].is_empty())
        .map(|r| (r[m].parse().unwrap(), r[err].parse().unwrap()))
        .collect();
    ffrf.sort_by_key(|&(modes, _)| modes);
    println!("ffrf (modes, error): {ffrf:?}");
    assert!(ffrf.len() >= 3, "at least three mode counts: {ffrf:?}");
    assert!(ffrf.iter().all(|&(_, e)| e.is_finite() && e > 0.0));
    // Strictly down to the floor of this stiff 1 m swing: with 16 and with 32 of the file's modes
    // the error is the same 2.4e-8 (measured against the same-model reference). That floor is
    // Newton's tolerance of the runs (default 1e-10), not truncation: at 1e-13 8 / 16 / 32 modes
    // are 9.6e-9 / 9.9e-10 / 3.2e-10 (docs/theory.md §18.10). The scene keeps the default, so
    // below FLOOR the order of two counts is not asserted. On the block_tet4 body the errors of
    // 2 / 4 / 8 / 16 modes are 8.4e-7 / 6.8e-7 / 3.6e-8 / 3.8e-8 (measured).
    const FLOOR: f64 = 5e-8;
    assert!(
        ffrf.windows(2)
            .all(|w| w[0].0 < w[1].0 && (w[1].1 < w[0].1 || w[0].1.max(w[1].1) < FLOOR)),
        "errors must fall with the mode count down to {FLOOR:e}: {ffrf:?}"
    );
    assert!(
        ffrf[0].1 > 10.0 * ffrf[ffrf.len() - 1].1,
        "more modes must gain a decade at least: {ffrf:?}"
    );

    // the plot
    let Some(py) = python() else { return };
    let probe = Command::new(py)
        .arg("-c")
        .arg(SVG_PROBE)
        .arg(&svg_path)
        .output()
        .unwrap();
    assert!(
        probe.status.success(),
        "study.svg does not parse: {}",
        String::from_utf8_lossy(&probe.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&probe.stdout).unwrap();
    let texts: Vec<&str> = v["texts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    println!("svg texts: {texts:?}");
    let reference_series = format!("reference ({})", rows[0][f]);
    let mut needles = vec![
        svg::X_TITLE,
        svg::Y_TITLE,
        "ffrf",
        reference_series.as_str(),
    ];
    needles.extend(report.labels.iter().map(String::as_str));
    for needle in needles {
        assert!(
            texts.contains(&needle),
            "study.svg lacks text {needle:?}: {texts:?}"
        );
    }
    // markers in the plot; the legend panel right of it shows one per series
    let in_plot = v["circles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|x| x.as_f64().unwrap() < f64::from(svg::PLOT_WIDTH))
        .count();
    assert_eq!(in_plot, variants, "one marker per variant");
}
