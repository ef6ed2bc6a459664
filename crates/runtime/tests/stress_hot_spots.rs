//! Hot spots and stress in the animation, on the small hex8 block (`data/meshes/block_hex8.msh`,
//! 99 nodes, 1 × 0.1 × 0.1 m steel) hinged at `left` and swinging under gravity and a tip load:
//!
//! - `max_von_mises` at the whole body equals, at every step, the brute-force maximum over the
//!   whole-body `von_mises` output of the same run (value, node, the node's mesh position), and
//!   the run's hot-spot table (`/summary/hot_spots/<output>`, written and read back) lists the
//!   nodes of largest peak over the run, with their peak and its first time, as a brute-force
//!   per-node maximum over that output's rows gives them — for a reduced body with stress modes
//!   (`ffrf`) and a full-order body with the recovery operator (`ffrf-full`);
//! - `--vtu` frames of a body with stress data carry `von_mises` and `stress` point data equal
//!   to the `von_mises` and `stress` outputs at that step (read back with meshio; the tensor in
//!   VTK's order xx yy zz xy yz xz), and frames of a body without stress data carry neither;
//! - a few nodes read only their rows of `/stress_recovery` (hyperslabs), equal to the rows of
//!   the whole operators;
//! - `hot_spots` = 0 is refused naming the key;
//! - the node-major packed evaluation of a modal body (docs/theory.md §13.12) equals the plain
//!   sum Σⱼ σⱼ(i) ζⱼ over `/stress/modes` at every recorded row, to 1e-12 of the peak, for
//!   `stress`, `von_mises`, `principal_stress`, `max_von_mises`, and the strain E Ψ ζ from
//!   `/stress_recovery` and `/modes/basis`.
//!
//! The VTU part needs Python with meshio (`$FLEXBODY_PYTHON`, else the workspace venv); without
//! it that part prints a notice and is skipped, unless `FLEXBODY_REQUIRE_PYTHON=1`.

use crate::support;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::animation::Animation;
use support::{floats, python, read_folder, workspace_root};

const N_STEPS: usize = 30;
const EVERY: usize = 10;
const HOT_SPOTS: usize = 4;

fn body_file(dir: &Path, name: &str, stress: bool) -> PathBuf {
    let out = dir.join(name);
    let mut req = ReduceRequest::new(
        workspace_root().join("data/meshes/block_hex8.msh"),
        &out,
        12,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    req.stress_modes = stress;
    reduce(&req, &Silent).expect("reduce");
    out
}

fn scene_text(file: &Path, formulation: &str, outputs: &str) -> String {
    format!(
        "[simulation]\nend_time = {end}\nstep = 1e-3\ngravity = [0.0, -9.81, 0.0]\nintegrator = \"generalized-alpha\"\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"{formulation}\"\nfile = {file:?}\n\n\
         [[joint]]\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm#53\"\ntable = [[0.0, 0.0, 0.0, 0.0], [0.01, 0.0, -2000.0, 1000.0], [0.02, 0.0, 500.0, 0.0]]\n\n\
         {outputs}",
        end = N_STEPS as f64 * 1e-3,
        file = file.display().to_string()
    )
}

const OUTPUTS: &str = "[[output]]\nname = \"vm\"\nat = \"arm\"\nquantity = \"von_mises\"\n\n\
     [[output]]\nname = \"s\"\nat = \"arm\"\nquantity = \"stress\"\n\n\
     [[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\nhot_spots = 4\n";

/// A run of `text` (scene file in `dir`), animated into `vtu` if given.
fn run(dir: &Path, text: &str, vtu: Option<&Path>) -> flexbody_runtime::run::RunResult {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    match vtu {
        None => flexbody_runtime::run::run(&built, "scene", &mut |_| {}),
        Some(dir) => {
            let mut anim = Animation::new(&scene, &built.system, dir, EVERY).unwrap();
            let r =
                flexbody_runtime::run::run_with(&built, "scene", &mut |_| {}, &mut |s, st, k| {
                    anim.observe(s, st, k)
                });
            assert_eq!(anim.finish().unwrap(), N_STEPS / EVERY + 1);
            r
        }
    }
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Rows of output `name`: (columns, rows).
fn rows(r: &flexbody_runtime::run::RunResult, name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let (spec, values) = r.recorder.outputs().find(|(s, _)| s.name == name).unwrap();
    let w = spec.columns.len();
    (
        spec.columns.clone(),
        values.chunks(w).map(|c| c.to_vec()).collect(),
    )
}

/// Mesh node of each `n<i>.<c>` column group.
fn column_nodes(cols: &[String], per_node: usize) -> Vec<usize> {
    cols.iter()
        .step_by(per_node)
        .map(|c| c[1..c.find('.').unwrap()].parse().unwrap())
        .collect()
}

#[test]
fn peak_von_mises_and_hot_spots_equal_a_brute_force_maximum() {
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path(), "cb.h5", true);
    let mesh = BodyReader::open(&file).unwrap().mesh().unwrap().nodes;
    for formulation in ["ffrf", "ffrf-full"] {
        let r = run(dir.path(), &scene_text(&file, formulation, OUTPUTS), None);
        let (vm_cols, vm) = rows(&r, "vm");
        let nodes = column_nodes(&vm_cols, 1);
        assert_eq!(nodes.len(), 99);
        let (peak_cols, peak) = rows(&r, "peak");
        assert_eq!(peak_cols, ["value", "node", "x", "y", "z"]);
        assert_eq!(peak.len(), N_STEPS + 1);
        let times = r.recorder.times().to_vec();
        // every step: the largest von Mises stress of the body, where it is
        for (k, (p, v)) in peak.iter().zip(&vm).enumerate() {
            let (at, max) =
                v.iter().enumerate().fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, &x)| if x > b.1 { (i, x) } else { b },
                );
            let node = nodes[at];
            assert_eq!(p[0], max, "{formulation} step {k}: value");
            assert_eq!(p[1], node as f64, "{formulation} step {k}: node");
            assert_eq!(&p[2..], &mesh[node][..], "{formulation} step {k}: position");
        }
        assert!(peak[N_STEPS][0] > 1e5, "the load stresses the block");
        // the hot spots: per-node peak over the run and its first time, largest first
        let mut per_node: Vec<(usize, f64, f64)> = (0..nodes.len())
            .map(|i| {
                let (k, m) = vm
                    .iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |b, (k, row)| {
                        if row[i] > b.1 {
                            (k, row[i])
                        } else {
                            b
                        }
                    });
                (nodes[i], m, times[k])
            })
            .collect();
        per_node.sort_by(|a, b| b.1.total_cmp(&a.1));
        let tables = &r.summary.hot_spots;
        assert_eq!(tables.len(), 1);
        assert_eq!(
            (tables[0].output.as_str(), tables[0].at.as_str()),
            ("peak", "arm")
        );
        assert_eq!(tables[0].rows.len(), HOT_SPOTS);
        for (got, want) in tables[0].rows.iter().zip(&per_node) {
            assert_eq!((got.node, got.peak, got.time), *want, "{formulation}");
            assert_eq!(got.position, mesh[got.node]);
        }
        let largest = peak.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            tables[0].rows[0].peak, largest,
            "the first hot spot is the run's peak"
        );
        eprintln!("{formulation}: hot spots {:?}", tables[0].rows);
        // written into /summary and read back
        let h5 = dir.path().join(format!("{formulation}.results.h5"));
        flexbody_io::results::write_hdf5(&h5, &r.recorder, &r.summary).unwrap();
        let back = flexbody_io::results::read_results(&h5).unwrap();
        assert_eq!(back.summary.hot_spots, r.summary.hot_spots);
    }
}

#[test]
fn vtu_frames_carry_the_stress_outputs_of_their_step() {
    let dir = tempfile::tempdir().unwrap();
    let py = python();
    let with = body_file(dir.path(), "cb.h5", true);
    let without = body_file(dir.path(), "plain.h5", false);
    for formulation in ["ffrf", "ffrf-full"] {
        let vtu = dir.path().join(format!("{formulation}-vtu"));
        let r = run(
            dir.path(),
            &scene_text(&with, formulation, OUTPUTS),
            Some(&vtu),
        );
        let plain_vtu = dir.path().join(format!("{formulation}-plain"));
        let outputs = "[[output]]\nname = \"tip\"\nat = \"arm#53\"\nquantity = \"position\"\n";
        run(
            dir.path(),
            &scene_text(&without, formulation, outputs),
            Some(&plain_vtu),
        );
        let Some(py) = &py else { continue };
        let (vm_cols, vm) = rows(&r, "vm");
        let (s_cols, s) = rows(&r, "s");
        let vm_nodes = column_nodes(&vm_cols, 1);
        let s_nodes = column_nodes(&s_cols, 6);
        let surface = BodyReader::open(&with).unwrap().mesh().unwrap().surface;
        let read = read_folder(py, &vtu);
        let peak = vm.iter().flatten().fold(0.0f64, |a, &b| a.max(b));
        let mut worst = 0.0f64;
        for step in (0..=N_STEPS).step_by(EVERY) {
            let frame = &read["vtu"][format!("arm_{step:06}.vtu")];
            let point_node = point_nodes(frame, &surface);
            let data = &frame["point_data"];
            let vm_pts = floats(&data["von_mises"]);
            let s_pts = floats(&data["stress"]);
            assert_eq!(vm_pts.len(), point_node.len());
            assert_eq!(s_pts.len(), 6 * point_node.len());
            for (p, &n) in point_node.iter().enumerate() {
                let i = vm_nodes.iter().position(|&m| m == n).unwrap();
                worst = worst.max((vm_pts[p] - vm[step][i]).abs());
                let j = s_nodes.iter().position(|&m| m == n).unwrap();
                let v = &s[step][6 * j..6 * j + 6];
                // VTK order xx yy zz xy yz xz from the Voigt order xx yy zz yz xz xy
                let want = [v[0], v[1], v[2], v[5], v[3], v[4]];
                for c in 0..6 {
                    worst = worst.max((s_pts[6 * p + c] - want[c]).abs());
                }
            }
        }
        eprintln!(
            "{formulation}: largest |VTU point data - output| {worst:.3e} Pa (peak {peak:.3e} Pa)"
        );
        assert!(peak > 1e5);
        assert!(worst <= 1e-12 * peak, "{formulation}: {worst:.3e} Pa");
        // a body without stress data: no stress point data
        let plain = read_folder(py, &plain_vtu);
        let frame = &plain["vtu"][format!("arm_{:06}.vtu", EVERY)];
        let names: BTreeSet<&str> = frame["point_data"]
            .as_object()
            .unwrap()
            .keys()
            .map(|k| k.as_str())
            .collect();
        assert_eq!(
            names,
            BTreeSet::from(["displacement", "displacement_local", "velocity"]),
            "{formulation}"
        );
    }
}

/// Mesh node of every point of a frame (read off its triangles against `/mesh/surface`).
fn point_nodes(frame: &serde_json::Value, surface: &[[u32; 3]]) -> Vec<usize> {
    let tris = frame["cells"][0][1].as_array().unwrap();
    assert_eq!(tris.len(), surface.len());
    let n = frame["points"].as_array().unwrap().len();
    let mut node_of = vec![usize::MAX; n];
    for (t, s) in tris.iter().zip(surface) {
        for (k, &m) in t.as_array().unwrap().iter().zip(s) {
            node_of[k.as_u64().unwrap() as usize] = m as usize;
        }
    }
    assert!(node_of.iter().all(|&m| m != usize::MAX));
    node_of
}

#[test]
fn a_few_nodes_read_only_their_rows_of_the_recovery_operators() {
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path(), "cb.h5", true);
    let reader = BodyReader::open(&file).unwrap();
    let full = reader.stress_recovery().unwrap().unwrap();
    // 4 of 99 nodes: hyperslab reads; 40: one read of the whole operators
    for nodes in [vec![53, 0, 20, 98], (0..40).rev().collect::<Vec<usize>>()] {
        let rows = reader.stress_recovery_rows(&nodes).unwrap().unwrap();
        assert_eq!(
            rows.stress,
            flexbody_io::body::node_rows(&full.stress, &nodes)
        );
        assert_eq!(
            rows.strain,
            flexbody_io::body::node_rows(&full.strain, &nodes)
        );
    }
    let e = reader
        .stress_recovery_rows(&[3, 99])
        .unwrap_err()
        .to_string();
    assert!(e.contains("has no node 99: node indices are 0 … 98"), "{e}");
    // the stress-mode rows likewise, node-major as the runtime packs them
    let modes = reader.stress().unwrap().unwrap();
    let k = 5;
    for nodes in [vec![53, 0, 20, 98], (0..40).rev().collect::<Vec<usize>>()] {
        let rows = reader.stress_mode_rows(&nodes, k).unwrap().unwrap();
        let want: Vec<f64> = nodes
            .iter()
            .flat_map(|&i| (0..6 * k).map(move |jc| (i, jc)))
            .map(|(i, jc)| modes.at(i, jc / 6, jc % 6))
            .collect();
        assert_eq!(rows, want);
    }
    assert_eq!(reader.stress_mode_count().unwrap(), Some(modes.n_modes));
    let e = reader
        .stress_mode_rows(&[3, 99], k)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/stress/modes") && e.contains("has no node 99: node indices are 0 … 98"),
        "{e}"
    );
    let e = reader
        .stress_mode_rows(&[3], modes.n_modes + 1)
        .unwrap_err()
        .to_string();
    let want = format!(
        "has {} modes; {} were asked for",
        modes.n_modes,
        modes.n_modes + 1
    );
    assert!(e.contains("/stress/modes") && e.contains(&want), "{e}");
    let plain = body_file(dir.path(), "plain.h5", false);
    let plain = BodyReader::open(&plain).unwrap();
    assert_eq!(plain.stress_mode_count().unwrap(), None);
    assert_eq!(plain.stress_mode_rows(&[3], k).unwrap(), None);
}

#[test]
fn hot_spots_zero_or_on_another_quantity_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("none.h5");
    for (outputs, want) in [
        (
            "[[output]]\nname = \"peak\"\nat = \"arm\"\nquantity = \"max_von_mises\"\nhot_spots = 0\n",
            "`hot_spots` must be an integer ≥ 1",
        ),
        (
            "[[output]]\nname = \"vm\"\nat = \"arm\"\nquantity = \"von_mises\"\nhot_spots = 3\n",
            "`hot_spots` does not apply to a von_mises output",
        ),
    ] {
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, scene_text(&file, "ffrf", outputs)).unwrap();
        let msg = flexbody_io::scene::load_scene(&path).unwrap_err().to_string();
        eprintln!("{msg}");
        assert!(msg.contains(want) && msg.contains("scene.toml:"), "{msg}");
    }
}

/// The packed modal evaluation against the stress modes (and E Ψ) summed plainly from the body
/// file at every recorded row of a loaded swing: 99 nodes, so the four-node, two-node and
/// single-node passes of the kernel all run.
#[test]
fn modal_outputs_equal_the_stress_modes_times_the_coordinates() {
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path(), "cb.h5", true);
    let outputs = format!(
        "{OUTPUTS}\n[[output]]\nname = \"p\"\nat = \"arm\"\nquantity = \"principal_stress\"\n\n\
         [[output]]\nname = \"e\"\nat = \"arm\"\nquantity = \"strain\"\n\n\
         [[output]]\nname = \"z\"\nat = \"arm\"\nquantity = \"modal_coordinates\"\n"
    );
    let r = run(dir.path(), &scene_text(&file, "ffrf", &outputs), None);
    let reader = BodyReader::open(&file).unwrap();
    let modes = reader.stress().unwrap().unwrap();
    let strain = reader.stress_recovery().unwrap().unwrap().strain;
    let (_, z) = rows(&r, "z");
    let m = z[0].len();
    let psi = reader.leading_modes(m).unwrap().basis;
    let (s_cols, s) = rows(&r, "s");
    let nodes = column_nodes(&s_cols, 6);
    let (_, vm) = rows(&r, "vm");
    let (_, p) = rows(&r, "p");
    let (_, e) = rows(&r, "e");
    let (_, peak) = rows(&r, "peak");
    // the plain sums at every row: σ(i) = Σⱼ σⱼ(i) ζⱼ and ε = E (Ψ ζ)
    let sigma: Vec<Vec<[f64; 6]>> = z
        .iter()
        .map(|zeta| {
            let at = |i: usize| {
                std::array::from_fn(|c| (0..m).map(|j| modes.at(i, j, c) * zeta[j]).sum())
            };
            nodes.iter().map(|&i| at(i)).collect()
        })
        .collect();
    let eps: Vec<Vec<f64>> = z
        .iter()
        .map(|zeta| {
            let u: Vec<f64> = psi
                .chunks(m)
                .map(|row| row.iter().zip(zeta).map(|(a, b)| a * b).sum())
                .collect();
            (0..strain.nrows)
                .map(|r| {
                    (strain.indptr[r]..strain.indptr[r + 1])
                        .map(|k| strain.data[k] * u[strain.indices[k]])
                        .sum()
                })
                .collect()
        })
        .collect();
    let max_abs = |rows: &mut dyn Iterator<Item = f64>| rows.fold(0.0f64, |a, x| a.max(x.abs()));
    let s_peak = max_abs(&mut sigma.iter().flatten().flatten().copied());
    let e_peak = max_abs(&mut eps.iter().flatten().copied());
    assert!(s_peak > 1e5 && e_peak > 1e-7, "the load strains the block");
    let (tol, e_tol) = (1e-12 * s_peak, 1e-12 * e_peak);
    for t in 0..z.len() {
        let mut best = (0, f64::NEG_INFINITY);
        for (k, &i) in nodes.iter().enumerate() {
            let want = &sigma[t][k];
            for c in 0..6 {
                assert!(
                    (s[t][6 * k + c] - want[c]).abs() <= tol,
                    "row {t} node {i} stress {c}"
                );
                let want_e = eps[t][6 * i + c];
                assert!(
                    (e[t][6 * k + c] - want_e).abs() <= e_tol,
                    "row {t} node {i} strain {c}"
                );
            }
            let want_vm = flexbody_runtime::stress::von_mises(want);
            assert!(
                (vm[t][k] - want_vm).abs() <= tol,
                "row {t} node {i} von Mises"
            );
            let want_p = flexbody_runtime::stress::principal_stresses(want);
            for c in 0..3 {
                assert!(
                    (p[t][3 * k + c] - want_p[c]).abs() <= tol,
                    "row {t} node {i} s{c}"
                );
            }
            if want_vm > best.1 {
                best = (i, want_vm);
            }
        }
        assert!((peak[t][0] - best.1).abs() <= tol, "row {t}: peak value");
        let at = nodes.iter().position(|&i| i as f64 == peak[t][1]).unwrap();
        let vm_there = flexbody_runtime::stress::von_mises(&sigma[t][at]);
        assert!((vm_there - best.1).abs() <= tol, "row {t}: the peak's node");
    }
}

/// Largest |Δ| / peak |σ| of `single` against `double` over all rows, after checking each
/// value against its bound `bound(t, col)`.
fn single_error(
    what: &str,
    single: &[Vec<f64>],
    double: &[Vec<f64>],
    bound: &dyn Fn(usize, usize) -> f64,
) -> f64 {
    let peak = double.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    let mut worst = 0.0f64;
    for (t, (rs, rd)) in single.iter().zip(double).enumerate() {
        for (col, (a, b)) in rs.iter().zip(rd).enumerate() {
            let d = (a - b).abs();
            assert!(
                d <= bound(t, col),
                "{what} row {t} column {col}: |Δ| = {d:e} above the bound {:e}",
                bound(t, col)
            );
            worst = worst.max(d / peak);
        }
    }
    worst
}

#[test]
fn single_precision_rows_stay_within_their_bound_and_double_is_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path(), "cb.h5", true);
    let reader = BodyReader::open(&file).unwrap();
    let modes = reader.stress().unwrap().unwrap();
    let recovery = reader.stress_recovery().unwrap().unwrap().stress;
    let u24 = 2f64.powi(-24);
    let u53 = 2f64.powi(-53);
    let outputs = "[[output]]\nname = \"s\"\nat = \"arm\"\nquantity = \"stress\"\n\n\
         [[output]]\nname = \"sd\"\nat = \"arm\"\nquantity = \"stress\"\nstress_precision = \"double\"\n\n\
         [[output]]\nname = \"ss\"\nat = \"arm\"\nquantity = \"stress\"\nstress_precision = \"single\"\n\n\
         [[output]]\nname = \"vm\"\nat = \"arm\"\nquantity = \"von_mises\"\n\n\
         [[output]]\nname = \"vms\"\nat = \"arm\"\nquantity = \"von_mises\"\nstress_precision = \"single\"\n\n\
         [[output]]\nname = \"u\"\nat = \"arm\"\nquantity = \"nodal_displacements\"\nframe = \"body\"\n";
    // ffrf: rows σ_j(i) of /stress/modes, coordinates ζ
    let modal = format!(
        "{outputs}\n[[output]]\nname = \"z\"\nat = \"arm\"\nquantity = \"modal_coordinates\"\n"
    );
    let r = run(dir.path(), &scene_text(&file, "ffrf", &modal), None);
    let ((cols, s), (_, sd), (_, ss)) = (rows(&r, "s"), rows(&r, "sd"), rows(&r, "ss"));
    let (_, z) = rows(&r, "z");
    let m = z[0].len();
    assert_eq!(s, sd, "the default is double precision");
    for (a, b) in s.iter().flatten().zip(sd.iter().flatten()) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    let nodes = column_nodes(&cols, 6);
    // f32 rows, f32 coordinates, f32 sums (docs/theory.md §13.14):
    // (2u + u² + (1 + u)² γ_m(u) + γ_m(2⁻⁵³)) Σⱼ|σⱼ ζⱼ|, u = 2⁻²⁴, γ_m(u) = m u / (1 − m u)
    let gamma = |u: f64| m as f64 * u / (1.0 - m as f64 * u);
    let factor = 2.0 * u24 + u24 * u24 + (1.0 + u24).powi(2) * gamma(u24) + gamma(u53);
    let modal_bound = |t: usize, col: usize| {
        let (i, c) = (nodes[col / 6], col % 6);
        let sum: f64 = (0..m).map(|j| (modes.at(i, j, c) * z[t][j]).abs()).sum();
        factor * sum
    };
    let e_ffrf = single_error("ffrf stress", &ss, &s, &modal_bound);
    // von Mises is a seminorm of σ: |Δσ_vM| ≤ √3 ‖Δσ‖₂ (docs/theory.md §13.14)
    let (_, vm) = rows(&r, "vm");
    let (_, vms) = rows(&r, "vms");
    let vm_bound = |t: usize, k: usize| {
        let b2: f64 = (0..6).map(|c| modal_bound(t, 6 * k + c).powi(2)).sum();
        3f64.sqrt() * b2.sqrt() * (1.0 + 1e-12)
    };
    let e_vm = single_error("ffrf von_mises", &vms, &vm, &vm_bound);
    // ffrf-full: rows of S on the nodal displacements in body axes
    let r = run(dir.path(), &scene_text(&file, "ffrf-full", outputs), None);
    let ((_, s), (_, sd), (_, ss)) = (rows(&r, "s"), rows(&r, "sd"), rows(&r, "ss"));
    let (_, u) = rows(&r, "u");
    assert_eq!(s, sd, "the default is double precision");
    // the single path sums S̃ (u − u_ref), u_ref the displacement of the node's first entry
    // (docs/theory.md §13.14): the bound there with d = u − u_ref
    let nodal_bound = |t: usize, col: usize| {
        let i = nodes[col / 6];
        let first = (6 * i..6 * i + 6)
            .find(|&r| recovery.indptr[r + 1] > recovery.indptr[r])
            .unwrap();
        let reference = recovery.indices[recovery.indptr[first]] / 3;
        let row = 6 * i + col % 6;
        let span = recovery.indptr[row]..recovery.indptr[row + 1];
        let n = span.len() as f64;
        let (mut shifted, mut plain, mut leak) = (0.0, 0.0, 0.0);
        for e in span {
            let (a, c) = (recovery.data[e], recovery.indices[e]);
            let r = u[t][3 * reference + c % 3];
            shifted += (a * (u[t][c] - r)).abs();
            plain += (a * u[t][c]).abs();
            leak += a * r;
        }
        (u24 + 2.0 * (n + 1.0) * u53) * shifted + n * u53 * plain * 1.01 + leak.abs()
    };
    let e_full = single_error("ffrf-full stress", &ss, &s, &nodal_bound);
    eprintln!(
        "single-precision rows, max |Δ| / peak: ffrf stress {e_ffrf:.2e}, von Mises {e_vm:.2e}, \
         ffrf-full stress {e_full:.2e}"
    );
    for e in [e_ffrf, e_vm, e_full] {
        assert!(e > 0.0 && e < 1e-5, "{e}");
    }
}

/// Largest |a − b| over two sets of rows, and the largest |b|.
fn deviation(a: &[Vec<f64>], b: &[Vec<f64>]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let mut d = 0.0f64;
    let mut peak = 0.0f64;
    for (ra, rb) in a.iter().zip(b) {
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(rb) {
            d = d.max((x - y).abs());
            peak = peak.max(y.abs());
        }
    }
    (d, peak)
}

/// The batched evaluation (docs/theory.md §13.14) over 150 steps — two full batches of
/// `BATCH_ROWS` rows and a partial one flushed at the end: every stress-like output of a modal
/// body equals the row-by-row evaluation at the same states (`StressProbe::evaluate`, called by
/// the observer after every step) to 1e-12 of its peak, single-precision rows to 1e-5; the
/// hot-spot table is the brute-force per-node maximum over the `von_mises` rows; and the
/// `Simulation` facade gives the same rows read after every step (`latest_row`, as the Python,
/// C and FMU wrappers read them) and after one `run_until`.
#[test]
fn batched_stress_rows_equal_the_row_by_row_evaluation() {
    use flexbody_runtime::scene::OutputSource;
    let steps = 150;
    assert!(steps + 1 > 2 * flexbody_runtime::run::BATCH_ROWS);
    let dir = tempfile::tempdir().unwrap();
    let file = body_file(dir.path(), "cb.h5", true);
    let outputs = format!(
        "{OUTPUTS}\n[[output]]\nname = \"p\"\nat = \"arm\"\nquantity = \"principal_stress\"\n\n\
         [[output]]\nname = \"e\"\nat = \"arm\"\nquantity = \"strain\"\n\n\
         [[output]]\nname = \"ss\"\nat = \"arm\"\nquantity = \"stress\"\nstress_precision = \"single\"\n\n\
         [[output]]\nname = \"vms\"\nat = \"arm\"\nquantity = \"von_mises\"\nstress_precision = \"single\"\n"
    );
    let text = scene_text(&file, "ffrf", &outputs).replace("end_time = 0.03", "end_time = 0.15");
    assert!(text.contains("end_time = 0.15"));
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let mut one_by_one: Vec<Vec<Vec<f64>>> = vec![Vec::new(); built.outputs.len()];
    let r = flexbody_runtime::run::run_with(&built, "scene", &mut |_| {}, &mut |sys, st, _| {
        for (k, o) in built.outputs.iter().enumerate() {
            if let OutputSource::Stress(p) = &o.source {
                one_by_one[k].push(p.evaluate(sys, st.q.as_slice(), st.v.as_slice()));
            }
        }
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    for (k, o) in built.outputs.iter().enumerate() {
        let (_, batched) = rows(&r, &o.name);
        assert_eq!(batched.len(), steps + 1);
        let (d, peak) = if o.name == "peak" {
            // the value; the node may differ only at a tie within round-off
            let value = |rows: &[Vec<f64>]| rows.iter().map(|r| vec![r[0]]).collect::<Vec<_>>();
            deviation(&value(&batched), &value(&one_by_one[k]))
        } else {
            deviation(&batched, &one_by_one[k])
        };
        let tol = if o.name.ends_with('s') && o.name != "s" {
            1e-5
        } else {
            1e-12
        };
        eprintln!(
            "{}: max |batched − row by row| / peak = {:.2e}",
            o.name,
            d / peak
        );
        assert!(
            peak > 0.0 && d <= tol * peak,
            "{}: {d:e} of {peak:e}",
            o.name
        );
    }
    // the hot spots over all 151 rows against the von Mises rows
    let (_, vm) = rows(&r, "vm");
    let times = r.recorder.times();
    let mut per_node: Vec<(usize, f64, f64)> = (0..vm[0].len())
        .map(|i| {
            let (t, x) = vm
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |b, (t, row)| {
                    if row[i] > b.1 {
                        (t, row[i])
                    } else {
                        b
                    }
                });
            (i, x, times[t])
        })
        .collect();
    per_node.sort_by(|a, b| b.1.total_cmp(&a.1));
    let table = &r.summary.hot_spots[0];
    assert_eq!(table.rows.len(), HOT_SPOTS);
    for (got, want) in table.rows.iter().zip(&per_node) {
        assert_eq!((got.node, got.peak, got.time), *want);
    }
    // the facade: one row at a time, and all at once
    let mut sim = flexbody_runtime::simulation::Simulation::from_scene_file(&path).unwrap();
    let (_, s) = rows(&r, "s");
    let (_, s_peak) = deviation(&s, &s);
    for row in s.iter().skip(1) {
        sim.step().unwrap();
        let (d, _) = deviation(
            &[sim.latest_row("s").unwrap().to_vec()],
            std::slice::from_ref(row),
        );
        assert!(d <= 1e-12 * s_peak, "step {}: {d:e}", sim.steps_taken());
    }
    let spots = &sim.summary().hot_spots[0].rows;
    assert_eq!(spots.len(), HOT_SPOTS);
    for (a, b) in spots.iter().zip(&table.rows) {
        assert!((a.node, a.time) == (b.node, b.time) && (a.peak - b.peak).abs() <= 1e-12 * b.peak);
    }
    let mut sim = flexbody_runtime::simulation::Simulation::from_scene_file(&path).unwrap();
    sim.run_until(0.15, &mut |_| {}).unwrap();
    let table_of = sim.output("s").unwrap();
    let all: Vec<Vec<f64>> = (0..table_of.rows())
        .map(|i| table_of.row(i).to_vec())
        .collect();
    let (d, _) = deviation(&all, &s);
    assert!(d <= 1e-12 * s_peak, "run_until: {d:e}");
}
