//! Checks of the co-rotated kernel and of the ACF / linear-FEM body on a synthetic 8-node
//! body: nodes in a 1 m × 0.3 m × 0.2 m box, a random SPD scalar mass M_s, and a truss
//! stiffness (axial springs between all node pairs — it annihilates the six rigid modes
//! exactly). Reference values come from central finite differences of the energy, of the
//! marker poses and of the velocities, never from the code under test.
//! Run with `-- --nocapture` to see every measured error.

#![allow(clippy::needless_range_loop)]

use flexbody_io::body::Csr;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::BodyMarkers;
use super::{
    AcfData, CorotatedBody, Formulation, FormulationKind, InitialState, InterfaceNodes,
    RayleighDamping, SparseBody, StiffnessOperator,
};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use crate::rotation::{axis_angle, skew};

/// Fixed-seed generator, numbers in [−1, 1).
pub(super) struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Prints a measured error and fails above the tolerance (NaN fails).
pub(super) fn report(what: &str, err: f64, tol: f64) {
    println!("{what}: {err:.3e} (tolerance {tol:.0e})");
    assert!(err <= tol, "{what}: error {err:.3e} exceeds {tol:.0e}");
}

/// ‖a − b‖ / ‖b‖.
pub(super) fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n.max(1e-300)).sqrt()
}

pub(super) fn csr_of(m: &DMatrix<f64>) -> Csr {
    let mut indptr = vec![0];
    let (mut indices, mut data) = (Vec::new(), Vec::new());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            if m[(i, j)] != 0.0 {
                indices.push(j);
                data.push(m[(i, j)]);
            }
        }
        indptr.push(indices.len());
    }
    Csr {
        nrows: m.nrows(),
        ncols: m.ncols(),
        indptr,
        indices,
        data,
    }
}

/// Axial vector of the skew part of a (near-)skew matrix.
pub(super) fn axial(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) * 0.5
}

const N: usize = 8;

struct Synthetic {
    nodes: Vec<Vector3<f64>>,
    mass: DMatrix<f64>,
    stiffness: DMatrix<f64>,
}

fn synthetic() -> Synthetic {
    let mut g = Lcg(7);
    let nodes: Vec<Vector3<f64>> = (0..N)
        .map(|i| {
            let c = Vector3::new(
                (i & 1) as f64,
                ((i >> 1) & 1) as f64 * 0.3,
                ((i >> 2) & 1) as f64 * 0.2,
            );
            c + Vector3::new(g.next(), g.next(), g.next()) * 0.02 + Vector3::new(0.2, -0.1, 0.05)
        })
        .collect();
    let mut mass = DMatrix::zeros(N, N);
    for i in 0..N {
        mass[(i, i)] = 4.0 + g.next();
        for j in 0..i {
            let v = 0.3 * (1.0 + g.next());
            mass[(i, j)] = v;
            mass[(j, i)] = v;
        }
    }
    let mut stiffness = DMatrix::zeros(3 * N, 3 * N);
    for i in 0..N {
        for j in 0..i {
            let d = nodes[i] - nodes[j];
            let k = 1e7 * (1.5 + g.next()) / d.norm();
            let e = d.normalize();
            let b = e * e.transpose() * k;
            for a in 0..3 {
                for c in 0..3 {
                    stiffness[(3 * i + a, 3 * i + c)] += b[(a, c)];
                    stiffness[(3 * j + a, 3 * j + c)] += b[(a, c)];
                    stiffness[(3 * i + a, 3 * j + c)] -= b[(a, c)];
                    stiffness[(3 * j + a, 3 * i + c)] -= b[(a, c)];
                }
            }
        }
    }
    Synthetic {
        nodes,
        mass,
        stiffness,
    }
}

fn data(damping: Option<RayleighDamping>) -> AcfData {
    let s = synthetic();
    AcfData {
        nodes: s.nodes,
        mass_scalar: csr_of(&s.mass),
        stiffness: csr_of(&s.stiffness),
        damping,
        interfaces: vec![InterfaceNodes {
            name: "flange".into(),
            nodes: vec![1, 3, 5, 7],
            weights: vec![0.1, 0.4, 0.3, 0.2],
        }],
    }
}

fn big_rotation() -> Matrix3<f64> {
    axis_angle(&Vector3::new(1.0, 2.0, 0.5), 130f64.to_radians())
}

/// Coordinates of a rotated (130°), translated body with strain ≈ 1e-3.
pub(crate) fn deformed(body: &CorotatedBody, seed: u64) -> Vec<f64> {
    let mut g = Lcg(seed);
    let a = big_rotation();
    let t = Vector3::new(0.4, -1.1, 0.7);
    let m = body.model();
    let mut q = Vec::new();
    for b in 0..m.len() {
        let x = m.reference[b];
        let u = Vector3::new(g.next(), g.next(), g.next()) * 1e-3;
        let r = a * (x + u) + t;
        q.extend((r - x).iter().copied());
    }
    q
}

fn velocity(n: usize, seed: u64, scale: f64) -> Vec<f64> {
    let mut g = Lcg(seed);
    (0..n).map(|_| g.next() * scale).collect()
}

pub(crate) fn acf(damping: Option<RayleighDamping>) -> CorotatedBody {
    CorotatedBody::acf("b", &data(damping), &InitialState::default()).expect("acf body")
}

#[test]
fn kernel_gradient_is_the_exact_derivative_of_the_energy_at_large_rotation() {
    let body = acf(None);
    let s = synthetic();
    let q = deformed(&body, 11);
    let r = body.triplets(&q);
    let k: &dyn StiffnessOperator = &s.stiffness;
    let (u, g, c) = body.model().energy_gradient(&r, k);
    let strain = c.displacement.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    println!("U = {u:.6e} J, max |y| = {strain:.3e} m");
    let h = 1e-6;
    let mut fd = vec![0.0; r.len()];
    for j in 0..r.len() {
        let mut rp = r.clone();
        rp[j] += h;
        let mut rm = r.clone();
        rm[j] -= h;
        fd[j] = (body.model().energy_gradient(&rp, k).0 - body.model().energy_gradient(&rm, k).0)
            / (2.0 * h);
    }
    report(
        "kernel ∂U/∂R vs central differences (relative)",
        rel(&g, &fd),
        1e-7,
    );
    // the rotated stiffness alone (original ACF) misses the frame term: measurably different
    let mut z = vec![0.0; r.len()];
    k.apply_stiffness(&c.displacement, &mut z);
    let mut plain = vec![0.0; r.len()];
    for b in 0..N {
        let zb = c.frame.rotation * Vector3::new(z[3 * b], z[3 * b + 1], z[3 * b + 2]);
        plain[3 * b..3 * b + 3].copy_from_slice(zb.as_slice());
    }
    let missing = rel(&plain, &fd);
    println!("A_bd K y alone (original ACF) vs exact gradient: {missing:.3e}");
    assert!(
        missing > 1e-5,
        "the frame term should matter at this strain"
    );
}

#[test]
fn best_fit_frame_satisfies_the_buckens_conditions() {
    let body = acf(None);
    let s = synthetic();
    let q = deformed(&body, 12);
    let c = body.model().corotate(&body.triplets(&q));
    let y = &c.displacement;
    let (mut lin, mut ang) = (Vector3::zeros(), Vector3::zeros());
    let mut scale = 0.0;
    for i in 0..N {
        for j in 0..N {
            let yj = Vector3::new(y[3 * j], y[3 * j + 1], y[3 * j + 2]);
            lin += yj * s.mass[(i, j)];
            ang += s.nodes[i].cross(&yj) * s.mass[(i, j)];
            scale += s.mass[(i, j)] * yj.norm();
        }
    }
    report(
        "Buckens Φtᵀ M̄ c̄_f (relative to Σ M|y|)",
        lin.norm() / scale,
        1e-12,
    );
    report("Buckens x̄~ᵀ M̄ c̄_f (relative)", ang.norm() / scale, 1e-12);
}

#[test]
fn rigid_motion_leaves_energy_unchanged_and_rotates_the_force() {
    let body = acf(None);
    let q = deformed(&body, 13);
    let (u, g) = body.elastic(&q);
    let rot = axis_angle(&Vector3::new(-0.3, 0.2, 1.0), 2.1);
    let t = Vector3::new(3.0, -2.0, 1.0);
    let r = body.triplets(&q);
    let mut q2 = vec![0.0; q.len()];
    for b in 0..N {
        let rb = rot * Vector3::new(r[3 * b], r[3 * b + 1], r[3 * b + 2]) + t;
        let x = body.model().reference[b];
        q2[3 * b..3 * b + 3].copy_from_slice((rb - x).as_slice());
    }
    let (u2, g2) = body.elastic(&q2);
    report(
        "U after a rigid motion (relative change)",
        ((u2 - u) / u).abs(),
        1e-10,
    );
    let mut rg = vec![0.0; g.len()];
    for b in 0..N {
        let v = rot * Vector3::new(g[3 * b], g[3 * b + 1], g[3 * b + 2]);
        rg[3 * b..3 * b + 3].copy_from_slice(v.as_slice());
    }
    report(
        "force after a rigid motion vs rotated force",
        rel(&g2, &rg),
        1e-9,
    );
    let (u0, _) = body.elastic(body.initial_state().0.as_slice());
    report("U of the undeformed initial pose [J]", u0.abs(), 1e-20);
}

#[test]
fn forces_are_minus_gradient_plus_gravity_and_damping_is_pt_d_p() {
    let damping = RayleighDamping {
        alpha: 0.7,
        beta: 2e-4,
    };
    let body = acf(Some(damping));
    let plain = acf(None);
    let s = synthetic();
    let q = deformed(&body, 14);
    let v = velocity(q.len(), 15, 0.5);
    let g = Vector3::new(0.0, -9.81, 1.0);
    let n = q.len();
    // energy of the undamped body: U − gᵀ m r_c; f = −∂(U + V)/∂q
    let pot = |q: &[f64]| {
        let e = plain.energy(q, &vec![0.0; n], &g);
        e.elastic + e.gravity
    };
    let h = 1e-6;
    let fd: Vec<f64> = (0..n)
        .map(|j| {
            let mut qp = q.to_vec();
            qp[j] += h;
            let mut qm = q.to_vec();
            qm[j] -= h;
            -(pot(&qp) - pot(&qm)) / (2.0 * h)
        })
        .collect();
    let mut f0 = vec![0.0; n];
    plain.forces(&q, &v, &g, &mut f0);
    report(
        "ACF force vs −∂(U + V_g)/∂q (relative)",
        rel(&f0, &fd),
        1e-7,
    );
    // damping: Pᵀ D̄ ẏ with ẏ = d/dt y(q + t v) by central differences
    let y_at = |t: f64| {
        let qt: Vec<f64> = q.iter().zip(&v).map(|(a, b)| a + t * b).collect();
        body.model().corotate(&body.triplets(&qt)).displacement
    };
    let (yp, ym) = (y_at(1e-6), y_at(-1e-6));
    let yd: Vec<f64> = yp.iter().zip(&ym).map(|(a, b)| (a - b) / 2e-6).collect();
    let dbar = DMatrix::from_fn(n, n, |i, j| {
        let m = if i % 3 == j % 3 {
            s.mass[(i / 3, j / 3)]
        } else {
            0.0
        };
        damping.alpha * m + damping.beta * s.stiffness[(i, j)]
    });
    let dv = &dbar * DVector::from_column_slice(&yd);
    let c = body.model().corotate(&body.triplets(&q));
    let mut expected = vec![0.0; n];
    body.model()
        .pullback(&c, dv.as_slice(), -1.0, &mut expected);
    let mut f1 = vec![0.0; n];
    body.forces(&q, &v, &g, &mut f1);
    let damp: Vec<f64> = f1.iter().zip(&f0).map(|(a, b)| a - b).collect();
    report(
        "damping force vs −Pᵀ D̄ ẏ (ẏ by differences)",
        rel(&damp, &expected),
        1e-7,
    );
}

#[test]
fn mass_and_newton_matrix_are_consistent_and_close_to_the_exact_tangent() {
    let damping = RayleighDamping {
        alpha: 0.3,
        beta: 1e-4,
    };
    let body = acf(Some(damping));
    let q = deformed(&body, 16);
    let v = velocity(q.len(), 17, 0.2);
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    body.mass(&q, &mut m);
    let a = velocity(n, 18, 1.0);
    let mut ma = vec![0.0; n];
    body.mass_times(&q, &a, &mut ma);
    let dense = &m * DVector::from_column_slice(&a);
    report(
        "mass_times vs dense mass",
        rel(&ma, dense.as_slice()),
        1e-14,
    );
    let (cm, cd, ck) = (3.0e4, 40.0, 1.0);
    let mut t = super::Triplets::new();
    body.iteration_matrix(&q, &v, [cm, cd, ck], 5, &mut t);
    let it = t.to_dense(n + 5, n + 5).view((5, 5), (n, n)).into_owned();
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    body.tangent(&q, &v, &mut k, &mut c);
    let expect = &m * cm + &c * cd + &k * ck;
    report(
        "iteration_matrix vs dense mass/tangent",
        (&it - &expect).norm() / expect.norm(),
        1e-14,
    );
    // A_bd K̄ A_bdᵀ against the exact elastic tangent (differences of the exact force)
    let g = Vector3::zeros();
    let zero = vec![0.0; n];
    let h = 1e-7;
    let mut exact = DMatrix::zeros(n, n);
    let plain = acf(None);
    for j in 0..n {
        let mut qp = q.clone();
        qp[j] += h;
        let mut qm = q.clone();
        qm[j] -= h;
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        plain.forces(&qp, &zero, &g, &mut fp);
        plain.forces(&qm, &zero, &g, &mut fm);
        for i in 0..n {
            exact[(i, j)] = -(fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut k0 = DMatrix::zeros(n, n);
    let mut c0 = DMatrix::zeros(n, n);
    plain.tangent(&q, &zero, &mut k0, &mut c0);
    let gap = (&k0 - &exact).norm() / exact.norm();
    println!("A_bd K̄ A_bdᵀ vs exact tangent at strain 1e-3 (left-out frame terms): {gap:.3e}");
    assert!(gap < 1e-2, "frame terms should be O(strain): {gap:.3e}");
}

/// Marker pose as (p, R) at q.
fn pose(body: &CorotatedBody, id: usize, q: &[f64]) -> (Vector3<f64>, Matrix3<f64>) {
    let n = q.len();
    let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jac = MarkerJacobian::zeros(n);
    body.marker(id, q, &vec![0.0; n], &mut kin, &mut jac);
    (kin.position, kin.rotation)
}

fn kinematics(
    body: &CorotatedBody,
    id: usize,
    q: &[f64],
    v: &[f64],
) -> (MarkerKinematics, MarkerJacobian) {
    let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jac = MarkerJacobian::zeros(q.len());
    body.marker(id, q, v, &mut kin, &mut jac);
    (kin, jac)
}

/// Checks Jacobians, velocities, convective terms, load and velocity tangents of every
/// marker of `body` at (q, v) by central differences.
pub(super) fn check_markers(
    body: &CorotatedBody,
    ids: &[(usize, &str)],
    q: &[f64],
    v: &[f64],
    tol: f64,
) {
    let n = q.len();
    let a = velocity(n, 99, 3.0);
    let h = 1e-6;
    for &(id, what) in ids {
        let (kin, jac) = kinematics(body, id, q, v);
        // Jacobians
        let mut jp = DMatrix::zeros(3, n);
        let mut jr = DMatrix::zeros(3, n);
        let (_, r0) = pose(body, id, q);
        for j in 0..n {
            let mut qp = q.to_vec();
            qp[j] += h;
            let mut qm = q.to_vec();
            qm[j] -= h;
            let (pp, rp) = pose(body, id, &qp);
            let (pm, rm) = pose(body, id, &qm);
            jp.set_column(j, &((pp - pm) / (2.0 * h)));
            jr.set_column(j, &axial(&((rp - rm) / (2.0 * h) * r0.transpose())));
        }
        report(
            &format!("{what}: ∂p/∂q vs differences"),
            (&jac.position - &jp).norm() / jp.norm().max(1e-12),
            tol,
        );
        report(
            &format!("{what}: ∂θ/∂q vs differences"),
            (&jac.rotation - &jr).norm() / jr.norm().max(1e-12),
            tol,
        );
        let vv = DVector::from_column_slice(v);
        report(
            &format!("{what}: ṗ = J_p q̇"),
            (kin.velocity - &jac.position * &vv).norm() / kin.velocity.norm(),
            1e-12,
        );
        report(
            &format!("{what}: ω = J_θ q̇"),
            (kin.angular_velocity - &jac.rotation * &vv).norm() / kin.angular_velocity.norm(),
            1e-12,
        );
        // convective terms along q(t) = q + v t + ½ a t²
        let at = |t: f64| {
            let qt: Vec<f64> = (0..n)
                .map(|i| q[i] + v[i] * t + 0.5 * a[i] * t * t)
                .collect();
            let vt: Vec<f64> = (0..n).map(|i| v[i] + a[i] * t).collect();
            let (k, _) = kinematics(body, id, &qt, &vt);
            (k.velocity, k.angular_velocity)
        };
        let ht = 1e-5;
        let ((vp, wp), (vm, wm)) = (at(ht), at(-ht));
        let av = DVector::from_column_slice(&a);
        let acc = (vp - vm) / (2.0 * ht);
        let alpha = (wp - wm) / (2.0 * ht);
        let acc_model = &jac.position * &av + kin.acceleration_convective;
        let alpha_model = &jac.rotation * &av + kin.angular_acceleration_convective;
        report(
            &format!("{what}: p̈ = J_p q̈ + γ_p"),
            (acc_model - acc).norm() / acc.norm(),
            tol,
        );
        report(
            &format!("{what}: ω̇ = J_θ q̈ + γ_θ"),
            (alpha_model - alpha).norm() / alpha.norm(),
            tol,
        );
        // load tangent ∂(J_pᵀF + J_θᵀT)/∂q
        let f = Vector3::new(30.0, -12.0, 7.0);
        let tq = Vector3::new(-4.0, 9.0, 2.5);
        let load = |q: &[f64]| {
            let (_, j) = kinematics(body, id, q, &vec![0.0; n]);
            j.position.transpose() * f + j.rotation.transpose() * tq
        };
        let mut lt_fd = DMatrix::zeros(n, n);
        for j in 0..n {
            let mut qp = q.to_vec();
            qp[j] += h;
            let mut qm = q.to_vec();
            qm[j] -= h;
            lt_fd.set_column(j, &((load(&qp) - load(&qm)) / (2.0 * h)));
        }
        let mut lt = DMatrix::zeros(n, n);
        body.marker_load_tangent(id, q, &f, &tq, &mut lt);
        report(
            &format!("{what}: load tangent vs differences"),
            (&lt - &lt_fd).norm() / lt_fd.norm().max(1e-12),
            tol,
        );
        let mut tr = super::Triplets::new();
        body.marker_load_tangent_triplets(id, q, &f, &tq, 2, 0.5, &mut tr);
        let td = tr.to_dense(n + 2, n + 2).view((2, 2), (n, n)).into_owned() * 2.0;
        report(
            &format!("{what}: load tangent triplets vs dense"),
            (&td - &lt).norm() / lt.norm().max(1e-12),
            1e-14,
        );
        // velocity tangent
        let (dv, dw) = body.marker_velocity_tangent(id, q, v);
        let mut dv_fd = DMatrix::zeros(3, n);
        let mut dw_fd = DMatrix::zeros(3, n);
        for j in 0..n {
            let mut qp = q.to_vec();
            qp[j] += h;
            let mut qm = q.to_vec();
            qm[j] -= h;
            let (kp, _) = kinematics(body, id, &qp, v);
            let (km, _) = kinematics(body, id, &qm, v);
            dv_fd.set_column(j, &((kp.velocity - km.velocity) / (2.0 * h)));
            dw_fd.set_column(
                j,
                &((kp.angular_velocity - km.angular_velocity) / (2.0 * h)),
            );
        }
        let scale_v = dv_fd.norm().max(dw_fd.norm() * 0.1).max(1e-12);
        report(
            &format!("{what}: ∂ṗ/∂q vs differences"),
            (&dv - &dv_fd).norm() / scale_v,
            tol,
        );
        report(
            &format!("{what}: ∂ω/∂q vs differences"),
            (&dw - &dw_fd).norm() / dw_fd.norm().max(1e-12),
            tol,
        );
    }
}

fn with_markers(mut body: CorotatedBody) -> (CorotatedBody, Vec<(usize, &'static str)>) {
    let node = body.add_marker(&MarkerSpec::Node(5)).expect("node marker");
    let frame = body
        .add_marker(&MarkerSpec::Frame {
            point: Vector3::new(1.1, 0.2, -0.1),
            orientation: axis_angle(&Vector3::new(0.0, 1.0, 1.0), 0.4),
        })
        .expect("frame marker");
    let iface = body
        .add_marker(&MarkerSpec::Interface("flange".into()))
        .expect("interface");
    (
        body,
        vec![
            (node, "node #5"),
            (frame, "frame point"),
            (iface, "interface"),
        ],
    )
}

#[test]
fn acf_markers_match_finite_differences_at_large_rotation() {
    let (body, ids) = with_markers(acf(None));
    let q = deformed(&body, 21);
    let v = velocity(q.len(), 22, 1.5);
    check_markers(&body, &ids, &q, &v, 1e-6);
    // a frame marker is rigidly attached; a node marker's local displacement is c̄_f of the node
    let c = body.model().corotate(&body.triplets(&q));
    let d = body.marker_local_displacement(ids[0].0, &q);
    let y5 = Vector3::new(c.displacement[15], c.displacement[16], c.displacement[17]);
    report(
        "node marker local displacement vs c̄_f",
        (d - y5).norm() / y5.norm(),
        1e-12,
    );
    report(
        "frame marker local displacement",
        body.marker_local_displacement(ids[1].0, &q).norm(),
        0.0,
    );
}

#[test]
fn linear_fem_is_k_c_and_its_markers_match_finite_differences() {
    let s = synthetic();
    let (body, ids) = with_markers(
        CorotatedBody::linear_fem("lin", &data(None), &InitialState::default()).expect("linear"),
    );
    assert_eq!(body.kind(), FormulationKind::Linear);
    let mut g = Lcg(31);
    let q: Vec<f64> = (0..3 * N).map(|_| g.next() * 1e-2).collect();
    let v = velocity(q.len(), 32, 1.5);
    let mut f = vec![0.0; q.len()];
    body.forces(&q, &v, &Vector3::zeros(), &mut f);
    let kc = -(&s.stiffness * DVector::from_column_slice(&q));
    report("linear FEM force vs −K̄ c", rel(&f, kc.as_slice()), 1e-14);
    check_markers(&body, &ids, &q, &v, 1e-6);
}

/// Linear FEM placed at a tilted pose is linearised about that pose (docs/theory.md §10.1): no
/// strain and no force at the initial state (K̄ of the unrotated mesh would see the 20° tilt as
/// strain), force −A₀K̄A₀ᵀ (q − q₀) against a brute-force product, markers at A₀ and
/// consistent with central differences, zero local displacements at the start.
#[test]
fn linear_fem_is_linearised_about_its_tilted_initial_pose() {
    let s = synthetic();
    let a0 = axis_angle(&Vector3::new(0.0, 0.0, 1.0), 20f64.to_radians());
    let initial = InitialState {
        position: Vector3::new(0.3, -0.2, 0.1),
        rotation: a0,
        ..InitialState::default()
    };
    let (body, ids) =
        with_markers(CorotatedBody::linear_fem("lin", &data(None), &initial).expect("linear"));
    let (q0, v0) = body.initial_state();
    let (u0, _) = body.elastic(q0.as_slice());
    let mut f0 = vec![0.0; q0.len()];
    body.forces(q0.as_slice(), v0.as_slice(), &Vector3::zeros(), &mut f0);
    let scale = s.stiffness.norm() * 1e-3;
    report("U at the tilted initial pose [J]", u0.abs(), 1e-12 * scale);
    report(
        "|f| at the tilted initial pose / ‖K̄‖·1e-3",
        f0.iter().map(|x| x * x).sum::<f64>().sqrt() / scale,
        1e-12,
    );
    let mut g = Lcg(41);
    let q: Vec<f64> = q0.iter().map(|x| x + g.next() * 1e-3).collect();
    let v = velocity(q.len(), 42, 1.5);
    let mut f = vec![0.0; q.len()];
    body.forces(&q, &v, &Vector3::zeros(), &mut f);
    let rot = DMatrix::from_fn(3 * N, 3 * N, |i, j| {
        if i / 3 == j / 3 {
            a0[(i % 3, j % 3)]
        } else {
            0.0
        }
    });
    let k0 = &rot * &s.stiffness * rot.transpose();
    let u = DVector::from_column_slice(&q) - &q0;
    let expected = -(&k0 * &u);
    report(
        "linear FEM force vs −A₀K̄A₀ᵀ (q − q₀)",
        rel(&f, expected.as_slice()),
        1e-13,
    );
    for (id, what) in &ids {
        let (_, r) = pose(&body, *id, q0.as_slice());
        let d = body.marker_local_displacement(*id, q0.as_slice());
        report(
            &format!("{what}: rotation at t = 0 vs A₀ R_m"),
            (r - a0 * r0_of(what)).norm(),
            1e-14,
        );
        report(
            &format!("{what}: local displacement at t = 0 [m]"),
            d.norm(),
            1e-14,
        );
    }
    check_markers(&body, &ids, &q, &v, 1e-6);
}

/// The marker orientation R_m that [`with_markers`] gives each marker.
fn r0_of(what: &str) -> Matrix3<f64> {
    if what == "frame point" {
        axis_angle(&Vector3::new(0.0, 1.0, 1.0), 0.4)
    } else {
        Matrix3::identity()
    }
}

#[test]
fn initial_pose_energy_and_momentum() {
    let rot = big_rotation();
    let initial = InitialState {
        position: Vector3::new(1.0, 2.0, -0.5),
        rotation: rot,
        velocity: Vector3::new(0.3, -0.2, 0.1),
        angular_velocity: Vector3::new(2.0, -1.0, 4.0),
        modal: Vec::new(),
    };
    let s = synthetic();
    let body = CorotatedBody::acf("b", &data(None), &initial).expect("acf");
    let (q, v) = body.initial_state();
    let (u, _) = body.elastic(q.as_slice());
    report("U at the initial pose [J]", u.abs(), 1e-12);
    // brute force: ṙ_i = v + ω × (A x̄_i), T = ½ ṙᵀ M̄ ṙ, L = Σ M̄ ṙ, H = Σ r × M̄ ṙ
    let (mut kin, mut lin, mut ang) = (0.0, Vector3::zeros(), Vector3::zeros());
    for i in 0..N {
        let ri = initial.position + rot * s.nodes[i];
        for j in 0..N {
            let vi = initial.velocity + initial.angular_velocity.cross(&(rot * s.nodes[i]));
            let vj = initial.velocity + initial.angular_velocity.cross(&(rot * s.nodes[j]));
            kin += 0.5 * s.mass[(i, j)] * vi.dot(&vj);
            lin += vj * s.mass[(i, j)];
            ang += ri.cross(&vj) * s.mass[(i, j)];
        }
    }
    let e = body.energy(q.as_slice(), v.as_slice(), &Vector3::zeros());
    report(
        "kinetic energy vs brute force",
        ((e.kinetic - kin) / kin).abs(),
        1e-13,
    );
    let (l, h) = body.momentum(q.as_slice(), v.as_slice());
    report(
        "linear momentum vs brute force",
        (l - lin).norm() / lin.norm(),
        1e-13,
    );
    report(
        "angular momentum vs brute force",
        (h - ang).norm() / ang.norm(),
        1e-13,
    );
    let e2 = body.energy(q.as_slice(), v.as_slice(), &Vector3::new(0.0, -9.81, 0.0));
    let m: f64 = s.mass.iter().sum();
    let com: Vector3<f64> = (0..N).fold(Vector3::zeros(), |acc, i| {
        acc + (initial.position + rot * s.nodes[i]) * s.mass.row(i).sum()
    }) / m;
    report(
        "gravity potential vs m g h",
        (e2.gravity - 9.81 * m * com.y).abs() / (9.81 * m),
        1e-13,
    );
    let _ = skew(&Vector3::zeros());
}

#[test]
fn bad_input_gives_clear_errors() {
    let mut d = data(None);
    d.nodes.pop();
    let Err(e) = CorotatedBody::acf("b", &d, &InitialState::default()) else {
        panic!("a node count that does not match M_s must be an error");
    };
    println!("{e}");
    assert!(e.to_string().contains("7 nodes"));
    let mut body = acf(None);
    let e = body
        .add_marker(&MarkerSpec::Node(99))
        .expect_err("error")
        .to_string();
    assert!(e.contains("node #99"), "{e}");
    let e = body
        .add_marker(&MarkerSpec::Interface("nope".into()))
        .expect_err("error")
        .to_string();
    assert!(e.contains("flange"), "{e}");
}
