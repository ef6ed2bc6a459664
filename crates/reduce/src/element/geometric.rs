//! Element geometric (initial-stress) stiffness of a solid element (docs/theory.md §13.11):
//! for a Cauchy stress field σ (Pa, taken as the second Piola–Kirchhoff stress of the
//! undeformed body) the matrix of the second variation of ∫ σ : E(u) dV with the
//! Green–Lagrange strain E = ½(∇u + ∇uᵀ + ∇uᵀ∇u):
//!
//!   K_G[(a,i),(b,j)] = δᵢⱼ H_ab,   H_ab = ∫ ∇N_a · σ ∇N_b dV   (N/m),
//!
//! i.e. K_G = ∫ Gᵀ S G dV with G the 9 × 3k gradient operator and S = diag(σ, σ, σ). Only the
//! scalar k × k matrix H is formed; the 3 × 3 identity blocks are implied.
//!
//! The steps follow the element → quadrature → local → global split: the family supplies the
//! shape-function gradients tabulated at its stiffness rule ([`super::ElementFamily`]), the
//! stress is evaluated at the same points from the element's nodal displacements
//! ([`stress_at_points`]), the local matrix H is integrated ([`geometric_matrix_into`]), and the
//! global (here: modal) projection is done by `crate::geometric`.

use super::matrices::{physical_gradients, JacobianError};
use super::ElementFamily;
use crate::material::Material;

/// Voigt order of the six stress components (xx yy zz yz xz xy).
pub const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Symmetric 3×3 stress from its Voigt components (xx yy zz yz xz xy), Pa.
pub fn tensor(s: &[f64; 6]) -> [[f64; 3]; 3] {
    [[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]]
}

/// Cauchy stress σ = λ tr(ε) I + 2μ ε (Voigt, Pa) of the small strain ε = sym(∇u) at each
/// point of the family's stiffness rule, for nodal displacements `u` (m, one triple per node,
/// Gmsh order) of the element with nodal coordinates `coords` (m).
pub fn stress_at_points(
    family: &ElementFamily,
    coords: &[[f64; 3]],
    material: &Material,
    u: &[[f64; 3]],
) -> Result<Vec<[f64; 6]>, JacobianError> {
    let k = family.node_count();
    let mut g = vec![[0.0; 3]; k];
    let mut out = Vec::with_capacity(family.stiffness_rule.len());
    for &xi in &family.stiffness_rule.points {
        physical_gradients(family, coords, xi, &mut g)?;
        // displacement gradient ∇u[r][c] = ∂u_r/∂x_c
        let mut du = [[0.0; 3]; 3];
        for (ua, ga) in u.iter().zip(&g) {
            for r in 0..3 {
                for c in 0..3 {
                    du[r][c] += ua[r] * ga[c];
                }
            }
        }
        let eps: [[f64; 3]; 3] =
            std::array::from_fn(|r| std::array::from_fn(|c| 0.5 * (du[r][c] + du[c][r])));
        let s = material.stress(&eps);
        out.push(std::array::from_fn(|v| s[VOIGT[v].0][VOIGT[v].1]));
    }
    Ok(out)
}

/// The scalar geometric stiffness H_ab = ∫ ∇N_a · σ ∇N_b dV (k × k row-major, symmetric, N/m)
/// of one element with nodal coordinates `coords` (m) for the stress `stress[q]` (Voigt, Pa) at
/// point q of the family's stiffness rule, into `out`. The element's K_G is H ⊗ I₃.
pub fn geometric_matrix_into(
    family: &ElementFamily,
    coords: &[[f64; 3]],
    stress: &[[f64; 6]],
    out: &mut Vec<f64>,
) -> Result<(), JacobianError> {
    let k = family.node_count();
    let rule = &family.stiffness_rule;
    debug_assert_eq!(stress.len(), rule.len());
    out.clear();
    out.resize(k * k, 0.0);
    let mut g = vec![[0.0; 3]; k];
    let mut sg = vec![[0.0; 3]; k];
    for ((&xi, &w), s) in rule.points.iter().zip(&rule.weights).zip(stress) {
        let det = physical_gradients(family, coords, xi, &mut g)?;
        let t = tensor(s);
        let wd = w * det;
        for (sga, ga) in sg.iter_mut().zip(&g) {
            *sga =
                std::array::from_fn(|r| wd * (t[r][0] * ga[0] + t[r][1] * ga[1] + t[r][2] * ga[2]));
        }
        for a in 0..k {
            let sa = sg[a];
            let row = &mut out[a * k..(a + 1) * k];
            for (h, gb) in row.iter_mut().zip(&g) {
                *h += sa[0] * gb[0] + sa[1] * gb[1] + sa[2] * gb[2];
            }
        }
    }
    // exact symmetry (σ is symmetric; round-off only)
    for a in 0..k {
        for b in a + 1..k {
            let m = 0.5 * (out[a * k + b] + out[b * k + a]);
            out[a * k + b] = m;
            out[b * k + a] = m;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::family;
    use flexbody_io::ElementKind;

    /// Internal force of a constant second Piola–Kirchhoff stress S through the Green–Lagrange
    /// strain of displacement `v`: f_(a,i) = ∫ (F S ∇N_a)_i dV, F = I + ∇v (the first
    /// variation of ∫ S : E(v) dV), written without H so that it checks it independently.
    fn green_lagrange_force(
        fam: &ElementFamily,
        coords: &[[f64; 3]],
        stress: &[[f64; 6]],
        v: &[f64],
    ) -> Vec<f64> {
        let k = fam.node_count();
        let mut f = vec![0.0; 3 * k];
        let mut g = vec![[0.0; 3]; k];
        let rule = &fam.stiffness_rule;
        for ((&xi, &w), s) in rule.points.iter().zip(&rule.weights).zip(stress) {
            let det = physical_gradients(fam, coords, xi, &mut g).unwrap();
            let mut ff = [[0.0; 3]; 3];
            for (r, row) in ff.iter_mut().enumerate() {
                row[r] = 1.0;
            }
            for (b, gb) in g.iter().enumerate() {
                for r in 0..3 {
                    for c in 0..3 {
                        ff[r][c] += v[3 * b + r] * gb[c];
                    }
                }
            }
            let t = tensor(s);
            for (a, ga) in g.iter().enumerate() {
                let sg: [f64; 3] = std::array::from_fn(|c| (0..3).map(|l| t[c][l] * ga[l]).sum());
                for i in 0..3 {
                    let fsg: f64 = (0..3).map(|c| ff[i][c] * sg[c]).sum();
                    f[3 * a + i] += w * det * fsg;
                }
            }
        }
        f
    }

    fn distorted(fam: &ElementFamily) -> Vec<[f64; 3]> {
        fam.reference_nodes
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = (i as f64 * 1.3).sin() * 0.03;
                [
                    0.2 * p[0] + 0.02 * p[1] + s,
                    0.15 * p[1] - 0.01 * p[2],
                    0.1 * p[2] + 0.01 * p[0] - s,
                ]
            })
            .collect()
    }

    #[test]
    fn geometric_stiffness_is_the_derivative_of_the_green_lagrange_force() {
        let mat = Material::preset("steel").unwrap();
        for kind in [
            ElementKind::Tet4,
            ElementKind::Tet10,
            ElementKind::Hex8,
            ElementKind::Hex20,
            ElementKind::Wedge6,
        ] {
            let fam = family(kind).unwrap();
            let coords = distorted(fam);
            let k = fam.node_count();
            // a non-uniform stress from an irregular displacement field
            let u: Vec<[f64; 3]> = (0..k)
                .map(|i| {
                    let t = i as f64;
                    [
                        1e-4 * (1.1 * t).sin(),
                        2e-4 * (0.7 * t).cos(),
                        -1e-4 * t.sin(),
                    ]
                })
                .collect();
            let stress = stress_at_points(fam, &coords, &mat, &u).unwrap();
            let mut h = Vec::new();
            geometric_matrix_into(fam, &coords, &stress, &mut h).unwrap();
            let v0: Vec<f64> = (0..3 * k).map(|j| 1e-3 * (0.37 * j as f64).cos()).collect();
            let eps = 1e-6;
            let mut worst = 0.0f64;
            let mut scale = 0.0f64;
            for col in 0..3 * k {
                let (mut vp, mut vm) = (v0.clone(), v0.clone());
                vp[col] += eps;
                vm[col] -= eps;
                let fp = green_lagrange_force(fam, &coords, &stress, &vp);
                let fm = green_lagrange_force(fam, &coords, &stress, &vm);
                let (b, j) = (col / 3, col % 3);
                for row in 0..3 * k {
                    let (a, i) = (row / 3, row % 3);
                    let fd = (fp[row] - fm[row]) / (2.0 * eps);
                    let kg = if i == j { h[a * k + b] } else { 0.0 };
                    worst = worst.max((fd - kg).abs());
                    scale = scale.max(kg.abs());
                }
            }
            assert!(scale > 0.0, "{kind:?}: zero matrix");
            assert!(
                worst <= 1e-7 * scale,
                "{kind:?}: K_G differs from the finite difference by {worst:e} (largest entry {scale:e})"
            );
        }
    }

    #[test]
    fn uniform_tension_gives_the_string_stiffness_of_a_bar() {
        // a unit cube under σxx = T: a transverse linear field v = (0, x, 0) stores
        // ½ vᵀ K_G v = ½ ∫ T (∂v_y/∂x)² dV = ½ T V
        let fam = family(ElementKind::Hex8).unwrap();
        let coords: Vec<[f64; 3]> = fam
            .reference_nodes
            .iter()
            .map(|p| [0.5 * (p[0] + 1.0), 0.5 * (p[1] + 1.0), 0.5 * (p[2] + 1.0)])
            .collect();
        let t = 3.5e6;
        let stress = vec![[t, 0.0, 0.0, 0.0, 0.0, 0.0]; fam.stiffness_rule.len()];
        let mut h = Vec::new();
        geometric_matrix_into(fam, &coords, &stress, &mut h).unwrap();
        let k = fam.node_count();
        let vy: Vec<f64> = coords.iter().map(|x| x[0]).collect();
        let mut work = 0.0;
        for a in 0..k {
            for b in 0..k {
                work += vy[a] * h[a * k + b] * vy[b];
            }
        }
        assert!(
            (work - t).abs() <= 1e-12 * t,
            "vᵀK_G v = {work}, expected {t}"
        );
    }
}
