//! Patch tests: a box of distorted elements with a linear displacement imposed on the boundary
//! nodes reproduces it at the interior nodes and gives exactly the constant stress.

use crate::element_support;

use element_support::{box_mesh, dense, det_j, high_order_rule, KINDS};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use flexbody_io::{ElementKind, Mesh};
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::element::{family, physical_gradients};
use flexbody_reduce::material::{Material, Materials};

const A: [[f64; 3]; 3] = [
    [1.0e-3, 2.0e-4, -3.0e-4],
    [-1.0e-4, -5.0e-4, 4.0e-4],
    [3.0e-4, 1.5e-4, 8.0e-4],
];
const C: [f64; 3] = [1.0e-4, -2.0e-4, 3.0e-4];

fn linear_field(x: &[f64; 3]) -> [f64; 3] {
    let mut u = C;
    for i in 0..3 {
        for j in 0..3 {
            u[i] += A[i][j] * x[j];
        }
    }
    u
}

/// (max nodal displacement error / max |u|, max stress error / max |σ|).
fn patch_errors(mesh: &Mesh, mat: &Material) -> (f64, f64) {
    let fe = assemble(mesh, &Materials::uniform(*mat)).unwrap();
    let n = mesh.node_count();
    let on_boundary = |p: &[f64; 3]| {
        p.iter()
            .any(|&c| c.abs() < 1e-12 || (c - 1.0).abs() < 1e-12)
    };
    let exact: Vec<f64> = mesh.nodes.iter().flat_map(linear_field).collect();
    let free: Vec<usize> = (0..3 * n)
        .filter(|&d| !on_boundary(&mesh.nodes[d / 3]))
        .collect();
    let fixed: Vec<usize> = (0..3 * n)
        .filter(|&d| on_boundary(&mesh.nodes[d / 3]))
        .collect();
    assert!(!free.is_empty());
    let k = dense(&fe.stiffness);
    let kii = Mat::<f64>::from_fn(free.len(), free.len(), |r, c| k[(free[r], free[c])]);
    let rhs = Mat::<f64>::from_fn(free.len(), 1, |r, _| {
        -fixed
            .iter()
            .map(|&c| k[(free[r], c)] * exact[c])
            .sum::<f64>()
    });
    let sol = kii.llt(Side::Lower).unwrap().solve(&rhs);
    let mut u = exact.clone();
    for (r, &d) in free.iter().enumerate() {
        u[d] = sol[(r, 0)];
    }
    let umax = exact.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let uerr = free
        .iter()
        .fold(0.0f64, |a, &d| a.max((u[d] - exact[d]).abs()))
        / umax;

    let mut strain_exact = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            strain_exact[i][j] = 0.5 * (A[i][j] + A[j][i]);
        }
    }
    let s_exact = mat.stress(&strain_exact);
    let smax = s_exact.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut serr = 0.0f64;
    for block in &mesh.volumes {
        let fam = family(block.kind).unwrap();
        let mut g = vec![[0.0; 3]; fam.node_count()];
        for e in 0..block.len() {
            let conn = block.element(e);
            let x: Vec<[f64; 3]> = conn.iter().map(|&i| mesh.nodes[i as usize]).collect();
            for p in &fam.stiffness_rule.points {
                physical_gradients(fam, &x, *p, &mut g).unwrap();
                let mut h = [[0.0; 3]; 3];
                for (a, &node) in conn.iter().enumerate() {
                    for i in 0..3 {
                        for j in 0..3 {
                            h[i][j] += u[3 * node as usize + i] * g[a][j];
                        }
                    }
                }
                let mut eps = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        eps[i][j] = 0.5 * (h[i][j] + h[j][i]);
                    }
                }
                let s = mat.stress(&eps);
                for i in 0..3 {
                    for j in 0..3 {
                        serr = serr.max((s[i][j] - s_exact[i][j]).abs() / smax);
                    }
                }
            }
        }
    }
    (uerr, serr)
}

/// Largest (max det J − min det J)/max det J over the high-order points of any element.
fn det_j_spread(mesh: &Mesh) -> f64 {
    let block = &mesh.volumes[0];
    let mut worst = 0.0f64;
    for e in 0..block.len() {
        let x: Vec<[f64; 3]> = block
            .element(e)
            .iter()
            .map(|&i| mesh.nodes[i as usize])
            .collect();
        let d: Vec<f64> = high_order_rule(block.kind)
            .iter()
            .map(|(p, _)| det_j(block.kind, &x, *p))
            .collect();
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        worst = worst.max((hi - lo) / hi);
    }
    worst
}

#[test]
fn distorted_patches_reproduce_linear_fields_and_constant_stress() {
    let mat = Material::preset("titanium").unwrap();
    for kind in KINDS {
        let mesh = box_mesh(kind, [3, 3, 3], [1.0, 1.0, 1.0], 0.2, 17, None);
        let (uerr, serr) = patch_errors(&mesh, &mat);
        println!(
            "{kind:?}: {} elements, {} nodes: displacement error {uerr:.1e}, stress error {serr:.1e}",
            mesh.volume_element_count(),
            mesh.node_count()
        );
        assert!(uerr < 1e-10 && serr < 1e-9, "{kind:?}: {uerr} {serr}");
    }
}

/// Curved quadratic elements (interior edge nodes moved off the midpoints, det J varying by
/// 60–80 % inside an element): the linear field is still in the isoparametric space, and the
/// patch test holds to round-off with the standard rules.
#[test]
fn curved_quadratic_patches() {
    let mat = Material::preset("steel").unwrap();
    let bend = |x: [f64; 3]| {
        // zero on the box faces, so boundary nodes stay on the boundary
        let pi = std::f64::consts::PI;
        let s = (pi * x[0]).sin() * (pi * x[1]).sin() * (pi * x[2]).sin();
        [0.03 * s, -0.02 * s, 0.025 * s]
    };
    for kind in [
        ElementKind::Tet10,
        ElementKind::Hex20,
        ElementKind::Hex27,
        ElementKind::Wedge15,
    ] {
        let mesh = box_mesh(kind, [3, 3, 3], [1.0, 1.0, 1.0], 0.1, 5, Some(&bend));
        let (uerr, serr) = patch_errors(&mesh, &mat);
        let curvature = det_j_spread(&mesh);
        println!(
            "{kind:?} curved (max det J spread in an element {curvature:.2}): \
             displacement error {uerr:.1e}, stress error {serr:.1e}"
        );
        assert!(curvature > 0.05, "{kind:?}: the elements are not curved");
        assert!(uerr < 1e-10 && serr < 1e-9, "{kind:?}: {uerr} {serr}");
    }
}
