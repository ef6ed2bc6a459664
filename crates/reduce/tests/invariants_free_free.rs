//! Free-free eigenmodes do not couple rigid and elastic motion: M_ΦtΨ = 0 because the modes are
//! M̄-orthogonal to the translations, and x̄~ᵀM̄Ψ = 0 because they are M̄-orthogonal to the
//! rotations about any point (a rotation about c is (x̄ − Φt c)~ = x̄~ − Φt c~, i.e. a rotation
//! about the origin plus translations). Checked with the frame origin at the mesh corner and at
//! the centre of mass; with the origin at the COM also M_tr = M_tf = 0 in the docs/theory.md §6.3
//! mass matrix. Also times `ffrf_invariants` on block_tet10 with 20 modes.

use crate::invariants_support as support;

use std::time::Instant;

use faer::Mat;
use flexbody_reduce::eigen::{free_free_modes, EigenOptions};
use flexbody_reduce::invariants::{
    ffrf_invariants, ffrf_invariants_with_stiffness, FfrfInvariants,
};
use support::load;

const TOL: f64 = 1e-12;

fn max_abs(a: &Mat<f64>) -> f64 {
    let mut w = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            w = w.max(a[(i, j)].abs());
        }
    }
    w
}

/// Coupling defects relative to their natural scales: |M_ΦtΨ| / √m and |x̄~ᵀM̄Ψ| / (√m L) (for
/// M̄-orthonormal ψ, Cauchy–Schwarz bounds the entries by these), L = largest |x̄_i|.
fn coupling(inv: &FfrfInvariants, nodes: &[[f64; 3]]) -> (f64, f64) {
    let l = nodes
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .fold(0.0, f64::max);
    let sm = inv.mass.sqrt();
    (
        max_abs(&inv.phit_psi) / sm,
        max_abs(&inv.x_tilde_psi()) / (sm * l),
    )
}

fn check(mesh: &str, n_modes: usize) {
    let (m, fe) = load(mesh);
    let modes = free_free_modes(
        &fe.stiffness,
        &fe.mass_scalar,
        &EigenOptions {
            n_modes,
            ..Default::default()
        },
    )
    .expect("free-free modes");
    let psi = modes.vectors.as_ref();
    // best of 3 (first call warms the thread pool)
    let mut seconds = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        let inv = ffrf_invariants(&fe.mass_scalar, &m.nodes, psi);
        seconds = seconds.min(t.elapsed().as_secs_f64());
        assert_eq!(inv.n_modes(), psi.ncols());
    }
    let t = Instant::now();
    let inv = ffrf_invariants_with_stiffness(&fe.mass_scalar, &fe.stiffness, &m.nodes, psi);
    let with_k = t.elapsed().as_secs_f64();
    println!(
        "{mesh}: n = {} nodes, nnz(M_s) = {}, m = {} modes: ffrf_invariants {:.4} s, with K_ΨΨ {:.4} s",
        m.nodes.len(),
        fe.mass_scalar.compute_nnz(),
        psi.ncols(),
        seconds,
        with_k
    );

    // M̄-orthonormal, K_ΨΨ = diag(λ)
    let mm = psi.ncols();
    let ortho = max_abs(&(&inv.mass_psi_psi - Mat::<f64>::identity(mm, mm)));
    let lmax = modes.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let kdiag = inv.stiffness_psi_psi.as_ref().unwrap();
    let kdef = max_abs(&Mat::from_fn(mm, mm, |i, j| {
        kdiag[(i, j)] - if i == j { modes.eigenvalues[i] } else { 0.0 }
    })) / lmax;
    println!("{mesh}: |M_ΨΨ − I| = {ortho:.2e}, |K_ΨΨ − Λ|/λ_max = {kdef:.2e}");
    assert!(ortho < 1e-10 && kdef < 1e-10);

    let (t0, r0) = coupling(&inv, &m.nodes);
    println!("{mesh}: origin at corner: |M_ΦtΨ|/√m = {t0:.2e}, |x̄~ᵀM̄Ψ|/(√m L) = {r0:.2e}");
    assert!(t0 < TOL && r0 < TOL, "corner origin: {t0:e} {r0:e}");

    // frame origin at the centre of mass
    let chi = inv.centre_of_mass();
    let centred: Vec<[f64; 3]> = m
        .nodes
        .iter()
        .map(|x| [x[0] - chi[0], x[1] - chi[1], x[2] - chi[2]])
        .collect();
    let inv_c = ffrf_invariants_with_stiffness(&fe.mass_scalar, &fe.stiffness, &centred, psi);
    let (t1, r1) = coupling(&inv_c, &centred);
    let chi_c = inv_c.centre_of_mass();
    let l = centred
        .iter()
        .map(|x| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt())
        .fold(0.0, f64::max);
    let chi_rel = chi_c.iter().map(|c| c.abs()).fold(0.0, f64::max) / l;
    println!("{mesh}: origin at COM: |χ|/L = {chi_rel:.2e}, |M_ΦtΨ|/√m = {t1:.2e}, |x̄~ᵀM̄Ψ|/(√m L) = {r1:.2e}");
    assert!(t1 < TOL && r1 < TOL && chi_rel < TOL);

    // (so translation decouples in the runtime's mass matrix: M_tr = −A (mχ + M_ΦtΨ ζ)~ G_b
    // and M_tf = A M_ΦtΨ vanish, docs/theory.md §6.3)
}

#[test]
fn free_free_modes_decouple_rigid_motion_coarse_tet10() {
    check("block_coarse_tet10_gmsh_41_ascii.msh", 12);
}

#[test]
fn free_free_modes_decouple_rigid_motion_tet10_20_modes() {
    check("block_tet10.msh", 20);
}
