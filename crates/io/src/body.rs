//! Body file (HDF5), schema v1 — the full layout is in `docs/body-format.md`.
//!
//! [`write_body`] validates a [`BodyFile`] and writes it atomically; [`BodyReader`] opens a
//! file, checks its format markers and loads one group at a time; [`read_body`] loads it all;
//! [`group_sizes`] tells how much storage each part takes.
//! Everything is plain data: matrices are row-major `Vec<f64>` with their shapes, sparse
//! matrices are [`Csr`].

mod error;
mod geometric;
mod geometric_nodal;
mod h5read;
mod h5write;
mod modes_cb;
mod names;
mod nonlinear;
mod parts_read;
mod parts_schema;
mod parts_validate;
mod parts_write;
mod read;
mod recovery;
mod rows;
mod schema;
mod sizes;
mod validate;
mod write;

pub use error::BodyError;
pub use geometric::{
    is_free_support, GeometricStiffnessData, FREE_SUPPORT_PREFIX, GEOMETRIC_CASES,
    GEOMETRIC_STIFFNESS,
};
pub use geometric_nodal::{NodalGeometricStiffness, GEOMETRIC_STIFFNESS_NODAL};
pub use nonlinear::{NonlinearElements, NONLINEAR};
pub use read::{read_body, BodyReader};
pub use recovery::{node_rows, RecoveryRows, StressRecovery, STRAIN_COMPONENTS, STRESS_RECOVERY};
pub use schema::{
    BasisKind, BodyFile, BodyMesh, BodyMeta, CraigBamptonColumns, Csr, FeMatrices,
    FfrfInvariantsData, GcmsData, InterfaceData, InterfaceKind, LumpedFfrfData, MassKind,
    ModeBasis, ModeRow, RawColumn, ReducedMatrices, RegionMaterial, StressModes, DOF_ORDER,
    FORMAT_NAME, FORMAT_VERSION, KNOWN_LUMPINGS, RAW_FIXED_INTERFACE, RAW_STATIC, UNITS,
};
pub use sizes::group_sizes;
pub use write::write_body;
