//! The validated scene: typed data in SI units, defaults filled in, names checked, references
//! parsed. Values that the runtime still has to check against body files (file paths, mode
//! counts, marker references, output targets) keep their [`Located`] span.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::source::{Located, Location, SourceMap, Span};

/// A validated scene file (`system.toml`): what `simulate` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Time span, integrator and solver settings.
    pub simulation: Simulation,
    /// The bodies, in file order (names unique, none is "ground").
    pub bodies: Vec<Body>,
    /// The joints, in file order (names unique).
    pub joints: Vec<Joint>,
    /// The applied forces and force elements, in file order (names unique).
    pub forces: Vec<Force>,
    /// The requested outputs, in file order (names unique).
    pub outputs: Vec<Output>,
    /// `[study]`, if the file has one (what `simulate --study` runs).
    pub study: Option<Study>,
    /// The named ground frames (`[[ground]]`), in file order (names unique).
    pub grounds: Vec<GroundFrame>,
    pub(crate) source: SourceMap,
}

impl Scene {
    /// The scene file's path as given to the reader.
    pub fn path(&self) -> &Path {
        self.source.path()
    }

    /// `"<file>:<line>:<col>"` of the start of `span`, to prefix messages about a value.
    pub fn locate(&self, span: &Span) -> String {
        self.source.location(span).to_string()
    }

    /// The structured [`Location`] of the start of `span`.
    pub fn location(&self, span: &Span) -> Location {
        self.source.location(span)
    }

    /// The body called `name`.
    pub fn body(&self, name: &str) -> Option<&Body> {
        self.bodies.iter().find(|b| b.name.value == name)
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&Joint> {
        self.joints.iter().find(|j| j.name.value == name)
    }

    /// The ground frame called `name` (`[[ground]]`, referenced as `"ground:<name>"`).
    pub fn ground(&self, name: &str) -> Option<&GroundFrame> {
        self.grounds.iter().find(|g| g.name.value == name)
    }

    /// The force called `name`.
    pub fn force(&self, name: &str) -> Option<&Force> {
        self.forces.iter().find(|f| f.name.value == name)
    }
}

/// One `[[ground]]`: a named frame fixed in the ground, referenced as `"ground:<name>"` by
/// joints, force elements and outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundFrame {
    /// Unique name (`[A-Za-z0-9_.-]+`).
    pub name: Located<String>,
    /// Origin of the frame, global \[m\] (default zero).
    pub position: [f64; 3],
    /// Axes of the frame (frame → global; default identity), in the forms bodies use.
    pub orientation: Orientation,
}

/// `[simulation]`: time span, integrator and Newton settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// End time \[s\] (> 0); the run starts at t = 0.
    pub end_time: f64,
    /// Time step \[s\] (> 0, ≤ `end_time`).
    pub step: f64,
    /// Time integrator.
    pub integrator: Integrator,
    /// Spectral radius at infinity of generalized-α (0 ≤ ρ∞ ≤ 1, default 0.8).
    pub rho_inf: f64,
    /// Gravitational acceleration, global \[m/s²\] (default zero).
    pub gravity: [f64; 3],
    /// Newton iteration settings (implicit integrators).
    pub newton: Newton,
    /// How often a failed step may be halved before the run stops (default 8).
    pub max_step_halvings: u32,
    /// Write every k-th step to the outputs (≥ 1, default 1).
    pub output_every: usize,
}

/// Time integrators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Integrator {
    /// Generalized-α for the index-3 DAE (Arnold–Brüls), implicit.
    GeneralizedAlpha,
    /// Classical explicit Runge–Kutta of order 4.
    Rk4,
}

/// Newton iteration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Newton {
    /// Relative convergence tolerance (> 0, default 1e-10).
    pub tolerance: f64,
    /// Iterations per step before the step counts as failed (≥ 1, default 12).
    pub max_iterations: usize,
    /// How the iteration matrix is obtained (default analytic).
    pub jacobian: JacobianKind,
    /// Reuse the iteration matrix while Newton converges (default true).
    pub modified: bool,
    /// How the sparse block of the iteration matrix (the nodal coordinates of `acf`, `linear`
    /// and `ffrf-full` bodies) is solved (default direct).
    pub linear_solver: LinearSolverKind,
    /// Relative residual ‖b − A x‖ / ‖b‖ at which the iterative solver stops \[-\]
    /// (0 < tolerance ≤ 0.1, default 1e-6); only used with [`LinearSolverKind::Iterative`].
    pub linear_tolerance: f64,
    /// Rank-one (good Broyden) updates of the kept iteration matrix between refreshes, at
    /// most this many (0 = none, the default).
    pub broyden_updates: usize,
}

/// How Newton's iteration matrix is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JacobianKind {
    /// Analytic derivatives of the formulations, joints and forces.
    Analytic,
    /// Forward finite differences of the residual.
    FiniteDifference,
}

/// How the sparse block of Newton's iteration matrix is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearSolverKind {
    /// Sparse direct factorisation (supernodal Cholesky, LU where the block is not symmetric),
    /// reused while modified Newton converges. Exact; memory and time grow with the factor's
    /// fill.
    Direct,
    /// Conjugate gradients preconditioned by algebraic multigrid, stopped at
    /// `linear_tolerance`. Memory and cost per solve proportional to the block's non-zeros, for
    /// meshes whose direct factor is too large; the solve is inexact, so Newton may take a few
    /// more iterations.
    Iterative,
}

/// Body formulations that this version implements: the one vocabulary of
/// [`crate::formulation`] (scene, `reduce --for`, runtime).
pub use crate::formulation::FormulationKind as Formulation;

/// One `[[body]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Unique name (`[A-Za-z0-9_-]+`, not "ground").
    pub name: Located<String>,
    /// Formulation and its data.
    pub model: BodyModel,
    /// Initial position of the body frame origin, global \[m\].
    pub position: [f64; 3],
    /// Initial orientation of the body frame (body → global).
    pub orientation: Orientation,
    /// Initial velocity of the body frame origin, global \[m/s\].
    pub velocity: [f64; 3],
    /// Initial angular velocity of the body frame, global \[rad/s\].
    pub angular_velocity: [f64; 3],
    /// Named points of the body frame, sorted by name.
    pub markers: Vec<NamedMarker>,
}

impl Body {
    /// The formulation of this body.
    pub fn formulation(&self) -> Formulation {
        match &self.model {
            BodyModel::Ffrf(f) => f.formulation,
            BodyModel::Full(f) => f.formulation,
            BodyModel::Rigid(_) => Formulation::Rigid,
        }
    }

    /// The body file, resolved against the scene file's folder, if the body has one.
    pub fn file(&self) -> Option<&Located<PathBuf>> {
        match &self.model {
            BodyModel::Ffrf(f) => Some(&f.file),
            BodyModel::Full(f) => Some(&f.file),
            BodyModel::Rigid(RigidMass::FromFile(file)) => Some(file),
            BodyModel::Rigid(RigidMass::Given(_)) => None,
        }
    }

    /// The named marker `name` of this body (not an interface of its file).
    pub fn marker(&self, name: &str) -> Option<&NamedMarker> {
        self.markers.iter().find(|m| m.name == name)
    }
}

/// A named body-frame point: `markers = { pin = [x, y, z] }`.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMarker {
    /// Its name (referenced as `"<body>:<name>"`).
    pub name: String,
    /// Position in body coordinates \[m\].
    pub point: Located<[f64; 3]>,
}

/// A body's formulation with the data only that formulation has.
#[derive(Debug, Clone, PartialEq)]
pub enum BodyModel {
    /// Modal body (`ffrf`, `ffrf-lumped` or `fncf`: the same data, other invariants or coordinates).
    Ffrf(FfrfBody),
    /// Full-order (`ffrf-full`, `acf`, `linear`) or GCMS body: its coordinates are fixed by
    /// the body file (all nodes, or the file's GCMS fields).
    Full(FullBody),
    /// Rigid body.
    Rigid(RigidMass),
}

/// Data of a modal body (`ffrf` or `fncf`).
#[derive(Debug, Clone, PartialEq)]
pub struct FfrfBody {
    /// `Ffrf`, `FfrfLumped` or `Fncf` (see [`Formulation::is_modal`]).
    pub formulation: Formulation,
    /// Body file, resolved against the scene's folder; it exists when the scene was read.
    pub file: Located<PathBuf>,
    /// Use the first k modes of the file (≥ 1); `None` = all.
    pub modes: Option<Located<usize>>,
    /// Initial modal coordinates (one per used mode); `None` = zero.
    pub initial_modal_coordinates: Option<Located<Vec<f64>>>,
    /// Initial modal velocities ζ̇(0) (one per used mode, in the units of the modal coordinates
    /// per second); `None` = zero.
    pub initial_modal_velocities: Option<Located<Vec<f64>>>,
    /// Structural damping; `None` = undamped (or as stored in the file's `/reduced/damping`,
    /// as the runtime decides).
    pub damping: Option<Located<Damping>>,
    /// `geometric_stiffness`: which unit load cases of the body file's `/geometric_stiffness`
    /// the body combines at run time (docs/theory.md §6.5, §6.6; ffrf and ffrf-lumped here,
    /// ffrf-full in [`FullBody`]);
    /// `None` = off.
    pub geometric_stiffness: Option<Located<GeometricCases>>,
}

/// The unit load cases of `/geometric_stiffness` a body combines at run time (scene key
/// `geometric_stiffness`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometricCases {
    /// `false`: none.
    Off,
    /// `true` or `"centrifugal"`: the six centrifugal cases ωᵢωⱼ (docs/theory.md §6.5).
    Centrifugal,
    /// `"all"`: the centrifugal cases and the angular- and translational-acceleration cases
    /// with gravity (docs/theory.md §6.6).
    All,
}

impl GeometricCases {
    /// The names the scene key takes besides `true` and `false`.
    pub const NAMES: [&'static str; 2] = ["centrifugal", "all"];

    /// True unless [`GeometricCases::Off`].
    pub fn centrifugal(self) -> bool {
        self != GeometricCases::Off
    }

    /// True for [`GeometricCases::All`].
    pub fn accelerations(self) -> bool {
        self == GeometricCases::All
    }
}

/// Data of a full-order or GCMS body.
#[derive(Debug, Clone, PartialEq)]
pub struct FullBody {
    /// `FfrfFull`, `Acf`, `Gcms` or `Linear`.
    pub formulation: Formulation,
    /// Body file, resolved against the scene's folder; it exists when the scene was read.
    pub file: Located<PathBuf>,
    /// Structural damping, Rayleigh only (D̄ = α M̄ + β K̄ on the elastic motion); `None` =
    /// undamped.
    pub damping: Option<Located<Damping>>,
    /// `frame = ...` of an ffrf-full body; `None` = the frame the body file's basis implies.
    pub frame: Option<Located<FrameKey>>,
    /// `rbe2 = ...` of an ffrf-full body; `None` = rigid exactly for a Craig–Bampton basis.
    pub rbe2: Option<Located<Rbe2Key>>,
    /// `geometric_stiffness` of an ffrf-full body: which unit load cases of the body file's
    /// `/geometric_stiffness_nodal` it combines at run time (docs/theory.md §5.7); `None` = off.
    pub geometric_stiffness: Option<Located<GeometricCases>>,
}

/// The body frame of a full-order FFRF body (`frame = "buckens"` or `"interface:<name>"`).
#[derive(Debug, Clone, PartialEq)]
pub enum FrameKey {
    /// The Buckens (mean-axis) frame.
    Buckens,
    /// Attached to the named interface of the body file.
    Interface(String),
}

impl FrameKey {
    /// As written in a scene file.
    pub fn text(&self) -> String {
        match self {
            FrameKey::Buckens => "buckens".to_string(),
            FrameKey::Interface(n) => format!("interface:{n}"),
        }
    }

    /// Parses `buckens` or `interface:<name>` (non-empty name).
    pub fn parse(s: &str) -> Option<FrameKey> {
        match s {
            "buckens" => Some(FrameKey::Buckens),
            _ => s
                .strip_prefix("interface:")
                .filter(|n| !n.is_empty())
                .map(|n| FrameKey::Interface(n.to_string())),
        }
    }
}

/// How an ffrf-full body treats its RBE2 interfaces (`rbe2 = "rigid"` or `"averaged"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rbe2Key {
    /// The face's nodes follow the interface's rigid motion.
    Rigid,
    /// The interface is an averaging marker only; its nodes are free.
    Averaged,
}

impl Rbe2Key {
    /// As written in a scene file.
    pub fn text(self) -> &'static str {
        match self {
            Rbe2Key::Rigid => "rigid",
            Rbe2Key::Averaged => "averaged",
        }
    }

    /// Parses `rigid` or `averaged`.
    pub fn parse(s: &str) -> Option<Rbe2Key> {
        match s {
            "rigid" => Some(Rbe2Key::Rigid),
            "averaged" => Some(Rbe2Key::Averaged),
            _ => None,
        }
    }
}

/// Where a rigid body's mass properties come from.
#[derive(Debug, Clone, PartialEq)]
pub enum RigidMass {
    /// Given in the scene.
    Given(MassProperties),
    /// Taken from a body file's invariants (resolved path; it exists).
    FromFile(Located<PathBuf>),
}

/// Rigid-body mass properties, as given in the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct MassProperties {
    /// Mass \[kg\] (> 0).
    pub mass: f64,
    /// Centre of mass in body coordinates \[m\].
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass in body axes \[kg·m²\], rows as written:
    /// symmetric, positive definite, principal moments obeying the triangle inequality.
    /// Off-diagonal entries are −(products of inertia).
    pub inertia: [[f64; 3]; 3],
}

/// Initial orientation of a body frame (body → global).
#[derive(Debug, Clone, PartialEq)]
pub enum Orientation {
    /// Rotation by `angle` about `axis` (right hand).
    AxisAngle {
        /// Unit axis, global (normalised from the input).
        axis: [f64; 3],
        /// Angle \[rad\] (converted from `angle_deg`).
        angle: f64,
    },
    /// Euler parameters (e₀, e₁, e₂, e₃), scalar first, normalised. The default, identity,
    /// is `[1, 0, 0, 0]`.
    EulerParameters([f64; 4]),
    /// Rotation matrix A (rows as written), orthonormal with det +1; its columns are the body
    /// axes in global coordinates.
    Matrix([[f64; 3]; 3]),
}

/// Structural damping of a flexible body.
#[derive(Debug, Clone, PartialEq)]
pub enum Damping {
    /// D = α M + β K on the elastic coordinates.
    Rayleigh {
        /// Mass-proportional coefficient α \[1/s\] (≥ 0).
        alpha: f64,
        /// Stiffness-proportional coefficient β \[s\] (≥ 0).
        beta: f64,
    },
    /// The same modal damping ratio ζ (≥ 0, dimensionless) for every mode.
    ModalUniform(f64),
    /// One modal damping ratio per used mode (each ≥ 0).
    ModalPerMode(Vec<f64>),
}

/// A reference to a point (with frame) in the scene, as written in `between`, `at`.
#[derive(Debug, Clone, PartialEq)]
pub enum MarkerRef {
    /// `"ground"`: the fixed global frame.
    Ground,
    /// `"ground:<name>"`: a named ground frame (`[[ground]]`).
    GroundFrame {
        /// Its name.
        name: String,
    },
    /// `"<body>"`: the body frame origin.
    Frame {
        /// Body name.
        body: String,
    },
    /// `"<body>:<name>"`: a named marker of the body if it has one of that name, else an
    /// interface of its body file (resolved by the runtime).
    Named {
        /// Body name.
        body: String,
        /// Marker or interface name.
        name: String,
    },
    /// `"<body>#<node>"`: mesh node `index` (0-based row of `/mesh/nodes`).
    Node {
        /// Body name.
        body: String,
        /// 0-based node index (range checked by the runtime).
        index: usize,
    },
    /// `"<body>@[x, y, z]"`: the mesh node nearest to `point` (coordinates of `/mesh/nodes`,
    /// the undeformed mesh, m); the runtime accepts it only within its stated tolerance.
    /// `"<body>@~[x, y, z]"` (`nearest`): the nearest node at any distance (ties: the lowest
    /// index).
    NodeAt {
        /// Body name.
        body: String,
        /// Point in mesh coordinates \[m\].
        point: [f64; 3],
        /// `@~`: take the nearest node whatever its distance (no tolerance).
        nearest: bool,
    },
}

impl MarkerRef {
    /// The body this reference is on (`None` for ground).
    pub fn body(&self) -> Option<&str> {
        match self {
            MarkerRef::Ground | MarkerRef::GroundFrame { .. } => None,
            MarkerRef::Frame { body }
            | MarkerRef::Named { body, .. }
            | MarkerRef::Node { body, .. }
            | MarkerRef::NodeAt { body, .. } => Some(body),
        }
    }

    /// True for `"ground"` and the named ground frames `"ground:<name>"` (they do not move).
    pub fn is_ground(&self) -> bool {
        matches!(self, MarkerRef::Ground | MarkerRef::GroundFrame { .. })
    }
}

impl fmt::Display for MarkerRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MarkerRef::Ground => f.write_str("ground"),
            MarkerRef::GroundFrame { name } => write!(f, "ground:{name}"),
            MarkerRef::Frame { body } => f.write_str(body),
            MarkerRef::Named { body, name } => write!(f, "{body}:{name}"),
            MarkerRef::Node { body, index } => write!(f, "{body}#{index}"),
            MarkerRef::NodeAt {
                body,
                point,
                nearest,
            } => {
                let tilde = if *nearest { "~" } else { "" };
                write!(
                    f,
                    "{body}@{tilde}[{}, {}, {}]",
                    point[0], point[1], point[2]
                )
            }
        }
    }
}

/// One `[[joint]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Unique name (given, or `joint<i>` with i the 1-based position in the file; then the
    /// span is the `[[joint]]` header).
    pub name: Located<String>,
    /// Kind and its data.
    pub kind: JointKind,
    /// The two markers it connects (not both ground, not the same body twice).
    pub between: [Located<MarkerRef>; 2],
    /// The joint point at t = 0, global \[m\]; `None` = the second marker's initial position.
    pub position: Option<Located<[f64; 3]>>,
    /// A prescribed motion of one coordinate the joint leaves free (`drive = { ... }`).
    pub drive: Option<Located<Drive>>,
}

/// `drive = { ... }` of a joint: one free coordinate prescribed over time
/// (docs/scene-format.md, docs/theory.md §14.4).
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// The driven coordinate as an index of the lock order x y z rx ry rz in the joint frame
    /// (revolute / cylindrical `angle` = 5, prismatic / cylindrical `travel` = 2).
    pub coordinate: usize,
    /// What the profile prescribes.
    pub level: DriveLevel,
    /// The time function.
    pub profile: DriveProfile,
}

/// The level of a drive's profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveLevel {
    /// The coordinate (rad or m, from the assembled configuration).
    Position,
    /// Its rate (rad/s or m/s).
    Velocity,
    /// Its second derivative (rad/s² or m/s²).
    Acceleration {
        /// The coordinate's rate at t = 0 (rad/s or m/s; `initial_velocity`, default 0).
        initial_velocity: f64,
    },
}

/// A drive's time function f(t), in the unit of its level.
#[derive(Debug, Clone, PartialEq)]
pub enum DriveProfile {
    /// f = value.
    Constant(f64),
    /// f rises linearly from 0 to `value` over `duration` \[s\], then stays.
    Ramp {
        /// Final value.
        value: f64,
        /// Rise time \[s\].
        duration: f64,
    },
    /// Kane's smooth spin-up from 0 to `value` over `duration` \[s\] (also written
    /// `profile = "smooth-step"`: the same S-curve, whose derivative starts and ends at 0).
    SpinUp {
        /// Final value.
        value: f64,
        /// Spin-up time \[s\].
        duration: f64,
    },
    /// f = amplitude·sin(2π·frequency·t + phase).
    Harmonic {
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\].
        frequency: f64,
        /// Phase \[rad\].
        phase: f64,
    },
    /// Natural cubic spline through rows (t \[s\], value), t from 0, strictly increasing.
    Table(Vec<[f64; 2]>),
    /// `profile = "steps"`: each row's value held until the next row's time (zero-order hold,
    /// the piecewise-constant input of a co-simulation), rows as for `Table` (at least 1).
    Steps(Vec<[f64; 2]>),
}

/// Joint kinds. Axes are unit vectors (normalised from the input), global at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub enum JointKind {
    /// Coincident points, free rotation.
    Spherical,
    /// Coincident points, rotation only about `axis`.
    Revolute {
        /// Hinge axis.
        axis: [f64; 3],
    },
    /// Translation only along `axis`, no rotation.
    Prismatic {
        /// Slide axis.
        axis: [f64; 3],
    },
    /// Translation along and rotation about `axis`.
    Cylindrical {
        /// Joint axis.
        axis: [f64; 3],
    },
    /// No relative motion.
    Fixed,
    /// Locks chosen relative coordinates of the second marker's frame: x y z rx ry rz.
    Generic {
        /// `true` = locked, order x y z rx ry rz.
        lock: [bool; 6],
    },
}

/// One `[[force]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Force {
    /// Unique name (given, or `force<i>` with i the 1-based position in the file).
    pub name: Located<String>,
    /// Kind and its data.
    pub kind: ForceKind,
}

/// Force kinds.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceKind {
    /// A force \[N\] applied at a marker.
    Point(AppliedLoad),
    /// A torque \[N·m\] applied to a marker's frame.
    Torque(AppliedLoad),
    /// A translational spring-damper along the line between two markers.
    SpringDamper(SpringDamper),
    /// A rotational spring-damper on the relative rotation of two marker frames.
    RotationalSpringDamper(RotationalSpringDamper),
    /// A translational spring-damper with stiffness and damping per global axis
    /// (`kind = "spring-damper"` with `stiffness = [kx, ky, kz]`).
    AxisSpringDamper(AxisSpringDamper),
    /// A six-axis bushing between two marker frames.
    Bushing(Bushing),
}

impl ForceKind {
    /// The markers the force acts on: `[at]` for point loads and torques, `between` otherwise
    /// (the `force` output reports the load on the last one).
    pub fn markers(&self) -> Vec<&Located<MarkerRef>> {
        match self {
            ForceKind::Point(a) | ForceKind::Torque(a) => vec![&a.at],
            ForceKind::SpringDamper(s) => s.between.iter().collect(),
            ForceKind::RotationalSpringDamper(s) => s.between.iter().collect(),
            ForceKind::AxisSpringDamper(s) => s.between.iter().collect(),
            ForceKind::Bushing(b) => b.between.iter().collect(),
        }
    }
}

/// A point force or torque.
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedLoad {
    /// Where it acts (never ground).
    pub at: Located<MarkerRef>,
    /// Its value over time \[N\] or \[N·m\].
    pub history: LoadHistory,
    /// The frame its components are given in.
    pub frame: ForceFrame,
}

/// A load's value over time.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadHistory {
    /// The same vector at all times.
    Constant([f64; 3]),
    /// Rows `[t, x, y, z]` with strictly increasing t \[s\] (at least one row); linear
    /// interpolation in between, the first/last row's value before/after the table.
    Table(Vec<[f64; 4]>),
    /// `value` times the factor f(t) of a time profile (`profile = { ... }`, the forms of a
    /// drive profile; a named profile's end value defaults to 1), e.g. a smooth step.
    Profiled {
        /// The load the factor scales \[N\] or \[N·m\].
        value: [f64; 3],
        /// The factor over time (dimensionless).
        profile: DriveProfile,
    },
}

/// The frame the components of a point force or torque are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceFrame {
    /// Global axes (the default).
    Global,
    /// The axes of the marker's frame (follower load).
    Marker,
}

/// A translational spring-damper between two markers.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringDamper {
    /// The two markers (not both ground).
    pub between: [Located<MarkerRef>; 2],
    /// Stiffness \[N/m\] (≥ 0).
    pub stiffness: f64,
    /// Damping \[N·s/m\] (≥ 0, default 0).
    pub damping: f64,
    /// Unstretched length \[m\] (≥ 0); `None` = the initial distance.
    pub length: Option<f64>,
}

/// A rotational spring-damper between two marker frames, per axis of the first marker.
#[derive(Debug, Clone, PartialEq)]
pub struct RotationalSpringDamper {
    /// The two markers (not both ground).
    pub between: [Located<MarkerRef>; 2],
    /// Stiffness about x y z \[N·m/rad\] (each ≥ 0; a scalar in the file applies to all three).
    pub stiffness: [f64; 3],
    /// Damping about x y z \[N·m·s/rad\] (each ≥ 0, default 0).
    pub damping: [f64; 3],
}

/// A translational spring-damper with stiffness and damping per global axis: F1 = −K (d − d₀)
/// − C ḋ on the second marker, d = p1 − p0 and d₀ its initial value.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSpringDamper {
    /// The two markers (not both ground).
    pub between: [Located<MarkerRef>; 2],
    /// Stiffness along global x y z \[N/m\] (each ≥ 0).
    pub stiffness: [f64; 3],
    /// Damping along global x y z \[N·s/m\] (each ≥ 0; a scalar in the file applies to all
    /// three; default 0).
    pub damping: [f64; 3],
}

/// A six-axis bushing between two marker frames, order x y z rx ry rz.
#[derive(Debug, Clone, PartialEq)]
pub struct Bushing {
    /// The two markers (not both ground).
    pub between: [Located<MarkerRef>; 2],
    /// Stiffness \[N/m ×3, N·m/rad ×3\] (each ≥ 0).
    pub stiffness: [f64; 6],
    /// Damping \[N·s/m ×3, N·m·s/rad ×3\] (each ≥ 0; default 0).
    pub damping: [f64; 6],
    /// Axes of the six components: the first marker's (`Marker`, default) or global.
    pub frame: ForceFrame,
    /// Force and torque on the second marker at the offset deflection \[N ×3, N·m ×3\]
    /// (default 0).
    pub preload: [f64; 6],
    /// Deflection at which the springs are relaxed \[m ×3, rad ×3\]; `None` = the initial
    /// deflection (the bushing starts relaxed).
    pub offset: Option<[f64; 6]>,
}

/// One `[[output]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// Unique name, also a file name (`[A-Za-z0-9_.-]+`).
    pub name: Located<String>,
    /// What it is measured at (checked to fit `quantity`).
    pub target: Located<OutputTarget>,
    /// What is measured.
    pub quantity: Quantity,
    /// Axes of the values (`frame = ...`): `Global` unless given; `Marker` for
    /// `reaction_force` only, `Body` for `nodal_displacements` only.
    pub frame: OutputFrame,
    /// `max_von_mises` only: how many of the most loaded nodes the run's summary lists
    /// (`hot_spots = N`, ≥ 1, default [`DEFAULT_HOT_SPOTS`]); `None` for other quantities.
    pub hot_spots: Option<usize>,
    /// Stress-like outputs: precision of the recovery rows read at every recorded step
    /// (`stress_precision = "double"`, the default, or `"single"`; docs/theory.md §13.14);
    /// `Double` for other quantities.
    pub stress_precision: StressPrecision,
    /// Stress-like outputs: threads that evaluate a batch of recorded rows of a modal body
    /// (`stress_threads = N`, 1 … [`MAX_STRESS_THREADS`], default 1; docs/theory.md §13.20);
    /// 1 for other quantities.
    pub stress_threads: usize,
}

/// The largest `stress_threads` of an output.
pub const MAX_STRESS_THREADS: usize = 64;

/// Rows of the hot-spot table of a `max_von_mises` output when `hot_spots` is not given.
pub const DEFAULT_HOT_SPOTS: usize = 10;

/// Precision in which a stress-like output keeps the recovery rows it reads every recorded
/// step (the stress-mode rows of a modal body, the rows of the recovery operator otherwise).
/// The sums are double precision either way (docs/theory.md §13.14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StressPrecision {
    /// The f64 values of the body file (the default).
    #[default]
    Double,
    /// Each row value rounded to the nearest f32: half the bytes read per evaluation, an
    /// added error of at most 2⁻²⁴ Σⱼ|σⱼ ζⱼ| per component.
    Single,
}

impl StressPrecision {
    /// Values of the scene key, as written in scene files.
    pub const AVAILABLE: [(&'static str, StressPrecision); 2] = [
        ("double", StressPrecision::Double),
        ("single", StressPrecision::Single),
    ];

    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            StressPrecision::Double => "double",
            StressPrecision::Single => "single",
        }
    }
}

/// Axes an output's vector values are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFrame {
    /// Global axes (the default).
    Global,
    /// The axes of the marker the reaction or load acts on (`reaction_force`, `force`).
    Marker,
    /// Body axes: elastic displacement of the nodes (`nodal_displacements`).
    Body,
}

impl OutputFrame {
    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            OutputFrame::Global => "global",
            OutputFrame::Marker => "marker",
            OutputFrame::Body => "body",
        }
    }
}

/// Which mesh nodes of a body a `nodal_displacements` output reports.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeSelection {
    /// Every mesh node, in `/mesh/nodes` order (`at = "<body>"`).
    All,
    /// The nodes of a node set or interface of the body file (`at = "<body>:<name>"`; node
    /// sets first, resolved by the runtime).
    Named(String),
    /// The listed nodes, in the order written (each a [`MarkerRef::Node`] or
    /// [`MarkerRef::NodeAt`] of the same body).
    List(Vec<MarkerRef>),
}

/// What an output is measured at.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputTarget {
    /// A marker (kinematic quantities).
    Marker(MarkerRef),
    /// A joint, by name (reaction force).
    Joint(String),
    /// A body, by name (modal coordinates, energy of that body).
    Body(String),
    /// The whole system (energy, work).
    System,
    /// A force element or load, by name (`force`).
    Force(String),
    /// Mesh nodes of one body (`nodal_displacements`, `stress`, `von_mises`,
    /// `principal_stress`, `strain`).
    Nodes {
        /// Body name.
        body: String,
        /// Which nodes.
        nodes: NodeSelection,
    },
}

/// Output quantities. Units: m, m/s, rad/s, N and N·m, J.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Global position \[m\].
    Position,
    /// Global velocity \[m/s\].
    Velocity,
    /// Global displacement from the initial position \[m\].
    Displacement,
    /// Elastic displacement in body axes \[m\].
    DisplacementLocal,
    /// Orientation of the marker frame: the 9 entries of R (marker → global), row-major.
    Rotation,
    /// Euler parameters of the marker frame, scalar first, sign continuous over time.
    EulerParameters,
    /// Tait–Bryan xyz angles of the marker frame \[rad\] (R = Rx(φ)·Ry(θ)·Rz(ψ)), unwrapped
    /// over time.
    TaitBryan,
    /// Global angular velocity \[rad/s\].
    AngularVelocity,
    /// Modal coordinates of a flexible body.
    ModalCoordinates,
    /// Joint reaction force and torque \[N, N·m\].
    ReactionForce,
    /// Energy of a body or of the system \[J\].
    Energy,
    /// Dissipated and external work of the system since t = 0, and the energy balance \[J\].
    Work,
    /// Displacements of mesh nodes \[m\] (3 columns per node).
    NodalDisplacements,
    /// Relative translation \[m\] and rotation angles \[rad\] of a joint, in its joint frame.
    JointCoordinates,
    /// A driven joint's coordinate, prescribed value, reaction \[N·m or N\] and power \[W\].
    Drive,
    /// Global acceleration p̈ of a marker point \[m/s²\], from the step's accelerations q̈.
    Acceleration,
    /// Global angular acceleration ω̇ of a marker frame \[rad/s²\], from the step's q̈.
    AngularAcceleration,
    /// Force and torque of a force element or load on the body of its last marker \[N, N·m\].
    Force,
    /// Nodal Cauchy stress in body axes \[Pa\], 6 columns per node: σxx σyy σzz σyz σxz σxy.
    Stress,
    /// Von Mises equivalent stress of the nodal stress \[Pa\], 1 column per node.
    VonMises,
    /// Principal stresses of the nodal stress \[Pa\], 3 columns per node, descending.
    PrincipalStress,
    /// Nodal linear strain in body axes \[1\], 6 columns per node: εxx εyy εzz γyz γxz γxy
    /// (engineering shear γ = 2ε).
    Strain,
    /// The largest nodal von Mises stress of a body (or node set) at each step \[Pa\], with
    /// the node it is at and that node's mesh position \[m\]: `value node x y z`.
    MaxVonMises,
}

impl Quantity {
    /// Names accepted in `quantity = "..."`, with their quantity.
    pub const AVAILABLE: [(&'static str, Quantity); 23] = [
        ("position", Quantity::Position),
        ("velocity", Quantity::Velocity),
        ("displacement", Quantity::Displacement),
        ("displacement_local", Quantity::DisplacementLocal),
        ("rotation", Quantity::Rotation),
        ("angular_velocity", Quantity::AngularVelocity),
        ("modal_coordinates", Quantity::ModalCoordinates),
        ("reaction_force", Quantity::ReactionForce),
        ("energy", Quantity::Energy),
        ("work", Quantity::Work),
        ("euler_parameters", Quantity::EulerParameters),
        ("tait_bryan", Quantity::TaitBryan),
        ("nodal_displacements", Quantity::NodalDisplacements),
        ("joint_coordinates", Quantity::JointCoordinates),
        ("drive", Quantity::Drive),
        ("acceleration", Quantity::Acceleration),
        ("angular_acceleration", Quantity::AngularAcceleration),
        ("force", Quantity::Force),
        ("stress", Quantity::Stress),
        ("von_mises", Quantity::VonMises),
        ("principal_stress", Quantity::PrincipalStress),
        ("strain", Quantity::Strain),
        ("max_von_mises", Quantity::MaxVonMises),
    ];
    /// Names that belong to the design but are not implemented in this version.
    pub const PLANNED: [&'static str; 0] = [];

    /// True for the quantities recovered from the body file's stress data at mesh nodes
    /// (`stress`, `von_mises`, `principal_stress`, `strain`, `max_von_mises`).
    pub fn is_stress_like(self) -> bool {
        matches!(
            self,
            Quantity::Stress
                | Quantity::VonMises
                | Quantity::PrincipalStress
                | Quantity::Strain
                | Quantity::MaxVonMises
        )
    }

    /// True for the quantities measured at mesh nodes of one body (`nodal_displacements` and
    /// the stress-like ones): `at` is a body, a node set, a node or a list of nodes.
    pub fn is_nodal(self) -> bool {
        self == Quantity::NodalDisplacements || self.is_stress_like()
    }

    /// The name as written in scene files.
    pub fn name(self) -> &'static str {
        Quantity::AVAILABLE
            .iter()
            .find(|(_, q)| *q == self)
            .map_or("?", |(n, _)| n)
    }
}

/// `[study]`: runs of the scene with overrides, compared against a reference run
/// (`simulate --study`, error against run time). Lists in the file are expanded here: one
/// [`StudyRun`] per run.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The run the others are compared with (default: `formulation = "ffrf-full"` for every
    /// flexible body, spanning the `[study]` header).
    pub reference: StudyRun,
    /// The variants, in file order, lists expanded (file × modes × step × rho_inf); at least
    /// one.
    pub variants: Vec<StudyRun>,
    /// Most runs per study point for its best wall time (`max_repeats`, ≥ 1; `None`: the
    /// runtime's default). 1 runs every point once.
    pub max_repeats: Option<Located<usize>>,
}

/// One run of a study: the scene with these overrides. Formulation names are passed through
/// to the runtime (it decides which it has); this reader only checks they are known names.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRun {
    /// Where it was written: the inline table (`{ ... }`) it came from.
    pub span: Span,
    /// Bodies whose `formulation` / `modes` change (names of scene bodies); `None` = every
    /// flexible (non-rigid) body of the scene.
    pub bodies: Option<Vec<Located<String>>>,
    /// New formulation of those bodies, e.g. `"ffrf"`, `"gcms"`; `None` = unchanged.
    pub formulation: Option<Located<String>>,
    /// New number of modes of those bodies (≥ 1); `None` = unchanged.
    pub modes: Option<Located<usize>>,
    /// Time step for the whole run \[s\] (> 0, ≤ `end_time`); `None` = `[simulation].step`.
    pub step: Option<Located<f64>>,
    /// Spectral radius at infinity for the run (0 ≤ ρ∞ ≤ 1); `None` = `[simulation].rho_inf`.
    pub rho_inf: Option<Located<f64>>,
    /// Another body file for those bodies (resolved against the scene's folder, checked to
    /// exist); `None` = each body keeps its `file`.
    pub file: Option<Located<PathBuf>>,
    /// Frame of those bodies when they are ffrf-full; `None` = unchanged.
    pub frame: Option<Located<FrameKey>>,
    /// RBE2 treatment of those bodies when they are ffrf-full; `None` = unchanged.
    pub rbe2: Option<Located<Rbe2Key>>,
}

impl StudyRun {
    /// True if the run changes no body (`formulation`, `modes` and `file` absent).
    pub fn keeps_bodies(&self) -> bool {
        self.formulation.is_none()
            && self.modes.is_none()
            && self.file.is_none()
            && self.frame.is_none()
            && self.rbe2.is_none()
    }

    /// True if the two runs make the same overrides (spans ignored).
    pub fn same_overrides(&self, other: &StudyRun) -> bool {
        let names = |r: &StudyRun| {
            r.bodies
                .as_ref()
                .map(|b| b.iter().map(|n| n.value.clone()).collect::<Vec<_>>())
        };
        names(self) == names(other)
            && self.formulation.as_ref().map(|f| &f.value)
                == other.formulation.as_ref().map(|f| &f.value)
            && self.modes.as_ref().map(|m| m.value) == other.modes.as_ref().map(|m| m.value)
            && self.step.as_ref().map(|s| s.value) == other.step.as_ref().map(|s| s.value)
            && self.rho_inf.as_ref().map(|r| r.value) == other.rho_inf.as_ref().map(|r| r.value)
            && self.file.as_ref().map(|f| &f.value) == other.file.as_ref().map(|f| &f.value)
            && self.frame.as_ref().map(|f| &f.value) == other.frame.as_ref().map(|f| &f.value)
            && self.rbe2.as_ref().map(|f| f.value) == other.rbe2.as_ref().map(|f| f.value)
    }
}
