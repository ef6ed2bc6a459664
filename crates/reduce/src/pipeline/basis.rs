//! The local mode basis of a reduction: free-free or clamped eigenmodes, or Craig–Bampton modes,
//! as one uniform result for storage and the summary.

use faer::Mat;
use flexbody_io::body::{BasisKind, ModeRow};

use crate::assembly::FeMatrices;
use crate::eigen::{clamped_modes, free_free_modes, EigenOptions, EigenStats};
use crate::interface::Interface;
use crate::modes::craig_bampton::{craig_bampton, CbOptions, CbOrigin};
use crate::modes::static_::{AugmentedBasis, AugmentedOrigin, WRENCH_DOFS};
use crate::reduced::{apply_mass, apply_stiffness};

use super::ReduceError;

/// A mode basis ready to be stored: columns M̄-orthonormal, one table row each.
#[derive(Debug, Clone)]
pub struct Basis {
    /// Ψ, 3n×m, interleaved DOFs, M̄-orthonormal (1/√kg).
    pub vectors: Mat<f64>,
    /// λ = ω² per column (rad²/s²): eigenvalues, or Rayleigh quotients of non-eigenmodes.
    pub eigenvalues: Vec<f64>,
    /// ‖K̄ψ − λM̄ψ‖ / ‖K̄ψ‖ per column against the full FE problem.
    pub residuals: Vec<f64>,
    /// What each column is.
    pub table: Vec<ModeRow>,
    /// What the basis is.
    pub kind: BasisKind,
    /// Rigid-body modes detected and removed.
    pub rigid_removed: u32,
    /// Eigen-solver statistics of the (main) eigen solve, if one ran.
    pub stats: Option<EigenStats>,
    /// Lines for the summary table (cluster extension, conditioning, …).
    pub notes: Vec<String>,
}

/// Frequency f = √λ / 2π (Hz); 0 for λ ≤ 0.
pub fn hz(lambda: f64) -> f64 {
    lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Free-free (or, with `fixed`, clamped) eigenmodes.
pub fn eigen_basis(
    fe: &FeMatrices,
    fixed: Option<(&str, &[u32])>,
    opts: &EigenOptions,
    mesh_name: &str,
) -> Result<Basis, ReduceError> {
    let modes = match fixed {
        Some((_, nodes)) => clamped_modes(&fe.stiffness, &fe.mass_scalar, nodes, opts),
        None => free_free_modes(&fe.stiffness, &fe.mass_scalar, opts),
    }
    .map_err(|source| ReduceError::Eigen {
        mesh: mesh_name.to_string(),
        source,
    })?;
    let mut notes = Vec::new();
    if modes.extended_for_cluster > 0 {
        notes.push(format!(
            "+{} mode(s) kept so that a degenerate cluster is not split at the cut",
            modes.extended_for_cluster
        ));
    }
    let table = modes
        .eigenvalues
        .iter()
        .map(|&l| ModeRow {
            kind: "elastic".to_string(),
            interface: None,
            dof: None,
            freq_hz: hz(l),
        })
        .collect();
    Ok(Basis {
        rigid_removed: if fixed.is_some() {
            0
        } else {
            modes.rigid_eigenvalues.len() as u32
        },
        kind: if fixed.is_some() {
            BasisKind::Clamped
        } else {
            BasisKind::FreeFree
        },
        residuals: modes.residuals.clone(),
        eigenvalues: modes.eigenvalues.clone(),
        vectors: modes.vectors,
        table,
        stats: Some(modes.stats),
        notes,
    })
}

/// Craig–Bampton basis on `interfaces` with `n_normal` fixed-interface modes, orthonormalised.
/// Each column is a mixture after orthonormalisation; its table row names the dominant original
/// column: `constraint` (static mode of an interface DOF) or `fixed-interface` (normal mode).
pub fn cb_basis(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
    mesh_name: &str,
) -> Result<Basis, ReduceError> {
    let cb = craig_bampton(fe, nodes, interfaces, n_normal, opts).map_err(|source| {
        ReduceError::CraigBampton {
            mesh: mesh_name.to_string(),
            source,
        }
    })?;
    let table = cb
        .table
        .iter()
        .map(|c| {
            let (kind, interface, dof) = match c.origin {
                CbOrigin::Static { interface, dof } => (
                    "constraint",
                    Some(interfaces[interface].name.clone()),
                    Some(dof as i32),
                ),
                CbOrigin::Normal { .. } => ("fixed-interface", None, None),
            };
            ModeRow {
                kind: kind.to_string(),
                interface,
                dof,
                freq_hz: c.frequency_hz,
            }
        })
        .collect();
    let residuals = residuals(fe, &cb.vectors, &cb.eigenvalues);
    let notes = vec![format!(
        "{} static + {} normal modes, cond(normalised Gram) {:.2e} before orthonormalisation, {} dependent removed",
        cb.n_static,
        cb.normal_eigenvalues.len(),
        cb.cond_before,
        cb.removed_dependent
    )];
    Ok(Basis {
        rigid_removed: cb.rigid_eigenvalues.len() as u32,
        kind: BasisKind::CraigBampton,
        vectors: cb.vectors,
        eigenvalues: cb.eigenvalues,
        residuals,
        table,
        stats: None,
        notes,
    })
}

/// ‖K̄ψ − λM̄ψ‖ / ‖K̄ψ‖ per column (against the full FE problem).
pub fn residuals(fe: &FeMatrices, psi: &Mat<f64>, lambda: &[f64]) -> Vec<f64> {
    let kp = apply_stiffness(&fe.stiffness, psi.as_ref());
    let mp = apply_mass(&fe.mass_scalar, psi.as_ref());
    (0..psi.ncols())
        .map(|j| {
            let (mut r2, mut k2) = (0.0, 0.0);
            for i in 0..psi.nrows() {
                let r = kp[(i, j)] - lambda[j] * mp[(i, j)];
                r2 += r * r;
                k2 += kp[(i, j)] * kp[(i, j)];
            }
            if k2 > 0.0 {
                (r2 / k2).sqrt()
            } else {
                r2.sqrt()
            }
        })
        .collect()
}

/// A free-free basis augmented with residual (static) modes of node sets, orthonormalised.
/// Table kinds: `elastic` for columns dominated by an eigenmode, `static` (with node set and
/// wrench component 0..6 = fx fy fz mx my mz) for those dominated by a residual mode.
pub fn from_augmented(
    fe: &FeMatrices,
    eigen: Basis,
    aug: AugmentedBasis,
) -> Result<Basis, ReduceError> {
    let table = aug
        .kinds
        .iter()
        .zip(&aug.eigenvalues)
        .map(|(c, &l)| match &c.origin {
            AugmentedOrigin::Eigen { .. } => ModeRow {
                kind: "elastic".into(),
                interface: None,
                dof: None,
                freq_hz: hz(l),
            },
            AugmentedOrigin::Residual { node_set, dof } => ModeRow {
                kind: "static".into(),
                interface: Some(node_set.clone()),
                dof: Some(*dof as i32),
                freq_hz: hz(l),
            },
        })
        .collect();
    let mut notes = eigen.notes;
    let n_static = aug
        .kinds
        .iter()
        .filter(|c| matches!(c.origin, AugmentedOrigin::Residual { .. }))
        .count();
    notes.push(format!(
        "{n_static} residual (static) modes added ({}), {} already in the span, {} dependent removed",
        WRENCH_DOFS.join(" "),
        aug.dropped_in_span.len(),
        aug.removed_dependent
    ));
    let residuals = residuals(fe, &aug.vectors, &aug.eigenvalues);
    Ok(Basis {
        vectors: aug.vectors,
        eigenvalues: aug.eigenvalues,
        residuals,
        table,
        kind: eigen.kind,
        rigid_removed: eigen.rigid_removed,
        stats: eigen.stats,
        notes,
    })
}
