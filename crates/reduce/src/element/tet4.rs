//! 4-node linear tetrahedron (Gmsh type 4). Reference cell: unit tetrahedron, nodes
//! 0:(0,0,0) 1:(1,0,0) 2:(0,1,0) 3:(0,0,1).
//!
//! Quadrature: mass with the 4-point degree-2 rule (exact: NᵢNⱼ is quadratic and det J constant),
//! stiffness with 1 point (exact: constant gradients). Exact on every tet4.

use super::quadrature::{tet_rule, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

/// Shape functions at reference point `xi` into `n` (length 4).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    let [x, y, z] = xi;
    n[0] = 1.0 - x - y - z;
    n[1] = x;
    n[2] = y;
    n[3] = z;
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 4).
pub fn gradients(_xi: [f64; 3], dn: &mut [[f64; 3]]) {
    dn[0] = [-1.0, -1.0, -1.0];
    dn[1] = [1.0, 0.0, 0.0];
    dn[2] = [0.0, 1.0, 0.0];
    dn[3] = [0.0, 0.0, 1.0];
}

/// Rule for the consistent mass (degree 2, 4 points).
pub fn mass_rule() -> QuadratureRule {
    tet_rule(2)
}

/// Rule for the stiffness (degree 0 integrand, 1 point).
pub fn stiffness_rule() -> QuadratureRule {
    tet_rule(1)
}
