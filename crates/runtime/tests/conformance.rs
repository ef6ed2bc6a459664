//! Conformance of every production formulation with the reference path
//! (crates/runtime/src/framework, docs/theory.md §2.4): at seeded random states and velocities,
//! mass, forces (gravity, Rayleigh damping, a marker load), the exact tangent pieces, internal
//! constraints, energies and marker kinematics with their Jacobians and convective terms, to
//! 1e-12 relative. Then the reference itself against finite differences of its energy and a
//! brute-force Lᵀ M̄ L. Meshes: data/meshes/block_hex8.msh (99 nodes) reduced in a temporary
//! folder. Run with `-- --nocapture` to see every measured figure.

use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::{
    BodyConstraintEval, BodyConstraints, BodyMarkers, Formulation, InitialState, MarkerLoad,
    ModalDamping, RayleighDamping,
};
use flexbody_runtime::framework::evaluator as ev;
use flexbody_runtime::framework::{
    CoRotated, ElasticBasis, ElasticDamping, FloatingFrame, Kinematics, NaturalFrame, ReferenceMesh,
};
use flexbody_runtime::load::{
    load_ffrf_body, load_ffrf_body_with, load_rigid_body, FfrfRequest, InvariantSet,
};
use flexbody_runtime::load_ffrf_full::{load_ffrf_full_body, FfrfFullRequest};
use flexbody_runtime::load_fncf::load_fncf_body;
use flexbody_runtime::load_full::{
    load_acf_body, load_gcms_body, load_linear_body, FullRequest, GcmsRequest,
};
use flexbody_runtime::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector4};

const TOL: f64 = 1e-12;
/// Bound of the co-rotated tangents' left-out frame terms at a strain of ≈ 1e-3 (they are
/// O(strain) relative to A_bd K Aᵀ_bd, docs/theory.md §2.2).
const STRAINED: f64 = 1e-2;
const ALPHA: f64 = 3.0;
const BETA: f64 = 2e-5;

struct Fixture {
    _dir: tempfile::TempDir,
    path: PathBuf,
    mesh: Arc<ReferenceMesh>,
}

fn make(
    basis: BasisChoice,
    modes: usize,
    uses: Vec<FormulationKind>,
    ifaces: &[(&str, InterfaceKind)],
) -> Fixture {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("block.h5");
    let mesh = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/block_hex8.msh");
    let mut req = ReduceRequest::new(
        mesh,
        &path,
        modes,
        Materials::uniform(Material::preset("steel").expect("steel")),
    );
    req.uses = uses;
    req.basis = basis;
    req.interfaces = ifaces.iter().map(|(n, k)| (n.to_string(), *k)).collect();
    reduce(&req, &Silent).expect("reduce block_hex8");
    let mesh = Arc::new(ReferenceMesh::from_body_file(&path).expect("reference mesh"));
    Fixture {
        _dir: dir,
        path,
        mesh,
    }
}

/// Free-free modes, every formulation's data, RBE3 interfaces at both ends.
fn free() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        make(
            BasisChoice::Free,
            8,
            vec![
                FormulationKind::Ffrf,
                FormulationKind::FfrfLumped,
                FormulationKind::FfrfFull,
                FormulationKind::Acf,
                FormulationKind::Gcms,
            ],
            &[
                ("left", InterfaceKind::Rbe3),
                ("right", InterfaceKind::Rbe3),
            ],
        )
    })
}

/// Craig–Bampton on an RBE2 'left' (the frame is attached to it) and an RBE3 'right'.
fn cb() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        make(
            BasisChoice::CraigBampton,
            4,
            vec![
                FormulationKind::Ffrf,
                FormulationKind::FfrfLumped,
                FormulationKind::FfrfFull,
            ],
            &[
                ("left", InterfaceKind::Rbe2),
                ("right", InterfaceKind::Rbe3),
            ],
        )
    })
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
    fn vec(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| s * self.next()).collect()
    }
}

thread_local! {
    static FAILED: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Prints a measured error; records a failure above the tolerance (NaN fails), so that every
/// figure of a case is printed before [`finish`] fails the test.
fn report(what: &str, err: f64, tol: f64) {
    println!("  {what}: {err:.3e} (tolerance {tol:.0e})");
    if err.is_nan() || err > tol {
        FAILED.with(|f| {
            f.borrow_mut()
                .push(format!("{what}: error {err:.3e} exceeds {tol:.0e}"))
        });
    }
}

/// Fails the test if any [`report`] exceeded its tolerance.
fn finish() {
    let failed = FAILED.with(|f| std::mem::take(&mut *f.borrow_mut()));
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// ‖a − b‖ / max(‖b‖, floor).
fn rel(a: &[f64], b: &[f64], floor: f64) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    d.sqrt() / n.sqrt().max(floor).max(1e-300)
}

fn axis_angle(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).into_inner()
}

fn marker_specs() -> Vec<(&'static str, MarkerSpec)> {
    vec![
        (
            "frame point",
            MarkerSpec::Frame {
                point: Vector3::new(0.7, 0.08, 0.03),
                orientation: axis_angle(Vector3::new(1.0, -2.0, 0.5), 0.6),
            },
        ),
        ("node 17", MarkerSpec::Node(17)),
        ("interface right", MarkerSpec::Interface("right".into())),
        ("interface left", MarkerSpec::Interface("left".into())),
    ]
}

/// What the production tangent contains, by piece of the reference's exact tangent.
#[derive(Clone, Copy)]
enum TangentScope {
    /// stiffness = elastic + damping-force pieces, damping = gyroscopic + damping (floating frame;
    /// the inertial and gravity q-derivatives are left out).
    FloatingFrame,
    /// Everything exact (`linear`).
    Exact,
    /// Co-rotated: stiffness = A_bd K Aᵀ_bd, damping = α M + β A_bd K Aᵀ_bd; exact only at an
    /// unstrained state with α = 0 (the frame-derivative terms of the elastic and of the
    /// damping force are left out).
    Corotated,
}

/// The constraint manifold of a kinematics' frame coordinates, along which tangents are
/// compared (off it the production and the reference continue the maps differently).
#[derive(Clone, Copy, PartialEq)]
enum Manifold {
    /// No frame coordinates (acf, gcms, linear).
    Flat,
    /// Euler parameters q[3..7] on |θ| = 1 (rigid, ffrf, ffrf-full).
    EulerParameters,
    /// Natural coordinates A = [a₁ a₂ a₃] = q[3..12] on AᵀA = I (fncf).
    Orthonormal,
}

fn manifold<K: Kinematics>(kin: &K) -> Manifold {
    match (kin.kind(), kin.n_constraints()) {
        (FormulationKind::Fncf, _) => Manifold::Orthonormal,
        (_, 0) => Manifold::Flat,
        _ => Manifold::EulerParameters,
    }
}

/// δA − A sym(AᵀδA): the part of δA = q[3..12] (column-major) tangent to AᵀA = I at an
/// orthonormal A (AᵀδA skew).
fn orthonormal_tangent(q: &[f64], d: &mut [f64]) {
    let a = Matrix3::from_column_slice(&q[3..12]);
    let da = Matrix3::from_column_slice(&d[3..12]);
    let w = a.transpose() * da;
    let t = da - a * (w + w.transpose()) * 0.5;
    d[3..12].copy_from_slice(t.as_slice());
}

/// Tangent directions: random, with the frame part tangent to the manifold (|θ| = 1 for Euler
/// parameters, AᵀA = I for natural coordinates), so that off-manifold extensions do not matter.
fn directions(n: usize, q: &[f64], on: Manifold, seed: u64) -> Vec<Vec<f64>> {
    let mut g = Lcg(seed);
    (0..3)
        .map(|_| {
            let mut d = g.vec(n, 1.0);
            match on {
                Manifold::Flat => {}
                Manifold::EulerParameters => {
                    let th = Vector4::new(q[3], q[4], q[5], q[6]);
                    let dt = Vector4::new(d[3], d[4], d[5], d[6]);
                    let p = dt - th * th.dot(&dt);
                    d[3..7].copy_from_slice(p.as_slice());
                }
                Manifold::Orthonormal => orthonormal_tangent(q, &mut d),
            }
            d
        })
        .collect()
}

fn mat(b: &dyn Formulation, q: &[f64]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(q.len(), q.len());
    b.mass(q, &mut m);
    m
}

/// The whole comparison of one production body with its reference kinematics at (q, v).
fn conform<K: Kinematics>(
    what: &str,
    prod: &mut dyn Formulation,
    kin: &mut K,
    q: &[f64],
    v: &[f64],
    scope: TangentScope,
    tol_tangent: f64,
) {
    println!("{what} ({} coordinates):", q.len());
    let unstrained = tol_tangent == TOL && matches!(scope, TangentScope::Corotated);
    let n = q.len();
    let g = Vector3::new(0.3, -9.81, 1.2);
    let on = manifold(kin);
    // mass and forces
    let m_ref = ev::mass(kin, q);
    report(
        "mass M = Lᵀ M̄ L",
        rel(mat(prod, q).as_slice(), m_ref.as_slice(), 0.0),
        TOL,
    );
    let parts = ev::forces(kin, q, v, &g);
    let f_ref = parts.total();
    let mut f = vec![0.0; n];
    prod.forces(q, v, &g, &mut f);
    if unstrained {
        // c̄_f of a rotated unstrained body is round-off (≈ 1e-14 m), K̄ c̄_f noise of ≈ 1e-5 N:
        // the forces are compared at the strained state
        let cf = kin.elastic(q);
        println!(
            "    forces compared at the strained state (|c̄_f| = {:.1e} m is round-off here)",
            cf.iter().map(|x| x * x).sum::<f64>().sqrt()
        );
    } else {
        report(
            "forces f (gravity, f_v, elastic, damping)",
            rel(&f, f_ref.as_slice(), 0.0),
            TOL,
        );
    }
    let pieces = [
        &parts.inertial,
        &parts.gravity,
        &parts.elastic,
        &parts.damping,
    ];
    println!(
        "    |f_v| {:.3e}, |gravity| {:.3e}, |elastic| {:.3e}, |damping| {:.3e}",
        pieces[0].norm(),
        pieces[1].norm(),
        pieces[2].norm(),
        pieces[3].norm()
    );
    // energies
    let e_p = prod.energy(q, v, &g);
    let e_r = ev::energy(kin, q, v, &g);
    report(
        "energy (kinetic, elastic, gravity)",
        rel(
            &[e_p.kinetic, e_p.elastic, e_p.gravity],
            &[e_r.kinetic, e_r.elastic, e_r.gravity],
            0.0,
        ),
        TOL,
    );
    // internal constraints
    if prod.n_constraints() != kin.n_constraints() {
        panic!(
            "{what}: {} internal rows, reference {}",
            prod.n_constraints(),
            kin.n_constraints()
        );
    }
    if kin.n_constraints() > 0 {
        let nc = kin.n_constraints();
        let mut c = BodyConstraintEval {
            residual: DVector::zeros(nc),
            jacobian: DMatrix::zeros(nc, n),
            convective: DVector::zeros(nc),
        };
        prod.constraints(q, v, &mut c);
        let r = ev::constraints(kin, q, v);
        report(
            "constraint residuals",
            rel(c.residual.as_slice(), r.residual.as_slice(), 1.0),
            TOL,
        );
        report(
            "constraint Jacobian",
            rel(c.jacobian.as_slice(), r.jacobian.as_slice(), 0.0),
            TOL,
        );
        report(
            "constraint g̈ − J q̈",
            rel(c.convective.as_slice(), r.convective.as_slice(), 0.0),
            TOL,
        );
    }
    // tangents along tangent directions
    let mut kp = DMatrix::zeros(n, n);
    let mut cp = DMatrix::zeros(n, n);
    prod.tangent(q, v, &mut kp, &mut cp);
    let (mut ek, mut ec, mut left) = (0.0_f64, 0.0_f64, 0.0_f64);
    for d in directions(n, q, on, 11) {
        let s = ev::stiffness_along(kin, q, v, &g, &d);
        let (gy, dm) = ev::damping_along(kin, q, v, &d);
        let dv = DVector::from_column_slice(&d);
        let (k_exp, c_exp) = match scope {
            TangentScope::FloatingFrame => (&s.elastic + &s.damping, &gy + &dm),
            TangentScope::Exact => (s.total(), &gy + &dm),
            TangentScope::Corotated => (s.elastic.clone(), &gy + &dm),
        };
        ek = ek.max(rel((&kp * &dv).as_slice(), k_exp.as_slice(), 0.0));
        ec = ec.max(rel((&cp * &dv).as_slice(), c_exp.as_slice(), 0.0));
        left = left.max((s.total() - &k_exp).norm() / s.total().norm());
    }
    report("stiffness K d (the exact part)", ek, tol_tangent);
    report("damping C d (gyroscopic + damping)", ec, tol_tangent);
    println!(
        "    left out of the stiffness (what the production tangent does not contain): {left:.3e} of |K d|"
    );
    // markers
    for (name, spec) in marker_specs() {
        let ip = prod.add_marker(&spec).expect("production marker");
        let ir = kin.add_marker(&spec).expect("reference marker");
        conform_marker(name, prod, kin, ip, ir, q, v, on);
    }
    finish();
}

#[allow(clippy::too_many_arguments)]
fn conform_marker<K: Kinematics>(
    name: &str,
    prod: &dyn Formulation,
    kin: &K,
    ip: usize,
    ir: usize,
    q: &[f64],
    v: &[f64],
    on: Manifold,
) {
    let n = q.len();
    let mut kp = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jp = MarkerJacobian::zeros(n);
    prod.marker(ip, q, v, &mut kp, &mut jp);
    let (kr, jr) = ev::marker(kin, ir, q, v);
    let vel = kr.velocity.norm() + kr.angular_velocity.norm();
    let acc = vel * vel;
    let errs = [
        rel(kp.position.as_slice(), kr.position.as_slice(), 0.0),
        rel(kp.rotation.as_slice(), kr.rotation.as_slice(), 0.0),
        rel(kp.velocity.as_slice(), kr.velocity.as_slice(), vel),
        rel(
            kp.angular_velocity.as_slice(),
            kr.angular_velocity.as_slice(),
            vel,
        ),
        rel(
            kp.acceleration_convective.as_slice(),
            kr.acceleration_convective.as_slice(),
            acc,
        ),
        rel(
            kp.angular_acceleration_convective.as_slice(),
            kr.angular_acceleration_convective.as_slice(),
            acc,
        ),
        rel(jp.position.as_slice(), jr.position.as_slice(), 0.0),
        rel(jp.rotation.as_slice(), jr.rotation.as_slice(), 1.0),
    ];
    report(
        &format!("marker {name}: p, R, ṗ, ω, γ_p, γ_θ, ∂p/∂q, ∂θ/∂q (max)"),
        errs.iter().copied().fold(0.0, f64::max),
        TOL,
    );
    // a marker load: generalized force and its tangent
    let (force, torque) = (
        Vector3::new(120.0, -40.0, 75.0),
        Vector3::new(-8.0, 15.0, 3.0),
    );
    let mut gp = vec![0.0; n];
    prod.add_marker_generalized_force(ip, q, &force, &torque, &mut gp);
    let gr = jr.position.transpose() * force + jr.rotation.transpose() * torque;
    let mut tp = DMatrix::zeros(n, n);
    prod.marker_load_tangent(ip, q, &force, &torque, &mut tp);
    let (dp, dw) = prod.marker_velocity_tangent(ip, q, v);
    let (dpr, dwr) = ev::marker_velocity_tangent(kin, ir, q, v);
    let (mut et, mut ev_) = (0.0_f64, 0.0_f64);
    for d in directions(n, q, on, 5) {
        let dv = DVector::from_column_slice(&d);
        let t_ref = ev::marker_load_tangent_along(kin, ir, q, &force, &torque, &d);
        et = et.max(rel((&tp * &dv).as_slice(), t_ref.as_slice(), 0.0));
        let a = [(&dp * &dv).as_slice(), (&dw * &dv).as_slice()].concat();
        let b = [(&dpr * &dv).as_slice(), (&dwr * &dv).as_slice()].concat();
        ev_ = ev_.max(rel(&a, &b, vel * dv.norm()));
    }
    report(
        &format!("marker {name}: load J_pᵀF + J_θᵀT, its tangent, ∂(ṗ, ω)/∂q (max)"),
        rel(&gp, gr.as_slice(), 0.0).max(et).max(ev_),
        TOL,
    );
}

/// A floating-frame state: large rotation, spin (θ̇ ⊥ θ), elastic coordinates of size `e`.
fn floating_state(n: usize, e: f64, ed: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut g = Lcg(seed);
    let mut q = g.vec(n, e);
    let mut v = g.vec(n, ed);
    let th = Vector4::new(0.7, -0.3, 0.5, 0.4 + 0.1 * g.next()).normalize();
    q[..3].copy_from_slice(&[0.3, -0.1, 0.2]);
    q[3..7].copy_from_slice(th.as_slice());
    let td = Vector4::new(2.0, -3.0, 1.5, 4.0);
    v[3..7].copy_from_slice((td - th * th.dot(&td)).as_slice());
    v[..3].copy_from_slice(&[1.0, -2.0, 0.5]);
    (q, v)
}

fn rayleigh() -> ModalDamping {
    ModalDamping::Rayleigh {
        alpha: ALPHA,
        beta: BETA,
    }
}

fn elastic_damping(alpha: f64) -> Option<ElasticDamping> {
    Some(ElasticDamping { alpha, beta: BETA })
}

#[test]
fn rigid_conforms() {
    let f = free();
    let mut prod = load_rigid_body(&f.path, "r", &InitialState::default()).expect("rigid");
    let mut kin = FloatingFrame::new(f.mesh.clone(), ElasticBasis::Rigid, None);
    let (q, v) = floating_state(7, 0.0, 0.0, 3);
    conform(
        "rigid",
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::FloatingFrame,
        TOL,
    );
}

fn ffrf_case(f: &Fixture, what: &str, seed: u64, set: InvariantSet) {
    let req = FfrfRequest {
        modes: None,
        damping: rayleigh(),
        initial: InitialState::default(),
    };
    let mut prod = load_ffrf_body_with(&f.path, "f", &req, set).expect("ffrf");
    let mesh = match set {
        InvariantSet::Consistent => f.mesh.clone(),
        InvariantSet::Lumped => lumped_mesh(f),
    };
    let psi = mesh.modes.clone().expect("modes");
    let m = psi.ncols();
    let mut kin = FloatingFrame::new(mesh, ElasticBasis::Modes(psi), elastic_damping(ALPHA));
    let (q, v) = floating_state(7 + m, 0.02, 0.5, seed);
    conform(
        what,
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::FloatingFrame,
        TOL,
    );
}

/// The fixture's reference mesh with M_s replaced by the lumped mass diag(mᵢ) of the body
/// file's `/invariants/ffrf_lumped` (docs/theory.md §7.1): the mass the `ffrf-lumped` body
/// is the exact nodal-based body of, stiffness and modes unchanged.
fn lumped_mesh(f: &Fixture) -> Arc<ReferenceMesh> {
    let reader = flexbody_io::body::BodyReader::open(&f.path).expect("open body file");
    let lumped = reader
        .ffrf_lumped()
        .expect("read /invariants/ffrf_lumped")
        .expect("the fixture is made --for ffrf-lumped");
    let mut mesh = (*f.mesh).clone();
    assert_eq!(lumped.nodal_masses.len(), mesh.n_nodes());
    let consistent: f64 = mesh.mass_scalar.sum();
    mesh.mass_scalar = DMatrix::from_diagonal(&DVector::from_vec(lumped.nodal_masses));
    let total: f64 = mesh.mass_scalar.sum();
    println!(
        "  lumped mass ({}): Σ mᵢ = {total:.6e} kg, consistent 1ᵀ M_s 1 = {consistent:.6e} kg",
        lumped.lumping
    );
    Arc::new(mesh)
}

#[test]
fn ffrf_free_free_conforms() {
    ffrf_case(
        free(),
        "ffrf, free-free modes (Buckens frame)",
        4,
        InvariantSet::Consistent,
    );
}

#[test]
fn ffrf_craig_bampton_conforms() {
    ffrf_case(
        cb(),
        "ffrf, Craig–Bampton (frame on the RBE2 interface)",
        5,
        InvariantSet::Consistent,
    );
}

#[test]
fn ffrf_lumped_conforms_with_the_lumped_mass() {
    ffrf_case(
        free(),
        "ffrf-lumped, free-free modes, reference with M̄ = diag(mᵢ) ⊗ I₃",
        12,
        InvariantSet::Lumped,
    );
    ffrf_case(
        cb(),
        "ffrf-lumped, Craig–Bampton, reference with M̄ = diag(mᵢ) ⊗ I₃",
        13,
        InvariantSet::Lumped,
    );
}

/// A natural-coordinate state: r₀, A a large rotation (from the Euler parameters of
/// [`floating_state`], by nalgebra), Ȧ = ω~ A (AᵀȦ skew: on the velocity constraints), modal
/// coordinates of size `e` and rates of size `ed`.
fn natural_state(m: usize, e: f64, ed: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (qf, vf) = floating_state(7 + m, e, ed, seed);
    let th = nalgebra::Quaternion::new(qf[3], qf[4], qf[5], qf[6]);
    let a = nalgebra::UnitQuaternion::from_quaternion(th)
        .to_rotation_matrix()
        .into_inner();
    let omega = Vector3::new(2.0, -3.0, 1.5);
    let ad = omega.cross_matrix() * a;
    let mut q = vec![0.0; 12 + m];
    let mut v = vec![0.0; 12 + m];
    q[..3].copy_from_slice(&qf[..3]);
    v[..3].copy_from_slice(&vf[..3]);
    q[3..12].copy_from_slice(a.as_slice());
    v[3..12].copy_from_slice(ad.as_slice());
    q[12..].copy_from_slice(&qf[7..]);
    v[12..].copy_from_slice(&vf[7..]);
    (q, v)
}

fn fncf_case(f: &Fixture, what: &str, seed: u64) {
    let req = FfrfRequest {
        modes: None,
        damping: rayleigh(),
        initial: InitialState::default(),
    };
    let mut prod = load_fncf_body(&f.path, "n", &req).expect("fncf");
    let psi = f.mesh.modes.clone().expect("modes");
    let m = psi.ncols();
    let mut kin = NaturalFrame::new(f.mesh.clone(), psi, elastic_damping(ALPHA));
    let (q, v) = natural_state(m, 0.02, 0.5, seed);
    conform(
        what,
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::FloatingFrame,
        TOL,
    );
    // off AᵀA = I (A stretched and sheared by ≈ 5 %, Ȧ arbitrary) the mass, forces, energies
    // and constraint rows are still those of r(q) = r₀ + A (x̄ + Ψζ) (docs/theory.md §11.3)
    let mut g = Lcg(seed + 100);
    let qo: Vec<f64> = q
        .iter()
        .enumerate()
        .map(|(i, x)| {
            if (3..12).contains(&i) {
                x + 0.05 * g.next()
            } else {
                *x
            }
        })
        .collect();
    let vo: Vec<f64> = v.iter().map(|x| x + 0.3 * g.next()).collect();
    let grav = Vector3::new(0.3, -9.81, 1.2);
    let a = Matrix3::from_column_slice(&qo[3..12]);
    println!(
        "  off the constraints: |AᵀA − I| = {:.2e}",
        (a.transpose() * a - Matrix3::identity()).norm()
    );
    report(
        "off AᵀA = I: mass M = Lᵀ M̄ L",
        rel(
            mat(&prod, &qo).as_slice(),
            ev::mass(&kin, &qo).as_slice(),
            0.0,
        ),
        TOL,
    );
    let mut fo = vec![0.0; qo.len()];
    prod.forces(&qo, &vo, &grav, &mut fo);
    report(
        "off AᵀA = I: forces f",
        rel(
            &fo,
            ev::forces(&kin, &qo, &vo, &grav).total().as_slice(),
            0.0,
        ),
        TOL,
    );
    let (e_p, e_r) = (
        prod.energy(&qo, &vo, &grav),
        ev::energy(&kin, &qo, &vo, &grav),
    );
    report(
        "off AᵀA = I: energy (kinetic, elastic, gravity)",
        rel(
            &[e_p.kinetic, e_p.elastic, e_p.gravity],
            &[e_r.kinetic, e_r.elastic, e_r.gravity],
            0.0,
        ),
        TOL,
    );
    let mut c = BodyConstraintEval {
        residual: DVector::zeros(6),
        jacobian: DMatrix::zeros(6, qo.len()),
        convective: DVector::zeros(6),
    };
    prod.constraints(&qo, &vo, &mut c);
    let r = ev::constraints(&kin, &qo, &vo);
    report(
        "off AᵀA = I: constraint g, J, g̈ − J q̈ (max)",
        rel(c.residual.as_slice(), r.residual.as_slice(), 0.0)
            .max(rel(c.jacobian.as_slice(), r.jacobian.as_slice(), 0.0))
            .max(rel(c.convective.as_slice(), r.convective.as_slice(), 0.0)),
        TOL,
    );
    finish();
}

#[test]
fn fncf_free_free_conforms() {
    fncf_case(free(), "fncf, free-free modes (Buckens frame)", 14);
}

#[test]
fn fncf_craig_bampton_conforms() {
    fncf_case(
        cb(),
        "fncf, Craig–Bampton (frame on the RBE2 interface)",
        15,
    );
}

#[test]
fn ffrf_full_conforms() {
    let f = free();
    let req = FfrfFullRequest {
        damping: rayleigh(),
        initial: InitialState::default(),
        // a free-free file: Buckens frame, averaged faces, as the reference kinematics
        model: Default::default(),
    };
    let mut prod = load_ffrf_full_body(&f.path, "u", &req).expect("ffrf-full");
    let mut kin = FloatingFrame::new(f.mesh.clone(), ElasticBasis::Nodal, elastic_damping(ALPHA));
    let n = kin.n_coordinates();
    let (q, v) = floating_state(n, 1e-3, 0.05, 6);
    conform(
        "ffrf-full",
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::FloatingFrame,
        TOL,
    );
}

/// Nodal displacements of the block rotated by `angle` about a skew axis, moved, plus a
/// random strain of size `e` (mesh coordinates: c = A x̄ + t − x̄ + δ).
fn rotated_nodes(mesh: &ReferenceMesh, angle: f64, e: f64, seed: u64) -> Vec<f64> {
    let a = axis_angle(Vector3::new(0.3, 1.0, -0.6), angle);
    let t = Vector3::new(0.5, -0.2, 1.3);
    let mut g = Lcg(seed);
    mesh.nodes
        .iter()
        .flat_map(|x| {
            let x = Vector3::from(*x);
            let c = a * x + t - x + Vector3::new(g.next(), g.next(), g.next()) * e;
            [c[0], c[1], c[2]]
        })
        .collect()
}

fn full_request(alpha: f64) -> FullRequest {
    FullRequest {
        initial: InitialState::default(),
        damping: Some(RayleighDamping { alpha, beta: BETA }),
    }
}

#[test]
fn acf_conforms() {
    let f = free();
    let n = 3 * f.mesh.n_nodes();
    let v = Lcg(21).vec(n, 0.3);
    // unstrained, rotated by 125°: the production tangent is exact there (α = 0)
    let q0 = rotated_nodes(&f.mesh, 125f64.to_radians(), 0.0, 8);
    let mut prod = load_acf_body(&f.path, "a", &full_request(0.0)).expect("acf");
    let mut kin = CoRotated::acf(f.mesh.clone(), elastic_damping(0.0));
    conform(
        "acf, unstrained at 125°",
        &mut prod,
        &mut kin,
        &q0,
        &v,
        TangentScope::Corotated,
        TOL,
    );
    // strained by ≈ 1e-3: forces and markers exact, tangents O(strain) off
    let q = rotated_nodes(&f.mesh, 125f64.to_radians(), 1e-4, 8);
    let mut prod = load_acf_body(&f.path, "a", &full_request(ALPHA)).expect("acf");
    let mut kin = CoRotated::acf(f.mesh.clone(), elastic_damping(ALPHA));
    conform(
        "acf, strained at 125°",
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::Corotated,
        STRAINED,
    );
}

#[test]
fn linear_conforms_at_a_tilted_state() {
    let f = free();
    let n = 3 * f.mesh.n_nodes();
    let v = Lcg(22).vec(n, 0.3);
    let q = rotated_nodes(&f.mesh, 30f64.to_radians(), 1e-4, 9);
    let mut prod = load_linear_body(&f.path, "l", &full_request(ALPHA)).expect("linear");
    let mut kin = CoRotated::linear(f.mesh.clone(), elastic_damping(ALPHA));
    conform(
        "linear, tilted by 30°",
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::Exact,
        TOL,
    );
    // what a tilt means to linear FEM (docs/theory.md §10): the rigid 30° rotation is strain
    let tilt = rotated_nodes(&f.mesh, 30f64.to_radians(), 0.0, 9);
    let z = vec![0.0; n];
    let g = Vector3::zeros();
    let u_lin = ev::energy(&kin, &tilt, &z, &g).elastic;
    let u_acf = ev::energy(&CoRotated::acf(f.mesh.clone(), None), &tilt, &z, &g).elastic;
    let u_prod = prod.energy(&tilt, &z, &g).elastic;
    println!("  rigid 30° tilt: elastic energy linear {u_lin:.4e} J (production {u_prod:.4e} J), acf {u_acf:.1e} J");
    report(
        "linear: production U of the tilt = reference",
        (u_prod - u_lin).abs() / u_lin,
        TOL,
    );
    assert!(
        u_acf < 1e-12 * u_lin,
        "acf must see no strain in a rigid tilt"
    );
}

/// GCMS coordinates whose nodal positions are those of `rotated_nodes` projected onto the
/// span (M_s-weighted least squares per component), plus a random `e` on every coefficient.
fn gcms_coordinates(mesh: &ReferenceMesh, angle: f64, e: f64, seed: u64) -> Vec<f64> {
    let s = mesh.gcms_fields.as_ref().expect("gcms fields");
    let c = rotated_nodes(mesh, angle, 0.0, seed);
    let ms = &mesh.mass_scalar;
    let gram = s.transpose() * ms * s;
    let mut g = Lcg(seed);
    let mut q = vec![0.0; 3 * s.ncols()];
    for a in 0..3 {
        let ca = DVector::from_fn(mesh.n_nodes(), |i, _| c[3 * i + a]);
        let qa = gram
            .clone()
            .lu()
            .solve(&(s.transpose() * ms * ca))
            .expect("gram");
        for k in 0..s.ncols() {
            q[3 * k + a] = qa[k] + e * g.next();
        }
    }
    q
}

#[test]
fn gcms_conforms() {
    let f = free();
    let req = |alpha: f64| GcmsRequest {
        initial: InitialState::default(),
        damping: Some(RayleighDamping { alpha, beta: BETA }),
    };
    let q0 = gcms_coordinates(&f.mesh, 125f64.to_radians(), 0.0, 10);
    let n = q0.len();
    let v = Lcg(23).vec(n, 0.3);
    let mut prod = load_gcms_body(&f.path, "g", &req(0.0)).expect("gcms");
    let mut kin = CoRotated::gcms(f.mesh.clone(), elastic_damping(0.0));
    conform(
        "gcms, rigidly rotated 125°",
        &mut prod,
        &mut kin,
        &q0,
        &v,
        TangentScope::Corotated,
        TOL,
    );
    let q = gcms_coordinates(&f.mesh, 125f64.to_radians(), 1e-4, 10);
    let mut prod = load_gcms_body(&f.path, "g", &req(ALPHA)).expect("gcms");
    let mut kin = CoRotated::gcms(f.mesh.clone(), elastic_damping(ALPHA));
    conform(
        "gcms, strained at 125°",
        &mut prod,
        &mut kin,
        &q,
        &v,
        TangentScope::Corotated,
        STRAINED,
    );
}

// ---------------------------------------------------------------------------------------------
// The reference itself: its dual-number derivatives against central finite differences of its
// own kinematics and energies, its mass against a brute-force Lᵀ M̄ L with M̄ = M_s ⊗ I₃ formed.

/// 4th-order central difference of g at t = 0.
fn fd(g: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let (a, b, c, d) = (g(-2.0 * h), g(-h), g(h), g(2.0 * h));
    (0..a.len())
        .map(|i| (a[i] - d[i] + 8.0 * (c[i] - b[i])) / (12.0 * h))
        .collect()
}

/// 4th-order central second difference of g at t = 0.
fn fd2(g: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let (a, b, z, c, d) = (g(-2.0 * h), g(-h), g(0.0), g(h), g(2.0 * h));
    (0..a.len())
        .map(|i| (-a[i] + 16.0 * b[i] - 30.0 * z[i] + 16.0 * c[i] - d[i]) / (12.0 * h * h))
        .collect()
}

fn along(q: &[f64], d: &[f64], t: f64) -> Vec<f64> {
    q.iter().zip(d).map(|(a, b)| a + t * b).collect()
}

/// The Euler parameters of q + t d put back on |θ| = 1 (for a kinematics with them).
fn on_sphere(mut q: Vec<f64>, floating: bool) -> Vec<f64> {
    if floating {
        let n = (q[3..7].iter().map(|x| x * x).sum::<f64>()).sqrt();
        q[3..7].iter_mut().for_each(|x| *x /= n);
    }
    q
}

fn check_reference<K: Kinematics>(what: &str, kin: &mut K, q: &[f64], v: &[f64], h: f64) {
    println!("reference path, {what}:");
    let n = q.len();
    let on = manifold(kin);
    let g = Vector3::new(0.3, -9.81, 1.2);
    let mesh = kin.mesh().clone();
    let ns = mesh.n_nodes();
    let d = directions(n, q, on, 77).remove(0);
    // L, P and L̇q̇ against differences of r(q), c̄_f(q)
    let l = ev::position_jacobian(kin, q);
    let p = ev::elastic_jacobian(kin, q);
    let dv = DVector::from_column_slice(&d);
    let l_fd = fd(|t| kin.positions(&along(q, &d, t)), h);
    report(
        "L d vs difference of r",
        rel((&l * &dv).as_slice(), &l_fd, 0.0),
        1e-8,
    );
    let p_fd = fd(|t| kin.elastic(&along(q, &d, t)), h);
    report(
        "P d vs difference of c̄_f",
        rel((&p * &dv).as_slice(), &p_fd, 0.0),
        1e-7,
    );
    let lv = ev::convective(kin, q, v);
    let lv_fd = fd2(|t| kin.positions(&along(q, v, t)), h);
    // floor |q̇|² (m/s² on a metre-sized body): L̇ q̇ ≡ 0 for a constant L (acf)
    let lv_floor = v.iter().map(|x| x * x).sum::<f64>();
    report(
        "L̇ q̇ vs second difference of r",
        rel(&lv, &lv_fd, lv_floor),
        1e-6,
    );
    // brute-force Lᵀ M̄ L with L from differences and M̄ = M_s ⊗ I₃ formed
    let mbar = DMatrix::from_fn(3 * ns, 3 * ns, |i, j| {
        if i % 3 == j % 3 {
            mesh.mass_scalar[(i / 3, j / 3)]
        } else {
            0.0
        }
    });
    let l_cols: Vec<Vec<f64>> = (0..n)
        .map(|j| {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            fd(|t| kin.positions(&along(q, &e, t)), h)
        })
        .collect();
    let l_brute = DMatrix::from_fn(3 * ns, n, |i, j| l_cols[j][i]);
    let m_brute = l_brute.transpose() * &mbar * &l_brute;
    report(
        "M vs brute-force Lᵀ M̄ L",
        rel(ev::mass(kin, q).as_slice(), m_brute.as_slice(), 0.0),
        1e-8,
    );
    // forces against the energy: elastic and gravity = −∇U, −∇V; f_v = ∂T/∂q − (∂(M q̇)/∂q) q̇
    let f = ev::forces(kin, q, v, &g);
    let z = vec![0.0; n];
    let grad = |e: &dyn Fn(&[f64]) -> f64| -> Vec<f64> {
        (0..n)
            .map(|j| {
                let mut u = vec![0.0; n];
                u[j] = 1.0;
                fd(|t| vec![e(&along(q, &u, t))], h)[0]
            })
            .collect()
    };
    let du = grad(&|x| ev::energy(kin, x, &z, &g).elastic);
    let fe: Vec<f64> = du.iter().map(|x| -x).collect();
    report(
        "elastic force vs −∂U/∂q",
        rel(f.elastic.as_slice(), &fe, 0.0),
        1e-7,
    );
    let dvg = grad(&|x| ev::energy(kin, x, &z, &g).gravity);
    let fg: Vec<f64> = dvg.iter().map(|x| -x).collect();
    report(
        "gravity vs −∂V/∂q",
        rel(f.gravity.as_slice(), &fg, 0.0),
        1e-8,
    );
    let dt = grad(&|x| ev::energy(kin, x, v, &g).kinetic);
    let mdot = fd(
        |t| {
            let x = along(q, v, t);
            (ev::mass(kin, &x) * DVector::from_column_slice(v))
                .as_slice()
                .to_vec()
        },
        h,
    );
    let fv: Vec<f64> = dt.iter().zip(&mdot).map(|(a, b)| a - b).collect();
    let fv_floor = f.gravity.norm();
    report(
        "f_v vs ∂T/∂q − Ṁ q̇ (Lagrange)",
        rel(f.inertial.as_slice(), &fv, fv_floor),
        1e-7,
    );
    // tangents against differences of the forces
    let s = ev::stiffness_along(kin, q, v, &g, &d);
    let k_fd = fd(
        |t| {
            let x = on_sphere(along(q, &d, t), false);
            (-ev::forces(kin, &x, v, &g).total()).as_slice().to_vec()
        },
        h,
    );
    report(
        "stiffness K d vs −difference of f along q",
        rel(s.total().as_slice(), &k_fd, 0.0),
        1e-6,
    );
    let (gy, dm) = ev::damping_along(kin, q, v, &d);
    let c_fd = fd(
        |t| {
            (-ev::forces(kin, q, &along(v, &d, t), &g).total())
                .as_slice()
                .to_vec()
        },
        1e-3,
    );
    report(
        "damping C d vs −difference of f along q̇",
        rel((&gy + &dm).as_slice(), &c_fd, 0.0),
        1e-8,
    );
    // markers
    for (name, spec) in marker_specs() {
        let id = kin.add_marker(&spec).expect("marker");
        let (mk, mj) = ev::marker(kin, id, q, v);
        let p_fd = fd(|t| kin.marker::<f64>(id, &along(q, &d, t)).0.to_vec(), h);
        let rot = |x: &[f64]| {
            let r = kin.marker::<f64>(id, x).1;
            Matrix3::from_fn(|i, j| r[i][j])
        };
        let r_fd = fd(|t| rot(&along(q, &d, t)).as_slice().to_vec(), h);
        let w = Matrix3::from_column_slice(&r_fd) * rot(q).transpose();
        let th_fd = [
            0.5 * (w[(2, 1)] - w[(1, 2)]),
            0.5 * (w[(0, 2)] - w[(2, 0)]),
            0.5 * (w[(1, 0)] - w[(0, 1)]),
        ];
        let gp_fd = fd2(|t| kin.marker::<f64>(id, &along(q, v, t)).0.to_vec(), h);
        let om_fd = fd(
            |t| {
                ev::marker(kin, id, &along(q, v, t), v)
                    .0
                    .angular_velocity
                    .as_slice()
                    .to_vec()
            },
            h,
        );
        let acc = mk.velocity.norm().powi(2) + mk.angular_velocity.norm().powi(2);
        let e = [
            rel((&mj.position * &dv).as_slice(), &p_fd, 0.0),
            rel((&mj.rotation * &dv).as_slice(), &th_fd, 1.0),
            rel(mk.acceleration_convective.as_slice(), &gp_fd, acc),
            rel(mk.angular_acceleration_convective.as_slice(), &om_fd, acc),
        ];
        report(
            &format!("marker {name}: ∂p/∂q, ∂θ/∂q, γ_p, γ_θ vs differences (max)"),
            e.iter().copied().fold(0.0, f64::max),
            1e-6,
        );
    }
    finish();
}

#[test]
fn reference_path_matches_finite_differences_and_brute_force() {
    let f = free();
    let psi = f.mesh.modes.clone().expect("modes");
    let m = psi.ncols();
    let mut kin = FloatingFrame::new(
        f.mesh.clone(),
        ElasticBasis::Modes(psi),
        elastic_damping(ALPHA),
    );
    let (q, v) = floating_state(7 + m, 0.02, 0.5, 31);
    check_reference("ffrf (free-free, 8 modes)", &mut kin, &q, &v, 1e-3);
    let psi = f.mesh.modes.clone().expect("modes");
    let mut kin = NaturalFrame::new(f.mesh.clone(), psi, elastic_damping(ALPHA));
    let (q, v) = natural_state(m, 0.02, 0.5, 34);
    check_reference("fncf (free-free, 8 modes)", &mut kin, &q, &v, 1e-3);
    let mut kin = CoRotated::acf(f.mesh.clone(), elastic_damping(ALPHA));
    let n = 3 * f.mesh.n_nodes();
    let q = rotated_nodes(&f.mesh, 125f64.to_radians(), 1e-4, 32);
    let v = Lcg(33).vec(n, 0.3);
    check_reference("acf (125°, strain ≈ 1e-3)", &mut kin, &q, &v, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// A formulation from its kinematics alone: the reference path as a runtime body.

/// A flexible pendulum (the Craig–Bampton block hinged about z at its RBE2 interface 'left',
/// started 40° from hanging, gravity) built with `body`; returns its coordinates over 200 steps
/// of 1 ms.
fn swing(body: Box<dyn Formulation>, pivot: Vector3<f64>) -> Vec<Vec<f64>> {
    use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, Settings};
    use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
    use flexbody_runtime::system::{JointEntry, MarkerRef, System};
    let mut sys = System::new();
    sys.set_gravity(Vector3::new(0.0, -9.81, 0.0));
    let rotation = axis_angle(Vector3::z(), (-90f64 + 40.0).to_radians());
    let b = sys.add_body(body).expect("body");
    let hinge = sys
        .add_marker(b, &MarkerSpec::Interface("left".into()))
        .expect("hinge marker");
    let (f0, f1) = joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &rotation).unwrap();
    sys.add_joint(JointEntry {
        name: "hinge".into(),
        constraint: Box::new(GenericJoint::revolute(f0, f1, 1.0).unwrap()),
        markers: [MarkerRef::ground(pivot, Matrix3::identity()), hinge],
    })
    .expect("joint");
    let settings = Settings {
        step: 1e-3,
        end_time: 0.2,
        rho_inf: 0.8,
        tolerance: 1e-12,
        ..Settings::default()
    };
    let (q, v) = sys.initial_state();
    let mut state = initial_accelerations(&sys, 0.0, q, v).expect("start");
    let mut ga = GeneralizedAlpha::new(settings, &sys, &state);
    let mut out = vec![state.q.as_slice().to_vec()];
    for _ in 0..200 {
        ga.step(&sys, &mut state).expect("step");
        out.push(state.q.as_slice().to_vec());
    }
    out
}

#[test]
fn reference_body_runs_a_formulation_from_its_kinematics_alone() {
    use flexbody_runtime::framework::ReferenceBody;
    let f = cb();
    let initial = InitialState {
        rotation: axis_angle(Vector3::z(), (-90f64 + 40.0).to_radians()),
        ..InitialState::default()
    };
    let req = FfrfRequest {
        modes: None,
        damping: rayleigh(),
        initial,
    };
    let prod = load_ffrf_body(&f.path, "arm", &req).expect("ffrf");
    let (q0, v0) = prod.initial_state();
    let psi = f.mesh.modes.clone().expect("modes");
    let mut kin = FloatingFrame::new(
        f.mesh.clone(),
        ElasticBasis::Modes(psi),
        elastic_damping(ALPHA),
    );
    let id = kin
        .add_marker(&MarkerSpec::Interface("left".into()))
        .unwrap();
    let p = kin.marker::<f64>(id, q0.as_slice()).0;
    let pivot = Vector3::new(p[0], p[1], p[2]);
    let reference =
        ReferenceBody::new("arm", kin, q0.as_slice().to_vec(), v0.as_slice().to_vec()).unwrap();
    let a = swing(Box::new(prod), pivot);
    let b = swing(Box::new(reference), pivot);
    let last = a.len() - 1;
    let travel = a[last][..7]
        .iter()
        .zip(&a[0][..7])
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let err = a
        .iter()
        .zip(&b)
        .map(|(x, y)| {
            x.iter()
                .zip(y)
                .map(|(p, r)| (p - r).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    let modal = a[last][7..].iter().map(|x| x * x).sum::<f64>().sqrt();
    println!("ReferenceBody vs FfrfBody over 200 steps: max |Δq| {err:.3e} (frame travel {travel:.3e}, |ζ| {modal:.3e})");
    report(
        "ReferenceBody = production ffrf over the swing (|Δq| / frame travel)",
        err / travel,
        1e-9,
    );
    // the wrong lengths are refused with a message
    let kin = FloatingFrame::new(f.mesh.clone(), ElasticBasis::Rigid, None);
    let e = ReferenceBody::new("arm", kin, vec![0.0; 3], vec![0.0; 7])
        .err()
        .expect("refused");
    let text = e.to_string();
    println!("  {text}");
    assert!(
        text.contains("3 entries") && text.contains("7 coordinates"),
        "{text}"
    );
    finish();
}

/// Newton's residual maps the joints' marker forces to a body in one call for all its markers
/// (`add_markers_generalized_force`) and takes the Euler-parameter row's terms without its
/// Jacobian (`BodyConstraints::constraint_terms`): the first equals Σ J_pᵀF + J_θᵀT over the
/// markers from their Jacobians (a marker listed twice counted twice), the second g, Jᵀλ and
/// J q̇ from `constraints`, on a Craig–Bampton ffrf body (frame, node and interface markers)
/// and on a rigid body.
#[test]
fn marker_loads_and_internal_rows_of_newtons_residual_conform() {
    let f = cb();
    let req = FfrfRequest {
        modes: None,
        damping: rayleigh(),
        initial: InitialState::default(),
    };
    let ffrf = load_ffrf_body_with(&f.path, "f", &req, InvariantSet::Consistent).expect("ffrf");
    let rigid = load_rigid_body(&free().path, "r", &InitialState::default()).expect("rigid");
    for (what, mut body, e) in [("ffrf (CB)", ffrf, 0.02), ("rigid", rigid, 0.0)] {
        let ids: Vec<usize> = marker_specs()
            .iter()
            .filter(|(name, _)| e > 0.0 || name.starts_with("frame"))
            .map(|(_, s)| body.add_marker(s).expect("marker"))
            .collect();
        let n = body.n_coordinates();
        let (q, v) = floating_state(n, e, 0.5, 11);
        let loads: Vec<MarkerLoad> = ids
            .iter()
            .chain(ids.first())
            .enumerate()
            .map(|(k, &marker)| {
                let s = k as f64 + 1.0;
                MarkerLoad {
                    marker,
                    force: Vector3::new(120.0 * s, -40.0, 75.0 / s),
                    torque: Vector3::new(-8.0, 15.0 * s, 3.0),
                }
            })
            .collect();
        let mut at_once = vec![0.0; n];
        body.add_markers_generalized_force(&loads, &q, &mut at_once);
        let mut by_jacobian = DVector::zeros(n);
        for l in &loads {
            let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
            let mut jac = MarkerJacobian::zeros(n);
            body.marker(l.marker, &q, &v, &mut kin, &mut jac);
            by_jacobian += jac.position.transpose() * l.force + jac.rotation.transpose() * l.torque;
        }
        report(
            &format!(
                "{what}: {} marker loads at once vs Σ J_pᵀF + J_θᵀT",
                loads.len()
            ),
            rel(&at_once, by_jacobian.as_slice(), 0.0),
            TOL,
        );
        // the internal row: g, Jᵀλ, J q̇ without the Jacobian against `constraints`
        let nc = body.n_constraints();
        let mut c = BodyConstraintEval {
            residual: DVector::zeros(nc),
            jacobian: DMatrix::zeros(nc, n),
            convective: DVector::zeros(nc),
        };
        body.constraints(&q, &v, &mut c);
        let lambda = vec![0.37; nc];
        let (mut g, mut jv, mut force) = (vec![0.0; nc], vec![0.0; nc], vec![0.0; n]);
        let mut scratch = c.clone();
        body.constraint_terms(&q, &v, &lambda, &mut scratch, &mut g, &mut force, &mut jv);
        let lam = DVector::from_vec(lambda);
        let expected = [
            c.residual.as_slice().to_vec(),
            (c.jacobian.transpose() * &lam).as_slice().to_vec(),
            (&c.jacobian * DVector::from_column_slice(&v))
                .as_slice()
                .to_vec(),
        ]
        .concat();
        report(
            &format!("{what}: internal rows g, Jᵀλ, J q̇ without the Jacobian"),
            rel(&[g, force, jv].concat(), &expected, 1.0),
            TOL,
        );
    }
    finish();
}
