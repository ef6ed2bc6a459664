//! Independent verification of the FNCF body (docs/theory.md §11) on the synthetic 7-node body
//! of the ffrf tests (tests.rs): brute-force positions r(q) = r₀ + A (x̄ᵢ + Ψᵢ ζ) with
//! M̄ = M_s ⊗ I₃ give M = Lᵀ M̄ L, f_v = −Lᵀ M̄ L̇ q̇ and gravity (exact for any A, also off
//! AᵀA = I); central differences check every tangent, the constraint Jacobian and convective
//! terms and the marker Jacobians; and at states with AᵀA = I the body is compared with the
//! reduced FFRF body of the same data (marker kinematics, energies, momenta, and the
//! constrained accelerations of the equations of motion). Run with `-- --nocapture` to see the
//! measured errors.

#![allow(clippy::needless_range_loop)] // brute-force loops are written like the formulas

use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector4};

use super::tests::{body, fd1, fd2, random_stiffness, rel, report, state, Cloud, Lcg};
use super::{orthonormal_part, BodyConstraintEval, FncfBody, Formulation, ModalDamping};
use super::{BodyConstraints, BodyMarkers};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{axis_angle, ep_g_local, ep_rotation, skew};

const G: Vector3<f64> = Vector3::new(0.3, -9.81, 1.2);

fn damping() -> ModalDamping {
    ModalDamping::Rayleigh {
        alpha: 0.7,
        beta: 2e-3,
    }
}

/// The FNCF body of the synthetic cloud with markers: 0 frame point, 1 node 2, 2 interface
/// "flange".
fn fncf(cloud: &Cloud) -> FncfBody {
    let data = cloud.invariants();
    let m = cloud.n_modes();
    let mut b = FncfBody::new(body(cloud, &data, random_stiffness(m, 7), damping()));
    add_markers(&mut b);
    b
}

fn add_markers(b: &mut dyn Formulation) {
    let frame = MarkerSpec::Frame {
        point: Vector3::new(0.2, -0.1, 0.4),
        orientation: axis_angle(&Vector3::new(1.0, 2.0, -0.5), 0.7),
    };
    assert_eq!(b.add_marker(&frame).unwrap(), 0);
    assert_eq!(b.add_marker(&MarkerSpec::Node(2)).unwrap(), 1);
    assert_eq!(
        b.add_marker(&MarkerSpec::Interface("flange".into()))
            .unwrap(),
        2
    );
}

/// FNCF coordinates of the ffrf state (q, q̇) = ([r₀, θ, ζ], [ṙ₀, θ̇, ζ̇]): A = A(θ),
/// Ȧ = A (G_b θ̇)~ (AᵀA = I, AᵀȦ skew).
fn natural(q: &DVector<f64>, v: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
    let m = q.len() - 7;
    let th = Vector4::new(q[3], q[4], q[5], q[6]);
    let thd = Vector4::new(v[3], v[4], v[5], v[6]);
    let a = ep_rotation(&th);
    let ad = a * skew(&(ep_g_local(&th) * thd));
    let mut qn = DVector::zeros(12 + m);
    let mut vn = DVector::zeros(12 + m);
    qn.rows_mut(0, 3).copy_from(&q.rows(0, 3));
    vn.rows_mut(0, 3).copy_from(&v.rows(0, 3));
    qn.rows_mut(3, 9).copy_from_slice(a.as_slice());
    vn.rows_mut(3, 9).copy_from_slice(ad.as_slice());
    qn.rows_mut(12, m).copy_from(&q.rows(7, m));
    vn.rows_mut(12, m).copy_from(&v.rows(7, m));
    (qn, vn)
}

/// A state off AᵀA = I: every coordinate random.
fn loose_state(m: usize, seed: u64) -> (DVector<f64>, DVector<f64>) {
    let mut rng = Lcg(seed);
    let mut q = DVector::from_fn(12 + m, |_, _| rng.next());
    for k in 0..3 {
        q[3 + 4 * k] += 1.5; // a diagonal-dominant, well-conditioned A
    }
    let v = DVector::from_fn(12 + m, |_, _| rng.next());
    (q, v)
}

/// r(q) = r₀ + A (x̄ᵢ + Ψᵢ ζ), brute force (3n).
fn positions(cloud: &Cloud, q: &DVector<f64>) -> DVector<f64> {
    let r0 = Vector3::new(q[0], q[1], q[2]);
    let a = Matrix3::from_column_slice(&q.as_slice()[3..12]);
    let zeta = &q.as_slice()[12..];
    let mut r = DVector::zeros(3 * cloud.n());
    for i in 0..cloud.n() {
        r.rows_mut(3 * i, 3)
            .copy_from(&(r0 + a * cloud.local(i, zeta)));
    }
    r
}

/// L = ∂r/∂q: r is linear in each single coordinate, so a unit central difference is exact.
fn jacobian(cloud: &Cloud, q: &DVector<f64>) -> DMatrix<f64> {
    let n = q.len();
    let mut l = DMatrix::zeros(3 * cloud.n(), n);
    for k in 0..n {
        let mut e = DVector::zeros(n);
        e[k] = 1.0;
        let d = (positions(cloud, &(q + &e)) - positions(cloud, &(q - &e))) * 0.5;
        l.set_column(k, &d);
    }
    l
}

fn mass_of(b: &dyn Formulation, q: &DVector<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(q.len(), q.len());
    b.mass(q.as_slice(), &mut out);
    out
}

fn forces_of(b: &dyn Formulation, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    let mut out = vec![0.0; q.len()];
    b.forces(q.as_slice(), v.as_slice(), &G, &mut out);
    DVector::from_vec(out)
}

fn kin_of(
    b: &dyn Formulation,
    id: usize,
    q: &[f64],
    v: &[f64],
) -> (MarkerKinematics, MarkerJacobian) {
    let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jac = MarkerJacobian::zeros(q.len());
    b.marker(id, q, v, &mut kin, &mut jac);
    (kin, jac)
}

/// ‖a − b‖ / max(‖b‖, 1) (for derivatives that may vanish).
fn close(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    d / b.iter().map(|y| y * y).sum::<f64>().sqrt().max(1.0)
}

fn flat(v: &Vector3<f64>) -> Vec<f64> {
    v.as_slice().to_vec()
}

#[test]
fn mass_and_forces_equal_the_brute_force_lagrange_terms_off_the_constraints() {
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let m = cloud.n_modes();
    let mbar = cloud.mbar();
    let phit = DMatrix::from_fn(3 * cloud.n(), 3, |r, c| if r % 3 == c { 1.0 } else { 0.0 });
    for seed in [1, 2, 3] {
        let (q, v) = loose_state(m, seed);
        let l = jacobian(&cloud, &q);
        let m_ref = l.transpose() * &mbar * &l;
        report(
            "mass vs Lᵀ M̄ L",
            rel(mass_of(&b, &q).as_slice(), m_ref.as_slice()),
            1e-13,
        );
        let acc = DVector::from_fn(q.len(), |i, _| (i as f64 * 0.37).sin());
        let mut ma = vec![0.0; q.len()];
        b.mass_times(q.as_slice(), acc.as_slice(), &mut ma);
        report(
            "mass_times vs M a",
            rel(&ma, (&m_ref * &acc).as_slice()),
            1e-13,
        );
        // L is linear in q: L̇ = L(q + q̇) − L(q)
        let ldot = jacobian(&cloud, &(&q + &v)) - &l;
        let fv = -(l.transpose() * &mbar * ldot * &v);
        let grav = l.transpose() * &mbar * &phit * G;
        let k = random_stiffness(m, 7);
        let d = k.clone() * 2e-3 + cloud.psi.transpose() * &mbar * &cloud.psi * 0.7;
        let mut f_ref = fv + grav;
        let zeta = q.rows(12, m).into_owned();
        let zd = v.rows(12, m).into_owned();
        let el = &k * zeta + &d * zd;
        for j in 0..m {
            f_ref[12 + j] -= el[j];
        }
        report(
            "forces vs f_v + Lᵀ M̄ Φt g − Kζ − Dζ̇",
            rel(forces_of(&b, &q, &v).as_slice(), f_ref.as_slice()),
            1e-13,
        );
        let e = b.energy(q.as_slice(), v.as_slice(), &G);
        let rd = &l * &v;
        let kinetic = 0.5 * rd.dot(&(&mbar * &rd));
        report(
            "kinetic energy vs ½ ṙᵀ M̄ ṙ",
            (e.kinetic - kinetic).abs() / kinetic,
            1e-13,
        );
        let r = positions(&cloud, &q);
        let grav_ref = -(phit.transpose() * &mbar * &r).dot(&G);
        report(
            "gravity potential",
            (e.gravity - grav_ref).abs() / grav_ref.abs(),
            1e-13,
        );
        let (lin, ang) = b.momentum(q.as_slice(), v.as_slice());
        let mut ang_ref = Vector3::zeros();
        let p = &mbar * &rd;
        for i in 0..cloud.n() {
            let ri = Vector3::new(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
            ang_ref += ri.cross(&Vector3::new(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
        }
        let lin_ref = phit.transpose() * p;
        report(
            "linear momentum",
            rel(lin.as_slice(), lin_ref.as_slice()),
            1e-13,
        );
        report(
            "angular momentum",
            rel(ang.as_slice(), ang_ref.as_slice()),
            1e-13,
        );
    }
}

#[test]
fn the_one_pass_residual_equals_mass_times_acceleration_minus_forces() {
    // the one-pass M q̈ − f (docs/theory.md §11.9) against the dense mass matrix and the
    // separate forces, off AᵀA = I (every term of A) and on it
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let m = cloud.n_modes();
    let mut rng = Lcg(41);
    let mut states: Vec<(DVector<f64>, DVector<f64>)> =
        [21, 22, 23].iter().map(|&s| loose_state(m, s)).collect();
    for seed in [24, 25] {
        let (q, v) = state(m, seed);
        states.push(natural(&q, &v));
    }
    for (q, v) in states {
        let acc = DVector::from_fn(q.len(), |_, _| rng.next());
        let want = mass_of(&b, &q) * &acc - forces_of(&b, &q, &v);
        let mut got = vec![0.0; q.len()];
        b.dynamic_residual(q.as_slice(), v.as_slice(), acc.as_slice(), &G, &mut got);
        report(
            "one-pass residual vs M q̈ − f",
            rel(&got, want.as_slice()),
            1e-12,
        );
    }
}

#[test]
fn gyroscopic_and_elastic_tangents_equal_finite_differences() {
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let m = cloud.n_modes();
    let (q, v) = loose_state(m, 11);
    let n = q.len();
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    b.tangent(q.as_slice(), v.as_slice(), &mut k, &mut c);
    // f is quadratic in q̇: the central difference is exact
    let mut c_fd = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut e = DVector::zeros(n);
        e[j] = 1e-3;
        let d = (forces_of(&b, &q, &(&v + &e)) - forces_of(&b, &q, &(&v - &e))) / 2e-3;
        c_fd.set_column(j, &(-d));
    }
    report("C vs −∂f/∂q̇", rel(c.as_slice(), c_fd.as_slice()), 1e-11);
    // the elastic part of K: ∂(Kζ)/∂ζ; the rest is left out (a partial stiffness)
    let ks = random_stiffness(m, 7);
    let kb = k.view((12, 12), (m, m)).into_owned();
    report("K modal block", rel(kb.as_slice(), ks.as_slice()), 1e-15);
}

#[test]
fn constraint_jacobian_and_convective_terms_equal_finite_differences() {
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let (q, v) = loose_state(cloud.n_modes(), 5);
    let n = q.len();
    let eval = |q: &DVector<f64>, v: &DVector<f64>| {
        let mut e = BodyConstraintEval {
            residual: DVector::zeros(6),
            jacobian: DMatrix::zeros(6, n),
            convective: DVector::zeros(6),
        };
        b.constraints(q.as_slice(), v.as_slice(), &mut e);
        e
    };
    let e = eval(&q, &v);
    let a = Matrix3::from_column_slice(&q.as_slice()[3..12]);
    let ata = a.transpose() * a;
    let expect = [
        0.5 * (ata[(0, 0)] - 1.0),
        0.5 * (ata[(1, 1)] - 1.0),
        0.5 * (ata[(2, 2)] - 1.0),
        ata[(1, 2)],
        ata[(2, 0)],
        ata[(0, 1)],
    ];
    report(
        "residuals vs AᵀA − I",
        rel(e.residual.as_slice(), &expect),
        1e-15,
    );
    let mut j_fd = DMatrix::zeros(6, n);
    for k in 0..n {
        let d = fd1(
            |t| {
                let mut qq = q.clone();
                qq[k] += t;
                eval(&qq, &v).residual.as_slice().to_vec()
            },
            1e-3,
        );
        for r in 0..6 {
            j_fd[(r, k)] = d[r];
        }
    }
    report(
        "Jacobian",
        rel(e.jacobian.as_slice(), j_fd.as_slice()),
        1e-12,
    );
    // g(q + t q̇ + ½ t² q̈): g̈(0) − J q̈ is the convective term (g is quadratic)
    let acc = DVector::from_fn(n, |i, _| (1.0 + i as f64).cos());
    let g2 = fd2(
        |t| {
            let qq = &q + &v * t + &acc * (0.5 * t * t);
            eval(&qq, &v).residual.as_slice().to_vec()
        },
        1e-2,
    );
    let conv: Vec<f64> = (0..6)
        .map(|r| g2[r] - e.jacobian.row(r).dot(&acc.transpose()))
        .collect();
    report("convective", rel(e.convective.as_slice(), &conv), 1e-9);
}

/// Marker Jacobians, kinematics and load tangents at states with AᵀA = I.
#[test]
fn marker_jacobians_and_tangents_equal_finite_differences() {
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let m = cloud.n_modes();
    let (q7, v7) = state(m, 21);
    let (q, v) = natural(&q7, &v7);
    let n = q.len();
    let mut rng = Lcg(77);
    let dirs: Vec<DVector<f64>> = (0..4)
        .map(|_| DVector::from_fn(n, |_, _| rng.next()))
        .collect();
    for id in 0..3 {
        let (kin, jac) = kin_of(&b, id, q.as_slice(), v.as_slice());
        report(
            &format!("marker {id}: velocity = J_p q̇"),
            rel(kin.velocity.as_slice(), (&jac.position * &v).as_slice()),
            1e-14,
        );
        report(
            &format!("marker {id}: angular velocity = J_θ q̇"),
            rel(
                kin.angular_velocity.as_slice(),
                (&jac.rotation * &v).as_slice(),
            ),
            1e-14,
        );
        for d in &dirs {
            let at = |t: f64| kin_of(&b, id, (&q + d * t).as_slice(), v.as_slice()).0;
            let dp = fd1(|t| flat(&at(t).position), 1e-4);
            report(
                &format!("marker {id}: J_p δq"),
                rel(&dp, (&jac.position * d).as_slice()),
                1e-9,
            );
            // δθ = axial(δR Rᵀ); polar(A) moves by (½ Σ aₖ × δaₖ)~ at AᵀA = I for any δA
            let dr = fd1(
                |t| {
                    let r = at(t).rotation * kin.rotation.transpose();
                    vec![r[(2, 1)], r[(0, 2)], r[(1, 0)]]
                },
                1e-4,
            );
            report(
                &format!("marker {id}: J_θ δq"),
                rel(&dr, (&jac.rotation * d).as_slice()),
                1e-8,
            );
        }
        // generalized force = J_pᵀ F + J_θᵀ T
        let (f, tq) = (Vector3::new(1.0, -2.0, 0.5), Vector3::new(-0.3, 0.8, 1.1));
        let mut qf = vec![0.0; n];
        b.add_marker_generalized_force(id, q.as_slice(), &f, &tq, &mut qf);
        let qf_ref = jac.position.transpose() * f + jac.rotation.transpose() * tq;
        report(
            &format!("marker {id}: generalized force"),
            rel(&qf, qf_ref.as_slice()),
            1e-14,
        );
        let mut kt = DMatrix::zeros(n, n);
        b.marker_load_tangent(id, q.as_slice(), &f, &tq, &mut kt);
        let (dv, dom) = b.marker_velocity_tangent(id, q.as_slice(), v.as_slice());
        for d in &dirs {
            let dq = fd1(
                |t| {
                    let mut out = vec![0.0; n];
                    b.add_marker_generalized_force(id, (&q + d * t).as_slice(), &f, &tq, &mut out);
                    out
                },
                1e-4,
            );
            report(
                &format!("marker {id}: load tangent"),
                close(&dq, (&kt * d).as_slice()),
                1e-8,
            );
            let at = |t: f64| kin_of(&b, id, (&q + d * t).as_slice(), v.as_slice()).0;
            let dvel = fd1(|t| flat(&at(t).velocity), 1e-4);
            report(
                &format!("marker {id}: ∂ṗ/∂q"),
                close(&dvel, (&dv * d).as_slice()),
                1e-9,
            );
            let dw = fd1(|t| flat(&at(t).angular_velocity), 1e-4);
            report(
                &format!("marker {id}: ∂ω/∂q"),
                close(&dw, (&dom * d).as_slice()),
                1e-8,
            );
        }
    }
}

/// On AᵀA = I the FNCF body is the reduced FFRF body in other coordinates: marker kinematics,
/// energies and momenta agree (the convective terms γ = p̈ − J q̈ do not: they depend on the
/// coordinates; the marker accelerations J q̈ + γ below do not), and so do the accelerations of the constrained equations of
/// motion [M Jᵀ; J 0] [q̈; λ] = [f; −γ] (free body, gravity, elastic and damping forces).
#[test]
fn on_the_constraints_the_body_is_the_ffrf_body() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let m = cloud.n_modes();
    let b = fncf(&cloud);
    let mut f = body(&cloud, &data, random_stiffness(m, 7), damping());
    add_markers(&mut f);
    for seed in [31, 32] {
        let (q7, v7) = state(m, seed);
        let (q, v) = natural(&q7, &v7);
        for id in 0..3 {
            let (kn, _) = kin_of(&b, id, q.as_slice(), v.as_slice());
            let (kf, _) = kin_of(&f, id, q7.as_slice(), v7.as_slice());
            for (what, x, y) in [
                ("position", kn.position, kf.position),
                ("velocity", kn.velocity, kf.velocity),
                ("angular velocity", kn.angular_velocity, kf.angular_velocity),
            ] {
                let scale = y.norm().max(1.0);
                report(
                    &format!("marker {id} {what} vs ffrf"),
                    (x - y).norm() / scale,
                    1e-13,
                );
            }
            report(
                &format!("marker {id} rotation vs ffrf"),
                (kn.rotation - kf.rotation).amax(),
                1e-14,
            );
        }
        let (en, ef) = (
            b.energy(q.as_slice(), v.as_slice(), &G),
            f.energy(q7.as_slice(), v7.as_slice(), &G),
        );
        report(
            "kinetic energy vs ffrf",
            (en.kinetic - ef.kinetic).abs() / ef.kinetic,
            1e-13,
        );
        report(
            "elastic energy vs ffrf",
            (en.elastic - ef.elastic).abs() / ef.elastic,
            1e-13,
        );
        report(
            "gravity potential vs ffrf",
            (en.gravity - ef.gravity).abs() / ef.gravity.abs(),
            1e-13,
        );
        let (ln, an) = b.momentum(q.as_slice(), v.as_slice());
        let (lf, af) = f.momentum(q7.as_slice(), v7.as_slice());
        report(
            "momentum vs ffrf",
            rel(
                &[ln.as_slice(), an.as_slice()].concat(),
                &[lf.as_slice(), af.as_slice()].concat(),
            ),
            1e-13,
        );
        // constrained accelerations, mapped to the accelerations of the markers
        let accel = |body: &dyn Formulation, q: &DVector<f64>, v: &DVector<f64>| {
            let n = q.len();
            let nc = body.n_constraints();
            let mut e = BodyConstraintEval {
                residual: DVector::zeros(nc),
                jacobian: DMatrix::zeros(nc, n),
                convective: DVector::zeros(nc),
            };
            body.constraints(q.as_slice(), v.as_slice(), &mut e);
            let mut s = DMatrix::zeros(n + nc, n + nc);
            s.view_mut((0, 0), (n, n)).copy_from(&mass_of(body, q));
            s.view_mut((n, 0), (nc, n)).copy_from(&e.jacobian);
            s.view_mut((0, n), (n, nc))
                .copy_from(&e.jacobian.transpose());
            let mut rhs = DVector::zeros(n + nc);
            rhs.rows_mut(0, n).copy_from(&forces_of(body, q, v));
            rhs.rows_mut(n, nc).copy_from(&(-&e.convective));
            let x = s.lu().solve(&rhs).expect("regular");
            let qdd = x.rows(0, n).into_owned();
            (0..3)
                .flat_map(|id| {
                    let (k, j) = kin_of(body, id, q.as_slice(), v.as_slice());
                    let p = &j.position * &qdd + k.acceleration_convective;
                    let w = &j.rotation * &qdd + k.angular_acceleration_convective;
                    [p.as_slice(), w.as_slice()].concat()
                })
                .chain(body.modal_coordinates(qdd.as_slice()).to_vec())
                .collect::<Vec<f64>>()
        };
        let an = accel(&b, &q, &v);
        let af = accel(&f, &q7, &v7);
        report(
            "marker and modal accelerations of the EOM vs ffrf",
            rel(&an, &af),
            1e-11,
        );
    }
}

#[test]
fn normalisation_is_the_polar_factor_along_the_constraint_rows() {
    let mut rng = Lcg(3);
    let a =
        axis_angle(&Vector3::new(0.3, -1.0, 0.2), 1.1) + Matrix3::from_fn(|_, _| 1e-3 * rng.next());
    let r = orthonormal_part(&a);
    report(
        "RᵀR − I",
        (r.transpose() * r - Matrix3::identity()).amax(),
        1e-15,
    );
    assert!(r.determinant() > 0.0);
    // R = A S with S = A⁻¹ R symmetric positive definite: the correction lies in the span of
    // the constraint rows (δaᵢ = Σⱼ Sᵢⱼ aⱼ)
    let s = a.try_inverse().unwrap() * r;
    report("S − Sᵀ", (s - s.transpose()).amax(), 1e-14);
    // an orthonormal A is left as it is
    let q = axis_angle(&Vector3::new(1.0, 1.0, 0.0), 2.0);
    assert_eq!(orthonormal_part(&q), q);
    // the explicit integrators' projection: AᵀȦ skew afterwards
    let cloud = Cloud::new();
    let b = fncf(&cloud);
    let (q, v) = loose_state(cloud.n_modes(), 9);
    let (mut q, mut v) = (q.as_slice().to_vec(), v.as_slice().to_vec());
    super::project_on_internal_constraints(&b, &mut q, &mut v);
    let a = Matrix3::from_column_slice(&q[3..12]);
    let ad = Matrix3::from_column_slice(&v[3..12]);
    let w = a.transpose() * ad;
    report("projected AᵀȦ + ȦᵀA", (w + w.transpose()).amax(), 1e-14);
}
