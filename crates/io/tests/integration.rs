//! The integration tests of `flexbody-io`, one test binary with a module per file of
//! this folder (one link instead of one per file). All of them, or one file's:
//!
//! ```text
//! cargo test --release -p flexbody-io --test integration
//! cargo test --release -p flexbody-io --test integration msh_read::
//! ```
//!
//! `Cargo.toml` sets `autotests = false`: a new file `tests/<name>.rs` is compiled once its line
//! `mod <name>;` is added below (the workspace's tests/test_layout.rs fails on a file without
//! one). A helper shared by several files is a module here as well, used with
//! `use crate::<helper>;` (README.md, "Tests").

// helpers shared by several test files
mod body_support;
mod fuzz_support;

// the test files, one module each
mod body_errors;
mod body_geometric;
mod body_geometric_nodal;
mod body_h5py;
mod body_nonlinear;
mod body_parts;
mod body_parts_errors;
mod body_recovery;
mod body_roundtrip;
mod external_formats;
mod fe_input;
mod h5_lock;
mod msh_binary;
mod msh_errors;
mod msh_fuzz;
mod msh_perf;
mod msh_read;
mod msh_topology;
mod nodes_csv_layouts;
mod scene_fuzz;
