//! Animation and plots of a run: a coarse Craig–Bampton block swinging on a hinge from a
//! rotated, shifted initial pose, and a free-falling rigid body with given mass properties,
//! written every 5th step with `Animation` and read back with meshio (no flexbody involved in
//! reading). Checked: point counts, step-0 points = mesh nodes at the initial pose, zero
//! displacement at step 0, later points = r0 + A (x̄ + Ψ ζ) recomputed from the recorded
//! body pose and modal coordinates, the tip node's position and velocity against the
//! recorded marker outputs, the inertia box, the .pvd series; SVG plots parse as XML with one
//! line per column and its legend entry.
//!
//! Needs Python with meshio: `$FLEXBODY_PYTHON`, else the workspace venv `.venv/bin/python`.
//! Without it the meshio part prints a notice and is skipped, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use crate::support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use flexbody_runtime::animation::Animation;
use flexbody_runtime::plot::write_plots;
use nalgebra::{Matrix3, Vector3};
use support::{floats, python, run_python, workspace_root, PROBE};

/// Parses SVG files as XML and lists their polylines (stroke, point count) and texts.
const SVG_PROBE: &str = r#"
import sys, json
import xml.etree.ElementTree as ET
out = {}
for p in sys.argv[1:]:
    root = ET.parse(p).getroot()
    lines = [[e.get("stroke"), len(e.get("points").split())] for e in root.iter("{http://www.w3.org/2000/svg}polyline")]
    texts = ["".join(e.itertext()).strip() for e in root.iter("{http://www.w3.org/2000/svg}text")]
    out[p] = {"polylines": lines, "texts": texts}
print(json.dumps(out))
"#;

const STEPS_EVERY: usize = 5;
const N_STEPS: usize = 40;

struct Case {
    dir: tempfile::TempDir,
    body: PathBuf,
    tip: u32,
    built: flexbody_runtime::scene::Built,
    scene: flexbody_io::scene::Scene,
}

/// Reduces the coarse block (CB on "left", 6 modes) and writes the scene.
fn case() -> Case {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("block.h5");
    let mut req = ReduceRequest::new(
        workspace_root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &body,
        6,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).unwrap();
    // the surface node farthest along x: the free end
    let mesh = BodyReader::open(&body).unwrap().mesh().unwrap();
    let tip = mesh
        .surface
        .iter()
        .flatten()
        .copied()
        .max_by(|a, b| mesh.nodes[*a as usize][0].total_cmp(&mesh.nodes[*b as usize][0]))
        .unwrap();
    let scene_text = format!(
        r#"
[simulation]
end_time = {end}
step = 1e-3
integrator = "generalized-alpha"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "arm"
formulation = "ffrf"
file = "block.h5"
modes = 6
position = [0.1, 0.2, -0.3]
orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = -30.0 }}

[[body]]
name = "brick"
formulation = "rigid"
mass = 2.0
com = [0.05, 0.0, 0.0]
inertia = [[{ixx}, 0, 0], [0, {iyy}, 0], [0, 0, {izz}]]
position = [0.0, 1.0, 0.0]
velocity = [1.0, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 3.0]

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "frame"
at = "arm"
quantity = "position"

[[output]]
name = "attitude"
at = "arm"
quantity = "rotation"

[[output]]
name = "modes"
at = "arm"
quantity = "modal_coordinates"

[[output]]
name = "tip"
at = "arm#{tip}"
quantity = "position"

[[output]]
name = "tip_velocity"
at = "arm#{tip}"
quantity = "velocity"
"#,
        end = N_STEPS as f64 * 1e-3,
        // a 0.2 × 0.1 × 0.05 m box of 2 kg
        ixx = 2.0 / 12.0 * (0.1f64.powi(2) + 0.05f64.powi(2)),
        iyy = 2.0 / 12.0 * (0.2f64.powi(2) + 0.05f64.powi(2)),
        izz = 2.0 / 12.0 * (0.2f64.powi(2) + 0.1f64.powi(2)),
    );
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(&scene_path, scene_text).unwrap();
    let scene = flexbody_io::scene::load_scene(&scene_path).unwrap();
    let built = flexbody_runtime::scene::build(&scene).unwrap();
    Case {
        dir,
        body,
        tip,
        built,
        scene,
    }
}

fn output<'a>(rec: &'a flexbody_io::results::Recorder, name: &str) -> (usize, &'a [f64]) {
    let (spec, rows) = rec.outputs().find(|(o, _)| o.name == name).unwrap();
    (spec.width(), rows)
}

#[test]
fn animation_frames_are_the_deformed_bodies() {
    let c = case();
    let vtu = c.dir.path().join("vtu");
    let mut anim = Animation::new(&c.scene, &c.built.system, &vtu, STEPS_EVERY).unwrap();
    let result = flexbody_runtime::run::run_with(&c.built, "anim", &mut |_| {}, &mut |s, st, k| {
        anim.observe(s, st, k)
    })
    .unwrap();
    let files = anim.finish().unwrap();
    let frames = N_STEPS / STEPS_EVERY + 1;
    assert_eq!(files, 2 * frames, "one file per body and frame");
    // the files exist whether or not Python is there
    for step in (0..=N_STEPS).step_by(STEPS_EVERY) {
        for body in ["arm", "brick"] {
            assert!(vtu.join(format!("{body}_{step:06}.vtu")).is_file());
        }
    }
    assert!(!vtu.join("arm_000001.vtu").exists(), "only every 5th step");
    let Some(py) = python() else { return };
    let read = run_python(&py, PROBE, &[&vtu]);

    // the series: every 5th step with its time
    for body in ["arm", "brick"] {
        let series = read["pvd"][format!("{body}.pvd")].as_array().unwrap();
        assert_eq!(series.len(), frames);
        for (i, e) in series.iter().enumerate() {
            let step = i * STEPS_EVERY;
            assert!((e[0].as_f64().unwrap() - step as f64 * 1e-3).abs() < 1e-15);
            assert_eq!(e[1].as_str().unwrap(), format!("{body}_{step:06}.vtu"));
        }
    }

    // the flexible body: surface nodes, renumbered
    let reader = BodyReader::open(&c.body).unwrap();
    let mesh = reader.mesh().unwrap();
    let origin = Vector3::from(reader.ffrf_invariants().unwrap().unwrap().frame_origin);
    let frame0 = &read["vtu"]["arm_000000.vtu"];
    let cells = &frame0["cells"];
    assert_eq!(cells.as_array().unwrap().len(), 1);
    assert_eq!(cells[0][0].as_str(), Some("triangle"));
    let tris: Vec<Vec<u32>> = cells[0][1]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            t.as_array()
                .unwrap()
                .iter()
                .map(|i| i.as_u64().unwrap() as u32)
                .collect()
        })
        .collect();
    assert_eq!(tris.len(), mesh.surface.len());
    // point k of the file is mesh node `node_of[k]` (read off the triangles)
    let mut node_of = BTreeMap::new();
    for (t, s) in tris.iter().zip(&mesh.surface) {
        for (k, n) in t.iter().zip(s) {
            assert_eq!(*node_of.entry(*k).or_insert(*n), *n, "a point is one node");
        }
    }
    let used: std::collections::BTreeSet<u32> = mesh.surface.iter().flatten().copied().collect();
    let n_points = frame0["points"].as_array().unwrap().len();
    assert_eq!(n_points, used.len(), "points = surface nodes");
    assert_eq!(node_of.len(), n_points);
    let nodes: Vec<u32> = (0..n_points as u32).map(|k| node_of[&k]).collect();
    let psi = reader.mode_rows(&nodes, 6).unwrap();

    // step 0: the mesh nodes at the initial pose (30° about z, shifted), no displacement
    let a0 = flexbody_runtime::rotation::axis_angle(&Vector3::z(), -30f64.to_radians());
    let r00 = Vector3::new(0.1, 0.2, -0.3);
    let pts0 = floats(&frame0["points"]);
    for (k, &n) in nodes.iter().enumerate() {
        let x = r00 + a0 * (Vector3::from(mesh.nodes[n as usize]) - origin);
        for c in 0..3 {
            assert!((pts0[3 * k + c] - x[c]).abs() < 1e-14, "node {n} at step 0");
        }
    }
    for f in ["displacement", "displacement_local"] {
        assert!(
            floats(&frame0["point_data"][f]).iter().all(|u| *u == 0.0),
            "{f} at step 0"
        );
    }

    // later steps: r0 + A (x̄ + Ψ ζ) from the recorded pose and modal coordinates
    let rec = &result.recorder;
    let (_, pos) = output(rec, "frame");
    let (_, rot) = output(rec, "attitude");
    let (_, zeta) = output(rec, "modes");
    let (_, tip) = output(rec, "tip");
    let (_, tip_v) = output(rec, "tip_velocity");
    let tip_k = nodes.iter().position(|&n| n == c.tip).unwrap();
    let mut max_elastic = 0.0f64;
    for row in (0..=N_STEPS).step_by(STEPS_EVERY) {
        let f = &read["vtu"][format!("arm_{row:06}.vtu")];
        let (pts, d, dl, vel) = (
            floats(&f["points"]),
            floats(&f["point_data"]["displacement"]),
            floats(&f["point_data"]["displacement_local"]),
            floats(&f["point_data"]["velocity"]),
        );
        assert_eq!(pts.len(), 3 * n_points);
        let r0 = Vector3::from_column_slice(&pos[3 * row..3 * row + 3]);
        let a = Matrix3::from_row_slice(&rot[9 * row..9 * row + 9]);
        let z = &zeta[6 * row..6 * row + 6];
        let scale = 1.0 + r0.norm();
        for (k, &n) in nodes.iter().enumerate() {
            let u = Vector3::from_fn(|c, _| (0..6).map(|j| psi[(3 * k + c) * 6 + j] * z[j]).sum());
            let xb = Vector3::from(mesh.nodes[n as usize]) - origin;
            let x = r0 + a * (xb + u);
            let du = a * u;
            for c in 0..3 {
                assert!(
                    (pts[3 * k + c] - x[c]).abs() < 1e-12 * scale,
                    "node {n} step {row}"
                );
                assert!(
                    (d[3 * k + c] - du[c]).abs() < 1e-13,
                    "displacement of node {n}"
                );
                assert!(
                    (dl[3 * k + c] - u[c]).abs() < 1e-13,
                    "local displacement of {n}"
                );
            }
            max_elastic = max_elastic.max(u.norm());
        }
        // the tip node against the runtime's node marker (position and velocity)
        for c in 0..3 {
            assert!((pts[3 * tip_k + c] - tip[3 * row + c]).abs() < 1e-12 * scale);
            let vs = 1.0
                + tip_v[3 * row..3 * row + 3]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>();
            assert!(
                (vel[3 * tip_k + c] - tip_v[3 * row + c]).abs() < 1e-10 * vs,
                "tip velocity at step {row}: {} vs {}",
                vel[3 * tip_k + c],
                tip_v[3 * row + c]
            );
        }
    }
    assert!(
        max_elastic > 1e-9,
        "the block deformed ({max_elastic:.2e} m), so ζ was tested"
    );

    // the rigid body: the 0.2 × 0.1 × 0.05 m box of its inertia around the centre of mass
    let b0 = &read["vtu"]["brick_000000.vtu"];
    assert_eq!(b0["cells"][0][0].as_str(), Some("hexahedron"));
    let p = floats(&b0["points"]);
    assert_eq!(p.len(), 24);
    for (c, (edge, centre)) in [(0.2, 0.05), (0.1, 1.0), (0.05, 0.0)].iter().enumerate() {
        let vals: Vec<f64> = (0..8).map(|k| p[3 * k + c]).collect();
        let (lo, hi) = vals
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(*x), h.max(*x)));
        assert!((hi - lo - edge).abs() < 1e-12, "box edge {c}: {}", hi - lo);
        assert!((0.5 * (hi + lo) - centre).abs() < 1e-12, "box centre {c}");
    }
    // velocity of a rigid point: v0 + w × (r − r0), here w = 3 rad/s about z
    let v = floats(&b0["point_data"]["velocity"]);
    for k in 0..8 {
        let arm = Vector3::new(p[3 * k], p[3 * k + 1] - 1.0, p[3 * k + 2]);
        let expect = Vector3::new(1.0, 0.0, 0.0) + Vector3::new(0.0, 0.0, 3.0).cross(&arm);
        for c in 0..3 {
            assert!(
                (v[3 * k + c] - expect[c]).abs() < 1e-12,
                "box corner {k} velocity"
            );
        }
    }
}

#[test]
fn every_output_gets_a_plot() {
    let c = case();
    let result = flexbody_runtime::run::run(&c.built, "plots", &mut |_| {}).unwrap();
    let dir = c.dir.path().join("plots");
    let paths = write_plots(&dir, "scene.results_", &result.recorder).unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["frame", "attitude", "modes", "tip", "tip_velocity"]
            .map(|n| format!("scene.results_{n}.svg"))
    );
    let Some(py) = python() else { return };
    let refs: Vec<&Path> = paths.iter().map(PathBuf::as_path).collect();
    let read = run_python(&py, SVG_PROBE, &refs);
    let rows = result.recorder.len();
    for ((spec, _), path) in result.recorder.outputs().zip(&paths) {
        let svg = &read[path.to_str().unwrap()];
        let texts: Vec<&str> = svg["texts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_str().unwrap())
            .collect();
        assert!(texts.contains(&"time [s]"), "{}: {texts:?}", spec.name);
        let unit = if spec.unit.is_empty() {
            "-"
        } else {
            spec.unit.as_str()
        };
        let title = format!("{} [{unit}]", spec.quantity.replace('_', " "));
        assert!(
            texts.contains(&title.as_str()),
            "{}: no {title:?} in {texts:?}",
            spec.name
        );
        // one data line of every recorded time per column, each with its legend entry
        let lines = svg["polylines"].as_array().unwrap();
        let data = lines
            .iter()
            .filter(|l| l[1].as_u64() == Some(rows as u64))
            .count();
        assert_eq!(data, spec.width(), "{}: data lines", spec.name);
        for col in &spec.columns {
            assert!(
                texts.contains(&col.as_str()),
                "{}: legend lacks {col}",
                spec.name
            );
        }
        let legend = lines.iter().filter(|l| l[1].as_u64() == Some(2)).count();
        assert!(legend >= spec.width(), "{}: legend marks", spec.name);
    }
}

#[test]
fn a_zero_interval_is_an_error() {
    let c = case();
    let e = Animation::new(&c.scene, &c.built.system, &c.dir.path().join("v"), 0)
        .err()
        .expect("every = 0 is refused");
    assert!(e.to_string().contains("--vtu-every"), "{e}");
}
