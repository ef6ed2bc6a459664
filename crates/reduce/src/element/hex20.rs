//! 20-node serendipity hexahedron (Gmsh type 17). Reference cell [−1,1]³; corners as hex8,
//! edge nodes in Gmsh order 8:(0,1) 9:(0,3) 10:(0,4) 11:(1,2) 12:(1,5) 13:(2,3) 14:(2,6)
//! 15:(3,7) 16:(4,5) 17:(4,7) 18:(5,6) 19:(6,7).
//!
//! Quadrature: 3×3×3 Gauss for mass and stiffness: exact on parallelepipeds (integrands of
//! degree ≤ 4 in each variable); the total mass ρ∫det J is exact for any geometry (det J has
//! degree ≤ 5 in each variable).

use super::quadrature::{hex_gauss, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 20] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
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

/// Shape functions at reference point `xi` into `n` (length 20).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        n[i] = match c.iter().position(|&v| v == 0.0) {
            None => {
                let s = xi[0] * c[0] + xi[1] * c[1] + xi[2] * c[2] - 2.0;
                0.125 * (1.0 + xi[0] * c[0]) * (1.0 + xi[1] * c[1]) * (1.0 + xi[2] * c[2]) * s
            }
            Some(d) => {
                let (p, q) = ((d + 1) % 3, (d + 2) % 3);
                0.25 * (1.0 - xi[d] * xi[d]) * (1.0 + xi[p] * c[p]) * (1.0 + xi[q] * c[q])
            }
        };
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 20).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        dn[i] = match c.iter().position(|&v| v == 0.0) {
            None => {
                let f = [1.0 + xi[0] * c[0], 1.0 + xi[1] * c[1], 1.0 + xi[2] * c[2]];
                let s = xi[0] * c[0] + xi[1] * c[1] + xi[2] * c[2] - 2.0;
                let mut g = [0.0; 3];
                for (d, gd) in g.iter_mut().enumerate() {
                    let (p, q) = ((d + 1) % 3, (d + 2) % 3);
                    *gd = 0.125 * c[d] * f[p] * f[q] * (s + f[d]);
                }
                g
            }
            Some(d) => {
                let (p, q) = ((d + 1) % 3, (d + 2) % 3);
                let bubble = 1.0 - xi[d] * xi[d];
                let fp = 1.0 + xi[p] * c[p];
                let fq = 1.0 + xi[q] * c[q];
                let mut g = [0.0; 3];
                g[d] = -0.5 * xi[d] * fp * fq;
                g[p] = 0.25 * bubble * c[p] * fq;
                g[q] = 0.25 * bubble * fp * c[q];
                g
            }
        };
    }
}

/// Rule for the consistent mass (3×3×3 Gauss).
pub fn mass_rule() -> QuadratureRule {
    hex_gauss(3)
}

/// Rule for the stiffness (3×3×3 Gauss).
pub fn stiffness_rule() -> QuadratureRule {
    hex_gauss(3)
}
