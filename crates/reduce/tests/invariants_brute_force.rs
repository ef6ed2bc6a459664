//! FFRF invariants from the component Grams against brute force with the dense M̄ = M_s ⊗ I₃
//! and the dense special tilde Ψ~ (docs/theory.md §6.2). The mass matrix and quadratic velocity
//! vector built from them are the runtime's (docs/theory.md §6.3), tested against Lᵀ M̄ L and
//! −Lᵀ M̄ L̇ q̇ in crates/runtime/tests/reduced_inertia_brute_force.rs.

use crate::invariants_support as support;

use faer::Mat;
use flexbody_reduce::invariants::{ffrf_invariants, ffrf_invariants_with_stiffness};
use support::{
    dense_mbar, jacobian, jacobian_fd, load, mat3, phit, rel, special_tilde, stacked, Rng,
};

const TOL: f64 = 1e-12;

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

fn check_products(mesh: &str, shift: [f64; 3], n_modes: usize) {
    let (m, fe) = load(mesh);
    let nodes: Vec<[f64; 3]> = m
        .nodes
        .iter()
        .map(|x| [x[0] + shift[0], x[1] + shift[1], x[2] + shift[2]])
        .collect();
    let n = nodes.len();
    let psi = Rng(7).mat(3 * n, n_modes);
    let inv = ffrf_invariants_with_stiffness(&fe.mass_scalar, &fe.stiffness, &nodes, psi.as_ref());

    let mbar = dense_mbar(&fe.mass_scalar);
    let xbar = stacked(&nodes);
    let pt = special_tilde(&psi);
    let xt = special_tilde(&xbar);
    let phi = phit(n);
    let mbar_pt = &mbar * &pt;
    let mbar_psi = &mbar * &psi;
    let mbar_xt = &mbar * &xt;

    let kbar = fe.stiffness.as_ref().to_dense();
    let errors = [
        (
            "m",
            ((phi.transpose() * &mbar * &phi)[(0, 0)] - inv.mass).abs() / inv.mass,
        ),
        (
            "m chi",
            rel(
                &Mat::from_fn(3, 1, |a, _| inv.first_moment[a]),
                &(phi.transpose() * &mbar * &xbar),
            ),
        ),
        (
            "Theta",
            rel(&mat3(&inv.inertia), &(xt.transpose() * &mbar_xt)),
        ),
        (
            "M_PhitPsi",
            rel(&inv.phit_psi, &(phi.transpose() * &mbar_psi)),
        ),
        (
            "M_PhitPsi~",
            rel(&inv.phit_psi_tilde(), &(phi.transpose() * &mbar_pt)),
        ),
        (
            "M_PsiPsi",
            rel(&inv.mass_psi_psi, &(psi.transpose() * &mbar_psi)),
        ),
        (
            "K_PsiPsi",
            rel(
                inv.stiffness_psi_psi.as_ref().unwrap(),
                &(psi.transpose() * &kbar * &psi),
            ),
        ),
        (
            "M_Psi~Psi~",
            rel(&inv.psi_tilde_psi_tilde(), &(pt.transpose() * &mbar_pt)),
        ),
        (
            "M_Psi~Psi",
            rel(&inv.psi_tilde_psi(), &(pt.transpose() * &mbar_psi)),
        ),
        (
            "M_x~Psi",
            rel(&inv.x_tilde_psi(), &(xt.transpose() * &mbar_psi)),
        ),
        (
            "M_x~Psi~",
            rel(&inv.x_tilde_psi_tilde(), &(xt.transpose() * &mbar_pt)),
        ),
    ];
    for (name, e) in errors {
        println!("{mesh} (n = {n}, m = {n_modes}) {name:>11}: rel. error {e:.2e}");
        assert!(e < TOL, "{mesh}: {name} differs from brute force by {e:e}");
    }
    // a single block taken directly
    let (k, l) = (1, n_modes - 1);
    let blk = inv.psi_tilde_psi_tilde_block(k, l);
    let brute = (pt.transpose() * &mbar_pt)
        .submatrix(3 * k, 3 * l, 3, 3)
        .to_owned();
    assert!(rel(&mat3(&blk), &brute) < TOL);
}

#[test]
fn invariants_equal_brute_force_hex8() {
    check_products("block_hex8.msh", [-0.31, 0.07, -0.19], 6);
}

#[test]
fn invariants_equal_brute_force_coarse_tet10() {
    check_products("block_coarse_tet10_gmsh_41_ascii.msh", [0.2, -0.4, 0.05], 5);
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
fn brute_force_jacobian_is_dr_dq() {
    // validates the test's analytic L against finite differences of r(q)
    let (nodes, _, _) = shifted_hex8();
    let m = 4;
    let psi = Rng(3).mat(3 * nodes.len(), m);
    let (q, _) = random_state(&mut Rng(11), m);
    let xbar = stacked(&nodes);
    let e = rel(
        &jacobian_fd(&q, &xbar, &psi, 1e-3),
        &jacobian(&q, &xbar, &psi),
    );
    println!("analytic L vs finite differences of r(q): {e:.2e}");
    assert!(e < 1e-9, "{e:e}");
}

#[test]
#[should_panic(expected = "psi must have 3n rows")]
fn wrong_basis_shape_is_rejected() {
    let (nodes, m_s, _) = shifted_hex8();
    let psi = Mat::<f64>::zeros(3 * nodes.len() - 3, 2);
    let _ = ffrf_invariants(&m_s, &nodes, psi.as_ref());
}
