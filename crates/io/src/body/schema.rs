//! In-memory form of a body file (schema v1): plain Rust data, SI units, 0-based node
//! indices, interleaved DOF order `x₀ y₀ z₀ x₁ …`. See `docs/body-format.md`.

use std::collections::BTreeMap;

use crate::mesh::ElementKind;

pub use super::modes_cb::{CraigBamptonColumns, RawColumn, RAW_FIXED_INTERFACE, RAW_STATIC};
pub use super::parts_schema::{
    FfrfInvariantsData, GcmsData, InterfaceData, InterfaceKind, LumpedFfrfData, StressModes,
    KNOWN_LUMPINGS,
};

/// Value of the root attribute `format`.
pub const FORMAT_NAME: &str = "flexbody-body";
/// Major schema version this build writes and reads (root attribute `version`).
pub const FORMAT_VERSION: i64 = 1;
/// Value of the root attribute `units`: every quantity is SI.
pub const UNITS: &str = "SI";
/// Value of the root attribute `dof_order`.
pub const DOF_ORDER: &str = "interleaved xyz";

/// A whole body file. Optional parts are absent from the file when `None`.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyFile {
    /// Provenance (root attributes).
    pub meta: BodyMeta,
    /// Nodes, drawing surface, elements and node sets (`/mesh`).
    pub mesh: BodyMesh,
    /// Material of each volume region (`/material/<region>`); read back sorted by region name.
    pub materials: Vec<RegionMaterial>,
    /// Full-order FE matrices (`/fe`), kept for full-order formulations.
    pub fe: Option<FeMatrices>,
    /// Mode basis (`/modes`).
    pub modes: Option<ModeBasis>,
    /// Reduced matrices Ψᵀ M̄ Ψ, Ψᵀ K̄ Ψ (`/reduced`).
    pub reduced: Option<ReducedMatrices>,
    /// Interfaces (`/interfaces/<name>`); read back sorted by name. Empty = no group.
    pub interfaces: Vec<InterfaceData>,
    /// FFRF invariants as component Grams (`/invariants/ffrf`).
    pub ffrf_invariants: Option<FfrfInvariantsData>,
    /// FFRF invariants of a lumped mass (`/invariants/ffrf_lumped`), for `ffrf-lumped`.
    pub ffrf_lumped: Option<LumpedFfrfData>,
    /// GCMS scalar fields and constant matrices (`/invariants/gcms`).
    pub gcms: Option<GcmsData>,
    /// Nodal stress modes (`/stress`).
    pub stress: Option<StressModes>,
    /// Nodal stress- and strain-recovery operators (`/stress_recovery`).
    pub stress_recovery: Option<super::recovery::StressRecovery>,
    /// Modal geometric stiffness of the unit inertial load cases (`/geometric_stiffness`).
    pub geometric_stiffness: Option<super::geometric::GeometricStiffnessData>,
    /// Full-order geometric stiffness of the unit inertial load cases, for `ffrf-full`
    /// (`/geometric_stiffness_nodal`).
    pub geometric_stiffness_nodal: Option<super::geometric_nodal::NodalGeometricStiffness>,
    /// Element tables of the total-Lagrangian formulation `nonlinear` (`/nonlinear`).
    pub nonlinear: Option<super::nonlinear::NonlinearElements>,
}

/// Provenance of a body file (root attributes besides the fixed format markers).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BodyMeta {
    /// Program and version that wrote the file, e.g. `flexbody-reduce 0.1.0`.
    pub created_by: String,
    /// SHA-256 of the mesh file's bytes, 64 lower-case hex digits.
    pub source_sha256: String,
    /// File name of the mesh the body was made from (as given to `reduce`).
    pub source_name: String,
    /// Formulations the file was made for (root attribute `uses`, comma-separated): each one
    /// of the formulation names of [`crate::formulation::KINDS`] (or their earlier spellings), no repeats. Empty = attribute not written.
    pub uses: Vec<String>,
    /// How M_s was built: `"consistent"` or `"lumped"` (root attribute `mass_kind`); `None` =
    /// not written.
    pub mass_kind: Option<String>,
    /// Point masses added to M̄ before the reduction, as `target:kg` (node index or node set);
    /// root attribute `added_masses`, `;`-separated. Empty = none.
    pub added_masses: Vec<String>,
}

/// The mesh part of a body file. Coordinates in metres; node index = row of `nodes`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BodyMesh {
    /// Node coordinates \[m\], one row per node (`/mesh/nodes`, n×3 f64).
    pub nodes: Vec<[f64; 3]>,
    /// Original Gmsh node tag of each node (`/mesh/node_tags`, n i64).
    pub node_tags: Vec<i64>,
    /// Boundary triangles for drawing, node indices (`/mesh/surface`, t×3 u32).
    pub surface: Vec<[u32; 3]>,
    /// Volume connectivity per element kind, row-major, `kind.node_count()` node indices per
    /// element in Gmsh order (`/mesh/elements/<kind name>`, e×k u32). At most one entry per
    /// kind; read back sorted by kind ([`ElementKind`]'s order).
    pub elements: Vec<(ElementKind, Vec<u32>)>,
    /// Named node sets (interfaces, clamps): sorted node indices (`/mesh/node_sets/<name>`, u32).
    pub node_sets: BTreeMap<String, Vec<u32>>,
}

impl BodyMesh {
    /// Number of nodes n.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of DOFs 3n.
    pub fn dof_count(&self) -> usize {
        3 * self.nodes.len()
    }
}

/// Linear-elastic isotropic material of one volume region (`/material/<region>`).
#[derive(Debug, Clone, PartialEq)]
pub struct RegionMaterial {
    /// Name of the physical volume group.
    pub region: String,
    /// Young's modulus E \[Pa\].
    pub youngs_modulus: f64,
    /// Poisson's ratio ν \[-\], in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Density ρ \[kg/m³\].
    pub density: f64,
}

/// A sparse matrix in compressed sparse row form, full storage (both triangles of a
/// symmetric matrix), column indices strictly increasing within each row.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Csr {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Row pointers, length `nrows + 1`, `indptr[0] = 0`, `indptr[nrows] = nnz`.
    pub indptr: Vec<usize>,
    /// Column index of each stored entry (length nnz).
    pub indices: Vec<usize>,
    /// Value of each stored entry (length nnz), in the matrix's SI unit.
    pub data: Vec<f64>,
}

impl Csr {
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.data.len()
    }
}

/// How the scalar mass matrix was built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MassKind {
    /// Consistent mass ∫ ρ NᵀN dV.
    Consistent,
    /// Diagonal (lumped) mass.
    Lumped,
}

impl MassKind {
    /// Name stored in the `mass_kind` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            MassKind::Consistent => "consistent",
            MassKind::Lumped => "lumped",
        }
    }

    /// Inverse of [`MassKind::as_str`].
    pub fn parse(s: &str) -> Option<MassKind> {
        [MassKind::Consistent, MassKind::Lumped]
            .into_iter()
            .find(|k| k.as_str() == s)
    }
}

/// Full-order FE matrices (`/fe`).
#[derive(Debug, Clone, PartialEq)]
pub struct FeMatrices {
    /// Scalar mass matrix M_s \[kg\], n×n; the full mass is M̄ = M_s ⊗ I₃.
    pub mass_scalar: Csr,
    /// Stiffness matrix K̄ \[N/m\], 3n×3n, interleaved DOFs.
    pub stiffness: Csr,
    /// Consistent or lumped mass.
    pub mass_kind: MassKind,
}

/// What the columns of the mode basis are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BasisKind {
    /// Free-free elastic eigenmodes (rigid modes removed).
    FreeFree,
    /// Eigenmodes with the nodes of `fixed_node_set` clamped.
    Clamped,
    /// Craig–Bampton: fixed-interface normal modes and interface constraint modes.
    CraigBampton,
}

impl BasisKind {
    /// Name stored in the `basis_kind` attribute.
    pub fn as_str(self) -> &'static str {
        match self {
            BasisKind::FreeFree => "free-free",
            BasisKind::Clamped => "clamped",
            BasisKind::CraigBampton => "craig-bampton",
        }
    }

    /// Inverse of [`BasisKind::as_str`].
    pub fn parse(s: &str) -> Option<BasisKind> {
        [
            BasisKind::FreeFree,
            BasisKind::Clamped,
            BasisKind::CraigBampton,
        ]
        .into_iter()
        .find(|k| k.as_str() == s)
    }
}

/// One row of the mode table: what mode j is.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeRow {
    /// Kind of mode: `elastic` (free-free or clamped eigenmode), `fixed-interface`
    /// (Craig–Bampton normal mode), `constraint` (Craig–Bampton static mode), `static`
    /// (attachment/static correction mode). See docs/body-format.md.
    pub kind: String,
    /// Interface (node set) the mode belongs to, if any.
    pub interface: Option<String>,
    /// Interface DOF the mode belongs to (0…5 = ux uy uz rx ry rz of the interface), if any.
    pub dof: Option<i32>,
    /// Frequency \[Hz\] (eigenmodes) or Rayleigh-quotient frequency (other modes).
    pub freq_hz: f64,
    /// What the column is, in words (`/modes/table/label`), e.g. `free-free eigenmode 3` or
    /// `reduced mode 2, 310.2 Hz: 81% fixed-interface mode 1, 12% static mode of interface
    /// right, uy`; `None` when the file has no labels (written before they existed).
    pub label: Option<String>,
}

/// A mode basis Ψ (`/modes`): m columns over 3n interleaved DOFs, mass-normalised.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeBasis {
    /// Number of rows, 3n.
    pub n_dofs: usize,
    /// Number of modes m.
    pub n_modes: usize,
    /// Ψ row-major (`basis[i * n_modes + j]` = DOF i of mode j), mass-normalised
    /// (ψⱼᵀ M̄ ψⱼ = 1, units 1/√kg).
    pub basis: Vec<f64>,
    /// λⱼ = ωⱼ² \[rad²/s²\] (the Rayleigh quotient for modes that are not eigenmodes).
    pub eigenvalues: Vec<f64>,
    /// fⱼ = √λⱼ / 2π \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// Relative residual ‖Kφ − λMφ‖ / ‖Kφ‖ of each mode \[-\].
    pub residuals: Vec<f64>,
    /// One row per mode.
    pub table: Vec<ModeRow>,
    /// What the basis is.
    pub basis_kind: BasisKind,
    /// Name of the clamped node set (only for [`BasisKind::Clamped`]).
    pub fixed_node_set: Option<String>,
    /// Number of rigid-body modes detected and removed (6 for free-free, else 0).
    pub rigid_modes_removed: u32,
    /// What a Craig–Bampton basis is made of (`/modes/craig_bampton`); `None` for other bases
    /// and for files written before it existed.
    pub craig_bampton: Option<CraigBamptonColumns>,
    /// Precision of the stored Cholesky factor of K̄ − σM̄ in the eigen solve that made the
    /// eigen columns (`/modes@factor_precision`): `double`, or `single` (each solve refined in
    /// double precision). `None` when no sparse factor was made (a problem small enough to be
    /// solved densely, the SLEPc engine, the RBE3 Lanczos) and for older files.
    pub factor_precision: Option<String>,
}

impl ModeBasis {
    /// Entry Ψ\[dof, mode\].
    pub fn at(&self, dof: usize, mode: usize) -> f64 {
        self.basis[dof * self.n_modes + mode]
    }
}

/// Reduced matrices over the m modes (`/reduced`), row-major m×m.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedMatrices {
    /// Number of modes m.
    pub m: usize,
    /// Ψᵀ M̄ Ψ \[-\] (identity for mass-normalised eigenmodes).
    pub mass: Vec<f64>,
    /// Ψᵀ K̄ Ψ \[rad²/s²\] (diag ω² for eigenmodes).
    pub stiffness: Vec<f64>,
    /// Reduced damping \[1/s\], if given.
    pub damping: Option<Vec<f64>>,
}
