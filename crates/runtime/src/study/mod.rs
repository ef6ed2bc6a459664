//! The error-against-run-time study (`simulate --study`): run the scene's `[study]` reference
//! and every variant as normal runs (results kept in memory), compare each variant's position
//! outputs with the reference at common times, and report wall time, steps, Newton iterations
//! and error per run ([`csv`], [`svg`]). A variant that cannot be built or run is a failed row;
//! the study goes on. Wall times are measured per run with `Instant` (build + integration) and
//! are as noisy as the machine.

pub mod compare;
pub mod csv;
pub mod error;
mod file;
pub mod svg;
pub mod variant;

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexbody_io::results::Recorder;
use flexbody_io::scene::{Scene, StudyRun};

pub use error::{StudyError, VariantError};
pub use variant::{apply, with_formulation};

use compare::{common_times, compared_outputs, is_compared, output_times, ComparedOutput};

/// What one run of a study cost and how far it is from the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Wall time of build (reading body files) and integration \[s\].
    pub wall_time_s: f64,
    /// Accepted time steps.
    pub steps: u64,
    /// Newton iterations, all steps.
    pub newton_iterations: u64,
    /// Position error relative to the reference's range of motion (max over compared outputs).
    pub error: f64,
    /// Per compared output (order of [`StudyReport::compared`]).
    pub output_errors: Vec<f64>,
    /// Relative stress error, if the scene has stress outputs.
    pub stress_error: Option<f64>,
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
    /// Mode count of the bodies it changes, if one count is known for all of them.
    pub modes: Option<usize>,
    /// Time step \[s\].
    pub step: f64,
    /// Spectral radius at infinity of generalized-α.
    pub rho_inf: f64,
    /// The figures, or why the run failed (the message names the variant and the place).
    pub outcome: Result<RunFigures, String>,
}

impl StudyRow {
    /// Point label for plots: "16 modes", with the step and ρ∞ when they were overridden.
    pub fn label(&self, run: &StudyRun) -> String {
        let mut parts = Vec::new();
        if let Some(m) = self.modes {
            parts.push(format!("{m} mode{}", if m == 1 { "" } else { "s" }));
        }
        if run.step.is_some() {
            parts.push(format!("h = {:e} s", self.step));
        }
        if run.rho_inf.is_some() {
            parts.push(format!("ρ∞ = {}", self.rho_inf));
        }
        if parts.is_empty() {
            self.id.clone()
        } else {
            parts.join(", ")
        }
    }
}

/// The result of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    /// The scene file.
    pub scene: String,
    /// Names of the outputs the error is measured on.
    pub compared: Vec<String>,
    /// Position outputs left out because the reference does not move there.
    pub still: Vec<String>,
    /// The reference run (its error is against itself: 0).
    pub reference: StudyRow,
    /// The variants, in order.
    pub variants: Vec<StudyRow>,
    /// Point labels of the variants (same order), see [`StudyRow::label`].
    pub labels: Vec<String>,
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
}

fn plan<'a>(scene: &Scene, id: String, run: &'a StudyRun) -> Planned<'a> {
    Planned {
        id,
        run,
        location: scene.locate(&run.span),
        scene: apply(scene, run),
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
    let modes: Vec<Option<usize>> = bodies.iter().map(|b| variant::body_modes(b)).collect();
    let mode = match modes.first() {
        Some(Some(m)) if modes.iter().all(|x| *x == Some(*m)) => Some(*m),
        _ => None,
    };
    (formulations.join("+"), mode)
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
        step: p.run.step.as_ref().map_or(s.simulation.step, |h| h.value),
        rho_inf: p
            .run
            .rho_inf
            .as_ref()
            .map_or(s.simulation.rho_inf, |r| r.value),
        outcome: Err(String::new()),
    }
}

/// Builds and runs a scene; wall time, steps, Newton iterations and the outputs.
fn execute(scene: &Scene, name: &str) -> Result<(Recorder, f64, u64, u64), String> {
    let start = Instant::now();
    let built = crate::scene::build(scene).map_err(|e| e.to_string())?;
    let r = crate::run::run(&built, name, &mut |_| {}).map_err(|e| e.to_string())?;
    let wall = start.elapsed().as_secs_f64();
    Ok((
        r.recorder,
        wall,
        r.summary.steps,
        r.summary.newton_iterations,
    ))
}

/// Runs the `[study]` of `scene`: the reference, then every variant in order. `on_row` is
/// called after each run (reference first) with its row, e.g. to print progress.
///
/// Fails before any run when the scene has no study or no position output, when a variant's
/// output times are not on the reference's grid; after the reference run when it fails or
/// does not move. Failures of variants are rows, not errors.
pub fn run_study(
    scene: &Scene,
    on_row: &mut dyn FnMut(&StudyRow),
) -> Result<StudyReport, StudyError> {
    let name = scene.path().display().to_string();
    let study = scene.study.as_ref().ok_or_else(|| StudyError::NoStudy {
        scene: name.clone(),
    })?;
    if !scene.outputs.iter().any(|o| is_compared(o.quantity.name())) {
        return Err(StudyError::NothingToCompare { scene: name });
    }
    let reference = plan(scene, "reference".to_string(), &study.reference);
    let ref_scene = reference
        .scene
        .as_ref()
        .map_err(|e| StudyError::Reference {
            at: reference.location.clone(),
            reason: e.to_string(),
        })?;
    let variants: Vec<Planned> = study
        .variants
        .iter()
        .enumerate()
        .map(|(i, run)| plan(scene, format!("v{}", i + 1), run))
        .collect();
    // refuse grids that cannot be compared before spending any time
    let grid = |s: &Scene| {
        let sim = &s.simulation;
        output_times(sim.end_time, sim.step, sim.output_every)
    };
    let ref_times = grid(ref_scene);
    for v in &variants {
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
    let mut ref_row = row_of(scene, &reference);
    let (ref_rec, wall, steps, newton) =
        execute(ref_scene, &name).map_err(|reason| StudyError::Reference {
            at: reference.location.clone(),
            reason,
        })?;
    let (compared, still) = compared_outputs(&ref_rec);
    if compared.is_empty() {
        return Err(StudyError::NoMotion {
            scene: name,
            outputs: still.join(", "),
        });
    }
    let self_pairs: Vec<(usize, usize)> = (0..ref_rec.len()).map(|i| (i, i)).collect();
    ref_row.outcome = compare_run(&ref_rec, &ref_rec, &compared, &self_pairs)
        .map(|e| figures(e, wall, steps, newton));
    on_row(&ref_row);
    let mut rows = Vec::with_capacity(variants.len());
    let mut labels = Vec::with_capacity(variants.len());
    for v in &variants {
        let mut row = row_of(scene, v);
        row.outcome = run_variant(v, &name, &ref_rec, &compared)
            .map_err(|why| format!("variant {} ({}): {why}", v.id, v.location));
        on_row(&row);
        labels.push(row.label(v.run));
        rows.push(row);
    }
    Ok(StudyReport {
        scene: name,
        compared: compared.iter().map(|o| o.name.clone()).collect(),
        still,
        reference: ref_row,
        variants: rows,
        labels,
    })
}

/// The comparison of two recorders at `pairs`.
fn compare_run(
    reference: &Recorder,
    variant: &Recorder,
    compared: &[ComparedOutput],
    pairs: &[(usize, usize)],
) -> Result<compare::Errors, String> {
    compare::errors(reference, variant, compared, pairs)
}

fn figures(e: compare::Errors, wall: f64, steps: u64, newton: u64) -> RunFigures {
    RunFigures {
        wall_time_s: wall,
        steps,
        newton_iterations: newton,
        error: e.error,
        output_errors: e.per_output,
        stress_error: e.stress,
    }
}

/// Builds, runs and compares one variant.
fn run_variant(
    v: &Planned,
    name: &str,
    reference: &Recorder,
    compared: &[ComparedOutput],
) -> Result<RunFigures, String> {
    let s = v.scene.as_ref().map_err(|e| e.to_string())?;
    let (rec, wall, steps, newton) = execute(s, name)?;
    let pairs = common_times(reference.times(), rec.times())?;
    let e = compare_run(reference, &rec, compared, &pairs)?;
    Ok(figures(e, wall, steps, newton))
}

/// Writes `study.csv` and `study.svg` into `dir` (created if missing); returns their paths.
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
