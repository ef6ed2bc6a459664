//! The rows of the per-state marker outputs (position, velocity, displacement, angular
//! velocity, body-axes displacement) written straight into a recorder's row: each asks its
//! body for the one quantity it records ([`crate::formulation::BodyMarkers::marker_position`],
//! [`crate::formulation::BodyMarkers::marker_angular_velocity`], …), with no temporary row.
//! The numbers are those of the full marker kinematics (docs/theory.md §16.19).

use crate::integrator::State;
use crate::scene::OutputSource;
use crate::system::{MarkerRef, System};
use flexbody_io::scene::Quantity;
use nalgebra::Vector3;

/// Writes the row of `src` at state `s` into `row` (3 values) when it is a marker output of
/// one state's translation or angular velocity, and returns true; returns false (and writes
/// nothing) for any other output.
pub(crate) fn write_marker_row(
    system: &System,
    src: &OutputSource,
    s: &State,
    row: &mut [f64],
) -> bool {
    let OutputSource::Marker {
        marker,
        quantity,
        initial,
    } = src
    else {
        return false;
    };
    let (q, v) = (s.q.as_slice(), s.v.as_slice());
    let value = match quantity {
        Quantity::Position => position(system, marker, q, v),
        Quantity::Displacement => position(system, marker, q, v) - initial,
        Quantity::Velocity => system.marker_translation(marker, q, v).velocity,
        Quantity::AngularVelocity => angular_velocity(system, marker, q, v),
        Quantity::DisplacementLocal => match marker {
            MarkerRef::Body { body, marker } => {
                let r = system.range(*body);
                system.bodies()[*body].marker_local_displacement(*marker, &q[r])
            }
            MarkerRef::Ground(_) => Vector3::zeros(),
        },
        _ => return false,
    };
    row.copy_from_slice(value.as_slice());
    true
}

/// Global position of `m` at (q, q̇) \[m\].
fn position(system: &System, m: &MarkerRef, q: &[f64], v: &[f64]) -> Vector3<f64> {
    match m {
        MarkerRef::Ground(k) => k.position,
        MarkerRef::Body { body, marker } => {
            let r = system.range(*body);
            system.bodies()[*body].marker_position(*marker, &q[r.clone()], &v[r])
        }
    }
}

/// Angular velocity of `m` at (q, q̇) \[rad/s\].
fn angular_velocity(system: &System, m: &MarkerRef, q: &[f64], v: &[f64]) -> Vector3<f64> {
    match m {
        MarkerRef::Ground(k) => k.angular_velocity,
        MarkerRef::Body { body, marker } => {
            let r = system.range(*body);
            system.bodies()[*body].marker_angular_velocity(*marker, &q[r.clone()], &v[r])
        }
    }
}
