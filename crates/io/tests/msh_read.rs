//! Reading the committed meshes of data/meshes: counts derived from how they were built,
//! identical content across versions and writers, node sets against coordinates.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::Instant;

use flexbody_io::msh::read_msh;
use flexbody_io::{ElementKind, Mesh};

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name)
}

fn mesh(name: &str) -> Mesh {
    read_msh(&path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Nodes whose coordinate `axis` equals `value` (to 1e-12 m).
fn nodes_on_plane(m: &Mesh, axis: usize, value: f64) -> Vec<u32> {
    (0..m.node_count() as u32)
        .filter(|&i| (m.nodes[i as usize][axis] - value).abs() < 1e-12)
        .collect()
}

/// Node sets of the box: every node on the face and nothing else.
fn check_box_node_sets(m: &Mesh) {
    assert_eq!(
        m.node_sets.keys().collect::<Vec<_>>(),
        ["left", "right", "top"]
    );
    assert_eq!(m.node_sets["left"], nodes_on_plane(m, 0, 0.0));
    assert_eq!(m.node_sets["right"], nodes_on_plane(m, 0, 1.0));
    assert_eq!(m.node_sets["top"], nodes_on_plane(m, 1, 0.1));
}

fn single_volume_block(m: &Mesh, kind: ElementKind) -> usize {
    assert_eq!(m.volumes.len(), 1, "one volume block");
    let b = &m.volumes[0];
    assert_eq!(b.kind, kind);
    assert_eq!(b.group, "block");
    assert_eq!(b.connectivity.len(), b.len() * kind.node_count());
    b.len()
}

fn volume_of_tets(m: &Mesh) -> f64 {
    let mut v = 0.0;
    for b in &m.volumes {
        for e in 0..b.len() {
            let n = b.element(e);
            let p = |k: usize| m.nodes[n[k] as usize];
            let (a, bb, c, d) = (p(0), p(1), p(2), p(3));
            let u = [bb[0] - a[0], bb[1] - a[1], bb[2] - a[2]];
            let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let z = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
            let det = u[0] * (w[1] * z[2] - w[2] * z[1]) - u[1] * (w[0] * z[2] - w[2] * z[0])
                + u[2] * (w[0] * z[1] - w[1] * z[0]);
            assert!(det > 0.0, "tet {} positively oriented", b.tags[e]);
            v += det / 6.0;
        }
    }
    v
}

#[test]
fn tet4_and_tet10_share_tetrahedra() {
    let t4 = mesh("block_tet4.msh");
    let t10 = mesh("block_tet10.msh");
    let n4 = single_volume_block(&t4, ElementKind::Tet4);
    let n10 = single_volume_block(&t10, ElementKind::Tet10);
    assert_eq!(n4, n10);
    assert_eq!(t4.volumes[0].tags, t10.volumes[0].tags);
    for e in 0..n4 {
        let a = t4.volumes[0].element(e);
        let b = t10.volumes[0].element(e);
        for k in 0..4 {
            assert_eq!(t4.nodes[a[k] as usize], t10.nodes[b[k] as usize]);
        }
        // Midside nodes are exact midpoints of their (straight) edges.
        let edges = [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)];
        for (m, (i, j)) in edges.iter().enumerate() {
            let (p, q, r) = (
                t10.nodes[b[*i] as usize],
                t10.nodes[b[*j] as usize],
                t10.nodes[b[4 + m] as usize],
            );
            for c in 0..3 {
                assert!(
                    (r[c] - 0.5 * (p[c] + q[c])).abs() <= 1e-15,
                    "midside node at round-off"
                );
            }
        }
    }
    assert!((volume_of_tets(&t4) - 0.01).abs() < 1e-15);
    check_box_node_sets(&t4);
    check_box_node_sets(&t10);
    // Each tet node is a tet10 corner, so tet10 has more nodes (≈ 6x for a fine mesh).
    assert!(t10.node_count() > 5 * t4.node_count());
    println!(
        "block_tet4: {} nodes, {} tets; block_tet10: {} nodes, {} tets; surfaces {}",
        t4.node_count(),
        n4,
        t10.node_count(),
        n10,
        t10.surfaces.iter().map(|b| b.len()).sum::<usize>()
    );
}

#[test]
fn surface_blocks_are_the_named_faces() {
    let m = mesh("block_tet10.msh");
    let mut groups: Vec<(&str, ElementKind)> = m
        .surfaces
        .iter()
        .map(|b| (b.group.as_str(), b.kind))
        .collect();
    groups.sort();
    assert_eq!(
        groups,
        [
            ("left", ElementKind::Tri6),
            ("right", ElementKind::Tri6),
            ("top", ElementKind::Tri6)
        ]
    );
    // The triangles of "left" tile the 0.1 x 0.1 face: their corner areas sum to 0.01.
    let left = m.surfaces.iter().find(|b| b.group == "left").unwrap();
    let mut area = 0.0;
    for e in 0..left.len() {
        let n = left.element(e);
        let p = |k: usize| m.nodes[n[k] as usize];
        let (a, b, c) = (p(0), p(1), p(2));
        area += 0.5 * ((b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])).abs();
    }
    assert!((area - 0.01).abs() < 1e-15, "left area {area}");
}

/// Largest distance between corresponding coordinates of two meshes, in units in the last
/// place (difference of the bit patterns; coordinates of opposite sign count as far apart
/// unless both are within 1e-300 of zero).
fn max_ulps(a: &Mesh, b: &Mesh) -> u64 {
    let mut worst = 0;
    for (p, q) in a.nodes.iter().zip(&b.nodes) {
        for c in 0..3 {
            let d = if p[c].abs() < 1e-300 && q[c].abs() < 1e-300 {
                0
            } else if p[c].is_sign_negative() != q[c].is_sign_negative() {
                u64::MAX
            } else {
                p[c].to_bits().abs_diff(q[c].to_bits())
            };
            worst = worst.max(d);
        }
    }
    worst
}

#[test]
fn gmsh_written_variants_are_identical() {
    let ascii41 = mesh("block_coarse_tet10_gmsh_41_ascii.msh");
    let ascii22 = mesh("block_coarse_tet10_gmsh_22_ascii.msh");
    let bin41 = mesh("block_coarse_tet10_gmsh_41_bin.msh");
    let bin22 = mesh("block_coarse_tet10_gmsh_22_bin.msh");
    single_volume_block(&ascii41, ElementKind::Tet10);
    check_box_node_sets(&ascii41);
    check_box_node_sets(&bin41);
    // Same encoding of the coordinates: bit-identical meshes.
    assert!(ascii22 == ascii41, "2.2 ASCII differs from 4.1 ASCII");
    assert!(bin22 == bin41, "2.2 binary differs from 4.1 binary");
    // gmsh writes ASCII coordinates with 16 significant digits (%.16g), which does not always
    // round-trip a double (a relative rounding of up to 5e-16 ≈ 2.3 ε): binary and ASCII
    // agree to 3 units in the last place, and in everything else exactly.
    let ulps = max_ulps(&ascii41, &bin41);
    assert!(
        ulps <= 3,
        "ASCII and binary coordinates differ by {ulps} ulp"
    );
    let mut rounded = bin41.clone();
    rounded.nodes = ascii41.nodes.clone();
    assert!(
        rounded == ascii41,
        "binary and ASCII differ beyond coordinates"
    );
    println!("gmsh ASCII vs binary coordinates: at most {ulps} ulp apart");
}

/// Coordinates as exact bit patterns, for matching nodes across writers.
fn key(p: [f64; 3]) -> [u64; 3] {
    p.map(f64::to_bits)
}

#[test]
fn meshio_written_variants_match_after_matching_nodes_by_coordinate() {
    let reference = mesh("block_coarse_tet10_gmsh_41_ascii.msh");
    let by_coord: HashMap<[u64; 3], u32> = reference
        .nodes
        .iter()
        .enumerate()
        .map(|(i, p)| (key(*p), i as u32))
        .collect();
    assert_eq!(
        by_coord.len(),
        reference.node_count(),
        "distinct coordinates"
    );
    for name in [
        "block_coarse_tet10_meshio_41_ascii.msh",
        "block_coarse_tet10_meshio_41_bin.msh",
        "block_coarse_tet10_meshio_22_ascii.msh",
        "block_coarse_tet10_meshio_22_bin.msh",
    ] {
        let m = mesh(name);
        assert_eq!(m.node_count(), reference.node_count(), "{name}");
        // meshio writes coordinates with 17 significant digits: identical doubles.
        let map: Vec<u32> = m
            .nodes
            .iter()
            .map(|p| {
                *by_coord
                    .get(&key(*p))
                    .unwrap_or_else(|| panic!("{name}: node {p:?}"))
            })
            .collect();
        single_volume_block(&m, ElementKind::Tet10);
        let mut ours: Vec<Vec<u32>> = m.volumes[0]
            .connectivity
            .chunks(10)
            .map(|e| e.iter().map(|&i| map[i as usize]).collect())
            .collect();
        let mut theirs: Vec<Vec<u32>> = reference.volumes[0]
            .connectivity
            .chunks(10)
            .map(<[u32]>::to_vec)
            .collect();
        ours.sort();
        theirs.sort();
        assert!(
            ours == theirs,
            "{name}: same tet10 elements, same node order"
        );
        assert_eq!(
            m.node_sets.keys().collect::<Vec<_>>(),
            reference.node_sets.keys().collect::<Vec<_>>(),
            "{name}: physical surface groups kept"
        );
        for (set, nodes) in &m.node_sets {
            let mut mapped: Vec<u32> = nodes.iter().map(|&i| map[i as usize]).collect();
            mapped.sort();
            assert_eq!(&mapped, &reference.node_sets[set], "{name}: node set {set}");
        }
    }
}

#[test]
fn structured_hex_meshes_have_the_counts_of_their_grid() {
    // 10 x 2 x 2 cells on the 1 x 0.1 x 0.1 block.
    let (nx, ny, nz) = (10usize, 2usize, 2usize);
    let corners = (nx + 1) * (ny + 1) * (nz + 1);
    let edges = nx * (ny + 1) * (nz + 1) + (nx + 1) * ny * (nz + 1) + (nx + 1) * (ny + 1) * nz;
    let faces = nx * ny * (nz + 1) + nx * (ny + 1) * nz + (nx + 1) * ny * nz;
    let cells = nx * ny * nz;
    for (name, kind, nodes) in [
        ("block_hex8.msh", ElementKind::Hex8, corners),
        ("block_hex20.msh", ElementKind::Hex20, corners + edges),
        (
            "block_hex27.msh",
            ElementKind::Hex27,
            corners + edges + faces + cells,
        ),
    ] {
        let m = mesh(name);
        assert_eq!(single_volume_block(&m, kind), cells, "{name}");
        assert_eq!(m.node_count(), nodes, "{name}");
        check_box_node_sets(&m);
        println!("{name}: {} nodes, {} elements", m.node_count(), cells);
    }
}

#[test]
fn wedge_meshes_are_read() {
    for (name, kind) in [
        ("block_wedge6.msh", ElementKind::Wedge6),
        ("block_wedge15.msh", ElementKind::Wedge15),
    ] {
        let m = mesh(name);
        let n = single_volume_block(&m, kind);
        assert!(n > 0);
        check_box_node_sets(&m);
        println!("{name}: {} nodes, {n} elements", m.node_count());
    }
}

#[test]
fn node_tags_are_kept_in_file_order() {
    let m = mesh("block_tet10.msh");
    assert_eq!(m.node_tags.len(), m.node_count());
    // gmsh numbers nodes 1..n in the order it writes them.
    assert!(m
        .node_tags
        .iter()
        .enumerate()
        .all(|(i, &t)| t == i as i64 + 1));
}

#[test]
fn block_tet10_parses_fast() {
    let bytes = std::fs::read(path("block_tet10.msh")).unwrap();
    let start = Instant::now();
    let runs = 20;
    for _ in 0..runs {
        flexbody_io::msh::parse_msh(&bytes, "block_tet10.msh").unwrap();
    }
    let per = start.elapsed().as_secs_f64() / runs as f64;
    println!(
        "block_tet10.msh ({} bytes): {:.2} ms per parse",
        bytes.len(),
        per * 1e3
    );
    assert!(per < 0.5, "{per} s per parse");
}
