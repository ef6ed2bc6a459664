//! File formats of flexbody. This crate knows nothing of numerics: it reads and writes
//! Gmsh meshes ([`msh`]), Abaqus input files ([`inp_mesh`]) and Nastran bulk data ([`bdf`]) as
//! meshes, the body HDF5 schema ([`body`]), scene and result files.
//!
//! Conventions (asserted at the boundaries): SI units, 0-based node indices that are rows of
//! the node table, interleaved DOF order `x₀ y₀ z₀ x₁ …`, element node order as in Gmsh.

pub mod abaqus;
pub mod bdf;
pub mod body;
pub mod fe_input;
pub mod formulation;
pub mod h5file;
pub mod inp_mesh;
pub mod matrix_market;
pub mod mesh;
pub mod msh;
pub mod nodes_csv;
pub mod results;
pub mod scene;
pub mod spelling;
pub mod study_jobs;
pub mod topology;
pub mod vtu;

pub use mesh::{ElementBlock, ElementKind, Mesh};
