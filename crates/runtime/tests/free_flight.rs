//! Free flight without joints and gravity: the total linear and angular momentum
//! (`System::momentum`) of a reduced FFRF body must stay constant, and so must its energy with
//! generalized-α at ρ∞ = 1; a rigid body spinning about a principal axis must follow the
//! analytic motion (constant spin, centre of mass moving uniformly).
//!
//! The flexible body is the coarse steel block (`data/meshes/block_coarse_tet10_gmsh_41_ascii.msh`,
//! 1 m × 0.1 m × 0.1 m, 78.5 kg) reduced here with 6 free-free modes. It starts with a velocity,
//! a large angular velocity about a non-principal axis (so it tumbles and the centrifugal load
//! excites the modes) and nonzero modal coordinates. Run with `-- --nocapture` to see the
//! measured figures.

use std::path::{Path, PathBuf};

use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};
use flexbody_runtime::formulation::{rigid_body, InitialState, ModalDamping};
use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, Rk4, Settings, State};
use flexbody_runtime::load::{load_ffrf_body, FfrfRequest};
use flexbody_runtime::rotation::{axis_angle, ep_g_local, ep_rotation};
use flexbody_runtime::system::System;
use nalgebra::{Matrix3, Vector3, Vector4};

/// Number of free-free modes of the flexible block.
const MODES: usize = 6;
/// Simulated time of the flexible runs \[s\].
const END: f64 = 0.2;
/// Newton tolerance of the rigid-body runs: tight, so that the drifts measured are the
/// integrator's, not Newton's.
const NEWTON_TOL: f64 = 1e-13;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Reduces the coarse block to a free-free FFRF body file in `dir`.
fn block_file(dir: &Path) -> PathBuf {
    let path = dir.join("block.h5");
    let req = ReduceRequest::new(
        root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &path,
        MODES,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    reduce(&req, &Silent).expect("reduce the coarse block");
    path
}

/// Initial state of the tumbling flexible block: off the origin, moving, spinning at 40 rad/s
/// about an axis that is no principal axis, with every mode deflected.
fn tumbling() -> InitialState {
    InitialState {
        position: Vector3::new(0.3, -0.2, 0.5),
        rotation: axis_angle(&Vector3::new(1.0, 2.0, -0.5), 0.7),
        velocity: Vector3::new(1.5, -0.7, 2.0),
        angular_velocity: Vector3::new(25.0, -20.0, 23.0),
        modal: vec![2e-4, -1.5e-4, 1e-4, -5e-5, 8e-5, 1.2e-4],
    }
}

fn flexible_system(file: &Path) -> System {
    let req = FfrfRequest {
        modes: Some(MODES),
        damping: ModalDamping::None,
        initial: tumbling(),
    };
    let body = load_ffrf_body(file, "block", &req).expect("load the block");
    let mut sys = System::new();
    sys.add_body(Box::new(body)).unwrap();
    sys
}

/// Integrator under test.
#[derive(Clone, Copy, Debug)]
enum Method {
    /// Generalized-α with this ρ∞.
    Alpha(f64),
    /// Explicit RK4.
    Rk4,
}

/// Largest deviations over a run, relative to the initial magnitudes.
#[derive(Debug)]
struct Drift {
    /// max |p(t) − p(0)| / |p(0)|.
    linear: f64,
    /// max |h(t) − h(0)| / |h(0)| (about the global origin).
    angular: f64,
    /// max |E(t) − E(0)| / E(0) (kinetic + elastic).
    energy: f64,
    /// Final state.
    last: State,
}

/// Integrates `sys` from its initial state to `end` with step `h`, measuring the drifts.
fn fly(sys: &System, method: Method, h: f64, end: f64, tolerance: f64) -> Drift {
    let settings = Settings {
        step: h,
        end_time: end,
        rho_inf: if let Method::Alpha(r) = method {
            r
        } else {
            0.0
        },
        tolerance,
        ..Settings::default()
    };
    let (q, v) = sys.initial_state();
    let mut state = initial_accelerations(sys, 0.0, q, v).unwrap();
    let (p0, h0) = sys.momentum(state.q.as_slice(), state.v.as_slice());
    let e0 = sys
        .energy(0.0, state.q.as_slice(), state.v.as_slice())
        .total();
    let mut d = Drift {
        linear: 0.0,
        angular: 0.0,
        energy: 0.0,
        last: state.clone(),
    };
    let mut alpha = GeneralizedAlpha::new(settings.clone(), sys, &state);
    let mut rk4 = Rk4::new(settings.clone(), sys).unwrap();
    let steps = (end / h).round() as usize;
    for k in 1..=steps {
        match method {
            Method::Alpha(_) => alpha.step(sys, &mut state).unwrap(),
            Method::Rk4 => rk4.step(sys, &mut state).unwrap(),
        }
        state.time = k as f64 * h;
        let (p, hh) = sys.momentum(state.q.as_slice(), state.v.as_slice());
        let e = sys
            .energy(state.time, state.q.as_slice(), state.v.as_slice())
            .total();
        d.linear = d.linear.max((p - p0).norm() / p0.norm());
        d.angular = d.angular.max((hh - h0).norm() / h0.norm());
        d.energy = d.energy.max((e - e0).abs() / e0);
    }
    d.last = state;
    d
}

/// Largest |ζ| reached by the modal coordinates (to show that the modes do move).
fn modal_amplitude(s: &State) -> f64 {
    s.q.rows(7, MODES).amax()
}

/// Prints a measured figure and fails if it exceeds its bound (NaN fails too).
fn check(what: &str, value: f64, bound: f64) {
    println!("{what}: {value:.3e} (bound {bound:.1e})");
    assert!(value <= bound, "{what}: {value:.3e} exceeds {bound:.1e}");
}

/// Fails unless `ratio` (drift at h over drift at h/2) shows convergence of order `order`.
fn check_order(what: &str, ratio: f64, order: i32) {
    let expected = 2f64.powi(order);
    println!("{what}: drift ratio h / (h/2) = {ratio:.3} (order {order}: {expected})");
    assert!(
        (ratio / expected - 1.0).abs() < 0.1,
        "{what}: ratio {ratio:.3}, expected {expected} for order {order}"
    );
}

/// Generalized-α does not conserve momentum exactly (its velocity update is linear in q̈ while
/// the momentum of a body whose frame origin is not its centre of mass is not linear in q̇ over a
/// step): the drift is its O(h²) truncation error. The test shows that (ratio 4 between h and
/// h/2: a wrong inertia or quadratic-velocity term would leave an h-independent drift) and that
/// at h = 1e-5 s it is 2e-8 (linear) and 4e-8 (angular) over 0.2 s of tumbling. The relative 1e-9
/// of the brief would need h ≈ 2.5e-6 s; there Newton's stopping test on position increments
/// alone (generalized_alpha.rs: β'h²|Δq̈| ≤ tol · scale) lets velocity errors ∝ 1/h through, and
/// the drift measured at h = 2e-6 s, tol = 1e-15 is 1.6e-9 / 6.2e-9 instead of 7e-10 / 1.8e-9.
#[test]
fn flexible_block_momentum_drift_of_generalized_alpha_is_second_order() {
    let dir = tempfile::tempdir().unwrap();
    let sys = flexible_system(&block_file(dir.path()));
    for rho in [0.8, 1.0] {
        let coarse = fly(&sys, Method::Alpha(rho), 1e-4, END, 1e-13);
        let fine = fly(&sys, Method::Alpha(rho), 5e-5, END, 1e-13);
        println!(
            "ρ∞ = {rho}, {END} s, h = 1e-4 s: linear {:.3e}, angular {:.3e}, energy {:.3e}; h = 5e-5 s: linear {:.3e}, angular {:.3e}, energy {:.3e}",
            coarse.linear, coarse.angular, coarse.energy, fine.linear, fine.angular, fine.energy
        );
        // the modes do move: they start at ≤ 2e-4 and are driven by the centrifugal load
        assert!(modal_amplitude(&fine.last) > 5e-5);
        check(
            &format!("ρ∞ = {rho}, h = 1e-4 s: linear momentum drift"),
            coarse.linear,
            2e-6,
        );
        check(
            &format!("ρ∞ = {rho}, h = 1e-4 s: angular momentum drift"),
            coarse.angular,
            5e-6,
        );
        check_order(
            &format!("ρ∞ = {rho} linear momentum"),
            coarse.linear / fine.linear,
            2,
        );
        check_order(
            &format!("ρ∞ = {rho} angular momentum"),
            coarse.angular / fine.angular,
            2,
        );
        if rho == 1.0 {
            // no numerical dissipation at ρ∞ = 1: the energy error is truncation error too
            check("ρ∞ = 1, h = 1e-4 s: energy drift", coarse.energy, 3e-6);
            check_order("ρ∞ = 1 energy", coarse.energy / fine.energy, 2);
        } else {
            // ρ∞ = 0.8 damps the highest mode (2456 Hz; ωh = 1.5 at h = 1e-4 s): energy only falls
            let e = |s: &State| sys.energy(s.time, s.q.as_slice(), s.v.as_slice()).total();
            let (q, v) = sys.initial_state();
            let e0 = sys.energy(0.0, q.as_slice(), v.as_slice()).total();
            assert!(e(&coarse.last) < e0, "ρ∞ = 0.8 must not add energy");
        }
    }
    let tight = fly(&sys, Method::Alpha(0.8), 1e-5, END, 1e-15);
    check(
        "ρ∞ = 0.8, h = 1e-5 s: linear momentum drift",
        tight.linear,
        2.5e-8,
    );
    check(
        "ρ∞ = 0.8, h = 1e-5 s: angular momentum drift",
        tight.angular,
        6e-8,
    );
}

/// RK4 below its stability limit (2.8/ω_max = 1.8e-4 s for the 2456 Hz top mode) at h = 5e-5 s
/// conserves both momenta to 1e-9 relative over 0.2 s (measured 3.6e-13 and 2.7e-10). Its
/// energy error is the dissipation of the top mode (RK4 damps by ≈ (ωh)⁶/144 per step, ωh = 0.77).
#[test]
fn flexible_block_conserves_momentum_with_rk4() {
    let dir = tempfile::tempdir().unwrap();
    let sys = flexible_system(&block_file(dir.path()));
    let d = fly(&sys, Method::Rk4, 5e-5, END, NEWTON_TOL);
    check("rk4 h = 5e-5 s: linear momentum drift", d.linear, 1e-9);
    check("rk4 h = 5e-5 s: angular momentum drift", d.angular, 1e-9);
    check("rk4 h = 5e-5 s: energy drift", d.energy, 2e-4);
}

/// Rigid body with the given centre of mass (body frame) and diagonal principal inertia.
fn rigid_system(com: Vector3<f64>, initial: &InitialState) -> System {
    let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.05, 0.06));
    let body = rigid_body("brick", 3.0, com, inertia, initial).unwrap();
    let mut sys = System::new();
    sys.add_body(Box::new(body)).unwrap();
    sys
}

/// A rigid body tumbling about no principal axis: RK4 at h = 2e-4 s keeps both momenta to 1e-12
/// over 1 s, with the centre of mass at the frame origin and off it. Generalized-α keeps the
/// linear momentum exactly when the frame origin is the centre of mass (then p = m ṙ₀ and
/// r̈₀ = 0), and its angular-momentum drift is second order.
#[test]
fn rigid_tumbling_body_conserves_momentum() {
    let initial = InitialState {
        position: Vector3::new(0.1, 0.2, -0.3),
        rotation: axis_angle(&Vector3::new(0.3, -1.0, 0.4), 1.1),
        velocity: Vector3::new(-1.0, 0.5, 0.25),
        angular_velocity: Vector3::new(8.0, -5.0, 6.0),
        modal: Vec::new(),
    };
    for com in [Vector3::zeros(), Vector3::new(0.05, -0.02, 0.03)] {
        let sys = rigid_system(com, &initial);
        let d = fly(&sys, Method::Rk4, 2e-4, 1.0, NEWTON_TOL);
        let at = format!("rigid, com {:?}, rk4 h = 2e-4 s", com.as_slice());
        check(&format!("{at}: linear momentum drift"), d.linear, 1e-12);
        check(&format!("{at}: angular momentum drift"), d.angular, 1e-12);
        check(&format!("{at}: energy drift"), d.energy, 1e-12);
    }
    let sys = rigid_system(Vector3::zeros(), &initial);
    let coarse = fly(&sys, Method::Alpha(0.8), 1e-3, 1.0, NEWTON_TOL);
    let fine = fly(&sys, Method::Alpha(0.8), 5e-4, 1.0, NEWTON_TOL);
    check(
        "rigid, com at origin, generalized-α: linear momentum drift",
        coarse.linear,
        1e-12,
    );
    check(
        "rigid, com at origin, generalized-α h = 1e-3 s: angular momentum drift",
        coarse.angular,
        2e-6,
    );
    check_order(
        "rigid generalized-α angular momentum",
        coarse.angular / fine.angular,
        2,
    );
}

/// A rigid body spinning about a principal axis (the centre of mass off the frame origin):
/// the analytic motion is A(t) = exp(ω t) A₀ with constant ω and c(t) = c₀ + v_c t. RK4 and
/// generalized-α converge to it at their orders 4 and 2.
#[test]
fn rigid_spin_about_principal_axis_matches_analytic_motion() {
    let a0 = axis_angle(&Vector3::new(0.3, -1.0, 0.4), 1.1);
    let com = Vector3::new(0.05, -0.02, 0.03);
    let spin = 6.0;
    // body y is a principal axis of the inertia (diagonal in body axes)
    let omega = a0 * Vector3::new(0.0, spin, 0.0);
    let v_com = Vector3::new(-1.0, 0.5, 0.25);
    let r0 = Vector3::new(0.1, 0.2, -0.3);
    let initial = InitialState {
        position: r0,
        rotation: a0,
        // frame-origin velocity whose centre of mass moves with v_com
        velocity: v_com - omega.cross(&(a0 * com)),
        angular_velocity: omega,
        modal: Vec::new(),
    };
    let sys = rigid_system(com, &initial);
    let end = 1.0;
    let a_exact = axis_angle(&omega, spin * end) * a0;
    let c_exact = r0 + a0 * com + v_com * end;
    let errors = |m: Method, h: f64| {
        let s = fly(&sys, m, h, end, NEWTON_TOL).last;
        let a = ep_rotation(&Vector4::new(s.q[3], s.q[4], s.q[5], s.q[6]));
        let c = Vector3::new(s.q[0], s.q[1], s.q[2]) + a * com;
        let theta_dot = Vector4::new(s.v[3], s.v[4], s.v[5], s.v[6]);
        let w = a * (ep_g_local(&Vector4::new(s.q[3], s.q[4], s.q[5], s.q[6])) * theta_dot);
        (
            (a - a_exact).norm(),
            (c - c_exact).norm(),
            (w - omega).norm() / spin,
        )
    };
    for (m, order, bound) in [(Method::Rk4, 4, 1e-10), (Method::Alpha(0.8), 2, 1e-5)] {
        let (rot, c, w) = errors(m, 1e-3);
        let (rot_fine, _, _) = errors(m, 5e-4);
        check(
            &format!("spin {m:?} h = 1e-3 s: rotation error ‖A − A_exact‖"),
            rot,
            bound,
        );
        check(
            &format!("spin {m:?} h = 1e-3 s: centre-of-mass error [m]"),
            c,
            bound,
        );
        check(
            &format!("spin {m:?} h = 1e-3 s: angular velocity error |ω − ω₀|/|ω₀|"),
            w,
            bound,
        );
        check_order(&format!("spin {m:?} rotation"), rot / rot_fine, order);
    }
}
