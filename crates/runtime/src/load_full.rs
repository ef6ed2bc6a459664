//! Loading full-order (ACF, linear FEM, nonlinear) and GCMS bodies from body files: the nodes,
//! the interfaces and `/fe` (M_s, K̄), `/nonlinear` or `/invariants/gcms`.

use std::path::Path;

use flexbody_io::body::BodyReader;
use nalgebra::Vector3;

use crate::error::RuntimeError;
use crate::formulation::registry::{rayleigh_damping, BodyInput};
use crate::formulation::{
    AcfBody, AcfData, CorotatedBody, Formulation, FormulationKind, GcmsBody, GcmsBodyData,
    InitialState, InterfaceNodes, RayleighDamping, SvkElements,
};

/// What to take from a body file for an ACF or linear-FEM body.
#[derive(Debug, Clone, PartialEq)]
pub struct FullRequest {
    /// Initial pose and velocity (modal coordinates must be empty).
    pub initial: InitialState,
    /// Co-rotated Rayleigh damping α M̄ + β K̄, or none.
    pub damping: Option<RayleighDamping>,
}

/// What to take from a body file for a GCMS body.
#[derive(Debug, Clone, PartialEq)]
pub struct GcmsRequest {
    /// Initial pose and velocity (modal coordinates must be empty).
    pub initial: InitialState,
    /// Co-rotated Rayleigh damping α M_G + β K_G, or none.
    pub damping: Option<RayleighDamping>,
}

fn nodes_and_interfaces(
    r: &BodyReader,
) -> Result<(Vec<Vector3<f64>>, Vec<InterfaceNodes>), RuntimeError> {
    let n = r.node_count()?;
    let all: Vec<u32> = (0..n as u32).collect();
    let nodes = r
        .node_coordinates(&all)?
        .into_iter()
        .map(Vector3::from)
        .collect();
    let interfaces = r
        .interfaces()?
        .into_iter()
        .map(|i| InterfaceNodes {
            name: i.name,
            nodes: i.nodes.iter().map(|&k| k as usize).collect(),
            weights: i.weights,
        })
        .collect();
    Ok((nodes, interfaces))
}

fn full_data(
    path: &Path,
    name: &str,
    damping: Option<RayleighDamping>,
    formulation: &str,
) -> Result<AcfData, RuntimeError> {
    let r = BodyReader::open(path)?;
    let Some(fe) = r.fe()? else {
        // name everything the formulation needs that the file lacks, and the --for that writes it
        let lacks = if formulation == "nonlinear" && r.nonlinear()?.is_none() {
            "/fe matrices (M_s, K̄) and no /nonlinear element tables"
        } else {
            "/fe matrices (M_s, K̄)"
        };
        return Err(RuntimeError::Body {
            body: name.to_string(),
            what: format!(
                "{} has no {lacks} for formulation {formulation} (a file from `reduce --for ffrf` alone has none); make it with `reduce … --for {formulation}`",
                path.display()
            ),
        });
    };
    let (nodes, interfaces) = nodes_and_interfaces(&r)?;
    Ok(AcfData {
        nodes,
        mass_scalar: fe.mass_scalar,
        stiffness: fe.stiffness,
        damping,
        interfaces,
    })
}

/// An ACF body `name` from the body file `path` (needs `/fe`: `reduce … --for acf`).
pub fn load_acf_body(path: &Path, name: &str, req: &FullRequest) -> Result<AcfBody, RuntimeError> {
    let data = full_data(path, name, req.damping, "acf")?;
    CorotatedBody::acf(name, &data, &req.initial)
}

/// The linear-FEM body (frame off) `name` from the body file `path` (needs `/fe`).
pub fn load_linear_body(
    path: &Path,
    name: &str,
    req: &FullRequest,
) -> Result<AcfBody, RuntimeError> {
    let data = full_data(path, name, req.damping, "linear")?;
    CorotatedBody::linear_fem(name, &data, &req.initial)
}

/// A GCMS body `name` from the body file `path` (needs `/invariants/gcms`: `reduce … --for
/// gcms`). Reads the whole field matrix S (n×s) for node and interface markers.
pub fn load_gcms_body(
    path: &Path,
    name: &str,
    req: &GcmsRequest,
) -> Result<GcmsBody, RuntimeError> {
    let r = BodyReader::open(path)?;
    let gcms = r.gcms()?.ok_or_else(|| RuntimeError::Body {
        body: name.to_string(),
        what: format!(
            "{} has no /invariants/gcms; make it with `reduce … --for gcms`",
            path.display()
        ),
    })?;
    let (nodes, interfaces) = nodes_and_interfaces(&r)?;
    let data = GcmsBodyData {
        nodes,
        gcms,
        damping: req.damping,
        interfaces,
    };
    CorotatedBody::gcms(name, &data, &req.initial)
}

/// The request of a scene's full-order entry for formulation `kind`.
fn full_request(input: &BodyInput, kind: FormulationKind) -> Result<FullRequest, RuntimeError> {
    Ok(FullRequest {
        initial: input.initial.clone(),
        damping: rayleigh_damping(input.full(kind)?),
    })
}

/// Constructor of `acf` (formulation/registry.rs).
pub(crate) fn build_acf(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let req = full_request(input, FormulationKind::Acf)?;
    let path = &input.full(FormulationKind::Acf)?.file.value;
    Ok(Box::new(load_acf_body(path, input.name, &req)?))
}

/// Constructor of `linear` (formulation/registry.rs).
pub(crate) fn build_linear(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let req = full_request(input, FormulationKind::Linear)?;
    let path = &input.full(FormulationKind::Linear)?.file.value;
    Ok(Box::new(load_linear_body(path, input.name, &req)?))
}

/// The geometrically nonlinear body (total-Lagrangian SVK, docs/theory.md §10.2) `name` from
/// the body file `path` (needs `/fe` and `/nonlinear`: `reduce … --for nonlinear`). Damping
/// is refused: this version has no objective viscous law for it.
pub fn load_nonlinear_body(
    path: &Path,
    name: &str,
    req: &FullRequest,
) -> Result<AcfBody, RuntimeError> {
    let bad = |what: String| RuntimeError::Body {
        body: name.to_string(),
        what,
    };
    if req.damping.is_some() {
        return Err(bad(
            "formulation nonlinear takes no `damping` (Rayleigh damping on absolute nodal coordinates would damp rigid motion, and a viscous SVK law is not implemented): remove the key".into(),
        ));
    }
    let data = full_data(path, name, None, "nonlinear")?;
    let r = BodyReader::open(path)?;
    let tables = r.nonlinear()?.ok_or_else(|| {
        bad(format!(
            "{} has no /nonlinear element tables for formulation nonlinear; make it with `reduce … --for nonlinear`",
            path.display()
        ))
    })?;
    let elements = SvkElements::new(&tables, data.nodes.len())
        .map_err(|e| bad(format!("{}: {e}", path.display())))?;
    CorotatedBody::nonlinear(name, &data, elements, &req.initial)
}

/// Constructor of `nonlinear` (formulation/registry.rs).
pub(crate) fn build_nonlinear(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let req = full_request(input, FormulationKind::Nonlinear)?;
    let path = &input.full(FormulationKind::Nonlinear)?.file.value;
    Ok(Box::new(load_nonlinear_body(path, input.name, &req)?))
}

/// Constructor of `gcms` (formulation/registry.rs).
pub(crate) fn build_gcms(input: &BodyInput) -> Result<Box<dyn Formulation>, RuntimeError> {
    let f = input.full(FormulationKind::Gcms)?;
    let req = GcmsRequest {
        initial: input.initial.clone(),
        damping: rayleigh_damping(f),
    };
    Ok(Box::new(load_gcms_body(&f.file.value, input.name, &req)?))
}
