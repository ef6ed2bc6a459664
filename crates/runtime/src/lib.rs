//! Runtime of flexbody: formulations of the unified equations of motion (rigid, reduced FFRF),
//! markers, joints, forces, the system assembler and the time integrators.
//!
//! Use it through a scene file (`simulate system.toml`, [`scene::build`] + [`run::run`]) or build
//! a system in code and step it yourself. A rigid pendulum on a revolute joint, stepped for
//! 0.1 s with generalized-α:
//!
//! ```
//! use flexbody_runtime::formulation::{rigid_body, InitialState};
//! use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, Settings};
//! use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
//! use flexbody_runtime::marker::MarkerSpec;
//! use flexbody_runtime::system::{JointEntry, MarkerRef, System};
//! use nalgebra::{Matrix3, Vector3};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut system = System::new();
//! system.set_gravity(Vector3::new(0.0, -9.81, 0.0));
//! // 2 kg, centre of mass 0.5 m along the body x axis, inertia about the centre of mass
//! let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.1, 0.11));
//! let bob = rigid_body("bob", 2.0, Vector3::new(0.5, 0.0, 0.0), inertia, &InitialState::default())?;
//! let b = system.add_body(Box::new(bob))?;
//! let pin = system.add_marker(b, &MarkerSpec::Frame { point: Vector3::zeros(), orientation: Matrix3::identity() })?;
//! let (f0, f1) = joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &Matrix3::identity())?;
//! system.add_joint(JointEntry {
//!     name: "hinge".into(),
//!     constraint: Box::new(GenericJoint::revolute(f0, f1, 0.5)?),
//!     markers: [MarkerRef::ground(Vector3::zeros(), Matrix3::identity()), pin.clone()],
//! })?;
//! let settings = Settings { step: 1e-3, end_time: 0.1, ..Settings::default() };
//! let (q, v) = system.initial_state();
//! let mut state = initial_accelerations(&system, 0.0, q, v)?;
//! let mut integrator = GeneralizedAlpha::new(settings, &system, &state);
//! for _ in 0..100 {
//!     integrator.step(&system, &mut state)?;
//! }
//! // the centre of mass has swung down and the pin stayed on the axis
//! let tip = system.marker_kinematics(&pin, state.q.as_slice(), state.v.as_slice());
//! assert!(tip.position.norm() < 1e-9);
//! assert!(state.q.iter().all(|x| x.is_finite()));
//! println!("t = {} s, {} Newton iterations", state.time, integrator.stats().newton_iterations);
//! # Ok(())
//! # }
//! ```

pub mod animation;
pub mod balance;
pub mod error;
#[cfg(feature = "cli")]
pub mod fmu_export;
pub mod force;
pub mod formulation;
pub mod framework;
pub mod interaction;
pub mod joint;
pub mod linearity;
pub mod marker;
pub mod orientation;
pub mod rotation;

pub use error::RuntimeError;
/// The linear-algebra crate of the public API (vectors, matrices, states), re-exported so an
/// embedding program uses the same version.
pub use nalgebra;
pub use simulation::{Simulation, SimulationError, Snapshot};

pub mod integrator;
mod kernels;
pub mod load;
pub mod load_ffrf_full;
pub mod load_fncf;
pub mod load_full;
mod marker_rows;
#[cfg(feature = "plots")]
pub mod plot;
pub mod run;
pub mod scene;
pub mod simulation;
pub mod stress;
pub mod study;
pub mod system;

/// The examples of docs/runtime.md, run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../docs/runtime.md")]
struct RuntimeDocExamples;
