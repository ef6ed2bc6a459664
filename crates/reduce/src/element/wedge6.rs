//! 6-node linear wedge / prism (Gmsh type 6). Reference cell: unit triangle (ξ, η) × ζ ∈ [−1,1],
//! nodes 0:(0,0,−1) 1:(1,0,−1) 2:(0,1,−1) 3:(0,0,1) 4:(1,0,1) 5:(0,1,1).
//!
//! Quadrature: mass with the 7-point degree-5 triangle rule × 3 Gauss points in ζ (NᵢNⱼ det J has
//! triangle degree ≤ 3 and ζ-degree ≤ 4 for any wedge6 geometry: exact on every wedge6),
//! stiffness with the 3-point degree-2 triangle rule × 2 Gauss points (exact on affine prisms).

use super::quadrature::{wedge_rule, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 6] = [
    [0.0, 0.0, -1.0],
    [1.0, 0.0, -1.0],
    [0.0, 1.0, -1.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
];

/// Triangle barycentric coordinates and their (ξ, η) derivatives.
pub(crate) fn triangle(xi: [f64; 3]) -> ([f64; 3], [[f64; 2]; 3]) {
    (
        [1.0 - xi[0] - xi[1], xi[0], xi[1]],
        [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]],
    )
}

/// Shape functions at reference point `xi` into `n` (length 6).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    let (l, _) = triangle(xi);
    for i in 0..3 {
        n[i] = l[i] * 0.5 * (1.0 - xi[2]);
        n[i + 3] = l[i] * 0.5 * (1.0 + xi[2]);
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 6).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    let (l, dl) = triangle(xi);
    for i in 0..3 {
        let lo = 0.5 * (1.0 - xi[2]);
        let hi = 0.5 * (1.0 + xi[2]);
        dn[i] = [dl[i][0] * lo, dl[i][1] * lo, -0.5 * l[i]];
        dn[i + 3] = [dl[i][0] * hi, dl[i][1] * hi, 0.5 * l[i]];
    }
}

/// Rule for the consistent mass (triangle degree 5 × 3 Gauss points).
pub fn mass_rule() -> QuadratureRule {
    wedge_rule(5, 3)
}

/// Rule for the stiffness (triangle degree 2 × 2 Gauss points).
pub fn stiffness_rule() -> QuadratureRule {
    wedge_rule(2, 2)
}
