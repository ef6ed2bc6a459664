//! The settable inputs of a simulation: the components of its settable point loads (a point
//! force or torque with a `table`, or one with `LoadValue::External`; not a constant global
//! force, which has a potential), named `<load>.fx` … `<load>.tz` like the columns of a
//! `force` output.

use nalgebra::Vector3;

use super::SimulationError;
use crate::force::PointLoad;
use crate::system::{PointLoadHandle, System};

/// The component names of a point load's inputs, in order: force x, y, z \[N\], torque x, y,
/// z \[N·m\].
pub const LOAD_COMPONENTS: [&str; 6] = ["fx", "fy", "fz", "tx", "ty", "tz"];

/// One scalar input of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct InputInfo {
    /// Name, `<load>.<component>` (e.g. `push.fy`).
    pub name: String,
    /// Unit of the value: `N` or `N*m`.
    pub unit: &'static str,
    /// The load's name.
    pub load: String,
    /// Component index into [`LOAD_COMPONENTS`].
    pub component: usize,
    /// Whether the components are in the load's marker axes (else global).
    pub marker_axes: bool,
}

/// The settable loads of a system and the values held on them.
#[derive(Debug, Clone)]
pub(crate) struct Inputs {
    pub(crate) list: Vec<InputInfo>,
    /// Per settable load: its handle and the six components held since the first set (None:
    /// the load still follows its own value, e.g. its table).
    pub(crate) loads: Vec<(PointLoadHandle, Option<[f64; 6]>)>,
}

impl Inputs {
    /// The settable point loads of `system`, in load order.
    pub(crate) fn of(system: &mut System) -> Inputs {
        let names: Vec<String> = system.loads().iter().map(|l| l.name.clone()).collect();
        let (mut list, mut loads) = (Vec::new(), Vec::new());
        for name in names {
            let Ok(handle) = system.point_load_handle(&name) else {
                continue;
            };
            let Some(load) = system.point_load(handle) else {
                continue;
            };
            if load.is_conservative() {
                continue;
            }
            let marker_axes = load.frame() == crate::force::LoadFrame::Marker;
            for (component, c) in LOAD_COMPONENTS.iter().enumerate() {
                list.push(InputInfo {
                    name: format!("{name}.{c}"),
                    unit: if component < 3 { "N" } else { "N*m" },
                    load: name.clone(),
                    component,
                    marker_axes,
                });
            }
            loads.push((handle, None));
        }
        Inputs { list, loads }
    }

    /// Index of input `name` in the list.
    pub(crate) fn find(&self, name: &str) -> Result<usize, SimulationError> {
        self.list
            .iter()
            .position(|i| i.name == name)
            .ok_or_else(|| SimulationError::UnknownInput {
                name: name.to_string(),
                inputs: if self.list.is_empty() {
                    "none (a scene's point force or torque with a `table` is settable; a \
                     constant `value` in global axes has a potential and is not)"
                        .to_string()
                } else {
                    self.list
                        .iter()
                        .map(|i| i.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            })
    }

    /// The six components of load slot `slot` now: the held ones, or the load's own value at
    /// time `t`.
    pub(crate) fn components(&self, system: &mut System, slot: usize, t: f64) -> [f64; 6] {
        let (handle, held) = self.loads[slot];
        if let Some(v) = held {
            return v;
        }
        let load = system.point_load(handle).expect("a point load");
        own_value(load, t)
    }

    /// Sets input `index` to `value` (finite) from the next step on.
    pub(crate) fn set(
        &mut self,
        system: &mut System,
        index: usize,
        value: f64,
        t: f64,
    ) -> Result<(), SimulationError> {
        let info = &self.list[index];
        if !value.is_finite() {
            return Err(SimulationError::BadValue {
                what: format!(
                    "input {:?}: the value {value} is not finite; give a finite value in {}",
                    info.name, info.unit
                ),
            });
        }
        let slot = index / LOAD_COMPONENTS.len();
        let mut v = self.components(system, slot, t);
        v[info.component] = value;
        let handle = self.loads[slot].0;
        system.set_point_load(
            handle,
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )?;
        self.loads[slot].1 = Some(v);
        Ok(())
    }

    /// The loads' present values, to be put back by [`Inputs::put_back`].
    pub(crate) fn save(&self, system: &mut System) -> Vec<PointLoad> {
        self.loads
            .iter()
            .map(|(h, _)| system.point_load(*h).expect("a point load").clone())
            .collect()
    }

    /// Puts back the loads saved by [`Inputs::save`] and the held values `held`.
    pub(crate) fn put_back(
        &mut self,
        system: &mut System,
        saved: &[PointLoad],
        held: &[Option<[f64; 6]>],
    ) {
        for (((h, now), load), was) in self.loads.iter_mut().zip(saved).zip(held) {
            system.replace_point_load(*h, load.clone());
            *now = *was;
        }
    }
}

/// Force and torque of `load` at time `t` (its table or held value).
fn own_value(load: &PointLoad, t: f64) -> [f64; 6] {
    let (f, m) = (load.force_value().at(t), load.torque_value().at(t));
    [f.x, f.y, f.z, m.x, m.y, m.z]
}
