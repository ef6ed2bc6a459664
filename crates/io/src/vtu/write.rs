//! The `.vtu` writer: VTK XML `UnstructuredGrid`, little-endian raw binary appended data with
//! `UInt64` block headers (the layout ParaView writes uncompressed; meshio reads it).

use std::io::Write;
use std::path::Path;

use super::atomic::write_atomically;
use super::error::VtuError;
use super::field::{check_section, Field, VtuData};
use super::mesh::VtuMesh;
use super::xml::escape;

/// VTK scalar type of an appended block.
#[derive(Clone, Copy)]
enum Scalar {
    Float64,
    Int64,
    UInt8,
}

impl Scalar {
    fn name(self) -> &'static str {
        match self {
            Scalar::Float64 => "Float64",
            Scalar::Int64 => "Int64",
            Scalar::UInt8 => "UInt8",
        }
    }

    fn size(self) -> u64 {
        match self {
            Scalar::Float64 | Scalar::Int64 => 8,
            Scalar::UInt8 => 1,
        }
    }
}

/// Where the bytes of one appended block come from.
#[derive(Clone, Copy)]
enum Source<'a> {
    F64(&'a [f64]),
    Points(&'a [[f64; 3]]),
    U32AsI64(&'a [u32]),
    U64AsI64(&'a [u64]),
    U8(&'a [u8]),
}

impl Source<'_> {
    fn len(&self) -> usize {
        match self {
            Source::F64(v) => v.len(),
            Source::Points(v) => 3 * v.len(),
            Source::U32AsI64(v) => v.len(),
            Source::U64AsI64(v) => v.len(),
            Source::U8(v) => v.len(),
        }
    }
}

/// One `<DataArray>` and its appended block.
struct Block<'a> {
    name: &'a str,
    scalar: Scalar,
    components: usize,
    source: Source<'a>,
}

impl Block<'_> {
    fn byte_len(&self) -> u64 {
        self.source.len() as u64 * self.scalar.size()
    }
}

fn f64_block<'a>(f: &Field<'a>) -> Block<'a> {
    Block {
        name: f.name,
        scalar: Scalar::Float64,
        components: f.components,
        source: Source::F64(f.values),
    }
}

/// Writes `mesh` with the arrays `data` to the `.vtu` file `path` (replacing it atomically:
/// temporary file + rename). Nothing is written if the mesh or an array is inconsistent.
///
/// Point arrays need one tuple per point, cell arrays one per cell; whole-data-set arrays
/// (`data.field`) any number of tuples. All values are written as `Float64` bit for bit.
pub fn write_vtu(path: &Path, mesh: &VtuMesh<'_>, data: &VtuData<'_>) -> Result<(), VtuError> {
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
    write_atomically(path, |out| write_document(out, mesh, data))
}

/// Writes the XML header with every block's offset, then the appended blocks.
fn write_document(
    out: &mut impl Write,
    mesh: &VtuMesh<'_>,
    data: &VtuData<'_>,
) -> std::io::Result<()> {
    let field: Vec<Block> = data.field.iter().map(f64_block).collect();
    let point: Vec<Block> = data.point.iter().map(f64_block).collect();
    let cell: Vec<Block> = data.cell.iter().map(f64_block).collect();
    let points = [Block {
        name: "Points",
        scalar: Scalar::Float64,
        components: 3,
        source: Source::Points(mesh.points),
    }];
    let cells = [
        Block {
            name: "connectivity",
            scalar: Scalar::Int64,
            components: 1,
            source: Source::U32AsI64(mesh.connectivity),
        },
        Block {
            name: "offsets",
            scalar: Scalar::Int64,
            components: 1,
            source: Source::U64AsI64(mesh.offsets),
        },
        Block {
            name: "types",
            scalar: Scalar::UInt8,
            components: 1,
            source: Source::U8(mesh.types),
        },
    ];
    // The blocks are appended in the reverse of their document order: meshio renumbers the
    // offsets in place while it scans the blocks and looks each one up by its original
    // offset, first match in document order; in forward order a renumbered offset can equal
    // a later block's original one (e.g. three 1-tuple field arrays), in reverse it cannot.
    let all = || {
        field
            .iter()
            .chain(&point)
            .chain(&cell)
            .chain(&points)
            .chain(&cells)
    };
    let mut offset: u64 = all().map(|b| 8 + b.byte_len()).sum();
    let mut arrays = |out: &mut dyn Write, blocks: &[Block], indent: &str, tuples: bool| {
        for b in blocks {
            write!(
                out,
                "{indent}<DataArray type=\"{}\" Name=\"{}\"",
                b.scalar.name(),
                escape(b.name),
            )?;
            // Absent means 1 (VTK); meshio then reads a scalar array as shape (n,).
            if b.components != 1 {
                write!(out, " NumberOfComponents=\"{}\"", b.components)?;
            }
            if tuples {
                write!(out, " NumberOfTuples=\"{}\"", b.source.len() / b.components)?;
            }
            offset -= 8 + b.byte_len();
            writeln!(out, " format=\"appended\" offset=\"{offset}\"/>")?;
        }
        std::io::Result::Ok(())
    };
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(
        out,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(out, "  <UnstructuredGrid>")?;
    if !field.is_empty() {
        writeln!(out, "    <FieldData>")?;
        arrays(out, &field, "      ", true)?;
        writeln!(out, "    </FieldData>")?;
    }
    writeln!(
        out,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        mesh.points.len(),
        mesh.cell_count()
    )?;
    writeln!(out, "      <PointData>")?;
    arrays(out, &point, "        ", false)?;
    writeln!(out, "      </PointData>")?;
    writeln!(out, "      <CellData>")?;
    arrays(out, &cell, "        ", false)?;
    writeln!(out, "      </CellData>")?;
    writeln!(out, "      <Points>")?;
    arrays(out, &points, "        ", false)?;
    writeln!(out, "      </Points>")?;
    writeln!(out, "      <Cells>")?;
    arrays(out, &cells, "        ", false)?;
    writeln!(out, "      </Cells>")?;
    writeln!(out, "    </Piece>")?;
    writeln!(out, "  </UnstructuredGrid>")?;
    writeln!(out, "  <AppendedData encoding=\"raw\">")?;
    write!(out, "   _")?;
    let blocks: Vec<&Block> = all().collect();
    for b in blocks.into_iter().rev() {
        out.write_all(&b.byte_len().to_le_bytes())?;
        write_source(out, b.source)?;
    }
    // meshio drops everything after the last newline before `</AppendedData>`.
    writeln!(out)?;
    writeln!(out, "  </AppendedData>")?;
    writeln!(out, "</VTKFile>")
}

/// Writes the numbers of one block little-endian, in chunks.
fn write_source(out: &mut impl Write, source: Source<'_>) -> std::io::Result<()> {
    let mut buf = [0u8; 8192];
    let mut fill = 0;
    let mut put = |out: &mut dyn Write, bytes: &[u8]| {
        if fill + bytes.len() > buf.len() {
            out.write_all(&buf[..fill])?;
            fill = 0;
        }
        buf[fill..fill + bytes.len()].copy_from_slice(bytes);
        fill += bytes.len();
        std::io::Result::Ok(())
    };
    match source {
        Source::F64(v) => v.iter().try_for_each(|x| put(out, &x.to_le_bytes()))?,
        Source::Points(v) => v
            .iter()
            .flatten()
            .try_for_each(|x| put(out, &x.to_le_bytes()))?,
        Source::U32AsI64(v) => v
            .iter()
            .try_for_each(|&x| put(out, &i64::from(x).to_le_bytes()))?,
        Source::U64AsI64(v) => v.iter().try_for_each(|&x| put(out, &x.to_le_bytes()))?,
        Source::U8(v) => out.write_all(v)?,
    }
    out.write_all(&buf[..fill])
}
