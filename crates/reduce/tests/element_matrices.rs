//! Single-element mass and stiffness: exact mass, symmetry, six rigid modes, zero force under
//! rigid motion, agreement with an independent high-order integration, strain energy.

use crate::element_support;

use element_support::{
    det_j, distorted_element, high_order_rule, is_quadratic, norm, rigid_modes, KINDS,
};
use faer::{Mat, Side};
use flexbody_io::ElementKind;
use flexbody_reduce::element::{element_matrices, family, physical_gradients};
use flexbody_reduce::material::Material;

fn steel() -> Material {
    Material::preset("steel").unwrap()
}

/// Curved (bent) variants exist for the quadratic families.
fn curved(kind: ElementKind, seed: u64) -> Vec<[f64; 3]> {
    distorted_element(
        kind,
        seed,
        0.15,
        if is_quadratic(kind) { 0.04 } else { 0.0 },
    )
}

#[test]
fn total_mass_is_density_times_exact_volume_on_distorted_elements() {
    let mat = steel();
    for kind in KINDS {
        for seed in 1..4 {
            let x = curved(kind, seed);
            let exact_volume: f64 = high_order_rule(kind)
                .iter()
                .map(|(p, w)| w * det_j(kind, &x, *p))
                .sum();
            let em = element_matrices(family(kind).unwrap(), &x, &mat).unwrap();
            let total: f64 = em.mass.iter().sum();
            let rel = (total - mat.density * exact_volume).abs() / (mat.density * exact_volume);
            let relv = (em.volume - exact_volume).abs() / exact_volume;
            println!("{kind:?} seed {seed}: V = {exact_volume:.6}, rel error of ΣM = {rel:.1e}, of V = {relv:.1e}");
            assert!(
                rel < 1e-13 && relv < 1e-13,
                "{kind:?} seed {seed}: {rel} {relv}"
            );
        }
    }
}

#[test]
fn tet4_volume_and_mass_matrix_are_the_closed_forms() {
    let x = curved(ElementKind::Tet4, 5);
    let d = |a: usize| [x[a][0] - x[0][0], x[a][1] - x[0][1], x[a][2] - x[0][2]];
    let (u, v, w) = (d(1), d(2), d(3));
    let vol = (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]))
        / 6.0;
    let mat = steel();
    let em = element_matrices(family(ElementKind::Tet4).unwrap(), &x, &mat).unwrap();
    assert!((em.volume - vol).abs() < 1e-15 * vol.abs().max(1.0));
    for a in 0..4 {
        for b in 0..4 {
            let exact = mat.density * vol / 20.0 * if a == b { 2.0 } else { 1.0 };
            assert!(
                (em.mass[a * 4 + b] - exact).abs() < 1e-13 * exact,
                "{a} {b}"
            );
        }
    }
}

/// Straight-sided elements (parallelepipeds for hexes, affine prisms): the element's own rules
/// are exact, so every entry equals the independent high-order integration.
#[test]
fn mass_and_stiffness_entries_are_exact_on_affine_elements() {
    let mat = steel();
    let (lambda, mu) = (mat.lame_lambda(), mat.lame_mu());
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let k = fam.node_count();
        let x = distorted_element(kind, 9, 0.0, 0.0);
        let em = element_matrices(fam, &x, &mat).unwrap();
        let mut m_ref = vec![0.0; k * k];
        let mut k_ref = vec![0.0; 9 * k * k];
        let (mut n, mut g) = (vec![0.0; k], vec![[0.0; 3]; k]);
        for (p, w) in high_order_rule(kind) {
            fam.shape(p, &mut n);
            let det = physical_gradients(fam, &x, p, &mut g).unwrap();
            for a in 0..k {
                for b in 0..k {
                    m_ref[a * k + b] += w * det * mat.density * n[a] * n[b];
                    let dot: f64 = (0..3).map(|d| g[a][d] * g[b][d]).sum();
                    for i in 0..3 {
                        for j in 0..3 {
                            let v = lambda * g[a][i] * g[b][j]
                                + mu * g[a][j] * g[b][i]
                                + if i == j { mu * dot } else { 0.0 };
                            k_ref[(3 * a + i) * 3 * k + 3 * b + j] += w * det * v;
                        }
                    }
                }
            }
        }
        let max_m = m_ref.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let max_k = k_ref.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let em_err = em
            .mass
            .iter()
            .zip(&m_ref)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
            / max_m;
        let ek_err = em
            .stiffness
            .iter()
            .zip(&k_ref)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
            / max_k;
        println!(
            "{kind:?}: affine element, max entry error mass {em_err:.1e}, stiffness {ek_err:.1e}"
        );
        assert!(
            em_err < 1e-13 && ek_err < 1e-12,
            "{kind:?}: {em_err} {ek_err}"
        );
    }
}

#[test]
fn matrices_are_symmetric() {
    let mat = steel();
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let k = fam.node_count();
        let em = element_matrices(fam, &curved(kind, 2), &mat).unwrap();
        let nd = 3 * k;
        let max_k = em.stiffness.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut asym = 0.0f64;
        for r in 0..nd {
            for c in 0..nd {
                asym = asym.max((em.stiffness[r * nd + c] - em.stiffness[c * nd + r]).abs());
            }
        }
        let mut masym = 0.0f64;
        for r in 0..k {
            for c in 0..k {
                masym = masym.max((em.mass[r * k + c] - em.mass[c * k + r]).abs());
            }
        }
        println!("{kind:?}: max |K - Kᵀ| = {asym}, max |M - Mᵀ| = {masym} (max |K| = {max_k:.2e})");
        assert!(asym == 0.0 && masym == 0.0, "{kind:?}: {asym} {masym}");
    }
}

#[test]
fn free_element_has_exactly_six_zero_eigenvalues() {
    let mat = steel();
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let nd = 3 * fam.node_count();
        let em = element_matrices(fam, &curved(kind, 3), &mat).unwrap();
        let kmat = Mat::<f64>::from_fn(nd, nd, |r, c| em.stiffness[r * nd + c]);
        let ev = kmat.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let top = ev[nd - 1];
        let zero = ev[..6].iter().fold(0.0f64, |a, v| a.max(v.abs())) / top;
        let seventh = ev[6] / top;
        println!("{kind:?}: max |λ_1..6|/λ_max = {zero:.1e}, λ_7/λ_max = {seventh:.2e}");
        assert!(zero < 1e-10, "{kind:?}: {zero}");
        assert!(seventh > 1e-4, "{kind:?}: {seventh}");
    }
}

#[test]
fn rigid_motions_give_zero_force() {
    let mat = steel();
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let nd = 3 * fam.node_count();
        let x = curved(kind, 4);
        let em = element_matrices(fam, &x, &mat).unwrap();
        let max_k = em.stiffness.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for u in rigid_modes(&x) {
            let f: Vec<f64> = (0..nd)
                .map(|r| (0..nd).map(|c| em.stiffness[r * nd + c] * u[c]).sum())
                .collect();
            worst = worst.max(norm(&f) / (max_k * norm(&u)));
        }
        println!("{kind:?}: max ‖K r‖/(max|K| ‖r‖) = {worst:.1e}");
        assert!(worst < 1e-13, "{kind:?}: {worst}");
    }
}

/// u = ε x e_x on a straight-sided element: ½uᵀKu = ½(λ+2μ)ε²V.
#[test]
fn uniaxial_strain_energy_matches_lame_parameters() {
    let mat = Material {
        youngs_modulus: 7.0e10,
        poisson_ratio: 0.33,
        density: 2700.0,
    };
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let nd = 3 * fam.node_count();
        let x = distorted_element(kind, 12, 0.2, 0.0);
        let em = element_matrices(fam, &x, &mat).unwrap();
        let eps = 1e-3;
        let mut u = vec![0.0; nd];
        for (i, p) in x.iter().enumerate() {
            u[3 * i] = eps * p[0];
        }
        let e: f64 = 0.5
            * (0..nd)
                .map(|r| {
                    u[r] * (0..nd)
                        .map(|c| em.stiffness[r * nd + c] * u[c])
                        .sum::<f64>()
                })
                .sum::<f64>();
        let exact = 0.5 * (mat.lame_lambda() + 2.0 * mat.lame_mu()) * eps * eps * em.volume;
        let rel = (e - exact).abs() / exact;
        println!("{kind:?}: uniaxial strain energy rel error {rel:.1e}");
        // the strain is constant, so the energy is exact whenever the stiffness rule integrates
        // det J exactly, which holds for every family on straight-edged (warped) elements
        assert!(rel < 1e-12, "{kind:?}: {rel}");
    }
}
