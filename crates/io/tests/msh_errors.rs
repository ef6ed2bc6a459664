//! Bad input: every error class of the reader, from in-memory byte strings, checking that
//! the message names the source and the line (ASCII) or byte offset (binary).

use std::path::PathBuf;

use flexbody_io::msh::{parse_msh, Location, MshError, Problem};

/// One tet (tags 1..4) in physical volume "solid" and one triangle in physical surface
/// "fixed", MSH 4.1 ASCII.
const TET41: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
2
2 2 "fixed"
3 1 "solid"
$EndPhysicalNames
$Entities
0 0 1 1
1 0 0 0 1 1 0 1 2 0
1 0 0 0 1 1 1 1 1 1 1
$EndEntities
$Nodes
1 4 1 4
3 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
2 2 1 2
2 1 2 1
1 1 3 2
3 1 4 1
2 1 2 3 4
$EndElements
"#;

/// The same mesh in MSH 2.2 ASCII.
const TET22: &str = r#"$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
2
2 2 "fixed"
3 1 "solid"
$EndPhysicalNames
$Nodes
4
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
$EndNodes
$Elements
2
1 2 2 2 1 1 3 2
2 4 2 1 1 1 2 3 4
$EndElements
"#;

fn data(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    std::fs::read(p).unwrap()
}

fn err(bytes: &[u8], source: &str) -> MshError {
    match parse_msh(bytes, source) {
        Ok(m) => panic!("{source}: parsed, {} nodes", m.node_count()),
        Err(e) => e,
    }
}

/// 1-based line of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in text"));
    1 + text[..at].matches('\n').count()
}

/// The error is at `line`, and its message names the source and the line.
fn assert_at_line(e: &MshError, source: &str, line: usize) {
    let msg = e.to_string();
    assert_eq!(e.location(), Some(Location::Line(line)), "{msg}");
    assert!(
        msg.starts_with(&format!("{source}, line {line}: ")),
        "{msg}"
    );
}

#[test]
fn the_small_files_are_valid() {
    for (text, name) in [(TET41, "tet41"), (TET22, "tet22")] {
        let m = parse_msh(text.as_bytes(), name).unwrap();
        assert_eq!(m.node_count(), 4);
        assert_eq!(m.volumes.len(), 1);
        assert_eq!(m.volumes[0].group, "solid");
        assert_eq!(m.volumes[0].connectivity, [0, 1, 2, 3]);
        assert_eq!(m.node_sets["fixed"], [0, 1, 2]);
    }
}

#[test]
fn truncated_ascii_files_say_truncated_at_the_last_line() {
    let full = data("block_coarse_tet10_gmsh_41_ascii.msh");
    let text = String::from_utf8(full.clone()).unwrap();
    let starts = [
        text.find("$Entities").unwrap() + 20,
        text.find("$Nodes").unwrap() + 3,
        text.find("$Nodes").unwrap() + 5000,
        text.find("$Elements").unwrap() + 12,
        text.find("$Elements").unwrap() + 9000,
        text.find("$EndElements").unwrap() + 5,
        text.find("$EndNodes").unwrap() + 2,
    ];
    for cut in starts {
        let bytes = &full[..cut];
        let e = err(bytes, "cut.msh");
        let last_line = 1 + bytes.iter().filter(|&&b| b == b'\n').count();
        let msg = e.to_string();
        assert!(
            matches!(
                e.problem(),
                Some(Problem::Truncated { .. } | Problem::MissingEnd { .. })
            ),
            "cut at {cut}: {msg}"
        );
        assert!(msg.contains("truncated"), "{msg}");
        if matches!(e.problem(), Some(Problem::Truncated { .. })) {
            assert_at_line(&e, "cut.msh", last_line);
        }
    }
}

#[test]
fn truncated_binary_files_give_the_byte_offset() {
    for name in [
        "block_coarse_tet10_gmsh_41_bin.msh",
        "block_coarse_tet10_gmsh_22_bin.msh",
    ] {
        let full = data(name);
        for frac in [0.3, 0.5, 0.77, 0.95] {
            let cut = (full.len() as f64 * frac) as usize;
            let e = err(&full[..cut], name);
            let msg = e.to_string();
            assert!(
                matches!(e.problem(), Some(Problem::Truncated { .. })),
                "{name} cut at {cut}: {msg}"
            );
            assert_eq!(e.location(), Some(Location::Offset(cut)), "{msg}");
            assert!(
                msg.starts_with(&format!("{name}, byte offset {cut}: ")),
                "{msg}"
            );
        }
    }
}

#[test]
fn missing_end_marker_of_an_unknown_section() {
    let text = TET41.replace("$EndEntities\n", "$EndEntities\n$Periodic\n1\n2 1 1\n");
    let e = err(text.as_bytes(), "p.msh");
    assert!(matches!(e.problem(), Some(Problem::MissingEnd { section }) if section == "Periodic"));
    assert_at_line(&e, "p.msh", line_of(&text, "$Periodic"));
    assert!(e.to_string().contains("$EndPeriodic"));
}

#[test]
fn unknown_sections_are_skipped() {
    let reference = parse_msh(TET41.as_bytes(), "a").unwrap();
    let text = TET41.replace(
        "$EndElements\n",
        "$EndElements\n$NodeData\n1\n\"u\"\n1\n0.0\n3\n0\n1\n4\n1 0.5\n2 0.5\n3 0.5\n4 0.5\n$EndNodeData\n",
    );
    let text = text.replace(
        "$Entities",
        "$Comments\nhello $Nodes\n$EndComments\n$Entities",
    );
    assert_eq!(parse_msh(text.as_bytes(), "b").unwrap(), reference);
}

#[test]
fn unsupported_element_types_are_named() {
    // A pyramid (type 7) in place of the tet block of the 4.1 file.
    let text = TET41.replace("3 1 4 1\n2 1 2 3 4", "3 1 7 1\n2 1 2 3 4 4");
    let e = err(text.as_bytes(), "pyr.msh");
    let msg = e.to_string();
    assert!(
        matches!(
            e.problem(),
            Some(Problem::UnsupportedElementType { code: 7, .. })
        ),
        "{msg}"
    );
    assert!(
        msg.contains("unsupported element type 7 (Pyramid 5)"),
        "{msg}"
    );
    assert!(msg.contains("supported: tet4, tet10"), "{msg}");
    assert_at_line(&e, "pyr.msh", line_of(&text, "3 1 7 1"));

    // A type number gmsh does not define, in a real 2.2 file.
    let real = String::from_utf8(data("block_coarse_tet10_gmsh_22_ascii.msh")).unwrap();
    let line = real
        .lines()
        .find(|l| l.split(' ').nth(1) == Some("11"))
        .unwrap();
    let bad_line = line.replacen(" 11 ", " 999 ", 1);
    let text = real.replacen(line, &bad_line, 1);
    let e = err(text.as_bytes(), "t.msh");
    assert!(matches!(
        e.problem(),
        Some(Problem::UnknownElementType { code: 999 })
    ));
    assert_at_line(&e, "t.msh", line_of(&text, &bad_line));

    // Higher order (tet20, type 29) in the 2.2 file.
    let text = TET22.replace(
        "2 4 2 1 1 1 2 3 4",
        "2 29 2 1 1 1 2 3 4 1 2 3 4 1 2 3 4 1 2 3 4",
    );
    let e = err(text.as_bytes(), "t20.msh");
    assert!(e.to_string().contains("type 29 (Tetrahedron 20)"), "{e}");
}

#[test]
fn points_and_lines_are_skipped() {
    let reference = parse_msh(TET41.as_bytes(), "a").unwrap();
    // A point element (type 15) and a line element (type 1) before the surface block.
    let text = TET41.replace("2 2 1 2\n", "4 4 1 4\n0 1 15 1\n7 1\n1 2 1 1\n8 1 2\n");
    assert_eq!(parse_msh(text.as_bytes(), "b").unwrap(), reference);
}

#[test]
fn unsupported_versions_say_how_to_re_export() {
    for v in ["3.0", "4.0", "2.1", "4"] {
        let text = TET41.replace("4.1 0 8", &format!("{v} 0 8"));
        let e = err(text.as_bytes(), "v.msh");
        let msg = e.to_string();
        assert!(
            matches!(e.problem(), Some(Problem::UnsupportedVersion { version }) if version == v)
        );
        assert!(
            msg.contains("re-export as MSH 4.1 or 2.2, e.g. gmsh -save -format msh41"),
            "{msg}"
        );
        assert_at_line(&e, "v.msh", 2);
    }
    let e = err(b"$NOD\n1\n1 0 0 0\n$ENDNOD\n", "old.msh");
    assert!(e.to_string().contains("unsupported MSH version 1.0"), "{e}");
    let e = err(b"solid cube\nfacet normal", "stl.msh");
    assert!(matches!(e.problem(), Some(Problem::NotMsh { .. })), "{e}");
}

#[test]
fn undefined_nodes_name_element_and_node() {
    let text = TET41.replace("2 1 2 3 4", "2 1 2 3 99");
    let e = err(text.as_bytes(), "n.msh");
    assert!(matches!(
        e.problem(),
        Some(Problem::UndefinedNode {
            element: 2,
            node: 99
        })
    ));
    assert!(
        e.to_string().contains("element 2 references node 99"),
        "{e}"
    );
    assert_at_line(&e, "n.msh", line_of(&text, "2 1 2 3 99"));

    let text = TET22.replace("2 4 2 1 1 1 2 3 4", "2 4 2 1 1 1 2 3 5");
    let e = err(text.as_bytes(), "n22.msh");
    assert!(matches!(
        e.problem(),
        Some(Problem::UndefinedNode {
            element: 2,
            node: 5
        })
    ));
    assert_at_line(&e, "n22.msh", line_of(&text, "2 4 2 1 1 1 2 3 5"));
}

#[test]
fn duplicate_node_tags() {
    let text = TET22.replace("3 0 1 0", "2 0 1 0");
    let e = err(text.as_bytes(), "d.msh");
    assert!(
        matches!(e.problem(), Some(Problem::DuplicateNode { tag: 2 })),
        "{e}"
    );
    assert_at_line(&e, "d.msh", line_of(&text, "2 0 1 0"));
    let text = TET41.replace("1\n2\n3\n4\n0 0 0", "1\n2\n2\n4\n0 0 0");
    let e = err(text.as_bytes(), "d41.msh");
    assert!(
        matches!(e.problem(), Some(Problem::DuplicateNode { tag: 2 })),
        "{e}"
    );
}

#[test]
fn empty_node_section_is_an_empty_mesh() {
    let text = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n0 0 0 0\n$EndNodes\n$Elements\n0 0 0 0\n$EndElements\n";
    let e = err(text.as_bytes(), "e.msh");
    assert!(matches!(e.problem(), Some(Problem::EmptyMesh)), "{e}");
    assert_at_line(&e, "e.msh", 4);
    assert!(e.to_string().contains("gmsh -3"));
    let e = err(b"$MeshFormat\n2.2 0 8\n$EndMeshFormat\n", "none.msh");
    assert!(matches!(e.problem(), Some(Problem::EmptyMesh)), "{e}");
}

#[test]
fn surface_only_meshes_say_mesh_the_volume() {
    let text = TET41
        .replace("2 2 1 2\n", "1 1 1 1\n")
        .replace("3 1 4 1\n2 1 2 3 4\n", "");
    let e = err(text.as_bytes(), "s.msh");
    assert!(
        matches!(e.problem(), Some(Problem::NoVolumeElements { surfaces: 1 })),
        "{e}"
    );
    assert!(
        e.to_string().contains("the mesh has only surface elements"),
        "{e}"
    );
    assert!(e.to_string().contains("gmsh -3"), "{e}");
    assert_at_line(&e, "s.msh", line_of(&text, "$Elements"));
}

#[test]
fn malformed_numbers_are_quoted() {
    let text = TET41.replace("0 1 0\n0 0 1", "0 1 0\n0 0x 1");
    let e = err(text.as_bytes(), "m.msh");
    assert!(
        matches!(e.problem(), Some(Problem::MalformedNumber { found, .. }) if found == "0x"),
        "{e}"
    );
    assert_at_line(&e, "m.msh", line_of(&text, "0 0x 1"));
    let text = TET22.replace("4 0 0 1", "4 0 0 nan");
    let e = err(text.as_bytes(), "nan.msh");
    assert!(
        matches!(e.problem(), Some(Problem::MalformedNumber { .. })),
        "{e}"
    );
    let text = TET41.replace("1 4 1 4", "1 -4 1 4");
    let e = err(text.as_bytes(), "neg.msh");
    assert!(
        matches!(e.problem(), Some(Problem::MalformedNumber { .. })),
        "{e}"
    );
}

#[test]
fn a_volume_element_in_two_regions_is_an_error() {
    // 4.1: the volume entity carries two physical tags.
    let text = TET41
        .replace("1 0 0 0 1 1 1 1 1 1 1", "1 0 0 0 1 1 1 2 1 5 1 1")
        .replace("3 1 \"solid\"", "3 1 \"solid\"\n3 5 \"other\"")
        .replace("$PhysicalNames\n2", "$PhysicalNames\n3");
    let e = err(text.as_bytes(), "two.msh");
    let msg = e.to_string();
    assert!(
        matches!(e.problem(), Some(Problem::ConflictingRegions { element: 2, first, second })
            if first == "solid" && second == "other"),
        "{msg}"
    );
    assert_at_line(&e, "two.msh", line_of(&text, "3 1 4 1"));
    // 2.2: gmsh writes the element once per group.
    let text = TET22.replace("$Elements\n2\n", "$Elements\n3\n").replace(
        "2 4 2 1 1 1 2 3 4\n",
        "2 4 2 1 1 1 2 3 4\n2 4 2 7 1 1 2 3 4\n",
    );
    let e = err(text.as_bytes(), "two22.msh");
    let msg = e.to_string();
    assert!(
        matches!(e.problem(), Some(Problem::ConflictingRegions { element: 2, first, second })
            if first == "solid" && second == "physical_7"),
        "{msg}"
    );
    assert_at_line(&e, "two22.msh", line_of(&text, "2 4 2 7"));
}

#[test]
fn surface_elements_in_two_groups_are_in_both_node_sets() {
    let text = TET22
        .replace("$Elements\n2\n", "$Elements\n3\n")
        .replace("1 2 2 2 1 1 3 2\n", "1 2 2 2 1 1 3 2\n1 2 2 9 1 1 3 2\n");
    let m = parse_msh(text.as_bytes(), "s").unwrap();
    assert_eq!(m.node_sets["fixed"], [0, 1, 2]);
    assert_eq!(m.node_sets["physical_9"], [0, 1, 2]);
}

#[test]
fn elements_without_physical_groups_are_kept_in_group_empty() {
    let text = TET22
        .replace("2 2 2 2 1 1 3 2", "")
        .replace("1 2 2 2 1 1 3 2", "1 2 2 0 1 1 3 2")
        .replace("2 4 2 1 1 1 2 3 4", "2 4 2 0 1 1 2 3 4");
    let m = parse_msh(text.as_bytes(), "s").unwrap();
    assert_eq!(m.volumes[0].group, "");
    assert_eq!(m.surfaces[0].group, "");
    assert!(m.node_sets.is_empty());
    // 4.1 without $Entities: no physical tags known.
    let start = TET41.find("$Entities").unwrap();
    let end = TET41.find("$Nodes").unwrap();
    let text = format!("{}{}", &TET41[..start], &TET41[end..]);
    let m = parse_msh(text.as_bytes(), "s").unwrap();
    assert_eq!(m.volumes[0].group, "");
}

#[test]
fn a_corrupt_endianness_word_is_reported() {
    let mut bytes = data("block_coarse_tet10_gmsh_41_bin.msh");
    let at = bytes.windows(8).position(|w| w == b"4.1 1 8\n").unwrap() + 8;
    bytes[at] = 7;
    let e = err(&bytes, "b.msh");
    assert!(
        matches!(e.problem(), Some(Problem::BadEndianness { value: 7 })),
        "{e}"
    );
    assert_eq!(e.location(), Some(Location::Offset(at)));
}

#[test]
fn elements_before_nodes_are_reported() {
    let nodes = &TET22[TET22.find("$Nodes").unwrap()..TET22.find("$Elements").unwrap()];
    let text = TET22.replace(nodes, "") + nodes;
    let e = err(text.as_bytes(), "o.msh");
    assert!(
        matches!(e.problem(), Some(Problem::ElementsBeforeNodes)),
        "{e}"
    );
}

#[test]
fn io_errors_name_the_path() {
    let e = flexbody_io::msh::read_msh(std::path::Path::new("/nonexistent/mesh.msh")).unwrap_err();
    assert!(matches!(e, MshError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/mesh.msh"), "{e}");
}
