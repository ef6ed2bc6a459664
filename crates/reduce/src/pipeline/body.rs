//! Conversion of the pipeline's results into the plain-data body file of `flexbody_io`.

use faer::sparse::SparseColMat;
use faer::Mat;
use flexbody_io::body::{
    BodyMesh, BodyMeta, Csr, FeMatrices as FeData, FfrfInvariantsData, GcmsData, InterfaceData,
    InterfaceKind as IoKind, LumpedFfrfData, MassKind, ModeBasis, ReducedMatrices, RegionMaterial,
    StressModes as StressData, StressRecovery,
};
use flexbody_io::{topology, Mesh};

use crate::assembly::FeMatrices;
use crate::interface::{Interface, InterfaceKind};
use crate::invariants::FfrfInvariants;
use crate::material::Materials;
use crate::modes::gcms::GcmsBasis;
use crate::modes::stress::{RecoveryOperators, StressModes};

use super::basis::Basis;
use super::{LumpedFfrf, UNNAMED_REGION};

/// Row-major copy of a dense matrix.
pub fn row_major(a: &Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(a.nrows() * a.ncols());
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            v.push(a[(i, j)]);
        }
    }
    v
}

/// CSR form of a symmetric sparse matrix stored with both triangles (CSC of A = CSR of Aᵀ = CSR of A).
pub fn symmetric_csr(a: &SparseColMat<usize, f64>) -> Csr {
    assert_eq!(a.nrows(), a.ncols(), "symmetric_csr: matrix must be square");
    let s = a.symbolic();
    Csr {
        nrows: a.nrows(),
        ncols: a.ncols(),
        indptr: s.col_ptr().to_vec(),
        indices: s.row_idx().to_vec(),
        data: a.val().to_vec(),
    }
}

/// `/mesh` from the mesh: nodes, tags, drawing surface, connectivity per kind, node sets.
pub fn body_mesh(mesh: &Mesh) -> BodyMesh {
    let mut elements: Vec<(flexbody_io::ElementKind, Vec<u32>)> = Vec::new();
    for block in &mesh.volumes {
        match elements.iter_mut().find(|(k, _)| *k == block.kind) {
            Some((_, conn)) => conn.extend_from_slice(&block.connectivity),
            None => elements.push((block.kind, block.connectivity.clone())),
        }
    }
    BodyMesh {
        nodes: mesh.nodes.clone(),
        node_tags: mesh.node_tags.clone(),
        surface: topology::boundary_faces(mesh),
        elements,
        node_sets: mesh.node_sets.clone(),
    }
}

/// `/material/<region>` for every region of the mesh.
pub fn materials(mesh: &Mesh, mats: &Materials) -> Vec<RegionMaterial> {
    mesh.region_names()
        .into_iter()
        .map(|region| {
            let mat = mats.for_region(&region);
            RegionMaterial {
                // A volume in no physical group has the region name "" in the mesh.
                region: if region.is_empty() {
                    UNNAMED_REGION.to_string()
                } else {
                    region
                },
                youngs_modulus: mat.youngs_modulus,
                poisson_ratio: mat.poisson_ratio,
                density: mat.density,
            }
        })
        .collect()
}

/// `/interfaces/<name>`.
pub fn interface(i: &Interface, weight_rule: &str) -> InterfaceData {
    InterfaceData {
        name: i.name.clone(),
        kind: match i.kind {
            InterfaceKind::Rbe2 => IoKind::Rbe2,
            InterfaceKind::Rbe3 => IoKind::Rbe3,
        },
        nodes: i.nodes.clone(),
        weights: i.weights.clone(),
        reference_point: i.reference_point,
        area: i.area,
        weight_rule: weight_rule.to_string(),
    }
}

/// `/modes` from a basis.
pub fn modes(basis: &Basis, fixed_node_set: Option<String>) -> ModeBasis {
    let freqs: Vec<f64> = basis
        .eigenvalues
        .iter()
        .map(|&l| super::basis::hz(l))
        .collect();
    ModeBasis {
        n_dofs: basis.vectors.nrows(),
        n_modes: basis.vectors.ncols(),
        basis: row_major(&basis.vectors),
        eigenvalues: basis.eigenvalues.clone(),
        frequencies_hz: freqs,
        residuals: basis.residuals.clone(),
        table: basis.table.clone(),
        basis_kind: basis.kind,
        fixed_node_set,
        rigid_modes_removed: basis.rigid_removed,
        craig_bampton: basis.craig_bampton.clone(),
        factor_precision: basis
            .stats
            .as_ref()
            .and_then(|s| s.factor_precision)
            .map(|p| p.name().to_string()),
    }
}

/// `/reduced` from Ψᵀ M̄ Ψ and Ψᵀ K̄ Ψ.
pub fn reduced(m_red: &Mat<f64>, k_red: &Mat<f64>) -> ReducedMatrices {
    ReducedMatrices {
        m: m_red.nrows(),
        mass: row_major(m_red),
        stiffness: row_major(k_red),
        damping: None,
    }
}

/// `/invariants/ffrf_lumped` from the lumped invariants, their nodal masses and rule.
pub fn ffrf_lumped(lumped: &LumpedFfrf) -> LumpedFfrfData {
    LumpedFfrfData {
        lumping: lumped.lumping.name().to_string(),
        nodal_masses: lumped.masses.clone(),
        invariants: ffrf(&lumped.invariants),
    }
}

/// `/invariants/ffrf` from the computed invariants (frame origin = coordinate origin of the nodes).
pub fn ffrf(inv: &FfrfInvariants) -> FfrfInvariantsData {
    let m = inv.n_modes();
    let flat3 = |a: &[[f64; 3]; 3]| a.iter().flatten().copied().collect::<Vec<f64>>();
    let mut x_psi = Vec::with_capacity(9 * m);
    let mut psi_psi = Vec::with_capacity(9 * m * m);
    for a in 0..3 {
        for b in 0..3 {
            let xb = inv.x_psi.block(a, b);
            x_psi.extend((0..m).map(|l| xb[(0, l)]));
        }
    }
    for a in 0..3 {
        for b in 0..3 {
            let pb = inv.psi_psi.block(a, b);
            for k in 0..m {
                psi_psi.extend((0..m).map(|l| pb[(k, l)]));
            }
        }
    }
    FfrfInvariantsData {
        m,
        mass: inv.mass,
        first_moment: inv.first_moment.to_vec(),
        second_moment: flat3(&inv.second_moment),
        inertia: flat3(&inv.inertia),
        phit_psi: row_major(&inv.phit_psi),
        x_psi,
        psi_psi,
        frame_origin: [0.0; 3],
    }
}

/// `/invariants/gcms` from the GCMS basis.
pub fn gcms(g: &GcmsBasis, dependence_tol: f64) -> GcmsData {
    GcmsData {
        n_nodes: g.fields.nrows(),
        n_fields: g.fields.ncols(),
        fields: row_major(&g.fields),
        field_names: g.field_names.clone(),
        mass: row_major(&g.mass),
        stiffness: row_major(&g.stiffness),
        gravity: g.gravity.clone(),
        reference_node: g.reference_node,
        length_scale: g.length_scale,
        cond_before: g.cond_before,
        cond_after: g.cond_after,
        removed_fields: g.removed_fields as u32,
        dependence_tol,
    }
}

/// `/stress_recovery`: the operators S and E.
pub fn stress_recovery(ops: &RecoveryOperators) -> StressRecovery {
    StressRecovery {
        stress: ops.stress.clone(),
        strain: ops.strain.clone(),
        averaging: AVERAGING.into(),
    }
}

/// `@averaging` of `/stress` and `/stress_recovery`.
const AVERAGING: &str =
    "volume-weighted nodal average of element values at the node, per material region";

/// `/stress`.
pub fn stress(s: &StressModes) -> StressData {
    StressData {
        n_nodes: s.n_nodes,
        n_modes: s.n_modes,
        data: s.data.clone(),
        averaging: AVERAGING.into(),
    }
}

/// `/fe`: M_s and K̄ as CSR.
pub fn fe(fe: &FeMatrices, kind: crate::external::MassKind) -> FeData {
    FeData {
        mass_scalar: symmetric_csr(&fe.mass_scalar),
        stiffness: symmetric_csr(&fe.stiffness),
        mass_kind: match kind {
            crate::external::MassKind::Consistent => MassKind::Consistent,
            crate::external::MassKind::Lumped => MassKind::Lumped,
        },
    }
}

/// Provenance attributes.
pub fn meta(
    source_sha256: &str,
    source_name: String,
    uses: Vec<String>,
    mass_kind: crate::external::MassKind,
    added: &[crate::external::AddedMass],
) -> BodyMeta {
    BodyMeta {
        created_by: format!("flexbody-reduce {}", env!("CARGO_PKG_VERSION")),
        source_sha256: source_sha256.to_string(),
        source_name,
        uses,
        mass_kind: Some(mass_kind.name().to_string()),
        added_masses: added
            .iter()
            .map(|a| format!("{}:{}", a.target, a.mass))
            .collect(),
    }
}

/// The modal geometric stiffness in the body file's form (`/geometric_stiffness`).
pub fn geometric(
    g: &crate::geometric::GeometricStiffness,
) -> flexbody_io::body::GeometricStiffnessData {
    flexbody_io::body::GeometricStiffnessData {
        n_modes: g.n_modes,
        matrices: g.matrices.clone(),
        support: g.support.clone(),
        static_residual: g.residual,
    }
}

/// The full-order geometric stiffness in the body file's form (`/geometric_stiffness_nodal`).
pub fn geometric_nodal(
    g: &crate::geometric::NodalGeometricStiffness,
) -> flexbody_io::body::NodalGeometricStiffness {
    flexbody_io::body::NodalGeometricStiffness {
        matrices: g.matrices.clone(),
        support: g.support.clone(),
        static_residual: g.residual,
    }
}
