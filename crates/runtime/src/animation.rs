//! Animation frames of a run for ParaView: for every body its surface in global coordinates,
//! written every K-th step as `<dir>/<body>_<step:06>.vtu` and appended to the time series
//! `<dir>/<body>.pvd` (see docs/vtu.md for the files).
//!
//! A reduced FFRF body is drawn as the boundary triangles of its body file (`/mesh/surface`):
//! the nodes they use, renumbered, at r = r0 + A (x̄ + Ψ ζ), with the point fields
//! `displacement` = A Ψ ζ (elastic displacement in global axes) \[m\], `displacement_local`
//! = Ψ ζ (body axes) \[m\] and `velocity` = ṙ0 + A (w × (x̄ + Ψ ζ) + Ψ ζ̇), w = G_b θ̇ \[m/s\].
//! An `fncf` body is drawn the same way from its natural coordinates: A = [a₁ a₂ a₃] as the
//! coordinates give it, `velocity` = ṙ0 + Ȧ (x̄ + Ψ ζ) + A Ψ ζ̇ (docs/theory.md §11.1).
//! Only the k leading modes are read (only the rows of those nodes when they are few).
//! A full-order or GCMS body (`ffrf-full`, `acf`, `gcms`, `linear`) is drawn as the same
//! surface with the node positions and velocities its formulation gives
//! ([`Formulation::node_motion`]); `displacement_local` is the elastic displacement in its
//! body frame (the Buckens frame of `ffrf-full`, the mass-weighted best-fit frame of the
//! co-rotated bodies) and `displacement` that in global axes.
//!
//! A flexible body whose body file has stress data (`/stress_recovery` or the stress modes
//! `/stress`, written by `reduce … --stress-modes`) also gets the point fields `von_mises`
//! \[Pa\] and `stress` \[Pa\] (the nodal Cauchy stress in body axes, 6 components in VTK's
//! symmetric-tensor order xx yy zz xy yz xz), the values of the scene outputs `von_mises` and
//! `stress` at those nodes ([`StressProbe`] of the surface nodes, evaluated by the observer);
//! bodies without stress data get neither.
//!
//! A rigid body taken from a body file is drawn as that file's surface; a rigid body with
//! mass properties given in the scene as the box of equal mass and inertia about its centre
//! of mass (one hexahedron, principal axes).
//!
//! The observer only copies the state of every body (q and v, a few dozen numbers) to the
//! writer; the frames of modal shapes are evaluated there (`animation/modal.rs`: points ×
//! modes, in blocks of points), those of nodal shapes in the observer (their formulation
//! stays on the integration thread). The writer is a pipeline of two threads (`writer.rs`):
//! one evaluates a frame into a reused file buffer whose header and cells are encoded once
//! per body, the other writes it (one `write` call, temporary file + rename) and lists it
//! in the body's `.pvd`, which is rewritten at the first frame, then at most every 0.2 s,
//! and at the end: the `.pvd` on disk is always a valid series of complete files, lacking
//! at most the frames of the last 0.2 s if the process is killed (see docs/vtu.md).
//!

use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use flexbody_io::body::BodyReader;
use flexbody_io::scene::{BodyModel, RigidMass, Scene};
use flexbody_io::vtu::{cell_type, VtuCells, VtuError};
use nalgebra::{Matrix3, Vector3};

use crate::error::RuntimeError;
use crate::formulation::{Formulation, FormulationKind, NodeMotion, NodeMotionError};
use crate::integrator::State;
use crate::stress::StressProbe;
use crate::system::System;

mod modal;
mod writer;

use modal::ModalKernel;
use writer::{Job, Payload, Writer};

/// Errors of preparing or writing an animation; each names the body or file concerned.
#[derive(Debug, thiserror::Error)]
pub enum AnimationError {
    /// `--vtu-every` was 0.
    #[error("--vtu-every must be at least 1 (write every K-th step), got 0")]
    ZeroInterval,
    /// The output folder cannot be made.
    #[error("{}: cannot create the animation folder: {source}; check the path and that its parent is writable", path.display())]
    Folder {
        /// The folder asked for.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The scene and the system do not match (a programming error of the caller).
    #[error(
        "the scene has {scene} bodies but the system {system}; build the system from this scene"
    )]
    SceneMismatch {
        /// Bodies of the scene.
        scene: usize,
        /// Bodies of the system.
        system: usize,
    },
    /// A body file lacks what the drawing needs.
    #[error("body '{body}': {}: {what}", path.display())]
    BodyData {
        /// Body name.
        body: String,
        /// Its body file.
        path: PathBuf,
        /// What is missing and what to do.
        what: String,
    },
    /// A body file could not be read.
    #[error("body '{body}': {source}")]
    BodyFile {
        /// Body name.
        body: String,
        /// The reader's error (names the file and dataset).
        source: flexbody_io::body::BodyError,
    },
    /// A `.vtu` or `.pvd` file could not be written.
    #[error(transparent)]
    Write(#[from] VtuError),
    /// A writer thread could not be started.
    #[error("cannot start the animation writer thread: {source}; the system is out of threads or memory")]
    Thread {
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The writer thread stopped without reporting why.
    #[error("the animation writer stopped unexpectedly; frames after step {step} are missing")]
    WriterGone {
        /// Last step handed to the writer.
        step: usize,
    },
}

/// How the coordinates of a modal body carry its frame. Each modal kind picks one in
/// [`frame_coordinates`] (an exhaustive `match`: a new kind does not compile until it says).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrameCoordinates {
    /// q = [r0, θ (4), ζ]: Euler parameters (`ffrf`, `ffrf-lumped`, `rigid`).
    EulerParameters,
    /// q = [r0, a₁, a₂, a₃, ζ]: natural coordinates, A = [a₁ a₂ a₃] (`fncf`,
    /// docs/theory.md §11.1).
    Natural,
    /// q = [r0, ζ]: a frame that translates and keeps the constant orientation `rotation`
    /// (body axes → global, row-major; e.g. the scene's `orientation` through
    /// `scene::rotation_of`), for a formulation with no rotation coordinates (used by no
    /// bundled kind).
    Fixed {
        /// The constant frame orientation A, rows.
        rotation: [[f64; 3]; 3],
    },
}

/// How q carries the frame of a modal body of formulation `kind` (body `name`, body file
/// `file`). Exhaustive over the kinds: a new kind fails to compile here until it is given its
/// frame parametrisation (or is listed with the nodal kinds, drawn from
/// [`Formulation::node_motion`]).
pub fn frame_coordinates(
    name: &str,
    file: &Path,
    kind: FormulationKind,
) -> Result<FrameCoordinates, AnimationError> {
    match kind {
        FormulationKind::Ffrf | FormulationKind::FfrfLumped | FormulationKind::Rigid => {
            Ok(FrameCoordinates::EulerParameters)
        }
        FormulationKind::Fncf => Ok(FrameCoordinates::Natural),
        FormulationKind::FfrfFull
        | FormulationKind::Acf
        | FormulationKind::Gcms
        | FormulationKind::Linear
        | FormulationKind::Nonlinear => Err(AnimationError::BodyData {
            body: name.to_string(),
            path: file.to_path_buf(),
            what: format!(
                "formulation {kind} is drawn from its node motion, not as a modal shape \
                 (animation.rs `frame_coordinates`)"
            ),
        }),
    }
}

/// How the points of a drawn body move.
#[derive(Debug, Clone, PartialEq)]
pub enum ShapeMotion {
    /// Body-frame points moved by mode rows, r = r0 + A (x̄ + Ψ ζ), with q = [r0, θ, ζ]
    /// (reduced FFRF and rigid bodies) or q = [r0, a₁, a₂, a₃, ζ] (`fncf`).
    Modal {
        /// Undeformed point positions x̄ \[m\], body frame (relative to its origin).
        points: Vec<Vector3<f64>>,
        /// Mode rows of the points: 3·points × `modes`, row-major \[m per unit ζ\].
        mode_rows: Vec<f64>,
        /// Number of modal coordinates used (0 for rigid bodies).
        modes: usize,
        /// How q carries the frame.
        frame: FrameCoordinates,
    },
    /// Mesh nodes whose motion the body's formulation gives
    /// ([`Formulation::node_motion`]: `ffrf-full`, `acf`, `gcms`, `linear`).
    Nodal {
        /// Mesh node of each point (rows of `/mesh/nodes`).
        nodes: Vec<usize>,
    },
}

/// What is drawn of one body: its points, how they move, and the cells on them.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyShape {
    /// Body name (file names `<name>_<step>.vtu`, `<name>.pvd`).
    pub name: String,
    /// Index of the body in the system.
    pub body: usize,
    /// The points and how they follow the body's coordinates.
    pub motion: ShapeMotion,
    /// Cells on the points.
    pub cells: VtuCells,
}

/// One frame of one body, global: point positions and the three point fields.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFrame {
    /// Positions r \[m\], global.
    pub points: Vec<[f64; 3]>,
    /// Elastic displacement A Ψ ζ \[m\], global axes, x y z per point.
    pub displacement: Vec<f64>,
    /// Elastic displacement Ψ ζ \[m\], body axes, x y z per point.
    pub displacement_local: Vec<f64>,
    /// Point velocity \[m/s\], global, x y z per point.
    pub velocity: Vec<f64>,
}

impl BodyShape {
    /// The frame of this body for its coordinates `q` and velocities `v` (the body's slices)
    /// with `body` its formulation (used by [`ShapeMotion::Nodal`] shapes only). Errors if a
    /// nodal shape's body gives no node motion (a shape not made for this body).
    pub fn frame(
        &self,
        body: &dyn Formulation,
        q: &[f64],
        v: &[f64],
    ) -> Result<BodyFrame, NodeMotionError> {
        match &self.motion {
            ShapeMotion::Modal {
                points,
                mode_rows,
                modes,
                frame,
            } => Ok(modal_frame(points, mode_rows, *modes, *frame, q, v)),
            ShapeMotion::Nodal { nodes } => body.node_motion(q, v, nodes).map(nodal_frame),
        }
    }
}

/// The frame of body-frame points `points` with mode rows `mode_rows` (3·points × `m`)
/// at q = [r0, θ, ζ], q̇ (θ is normalised before use) or q = [r0, a₁, a₂, a₃, ζ], q̇.
fn modal_frame(
    points: &[Vector3<f64>],
    mode_rows: &[f64],
    m: usize,
    frame: FrameCoordinates,
    q: &[f64],
    v: &[f64],
) -> BodyFrame {
    let n = points.len();
    let mut out = BodyFrame {
        points: Vec::with_capacity(n),
        displacement: Vec::with_capacity(3 * n),
        displacement_local: Vec::with_capacity(3 * n),
        velocity: Vec::with_capacity(3 * n),
    };
    ModalKernel::new(points, mode_rows, m, frame).eval(q, v, |r, [d, u, vel]| {
        out.points.extend_from_slice(r);
        out.displacement.extend_from_slice(d);
        out.displacement_local.extend_from_slice(u);
        out.velocity.extend_from_slice(vel);
    });
    out
}

/// The frame of the nodes of a [`ShapeMotion::Nodal`] shape from their motion:
/// `displacement` = A u, `displacement_local` = u.
fn nodal_frame(m: NodeMotion) -> BodyFrame {
    let a = m.frame_rotation;
    BodyFrame {
        points: m.position.iter().map(|r| [r.x, r.y, r.z]).collect(),
        displacement: m
            .displacement_local
            .iter()
            .flat_map(|u| (a * u).data.0[0])
            .collect(),
        displacement_local: m
            .displacement_local
            .iter()
            .flat_map(|u| u.data.0[0])
            .collect(),
        velocity: m.velocity.iter().flat_map(|u| u.data.0[0]).collect(),
    }
}

/// The boundary triangles of `mesh` (`/mesh/surface` of body file `path`): the nodes they
/// use in order of first use, and the triangles on those renumbered points.
fn surface(
    name: &str,
    path: &Path,
    mesh: &flexbody_io::body::BodyMesh,
) -> Result<(Vec<u32>, VtuCells), AnimationError> {
    if mesh.surface.is_empty() {
        return Err(AnimationError::BodyData {
            body: name.to_string(),
            path: path.to_path_buf(),
            what: "/mesh/surface has no triangles, so there is nothing to draw".into(),
        });
    }
    let mut renumber = vec![u32::MAX; mesh.nodes.len()];
    let mut used: Vec<u32> = Vec::new();
    let mut connectivity = Vec::with_capacity(3 * mesh.surface.len());
    for tri in &mesh.surface {
        for &node in tri {
            let slot = renumber
                .get_mut(node as usize)
                .ok_or_else(|| AnimationError::BodyData {
                    body: name.to_string(),
                    path: path.to_path_buf(),
                    what: format!(
                        "/mesh/surface uses node {node}, but the mesh has {} nodes",
                        mesh.nodes.len()
                    ),
                })?;
            if *slot == u32::MAX {
                *slot = used.len() as u32;
                used.push(node);
            }
            connectivity.push(*slot);
        }
    }
    Ok((
        used,
        VtuCells::uniform(cell_type::TRIANGLE, 3, &connectivity),
    ))
}

/// The surface of body file `path` (nodes used by `/mesh/surface`, renumbered in order of
/// first use) relative to the frame origin, with the rows of the first `modes` modes, for a
/// body whose coordinates carry the frame as `frame`.
fn surface_shape(
    name: &str,
    body: usize,
    path: &Path,
    modes: usize,
    frame: FrameCoordinates,
) -> Result<BodyShape, AnimationError> {
    let file_err = |source| AnimationError::BodyFile {
        body: name.to_string(),
        source,
    };
    let reader = BodyReader::open(path).map_err(file_err)?;
    let origin = reader
        .ffrf_invariants()
        .map_err(file_err)?
        .map(|inv| Vector3::from(inv.frame_origin))
        .ok_or_else(|| AnimationError::BodyData {
            body: name.to_string(),
            path: path.to_path_buf(),
            what: "has no /invariants/ffrf (its frame origin); make it with `reduce … --for ffrf`"
                .into(),
        })?;
    let mesh = reader.mesh().map_err(file_err)?;
    let (used, cells) = surface(name, path, &mesh)?;
    let points = used
        .iter()
        .map(|&i| Vector3::from(mesh.nodes[i as usize]) - origin)
        .collect();
    let mode_rows = if modes == 0 {
        Vec::new()
    } else if 4 * used.len() > mesh.nodes.len() {
        // most nodes are on the surface: one read of the k leading columns is far faster
        // than node-by-node reads (3500 of them take ≈ 0.2 s)
        let basis = reader.leading_modes(modes).map_err(file_err)?;
        if basis.n_dofs != 3 * mesh.nodes.len() {
            return Err(AnimationError::BodyData {
                body: name.to_string(),
                path: path.to_path_buf(),
                what: format!(
                    "/modes/basis has {} rows, but the mesh has {} nodes ({} DOFs)",
                    basis.n_dofs,
                    mesh.nodes.len(),
                    3 * mesh.nodes.len()
                ),
            });
        }
        let row = 3 * modes;
        used.iter()
            .flat_map(|&i| &basis.basis[i as usize * row..(i as usize + 1) * row])
            .copied()
            .collect()
    } else {
        reader.mode_rows(&used, modes).map_err(file_err)?
    };
    Ok(BodyShape {
        name: name.to_string(),
        body,
        motion: ShapeMotion::Modal {
            points,
            mode_rows,
            modes,
            frame,
        },
        cells,
    })
}

/// The surface of body file `path` drawn at the node motion of the full-order or GCMS body
/// `formulation` (index `body`); checked once at the body's initial state.
fn nodal_shape(
    name: &str,
    body: usize,
    path: &Path,
    formulation: &dyn Formulation,
) -> Result<BodyShape, AnimationError> {
    let file_err = |source| AnimationError::BodyFile {
        body: name.to_string(),
        source,
    };
    let mesh = BodyReader::open(path)
        .and_then(|r| r.mesh())
        .map_err(file_err)?;
    let (used, cells) = surface(name, path, &mesh)?;
    let nodes: Vec<usize> = used.iter().map(|&i| i as usize).collect();
    let (q0, v0) = formulation.initial_state();
    formulation
        .node_motion(q0.as_slice(), v0.as_slice(), &nodes)
        .map_err(|e| AnimationError::BodyData {
            body: name.to_string(),
            path: path.to_path_buf(),
            what: format!(
                "the {} body cannot draw the surface of /mesh: {e}; check that the scene uses this body file",
                formulation.kind()
            ),
        })?;
    Ok(BodyShape {
        name: name.to_string(),
        body,
        motion: ShapeMotion::Nodal { nodes },
        cells,
    })
}

/// The box of mass `mass` \[kg\] with the inertia `inertia_com` \[kg·m²\] about its centre
/// `com` \[m\] (body frame): edges along the principal axes, a² = 6 (I₂ + I₃ − I₁) / m etc.
pub fn inertia_box(
    name: &str,
    body: usize,
    mass: f64,
    com: Vector3<f64>,
    inertia_com: Matrix3<f64>,
) -> BodyShape {
    let eig = ((inertia_com + inertia_com.transpose()) * 0.5).symmetric_eigen();
    let i = eig.eigenvalues;
    let edge = |k: usize| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        (6.0 * (i[a] + i[b] - i[k]) / mass).max(0.0).sqrt()
    };
    let half = Vector3::new(edge(0), edge(1), edge(2)) * 0.5;
    // VTK hexahedron: bottom face (z−) cyclic, then top face (z+) cyclic
    let corners = [
        (-1.0, -1.0, -1.0),
        (1.0, -1.0, -1.0),
        (1.0, 1.0, -1.0),
        (-1.0, 1.0, -1.0),
        (-1.0, -1.0, 1.0),
        (1.0, -1.0, 1.0),
        (1.0, 1.0, 1.0),
        (-1.0, 1.0, 1.0),
    ];
    let axes = eig.eigenvectors;
    let points = corners
        .iter()
        .map(|&(x, y, z)| com + axes * Vector3::new(x * half.x, y * half.y, z * half.z))
        .collect();
    let mut cells = VtuCells::default();
    cells.push(cell_type::HEXAHEDRON, &[0, 1, 2, 3, 4, 5, 6, 7]);
    BodyShape {
        name: name.to_string(),
        body,
        motion: ShapeMotion::Modal {
            points,
            mode_rows: Vec::new(),
            modes: 0,
            frame: FrameCoordinates::EulerParameters,
        },
        cells,
    }
}

/// The shapes of all bodies of `scene`, whose system (built from it by
/// [`crate::scene::build`]) is `system`. Reads only the surfaces and their mode rows.
pub fn body_shapes(scene: &Scene, system: &System) -> Result<Vec<BodyShape>, AnimationError> {
    if scene.bodies.len() != system.bodies().len() {
        return Err(AnimationError::SceneMismatch {
            scene: scene.bodies.len(),
            system: system.bodies().len(),
        });
    }
    let mut shapes = Vec::with_capacity(scene.bodies.len());
    for (b, body) in scene.bodies.iter().enumerate() {
        let name = &body.name.value;
        let shape = match &body.model {
            BodyModel::Ffrf(f) => {
                let formulation = system.bodies()[b].as_ref();
                let (q0, _) = formulation.initial_state();
                let modes = formulation.modal_coordinates(q0.as_slice()).len();
                let frame = frame_coordinates(name, &f.file.value, f.formulation)?;
                surface_shape(name, b, &f.file.value, modes, frame)?
            }
            BodyModel::Full(f) => nodal_shape(name, b, &f.file.value, system.bodies()[b].as_ref())?,
            BodyModel::Rigid(RigidMass::FromFile(f)) => {
                surface_shape(name, b, &f.value, 0, FrameCoordinates::EulerParameters)?
            }
            BodyModel::Rigid(RigidMass::Given(p)) => inertia_box(
                name,
                b,
                p.mass,
                Vector3::from(p.com),
                Matrix3::from_fn(|i, j| p.inertia[i][j]),
            ),
        };
        shapes.push(shape);
    }
    Ok(shapes)
}

/// The nodes of the surface drawn for `shape` (rows of `/mesh/nodes`, in point order) with
/// the stress probe of those nodes, if its body's file has stress data; `None` for rigid
/// bodies and body files without `/stress_recovery` and `/stress`.
fn surface_stress(
    scene: &Scene,
    system: &System,
    shape: &BodyShape,
) -> Result<Option<StressProbe>, AnimationError> {
    let body = &scene.bodies[shape.body];
    let path = match &body.model {
        BodyModel::Ffrf(f) => &f.file.value,
        BodyModel::Full(f) => &f.file.value,
        BodyModel::Rigid(_) => return Ok(None),
    };
    let name = &body.name.value;
    let file_err = |source| AnimationError::BodyFile {
        body: name.to_string(),
        source,
    };
    let reader = BodyReader::open(path).map_err(file_err)?;
    if !reader.has_stress_recovery() && !reader.has_stress_modes() {
        return Ok(None);
    }
    let nodes: Vec<usize> = match &shape.motion {
        ShapeMotion::Nodal { nodes } => nodes.clone(),
        ShapeMotion::Modal { .. } => {
            let mesh = reader.mesh().map_err(file_err)?;
            let (used, _) = surface(name, path, &mesh)?;
            used.into_iter().map(|i| i as usize).collect()
        }
    };
    StressProbe::plan(
        system,
        shape.body,
        path,
        &nodes,
        flexbody_io::scene::Quantity::Stress,
        flexbody_io::scene::StressPrecision::Double,
        "--vtu",
    )
    .map(Some)
    .map_err(|what| AnimationError::BodyData {
        body: name.to_string(),
        path: path.to_path_buf(),
        what,
    })
}

/// Voigt stresses `xx yy zz yz xz xy` per point reordered to VTK's symmetric-tensor order
/// `xx yy zz xy yz xz`.
fn vtk_tensor_order(voigt: &[f64]) -> Vec<f64> {
    voigt
        .chunks_exact(6)
        .flat_map(|s| [s[0], s[1], s[2], s[5], s[3], s[4]])
        .collect()
}

/// Writes the animation of a run: use [`Animation::observe`] as the observer of
/// [`crate::run::run_with`] and call [`Animation::finish`] after the run.
pub struct Animation {
    shapes: Arc<[BodyShape]>,
    /// Per shape: the stress of its drawn points, for bodies with stress data.
    stress: Vec<Option<StressProbe>>,
    every: usize,
    last_step: usize,
    jobs: Option<SyncSender<Job>>,
    writer: Option<JoinHandle<Result<usize, AnimationError>>>,
}

impl Animation {
    /// Prepares the animation of `system` (built from `scene`) into folder `dir` (created if
    /// missing), writing every `every`-th step (step 0 included). Reads the body files'
    /// surfaces and the mode rows of their nodes.
    pub fn new(
        scene: &Scene,
        system: &System,
        dir: &Path,
        every: usize,
    ) -> Result<Animation, AnimationError> {
        if every == 0 {
            return Err(AnimationError::ZeroInterval);
        }
        std::fs::create_dir_all(dir).map_err(|source| AnimationError::Folder {
            path: dir.to_path_buf(),
            source,
        })?;
        let shapes: Arc<[BodyShape]> = body_shapes(scene, system)?.into();
        let stress = shapes
            .iter()
            .map(|shape| surface_stress(scene, system, shape))
            .collect::<Result<Vec<_>, _>>()?;
        let stressed: Vec<bool> = stress.iter().map(Option::is_some).collect();
        let writer = Writer::new(dir.to_path_buf(), shapes.clone(), &stressed)?;
        // frames in flight: the integrator may run ahead of the writer, not without bound
        // (a modal frame in flight is only its body's q and v)
        let (tx, rx) = sync_channel(16 * shapes.len().max(1));
        let handle = std::thread::Builder::new()
            .name("vtu-writer".into())
            .spawn(move || writer.run(rx))
            .map_err(|source| AnimationError::Thread { source })?;
        Ok(Animation {
            shapes,
            stress,
            every,
            last_step: 0,
            jobs: Some(tx),
            writer: Some(handle),
        })
    }

    /// The shapes drawn, one per body in system order.
    pub fn shapes(&self) -> &[BodyShape] {
        &self.shapes
    }

    /// Observer of a run: at every `every`-th step hands the state of every body to the
    /// writer (which evaluates and writes the frames; nodal shapes are evaluated here, by
    /// their formulation). A writer error stops the run with that error.
    pub fn observe(
        &mut self,
        system: &System,
        state: &State,
        step: usize,
    ) -> Result<(), RuntimeError> {
        if !step.is_multiple_of(self.every) {
            return Ok(());
        }
        let (q_all, v_all) = (state.q.as_slice(), state.v.as_slice());
        for (shape, probe) in self.shapes.iter().zip(&self.stress) {
            let (q, v) = (q_all, v_all);
            let stress = probe
                .as_ref()
                .map(|p| vtk_tensor_order(&p.voigt_all(system, q, v)));
            let o = system.offset(shape.body);
            let body = &system.bodies()[shape.body];
            let n = body.n_coordinates();
            let (q, v) = (&q[o..o + n], &v[o..o + n]);
            let payload = match shape.motion {
                ShapeMotion::Modal { .. } => Payload::State {
                    q: q.to_vec(),
                    v: v.to_vec(),
                },
                ShapeMotion::Nodal { .. } => {
                    Payload::Frame(shape.frame(body.as_ref(), q, v).map_err(|e| {
                        RuntimeError::System(format!("animation of body '{}': {e}", shape.name))
                    })?)
                }
            };
            let job = Job {
                body: shape.body,
                step,
                time: state.time,
                payload,
                stress,
            };
            let sent = self.jobs.as_ref().is_some_and(|tx| tx.send(job).is_ok());
            if !sent {
                // the writer stopped: report its error
                return Err(RuntimeError::System(match self.join() {
                    Err(e) => e.to_string(),
                    Ok(_) => AnimationError::WriterGone { step }.to_string(),
                }));
            }
        }
        self.last_step = step;
        Ok(())
    }

    fn join(&mut self) -> Result<usize, AnimationError> {
        self.jobs = None;
        match self.writer.take() {
            Some(h) => h.join().unwrap_or(Err(AnimationError::WriterGone {
                step: self.last_step,
            })),
            None => Ok(0),
        }
    }

    /// Waits until every frame handed over is written; returns the number of `.vtu` files.
    pub fn finish(mut self) -> Result<usize, AnimationError> {
        self.join()
    }
}

impl Drop for Animation {
    fn drop(&mut self) {
        // an interrupted run still gets the frames already computed
        let _ = self.join();
    }
}
