//! Errors of the MSH reader: every error names the file, the place (line or byte offset) and
//! what to do about it.

use std::fmt;

/// Where in a mesh file a problem was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number (ASCII files).
    Line(usize),
    /// 0-based byte offset (binary files).
    Offset(usize),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Offset(n) => write!(f, "byte offset {n}"),
        }
    }
}

/// Supported element families, listed in messages.
const SUPPORTED: &str = "tet4, tet10, hex8, hex20, hex27, wedge6, wedge15 (volumes) and \
tri3, tri6, quad4, quad8, quad9 (surfaces); points and lines are skipped";

/// What is wrong with a mesh file (the part of an [`MshError`] after the location).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Problem {
    /// The file does not start with `$MeshFormat`.
    #[error(
        "this is not a Gmsh MSH file (it must start with $MeshFormat, found {found:?}); \
             export the mesh from gmsh as .msh (gmsh -save -format msh41)"
    )]
    NotMsh {
        /// What the file starts with.
        found: String,
    },
    /// The file ends in the middle of something.
    #[error("the file ends while reading {expected}: it is truncated; export or copy it again")]
    Truncated {
        /// What the reader was reading.
        expected: String,
    },
    /// A section has no end marker.
    #[error(
        "section ${section} has no $End{section} marker: the file is truncated or corrupt; \
             export it again"
    )]
    MissingEnd {
        /// Section name without the `$`.
        section: String,
    },
    /// A token other than the expected one.
    #[error(
        "expected {expected}, found {found:?}: the section's counts do not match its content; \
             the file is corrupt, export it again"
    )]
    Unexpected {
        /// What the reader expected.
        expected: String,
        /// What it found (possibly shortened).
        found: String,
    },
    /// A number that does not parse, or is out of range.
    #[error("malformed number for {expected}: {found:?}; the file is corrupt, export it again")]
    MalformedNumber {
        /// What the number is (e.g. "x coordinate of node 12").
        expected: String,
        /// The text found (possibly shortened).
        found: String,
    },
    /// A version other than 4.1 and 2.2.
    #[error("unsupported MSH version {version}: re-export as MSH 4.1 or 2.2, e.g. gmsh -save -format msh41 \
             (or Mesh.MshFileVersion = 4.1)")]
    UnsupportedVersion {
        /// Version string of the file.
        version: String,
    },
    /// File type other than 0 (ASCII) and 1 (binary), or a bad data size.
    #[error("unsupported $MeshFormat {what}: re-export with gmsh -save -format msh41")]
    UnsupportedFormat {
        /// Description of the bad field.
        what: String,
    },
    /// The binary endianness check integer is neither 1 nor byte-swapped 1.
    #[error("the binary endianness check integer is {value:#010x}, not 1: the file is corrupt, export it again")]
    BadEndianness {
        /// The raw value (little-endian reading).
        value: u32,
    },
    /// The mesh is partitioned.
    #[error(
        "partitioned meshes are not supported: save the mesh unpartitioned \
             (Mesh.PartitionSplitMeshFiles = 0 without partitioning, or gmsh -part 0)"
    )]
    Partitioned,
    /// `$Elements` before `$Nodes`.
    #[error("$Elements comes before $Nodes: write the nodes first (gmsh always does; re-export)")]
    ElementsBeforeNodes,
    /// An element type number Gmsh does not define.
    #[error("unknown element type {code}; supported: {SUPPORTED}")]
    UnknownElementType {
        /// Gmsh element type number.
        code: i64,
    },
    /// A Gmsh element type flexbody does not handle.
    #[error(
        "unsupported element type {code} ({name}); supported: {SUPPORTED}; re-mesh with these \
             (e.g. Mesh.ElementOrder = 1 or 2, no pyramids)"
    )]
    UnsupportedElementType {
        /// Gmsh element type number.
        code: i64,
        /// Gmsh's name of the type.
        name: &'static str,
    },
    /// An element refers to a node tag not in `$Nodes`.
    #[error(
        "element {element} references node {node}, which $Nodes does not define; the file is \
             corrupt or was edited by hand, export it again"
    )]
    UndefinedNode {
        /// Element tag.
        element: i64,
        /// Node tag.
        node: i64,
    },
    /// A node tag defined twice.
    #[error(
        "node tag {tag} is defined twice; renumber the nodes (gmsh: Mesh.RenumberNodes / \
             Coherence Mesh) and export again"
    )]
    DuplicateNode {
        /// Node tag.
        tag: i64,
    },
    /// A volume element tag defined twice in the same group.
    #[error("volume element tag {tag} appears twice; remove the duplicate (gmsh: Coherence Mesh) and export again")]
    DuplicateElement {
        /// Element tag.
        tag: i64,
    },
    /// A volume element in two physical volume groups.
    #[error("volume element {element} belongs to two physical volume groups, {first:?} and {second:?}: \
             a volume element must belong to one region; remove it from one group")]
    ConflictingRegions {
        /// Element tag.
        element: i64,
        /// First group.
        first: String,
        /// Second group.
        second: String,
    },
    /// No node at all.
    #[error("the mesh is empty (no nodes): mesh the geometry (gmsh -3) before saving")]
    EmptyMesh,
    /// Nodes and maybe surface elements, but no volume element.
    #[error(
        "no volume elements: the mesh has only surface elements ({surfaces} of them): mesh the \
             volume (gmsh -3); if you defined physical groups, add a physical volume group \
             (gmsh saves only elements of physical groups)"
    )]
    NoVolumeElements {
        /// Number of surface elements read.
        surfaces: usize,
    },
    /// A count or index that cannot be right.
    #[error("invalid {what}: the file is corrupt, export it again")]
    Invalid {
        /// Description.
        what: String,
    },
}

/// An error of [`super::read_msh`] / [`super::parse_msh`].
#[derive(Debug, thiserror::Error)]
pub enum MshError {
    /// The file could not be read from disk.
    #[error("cannot read mesh file {file}: {source}")]
    Io {
        /// Path of the file.
        file: String,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file content is not a valid mesh flexbody can use.
    #[error("{file}, {at}: {problem}")]
    Format {
        /// Name of the source (path).
        file: String,
        /// Line or byte offset.
        at: Location,
        /// What is wrong and what to do.
        problem: Problem,
    },
}

impl MshError {
    /// The problem, if this is a format error.
    pub fn problem(&self) -> Option<&Problem> {
        match self {
            MshError::Format { problem, .. } => Some(problem),
            MshError::Io { .. } => None,
        }
    }

    /// The location, if this is a format error.
    pub fn location(&self) -> Option<Location> {
        match self {
            MshError::Format { at, .. } => Some(*at),
            MshError::Io { .. } => None,
        }
    }
}
