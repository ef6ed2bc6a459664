//! Test support shared by the element and assembly tests: deterministic random numbers,
//! single distorted elements and structured box meshes of every solid family (built in code,
//! Gmsh node order).
#![allow(dead_code)]

use std::collections::HashMap;

use faer::sparse::SparseColMat;
use faer::Mat;
use flexbody_io::{ElementBlock, ElementKind, Mesh};
use flexbody_reduce::element::family;

/// Deterministic pseudo-random numbers in [−1, 1] (64-bit LCG).
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Lcg {
        Lcg(seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407))
    }
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The linear family whose corners a higher-order family shares.
pub fn linear_of(kind: ElementKind) -> ElementKind {
    match kind {
        ElementKind::Tet4 | ElementKind::Tet10 => ElementKind::Tet4,
        ElementKind::Hex8 | ElementKind::Hex20 | ElementKind::Hex27 => ElementKind::Hex8,
        ElementKind::Wedge6 | ElementKind::Wedge15 => ElementKind::Wedge6,
        k => panic!("{k:?} is not solid"),
    }
}

/// For every node of `kind`: the linear-family weights of the corners (Nᵢ of the linear family
/// at the node's reference point): 1 at one corner for corners, ½,½ for edge nodes, etc.
pub fn corner_weights(kind: ElementKind) -> Vec<Vec<(usize, f64)>> {
    let fam = family(kind).unwrap();
    let lin = family(linear_of(kind)).unwrap();
    let kc = lin.node_count();
    let mut n = vec![0.0; kc];
    fam.reference_nodes
        .iter()
        .map(|xi| {
            lin.shape(*xi, &mut n);
            (0..kc)
                .filter(|&c| n[c].abs() > 1e-12)
                .map(|c| (c, n[c]))
                .collect()
        })
        .collect()
}

/// Nodes of one element of `kind` whose corners are `map(reference corner)`; non-corner nodes
/// are the linear interpolation of the corners (straight edges) plus `bend(reference point)`.
pub fn element_nodes(
    kind: ElementKind,
    map: impl Fn([f64; 3]) -> [f64; 3],
    bend: impl Fn([f64; 3]) -> [f64; 3],
) -> Vec<[f64; 3]> {
    let fam = family(kind).unwrap();
    let lin = family(linear_of(kind)).unwrap();
    let corners: Vec<[f64; 3]> = lin.reference_nodes.iter().map(|&x| map(x)).collect();
    corner_weights(kind)
        .iter()
        .zip(fam.reference_nodes)
        .map(|(w, xi)| {
            let mut p = [0.0; 3];
            for &(c, wc) in w {
                for d in 0..3 {
                    p[d] += wc * corners[c][d];
                }
            }
            if w.len() > 1 {
                let b = bend(*xi);
                for d in 0..3 {
                    p[d] += b[d];
                }
            }
            p
        })
        .collect()
}

/// A distorted but valid element: an affine map with a random matrix near a rotation-free
/// stretch, plus a smooth non-affine term of size `warp` on the corners; extra nodes on straight
/// edges, or bent by `bend` (reference-coordinate displacement of size `bend`) if `bend > 0`.
pub fn distorted_element(kind: ElementKind, seed: u64, warp: f64, bend: f64) -> Vec<[f64; 3]> {
    let mut r = Lcg::new(seed);
    let mut a = [[0.0; 3]; 3];
    for (i, row) in a.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i == j {
                1.0 + 0.3 * r.next()
            } else {
                0.25 * r.next()
            };
        }
    }
    let shift = [r.next(), r.next(), r.next()];
    let coeff: Vec<f64> = (0..9).map(|_| r.next()).collect();
    let map = move |x: [f64; 3]| {
        let nl = [
            warp * (coeff[0] * x[1] * x[2] + coeff[1] * x[0] * x[0] + coeff[2] * x[1]),
            warp * (coeff[3] * x[0] * x[2] + coeff[4] * x[1] * x[1] + coeff[5] * x[2]),
            warp * (coeff[6] * x[0] * x[1] + coeff[7] * x[2] * x[2] + coeff[8] * x[0]),
        ];
        let y = [x[0] + nl[0], x[1] + nl[1], x[2] + nl[2]];
        let mut out = shift;
        for i in 0..3 {
            for j in 0..3 {
                out[i] += a[i][j] * y[j];
            }
        }
        out
    };
    let bend_map = move |x: [f64; 3]| {
        [
            bend * (x[1] * x[2] + 0.5 * x[0]).sin(),
            bend * (x[0] * x[2] - 0.3 * x[1]).cos(),
            bend * (x[0] + x[1] * x[1]).sin(),
        ]
    };
    element_nodes(kind, map, bend_map)
}

/// Corner lists (linear-family order, lattice vertex offsets (i,j,k) ∈ {0,1}³) of the cells a
/// unit cube is split into for `kind`.
fn cube_cells(kind: ElementKind) -> Vec<Vec<[usize; 3]>> {
    match linear_of(kind) {
        ElementKind::Hex8 => vec![vec![
            [0, 0, 0],
            [1, 0, 0],
            [1, 1, 0],
            [0, 1, 0],
            [0, 0, 1],
            [1, 0, 1],
            [1, 1, 1],
            [0, 1, 1],
        ]],
        ElementKind::Wedge6 => vec![
            vec![
                [0, 0, 0],
                [1, 0, 0],
                [1, 1, 0],
                [0, 0, 1],
                [1, 0, 1],
                [1, 1, 1],
            ],
            vec![
                [0, 0, 0],
                [1, 1, 0],
                [0, 1, 0],
                [0, 0, 1],
                [1, 1, 1],
                [0, 1, 1],
            ],
        ],
        ElementKind::Tet4 => {
            // Kuhn (Freudenthal) split: one tet per axis permutation, conforming across cubes.
            let perms = [
                [0, 1, 2],
                [0, 2, 1],
                [1, 0, 2],
                [1, 2, 0],
                [2, 0, 1],
                [2, 1, 0],
            ];
            perms
                .iter()
                .map(|p| {
                    let mut v = [0usize; 3];
                    let mut tet = vec![v];
                    for &axis in p {
                        v[axis] = 1;
                        tet.push(v);
                    }
                    tet
                })
                .collect()
        }
        _ => unreachable!(),
    }
}

fn signed_volume(p: &[[f64; 3]]) -> f64 {
    let d = |a: usize| [p[a][0] - p[0][0], p[a][1] - p[0][1], p[a][2] - p[0][2]];
    let (u, v, w) = (d(1), d(2), d(3));
    u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0])
}

/// A structured box mesh [0,lx]×[0,ly]×[0,lz] with `cells` cubes per direction, each split
/// into elements of `kind`. Interior lattice vertices are moved randomly by up to
/// `distortion`·(cell size) per direction (boundary vertices stay on the box faces, moved only
/// tangentially is not done: they stay put). Higher-order nodes sit on straight edges / faces,
/// plus `bend(x)` if given (curved elements). One region "solid"; node tags = index + 1.
pub fn box_mesh(
    kind: ElementKind,
    cells: [usize; 3],
    size: [f64; 3],
    distortion: f64,
    seed: u64,
    bend: Option<&dyn Fn([f64; 3]) -> [f64; 3]>,
) -> Mesh {
    let [nx, ny, nz] = cells;
    let h = [
        size[0] / nx as f64,
        size[1] / ny as f64,
        size[2] / nz as f64,
    ];
    let vid = |i: usize, j: usize, k: usize| (k * (ny + 1) + j) * (nx + 1) + i;
    let mut rng = Lcg::new(seed);
    let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1) * (nz + 1));
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                let idx = [i, j, k];
                let mut p = [i as f64 * h[0], j as f64 * h[1], k as f64 * h[2]];
                let interior = (0..3).all(|d| idx[d] > 0 && idx[d] < cells[d]);
                for d in 0..3 {
                    let r = rng.next();
                    if interior {
                        p[d] += distortion * h[d] * r;
                    }
                }
                nodes.push(p);
            }
        }
    }
    let fam = family(kind).unwrap();
    let weights = corner_weights(kind);
    let templates = cube_cells(kind);
    let mut extra: HashMap<Vec<u32>, u32> = HashMap::new();
    let mut connectivity = Vec::new();
    let mut count = 0;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                for t in &templates {
                    let mut corners: Vec<u32> = t
                        .iter()
                        .map(|o| vid(i + o[0], j + o[1], k + o[2]) as u32)
                        .collect();
                    if linear_of(kind) == ElementKind::Tet4 {
                        let p: Vec<[f64; 3]> = corners.iter().map(|&c| nodes[c as usize]).collect();
                        if signed_volume(&p) < 0.0 {
                            corners.swap(1, 2);
                        }
                    }
                    for w in &weights {
                        if w.len() == 1 {
                            connectivity.push(corners[w[0].0]);
                            continue;
                        }
                        let mut key: Vec<u32> = w.iter().map(|&(c, _)| corners[c]).collect();
                        key.sort_unstable();
                        let id = *extra.entry(key).or_insert_with(|| {
                            let mut p = [0.0; 3];
                            for &(c, wc) in w {
                                for d in 0..3 {
                                    p[d] += wc * nodes[corners[c] as usize][d];
                                }
                            }
                            if let Some(b) = bend {
                                let dp = b(p);
                                for d in 0..3 {
                                    p[d] += dp[d];
                                }
                            }
                            nodes.push(p);
                            (nodes.len() - 1) as u32
                        });
                        connectivity.push(id);
                    }
                    count += 1;
                }
            }
        }
    }
    debug_assert_eq!(connectivity.len(), count * fam.node_count());
    let node_tags = (1..=nodes.len() as i64).collect();
    Mesh {
        nodes,
        node_tags,
        volumes: vec![ElementBlock {
            kind,
            group: "solid".to_string(),
            tags: (1..=count as i64).collect(),
            connectivity,
        }],
        surfaces: vec![],
        node_sets: Default::default(),
    }
}

/// Dense copy of a sparse matrix.
pub fn dense(a: &SparseColMat<usize, f64>) -> Mat<f64> {
    let mut m = Mat::<f64>::zeros(a.nrows(), a.ncols());
    let sym = a.symbolic();
    let (cp, ri, v) = (sym.col_ptr(), sym.row_idx(), a.val());
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            m[(ri[p], j)] += v[p];
        }
    }
    m
}

/// y = A x for a sparse A.
pub fn spmv(a: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let sym = a.symbolic();
    let (cp, ri, v) = (sym.col_ptr(), sym.row_idx(), a.val());
    let mut y = vec![0.0; a.nrows()];
    for j in 0..a.ncols() {
        for p in cp[j]..cp[j + 1] {
            y[ri[p]] += v[p] * x[j];
        }
    }
    y
}

/// The six rigid-body fields at nodes `x` (interleaved DOFs): 3 translations and 3
/// infinitesimal rotations about the centroid.
pub fn rigid_modes(x: &[[f64; 3]]) -> Vec<Vec<f64>> {
    let n = x.len();
    let mut c = [0.0; 3];
    for p in x {
        for d in 0..3 {
            c[d] += p[d] / n as f64;
        }
    }
    let mut modes = Vec::new();
    for d in 0..3 {
        let mut u = vec![0.0; 3 * n];
        for i in 0..n {
            u[3 * i + d] = 1.0;
        }
        modes.push(u);
    }
    for axis in 0..3 {
        let mut w = [0.0; 3];
        w[axis] = 1.0;
        let mut u = vec![0.0; 3 * n];
        for (i, p) in x.iter().enumerate() {
            let r = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            u[3 * i] = w[1] * r[2] - w[2] * r[1];
            u[3 * i + 1] = w[2] * r[0] - w[0] * r[2];
            u[3 * i + 2] = w[0] * r[1] - w[1] * r[0];
        }
        modes.push(u);
    }
    modes
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// An independent high-order rule on the reference cell of `kind` (not the element's own):
/// 4-point Gauss per direction, collapsed (Duffy) onto the tetrahedron / triangle. Exact for
/// degree 7 per cube variable, i.e. total degree ≥ 5 on the tetrahedron.
pub fn high_order_rule(kind: ElementKind) -> Vec<([f64; 3], f64)> {
    use flexbody_reduce::element::quadrature::gauss_legendre;
    let (x, w) = gauss_legendre(4);
    // map [-1,1] → [0,1]
    let t: Vec<f64> = x.iter().map(|v| 0.5 * (v + 1.0)).collect();
    let wt: Vec<f64> = w.iter().map(|v| 0.5 * v).collect();
    let mut out = Vec::new();
    match linear_of(kind) {
        ElementKind::Hex8 => {
            for a in 0..4 {
                for b in 0..4 {
                    for c in 0..4 {
                        out.push(([x[a], x[b], x[c]], w[a] * w[b] * w[c]));
                    }
                }
            }
        }
        ElementKind::Tet4 => {
            for a in 0..4 {
                for b in 0..4 {
                    for c in 0..4 {
                        let (u, v, s) = (t[a], t[b], t[c]);
                        let p = [u, v * (1.0 - u), s * (1.0 - u) * (1.0 - v)];
                        let jac = (1.0 - u) * (1.0 - u) * (1.0 - v);
                        out.push((p, wt[a] * wt[b] * wt[c] * jac));
                    }
                }
            }
        }
        ElementKind::Wedge6 => {
            for a in 0..4 {
                for b in 0..4 {
                    for c in 0..4 {
                        let (u, v) = (t[a], t[b]);
                        let p = [u, v * (1.0 - u), x[c]];
                        out.push((p, wt[a] * wt[b] * (1.0 - u) * w[c]));
                    }
                }
            }
        }
        _ => unreachable!(),
    }
    out
}

/// Jacobian determinant of an element with nodes `coords` at reference point `xi`.
pub fn det_j(kind: ElementKind, coords: &[[f64; 3]], xi: [f64; 3]) -> f64 {
    let fam = family(kind).unwrap();
    let mut dn = vec![[0.0; 3]; fam.node_count()];
    fam.gradients(xi, &mut dn);
    let mut j = [[0.0; 3]; 3];
    for (x, g) in coords.iter().zip(&dn) {
        for r in 0..3 {
            for c in 0..3 {
                j[r][c] += x[r] * g[c];
            }
        }
    }
    j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0])
}

/// A one-element mesh (region `region`, element tag `tag`).
pub fn single_element_mesh(
    kind: ElementKind,
    coords: Vec<[f64; 3]>,
    region: &str,
    tag: i64,
) -> Mesh {
    let n = coords.len();
    Mesh {
        nodes: coords,
        node_tags: (1..=n as i64).collect(),
        volumes: vec![ElementBlock {
            kind,
            group: region.to_string(),
            tags: vec![tag],
            connectivity: (0..n as u32).collect(),
        }],
        surfaces: vec![],
        node_sets: Default::default(),
    }
}

/// Every solid kind.
pub const KINDS: [ElementKind; 7] = [
    ElementKind::Tet4,
    ElementKind::Tet10,
    ElementKind::Hex8,
    ElementKind::Hex20,
    ElementKind::Hex27,
    ElementKind::Wedge6,
    ElementKind::Wedge15,
];

/// True for quadratic families.
pub fn is_quadratic(kind: ElementKind) -> bool {
    kind != linear_of(kind)
}
