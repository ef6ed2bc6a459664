//! The integration tests of `flexbody-runtime`, one test binary with a module per file of
//! this folder (one link instead of one per file). All of them, or one file's:
//!
//! ```text
//! cargo test --release -p flexbody-runtime --test integration
//! cargo test --release -p flexbody-runtime --test integration conformance::
//! ```
//!
//! `Cargo.toml` sets `autotests = false`: a new file `tests/<name>.rs` is compiled once its line
//! `mod <name>;` is added below (the workspace's tests/test_layout.rs fails on a file without
//! one). A helper shared by several files is a module here as well, used with
//! `use crate::<helper>;` (README.md, "Tests").

// helpers shared by several test files
mod fd_harness;
#[path = "../../reduce/tests/invariants_support.rs"]
mod invariants_support;
mod support;

// the test files, one module each
mod animation;
mod animation_full;
mod bushing_mass;
mod cli_bad_input;
mod cli_output_folders;
mod cli_partial;
mod conformance;
mod conventions;
mod drive_inputs;
mod embedding;
mod energy_balance;
mod fmu_export;
mod force_element_tangent;
mod free_basis_stiffening;
mod free_flight;
mod full_same_model;
mod gcms_rho_one;
mod geometric_stiffness_full;
mod geometric_stiffness_tangent;
mod guards;
mod load_profile;
mod outputs;
mod reduced_inertia_brute_force;
mod redundant_joints;
mod rigid_pendulum;
mod simulation;
mod singular_positions;
mod sparse_path;
mod stress_hot_spots;
mod stress_threads;
mod study;
mod study_beam;
mod study_closed_loop;
mod study_first_hour;
mod study_jobs;
mod study_stress_only;
mod system_tangent;
mod warnings;
