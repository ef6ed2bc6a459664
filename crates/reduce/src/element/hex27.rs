//! 27-node triquadratic hexahedron (Gmsh type 12). Reference cell [−1,1]³; nodes 0..19 as
//! hex20, face nodes 20:(ζ=−1) 21:(η=−1) 22:(ξ=−1) 23:(ξ=+1) 24:(η=+1) 25:(ζ=+1), 26: centre.
//! Shape functions are tensor products of 1-D quadratic Lagrange polynomials at −1, 0, 1.
//!
//! Quadrature: 3×3×3 Gauss for mass and stiffness: exact on parallelepipeds; the total mass
//! is exact for any geometry (det J has degree ≤ 5 in each variable).

use super::quadrature::{hex_gauss, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 27] = [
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
    [0.0, 0.0, -1.0],
    [0.0, -1.0, 0.0],
    [-1.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0],
];

/// 1-D quadratic Lagrange polynomial of the node at `c` ∈ {−1, 0, 1}, and its derivative, at `x`.
fn lagrange(c: f64, x: f64) -> (f64, f64) {
    if c == 0.0 {
        (1.0 - x * x, -2.0 * x)
    } else {
        (0.5 * x * (x + c), x + 0.5 * c)
    }
}

/// Shape functions at reference point `xi` into `n` (length 27).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        n[i] = lagrange(c[0], xi[0]).0 * lagrange(c[1], xi[1]).0 * lagrange(c[2], xi[2]).0;
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 27).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    for (i, c) in REFERENCE_NODES.iter().enumerate() {
        let (lx, dx) = lagrange(c[0], xi[0]);
        let (ly, dy) = lagrange(c[1], xi[1]);
        let (lz, dz) = lagrange(c[2], xi[2]);
        dn[i] = [dx * ly * lz, lx * dy * lz, lx * ly * dz];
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
