//! Errors of the study driver: a variant that cannot be made from the scene (the row fails, the
//! study goes on), and what stops the whole study (no reference, nothing to compare, times that
//! do not match, files that cannot be written). Each names the scene place or file.

use std::path::PathBuf;

/// Why a variant's overrides cannot be applied to a body (the study marks the row failed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VariantError {
    /// The formulation is a known name but this build has no implementation of it.
    #[error(
        "body '{body}': formulation {formulation:?} is not available in this build \
         (available: {available})"
    )]
    NotAvailable {
        /// Body name.
        body: String,
        /// The formulation asked for.
        formulation: String,
        /// The formulations this build can switch a body to.
        available: String,
    },
    /// A switch to a formulation that reads a body file, on a body without one.
    #[error(
        "body '{body}': formulation {formulation:?} needs a body file, but this body's mass \
         properties are given in the scene; give it `file = \"...\"`, or leave it out of the \
         variant with `bodies = [...]`"
    )]
    NoFile {
        /// Body name.
        body: String,
        /// The formulation asked for.
        formulation: String,
    },
    /// `modes` for a body whose formulation in this variant has no mode count.
    #[error(
        "body '{body}': `modes` = {modes} does not apply to formulation {formulation:?} (only \
         \"ffrf\" takes a mode count); leave the body out with `bodies = [...]` or drop `modes`"
    )]
    ModesNotApplicable {
        /// Body name.
        body: String,
        /// The formulation of the body in the variant.
        formulation: String,
        /// The mode count asked for.
        modes: usize,
    },
    /// `frame` or `rbe2` on a body that is not ffrf-full in the variant.
    #[error(
        "body '{body}': `{key}` chooses the frame or the RBE2 faces of an ffrf-full body, but \
         the body is {formulation:?} in this run (a reduced body's frame and faces are those of \
         its basis); add `formulation = \"ffrf-full\"` or drop `{key}`"
    )]
    ModelKeyNotApplicable {
        /// Body name.
        body: String,
        /// `frame` or `rbe2`.
        key: &'static str,
        /// The formulation of the body in the variant.
        formulation: String,
    },
    /// Modal damping ratios on a body switched to a formulation without modes of its own.
    #[error(
        "body '{body}': its modal damping ratios do not carry over to formulation \
         {formulation:?}, which damps its coordinates by Rayleigh damping only (the modal \
         damping of the file's modes would be a dense matrix on all of them, \
         docs/theory.md §18.7); compare against a reduced reference with more modes of the file, damped alike \
         (`reference = {{ modes = N }}`), or give the body `damping = {{ rayleigh = [alpha, beta] }}`"
    )]
    ModalDamping {
        /// Body name.
        body: String,
        /// The formulation asked for.
        formulation: String,
    },
    /// Per-mode damping ratios that do not cover the variant's modes.
    #[error(
        "body '{body}': `damping.modal` gives {given} ratios but the variant uses {modes} \
         modes; give at least {modes} ratios, or one for all (`modal = ratio`)"
    )]
    DampingRatios {
        /// Body name.
        body: String,
        /// Ratios in the scene.
        given: usize,
        /// Modes of the variant.
        modes: usize,
    },
}

/// Why a study cannot be run or written.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// `--study` on a scene without `[study]`.
    #[error(
        "{scene}: the scene has no [study] table; add one with `variants = [...]` \
         (docs/scene-format.md, section `[study]`)"
    )]
    NoStudy {
        /// The scene file.
        scene: String,
    },
    /// No output the error can be measured on.
    #[error(
        "{scene}: nothing to compare: the study's `error` column measures `position` and \
         `displacement` outputs, or in a scene without them its stress outputs (stress, \
         von_mises, principal_stress, max_von_mises), and the scene has none of them; add e.g. \
         [[output]] with quantity = \"position\" at a mesh node \"<body>#<node>\""
    )]
    NothingToCompare {
        /// The scene file.
        scene: String,
    },
    /// The reference run cannot be made or failed.
    #[error("{at}: the study's reference run failed, so no variant can be compared: {reason}")]
    Reference {
        /// `file:line:col` of `reference` (or of `[study]` for the default reference).
        at: String,
        /// The builder's, loader's or integrator's message.
        reason: String,
    },
    /// A variant whose output times are not on the reference's grid (or the other way round).
    #[error(
        "{at}: variant {variant}: its output times do not match the reference's: {detail}; \
         choose steps that divide each other and the end time (e.g. 1e-3 and 5e-4 s)"
    )]
    Times {
        /// `file:line:col` of the variant's step (or of the variant).
        at: String,
        /// Variant id (`v1`, `v2`, …).
        variant: String,
        /// Which time is missing.
        detail: String,
    },
    /// The reference does not move at any compared output.
    #[error(
        "{scene}: the reference run does not move at any compared output ({outputs}); the \
         error is relative to the range of motion (of a stress output: its peak stress), so \
         compare an output that moves (or is stressed)"
    )]
    NoMotion {
        /// The scene file.
        scene: String,
        /// The outputs looked at.
        outputs: String,
    },
    /// A study file or its folder could not be written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was tried and what to check.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error("{}: cannot draw the study plot: {detail}", path.display())]
    Draw {
        /// The plot file.
        path: PathBuf,
        /// plotters' message.
        detail: String,
    },
    /// A job file (input or outcome) cannot be read or written.
    #[error(transparent)]
    JobFile(#[from] flexbody_io::study_jobs::JobFileError),
    /// `--emit-jobs` into a folder that already holds job results.
    #[error(
        "{}: the folder already holds job results; collect them (`--collect`), or remove the \
         folder or emit into another one",
        folder.display()
    )]
    JobsFolderInUse {
        /// The `results/` folder.
        folder: PathBuf,
    },
    /// The scene file changed after the jobs were emitted.
    #[error(
        "{}: made for another version of {} (the scene file changed since `--emit-jobs`); emit \
         the jobs again into a new folder and run them",
        job.display(),
        scene.display()
    )]
    SceneChanged {
        /// The job input or outcome.
        job: PathBuf,
        /// The scene file.
        scene: PathBuf,
    },
    /// The scene of a job cannot be read.
    #[error("{}: the job's scene cannot be read: {reason}", job.display())]
    JobScene {
        /// The job input.
        job: PathBuf,
        /// The scene reader's message.
        reason: String,
    },
    /// A job file that does not belong where it is.
    #[error("{}: {detail}; emit the jobs again (`--emit-jobs`)", path.display())]
    JobMismatch {
        /// The job input or outcome.
        path: PathBuf,
        /// What does not match.
        detail: String,
    },
    /// Jobs without an outcome when collecting.
    #[error(
        "{}: {missing} of {total} jobs have not finished: {list}; run them (sbatch \
         study.sbatch, or sh run-jobs.sh, in that folder) and collect again",
        folder.display()
    )]
    JobsMissing {
        /// The jobs folder.
        folder: PathBuf,
        /// How many are missing.
        missing: usize,
        /// Jobs of the study.
        total: usize,
        /// Each missing job with its outcome file and log.
        list: String,
    },
    /// A job's results file cannot be written or read back.
    #[error(
        "job {index} ({run}): its results cannot be used: {reason}; run the job again \
         (simulate --run-job jobs/job-{index}.toml)"
    )]
    JobResults {
        /// Job index.
        index: usize,
        /// `reference` or `vK`.
        run: String,
        /// The results reader's or writer's message (names the file).
        reason: String,
    },
    /// A run's results could not be kept as a file (`reference.h5`, or its CSV files).
    #[error("the study's {run} run: cannot keep its results: {source}")]
    KeepResults {
        /// `reference`, or the variant's id (`v1`, …) when its CSV is written from a job.
        run: String,
        /// The results writer's error (names the file and what to check).
        source: flexbody_io::results::ResultsError,
    },
}
