//! The initial state every formulation's constructor takes: the pose and velocity of the body
//! in the scene (global, SI) and, for a modal body, its initial modal coordinates.

use nalgebra::{Matrix3, Vector3};

/// Initial pose and velocity of a body (global), the input of every constructor
/// ([`super::registry::BodyInput::initial`]). The scene build fills every field from the
/// `[[body]]` entry (`position`, `orientation`, `velocity`, `angular_velocity`,
/// `initial_modal_coordinates`); [`super::registry::build`] refuses a body whose initial state
/// does not carry the given modal coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Position of the frame origin \[m\].
    pub position: Vector3<f64>,
    /// Orientation (body axes → global), orthonormal.
    pub rotation: Matrix3<f64>,
    /// Velocity of the frame origin \[m/s\].
    pub velocity: Vector3<f64>,
    /// Angular velocity \[rad/s\], global.
    pub angular_velocity: Vector3<f64>,
    /// Initial modal coordinates (empty = zero): the scene's `initial_modal_coordinates`, in the
    /// units of the body's modal coordinates (√kg·m for mass-normalised modes; the nodal
    /// deformation \[m\] of an `ffrf-full` body built in code).
    pub modal: Vec<f64>,
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState {
            position: Vector3::zeros(),
            rotation: Matrix3::identity(),
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            modal: Vec::new(),
        }
    }
}
