//! Runtime of flexbody: formulations of the unified equations of motion (rigid, reduced FFRF),
//! markers, joints, forces, the system assembler and the time integrators.

pub mod error;
pub mod force;
pub mod formulation;
pub mod interaction;
pub mod joint;
pub mod marker;
pub mod rotation;

pub use error::RuntimeError;
pub mod integrator;
pub mod load;
pub mod run;
pub mod scene;
pub mod system;
