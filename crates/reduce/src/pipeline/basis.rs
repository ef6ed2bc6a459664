//! The local mode basis of a reduction: free-free or clamped eigenmodes, or Craig–Bampton modes,
//! as one uniform result for storage and the summary.

use faer::Mat;
use flexbody_io::body::{
    BasisKind, CraigBamptonColumns, ModeRow, RawColumn, RAW_FIXED_INTERFACE, RAW_STATIC,
};

use crate::assembly::FeMatrices;
use crate::eigen::{clamped_modes, free_free_modes, EigenOptions, EigenStats};
use crate::interface::{Interface, InterfaceKind};
use crate::modes::craig_bampton::{craig_bampton, CbBasis, CbOptions, CbOrigin};
use crate::modes::static_::{AugmentedBasis, AugmentedOrigin, WRENCH_DOFS};
use crate::reduced::{apply_mass, apply_stiffness};

use super::{labels, ReduceError};

/// The residual figure of the summary, computed on eigen columns only: the columns that solve
/// an eigenproblem K̄φ = λM̄φ (free-free, clamped, or fixed-interface normal modes).
#[derive(Debug, Clone)]
pub struct EigenResidual {
    /// Largest relative residual over those columns; `None` when the basis has none.
    pub max: Option<f64>,
    /// Which columns and which problem, e.g. `16 fixed-interface normal modes, K̄φ = λM̄φ with
    /// the interfaces fixed (RBE2 nodes clamped, RBE3 mean motions zero)`.
    pub what: String,
    /// What the other stored columns are when they are not eigenvectors of the full problem.
    pub note: Option<String>,
}

/// Matrix of M̄-norm shares as a plain `Vec` (row-major), for the body file.
fn row_major(a: &Mat<f64>) -> Vec<f64> {
    super::body::row_major(a)
}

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
    /// ΨᵀM̄Ψ and ΨᵀK̄Ψ (m × m) when the basis computation formed them already (Craig–Bampton:
    /// from the products of its raw columns, docs/theory.md §13.17); `None`: formed from Ψ.
    pub reduced: Option<(Mat<f64>, Mat<f64>)>,
    /// Lines for the summary table (cluster extension, conditioning, …).
    pub notes: Vec<String>,
    /// The summary's residual figure (eigen columns only).
    pub eigen_residual: EigenResidual,
    /// What a Craig–Bampton basis is made of (`/modes/craig_bampton`).
    pub craig_bampton: Option<CraigBamptonColumns>,
    /// What the stored columns are, for the summary's "built from" line, e.g. `the 22 stored
    /// Craig–Bampton columns (orthonormalised static and fixed-interface modes)`.
    pub description: String,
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
    let what = if fixed.is_some() {
        "clamped"
    } else {
        "free-free"
    };
    let table = modes
        .eigenvalues
        .iter()
        .enumerate()
        .map(|(j, &l)| ModeRow {
            kind: "elastic".to_string(),
            interface: None,
            dof: None,
            freq_hz: hz(l),
            label: Some(labels::eigenmode(what, j)),
        })
        .collect();
    let count = modes.eigenvalues.len();
    let problem = match fixed {
        Some((name, _)) => format!("K̄φ = λM̄φ with node set '{name}' clamped"),
        None => "K̄φ = λM̄φ".to_string(),
    };
    Ok(Basis {
        eigen_residual: EigenResidual {
            max: max_of(&modes.residuals),
            what: format!("{count} {what} eigenmodes, {problem}"),
            note: None,
        },
        craig_bampton: None,
        description: format!("the {count} {what} eigenmodes"),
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
        reduced: None,
        notes,
    })
}

/// Craig–Bampton basis on `interfaces` with `n_normal` fixed-interface modes, orthonormalised.
/// Each column is a mixture after orthonormalisation; its table row names the dominant original
/// column: `constraint` (static mode of an interface DOF) or `fixed-interface` (normal mode), and
/// its label the reduced mode with its frequency and its largest raw-column shares.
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
    let columns = cb_columns(&cb, interfaces, opts.keep_all_static);
    let raw_labels: Vec<String> = columns.raw.iter().map(|r| r.label.clone()).collect();
    let table = cb
        .table
        .iter()
        .enumerate()
        .map(|(j, c)| {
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
                label: Some(labels::mixture(
                    j,
                    c.frequency_hz,
                    &cb.participation,
                    &raw_labels,
                )),
            }
        })
        .collect();
    let residuals = cb.residuals.clone();
    let notes = vec![format!(
        "{} static + {} normal modes, cond(normalised Gram) {:.2e} before orthonormalisation, {} dependent removed",
        cb.n_static,
        cb.normal_eigenvalues.len(),
        cb.cond_before,
        cb.removed_dependent
    )];
    let m = cb.vectors.ncols();
    let n_fixed = cb.normal_eigenvalues.len();
    let eigen_residual = EigenResidual {
        max: max_of(&cb.normal_residuals),
        what: if n_fixed == 0 {
            "no eigen columns: no fixed-interface normal modes were asked for".to_string()
        } else {
            format!(
                "{n_fixed} fixed-interface normal modes, K̄φ = λM̄φ with {}",
                fixed_interfaces(interfaces)
            )
        },
        note: Some(format!(
            "the {m} stored columns solve the reduced problem (ΨᵀK̄Ψ)v = λ(ΨᵀM̄Ψ)v, not the full one: their full-problem residuals (/modes/residuals) are not small, by construction"
        )),
    };
    Ok(Basis {
        rigid_removed: cb.rigid_eigenvalues.len() as u32,
        kind: BasisKind::CraigBampton,
        vectors: cb.vectors,
        eigenvalues: cb.eigenvalues,
        residuals,
        table,
        stats: cb.eigen_stats,
        reduced: Some((cb.reduced_mass, cb.reduced_stiffness)),
        notes,
        eigen_residual,
        craig_bampton: Some(columns),
        description: format!(
            "the {m} stored Craig–Bampton columns (orthonormalised static and fixed-interface modes)"
        ),
    })
}

/// `/modes/craig_bampton` of a Craig–Bampton basis.
fn cb_columns(
    cb: &CbBasis,
    interfaces: &[Interface],
    keep_all_static: bool,
) -> CraigBamptonColumns {
    let raw = cb
        .raw_origins
        .iter()
        .map(|o| {
            let label = labels::cb_raw(o, interfaces);
            match *o {
                CbOrigin::Static { interface, dof } => RawColumn {
                    kind: RAW_STATIC.into(),
                    interface: Some(interfaces[interface].name.clone()),
                    dof: Some(dof as i32),
                    label,
                },
                CbOrigin::Normal { .. } => RawColumn {
                    kind: RAW_FIXED_INTERFACE.into(),
                    interface: None,
                    dof: None,
                    label,
                },
            }
        })
        .collect();
    CraigBamptonColumns {
        raw,
        fixed_interface_frequencies_hz: cb.normal_eigenvalues.iter().map(|&l| hz(l)).collect(),
        fixed_interface_eigenvalues: cb.normal_eigenvalues.clone(),
        fixed_interface_residuals: cb.normal_residuals.clone(),
        coefficients: row_major(&cb.coefficients),
        participation: row_major(&cb.participation),
        frame_interface: (!keep_all_static).then(|| interfaces[0].name.clone()),
    }
}

/// `interface 'left' clamped (rbe2), the mean motion of 'right' held (rbe3)`.
fn fixed_interfaces(interfaces: &[Interface]) -> String {
    interfaces
        .iter()
        .map(|i| match i.kind {
            InterfaceKind::Rbe2 => format!("the nodes of '{}' clamped (rbe2)", i.name),
            InterfaceKind::Rbe3 => format!("the mean motion of '{}' held (rbe3)", i.name),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn max_of(values: &[f64]) -> Option<f64> {
    values.iter().copied().reduce(f64::max)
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
    let raw_labels: Vec<String> = aug.raw_origins.iter().map(labels::augmented_raw).collect();
    let table = aug
        .kinds
        .iter()
        .zip(&aug.eigenvalues)
        .enumerate()
        .map(|(j, (c, &l))| {
            let label = Some(labels::mixture(j, hz(l), &aug.participation, &raw_labels));
            match &c.origin {
                AugmentedOrigin::Eigen { .. } => ModeRow {
                    kind: "elastic".into(),
                    interface: None,
                    dof: None,
                    freq_hz: hz(l),
                    label,
                },
                AugmentedOrigin::Residual { node_set, dof } => ModeRow {
                    kind: "static".into(),
                    interface: Some(node_set.clone()),
                    dof: Some(*dof as i32),
                    freq_hz: hz(l),
                    label,
                },
            }
        })
        .collect();
    let mut notes = eigen.notes;
    let n_static = aug
        .kinds
        .iter()
        .filter(|c| matches!(c.origin, AugmentedOrigin::Residual { .. }))
        .count();
    notes.push(format!(
        "{n_static} residual (static) modes added ({}; M̄-orthogonal to the rigid motions and the free-free eigenmodes), {} already in the span, {} dependent removed",
        WRENCH_DOFS.join(" "),
        aug.dropped_in_span.len(),
        aug.removed_dependent
    ));
    let residuals = residuals(fe, &aug.vectors, &aug.eigenvalues);
    let eigen_cols: Vec<f64> = aug
        .kinds
        .iter()
        .zip(&residuals)
        .filter(|(c, _)| matches!(c.origin, AugmentedOrigin::Eigen { .. }))
        .map(|(_, &r)| r)
        .collect();
    let m = aug.vectors.ncols();
    let eigen_residual = EigenResidual {
        max: max_of(&eigen_cols),
        what: format!(
            "{} columns led by a free-free eigenmode, K̄φ = λM̄φ",
            eigen_cols.len()
        ),
        note: Some(format!(
            "the {} columns led by a residual mode are not eigenvectors of K̄φ = λM̄φ (their residuals are in /modes/residuals)",
            m - eigen_cols.len()
        )),
    };
    Ok(Basis {
        eigen_residual,
        craig_bampton: None,
        description: format!(
            "the {m} stored columns (free-free eigenmodes and residual modes, orthonormalised)"
        ),
        vectors: aug.vectors,
        eigenvalues: aug.eigenvalues,
        residuals,
        table,
        kind: eigen.kind,
        rigid_removed: eigen.rigid_removed,
        stats: eigen.stats,
        reduced: None,
        notes,
    })
}
