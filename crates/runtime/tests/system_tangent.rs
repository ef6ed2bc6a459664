//! Newton's tangent pieces of the whole system against finite differences: `System::tangent`
//! (stiffness K = −∂f/∂q along directions tangent to the Euler-parameter sphere, damping
//! C = −∂f/∂q̇) against central differences of `System::forces`, and the Jacobian and
//! convective term of `System::constraints` against first and second differences of the
//! residual along a curve that stays on |θ| = 1.
//!
//! The system: the coarse steel block reduced to a free-free FFRF body with 6 modes and the
//! interfaces "left" (RBE2) and "right" (RBE3), and a rigid link beyond its right end. Loads: a
//! spring-damper between the interface "right" and a frame marker of the link, a rotational
//! spring-damper between mesh node 300 and another (rotated) frame marker of the link, and
//! follower (marker-frame) force-and-torque loads at the interface "left" and on the link. A
//! revolute joint joins "right" to the link for the constraint checks. All bodies move,
//! rotate and (the block) deform at the state of the check, so every term is exercised.
//!
//! What is compared for the stiffness. The FFRF body's own stiffness omits the q-derivatives of
//! its inertial (quadratic-velocity) and gravity terms by design
//! (`Formulation::tangent`), so the full −∂f/∂q can only be compared where those
//! terms vanish: (a) at q̇ = 0 without gravity, the whole system (elastic + every load, the
//! geometric terms of the marker Jacobians included); (b) at the moving, deformed state with
//! gravity, the load part alone: f_loads = f − Σ f_body and K_loads = K − Σ K_body, each body's
//! part evaluated through its own `Formulation::forces` / `Formulation::tangent`. The damping
//! C is exact for every part and is compared for the whole system at the moving state.
//! Run with `-- --nocapture` to see the measured errors.

use crate::fd_harness;

use std::path::Path;

use fd_harness::{
    block_file, damping_pairs, fd1, fd_noise, on_sphere, state, stiffness_pairs,
    tangent_directions, worst, Comparison, EPS, MODES,
};
use flexbody_runtime::force::{
    LoadFrame, LoadValue, PointLoad, RotationalSpringDamper, SpringDamper,
};
use flexbody_runtime::formulation::{rigid_body, InitialState, ModalDamping};
use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
use flexbody_runtime::load::{load_ffrf_body, FfrfRequest};
use flexbody_runtime::marker::MarkerSpec;
use flexbody_runtime::rotation::axis_angle;
use flexbody_runtime::system::{JointEntry, LoadEntry, System};
use nalgebra::{DVector, Matrix3, Vector3};

/// The system under test and the revolute joint's index.
fn system(file: &Path, gravity: Vector3<f64>, dampers: f64) -> System {
    let req = FfrfRequest {
        modes: Some(MODES),
        damping: ModalDamping::Rayleigh {
            alpha: 0.5,
            beta: 1e-5,
        },
        initial: InitialState {
            position: Vector3::new(0.1, -0.05, 0.2),
            rotation: axis_angle(&Vector3::new(0.2, 0.4, 1.0), 0.3),
            ..InitialState::default()
        },
    };
    let block = load_ffrf_body(file, "block", &req).expect("load the block");
    let link = rigid_body(
        "link",
        2.5,
        Vector3::new(0.15, 0.01, -0.02),
        Matrix3::new(0.01, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.035),
        &InitialState {
            position: Vector3::new(1.05, 0.35, 0.25),
            rotation: axis_angle(&Vector3::new(-0.3, 1.0, 0.2), 0.5),
            ..InitialState::default()
        },
    )
    .unwrap();
    let mut sys = System::new();
    sys.set_gravity(gravity);
    let b = sys.add_body(Box::new(block)).unwrap();
    let l = sys.add_body(Box::new(link)).unwrap();
    let right = sys
        .add_marker(b, &MarkerSpec::Interface("right".into()))
        .unwrap();
    let left = sys
        .add_marker(b, &MarkerSpec::Interface("left".into()))
        .unwrap();
    let node = sys.add_marker(b, &MarkerSpec::Node(300)).unwrap();
    let pin = sys
        .add_marker(
            l,
            &MarkerSpec::Frame {
                point: Vector3::new(-0.1, 0.02, 0.0),
                orientation: Matrix3::identity(),
            },
        )
        .unwrap();
    let tilted = sys
        .add_marker(
            l,
            &MarkerSpec::Frame {
                point: Vector3::new(0.2, -0.03, 0.05),
                orientation: axis_angle(&Vector3::new(1.0, -0.5, 0.3), 0.4),
            },
        )
        .unwrap();
    let load =
        |name: &str, load: Box<dyn flexbody_runtime::interaction::Load>, m: Vec<_>| LoadEntry {
            name: name.into(),
            load,
            markers: m,
        };
    sys.add_load(load(
        "spring",
        Box::new(SpringDamper::new(2e5, 300.0 * dampers, 0.2).unwrap()),
        vec![right.clone(), pin.clone()],
    ))
    .unwrap();
    sys.add_load(load(
        "torsion",
        Box::new(
            RotationalSpringDamper::new(
                Vector3::new(1e3, 2e3, 3e3),
                Vector3::new(5.0, 6.0, 7.0) * dampers,
            )
            .unwrap(),
        ),
        vec![node, tilted.clone()],
    ))
    .unwrap();
    let follower = |f: [f64; 3], t: [f64; 3]| {
        PointLoad::new(
            LoadValue::Constant(Vector3::from(f)),
            LoadValue::Constant(Vector3::from(t)),
            LoadFrame::Marker,
        )
        .unwrap()
    };
    sys.add_load(load(
        "push-left",
        Box::new(follower([100.0, -200.0, 300.0], [10.0, 20.0, -30.0])),
        vec![left],
    ))
    .unwrap();
    sys.add_load(load(
        "push-link",
        Box::new(follower([-40.0, 25.0, 60.0], [-3.0, 1.0, 2.0])),
        vec![tilted],
    ))
    .unwrap();
    let (q, v) = sys.initial_state();
    let k0 = sys.marker_kinematics(&right, q.as_slice(), v.as_slice());
    let k1 = sys.marker_kinematics(&pin, q.as_slice(), v.as_slice());
    let (f0, f1) =
        joint_frames_for_axis(&Vector3::new(0.0, 0.3, 1.0), &k0.rotation, &k1.rotation).unwrap();
    // the hinge's markers are 0.19 m apart on purpose: its rows and their derivatives are
    // checked away from the assembled state, so the placement check of add_joint is skipped
    sys.add_joint_unchecked(JointEntry {
        name: "hinge".into(),
        constraint: Box::new(GenericJoint::revolute(f0, f1, 0.5).unwrap()),
        markers: [right, pin],
    })
    .unwrap();
    sys
}

/// Fourth-order central second derivative at s = 0 of a vector function.
fn fd2(f: impl Fn(f64) -> DVector<f64>, h: f64) -> DVector<f64> {
    (-f(-2.0 * h) + f(-h) * 16.0 - f(0.0) * 30.0 + f(h) * 16.0 - f(2.0 * h)) / (12.0 * h * h)
}

#[test]
fn stiffness_at_rest_matches_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(&block_file(dir.path()), Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, false);
    let pairs = stiffness_pairs(&sys, &q, &v, false);
    worst(
        "stiffness, whole system at rest (elastic + loads)",
        &pairs,
        1e-6,
    );
}

/// (b): moving, deformed, with gravity: the load part of the stiffness (springs without
/// dampers, follower loads) and the whole damping matrix are exact.
#[test]
fn load_stiffness_and_damping_at_a_moving_state_match_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let file = block_file(dir.path());
    let g = Vector3::new(0.0, -9.81, 0.0);
    let sys = system(&file, g, 0.0);
    let (q, v) = state(&sys, true);
    let pairs = stiffness_pairs(&sys, &q, &v, true);
    worst(
        "stiffness, loads (no dampers) at the moving state",
        &pairs,
        1e-6,
    );

    let sys = system(&file, g, 1.0);
    let pairs = damping_pairs(&sys, &q, &v, false);
    worst("damping, whole system at the moving state", &pairs, 1e-6);
}

/// The dampers' forces depend on the marker velocities ṗ = J_p(q) q̇, ω = J_θ(q) q̇, which change
/// with q at fixed q̇: `System::tangent` adds Jₖᵀ (∂F/∂twist) ∂(Jₘ q̇)/∂q from the bodies'
/// `marker_velocity_tangent` (without it the load stiffness here was off by 7.0e-3 relative).
#[test]

fn damper_stiffness_at_a_moving_state_matches_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(&block_file(dir.path()), Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, true);
    let pairs = stiffness_pairs(&sys, &q, &v, true);
    worst(
        "stiffness, loads with dampers at the moving state",
        &pairs,
        1e-6,
    );
}

#[test]
fn constraint_jacobian_and_convective_term_match_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(&block_file(dir.path()), Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, true);
    let set = sys.constraints(0.0, q.as_slice(), v.as_slice());
    let rows = set.residual.len();
    assert_eq!(
        rows,
        2 + 5,
        "two Euler-parameter rows and five revolute rows"
    );
    let g = |qq: &DVector<f64>| sys.constraints(0.0, qq.as_slice(), v.as_slice()).residual;
    let pairs: Vec<_> = tangent_directions(&sys, &q)
        .into_iter()
        .map(|d| {
            let fd = fd1(|s| g(&on_sphere(&sys, &q, &d, s)), EPS);
            (&set.jacobian * &d, fd)
        })
        .collect();
    // the rows difference marker positions of the size of the coordinates
    let jacobian = Comparison {
        pairs,
        noise: fd_noise(q.amax()),
    };
    worst("constraint Jacobian J̃ (all rows)", &jacobian, 1e-6);
    // the revolute rows are not trivially zero along these directions
    let joint = sys.joint_row(0);
    assert!(jacobian
        .pairs
        .iter()
        .any(|(a, _)| a.rows(joint, 5).norm() > 1e-2));

    // g̃̈ = J̃ q̈ + convective along the curve c(t) = sphere(q + t q̇ + ½ t² a): c'(0) = q̇
    // (θ̇ ⊥ θ), c''(0) = a projected and corrected by the normalisation, taken numerically
    let n = sys.n_coordinates();
    let a = DVector::from_fn(n, |i, _| 0.7 * ((i as f64) * 2.3).sin());
    let curve = |t: f64| {
        let mut c = &q + &v * t + &a * (0.5 * t * t);
        sys.normalize_positions(c.as_mut_slice());
        c
    };
    let h = 1e-4;
    let c1 = fd1(curve, h);
    let c2 = fd2(curve, h);
    let velocity_error = (&c1 - &v).norm() / v.norm();
    println!("curve: |c'(0) − q̇| / |q̇| = {velocity_error:.2e}");
    assert!(velocity_error < 1e-8);
    let g2 = fd2(|t| g(&curve(t)), h);
    let expected = &set.jacobian * &c2 + &set.convective;
    let err = (&g2 - &expected).norm() / g2.norm().max(set.convective.norm());
    println!(
        "convective term: ‖g̃̈_fd − (J̃ q̈ + conv)‖ / ‖g̃̈‖ = {err:.3e} (‖conv‖ = {:.3e}, ‖g̃̈‖ = {:.3e})",
        set.convective.norm(),
        g2.norm()
    );
    assert!(err < 1e-5, "convective term error {err:.3e}");
    // the convective term matters: without it the second derivative is far off
    let without = (&g2 - &set.jacobian * &c2).norm() / g2.norm().max(set.convective.norm());
    assert!(
        without > 1e-2,
        "convective term too small to be tested ({without:.2e})"
    );
}

/// Newton's constraint terms without J̃ (`System::constraint_terms`: g̃, J̃ᵀλ̃ through the
/// bodies' marker forces, J̃q̇) equal those of the formed J̃, with and without the joint rows'
/// rates, on the flexible block (RBE3 interface marker) hinged to a rigid link.
#[test]
fn constraint_terms_equal_the_formed_jacobian() {
    let dir = tempfile::tempdir().unwrap();
    let sys = system(&block_file(dir.path()), Vector3::zeros(), 1.0);
    let (q, v) = state(&sys, true);
    let set = sys.constraints(0.0, q.as_slice(), v.as_slice());
    let (n, rows) = (sys.n_coordinates(), set.residual.len());
    let lambda = DVector::from_fn(rows, |i, _| 1.0 + 0.37 * (i as f64 * 1.7).cos());
    let expected_force = set.jacobian.transpose() * &lambda;
    let expected_rates = &set.jacobian * &v;
    let joint = sys.joint_row(0);
    for joint_rates in [false, true] {
        let mut work = sys.constraint_work();
        let (mut g, mut force, mut jv) = (vec![0.0; rows], vec![0.0; n], vec![0.0; rows]);
        sys.constraint_terms(
            0.0,
            q.as_slice(),
            v.as_slice(),
            lambda.as_slice(),
            &mut work,
            &mut g,
            &mut force,
            &mut jv,
            joint_rates,
        );
        let rel = |a: &[f64], b: &[f64]| {
            let d: f64 = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            d / b.iter().map(|y| y * y).sum::<f64>().sqrt()
        };
        let e_g = rel(&g, set.residual.as_slice());
        let e_f = rel(&force, expected_force.as_slice());
        let rates_rows = if joint_rates { rows } else { joint };
        let e_v = rel(&jv[..rates_rows], &expected_rates.as_slice()[..rates_rows]);
        println!("joint_rates {joint_rates}: g̃ {e_g:.2e}, J̃ᵀλ̃ {e_f:.2e}, J̃q̇ {e_v:.2e}");
        assert!(e_g < 1e-14 && e_f < 1e-13 && e_v < 1e-13);
        assert!(expected_force.norm() > 1.0 && expected_rates.rows(joint, 5).norm() > 1e-3);
        if !joint_rates {
            assert!(jv[joint..].iter().all(|x| *x == 0.0));
        }
    }
}
