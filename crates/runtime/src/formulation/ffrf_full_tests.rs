//! Verification of the unreduced FFRF body on the 99-node hex8 block (data/meshes/block_hex8.msh,
//! reduced once here with all 291 free-free modes, `--for ffrf,ffrf-full`, interfaces left and right).
//!
//! References are brute force from dense matrices read from the same file: M̄ = M_s ⊗ I₃ and
//! L = ∂r/∂q and L̇ q̇ of the reference path (crates/runtime/src/framework, exact by dual
//! numbers; L itself checked here against finite differences of the nodal positions):
//! M = Lᵀ M̄ L, f_v = −Lᵀ M̄ L̇ q̇, gravity Lᵀ M̄ Φt g, nodal loads Lᵀ f. Then the reduced FFRF body with all modes
//! must equal this body mapped by T = diag(I₇, Ψ). Run with `-- --nocapture` for the figures.

#![allow(clippy::needless_range_loop)] // brute-force loops are written like the formulas

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use flexbody_io::body::{BodyReader, Csr};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector4};

use super::FfrfFullBody;
use super::{BodyConstraints, BodyMarkers};
use crate::formulation::{
    BlockCorrection, BodyConstraintEval, Formulation, InitialState, ModalDamping, SparseBody,
    Triplets,
};
use crate::framework::evaluator as ev;
use crate::framework::{ElasticBasis, FloatingFrame, ReferenceMesh};
use crate::load::{load_ffrf_body, FfrfRequest};
use crate::load_ffrf_full::{load_ffrf_full_body, FfrfFullRequest};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{axis_angle, ep_g_local, ep_rotation, skew};

const MODES: usize = 291;

struct Fixture {
    _dir: tempfile::TempDir,
    path: PathBuf,
    ms: DMatrix<f64>,
    kbar: DMatrix<f64>,
    xbar: Vec<Vector3<f64>>,
    psi: DMatrix<f64>,
}

fn dense(c: &Csr) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(c.nrows, c.ncols);
    for i in 0..c.nrows {
        for k in c.indptr[i]..c.indptr[i + 1] {
            m[(i, c.indices[k])] += c.data[k];
        }
    }
    m
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("block.h5");
        let mesh =
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/block_hex8.msh");
        let mut req = ReduceRequest::new(
            mesh,
            &path,
            MODES,
            Materials::uniform(Material::preset("steel").expect("steel")),
        );
        req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
        req.interfaces = vec![
            (
                "left".into(),
                flexbody_reduce::interface::InterfaceKind::Rbe3,
            ),
            (
                "right".into(),
                flexbody_reduce::interface::InterfaceKind::Rbe3,
            ),
        ];
        reduce(&req, &Silent).expect("reduce block_hex8");
        let r = BodyReader::open(&path).unwrap();
        let fe = r.fe().unwrap().unwrap();
        let n = r.node_count().unwrap();
        let idx: Vec<u32> = (0..n as u32).collect();
        let xbar = r
            .node_coordinates(&idx)
            .unwrap()
            .into_iter()
            .map(Vector3::from)
            .collect();
        let modes = r.modes().unwrap().unwrap();
        let psi = DMatrix::from_row_slice(3 * n, modes.n_modes, &modes.basis);
        Fixture {
            _dir: dir,
            path,
            ms: dense(&fe.mass_scalar),
            kbar: dense(&fe.stiffness),
            xbar,
            psi,
        }
    })
}

fn report(what: &str, err: f64, tol: f64) {
    println!("{what}: {err:.3e} (tolerance {tol:.0e})");
    assert!(err <= tol, "{what}: error {err:.3e} exceeds {tol:.0e}");
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n.max(1e-300)).sqrt()
}

fn mat_rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm().max(1e-300)
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

fn rayleigh() -> ModalDamping {
    ModalDamping::Rayleigh {
        alpha: 3.0,
        beta: 2e-5,
    }
}

fn full(damping: ModalDamping) -> FfrfFullBody {
    let req = FfrfFullRequest {
        model: Default::default(),
        damping,
        initial: InitialState::default(),
    };
    load_ffrf_full_body(&fixture().path, "blk", &req).expect("load ffrf-full")
}

/// A state with a large rotation, spin, and a deformation of ~1e-3 m (random, not on the
/// Buckens conditions unless projected).
fn state(n: usize, seed: u64) -> (DVector<f64>, DVector<f64>) {
    let mut rng = Lcg(seed);
    let mut q = DVector::from_fn(7 + 3 * n, |_, _| 1e-3 * rng.next());
    let mut v = DVector::from_fn(7 + 3 * n, |_, _| 0.05 * rng.next());
    let th = Vector4::new(0.7, -0.3, 0.5, 0.4).normalize();
    q.rows_mut(0, 3).copy_from(&Vector3::new(0.3, -0.1, 0.2));
    q.rows_mut(3, 4).copy_from(&th);
    let td = Vector4::new(2.0, -3.0, 1.5, 4.0);
    v.rows_mut(3, 4).copy_from(&(td - th * th.dot(&td)));
    v.rows_mut(0, 3).copy_from(&Vector3::new(1.0, -2.0, 0.5));
    (q, v)
}

fn mbar(f: &Fixture) -> DMatrix<f64> {
    let n = f.ms.nrows();
    DMatrix::from_fn(3 * n, 3 * n, |i, j| {
        if i % 3 == j % 3 {
            f.ms[(i / 3, j / 3)]
        } else {
            0.0
        }
    })
}

/// The reference path's kinematics of this body (crates/runtime/src/framework,
/// docs/theory.md §2.4): r = Φt r₀ + A_bd (x̄ + q_f) on the same file, written independently
/// of the body.
fn reference() -> &'static FloatingFrame {
    static K: OnceLock<FloatingFrame> = OnceLock::new();
    K.get_or_init(|| {
        let mesh = ReferenceMesh::from_body_file(&fixture().path).expect("reference mesh");
        FloatingFrame::new(Arc::new(mesh), ElasticBasis::Nodal, None)
    })
}

/// L = ∂r/∂q (3n × (7+3n)) of the reference path (exact, by dual numbers).
fn reference_l(q: &DVector<f64>) -> DMatrix<f64> {
    ev::position_jacobian(reference(), q.as_slice())
}

fn positions(f: &Fixture, q: &DVector<f64>) -> DVector<f64> {
    let n = f.xbar.len();
    let a = ep_rotation(&Vector4::new(q[3], q[4], q[5], q[6]));
    let mut r = DVector::zeros(3 * n);
    for i in 0..n {
        let p = f.xbar[i] + Vector3::new(q[7 + 3 * i], q[8 + 3 * i], q[9 + 3 * i]);
        let ri = Vector3::new(q[0], q[1], q[2]) + a * p;
        r.rows_mut(3 * i, 3).copy_from(&ri);
    }
    r
}

/// 4th-order central difference d/dt g(t) at 0 (exact for polynomials of degree ≤ 4).
fn fd1<T>(g: impl Fn(f64) -> T, h: f64) -> T
where
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T> + std::ops::Add<Output = T>,
{
    let (a, b, c, d) = (g(-2.0 * h), g(-h), g(h), g(2.0 * h));
    (a - d + (c - b) * 8.0) * (1.0 / (12.0 * h))
}

fn forces(
    b: &dyn Formulation,
    q: &DVector<f64>,
    v: &DVector<f64>,
    g: &Vector3<f64>,
) -> DVector<f64> {
    let mut out = vec![0.0; q.len()];
    b.forces(q.as_slice(), v.as_slice(), g, &mut out);
    DVector::from_vec(out)
}

fn dense_mass(b: &dyn Formulation, q: &DVector<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(q.len(), q.len());
    b.mass(q.as_slice(), &mut m);
    m
}

#[test]
fn reference_jacobian_is_the_derivative_of_the_nodal_positions() {
    let f = fixture();
    let n = f.xbar.len();
    let (q, v) = state(n, 1);
    let l = reference_l(&q);
    let fd = fd1(|t| positions(f, &(&q + &v * t)), 1e-3);
    report(
        "L q̇ vs d r/dt",
        rel((&l * &v).as_slice(), fd.as_slice()),
        1e-10,
    );
}

#[test]
fn mass_quadratic_velocity_gravity_and_elastic_rows_equal_brute_force() {
    let f = fixture();
    let n = f.xbar.len();
    let body = full(rayleigh());
    let (q, v) = state(n, 2);
    let l = reference_l(&q);
    let mb = mbar(f);
    let m_ref = l.transpose() * &mb * &l;
    report(
        "mass vs Lᵀ M̄ L",
        mat_rel(&dense_mass(&body, &q), &m_ref),
        1e-13,
    );
    let mut mt = vec![0.0; q.len()];
    body.mass_times(q.as_slice(), v.as_slice(), &mut mt);
    report(
        "mass_times vs Lᵀ M̄ L a",
        rel(&mt, (&m_ref * &v).as_slice()),
        1e-13,
    );
    let ldot_v = DVector::from_vec(ev::convective(reference(), q.as_slice(), v.as_slice()));
    let fv_ref = -(l.transpose() * &mb * ldot_v);
    let g = Vector3::new(0.5, -9.81, 1.2);
    let phit_g = DVector::from_fn(3 * n, |i, _| g[i % 3]);
    let grav_ref = l.transpose() * &mb * phit_g;
    let qf = q.rows(7, 3 * n).into_owned();
    let vf = v.rows(7, 3 * n).into_owned();
    let damp = &mb * &vf * 3.0 + &f.kbar * &vf * 2e-5;
    let mut elastic_ref = DVector::zeros(q.len());
    elastic_ref
        .rows_mut(7, 3 * n)
        .copy_from(&(&f.kbar * &qf + damp));
    let got = forces(&body, &q, &v, &g);
    let mut kq = DVector::zeros(q.len());
    kq.rows_mut(7, 3 * n).copy_from(&(&f.kbar * &qf));
    let undamped = full(ModalDamping::None);
    let fv_only = forces(&undamped, &q, &v, &Vector3::zeros()) + &kq;
    report(
        "f_v vs −Lᵀ M̄ L̇ q̇",
        rel(fv_only.as_slice(), fv_ref.as_slice()),
        1e-10,
    );
    let total_ref = &fv_ref + &grav_ref - &elastic_ref;
    report(
        "f (f_v + gravity − K̄qf − D̄q̇f)",
        rel(got.as_slice(), total_ref.as_slice()),
        1e-12,
    );
    let g_only = forces(&undamped, &q, &DVector::zeros(q.len()), &g) + &kq;
    // gravity (≈ 800 N) is recovered next to K̄ qf (≈ 1e8 N): rounding of order 1e-8 N
    report(
        "gravity vs Lᵀ M̄ Φt g",
        rel(g_only.as_slice(), grav_ref.as_slice()),
        1e-10,
    );
}

#[test]
fn iteration_matrix_pieces_are_exact_derivatives() {
    let f = fixture();
    let n = f.xbar.len();
    let nq = 7 + 3 * n;
    let body = full(rayleigh());
    let (q, v) = state(n, 3);
    let g = Vector3::new(0.0, -9.81, 0.0);
    let build = |c: [f64; 3]| {
        let mut t = Triplets::new();
        body.iteration_matrix(q.as_slice(), v.as_slice(), c, 5, &mut t);
        t.to_dense(nq + 5, nq + 5)
            .view((5, 5), (nq, nq))
            .into_owned()
    };
    report(
        "iteration_matrix c_m part vs mass",
        mat_rel(&build([1.0, 0.0, 0.0]), &dense_mass(&body, &q)),
        1e-14,
    );
    // C = −∂f/∂q̇: f is quadratic in q̇, so the central difference is exact up to rounding
    let c = build([0.0, 1.0, 0.0]);
    let mut c_fd = DMatrix::zeros(nq, nq);
    for j in 0..nq {
        let mut vp = v.clone();
        let mut vm = v.clone();
        vp[j] += 1e-3;
        vm[j] -= 1e-3;
        let d = (forces(&body, &q, &vp, &g) - forces(&body, &q, &vm, &g)) / 2e-3;
        c_fd.set_column(j, &(-d));
    }
    report(
        "C vs −∂f/∂q̇ (central differences)",
        mat_rel(&c, &c_fd),
        1e-9,
    );
    // at q̇ = 0 and g = 0, f = −K̄ qf exactly: K = ∂(−f)/∂q holds exactly there
    let k = build([0.0, 0.0, 1.0]);
    let zero = DVector::zeros(nq);
    let mut k_fd = DMatrix::zeros(nq, nq);
    for j in 0..nq {
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[j] += 1e-6;
        qm[j] -= 1e-6;
        let d = (forces(&body, &qp, &zero, &Vector3::zeros())
            - forces(&body, &qm, &zero, &Vector3::zeros()))
            / 2e-6;
        k_fd.set_column(j, &(-d));
    }
    report("K vs ∂(−f)/∂q at rest", mat_rel(&k, &k_fd), 1e-8);
    let mut kd = DMatrix::zeros(nq, nq);
    let mut cd = DMatrix::zeros(nq, nq);
    body.tangent(q.as_slice(), v.as_slice(), &mut kd, &mut cd);
    let combo = build([2.0, 0.3, 0.7]);
    let expect = dense_mass(&body, &q) * 2.0 + cd * 0.3 + kd * 0.7;
    report(
        "iteration_matrix vs dense mass/tangent",
        mat_rel(&combo, &expect),
        1e-14,
    );
    let mut t = Triplets::new();
    body.iteration_matrix(q.as_slice(), v.as_slice(), [1.0, 1.0, 1.0], 0, &mut t);
    let nnz_ms = f.ms.iter().filter(|x| **x != 0.0).count();
    let nnz_k = f.kbar.iter().filter(|x| **x != 0.0).count();
    println!(
        "iteration_matrix: {} triplets for nnz(M_s) = {nnz_ms}, nnz(K̄) = {nnz_k}, n = {n} (dense would be {})",
        t.len(),
        nq * nq
    );
    assert!(t.len() <= 9 * nnz_ms + 2 * nnz_k + 100 * n);
}

#[test]
fn buckens_rows_vanish_for_elastic_modes_and_projection_restores_them() {
    let f = fixture();
    let n = f.xbar.len();
    let body = full(ModalDamping::None);
    let mut rng = Lcg(4);
    let zeta = DVector::from_fn(MODES, |_, _| 1e-3 * rng.next());
    let qf = &f.psi * &zeta;
    let scale = qf.amax() / body.length_scale();
    let g_el = body.buckens_residual(qf.as_slice());
    report(
        "Buckens rows for Ψζ / (|qf|/L)",
        g_el.iter().fold(0.0f64, |a, x| a.max(x.abs())) / scale,
        1e-10,
    );
    // a rigid displacement (translation + small rotation) is seen at the order of its size
    let rigid = DVector::from_fn(3 * n, |i, _| {
        let x = f.xbar[i / 3];
        (Vector3::new(1e-3, -2e-3, 5e-4) + Vector3::new(1e-3, 2e-3, -1e-3).cross(&x))[i % 3]
    });
    let g_rigid = body.buckens_residual(rigid.as_slice());
    let big = g_rigid.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    println!("Buckens rows for a rigid displacement of 1e-3 m: max {big:.3e}");
    assert!(big > 1e-4);
    let mut q = DVector::zeros(7 + 3 * n);
    q[3] = 1.3;
    q.rows_mut(7, 3 * n).copy_from(&(&rigid + &qf));
    body.normalize_position(q.as_mut_slice());
    let after = body.buckens_residual(&q.as_slice()[7..]);
    report(
        "Buckens rows after normalize_position",
        after.iter().fold(0.0f64, |a, x| a.max(x.abs())),
        1e-15,
    );
    report(
        "projection keeps the elastic part",
        rel(&q.as_slice()[7..], qf.as_slice()),
        1e-10,
    );
    report(
        "Euler parameters normalised",
        (q.rows(3, 4).norm() - 1.0).abs(),
        1e-15,
    );
    // constraint rows: residual, constant Jacobian (exact derivative of a linear map), convective
    let (q, v) = state(n, 5);
    let mut e = BodyConstraintEval {
        residual: DVector::zeros(7),
        jacobian: DMatrix::zeros(7, 7 + 3 * n),
        convective: DVector::zeros(7),
    };
    body.constraints(q.as_slice(), v.as_slice(), &mut e);
    let resid = |x: &DVector<f64>| {
        let mut e2 = e.clone();
        body.constraints(x.as_slice(), v.as_slice(), &mut e2);
        e2.residual
    };
    // g is quadratic in q: the 4th-order difference is exact up to rounding
    let d = fd1(|t| resid(&(&q + &v * t)), 1e-1);
    report(
        "constraint Jacobian · q̇ vs d g/dt",
        rel((&e.jacobian * &v).as_slice(), d.as_slice()),
        1e-11,
    );
    // g̈ − J q̈ on the straight line q + t q̇ (q̈ = 0) is d(J q̇)/dt
    let jv = |x: &DVector<f64>| {
        let mut e2 = e.clone();
        body.constraints(x.as_slice(), v.as_slice(), &mut e2);
        &e2.jacobian * &v
    };
    let dd = fd1(|t| jv(&(&q + &v * t)), 1e-1);
    report(
        "constraint convective term vs d(J q̇)/dt",
        rel(e.convective.as_slice(), dd.as_slice()),
        1e-12,
    );
}

fn marker_specs() -> Vec<(&'static str, MarkerSpec)> {
    vec![
        (
            "frame",
            MarkerSpec::Frame {
                point: Vector3::new(0.4, 0.02, -0.03),
                orientation: axis_angle(&Vector3::new(1.0, 1.0, 0.0), 0.4),
            },
        ),
        ("node", MarkerSpec::Node(37)),
        ("interface right", MarkerSpec::Interface("right".into())),
    ]
}

fn eval(
    b: &dyn Formulation,
    id: usize,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (MarkerKinematics, MarkerJacobian) {
    let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jac = MarkerJacobian::zeros(q.len());
    b.marker(id, q.as_slice(), v.as_slice(), &mut kin, &mut jac);
    (kin, jac)
}

/// The θ-normalised curve through q with velocity v (θᵀθ̇ = 0) and its rate.
fn curve(q: &DVector<f64>, v: &DVector<f64>, t: f64) -> (DVector<f64>, DVector<f64>) {
    let mut c = q + v * t;
    let u = Vector4::new(c[3], c[4], c[5], c[6]);
    let nu = u.norm();
    let uh = u / nu;
    let td = Vector4::new(v[3], v[4], v[5], v[6]);
    let rate = (td - uh * uh.dot(&td)) / nu;
    c.rows_mut(3, 4).copy_from(&uh);
    let mut r = v.clone();
    r.rows_mut(3, 4).copy_from(&rate);
    (c, r)
}

fn axial(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) * 0.5
}

#[test]
fn marker_kinematics_jacobians_and_convective_terms() {
    let f = fixture();
    let n = f.xbar.len();
    let mut body = full(ModalDamping::None);
    let (q, v) = state(n, 6);
    for (name, spec) in marker_specs() {
        let id = body.add_marker(&spec).unwrap();
        let (kin, jac) = eval(&body, id, &q, &v);
        let h = 1e-4;
        let dp = fd1(|t| eval(&body, id, &curve(&q, &v, t).0, &v).0.position, h);
        let scale = kin.velocity.norm();
        report(
            &format!("{name}: velocity vs d p/dt"),
            (kin.velocity - dp).norm() / scale,
            1e-8,
        );
        report(
            &format!("{name}: J_p q̇ vs velocity"),
            (&jac.position * &v - DVector::from_column_slice(kin.velocity.as_slice())).norm()
                / scale,
            1e-13,
        );
        let r0 = kin.rotation;
        let dr = fd1(|t| eval(&body, id, &curve(&q, &v, t).0, &v).0.rotation, h);
        let w_fd = axial(&(dr * r0.transpose()));
        report(
            &format!("{name}: angular velocity vs d R/dt"),
            (kin.angular_velocity - w_fd).norm() / kin.angular_velocity.norm(),
            1e-8,
        );
        report(
            &format!("{name}: J_θ q̇ vs angular velocity"),
            (&jac.rotation * &v - DVector::from_column_slice(kin.angular_velocity.as_slice()))
                .norm()
                / kin.angular_velocity.norm(),
            1e-13,
        );
        // convective terms: p̈ − J_p q̈ and ω̇ − J_θ q̈ along the curve
        let (q0, v0) = curve(&q, &v, 0.0);
        let (k0, j0) = eval(&body, id, &q0, &v0);
        let qdd = fd1(|t| curve(&q, &v, t).1, h);
        let acc = fd1(
            |t| {
                let (c, r) = curve(&q, &v, t);
                eval(&body, id, &c, &r).0.velocity
            },
            h,
        );
        let alpha = fd1(
            |t| {
                let (c, r) = curve(&q, &v, t);
                eval(&body, id, &c, &r).0.angular_velocity
            },
            h,
        );
        let gp = acc - Vector3::from_column_slice((&j0.position * &qdd).as_slice());
        let gr = alpha - Vector3::from_column_slice((&j0.rotation * &qdd).as_slice());
        report(
            &format!("{name}: convective acceleration"),
            (k0.acceleration_convective - gp).norm() / gp.norm().max(1.0),
            1e-7,
        );
        report(
            &format!("{name}: convective angular acceleration"),
            (k0.angular_acceleration_convective - gr).norm() / gr.norm().max(1.0),
            1e-7,
        );
        // load tangent and velocity tangent along a tangent direction
        let force = Vector3::new(30.0, -12.0, 7.0);
        let torque = Vector3::new(-4.0, 2.5, 9.0);
        let load = |x: &DVector<f64>| {
            let (_, j) = eval(&body, id, x, &v);
            j.position.transpose() * DVector::from_column_slice(force.as_slice())
                + j.rotation.transpose() * DVector::from_column_slice(torque.as_slice())
        };
        let mut lt = DMatrix::zeros(q.len(), q.len());
        body.marker_load_tangent(id, q.as_slice(), &force, &torque, &mut lt);
        let dir = curve(&q, &v, 0.0).1;
        let d_load = fd1(|t| load(&curve(&q, &dir, t).0), h);
        report(
            &format!("{name}: load tangent"),
            rel((&lt * &dir).as_slice(), d_load.as_slice()),
            1e-7,
        );
        let mut tr = Triplets::new();
        body.marker_load_tangent_triplets(id, q.as_slice(), &force, &torque, 3, 2.0, &mut tr);
        let td = tr
            .to_dense(q.len() + 3, q.len() + 3)
            .view((3, 3), (q.len(), q.len()))
            .into_owned();
        report(
            &format!("{name}: load tangent triplets"),
            mat_rel(&td, &(&lt * 2.0)),
            1e-15,
        );
        let (dv, dom) = body.marker_velocity_tangent(id, q.as_slice(), v.as_slice());
        let dvel = fd1(|t| eval(&body, id, &curve(&q, &dir, t).0, &v).0.velocity, h);
        let dw = fd1(
            |t| {
                eval(&body, id, &curve(&q, &dir, t).0, &v)
                    .0
                    .angular_velocity
            },
            h,
        );
        report(
            &format!("{name}: velocity tangent"),
            ((&dv * &dir) - DVector::from_column_slice(dvel.as_slice())).norm() / dvel.norm(),
            1e-7,
        );
        report(
            &format!("{name}: angular velocity tangent"),
            ((&dom * &dir) - DVector::from_column_slice(dw.as_slice())).norm()
                / dw.norm().max(1e-3),
            1e-7,
        );
    }
}

#[test]
fn node_marker_load_equals_l_transpose_f_and_energy_momentum_equal_nodal_sums() {
    let f = fixture();
    let n = f.xbar.len();
    let mut body = full(ModalDamping::None);
    let (q, v) = state(n, 7);
    let id = body.add_marker(&MarkerSpec::Node(12)).unwrap();
    let (_, jac) = eval(&body, id, &q, &v);
    let force = Vector3::new(3.0, -1.0, 2.0);
    let mut nodal = DVector::zeros(3 * n);
    nodal.rows_mut(36, 3).copy_from(&force);
    let l = reference_l(&q);
    let lf = l.transpose() * &nodal;
    let jf = jac.position.transpose() * DVector::from_column_slice(force.as_slice());
    report(
        "node marker J_pᵀ F vs Lᵀ f",
        rel(jf.as_slice(), lf.as_slice()),
        1e-14,
    );
    let mb = mbar(f);
    let rdot = &l * &v;
    let g = Vector3::new(0.0, -9.81, 0.0);
    let e = body.energy(q.as_slice(), v.as_slice(), &g);
    let kin_ref = 0.5 * rdot.dot(&(&mb * &rdot));
    let qf = q.rows(7, 3 * n).into_owned();
    let el_ref = 0.5 * qf.dot(&(&f.kbar * &qf));
    let r = positions(f, &q);
    let mr = &mb * &r;
    let grav_ref = -(0..n)
        .map(|i| g.dot(&Vector3::new(mr[3 * i], mr[3 * i + 1], mr[3 * i + 2])))
        .sum::<f64>();
    report(
        "kinetic energy vs ½ ṙᵀ M̄ ṙ",
        (e.kinetic - kin_ref).abs() / kin_ref,
        1e-13,
    );
    report(
        "elastic energy vs ½ qfᵀ K̄ qf",
        (e.elastic - el_ref).abs() / el_ref,
        1e-13,
    );
    report(
        "gravity potential vs −gᵀ Φtᵀ M̄ r",
        (e.gravity - grav_ref).abs() / grav_ref.abs(),
        1e-13,
    );
    let mv = &mb * &rdot;
    let mut lin = Vector3::zeros();
    let mut ang = Vector3::zeros();
    for i in 0..n {
        let mi = Vector3::new(mv[3 * i], mv[3 * i + 1], mv[3 * i + 2]);
        lin += mi;
        ang += Vector3::new(r[3 * i], r[3 * i + 1], r[3 * i + 2]).cross(&mi);
    }
    let (l_got, a_got) = body.momentum(q.as_slice(), v.as_slice());
    report("linear momentum", (l_got - lin).norm() / lin.norm(), 1e-13);
    report("angular momentum", (a_got - ang).norm() / ang.norm(), 1e-13);
}

/// Reduced (all modes) and full bodies at the same state, mapped by T = diag(I₇, Ψ).
#[test]
fn reduced_ffrf_with_all_modes_equals_full_body_mapped_by_psi() {
    let f = fixture();
    let n = f.xbar.len();
    let mut rng = Lcg(8);
    let zeta: Vec<f64> = (0..MODES).map(|_| 2e-3 * rng.next()).collect();
    let zeta_dot: Vec<f64> = (0..MODES).map(|_| 0.1 * rng.next()).collect();
    let initial = InitialState {
        position: Vector3::new(0.2, 0.5, -0.3),
        rotation: axis_angle(&Vector3::new(1.0, -2.0, 0.5), 2.1),
        velocity: Vector3::new(0.3, 1.0, -0.4),
        angular_velocity: Vector3::new(8.0, -5.0, 12.0),
        modal: zeta.clone(),
    };
    let mut red = load_ffrf_body(
        &fixture().path,
        "red",
        &FfrfRequest {
            modes: None,
            damping: rayleigh(),
            initial: initial.clone(),
        },
    )
    .unwrap();
    let psi_z = &f.psi * DVector::from_column_slice(&zeta);
    let mut full_body = load_ffrf_full_body(
        &fixture().path,
        "full",
        &FfrfFullRequest {
            model: Default::default(),
            damping: rayleigh(),
            initial: InitialState {
                modal: psi_z.as_slice().to_vec(),
                ..initial
            },
        },
    )
    .unwrap();
    let (qr, mut vr) = red.initial_state();
    vr.rows_mut(7, MODES).copy_from_slice(&zeta_dot);
    let nq = 7 + 3 * n;
    let mut t = DMatrix::zeros(nq, 7 + MODES);
    for i in 0..7 {
        t[(i, i)] = 1.0;
    }
    t.view_mut((7, 7), (3 * n, MODES)).copy_from(&f.psi);
    let (qf0, _) = full_body.initial_state();
    let qf = &t * &qr;
    report(
        "initial state (Ψζ survives the Buckens projection)",
        rel(qf0.as_slice(), qf.as_slice()),
        1e-12,
    );
    let vf = &t * &vr;
    let m_red = dense_mass(&red, &qr);
    let m_full = dense_mass(&full_body, &qf);
    report(
        "M_reduced vs Tᵀ M_full T",
        mat_rel(&m_red, &(t.transpose() * &m_full * &t)),
        1e-12,
    );
    let g = Vector3::new(0.0, -9.81, 0.0);
    let f_red = forces(&red, &qr, &vr, &g);
    let f_full = forces(&full_body, &qf, &vf, &g);
    report(
        "f_reduced vs Tᵀ f_full",
        rel(f_red.as_slice(), (t.transpose() * f_full).as_slice()),
        1e-10,
    );
    let e_r = red.energy(qr.as_slice(), vr.as_slice(), &g);
    let e_f = full_body.energy(qf.as_slice(), vf.as_slice(), &g);
    report(
        "kinetic energy",
        (e_r.kinetic - e_f.kinetic).abs() / e_f.kinetic,
        1e-12,
    );
    report(
        "elastic energy",
        (e_r.elastic - e_f.elastic).abs() / e_f.elastic,
        1e-10,
    );
    report(
        "gravity potential",
        (e_r.gravity - e_f.gravity).abs() / e_f.gravity.abs(),
        1e-12,
    );
    for (name, spec) in marker_specs() {
        let ir = red.add_marker(&spec).unwrap();
        let iff = full_body.add_marker(&spec).unwrap();
        let (kr, jr) = eval(&red, ir, &qr, &vr);
        let (kf, jf) = eval(&full_body, iff, &qf, &vf);
        let err = [
            (kr.position - kf.position).norm() / kf.position.norm(),
            (kr.rotation - kf.rotation).norm(),
            (kr.velocity - kf.velocity).norm() / kf.velocity.norm(),
            (kr.angular_velocity - kf.angular_velocity).norm() / kf.angular_velocity.norm(),
            (kr.acceleration_convective - kf.acceleration_convective).norm()
                / kf.acceleration_convective.norm(),
            (kr.angular_acceleration_convective - kf.angular_acceleration_convective).norm()
                / kf.angular_acceleration_convective.norm().max(1.0),
            mat_rel(&jr.position, &(&jf.position * &t)),
            mat_rel(&jr.rotation, &(&jf.rotation * &t)),
        ];
        report(
            &format!(
                "marker {name}: reduced vs full (worst of pose, rates, convective, Jacobians)"
            ),
            err.iter().fold(0.0f64, |a, x| a.max(*x)),
            1e-11,
        );
    }
}

#[test]
fn loader_errors_name_the_file_and_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ffrf_only.h5");
    let mesh = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/block_hex8.msh");
    let req = ReduceRequest::new(
        mesh,
        &path,
        4,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    reduce(&req, &Silent).unwrap();
    let Err(e) = load_ffrf_full_body(
        &path,
        "b",
        &FfrfFullRequest {
            model: Default::default(),
            damping: ModalDamping::None,
            initial: InitialState::default(),
        },
    ) else {
        panic!("a file without /fe must be rejected");
    };
    let msg = e.to_string();
    println!("{msg}");
    assert!(
        msg.contains("ffrf_only.h5") && msg.contains("--for ffrf-full"),
        "{msg}"
    );
    let bad = FfrfFullRequest {
        model: Default::default(),
        damping: ModalDamping::Ratios(vec![0.02]),
        initial: InitialState::default(),
    };
    let msg = load_ffrf_full_body(&fixture().path, "b", &bad)
        .err()
        .unwrap()
        .to_string();
    println!("{msg}");
    assert!(msg.contains("rayleigh"), "{msg}");
    let mut body = full(ModalDamping::None);
    let msg = body
        .add_marker(&MarkerSpec::Interface("nope".into()))
        .err()
        .unwrap()
        .to_string();
    println!("{msg}");
    assert!(msg.contains("left, right"), "{msg}");
    let msg = body
        .add_marker(&MarkerSpec::Node(99))
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("99 nodes"), "{msg}");
}

/// Acceptance (issue 5): a tumbling, deforming free flight of the reduced body with all modes
/// and of the full body, stepped with generalized-α (ρ∞ = 0.8, h = 1e-4 s, 100 steps), give the
/// same motion of a node and an interface to 1e-8 relative to their range of motion.
#[test]
fn free_flight_of_reduced_all_modes_and_full_body_agree() {
    use crate::integrator::{initial_accelerations, GeneralizedAlpha, Settings};
    use crate::system::System;
    let f = fixture();
    let mut rng = Lcg(9);
    let zeta: Vec<f64> = (0..MODES)
        .map(|k| 2e-4 * rng.next() / (1.0 + k as f64))
        .collect();
    let initial = InitialState {
        position: Vector3::new(0.1, 0.0, 0.2),
        rotation: axis_angle(&Vector3::new(0.3, 1.0, -0.2), 0.8),
        velocity: Vector3::new(1.0, -0.5, 0.3),
        angular_velocity: Vector3::new(20.0, -15.0, 25.0),
        modal: zeta.clone(),
    };
    let red = load_ffrf_body(
        &f.path,
        "blk",
        &FfrfRequest {
            modes: None,
            damping: ModalDamping::None,
            initial: initial.clone(),
        },
    )
    .unwrap();
    let psi_z = &f.psi * DVector::from_column_slice(&zeta);
    let full_body = load_ffrf_full_body(
        &f.path,
        "blk",
        &FfrfFullRequest {
            model: Default::default(),
            damping: ModalDamping::None,
            initial: InitialState {
                modal: psi_z.as_slice().to_vec(),
                ..initial
            },
        },
    )
    .unwrap();
    let run = |body: Box<dyn Formulation>| {
        let mut sys = System::new();
        sys.set_gravity(Vector3::new(0.0, -9.81, 0.0));
        let b = sys.add_body(body).unwrap();
        let node = sys.add_marker(b, &MarkerSpec::Node(37)).unwrap();
        let iface = sys
            .add_marker(b, &MarkerSpec::Interface("right".into()))
            .unwrap();
        let settings = Settings {
            step: 1e-4,
            end_time: 1e-2,
            tolerance: 1e-12,
            ..Settings::default()
        };
        let (q, v) = sys.initial_state();
        let mut state = initial_accelerations(&sys, 0.0, q, v).unwrap();
        let mut alpha = GeneralizedAlpha::new(settings, &sys, &state);
        let mut path = Vec::new();
        for _ in 0..100 {
            alpha.step(&sys, &mut state).unwrap();
            let a = sys.marker_kinematics(&node, state.q.as_slice(), state.v.as_slice());
            let c = sys.marker_kinematics(&iface, state.q.as_slice(), state.v.as_slice());
            path.push((a.position, c.position, c.rotation));
        }
        path
    };
    let pr = run(Box::new(red));
    let pf = run(Box::new(full_body));
    let range = pf
        .iter()
        .map(|p| (p.0 - pf[0].0).norm())
        .fold(0.0f64, f64::max);
    let worst = pr
        .iter()
        .zip(&pf)
        .map(|(a, b)| {
            ((a.0 - b.0).norm() / range)
                .max((a.1 - b.1).norm() / range)
                .max((a.2 - b.2).norm())
        })
        .fold(0.0f64, f64::max);
    println!("range of motion of node 37 over 0.01 s: {range:.3e} m");
    report(
        "free flight: reduced (all modes) vs ffrf-full, relative to motion",
        worst,
        1e-8,
    );
}

#[test]
fn rotated_block_and_border_make_up_the_iteration_matrix() {
    let f = fixture();
    let b = full(rayleigh());
    let n = f.xbar.len();
    let (q, v) = state(n, 31);
    let dim = 7 + 3 * n;
    let dense = |t: &Triplets| {
        let mut m = DMatrix::zeros(dim, dim);
        for e in 0..t.len() {
            m[(t.rows[e], t.cols[e])] += t.vals[e];
        }
        m
    };
    let coeffs = [1.0, 3e-4, 2e-7];
    let mut all = Triplets::new();
    b.iteration_matrix(q.as_slice(), v.as_slice(), coeffs, 0, &mut all);
    let block = b
        .rotated_block()
        .expect("ffrf-full has a rotated nodal block");
    assert_eq!(block.first(), 7);
    let mut s0 = Triplets::new();
    block.s0(coeffs, 0, &mut s0);
    let mut border = Triplets::new();
    block.outside(q.as_slice(), v.as_slice(), coeffs, 0, &mut border);
    // what S₀ and the border leave out is the nodal gyroscopic block c_d (M_s ⊗ 2 ω~)
    let th = Vector4::new(q[3], q[4], q[5], q[6]);
    let w = ep_g_local(&th) * Vector4::new(v[3], v[4], v[5], v[6]);
    let wt = skew(&w) * 2.0;
    let mut gyro = DMatrix::zeros(dim, dim);
    for i in 0..n {
        for j in 0..n {
            let block = wt * (coeffs[1] * f.ms[(i, j)]);
            gyro.view_mut((7 + 3 * i, 7 + 3 * j), (3, 3))
                .copy_from(&block);
        }
    }
    let rest = dense(&all) - dense(&s0) - dense(&border);
    // (the difference cancels S₀'s entries, ≈ 1e5 × the gyroscopic ones: round-off ≈ 1e-11)
    report(
        "iteration matrix − S₀ − border vs the nodal gyroscopic block",
        mat_rel(&rest, &gyro),
        1e-9,
    );
    // S₀ is symmetric (Cholesky) and the rotated form applies at this spin only
    let s = dense(&s0);
    assert!((&s - s.transpose()).norm() <= 1e-14 * s.norm());
    let ratio = coeffs[1] * 2.0 * w.norm() / coeffs[0];
    println!("c_d·2|ω|/c_m = {ratio:.3e}");
    assert!(block.rotation(q.as_slice(), v.as_slice(), coeffs).is_some());
    // with frame rows (Buckens) the block is left out up to 1 % of c_m M̄ and factorised itself
    // above; no correction
    let spin = |ratio: f64| [1.0, ratio / (2.0 * w.norm()), 2e-7];
    assert!(block
        .correction(q.as_slice(), v.as_slice(), coeffs)
        .is_none());
    assert!(block
        .rotation(q.as_slice(), v.as_slice(), spin(0.02))
        .is_none());
    assert!(block
        .correction(q.as_slice(), v.as_slice(), spin(0.05))
        .is_none());
}

/// The nodal block of the iteration matrix minus S₀ (in reduced coordinates q_r with clamped
/// nodes), as a dense matrix, and the dense S₀ of the block (both 3n_r square).
fn nodal_rest_and_s0(
    b: &FfrfFullBody,
    q: &DVector<f64>,
    v: &DVector<f64>,
    coeffs: [f64; 3],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let dim = q.len();
    let dense = |t: &Triplets| {
        let mut m = DMatrix::zeros(dim, dim);
        for e in 0..t.len() {
            m[(t.rows[e], t.cols[e])] += t.vals[e];
        }
        m.view((7, 7), (dim - 7, dim - 7)).into_owned()
    };
    let mut all = Triplets::new();
    b.iteration_matrix(q.as_slice(), v.as_slice(), coeffs, 0, &mut all);
    let mut s0 = Triplets::new();
    b.rotated_block().unwrap().s0(coeffs, 0, &mut s0);
    let s0 = dense(&s0);
    (dense(&all) - &s0, s0)
}

#[test]
fn gyroscopic_correction_is_the_rest_of_the_nodal_block_and_its_bound_holds() {
    // docs/theory.md §5.6, §16.12: nodal block = S₀ + E, E = c_d Pᵀ (M_s ⊗ 2 w~) P, and
    // ‖S₀^(−1/2) E S₀^(−1/2)‖₂ ≤ 2 c_d |w| / c_m; for the Buckens frame (P = I) and for a frame
    // clamped at the nodes of the left face (P drops them)
    let f = fixture();
    let n = f.xbar.len();
    let left: Vec<usize> = (0..n).filter(|&i| f.xbar[i].x.abs() < 1e-9).collect();
    assert!(left.len() >= 4, "the left face has nodes");
    let clamped = {
        let fe = BodyReader::open(&f.path).unwrap().fe().unwrap().unwrap();
        let data = super::FfrfFullData {
            nodes: f.xbar.clone(),
            mass_scalar: fe.mass_scalar,
            stiffness: fe.stiffness,
            damping: rayleigh(),
            interfaces: Vec::new(),
            model: super::FullModel {
                frame: super::FullFrame::Clamped {
                    name: "left".into(),
                    nodes: left.clone(),
                },
                rigid_rbe2: false,
            },
        };
        FfrfFullBody::new("blk", data, &InitialState::default()).expect("clamped ffrf-full")
    };
    let (q, v) = state(n, 47);
    let spin_of = |ratio: f64| {
        let th = Vector4::new(q[3], q[4], q[5], q[6]);
        let w = ep_g_local(&th) * Vector4::new(v[3], v[4], v[5], v[6]);
        [1.3, ratio * 1.3 / (2.0 * w.norm()), 2e-7]
    };
    {
        // the rule of the clamped frame: corrected from the first turn up to
        // GYROSCOPIC_CORRECTED (off at present, see its comment), then LU
        let nr = clamped.n_coordinates();
        let (qc, vc) = (q.rows(0, nr), v.rows(0, nr));
        let block = clamped.rotated_block().unwrap();
        for ratio in [1e-6, 0.05, 0.2] {
            let corrected = ratio <= super::GYROSCOPIC_CORRECTED;
            let c = spin_of(ratio);
            let has = block.correction(qc.as_slice(), vc.as_slice(), c).is_some();
            let rotated = block.rotation(qc.as_slice(), vc.as_slice(), c).is_some();
            assert_eq!((has, rotated), (corrected, corrected), "ratio {ratio}");
        }
        assert!(block
            .correction(qc.as_slice(), vc.as_slice(), [1.0, 0.0, 2e-7])
            .is_none());
    }
    // the operator itself, also for P = I (a Buckens body at a spin where it would be asked)
    let buckens = full(rayleigh());
    let operator = |b: &FfrfFullBody, q: &[f64], v: &[f64], c: [f64; 3]| {
        let (w, _) = b.gyroscopic_ratio(q, v, c);
        super::gyroscopic::GyroscopicCorrection::new(b.gyroscopic.clone(), w, c[0], c[1])
    };
    for (what, b) in [("Buckens", buckens), ("clamped", clamped)] {
        let nr = b.n_coordinates() - 7;
        let mut q = q.rows(0, 7 + nr).into_owned();
        q.rows_mut(7, nr)
            .copy_from(&DVector::from_fn(nr, |i, _| 1e-4 * (i as f64).sin()));
        let v = v.rows(0, 7 + nr).into_owned();
        // c_d·2|w|/c_m = 0.05
        let coeffs = spin_of(0.05);
        let e = operator(&b, q.as_slice(), v.as_slice(), coeffs);
        let (rest, s0) = nodal_rest_and_s0(&b, &q, &v, coeffs);
        let mut op = DMatrix::zeros(nr, nr);
        let mut col = vec![0.0; nr];
        for j in 0..nr {
            let mut x = vec![0.0; nr];
            x[j] = 1.0;
            col.iter_mut().for_each(|c| *c = 0.0);
            e.add_times(1.0, &x, &mut col);
            op.set_column(j, &DVector::from_column_slice(&col));
        }
        report(
            &format!("{what}: E by the operator vs iteration matrix − S₀ (nodal block)"),
            mat_rel(&op, &rest),
            1e-9,
        );
        let l = s0.clone().cholesky().expect("S₀ is positive definite");
        let li = l.l().try_inverse().unwrap();
        let k = &li * &op * li.transpose();
        let norm = k.singular_values().max();
        println!(
            "{what}: ‖S₀^(-1/2) E S₀^(-1/2)‖₂ = {norm:.4e}, bound {:.4e}",
            e.bound()
        );
        assert!((e.bound() - 0.05).abs() < 1e-12);
        assert!(norm <= e.bound() * (1.0 + 1e-12), "{what}: bound violated");
        assert!(norm >= 0.5 * e.bound(), "{what}: the bound is not far off");
        assert!((&k + k.transpose()).norm() <= 1e-12 * k.norm(), "E is skew");
    }
}
