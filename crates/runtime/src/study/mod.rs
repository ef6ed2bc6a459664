//! The error-against-run-time study (`simulate --study`): run the scene's `[study]` reference
//! and every variant as normal runs (results kept in memory), compare each variant's position
//! outputs with the reference at common times (matched by name; outputs whose columns depend on
//! the formulation are left out and named), and report wall time, steps, Newton iterations,
//! energy drift and error per run ([`csv`], [`svg`]). A variant that cannot be built or run is
//! a failed row; the study goes on. Wall times are measured per run with `Instant` (build +
//! integration); short runs are repeated and the best kept ([`repeats`]).

pub mod compare;
pub mod csv;
pub mod error;
mod file;
pub mod jobs;
pub mod notes;
pub mod repeats;
#[cfg(feature = "plots")]
pub mod svg;
pub mod variant;

#[cfg(feature = "plots")]
use std::path::{Path, PathBuf};

use flexbody_io::results::{Recorder, RunSummary};
use flexbody_io::scene::{BodyModel, Formulation, Scene, StudyRun};

pub use error::{StudyError, VariantError};
pub use repeats::StudyOptions;
pub use variant::{apply, with_formulation};

use compare::{common_times, compared_outputs, is_compared, output_times, ComparedOutput};

/// What one run of a study cost and how far it is from the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Best wall time of build (reading body files) and integration over the repeats \[s\].
    pub wall_time_s: f64,
    /// How many times the run was made to take the best wall time of ([`repeats`]).
    pub repeats: usize,
    /// Time steps of the scene's grid that were made (end_time / step for a complete run;
    /// sub-steps of halved steps are not counted).
    pub steps: u64,
    /// Step attempts Newton did not converge (each redone as two half steps).
    pub rejected_steps: u64,
    /// Newton iterations, all steps.
    pub newton_iterations: u64,
    /// Largest |E(t) − E(0)| relative to the largest kinetic + elastic energy of the run.
    pub energy_drift: f64,
    /// Linearity figure of the run: the largest peak elastic displacement / body size of its
    /// flexible bodies (NaN without any; docs/theory.md §18.9).
    pub linearity: f64,
    /// Position error relative to the reference's range of motion (max over compared outputs).
    pub error: f64,
    /// Per compared output (order of [`StudyReport::compared`]).
    pub output_errors: Vec<f64>,
    /// Relative stress error, if the scene has stress outputs.
    pub stress_error: Option<f64>,
    /// Per stress output of the reference (name, relative stress error), in scene order: the
    /// terms of `stress_error` (those of [`StudyReport::stress_columns`] are in study.csv).
    pub stress_errors: Vec<(String, f64)>,
}

/// One row of the study: a run and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRow {
    /// `reference`, or `v1`, `v2`, … in file order after expansion.
    pub id: String,
    /// `file:line:col` of the entry it came from.
    pub location: String,
    /// Formulation of the bodies it changes (several joined by `+`).
    pub formulation: String,
    /// Mode count of the bodies it changes (their `modes`, else the columns of their body
    /// file's basis), if one count is known for all of them.
    pub modes: Option<usize>,
    /// File name of the body file the run names (`file = ...`), if it names one.
    pub file: Option<String>,
    /// The mechanical model of the bodies it changes that have one (ffrf from the body
    /// file's basis, ffrf-full with its `frame` and `rbe2`), e.g. `arm: frame attached to
    /// interface 'left'; RBE2 faces rigid`; several joined by ` | `, `None` if none has one.
    pub model: Option<String>,
    /// Time step \[s\].
    pub step: f64,
    /// Spectral radius at infinity of generalized-α.
    pub rho_inf: f64,
    /// The figures, or why the run failed (the message names the variant and the place).
    pub outcome: Result<RunFigures, String>,
}

impl StudyRow {
    /// Name of the series the row belongs to: the formulation, with the body file, step, ρ∞,
    /// frame and RBE2 choice when the run overrides them (everything but the mode count), e.g.
    /// "ffrf, free.h5" or "ffrf-full, frame buckens".
    pub fn series(&self, run: &StudyRun) -> String {
        let mut parts = vec![self.formulation.clone()];
        if let Some(f) = &self.file {
            parts.push(f.clone());
        }
        if run.step.is_some() {
            parts.push(format!("h = {:e} s", self.step));
        }
        if run.rho_inf.is_some() {
            parts.push(format!("ρ∞ = {}", self.rho_inf));
        }
        if let Some(f) = &run.frame {
            parts.push(format!("frame {}", f.value.text()));
        }
        if let Some(r) = &run.rbe2 {
            parts.push(format!("RBE2 {}", r.value.text()));
        }
        parts.join(", ")
    }

    /// Point label for plots: the formulation and mode count, then what else the run
    /// overrides, e.g. "acf", "ffrf 16 modes", "ffrf 8 modes, h = 5e-4 s".
    pub fn label(&self, run: &StudyRun) -> String {
        let mut head = self.formulation.clone();
        if let Some(m) = self.modes {
            head.push_str(&format!(" {m} mode{}", if m == 1 { "" } else { "s" }));
        }
        let series = self.series(run);
        match series.strip_prefix(&self.formulation) {
            Some(rest) => format!("{head}{rest}"),
            None => head,
        }
    }
}

/// An output of the scene that the error is not measured on, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct LeftOut {
    /// Output name.
    pub name: String,
    /// Why it is not compared, and which runs do not record it at all.
    pub reason: String,
}

/// The result of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// The scene file.
    pub scene: String,
    /// Names of the outputs the error is measured on.
    pub compared: Vec<String>,
    /// Stress outputs whose error enters `stress_error` but not `error` (a scene with
    /// `position` outputs): each has its column `error_<output>` after those of `compared`.
    pub stress_columns: Vec<String>,
    /// Position outputs left out because the reference does not move there.
    pub still: Vec<String>,
    /// The other outputs of the scene, left out of the comparison by name, with the reason.
    pub left_out: Vec<LeftOut>,
    /// Warnings about runs, each prefixed with the run's id: a `modes` that splits a
    /// degenerate pair of frequencies ([`notes::degenerate_warnings`]).
    pub warnings: Vec<String>,
    /// The reference run (its error is against itself: 0).
    pub reference: StudyRow,
    /// The variants, in order.
    pub variants: Vec<StudyRow>,
    /// Point labels of the variants (same order), see [`StudyRow::label`].
    pub labels: Vec<String>,
    /// Series names of the variants (same order), see [`StudyRow::series`].
    pub series: Vec<String>,
}

impl StudyReport {
    /// The reference and the variants, in CSV order.
    pub fn rows(&self) -> impl Iterator<Item = &StudyRow> {
        std::iter::once(&self.reference).chain(&self.variants)
    }
}

/// One study run, ready to go.
struct Planned<'a> {
    id: String,
    run: &'a StudyRun,
    location: String,
    /// The transformed scene, or why it cannot be made.
    scene: Result<Scene, VariantError>,
    /// Outputs removed from the run's scene because its bodies cannot give them (name, why).
    dropped: Vec<(String, String)>,
}

fn plan<'a>(scene: &Scene, id: String, run: &'a StudyRun) -> Planned<'a> {
    let mut dropped = Vec::new();
    let varied = apply(scene, run).map(|mut s| {
        dropped = variant::drop_unrecordable(&mut s);
        s
    });
    Planned {
        id,
        run,
        location: scene.locate(&run.span),
        scene: varied,
        dropped,
    }
}

/// Formulation and mode count of the bodies `run` changes, as they are in `varied`.
fn describe(original: &Scene, varied: &Scene, run: &StudyRun) -> (String, Option<usize>) {
    let mut names = variant::targets(original, run);
    if names.is_empty() {
        names = varied.bodies.iter().map(|b| b.name.value.clone()).collect();
    }
    let bodies: Vec<_> = varied
        .bodies
        .iter()
        .filter(|b| names.contains(&b.name.value))
        .collect();
    let mut formulations: Vec<&str> = bodies.iter().map(|b| b.formulation().name()).collect();
    formulations.dedup();
    let modes: Vec<Option<usize>> = bodies.iter().map(|b| used_modes(b)).collect();
    let mode = match modes.first() {
        Some(Some(m)) if modes.iter().all(|x| *x == Some(*m)) => Some(*m),
        _ => None,
    };
    (formulations.join("+"), mode)
}

/// The mode count a body runs with: its `modes`, or for an ffrf body without one the
/// number of columns of its body file's basis (what `reduce` reports as modes; for a
/// Craig–Bampton basis the fixed-interface modes plus the static modes it keeps).
/// `None` for a body without modes, or a file whose basis cannot be read (the run says why).
fn used_modes(body: &flexbody_io::scene::Body) -> Option<usize> {
    match (&body.model, variant::body_modes(body)) {
        (_, Some(m)) => Some(m),
        (BodyModel::Ffrf(f), None) => flexbody_io::body::BodyReader::open(&f.file.value)
            .and_then(|r| r.mode_count())
            .ok()
            .flatten(),
        _ => None,
    }
}

/// The frame and interface model of the bodies `run` changes, as they are in `varied`
/// (docs/theory.md §4.4, §5.5): what the error of the run against another contains besides
/// truncation when the two differ.
fn model_of(original: &Scene, varied: &Scene, run: &StudyRun) -> Option<String> {
    use crate::load_ffrf_full::{chosen_model, ModelChoice};
    let mut names = variant::targets(original, run);
    if names.is_empty() {
        names = varied.bodies.iter().map(|b| b.name.value.clone()).collect();
    }
    let parts: Vec<String> = varied
        .bodies
        .iter()
        .filter(|b| names.contains(&b.name.value))
        .filter_map(|b| {
            let (path, choice) = match &b.model {
                BodyModel::Ffrf(f) => (&f.file.value, ModelChoice::default()),
                BodyModel::Full(f) if f.formulation == Formulation::FfrfFull => {
                    (&f.file.value, crate::scene::model_choice(f))
                }
                _ => return None,
            };
            let r = flexbody_io::body::BodyReader::open(path).ok()?;
            let m = chosen_model(&r, &choice).ok()?;
            Some(format!("{}: {}", b.name.value, m.describe()))
        })
        .collect();
    (!parts.is_empty()).then(|| parts.join(" | "))
}

/// A planned run's row before it runs: what it is.
fn row_of(original: &Scene, p: &Planned) -> StudyRow {
    let s = p.scene.as_ref().unwrap_or(original);
    let (formulation, modes) = match &p.scene {
        Ok(v) => describe(original, v, p.run),
        Err(_) => (
            p.run
                .formulation
                .as_ref()
                .map_or_else(|| "?".to_string(), |f| f.value.clone()),
            p.run.modes.as_ref().map(|m| m.value),
        ),
    };
    StudyRow {
        id: p.id.clone(),
        location: p.location.clone(),
        formulation,
        modes,
        model: p
            .scene
            .as_ref()
            .ok()
            .and_then(|v| model_of(original, v, p.run)),
        file: p.run.file.as_ref().map(|f| {
            f.value.file_name().map_or_else(
                || f.value.display().to_string(),
                |n| n.to_string_lossy().to_string(),
            )
        }),
        step: p.run.step.as_ref().map_or(s.simulation.step, |h| h.value),
        rho_inf: p
            .run
            .rho_inf
            .as_ref()
            .map_or(s.simulation.rho_inf, |r| r.value),
        outcome: Err(String::new()),
    }
}

/// A finished run: its outputs, its summary, and the best wall time over `repeats` runs.
struct Executed {
    recorder: Recorder,
    summary: RunSummary,
    wall: f64,
    repeats: usize,
}

/// Builds and runs a scene once; the outputs, the summary and the wall time of build + run.
fn execute_once(scene: &Scene, name: &str) -> Result<(Recorder, RunSummary, f64), String> {
    let start = std::time::Instant::now();
    let built = crate::scene::build(scene).map_err(|e| e.to_string())?;
    let r = crate::run::run(&built, name, &mut |_| {}).map_err(|e| e.to_string())?;
    Ok((r.recorder, r.summary, start.elapsed().as_secs_f64()))
}

/// Builds and runs a scene, repeated as [`repeats::count`] says for its first wall time; the
/// first run's outputs (the runs are deterministic) and the best wall time.
fn execute(scene: &Scene, name: &str, options: &StudyOptions) -> Result<Executed, String> {
    let (recorder, summary, first) = execute_once(scene, name)?;
    let n = repeats::count(first, options);
    let mut wall = first;
    for _ in 1..n {
        let (_, _, w) = execute_once(scene, name)?;
        wall = wall.min(w);
    }
    Ok(Executed {
        recorder,
        summary,
        wall,
        repeats: n,
    })
}

/// Runs the `[study]` of `scene` with the default [`StudyOptions`] (`max_repeats` from the
/// scene when it sets it); see [`run_study_with`].
pub fn run_study(
    scene: &Scene,
    on_row: &mut dyn FnMut(&StudyRow),
) -> Result<StudyReport, StudyError> {
    run_study_with(scene, &scene_options(scene), on_row)
}

/// The default [`StudyOptions`] with `max_repeats` from the scene's `[study]` when it sets it.
pub fn scene_options(scene: &Scene) -> StudyOptions {
    let mut options = StudyOptions::default();
    if let Some(n) = scene.study.as_ref().and_then(|s| s.max_repeats.as_ref()) {
        options.max_repeats = n.value;
    }
    options
}

/// Runs the `[study]` of `scene`: the reference, then every variant in order. `on_row` is
/// called after each run (reference first) with its row, e.g. to print progress.
///
/// Fails before any run when the scene has no study or no position output, when a variant's
/// output times are not on the reference's grid; after the reference run when it fails or
/// does not move. Failures of variants are rows, not errors.
pub fn run_study_with(
    scene: &Scene,
    options: &StudyOptions,
    on_row: &mut dyn FnMut(&StudyRow),
) -> Result<StudyReport, StudyError> {
    let p = prepare(scene)?;
    let done =
        execute(&p.reference_scene, &p.name, options).map_err(|reason| StudyError::Reference {
            at: p.reference.location.clone(),
            reason,
        })?;
    if let Some(dir) = &options.results_dir {
        keep_results(dir, &p.reference.id, &done).map_err(|source| StudyError::KeepResults {
            run: p.reference.id.clone(),
            source,
        })?;
    }
    if let Some(dir) = &options.csv_dir {
        keep_csv(dir, &p.reference.id, &done).map_err(|source| StudyError::KeepResults {
            run: p.reference.id.clone(),
            source,
        })?;
    }
    assemble(scene, &p, &done, on_row, &mut |cx, emit| {
        run_variants(&p.variants, cx, options, emit)
    })
}

/// A study planned and checked, before any run.
struct Prepared<'a> {
    /// The scene file, as given.
    name: String,
    reference: Planned<'a>,
    /// The reference's scene ([`prepare`] refuses a reference that cannot be made).
    reference_scene: Scene,
    variants: Vec<Planned<'a>>,
}

impl Prepared<'_> {
    /// Every run, reference first: job index 0 is the reference, K is variant vK.
    fn runs(&self) -> impl Iterator<Item = &Planned<'_>> {
        std::iter::once(&self.reference).chain(&self.variants)
    }
}

/// Plans the reference and the variants and refuses what can be refused before any run: no
/// study, no position output, a reference that cannot be made, output grids that do not match.
fn prepare(scene: &Scene) -> Result<Prepared<'_>, StudyError> {
    let name = scene.path().display().to_string();
    let study = scene.study.as_ref().ok_or_else(|| StudyError::NoStudy {
        scene: name.clone(),
    })?;
    let measured = |q: &str| is_compared(q) || compare::is_stress_compared(q);
    if !scene.outputs.iter().any(|o| measured(o.quantity.name())) {
        return Err(StudyError::NothingToCompare { scene: name });
    }
    let reference = plan(scene, "reference".to_string(), &study.reference);
    let reference_scene = reference.scene.clone().map_err(|e| StudyError::Reference {
        at: reference.location.clone(),
        reason: e.to_string(),
    })?;
    let variants: Vec<Planned> = study
        .variants
        .iter()
        .enumerate()
        .map(|(i, run)| plan(scene, format!("v{}", i + 1), run))
        .collect();
    check_grids(scene, &reference_scene, &variants)?;
    Ok(Prepared {
        name,
        reference,
        reference_scene,
        variants,
    })
}

/// What hands the variants' outcomes to the report, in any order, each with its index.
type VariantSource<'s> =
    dyn FnMut(&VariantContext, &mut dyn FnMut(usize, Result<RunFigures, String>)) + 's;

/// The report of a study whose reference run is `done`: the reference's row, then one row per
/// variant from `outcomes` (run here, or read from finished jobs), `on_row` after each.
fn assemble(
    scene: &Scene,
    p: &Prepared,
    done: &Executed,
    on_row: &mut dyn FnMut(&StudyRow),
    outcomes: &mut VariantSource,
) -> Result<StudyReport, StudyError> {
    let (compared, still) = compared_outputs(&done.recorder);
    if compared.is_empty() {
        return Err(StudyError::NoMotion {
            scene: p.name.clone(),
            outputs: still.join(", "),
        });
    }
    let mut ref_row = row_of(scene, &p.reference);
    ref_row.outcome = compare_run(&done.recorder, done, &compared);
    on_row(&ref_row);
    let mut rows = Vec::with_capacity(p.variants.len());
    let (mut labels, mut series) = (Vec::new(), Vec::new());
    let context = VariantContext {
        name: &p.name,
        reference: &done.recorder,
        compared: &compared,
    };
    outcomes(&context, &mut |i, outcome| {
        let v = &p.variants[i];
        let mut row = row_of(scene, v);
        row.outcome = outcome.map_err(|why| format!("variant {} ({}): {why}", v.id, v.location));
        on_row(&row);
        labels.push(row.label(v.run));
        series.push(row.series(v.run));
        rows.push(row);
    });
    Ok(StudyReport {
        scene: p.name.clone(),
        compared: compared.iter().map(|o| o.name.clone()).collect(),
        stress_columns: compare::stress_columns_of(&done.recorder, &compared, &still),
        still,
        left_out: left_out(scene, &p.reference, &p.variants),
        warnings: notes::degenerate_warnings(
            p.runs().map(|r| (r.id.as_str(), r.scene.as_ref().ok())),
        ),
        reference: ref_row,
        variants: rows,
        labels,
        series,
    })
}

/// Refuses output grids that cannot be compared, before spending any time.
fn check_grids(scene: &Scene, ref_scene: &Scene, variants: &[Planned]) -> Result<(), StudyError> {
    let grid = |s: &Scene| {
        let sim = &s.simulation;
        output_times(sim.end_time, sim.step, sim.output_every)
    };
    let ref_times = grid(ref_scene);
    for v in variants {
        if let Ok(s) = &v.scene {
            common_times(&ref_times, &grid(s)).map_err(|detail| StudyError::Times {
                at: v
                    .run
                    .step
                    .as_ref()
                    .map_or(v.location.clone(), |h| scene.locate(&h.span)),
                variant: v.id.clone(),
                detail,
            })?;
        }
    }
    Ok(())
}

/// The scene's outputs that are not compared, each with its reason and the runs that do not
/// record it.
fn left_out(scene: &Scene, reference: &Planned, variants: &[Planned]) -> Vec<LeftOut> {
    let mut out = Vec::new();
    for o in &scene.outputs {
        let Some(reason) = compare::left_out_reason(o.quantity.name()) else {
            continue;
        };
        let mut reason = reason.to_string();
        let missing: Vec<String> = std::iter::once(reference)
            .chain(variants)
            .filter_map(|p| {
                p.dropped
                    .iter()
                    .find(|(n, _)| *n == o.name.value)
                    .map(|(_, why)| format!("{} ({why})", p.id))
            })
            .collect();
        if !missing.is_empty() {
            reason.push_str(&format!("; not recorded by {}", missing.join(", ")));
        }
        out.push(LeftOut {
            name: o.name.value.clone(),
            reason,
        });
    }
    out
}

/// The figures of a finished run against the reference's outputs.
fn compare_run(
    reference: &Recorder,
    run: &Executed,
    compared: &[ComparedOutput],
) -> Result<RunFigures, String> {
    let pairs = common_times(reference.times(), run.recorder.times())?;
    let e = compare::errors(reference, &run.recorder, compared, &pairs)?;
    let s = &run.summary;
    Ok(RunFigures {
        wall_time_s: run.wall,
        repeats: run.repeats,
        steps: scene_steps(s),
        rejected_steps: s.rejected_steps,
        newton_iterations: s.newton_iterations,
        energy_drift: s.energy_drift,
        linearity: s.linearity,
        error: e.error,
        output_errors: e.per_output,
        stress_error: e.stress,
        stress_errors: e.per_stress,
    })
}

/// Steps of the scene's grid a run made: simulated time / step (the integrator's own count
/// adds one for every halved step, as it makes two half steps).
fn scene_steps(s: &RunSummary) -> u64 {
    if s.step > 0.0 && s.simulated_time_s.is_finite() {
        (s.simulated_time_s / s.step).round() as u64
    } else {
        s.steps
    }
}

/// What every variant run compares against.
struct VariantContext<'a> {
    name: &'a str,
    reference: &'a Recorder,
    compared: &'a [ComparedOutput],
}

/// Runs every variant, `options.jobs` at a time (each on its own thread, taking the next
/// variant when it is done), and hands the outcomes to `emit` in variant order as soon as all
/// earlier ones are in: the same rows, in the same order, as one at a time.
fn run_variants(
    variants: &[Planned],
    cx: &VariantContext,
    options: &StudyOptions,
    emit: &mut dyn FnMut(usize, Result<RunFigures, String>),
) {
    let jobs = options.jobs.clamp(1, variants.len().max(1));
    let one = |v: &Planned| run_variant(v, cx.name, options, cx.reference, cx.compared);
    if jobs == 1 {
        for (i, v) in variants.iter().enumerate() {
            emit(i, one(v));
        }
        return;
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let send = send.clone();
            let (next, one) = (&next, &one);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(v) = variants.get(i) else { break };
                if send.send((i, one(v))).is_err() {
                    break;
                }
            });
        }
        drop(send);
        let mut waiting = std::collections::BTreeMap::new();
        let mut due = 0;
        for (i, outcome) in receive {
            waiting.insert(i, outcome);
            while let Some(outcome) = waiting.remove(&due) {
                emit(due, outcome);
                due += 1;
            }
        }
    });
}

/// Builds, runs and compares one variant.
fn run_variant(
    v: &Planned,
    name: &str,
    options: &StudyOptions,
    reference: &Recorder,
    compared: &[ComparedOutput],
) -> Result<RunFigures, String> {
    let s = v.scene.as_ref().map_err(|e| e.to_string())?;
    let done = execute(s, name, options)?;
    if let (Some(dir), true) = (&options.results_dir, options.keep_variants) {
        keep_results(dir, &v.id, &done).map_err(|e| format!("cannot keep its results: {e}"))?;
    }
    if let (Some(dir), true) = (&options.csv_dir, options.keep_variants) {
        keep_csv(dir, &v.id, &done).map_err(|e| format!("cannot write its CSV files: {e}"))?;
    }
    compare_run(reference, &done, compared)
}

/// Writes the results of run `id` as `<dir>/<id>.h5` (the format of `simulate -o`, written
/// whole via a temporary file), making `dir` if missing.
fn keep_results(
    dir: &std::path::Path,
    id: &str,
    run: &Executed,
) -> Result<(), flexbody_io::results::ResultsError> {
    if let Err(source) = std::fs::create_dir_all(dir) {
        return Err(flexbody_io::results::ResultsError::Io {
            path: dir.to_path_buf(),
            action: "cannot create the study folder for the kept results",
            source,
        });
    }
    let path = dir.join(format!("{id}.h5"));
    flexbody_io::results::write_hdf5(&path, &run.recorder, &run.summary)
}

/// Writes the outputs of run `id` as CSV into `<dir>/<id>/` (one `<output>.csv` per output, the
/// files of `simulate --csv`), making the folders if missing.
fn keep_csv(
    dir: &std::path::Path,
    id: &str,
    run: &Executed,
) -> Result<(), flexbody_io::results::ResultsError> {
    flexbody_io::results::write_csv(&dir.join(id), &run.recorder).map(|_| ())
}

/// Writes `study.csv` and `study.svg` into `dir` (feature `plots`, on by default) (created if missing); returns their paths.
#[cfg(feature = "plots")]
pub fn write_study(dir: &Path, report: &StudyReport) -> Result<[PathBuf; 2], StudyError> {
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
        path: dir.to_path_buf(),
        action: "cannot create the study folder; check the path and that its parent is writable",
        source,
    })?;
    let csv_path = dir.join("study.csv");
    file::write_whole(&csv_path, csv::study_csv(report).as_bytes())?;
    let svg_path = dir.join("study.svg");
    let svg = svg::study_svg(report, &svg_path)?;
    file::write_whole(&svg_path, svg.as_bytes())?;
    Ok([csv_path, svg_path])
}
