//! Tests of the generic joint: finite-difference checks of every derivative for all 64 lock
//! patterns, the convective term along a rigid motion, invariance of the named kinds under their
//! free motions, and the equilibrium of reactions.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::test_support::{perturb_pose, relative_error, Lcg};
use super::*;
use crate::interaction::{Constraint, ConstraintEval};
use crate::marker::MarkerKinematics;
use crate::rotation::{axis_angle, exp_left_tangent, exp_rotation};

fn all_patterns() -> impl Iterator<Item = [bool; 6]> {
    (0u32..64).map(|bits| std::array::from_fn(|i| bits & (1 << i) != 0))
}

fn evaluate(j: &GenericJoint, m0: &MarkerKinematics, m1: &MarkerKinematics) -> ConstraintEval {
    let mut out = ConstraintEval::zeros(j.rows());
    j.evaluate(0.0, [m0, m1], &mut out);
    out
}

/// [∂g/∂p0 ∂g/∂θ0 ∂g/∂p1 ∂g/∂θ1] (rows × 12).
fn jacobian(e: &ConstraintEval) -> DMatrix<f64> {
    let rows = e.residual.len();
    DMatrix::from_fn(rows, 12, |r, c| {
        let (k, part, j) = (c / 6, (c % 6) / 3, c % 3);
        if part == 0 {
            e.d_position[k][(r, j)]
        } else {
            e.d_rotation[k][(r, j)]
        }
    })
}

fn random_joint(rng: &mut Lcg, lock: [bool; 6]) -> GenericJoint {
    let f0 = exp_rotation(&rng.vector(2.0));
    let f1 = exp_rotation(&rng.vector(2.0));
    GenericJoint::new(lock, f0, f1, 0.3).unwrap()
}

#[test]
fn derivatives_match_central_differences_for_every_lock_pattern() {
    let mut rng = Lcg::new(20240611);
    let h = 1e-6;
    for lock in all_patterns() {
        let joint = random_joint(&mut rng, lock);
        let m = [rng.marker(), rng.marker()];
        let analytic = jacobian(&evaluate(&joint, &m[0], &m[1]));
        let mut fd = DMatrix::zeros(joint.rows(), 12);
        for k in 0..2 {
            for dof in 0..6 {
                let mut plus = m.clone();
                let mut minus = m.clone();
                plus[k] = perturb_pose(&m[k], dof, h);
                minus[k] = perturb_pose(&m[k], dof, -h);
                let col = (evaluate(&joint, &plus[0], &plus[1]).residual
                    - evaluate(&joint, &minus[0], &minus[1]).residual)
                    / (2.0 * h);
                fd.set_column(6 * k + dof, &col);
            }
        }
        let err = relative_error(&analytic, &fd);
        assert!(err < 1e-6, "lock {lock:?}: relative error {err:.2e}");
        if joint.rows() > 0 {
            assert!(
                analytic.norm() > 1e-3,
                "lock {lock:?}: degenerate test state"
            );
        }
    }
}

/// Marker moving rigidly: p(t) = p + v t + a t²/2, R(t) = exp(ψ(t)~) R with
/// ψ = ω t + α t²/2, so that ṗ(0) = v, p̈(0) = a, ω(0) = ω, ω̇(0) = α.
struct RigidMotion {
    start: MarkerKinematics,
    acceleration: Vector3<f64>,
    angular_acceleration: Vector3<f64>,
}

impl RigidMotion {
    fn at(&self, t: f64) -> MarkerKinematics {
        let s = &self.start;
        let psi = s.angular_velocity * t + self.angular_acceleration * (0.5 * t * t);
        let psi_dot = s.angular_velocity + self.angular_acceleration * t;
        MarkerKinematics {
            position: s.position + s.velocity * t + self.acceleration * (0.5 * t * t),
            rotation: exp_rotation(&psi) * s.rotation,
            velocity: s.velocity + self.acceleration * t,
            angular_velocity: exp_left_tangent(&psi) * psi_dot,
            acceleration_convective: Vector3::zeros(),
            angular_acceleration_convective: Vector3::zeros(),
        }
    }
}

fn g_dot(e: &ConstraintEval, m: &[MarkerKinematics; 2]) -> DVector<f64> {
    (0..2).fold(DVector::zeros(e.residual.len()), |acc, k| {
        acc + &e.d_position[k] * m[k].velocity + &e.d_rotation[k] * m[k].angular_velocity
    })
}

#[test]
fn convective_term_matches_finite_difference_of_g_dot_along_a_rigid_motion() {
    let mut rng = Lcg::new(777);
    let h = 1e-5;
    for lock in all_patterns().filter(|l| l.iter().any(|&x| x)) {
        let joint = random_joint(&mut rng, lock);
        let motions: [RigidMotion; 2] = std::array::from_fn(|_| RigidMotion {
            start: rng.marker(),
            acceleration: rng.vector(2.0),
            angular_acceleration: rng.vector(4.0),
        });
        let state = |t: f64| [motions[0].at(t), motions[1].at(t)];
        let eval_at = |t: f64| {
            let m = state(t);
            (evaluate(&joint, &m[0], &m[1]), m)
        };
        let (e, m) = eval_at(0.0);
        let (ep, mp) = eval_at(h);
        let (em, mm) = eval_at(-h);
        // The motion is consistent: ġ from the Jacobians equals the difference of g.
        let g_dot_fd = (&ep.residual - &em.residual) / (2.0 * h);
        let g_dot_0 = g_dot(&e, &m);
        assert!((&g_dot_fd - &g_dot_0).norm() < 1e-6 * g_dot_0.norm().max(1.0));
        let g_ddot_fd = (g_dot(&ep, &mp) - g_dot(&em, &mm)) / (2.0 * h);
        let g_ddot = (0..2).fold(e.convective.clone(), |acc, k| {
            acc + &e.d_position[k] * motions[k].acceleration
                + &e.d_rotation[k] * motions[k].angular_acceleration
        });
        let err = (&g_ddot - &g_ddot_fd).norm() / g_ddot.norm();
        assert!(err < 1e-6, "lock {lock:?}: relative error {err:.2e}");
        assert!(
            e.convective.norm() > 1e-2 * g_ddot.norm(),
            "convective part too small to test"
        );
    }
}

/// Markers at one point with joint frames on `axis`; marker 1 then rotated by `r` about the
/// point and shifted by `shift`.
fn assembled(
    kind: JointKind,
    axis: &Vector3<f64>,
    r: &Matrix3<f64>,
    shift: &Vector3<f64>,
) -> DVector<f64> {
    let p = Vector3::new(0.4, -0.2, 1.3);
    let r0 = exp_rotation(&Vector3::new(0.5, 1.0, -0.7));
    let r1 = exp_rotation(&Vector3::new(-1.2, 0.3, 0.9));
    let (f0, f1) = joint_frames_for_axis(axis, &r0, &r1).unwrap();
    let joint = GenericJoint::of_kind(kind, f0, f1, 1.0).unwrap();
    let m0 = MarkerKinematics::at_rest(p, r0);
    let m1 = MarkerKinematics::at_rest(p + shift, r * r1);
    evaluate(&joint, &m0, &m1).residual
}

#[test]
fn named_kinds_allow_exactly_their_free_motions() {
    let axis = Vector3::new(0.3, -1.0, 0.6);
    let n = axis.normalize();
    let tilt_axis = n.cross(&Vector3::x()).normalize();
    let none = Vector3::zeros();
    let id = Matrix3::identity();
    for deg in [0.0f64, 90.0, 179.0, -135.0, 400.0] {
        let turn = axis_angle(&axis, deg.to_radians());
        let res = assembled(JointKind::Revolute, &axis, &turn, &none);
        assert!(res.norm() < 1e-14, "revolute at {deg}°: {res}");
        let res = assembled(JointKind::Cylindrical, &axis, &turn, &(n * 0.7));
        assert!(res.norm() < 1e-14, "cylindrical at {deg}°: {res}");
        let res = assembled(
            JointKind::Spherical,
            &axis,
            &(axis_angle(&tilt_axis, 1.0) * turn),
            &none,
        );
        assert!(res.norm() < 1e-14);
    }
    let tilt = axis_angle(&tilt_axis, 0.01);
    assert!(assembled(JointKind::Revolute, &axis, &tilt, &none).norm() > 9e-3);
    assert!(assembled(JointKind::Revolute, &axis, &id, &(tilt_axis * 1e-3)).norm() > 9e-4);
    assert!(assembled(JointKind::Prismatic, &axis, &id, &(n * 0.7)).norm() < 1e-14);
    let twist = axis_angle(&axis, 0.01);
    assert!(assembled(JointKind::Prismatic, &axis, &twist, &none).norm() > 9e-3);
    assert!(assembled(JointKind::Fixed, &axis, &twist, &none).norm() > 9e-3);
    assert!(assembled(JointKind::Fixed, &axis, &id, &none).norm() < 1e-14);
}

#[test]
fn universal_joint_allows_cardan_bends_and_locks_the_twist() {
    let axis = Vector3::new(0.0, 0.0, 1.0);
    // Same marker orientations as in `assembled`, to know the global cross axes.
    let r0 = exp_rotation(&Vector3::new(0.5, 1.0, -0.7));
    let r1 = exp_rotation(&Vector3::new(-1.2, 0.3, 0.9));
    let (f0, _) = joint_frames_for_axis(&axis, &r0, &r1).unwrap();
    let e = r0 * f0;
    let (ex, ey, ez) = (
        e.column(0).into_owned(),
        e.column(1).into_owned(),
        e.column(2).into_owned(),
    );
    let first = axis_angle(&ex, 0.7);
    let bend = axis_angle(&(first * ey), -0.5) * first;
    assert!(assembled(JointKind::Universal, &axis, &bend, &Vector3::zeros()).norm() < 1e-14);
    let twist = axis_angle(&ez, 0.02);
    assert!(assembled(JointKind::Universal, &axis, &twist, &Vector3::zeros()).norm() > 1.9e-2);
}

#[test]
fn reactions_are_in_equilibrium_and_follow_the_sign_convention() {
    let mut rng = Lcg::new(4242);
    for lock in all_patterns() {
        let joint = random_joint(&mut rng, lock);
        let m = [rng.marker(), rng.marker()];
        let e = evaluate(&joint, &m[0], &m[1]);
        let lambda = DVector::from_fn(joint.rows(), |_, _| rng.uniform() * 100.0);
        let (f0, t0) = reaction_on(0, &e, &lambda);
        let (f1, t1) = reaction(&e, &lambda);
        // g is invariant under a common rigid motion, so the reactions have zero resultant.
        assert!((f0 + f1).norm() < 1e-10 * (1.0 + f1.norm()));
        let moment = m[0].position.cross(&f0) + t0 + m[1].position.cross(&f1) + t1;
        assert!(
            moment.norm() < 1e-10 * (1.0 + f1.norm() + t1.norm()),
            "lock {lock:?}"
        );
        // Virtual power of the reaction at marker 1 is −λᵀ ġ_1.
        let g1 = &e.d_position[1] * m[1].velocity + &e.d_rotation[1] * m[1].angular_velocity;
        let power = f1.dot(&m[1].velocity) + t1.dot(&m[1].angular_velocity);
        assert!((power + lambda.dot(&g1)).abs() < 1e-10 * (1.0 + power.abs()));
    }
}

#[test]
fn rows_and_scales_follow_the_lock_pattern() {
    let i = Matrix3::identity();
    let j = GenericJoint::new([true, false, true, false, true, true], i, i, 0.25).unwrap();
    assert_eq!(j.rows(), 4);
    assert_eq!(j.translation_rows(), 2);
    assert_eq!(
        (0..4).map(|r| j.row_scale(r)).collect::<Vec<_>>(),
        vec![0.25, 0.25, 1.0, 1.0]
    );
    assert_eq!(GenericJoint::fixed(i, i, 1.0).unwrap().rows(), 6);
    assert_eq!(GenericJoint::revolute(i, i, 1.0).unwrap().rows(), 5);
    assert_eq!(GenericJoint::spherical(i, i, 1.0).unwrap().rows(), 3);
    assert_eq!(GenericJoint::prismatic(i, i, 1.0).unwrap().rows(), 5);
    assert_eq!(GenericJoint::cylindrical(i, i, 1.0).unwrap().rows(), 4);
    assert_eq!(GenericJoint::universal(i, i, 1.0).unwrap().rows(), 4);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            GenericJoint::fixed(i, i, bad),
            Err(JointError::InvalidLengthScale { .. })
        ));
    }
    let names = |j: &GenericJoint| (0..j.rows()).map(|r| j.row_name(r)).collect::<Vec<_>>();
    assert_eq!(names(&j), ["x", "z", "ry", "rz"]);
    let revolute = GenericJoint::revolute(i, i, 1.0).unwrap();
    assert_eq!(names(&revolute), ["x", "y", "z", "rx", "ry"]);
    let universal = GenericJoint::universal(i, i, 1.0).unwrap();
    assert_eq!(names(&universal), ["x", "y", "z", "rz"]);
    let fixed = GenericJoint::fixed(i, i, 1.0).unwrap();
    assert_eq!(names(&fixed), ["x", "y", "z", "rx", "ry", "rz"]);
    let err = GenericJoint::fixed(i * 1.1, i, 1.0).unwrap_err();
    assert!(err.to_string().contains("frame0"), "{err}");
}

/// Newton's position-only evaluation gives the residual and gradients of the full one, for
/// every lock pattern, into buffers holding stale values.
#[test]
fn position_only_evaluation_equals_the_full_one() {
    let mut rng = Lcg::new(4242);
    for lock in all_patterns() {
        let joint = random_joint(&mut rng, lock);
        let m = [rng.marker(), rng.marker()];
        let rows = joint.rows();
        let mut full = ConstraintEval::zeros(rows);
        joint.evaluate(0.0, [&m[0], &m[1]], &mut full);
        let mut fast = ConstraintEval::zeros(rows);
        for g in fast.d_position.iter_mut().chain(fast.d_rotation.iter_mut()) {
            g.fill(7.0);
        }
        fast.residual.fill(7.0);
        joint.evaluate_position(0.0, [&m[0], &m[1]], &mut fast);
        assert_eq!(fast.residual, full.residual, "lock {lock:?}");
        assert_eq!(fast.d_position, full.d_position, "lock {lock:?}");
        assert_eq!(fast.d_rotation, full.d_rotation, "lock {lock:?}");
    }
}

/// The weighted sums F_k = Σ_r c_r ∂g_r/∂p_k, T_k = Σ_r c_r ∂g_r/∂θ_k formed from the full
/// evaluation's gradients, row by row ([F₀, T₀, F₁, T₁]).
fn contracted(e: &ConstraintEval, c: &[f64]) -> [Vector3<f64>; 4] {
    let mut out = [Vector3::zeros(); 4];
    for side in 0..2 {
        for (r, &cr) in c.iter().enumerate() {
            let p = Vector3::from_fn(|i, _| e.d_position[side][(r, i)]);
            let t = Vector3::from_fn(|i, _| e.d_rotation[side][(r, i)]);
            out[2 * side] += p * cr;
            out[2 * side + 1] += t * cr;
        }
    }
    out
}

/// Newton's closed-form rows and marker forces (`position_forces`) equal the full evaluation's
/// residual and its gradients contracted with the weights, bit for bit, and `row_scales` the
/// scales row by row, for every lock pattern; a joint with a removed row (the default method, through `evaluate_position`)
/// agrees with the same sums over its kept rows (docs/theory.md §16.20).
#[test]
fn marker_forces_of_the_rows_equal_the_contracted_gradients() {
    let mut rng = Lcg::new(2112);
    for lock in all_patterns() {
        let joint = random_joint(&mut rng, lock);
        let m = [rng.marker(), rng.marker()];
        let rows = joint.rows();
        let c: Vec<f64> = (0..rows).map(|_| rng.uniform() * 10.0).collect();
        let full = evaluate(&joint, &m[0], &m[1]);
        let mut scratch = ConstraintEval::zeros(rows);
        let mut g = vec![7.0; rows];
        let mut forces = [Vector3::zeros(); 4];
        joint.position_forces(0.0, [&m[0], &m[1]], &c, &mut scratch, &mut g, &mut forces);
        assert_eq!(g.as_slice(), full.residual.as_slice(), "lock {lock:?}");
        assert_eq!(forces, contracted(&full, &c), "lock {lock:?}");
        let mut scales = vec![];
        joint.row_scales(&mut scales);
        let each: Vec<f64> = (0..rows).map(|k| joint.row_scale(k)).collect();
        assert_eq!(scales, each, "lock {lock:?}");
        if rows < 2 {
            continue;
        }
        // the default method on a joint that lost its first row
        let kept: Vec<usize> = (1..rows).collect();
        let selected = redundancy::SelectedRows::new(std::sync::Arc::new(joint.clone()), kept);
        let mut scratch = ConstraintEval::zeros(rows - 1);
        let mut g = vec![7.0; rows - 1];
        let mut forces = [Vector3::zeros(); 4];
        selected.position_forces(
            0.0,
            [&m[0], &m[1]],
            &c[1..],
            &mut scratch,
            &mut g,
            &mut forces,
        );
        let mut c_full = c.clone();
        c_full[0] = 0.0;
        let expected = contracted(&full, &c_full);
        assert_eq!(
            g.as_slice(),
            &full.residual.as_slice()[1..],
            "lock {lock:?}"
        );
        // the same sums; the removed row's zero-weight term adds a zero
        assert_eq!(forces, expected, "lock {lock:?}");
    }
}
