//! The runtime's reduced FFRF mass matrix M(q) and quadratic velocity vector f_v
//! (`ReducedInertia`, docs/theory.md §6.3), built from the invariants `reduce` computes, against
//! brute force with the dense M̄ = M_s ⊗ I₃ and the dense FFRF Jacobian L of a real mesh:
//! M = Lᵀ M̄ L and f_v = −Lᵀ M̄ L̇ q̇ (L̇ by differences and in closed form).

use crate::invariants_support as support;

use faer::Mat;
use flexbody_reduce::invariants::{ffrf_invariants, FfrfInvariants};
use flexbody_reduce::pipeline::ffrf_invariants_data;
use flexbody_runtime::formulation::ReducedInertia;
use nalgebra::{DMatrix, Vector4};
use support::{dense_mbar, jacobian, load, rel, stacked, Rng};

const TOL: f64 = 1e-12;

/// The runtime's inertia of the invariants `inv` (all their modes).
fn inertia(inv: &FfrfInvariants) -> ReducedInertia {
    let data = ffrf_invariants_data(inv);
    ReducedInertia::from_data(&data, inv.phit_psi.ncols())
}

/// The runtime's M(q) ((7+m)², faer).
fn runtime_mass(inv: &FfrfInvariants, q: &[f64]) -> Mat<f64> {
    let ri = inertia(inv);
    let n = q.len();
    let mut out = DMatrix::zeros(n, n);
    let theta = Vector4::new(q[3], q[4], q[5], q[6]);
    ri.mass_matrix(&theta, &ri.deformed(&q[7..]), &mut out, 0);
    Mat::from_fn(n, n, |i, j| out[(i, j)])
}

/// The runtime's f_v = −Lᵀ M̄ L̇ q̇ (7+m).
fn runtime_quadratic_velocity(inv: &FfrfInvariants, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let ri = inertia(inv);
    let mut out = vec![0.0; q.len()];
    let theta = Vector4::new(q[3], q[4], q[5], q[6]);
    let theta_dot = Vector4::new(qd[3], qd[4], qd[5], qd[6]);
    ri.quadratic_velocity(
        &theta,
        &theta_dot,
        &ri.deformed(&q[7..]),
        &qd[7..],
        &mut out,
    );
    out
}

/// hex8 block with the nodes moved off the mesh origin so that no product vanishes by symmetry.
type Sparse = faer::sparse::SparseColMat<usize, f64>;

fn shifted_hex8() -> (Vec<[f64; 3]>, Sparse, Sparse) {
    let (mesh, fe) = load("block_hex8.msh");
    let nodes = mesh
        .nodes
        .iter()
        .map(|x| [x[0] - 0.31, x[1] + 0.07, x[2] - 0.19])
        .collect();
    (nodes, fe.mass_scalar, fe.stiffness)
}

fn random_state(rng: &mut Rng, m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut q = rng.vec(7 + m);
    let nrm = q[3..7].iter().map(|t| t * t).sum::<f64>().sqrt();
    q[3..7].iter_mut().for_each(|t| *t /= nrm);
    for z in &mut q[7..] {
        *z *= 0.05; // elastic displacements Ψζ of a few cm
    }
    let mut qd = rng.vec(7 + m);
    let radial: f64 = (0..4).map(|k| q[3 + k] * qd[3 + k]).sum();
    for k in 0..4 {
        qd[3 + k] -= radial * q[3 + k]; // θᵀθ̇ = 0
    }
    (q, qd)
}

#[test]
fn mass_matrix_equals_lt_mbar_l() {
    let (nodes, m_s, _) = shifted_hex8();
    let mbar = dense_mbar(&m_s);
    let xbar = stacked(&nodes);
    let mut rng = Rng(2024);
    for m in [1, 4, 9] {
        let psi = rng.mat(3 * nodes.len(), m);
        let inv = ffrf_invariants(&m_s, &nodes, psi.as_ref());
        for _ in 0..3 {
            let (q, _) = random_state(&mut rng, m);
            let l = jacobian(&q, &xbar, &psi);
            let brute = l.transpose() * &mbar * &l;
            let ours = runtime_mass(&inv, &q);
            // block-wise relative errors: [r0 | θ | ζ]
            let parts = [(0, 3), (3, 4), (7, m)];
            let mut worst = 0.0f64;
            for &(r0, nr) in &parts {
                for &(c0, nc) in &parts {
                    let b = brute.submatrix(r0, c0, nr, nc).to_owned();
                    let o = ours.submatrix(r0, c0, nr, nc).to_owned();
                    worst = worst.max(rel(&o, &b));
                }
            }
            let total = rel(&ours, &brute);
            println!("m = {m}: mass matrix rel. error {total:.2e} (worst block {worst:.2e})");
            assert!(worst < TOL, "m = {m}: worst block error {worst:e}");
        }
    }
}

#[test]
fn quadratic_velocity_equals_minus_lt_mbar_ldot_qdot() {
    let (nodes, m_s, _) = shifted_hex8();
    let mbar = dense_mbar(&m_s);
    let xbar = stacked(&nodes);
    let mut rng = Rng(99);
    for m in [1, 5] {
        let psi = rng.mat(3 * nodes.len(), m);
        let inv = ffrf_invariants(&m_s, &nodes, psi.as_ref());
        for _ in 0..3 {
            let (q, qd) = random_state(&mut rng, m);
            // L̇ by a 6th-order central difference in time along q + t q̇
            let h = 5e-3;
            let at = |t: f64| {
                let qt: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + t * b).collect();
                jacobian(&qt, &xbar, &psi)
            };
            let ldot = (45.0 * (at(h) - at(-h)) - 9.0 * (at(2.0 * h) - at(-2.0 * h))
                + (at(3.0 * h) - at(-3.0 * h)))
                * (1.0 / (60.0 * h));
            let qd_col = Mat::from_fn(qd.len(), 1, |i, _| qd[i]);
            let l = jacobian(&q, &xbar, &psi);
            let brute = -(l.transpose() * &mbar * (&ldot * &qd_col));
            let fv = runtime_quadratic_velocity(&inv, &q, &qd);
            let ours = Mat::from_fn(fv.len(), 1, |i, _| fv[i]);
            let e = rel(&ours, &brute);
            // exact L̇ q̇ from rigid-frame kinematics: A (w × (w × p_i) + 2 w × Ψ_i ζ̇) per node
            let exact = -(l.transpose() * &mbar * velocity_terms(&q, &qd, &xbar, &psi));
            let e_exact = rel(&ours, &exact);
            println!(
                "m = {m}: f_v rel. error {e:.2e} (L̇ by differences), {e_exact:.2e} (L̇q̇ exact)"
            );
            assert!(e < 1e-10, "m = {m}: f_v error {e:e}");
            assert!(e_exact < TOL, "m = {m}: f_v error {e_exact:e}");
        }
    }
}

/// L̇ q̇ (3n×1) for Euler parameters: node i gets A (w × (w × p_i) + 2 w × Ψ_i ζ̇), w = G_b θ̇.
fn velocity_terms(q: &[f64], qd: &[f64], xbar: &Mat<f64>, psi: &Mat<f64>) -> Mat<f64> {
    let (th, thd) = (&q[3..7], &qd[3..7]);
    let a = support::rotation(th);
    let w = [
        2.0 * (-th[1] * thd[0] + th[0] * thd[1] + th[3] * thd[2] - th[2] * thd[3]),
        2.0 * (-th[2] * thd[0] - th[3] * thd[1] + th[0] * thd[2] + th[1] * thd[3]),
        2.0 * (-th[3] * thd[0] + th[2] * thd[1] - th[1] * thd[2] + th[0] * thd[3]),
    ];
    let cross = |x: [f64; 3], y: [f64; 3]| {
        [
            x[1] * y[2] - x[2] * y[1],
            x[2] * y[0] - x[0] * y[2],
            x[0] * y[1] - x[1] * y[0],
        ]
    };
    let m = psi.ncols();
    let n = xbar.nrows() / 3;
    let mut out = Mat::<f64>::zeros(3 * n, 1);
    for i in 0..n {
        let p = [0, 1, 2].map(|c| {
            xbar[(3 * i + c, 0)] + (0..m).map(|j| psi[(3 * i + c, j)] * q[7 + j]).sum::<f64>()
        });
        let v = [0, 1, 2].map(|c| (0..m).map(|j| psi[(3 * i + c, j)] * qd[7 + j]).sum::<f64>());
        let wwp = cross(w, cross(w, p));
        let wv = cross(w, v);
        let body = [0, 1, 2].map(|c| wwp[c] + 2.0 * wv[c]);
        for r in 0..3 {
            out[(3 * i + r, 0)] = (0..3).map(|c| a[r][c] * body[c]).sum::<f64>();
        }
    }
    out
}
