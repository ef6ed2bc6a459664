//! The settable inputs of a simulation: the components of its settable point loads (a point
//! force or torque with a `table` or a `profile`, or one with `LoadValue::External`; not a constant global
//! force, which has a potential), named `<load>.fx` … `<load>.tz` like the columns of a
//! `force` output, and the set-point of each driven joint, `<joint>.position`,
//! `<joint>.velocity` or `<joint>.acceleration` after the drive's level (docs/theory.md §14.9).

use flexbody_io::spelling::did_you_mean;

use super::SimulationError;
use crate::force::PointLoad;
use crate::joint::{DriveLevel, DrivenJoint, JointAxis, SetPoint};
use crate::system::{LoadSetError, PointLoadHandle, System};

/// The component names of a point load's inputs, in order: force x, y, z \[N\], torque x, y,
/// z \[N·m\].
pub const LOAD_COMPONENTS: [&str; 6] = ["fx", "fy", "fz", "tx", "ty", "tz"];

/// One scalar input of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct InputInfo {
    /// Name, `<load>.<component>` (e.g. `push.fy`) or `<joint>.<level>` (e.g. `crank.velocity`).
    pub name: String,
    /// Unit of the value: `N` or `N*m` for a load; `rad`, `rad/s`, `rad/s^2` (an angle drive)
    /// or `m`, `m/s`, `m/s^2` (a travel drive).
    pub unit: &'static str,
    /// What the input sets.
    pub source: InputSource,
}

/// What an input sets.
#[derive(Debug, Clone, PartialEq)]
pub enum InputSource {
    /// One component of a point load.
    Load {
        /// The load's name.
        load: String,
        /// Component index into [`LOAD_COMPONENTS`].
        component: usize,
        /// Whether the components are in the load's marker axes (else global).
        marker_axes: bool,
    },
    /// The set-point of a driven joint, at the drive's level (docs/theory.md §14.9).
    Drive {
        /// The joint's name.
        joint: String,
        /// The level the value is given at: `position`, `velocity` or `acceleration`.
        level: &'static str,
    },
}

/// Where an input's value goes: (load slot, component) or a drive slot.
#[derive(Debug, Clone, Copy)]
enum Slot {
    Load(usize, usize),
    Drive(usize),
}

/// The settable loads and drives of a system and the values held on them.
#[derive(Debug, Clone)]
pub(crate) struct Inputs {
    pub(crate) list: Vec<InputInfo>,
    slots: Vec<Slot>,
    /// Per settable load: its handle, the load as built (its own values, e.g. its table) and
    /// the components set so far (None: that component still follows the load's own value).
    pub(crate) loads: Vec<(PointLoadHandle, PointLoad, [Option<f64>; 6])>,
    /// Per driven joint: its index in the system's joints.
    drives: Vec<usize>,
}

/// What [`Inputs::save`] keeps: the loads and the drives' set-points.
#[derive(Clone)]
pub(crate) struct SavedInputs {
    loads: Vec<PointLoad>,
    held: Vec<[Option<f64>; 6]>,
    set_points: Vec<Option<SetPoint>>,
}

/// The unit of a drive input of `level` on coordinate `axis`.
fn drive_unit(axis: JointAxis, level: DriveLevel) -> &'static str {
    let angle = matches!(axis, JointAxis::Rotation(_));
    match (level, angle) {
        (DriveLevel::Position, true) => "rad",
        (DriveLevel::Velocity, true) => "rad/s",
        (DriveLevel::Acceleration { .. }, true) => "rad/s^2",
        (DriveLevel::Position, false) => "m",
        (DriveLevel::Velocity, false) => "m/s",
        (DriveLevel::Acceleration { .. }, false) => "m/s^2",
    }
}

impl Inputs {
    /// The settable point loads of `system`, in load order, then its driven joints in joint
    /// order.
    pub(crate) fn of(system: &mut System) -> Inputs {
        let names: Vec<String> = system.loads().iter().map(|l| l.name.clone()).collect();
        let (mut list, mut loads, mut slots) = (Vec::new(), Vec::new(), Vec::new());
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
                    source: InputSource::Load {
                        load: name.clone(),
                        component,
                        marker_axes,
                    },
                });
                slots.push(Slot::Load(loads.len(), component));
            }
            loads.push((handle, load.clone(), [None; 6]));
        }
        let mut drives = Vec::new();
        for (j, joint) in system.joints().iter().enumerate() {
            let Some(d) = joint.constraint.drive() else {
                continue;
            };
            let level = d.motion().level();
            list.push(InputInfo {
                name: format!("{}.{}", joint.name, level.name()),
                unit: drive_unit(d.axis(), level),
                source: InputSource::Drive {
                    joint: joint.name.clone(),
                    level: level.name(),
                },
            });
            slots.push(Slot::Drive(drives.len()));
            drives.push(j);
        }
        Inputs {
            list,
            slots,
            loads,
            drives,
        }
    }

    /// The drive of drive slot `slot`.
    fn drive<'a>(&self, system: &'a System, slot: usize) -> &'a DrivenJoint {
        system.joints()[self.drives[slot]]
            .constraint
            .drive()
            .expect("a driven joint")
    }

    /// The present value of input `index` at time `t`: a load component (held, or the load's
    /// own value), or a drive's prescribed coordinate, rate or acceleration (its level's).
    pub(crate) fn value(&self, system: &mut System, index: usize, t: f64) -> f64 {
        match self.slots[index] {
            Slot::Load(slot, component) => self.components(system, slot, t)[component],
            Slot::Drive(slot) => {
                let d = self.drive(system, slot);
                let (s, s_dot, s_ddot) = d.prescribed(t);
                match d.motion().level() {
                    DriveLevel::Position => s,
                    DriveLevel::Velocity => s_dot,
                    DriveLevel::Acceleration { .. } => s_ddot,
                }
            }
        }
    }

    /// Index of input `name` in the list.
    pub(crate) fn find(&self, name: &str) -> Result<usize, SimulationError> {
        self.list
            .iter()
            .position(|i| i.name == name)
            .ok_or_else(|| SimulationError::UnknownInput {
                name: name.to_string(),
                hint: did_you_mean(name, self.list.iter().map(|i| i.name.as_str())),
                inputs: if self.list.is_empty() {
                    "none (a scene's point force or torque with a `table` is settable, and \
                     the drive of a driven joint; a constant `value` in global axes has a \
                     potential and is not)"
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

    /// The six components of load slot `slot` at time `t`: the set ones, the others the
    /// load's own value (its table) at `t`.
    pub(crate) fn components(&self, system: &mut System, slot: usize, t: f64) -> [f64; 6] {
        let load = system.point_load(self.loads[slot].0).expect("a point load");
        own_value(load, t)
    }

    /// Sets input `index` to `value` (finite) from the next step on (a drive's set-point from
    /// time `t` on, docs/theory.md §14.9).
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
        let (slot, component) = match self.slots[index] {
            Slot::Load(slot, component) => (slot, component),
            Slot::Drive(slot) => {
                self.drive(system, slot).set_point(t, value);
                return Ok(());
            }
        };
        let (handle, own, set) = &self.loads[slot];
        let mut held = *set;
        held[component] = Some(value);
        let load = PointLoad::with_held(own, held).map_err(|source| {
            SimulationError::from(LoadSetError::Value {
                name: self.list[index]
                    .name
                    .rsplit_once('.')
                    .map_or("", |(load, _)| load)
                    .to_string(),
                source,
            })
        })?;
        system.replace_point_load(*handle, load);
        self.loads[slot].2 = held;
        Ok(())
    }

    /// The loads' present values and held components and the drives' set-points, to be put
    /// back by [`Inputs::put_back`].
    pub(crate) fn save(&self, system: &mut System) -> SavedInputs {
        let loads = self
            .loads
            .iter()
            .map(|(h, _, _)| system.point_load(*h).expect("a point load").clone())
            .collect();
        SavedInputs {
            loads,
            held: self.loads.iter().map(|(_, _, h)| *h).collect(),
            set_points: (0..self.drives.len())
                .map(|k| self.drive(system, k).current_set_point())
                .collect(),
        }
    }

    /// Puts back what [`Inputs::save`] kept.
    pub(crate) fn put_back(&mut self, system: &mut System, saved: &SavedInputs) {
        for (((h, _, now), load), was) in self.loads.iter_mut().zip(&saved.loads).zip(&saved.held) {
            system.replace_point_load(*h, load.clone());
            *now = *was;
        }
        for (k, p) in saved.set_points.iter().enumerate() {
            self.drive(system, k).restore_set_point(*p);
        }
    }
}

/// Force and torque of `load` at time `t` (its table, with the set components held).
fn own_value(load: &PointLoad, t: f64) -> [f64; 6] {
    let (f, m) = (load.force_value().at(t), load.torque_value().at(t));
    [f.x, f.y, f.z, m.x, m.y, m.z]
}
