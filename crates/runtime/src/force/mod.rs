//! Loads: point forces and torques ([`PointLoad`], constant or from a [`TimeTable`], global or
//! following the marker), the linear [`SpringDamper`] between two marker positions and the
//! [`RotationalSpringDamper`] between two marker frames.

pub mod error;
pub mod log_map;
pub mod point;
pub mod rotational_spring;
pub mod spring;
pub mod time_table;

pub use error::LoadError;
pub use log_map::{inverse_left_tangent, log_rotation};
pub use point::{LoadFrame, LoadValue, PointLoad};
pub use rotational_spring::RotationalSpringDamper;
pub use spring::{SpringDamper, MIN_SPRING_LENGTH};
pub use time_table::TimeTable;
