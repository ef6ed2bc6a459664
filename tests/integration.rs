//! The integration tests of `flexbody`, one test binary with a module per file of
//! this folder (one link instead of one per file). All of them, or one file's:
//!
//! ```text
//! cargo test --release --test integration
//! cargo test --release --test integration simulate_pendulum::
//! ```
//!
//! `Cargo.toml` sets `autotests = false`: a new file `tests/<name>.rs` is compiled once its line
//! `mod <name>;` is added below (the workspace's tests/test_layout.rs fails on a file without
//! one). A helper shared by several files is a module here as well, used with
//! `use crate::<helper>;` (README.md, "Tests").

// helpers shared by several test files
mod common;
mod hex8_block;

// the test files, one module each
mod acceleration_outputs;
mod acf_point_load;
mod bench_reduce_options;
mod block_sparse;
mod doc_references;
mod driven_joints;
mod fncf;
mod formulations;
mod geometric_stiffening;
mod iterative_solver;
mod linearity;
mod lumped_ffrf;
mod node_outputs;
mod nonlinear_dynamics;
mod nonlinear_static;
mod reduce_block;
mod rotor_body_axes;
mod scene_errors;
mod simulate_pendulum;
mod stiffening_summary;
mod stress_outputs;
mod stress_static;
mod study_bundled;
mod test_layout;
