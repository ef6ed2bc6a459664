//! Geometric (stress) stiffening of a reduced body by its inertial loads
//! (docs/theory.md §13.11): twelve unit load cases — the six centrifugal combinations ωᵢωⱼ,
//! the three angular accelerations αₖ and the three translational accelerations aₖ (frame
//! acceleration minus gravity) — are each solved for the static stress state of the body under
//! the reference conditions of its basis, the element geometric stiffness of that stress is
//! formed (crate::element::geometric) and projected on the mode basis: k × k per case. The
//! runtime combines them with the current load factors (docs/theory.md §6.5).
//!
//! Phases, one module each: [`loads`] (the unit inertial load vectors), [`support`] (the
//! static solve under the basis's reference conditions), [`project`] (element geometric
//! stiffness of each stress state, projected on the basis), [`nodal`] (the same assembled
//! full-order, for `ffrf-full`, docs/theory.md §5.7).

pub mod loads;
pub mod nodal;
pub mod project;
pub mod support;

use faer::{Mat, MatRef};
use flexbody_io::body::Csr;
use flexbody_io::Mesh;

use crate::assembly::FeMatrices;
use crate::element::JacobianError;
use crate::material::Materials;
use crate::modes::static_::StaticError;

pub use loads::{unit_accelerations, unit_loads, CASES, N_CASES};
pub use nodal::assemble_nodal;
pub use project::project_on_basis;
pub use support::{static_states, Support};

/// The projected geometric stiffness of every unit load case.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricStiffness {
    /// Number of modes m.
    pub n_modes: usize,
    /// One m × m row-major symmetric matrix per case of [`CASES`] (N/m per unit load factor:
    /// per (rad/s)², rad/s² or m/s²).
    pub matrices: Vec<Vec<f64>>,
    /// The reference conditions of the static solves, in words.
    pub support: String,
    /// Largest relative residual ‖K̄u − f‖/‖f‖ of the static solves (free DOFs).
    pub residual: f64,
}

/// The full-order geometric stiffness of every unit load case (for `ffrf-full`).
#[derive(Debug, Clone, PartialEq)]
pub struct NodalGeometricStiffness {
    /// One scalar n × n symmetric CSR matrix H_c per case of [`CASES`] (N/m per unit load
    /// factor); the case's stiffness on the 3n interleaved DOFs is H_c ⊗ I₃.
    pub matrices: Vec<Csr>,
    /// The reference conditions of the static solves, in words.
    pub support: String,
    /// Largest relative residual ‖K̄u − f‖/‖f‖ of the static solves (free DOFs).
    pub residual: f64,
}

/// The static displacement states of the twelve unit load cases under `support` (3n × 12, m
/// per unit load factor) and the largest relative residual of their solves.
pub struct UnitStates {
    /// The displacements, one column per case of [`CASES`].
    pub states: Mat<f64>,
    /// The reference conditions, in words.
    pub support: String,
    /// Largest relative residual of the static solves.
    pub residual: f64,
}

/// Why the geometric stiffness could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum GeometricError {
    /// The static solve of a load case failed.
    #[error("static stress state of the unit inertial loads: {0}")]
    Static(#[from] StaticError),
    /// A volume block is not a solid element kind.
    #[error("region '{region}' holds {kind} elements, which are not solid elements; the geometric stiffness needs solid elements (tet4, tet10, hex8, hex20, hex27, wedge6, wedge15)")]
    UnsupportedKind {
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
    },
    /// An element has a bad Jacobian.
    #[error("element {tag} ({kind}) in region '{region}': {source}")]
    BadElement {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// The Jacobian problem.
        source: Box<JacobianError>,
    },
    /// Shapes of the basis and mesh disagree.
    #[error("shape mismatch: the basis has {rows} rows, the mesh {n_nodes} nodes (3n = {} rows expected)", 3 * n_nodes)]
    Shape {
        /// Basis rows.
        rows: usize,
        /// Mesh nodes.
        n_nodes: usize,
    },
}

/// The geometric stiffness of the unit inertial load cases of `mesh` (its assembled matrices
/// `fe`, its `materials`) under the reference conditions `support`, projected on `basis`
/// (3n × m, interleaved DOFs, the body file's modes).
pub fn geometric_stiffness(
    fe: &FeMatrices,
    mesh: &Mesh,
    materials: &Materials,
    support: &Support,
    basis: MatRef<'_, f64>,
) -> Result<GeometricStiffness, GeometricError> {
    basis_rows(mesh, basis)?;
    let states = unit_states(fe, mesh, support)?;
    projected(mesh, materials, &states, basis)
}

/// The mesh's node count n, or the shape error if `basis` does not have 3n rows (checked before
/// the static solves, so a wrong basis costs nothing).
fn basis_rows(mesh: &Mesh, basis: MatRef<'_, f64>) -> Result<usize, GeometricError> {
    let n = mesh.node_count();
    if basis.nrows() != 3 * n {
        return Err(GeometricError::Shape {
            rows: basis.nrows(),
            n_nodes: n,
        });
    }
    Ok(n)
}

/// The static states of the unit inertial loads of `mesh` (assembled matrices `fe`) under
/// `support` (docs/theory.md §13.11).
pub fn unit_states(
    fe: &FeMatrices,
    mesh: &Mesh,
    support: &Support,
) -> Result<UnitStates, GeometricError> {
    let loads = unit_loads(&fe.mass_scalar, &mesh.nodes);
    let (states, residual) = static_states(fe, &mesh.nodes, support, loads.as_ref())?;
    Ok(UnitStates {
        states,
        support: support.describe(),
        residual,
    })
}

/// The geometric stiffness of `states` projected on `basis` (3n × m).
pub fn projected(
    mesh: &Mesh,
    materials: &Materials,
    states: &UnitStates,
    basis: MatRef<'_, f64>,
) -> Result<GeometricStiffness, GeometricError> {
    basis_rows(mesh, basis)?;
    let matrices = project_on_basis(mesh, materials, states.states.as_ref(), basis)?;
    Ok(GeometricStiffness {
        n_modes: basis.ncols(),
        matrices,
        support: states.support.clone(),
        residual: states.residual,
    })
}

/// The full-order geometric stiffness of `states` (docs/theory.md §5.7), for `ffrf-full`.
pub fn nodal(
    mesh: &Mesh,
    materials: &Materials,
    states: &UnitStates,
) -> Result<NodalGeometricStiffness, GeometricError> {
    Ok(NodalGeometricStiffness {
        matrices: assemble_nodal(mesh, materials, states.states.as_ref())?,
        support: states.support.clone(),
        residual: states.residual,
    })
}
