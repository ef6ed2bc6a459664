//! Redundant joint rows (docs/theory.md §14.6).
//!
//! At the start, the joint rows that depend on the rows before them are found by Gram–Schmidt
//! over the rows of the constraint Jacobian (weighted by the coordinate scales) and removed
//! from the system for the whole run: each joint that loses rows is wrapped in a
//! [`SelectedRows`] constraint that evaluates the joint and keeps the other rows. A start that
//! cannot satisfy a removed row while the kept rows hold (an inconsistent loop) is refused.
//! Along the run, [`RedundancyMonitor`] watches the removed rows' residuals (they stay at
//! round-off where the rows are truly redundant) and stops the run if one grows.

use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, DVector, Matrix3};
use thiserror::Error;

use crate::error::RuntimeError;
use crate::integrator::State;
use crate::interaction::{Constraint, ConstraintEval};
use crate::marker::MarkerKinematics;
use crate::system::System;

/// A row is dependent when the part of its weighted gradient orthogonal to the kept rows before
/// it is at most this fraction of its norm (docs/theory.md §14.6: ≈ √ε of double precision; a
/// kept row with a smaller independent part would make J̃ M⁻¹ J̃ᵀ singular to working precision).
pub const DEPENDENT_ROW_TOLERANCE: f64 = 1e-8;

/// Scaled residual |g̃| to which the kept rows are closed by the start-up check.
pub const CLOSURE_TOLERANCE: f64 = 1e-11;

/// Gauss–Newton steps of the start-up check before the loop counts as unable to close.
pub const CLOSURE_ITERATIONS: usize = 50;

/// Scaled residual |g̃| of a removed row, with the kept rows closed, above which the loop is
/// inconsistent (refused at the start) or the rows have stopped being redundant along the run
/// (the run stops): 1e-6 of the length scale for position rows, 1e-6 rad for angle rows.
pub const REMOVED_ROW_LIMIT: f64 = 1e-6;

/// Why redundant rows could not be removed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RedundancyError {
    /// A body's internal constraint row depends on other rows.
    #[error(
        "{what} depends on the constraint rows before it; body-internal rows cannot be removed \
         — check the body's model"
    )]
    InternalRow {
        /// The row, named (body and row).
        what: String,
    },
    /// A drive prescribes a coordinate that the joints before it already fix.
    #[error(
        "the drive of joint '{joint}' prescribes a coordinate that the other joints already fix \
         (its row depends on the rows before it): remove the drive, or free that coordinate in \
         another joint of the loop"
    )]
    RedundantDrive {
        /// Joint index.
        index: usize,
        /// Joint name.
        joint: String,
    },
    /// A removed row cannot hold while the kept rows hold: no motion satisfies the joints.
    #[error(
        "the joints are inconsistent: joint '{joint}' row {row} depends on the rows before it \
         (redundant) but is violated by {residual:.3e} (scaled) when they hold, so no \
         configuration satisfies all joints of the loop — check the markers' positions and the \
         joint axes of the loop"
    )]
    Inconsistent {
        /// Joint index.
        index: usize,
        /// Joint name.
        joint: String,
        /// Row name (see [`Constraint::row_name`]).
        row: String,
        /// Scaled residual g̃ of the row at the closed start.
        residual: f64,
    },
    /// The kept rows cannot be closed from the scene's positions.
    #[error(
        "the joints cannot close: with the redundant rows removed ({removed}), {iterations} \
         Gauss–Newton steps from the scene's positions leave a scaled residual {residual:.3e} at \
         {worst}; the loop is geometrically impossible — check link lengths, marker positions and \
         joint axes"
    )]
    NoClosure {
        /// Joint index of the largest residual, if a joint row.
        index: Option<usize>,
        /// The removed rows, named.
        removed: String,
        /// Steps taken.
        iterations: usize,
        /// Largest scaled residual left.
        residual: f64,
        /// Where it is.
        worst: String,
    },
}

impl RedundancyError {
    /// Index of the joint the error concerns, if any (for the scene location).
    pub fn joint(&self) -> Option<usize> {
        match self {
            RedundancyError::InternalRow { .. } => None,
            RedundancyError::Inconsistent { index, .. } => Some(*index),
            RedundancyError::NoClosure { index, .. } => *index,
            RedundancyError::RedundantDrive { index, .. } => Some(*index),
        }
    }
}

/// Rows of `jacobian` (rows × n) that depend on the rows before them: Gram–Schmidt, in row order,
/// of the rows of J W, W = diag(`weights`), each row orthogonalised twice against the kept rows
/// (classical Gram–Schmidt with reorthogonalisation, a QR factorisation of W Jᵀ that defers
/// dependent columns). Row i is dependent when its orthogonal remainder is at most `tolerance` ×
/// its norm (a zero row always). Returns (row, remainder / norm) of each dependent row.
pub fn dependent_rows(
    jacobian: &DMatrix<f64>,
    weights: &DVector<f64>,
    tolerance: f64,
) -> Vec<(usize, f64)> {
    let n = jacobian.ncols();
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut dependent = Vec::new();
    for i in 0..jacobian.nrows() {
        let mut r = DVector::from_fn(n, |c, _| jacobian[(i, c)] * weights[c]);
        let norm = r.norm();
        for _ in 0..2 {
            for b in &basis {
                let d = b.dot(&r);
                r.axpy(-d, b, 1.0);
            }
        }
        let rest = r.norm();
        if norm == 0.0 || rest <= tolerance * norm {
            dependent.push((i, if norm == 0.0 { 0.0 } else { rest / norm }));
        } else {
            basis.push(r / rest);
        }
    }
    dependent
}

/// A constraint restricted to some of its rows (the others removed as redundant).
pub struct SelectedRows {
    inner: Arc<dyn Constraint>,
    kept: Vec<usize>,
    scratch: Mutex<ConstraintEval>,
}

impl SelectedRows {
    /// `inner` with only the rows `kept` (ascending row indices of `inner`).
    pub fn new(inner: Arc<dyn Constraint>, kept: Vec<usize>) -> SelectedRows {
        let scratch = Mutex::new(ConstraintEval::zeros(inner.rows()));
        SelectedRows {
            inner,
            kept,
            scratch,
        }
    }

    fn copy_kept(&self, full: &ConstraintEval, out: &mut ConstraintEval) {
        for (k, &r) in self.kept.iter().enumerate() {
            out.residual[k] = full.residual[r];
            out.convective[k] = full.convective[r];
            out.time_derivative[k] = full.time_derivative[r];
            for s in 0..2 {
                for i in 0..3 {
                    out.d_position[s][(k, i)] = full.d_position[s][(r, i)];
                    out.d_rotation[s][(k, i)] = full.d_rotation[s][(r, i)];
                }
            }
        }
    }

    /// Runs `eval` into the scratch buffer (a fresh one if it is busy) and copies the kept rows.
    fn through(&self, out: &mut ConstraintEval, eval: impl FnOnce(&mut ConstraintEval)) {
        match self.scratch.try_lock() {
            Ok(mut full) => {
                eval(&mut full);
                self.copy_kept(&full, out);
            }
            Err(_) => {
                let mut full = ConstraintEval::zeros(self.inner.rows());
                eval(&mut full);
                self.copy_kept(&full, out);
            }
        }
    }
}

impl Constraint for SelectedRows {
    fn rows(&self) -> usize {
        self.kept.len()
    }

    fn row_scale(&self, row: usize) -> f64 {
        self.inner.row_scale(self.kept[row])
    }

    fn row_name(&self, row: usize) -> String {
        self.inner.row_name(self.kept[row])
    }

    fn evaluate(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.through(out, |full| self.inner.evaluate(t, markers, full));
    }

    fn joint_frames(&self) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        self.inner.joint_frames()
    }

    /// The drive of the inner joint; its row stays the last one (a removed drive row is refused
    /// by [`remove_dependent_rows`]).
    fn drive(&self) -> Option<&crate::joint::DrivenJoint> {
        let last = self.inner.rows().checked_sub(1)?;
        match self.kept.last() {
            Some(&k) if k == last => self.inner.drive(),
            _ => None,
        }
    }

    fn evaluate_position(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.through(out, |full| self.inner.evaluate_position(t, markers, full));
    }

    fn pose_only(&self) -> bool {
        self.inner.pose_only()
    }
}

/// Stands in for a joint's constraint while it is being wrapped.
struct Taken;

impl Constraint for Taken {
    fn rows(&self) -> usize {
        0
    }
    fn row_scale(&self, _row: usize) -> f64 {
        1.0
    }
    fn evaluate(&self, _t: f64, _markers: [&MarkerKinematics; 2], _out: &mut ConstraintEval) {}
}

/// A constraint row removed as redundant.
#[derive(Debug, Clone, PartialEq)]
pub struct RemovedRow {
    /// Joint index.
    pub joint: usize,
    /// Joint name.
    pub joint_name: String,
    /// Row of the joint, in the joint's own numbering.
    pub row: usize,
    /// Row name (`x` … `rz` for the generic joint).
    pub row_name: String,
    /// Its weighted gradient's part orthogonal to the rows before it, relative to its norm.
    pub remainder: f64,
}

impl RemovedRow {
    /// `joint 'D' row rx`.
    pub fn describe(&self) -> String {
        format!("joint '{}' row {}", self.joint_name, self.row_name)
    }
}

/// A joint that lost rows: its full constraint and the removed rows.
#[derive(Clone)]
struct Watched {
    joint: usize,
    inner: Arc<dyn Constraint>,
    rows: Vec<usize>,
    /// Index into [`Redundancy::removed`] of each of `rows`.
    removed: Vec<usize>,
}

/// The rows removed from a system as redundant, and what is needed to watch them (a clone
/// shares the joints' switches).
#[derive(Default, Clone)]
pub struct Redundancy {
    removed: Vec<RemovedRow>,
    watched: Vec<Watched>,
    /// Every joint's switch for rows that become dependent along the run
    /// (docs/theory.md §14.8).
    switches: Vec<super::singular::Switch>,
}

impl Redundancy {
    /// The removed rows, in constraint order.
    pub fn removed(&self) -> &[RemovedRow] {
        &self.removed
    }

    /// True if no row was removed.
    pub fn is_empty(&self) -> bool {
        self.removed.is_empty()
    }

    /// The removed rows, named and comma-separated.
    pub fn list(&self) -> String {
        self.removed
            .iter()
            .map(RemovedRow::describe)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Largest scaled residual |g̃| of the removed rows at (t, q, q̇) and the index into
    /// [`Redundancy::removed`] where it is (0 when nothing was removed).
    pub fn residual(&self, system: &System, t: f64, q: &[f64], v: &[f64]) -> (f64, usize) {
        let mut worst = (0.0f64, 0);
        for w in &self.watched {
            let joint = &system.joints()[w.joint];
            let k0 = system.marker_kinematics(&joint.markers[0], q, v);
            let k1 = system.marker_kinematics(&joint.markers[1], q, v);
            let mut e = ConstraintEval::zeros(w.inner.rows());
            w.inner.evaluate_position(t, [&k0, &k1], &mut e);
            for (&r, &i) in w.rows.iter().zip(&w.removed) {
                let g = (e.residual[r] / w.inner.row_scale(r)).abs();
                if g > worst.0 || g.is_nan() {
                    worst = (g, i);
                }
            }
        }
        worst
    }

    /// The passage through singular positions along a run (docs/theory.md §14.8); it acts on
    /// the joints of the system this was built for.
    pub fn passage(&self) -> super::singular::SingularPassage {
        super::singular::SingularPassage::new(&self.switches)
    }

    /// A monitor of the removed rows along a run.
    pub fn monitor(&self) -> RedundancyMonitor {
        RedundancyMonitor {
            redundancy: self.clone(),
            largest: 0.0,
            at: 0.0,
        }
    }
}

/// The joint of constraint row `row` and the row's index in that joint.
fn joint_of_row(system: &System, row: usize) -> Option<(usize, usize)> {
    (0..system.joints().len()).find_map(|j| {
        let start = system.joint_row(j);
        let rows = system.joints()[j].constraint.rows();
        (row >= start && row < start + rows).then(|| (j, row - start))
    })
}

/// Finds the joint rows of `system` that depend on the rows before them at its initial state
/// (docs/theory.md §14.6), removes them for the whole run and checks that the start can satisfy
/// them while the kept rows hold. Nothing is removed when no row depends on others. Then every
/// joint is wrapped for rows that become dependent along the run (docs/theory.md §14.8).
pub fn remove_dependent_rows(system: &mut System) -> Result<Redundancy, RedundancyError> {
    let mut redundancy = remove_dependent_at_start(system)?;
    redundancy.switches = super::singular::install_switches(system);
    Ok(redundancy)
}

fn remove_dependent_at_start(system: &mut System) -> Result<Redundancy, RedundancyError> {
    let (q, v) = system.initial_state();
    let c = system.constraints(0.0, q.as_slice(), v.as_slice());
    let weights = system.coordinate_scales();
    let dependent = dependent_rows(&c.jacobian, &weights, DEPENDENT_ROW_TOLERANCE);
    if dependent.is_empty() {
        return Ok(Redundancy::default());
    }
    let n = system.n_coordinates();
    let mut redundancy = Redundancy::default();
    let mut by_joint: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
    for &(r, remainder) in &dependent {
        let Some((j, k)) = joint_of_row(system, r) else {
            return Err(RedundancyError::InternalRow {
                what: system.describe_unknown(n + r),
            });
        };
        match by_joint.last_mut() {
            Some((last, rows)) if *last == j => rows.push((k, remainder)),
            _ => by_joint.push((j, vec![(k, remainder)])),
        }
    }
    for (j, rows) in by_joint {
        let constraint = &system.joints()[j].constraint;
        if constraint.drive().is_some() && rows.iter().any(|&(k, _)| k + 1 == constraint.rows()) {
            return Err(RedundancyError::RedundantDrive {
                index: j,
                joint: system.joints()[j].name.clone(),
            });
        }
        let slot = system.joint_constraint_mut(j);
        let inner: Arc<dyn Constraint> = Arc::from(std::mem::replace(slot, Box::new(Taken)));
        let kept = (0..inner.rows())
            .filter(|r| !rows.iter().any(|(k, _)| k == r))
            .collect();
        *slot = Box::new(SelectedRows::new(inner.clone(), kept));
        let name = system.joints()[j].name.clone();
        let mut watched = Watched {
            joint: j,
            inner: inner.clone(),
            rows: Vec::new(),
            removed: Vec::new(),
        };
        for (k, remainder) in rows {
            watched.rows.push(k);
            watched.removed.push(redundancy.removed.len());
            redundancy.removed.push(RemovedRow {
                joint: j,
                joint_name: name.clone(),
                row: k,
                row_name: inner.row_name(k),
                remainder,
            });
        }
        redundancy.watched.push(watched);
    }
    check_consistent(system, &redundancy, q, &v, &weights)?;
    Ok(redundancy)
}

/// Closes the kept rows from `q` by Gauss–Newton steps of least change in the coordinate
/// scales (Δq = −W² J̃ᵀ (J̃ W² J̃ᵀ)⁻¹ g̃) and checks the removed rows there.
fn check_consistent(
    system: &System,
    redundancy: &Redundancy,
    mut q: DVector<f64>,
    v: &DVector<f64>,
    weights: &DVector<f64>,
) -> Result<(), RedundancyError> {
    let n = system.n_coordinates();
    let no_closure = |iterations: usize, residual: f64, row: usize| RedundancyError::NoClosure {
        index: joint_of_row(system, row).map(|(j, _)| j),
        removed: redundancy.list(),
        iterations,
        residual,
        worst: system.describe_unknown(n + row),
    };
    let mut closed = false;
    for it in 0..=CLOSURE_ITERATIONS {
        let c = system.constraints(0.0, q.as_slice(), v.as_slice());
        let (row, residual) = c
            .residual
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |(i, m), (k, x)| {
                if x.abs() > m || x.is_nan() {
                    (k, x.abs())
                } else {
                    (i, m)
                }
            });
        if residual <= CLOSURE_TOLERANCE {
            closed = true;
            break;
        }
        if it == CLOSURE_ITERATIONS || !residual.is_finite() {
            return Err(no_closure(it, residual, row));
        }
        let mut jw = c.jacobian.clone();
        for (col, w) in weights.iter().enumerate() {
            jw.column_mut(col).scale_mut(w * w);
        }
        let a = &jw * c.jacobian.transpose();
        let Some(mu) = a.lu().solve(&c.residual) else {
            return Err(no_closure(it, residual, row));
        };
        q -= jw.transpose() * mu;
        system.normalize_positions(q.as_mut_slice());
    }
    debug_assert!(closed);
    let (residual, i) = redundancy.residual(system, 0.0, q.as_slice(), v.as_slice());
    if residual > REMOVED_ROW_LIMIT || residual.is_nan() {
        let r = &redundancy.removed[i];
        return Err(RedundancyError::Inconsistent {
            index: r.joint,
            joint: r.joint_name.clone(),
            row: r.row_name.clone(),
            residual,
        });
    }
    Ok(())
}

/// Watches the removed rows of a run: their largest residual and when it occurred.
#[derive(Clone)]
pub struct RedundancyMonitor {
    redundancy: Redundancy,
    largest: f64,
    at: f64,
}

impl RedundancyMonitor {
    /// Checks the removed rows at state `s`: an error if one is violated beyond
    /// [`REMOVED_ROW_LIMIT`] (the rows were dependent at the start only, e.g. a singular
    /// position of the mechanism).
    pub fn observe(&mut self, system: &System, s: &State) -> Result<(), RuntimeError> {
        if self.redundancy.is_empty() {
            return Ok(());
        }
        let (g, i) = self
            .redundancy
            .residual(system, s.time, s.q.as_slice(), s.v.as_slice());
        if g > self.largest || g.is_nan() {
            self.largest = g;
            self.at = s.time;
        }
        if g > REMOVED_ROW_LIMIT || g.is_nan() {
            return Err(RuntimeError::System(format!(
                "t = {} s: {}, removed at the start as redundant, is violated by {g:.3e} \
                 (scaled, limit {REMOVED_ROW_LIMIT:e}): the joint rows were dependent in the \
                 initial configuration only (a singular position of the mechanism), not along \
                 the motion (docs/theory.md §14.6) — start the mechanism away from that position, \
                 or remove the redundancy from the model (e.g. a spherical instead of a revolute \
                 joint in the loop)",
                s.time,
                self.redundancy.removed[i].describe()
            )));
        }
        Ok(())
    }

    /// Largest scaled residual of the removed rows so far.
    pub fn largest(&self) -> f64 {
        self.largest
    }

    /// The run's warning naming the removed rows (none if no row was removed).
    pub fn warnings(&self) -> Vec<String> {
        if self.redundancy.is_empty() {
            return Vec::new();
        }
        vec![format!(
            "redundant constraints: {} removed (they depend on the other joint rows at the \
             start, docs/theory.md §14.6); their largest residual along the run was {:.3e} \
             (scaled) at t = {} s; the reactions of a redundant loop are not unique: the \
             reported ones carry zero on the removed rows",
            self.redundancy.list(),
            self.largest,
            self.at
        )]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::GenericJoint;
    use crate::rotation::exp_rotation;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn selected_rows_are_the_kept_rows_of_the_whole_joint() {
        let joint = GenericJoint::fixed(
            exp_rotation(&Vector3::new(0.3, -0.2, 0.5)),
            exp_rotation(&Vector3::new(-0.1, 0.4, 0.2)),
            0.7,
        )
        .unwrap();
        let mut m0 = MarkerKinematics::at_rest(
            Vector3::new(0.1, 0.2, 0.3),
            exp_rotation(&Vector3::new(0.2, 0.1, 0.0)),
        );
        m0.angular_velocity = Vector3::new(1.0, -2.0, 0.5);
        let mut m1 = MarkerKinematics::at_rest(Vector3::new(0.4, -0.1, 0.2), Matrix3::identity());
        m1.velocity = Vector3::new(0.3, 0.0, -1.0);
        let mut full = ConstraintEval::zeros(6);
        joint.evaluate(0.0, [&m0, &m1], &mut full);
        let kept = vec![0, 2, 5];
        let selected = SelectedRows::new(Arc::new(joint.clone()), kept.clone());
        assert_eq!(selected.rows(), 3);
        let mut out = ConstraintEval::zeros(3);
        selected.evaluate(0.0, [&m0, &m1], &mut out);
        for (k, &r) in kept.iter().enumerate() {
            assert_eq!(out.residual[k], full.residual[r]);
            assert_eq!(out.convective[k], full.convective[r]);
            for s in 0..2 {
                assert_eq!(out.d_position[s].row(k), full.d_position[s].row(r));
                assert_eq!(out.d_rotation[s].row(k), full.d_rotation[s].row(r));
            }
            assert_eq!(selected.row_scale(k), joint.row_scale(r));
            assert_eq!(selected.row_name(k), joint.row_name(r));
        }
        assert_eq!(selected.row_name(2), "rz");
    }

    #[test]
    fn dependent_rows_are_found_in_order_with_their_remainder() {
        // rows: e1, e2, e1 + e2 (dependent), 0 (dependent), e3 + 1e-12 e1-ish (independent)
        let j = DMatrix::from_row_slice(
            5,
            3,
            &[
                1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-6,
            ],
        );
        let w = DVector::from_element(3, 1.0);
        let d = dependent_rows(&j, &w, DEPENDENT_ROW_TOLERANCE);
        assert_eq!(d.iter().map(|x| x.0).collect::<Vec<_>>(), vec![2, 3]);
        assert!(d[0].1 < 1e-15, "{d:?}");
        // a column weight does not change which rows depend on others
        let w = DVector::from_vec(vec![1e3, 1e-3, 1.0]);
        let d2 = dependent_rows(&j, &w, DEPENDENT_ROW_TOLERANCE);
        assert_eq!(d2.iter().map(|x| x.0).collect::<Vec<_>>(), vec![2, 3]);
        // a nearly dependent row is kept above the tolerance and removed below it
        let near = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 1e-7]);
        let w = DVector::from_element(2, 1.0);
        assert!(dependent_rows(&near, &w, DEPENDENT_ROW_TOLERANCE).is_empty());
        assert_eq!(dependent_rows(&near, &w, 1e-6).len(), 1);
    }
}
