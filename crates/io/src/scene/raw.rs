//! The scene file as serde reads it: every table denies unknown keys, values keep their spans,
//! and nothing is checked beyond TOML types. [`super::validate`] turns this into the typed
//! [`super::Scene`].

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

use super::schema::{ForceFrame, Integrator, JacobianKind, LinearSolverKind};

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub simulation: Spanned<RawSimulation>,
    #[serde(default)]
    pub body: Vec<Spanned<RawBody>>,
    #[serde(default)]
    pub joint: Vec<Spanned<RawJoint>>,
    #[serde(default)]
    pub force: Vec<Spanned<RawForce>>,
    #[serde(default)]
    pub output: Vec<Spanned<RawOutput>>,
    pub study: Option<Spanned<RawStudy>>,
    #[serde(default)]
    pub ground: Vec<Spanned<RawGround>>,
}

/// One `[[ground]]`: a named frame fixed in the ground.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGround {
    pub name: Spanned<String>,
    pub position: Option<Spanned<[f64; 3]>>,
    pub orientation: Option<Spanned<RawOrientation>>,
}

/// `[simulation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    pub end_time: Spanned<f64>,
    pub step: Spanned<f64>,
    pub integrator: Spanned<Integrator>,
    pub rho_inf: Option<Spanned<f64>>,
    pub gravity: Option<Spanned<[f64; 3]>>,
    pub newton: Option<Spanned<RawNewton>>,
    pub max_step_halvings: Option<Spanned<u32>>,
    pub output_every: Option<Spanned<usize>>,
}

/// `[simulation.newton]` / `newton = { ... }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawNewton {
    pub tolerance: Option<Spanned<f64>>,
    pub max_iterations: Option<Spanned<usize>>,
    pub jacobian: Option<JacobianKind>,
    pub modified: Option<bool>,
    pub linear_solver: Option<LinearSolverKind>,
    pub linear_tolerance: Option<Spanned<f64>>,
    pub broyden_updates: Option<Spanned<usize>>,
}

/// One `[[body]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub name: Spanned<String>,
    pub formulation: Spanned<String>,
    pub file: Option<Spanned<String>>,
    pub modes: Option<Spanned<usize>>,
    pub position: Option<Spanned<[f64; 3]>>,
    pub orientation: Option<Spanned<RawOrientation>>,
    pub velocity: Option<Spanned<[f64; 3]>>,
    pub angular_velocity: Option<Spanned<[f64; 3]>>,
    pub initial_modal_coordinates: Option<Spanned<Vec<f64>>>,
    pub initial_modal_velocities: Option<Spanned<Vec<f64>>>,
    pub damping: Option<Spanned<RawDamping>>,
    pub geometric_stiffness: Option<Spanned<FlagOrName>>,
    pub frame: Option<Spanned<String>>,
    pub rbe2: Option<Spanned<String>>,
    pub mass: Option<Spanned<f64>>,
    pub com: Option<Spanned<[f64; 3]>>,
    pub inertia: Option<Spanned<[[f64; 3]; 3]>>,
    pub markers: Option<BTreeMap<String, Spanned<[f64; 3]>>>,
}

/// `orientation = { ... }`: exactly one of the three forms is checked later.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOrientation {
    pub axis: Option<Spanned<[f64; 3]>>,
    pub angle_deg: Option<Spanned<f64>>,
    pub euler_parameters: Option<Spanned<[f64; 4]>>,
    pub matrix: Option<Spanned<[[f64; 3]; 3]>>,
}

/// `damping = { ... }`: exactly one of the two forms is checked later.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDamping {
    pub rayleigh: Option<Spanned<[f64; 2]>>,
    pub modal: Option<Spanned<NumberOrList>>,
}

/// The joint kinds as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawJointKind {
    Spherical,
    Revolute,
    Prismatic,
    Cylindrical,
    Fixed,
    Generic,
}

/// One `[[joint]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    pub name: Option<Spanned<String>>,
    pub kind: Spanned<RawJointKind>,
    pub between: Spanned<Vec<Spanned<String>>>,
    pub axis: Option<Spanned<[f64; 3]>>,
    pub lock: Option<Spanned<[bool; 6]>>,
    pub position: Option<Spanned<[f64; 3]>>,
    pub drive: Option<Spanned<RawDrive>>,
}

/// `drive = { ... }` of a joint: which coordinate, and one of the three levels.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDrive {
    pub coordinate: Option<Spanned<String>>,
    pub position: Option<Spanned<RawProfile>>,
    pub velocity: Option<Spanned<RawProfile>>,
    pub acceleration: Option<Spanned<RawProfile>>,
    pub initial_velocity: Option<Spanned<f64>>,
}

/// A drive profile: a number (constant) or a table naming a profile or giving rows.
#[derive(Debug)]
pub enum RawProfile {
    Constant(f64),
    Table(Box<RawProfileTable>),
}

/// `{ profile = "...", ... }` or `{ table = [[t, value], ...] }`; which keys apply depends on
/// the profile, checked later.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawProfileTable {
    pub profile: Option<Spanned<String>>,
    pub value: Option<Spanned<f64>>,
    pub duration: Option<Spanned<f64>>,
    pub amplitude: Option<Spanned<f64>>,
    pub frequency: Option<Spanned<f64>>,
    pub phase: Option<Spanned<f64>>,
    pub table: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
}

impl<'de> Deserialize<'de> for RawProfile {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(RawProfileVisitor)
    }
}

struct RawProfileVisitor;

impl<'de> Visitor<'de> for RawProfileVisitor {
    type Value = RawProfile;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number (constant) or a table { profile = ..., ... } / { table = [...] }")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawProfile, E> {
        Ok(RawProfile::Constant(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawProfile, E> {
        Ok(RawProfile::Constant(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawProfile, E> {
        Ok(RawProfile::Constant(v as f64))
    }

    fn visit_map<A: de::MapAccess<'de>>(self, map: A) -> Result<RawProfile, A::Error> {
        RawProfileTable::deserialize(de::value::MapAccessDeserializer::new(map))
            .map(|t| RawProfile::Table(Box::new(t)))
    }
}

/// The force kinds as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RawForceKind {
    Point,
    Torque,
    SpringDamper,
    RotationalSpringDamper,
    Bushing,
}

/// One `[[force]]`: which keys apply depends on `kind`, checked later.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawForce {
    pub name: Option<Spanned<String>>,
    pub kind: Spanned<RawForceKind>,
    pub at: Option<Spanned<String>>,
    pub value: Option<Spanned<[f64; 3]>>,
    pub table: Option<Spanned<Vec<Spanned<Vec<f64>>>>>,
    pub profile: Option<Spanned<RawProfile>>,
    pub frame: Option<Spanned<ForceFrame>>,
    pub between: Option<Spanned<Vec<Spanned<String>>>>,
    pub stiffness: Option<Spanned<NumberOrList>>,
    pub damping: Option<Spanned<NumberOrList>>,
    pub length: Option<Spanned<f64>>,
    pub preload: Option<Spanned<Vec<f64>>>,
    pub offset: Option<Spanned<Vec<f64>>>,
}

/// One `[[output]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    pub name: Spanned<String>,
    pub at: Spanned<RawAt>,
    pub quantity: Spanned<String>,
    pub frame: Option<Spanned<String>>,
    pub hot_spots: Option<Spanned<i64>>,
    pub stress_precision: Option<Spanned<String>>,
    pub stress_threads: Option<Spanned<i64>>,
}

/// `at` of an output: one reference, or a list of node references.
#[derive(Debug, Clone, PartialEq)]
pub enum RawAt {
    One(String),
    List(Vec<String>),
}

impl<'de> Deserialize<'de> for RawAt {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(RawAtVisitor)
    }
}

struct RawAtVisitor;

impl<'de> Visitor<'de> for RawAtVisitor {
    type Value = RawAt;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a reference string or a list of node references")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<RawAt, E> {
        Ok(RawAt::One(v.to_string()))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawAt, A::Error> {
        let mut values = Vec::new();
        while let Some(v) = seq.next_element::<String>()? {
            values.push(v);
        }
        Ok(RawAt::List(values))
    }
}

/// A value written either as one number or as a list of numbers.
#[derive(Debug, Clone, PartialEq)]
pub enum NumberOrList {
    Number(f64),
    List(Vec<f64>),
}

impl<'de> Deserialize<'de> for NumberOrList {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(NumberOrListVisitor)
    }
}

struct NumberOrListVisitor;

impl<'de> Visitor<'de> for NumberOrListVisitor {
    type Value = NumberOrList;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a number or a list of numbers")
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<NumberOrList, E> {
        Ok(NumberOrList::Number(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<NumberOrList, E> {
        Ok(NumberOrList::Number(v as f64))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<NumberOrList, E> {
        Ok(NumberOrList::Number(v as f64))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<NumberOrList, A::Error> {
        let mut values = Vec::new();
        while let Some(v) = seq.next_element::<f64>()? {
            values.push(v);
        }
        Ok(NumberOrList::List(values))
    }
}

/// `[study]`: the reference run and the variants, as written (lists not yet expanded).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStudy {
    pub reference: Option<Spanned<RawStudyRun>>,
    pub variants: Option<Spanned<Vec<Spanned<RawStudyRun>>>>,
    pub max_repeats: Option<Spanned<i64>>,
}

/// One entry of `variants = [...]`, or `reference = { ... }`: overrides of the scene.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStudyRun {
    pub bodies: Option<Spanned<Vec<Spanned<String>>>>,
    pub formulation: Option<Spanned<String>>,
    pub modes: Option<Spanned<CountOrList>>,
    pub step: Option<Spanned<NumberOrList>>,
    pub rho_inf: Option<Spanned<NumberOrList>>,
    pub file: Option<Spanned<FileOrList>>,
    pub frame: Option<Spanned<String>>,
    pub rbe2: Option<Spanned<String>>,
}

/// A body file path written either as one string or as a list of strings.
#[derive(Debug, Clone, PartialEq)]
pub enum FileOrList {
    One(String),
    List(Vec<String>),
}

impl<'de> Deserialize<'de> for FileOrList {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(FileOrListVisitor)
    }
}

struct FileOrListVisitor;

impl<'de> Visitor<'de> for FileOrListVisitor {
    type Value = FileOrList;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a body file path or a list of paths")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<FileOrList, E> {
        Ok(FileOrList::One(v.to_string()))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FileOrList, A::Error> {
        let mut values = Vec::new();
        while let Some(v) = seq.next_element::<String>()? {
            values.push(v);
        }
        Ok(FileOrList::List(values))
    }
}

/// A count written either as one integer or as a list of integers (range checked later).
#[derive(Debug, Clone, PartialEq)]
pub enum CountOrList {
    Count(i64),
    List(Vec<i64>),
}

impl<'de> Deserialize<'de> for CountOrList {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(CountOrListVisitor)
    }
}

struct CountOrListVisitor;

impl<'de> Visitor<'de> for CountOrListVisitor {
    type Value = CountOrList;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an integer or a list of integers")
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<CountOrList, E> {
        Ok(CountOrList::Count(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<CountOrList, E> {
        i64::try_from(v)
            .map(CountOrList::Count)
            .map_err(|_| E::custom(format!("invalid value: {v} is too large for a count")))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<CountOrList, A::Error> {
        let mut values = Vec::new();
        while let Some(v) = seq.next_element::<i64>()? {
            values.push(v);
        }
        Ok(CountOrList::List(values))
    }
}

/// `geometric_stiffness = true | false | "<cases>"`: a flag or the name of a case set (the
/// name is checked later).
#[derive(Debug, Clone, PartialEq)]
pub enum FlagOrName {
    Flag(bool),
    Name(String),
}

impl<'de> Deserialize<'de> for FlagOrName {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(FlagOrNameVisitor)
    }
}

struct FlagOrNameVisitor;

impl<'de> Visitor<'de> for FlagOrNameVisitor {
    type Value = FlagOrName;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("true, false or a string")
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<FlagOrName, E> {
        Ok(FlagOrName::Flag(v))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<FlagOrName, E> {
        Ok(FlagOrName::Name(v.to_string()))
    }
}
