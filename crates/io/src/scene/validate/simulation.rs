//! `[simulation]`: time span, integrator, Newton settings. The returned value is only used
//! when no problem was reported, so bad values are reported and kept.

use toml::Spanned;

use super::{values, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::RawSimulation;
use crate::scene::schema::{JacobianKind, LinearSolverKind, Newton, Simulation};

/// Default spectral radius at infinity of generalized-α.
pub(crate) const RHO_INF: f64 = 0.8;
/// Default relative Newton tolerance.
pub(crate) const NEWTON_TOLERANCE: f64 = 1e-10;
/// Default Newton iteration limit per step.
pub(crate) const NEWTON_MAX_ITERATIONS: usize = 12;
/// Default relative residual at which the iterative linear solver stops.
pub(crate) const LINEAR_TOLERANCE: f64 = 1e-6;
/// Largest accepted relative residual of the iterative linear solver.
pub(crate) const LINEAR_TOLERANCE_MAX: f64 = 0.1;
/// Default number of step halvings before a run stops.
pub(crate) const MAX_STEP_HALVINGS: u32 = 8;

/// Validates `[simulation]`.
pub(crate) fn simulation(c: &mut Checker, raw: &Spanned<RawSimulation>) -> Simulation {
    let s = raw.get_ref();
    let end_time = values::positive(c, "end_time", " of seconds", &s.end_time);
    let step = values::positive(c, "step", " of seconds", &s.step);
    if let (Some(end), Some(h)) = (end_time, step) {
        if h > end {
            c.report(
                &s.step.span(),
                ProblemKind::OutOfRange,
                format!("`step` = {h} s is longer than `end_time` = {end} s; make it ≤ end_time"),
            );
        }
    }
    let rho_inf = match &s.rho_inf {
        Some(r) => {
            let x = *r.get_ref();
            if !(0.0..=1.0).contains(&x) {
                c.report(
                    &r.span(),
                    ProblemKind::OutOfRange,
                    format!("`rho_inf` (spectral radius at infinity) must be in [0, 1], found {x}"),
                );
            }
            x
        }
        None => RHO_INF,
    };
    let gravity = values::finite_or(c, "gravity", s.gravity.as_ref(), [0.0; 3]);
    let output_every = match &s.output_every {
        Some(n) => values::at_least_one(c, "output_every", n),
        None => Some(1),
    };
    Simulation {
        end_time: *s.end_time.get_ref(),
        step: *s.step.get_ref(),
        integrator: *s.integrator.get_ref(),
        rho_inf,
        gravity: gravity.unwrap_or([0.0; 3]),
        newton: newton(c, s),
        max_step_halvings: s
            .max_step_halvings
            .as_ref()
            .map_or(MAX_STEP_HALVINGS, |n| *n.get_ref()),
        output_every: output_every.unwrap_or(1),
    }
}

/// Validates `newton = { ... }`, filling defaults.
fn newton(c: &mut Checker, s: &RawSimulation) -> Newton {
    let Some(raw) = &s.newton else {
        return Newton {
            tolerance: NEWTON_TOLERANCE,
            max_iterations: NEWTON_MAX_ITERATIONS,
            jacobian: JacobianKind::Analytic,
            modified: true,
            linear_solver: LinearSolverKind::Direct,
            linear_tolerance: LINEAR_TOLERANCE,
            broyden_updates: 0,
        };
    };
    let n = raw.get_ref();
    let tolerance = match &n.tolerance {
        Some(t) => {
            values::positive(c, "newton.tolerance", " (relative)", t).unwrap_or(NEWTON_TOLERANCE)
        }
        None => NEWTON_TOLERANCE,
    };
    let max_iterations = match &n.max_iterations {
        Some(m) => {
            values::at_least_one(c, "newton.max_iterations", m).unwrap_or(NEWTON_MAX_ITERATIONS)
        }
        None => NEWTON_MAX_ITERATIONS,
    };
    let linear_solver = n.linear_solver.unwrap_or(LinearSolverKind::Direct);
    let linear_tolerance = match &n.linear_tolerance {
        Some(t) => {
            if linear_solver == LinearSolverKind::Direct {
                let how = if n.linear_solver.is_some() {
                    "`linear_solver` is \"direct\""
                } else {
                    "`linear_solver` is \"direct\" by default"
                };
                c.report(
                    &t.span(),
                    ProblemKind::Conflict,
                    format!(
                        "`newton.linear_tolerance` only applies to linear_solver = \"iterative\" \
                         (the direct solver is exact), but {how}; add linear_solver = \"iterative\" or remove linear_tolerance"
                    ),
                );
            }
            linear_tolerance(c, t).unwrap_or(LINEAR_TOLERANCE)
        }
        None => LINEAR_TOLERANCE,
    };
    Newton {
        tolerance,
        max_iterations,
        jacobian: n.jacobian.unwrap_or(JacobianKind::Analytic),
        modified: n.modified.unwrap_or(true),
        linear_solver,
        linear_tolerance,
        broyden_updates: n
            .broyden_updates
            .as_ref()
            .map_or(0, |b| broyden_updates(c, b)),
    }
}

/// Most rank-one updates `newton.broyden_updates` may keep (each holds two vectors of the
/// Newton unknowns, applied at every iteration).
const BROYDEN_UPDATES_MAX: usize = 64;

/// `newton.broyden_updates`: an integer in [0, [`BROYDEN_UPDATES_MAX`]] (0 if out of range).
fn broyden_updates(c: &mut Checker, b: &Spanned<usize>) -> usize {
    let k = *b.get_ref();
    if k <= BROYDEN_UPDATES_MAX {
        return k;
    }
    c.report(
        &b.span(),
        ProblemKind::OutOfRange,
        format!(
            "`newton.broyden_updates` must be an integer in [0, {BROYDEN_UPDATES_MAX}], found {k}; \
             typical values are 4 or 8, 0 turns the updates off"
        ),
    );
    0
}

/// `newton.linear_tolerance`: a finite relative residual in (0, [`LINEAR_TOLERANCE_MAX`]].
fn linear_tolerance(c: &mut Checker, t: &Spanned<f64>) -> Option<f64> {
    let x = *t.get_ref();
    if x.is_finite() && x > 0.0 && x <= LINEAR_TOLERANCE_MAX {
        Some(x)
    } else {
        c.report(
            &t.span(),
            ProblemKind::OutOfRange,
            format!(
                "`newton.linear_tolerance` (relative residual of the iterative linear solver) \
                 must be a number in (0, {LINEAR_TOLERANCE_MAX}], found {x}; typical values are \
                 1e-6 to 1e-10 (default {LINEAR_TOLERANCE:e})"
            ),
        );
        None
    }
}
