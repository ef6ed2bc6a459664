//! The static stress state of the unit load cases under the reference conditions of the mode
//! basis (docs/theory.md §13.11): nodes clamped (`--fix`, or the interface nodes of a
//! Craig–Bampton basis), or a free body under inertia relief (free-free basis).

use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};

use crate::assembly::FeMatrices;
use crate::modes::static_::{
    inertia_relief, rigid_modes, solve_supported, support_321, StaticError,
};
use crate::reduced::{apply_mass, apply_stiffness};

/// Relieved loads with ‖f_e‖ at or below this fraction of ‖f‖ are self-cancelling (a uniform
/// acceleration of a free body): their stress state is zero.
pub const RELIEVED_ZERO: f64 = 1e-12;

/// Reference conditions of the static solves.
#[derive(Debug, Clone, PartialEq)]
pub enum Support {
    /// These nodes held at zero displacement; `what` says which (for the file and summary).
    Clamped {
        /// What is clamped, in words (`node set 'left'`, `the interface nodes of 'hub'`).
        what: String,
        /// Sorted node indices.
        nodes: Vec<u32>,
    },
    /// A free body: inertia relief against the six rigid motions, displacement M̄-orthogonal
    /// to them (the conditions of a free-free basis).
    Free,
}

impl Support {
    /// The reference conditions in words, as stored in the body file.
    pub fn describe(&self) -> String {
        match self {
            Support::Clamped { what, .. } => format!("clamped: {what}"),
            Support::Free => {
                "free: inertia relief, displacement mass-orthogonal to the rigid motions"
                    .to_string()
            }
        }
    }
}

/// Static displacements u_c (3n × 12, m per unit load factor) of the load columns `loads`
/// (3n × 12, N) under `support`, and the largest relative residual ‖K̄u − f‖/‖f‖ (on the free
/// DOFs; relieved loads for a free body).
pub fn static_states(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    support: &Support,
    loads: MatRef<'_, f64>,
) -> Result<(Mat<f64>, f64), StaticError> {
    match support {
        Support::Clamped { nodes: fixed, .. } => {
            let dofs: Vec<usize> = fixed
                .iter()
                .flat_map(|&i| (0..3).map(move |d| 3 * i as usize + d))
                .collect();
            let u = solve_supported(&fe.stiffness, &dofs, loads)?;
            let mut free_loads = loads.to_owned();
            for &d in &dofs {
                for c in 0..free_loads.ncols() {
                    free_loads[(d, c)] = 0.0;
                }
            }
            let mut res = apply_stiffness(&fe.stiffness, u.as_ref()) - &free_loads;
            for &d in &dofs {
                for c in 0..res.ncols() {
                    res[(d, c)] = 0.0; // reactions
                }
            }
            Ok((u, worst_residual(res.as_ref(), free_loads.as_ref())))
        }
        Support::Free => free_states(fe, nodes, loads),
    }
}

fn free_states(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    loads: MatRef<'_, f64>,
) -> Result<(Mat<f64>, f64), StaticError> {
    let rigid = rigid_modes(&fe.mass_scalar, nodes);
    let mut relieved = inertia_relief(&fe.mass_scalar, rigid.as_ref(), loads);
    for c in 0..relieved.ncols() {
        if relieved.col(c).norm_l2() <= RELIEVED_ZERO * loads.col(c).norm_l2() {
            relieved.col_mut(c).fill(0.0);
        }
    }
    let mut u = solve_supported(&fe.stiffness, &support_321(nodes)?, relieved.as_ref())?;
    for _ in 0..2 {
        u = without_rigid(&fe.mass_scalar, rigid.as_ref(), u);
    }
    let res = apply_stiffness(&fe.stiffness, u.as_ref()) - &relieved;
    let residual = worst_residual(res.as_ref(), relieved.as_ref());
    if residual.is_nan() || residual > crate::modes::static_::RESIDUAL_LIMIT {
        return Err(StaticError::NotEquilibrated { residual });
    }
    Ok((u, residual))
}

/// `u − R(RᵀM̄u)` for M̄-orthonormal rigid modes `r`.
fn without_rigid(m_s: &SparseColMat<usize, f64>, r: MatRef<'_, f64>, u: Mat<f64>) -> Mat<f64> {
    let mu = apply_mass(m_s, u.as_ref());
    let coef = r.transpose() * &mu;
    &u - r * &coef
}

/// max over columns of ‖res‖/‖f‖ (columns with f = 0 skipped).
fn worst_residual(res: MatRef<'_, f64>, f: MatRef<'_, f64>) -> f64 {
    (0..f.ncols())
        .filter(|&c| f.col(c).norm_l2() > 0.0)
        .map(|c| res.col(c).norm_l2() / f.col(c).norm_l2())
        .fold(0.0, f64::max)
}
