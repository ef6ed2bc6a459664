//! Topology helpers on hand-built meshes and on the committed block meshes.

use std::collections::HashSet;
use std::path::PathBuf;

use flexbody_io::msh::read_msh;
use flexbody_io::topology::{boundary_faces, connected_components, unused_nodes};
use flexbody_io::{ElementBlock, ElementKind, Mesh};

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Area-weighted normal (|n| = 2 × area) of a triangle.
fn normal(m: &Mesh, t: [u32; 3]) -> [f64; 3] {
    let p = |i: u32| m.nodes[i as usize];
    cross(sub(p(t[1]), p(t[0])), sub(p(t[2]), p(t[0])))
}

/// (total area, enclosed volume by the divergence theorem) of a triangle surface.
fn area_and_volume(m: &Mesh, tris: &[[u32; 3]]) -> (f64, f64) {
    let (mut area, mut vol) = (0.0, 0.0);
    for &t in tris {
        let n = normal(m, t);
        area += 0.5 * dot(n, n).sqrt();
        vol += dot(m.nodes[t[0] as usize], n) / 6.0;
    }
    (area, vol)
}

/// Unit cube [o, o+1]³ split into the 6 Kuhn tetrahedra around its main diagonal, appended
/// to `nodes` / `conn`; `fix_orientation` makes every tet positively oriented.
fn kuhn_cube(nodes: &mut Vec<[f64; 3]>, conn: &mut Vec<u32>, o: f64, fix_orientation: bool) {
    let base = nodes.len() as u32;
    for k in 0..8 {
        nodes.push([
            o + (k & 1) as f64,
            o + ((k >> 1) & 1) as f64,
            o + ((k >> 2) & 1) as f64,
        ]);
    }
    for perm in [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ] {
        let mut v = 0u32;
        let mut tet = vec![base];
        for axis in perm {
            v |= 1 << axis;
            tet.push(base + v);
        }
        let p = |i: u32| nodes[i as usize];
        let det = dot(
            sub(p(tet[1]), p(tet[0])),
            cross(sub(p(tet[2]), p(tet[0])), sub(p(tet[3]), p(tet[0]))),
        );
        if fix_orientation && det < 0.0 {
            tet.swap(1, 2);
        }
        conn.extend(tet);
    }
}

fn tet_mesh(nodes: Vec<[f64; 3]>, conn: Vec<u32>) -> Mesh {
    Mesh {
        node_tags: (1..=nodes.len() as i64).collect(),
        nodes,
        volumes: vec![ElementBlock {
            kind: ElementKind::Tet4,
            group: "cube".into(),
            tags: (1..=conn.len() as i64 / 4).collect(),
            connectivity: conn,
        }],
        ..Mesh::default()
    }
}

#[test]
fn a_cube_of_six_tets_has_twelve_outward_boundary_triangles() {
    for fix in [true, false] {
        let (mut nodes, mut conn) = (Vec::new(), Vec::new());
        kuhn_cube(&mut nodes, &mut conn, 0.0, fix);
        let m = tet_mesh(nodes, conn);
        let tris = boundary_faces(&m);
        assert_eq!(tris.len(), 12, "orientation fixed: {fix}");
        let (area, vol) = area_and_volume(&m, &tris);
        assert!((area - 6.0).abs() < 1e-12, "{area}");
        assert!(
            (vol - 1.0).abs() < 1e-12,
            "outward orientation: volume {vol}"
        );
        for &t in &tris {
            let c = [0, 1, 2].map(|k| (0..3).map(|v| m.nodes[t[v] as usize][k]).sum::<f64>() / 3.0);
            assert!(dot(normal(&m, t), sub(c, [0.5; 3])) > 0.0, "outward {t:?}");
        }
        assert_eq!(connected_components(&m), vec![(0..8).collect::<Vec<u32>>()]);
        assert!(unused_nodes(&m).is_empty());
    }
}

#[test]
fn two_disjoint_cubes_are_two_components() {
    let (mut nodes, mut conn) = (Vec::new(), Vec::new());
    kuhn_cube(&mut nodes, &mut conn, 0.0, true);
    nodes.push([9.0, 9.0, 9.0]); // a stray node between the cubes' node ranges
    kuhn_cube(&mut nodes, &mut conn, 5.0, true);
    let m = tet_mesh(nodes, conn);
    let comps = connected_components(&m);
    assert_eq!(comps.len(), 2);
    assert_eq!(comps[0], (0..8).collect::<Vec<u32>>());
    assert_eq!(comps[1], (9..17).collect::<Vec<u32>>());
    assert_eq!(unused_nodes(&m), [8]);
    assert_eq!(boundary_faces(&m).len(), 24);
}

fn data(name: &str) -> Mesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    read_msh(&p).unwrap_or_else(|e| panic!("{e}"))
}

/// Outward normal of the block face a boundary point lies on (the box is [0,1]×[0,0.1]²).
fn box_normal(c: [f64; 3]) -> Option<[f64; 3]> {
    let eps = 1e-9;
    let hi = [1.0, 0.1, 0.1];
    for k in 0..3 {
        let mut n = [0.0; 3];
        if c[k].abs() < eps {
            n[k] = -1.0;
            return Some(n);
        }
        if (c[k] - hi[k]).abs() < eps {
            n[k] = 1.0;
            return Some(n);
        }
    }
    None
}

#[test]
fn block_meshes_are_closed_outward_boxes() {
    // Quads on the surface of the 10×2×2 structured grids: 2·(10·2 + 10·2 + 2·2).
    let quads = 2 * (10 * 2 + 10 * 2 + 2 * 2);
    let t4 = boundary_faces(&data("block_tet4.msh")).len();
    for (name, expected) in [
        ("block_tet4.msh", None),
        ("block_tet10.msh", Some(4 * t4)),
        ("block_coarse_tet10_gmsh_41_ascii.msh", None),
        ("block_hex8.msh", Some(2 * quads)),
        ("block_hex20.msh", Some(6 * quads)),
        ("block_hex27.msh", Some(8 * quads)),
        ("block_wedge6.msh", None),
        ("block_wedge15.msh", None),
    ] {
        let m = data(name);
        let tris = boundary_faces(&m);
        if let Some(n) = expected {
            assert_eq!(tris.len(), n, "{name}");
        }
        let (area, vol) = area_and_volume(&m, &tris);
        assert!((area - 0.42).abs() < 1e-12, "{name}: area {area}");
        assert!((vol - 0.01).abs() < 1e-14, "{name}: volume {vol}");
        for &t in &tris {
            let c = [0, 1, 2].map(|k| (0..3).map(|v| m.nodes[t[v] as usize][k]).sum::<f64>() / 3.0);
            let n = normal(&m, t);
            let out = box_normal(c).unwrap_or_else(|| panic!("{name}: triangle {t:?} inside"));
            assert!(
                dot(n, out) > 0.999 * dot(n, n).sqrt(),
                "{name}: {t:?} not outward"
            );
        }
        assert_eq!(connected_components(&m).len(), 1, "{name}");
        assert!(unused_nodes(&m).is_empty(), "{name}");
        println!("{name}: {} boundary triangles", tris.len());
    }
}

#[test]
fn boundary_triangles_on_the_left_face_are_the_left_group() {
    let m = data("block_tet4.msh");
    let left: HashSet<[u32; 3]> = boundary_faces(&m)
        .into_iter()
        .filter(|t| t.iter().all(|&i| m.nodes[i as usize][0] == 0.0))
        .map(|mut t| {
            t.sort();
            t
        })
        .collect();
    let group = m.surfaces.iter().find(|b| b.group == "left").unwrap();
    let from_gmsh: HashSet<[u32; 3]> = group
        .connectivity
        .chunks(3)
        .map(|c| {
            let mut t = [c[0], c[1], c[2]];
            t.sort();
            t
        })
        .collect();
    assert_eq!(left, from_gmsh);
}

#[test]
fn surface_only_nodes_are_unused() {
    let (mut nodes, mut conn) = (Vec::new(), Vec::new());
    kuhn_cube(&mut nodes, &mut conn, 0.0, true);
    nodes.push([2.0, 0.0, 0.0]);
    nodes.push([3.0, 0.0, 0.0]);
    let mut m = tet_mesh(nodes, conn);
    m.surfaces.push(ElementBlock {
        kind: ElementKind::Tri3,
        group: "flap".into(),
        tags: vec![1],
        connectivity: vec![1, 8, 9],
    });
    assert_eq!(unused_nodes(&m), [8, 9]);
    assert_eq!(connected_components(&m).len(), 1);
}
