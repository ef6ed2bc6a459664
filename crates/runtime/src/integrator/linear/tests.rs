//! The bordered solve against the dense solve of the same matrix.

use super::*;
use crate::formulation::acf_tests::{acf, deformed};
use crate::formulation::Triplets;
use crate::joint::GenericJoint;
use crate::marker::MarkerSpec;
use crate::system::System;
use crate::system::{JointEntry, MarkerRef};
use nalgebra::Matrix3;

/// The synthetic 8-node ACF body on a spherical joint to ground at its `flange` interface.
fn system() -> System {
    let mut sys = System::new();
    let b = sys.add_body(Box::new(acf(None))).unwrap();
    let m = sys
        .add_marker(b, &MarkerSpec::Interface("flange".into()))
        .unwrap();
    let i = Matrix3::identity();
    // the ground point where the flange is (add_joint checks that the markers meet)
    let (q, v) = sys.initial_state();
    let p = sys
        .marker_kinematics(&m, q.as_slice(), v.as_slice())
        .position;
    sys.add_joint(JointEntry {
        name: "ball".into(),
        constraint: Box::new(GenericJoint::spherical(i, i, 1.0).unwrap()),
        markers: [MarkerRef::ground(p, i), m],
    })
    .unwrap();
    sys
}

/// x = [S J̃ᵀ; J̃ 0]⁻¹ b from the dense matrix of the same triplets.
fn dense_solve(sys: &System, q: &[f64], coeffs: [f64; 3], b: &DVector<f64>) -> DVector<f64> {
    let n = sys.n_coordinates();
    let v = vec![0.0; n];
    let mut t = Triplets::new();
    sys.iteration_triplets(0.0, q, &v, coeffs, &mut t);
    let mut s = DMatrix::zeros(n, n);
    for e in 0..t.len() {
        s[(t.rows[e], t.cols[e])] += t.vals[e];
    }
    let c = sys.constraints(0.0, q, &v);
    let mut x = b.clone();
    assert!(DenseLu::new(&bordered_dense(&s, &c)).solve_mut(x.as_mut_slice()));
    x
}

#[test]
fn cheap_rotated_refresh_solves_like_the_dense_matrix() {
    let sys = system();
    let n = sys.n_coordinates();
    let v = vec![0.0; n];
    let coeffs = [1.0, 2e-4, 3e-7];
    let (q0, _) = sys.initial_state();
    let q1 = deformed(&acf(None), 21); // rotated by 130° and strained
    let mut cache = SparseCache::default();
    let c0 = sys.constraints(0.0, q0.as_slice(), &v);
    let first = cache
        .factor(&sys, 0.0, q0.as_slice(), &v, &c0, coeffs)
        .unwrap();
    assert!(first.refreshes_cheaply(), "the ACF block is the rotated S₀");
    let c1 = sys.constraints(0.0, &q1, &v);
    let refreshed = cache.factor(&sys, 0.0, &q1, &v, &c1, coeffs).unwrap();
    assert!(refreshed.refreshes_cheaply());
    let dim = n + c1.residual.len();
    let b = DVector::from_fn(dim, |i, _| ((i * 37) % 11) as f64 - 5.0);
    let mut x = b.clone();
    assert!(refreshed.solve_mut(&mut x));
    let reference = dense_solve(&sys, &q1, coeffs, &b);
    let err = (&x - &reference).norm() / reference.norm();
    println!("cheap refresh vs dense solve: {err:.3e}");
    assert!(
        err < 1e-10,
        "cheap refresh differs from the dense solve: {err:.3e}"
    );
    // the joint's J̃ᵀ rows are w ⊗ I₃ (averaging marker): the border solve S₀⁻¹ (w ⊗ I₃) is
    // kept, and a refresh at another pose reuses it and still solves like the dense matrix
    assert!(
        cache.rotated.iter().any(|r| r.border.is_some()),
        "the structured border solve was not taken"
    );
    let q2 = deformed(&acf(None), 5);
    let c2 = sys.constraints(0.0, &q2, &v);
    let again = cache.factor(&sys, 0.0, &q2, &v, &c2, coeffs).unwrap();
    let mut x2 = b.clone();
    assert!(again.solve_mut(&mut x2));
    let reference2 = dense_solve(&sys, &q2, coeffs, &b);
    let err2 = (&x2 - &reference2).norm() / reference2.norm();
    println!("cheap refresh with the kept border solve vs dense solve: {err2:.3e}");
    assert!(err2 < 1e-10, "kept border solve differs: {err2:.3e}");
    // a fresh cache at the same state takes the full path and agrees as well
    let mut y = b.clone();
    let full = SparseCache::default()
        .factor(&sys, 0.0, &q1, &v, &c1, coeffs)
        .unwrap();
    assert!(full.solve_mut(&mut y));
    assert!((&y - &reference).norm() <= 1e-10 * reference.norm());
}
