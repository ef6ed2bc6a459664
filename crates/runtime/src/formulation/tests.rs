//! Independent verification of the reduced FFRF / rigid-body formulation (docs/theory.md §2, §3.2,
//! §6).
//!
//! A synthetic 7-node flexible body is built here without the code under test: pseudo-random
//! node coordinates x̄, a random SPD scalar mass M_s, a random mode basis Ψ (3n×3, interleaved),
//! M̄ = M_s ⊗ I₃. Its nodal positions r(q) = Φt r0 + A_bd (x̄ + Ψζ) and the Jacobian L and
//! L̇ q̇ of the reference path (crates/runtime/src/framework, exact by dual numbers; L itself
//! checked here against finite differences of r) give the reference values by brute force: M = Lᵀ M̄ L, f_v = −Lᵀ M̄ L̇ q̇, gravity Lᵀ M̄ Φt g, energies,
//! momenta, marker poses. Rotations, G_b and the exponential map are re-implemented here from
//! docs/theory.md §3.2 so that nothing of `rotation.rs` enters the reference side.
//! Run with `-- --nocapture` to see every measured error.

#![allow(clippy::needless_range_loop)] // brute-force loops are written like the formulas

use flexbody_io::body::FfrfInvariantsData;
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x4, Vector3, Vector4};

use super::{
    rigid_body, BodyConstraintEval, FfrfBody, FfrfData, Formulation, FormulationKind, InitialState,
    InterfaceMarkerData, MarkerSource, ModalDamping, ReducedInertia,
};
use super::{BodyConstraints, BodyMarkers};
use crate::framework::evaluator as ev;
use crate::framework::{ElasticBasis, FloatingFrame, ReferenceMesh};
use crate::marker::{MarkerFrameCache, MarkerJacobian, MarkerKinematics, MarkerSpec};
use std::sync::Arc;

const N_NODES: usize = 7;
const N_MODES: usize = 3;
/// Nodes and weights of the synthetic interface "flange" (Σ w = 1).
const FLANGE_NODES: [usize; 4] = [1, 3, 4, 6];
const FLANGE_WEIGHTS: [f64; 4] = [0.1, 0.4, 0.3, 0.2];

// ---------------------------------------------------------------------------------------------
// Small independent helpers
// ---------------------------------------------------------------------------------------------

/// Fixed-seed linear congruential generator (Knuth's MMIX constants), numbers in [−1, 1).
pub(super) struct Lcg(pub(super) u64);

impl Lcg {
    pub(super) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Prints a measured error and fails if it exceeds the tolerance (NaN fails too).
pub(super) fn report(what: &str, err: f64, tol: f64) {
    println!("{what}: {err:.3e} (tolerance {tol:.0e})");
    assert!(err <= tol, "{what}: error {err:.3e} exceeds {tol:.0e}");
}

/// ‖a − b‖ / ‖b‖ over flat slices.
pub(super) fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n.max(1e-300)).sqrt()
}

/// ‖a − b‖ over flat slices.
fn abs_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn tilde(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// Axial vector of the skew part of s.
fn axial(s: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        s[(2, 1)] - s[(1, 2)],
        s[(0, 2)] - s[(2, 0)],
        s[(1, 0)] - s[(0, 1)],
    ) * 0.5
}

/// A(θ) = (2p_s² − 1) I + 2 p_s p~ + 2 p pᵀ of the normalised θ (docs/theory.md §3.2).
fn rotation(theta: &Vector4<f64>) -> Matrix3<f64> {
    let t = theta.normalize();
    let ps = t[0];
    let p = Vector3::new(t[1], t[2], t[3]);
    Matrix3::identity() * (2.0 * ps * ps - 1.0) + tilde(&p) * (2.0 * ps) + p * p.transpose() * 2.0
}

/// G_b = 2 [−p, p_s I − p~] (linear in θ, docs/theory.md §3.2).
fn g_local(theta: &Vector4<f64>) -> Matrix3x4<f64> {
    let ps = theta[0];
    let p = Vector3::new(theta[1], theta[2], theta[3]);
    let b = (Matrix3::identity() * ps - tilde(&p)) * 2.0;
    let mut g = Matrix3x4::zeros();
    g.set_column(0, &(-p * 2.0));
    for j in 0..3 {
        g.set_column(j + 1, &b.column(j));
    }
    g
}

/// exp(φ~) by Rodrigues' formula.
fn expm(phi: &Vector3<f64>) -> Matrix3<f64> {
    let a = phi.norm();
    if a == 0.0 {
        return Matrix3::identity();
    }
    let k = tilde(&(phi / a));
    Matrix3::identity() + k * a.sin() + k * k * (1.0 - a.cos())
}

fn dmat3(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(3, 3, m.as_slice())
}

fn vec3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn theta_of(q: &DVector<f64>) -> Vector4<f64> {
    Vector4::new(q[3], q[4], q[5], q[6])
}

/// Fourth-order central first derivative at t = 0.
pub(super) fn fd1(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let (a, b, c, d) = (f(-2.0 * h), f(-h), f(h), f(2.0 * h));
    (0..a.len())
        .map(|i| (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h))
        .collect()
}

/// Fourth-order central second derivative at t = 0.
pub(super) fn fd2(f: impl Fn(f64) -> Vec<f64>, h: f64) -> Vec<f64> {
    let (a, b, c, d, e) = (f(-2.0 * h), f(-h), f(0.0), f(h), f(2.0 * h));
    (0..a.len())
        .map(|i| (-a[i] + 16.0 * b[i] - 30.0 * c[i] + 16.0 * d[i] - e[i]) / (12.0 * h * h))
        .collect()
}

/// The curve q(t) = (r0 + t ṙ0, normalize(θ + t θ̇), ζ + t ζ̇): it stays on |θ| = 1 and has
/// q̇(0) = dq for θᵀθ̇ = 0.
fn curve(q: &DVector<f64>, dq: &DVector<f64>, t: f64) -> DVector<f64> {
    let mut c = q + dq * t;
    let th = theta_of(&c).normalize();
    c.rows_mut(3, 4).copy_from(&th);
    c
}

/// dq/dt of [`curve`] at t.
fn curve_rate(q: &DVector<f64>, dq: &DVector<f64>, t: f64) -> DVector<f64> {
    let u = theta_of(q) + theta_of(dq) * t;
    let nu = u.norm();
    let uh = u / nu;
    let td = theta_of(dq);
    let rate = (td - uh * uh.dot(&td)) / nu;
    let mut c = dq.clone();
    c.rows_mut(3, 4).copy_from(&rate);
    c
}

/// Projects the θ part of a direction onto the tangent space of |θ| = 1 at q.
fn tangent(q: &DVector<f64>, mut dq: DVector<f64>) -> DVector<f64> {
    let th = theta_of(q);
    let d = theta_of(&dq);
    let d = d - th * th.dot(&d);
    dq.rows_mut(3, 4).copy_from(&d);
    dq
}

// ---------------------------------------------------------------------------------------------
// The synthetic body and its brute-force kinematics
// ---------------------------------------------------------------------------------------------

/// n nodes x̄, scalar mass M_s (n×n, SPD), modes Ψ (3n×m, interleaved).
#[derive(Clone)]
pub(super) struct Cloud {
    pub(super) x: Vec<Vector3<f64>>,
    pub(super) ms: DMatrix<f64>,
    pub(super) psi: DMatrix<f64>,
}

impl Cloud {
    pub(super) fn new() -> Cloud {
        let mut rng = Lcg(0x5eed_f1e7);
        let n = N_NODES;
        let x = (0..n)
            .map(|_| {
                Vector3::new(
                    0.3 + 0.8 * rng.next(),
                    -0.2 + 0.5 * rng.next(),
                    0.1 + 0.3 * rng.next(),
                )
            })
            .collect();
        let b = DMatrix::from_fn(n, n, |_, _| rng.next());
        let ms = (&b * b.transpose()) * 0.2 + DMatrix::identity(n, n) * 0.5;
        let psi = DMatrix::from_fn(3 * n, N_MODES, |_, _| 0.6 * rng.next());
        Cloud { x, ms, psi }
    }

    pub(super) fn n(&self) -> usize {
        self.x.len()
    }

    pub(super) fn n_modes(&self) -> usize {
        self.psi.ncols()
    }

    /// The same body with only its first k modes.
    fn truncated(&self, k: usize) -> Cloud {
        Cloud {
            psi: self.psi.columns(0, k).into_owned(),
            ..self.clone()
        }
    }

    /// The same body without modes (rigid).
    fn rigid(&self) -> Cloud {
        self.truncated(0)
    }

    /// M̄ = M_s ⊗ I₃.
    pub(super) fn mbar(&self) -> DMatrix<f64> {
        let n = self.n();
        DMatrix::from_fn(3 * n, 3 * n, |r, c| {
            if r % 3 == c % 3 {
                self.ms[(r / 3, c / 3)]
            } else {
                0.0
            }
        })
    }

    /// Φt = 1 ⊗ I₃ (3n×3).
    fn phit(&self) -> DMatrix<f64> {
        DMatrix::from_fn(3 * self.n(), 3, |r, c| if r % 3 == c { 1.0 } else { 0.0 })
    }

    /// Stacked x̄~ (3n×3).
    fn xbar_tilde(&self) -> DMatrix<f64> {
        let mut t = DMatrix::zeros(3 * self.n(), 3);
        for (i, x) in self.x.iter().enumerate() {
            t.view_mut((3 * i, 0), (3, 3)).copy_from(&tilde(x));
        }
        t
    }

    fn psi_rows(&self, i: usize) -> DMatrix<f64> {
        self.psi.rows(3 * i, 3).into_owned()
    }

    /// Deformed body-frame position p_i = x̄_i + Ψ_i ζ.
    pub(super) fn local(&self, i: usize, zeta: &[f64]) -> Vector3<f64> {
        let mut p = self.x[i];
        for (j, z) in zeta.iter().enumerate() {
            for a in 0..3 {
                p[a] += self.psi[(3 * i + a, j)] * z;
            }
        }
        p
    }

    /// r(q) = Φt r0 + A_bd (x̄ + Ψ ζ) (3n).
    fn positions(&self, q: &DVector<f64>) -> DVector<f64> {
        let a = rotation(&theta_of(q));
        let r0 = vec3(&q.as_slice()[0..3]);
        let zeta = &q.as_slice()[7..];
        let mut r = DVector::zeros(3 * self.n());
        for i in 0..self.n() {
            r.rows_mut(3 * i, 3)
                .copy_from(&(r0 + a * self.local(i, zeta)));
        }
        r
    }

    /// The reference path's kinematics of the cloud (crates/runtime/src/framework, written
    /// independently of the body): r = Φt r0 + A_bd (x̄ + Ψ ζ) on the same M_s.
    fn reference(&self) -> FloatingFrame {
        let n = self.n();
        let mesh = ReferenceMesh {
            nodes: self.x.iter().map(|x| [x[0], x[1], x[2]]).collect(),
            mass_scalar: self.ms.clone(),
            stiffness: DMatrix::zeros(3 * n, 3 * n),
            interfaces: Vec::new(),
            modes: Some(self.psi.clone()),
            gcms_fields: None,
            frame_origin: [0.0; 3],
        };
        FloatingFrame::new(Arc::new(mesh), ElasticBasis::Modes(self.psi.clone()), None)
    }

    /// L = ∂r/∂q (3n × (7+m)) of the reference path (exact, by dual numbers).
    fn jacobian(&self, q: &DVector<f64>) -> DMatrix<f64> {
        ev::position_jacobian(&self.reference(), q.as_slice())
    }

    /// M_ΨΨ = Ψᵀ M̄ Ψ.
    fn modal_mass(&self) -> DMatrix<f64> {
        self.psi.transpose() * self.mbar() * &self.psi
    }

    /// M_ΦtΨ = Φtᵀ M̄ Ψ (3×m).
    fn phit_psi(&self) -> DMatrix<f64> {
        self.phit().transpose() * self.mbar() * &self.psi
    }

    /// Total mass, centre of mass and inertia about the centre of mass, brute force.
    fn rigid_properties(&self) -> (f64, Vector3<f64>, Matrix3<f64>) {
        let n = self.n();
        let mut mass = 0.0;
        let mut first = Vector3::zeros();
        for i in 0..n {
            for j in 0..n {
                mass += self.ms[(i, j)];
                first += self.x[j] * self.ms[(i, j)];
            }
        }
        let chi = first / mass;
        let mut inertia = Matrix3::zeros();
        for i in 0..n {
            for j in 0..n {
                let ti = tilde(&(self.x[i] - chi));
                let tj = tilde(&(self.x[j] - chi));
                inertia += ti.transpose() * tj * self.ms[(i, j)];
            }
        }
        (mass, chi, inertia)
    }

    /// The invariants by direct loops, in the layout of `FfrfInvariantsData`.
    pub(super) fn invariants(&self) -> FfrfInvariantsData {
        let n = self.n();
        let m = self.n_modes();
        let ms = &self.ms;
        let psi = &self.psi;
        let mut mass = 0.0;
        let mut first_moment = vec![0.0; 3];
        let mut second_moment = vec![0.0; 9];
        let mut phit_psi = vec![0.0; 3 * m];
        let mut x_psi = vec![0.0; 9 * m];
        let mut psi_psi = vec![0.0; 9 * m * m];
        for i in 0..n {
            for k in 0..n {
                let w = ms[(i, k)];
                mass += w;
                for a in 0..3 {
                    first_moment[a] += w * self.x[k][a];
                    for b in 0..3 {
                        second_moment[3 * a + b] += self.x[i][a] * w * self.x[k][b];
                    }
                    for j in 0..m {
                        phit_psi[a * m + j] += w * psi[(3 * k + a, j)];
                        for b in 0..3 {
                            x_psi[(3 * a + b) * m + j] += self.x[i][a] * w * psi[(3 * k + b, j)];
                            for l in 0..m {
                                psi_psi[((3 * a + b) * m + j) * m + l] +=
                                    psi[(3 * i + a, j)] * w * psi[(3 * k + b, l)];
                            }
                        }
                    }
                }
            }
        }
        let xt = self.xbar_tilde();
        let theta = xt.transpose() * self.mbar() * &xt;
        let mut inertia = vec![0.0; 9];
        for a in 0..3 {
            for b in 0..3 {
                inertia[3 * a + b] = theta[(a, b)];
            }
        }
        FfrfInvariantsData {
            m,
            mass,
            first_moment,
            second_moment,
            inertia,
            phit_psi,
            x_psi,
            psi_psi,
            frame_origin: [0.0; 3],
        }
    }

    /// The interface "flange" from the definition in ffrf.rs: s = Σ wᵢ x̄ᵢ, Ψ_p = Σ wᵢ Ψᵢ,
    /// T = W⁻¹ Σ wᵢ dᵢ~ Ψᵢ with dᵢ = x̄ᵢ − s, W = Σ wᵢ (|dᵢ|² I − dᵢ dᵢᵀ).
    fn flange(&self) -> InterfaceMarkerData {
        let m = self.n_modes();
        let mut s = Vector3::zeros();
        for (&i, &w) in FLANGE_NODES.iter().zip(&FLANGE_WEIGHTS) {
            s += self.x[i] * w;
        }
        let mut translation = DMatrix::zeros(3, m);
        let mut moment = DMatrix::zeros(3, m);
        let mut wmat = Matrix3::zeros();
        for (&i, &w) in FLANGE_NODES.iter().zip(&FLANGE_WEIGHTS) {
            let rows = self.psi_rows(i);
            let d = self.x[i] - s;
            translation += &rows * w;
            moment += dmat3(&tilde(&d)) * &rows * w;
            wmat += (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * w;
        }
        let winv = wmat.try_inverse().expect("flange nodes are not collinear");
        InterfaceMarkerData {
            point: s,
            translation_modes: translation,
            rotation_modes: dmat3(&winv) * moment,
        }
    }
}

/// Node and interface data of the synthetic body (the test's [`MarkerSource`]).
struct Source {
    cloud: Cloud,
    flange: InterfaceMarkerData,
}

impl MarkerSource for Source {
    fn node(&self, index: usize) -> Result<(Vector3<f64>, DMatrix<f64>), String> {
        if index >= self.cloud.n() {
            return Err(format!(
                "node {index} does not exist (the body has {} nodes)",
                self.cloud.n()
            ));
        }
        Ok((self.cloud.x[index], self.cloud.psi_rows(index)))
    }

    fn interface(&self, name: &str) -> Result<InterfaceMarkerData, String> {
        if name == "flange" {
            Ok(self.flange.clone())
        } else {
            Err(format!("no interface '{name}'; the body has: flange"))
        }
    }
}

/// A reduced FFRF body of the first `cloud.n_modes()` modes of `data`.
pub(super) fn body(
    cloud: &Cloud,
    data: &FfrfInvariantsData,
    stiffness: DMatrix<f64>,
    damping: ModalDamping,
) -> FfrfBody {
    let k = cloud.n_modes();
    let source = Source {
        cloud: cloud.clone(),
        flange: cloud.flange(),
    };
    FfrfBody::new(
        "probe",
        FfrfData {
            inertia: ReducedInertia::from_data(data, k),
            stiffness,
            damping,
        },
        &InitialState::default(),
        Some(Box::new(source)),
    )
    .expect("the synthetic body is valid")
}

/// A random SPD m×m stiffness.
pub(super) fn random_stiffness(m: usize, seed: u64) -> DMatrix<f64> {
    let mut rng = Lcg(seed);
    let b = DMatrix::from_fn(m, m, |_, _| rng.next());
    (&b * b.transpose()) * 30.0 + DMatrix::identity(m, m) * 20.0
}

/// A state (q, q̇) with |θ| = 1, θᵀθ̇ = 0.
pub(super) fn state(m: usize, seed: u64) -> (DVector<f64>, DVector<f64>) {
    let mut rng = Lcg(seed);
    let mut q = DVector::from_fn(7 + m, |_, _| rng.next());
    let th = theta_of(&q).normalize();
    q.rows_mut(3, 4).copy_from(&th);
    for j in 0..m {
        q[7 + j] *= 0.3;
    }
    let mut v = DVector::from_fn(7 + m, |_, _| rng.next());
    v = tangent(&q, v);
    (q, v)
}

/// Tangent directions: r0 axes, three θ directions ⊥ θ, ζ axes and one mixed direction.
fn directions(q: &DVector<f64>) -> Vec<DVector<f64>> {
    let n = q.len();
    let mut out = Vec::new();
    for k in (0..3).chain(7..n) {
        let mut e = DVector::zeros(n);
        e[k] = 1.0;
        out.push(e);
    }
    let mut rng = Lcg(99);
    for _ in 0..3 {
        let mut e = DVector::zeros(n);
        for k in 3..7 {
            e[k] = rng.next();
        }
        out.push(tangent(q, e));
    }
    out.push(tangent(q, DVector::from_fn(n, |_, _| rng.next())));
    out
}

fn forces(b: &FfrfBody, q: &DVector<f64>, v: &DVector<f64>, g: &Vector3<f64>) -> DVector<f64> {
    let mut out = vec![0.0; q.len()];
    b.forces(q.as_slice(), v.as_slice(), g, &mut out);
    DVector::from_vec(out)
}

fn mass_of(b: &FfrfBody, q: &DVector<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(q.len(), q.len());
    b.mass(q.as_slice(), &mut out);
    out
}

/// −Lᵀ M̄ L̇ q̇ with L and L̇ q̇ = r''[q̇, q̇] of the reference path (exact; θᵀθ̇ = 0).
fn brute_quadratic_velocity(cloud: &Cloud, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    let l = cloud.jacobian(q);
    let ldot_v = ev::convective(&cloud.reference(), q.as_slice(), v.as_slice());
    -(l.transpose() * cloud.mbar() * DVector::from_vec(ldot_v))
}

// ---------------------------------------------------------------------------------------------
// 0. The reference Jacobian and the invariant layout
// ---------------------------------------------------------------------------------------------

#[test]
fn reference_jacobian_matches_finite_differences_of_positions() {
    let cloud = Cloud::new();
    let (q, _) = state(N_MODES, 1);
    let l = cloud.jacobian(&q);
    let mut worst: f64 = 0.0;
    for d in directions(&q) {
        let fd = fd1(
            |t| cloud.positions(&curve(&q, &d, t)).as_slice().to_vec(),
            1e-3,
        );
        worst = worst.max(rel(&fd, (&l * &d).as_slice()));
    }
    report(
        "0. L = ∂r/∂q vs central FD of r(q), tangent directions (rel)",
        worst,
        1e-10,
    );
}

#[test]
fn undeformed_inertia_matches_stored_tensor() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let ri = ReducedInertia::from_data(&data, N_MODES);
    let err = rel(
        ri.inertia_undeformed().transpose().as_slice(),
        &data.inertia,
    );
    report("0. Θ from second moments vs x̄~ᵀ M̄ x̄~ (rel)", err, 1e-13);
    let (_, chi, theta_com) = cloud.rigid_properties();
    let err = rel(ri.inertia_about_com().as_slice(), theta_com.as_slice());
    report("0. inertia_about_com vs brute force (rel)", err, 1e-13);
    let err = (ri.first_moment / ri.mass - chi).norm() / chi.norm();
    report("0. centre of mass (rel)", err, 1e-14);
    let err = rel(ri.modal_mass().as_slice(), cloud.modal_mass().as_slice());
    report("0. modal_mass vs Ψᵀ M̄ Ψ (rel)", err, 1e-13);
}

// ---------------------------------------------------------------------------------------------
// 1.–5. Mass, quadratic velocity, gravity, elastic and damping rows, tangent
// ---------------------------------------------------------------------------------------------

/// The matrix-free M(q) a and the fused M(q) a − f equal the assembled mass matrix times a, and
/// that minus the forces.
#[test]
fn matrix_free_mass_times_and_residual_equal_the_assembled_matrix() {
    let full = Cloud::new();
    let data = full.invariants();
    let dampings = [
        ModalDamping::None,
        ModalDamping::Rayleigh {
            alpha: 0.3,
            beta: 2e-3,
        },
    ];
    for (k, damping) in [N_MODES, 2, 0]
        .into_iter()
        .flat_map(|k| dampings.iter().map(move |d| (k, d.clone())))
    {
        let cloud = full.truncated(k);
        let b = body(&cloud, &data, random_stiffness(k, 7), damping);
        for seed in [4, 5] {
            let (q, v) = state(k, seed);
            let mut rng = Lcg(seed + 100);
            let a = DVector::from_fn(7 + k, |_, _| rng.next());
            let m = mass_of(&b, &q);
            let expected = &m * &a;
            let mut got = vec![0.0; 7 + k];
            b.mass_times(q.as_slice(), a.as_slice(), &mut got);
            report(
                &format!("M(q) a matrix-free vs assembled, m = {k}, state {seed} (rel)"),
                rel(&got, expected.as_slice()),
                1e-13,
            );
            let g = Vector3::new(0.3, -9.81, 1.2);
            let mut f = vec![0.0; 7 + k];
            b.forces(q.as_slice(), v.as_slice(), &g, &mut f);
            let expected = &expected - DVector::from_vec(f);
            let mut got = vec![0.0; 7 + k];
            b.dynamic_residual(q.as_slice(), v.as_slice(), a.as_slice(), &g, &mut got);
            report(
                &format!("M(q) a − f fused vs separate, m = {k}, state {seed} (rel)"),
                rel(&got, expected.as_slice()),
                1e-13,
            );
        }
    }
}

#[test]
fn mass_matrix_equals_brute_force_full_and_truncated() {
    let full = Cloud::new();
    let data = full.invariants();
    for k in [N_MODES, 2] {
        let cloud = full.truncated(k);
        let b = body(&cloud, &data, random_stiffness(k, 5), ModalDamping::None);
        for seed in [1, 2, 3] {
            let (q, _) = state(k, seed);
            let l = cloud.jacobian(&q);
            let brute = l.transpose() * cloud.mbar() * &l;
            let err = rel(mass_of(&b, &q).as_slice(), brute.as_slice());
            report(
                &format!("1. M(q) vs Lᵀ M̄ L, m = {k}, state {seed} (rel)"),
                err,
                1e-12,
            );
        }
    }
}

#[test]
fn quadratic_velocity_equals_brute_force() {
    let full = Cloud::new();
    let data = full.invariants();
    for k in [N_MODES, 2] {
        let cloud = full.truncated(k);
        let b = body(&cloud, &data, DMatrix::zeros(k, k), ModalDamping::None);
        for seed in [1, 2, 3] {
            let (q, v) = state(k, seed);
            let brute = brute_quadratic_velocity(&cloud, &q, &v);
            let f = forces(&b, &q, &v, &Vector3::zeros());
            let err = rel(f.as_slice(), brute.as_slice());
            report(
                &format!("2. f_v vs −Lᵀ M̄ L̇ q̇, m = {k}, state {seed} (rel)"),
                err,
                1e-12,
            );
        }
    }
}

#[test]
fn gravity_load_is_exact_and_frame_only_variant_drops_modal_part() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mut b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::Rayleigh {
            alpha: 0.3,
            beta: 0.01,
        },
    );
    let g = Vector3::new(0.4, -9.81, 1.3);
    let (q, v) = state(N_MODES, 4);
    let l = cloud.jacobian(&q);
    let brute =
        l.transpose() * cloud.mbar() * cloud.phit() * DVector::from_column_slice(g.as_slice());
    let exact = forces(&b, &q, &v, &g) - forces(&b, &q, &v, &Vector3::zeros());
    report(
        "3. gravity load vs Lᵀ M̄ Φt g (rel)",
        rel(exact.as_slice(), brute.as_slice()),
        1e-12,
    );

    b.set_frame_only_gravity(true);
    let approx = forces(&b, &q, &v, &g) - forces(&b, &q, &v, &Vector3::zeros());
    let th = theta_of(&q);
    let a = rotation(&th);
    let zeta = DVector::from_column_slice(&q.as_slice()[7..]);
    let modal_moment = vec3((cloud.phit_psi() * zeta).as_slice());
    let rot_diff = g_local(&th).transpose() * modal_moment.cross(&(a.transpose() * g));
    let mut expected = DVector::zeros(q.len());
    expected.rows_mut(3, 4).copy_from(&rot_diff);
    let err = abs_err((&exact - &approx).as_slice(), expected.as_slice()) / expected.norm();
    report(
        "3. exact − frame-only gravity vs G_bᵀ (M_ΦtΨ ζ)~ Aᵀ g (rel)",
        err,
        1e-12,
    );
}

/// An M-orthonormal basis Φ (Φᵀ M Φ = I) by Gram–Schmidt of pseudo-random vectors.
fn m_orthonormal(mass: &DMatrix<f64>, seed: u64) -> DMatrix<f64> {
    let m = mass.nrows();
    let mut rng = Lcg(seed);
    let mut phi = DMatrix::from_fn(m, m, |_, _| rng.next());
    for i in 0..m {
        for j in 0..i {
            let pj = phi.column(j).into_owned();
            let c = (phi.column(i).transpose() * mass * &pj)[(0, 0)];
            let new = phi.column(i) - pj * c;
            phi.set_column(i, &new);
        }
        let ci = phi.column(i).into_owned();
        let norm = (ci.transpose() * mass * &ci)[(0, 0)].sqrt();
        phi.set_column(i, &(ci / norm));
    }
    phi
}

#[test]
fn elastic_and_damping_rows() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mm = cloud.modal_mass();
    // K with known eigenpairs (ω_i², φ_i) of (K, M): K = M Φ Ω² Φᵀ M with Φᵀ M Φ = I.
    let phi = m_orthonormal(&mm, 17);
    let omega = [3.0, 7.0, 11.0];
    let om2 = DMatrix::from_diagonal(&DVector::from_iterator(3, omega.iter().map(|w| w * w)));
    let k = &mm * &phi * om2 * phi.transpose() * &mm;
    let (q, v) = state(N_MODES, 6);
    let zeta = DVector::from_column_slice(&q.as_slice()[7..]);
    let zeta_dot = DVector::from_column_slice(&v.as_slice()[7..]);
    let free = body(&cloud, &data, DMatrix::zeros(3, 3), ModalDamping::None);
    let f_free = forces(&free, &q, &v, &Vector3::zeros());

    let (alpha, beta) = (0.7, 0.004);
    let ratios = [0.02, 0.05, 0.2];
    let cases: Vec<(&str, ModalDamping, DMatrix<f64>, Vec<f64>)> = vec![
        (
            "none",
            ModalDamping::None,
            DMatrix::zeros(3, 3),
            vec![0.0; 3],
        ),
        (
            "Rayleigh",
            ModalDamping::Rayleigh { alpha, beta },
            &mm * alpha + &k * beta,
            omega
                .iter()
                .map(|w| alpha / (2.0 * w) + beta * w / 2.0)
                .collect(),
        ),
        (
            "one ratio",
            ModalDamping::Ratios(vec![0.05]),
            {
                let d = DMatrix::from_diagonal(&DVector::from_iterator(
                    3,
                    omega.iter().map(|w| 0.1 * w),
                ));
                &mm * &phi * d * phi.transpose() * &mm
            },
            vec![0.05; 3],
        ),
        (
            "ratio per mode (ascending ω)",
            ModalDamping::Ratios(ratios.to_vec()),
            {
                let d = DMatrix::from_diagonal(&DVector::from_iterator(
                    3,
                    omega.iter().zip(&ratios).map(|(w, x)| 2.0 * x * w),
                ));
                &mm * &phi * d * phi.transpose() * &mm
            },
            ratios.to_vec(),
        ),
    ];
    for (name, damping, d_expected, xi) in cases {
        let d = damping.matrix(&mm, &k).expect("valid damping");
        let modal = phi.transpose() * &d * &phi;
        let target = DMatrix::from_diagonal(&DVector::from_iterator(
            3,
            omega.iter().zip(&xi).map(|(w, x)| 2.0 * x * w),
        ));
        let err = abs_err(modal.as_slice(), target.as_slice()) / target.norm().max(1.0);
        let effective: Vec<f64> = (0..3).map(|i| modal[(i, i)] / (2.0 * omega[i])).collect();
        println!(
            "4. {name}: effective ξ of the eigenmodes ω = {omega:?}: {effective:?}, wanted {xi:?}"
        );
        report(&format!("4. {name}: Φᵀ D Φ vs diag(2ξω) (rel)"), err, 1e-10);
        let b = body(&cloud, &data, k.clone(), damping);
        let diff = forces(&b, &q, &v, &Vector3::zeros()) - &f_free;
        let mut expected = DVector::zeros(q.len());
        expected
            .rows_mut(7, 3)
            .copy_from(&(-(&k * &zeta) - &d_expected * &zeta_dot));
        let err = rel(diff.as_slice(), expected.as_slice());
        report(
            &format!("4. {name}: elastic/damping rows vs −Kζ − Dζ̇ (rel)"),
            err,
            1e-10,
        );
    }
    // Bad damping input is an error, not a panic.
    assert!(ModalDamping::Ratios(vec![0.1, 0.2])
        .matrix(&mm, &k)
        .is_err());
    assert!(ModalDamping::Ratios(vec![-0.1]).matrix(&mm, &k).is_err());
    assert!(ModalDamping::Rayleigh {
        alpha: f64::NAN,
        beta: 0.0
    }
    .matrix(&mm, &k)
    .is_err());
}

#[test]
fn tangent_damping_is_velocity_derivative_and_stiffness_is_k() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let k = random_stiffness(N_MODES, 8);
    let damping = ModalDamping::Rayleigh {
        alpha: 0.4,
        beta: 0.02,
    };
    let b = body(&cloud, &data, k.clone(), damping.clone());
    let d = damping.matrix(&cloud.modal_mass(), &k).unwrap();
    let undamped = body(&cloud, &data, k.clone(), ModalDamping::None);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let n = 7 + N_MODES;
    for seed in [1, 2] {
        let (q, v) = state(N_MODES, seed);
        let mut kt = DMatrix::zeros(n, n);
        let mut ct = DMatrix::zeros(n, n);
        b.tangent(q.as_slice(), v.as_slice(), &mut kt, &mut ct);
        let mut fd = DMatrix::zeros(n, n);
        for j in 0..n {
            let col = fd1(
                |t| {
                    let mut vt = v.clone();
                    vt[j] += t;
                    forces(&b, &q, &vt, &g).as_slice().to_vec()
                },
                1e-3,
            );
            for i in 0..n {
                fd[(i, j)] = -col[i];
            }
        }
        report(
            &format!("5. tangent damping vs −∂f/∂q̇ FD, state {seed} (rel)"),
            rel(ct.as_slice(), fd.as_slice()),
            1e-7,
        );
        let mut expected = DMatrix::zeros(n, n);
        expected.view_mut((7, 7), (3, 3)).copy_from(&k);
        report(
            &format!("5. tangent stiffness vs [0, 0; 0, K], state {seed} (rel)"),
            rel(kt.as_slice(), expected.as_slice()),
            1e-15,
        );
        // The modal damping enters the ζζ block as D exactly.
        let mut kt0 = DMatrix::zeros(n, n);
        let mut ct0 = DMatrix::zeros(n, n);
        undamped.tangent(q.as_slice(), v.as_slice(), &mut kt0, &mut ct0);
        let mut d_full = DMatrix::zeros(n, n);
        d_full.view_mut((7, 7), (3, 3)).copy_from(&d);
        report(
            &format!("5. tangent damping − undamped tangent vs [0, 0; 0, D], state {seed} (rel)"),
            rel((&ct - &ct0).as_slice(), d_full.as_slice()),
            1e-13,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 6.–7. Markers
// ---------------------------------------------------------------------------------------------

/// The three marker kinds under test.
#[derive(Clone)]
enum Probe {
    Frame(Vector3<f64>, Matrix3<f64>),
    Node(usize),
    Flange,
}

impl Probe {
    fn all() -> Vec<(&'static str, Probe)> {
        vec![
            (
                "frame",
                Probe::Frame(
                    Vector3::new(0.2, -0.4, 0.3),
                    expm(&Vector3::new(0.3, 0.5, -0.2)),
                ),
            ),
            ("node 5", Probe::Node(5)),
            ("interface", Probe::Flange),
        ]
    }

    fn spec(&self) -> MarkerSpec {
        match self {
            Probe::Frame(p, r) => MarkerSpec::Frame {
                point: *p,
                orientation: *r,
            },
            Probe::Node(i) => MarkerSpec::Node(*i),
            Probe::Flange => MarkerSpec::Interface("flange".to_string()),
        }
    }

    /// Brute-force global position and orientation of the marker at q.
    fn pose(&self, cloud: &Cloud, q: &DVector<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        let a = rotation(&theta_of(q));
        let r = cloud.positions(q);
        match self {
            Probe::Frame(p, rm) => (vec3(q.as_slice()) + a * p, a * rm),
            Probe::Node(i) => (vec3(&r.as_slice()[3 * i..]), a),
            Probe::Flange => {
                let mut p = Vector3::zeros();
                for (&i, &w) in FLANGE_NODES.iter().zip(&FLANGE_WEIGHTS) {
                    p += vec3(&r.as_slice()[3 * i..]) * w;
                }
                let t = cloud.flange().rotation_modes;
                let zeta = DVector::from_column_slice(&q.as_slice()[7..]);
                let phi = vec3((t * zeta).as_slice());
                (p, a * expm(&phi))
            }
        }
    }
}

fn marker_eval(
    b: &FfrfBody,
    id: usize,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (MarkerKinematics, MarkerJacobian) {
    let mut kin = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    let mut jac = MarkerJacobian::zeros(q.len());
    b.marker(id, q.as_slice(), v.as_slice(), &mut kin, &mut jac);
    (kin, jac)
}

/// Global angular velocity of R(t) at t = 0 from ω~ = Ṙ Rᵀ (Ṙ by central differences), and
/// the size of the symmetric part of Ṙ Rᵀ (must vanish).
fn angular_rate(r: impl Fn(f64) -> Matrix3<f64>, h: f64) -> (Vector3<f64>, f64) {
    let rd = fd1(|t| r(t).as_slice().to_vec(), h);
    let s = Matrix3::from_column_slice(&rd) * r(0.0).transpose();
    (axial(&s), (s + s.transpose()).norm())
}

#[test]
fn the_flange_rotation_modes_are_exact_for_rigid_motions() {
    // Self-check of the test's own interface definition: a mode that moves the nodes
    // rigidly by a small rotation φ and translation c gives T ψ = φ, Ψ_p ψ = c + φ × s.
    let mut cloud = Cloud::new().truncated(1);
    let phi = Vector3::new(0.3, -0.2, 0.5);
    let c = Vector3::new(0.1, 0.7, -0.4);
    for i in 0..cloud.n() {
        let u = c + phi.cross(&cloud.x[i]);
        for a in 0..3 {
            cloud.psi[(3 * i + a, 0)] = u[a];
        }
    }
    let f = cloud.flange();
    let t = vec3(f.rotation_modes.as_slice());
    report(
        "6. own interface definition: T ψ_rigid vs φ (abs)",
        (t - phi).norm(),
        1e-14,
    );
    let tr = vec3(f.translation_modes.as_slice());
    report(
        "6. own interface definition: Ψ_p ψ_rigid vs c + φ × s (abs)",
        (tr - c - phi.cross(&f.point)).norm(),
        1e-14,
    );
}

#[test]
fn marker_kinematics_each_kind() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mut b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::None,
    );
    let (q, v) = state(N_MODES, 11);
    let th = theta_of(&q);
    let a = rotation(&th);
    for (name, probe) in Probe::all() {
        let id = b.add_marker(&probe.spec()).expect("marker exists");
        let (kin, jac) = marker_eval(&b, id, &q, &v);
        let (p, r) = probe.pose(&cloud, &q);
        report(
            &format!("6. {name}: position (rel)"),
            rel(kin.position.as_slice(), p.as_slice()),
            1e-14,
        );
        report(
            &format!("6. {name}: rotation (abs)"),
            abs_err(kin.rotation.as_slice(), r.as_slice()),
            1e-14,
        );

        // Velocities: Jacobian products and derivatives along the motion.
        let jp_v = &jac.position * &v;
        let jr_v = &jac.rotation * &v;
        report(
            &format!("6. {name}: velocity vs Jp q̇ (rel)"),
            rel(kin.velocity.as_slice(), jp_v.as_slice()),
            1e-14,
        );
        report(
            &format!("6. {name}: angular velocity vs Jr q̇ (rel)"),
            rel(kin.angular_velocity.as_slice(), jr_v.as_slice()),
            1e-14,
        );
        let vel_fd = fd1(
            |t| probe.pose(&cloud, &curve(&q, &v, t)).0.as_slice().to_vec(),
            1e-3,
        );
        report(
            &format!("6. {name}: velocity vs FD of position (rel)"),
            rel(kin.velocity.as_slice(), &vel_fd),
            1e-10,
        );
        let (w_fd, sym) = angular_rate(|t| probe.pose(&cloud, &curve(&q, &v, t)).1, 1e-3);
        report(
            &format!("6. {name}: ω~ vs Ṙ Rᵀ by FD (rel)"),
            rel(kin.angular_velocity.as_slice(), w_fd.as_slice()),
            1e-10,
        );
        assert!(sym < 1e-10, "Ṙ Rᵀ not skew: {sym}");

        // Jacobians against finite differences along tangent directions.
        let (mut ep, mut er): (f64, f64) = (0.0, 0.0);
        for d in directions(&q) {
            let pos_fd = fd1(
                |t| probe.pose(&cloud, &curve(&q, &d, t)).0.as_slice().to_vec(),
                1e-3,
            );
            ep = ep.max(abs_err((&jac.position * &d).as_slice(), &pos_fd) / d.norm());
            let (rot_fd, _) = angular_rate(|t| probe.pose(&cloud, &curve(&q, &d, t)).1, 1e-3);
            er = er.max(abs_err((&jac.rotation * &d).as_slice(), rot_fd.as_slice()) / d.norm());
        }
        report(
            &format!("6. {name}: Jp vs FD of position, tangent directions (abs per unit δq)"),
            ep,
            1e-10,
        );
        report(
            &format!("6. {name}: Jr vs δR Rᵀ by FD, tangent directions (abs per unit δq)"),
            er,
            1e-10,
        );

        // Convective accelerations along θ(t) = normalize(θ0 + θ̇ t), ζ(t) = ζ0 + ζ̇ t,
        // r0(t) = r0 + ṙ0 t. This curve passes through q with velocity q̇ and stays on
        // |θ| = 1 (so A is a rotation all along it); its acceleration is q̈ = [0, −|θ̇|² θ0, 0],
        // and θ0 is annihilated by both Jacobians (G_b θ = 0). Hence Jp q̈ = Jr q̈ = 0 and the
        // second derivative of the position (the derivative of ω) along this curve is exactly
        // the convective part γ_p = p̈ − Jp q̈ (γ_θ = ω̇ − Jr q̈).
        let qdd = {
            let q2 = fd2(|t| curve(&q, &v, t).as_slice().to_vec(), 1e-3);
            DVector::from_vec(q2)
        };
        let leak = (&jac.position * &qdd).norm() + (&jac.rotation * &qdd).norm();
        report(
            &format!("6. {name}: Jp q̈ + Jr q̈ along the curve (abs, must vanish)"),
            leak,
            1e-8,
        );
        let acc_fd = fd2(
            |t| probe.pose(&cloud, &curve(&q, &v, t)).0.as_slice().to_vec(),
            2e-3,
        );
        report(
            &format!("6. {name}: convective acceleration vs p̈ by FD (rel)"),
            rel(kin.acceleration_convective.as_slice(), &acc_fd),
            1e-7,
        );
        let alpha_fd = fd1(
            |s| {
                angular_rate(|t| probe.pose(&cloud, &curve(&q, &v, s + t)).1, 1e-3)
                    .0
                    .as_slice()
                    .to_vec()
            },
            5e-3,
        );
        let scale = alpha_fd.iter().map(|x| x * x).sum::<f64>().sqrt().max(1.0);
        report(
            &format!("6. {name}: convective angular acceleration vs ω̇ by FD (abs / max(|ω̇|, 1))"),
            abs_err(kin.angular_acceleration_convective.as_slice(), &alpha_fd) / scale,
            1e-7,
        );
        // Also at a point of the curve away from q (q̇ taken from the curve).
        let (q1, v1) = (curve(&q, &v, 0.3), curve_rate(&q, &v, 0.3));
        let (kin1, _) = marker_eval(&b, id, &q1, &v1);
        let (w1, _) = angular_rate(|t| probe.pose(&cloud, &curve(&q, &v, 0.3 + t)).1, 1e-3);
        report(
            &format!("6. {name}: ω at a second curve point vs FD (rel)"),
            rel(kin1.angular_velocity.as_slice(), w1.as_slice()),
            1e-10,
        );

        // Local displacement: Aᵀ (p(q) − p(q with ζ = 0)).
        let mut q0 = q.clone();
        q0.rows_mut(7, N_MODES).fill(0.0);
        let u = a.transpose() * (p - probe.pose(&cloud, &q0).0);
        let got = b.marker_local_displacement(id, q.as_slice());
        let err = abs_err(got.as_slice(), u.as_slice()) / u.norm().max(1.0);
        report(
            &format!("6. {name}: marker_local_displacement (rel)"),
            err,
            1e-14,
        );
    }
    // Missing nodes and interfaces are errors naming the body, not panics.
    let e = b
        .add_marker(&MarkerSpec::Node(N_NODES))
        .unwrap_err()
        .to_string();
    assert!(e.contains("probe") && e.contains("node 7"), "{e}");
    let e = b
        .add_marker(&MarkerSpec::Interface("hub".into()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("probe") && e.contains("hub"), "{e}");
}

#[test]
fn marker_load_tangent_each_kind() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mut b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::None,
    );
    let (q, v) = state(N_MODES, 12);
    let n = q.len();
    let force = Vector3::new(3.0, -1.5, 2.2);
    let torque = Vector3::new(-0.7, 1.1, 0.4);
    let load = |b: &FfrfBody, id: usize, q: &DVector<f64>| -> Vec<f64> {
        let (_, jac) = marker_eval(b, id, q, &v);
        (jac.position.transpose() * DVector::from_column_slice(force.as_slice())
            + jac.rotation.transpose() * DVector::from_column_slice(torque.as_slice()))
        .as_slice()
        .to_vec()
    };
    for (name, probe) in Probe::all() {
        let id = b.add_marker(&probe.spec()).unwrap();
        let mut out = DMatrix::zeros(n, n);
        b.marker_load_tangent(id, q.as_slice(), &force, &torque, &mut out);
        let mut worst: f64 = 0.0;
        let mut size: f64 = 0.0;
        for d in directions(&q) {
            let fd = fd1(|t| load(&b, id, &curve(&q, &d, t)), 1e-3);
            let an = &out * &d;
            worst = worst.max(abs_err(an.as_slice(), &fd));
            size = size.max(an.norm());
        }
        report(
            &format!("7. {name}: marker_load_tangent vs FD of Jpᵀ F + Jrᵀ T (abs / max |∂Q δq|)"),
            worst / size,
            1e-9,
        );
    }
}

/// The frame quantities and local positions shared in one [`MarkerFrameCache`] (all markers of
/// the body at one state) give the same numbers as each marker on its own, and the shared force
/// mapping equals J_pᵀ F + J_θᵀ T of the marker Jacobians.
#[test]
fn shared_frame_gives_the_markers_own_numbers() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mut b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::None,
    );
    let (q, v) = state(N_MODES, 13);
    let n = q.len();
    let force = Vector3::new(3.0, -1.5, 2.2);
    let torque = Vector3::new(-0.7, 1.1, 0.4);
    let ids: Vec<usize> = Probe::all()
        .iter()
        .map(|(_, probe)| b.add_marker(&probe.spec()).expect("marker exists"))
        .collect();
    let mut cache = MarkerFrameCache::default();
    let blank = || MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
    for &id in &ids {
        let (mut own, mut shared) = (blank(), blank());
        b.marker_translation(id, q.as_slice(), v.as_slice(), &mut own);
        b.marker_translation_shared(id, q.as_slice(), v.as_slice(), &mut cache, &mut shared);
        assert_eq!(own.position, shared.position, "marker {id}: position");
        assert_eq!(own.velocity, shared.velocity, "marker {id}: velocity");
    }
    for &id in &ids {
        for t in [Vector3::zeros(), torque] {
            let (mut own, mut shared) = (vec![0.0; n], vec![0.0; n]);
            b.add_marker_generalized_force(id, q.as_slice(), &force, &t, &mut own);
            b.add_marker_generalized_force_shared(
                id,
                q.as_slice(),
                &force,
                &t,
                &cache,
                &mut shared,
            );
            assert_eq!(own, shared, "marker {id}: generalized force");
            let (_, jac) = marker_eval(&b, id, &q, &v);
            let by_jacobian = jac.position.transpose()
                * DVector::from_column_slice(force.as_slice())
                + jac.rotation.transpose() * DVector::from_column_slice(t.as_slice());
            let err = abs_err(&shared, by_jacobian.as_slice()) / by_jacobian.norm();
            assert!(err < 1e-14, "marker {id}: Jᵀ(F, T) differs by {err:e}");
        }
    }
}

/// The one-quantity marker outputs (docs/theory.md §16.19) give the numbers of the full
/// marker kinematics bit for bit: the position and the angular velocity of every kind of marker
/// (body-frame point, mesh node, interfaces with translation and rotation maps).
#[test]
fn marker_position_and_angular_velocity_are_the_full_kinematics() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let mut b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::None,
    );
    let ids: Vec<usize> = Probe::all()
        .iter()
        .map(|(_, probe)| b.add_marker(&probe.spec()).expect("marker exists"))
        .collect();
    for seed in [13, 14] {
        let (q, v) = state(N_MODES, seed);
        for &id in &ids {
            let mut full = MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity());
            b.marker_kinematics_only(id, q.as_slice(), v.as_slice(), &mut full);
            let p = b.marker_position(id, q.as_slice(), v.as_slice());
            let w = b.marker_angular_velocity(id, q.as_slice(), v.as_slice());
            assert_eq!(p, full.position, "marker {id}, state {seed}: position");
            assert_eq!(
                w, full.angular_velocity,
                "marker {id}, state {seed}: angular velocity"
            );
            assert!(w.norm() > 0.0, "marker {id}: the state spins");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Energy and momentum
// ---------------------------------------------------------------------------------------------

#[test]
fn energy_and_momentum_equal_nodal_sums() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let k = random_stiffness(N_MODES, 5);
    let b = body(&cloud, &data, k.clone(), ModalDamping::None);
    let g = Vector3::new(0.3, -9.81, 0.8);
    let mbar = cloud.mbar();
    for seed in [1, 2] {
        let (q, v) = state(N_MODES, seed);
        let r = cloud.positions(&q);
        let rdot = cloud.jacobian(&q) * &v;
        let e = b.energy(q.as_slice(), v.as_slice(), &g);
        let kin = 0.5 * rdot.dot(&(&mbar * &rdot));
        report(
            &format!("8. kinetic vs ½ ṙᵀ M̄ ṙ, state {seed} (rel)"),
            (e.kinetic - kin).abs() / kin,
            1e-13,
        );
        let kin_q = 0.5 * v.dot(&(mass_of(&b, &q) * &v));
        report(
            &format!("8. kinetic vs ½ q̇ᵀ M q̇, state {seed} (rel)"),
            (e.kinetic - kin_q).abs() / kin,
            1e-14,
        );
        let zeta = DVector::from_column_slice(&q.as_slice()[7..]);
        let el = 0.5 * zeta.dot(&(&k * &zeta));
        report(
            &format!("8. elastic vs ½ ζᵀ K ζ, state {seed} (rel)"),
            (e.elastic - el).abs() / el,
            1e-14,
        );
        let gv = cloud.phit() * DVector::from_column_slice(g.as_slice());
        let pot = -gv.dot(&(&mbar * &r));
        report(
            &format!("8. gravity potential vs −Σ gᵀ M̄ r, state {seed} (rel)"),
            (e.gravity - pot).abs() / pot.abs(),
            1e-13,
        );

        let (lin, ang) = b.momentum(q.as_slice(), v.as_slice());
        let lin_b = cloud.phit().transpose() * (&mbar * &rdot);
        report(
            &format!("8. linear momentum vs Φtᵀ M̄ ṙ, state {seed} (rel)"),
            rel(lin.as_slice(), lin_b.as_slice()),
            1e-13,
        );
        let mut ang_b = Vector3::zeros();
        for i in 0..cloud.n() {
            for j in 0..cloud.n() {
                let ri = vec3(&r.as_slice()[3 * i..]);
                let vj = vec3(&rdot.as_slice()[3 * j..]);
                ang_b += ri.cross(&vj) * cloud.ms[(i, j)];
            }
        }
        report(
            &format!("8. angular momentum vs Σ M_s,ij rᵢ × ṙⱼ, state {seed} (rel)"),
            rel(ang.as_slice(), ang_b.as_slice()),
            1e-13,
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 9. Rigid bodies
// ---------------------------------------------------------------------------------------------

#[test]
fn rigid_body_equals_point_cloud_without_modes() {
    let cloud = Cloud::new().rigid();
    let (mass, chi, inertia_com) = cloud.rigid_properties();
    let initial = InitialState::default();
    let b = rigid_body("wheel", mass, chi, inertia_com, &initial).expect("valid rigid body");
    assert_eq!(b.kind(), FormulationKind::Rigid);
    assert_eq!(b.n_coordinates(), 7);
    let g = Vector3::new(0.0, -9.81, 0.0);
    for seed in [1, 2, 3] {
        let (q, v) = state(0, seed);
        let l = cloud.jacobian(&q);
        let brute = l.transpose() * cloud.mbar() * &l;
        report(
            &format!("9. rigid M(q) vs point cloud Lᵀ M̄ L, state {seed} (rel)"),
            rel(mass_of(&b, &q).as_slice(), brute.as_slice()),
            1e-12,
        );
        let f_brute = brute_quadratic_velocity(&cloud, &q, &v)
            + l.transpose()
                * cloud.mbar()
                * cloud.phit()
                * DVector::from_column_slice(g.as_slice());
        report(
            &format!("9. rigid f_v + gravity vs point cloud, state {seed} (rel)"),
            rel(forces(&b, &q, &v, &g).as_slice(), f_brute.as_slice()),
            1e-12,
        );
    }
    // Rigid bodies have no nodes or interfaces: an error naming the body.
    let mut b = b;
    let e = b.add_marker(&MarkerSpec::Node(0)).unwrap_err().to_string();
    assert!(e.contains("wheel"), "{e}");
    // Invalid inputs.
    let mut nonsym = inertia_com;
    nonsym[(0, 1)] += 1e-3 * inertia_com.norm();
    let not_pd = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, -0.5));
    let singular = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 0.0));
    for (what, m, i) in [
        ("non-symmetric inertia", mass, nonsym),
        ("indefinite inertia", mass, not_pd),
        ("singular inertia", mass, singular),
        ("zero mass", 0.0, inertia_com),
        ("NaN mass", f64::NAN, inertia_com),
    ] {
        match rigid_body("wheel", m, chi, i, &initial) {
            Ok(_) => panic!("9. {what} was accepted"),
            Err(e) => {
                let e = e.to_string();
                println!("9. {what} rejected: {e}");
                assert!(e.contains("wheel"), "{e}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 10. Euler-parameter constraint; initial state; construction errors
// ---------------------------------------------------------------------------------------------

#[test]
fn euler_parameter_constraint_row() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let b = body(
        &cloud,
        &data,
        random_stiffness(N_MODES, 5),
        ModalDamping::None,
    );
    assert_eq!(b.n_constraints(), 1);
    let (mut q, v) = state(N_MODES, 3);
    // Off the manifold, so that the residual is not trivially zero; q̇ arbitrary.
    for k in 3..7 {
        q[k] *= 1.1;
    }
    let mut v = v;
    v[4] += 0.3;
    let n = q.len();
    let mut out = BodyConstraintEval {
        residual: DVector::zeros(1),
        jacobian: DMatrix::from_element(1, n, 7.0),
        convective: DVector::zeros(1),
    };
    b.constraints(q.as_slice(), v.as_slice(), &mut out);
    let g = |q: &DVector<f64>| theta_of(q).norm_squared() - 1.0;
    report(
        "10. residual vs θᵀθ − 1 (abs)",
        (out.residual[0] - g(&q)).abs(),
        1e-15,
    );
    let mut jac = DMatrix::zeros(1, n);
    for k in 0..4 {
        jac[(0, 3 + k)] = 2.0 * q[3 + k];
    }
    report(
        "10. jacobian vs 2θᵀ (abs)",
        abs_err(out.jacobian.as_slice(), jac.as_slice()),
        1e-15,
    );
    let fd = fd1(|t| vec![g(&(&q + &v * t))], 1e-3);
    report(
        "10. jacobian q̇ vs FD of g along q̇ (abs)",
        ((&out.jacobian * &v)[0] - fd[0]).abs(),
        1e-11,
    );
    // On the straight line q + t q̇ one has q̈ = 0, so g̈ = convective.
    let fd = fd2(|t| vec![g(&(&q + &v * t))], 1e-2);
    let td = theta_of(&v);
    report(
        "10. convective vs 2θ̇ᵀθ̇ (abs)",
        (out.convective[0] - 2.0 * td.norm_squared()).abs(),
        1e-15,
    );
    report(
        "10. convective vs g̈ by FD (abs)",
        (out.convective[0] - fd[0]).abs(),
        1e-9,
    );
}

#[test]
fn initial_state_reproduces_pose_and_velocity() {
    let cloud = Cloud::new();
    let data = cloud.invariants();
    let initial = InitialState {
        position: Vector3::new(1.0, -2.0, 0.5),
        rotation: expm(&Vector3::new(2.1, -0.4, 0.9)),
        velocity: Vector3::new(0.3, 0.2, -0.1),
        angular_velocity: Vector3::new(-1.0, 4.0, 2.5),
        modal: vec![0.01, -0.02, 0.03],
    };
    let b = FfrfBody::new(
        "probe",
        FfrfData {
            inertia: ReducedInertia::from_data(&data, N_MODES),
            stiffness: random_stiffness(N_MODES, 5),
            damping: ModalDamping::None,
        },
        &initial,
        None,
    )
    .unwrap();
    let (q, v) = b.initial_state();
    let th = theta_of(&q);
    report("init: |θ| − 1 (abs)", (th.norm() - 1.0).abs(), 1e-15);
    report(
        "init: A(θ0) vs rotation (abs)",
        abs_err(rotation(&th).as_slice(), initial.rotation.as_slice()),
        1e-14,
    );
    report("init: θᵀθ̇ (abs)", th.dot(&theta_of(&v)).abs(), 1e-15);
    let w = rotation(&th) * g_local(&th) * theta_of(&v);
    report(
        "init: A G_b θ̇0 vs ω (rel)",
        rel(w.as_slice(), initial.angular_velocity.as_slice()),
        1e-14,
    );
    assert_eq!(vec3(q.as_slice()), initial.position);
    assert_eq!(vec3(v.as_slice()), initial.velocity);
    assert_eq!(&q.as_slice()[7..], initial.modal.as_slice());
    assert!(v.as_slice()[7..].iter().all(|x| *x == 0.0));

    // Inconsistent data are errors naming the body.
    let bad = |stiffness: DMatrix<f64>, modal: Vec<f64>| {
        FfrfBody::new(
            "probe",
            FfrfData {
                inertia: ReducedInertia::from_data(&data, N_MODES),
                stiffness,
                damping: ModalDamping::None,
            },
            &InitialState {
                modal,
                ..InitialState::default()
            },
            None,
        )
    };
    assert!(bad(DMatrix::zeros(2, 2), vec![]).is_err());
    assert!(bad(DMatrix::zeros(3, 3), vec![0.0; 2]).is_err());
    let e = bad(DMatrix::zeros(3, 3), vec![0.0; 2])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("probe"), "{e}");
}
