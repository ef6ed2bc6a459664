//! Offline stage of flexbody: element library, assembly of M̄ and K̄, eigenmodes.

pub mod assembly;
pub mod eigen;
pub mod element;
pub mod material;
pub mod cli;
pub mod pipeline;
pub mod reduced;
