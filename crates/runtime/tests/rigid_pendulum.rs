//! Rigid pendulum on a revolute joint: small-amplitude period against 2π√(I/(m g d)) and energy
//! conservation of generalized-α with ρ∞ = 1.

use flexbody_runtime::formulation::{rigid_body, InitialState};
use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, Settings};
use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
use flexbody_runtime::marker::MarkerSpec;
use flexbody_runtime::rotation::axis_angle;
use flexbody_runtime::system::{JointEntry, MarkerRef, System};
use nalgebra::{Matrix3, Vector3};

const MASS: f64 = 2.0;
const D: f64 = 0.5;
const G: f64 = 9.81;
/// Newton tolerance: tight, so that the energy error measured is the integrator's, not Newton's
/// (modified Newton stops on the increment; at 1e-12 its residual error adds ≈ 2e-6 here).
const TOL: f64 = 1e-14;

/// Pendulum hanging along −y, deflected by `angle` about z; returns (system, I about the hinge).
fn pendulum(angle: f64) -> (System, f64) {
    let inertia_com = Matrix3::from_diagonal(&Vector3::new(0.02, 0.1, 0.11));
    let rotation = axis_angle(&Vector3::z(), -std::f64::consts::FRAC_PI_2 + angle);
    let initial = InitialState {
        rotation,
        ..InitialState::default()
    };
    let body = rigid_body(
        "bob",
        MASS,
        Vector3::new(D, 0.0, 0.0),
        inertia_com,
        &initial,
    )
    .unwrap();
    let mut sys = System::new();
    sys.set_gravity(Vector3::new(0.0, -G, 0.0));
    let b = sys.add_body(Box::new(body)).unwrap();
    let m1 = sys
        .add_marker(
            b,
            &MarkerSpec::Frame {
                point: Vector3::zeros(),
                orientation: Matrix3::identity(),
            },
        )
        .unwrap();
    let (f0, f1) = joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &rotation).unwrap();
    sys.add_joint(JointEntry {
        name: "hinge".into(),
        constraint: Box::new(GenericJoint::revolute(f0, f1, D).unwrap()),
        markers: [MarkerRef::ground(Vector3::zeros(), Matrix3::identity()), m1],
    })
    .unwrap();
    (sys, 0.11 + MASS * D * D)
}

fn run(angle: f64, rho: f64, periods: f64, h: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
    let (sys, i_hinge) = pendulum(angle);
    let t_ref = 2.0 * std::f64::consts::PI * (i_hinge / (MASS * G * D)).sqrt();
    let settings = Settings {
        step: h,
        end_time: periods * t_ref,
        rho_inf: rho,
        tolerance: TOL,
        ..Settings::default()
    };
    let (q, v) = sys.initial_state();
    let mut state = initial_accelerations(&sys, 0.0, q, v).unwrap();
    let mut ga = GeneralizedAlpha::new(settings.clone(), &sys, &state);
    let (mut t, mut x, mut e) = (vec![0.0], vec![state.q[0]], vec![]);
    let energy = |s: &flexbody_runtime::integrator::State| {
        sys.energy(s.time, s.q.as_slice(), s.v.as_slice()).total()
    };
    e.push(energy(&state));
    // COM x coordinate = r0 + A χ; r0 stays 0: use the body x axis' global x component
    let com_x = |s: &flexbody_runtime::integrator::State| {
        let th = nalgebra::Vector4::new(s.q[3], s.q[4], s.q[5], s.q[6]);
        (flexbody_runtime::rotation::ep_rotation(&th) * Vector3::new(D, 0.0, 0.0)).x
    };
    x[0] = com_x(&state);
    while state.time < settings.end_time {
        ga.step(&sys, &mut state).unwrap();
        t.push(state.time);
        x.push(com_x(&state));
        e.push(energy(&state));
    }
    (t, x, e, t_ref)
}

#[test]
fn small_amplitude_period_matches_theory() {
    let theta0: f64 = 0.01;
    let (t, x, _, t_ref) = run(theta0, 0.8, 10.2, 1e-3);
    // upward zero crossings of the COM's x coordinate
    let mut crossings = Vec::new();
    for k in 1..x.len() {
        if x[k - 1] < 0.0 && x[k] >= 0.0 {
            crossings.push(t[k - 1] + (t[k] - t[k - 1]) * (-x[k - 1]) / (x[k] - x[k - 1]));
        }
    }
    assert!(crossings.len() >= 10, "{} crossings", crossings.len());
    let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    // finite-amplitude correction 1 + θ0²/16 (6e-6 here) is below the tolerance
    let rel = (period - t_ref).abs() / t_ref;
    println!("period {period:.9} s, theory {t_ref:.9} s, rel {rel:.2e}");
    assert!(rel < 1e-4, "period error {rel:.2e}");
}

#[test]
fn energy_is_conserved_with_rho_one() {
    let amp: f64 = 0.5;
    let (_, _, e, _) = run(amp, 1.0, 10.0, 5e-4);
    let e0 = e[0];
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    // relative to the energy exchanged (the kinetic energy at the bottom = m g d (1 − cos θ0))
    let scale = MASS * G * D * (1.0 - amp.cos());
    let drift = (lo - e0).abs().max((hi - e0).abs()) / scale;
    let end = (e[e.len() - 1] - e0).abs() / scale;
    println!("energy: max deviation {drift:.2e}, at the end {end:.2e} of m g d (1 − cos θ0)");
    assert!(drift < 1e-6, "energy drift {drift:.2e}");
}

/// A block spinning about its frame origin while a spherical joint holds a point 5 cm away: the
/// scene's velocities violate the joint, and the start projects them onto it (kinetic-energy
/// norm). Before that projection the first step jumped and lost 3.8 % of the energy.
#[test]
fn inconsistent_initial_velocity_is_projected_and_energy_is_kept() {
    let pivot = Vector3::new(0.0, 0.05, 0.05);
    let initial = InitialState {
        angular_velocity: Vector3::new(0.0, 1.5, 0.0),
        ..InitialState::default()
    };
    let body = rigid_body(
        "block",
        78.5,
        Vector3::new(0.5, 0.05, 0.05),
        Matrix3::from_diagonal(&Vector3::new(0.13, 6.6, 6.6)),
        &initial,
    )
    .unwrap();
    let mut sys = System::new();
    sys.set_gravity(Vector3::new(0.0, -G, 0.0));
    let b = sys.add_body(Box::new(body)).unwrap();
    let m1 = sys
        .add_marker(
            b,
            &MarkerSpec::Frame {
                point: pivot,
                orientation: Matrix3::identity(),
            },
        )
        .unwrap();
    sys.add_joint(JointEntry {
        name: "ball".into(),
        constraint: Box::new(
            GenericJoint::spherical(Matrix3::identity(), Matrix3::identity(), 1.0).unwrap(),
        ),
        markers: [MarkerRef::ground(pivot, Matrix3::identity()), m1],
    })
    .unwrap();
    let settings = Settings {
        step: 1e-3,
        end_time: 1.0,
        rho_inf: 1.0,
        tolerance: 1e-12,
        ..Settings::default()
    };
    let (q, v) = sys.initial_state();
    let mut state = initial_accelerations(&sys, 0.0, q, v.clone()).unwrap();
    // the projected velocity satisfies the joint: the pivot does not move
    let c = sys.constraints(0.0, state.q.as_slice(), state.v.as_slice());
    let jv = (&c.jacobian * &state.v).amax();
    assert!(jv < 1e-12, "J q̇ = {jv:.3e} after the projection");
    assert!(
        (&state.v - &v).amax() > 1e-3,
        "the given velocity was inconsistent"
    );
    let e0 = sys.energy(0.0, state.q.as_slice(), state.v.as_slice());
    let mut ga = GeneralizedAlpha::new(settings.clone(), &sys, &state);
    let (mut drift, mut scale) = (0.0f64, e0.kinetic);
    while state.time < settings.end_time - 1e-9 {
        ga.step(&sys, &mut state).unwrap();
        let e = sys.energy(state.time, state.q.as_slice(), state.v.as_slice());
        drift = drift.max((e.total() - e0.total()).abs());
        scale = scale.max(e.kinetic);
    }
    let rel = drift / scale;
    println!(
        "spinning block on a spherical joint, ρ∞ = 1: energy drift {rel:.2e}, {} rejected steps",
        ga.stats().rejected_steps
    );
    // (without the projection: thousands of halvings and 3.8e-2)
    assert!(
        ga.stats().rejected_steps <= 2,
        "{} rejected steps",
        ga.stats().rejected_steps
    );
    assert!(rel < 1e-5, "energy drift {rel:.3e}");
}
