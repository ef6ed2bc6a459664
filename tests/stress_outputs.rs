//! The runtime's `stress`, `von_mises`, `principal_stress` and `strain` outputs
//! (docs/theory.md §13.7, §13.8) on the small hex8 block (`data/meshes/block_hex8.msh`, 99 nodes,
//! 1 × 0.1 × 0.1 m steel):
//!
//! - uniform tension: the free block pulled by F = 1e5 N at its RBE3 `right` interface and
//!   −F at `left` (area weights = the consistent loads of the uniform quad4 faces, so the FE
//!   solution is exactly uniform), the load ramped over 20 ms and held: σxx = F/A at every node
//!   and the other components zero, von Mises F/A, principal stresses (F/A, 0, 0), strains
//!   (σ/E, −νσ/E, −νσ/E, 0, 0, 0), for ffrf, ffrf-lumped and fncf (free-free modes + static
//!   modes of both faces), ffrf-full, acf, linear and gcms (measured: within 3.4e-10 of F/A, ffrf-lumped; the others 9e-11);
//! - reduced ffrf with the complete Craig–Bampton basis (every fixed-interface mode, frame on
//!   `left`) equals ffrf-full at every node of a hinged block swinging under gravity and a tip
//!   load, to 1e-9 of the peak stress (measured 3.1e-10, the Newton tolerance's level);
//! - acf (best-fit polar frame, `left` face not rigid) and ffrf-full (frame attached to the
//!   rigid RBE2 `left`) agree on the same swing away from the hinge (x ≥ 0.3 m) to 2e-3 of the
//!   peak (measured 4.1e-4);
//! - an output on one node plans only that node's element patch;
//! - clear errors: a body file without stress data names the file and `--stress-modes`; a
//!   rigid body has no stress.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

const E: f64 = 2.1e11;
const NU: f64 = 0.3;
const FORCE: f64 = 1e5;
const AREA: f64 = 0.01;

fn mesh() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/meshes/block_hex8.msh")
}

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").expect("steel"))
}

/// Outputs of one run: name → (columns, rows).
type Tables = Vec<(String, Vec<String>, Vec<Vec<f64>>)>;

fn run(dir: &Path, text: &str) -> Tables {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    r.recorder
        .outputs()
        .map(|(spec, values)| {
            let k = spec.columns.len();
            (
                spec.name.clone(),
                spec.columns.clone(),
                values.chunks(k).map(|c| c.to_vec()).collect(),
            )
        })
        .collect()
}

fn build_error(dir: &Path, text: &str) -> String {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    match flexbody_runtime::scene::build(&scene) {
        Ok(_) => panic!("the scene was built"),
        Err(e) => e.to_string(),
    }
}

fn last<'a>(t: &'a Tables, name: &str) -> (&'a [String], &'a [f64]) {
    let (_, c, rows) = t.iter().find(|(n, _, _)| n == name).unwrap();
    (c, rows.last().unwrap())
}

fn tension_body(dir: &Path) -> PathBuf {
    let out = dir.join("tension.h5");
    let mut req = ReduceRequest::new(mesh(), &out, 6, steel());
    req.basis = BasisChoice::Free;
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe3),
        ("right".to_string(), InterfaceKind::Rbe3),
    ];
    req.static_modes = vec!["left".to_string(), "right".to_string()];
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::FfrfLumped,
        FormulationKind::Fncf,
        FormulationKind::Gcms,
        FormulationKind::FfrfFull,
        FormulationKind::Acf,
        FormulationKind::Linear,
    ];
    req.stress_modes = true;
    reduce(&req, &Silent).expect("reduce");
    out
}

fn tension_scene(file: &Path, formulation: &str) -> String {
    format!(
        "[simulation]\nend_time = 0.05\nstep = 1e-3\nrho_inf = 0.5\ngravity = [0.0, 0.0, 0.0]\nintegrator = \"generalized-alpha\"\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"{formulation}\"\nfile = {file:?}\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm:right\"\ntable = [[0.0, 0.0, 0.0, 0.0], [0.02, {FORCE}, 0.0, 0.0]]\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm:left\"\ntable = [[0.0, 0.0, 0.0, 0.0], [0.02, -{FORCE}, 0.0, 0.0]]\n\n\
         [[output]]\nname = \"s\"\nat = \"arm\"\nquantity = \"stress\"\n\n\
         [[output]]\nname = \"vm\"\nat = \"arm:top\"\nquantity = \"von_mises\"\n\n\
         [[output]]\nname = \"p\"\nat = \"arm#53\"\nquantity = \"principal_stress\"\n\n\
         [[output]]\nname = \"e\"\nat = [\"arm#53\", \"arm#0\"]\nquantity = \"strain\"\n",
        file = file.display().to_string()
    )
}

#[test]
fn uniform_tension_gives_f_over_a_at_every_node_in_every_formulation() {
    let dir = tempfile::tempdir().unwrap();
    let file = tension_body(dir.path());
    let s0 = FORCE / AREA;
    let eps = s0 / E;
    for formulation in [
        "ffrf",
        "ffrf-lumped",
        "fncf",
        "ffrf-full",
        "acf",
        "linear",
        "gcms",
    ] {
        let t = run(dir.path(), &tension_scene(&file, formulation));
        let (cols, s) = last(&t, "s");
        assert_eq!(cols.len(), 6 * 99);
        assert_eq!(
            &cols[..6],
            ["n0.sxx", "n0.syy", "n0.szz", "n0.syz", "n0.sxz", "n0.sxy"]
        );
        let mut worst = 0.0f64;
        for node in s.chunks(6) {
            worst = worst.max((node[0] - s0).abs());
            for v in &node[1..] {
                worst = worst.max(v.abs());
            }
        }
        let (vm_cols, vm) = last(&t, "vm");
        assert!(vm_cols.iter().all(|c| c.ends_with(".von_mises")));
        let vm_err = vm.iter().fold(0.0f64, |a, v| a.max((v - s0).abs()));
        let (p_cols, p) = last(&t, "p");
        assert_eq!(p_cols, ["n53.s1", "n53.s2", "n53.s3"]);
        let p_err = (p[0] - s0).abs().max(p[1].abs()).max(p[2].abs());
        let (e_cols, e) = last(&t, "e");
        assert_eq!(
            &e_cols[..6],
            ["n53.exx", "n53.eyy", "n53.ezz", "n53.gyz", "n53.gxz", "n53.gxy"]
        );
        let want = [eps, -NU * eps, -NU * eps, 0.0, 0.0, 0.0];
        let e_err = e
            .iter()
            .enumerate()
            .fold(0.0f64, |a, (k, v)| a.max((v - want[k % 6]).abs()));
        eprintln!(
            "{formulation}: max |sigma - F/A e_xx| / (F/A) {:.3e}, von Mises {:.3e}, principal {:.3e}, strain {:.3e}",
            worst / s0,
            vm_err / s0,
            p_err / s0,
            e_err / eps
        );
        assert!(
            worst < 1e-6 * s0,
            "{formulation}: stress off by {worst:.3e} Pa"
        );
        assert!(
            vm_err < 1e-6 * s0 && p_err < 1e-6 * s0,
            "{formulation}: {vm_err:.3e} {p_err:.3e}"
        );
        assert!(
            e_err < 1e-6 * eps,
            "{formulation}: strain off by {e_err:.3e}"
        );
    }
}

fn cb_body(dir: &Path) -> PathBuf {
    let out = dir.join("cb.h5");
    // every fixed-interface mode: 90 free nodes × 3
    let mut req = ReduceRequest::new(mesh(), &out, 270, steel());
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::FfrfFull,
        FormulationKind::Acf,
    ];
    req.stress_modes = true;
    reduce(&req, &Silent).expect("reduce");
    out
}

fn swing_scene(file: &Path, formulation: &str, output_at: &str) -> String {
    format!(
        "[simulation]\nend_time = 0.03\nstep = 1e-3\ngravity = [0.0, -9.81, 0.0]\nintegrator = \"generalized-alpha\"\n\n\
         [simulation.newton]\ntolerance = 1e-12\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"{formulation}\"\nfile = {file:?}\n\n\
         [[joint]]\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n\n\
         [[force]]\nkind = \"point\"\nat = \"arm#53\"\ntable = [[0.0, 0.0, 0.0, 0.0], [0.01, 0.0, -2000.0, 0.0]]\n\n\
         [[output]]\nname = \"s\"\nat = {output_at:?}\nquantity = \"stress\"\n",
        file = file.display().to_string()
    )
}

/// max over rows and the columns of the nodes `keep` of |a − b|, and max |b| there.
fn difference(a: &Tables, b: &Tables, keep: &dyn Fn(usize) -> bool) -> (f64, f64) {
    let (_, cols, ra) = &a[0];
    let (_, _, rb) = &b[0];
    assert_eq!(ra.len(), rb.len());
    let node = |c: &str| -> usize { c[1..c.find('.').unwrap()].parse().unwrap() };
    let mut d = 0.0f64;
    let mut peak = 0.0f64;
    for (x, y) in ra.iter().zip(rb) {
        for ((p, q), c) in x.iter().zip(y).zip(cols) {
            if keep(node(c)) {
                d = d.max((p - q).abs());
                peak = peak.max(q.abs());
            }
        }
    }
    (d, peak)
}

#[test]
fn complete_ffrf_equals_ffrf_full_and_acf_agrees_to_the_frame_difference() {
    let dir = tempfile::tempdir().unwrap();
    let file = cb_body(dir.path());
    let full = run(dir.path(), &swing_scene(&file, "ffrf-full", "arm"));
    let ffrf = run(dir.path(), &swing_scene(&file, "ffrf", "arm"));
    let acf = run(dir.path(), &swing_scene(&file, "acf", "arm"));
    let (d, peak) = difference(&ffrf, &full, &|_| true);
    // ACF does not make the `left` face rigid as ffrf-full does for its RBE2 interface: the
    // two models differ near the hinge; compared away from it (x ≥ 0.3 m)
    let nodes = flexbody_io::body::BodyReader::open(&file)
        .unwrap()
        .mesh()
        .unwrap()
        .nodes;
    let far = |i: usize| nodes[i][0] >= 0.3;
    let (da, peak_far) = difference(&acf, &full, &far);
    eprintln!(
        "peak stress {peak:.4e} Pa; ffrf (complete basis) - ffrf-full {:.3e} of the peak; \
         acf - ffrf-full at x >= 0.3 m {:.3e} of the peak there ({peak_far:.4e} Pa)",
        d / peak,
        da / peak_far
    );
    assert!(
        peak > 1e6,
        "the load stresses the block: peak {peak:.3e} Pa"
    );
    assert!(
        d < 1e-9 * peak,
        "ffrf with every mode differs from ffrf-full by {:.3e} of the peak",
        d / peak
    );
    // measured 4.1e-4: the frames (best-fit polar against attached to `left`) and the rigid
    // face's reach
    assert!(
        da < 2e-3 * peak_far,
        "acf differs from ffrf-full by {:.3e} of the peak",
        da / peak_far
    );

    // one node: its own columns, equal to that node's columns of the whole-body output
    let one = run(dir.path(), &swing_scene(&file, "ffrf-full", "arm#20"));
    let (_, cols, rows) = &one[0];
    assert_eq!(cols.len(), 6);
    let (_, all_cols, all_rows) = &full[0];
    let at = all_cols.iter().position(|c| c == "n20.sxx").unwrap();
    for (r, a) in rows.iter().zip(all_rows) {
        for c in 0..6 {
            assert!((r[c] - a[at + c]).abs() <= 1e-12 * peak);
        }
    }
}

#[test]
fn stress_without_stress_data_or_on_a_rigid_body_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plain.h5");
    let mut req = ReduceRequest::new(mesh(), &out, 6, steel());
    req.basis = BasisChoice::Free;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).expect("reduce");
    for (formulation, what) in [
        ("ffrf", "no stress data"),
        ("ffrf-full", "no stress-recovery operator"),
    ] {
        let msg = build_error(dir.path(), &swing_scene(&out, formulation, "arm#20"));
        eprintln!("{msg}");
        assert!(
            msg.contains("plain.h5") && msg.contains(what) && msg.contains("--stress-modes"),
            "{msg}"
        );
    }
    let msg = build_error(dir.path(), &swing_scene(&out, "rigid", "arm#20"));
    assert!(msg.contains("is rigid and has no stress"), "{msg}");
}
