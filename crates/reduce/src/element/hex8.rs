//! 8-node trilinear hexahedron (Gmsh type 5). Reference cell [−1,1]³, nodes
//! 0:(−1,−1,−1) 1:(1,−1,−1) 2:(1,1,−1) 3:(−1,1,−1) 4..7: the same at ζ = +1.
//!
//! Quadrature: mass with 3×3×3 Gauss (NᵢNⱼ det J has degree ≤ 4 in each variable for any
//! trilinear geometry: exact on every hex8), stiffness with 2×2×2 Gauss (exact on
//! parallelepipeds; on distorted hexes the integrand is rational and the rule is the usual
//! full integration, which still passes the patch test).

use super::quadrature::{hex_gauss, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Shape functions at reference point `xi` into `n` (length 8).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        n[i] = 0.125 * (1.0 + xi[0] * c[0]) * (1.0 + xi[1] * c[1]) * (1.0 + xi[2] * c[2]);
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 8).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        let a = 1.0 + xi[0] * c[0];
        let b = 1.0 + xi[1] * c[1];
        let d = 1.0 + xi[2] * c[2];
        dn[i] = [
            0.125 * c[0] * b * d,
            0.125 * a * c[1] * d,
            0.125 * a * b * c[2],
        ];
    }
}

/// Rule for the consistent mass (3×3×3 Gauss).
pub fn mass_rule() -> QuadratureRule {
    hex_gauss(3)
}

/// Rule for the stiffness (2×2×2 Gauss).
pub fn stiffness_rule() -> QuadratureRule {
    hex_gauss(2)
}
