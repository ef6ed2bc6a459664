//! Shape functions, reference nodes (against Gmsh's table) and quadrature exactness.

use crate::element_support;

use element_support::{linear_of, Lcg, KINDS};
use flexbody_io::ElementKind;
use flexbody_reduce::element::family;
use flexbody_reduce::element::quadrature::{hex_gauss, tet_rule, triangle_rule, wedge_rule};

fn fact(n: usize) -> f64 {
    (1..=n).map(|v| v as f64).product()
}

/// Reference node coordinates as printed by gmsh 4 (`gmsh.model.mesh.getElementProperties`,
/// `localNodeCoord`), for Gmsh types 4, 11, 5, 17, 12, 6, 18.
fn gmsh_table(kind: ElementKind) -> Vec<[f64; 3]> {
    let hex_corners = vec![
        [-1.0, -1.0, -1.0],
        [1.0, -1.0, -1.0],
        [1.0, 1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
        [1.0, -1.0, 1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 1.0, 1.0],
    ];
    let hex_edges = vec![
        [0.0, -1.0, -1.0],
        [-1.0, 0.0, -1.0],
        [-1.0, -1.0, 0.0],
        [1.0, 0.0, -1.0],
        [1.0, -1.0, 0.0],
        [0.0, 1.0, -1.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
        [0.0, -1.0, 1.0],
        [-1.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let hex_faces = vec![
        [0.0, 0.0, -1.0],
        [0.0, -1.0, 0.0],
        [-1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0],
    ];
    let tet = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let tet_edges = vec![
        [0.5, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.0, 0.5, 0.0],
        [0.0, 0.0, 0.5],
        [0.0, 0.5, 0.5],
        [0.5, 0.0, 0.5],
    ];
    let wedge = vec![
        [0.0, 0.0, -1.0],
        [1.0, 0.0, -1.0],
        [0.0, 1.0, -1.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let wedge_edges = vec![
        [0.5, 0.0, -1.0],
        [0.0, 0.5, -1.0],
        [0.0, 0.0, 0.0],
        [0.5, 0.5, -1.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.0, 1.0],
        [0.0, 0.5, 1.0],
        [0.5, 0.5, 1.0],
    ];
    match kind {
        ElementKind::Tet4 => tet,
        ElementKind::Tet10 => [tet, tet_edges].concat(),
        ElementKind::Hex8 => hex_corners,
        ElementKind::Hex20 => [hex_corners, hex_edges].concat(),
        ElementKind::Hex27 => [hex_corners, hex_edges, hex_faces].concat(),
        ElementKind::Wedge6 => wedge,
        ElementKind::Wedge15 => [wedge, wedge_edges].concat(),
        _ => unreachable!(),
    }
}

#[test]
fn reference_nodes_match_gmsh() {
    for kind in KINDS {
        let fam = family(kind).unwrap();
        assert_eq!(fam.reference_nodes.to_vec(), gmsh_table(kind), "{kind:?}");
        assert_eq!(fam.node_count(), kind.node_count());
    }
}

#[test]
fn kronecker_property_at_reference_nodes() {
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let k = fam.node_count();
        let mut n = vec![0.0; k];
        let mut worst = 0.0f64;
        for (i, xi) in fam.reference_nodes.iter().enumerate() {
            fam.shape(*xi, &mut n);
            for (j, v) in n.iter().enumerate() {
                let expect = if i == j { 1.0 } else { 0.0 };
                worst = worst.max((v - expect).abs());
            }
        }
        println!("{kind:?}: max |N_j(x_i) - δ_ij| = {worst:.1e}");
        assert!(worst < 1e-14, "{kind:?}: {worst}");
    }
}

/// A random point inside the reference cell of `kind`.
fn random_point(kind: ElementKind, r: &mut Lcg) -> [f64; 3] {
    match linear_of(kind) {
        ElementKind::Hex8 => [r.next(), r.next(), r.next()],
        ElementKind::Tet4 => loop {
            let p = [
                0.5 * (r.next() + 1.0),
                0.5 * (r.next() + 1.0),
                0.5 * (r.next() + 1.0),
            ];
            if p[0] + p[1] + p[2] < 1.0 {
                break p;
            }
        },
        _ => loop {
            let p = [0.5 * (r.next() + 1.0), 0.5 * (r.next() + 1.0), r.next()];
            if p[0] + p[1] < 1.0 {
                break p;
            }
        },
    }
}

#[test]
fn partition_of_unity_and_linear_completeness() {
    let mut r = Lcg::new(7);
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let k = fam.node_count();
        let (mut n, mut dn) = (vec![0.0; k], vec![[0.0; 3]; k]);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            let xi = random_point(kind, &mut r);
            fam.shape(xi, &mut n);
            fam.gradients(xi, &mut dn);
            worst = worst.max((n.iter().sum::<f64>() - 1.0).abs());
            for d in 0..3 {
                // Σ N_i ξ_i = ξ and Σ ∇N_i = 0, Σ ∇N_i ξ_i,d = e_d
                let interp: f64 = (0..k).map(|i| n[i] * fam.reference_nodes[i][d]).sum();
                worst = worst.max((interp - xi[d]).abs());
                let gsum: f64 = dn.iter().map(|g| g[d]).sum();
                worst = worst.max(gsum.abs());
                let mut gd = [0.0; 3];
                for (g, x) in dn.iter().zip(fam.reference_nodes) {
                    for (acc, gv) in gd.iter_mut().zip(g) {
                        *acc += gv * x[d];
                    }
                }
                for (e, v) in gd.iter().enumerate() {
                    worst = worst.max((v - if d == e { 1.0 } else { 0.0 }).abs());
                }
            }
        }
        println!("{kind:?}: partition of unity / completeness error {worst:.1e}");
        assert!(worst < 1e-13, "{kind:?}: {worst}");
    }
}

#[test]
fn gradients_match_finite_differences() {
    let mut r = Lcg::new(11);
    let h = 1e-6;
    for kind in KINDS {
        let fam = family(kind).unwrap();
        let k = fam.node_count();
        let (mut np, mut nm, mut dn) = (vec![0.0; k], vec![0.0; k], vec![[0.0; 3]; k]);
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let xi = random_point(kind, &mut r);
            fam.gradients(xi, &mut dn);
            for d in 0..3 {
                let (mut xp, mut xm) = (xi, xi);
                xp[d] += h;
                xm[d] -= h;
                fam.shape(xp, &mut np);
                fam.shape(xm, &mut nm);
                for i in 0..k {
                    let fd = (np[i] - nm[i]) / (2.0 * h);
                    worst = worst.max((fd - dn[i][d]).abs());
                }
            }
        }
        println!("{kind:?}: max |∇N - FD| = {worst:.1e}");
        assert!(worst < 1e-8, "{kind:?}: {worst}");
    }
}

#[test]
fn tetrahedron_rules_are_exact_to_their_degree() {
    for deg in [1, 2, 5] {
        let rule = tet_rule(deg);
        assert_eq!(rule.degree, deg);
        let mut worst = 0.0f64;
        for a in 0..=deg {
            for b in 0..=deg - a {
                for c in 0..=deg - a - b {
                    let exact = fact(a) * fact(b) * fact(c) / fact(a + b + c + 3);
                    let q: f64 = rule
                        .points
                        .iter()
                        .zip(&rule.weights)
                        .map(|(p, w)| {
                            w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32)
                        })
                        .sum();
                    worst = worst.max((q - exact).abs() / exact);
                }
            }
        }
        println!(
            "tet rule degree {deg} ({} points): max rel error {worst:.1e}",
            rule.len()
        );
        assert!(worst < 1e-13, "degree {deg}: {worst}");
        assert!(rule.weights.iter().all(|&w| w > 0.0));
    }
}

#[test]
fn triangle_hex_and_wedge_rules_are_exact_to_their_degree() {
    let line = |a: usize| {
        if a % 2 == 1 {
            0.0
        } else {
            2.0 / (a as f64 + 1.0)
        }
    };
    for deg in [1, 2, 5] {
        let (p, w, d) = triangle_rule(deg);
        assert_eq!(d, deg);
        for a in 0..=deg {
            for b in 0..=deg - a {
                let exact = fact(a) * fact(b) / fact(a + b + 2);
                let q: f64 = p
                    .iter()
                    .zip(&w)
                    .map(|(p, w)| w * p[0].powi(a as i32) * p[1].powi(b as i32))
                    .sum();
                assert!(
                    (q - exact).abs() < 1e-14,
                    "triangle degree {deg}: x^{a} y^{b}"
                );
            }
        }
    }
    for n in 1..=4 {
        let rule = hex_gauss(n);
        let deg = 2 * n - 1;
        for a in 0..=deg {
            for b in 0..=deg {
                for c in 0..=deg {
                    let exact = line(a) * line(b) * line(c);
                    let q: f64 = rule
                        .points
                        .iter()
                        .zip(&rule.weights)
                        .map(|(p, w)| {
                            w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32)
                        })
                        .sum();
                    assert!((q - exact).abs() < 1e-13, "gauss {n}: {a} {b} {c}");
                }
            }
        }
    }
    let rule = wedge_rule(5, 3);
    for a in 0..=5 {
        for b in 0..=5 - a {
            for c in 0..=5 {
                let exact = fact(a) * fact(b) / fact(a + b + 2) * line(c);
                let q: f64 = rule
                    .points
                    .iter()
                    .zip(&rule.weights)
                    .map(|(p, w)| {
                        w * p[0].powi(a as i32) * p[1].powi(b as i32) * p[2].powi(c as i32)
                    })
                    .sum();
                assert!((q - exact).abs() < 1e-14, "wedge: {a} {b} {c}");
            }
        }
    }
}

#[test]
fn element_rules_integrate_the_reference_volume() {
    for kind in KINDS {
        let fam = family(kind).unwrap();
        for rule in [&fam.mass_rule, &fam.stiffness_rule] {
            let v: f64 = rule.weights.iter().sum();
            assert!((v - fam.reference_volume).abs() < 1e-14, "{kind:?}");
        }
    }
}
