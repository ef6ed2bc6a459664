//! The placement check of [`System::add_joint`]: the markers of a joint must meet in the
//! directions the joint locks (all three for revolute, spherical, universal and fixed joints,
//! the two across the axis for prismatic and cylindrical ones) at the initial state.

use nalgebra::DVector;

use super::{JointEntry, MarkerRef, System};
use crate::error::RuntimeError;
use crate::interaction::ConstraintEval;

/// Largest gap \[m\] between the markers of a joint, in its locked directions, relative to
/// the size of the system (the largest coordinate scale and the distance of the two markers
/// from the global origin, at least 1 mm): `add_joint` refuses a larger one.
pub const JOINT_PLACEMENT_TOLERANCE: f64 = 1e-5;

/// Names of the translation rows of a joint (as `Constraint::row_name` gives them).
const TRANSLATION_ROWS: [&str; 3] = ["x", "y", "z"];

impl System {
    /// A readable name of marker `m`: the reference string it was found by, else its body
    /// and index (ground markers: their position).
    pub(crate) fn marker_label(&self, m: &MarkerRef) -> String {
        if let Some((r, _)) = self.marker_cache.iter().find(|(_, c)| *c == m) {
            return format!("\"{r}\"");
        }
        match m {
            MarkerRef::Ground(k) => format!(
                "ground at [{}, {}, {}] m",
                k.position.x, k.position.y, k.position.z
            ),
            MarkerRef::Body { body, marker } => {
                format!("marker {marker} of body '{}'", self.bodies[*body].name())
            }
        }
    }

    /// `Ok` if the markers of `joint` meet in its locked directions at the initial state
    /// (docs/runtime.md, "Embedding as a Rust library").
    pub(super) fn check_joint_placement(&self, joint: &JointEntry) -> Result<(), RuntimeError> {
        let c = &joint.constraint;
        let rows: Vec<usize> = (0..c.rows())
            .filter(|&r| TRANSLATION_ROWS.contains(&c.row_name(r).as_str()))
            .collect();
        if rows.is_empty() {
            return Ok(());
        }
        let (q, v) = self.initial_state();
        let k0 = self.marker_kinematics(&joint.markers[0], q.as_slice(), v.as_slice());
        let k1 = self.marker_kinematics(&joint.markers[1], q.as_slice(), v.as_slice());
        let mut eval = ConstraintEval::zeros(c.rows());
        c.evaluate_position(0.0, [&k0, &k1], &mut eval);
        let gap = DVector::from_iterator(rows.len(), rows.iter().map(|&r| eval.residual[r])).norm();
        let size = self
            .coordinate_scales()
            .iter()
            .cloned()
            .fold(1e-3, f64::max)
            .max(k0.position.norm())
            .max(k1.position.norm());
        let tolerance = JOINT_PLACEMENT_TOLERANCE * size;
        // a NaN gap is refused too
        if gap.is_nan() || gap > tolerance {
            let locked: Vec<String> = rows.iter().map(|&r| c.row_name(r)).collect();
            return Err(RuntimeError::JointPlacement {
                joint: joint.name.clone(),
                marker0: self.marker_label(&joint.markers[0]),
                marker1: self.marker_label(&joint.markers[1]),
                distance: gap,
                tolerance,
                locked: locked.join(", "),
            });
        }
        Ok(())
    }
}
