//! Mesh topology helpers, pure combinatorics on a [`Mesh`]: the boundary surface for drawing,
//! connected components of the volume mesh, nodes no volume element uses.

use std::collections::HashMap;

use crate::mesh::{ElementKind, Mesh};

/// Outward faces of a positively oriented element, as element-local corner indices.
fn corner_faces(kind: ElementKind) -> &'static [&'static [usize]] {
    use ElementKind::*;
    match kind {
        Tet4 | Tet10 => &[&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3]],
        Hex8 | Hex20 | Hex27 => &[
            &[0, 3, 2, 1],
            &[4, 5, 6, 7],
            &[0, 1, 5, 4],
            &[1, 2, 6, 5],
            &[2, 3, 7, 6],
            &[0, 4, 7, 3],
        ],
        Wedge6 | Wedge15 => &[
            &[0, 2, 1],
            &[3, 4, 5],
            &[0, 1, 4, 3],
            &[1, 2, 5, 4],
            &[0, 3, 5, 2],
        ],
        Tri3 | Tri6 | Quad4 | Quad8 | Quad9 => &[],
    }
}

/// Number of corner nodes of a volume kind.
fn corner_count(kind: ElementKind) -> usize {
    use ElementKind::*;
    match kind {
        Tet4 | Tet10 => 4,
        Hex8 | Hex20 | Hex27 => 8,
        Wedge6 | Wedge15 => 6,
        Tri3 | Tri6 => 3,
        Quad4 | Quad8 | Quad9 => 4,
    }
}

/// Gmsh's midside node of edge `(a, b)` (element-local corners), for quadratic kinds.
fn midside(kind: ElementKind, a: usize, b: usize) -> Option<usize> {
    use ElementKind::*;
    let edges: &[(usize, usize, usize)] = match kind {
        Tet10 => &[
            (0, 1, 4),
            (1, 2, 5),
            (0, 2, 6),
            (0, 3, 7),
            (2, 3, 8),
            (1, 3, 9),
        ],
        Hex20 | Hex27 => &[
            (0, 1, 8),
            (0, 3, 9),
            (0, 4, 10),
            (1, 2, 11),
            (1, 5, 12),
            (2, 3, 13),
            (2, 6, 14),
            (3, 7, 15),
            (4, 5, 16),
            (4, 7, 17),
            (5, 6, 18),
            (6, 7, 19),
        ],
        Wedge15 => &[
            (0, 1, 6),
            (0, 2, 7),
            (0, 3, 8),
            (1, 2, 9),
            (1, 4, 10),
            (2, 5, 11),
            (3, 4, 12),
            (3, 5, 13),
            (4, 5, 14),
        ],
        _ => return None,
    };
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    edges
        .iter()
        .find(|&&(p, q, _)| p == lo && q == hi)
        .map(|&(_, _, m)| m)
}

/// Gmsh's face-centre node of a hex27 face given by its corners.
fn face_centre(kind: ElementKind, face: &[usize]) -> Option<usize> {
    if kind != ElementKind::Hex27 {
        return None;
    }
    let mut key = [0usize; 4];
    for (k, &f) in key.iter_mut().zip(face) {
        *k = f;
    }
    key.sort_unstable();
    let centres = [
        ([0, 1, 2, 3], 20),
        ([0, 1, 4, 5], 21),
        ([0, 3, 4, 7], 22),
        ([1, 2, 5, 6], 23),
        ([2, 3, 6, 7], 24),
        ([4, 5, 6, 7], 25),
    ];
    centres.iter().find(|(c, _)| *c == key).map(|&(_, n)| n)
}

/// Element-local triangles drawing one face (corners `face`, outward order), using the
/// midside and face-centre nodes of quadratic kinds.
fn face_triangles(kind: ElementKind, face: &[usize], out: &mut Vec<[usize; 3]>) {
    let m = |a: usize, b: usize| midside(kind, a, b);
    match *face {
        [a, b, c] => match (m(a, b), m(b, c), m(c, a)) {
            (Some(ab), Some(bc), Some(ca)) => {
                out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
            }
            _ => out.push([a, b, c]),
        },
        [a, b, c, d] => match (m(a, b), m(b, c), m(c, d), m(d, a)) {
            (Some(ab), Some(bc), Some(cd), Some(da)) => match face_centre(kind, face) {
                Some(f) => out.extend([
                    [a, ab, f],
                    [a, f, da],
                    [ab, b, bc],
                    [ab, bc, f],
                    [f, bc, c],
                    [f, c, cd],
                    [da, f, cd],
                    [da, cd, d],
                ]),
                None => out.extend([
                    [a, ab, da],
                    [b, bc, ab],
                    [c, cd, bc],
                    [d, da, cd],
                    [ab, bc, cd],
                    [ab, cd, da],
                ]),
            },
            _ => out.extend([[a, b, c], [a, c, d]]),
        },
        _ => {}
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// True if the face with corner nodes `face` (outward by the element's local numbering)
/// actually points into its element, whose corners are `corners` (an inverted element).
fn points_inward(mesh: &Mesh, corners: &[u32], face: &[u32]) -> bool {
    let pos = |i: &u32| mesh.nodes.get(*i as usize).copied();
    let (Some(elem), Some(fc)) = (
        centroid(corners.iter().map(pos)),
        centroid(face.iter().map(pos)),
    ) else {
        return false;
    };
    // Newell normal of the (possibly non-planar) face polygon.
    let mut n = [0.0; 3];
    for (k, i) in face.iter().enumerate() {
        let j = face.get((k + 1) % face.len()).unwrap_or(i);
        let (Some(p), Some(q)) = (pos(i), pos(j)) else {
            return false;
        };
        n[0] += (p[1] - q[1]) * (p[2] + q[2]);
        n[1] += (p[2] - q[2]) * (p[0] + q[0]);
        n[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    let d = sub(fc, elem);
    n[0] * d[0] + n[1] * d[1] + n[2] * d[2] < 0.0
}

fn centroid(points: impl Iterator<Item = Option<[f64; 3]>>) -> Option<[f64; 3]> {
    let mut s = [0.0; 3];
    let mut n = 0.0;
    for p in points {
        let p = p?;
        s = [s[0] + p[0], s[1] + p[1], s[2] + p[2]];
        n += 1.0;
    }
    (n > 0.0).then(|| [s[0] / n, s[1] / n, s[2] / n])
}

/// Boundary triangles of the volume mesh, for drawing: the element faces that belong to
/// exactly one volume element (compared by corner nodes), each split into triangles
/// oriented outward (counter-clockwise seen from outside; an inverted element's faces are
/// flipped by comparing with its centroid).
///
/// Splitting: a linear triangle gives itself; a linear quad 2 triangles; a quadratic
/// triangle (tet10, wedge15) 4 sub-triangles through its midside nodes; a serendipity quad
/// (hex20, wedge15) 6 triangles (4 corner triangles and the midside quad); a hex27 face 8
/// triangles through its midside and centre nodes. So a deformed quadratic surface is drawn
/// with its midside nodes. Order: by element, then by the element's local face number.
pub fn boundary_faces(mesh: &Mesh) -> Vec<[u32; 3]> {
    // key = sorted corner nodes (u32::MAX pads triangles) → (uses, block, element, face)
    let mut faces: HashMap<[u32; 4], (u32, usize, usize, usize)> = HashMap::new();
    let mut order: Vec<[u32; 4]> = Vec::new();
    for (bi, block) in mesh.volumes.iter().enumerate() {
        let k = block.kind.node_count();
        for (ei, el) in block.connectivity.chunks_exact(k).enumerate() {
            for (fi, face) in corner_faces(block.kind).iter().enumerate() {
                let mut key = [u32::MAX; 4];
                for (slot, &local) in key.iter_mut().zip(face.iter()) {
                    *slot = el.get(local).copied().unwrap_or(u32::MAX);
                }
                key.sort_unstable();
                faces
                    .entry(key)
                    .and_modify(|e| e.0 += 1)
                    .or_insert_with(|| {
                        order.push(key);
                        (1, bi, ei, fi)
                    });
            }
        }
    }
    let mut out = Vec::new();
    let mut local = Vec::new();
    for key in order {
        let Some(&(1, bi, ei, fi)) = faces.get(&key) else {
            continue;
        };
        let Some(block) = mesh.volumes.get(bi) else {
            continue;
        };
        let k = block.kind.node_count();
        let Some(el) = block.connectivity.get(ei * k..(ei + 1) * k) else {
            continue;
        };
        let Some(face) = corner_faces(block.kind).get(fi) else {
            continue;
        };
        let face_nodes: Vec<u32> = face.iter().filter_map(|&l| el.get(l).copied()).collect();
        let corners = el.get(..corner_count(block.kind)).unwrap_or(el);
        let flip = points_inward(mesh, corners, &face_nodes);
        local.clear();
        face_triangles(block.kind, face, &mut local);
        for t in &local {
            if let (Some(&a), Some(&b), Some(&c)) = (el.get(t[0]), el.get(t[1]), el.get(t[2])) {
                out.push(if flip { [a, c, b] } else { [a, b, c] });
            }
        }
    }
    out
}

/// Union-find over node indices.
struct Components {
    parent: Vec<u32>,
}

impl Components {
    fn find(&mut self, mut i: u32) -> u32 {
        let mut root = i;
        while let Some(&p) = self.parent.get(root as usize) {
            if p == root {
                break;
            }
            root = p;
        }
        while let Some(p) = self.parent.get_mut(i as usize) {
            if *p == root {
                break;
            }
            let next = *p;
            *p = root;
            i = next;
        }
        root
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        if let Some(p) = self.parent.get_mut(hi as usize) {
            *p = lo;
        }
    }
}

/// Connected components of the volume mesh (elements sharing a node are connected): the
/// sorted node indices of each component, components ordered by their smallest node.
/// Nodes no volume element uses belong to no component (see [`unused_nodes`]).
pub fn connected_components(mesh: &Mesh) -> Vec<Vec<u32>> {
    let n = mesh.nodes.len();
    let mut uf = Components {
        parent: (0..n as u32).collect(),
    };
    let used = used_by_volumes(mesh);
    for block in &mesh.volumes {
        let k = block.kind.node_count();
        for el in block.connectivity.chunks_exact(k) {
            if let Some((&first, rest)) = el.split_first() {
                for &other in rest {
                    if (other as usize) < n && (first as usize) < n {
                        uf.union(first, other);
                    }
                }
            }
        }
    }
    let mut slot_of_root: HashMap<u32, usize> = HashMap::new();
    let mut out: Vec<Vec<u32>> = Vec::new();
    for (i, &u) in used.iter().enumerate() {
        if !u {
            continue;
        }
        let root = uf.find(i as u32);
        let slot = *slot_of_root.entry(root).or_insert_with(|| {
            out.push(Vec::new());
            out.len() - 1
        });
        if let Some(c) = out.get_mut(slot) {
            c.push(i as u32);
        }
    }
    out
}

fn used_by_volumes(mesh: &Mesh) -> Vec<bool> {
    let mut used = vec![false; mesh.nodes.len()];
    for block in &mesh.volumes {
        for &i in &block.connectivity {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
    }
    used
}

/// Sorted indices of the nodes no volume element uses (e.g. geometry points or nodes of
/// surface elements only).
pub fn unused_nodes(mesh: &Mesh) -> Vec<u32> {
    used_by_volumes(mesh)
        .iter()
        .enumerate()
        .filter(|(_, &u)| !u)
        .map(|(i, _)| i as u32)
        .collect()
}
