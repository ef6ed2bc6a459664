//! Results of `simulate`: what is recorded ([`ResultsSpec`]), the in-memory [`Recorder`], the
//! [`RunSummary`], and the files — HDF5 ([`write_hdf5`], [`read_results`]) and CSV
//! ([`write_csv`], [`read_csv`]). The layout is in `docs/results-format.md`.
//!
//! Both writers are atomic per file: data go to a temporary file next to the target that is
//! renamed into place when complete and removed on error.

mod atomic;
mod csv;
mod error;
mod h5read;
mod h5write;
mod names;
mod recorder;
mod spec;
mod summary;

#[cfg(test)]
mod tests;

pub use csv::{format_value, read_csv, write_csv, CsvTable};
pub use error::ResultsError;
pub use h5read::{read_results, OutputData, ResultsFile};
pub use h5write::write_hdf5;
pub use names::{FORMAT_NAME, FORMAT_VERSION, UNITS};
pub use recorder::Recorder;
pub use spec::{OutputSpec, ResultsSpec};
pub use summary::{significant, HotSpot, HotSpots, RunSummary, HOT_SPOT_COLUMNS, STATUS_COMPLETE};
