//! Running a built scene: integrate, record the outputs on the step grid, and summarise
//! (steps, Newton iterations, wall time, real-time factor, energy balance, constraint drift, the
//! linearity figure of the flexible bodies and the warnings, docs/theory.md §17.4, §18.9).

use std::time::Instant;

use crate::balance::Work;
use crate::error::RuntimeError;
use crate::integrator::{State, Stats};
use crate::orientation::{euler_parameters_continuous, tait_bryan_continuous, tait_bryan_xyz};
use crate::scene::{Built, OutputSource};
use crate::simulation::core::RunCore;
use crate::system::System;
use flexbody_io::results::{HotSpot, HotSpots, Recorder, RunSummary, STATUS_COMPLETE};
use flexbody_io::scene::{OutputFrame, Quantity};
use nalgebra::{Vector3, Vector4};

/// Values of one output at a state (orientation outputs in their principal values; a
/// recorder makes them continuous with [`OutputHistory`]). A `work` output
/// ([`OutputSource::SystemWork`]) is accumulated over a run, not a function of one state: it is
/// NaN here and recorded by [`run_partial`] from its energy balance.
pub fn evaluate_output(system: &System, src: &OutputSource, s: &State) -> Vec<f64> {
    let (q, v) = (s.q.as_slice(), s.v.as_slice());
    match src {
        OutputSource::Marker {
            marker, quantity, ..
        } => {
            use flexbody_io::scene::Quantity as Q;
            let mut row = [0.0; 3];
            if crate::marker_rows::write_marker_row(system, src, s, &mut row) {
                return row.to_vec(); // translation, angular velocity, body-axes displacement
            }
            if matches!(quantity, Q::Acceleration | Q::AngularAcceleration) {
                let (a, alpha) = system.marker_accelerations(marker, q, v, s.a.as_slice());
                let x = if *quantity == Q::Acceleration {
                    a
                } else {
                    alpha
                };
                return x.as_slice().to_vec();
            }
            let k = system.marker_kinematics(marker, q, v);
            match quantity {
                Q::Rotation => (0..9).map(|i| k.rotation[(i / 3, i % 3)]).collect(),
                Q::EulerParameters => euler_parameters_continuous(&k.rotation, None)
                    .as_slice()
                    .to_vec(),
                Q::TaitBryan => tait_bryan_xyz(&k.rotation, 0.0).as_slice().to_vec(),
                _ => Vec::new(),
            }
        }
        OutputSource::Modal(b) => {
            let o = system.offset(*b);
            let n = system.bodies()[*b].n_coordinates();
            system.bodies()[*b].modal_coordinates(&q[o..o + n]).to_vec()
        }
        OutputSource::Reaction { joint, frame } => {
            let j = *joint;
            let row = system.joint_row(j);
            let rows = system.joints()[j].constraint.rows();
            let (mut f, mut t) =
                system.reaction(j, s.time, q, v, &s.lambda.as_slice()[row..row + rows]);
            if *frame == OutputFrame::Marker {
                let r = system
                    .marker_kinematics(&system.joints()[j].markers[1], q, v)
                    .rotation;
                f = r.transpose() * f;
                t = r.transpose() * t;
            }
            vec![f.x, f.y, f.z, t.x, t.y, t.z]
        }
        OutputSource::JointCoordinates(j) => system
            .joint_coordinates(*j, q, v)
            .map_or(vec![f64::NAN; 6], |c| c.to_vec()),
        OutputSource::Drive(j) => match system.drive_state(*j, s.time, q, v, s.lambda.as_slice()) {
            Some(d) => vec![
                d.coordinate,
                d.prescribed,
                d.rate,
                d.reaction,
                d.power,
                d.prescribed_rate,
            ],
            None => vec![f64::NAN; 6],
        },
        OutputSource::Force { load, frame } => {
            let (f, t) = load_on_last_marker(system, *load, s.time, q, v, *frame);
            vec![f.x, f.y, f.z, t.x, t.y, t.z]
        }
        OutputSource::Nodes {
            body,
            nodes,
            frame: OutputFrame::Body,
            ..
        } => match system.node_local_displacements(*body, q, v, nodes) {
            Ok(u) => u.iter().flat_map(|u| [u.x, u.y, u.z]).collect(),
            // checked when the output was planned; NaN marks the impossible case
            Err(_) => vec![f64::NAN; 3 * nodes.len()],
        },
        OutputSource::Nodes {
            body,
            nodes,
            initial,
            ..
        } => match system.node_motion(*body, q, v, nodes) {
            Ok(m) => m
                .position
                .iter()
                .zip(initial)
                .flat_map(|(p, p0)| {
                    let u = p - p0;
                    [u.x, u.y, u.z]
                })
                .collect(),
            Err(_) => vec![f64::NAN; 3 * nodes.len()],
        },
        OutputSource::Stress(probe) => probe.evaluate(system, q, v),
        OutputSource::BodyEnergy(b) => {
            let o = system.offset(*b);
            let n = system.bodies()[*b].n_coordinates();
            let e = system.bodies()[*b].energy(&q[o..o + n], &v[o..o + n], &system.gravity());
            vec![
                e.kinetic,
                e.elastic,
                e.gravity,
                0.0,
                e.kinetic + e.elastic + e.gravity,
            ]
        }
        OutputSource::SystemEnergy => {
            let e = system.energy(s.time, q, v);
            vec![e.kinetic, e.elastic, e.gravity, e.springs, e.total()]
        }
        OutputSource::SystemWork => vec![f64::NAN; crate::balance::WORK_COLUMNS.len()],
    }
}

/// Force \[N\] and torque \[N·m\] of load `load` on its last marker (the one of a point load,
/// marker 1 of a two-marker element), about that marker's point, in global axes or in that
/// marker's axes (`frame` = marker).
fn load_on_last_marker(
    system: &System,
    load: usize,
    t: f64,
    q: &[f64],
    v: &[f64],
    frame: OutputFrame,
) -> (Vector3<f64>, Vector3<f64>) {
    let entry = &system.loads()[load];
    let kin: Vec<_> = entry
        .markers
        .iter()
        .map(|m| system.marker_kinematics(m, q, v))
        .collect();
    let refs: Vec<_> = kin.iter().collect();
    let mut e = crate::interaction::LoadEval::zeros(kin.len());
    entry.load.evaluate(t, &refs, &mut e);
    let last = kin.len() - 1;
    let (f, tq) = (e.force[last], e.torque[last]);
    if frame == OutputFrame::Marker {
        let r = kin[last].rotation.transpose();
        (r * f, r * tq)
    } else {
        (f, tq)
    }
}

/// Recorded rows a batch of modal stress rows collects before it is evaluated as one
/// matrix–matrix product (docs/theory.md §13.14): 64, where faer's product of a 1000-node
/// block reaches its rate (BENCHMARKS.md "Stress output cost", the floor table); the pending
/// state is 64 × m values per output.
pub const BATCH_ROWS: usize = 64;

/// The previous recorded row of each output, to make orientation outputs continuous over time:
/// Euler parameters keep the sign nearest the previous row, Tait–Bryan angles are unwrapped
/// (whole turns and the second angle branch, see [`tait_bryan_continuous`]). Every recorder
/// of a run goes through [`OutputHistory::record`] (simulate, studies, partial runs, the
/// [`crate::simulation::Simulation`] facade).
///
/// It also keeps the peak von Mises stress of every node of each `max_von_mises` output over
/// the rows evaluated, for the run's hot-spot tables ([`OutputHistory::hot_spots`]), and the
/// state of the recorded rows of modal stress outputs not yet evaluated (a batch of up to
/// [`BATCH_ROWS`] rows, [`OutputHistory::flush`]).
#[derive(Debug, Clone)]
pub struct OutputHistory {
    previous: Vec<Option<Vec<f64>>>,
    peaks: Vec<Option<crate::stress::NodePeaks>>,
    /// Buffers each stress output reuses from row to row.
    scratch: Vec<crate::stress::StressScratch>,
    /// Per batched stress output the states of the pending rows (m values per row).
    states: Vec<Vec<f64>>,
    /// Times of the pending rows \[s\].
    pending_times: Vec<f64>,
    /// The recorder's row index of the first pending row.
    pending_first: usize,
}

impl OutputHistory {
    /// An empty history for `n` outputs (the first row takes principal values).
    pub fn new(n: usize) -> OutputHistory {
        OutputHistory {
            previous: vec![None; n],
            peaks: (0..n).map(|_| None).collect(),
            scratch: vec![crate::stress::StressScratch::default(); n],
            states: vec![Vec::new(); n],
            pending_times: Vec::new(),
            pending_first: 0,
        }
    }

    /// Records the row of every output of `outputs` at state `s` as a new row of `recorder`
    /// (time `s.time`), continuous with the previous row; `work(row)` fills the row of a
    /// `work` output (the run's energy balance). A modal stress output keeps only its state
    /// (the body's modal coordinates): its values are written by [`OutputHistory::flush`],
    /// which this calls once [`BATCH_ROWS`] rows are pending (docs/theory.md §13.14); until
    /// then its pending rows in `recorder` hold zeros.
    pub fn record(
        &mut self,
        system: &System,
        outputs: &[crate::scene::OutputPlan],
        s: &State,
        recorder: &mut Recorder,
        mut work: impl FnMut(&mut [f64]),
    ) {
        let batched = outputs.iter().any(|o| batched(&o.source));
        if batched && self.pending_times.is_empty() {
            self.pending_first = recorder.len();
        }
        recorder.record_with(s.time, |k, row| {
            let o = &outputs[k];
            match &o.source {
                OutputSource::SystemWork => work(row),
                OutputSource::Stress(p) if batched_probe(p) => {
                    p.push_state(system, s.q.as_slice(), &mut self.states[k])
                }
                _ => self.evaluate_row(system, k, o, s, row),
            }
        });
        if batched {
            self.pending_times.push(s.time);
            if self.pending_times.len() >= BATCH_ROWS {
                self.flush(outputs, recorder);
            }
        }
    }

    /// Evaluates the pending rows of the modal stress outputs of `outputs` (the plans this
    /// history records) into their rows of `recorder` as one matrix–matrix product per output
    /// (docs/theory.md §13.14), and books their von Mises stresses into the hot-spot peaks.
    /// Called by [`OutputHistory::record`] when a batch is full, and by the run before
    /// anything reads the recorder or the hot spots (the end of a run, every step of the
    /// [`crate::simulation::Simulation`] facade).
    pub fn flush(&mut self, outputs: &[crate::scene::OutputPlan], recorder: &mut Recorder) {
        let count = self.pending_times.len();
        if count == 0 {
            return;
        }
        let times = &self.pending_times;
        for (k, o) in outputs.iter().enumerate() {
            let OutputSource::Stress(p) = &o.source else {
                continue;
            };
            if !batched_probe(p) {
                continue;
            }
            let out = recorder.rows_mut(k, self.pending_first, count);
            let (states, scratch) = (&self.states[k], &mut self.scratch[k]);
            if p.quantity() == Quantity::MaxVonMises {
                let peaks = self.peaks[k]
                    .get_or_insert_with(|| crate::stress::NodePeaks::new(p.nodes().len()));
                p.evaluate_block(states, count, scratch, Some((peaks, times)), out);
            } else {
                p.evaluate_block(states, count, scratch, None, out);
            }
            self.states[k].clear();
        }
        self.pending_times.clear();
    }

    /// Rows recorded whose modal stress values are not yet evaluated ([`OutputHistory::flush`]).
    pub fn pending_rows(&self) -> usize {
        self.pending_times.len()
    }

    /// The rows of `outputs` at state `s`, continuous with the previous call's rows.
    pub fn evaluate(
        &mut self,
        system: &System,
        outputs: &[crate::scene::OutputPlan],
        s: &State,
    ) -> Vec<Vec<f64>> {
        outputs
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let mut row = vec![0.0; o.columns.len()];
                self.evaluate_row(system, k, o, s, &mut row);
                row
            })
            .collect()
    }

    /// The row of output `k` (`output`, the k-th plan this history evaluates) at state `s`
    /// into `row` (its width, e.g. a slot of [`Recorder::record_with`]), continuous with the
    /// previous call's row of the same output. A stress output is evaluated in one pass over
    /// its nodes straight into `row` (docs/theory.md §13.12); only the orientation and joint
    /// outputs keep a copy of their row for the next one.
    pub fn evaluate_row(
        &mut self,
        system: &System,
        k: usize,
        output: &crate::scene::OutputPlan,
        s: &State,
        row: &mut [f64],
    ) {
        let (q, v) = (s.q.as_slice(), s.v.as_slice());
        if let OutputSource::Stress(p) = &output.source {
            let scratch = &mut self.scratch[k];
            if p.quantity() == Quantity::MaxVonMises {
                // every node's von Mises stress once: the row and the peaks
                let peaks = self.peaks[k]
                    .get_or_insert_with(|| crate::stress::NodePeaks::new(p.nodes().len()));
                let book = |i, squared| peaks.observe_squared(i, s.time, squared);
                p.evaluate_peak_into(system, q, v, scratch, book, row);
            } else {
                p.evaluate_peak_into(system, q, v, scratch, |_, _| {}, row);
            }
            return;
        }
        if crate::marker_rows::write_marker_row(system, &output.source, s, row) {
            return; // a marker's translation or angular velocity, no temporary row
        }
        let values = continuous(system, &output.source, s, self.previous[k].as_deref());
        row.copy_from_slice(&values);
        if needs_previous(&output.source) {
            let prev = self.previous[k].get_or_insert_with(Vec::new);
            prev.clear();
            prev.extend_from_slice(row);
        }
    }

    /// The hot-spot table of every `max_von_mises` output of `outputs` (the plans this
    /// history evaluated), in output order: the `n` nodes with the largest peak von Mises
    /// stress over the rows evaluated (`hot_spots = n` of the output,
    /// [`crate::stress::StressProbe::hot_spots`]), largest first.
    pub fn hot_spots(&self, outputs: &[crate::scene::OutputPlan]) -> Vec<HotSpots> {
        outputs
            .iter()
            .zip(&self.peaks)
            .filter_map(|(o, peaks)| {
                let OutputSource::Stress(p) = &o.source else {
                    return None;
                };
                if p.quantity() != Quantity::MaxVonMises {
                    return None;
                }
                let rows = peaks
                    .as_ref()
                    .map(|pk| pk.largest(p.hot_spots()))
                    .unwrap_or_default()
                    .into_iter()
                    .map(|(k, peak, time)| HotSpot {
                        node: p.nodes()[k],
                        peak,
                        time,
                        position: p.position(k),
                    })
                    .collect();
                Some(HotSpots {
                    output: o.name.clone(),
                    at: o.at.clone(),
                    rows,
                })
            })
            .collect()
    }
}

/// True for a stress output whose rows are evaluated in batches ([`OutputHistory::flush`]).
fn batched(src: &OutputSource) -> bool {
    matches!(src, OutputSource::Stress(p) if batched_probe(p))
}

/// True for a probe whose rows are evaluated in batches (a modal body's).
fn batched_probe(p: &crate::stress::StressProbe) -> bool {
    p.batch_state().is_some()
}

/// True for the outputs whose row depends on the previous one ([`continuous`]).
fn needs_previous(src: &OutputSource) -> bool {
    matches!(
        src,
        OutputSource::JointCoordinates(_)
            | OutputSource::Marker {
                quantity: Quantity::EulerParameters | Quantity::TaitBryan,
                ..
            }
    )
}

/// [`evaluate_output`], with orientation outputs continuous with `previous`.
fn continuous(
    system: &System,
    src: &OutputSource,
    s: &State,
    previous: Option<&[f64]>,
) -> Vec<f64> {
    use flexbody_io::scene::Quantity as Q;
    if let (OutputSource::JointCoordinates(_), Some(prev)) = (src, previous) {
        // angles unwrapped against the previous row (whole turns), translations as they are
        let mut row = evaluate_output(system, src, s);
        for k in 3..6 {
            let turns = ((prev[k] - row[k]) / std::f64::consts::TAU).round();
            row[k] += turns * std::f64::consts::TAU;
        }
        return row;
    }
    let (
        OutputSource::Marker {
            marker,
            quantity: quantity @ (Q::EulerParameters | Q::TaitBryan),
            ..
        },
        Some(prev),
    ) = (src, previous)
    else {
        return evaluate_output(system, src, s);
    };
    let r = system
        .marker_kinematics(marker, s.q.as_slice(), s.v.as_slice())
        .rotation;
    if *quantity == Q::EulerParameters {
        let p = Vector4::from_column_slice(prev);
        euler_parameters_continuous(&r, Some(&p))
            .as_slice()
            .to_vec()
    } else {
        tait_bryan_continuous(&r, &Vector3::from_column_slice(prev))
            .as_slice()
            .to_vec()
    }
}

/// Result of a run.
pub struct RunResult {
    /// Recorded outputs.
    pub recorder: Recorder,
    /// Summary.
    pub summary: RunSummary,
    /// Final state.
    pub state: State,
    /// Integrator counters.
    pub stats: Stats,
    /// The energy balance at the end (docs/theory.md §17): work done, E(0), the drift's scale.
    pub balance: BalanceSummary,
}

/// The energy balance of a run at its last accepted state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BalanceSummary {
    /// Dissipated and external work up to the end \[J\].
    pub work: Work,
    /// Energy E(0) at the start \[J\].
    pub initial_energy: f64,
    /// The drift's scale max over t of max(T + U, |V − V(0)|, W_diss, |W_ext|) \[J\].
    pub scale: f64,
}

/// Integrates a built scene from its initial state to the end time; `progress` is called after
/// each step with the time reached.
pub fn run(
    built: &Built,
    scene_name: &str,
    progress: &mut dyn FnMut(f64),
) -> Result<RunResult, RuntimeError> {
    run_with(built, scene_name, progress, &mut |_, _, _| Ok(()))
}

/// Something that looks at the state after every step (and at t = 0, step 0), e.g. a writer of
/// animation frames; an error stops the run.
pub type Observer<'a> = dyn FnMut(&System, &State, usize) -> Result<(), RuntimeError> + 'a;

/// [`run`] with an `observer` called with (system, state, step index) at t = 0 and after each
/// step.
pub fn run_with(
    built: &Built,
    scene_name: &str,
    progress: &mut dyn FnMut(f64),
    observer: &mut Observer,
) -> Result<RunResult, RuntimeError> {
    let outcome = run_partial(built, scene_name, progress, observer, None)?;
    match outcome.error {
        Some(e) => Err(e),
        None => Ok(outcome.result),
    }
}

/// A run that may have ended early: the results up to the last accepted step, and the error
/// that stopped it (None: it reached its end time or was interrupted, see `summary.status`).
pub struct RunOutcome {
    /// Outputs and summary up to where the run got (`summary.status` says how it ended).
    pub result: RunResult,
    /// The error that stopped the run, if any.
    pub error: Option<RuntimeError>,
}

/// [`run_with`] that keeps the results up to a failure, and stops cleanly (status
/// `interrupted at t = …`) when `stop` becomes true (e.g. on Ctrl-C). Errors before the first step
/// (inconsistent initial state) are returned as `Err`.
pub fn run_partial(
    built: &Built,
    scene_name: &str,
    progress: &mut dyn FnMut(f64),
    observer: &mut Observer,
    stop: Option<&std::sync::atomic::AtomicBool>,
) -> Result<RunOutcome, RuntimeError> {
    let sys = &built.system;
    let start = Instant::now();
    let mut core = RunCore::start(built, scene_name)?;
    observer(sys, &core.at.state, 0)?;
    let mut failure: Option<RuntimeError> = None;
    let mut status = STATUS_COMPLETE.to_string();
    for k in 1..=core.n_steps {
        if stop.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed)) {
            status = format!("interrupted at t = {} s", core.at.state.time);
            break;
        }
        let stepped = core
            .step(built)
            .and_then(|()| observer(sys, &core.at.state, k));
        if let Err(e) = stepped {
            status = format!("failed at t = {} s: {e}", core.at.state.time);
            failure = Some(e);
            break;
        }
        progress(core.at.state.time);
    }
    core.flush(built);
    let wall = start.elapsed().as_secs_f64();
    let summary = core.summary(built, wall, status);
    Ok(RunOutcome {
        result: RunResult {
            summary,
            stats: core.stats(),
            balance: core.balance(),
            state: core.at.state,
            recorder: core.recorder,
        },
        error: failure,
    })
}
