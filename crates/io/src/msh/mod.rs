//! Gmsh MSH reader: MSH 4.1 and 2.2, ASCII and binary.
//!
//! Sections read: `$MeshFormat`, `$PhysicalNames`, `$Entities` (4.1: the physical tags of each
//! entity), `$Nodes`, `$Elements`; every other section (`$Periodic`, `$NodeData`, …) is skipped
//! by scanning to its `$End…` marker.
//!
//! What becomes what:
//! - node index = position of the node in the file (0-based), the Gmsh tag is kept in
//!   [`Mesh::node_tags`]; nodes no volume element uses are kept;
//! - physical volume groups → [`Mesh::volumes`] blocks (group = physical name, or
//!   `"physical_<tag>"` if unnamed, or `""` for elements of volumes in no physical group);
//! - physical surface groups → [`Mesh::surfaces`] blocks and [`Mesh::node_sets`] (sorted
//!   unique node indices of their elements); surface elements in no group are kept in blocks
//!   with group `""` and make no node set;
//! - point and line elements are skipped; other unsupported types are errors.
//!
//! Every error names the file and the line (ASCII) or byte offset (binary). The reader never
//! panics, whatever the input.

mod builder;
mod cursor;
mod element_types;
mod error;
mod v2;
mod v4;

use std::path::Path;

pub use error::{Location, MshError, Problem};

use crate::mesh::Mesh;
use builder::MeshBuilder;
use cursor::{excerpt, Cursor};

/// MSH versions this reader understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Version {
    V41,
    V22,
}

/// Read and parse the MSH file at `path` (lengths in the file's units, usually metres).
pub fn read_msh(path: &Path) -> Result<Mesh, MshError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| MshError::Io {
        file: name.clone(),
        source,
    })?;
    parse_msh(&bytes, &name)
}

/// Parse the MSH file content `bytes`; `source_name` (usually the path) names it in errors.
pub fn parse_msh(bytes: &[u8], source_name: &str) -> Result<Mesh, MshError> {
    let mut c = Cursor::new(bytes, source_name);
    let version = mesh_format(&mut c)?;
    let mut b = MeshBuilder::new(bytes.len());
    let mut groups = v4::EntityGroups::new();
    let mut nodes_at: Option<usize> = None;
    let mut elements_at: Option<usize> = None;
    while !c.at_end() {
        let (at, t) = c.token("a section header")?;
        let Some(name) = t.strip_prefix(b"$") else {
            return Err(c.error_at(
                at,
                Problem::Unexpected {
                    expected: "a section header ($Nodes, $Elements, …)".to_string(),
                    found: excerpt(t),
                },
            ));
        };
        match name {
            b"PhysicalNames" => physical_names(&mut c, &mut b)?,
            b"Entities" if version == Version::V41 => groups = v4::entities(&mut c)?,
            b"PartitionedEntities" => return Err(c.error_at(at, Problem::Partitioned)),
            b"Nodes" => {
                nodes_at.get_or_insert(at);
                match version {
                    Version::V41 => v4::nodes(&mut c, &mut b)?,
                    Version::V22 => v2::nodes(&mut c, &mut b)?,
                }
            }
            b"Elements" => {
                if nodes_at.is_none() {
                    return Err(c.error_at(at, Problem::ElementsBeforeNodes));
                }
                elements_at.get_or_insert(at);
                match version {
                    Version::V41 => v4::elements(&mut c, &mut b, &groups)?,
                    Version::V22 => v2::elements(&mut c, &mut b)?,
                }
            }
            other => {
                let section = String::from_utf8_lossy(other).into_owned();
                c.skip_section(&section, at)?;
            }
        }
    }
    let empty_at = if b.node_count() == 0 {
        nodes_at
    } else {
        elements_at.or(nodes_at)
    };
    b.finish()
        .map_err(|p| c.error_at(empty_at.unwrap_or(c.len()), p))
}

/// Read `$MeshFormat … $EndMeshFormat`; switch the cursor to binary mode if the file is.
fn mesh_format(c: &mut Cursor) -> Result<Version, MshError> {
    let (at, t) = c.token("$MeshFormat")?;
    if t == b"$NOD" || t == b"$NOE" {
        return Err(c.error_at(
            at,
            Problem::UnsupportedVersion {
                version: "1.0".to_string(),
            },
        ));
    }
    if t != b"$MeshFormat" {
        return Err(c.error_at(at, Problem::NotMsh { found: excerpt(t) }));
    }
    let (vat, v) = c.token("MSH version")?;
    let version = match v {
        b"4.1" => Version::V41,
        b"2.2" => Version::V22,
        _ => {
            return Err(c.error_at(
                vat,
                Problem::UnsupportedVersion {
                    version: excerpt(v),
                },
            ))
        }
    };
    let fat = c.mark();
    let file_type = c.ascii_i64("file type (0 ASCII, 1 binary)")?;
    let dat = c.mark();
    let data_size = c.ascii_i64("data size")?;
    match file_type {
        0 => {}
        1 => {
            let size_t = match (version, data_size) {
                (Version::V41, 4 | 8) | (Version::V22, 8) => data_size as usize,
                _ => {
                    return Err(c.error_at(
                        dat,
                        Problem::UnsupportedFormat {
                            what: format!("data size {data_size} for a binary file"),
                        },
                    ))
                }
            };
            c.skip_line();
            let eat = c.mark();
            let raw = c.take(4, "the binary endianness check integer")?;
            let mut word = [0u8; 4];
            word.copy_from_slice(raw);
            let big = match (u32::from_le_bytes(word), u32::from_be_bytes(word)) {
                (1, _) => false,
                (_, 1) => true,
                (value, _) => {
                    c.set_binary(false, size_t);
                    return Err(c.error_at(eat, Problem::BadEndianness { value }));
                }
            };
            c.set_binary(big, size_t);
        }
        _ => {
            return Err(c.error_at(
                fat,
                Problem::UnsupportedFormat {
                    what: format!("file type {file_type} (0 = ASCII, 1 = binary)"),
                },
            ))
        }
    }
    c.expect("$EndMeshFormat")?;
    Ok(version)
}

/// Read `$PhysicalNames` (always ASCII): `dim tag "name"` lines.
fn physical_names(c: &mut Cursor, b: &mut MeshBuilder) -> Result<(), MshError> {
    let n = c.ascii_u64("number of physical names")?;
    for _ in 0..n {
        let at = c.mark();
        let dim = c.ascii_i64("dimension of a physical group")?;
        let tag = c.ascii_i64("tag of a physical group")?;
        let name = c.quoted("name of a physical group")?;
        let dim = u8::try_from(dim).ok().filter(|&d| d <= 3).ok_or_else(|| {
            c.error_at(
                at,
                Problem::Invalid {
                    what: format!("physical group dimension {dim}"),
                },
            )
        })?;
        b.add_physical_name(dim, tag, String::from_utf8_lossy(name).into_owned());
    }
    c.expect("$EndPhysicalNames")
}
