//! VTK XML output for ParaView (and meshio): `.vtu` unstructured grids ([`write_vtu`]) and
//! `.pvd` series ([`PvdSeries`]). The file layout is described in `docs/vtu.md`.
//!
//! # Format
//! `.vtu` files are VTK XML `UnstructuredGrid` version 1.0, `byte_order="LittleEndian"`,
//! `header_type="UInt64"`, with every array in one `<AppendedData encoding="raw">` block
//! (each array = its byte count as a little-endian `u64`, then the values). Numbers are
//! `Float64` (points and fields, bit for bit as given), `Int32` (connectivity, offsets;
//! `Int64` if a value exceeds `i32::MAX`) and `UInt8` (cell types). ParaView ≥ 5 and
//! meshio ≥ 5 read them. Each file is assembled in memory and written with one call.
//!
//! Every file is written to a temporary file next to the target and renamed into place, so
//! a reader never sees half a file; a `.pvd` is always rewritten whole and is therefore
//! always a complete series (an interrupted run leaves a valid one), at every append or,
//! throttled, at most once per wall-time interval plus at the end.
//!
//! # API
//! ```no_run
//! use flexbody_io::vtu::{cell_type, write_vtu, Field, PvdSeries, VtuCells, VtuData};
//! use std::path::Path;
//! # fn main() -> Result<(), flexbody_io::vtu::VtuError> {
//! let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
//! let cells = VtuCells::uniform(cell_type::TRIANGLE, 3, &[0, 1, 2]);
//! let u = [0.0; 9]; // one 3-vector per point, metres
//! let point = [Field::new("displacement", 3, &u)];
//! let data = VtuData { point: &point, ..VtuData::default() };
//! let mut series = PvdSeries::create(Path::new("out/run.pvd"))?;
//! write_vtu(Path::new("out/run_000000.vtu"), &cells.mesh(&points), &data)?;
//! series.append(0.0, "run_000000.vtu")?; // file name relative to the .pvd's folder
//! # Ok(()) }
//! ```
//! - [`VtuMesh`]: borrowed `points: &[[f64; 3]]`, `connectivity: &[u32]` (concatenated),
//!   `offsets: &[u64]` (VTK end offsets), `types: &[u8]` (VTK ids, [`cell_type`]);
//!   [`VtuCells`] owns the three cell arrays and lends a [`VtuMesh`] for any point set.
//! - [`Field`]: a named `f64` array, `components` per tuple (1, 3, 6 = xx yy zz xy yz xz, …);
//!   [`VtuData`] groups point, cell and whole-data-set (`FieldData`) arrays.
//! - [`write_vtu`]`(path, &mesh, &data)`; [`PvdSeries::create`]`(path)`,
//!   [`PvdSeries::create_throttled`]`(path, interval)`, [`PvdSeries::append`]`(time, file)`,
//!   [`PvdSeries::append_part`]`(time, part, file)`, [`PvdSeries::flush`]`()`.
//! - [`FrameTemplate`]: the frames of an animation (same cells and point-array names):
//!   header and cells encoded once, [`FrameTemplate::write`]`(path, points, fields)` or
//!   [`FrameTemplate::write_with`]`(path, |f| f.push(point, values))` per frame.
//! - Errors: [`VtuError`], each naming the file; nothing is written on a bad mesh or array.

mod atomic;
mod error;
mod field;
mod mesh;
mod pvd;
mod template;
mod write;
mod xml;

#[cfg(test)]
mod frame_tests;
#[cfg(test)]
mod tests;

pub use error::VtuError;
pub use field::{Field, VtuData};
pub use mesh::{cell_type, VtuCells, VtuMesh};
pub use pvd::{PvdEntry, PvdSeries};
pub use template::{FrameFill, FrameTemplate};
pub use write::write_vtu;
