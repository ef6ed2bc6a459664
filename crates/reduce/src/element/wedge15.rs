//! 15-node serendipity wedge / prism (Gmsh type 18). Reference cell: unit triangle × [−1,1];
//! corners as wedge6, edge nodes in Gmsh order 6:(0,1) 7:(0,2) 8:(0,3) 9:(1,2) 10:(1,4)
//! 11:(2,5) 12:(3,4) 13:(3,5) 14:(4,5).
//!
//! Quadrature: 7-point degree-5 triangle rule × 3 Gauss points in ζ for mass and stiffness:
//! the stiffness is exact on affine prisms; the mass matrix entries (NᵢNⱼ of triangle degree 4,
//! ζ-degree 4) are exact on affine prisms; the total mass ρ∫det J is exact for any wedge15
//! geometry, curved included (det J has triangle degree ≤ 4 and ζ-degree ≤ 5).

use super::quadrature::{wedge_rule, QuadratureRule};
use super::wedge6::triangle;

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 15] = [
    [0.0, 0.0, -1.0],
    [1.0, 0.0, -1.0],
    [0.0, 1.0, -1.0],
    [0.0, 0.0, 1.0],
    [1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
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

/// Role of a node: a corner (triangle vertex, ζ side), a triangle-edge node (two triangle
/// vertices, ζ side) or a vertical-edge node (triangle vertex, ζ = 0).
#[derive(Clone, Copy)]
enum Role {
    Corner(usize, f64),
    TriangleEdge(usize, usize, f64),
    Vertical(usize),
}

const ROLES: [Role; 15] = [
    Role::Corner(0, -1.0),
    Role::Corner(1, -1.0),
    Role::Corner(2, -1.0),
    Role::Corner(0, 1.0),
    Role::Corner(1, 1.0),
    Role::Corner(2, 1.0),
    Role::TriangleEdge(0, 1, -1.0),
    Role::TriangleEdge(0, 2, -1.0),
    Role::Vertical(0),
    Role::TriangleEdge(1, 2, -1.0),
    Role::Vertical(1),
    Role::Vertical(2),
    Role::TriangleEdge(0, 1, 1.0),
    Role::TriangleEdge(0, 2, 1.0),
    Role::TriangleEdge(1, 2, 1.0),
];

/// Shape functions at reference point `xi` into `n` (length 15).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    let (l, _) = triangle(xi);
    let z = xi[2];
    for (i, role) in ROLES.iter().enumerate() {
        n[i] = match *role {
            Role::Corner(a, s) => {
                0.5 * l[a] * (2.0 * l[a] - 1.0) * (1.0 + s * z) - 0.5 * l[a] * (1.0 - z * z)
            }
            Role::TriangleEdge(a, b, s) => 2.0 * l[a] * l[b] * (1.0 + s * z),
            Role::Vertical(a) => l[a] * (1.0 - z * z),
        };
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 15).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    let (l, dl) = triangle(xi);
    let z = xi[2];
    for (i, role) in ROLES.iter().enumerate() {
        dn[i] = match *role {
            Role::Corner(a, s) => {
                let d_l = 0.5 * (4.0 * l[a] - 1.0) * (1.0 + s * z) - 0.5 * (1.0 - z * z);
                let d_z = 0.5 * l[a] * (2.0 * l[a] - 1.0) * s + l[a] * z;
                [d_l * dl[a][0], d_l * dl[a][1], d_z]
            }
            Role::TriangleEdge(a, b, s) => {
                let f = 2.0 * (1.0 + s * z);
                [
                    f * (dl[a][0] * l[b] + l[a] * dl[b][0]),
                    f * (dl[a][1] * l[b] + l[a] * dl[b][1]),
                    2.0 * l[a] * l[b] * s,
                ]
            }
            Role::Vertical(a) => {
                let f = 1.0 - z * z;
                [f * dl[a][0], f * dl[a][1], -2.0 * z * l[a]]
            }
        };
    }
}

/// Rule for the consistent mass (triangle degree 5 × 3 Gauss points).
pub fn mass_rule() -> QuadratureRule {
    wedge_rule(5, 3)
}

/// Rule for the stiffness (triangle degree 5 × 3 Gauss points).
pub fn stiffness_rule() -> QuadratureRule {
    wedge_rule(5, 3)
}
