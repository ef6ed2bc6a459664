//! ACF body (docs/theory.md §8 and §8.2, the improved variant): absolute nodal displacements q = c
//! (3n), r = x̄ + c, constant sparse mass M̄ = M_s ⊗ I₃, no quadratic velocity terms, and the exact
//! co-rotated elastic force Pᵀ K̄ c̄_f with the mass-weighted best-fit (Buckens) frame of the
//! kernel ([`super::corotated`]): triplet i = node i, weights w_i = Σ_j (M_s)_ij (x̄_j − x_c),
//! τ_i = 1, ρ_i = m_i / m. The same type with the frame off is small-displacement linear FEM
//! (`kind() == "linear"`, force −A₀K̄A₀ᵀ (c − c₀), linearised about the initial pose,
//! docs/theory.md §10.1), the negative control at large rotation.
//!
//! Body frame = the mesh coordinates (`/mesh/nodes`): a frame marker at s sits at
//! r0 + A s with r0 = r_c − A x_c; the initial pose places node i at r₀ + A₀ x̄_i.

use std::sync::Arc;

use flexbody_io::body::Csr;
use nalgebra::Vector3;

use super::corotated::CorotatedParts;
use super::corotated::{
    BlockMatrix, CorotatedBody, InterfaceNodes, NodeMap, RayleighDamping, ScalarMatrix,
    TripletModel,
};
use super::nonlinear::SvkElements;
use super::{FormulationKind, InitialState, Storage};
use crate::error::RuntimeError;

/// An ACF (or linear-FEM) body: a [`CorotatedBody`] over the mesh nodes.
pub type AcfBody = CorotatedBody;

/// Full-order data of a body: nodes, M_s and K̄ (as in the body file's `/fe`).
#[derive(Debug, Clone, PartialEq)]
pub struct AcfData {
    /// Reference node positions x̄ \[m\] (rows of `/mesh/nodes`).
    pub nodes: Vec<Vector3<f64>>,
    /// Scalar mass matrix M_s (n×n) \[kg\].
    pub mass_scalar: Csr,
    /// Stiffness K̄ (3n×3n, interleaved) \[N/m\] of the unsupported body.
    pub stiffness: Csr,
    /// Co-rotated Rayleigh damping, or none.
    pub damping: Option<RayleighDamping>,
    /// Interfaces for interface markers.
    pub interfaces: Vec<InterfaceNodes>,
}

impl CorotatedBody {
    /// An ACF body (`kind` "acf", sparse storage) named `name` at the initial pose.
    pub fn acf(
        name: &str,
        data: &AcfData,
        initial: &InitialState,
    ) -> Result<CorotatedBody, RuntimeError> {
        full_order(name, data, initial, FormulationKind::Acf, None)
    }

    /// The small-displacement linear FEM body (`kind` "linear") linearised about its initial
    /// pose (A₀, c₀): elastic force −A₀K̄A₀ᵀ (c − c₀), markers with the linearised best-fit
    /// rotation about that pose (docs/theory.md §10.1).
    pub fn linear_fem(
        name: &str,
        data: &AcfData,
        initial: &InitialState,
    ) -> Result<CorotatedBody, RuntimeError> {
        full_order(name, data, initial, FormulationKind::Linear, None)
    }

    /// The geometrically nonlinear body (`kind` "nonlinear", docs/theory.md §10.2): the same
    /// nodal coordinates, mass and polar-frame markers as ACF, with the total-Lagrangian SVK
    /// elastic force of `elements` and its exact tangent.
    pub fn nonlinear(
        name: &str,
        data: &AcfData,
        elements: SvkElements,
        initial: &InitialState,
    ) -> Result<CorotatedBody, RuntimeError> {
        if elements.n_nodes() != data.nodes.len() {
            return Err(RuntimeError::Body {
                body: name.to_string(),
                what: format!(
                    "the nonlinear element tables are for {} nodes, the mesh has {}; the body file is inconsistent (re-run `reduce … --for nonlinear`)",
                    elements.n_nodes(),
                    data.nodes.len()
                ),
            });
        }
        let kind = FormulationKind::Nonlinear;
        full_order(name, data, initial, kind, Some(Arc::new(elements)))
    }
}

fn full_order(
    name: &str,
    data: &AcfData,
    initial: &InitialState,
    kind: FormulationKind,
    nonlinear: Option<Arc<SvkElements>>,
) -> Result<CorotatedBody, RuntimeError> {
    let frame_on = kind != FormulationKind::Linear;
    let bad = |what: String| RuntimeError::Body {
        body: name.to_string(),
        what,
    };
    let n = data.nodes.len();
    let mass = ScalarMatrix::from_csr(&data.mass_scalar, "the scalar mass matrix").map_err(bad)?;
    let stiffness = BlockMatrix::from_csr(&data.stiffness, "the stiffness matrix").map_err(bad)?;
    if mass.dim() != n || stiffness.dim() != n {
        return Err(bad(format!(
            "{n} nodes, but M_s is {0}×{0} and K̄ {1}×{1}; the body file is inconsistent (re-run `reduce … --for acf`)",
            mass.dim(),
            3 * stiffness.dim()
        )));
    }
    let row_sums = mass.row_sums();
    let total_mass: f64 = row_sums.iter().sum();
    if !(total_mass > 0.0 && total_mass.is_finite()) {
        return Err(bad(format!("total mass {total_mass} is not positive")));
    }
    let centre: Vec<f64> = row_sums.iter().map(|m| m / total_mass).collect();
    let x_c = data
        .nodes
        .iter()
        .zip(&centre)
        .fold(Vector3::zeros(), |s, (x, w)| s + x * *w);
    let flat: Vec<f64> = data.nodes.iter().flat_map(|x| x.iter().copied()).collect();
    let mut mx = vec![0.0; 3 * n];
    mass.apply3(&flat, 1.0, &mut mx);
    let weights = (0..n)
        .map(|i| Vector3::new(mx[3 * i], mx[3 * i + 1], mx[3 * i + 2]) - x_c * row_sums[i])
        .collect();
    let model = TripletModel::new(data.nodes.clone(), weights, vec![1.0; n], centre);
    let parts = CorotatedParts {
        name: name.to_string(),
        kind,
        storage: Storage::Sparse,
        frame_on,
        model,
        mass,
        stiffness,
        damping: data.damping,
        total_mass,
        node_map: NodeMap::Nodes,
        node_positions: data.nodes.clone(),
        interfaces: data.interfaces.clone(),
        nonlinear,
    };
    CorotatedBody::assemble(parts, initial)
}
