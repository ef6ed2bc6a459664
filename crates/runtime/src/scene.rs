//! Building a [`System`] from a validated scene file (`flexbody_io::scene`): bodies from their
//! files, markers, joints, forces and the list of outputs. Every error names the scene file
//! location of the entry concerned.

use std::collections::HashMap;

use flexbody_io::scene::{
    self, BodyModel, ForceFrame, ForceKind, LoadHistory, Located, MarkerRef as SceneRef,
    Orientation, OutputFrame, Quantity, RigidMass, Scene,
};
use nalgebra::{Matrix3, Vector3, Vector4};

use crate::error::RuntimeError;
use crate::force::{
    LoadFrame, LoadValue, PointLoad, RotationalSpringDamper, SpringDamper, TimeTable,
};
use crate::formulation::registry::{self, BodyEntry, BodyInput};
use crate::formulation::InitialState;
use crate::integrator::{InternalConstraints, JacobianMode, LinearSolver, Rk4, Settings};
use crate::joint::{joint_frames_for_axis, GenericJoint, JointKind};
pub use crate::load_ffrf_full::model_choice;
use crate::marker::MarkerSpec;
use crate::rotation::{axis_angle, ep_rotation};
use crate::system::{JointEntry, LoadEntry, MarkerRef, System};

pub mod degenerate;
mod drives;
mod elements;
mod names;
mod nodes;
pub(crate) mod outputs;
mod per_mode;
pub mod stiffening;

pub use nodes::{NodePick, NODE_POSITION_TOLERANCE};

/// What an output records.
#[derive(Debug, Clone, PartialEq)]
pub enum OutputSource {
    /// A quantity of a marker.
    Marker {
        /// The marker.
        marker: MarkerRef,
        /// Which quantity.
        quantity: Quantity,
        /// Initial position (for `displacement`).
        initial: Vector3<f64>,
    },
    /// Modal coordinates of a body.
    Modal(usize),
    /// Reaction force and torque of joint `joint` on its second marker, about that marker's
    /// point, in global axes or (`frame` = marker) in the axes of that marker.
    Reaction {
        /// Joint index.
        joint: usize,
        /// Axes of the components.
        frame: OutputFrame,
    },
    /// Relative translation \[m\] and rotation angles \[rad\] of joint `.0` in its frame on
    /// marker 0 (angles unwrapped over time by the recorder).
    JointCoordinates(usize),
    /// Coordinate, prescribed value, rate, reaction and power of the drive of joint `.0`.
    Drive(usize),
    /// Force and torque of load `load` on its last marker (`at`, or `between[1]`), about that
    /// marker's point, in global axes or (`frame` = marker) in the axes of that marker.
    Force {
        /// Load index in the system.
        load: usize,
        /// Axes of the components.
        frame: OutputFrame,
    },
    /// Displacements of mesh nodes of a body: from their initial global positions (global
    /// frame) or elastic, in body axes (body frame).
    Nodes {
        /// Body index.
        body: usize,
        /// Node indices (rows of `/mesh/nodes`).
        nodes: Vec<usize>,
        /// Initial global positions of the nodes \[m\].
        initial: Vec<Vector3<f64>>,
        /// Global or body axes.
        frame: OutputFrame,
    },
    /// Stress, von Mises stress, principal stresses or strain at mesh nodes of a body.
    Stress(Box<crate::stress::StressProbe>),
    /// Energies of one body.
    BodyEnergy(usize),
    /// Energies of the system.
    SystemEnergy,
    /// Dissipated and external work of the system and its energy balance (accumulated by the
    /// run, [`crate::balance`]).
    SystemWork,
}

/// One output of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPlan {
    /// Output name.
    pub name: String,
    /// Quantity name as in the scene.
    pub quantity: String,
    /// Target as written in the scene.
    pub at: String,
    /// Column names.
    pub columns: Vec<String>,
    /// Unit of the columns.
    pub unit: String,
    /// What to evaluate.
    pub source: OutputSource,
}

/// A scene turned into a system, integrator settings and outputs.
pub struct Built {
    /// The system.
    pub system: System,
    /// Integrator settings.
    pub settings: Settings,
    /// Explicit RK4 instead of generalized-α.
    pub explicit: bool,
    /// Record every k-th step.
    pub output_every: usize,
    /// Outputs in scene order.
    pub outputs: Vec<OutputPlan>,
    /// Nodes picked for references by position (`"arm@[x, y, z]"`, `"arm@~[x, y, z]"`), one
    /// line each with the node's mesh coordinates (m), e.g.
    /// `arm@[1, 0.05, 0.05] is node #53 at [1, 0.05, 0.05] (distance 0 m)`; for the run's summary.
    pub node_picks: Vec<String>,
    /// The nodes of each flexible body the linearity monitor probes (docs/theory.md §18.9).
    pub linearity: Vec<crate::linearity::LinearityProbe>,
    /// Joint rows removed as redundant at the start (docs/theory.md §14.6).
    pub redundancy: crate::joint::redundancy::Redundancy,
    /// Warnings about the scene found while building it (a stiffened body on a free-free
    /// basis held by a joint, [`stiffening`]; a `modes` that splits a degenerate pair,
    /// [`degenerate`]); the run's summary lists them first.
    pub warnings: Vec<String>,
}

fn at(scene: &Scene, span: &scene::Span, what: impl std::fmt::Display) -> RuntimeError {
    RuntimeError::System(format!("{}: {what}", scene.locate(span)))
}

pub(crate) fn rotation_of(o: &Orientation) -> Matrix3<f64> {
    match o {
        Orientation::AxisAngle { axis, angle } => axis_angle(&Vector3::from(*axis), *angle),
        Orientation::EulerParameters(e) => ep_rotation(&Vector4::from(*e)),
        Orientation::Matrix(m) => Matrix3::from_fn(|i, j| m[i][j]),
    }
}

struct Builder<'a> {
    scene: &'a Scene,
    system: System,
    markers: HashMap<String, MarkerRef>,
    meshes: nodes::MeshCache,
    node_picks: Vec<String>,
}

impl Builder<'_> {
    fn marker(&mut self, r: &Located<SceneRef>) -> Result<Option<MarkerRef>, RuntimeError> {
        let key = r.value.to_string();
        if let Some(m) = self.markers.get(&key) {
            return Ok(Some(m.clone()));
        }
        if let SceneRef::GroundFrame { name } = &r.value {
            return elements::ground_frame(self, r, name).map(Some);
        }
        let Some(body_name) = r.value.body() else {
            return Ok(None);
        };
        let b = self
            .system
            .body_index(body_name)
            .ok_or_else(|| at(self.scene, &r.span, format!("unknown body '{body_name}'")))?;
        let spec = match &r.value {
            SceneRef::Ground | SceneRef::GroundFrame { .. } => return Ok(None),
            SceneRef::Frame { .. } => MarkerSpec::Frame {
                point: Vector3::zeros(),
                orientation: Matrix3::identity(),
            },
            SceneRef::Node { index, .. } => MarkerSpec::Node(*index),
            SceneRef::NodeAt { point, .. } => MarkerSpec::Node(self.node_at(r, *point)?),
            SceneRef::Named { name, .. } => {
                let body = self.scene.body(body_name).expect("validated");
                match body.marker(name) {
                    Some(m) => MarkerSpec::Frame {
                        point: Vector3::from(m.point.value),
                        orientation: Matrix3::identity(),
                    },
                    None => MarkerSpec::Interface(name.clone()),
                }
            }
        };
        let m = self
            .system
            .add_marker(b, &spec)
            .map_err(|e| at(self.scene, &r.span, e))?;
        self.system.remember_marker(key.clone(), m.clone());
        self.markers.insert(key, m.clone());
        Ok(Some(m))
    }

    /// The node a reference by position names (recorded in `node_picks`).
    fn node_at(&mut self, r: &Located<SceneRef>, point: [f64; 3]) -> Result<usize, RuntimeError> {
        let body = r.value.body().unwrap_or_default();
        let file = nodes::body_file(self.scene, body).ok_or_else(|| {
            at(
                self.scene,
                &r.span,
                format!("body '{body}' has no body file, so it has no mesh nodes"),
            )
        })?;
        let mesh = self
            .meshes
            .nodes(file)
            .map_err(|e| at(self.scene, &r.span, e))?;
        let rule = match r.value {
            SceneRef::NodeAt { nearest: true, .. } => nodes::PointRule::Nearest,
            _ => nodes::PointRule::AtNode,
        };
        let pick = nodes::nearest_node(mesh, point, rule, body, file)
            .map_err(|e| at(self.scene, &r.span, e))?;
        let [x, y, z] = pick.position;
        let note = format!(
            "{} is node #{} at [{x}, {y}, {z}] (distance {:.3e} m)",
            r.value, pick.index, pick.distance
        );
        if !self.node_picks.contains(&note) {
            self.node_picks.push(note);
        }
        Ok(pick.index)
    }

    fn initial_kinematics(&self, m: &MarkerRef) -> (Vector3<f64>, Matrix3<f64>) {
        let (q, v) = self.system.initial_state();
        let k = self.system.marker_kinematics(m, q.as_slice(), v.as_slice());
        (k.position, k.rotation)
    }
}

/// Builds the system of a validated scene: bodies, joints, forces, outputs, settings.
pub fn build(scene: &Scene) -> Result<Built, RuntimeError> {
    let mut bld = Builder {
        scene,
        system: System::new(),
        markers: HashMap::new(),
        meshes: nodes::MeshCache::default(),
        node_picks: Vec::new(),
    };
    bld.system
        .set_gravity(Vector3::from(scene.simulation.gravity));
    for body in &scene.bodies {
        let b = body_of(scene, body)?;
        bld.system
            .add_body(b)
            .map_err(|e| at(scene, &body.name.span, e))?;
    }
    names::register(scene, &mut bld.system)?;
    let explicit = matches!(scene.simulation.integrator, scene::Integrator::Rk4);
    if explicit {
        if let Some(j) = scene.joints.first() {
            return Err(at(
                scene,
                &j.name.span,
                format!(
                    "joint '{}': integrator \"rk4\" handles systems without joints only; use integrator = \"generalized-alpha\"",
                    j.name.value
                ),
            ));
        }
        rk4_step_check(scene, &bld.system)?;
    }
    for j in &scene.joints {
        add_joint(&mut bld, j)?;
    }
    for f in &scene.forces {
        add_force(&mut bld, f)?;
    }
    let mut outputs = Vec::new();
    for o in &scene.outputs {
        outputs.push(outputs::plan(&mut bld, o)?);
    }
    let sim = &scene.simulation;
    let linearity = crate::linearity::plan(scene, &mut bld.system)?;
    let redundancy = redundant_rows(scene, &mut bld.system)?;
    let mut warnings = stiffening::free_support_warnings(scene)?;
    warnings.extend(
        degenerate::degenerate_cuts(scene)
            .iter()
            .map(|c| c.to_string()),
    );
    Ok(Built {
        warnings,
        system: bld.system,
        linearity,
        redundancy,
        settings: settings(sim),
        explicit,
        output_every: sim.output_every.max(1),
        outputs,
        node_picks: bld.node_picks,
    })
}

/// The body of one `[[body]]`, by the constructor of its formulation
/// (`formulation::registry`); errors point at the entry's file (or `modes`, or its name).
fn body_of(
    scene: &Scene,
    body: &scene::Body,
) -> Result<Box<dyn crate::formulation::Formulation>, RuntimeError> {
    let name = &body.name.value;
    // every key of the initial state reaches the constructor in `BodyInput::initial`
    let modal = match &body.model {
        BodyModel::Ffrf(f) => f
            .initial_modal_coordinates
            .as_ref()
            .map_or_else(Vec::new, |z| z.value.clone()),
        BodyModel::Full(_) | BodyModel::Rigid(_) => Vec::new(),
    };
    let initial = InitialState {
        position: Vector3::from(body.position),
        rotation: rotation_of(&body.orientation),
        velocity: Vector3::from(body.velocity),
        angular_velocity: Vector3::from(body.angular_velocity),
        modal,
    };
    let (entry, span) = match &body.model {
        BodyModel::Ffrf(f) => {
            per_mode::check(scene, name, f)?;
            let span = f.modes.as_ref().map_or(&f.file.span, |m| &m.span);
            (BodyEntry::Modal(f), span)
        }
        BodyModel::Full(f) => (BodyEntry::Full(f), &f.file.span),
        BodyModel::Rigid(r @ RigidMass::Given(_)) => (BodyEntry::Rigid(r), &body.name.span),
        BodyModel::Rigid(r @ RigidMass::FromFile(f)) => (BodyEntry::Rigid(r), &f.span),
    };
    let input = BodyInput {
        name,
        initial,
        entry,
    };
    registry::build(&input).map_err(|e| at(scene, span, e))
}

/// Adds one `[[joint]]`: its markers (a ground marker where one side is the ground), its lock
/// pattern and frames.
fn add_joint(bld: &mut Builder, j: &scene::Joint) -> Result<(), RuntimeError> {
    let scene = bld.scene;
    let m0 = bld.marker(&j.between[0])?;
    let m1 = bld.marker(&j.between[1])?;
    let ground_at = |other: &Option<MarkerRef>, bld: &Builder| -> MarkerRef {
        let p = match (&j.position, other) {
            (Some(p), _) => Vector3::from(p.value),
            (None, Some(o)) => bld.initial_kinematics(o).0,
            (None, None) => Vector3::zeros(),
        };
        MarkerRef::ground(p, Matrix3::identity())
    };
    let (m0, m1) = match (m0, m1) {
        (None, Some(b)) => (ground_at(&Some(b.clone()), bld), b),
        (Some(a), None) => {
            let g = ground_at(&Some(a.clone()), bld);
            (a, g)
        }
        (Some(a), Some(b)) => (a, b),
        (None, None) => {
            return Err(at(
                scene,
                &j.name.span,
                "a joint between the ground and the ground",
            ))
        }
    };
    let (_, r0) = bld.initial_kinematics(&m0);
    let (_, r1) = bld.initial_kinematics(&m1);
    let (kind, axis) = match &j.kind {
        scene::JointKind::Spherical => (JointKind::Spherical.lock(), Vector3::z()),
        scene::JointKind::Revolute { axis } => (JointKind::Revolute.lock(), Vector3::from(*axis)),
        scene::JointKind::Prismatic { axis } => (JointKind::Prismatic.lock(), Vector3::from(*axis)),
        scene::JointKind::Cylindrical { axis } => {
            (JointKind::Cylindrical.lock(), Vector3::from(*axis))
        }
        scene::JointKind::Fixed => (JointKind::Fixed.lock(), Vector3::z()),
        scene::JointKind::Generic { lock } => (*lock, Vector3::z()),
    };
    let (f0, f1) =
        joint_frames_for_axis(&axis, &r0, &r1).map_err(|e| at(scene, &j.name.span, e))?;
    // the rule of the system (docs/theory.md §16.10), so a hand-built system scales the same
    let scale = bld.system.joint_length_scale(&[m0.clone(), m1.clone()]);
    let c = GenericJoint::new(kind, f0, f1, scale).map_err(|e| at(scene, &j.name.span, e))?;
    let c: Box<dyn crate::interaction::Constraint> = match &j.drive {
        Some(d) => {
            let (p0, p1) = (bld.initial_kinematics(&m0).0, bld.initial_kinematics(&m1).0);
            let e = |e| at(scene, &d.span, format!("joint '{}': {e}", j.name.value));
            drives::driven(c, &d.value, &p0, &p1, &r0).map_err(e)?
        }
        None => Box::new(c),
    };
    bld.system
        .add_joint_unchecked(JointEntry {
            name: j.name.value.clone(),
            constraint: c,
            markers: [m0, m1],
        })
        .map_err(|e| at(scene, &j.name.span, e))?;
    Ok(())
}

/// Adds one `[[force]]` on its markers.
fn add_force<'s>(bld: &mut Builder<'s>, f: &'s scene::Force) -> Result<(), RuntimeError> {
    let scene = bld.scene;
    let err = |e: &dyn std::fmt::Display| at(scene, &f.name.span, e);
    let (load, refs) = load_of(bld, f)?;
    let mut markers = Vec::new();
    for r in refs {
        let m = match bld.marker(r)? {
            Some(m) => m,
            None => MarkerRef::ground(Vector3::zeros(), Matrix3::identity()),
        };
        markers.push(m);
    }
    bld.system
        .add_load(LoadEntry {
            name: f.name.value.clone(),
            load,
            markers,
        })
        .map_err(|e| err(&e))?;
    Ok(())
}

/// The load of one `[[force]]` and the scene references of its markers.
#[allow(clippy::type_complexity)] // the load and where it acts
fn load_of<'s>(
    bld: &mut Builder<'s>,
    f: &'s scene::Force,
) -> Result<
    (
        Box<dyn crate::interaction::Load>,
        Vec<&'s Located<SceneRef>>,
    ),
    RuntimeError,
> {
    let scene = bld.scene;
    let err = |e: &dyn std::fmt::Display| at(scene, &f.name.span, e);
    Ok(match &f.kind {
        ForceKind::Point(a) | ForceKind::Torque(a) => {
            let value = match &a.history {
                LoadHistory::Constant(v) => LoadValue::Constant(Vector3::from(*v)),
                LoadHistory::Table(rows) => {
                    LoadValue::Table(TimeTable::from_rows(rows).map_err(|e| err(&e))?)
                }
                LoadHistory::Profiled { value, profile } => LoadValue::Profiled {
                    value: Vector3::from(*value),
                    profile: drives::time_profile(profile).map_err(|e| err(&e))?,
                },
            };
            let frame = match a.frame {
                ForceFrame::Global => LoadFrame::Global,
                ForceFrame::Marker => LoadFrame::Marker,
            };
            let l = if matches!(f.kind, ForceKind::Point(_)) {
                PointLoad::force(value, frame)
            } else {
                PointLoad::torque(value, frame)
            }
            .map_err(|e| err(&e))?;
            (Box::new(l), vec![&a.at])
        }
        ForceKind::SpringDamper(s) => {
            let a = bld.marker(&s.between[0])?;
            let b = bld.marker(&s.between[1])?;
            let pa = a
                .as_ref()
                .map_or(Vector3::zeros(), |m| bld.initial_kinematics(m).0);
            let pb = b
                .as_ref()
                .map_or(Vector3::zeros(), |m| bld.initial_kinematics(m).0);
            let l0 = s.length.unwrap_or((pb - pa).norm());
            (
                Box::new(SpringDamper::new(s.stiffness, s.damping, l0).map_err(|e| err(&e))?),
                s.between.iter().collect(),
            )
        }
        ForceKind::RotationalSpringDamper(s) => (
            Box::new(
                RotationalSpringDamper::new(Vector3::from(s.stiffness), Vector3::from(s.damping))
                    .map_err(|e| err(&e))?,
            ),
            s.between.iter().collect(),
        ),
        ForceKind::AxisSpringDamper(_) | ForceKind::Bushing(_) => {
            elements::element(bld, &f.kind)?.expect("a per-axis spring or a bushing")
        }
    })
}

/// The integrator settings of `[simulation]`.
fn settings(sim: &scene::Simulation) -> Settings {
    Settings {
        step: sim.step,
        end_time: sim.end_time,
        rho_inf: sim.rho_inf,
        tolerance: sim.newton.tolerance,
        max_iterations: sim.newton.max_iterations,
        modified_newton: sim.newton.modified,
        max_halvings: sim.max_step_halvings,
        jacobian: match sim.newton.jacobian {
            scene::JacobianKind::Analytic => JacobianMode::Analytic,
            scene::JacobianKind::FiniteDifference => JacobianMode::FiniteDifference,
        },
        internal_constraints: InternalConstraints::Stabilized,
        extrapolated_predictor: true,
        body_axes: true,
        linear_solver: match sim.newton.linear_solver {
            scene::LinearSolverKind::Direct => LinearSolver::Direct,
            scene::LinearSolverKind::Iterative => LinearSolver::Iterative {
                tolerance: sim.newton.linear_tolerance,
            },
        },
        // chosen by the system's size (docs/runtime.md "Many bodies: the block-sparse solve")
        system_solve: crate::integrator::SystemSolve::Auto,
        broyden_updates: sim.newton.broyden_updates,
    }
}

/// Removes the joint rows that depend on others (docs/theory.md §14.6); an inconsistent loop is
/// refused at the joint concerned.
fn redundant_rows(
    scene: &Scene,
    system: &mut System,
) -> Result<crate::joint::redundancy::Redundancy, RuntimeError> {
    crate::joint::redundancy::remove_dependent_rows(system).map_err(|e| {
        match e.joint().and_then(|j| scene.joints.get(j)) {
            Some(j) => at(scene, &j.name.span, e),
            None => RuntimeError::System(e.to_string()),
        }
    })
}

/// Refuses explicit RK4 when the step exceeds its stability limit 2√2/ω_max for the highest
/// frequency of the bodies at the initial state (RK4 would amplify that mode every step).
fn rk4_step_check(scene: &Scene, system: &System) -> Result<(), RuntimeError> {
    let (q, v) = system.initial_state();
    let h = scene.simulation.step;
    if let Some((omega, b)) = Rk4::highest_frequency(system, 0.0, &q, &v) {
        let limit = Rk4::STABILITY_LIMIT / omega;
        if h > limit {
            return Err(RuntimeError::System(format!(
                "{}: [simulation] step = {h:e} s is beyond the stability limit of integrator \"rk4\": \
                 body '{}' has its highest frequency at {:.4e} Hz (ω = {omega:.4e} rad/s), so rk4 needs \
                 step ≤ 2√2/ω = {limit:.3e} s; use a smaller step, fewer modes, or \
                 integrator = \"generalized-alpha\" (implicit, with rho_inf < 1 to damp unresolved modes)",
                scene.path().display(),
                system.bodies()[b].name(),
                omega / (2.0 * std::f64::consts::PI),
            )));
        }
    }
    Ok(())
}
