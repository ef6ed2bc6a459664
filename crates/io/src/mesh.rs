//! The in-memory mesh shared by the reader, the assembly and the body file.

use std::collections::BTreeMap;

/// A volume or surface element family, with Gmsh's node ordering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ElementKind {
    /// 3-node triangle (surface; used for node sets and drawing).
    Tri3,
    /// 6-node triangle (surface).
    Tri6,
    /// 4-node quadrangle (surface).
    Quad4,
    /// 8-node quadrangle (surface, serendipity).
    Quad8,
    /// 9-node quadrangle (surface).
    Quad9,
    /// 4-node linear tetrahedron.
    Tet4,
    /// 10-node quadratic tetrahedron (Gmsh order: edge nodes 01,12,20,30,32,31).
    Tet10,
    /// 8-node trilinear hexahedron.
    Hex8,
    /// 20-node serendipity hexahedron.
    Hex20,
    /// 27-node triquadratic hexahedron.
    Hex27,
    /// 6-node linear wedge (prism).
    Wedge6,
    /// 15-node serendipity wedge.
    Wedge15,
}

impl ElementKind {
    /// Every kind, in a fixed order.
    pub const ALL: [ElementKind; 12] = [
        ElementKind::Tri3,
        ElementKind::Tri6,
        ElementKind::Quad4,
        ElementKind::Quad8,
        ElementKind::Quad9,
        ElementKind::Tet4,
        ElementKind::Tet10,
        ElementKind::Hex8,
        ElementKind::Hex20,
        ElementKind::Hex27,
        ElementKind::Wedge6,
        ElementKind::Wedge15,
    ];

    /// Gmsh element type number (`elm-type` in MSH files).
    pub fn gmsh_type(self) -> i32 {
        match self {
            ElementKind::Tri3 => 2,
            ElementKind::Quad4 => 3,
            ElementKind::Tet4 => 4,
            ElementKind::Hex8 => 5,
            ElementKind::Wedge6 => 6,
            ElementKind::Tri6 => 9,
            ElementKind::Quad9 => 10,
            ElementKind::Tet10 => 11,
            ElementKind::Hex27 => 12,
            ElementKind::Quad8 => 16,
            ElementKind::Hex20 => 17,
            ElementKind::Wedge15 => 18,
        }
    }

    /// The kind of a Gmsh element type number, if flexbody knows it.
    pub fn from_gmsh_type(t: i32) -> Option<ElementKind> {
        ElementKind::ALL.into_iter().find(|k| k.gmsh_type() == t)
    }

    /// Number of nodes of one element.
    pub fn node_count(self) -> usize {
        match self {
            ElementKind::Tri3 => 3,
            ElementKind::Tri6 => 6,
            ElementKind::Quad4 => 4,
            ElementKind::Quad8 => 8,
            ElementKind::Quad9 => 9,
            ElementKind::Tet4 => 4,
            ElementKind::Tet10 => 10,
            ElementKind::Hex8 => 8,
            ElementKind::Hex20 => 20,
            ElementKind::Hex27 => 27,
            ElementKind::Wedge6 => 6,
            ElementKind::Wedge15 => 15,
        }
    }

    /// Topological dimension (2 = surface, 3 = volume).
    pub fn dim(self) -> usize {
        match self {
            ElementKind::Tri3
            | ElementKind::Tri6
            | ElementKind::Quad4
            | ElementKind::Quad8
            | ElementKind::Quad9 => 2,
            _ => 3,
        }
    }

    /// Lower-case name used in files and messages (`tet10`, `hex8`, …).
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Tri3 => "tri3",
            ElementKind::Tri6 => "tri6",
            ElementKind::Quad4 => "quad4",
            ElementKind::Quad8 => "quad8",
            ElementKind::Quad9 => "quad9",
            ElementKind::Tet4 => "tet4",
            ElementKind::Tet10 => "tet10",
            ElementKind::Hex8 => "hex8",
            ElementKind::Hex20 => "hex20",
            ElementKind::Hex27 => "hex27",
            ElementKind::Wedge6 => "wedge6",
            ElementKind::Wedge15 => "wedge15",
        }
    }

    /// The kind named `name` (inverse of [`ElementKind::name`]).
    pub fn from_name(name: &str) -> Option<ElementKind> {
        ElementKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Elements of one kind belonging to one physical group (region or surface set).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementBlock {
    /// Element family.
    pub kind: ElementKind,
    /// Name of the physical group (`$PhysicalNames`, or `"physical_<tag>"` if unnamed,
    /// or `""` if the element belongs to no physical group).
    pub group: String,
    /// Gmsh tags of the elements, one per element.
    pub tags: Vec<i64>,
    /// Connectivity, `node_count()` 0-based node indices per element, row-major.
    pub connectivity: Vec<u32>,
}

impl ElementBlock {
    /// Number of elements in the block.
    pub fn len(&self) -> usize {
        self.tags.len()
    }

    /// True if the block holds no element.
    pub fn is_empty(&self) -> bool {
        self.tags.is_empty()
    }

    /// Node indices of element `e` of the block.
    pub fn element(&self, e: usize) -> &[u32] {
        let k = self.kind.node_count();
        &self.connectivity[e * k..(e + 1) * k]
    }
}

/// A solid mesh in SI units: nodes, volume element blocks (regions), and node sets from
/// physical surface groups.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Node coordinates in metres, one row per node; the row is the node index.
    pub nodes: Vec<[f64; 3]>,
    /// Original Gmsh node tag of each node (same length as `nodes`).
    pub node_tags: Vec<i64>,
    /// Volume element blocks (dimension 3), one per (kind, physical volume group).
    pub volumes: Vec<ElementBlock>,
    /// Surface element blocks (dimension 2), one per (kind, physical surface group).
    pub surfaces: Vec<ElementBlock>,
    /// Node sets: physical surface group name → sorted, unique node indices.
    pub node_sets: BTreeMap<String, Vec<u32>>,
}

impl Mesh {
    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of volume elements over all blocks.
    pub fn volume_element_count(&self) -> usize {
        self.volumes.iter().map(|b| b.len()).sum()
    }

    /// Names of the volume regions (physical volume groups), sorted and unique.
    pub fn region_names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.volumes.iter().map(|b| b.group.clone()).collect();
        v.sort();
        v.dedup();
        v
    }

    /// Multiply every coordinate by `factor` (e.g. 1e-3 for a mesh in mm).
    pub fn scale(&mut self, factor: f64) {
        for p in &mut self.nodes {
            for c in p.iter_mut() {
                *c *= factor;
            }
        }
    }
}
