//! Root package of flexbody: hosts the end-to-end tests (`tests/`) and the benchmark binaries
//! (`src/bin/`), with the helpers they share.

pub mod bench;
pub mod chain;
pub mod stability;
