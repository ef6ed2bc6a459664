//! Point loads an embedding program sets between steps: a [`PointLoadHandle`] returned when
//! the load is added or found by the load's name (docs/runtime.md, "Embedding as a Rust
//! library").

use nalgebra::Vector3;
use thiserror::Error;

use super::{LoadEntry, MarkerRef, System};
use crate::error::RuntimeError;
use crate::force::{LoadError, PointLoad};

/// A point load of a [`System`], to set its force and torque between steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PointLoadHandle {
    index: usize,
}

impl PointLoadHandle {
    /// Index of the load in [`System::loads`].
    pub fn index(&self) -> usize {
        self.index
    }
}

/// A point load that cannot be found or set.
#[derive(Debug, Error)]
pub enum LoadSetError {
    /// No load of that name.
    #[error("unknown load {name:?}{hint}; loads: {loads}")]
    UnknownLoad {
        /// The name given.
        name: String,
        /// The closest valid spellings, ` (did you mean "…"?)`, or empty.
        hint: String,
        /// The system's loads.
        loads: String,
    },
    /// The load is not a point force or torque (a spring-damper, a bushing, …).
    #[error("load {name:?} is not a point force or torque, so it has no value to set")]
    NotPointLoad {
        /// Load name.
        name: String,
    },
    /// The value is refused (NaN or ∞, or a load with a potential).
    #[error("load {name:?}: {source}")]
    Value {
        /// Load name.
        name: String,
        /// Why.
        source: LoadError,
    },
}

impl System {
    /// Adds the point load `load` named `name` at `marker` and returns the handle to set its
    /// value between steps ([`System::set_point_load`]).
    pub fn add_point_load(
        &mut self,
        name: &str,
        load: PointLoad,
        marker: MarkerRef,
    ) -> Result<PointLoadHandle, RuntimeError> {
        let index = self.add_load(LoadEntry {
            name: name.to_string(),
            load: Box::new(load),
            markers: vec![marker],
        })?;
        Ok(PointLoadHandle { index })
    }

    /// The handle of the point force or torque named `name` (e.g. a scene's `[[force]]` of
    /// kind `point` or `torque`).
    pub fn point_load_handle(&mut self, name: &str) -> Result<PointLoadHandle, LoadSetError> {
        let Some(index) = self.loads.iter().position(|l| l.name == name) else {
            let v: Vec<String> = self.loads.iter().map(|l| format!("{:?}", l.name)).collect();
            return Err(LoadSetError::UnknownLoad {
                name: name.to_string(),
                hint: flexbody_io::spelling::did_you_mean(
                    name,
                    self.loads.iter().map(|l| l.name.as_str()),
                ),
                loads: if v.is_empty() {
                    "none".to_string()
                } else {
                    v.join(", ")
                },
            });
        };
        if self.loads[index].load.point_load_mut().is_none() {
            return Err(LoadSetError::NotPointLoad {
                name: name.to_string(),
            });
        }
        Ok(PointLoadHandle { index })
    }

    /// The point load `handle` (its present force and torque values and frame); `&mut` because
    /// loads give access to their point load mutably only.
    pub fn point_load(&mut self, handle: PointLoadHandle) -> Option<&PointLoad> {
        self.loads
            .get_mut(handle.index)
            .and_then(|l| l.load.point_load_mut())
            .map(|l| &*l)
    }

    /// Replaces the point load `handle` by `load` as it is (e.g. a value saved before); false
    /// if `handle` is not a point load.
    pub(crate) fn replace_point_load(&mut self, handle: PointLoadHandle, load: PointLoad) -> bool {
        match self
            .loads
            .get_mut(handle.index)
            .and_then(|l| l.load.point_load_mut())
        {
            Some(l) => {
                *l = load;
                true
            }
            None => false,
        }
    }

    /// Sets the force \[N\] and the torque \[N·m\] of the point load `handle` (components in
    /// the load's frame, global or marker) from now on: every later evaluation, i.e. the next
    /// step, uses them; they are held over the step (not interpolated). NaN or ∞ components
    /// are refused, as is a load with a potential (see [`PointLoad::set_force`]); on an error
    /// the load keeps its value.
    pub fn set_point_load(
        &mut self,
        handle: PointLoadHandle,
        force: Vector3<f64>,
        torque: Vector3<f64>,
    ) -> Result<(), LoadSetError> {
        let entry = &mut self.loads[handle.index];
        let name = entry.name.clone();
        let load = entry
            .load
            .point_load_mut()
            .ok_or_else(|| LoadSetError::NotPointLoad { name: name.clone() })?;
        let mut changed = load.clone();
        changed
            .set_force(force)
            .and_then(|()| changed.set_torque(torque))
            .map_err(|source| LoadSetError::Value { name, source })?;
        *load = changed;
        Ok(())
    }
}
