//! The `.vtu` writer: VTK XML `UnstructuredGrid`, little-endian raw binary appended data with
//! `UInt64` block headers (the layout ParaView writes uncompressed; meshio reads it). A file
//! is assembled in one buffer (header, then every block encoded slice by slice) and written
//! with one call.

use std::fmt::Write as _;
use std::path::Path;

use super::atomic::write_atomically;
use super::error::VtuError;
use super::field::{check_section, Field, VtuData};
use super::mesh::VtuMesh;
use super::xml::escape;

/// Where the numbers of one appended block come from, and as which VTK type they are stored.
#[derive(Clone, Copy)]
pub(super) enum Source<'a> {
    /// `Float64` values as given.
    F64(&'a [f64]),
    /// `Float64` point coordinates x y z.
    Points(&'a [[f64; 3]]),
    /// Indices stored as `Int32` (each known to be ≤ `i32::MAX`).
    U32AsI32(&'a [u32]),
    /// Indices stored as `Int64`.
    U32AsI64(&'a [u32]),
    /// Offsets stored as `Int32` (each known to be ≤ `i32::MAX`).
    U64AsI32(&'a [u64]),
    /// Offsets stored as `Int64`.
    U64AsI64(&'a [u64]),
    /// `UInt8` values as given.
    U8(&'a [u8]),
}

impl Source<'_> {
    /// Number of values.
    fn len(&self) -> usize {
        match self {
            Source::F64(v) => v.len(),
            Source::Points(v) => 3 * v.len(),
            Source::U32AsI32(v) | Source::U32AsI64(v) => v.len(),
            Source::U64AsI32(v) | Source::U64AsI64(v) => v.len(),
            Source::U8(v) => v.len(),
        }
    }

    /// VTK type name and bytes per value.
    fn scalar(&self) -> (&'static str, usize) {
        match self {
            Source::F64(_) | Source::Points(_) => ("Float64", 8),
            Source::U32AsI32(_) | Source::U64AsI32(_) => ("Int32", 4),
            Source::U32AsI64(_) | Source::U64AsI64(_) => ("Int64", 8),
            Source::U8(_) => ("UInt8", 1),
        }
    }

    /// Size of the values in bytes.
    pub(super) fn byte_len(&self) -> usize {
        self.len() * self.scalar().1
    }

    /// Appends the values little-endian to `buf` (resized once, then filled in place).
    fn encode(&self, buf: &mut Vec<u8>) {
        let start = buf.len();
        buf.resize(start + self.byte_len(), 0);
        let out = &mut buf[start..];
        match *self {
            Source::F64(v) => {
                for (c, x) in out.chunks_exact_mut(8).zip(v) {
                    c.copy_from_slice(&x.to_le_bytes());
                }
            }
            Source::Points(v) => {
                for (c, x) in out.chunks_exact_mut(8).zip(v.iter().flatten()) {
                    c.copy_from_slice(&x.to_le_bytes());
                }
            }
            Source::U32AsI32(v) => {
                for (c, &x) in out.chunks_exact_mut(4).zip(v) {
                    c.copy_from_slice(&x.to_le_bytes()); // ≤ i32::MAX: same bytes as i32
                }
            }
            Source::U32AsI64(v) => {
                for (c, &x) in out.chunks_exact_mut(8).zip(v) {
                    c.copy_from_slice(&i64::from(x).to_le_bytes());
                }
            }
            Source::U64AsI32(v) => {
                for (c, &x) in out.chunks_exact_mut(4).zip(v) {
                    c.copy_from_slice(&(x as u32).to_le_bytes()); // ≤ i32::MAX
                }
            }
            Source::U64AsI64(v) => {
                for (c, &x) in out.chunks_exact_mut(8).zip(v) {
                    c.copy_from_slice(&x.to_le_bytes()); // ≤ i64::MAX (a slice length)
                }
            }
            Source::U8(v) => out.copy_from_slice(v),
        }
    }
}

/// One `<DataArray>` and its appended block.
#[derive(Clone, Copy)]
pub(super) struct Block<'a> {
    /// Array name.
    pub name: &'a str,
    /// Components per tuple.
    pub components: usize,
    /// The values.
    pub source: Source<'a>,
}

impl<'a> Block<'a> {
    /// A `Float64` block of the field `f`.
    pub fn of_field(f: &Field<'a>) -> Block<'a> {
        Block {
            name: f.name,
            components: f.components,
            source: Source::F64(f.values),
        }
    }
}

/// The arrays of one `.vtu` document, section by section in document order.
pub(super) struct Document<'a> {
    /// Whole-data-set arrays.
    pub field: Vec<Block<'a>>,
    /// Point arrays.
    pub point: Vec<Block<'a>>,
    /// Cell arrays.
    pub cell: Vec<Block<'a>>,
    /// The `Points` array.
    pub points: Block<'a>,
    /// `connectivity`, `offsets`, `types`.
    pub cells: [Block<'a>; 3],
    /// Number of points.
    pub n_points: usize,
    /// Number of cells.
    pub n_cells: usize,
}

/// An assembled file: its bytes, and where the values of every block start.
pub(super) struct Assembled {
    /// The whole file.
    pub bytes: Vec<u8>,
    /// Start of the values (after the `u64` count) of each `point` block, in document order.
    pub point_starts: Vec<usize>,
    /// Start of the values of the `Points` block.
    pub points_start: usize,
}

const TRAILER: &str = "\n  </AppendedData>\n</VTKFile>\n";

impl<'a> Document<'a> {
    /// The cell blocks of `mesh`: `Int32` connectivity and offsets where every value fits
    /// (always in practice), else `Int64`.
    pub fn cell_blocks(mesh: &VtuMesh<'a>) -> [Block<'a>; 3] {
        let small = |x: u64| x <= i32::MAX as u64;
        let conn_fits = mesh.connectivity.iter().all(|&p| small(u64::from(p)));
        let offs_fits = mesh.offsets.last().is_none_or(|&o| small(o));
        let block = |name, source| Block {
            name,
            components: 1,
            source,
        };
        [
            block(
                "connectivity",
                if conn_fits {
                    Source::U32AsI32(mesh.connectivity)
                } else {
                    Source::U32AsI64(mesh.connectivity)
                },
            ),
            block(
                "offsets",
                if offs_fits {
                    Source::U64AsI32(mesh.offsets)
                } else {
                    Source::U64AsI64(mesh.offsets)
                },
            ),
            block("types", Source::U8(mesh.types)),
        ]
    }

    /// The document of `mesh` with the arrays `data`.
    pub fn new(mesh: &VtuMesh<'a>, data: &VtuData<'a>) -> Document<'a> {
        Document {
            field: data.field.iter().map(Block::of_field).collect(),
            point: data.point.iter().map(Block::of_field).collect(),
            cell: data.cell.iter().map(Block::of_field).collect(),
            points: Block {
                name: "Points",
                components: 3,
                source: Source::Points(mesh.points),
            },
            cells: Document::cell_blocks(mesh),
            n_points: mesh.points.len(),
            n_cells: mesh.cell_count(),
        }
    }

    /// All blocks in document order.
    fn blocks(&self) -> impl DoubleEndedIterator<Item = &Block<'a>> {
        self.field
            .iter()
            .chain(&self.point)
            .chain(&self.cell)
            .chain(std::iter::once(&self.points))
            .chain(&self.cells)
    }

    /// The XML header up to and including the `_` that starts the appended data.
    fn header(&self) -> String {
        // The blocks are appended in the reverse of their document order: meshio renumbers
        // the offsets in place while it scans the blocks and looks each one up by its
        // original offset, first match in document order; in forward order a renumbered
        // offset can equal a later block's original one (e.g. three 1-tuple field arrays),
        // in reverse it cannot.
        let mut offset: usize = self.blocks().map(|b| 8 + b.source.byte_len()).sum();
        let mut s = String::with_capacity(2048);
        let mut arrays = |s: &mut String, blocks: &[Block], indent: &str, tuples: bool| {
            for b in blocks {
                let (kind, _) = b.source.scalar();
                let _ = write!(
                    s,
                    "{indent}<DataArray type=\"{kind}\" Name=\"{}\"",
                    escape(b.name)
                );
                // Absent means 1 (VTK); meshio then reads a scalar array as shape (n,).
                if b.components != 1 {
                    let _ = write!(s, " NumberOfComponents=\"{}\"", b.components);
                }
                if tuples {
                    let _ = write!(s, " NumberOfTuples=\"{}\"", b.source.len() / b.components);
                }
                offset -= 8 + b.source.byte_len();
                let _ = writeln!(s, " format=\"appended\" offset=\"{offset}\"/>");
            }
        };
        s.push_str("<?xml version=\"1.0\"?>\n");
        s.push_str("<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n");
        s.push_str("  <UnstructuredGrid>\n");
        if !self.field.is_empty() {
            s.push_str("    <FieldData>\n");
            arrays(&mut s, &self.field, "      ", true);
            s.push_str("    </FieldData>\n");
        }
        let _ = writeln!(
            s,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
            self.n_points, self.n_cells
        );
        s.push_str("      <PointData>\n");
        arrays(&mut s, &self.point, "        ", false);
        s.push_str("      </PointData>\n      <CellData>\n");
        arrays(&mut s, &self.cell, "        ", false);
        s.push_str("      </CellData>\n      <Points>\n");
        arrays(
            &mut s,
            std::slice::from_ref(&self.points),
            "        ",
            false,
        );
        s.push_str("      </Points>\n      <Cells>\n");
        arrays(&mut s, &self.cells, "        ", false);
        s.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
        s.push_str("  <AppendedData encoding=\"raw\">\n   _");
        s
    }

    /// The whole file in one buffer.
    pub fn assemble(&self) -> Assembled {
        let header = self.header();
        let data: usize = self.blocks().map(|b| 8 + b.source.byte_len()).sum();
        let mut bytes = Vec::with_capacity(header.len() + data + TRAILER.len());
        bytes.extend_from_slice(header.as_bytes());
        let mut starts = Vec::with_capacity(self.blocks().count());
        for b in self.blocks().rev() {
            bytes.extend_from_slice(&(b.source.byte_len() as u64).to_le_bytes());
            starts.push(bytes.len());
            b.source.encode(&mut bytes);
        }
        starts.reverse(); // now in document order
                          // meshio drops everything after the last newline before `</AppendedData>`.
        bytes.extend_from_slice(TRAILER.as_bytes());
        let first_point = self.field.len();
        Assembled {
            bytes,
            point_starts: starts[first_point..first_point + self.point.len()].to_vec(),
            points_start: starts[first_point + self.point.len() + self.cell.len()],
        }
    }
}

/// Checks `mesh` and the arrays `data` for the file `path`.
pub(super) fn check(path: &Path, mesh: &VtuMesh<'_>, data: &VtuData<'_>) -> Result<(), VtuError> {
    mesh.check().map_err(|reason| VtuError::BadMesh {
        path: path.to_path_buf(),
        reason,
    })?;
    let sections = [
        ("point", data.point, Some((mesh.points.len(), "points"))),
        ("cell", data.cell, Some((mesh.cell_count(), "cells"))),
        ("field", data.field, None),
    ];
    for (kind, fields, tuples) in sections {
        check_section(fields, tuples).map_err(|(name, reason)| VtuError::BadField {
            path: path.to_path_buf(),
            kind,
            name,
            reason,
        })?;
    }
    Ok(())
}

/// Writes `mesh` with the arrays `data` to the `.vtu` file `path` (replacing it atomically:
/// temporary file + rename). Nothing is written if the mesh or an array is inconsistent.
///
/// Point arrays need one tuple per point, cell arrays one per cell; whole-data-set arrays
/// (`data.field`) any number of tuples. All values are written as `Float64` bit for bit.
/// For many files of one mesh use [`super::FrameTemplate`], which encodes the cells once.
pub fn write_vtu(path: &Path, mesh: &VtuMesh<'_>, data: &VtuData<'_>) -> Result<(), VtuError> {
    check(path, mesh, data)?;
    write_atomically(path, &Document::new(mesh, data).assemble().bytes)
}
