//! 10-node quadratic tetrahedron (Gmsh type 11), isoparametric. Reference cell: unit
//! tetrahedron; corner nodes as tet4, edge nodes (Gmsh order) 4:(0,1) 5:(1,2) 6:(2,0) 7:(3,0)
//! 8:(3,2) 9:(3,1). Edge nodes need not be at the edge midpoints (curved elements work; the
//! geometry is then quadratic and det J varies).
//!
//! Quadrature: mass with the 14-point degree-5 rule (NᵢNⱼ is degree 4: exact for straight-sided
//! elements; the total mass ρ∫det J is exact also for curved ones, det J being cubic),
//! stiffness with the 4-point degree-2 rule (exact for straight-sided elements; approximate on
//! curved ones, where the integrand is rational).

use super::quadrature::{tet_rule, QuadratureRule};

/// Reference coordinates of the nodes, Gmsh order.
pub const REFERENCE_NODES: [[f64; 3]; 10] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.5, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.0, 0.5, 0.0],
    [0.0, 0.0, 0.5],
    [0.0, 0.5, 0.5],
    [0.5, 0.0, 0.5],
];

/// Corner pairs of the edge nodes 4..9 (Gmsh order).
pub const EDGES: [(usize, usize); 6] = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)];

const DL: [[f64; 3]; 4] = [
    [-1.0, -1.0, -1.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];

fn barycentric(xi: [f64; 3]) -> [f64; 4] {
    [1.0 - xi[0] - xi[1] - xi[2], xi[0], xi[1], xi[2]]
}

/// Shape functions at reference point `xi` into `n` (length 10).
pub fn shape(xi: [f64; 3], n: &mut [f64]) {
    let l = barycentric(xi);
    for i in 0..4 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
    }
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        n[4 + e] = 4.0 * l[a] * l[b];
    }
}

/// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length 10).
pub fn gradients(xi: [f64; 3], dn: &mut [[f64; 3]]) {
    let l = barycentric(xi);
    for i in 0..4 {
        let f = 4.0 * l[i] - 1.0;
        dn[i] = [f * DL[i][0], f * DL[i][1], f * DL[i][2]];
    }
    for (e, &(a, b)) in EDGES.iter().enumerate() {
        let mut g = [0.0; 3];
        for (d, gd) in g.iter_mut().enumerate() {
            *gd = 4.0 * (l[b] * DL[a][d] + l[a] * DL[b][d]);
        }
        dn[4 + e] = g;
    }
}

/// Rule for the consistent mass (degree 5, 14 points).
pub fn mass_rule() -> QuadratureRule {
    tet_rule(5)
}

/// Rule for the stiffness (degree 2, 4 points).
pub fn stiffness_rule() -> QuadratureRule {
    tet_rule(2)
}
