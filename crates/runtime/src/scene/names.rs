//! The names of a scene kept on the built [`System`] so that an embedding program finds
//! markers by the scene's reference strings ([`System::find_marker`]): the `[[ground]]`
//! frames and the bodies' named markers (the builder also keeps every reference it resolved).

use flexbody_io::scene::Scene;
use nalgebra::Vector3;

use super::{at, rotation_of};
use crate::error::RuntimeError;
use crate::system::System;

/// Registers the ground frames and the named marker points of `scene` on `system` (its bodies
/// already added).
pub(super) fn register(scene: &Scene, system: &mut System) -> Result<(), RuntimeError> {
    for g in &scene.grounds {
        system
            .add_ground_frame(
                &g.name.value,
                Vector3::from(g.position),
                rotation_of(&g.orientation),
            )
            .map_err(|e| at(scene, &g.name.span, e))?;
    }
    for body in &scene.bodies {
        let Some(b) = system.body_index(&body.name.value) else {
            continue;
        };
        for m in &body.markers {
            system
                .name_marker_point(b, &m.name, Vector3::from(m.point.value))
                .map_err(|e| at(scene, &m.point.span, e))?;
        }
    }
    Ok(())
}
