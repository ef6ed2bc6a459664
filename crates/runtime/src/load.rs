//! Loading reduced bodies from body files: only `/invariants/ffrf`, `/reduced` and, for markers,
//! the rows of the nodes they use (never the whole mode basis).

use std::path::{Path, PathBuf};

use flexbody_io::body::{BodyReader, GeometricStiffnessData};
use nalgebra::{DMatrix, Matrix3, Vector3};

use crate::error::RuntimeError;
use crate::formulation::registry::{modal_damping, BodyInput};
use crate::formulation::{
    AccelerationStiffening, CentrifugalStiffening, FfrfBody, FfrfData, Formulation,
    FormulationKind, InitialState, InterfaceMarkerData, MarkerSource, ModalDamping, ReducedInertia,
};
use flexbody_io::scene::{GeometricCases, RigidMass};

/// Marker data read on demand from a body file.
pub struct FileMarkers {
    path: PathBuf,
    modes: usize,
    frame_origin: Vector3<f64>,
}

impl FileMarkers {
    fn reader(&self) -> Result<BodyReader, String> {
        BodyReader::open(&self.path).map_err(|e| e.to_string())
    }
}

impl MarkerSource for FileMarkers {
    fn node(&self, index: usize) -> Result<(Vector3<f64>, DMatrix<f64>), String> {
        let r = self.reader()?;
        let idx = u32::try_from(index).map_err(|_| format!("node #{index} is out of range"))?;
        let x = r.node_coordinates(&[idx]).map_err(|e| e.to_string())?[0];
        let rows = r.mode_rows(&[idx], self.modes).map_err(|e| e.to_string())?;
        Ok((
            Vector3::from(x) - self.frame_origin,
            DMatrix::from_row_slice(3, self.modes, &rows),
        ))
    }

    fn nodes(&self, indices: &[usize]) -> Result<Vec<crate::formulation::NodeRows>, String> {
        let r = self.reader()?;
        let idx = indices
            .iter()
            .map(|&i| u32::try_from(i).map_err(|_| format!("node #{i} is out of range")))
            .collect::<Result<Vec<u32>, String>>()?;
        let xs = r.node_coordinates(&idx).map_err(|e| e.to_string())?;
        let rows = r.mode_rows(&idx, self.modes).map_err(|e| e.to_string())?;
        let k = 3 * self.modes;
        Ok(xs
            .iter()
            .enumerate()
            .map(|(n, x)| {
                let block = &rows[n * k..(n + 1) * k];
                (
                    Vector3::from(*x) - self.frame_origin,
                    DMatrix::from_row_slice(3, self.modes, block),
                )
            })
            .collect())
    }

    fn interface(&self, name: &str) -> Result<InterfaceMarkerData, String> {
        let r = self.reader()?;
        let names = r.interface_names().map_err(|e| e.to_string())?;
        if !names.iter().any(|n| n == name) {
            return Err(format!(
                "'{name}' is neither a named marker nor an interface of {}; interfaces: {}",
                self.path.display(),
                if names.is_empty() {
                    "none (reduce with --interface NAME)".to_string()
                } else {
                    names.join(", ")
                }
            ));
        }
        let data = r.interface(name).map_err(|e| e.to_string())?;
        let m = self.modes;
        let s = Vector3::from(data.reference_point) - self.frame_origin;
        let xs = r.node_coordinates(&data.nodes).map_err(|e| e.to_string())?;
        let rows = r.mode_rows(&data.nodes, m).map_err(|e| e.to_string())?;
        let mut trans = DMatrix::zeros(3, m);
        let mut b: DMatrix<f64> = DMatrix::zeros(3, m);
        let mut offsets = Vec::with_capacity(xs.len());
        for (i, (x, w)) in xs.iter().zip(&data.weights).enumerate() {
            let psi = DMatrix::from_row_slice(3, m, &rows[3 * i * m..3 * (i + 1) * m]);
            let d = Vector3::from(*x) - self.frame_origin - s;
            trans += &psi * *w;
            let dt = crate::rotation::skew(&d);
            b += dt * &psi * *w;
            offsets.push((d, *w));
        }
        let rot = if b.iter().all(|x| *x == 0.0) {
            DMatrix::zeros(3, m)
        } else {
            let inv = crate::marker::interface_fit_inverse(name, offsets)?;
            DMatrix::from_fn(3, m, |i, j| (0..3).map(|l| inv[(i, l)] * b[(l, j)]).sum())
        };
        Ok(InterfaceMarkerData {
            point: s,
            translation_modes: trans,
            rotation_modes: rot,
        })
    }
}

/// What to take from a body file for a reduced FFRF body.
#[derive(Debug, Clone, PartialEq)]
pub struct FfrfRequest {
    /// Number of leading modes to use (`None` = all).
    pub modes: Option<usize>,
    /// Damping of the modal coordinates.
    pub damping: ModalDamping,
    /// Initial state.
    pub initial: InitialState,
}

/// Which FFRF invariants of a body file a reduced FFRF body evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InvariantSet {
    /// `/invariants/ffrf`: the consistent mass M_s (docs/theory.md §6.2; formulation `ffrf`).
    Consistent,
    /// `/invariants/ffrf_lumped`: a lumped (diagonal) mass, the same modes
    /// (docs/theory.md §7.1; formulation `ffrf-lumped`).
    Lumped,
}

/// A reduced FFRF body `name` from the body file `path` with its consistent invariants; reads
/// the invariants and the reduced stiffness only. Errors name the file and say what to do.
pub fn load_ffrf_body(
    path: &Path,
    name: &str,
    req: &FfrfRequest,
) -> Result<FfrfBody, RuntimeError> {
    load_ffrf_body_with(path, name, req, InvariantSet::Consistent)
}

/// [`load_ffrf_body`] with the invariants `set`: with [`InvariantSet::Lumped`] the body
/// evaluates the lumped-mass Grams, including their modal mass Ψᵀ M_L Ψ (not the identity:
/// the modes are M̄-orthonormal), with the same modal stiffness (docs/theory.md §7.2).
pub fn load_ffrf_body_with(
    path: &Path,
    name: &str,
    req: &FfrfRequest,
    set: InvariantSet,
) -> Result<FfrfBody, RuntimeError> {
    let r = BodyReader::open(path)?;
    let bad = |what: String| RuntimeError::Body {
        body: name.to_string(),
        what,
    };
    let inv = match set {
        InvariantSet::Consistent => r.ffrf_invariants()?.ok_or_else(|| {
            bad(format!(
                "{} has no /invariants/ffrf; make it with `reduce … --for ffrf`",
                path.display()
            ))
        })?,
        InvariantSet::Lumped => r.ffrf_lumped()?.map(|l| l.invariants).ok_or_else(|| {
            bad(format!(
                "{} has no /invariants/ffrf_lumped (formulation \"ffrf-lumped\"); make it with \
                 `reduce … --for ffrf-lumped` (add `ffrf` to keep the consistent invariants too: \
                 `--for ffrf,ffrf-lumped`; lumping rule `--lumping hrz|row-sum`)",
                path.display()
            ))
        })?,
    };
    let reduced = r.reduced()?.ok_or_else(|| {
        bad(format!(
            "{} has no /reduced stiffness; make it with `reduce … --for ffrf`",
            path.display()
        ))
    })?;
    let m = inv.m;
    let k = req.modes.unwrap_or(m);
    if k > m {
        return Err(bad(format!(
            "modes = {k}, but {} has {m} modes; use modes ≤ {m} or {}",
            path.display(),
            more_modes_hint(&r, k, m)
        )));
    }
    let stiffness = DMatrix::from_fn(k, k, |i, j| {
        0.5 * (reduced.stiffness[i * m + j] + reduced.stiffness[j * m + i])
    });
    let data = FfrfData {
        inertia: ReducedInertia::from_data(&inv, k),
        stiffness,
        damping: req.damping.clone(),
    };
    let source = FileMarkers {
        path: path.to_path_buf(),
        modes: k,
        frame_origin: Vector3::from(inv.frame_origin),
    };
    let mut body = FfrfBody::new(name, data, &req.initial, Some(Box::new(source)))?;
    if set == InvariantSet::Lumped && k > 0 {
        body.set_kind(FormulationKind::FfrfLumped);
    }
    Ok(body)
}

/// What to tell `reduce` so that the file holds `k` stored columns instead of its `m`.
///
/// `--modes N` counts the normal modes only: a Craig–Bampton file also stores the static modes
/// of its interfaces (six per interface whose static modes are kept), and a free-free basis
/// augmented by `--static-modes` the residual modes of its load sets. So a Craig–Bampton file
/// with N fixed-interface modes and m columns needs `--modes N + (k − m)`, not `--modes k`.
/// Reads the mode table (error path only).
fn more_modes_hint(r: &BodyReader, k: usize, m: usize) -> String {
    let Ok(Some(modes)) = r.modes() else {
        return format!("reduce with --modes {k}");
    };
    if let Some(cb) = &modes.craig_bampton {
        let normal = cb.fixed_interface_eigenvalues.len();
        let extra = m.saturating_sub(normal);
        return format!(
            "reduce with --modes {} (its {m} columns are {extra} interface static modes and \
             {normal} fixed-interface modes; --modes counts the fixed-interface modes)",
            normal + (k - m)
        );
    }
    let augmented = modes.table.iter().any(|row| {
        row.kind == "static"
            || row
                .label
                .as_deref()
                .is_some_and(|l| l.starts_with("reduced mode"))
    });
    if augmented {
        format!(
            "reduce with {} more --modes (its {m} columns are eigenmodes plus the residual \
             modes of --static-modes; --modes counts the eigenmodes)",
            k - m
        )
    } else {
        format!("reduce with --modes {k}")
    }
}

/// A rigid body `name` from the body file `path`: the mass properties of its invariants with
/// no modes, and the file's nodes and interfaces as rigid marker frames (each at its reference
/// position in the body frame, docs/theory.md §12), so node and interface markers of a
/// flexible body keep working when it is switched to rigid.
pub fn load_rigid_body(
    path: &Path,
    name: &str,
    initial: &InitialState,
) -> Result<FfrfBody, RuntimeError> {
    let inv = ffrf_invariants(path)?;
    let ri = ReducedInertia::from_data(&inv, 0);
    let (m, c, i) = (ri.mass, ri.first_moment / ri.mass, ri.inertia_about_com());
    let source = FileMarkers {
        path: path.to_path_buf(),
        modes: 0,
        frame_origin: Vector3::from(inv.frame_origin),
    };
    crate::formulation::rigid_body_with_source(name, m, c, i, initial, Some(Box::new(source)))
}

/// Rigid-body mass properties from a body file's invariants: (mass \[kg\], centre of mass in the
/// body frame \[m\], inertia about the centre of mass \[kg·m²\]).
pub fn rigid_properties(path: &Path) -> Result<(f64, Vector3<f64>, Matrix3<f64>), RuntimeError> {
    let ri = ReducedInertia::from_data(&ffrf_invariants(path)?, 0);
    Ok((ri.mass, ri.first_moment / ri.mass, ri.inertia_about_com()))
}

/// The number of modes m of the body file `path`'s FFRF invariants (what an ffrf body without
/// `modes` uses).
pub fn ffrf_mode_count(path: &Path) -> Result<usize, RuntimeError> {
    Ok(ffrf_invariants(path)?.m)
}

/// The `/invariants/ffrf` of the body file `path`, or an error saying how to write them.
fn ffrf_invariants(path: &Path) -> Result<flexbody_io::body::FfrfInvariantsData, RuntimeError> {
    BodyReader::open(path)?.ffrf_invariants()?.ok_or_else(|| {
        RuntimeError::System(format!(
            "{} has no /invariants/ffrf to take mass properties from; make it with `reduce … --for ffrf`",
            path.display()
        ))
    })
}

/// The request of a scene's modal entry for formulation `kind`: its `modes` and damping, and
/// the initial state of [`BodyInput::initial`] (pose, velocity and the scene's
/// `initial_modal_coordinates`); an error if the entry is not modal. A new modal formulation's
/// constructor reads its body file with this request (as `ffrf`, `ffrf-lumped` and `fncf` do).
pub fn modal_request(
    input: &BodyInput,
    kind: FormulationKind,
) -> Result<FfrfRequest, RuntimeError> {
    let f = input.modal(kind)?;
    Ok(FfrfRequest {
        modes: f.modes.as_ref().map(|m| m.value),
        damping: modal_damping(f.damping.as_ref().map(|d| &d.value)),
        initial: input.initial.clone(),
    })
}

/// The body file `path`'s `/geometric_stiffness` for `body`; refused with what to do when the
/// file has none.
fn geometric_data(path: &Path, body: &FfrfBody) -> Result<GeometricStiffnessData, RuntimeError> {
    BodyReader::open(path)?
        .geometric_stiffness()?
        .ok_or_else(|| RuntimeError::Body {
            body: body.name().to_string(),
            what: format!(
                "`geometric_stiffness` is set, but {} has no /geometric_stiffness: make it with \
                 `reduce … --geometric-stiffness`, or drop the key",
                path.display()
            ),
        })
}

/// Switches on the centrifugal geometric stiffening of `body` (docs/theory.md §6.5) from the
/// body file `path`'s `/geometric_stiffness`, cut to the body's modes; refused with what to do
/// when the file has none.
pub fn enable_geometric_stiffness(path: &Path, body: &mut FfrfBody) -> Result<(), RuntimeError> {
    let data = geometric_data(path, body)?;
    let term = CentrifugalStiffening::from_data(&data, body.inertia().n_modes())
        .map_err(|what| body_error(body, what))?;
    body.set_geometric_stiffness(Some(term));
    Ok(())
}

/// Switches on the geometric stiffening of `body` by its frame's angular and translational
/// accelerations and gravity (docs/theory.md §6.6) from the body file `path`'s
/// `/geometric_stiffness`, cut to the body's modes; refused as
/// [`enable_geometric_stiffness`].
pub fn enable_acceleration_stiffness(path: &Path, body: &mut FfrfBody) -> Result<(), RuntimeError> {
    let data = geometric_data(path, body)?;
    let term = AccelerationStiffening::from_data(&data, body.inertia().n_modes())
        .map_err(|what| body_error(body, what))?;
    body.set_acceleration_stiffness(Some(term));
    Ok(())
}

fn body_error(body: &FfrfBody, what: String) -> RuntimeError {
    RuntimeError::Body {
        body: body.name().to_string(),
        what,
    }
}

/// A modal body of `set` from the scene entry, with the geometric stiffening when asked.
fn build_modal(
    input: &BodyInput,
    kind: FormulationKind,
    set: InvariantSet,
) -> Result<Box<dyn Formulation>, RuntimeError> {
    let req = modal_request(input, kind)?;
    let entry = input.modal(kind)?;
    let path = &entry.file.value;
    let mut body = load_ffrf_body_with(path, input.name, &req, set)?;
    if let Some(rates) = &entry.initial_modal_velocities {
        body.set_initial_modal_velocities(&rates.value)?;
    }
    let cases = entry
        .geometric_stiffness
        .as_ref()
        .map_or(GeometricCases::Off, |g| g.value);
    if cases.centrifugal() {
        enable_geometric_stiffness(path, &mut body)?;
    }
    if cases.accelerations() {
        enable_acceleration_stiffness(path, &mut body)?;
    }
    Ok(Box::new(body))
}

/// Constructor of `ffrf` (formulation/registry.rs): the consistent invariants.
pub(crate) fn build_ffrf(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    build_modal(input, FormulationKind::Ffrf, InvariantSet::Consistent)
}

/// Constructor of `ffrf-lumped` (formulation/registry.rs): the lumped-mass invariants.
pub(crate) fn build_ffrf_lumped(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    build_modal(input, FormulationKind::FfrfLumped, InvariantSet::Lumped)
}

/// Constructor of `rigid` (formulation/registry.rs): given mass properties or a body file's.
pub(crate) fn build_rigid(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    Ok(match input.rigid(FormulationKind::Rigid)? {
        RigidMass::Given(p) => Box::new(crate::formulation::rigid_body(
            input.name,
            p.mass,
            Vector3::from(p.com),
            Matrix3::from_fn(|i, j| p.inertia[i][j]),
            &input.initial,
        )?),
        RigidMass::FromFile(f) => Box::new(load_rigid_body(&f.value, input.name, &input.initial)?),
    })
}
