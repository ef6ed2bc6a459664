//! Body file (HDF5), schema v1 — the full layout is in `docs/body-format.md`.
//!
//! [`write_body`] validates a [`BodyFile`] and writes it atomically; [`BodyReader`] opens a
//! file, checks its format markers and loads one group at a time; [`read_body`] loads it all.
//! Everything is plain data: matrices are row-major `Vec<f64>` with their shapes, sparse
//! matrices are [`Csr`].

mod error;
mod h5read;
mod h5write;
mod names;
mod read;
mod schema;
mod validate;
mod write;

pub use error::BodyError;
pub use read::{read_body, BodyReader};
pub use schema::{
    BasisKind, BodyFile, BodyMesh, BodyMeta, Csr, FeMatrices, MassKind, ModeBasis, ModeRow,
    ReducedMatrices, RegionMaterial, DOF_ORDER, FORMAT_NAME, FORMAT_VERSION, UNITS,
};
pub use write::write_body;
