//! VTU animation of every formulation on the small block `data/meshes/block_hex8.msh` (99
//! nodes): a short swing on a spherical joint under gravity and a tip load, from a rotated,
//! shifted pose, written every 5th step and read back with meshio (no flexbody in reading).
//!
//! - `ffrf` (20 of 20 modes), `ffrf-full`, `acf`, `gcms` (the file's fields of 20 modes) and
//!   `linear`: the files parse, the series lists every 5th step, the points are the surface
//!   nodes with the body file's triangles, the displacement is zero at step 0 and non-zero
//!   later, |displacement| = |displacement_local|, and at every frame the points and the
//!   velocity field at a few nodes equal the runtime's node-marker outputs `position` (1e-12)
//!   and `velocity` (1e-10 relative); `displacement_local` equals the marker output of the same
//!   name (1e-12) for every formulation but `linear` (whose markers use no frame).
//! - `ffrf` with all 291 free-free modes and `ffrf-full` draw the same surface with the same
//!   fields (1e-9 m, 1e-9 m/s) at every frame.
//!
//! Needs Python with meshio: `$FLEXBODY_PYTHON`, else the workspace venv `.venv/bin/python`.
//! Without it the meshio part prints a notice and is skipped, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use crate::support;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::animation::Animation;
use serde_json::Value;
use support::{floats, python, read_folder, workspace_root};

const EVERY: usize = 5;
const N_STEPS: usize = 20;
/// Tip node of block_hex8 at (1, 0.05, 0.05) m (loaded).
const TIP: usize = 53;

/// Nodes with position, velocity and displacement_local outputs: the tip and the first,
/// middle and last of the surface nodes (sorted).
fn probed(surface: &[[u32; 3]]) -> Vec<usize> {
    let used: Vec<usize> = surface
        .iter()
        .flatten()
        .map(|&n| n as usize)
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    assert!(used.contains(&TIP), "the tip is a surface node");
    vec![TIP, used[0], used[used.len() / 2], used[used.len() - 1]]
}

/// Reduces block_hex8 with `modes` free-free modes for `uses`, interface "left", into `dir`.
fn body_file(dir: &Path, modes: usize, uses: Vec<FormulationKind>) -> PathBuf {
    let out = dir.join(format!("block_{modes}.h5"));
    let mut req = ReduceRequest::new(
        workspace_root().join("data/meshes/block_hex8.msh"),
        &out,
        modes,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::Free;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = uses;
    reduce(&req, &Silent).unwrap();
    out
}

/// The scene: the block of `file` with `formulation` on a spherical joint at "left", rotated
/// 30° about z, spun and pushed at the tip, with node-marker outputs at `probed`.
fn scene_text(formulation: &str, file: &Path, modes: Option<usize>, probed: &[usize]) -> String {
    let mut s = format!(
        "[simulation]\nend_time = {end}\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
         gravity = [0.0, -9.81, 0.0]\nnewton = {{ tolerance = 1e-12 }}\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"{formulation}\"\nfile = {file:?}\n\
         position = [0.1, 0.2, -0.3]\n\
         orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = 30.0 }}\n\
         angular_velocity = [0.0, 1.5, 2.0]\n",
        end = N_STEPS as f64 * 1e-3,
        file = file.display().to_string()
    );
    if let Some(m) = modes {
        s += &format!("modes = {m}\n");
    }
    s += &format!("\n[[joint]]\nname = \"ball\"\nkind = \"spherical\"\nbetween = [\"ground\", \"arm:left\"]\n\n\
          [[force]]\nname = \"push\"\nkind = \"point\"\nat = \"arm#{TIP}\"\nvalue = [0.0, -2000.0, 500.0]\n");
    for n in probed {
        for q in ["position", "velocity", "displacement_local"] {
            s += &format!(
                "\n[[output]]\nname = \"{q}_{n}\"\nat = \"arm#{n}\"\nquantity = \"{q}\"\n"
            );
        }
    }
    s
}

/// What a run left behind: the animation read back and the recorded outputs by name.
struct Drawn {
    vtu: Value,
    outputs: BTreeMap<String, Vec<f64>>,
}

/// Runs `formulation` on `file`, animating into `dir`/`formulation`; `None` without Python.
fn run_and_read(
    py: Option<&Path>,
    dir: &Path,
    formulation: &str,
    file: &Path,
    modes: Option<usize>,
) -> Option<Drawn> {
    let surface = BodyReader::open(file).unwrap().mesh().unwrap().surface;
    let scene_path = dir.join(format!("{formulation}.toml"));
    std::fs::write(
        &scene_path,
        scene_text(formulation, file, modes, &probed(&surface)),
    )
    .unwrap();
    let scene = flexbody_io::scene::load_scene(&scene_path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let vtu = dir.join(formulation);
    let mut anim = Animation::new(&scene, &built.system, &vtu, EVERY)
        .unwrap_or_else(|e| panic!("{formulation}: {e}"));
    let result = flexbody_runtime::run::run_with(&built, "anim", &mut |_| {}, &mut |s, st, k| {
        anim.observe(s, st, k)
    })
    .unwrap_or_else(|e| panic!("{formulation}: {e}"));
    let files = anim.finish().unwrap();
    assert_eq!(
        files,
        N_STEPS / EVERY + 1,
        "{formulation}: one file per frame"
    );
    for step in (0..=N_STEPS).step_by(EVERY) {
        assert!(vtu.join(format!("arm_{step:06}.vtu")).is_file());
    }
    let outputs = result
        .recorder
        .outputs()
        .map(|(spec, rows)| (spec.name.clone(), rows.to_vec()))
        .collect();
    py.map(|py| Drawn {
        vtu: read_folder(py, &vtu),
        outputs,
    })
}

/// Mesh node of every point of a frame (read off its triangles against `/mesh/surface`).
fn point_nodes(frame: &Value, surface: &[[u32; 3]]) -> Vec<usize> {
    let cells = &frame["cells"];
    assert_eq!(cells.as_array().unwrap().len(), 1, "one cell block");
    assert_eq!(cells[0][0].as_str(), Some("triangle"));
    let tris = cells[0][1].as_array().unwrap();
    assert_eq!(tris.len(), surface.len(), "the body file's triangles");
    let mut node_of = BTreeMap::new();
    for (t, s) in tris.iter().zip(surface) {
        for (k, n) in t.as_array().unwrap().iter().zip(s) {
            let k = k.as_u64().unwrap() as usize;
            assert_eq!(
                *node_of.entry(k).or_insert(*n as usize),
                *n as usize,
                "a point is one node"
            );
        }
    }
    let n_points = frame["points"].as_array().unwrap().len();
    let used: BTreeSet<u32> = surface.iter().flatten().copied().collect();
    assert_eq!(n_points, used.len(), "points = surface nodes");
    assert_eq!(node_of.len(), n_points);
    (0..n_points).map(|k| node_of[&k]).collect()
}

fn frame(d: &Drawn, step: usize) -> &Value {
    &d.vtu["vtu"][format!("arm_{step:06}.vtu")]
}

#[test]
fn every_formulation_draws_its_surface_at_its_node_markers() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(
        dir.path(),
        20,
        vec![
            FormulationKind::Ffrf,
            FormulationKind::FfrfFull,
            FormulationKind::Acf,
            FormulationKind::Gcms,
        ],
    );
    let surface = BodyReader::open(&file).unwrap().mesh().unwrap().surface;
    for f in ["ffrf", "ffrf-full", "acf", "gcms", "linear"] {
        let modes = (f == "ffrf").then_some(20);
        let Some(d) = run_and_read(py.as_deref(), dir.path(), f, &file, modes) else {
            continue;
        };
        let series = d.vtu["pvd"]["arm.pvd"].as_array().unwrap();
        assert_eq!(series.len(), N_STEPS / EVERY + 1, "{f}: the series");
        for (i, e) in series.iter().enumerate() {
            let step = i * EVERY;
            assert!((e[0].as_f64().unwrap() - step as f64 * 1e-3).abs() < 1e-15);
            assert_eq!(e[1].as_str().unwrap(), format!("arm_{step:06}.vtu"));
        }
        let nodes = point_nodes(frame(&d, 0), &surface);
        let mut max_u = 0.0f64;
        for step in (0..=N_STEPS).step_by(EVERY) {
            let fr = frame(&d, step);
            assert_eq!(point_nodes(fr, &surface), nodes, "{f}: the same points");
            let pts = floats(&fr["points"]);
            let field = |name: &str| floats(&fr["point_data"][name]);
            let (u, ul, vel) = (
                field("displacement"),
                field("displacement_local"),
                field("velocity"),
            );
            assert_eq!(u.len(), pts.len());
            for k in 0..nodes.len() {
                let norm = |x: &[f64]| x[3 * k..3 * k + 3].iter().map(|c| c * c).sum::<f64>();
                let (a, b) = (norm(&u).sqrt(), norm(&ul).sqrt());
                assert!((a - b).abs() < 1e-12, "{f}: |u| = |u_local| at step {step}");
                if step == 0 {
                    assert!(a < 1e-12, "{f}: displacement {a:.2e} at step 0");
                }
                max_u = max_u.max(a);
            }
            for n in probed(&surface) {
                let k = nodes.iter().position(|&x| x == n).expect("a surface node");
                let out = |q: &str| &d.outputs[&format!("{q}_{n}")][3 * step..3 * step + 3];
                let (p, v, l) = (out("position"), out("velocity"), out("displacement_local"));
                let vs = 1.0 + v.iter().map(|x| x.abs()).sum::<f64>();
                for c in 0..3 {
                    assert!(
                        (pts[3 * k + c] - p[c]).abs() < 1e-12,
                        "{f}: node {n} at step {step}: {} vs marker {}",
                        pts[3 * k + c],
                        p[c]
                    );
                    assert!(
                        (vel[3 * k + c] - v[c]).abs() < 1e-10 * vs,
                        "{f}: velocity of node {n} at step {step}: {} vs marker {}",
                        vel[3 * k + c],
                        v[c]
                    );
                    if f != "linear" {
                        assert!(
                            (ul[3 * k + c] - l[c]).abs() < 1e-12,
                            "{f}: displacement_local of node {n} at step {step}: {} vs marker {}",
                            ul[3 * k + c],
                            l[c]
                        );
                    }
                }
            }
        }
        println!("{f}: {} points, max |u| {max_u:.3e} m", nodes.len());
        assert!(max_u > 1e-7, "{f}: the block deformed ({max_u:.2e} m)");
    }
}

#[test]
fn ffrf_with_all_modes_and_ffrf_full_draw_the_same_surface() {
    let py = python();
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(
        dir.path(),
        291,
        vec![FormulationKind::Ffrf, FormulationKind::FfrfFull],
    );
    let full = run_and_read(py.as_deref(), dir.path(), "ffrf-full", &file, None);
    let reduced = run_and_read(py.as_deref(), dir.path(), "ffrf", &file, Some(291));
    let (Some(full), Some(reduced)) = (full, reduced) else {
        return;
    };
    let mut worst = [0.0f64; 4];
    for step in (0..=N_STEPS).step_by(EVERY) {
        let (a, b) = (frame(&full, step), frame(&reduced, step));
        assert_eq!(a["cells"], b["cells"], "the same triangles");
        let pairs = [
            (floats(&a["points"]), floats(&b["points"])),
            (
                floats(&a["point_data"]["displacement"]),
                floats(&b["point_data"]["displacement"]),
            ),
            (
                floats(&a["point_data"]["displacement_local"]),
                floats(&b["point_data"]["displacement_local"]),
            ),
            (
                floats(&a["point_data"]["velocity"]),
                floats(&b["point_data"]["velocity"]),
            ),
        ];
        for (w, (x, y)) in worst.iter_mut().zip(&pairs) {
            assert_eq!(x.len(), y.len());
            *w = x.iter().zip(y).fold(*w, |m, (p, q)| m.max((p - q).abs()));
        }
    }
    println!(
        "ffrf (291 modes) vs ffrf-full: points {:.2e} m, displacement {:.2e} m, \
         displacement_local {:.2e} m, velocity {:.2e} m/s",
        worst[0], worst[1], worst[2], worst[3]
    );
    for (w, what) in worst
        .iter()
        .zip(["points", "displacement", "displacement_local", "velocity"])
    {
        assert!(*w < 1e-9, "{what} differ by {w:.3e}");
    }
}
