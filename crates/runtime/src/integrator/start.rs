//! Consistent initial accelerations and multipliers: solve
//! `[M J̃ᵀ; J̃ 0] [q̈; λ̃] = [f; −(J̃̇ q̇)]` at the initial state.

use nalgebra::{DMatrix, DVector};

use super::dense_lu::DenseLu;
use super::linear::{bordered_dense, system_solve, Factor, SolvePath, SparseCache};
use super::{LinearSolver, State, SystemSolve};
use crate::error::RuntimeError;
use crate::system::{ConstraintSet, System};

/// Accelerations and scaled multipliers at (t, q, q̇) from the acceleration-level system
/// `[M J̃ᵀ; J̃ 0] [q̈; λ̃] = [f; −γ]`, or `None` if it is singular.
pub(crate) fn constrained_accelerations(
    system: &System,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    solver: LinearSolver,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let c = system.constraints(t, q.as_slice(), v.as_slice());
    let factor = mass_factor(system, t, q, v, &c, solver)?;
    accelerations_from(system, t, q, v, &c, &factor)
}

/// The factorised `[M J̃ᵀ; J̃ 0]` at (t, q, q̇) with the constraints `c` (the bordered sparse
/// solve when a body is stored sparsely, its S₀ blocks by `solver`; for systems of dense
/// bodies the dense LU or, from the size of `linear::plan::BLOCK_SPARSE_MIN` on, the
/// block-sparse LU).
fn mass_factor(
    system: &System,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    c: &ConstraintSet,
    solver: LinearSolver,
) -> Option<Factor> {
    // the start is one solve: the size rule alone picks dense or block-sparse
    match system_solve(system, SystemSolve::Auto) {
        SolvePath::Bordered => SparseCache::new(solver).factor(
            system,
            t,
            q.as_slice(),
            v.as_slice(),
            c,
            [1.0, 0.0, 0.0],
        ),
        SolvePath::BlockSparse => SparseCache::new(solver).factor_block_sparse(
            system,
            t,
            q.as_slice(),
            v.as_slice(),
            c,
            [1.0, 0.0, 0.0],
            &[],
        ),
        SolvePath::Dense => {
            let n = system.n_coordinates();
            let mut m = DMatrix::zeros(n, n);
            system.mass(q.as_slice(), &mut m);
            Some(Factor::Dense(DenseLu::new(&bordered_dense(&m, c))))
        }
    }
}

/// [`constrained_accelerations`] with the constraints `c` at (t, q, q̇) and the factorised
/// `[M J̃ᵀ; J̃ 0]`.
fn accelerations_from(
    system: &System,
    t: f64,
    q: &DVector<f64>,
    v: &DVector<f64>,
    c: &ConstraintSet,
    factor: &Factor,
) -> Option<(DVector<f64>, DVector<f64>)> {
    let n = system.n_coordinates();
    let nc = c.residual.len();
    let mut x = DVector::zeros(n + nc);
    let mut f = vec![0.0; n];
    system.forces(t, q.as_slice(), v.as_slice(), &mut f);
    x.rows_mut(0, n).copy_from_slice(&f);
    x.rows_mut(n, nc).copy_from(&(-&c.convective));
    if !factor.solve_mut(&mut x) {
        return None;
    }
    Some((x.rows(0, n).into_owned(), x.rows(n, nc).into_owned()))
}

/// J̃ q̇ + ∂g̃/∂t: the velocity constraints of `c` at q̇ (∂g̃/∂t of drives, docs/theory.md §14.4).
fn velocity_residual(c: &ConstraintSet, v: &DVector<f64>) -> DVector<f64> {
    &c.jacobian * v + &c.time_derivative
}

/// True if q̇ violates the velocity constraints `J̃ q̇ + ∂g̃/∂t = 0` of `c` (beyond 1e-14
/// relative).
fn violates_velocity_constraints(c: &ConstraintSet, v: &DVector<f64>) -> bool {
    let scale = v.amax().max(c.time_derivative.amax()).max(1e-300);
    !c.residual.is_empty() && velocity_residual(c, v).amax() > 1e-14 * scale
}

/// The velocities `q̇ + Δq̇` closest to `q̇` in the kinetic-energy norm that satisfy the
/// velocity constraints `J̃ (q̇ + Δq̇) + ∂g̃/∂t = 0` of `c`:
/// `[M J̃ᵀ; J̃ 0] [Δq̇; μ] = [0; −J̃ q̇ − ∂g̃/∂t]` with that matrix factorised; `None` if it is
/// singular.
fn projected_velocities(
    c: &ConstraintSet,
    factor: &Factor,
    v: &DVector<f64>,
) -> Option<DVector<f64>> {
    let n = v.len();
    let nc = c.residual.len();
    let mut x = DVector::zeros(n + nc);
    x.rows_mut(n, nc).copy_from(&(-velocity_residual(c, v)));
    if !factor.solve_mut(&mut x) {
        return None;
    }
    Some(v + x.rows(0, n))
}

/// The state at `time` with consistent velocities (the given ones projected onto the joints'
/// velocity constraints in the kinetic-energy norm, so that an initial angular velocity about a
/// point that a joint holds does not make a velocity jump at the first step), accelerations and
/// multipliers for (q, q̇).
pub fn initial_accelerations(
    system: &System,
    time: f64,
    q: DVector<f64>,
    v: DVector<f64>,
) -> Result<State, RuntimeError> {
    initial_accelerations_with(system, time, q, v, LinearSolver::Direct)
}

/// [`initial_accelerations`] with the mass blocks of nodal bodies solved by `solver` (as the
/// run's [`super::Settings::linear_solver`]). The factorised `[M J̃ᵀ; J̃ 0]` of the velocity
/// projection serves the accelerations too while J̃ is unchanged by it.
pub fn initial_accelerations_with(
    system: &System,
    time: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    solver: LinearSolver,
) -> Result<State, RuntimeError> {
    let singular = || singular_start(system, time, &q, &v);
    let c0 = system.constraints(time, q.as_slice(), v.as_slice());
    let mut kept = None;
    let v = if violates_velocity_constraints(&c0, &v) {
        let factor = mass_factor(system, time, &q, &v, &c0, solver).ok_or_else(singular)?;
        let projected = projected_velocities(&c0, &factor, &v).ok_or_else(singular)?;
        kept = Some(factor);
        projected
    } else {
        v.clone()
    };
    let c = system.constraints(time, q.as_slice(), v.as_slice());
    let factor = match kept {
        Some(f) if c.jacobian == c0.jacobian => f,
        _ => mass_factor(system, time, &q, &v, &c, solver).ok_or_else(singular)?,
    };
    let (a, lambda) = accelerations_from(system, time, &q, &v, &c, &factor).ok_or_else(singular)?;
    Ok(State {
        time,
        q,
        v,
        a,
        lambda,
    })
}

/// Relative change of a body's velocities (against the largest given velocity) above which the
/// start's projection counts as striking it: above the round-off of the projection's solve.
const STRUCK: f64 = 1e-9;

/// The warning when the start's projection of the velocities onto the joints
/// (docs/theory.md §16.4) changed the velocities `given` of a flexible body: it is struck at
/// the joints and rings in its modes (docs/theory.md §16.15); `start` is the state after the
/// projection.
/// Names the joints whose velocity rows the given velocities violated, the kinetic energy
/// before and after \[J\] and the struck flexible bodies; `None` when no flexible body changed.
pub fn struck_at_start_warning(
    system: &System,
    start: &State,
    given: &DVector<f64>,
) -> Option<String> {
    let (q, v) = (start.q.as_slice(), given.as_slice());
    let size = given.amax().max(1e-300);
    let struck: Vec<&str> = (0..system.bodies().len())
        .filter(|&b| system.bodies()[b].kind() != crate::formulation::FormulationKind::Rigid)
        .filter(|&b| {
            let o = system.offset(b);
            let n = system.bodies()[b].n_coordinates();
            (o..o + n).any(|k| (start.v[k] - given[k]).abs() > STRUCK * size)
        })
        .map(|b| system.bodies()[b].name())
        .collect();
    if struck.is_empty() {
        return None;
    }
    let c = system.constraints(start.time, q, v);
    let rate = velocity_residual(&c, given);
    let scale = given.amax().max(c.time_derivative.amax()).max(1e-300);
    let joints: Vec<String> = (0..system.joints().len())
        .filter(|&j| {
            let row = system.joint_row(j);
            let rows = system.joints()[j].constraint.rows();
            (row..row + rows).any(|i| rate[i].abs() > 1e-14 * scale)
        })
        .map(|j| format!("'{}'", system.joints()[j].name))
        .collect();
    let before = system.energy(start.time, q, v).kinetic;
    let after = system.energy(start.time, q, start.v.as_slice()).kinetic;
    let quoted: Vec<String> = struck.iter().map(|b| format!("'{b}'")).collect();
    Some(format!(
        "the initial velocities violate {}: the start projected them onto the joints \
         (docs/theory.md §16.4; kinetic energy {before:.5e} → {after:.5e} J), which strikes \
         flexible body {} at the joint, and it rings in its modes (at rho_inf = 1 the energy \
         drift grows with that ringing, docs/theory.md §16.15); give the bodies velocities the \
         joints allow (scene-format.md, \"Initial velocities and joints\")",
        match joints.len() {
            0 => "the joints' rows".to_string(),
            1 => format!("joint {}", joints[0]),
            _ => format!("joints {}", joints.join(", ")),
        },
        quoted.join(", ")
    ))
}

/// Relative size under which a constraint row counts as a combination of the rows before it.
const DEPENDENT_ROW: f64 = 1e-9;

/// The error for a singular start: names the first constraint row that depends on the rows before
/// it (redundant joints), if there is one, else says that a body is not held.
fn singular_start(system: &System, t: f64, q: &DVector<f64>, v: &DVector<f64>) -> RuntimeError {
    let c = system.constraints(t, q.as_slice(), v.as_slice());
    let n = system.n_coordinates();
    // modified Gram–Schmidt over the rows of J̃, in order (body-internal rows first)
    let mut basis: Vec<DVector<f64>> = Vec::new();
    for i in 0..c.jacobian.nrows() {
        let row = c.jacobian.row(i).transpose();
        let norm = row.norm();
        let mut r = row.clone_owned();
        for b in &basis {
            let d = b.dot(&r);
            r.axpy(-d, b, 1.0);
        }
        let rest = r.norm();
        if norm == 0.0 || rest <= DEPENDENT_ROW * norm {
            return RuntimeError::System(format!(
                "the constraints are redundant: {} is a combination of the rows before it (an \
                 over-constrained loop, e.g. a planar four-bar of revolute joints: replace one \
                 revolute joint of the loop by a spherical or universal joint, or remove the \
                 duplicate joint)",
                system.describe_unknown(n + i)
            ));
        }
        basis.push(r / rest);
    }
    RuntimeError::System(
        "the initial mass matrix with the constraints is singular: a body is not held \
         (check joints for missing constraints) or its mass matrix is singular"
            .to_string(),
    )
}
