//! Joint rows that become dependent during a run, at a singular position of the mechanism
//! (docs/theory.md §14.8): a slider-crank whose crank equals its connecting rod when the slider
//! passes the crank's pivot, a parallelogram four-bar at its change point.
//!
//! Every joint of a scene whose joints close a loop is wrapped in a [`Switchable`] constraint,
//! which evaluates the joint directly while all its rows are active (one atomic load per
//! evaluation) and drops suspended rows otherwise; a tree of joints is left as it is. [`SingularPassage`] drives the implicit integrator: a step whose first Newton
//! attempt fails is checked for joint rows that are (nearly) dependent on the rows before them
//! (the Gram–Schmidt of docs/theory.md §14.6 at the tolerance [`NEAR_DEPENDENT_TOLERANCE`]);
//! those rows are suspended, the step is taken again, and they are restored as soon as they are
//! independent again. Their residuals are watched meanwhile; a suspended drive row, a step that
//! still fails or a suspended row that the motion leaves is a lock-up or a bifurcation, and the
//! run stops with a [`RuntimeError::Singular`] naming the joints and the time.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, RwLock};

use nalgebra::{DVector, Matrix3};

use super::redundancy::{dependent_rows, SelectedRows, REMOVED_ROW_LIMIT};
use crate::error::RuntimeError;
use crate::integrator::{GeneralizedAlpha, State};
use crate::interaction::{Constraint, ConstraintEval};
use crate::marker::MarkerKinematics;
use crate::system::System;

/// Relative Gram–Schmidt remainder (docs/theory.md §14.6) at or below which a joint row counts
/// as dependent on the rows before it when a step has failed (its independent part is below
/// 0.06° of its direction): a step that lands on a singular position leaves ≈ 1e-8 … 1e-5
/// (measured on the four-bar of crates/runtime/tests/singular_positions.rs).
pub const DEPENDENT_AT_STEP: f64 = 1e-3;

/// Largest relative remainder of a row that approaches (or just left) dependence, when a step
/// has failed: a step that fails a few steps after the singular position (a multiplier left
/// undetermined there) sees ≈ 1e-2 (ω h times the steps since); a row that is merely small and
/// constant (an angle row of a planar loop: 3e-2 on the same four-bar) does not approach zero.
pub const NEAR_DEPENDENT_TOLERANCE: f64 = 5e-2;

/// A row with a remainder r below [`NEAR_DEPENDENT_TOLERANCE`] is passing through dependence
/// when r changes by at least r / APPROACH_STEPS per step.
pub const APPROACH_STEPS: f64 = 8.0;

/// Which rows of one joint are suspended; shared by the joint's [`Switchable`] and the run.
#[derive(Default)]
struct SwitchState {
    /// True while some rows are suspended.
    any: AtomicBool,
    /// The joint restricted to its active rows, while some are suspended.
    selected: RwLock<Option<SelectedRows>>,
}

/// A joint's constraint whose rows can be suspended during a run.
pub struct Switchable {
    inner: Arc<dyn Constraint>,
    state: Arc<SwitchState>,
    /// The inner constraint's row scales (asked for on every Newton iteration: kept here so
    /// that the pass-through costs no call).
    scales: Vec<f64>,
}

impl Switchable {
    fn with<R>(&self, f: impl FnOnce(&dyn Constraint) -> R) -> R {
        if !self.state.any.load(Ordering::Acquire) {
            return f(self.inner.as_ref());
        }
        let guard = self
            .state
            .selected
            .read()
            .unwrap_or_else(|e| e.into_inner());
        match guard.as_ref() {
            Some(s) => f(s),
            None => f(self.inner.as_ref()),
        }
    }
}

impl Constraint for Switchable {
    fn rows(&self) -> usize {
        if !self.state.any.load(Ordering::Acquire) {
            return self.scales.len();
        }
        self.with(|c| c.rows())
    }
    fn row_scale(&self, row: usize) -> f64 {
        if !self.state.any.load(Ordering::Acquire) {
            return self.scales[row];
        }
        self.with(|c| c.row_scale(row))
    }
    fn row_scales(&self, out: &mut Vec<f64>) {
        if !self.state.any.load(Ordering::Acquire) {
            out.extend_from_slice(&self.scales);
            return;
        }
        self.with(|c| c.row_scales(out));
    }
    fn evaluate(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.with(|c| c.evaluate(t, markers, out));
    }
    fn evaluate_position(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.with(|c| c.evaluate_position(t, markers, out));
    }
    fn position_forces(
        &self,
        t: f64,
        markers: [&MarkerKinematics; 2],
        c: &[f64],
        scratch: &mut ConstraintEval,
        residual: &mut [f64],
        forces: &mut [nalgebra::Vector3<f64>; 4],
    ) {
        self.with(|k| k.position_forces(t, markers, c, scratch, residual, forces));
    }
    fn joint_frames(&self) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        self.inner.joint_frames()
    }
    fn pose_only(&self) -> bool {
        self.with(|c| c.pose_only())
    }
    /// The drive of the joint: a drive row is never suspended (that is a lock-up), so it stays
    /// the last row.
    fn drive(&self) -> Option<&crate::joint::DrivenJoint> {
        self.inner.drive()
    }
    fn row_name(&self, row: usize) -> String {
        self.with(|c| c.row_name(row))
    }
}

/// One joint's switch: its constraint (rows as after the start-up removal) and their state
/// (a clone shares both).
#[derive(Clone)]
pub(crate) struct Switch {
    inner: Arc<dyn Constraint>,
    state: Arc<SwitchState>,
}

/// Whether the joints of `system` close a loop: two bodies (the ground one node) joined by
/// more than one path. Joint rows can become dependent only then (one joint's rows between
/// otherwise free bodies stay independent near where they hold).
fn has_closed_loop(system: &System) -> bool {
    use crate::system::MarkerRef;
    let n = system.bodies().len();
    // union–find over the bodies and the ground (node n)
    let mut parent: Vec<usize> = (0..=n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for joint in system.joints() {
        let node = |m: &MarkerRef| match m {
            MarkerRef::Ground(_) => n,
            MarkerRef::Body { body, .. } => *body,
        };
        let (a, b) = (
            root(&mut parent, node(&joint.markers[0])),
            root(&mut parent, node(&joint.markers[1])),
        );
        if a == b {
            return true;
        }
        parent[a] = b;
    }
    false
}

/// Wraps every joint of `system` in a [`Switchable`] if the joints close a loop; returns the
/// switches, one per joint (none for a tree of joints, which then runs exactly as before).
pub(crate) fn install_switches(system: &mut System) -> Vec<Switch> {
    if !has_closed_loop(system) {
        return Vec::new();
    }
    (0..system.joints().len())
        .map(|j| {
            let slot = system.joint_constraint_mut(j);
            let inner: Arc<dyn Constraint> = Arc::from(std::mem::replace(slot, Box::new(Empty)));
            let state = Arc::new(SwitchState::default());
            *slot = Box::new(Switchable {
                scales: (0..inner.rows()).map(|r| inner.row_scale(r)).collect(),
                inner: inner.clone(),
                state: state.clone(),
            });
            Switch { inner, state }
        })
        .collect()
}

/// Stands in for a joint's constraint while it is being wrapped.
struct Empty;

impl Constraint for Empty {
    fn rows(&self) -> usize {
        0
    }
    fn row_scale(&self, _row: usize) -> f64 {
        1.0
    }
    fn evaluate(&self, _t: f64, _markers: [&MarkerKinematics; 2], _out: &mut ConstraintEval) {}
}

/// A suspended joint row.
#[derive(Debug, Clone, PartialEq)]
struct Suspended {
    /// Estimated time of the singular position \[s\] (see [`SingularEvent::at`]).
    at: f64,
    joint: usize,
    /// Row of the joint's [`Switch::inner`].
    row: usize,
    name: String,
    remainder: f64,
}

/// A passage through a singular position: which rows, when, and how well they held.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularEvent {
    /// The suspended rows, named (`joint 'wrist' row y`).
    pub rows: String,
    /// Time of the step start at which they were suspended \[s\].
    pub from: f64,
    /// Time at which they were restored \[s\] (the run's end if never).
    pub to: f64,
    /// Smallest relative Gram–Schmidt remainder of the rows when suspended.
    pub remainder: f64,
    /// Time of the singular position \[s\]: where the remainder, extrapolated linearly from
    /// the failed step's start and end, reaches zero.
    pub at: f64,
    /// Largest scaled residual |g̃| of the suspended rows while suspended.
    pub residual: f64,
    /// Steps taken with the rows suspended.
    pub steps: usize,
}

/// Takes the implicit integrator's steps through singular positions (module documentation).
/// A clone shares the joints' switches (their suspended rows) with the original, so it is a
/// snapshot of the passage only while no row is suspended ([`SingularPassage::is_suspended`]).
#[derive(Clone)]
pub struct SingularPassage {
    switches: Vec<Switch>,
    suspended: Vec<Suspended>,
    events: Vec<SingularEvent>,
}

/// The global constraint row layout: for each row, `Some((joint, row of the joint's switched
/// constraint))` or `None` for a body-internal row.
fn layout(system: &System) -> Vec<Option<(usize, usize)>> {
    let mut out = vec![None; system.n_body_constraints()];
    for (j, joint) in system.joints().iter().enumerate() {
        out.extend((0..joint.constraint.rows()).map(|k| Some((j, k))));
    }
    out
}

impl SingularPassage {
    pub(crate) fn new(switches: &[Switch]) -> SingularPassage {
        SingularPassage {
            switches: switches.to_vec(),
            suspended: Vec::new(),
            events: Vec::new(),
        }
    }

    /// The passages so far (the last one still open if rows are suspended).
    pub fn events(&self) -> &[SingularEvent] {
        &self.events
    }

    /// True while joint rows are suspended (the mechanism is passing a singular position).
    pub fn is_suspended(&self) -> bool {
        !self.suspended.is_empty()
    }

    /// One step of `g` from `state` (docs/theory.md §14.8). Without suspended rows the first
    /// Newton attempt is the integrator's own; only a failed attempt costs the rank check.
    pub fn step(
        &mut self,
        g: &mut GeneralizedAlpha,
        system: &System,
        state: &mut State,
    ) -> Result<(), RuntimeError> {
        if self.switches.len() != system.joints().len() {
            return g.step(system, state);
        }
        if self.suspended.is_empty() {
            let failed = match g.try_step(system, state) {
                Ok(()) => return Ok(()),
                Err(e) => e,
            };
            let found = self.near_dependent(system, state, g.settings().step);
            if found.is_empty() {
                return if g.can_halve() {
                    g.step_halved(system, state)
                } else {
                    Err(failed)
                };
            }
            self.suspend(system, state, found)?;
            g.rows_changed();
        }
        let t0 = state.time;
        if let Err(e) = g.step(system, state) {
            return Err(self.locked(t0, &format!("the step from there failed: {e}")));
        }
        self.after_suspended_step(g, system, state)
    }

    /// Joint rows that pass through dependence on the rows before them near `state`: their
    /// relative Gram–Schmidt remainders r₀ at the state and r₁ at its position extrapolated by
    /// one step `h` (q + h q̇ + h²/2 q̈) satisfy min(r₀, r₁) ≤ [`DEPENDENT_AT_STEP`], or
    /// min(r₀, r₁) ≤ [`NEAR_DEPENDENT_TOLERANCE`] and the remainder changes by more than
    /// 1/[`APPROACH_STEPS`] of itself per step (it reaches zero within that many steps, before
    /// or after: the step is at a passage through a singular position).
    fn near_dependent(&self, system: &System, state: &State, h: f64) -> Vec<Suspended> {
        let mut qp = &state.q + &state.v * h + &state.a * (0.5 * h * h);
        system.normalize_positions(qp.as_mut_slice());
        let now = self.dependent_at(system, state.time, &state.q, &state.v);
        let next = self.dependent_at(system, state.time + h, &qp, &state.v);
        let remainder = |list: &[Suspended], s: &Suspended| {
            list.iter()
                .find(|f| f.joint == s.joint && f.row == s.row)
                .map_or(NEAR_DEPENDENT_TOLERANCE, |f| f.remainder)
        };
        let mut found: Vec<Suspended> = Vec::new();
        for s in now.iter().chain(&next) {
            if found.iter().any(|f| f.joint == s.joint && f.row == s.row) {
                continue;
            }
            let (r0, r1) = (remainder(&now, s), remainder(&next, s));
            let r = r0.min(r1);
            if r <= DEPENDENT_AT_STEP || r <= APPROACH_STEPS * (r1 - r0).abs() {
                // r(t) ≈ c |t − t*|: from the side the two remainders lie on
                let at = if r1 < r0 {
                    state.time + h * r0 / (r0 - r1)
                } else if r1 > r0 {
                    state.time - h * r0 / (r1 - r0)
                } else {
                    state.time
                };
                found.push(Suspended {
                    remainder: r,
                    at,
                    ..s.clone()
                });
            }
        }
        found
    }

    /// The Gram–Schmidt of docs/theory.md §14.6 over all rows (suspended ones active) at (t, q).
    fn dependent_at(
        &self,
        system: &System,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
    ) -> Vec<Suspended> {
        let saved: Vec<bool> = self
            .switches
            .iter()
            .map(|s| s.state.any.swap(false, Ordering::AcqRel))
            .collect();
        let c = system.constraints(t, q.as_slice(), v.as_slice());
        let rows = layout(system);
        for (s, any) in self.switches.iter().zip(saved) {
            s.state.any.store(any, Ordering::Release);
        }
        dependent_rows(
            &c.jacobian,
            &system.coordinate_scales(),
            NEAR_DEPENDENT_TOLERANCE,
        )
        .into_iter()
        .filter_map(|(r, remainder)| {
            let (joint, row) = rows[r]?;
            Some(Suspended {
                at: t,
                joint,
                row,
                name: format!(
                    "joint '{}' row {}",
                    system.joints()[joint].name,
                    self.switches[joint].inner.row_name(row)
                ),
                remainder,
            })
        })
        .collect()
    }

    /// Suspends `rows` (none of them a drive row) and maps the multipliers to the new rows.
    fn suspend(
        &mut self,
        system: &System,
        state: &mut State,
        rows: Vec<Suspended>,
    ) -> Result<(), RuntimeError> {
        if let Some(r) = rows.iter().find(|r| {
            let inner = &self.switches[r.joint].inner;
            inner.drive().is_some() && r.row + 1 == inner.rows()
        }) {
            self.suspended = rows.clone();
            return Err(self.locked(
                state.time,
                &format!(
                    "the drive of joint '{}' prescribes a coordinate the other joints fix there \
                     (its row is the dependent one), so the drive cannot be followed",
                    system.joints()[r.joint].name
                ),
            ));
        }
        self.events.push(SingularEvent {
            rows: rows
                .iter()
                .map(|r| r.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
            from: state.time,
            to: state.time,
            remainder: rows
                .iter()
                .map(|r| r.remainder)
                .fold(f64::INFINITY, f64::min),
            at: rows.iter().map(|r| r.at).sum::<f64>() / rows.len() as f64,
            residual: 0.0,
            steps: 0,
        });
        let was = self.off_rows();
        self.suspended = rows;
        self.apply(system, state, &was);
        Ok(())
    }

    /// The rows of each joint's inner constraint that are suspended now.
    fn off_rows(&self) -> Vec<Vec<usize>> {
        (0..self.switches.len())
            .map(|j| {
                self.suspended
                    .iter()
                    .filter(|r| r.joint == j)
                    .map(|r| r.row)
                    .collect()
            })
            .collect()
    }

    /// The global row layout with `off` suspended: `None` for a body-internal row, else
    /// (joint, row of its inner constraint).
    fn inner_layout(&self, n_body: usize, off: &[Vec<usize>]) -> Vec<Option<(usize, usize)>> {
        let mut out = vec![None; n_body];
        for (j, s) in self.switches.iter().enumerate() {
            out.extend(
                (0..s.inner.rows())
                    .filter(|k| !off[j].contains(k))
                    .map(|k| Some((j, k))),
            );
        }
        out
    }

    /// Sets the switches to the suspended rows (`was`: the rows suspended before) and carries
    /// the multipliers of the rows that stay over to the new layout (a restored row starts at
    /// zero).
    fn apply(&self, system: &System, state: &mut State, was: &[Vec<usize>]) {
        let off = self.off_rows();
        for (s, off) in self.switches.iter().zip(&off) {
            let mut selected = s.state.selected.write().unwrap_or_else(|e| e.into_inner());
            if off.is_empty() {
                s.state.any.store(false, Ordering::Release);
                *selected = None;
            } else {
                let kept = (0..s.inner.rows()).filter(|r| !off.contains(r)).collect();
                *selected = Some(SelectedRows::new(s.inner.clone(), kept));
                s.state.any.store(true, Ordering::Release);
            }
        }
        let n_body = system.n_body_constraints();
        let old = self.inner_layout(n_body, was);
        let new = self.inner_layout(n_body, &off);
        debug_assert_eq!(new.len(), system.n_constraints());
        let lambda = DVector::from_iterator(
            new.len(),
            new.iter().enumerate().map(|(i, key)| match key {
                None => state.lambda.get(i).copied().unwrap_or(0.0),
                Some(_) => old
                    .iter()
                    .position(|o| o == key)
                    .and_then(|p| state.lambda.get(p).copied())
                    .unwrap_or(0.0),
            }),
        );
        state.lambda = lambda;
    }

    /// After a step with suspended rows: their residuals are checked (the motion must keep
    /// them, else the mechanism left the joint at the singular position) and they are restored
    /// when they are independent of the other rows again.
    fn after_suspended_step(
        &mut self,
        g: &mut GeneralizedAlpha,
        system: &System,
        state: &mut State,
    ) -> Result<(), RuntimeError> {
        let residual = self.suspended_residual(system, state);
        if let Some(e) = self.events.last_mut() {
            e.residual = e.residual.max(residual);
            e.steps += 1;
            e.to = state.time;
        }
        if residual > REMOVED_ROW_LIMIT || residual.is_nan() {
            return Err(self.locked(
                state.time,
                &format!(
                    "the motion violates the suspended rows by {residual:.3e} (scaled, limit \
                     {REMOVED_ROW_LIMIT:e}): beyond the singular position the mechanism does not \
                     follow the joints"
                ),
            ));
        }
        // restored once past the singular position: every suspended row's remainder grew since
        // the last step (or left the tolerance)
        let still = self.dependent_at(system, state.time, &state.q, &state.v);
        let mut restore = true;
        for s in &mut self.suspended {
            if let Some(d) = still.iter().find(|d| d.joint == s.joint && d.row == s.row) {
                if d.remainder <= s.remainder {
                    restore = false;
                }
                s.remainder = d.remainder;
            }
        }
        if restore {
            let was = self.off_rows();
            self.suspended.clear();
            self.apply(system, state, &was);
            g.rows_changed();
        }
        Ok(())
    }

    /// Largest scaled residual |g̃| of the suspended rows at `state`.
    fn suspended_residual(&self, system: &System, state: &State) -> f64 {
        let mut worst = 0.0f64;
        for s in &self.suspended {
            let joint = &system.joints()[s.joint];
            let inner = &self.switches[s.joint].inner;
            let k0 =
                system.marker_kinematics(&joint.markers[0], state.q.as_slice(), state.v.as_slice());
            let k1 =
                system.marker_kinematics(&joint.markers[1], state.q.as_slice(), state.v.as_slice());
            let mut e = ConstraintEval::zeros(inner.rows());
            inner.evaluate_position(state.time, [&k0, &k1], &mut e);
            let g = (e.residual[s.row] / inner.row_scale(s.row)).abs();
            if g > worst || g.is_nan() {
                worst = g;
            }
        }
        worst
    }

    /// The error of a run that cannot pass the singular position at `time`.
    fn locked(&self, time: f64, why: &str) -> RuntimeError {
        let mut joints: Vec<String> = Vec::new();
        for s in &self.suspended {
            let name = format!("'{}'", system_joint_name(&s.name));
            if !joints.contains(&name) {
                joints.push(name);
            }
        }
        RuntimeError::Singular {
            time: tidy(time),
            rows: self
                .suspended
                .iter()
                .map(|s| s.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
            joints: joints.join(", "),
            why: why.to_string(),
        }
    }

    /// One warning per passage through a singular position.
    pub fn warnings(&self) -> Vec<String> {
        self.events
            .iter()
            .map(|e| {
                format!(
                    "singular position at t ≈ {:.4} s: {} became dependent on the other joint \
                     rows (relative remainder {:.1e}, docs/theory.md §14.8) and {} suspended \
                     for {} step(s), from t = {} s to t = {} s; their largest residual \
                     meanwhile was {:.3e} (scaled); the motion went on as the drives and the \
                     inertia determine it; the reactions of those steps carry zero on the \
                     suspended rows (the reactions of a dependent set are not unique)",
                    e.at,
                    e.rows,
                    e.remainder,
                    if e.rows.contains(", ") { "were" } else { "was" },
                    e.steps,
                    tidy(e.from),
                    tidy(e.to),
                    e.residual
                )
            })
            .collect()
    }
}

/// The joint's name in a row name `joint 'wrist' row y`.
fn system_joint_name(row: &str) -> &str {
    row.strip_prefix("joint '")
        .and_then(|r| r.split("' row ").next())
        .unwrap_or(row)
}

/// A time on the step grid k·h without its round-off digits (0.697, not 0.6970000000000001) \[s\].
fn tidy(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}
