//! GCMS body checks on data/meshes/block_hex8.msh (99 nodes) reduced in a temporary folder
//! with 40 free-free modes `--for gcms,acf` and the interface "left" (81 of the 124 raw fields
//! are kept). For every q_G, r = x̄ + Ψ_G q_G is an ACF configuration with the same H, frame
//! and c̄_f, so GCMS must equal ACF there: same U, force mapped by Ψ_Gᵀ, same markers. Also: constant mass,
//! the frame weights against a direct Sᵀ M_s (x̄ − x_c), and finite-difference checks of the
//! GCMS force and markers at a large rotation.

use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use nalgebra::{DMatrix, Vector3};

use super::acf_tests::{check_markers, rel, report, Lcg};
use super::BodyMarkers;
use super::{CorotatedBody, Formulation, InitialState};
use crate::load_full::{load_acf_body, load_gcms_body, FullRequest, GcmsRequest};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::axis_angle;

fn hex8_file(dir: &Path) -> PathBuf {
    let path = dir.join("hex8.h5");
    let mut req = ReduceRequest::new(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/block_hex8.msh"),
        &path,
        40,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![FormulationKind::Gcms, FormulationKind::Acf];
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe3)];
    reduce(&req, &Silent).expect("reduce block_hex8 for gcms, acf");
    path
}

struct Pair {
    _dir: tempfile::TempDir,
    acf: CorotatedBody,
    gcms: CorotatedBody,
    fields: DMatrix<f64>,
}

fn pair() -> Pair {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = hex8_file(dir.path());
    let d = BodyReader::open(&path)
        .unwrap()
        .gcms()
        .unwrap()
        .expect("gcms data");
    println!(
        "block_hex8: {} nodes, {} GCMS fields kept, {} removed as dependent, cond {:.3e} → {:.3e}",
        d.n_nodes, d.n_fields, d.removed_fields, d.cond_before, d.cond_after
    );
    assert!(d.n_fields > 4 && d.n_fields <= d.n_nodes);
    let fields = DMatrix::from_row_slice(d.n_nodes, d.n_fields, &d.fields);
    let full = FullRequest {
        initial: InitialState::default(),
        damping: None,
    };
    let acf = load_acf_body(&path, "a", &full).expect("acf body");
    let req = GcmsRequest {
        initial: InitialState::default(),
        damping: None,
    };
    let gcms = load_gcms_body(&path, "g", &req).expect("gcms body");
    Pair {
        _dir: dir,
        acf,
        gcms,
        fields,
    }
}

/// GCMS coordinates of a 125°-rotated, translated block with strain ≈ 1e-4 … 1e-3:
/// Q̂_b = A (e_b + u_b) + τ_b t.
fn deformed_gcms(gcms: &CorotatedBody, seed: u64) -> Vec<f64> {
    let mut g = Lcg(seed);
    let a = axis_angle(&Vector3::new(0.3, 1.0, -0.6), 125f64.to_radians());
    let t = Vector3::new(0.5, -0.2, 1.3);
    let m = gcms.model();
    (0..m.len())
        .flat_map(|b| {
            let e = m.reference[b];
            let u = if b < 4 {
                Vector3::zeros()
            } else {
                Vector3::new(g.next(), g.next(), g.next()) * 1e-4
            };
            let r = a * (e + u) + t * m.translation[b];
            (r - e).iter().copied().collect::<Vec<_>>()
        })
        .collect()
}

/// ACF coordinates with the same nodal positions: r = S Q̂, c = r − x̄.
fn to_acf(p: &Pair, q_gcms: &[f64]) -> Vec<f64> {
    let qh = p.gcms.triplets(q_gcms);
    let (n, s) = p.fields.shape();
    let mut c = vec![0.0; 3 * n];
    for i in 0..n {
        let x = p.acf.model().reference[i];
        for a in 0..3 {
            let r: f64 = (0..s).map(|b| p.fields[(i, b)] * qh[3 * b + a]).sum();
            c[3 * i + a] = r - x[a];
        }
    }
    c
}

/// Ψ_Gᵀ f = (S ⊗ I₃)ᵀ f.
fn project(fields: &DMatrix<f64>, f: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; 3 * fields.ncols()];
    for i in 0..fields.nrows() {
        for b in 0..fields.ncols() {
            for a in 0..3 {
                out[3 * b + a] += fields[(i, b)] * f[3 * i + a];
            }
        }
    }
    out
}

fn kin(
    body: &CorotatedBody,
    id: usize,
    q: &[f64],
    v: &[f64],
) -> (MarkerKinematics, MarkerJacobian) {
    let mut k = MarkerKinematics::at_rest(Vector3::zeros(), nalgebra::Matrix3::identity());
    let mut j = MarkerJacobian::zeros(q.len());
    body.marker(id, q, v, &mut k, &mut j);
    (k, j)
}

#[test]
fn gcms_with_all_fields_equals_acf_and_has_a_constant_mass() {
    let mut p = pair();
    let s = &p.fields;
    let n = s.nrows();
    // frame weights and mass against a direct computation with M_s
    let mut ms3 = DMatrix::zeros(3 * n, 3 * n);
    p.acf.mass(&vec![0.0; 3 * n], &mut ms3);
    let ms = DMatrix::from_fn(n, n, |i, j| ms3[(3 * i, 3 * j)]);
    let m_tot: f64 = ms.iter().sum();
    let x = DMatrix::from_fn(n, 3, |i, a| p.acf.model().reference[i][a]);
    let xc = (DMatrix::from_element(1, n, 1.0) * &ms * &x) / m_tot;
    let centred = DMatrix::from_fn(n, 3, |i, a| x[(i, a)] - xc[(0, a)]);
    let direct = s.transpose() * &ms * centred;
    let model_w = DMatrix::from_fn(s.ncols(), 3, |b, a| p.gcms.model().weights[b][a]);
    report(
        "GCMS frame weights vs Sᵀ M_s (x̄ − x_c)",
        (&model_w - &direct).norm() / direct.norm(),
        1e-10,
    );
    let gram = s.transpose() * &ms * s;
    let sz = 3 * s.ncols();
    let (mut m1, mut m2) = (DMatrix::zeros(sz, sz), DMatrix::zeros(sz, sz));
    let qg = deformed_gcms(&p.gcms, 3);
    let qa = to_acf(&p, &qg);
    p.gcms.mass(&vec![0.0; sz], &mut m1);
    p.gcms.mass(&qg, &mut m2);
    report(
        "GCMS mass at two configurations (difference)",
        (&m1 - &m2).norm(),
        0.0,
    );
    let gram3 = DMatrix::from_fn(sz, sz, |i, j| {
        if i % 3 == j % 3 {
            gram[(i / 3, j / 3)]
        } else {
            0.0
        }
    });
    report(
        "GCMS mass vs (Sᵀ M_s S) ⊗ I₃",
        (&m1 - &gram3).norm() / gram3.norm(),
        1e-10,
    );
    // same r → same U, force mapped by Ψ_Gᵀ
    let (ua, _) = p.acf.elastic(&qa);
    let (ug, _) = p.gcms.elastic(&qg);
    println!("U: ACF {ua:.9e} J, GCMS {ug:.9e} J");
    report(
        "GCMS vs ACF strain energy (relative)",
        ((ug - ua) / ua).abs(),
        1e-6,
    );
    let grav = Vector3::new(0.0, -9.81, 0.0);
    let va = vec![0.0; 3 * n];
    let (mut fa, mut fg) = (vec![0.0; 3 * n], vec![0.0; sz]);
    p.acf.forces(&qa, &va, &grav, &mut fa);
    p.gcms.forces(&qg, &vec![0.0; sz], &grav, &mut fg);
    report(
        "GCMS force vs Ψ_Gᵀ (ACF force) (relative)",
        rel(&fg, &project(s, &fa)),
        1e-6,
    );
    // the same markers at the same place
    let specs = [
        MarkerSpec::Node(17),
        MarkerSpec::Interface("left".into()),
        MarkerSpec::Frame {
            point: Vector3::new(0.9, 0.05, 0.02),
            orientation: nalgebra::Matrix3::identity(),
        },
    ];
    for spec in &specs {
        let ia = p.acf.add_marker(spec).expect("acf marker");
        let ig = p.gcms.add_marker(spec).expect("gcms marker");
        let (ka, _) = kin(&p.acf, ia, &qa, &va);
        let (kg, _) = kin(&p.gcms, ig, &qg, &vec![0.0; sz]);
        report(
            &format!("{spec:?}: GCMS vs ACF marker position [m]"),
            (ka.position - kg.position).norm(),
            1e-9,
        );
        report(
            &format!("{spec:?}: GCMS vs ACF marker rotation"),
            (ka.rotation - kg.rotation).norm(),
            1e-9,
        );
    }
}

#[test]
fn gcms_force_and_markers_match_finite_differences_at_large_rotation() {
    let mut p = pair();
    let q = deformed_gcms(&p.gcms, 5);
    let n = q.len();
    let (_, g) = p.gcms.elastic(&q);
    let h = 1e-7;
    let fd: Vec<f64> = (0..n)
        .map(|j| {
            let mut qp = q.clone();
            qp[j] += h;
            let mut qm = q.clone();
            qm[j] -= h;
            (p.gcms.elastic(&qp).0 - p.gcms.elastic(&qm).0) / (2.0 * h)
        })
        .collect();
    report(
        "GCMS ∂U/∂q_G vs central differences (relative)",
        rel(&g, &fd),
        1e-6,
    );
    let node = p.gcms.add_marker(&MarkerSpec::Node(40)).unwrap();
    let iface = p
        .gcms
        .add_marker(&MarkerSpec::Interface("left".into()))
        .unwrap();
    let mut gen = Lcg(8);
    let v: Vec<f64> = (0..n).map(|_| gen.next()).collect();
    check_markers(
        &p.gcms,
        &[(node, "GCMS node #40"), (iface, "GCMS interface left")],
        &q,
        &v,
        1e-5,
    );
}
