//! The integration tests of `flexbody-reduce`, one test binary with a module per file of
//! this folder (one link instead of one per file). All of them, or one file's:
//!
//! ```text
//! cargo test --release -p flexbody-reduce --test integration
//! cargo test --release -p flexbody-reduce --test integration cli_reduce::
//! ```
//!
//! `Cargo.toml` sets `autotests = false`: a new file `tests/<name>.rs` is compiled once its line
//! `mod <name>;` is added below (the workspace's tests/test_layout.rs fails on a file without
//! one). A helper shared by several files is a module here as well, used with
//! `use crate::<helper>;` (README.md, "Tests").

// helpers shared by several test files
mod cli_support;
mod craig_bampton_support;
mod eigen_support;
mod element_support;
mod external_cli_support;
mod external_support;
mod invariants_support;

// the test files, one module each
mod assembly_bench;
mod assembly_consistency;
mod assembly_meshes;
mod cli_basis_options;
mod cli_external_options;
mod cli_factor_progress;
mod cli_lumping;
mod cli_reduce;
mod cli_reduce_report;
mod cli_vtu;
mod craig_bampton_basis;
mod craig_bampton_exudyn;
mod craig_bampton_rbe3;
mod craig_bampton_shared_factor;
mod eigen_accuracy;
mod eigen_deflation;
mod eigen_ordering;
mod eigen_perf;
mod eigen_rigid;
mod eigen_single_factor;
mod eigen_slender;
mod element_errors;
mod element_matrices;
mod element_patch;
mod element_shape;
mod engine_slepc;
mod external_added_mass;
mod external_checks;
mod external_fe_inputs;
mod external_roundtrip;
mod external_weights;
mod gcms_basis;
mod invariants_brute_force;
mod invariants_free_free;
mod invariants_rigid;
mod mesh_formats;
mod modal_truncation_stress;
mod static_modes;
mod stress_modes;
