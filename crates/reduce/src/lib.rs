//! Offline stage of flexbody: element library, assembly of M̄ and K̄, eigenmodes, mode bases,
//! invariants, and the `reduce` pipeline and command line.

pub mod assembly;
pub mod cli;
pub mod eigen;
pub mod element;
pub mod external;
pub mod geometric;
pub mod interface;
pub mod invariants;
pub mod lumping;
pub mod material;
pub mod modes;
pub mod nonlinear;
pub mod pipeline;
pub mod reduced;
