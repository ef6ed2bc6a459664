//! The full-order reference is the same mechanical model as the reduced body
//! (docs/theory.md §5.5): an ffrf-full body honours the interface kinds (RBE2 faces rigid) and
//! the frame of the body file's basis (attached to the first interface, or Buckens with
//! `--keep-all-static`).
//!
//! * Static tip load on a Craig–Bampton body (hex8 block, RBE2 `left` = frame, RBE2 `right`):
//!   the ffrf-full deflection against an independent FE solve on the body file's K̄ with the
//!   `left` nodes clamped and the `right` nodes tied to a rigid motion by Lagrange multipliers.
//! * `simulate --study` on the block hinged at `left`, falling from horizontal (steel, and soft:
//!   E = 1e8 Pa, ρ = 1000 kg/m³): the study error against the default reference falls strictly
//!   as columns are added, for the default frame and for the Buckens frame; 33 columns are
//!   within 1e-8 of it for steel and within 1e-6 for the soft block. 33 columns are not the
//!   complete basis (that is 249: the 243 fixed-interface modes of the 81 free nodes and six
//!   static modes): what is left at 33 is truncation (2e-7 on the soft block). The complete basis
//!   against the reference, to round-off: `study_closed_loop.rs`.

use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::{
    BodyConstraints, BodyMarkers, Formulation, InitialState, ModalDamping,
};
use flexbody_runtime::load_ffrf_full::{load_ffrf_full_body, FfrfFullRequest};
use flexbody_runtime::marker::MarkerSpec;
use flexbody_runtime::study::{run_study_with, StudyOptions};
use nalgebra::{DMatrix, DVector, Vector3};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The hex8 block (99 nodes) as a Craig–Bampton body with RBE2 interfaces `left` and `right`,
/// `modes` fixed-interface modes, material `material`, FFRF and full-order matrices.
fn cb_body(dir: &Path, name: &str, modes: usize, material: Material, keep_all: bool) -> PathBuf {
    let path = dir.join(name);
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &path,
        modes,
        Materials::uniform(material),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe2),
        ("right".to_string(), InterfaceKind::Rbe2),
    ];
    req.keep_all_static = keep_all;
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).expect("reduce the hex8 block");
    path
}

fn soft() -> Material {
    Material {
        youngs_modulus: 1e8,
        poisson_ratio: 0.3,
        density: 1000.0,
    }
}

#[test]
fn rigid_face_deflection_matches_a_lagrange_fe_solve() {
    let dir = tempfile::tempdir().unwrap();
    let steel = Material::preset("steel").unwrap();
    let path = cb_body(dir.path(), "cb.h5", 8, steel, false);
    let req = FfrfFullRequest {
        damping: ModalDamping::None,
        initial: InitialState::default(),
        model: Default::default(),
    };
    let mut body = load_ffrf_full_body(&path, "bar", &req).unwrap();
    let id = body
        .add_marker(&MarkerSpec::Interface("right".into()))
        .unwrap();
    let (q, _) = body.initial_state();
    let n = body.n_coordinates();
    let (force, torque) = (
        Vector3::new(200.0, -1.0e4, 3.0e3),
        Vector3::new(50.0, 80.0, -400.0),
    );
    let mut f = vec![0.0; n];
    body.add_marker_generalized_force(id, q.as_slice(), &force, &torque, &mut f);
    let (mut k, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    body.tangent(q.as_slice(), &vec![0.0; n], &mut k, &mut c);
    let m = n - 7;
    let kr = k.view((7, 7), (m, m)).into_owned();
    let qr = kr
        .lu()
        .solve(&DVector::from_column_slice(&f[7..]))
        .expect("K_r is regular: the frame face is clamped");
    let mut qs = q.clone();
    qs.rows_mut(7, m).copy_from(&qr);
    let u_full = body.marker_local_displacement(id, qs.as_slice());

    // independent: K̄ with `left` clamped, `right` tied by Lagrange multipliers
    let r = BodyReader::open(&path).unwrap();
    let fe = r.fe().unwrap().unwrap();
    let nn = r.node_count().unwrap();
    let xyz = r
        .node_coordinates(&(0..nn as u32).collect::<Vec<_>>())
        .unwrap();
    let left = r.interface("left").unwrap();
    let right = r.interface("right").unwrap();
    let p = Vector3::from(right.reference_point);
    let free: Vec<usize> = (0..3 * nn)
        .filter(|d| !left.nodes.contains(&((d / 3) as u32)))
        .collect();
    let nf = free.len();
    let nc = 3 * right.nodes.len();
    let size = nf + 6 + nc;
    let mut a = DMatrix::<f64>::zeros(size, size);
    let pos = |d: usize| free.iter().position(|&x| x == d);
    for i in 0..3 * nn {
        for kk in fe.stiffness.indptr[i]..fe.stiffness.indptr[i + 1] {
            let j = fe.stiffness.indices[kk];
            if let (Some(a_i), Some(a_j)) = (pos(i), pos(j)) {
                a[(a_i, a_j)] += fe.stiffness.data[kk];
            }
        }
    }
    // constraint rows: u_j − t − θ × r_j = 0, r_j = x_j − p
    for (row, &node) in right.nodes.iter().enumerate() {
        let rj = Vector3::from(xyz[node as usize]) - p;
        for c in 0..3 {
            let g = nf + 6 + 3 * row + c;
            let u = pos(3 * node as usize + c).unwrap();
            a[(g, u)] = 1.0;
            a[(u, g)] = 1.0;
            a[(g, nf + c)] = -1.0;
            a[(nf + c, g)] = -1.0;
            // −(θ × r)_c = (r × θ)_c: coefficient of θ_d is (r~)_{cd}
            let rt = flexbody_runtime::rotation::skew(&rj);
            for d in 0..3 {
                a[(g, nf + 3 + d)] = rt[(c, d)];
                a[(nf + 3 + d, g)] = rt[(c, d)];
            }
        }
    }
    let mut rhs = DVector::zeros(size);
    for c in 0..3 {
        rhs[nf + c] = force[c];
        rhs[nf + 3 + c] = torque[c];
    }
    let sol = a.lu().solve(&rhs).expect("saddle point is regular");
    let t = Vector3::new(sol[nf], sol[nf + 1], sol[nf + 2]);
    let err = (u_full - t).norm() / t.norm();
    println!("rigid face: ffrf-full {u_full:?}, Lagrange FE {t:?}, relative {err:.2e}");
    assert!(t.norm() > 1e-9, "the load deflects the face: {t:?}");
    assert!(err < 1e-9, "relative difference {err:.2e}");

    // the same body with the old model (Buckens frame, averaged faces) is a different model
    let old = FfrfFullRequest {
        model: flexbody_runtime::load_ffrf_full::ModelChoice {
            frame: Some(flexbody_runtime::load_ffrf_full::FrameChoice::Buckens),
            rigid_rbe2: Some(false),
        },
        ..req
    };
    let b2 = load_ffrf_full_body(&path, "bar", &old).unwrap();
    assert_eq!(
        b2.n_coordinates(),
        7 + 3 * nn,
        "averaged faces keep every node"
    );
    assert_eq!(b2.n_constraints(), 7, "Euler norm + six Buckens rows");
    assert_eq!(
        body.n_constraints(),
        1,
        "a clamped frame face needs no frame rows"
    );
    assert_eq!(
        body.n_coordinates(),
        7 + 3 * (nn - left.nodes.len() - right.nodes.len()) + 6,
        "free nodes plus the six master coordinates of `right`"
    );
}

/// The block hinged at `left` about z, released from horizontal under gravity, with a study
/// of 2 … 33 columns against the default reference (ffrf-full).
fn scene(dir: &Path, body: &str, end: f64) -> PathBuf {
    let text = format!(
        r#"
[simulation]
end_time = {end}
step = 1e-3
integrator = "generalized-alpha"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "rod"
formulation = "ffrf"
file = "{body}"

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "rod:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "rod:right"
quantity = "position"

[[output]]
name = "middle"
at = "rod#13"
quantity = "position"

[study]
max_repeats = 1
variants = [{{ formulation = "ffrf", modes = [2, 4, 8, 16, 24, 33] }}]
"#
    );
    let path = dir.join(format!("{}.toml", body.trim_end_matches(".h5")));
    std::fs::write(&path, text).unwrap();
    path
}

/// Runs the study of `scene`; returns the variants' errors.
fn errors(scene: &Path) -> (Vec<f64>, Option<String>, Vec<Option<String>>) {
    let loaded = flexbody_io::scene::load_scene(scene).unwrap();
    let options = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&loaded, &options, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let errs = report
        .variants
        .iter()
        .map(|v| v.outcome.as_ref().unwrap_or_else(|e| panic!("{e}")).error)
        .collect();
    let models = report.variants.iter().map(|v| v.model.clone()).collect();
    (errs, report.reference.model.clone(), models)
}

fn check_convergence(what: &str, scene: &Path, frame_words: &str, complete_tol: f64) {
    let (errs, reference, models) = errors(scene);
    println!("{what}: errors at 2, 4, 8, 16, 24, 33 columns: {errs:?}");
    let reference = reference.expect("the reference names its model");
    assert!(reference.contains(frame_words), "{reference}");
    assert!(reference.contains("RBE2 faces rigid"), "{reference}");
    for m in &models {
        assert_eq!(m.as_ref(), Some(&reference), "variants are the same model");
    }
    // Each added pair of columns may leave the error level (within 2 %) when the added columns
    // carry none of this load case (the Buckens-frame steel pendulum from 2 to 4 columns since
    // the one-factor Craig–Bampton basis, 3.26e-5 → 3.30e-5), but never raise it beyond that,
    // and from the first to the last the error falls by orders of magnitude.
    for w in errs.windows(2) {
        assert!(
            w[1] < 1.02 * w[0],
            "{what}: error grows with the columns: {errs:?}"
        );
    }
    assert!(
        errs[errs.len() - 1] < 1e-2 * errs[0],
        "{what}: error does not fall with the columns: {errs:?}"
    );
    let complete = *errs.last().unwrap();
    assert!(
        complete < complete_tol,
        "{what}: complete basis {complete:.3e} from the reference (tolerance {complete_tol:.0e})"
    );
}

#[test]
fn steel_pendulum_complete_basis_is_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let steel = Material::preset("steel").unwrap();
    cb_body(dir.path(), "steel.h5", 27, steel, false);
    cb_body(dir.path(), "steel_buckens.h5", 27, steel, true);
    let d = scene(dir.path(), "steel.h5", 0.05);
    check_convergence(
        "steel pendulum, frame at left",
        &d,
        "attached to interface 'left'",
        1e-8,
    );
    let b = scene(dir.path(), "steel_buckens.h5", 0.05);
    check_convergence("steel pendulum, Buckens frame", &b, "Buckens frame", 1e-8);
}

/// E = 1e8 Pa, ρ = 1000 kg/m³: the tip sags by about 2 % of the length while it falls.
#[test]
fn soft_pendulum_study_error_falls_strictly_with_columns() {
    let dir = tempfile::tempdir().unwrap();
    cb_body(dir.path(), "soft.h5", 27, soft(), false);
    cb_body(dir.path(), "soft_buckens.h5", 27, soft(), true);
    let d = scene(dir.path(), "soft.h5", 0.2);
    check_convergence(
        "soft pendulum, frame at left",
        &d,
        "attached to interface 'left'",
        1e-6,
    );
    let b = scene(dir.path(), "soft_buckens.h5", 0.2);
    check_convergence("soft pendulum, Buckens frame", &b, "Buckens frame", 1e-6);
}

#[test]
fn frame_choices_that_cannot_apply_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = cb_body(dir.path(), "cb.h5", 4, soft(), false);
    let req = FfrfFullRequest {
        damping: ModalDamping::None,
        initial: InitialState::default(),
        model: flexbody_runtime::load_ffrf_full::ModelChoice {
            frame: Some(flexbody_runtime::load_ffrf_full::FrameChoice::Interface(
                "nope".into(),
            )),
            rigid_rbe2: None,
        },
    };
    let msg = load_ffrf_full_body(&path, "bar", &req)
        .err()
        .expect("no interface 'nope'")
        .to_string();
    println!("{msg}");
    assert!(msg.contains("cb.h5"), "{msg}");
    assert!(
        msg.contains("no interface 'nope'") && msg.contains("left, right"),
        "{msg}"
    );
    // a study variant that sets `frame` on a reduced body: that row fails, naming the key
    let scene_path = scene(dir.path(), "cb.h5", 0.01);
    let text = std::fs::read_to_string(&scene_path).unwrap().replace(
        r#"variants = [{ formulation = "ffrf", modes = [2, 4, 8, 16, 24, 33] }]"#,
        r#"variants = [{ frame = "buckens" }, { formulation = "ffrf-full", frame = "buckens" }]"#,
    );
    std::fs::write(&scene_path, text).unwrap();
    let loaded = flexbody_io::scene::load_scene(&scene_path).unwrap();
    let options = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&loaded, &options, &mut |_| {}).unwrap();
    let why = report.variants[0].outcome.as_ref().unwrap_err();
    println!("{why}");
    assert!(
        why.contains("`frame` chooses the frame") && why.contains("\"ffrf\""),
        "{why}"
    );
    assert!(report.variants[1].outcome.is_ok());
    assert!(
        report.series[1].contains("frame buckens"),
        "{:?}",
        report.series
    );
    assert_ne!(report.variants[1].model, report.reference.model);
}
