//! Gmsh element type numbers: name, dimension and node count of every type Gmsh defines
//! (generated from `gmsh.model.mesh.getElementProperties`, Gmsh 4.15), so that the reader can
//! skip the types it does not use and name the ones it rejects.

/// Facts about one Gmsh element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct GmshType {
    /// Gmsh's name of the type.
    pub name: &'static str,
    /// Topological dimension (0 point, 1 line, 2 surface, 3 volume).
    pub dim: u8,
    /// Nodes per element (0 for the variable-size polygon/polyhedron types).
    pub nodes: u16,
}

/// Facts about Gmsh element type `code`, or `None` if Gmsh defines no such type.
pub(crate) fn gmsh_type(code: i64) -> Option<GmshType> {
    TYPES
        .iter()
        .find(|(c, _)| i64::from(*c) == code)
        .map(|(_, t)| *t)
}

const fn t(name: &'static str, dim: u8, nodes: u16) -> GmshType {
    GmshType { name, dim, nodes }
}

/// `(code, facts)` for every type of Gmsh 4.15.
const TYPES: &[(u16, GmshType)] = &[
    (1, t("Line 2", 1, 2)),
    (2, t("Triangle 3", 2, 3)),
    (3, t("Quadrilateral 4", 2, 4)),
    (4, t("Tetrahedron 4", 3, 4)),
    (5, t("Hexahedron 8", 3, 8)),
    (6, t("Prism 6", 3, 6)),
    (7, t("Pyramid 5", 3, 5)),
    (8, t("Line 3", 1, 3)),
    (9, t("Triangle 6", 2, 6)),
    (10, t("Quadrilateral 9", 2, 9)),
    (11, t("Tetrahedron 10", 3, 10)),
    (12, t("Hexahedron 27", 3, 27)),
    (13, t("Prism 18", 3, 18)),
    (14, t("Pyramid 14", 3, 14)),
    (15, t("Point", 0, 1)),
    (16, t("Quadrilateral 8", 2, 8)),
    (17, t("Hexahedron 20", 3, 20)),
    (18, t("Prism 15", 3, 15)),
    (19, t("Pyramid 13", 3, 13)),
    (20, t("Triangle 9", 2, 9)),
    (21, t("Triangle 10", 2, 10)),
    (22, t("Triangle 12", 2, 12)),
    (23, t("Triangle 15", 2, 15)),
    (24, t("Triangle 15I", 2, 15)),
    (25, t("Triangle 21", 2, 21)),
    (26, t("Line 4", 1, 4)),
    (27, t("Line 5", 1, 5)),
    (28, t("Line 6", 1, 6)),
    (29, t("Tetrahedron 20", 3, 20)),
    (30, t("Tetrahedron 35", 3, 35)),
    (31, t("Tetrahedron 56", 3, 56)),
    (32, t("Tetrahedron 22", 3, 22)),
    (33, t("Tetrahedron 28", 3, 28)),
    (34, t("Polygon", 2, 0)),
    (35, t("Polyhedron", 3, 0)),
    (36, t("Quadrilateral 16", 2, 16)),
    (37, t("Quadrilateral 25", 2, 25)),
    (38, t("Quadrilateral 36", 2, 36)),
    (39, t("Quadrilateral 12", 2, 12)),
    (40, t("Quadrilateral 16I", 2, 16)),
    (41, t("Quadrilateral 20", 2, 20)),
    (42, t("Triangle 28", 2, 28)),
    (43, t("Triangle 36", 2, 36)),
    (44, t("Triangle 45", 2, 45)),
    (45, t("Triangle 55", 2, 55)),
    (46, t("Triangle 66", 2, 66)),
    (47, t("Quadrilateral 49", 2, 49)),
    (48, t("Quadrilateral 64", 2, 64)),
    (49, t("Quadrilateral 81", 2, 81)),
    (50, t("Quadrilateral 100", 2, 100)),
    (51, t("Quadrilateral 121", 2, 121)),
    (52, t("Triangle 18", 2, 18)),
    (53, t("Triangle 21I", 2, 21)),
    (54, t("Triangle 24", 2, 24)),
    (55, t("Triangle 27", 2, 27)),
    (56, t("Triangle 30", 2, 30)),
    (57, t("Quadrilateral 24", 2, 24)),
    (58, t("Quadrilateral 28", 2, 28)),
    (59, t("Quadrilateral 32", 2, 32)),
    (60, t("Quadrilateral 36I", 2, 36)),
    (61, t("Quadrilateral 40", 2, 40)),
    (62, t("Line 7", 1, 7)),
    (63, t("Line 8", 1, 8)),
    (64, t("Line 9", 1, 9)),
    (65, t("Line 10", 1, 10)),
    (66, t("Line 11", 1, 11)),
    (69, t("Polygon Border", 2, 0)),
    (71, t("Tetrahedron 84", 3, 84)),
    (72, t("Tetrahedron 120", 3, 120)),
    (73, t("Tetrahedron 165", 3, 165)),
    (74, t("Tetrahedron 220", 3, 220)),
    (75, t("Tetrahedron 286", 3, 286)),
    (79, t("Tetrahedron 34", 3, 34)),
    (80, t("Tetrahedron 40", 3, 40)),
    (81, t("Tetrahedron 46", 3, 46)),
    (82, t("Tetrahedron 52", 3, 52)),
    (83, t("Tetrahedron 58", 3, 58)),
    (84, t("Line 1", 1, 1)),
    (85, t("Triangle 1", 2, 1)),
    (86, t("Quadrilateral 1", 2, 1)),
    (87, t("Tetrahedron 1", 3, 1)),
    (88, t("Hexahedron 1", 3, 1)),
    (89, t("Prism 1", 3, 1)),
    (92, t("Hexahedron 64", 3, 64)),
    (93, t("Hexahedron 125", 3, 125)),
    (94, t("Hexahedron 216", 3, 216)),
    (95, t("Hexahedron 343", 3, 343)),
    (96, t("Hexahedron 512", 3, 512)),
    (97, t("Hexahedron 729", 3, 729)),
    (98, t("Hexahedron 1000", 3, 1000)),
    (99, t("Hexahedron 32", 3, 32)),
    (100, t("Hexahedron 44", 3, 44)),
    (101, t("Hexahedron 56", 3, 56)),
    (102, t("Hexahedron 68", 3, 68)),
    (103, t("Hexahedron 80", 3, 80)),
    (104, t("Hexahedron 92", 3, 92)),
    (105, t("Hexahedron 104", 3, 104)),
    (118, t("Pyramid 30", 3, 30)),
    (119, t("Pyramid 55", 3, 55)),
    (120, t("Pyramid 91", 3, 91)),
    (121, t("Pyramid 140", 3, 140)),
    (122, t("Pyramid 204", 3, 204)),
    (123, t("Pyramid 285", 3, 285)),
    (124, t("Pyramid 385", 3, 385)),
    (125, t("Pyramid 21", 3, 21)),
    (126, t("Pyramid 29", 3, 29)),
    (127, t("Pyramid 37", 3, 37)),
    (128, t("Pyramid 45", 3, 45)),
    (129, t("Pyramid 53", 3, 53)),
    (130, t("Pyramid 61", 3, 61)),
    (131, t("Pyramid 69", 3, 69)),
    (132, t("Pyramid 1", 3, 1)),
    (133, t("Point Xfem", 0, 0)),
    (134, t("Line Xfem", 1, 0)),
    (135, t("Triangle Xfem", 2, 0)),
    (136, t("Tetrahedron Xfem", 3, 0)),
    (137, t("Tetrahedron 16", 3, 16)),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::ElementKind;

    #[test]
    fn supported_kinds_agree_with_gmsh_table() {
        for kind in ElementKind::ALL {
            let t = gmsh_type(i64::from(kind.gmsh_type())).expect("kind in table");
            assert_eq!(usize::from(t.nodes), kind.node_count(), "{}", kind.name());
            assert_eq!(usize::from(t.dim), kind.dim(), "{}", kind.name());
        }
        assert_eq!(gmsh_type(7).map(|t| t.name), Some("Pyramid 5"));
        assert_eq!(gmsh_type(15).map(|t| (t.dim, t.nodes)), Some((0, 1)));
        assert_eq!(gmsh_type(0), None);
        assert_eq!(gmsh_type(-3), None);
    }
}
