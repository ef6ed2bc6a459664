//! A study as independent batch jobs: [`emit_jobs`] writes one job input per run (job 0 the
//! reference, job K variant vK), a Slurm job-array script and a plain shell runner; each job
//! ([`run_job`], `simulate --run-job FILE`) makes its run alone and writes the run's results
//! file and an outcome with its own wall time; [`collect_jobs`] reads the finished jobs and
//! makes the same [`StudyReport`] as a serial study (every figure but the wall times and their
//! repeat counts, which each job measures on its own machine). Files: [`flexbody_io::study_jobs`].

mod scripts;

use std::path::{Path, PathBuf};

use flexbody_io::results::{read_results, Recorder, ResultsSpec};
use flexbody_io::scene::{load_scene, Scene};
use flexbody_io::study_jobs::{
    fingerprint_file, JobInput, JobOutcome, JobPaths, JOBS_FOLDER, JOBS_VERSION, JOB_FORMAT,
    LOGS_FOLDER, OUTCOME_FORMAT, RESULTS_FOLDER, STATUS_FAILED, STATUS_OK,
};

use super::{
    assemble, compare_run, execute, prepare, scene_options, Executed, StudyError, StudyReport,
    StudyRow,
};

/// What [`emit_jobs`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct EmittedJobs {
    /// The jobs folder, absolute.
    pub folder: PathBuf,
    /// Number of jobs (the reference and every variant).
    pub jobs: usize,
    /// The Slurm job-array script, `<folder>/study.sbatch`.
    pub sbatch: PathBuf,
    /// The shell runner that makes the jobs one after the other, `<folder>/run-jobs.sh`.
    pub runner: PathBuf,
}

/// What one job made.
#[derive(Debug, Clone, PartialEq)]
pub struct JobReport {
    /// 0 for the reference, K for variant vK.
    pub index: usize,
    /// `reference` or `vK`.
    pub run: String,
    /// Best wall time \[s\] and repeat count, or why the run could not be made or failed.
    pub outcome: Result<(f64, usize), String>,
    /// The outcome file written.
    pub outcome_file: PathBuf,
}

fn io_error<'a>(
    path: &'a Path,
    action: &'static str,
) -> impl FnOnce(std::io::Error) -> StudyError + 'a {
    move |source| StudyError::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

/// Writes the study of `scene` as jobs into `dir` (created if missing): `jobs/job-<K>.toml`
/// for K = 0 (reference), 1, 2, … (variants v1, v2, …), the empty folders `results/` and
/// `logs/`, `study.sbatch` (a Slurm array, `$SLURM_ARRAY_TASK_ID` = K) and `run-jobs.sh`
/// (every job in turn). `simulate` is the binary the scripts call. The jobs run the scene
/// from the current folder, as `simulate` is run now (`working_dir` of the job inputs).
///
/// Refuses, before writing anything, what a serial study refuses before its first run, and a
/// folder whose `results/` already holds files (collect them, or choose another folder).
pub fn emit_jobs(scene: &Scene, dir: &Path, simulate: &Path) -> Result<EmittedJobs, StudyError> {
    let p = prepare(scene)?;
    let results = dir.join(RESULTS_FOLDER);
    if std::fs::read_dir(&results).is_ok_and(|mut d| d.next().is_some()) {
        return Err(StudyError::JobsFolderInUse { folder: results });
    }
    for sub in [JOBS_FOLDER, RESULTS_FOLDER, LOGS_FOLDER] {
        let path = dir.join(sub);
        std::fs::create_dir_all(&path).map_err(io_error(
            &path,
            "cannot create the jobs folder; check the path and that its parent is writable",
        ))?;
    }
    let folder = dir
        .canonicalize()
        .map_err(io_error(dir, "cannot resolve the jobs folder"))?;
    let working_dir = std::env::current_dir()
        .map_err(io_error(Path::new("."), "cannot read the current folder"))?;
    let scene_fingerprint = fingerprint_file(scene.path())?;
    let mut n = 0;
    for (index, run) in p.runs().enumerate() {
        let job = JobInput {
            format: JOB_FORMAT.into(),
            version: JOBS_VERSION,
            scene: scene.path().to_path_buf(),
            scene_fingerprint: scene_fingerprint.clone(),
            working_dir: working_dir.clone(),
            index,
            run: run.id.clone(),
            location: run.location.clone(),
            folder: folder.clone(),
        };
        job.write(&JobPaths::of(&folder, index).input)?;
        n += 1;
    }
    let jobs = scripts::Jobs {
        folder: &folder,
        scene: &scene.path().display().to_string(),
        working_dir: &working_dir,
        simulate,
        count: n,
    };
    let sbatch = folder.join("study.sbatch");
    super::file::write_whole(&sbatch, jobs.sbatch().as_bytes())?;
    let runner = folder.join("run-jobs.sh");
    super::file::write_whole(&runner, jobs.runner().as_bytes())?;
    make_executable(&sbatch)?;
    make_executable(&runner)?;
    Ok(EmittedJobs {
        folder,
        jobs: n,
        sbatch,
        runner,
    })
}

#[cfg(unix)]
fn make_executable(path: &Path) -> Result<(), StudyError> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))
        .map_err(io_error(path, "cannot make the script executable"))
}

#[cfg(not(unix))]
fn make_executable(_: &Path) -> Result<(), StudyError> {
    Ok(())
}

/// Makes the run of the job input `job_file` and writes its results file and its outcome
/// (in that order, the outcome last, an older outcome removed first). A run that cannot be
/// made or fails is an outcome too (`status = "failed"`, the row of a serial study); errors
/// are what stops the job from recording one: an unreadable job input, a scene changed since
/// the jobs were emitted, files that cannot be written.
///
/// The scene path of the job is read relative to the current folder (`simulate --run-job`
/// changes into the job's `working_dir` first, so that messages name the files as a serial
/// study does).
pub fn run_job(job_file: &Path) -> Result<JobReport, StudyError> {
    let job = JobInput::read(job_file)?;
    let now = fingerprint_file(&job.scene)?;
    if now != job.scene_fingerprint {
        return Err(StudyError::SceneChanged {
            job: job_file.to_path_buf(),
            scene: job.scene.clone(),
        });
    }
    let scene = load_scene(&job.scene).map_err(|e| StudyError::JobScene {
        job: job_file.to_path_buf(),
        reason: e.to_string(),
    })?;
    let p = prepare(&scene)?;
    let total = 1 + p.variants.len();
    let planned = p
        .runs()
        .nth(job.index)
        .filter(|r| r.id == job.run)
        .ok_or_else(|| StudyError::JobMismatch {
            path: job_file.to_path_buf(),
            detail: format!(
                "it is job {} ({}), but the study of {} has {total} runs (job 0 the reference, \
                 job K variant vK)",
                job.index,
                job.run,
                job.scene.display()
            ),
        })?;
    let paths = JobPaths::of(&job.folder, job.index);
    match std::fs::remove_file(&paths.outcome) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(io_error(
                &paths.outcome,
                "cannot remove the older job outcome",
            )(e))
        }
        _ => {}
    }
    let ran = match &planned.scene {
        Err(e) => Err(e.to_string()),
        Ok(s) => execute(s, &p.name, &scene_options(&scene)),
    };
    let outcome = match &ran {
        Ok(done) => {
            flexbody_io::results::write_hdf5(&paths.results, &done.recorder, &done.summary)
                .map_err(|e| StudyError::JobResults {
                    index: job.index,
                    run: job.run.clone(),
                    reason: e.to_string(),
                })?;
            Ok((done.wall, done.repeats))
        }
        Err(why) => Err(why.clone()),
    };
    let record = JobOutcome {
        format: OUTCOME_FORMAT.into(),
        version: JOBS_VERSION,
        index: job.index,
        run: job.run.clone(),
        scene_fingerprint: job.scene_fingerprint.clone(),
        status: if outcome.is_ok() {
            STATUS_OK
        } else {
            STATUS_FAILED
        }
        .into(),
        reason: outcome.as_ref().err().cloned(),
        wall_time_s: outcome.as_ref().ok().map(|o| o.0),
        repeats: outcome.as_ref().ok().map(|o| o.1),
        host: std::env::var("HOSTNAME").ok().filter(|h| !h.is_empty()),
    };
    record.write(&paths.outcome)?;
    Ok(JobReport {
        index: job.index,
        run: job.run,
        outcome,
        outcome_file: paths.outcome,
    })
}

/// The outcome of job `index`, checked against the scene and the run it should be: `None`
/// when the job has not finished (no outcome file).
fn outcome_of(
    dir: &Path,
    index: usize,
    run: &str,
    fingerprint: &str,
    scene: &Path,
) -> Result<Option<JobOutcome>, StudyError> {
    let paths = JobPaths::of(dir, index);
    if !paths.outcome.exists() {
        return Ok(None);
    }
    let o = JobOutcome::read(&paths.outcome)?;
    if o.scene_fingerprint != fingerprint {
        return Err(StudyError::SceneChanged {
            job: paths.outcome,
            scene: scene.to_path_buf(),
        });
    }
    if o.index != index || o.run != run {
        return Err(StudyError::JobMismatch {
            path: paths.outcome,
            detail: format!(
                "it is the outcome of job {} ({}), expected job {index} ({run})",
                o.index, o.run
            ),
        });
    }
    Ok(Some(o))
}

/// The run of a finished job as the study uses it: its results file read back (values exact,
/// HDF5 doubles) and the job's wall time; `Err` with the reason of a failed run.
fn load_run(dir: &Path, o: &JobOutcome) -> Result<Result<Executed, String>, StudyError> {
    let paths = JobPaths::of(dir, o.index);
    let bad = |reason: String| StudyError::JobResults {
        index: o.index,
        run: o.run.clone(),
        reason,
    };
    if o.status == STATUS_FAILED {
        return Ok(Err(o.reason.clone().unwrap_or_default()));
    }
    let (Some(wall), Some(repeats), true) = (o.wall_time_s, o.repeats, o.status == STATUS_OK)
    else {
        return Err(bad(format!(
            "{}: `status` = {:?} without `wall_time_s` and `repeats`; expected \"ok\" with both \
             or \"failed\" with `reason`",
            paths.outcome.display(),
            o.status
        )));
    };
    let file = read_results(&paths.results).map_err(|e| bad(e.to_string()))?;
    let spec = ResultsSpec {
        created_by: file.created_by.clone(),
        scene: file.scene.clone(),
        outputs: file.outputs.iter().map(|d| d.spec.clone()).collect(),
    };
    let mut recorder = Recorder::new(spec, file.times.len()).map_err(|e| bad(e.to_string()))?;
    for (i, &t) in file.times.iter().enumerate() {
        let row: Vec<&[f64]> = file.outputs.iter().map(|d| d.row(i)).collect();
        recorder.record(t, &row);
    }
    Ok(Ok(Executed {
        recorder,
        summary: file.summary,
        wall,
        repeats,
    }))
}

/// Reads the finished jobs of the study of `scene` from `dir` and makes its report, the rows
/// in the order of a serial study, `on_row` after each; keeps the reference's results as
/// `<dir>/reference.h5` (as a serial study does; every job's results stay in `results/`). Refuses jobs that have not all
/// finished (naming each with its outcome file and log), outcomes of another version of the
/// scene, and results that cannot be read (naming the job).
pub fn collect_jobs(
    scene: &Scene,
    dir: &Path,
    on_row: &mut dyn FnMut(&StudyRow),
) -> Result<StudyReport, StudyError> {
    collect_jobs_with(scene, dir, None, on_row)
}

/// [`collect_jobs`], and with `csv_dir` every run's outputs as CSV too: `<csv_dir>/reference/`,
/// `<csv_dir>/v1/`, … (one `<output>.csv` per output, the files of `simulate --csv`; every
/// job's results are kept, so every run's CSV is written). A CSV file that cannot be written
/// stops the collection, naming the run.
pub fn collect_jobs_with(
    scene: &Scene,
    dir: &Path,
    csv_dir: Option<&Path>,
    on_row: &mut dyn FnMut(&StudyRow),
) -> Result<StudyReport, StudyError> {
    let p = prepare(scene)?;
    let fingerprint = fingerprint_file(scene.path())?;
    let mut outcomes = Vec::new();
    let mut missing = Vec::new();
    for (index, run) in p.runs().enumerate() {
        match outcome_of(dir, index, &run.id, &fingerprint, scene.path())? {
            Some(o) => outcomes.push(o),
            None => {
                let paths = JobPaths::of(dir, index);
                missing.push(format!(
                    "job {index} ({}): no {} (log: {})",
                    run.id,
                    paths.outcome.display(),
                    paths.log.display()
                ));
            }
        }
    }
    if !missing.is_empty() {
        return Err(StudyError::JobsMissing {
            folder: dir.to_path_buf(),
            missing: missing.len(),
            total: 1 + p.variants.len(),
            list: missing.join("; "),
        });
    }
    let done = load_run(dir, &outcomes[0])?.map_err(|reason| StudyError::Reference {
        at: p.reference.location.clone(),
        reason,
    })?;
    // the reference's results beside study.csv, as a serial study keeps them
    super::keep_results(dir, &p.reference.id, &done).map_err(|source| StudyError::KeepResults {
        run: p.reference.id.clone(),
        source,
    })?;
    let csv = |id: &str, run: &Executed| match csv_dir {
        Some(c) => super::keep_csv(c, id, run).map_err(|source| StudyError::KeepResults {
            run: id.to_string(),
            source,
        }),
        None => Ok(()),
    };
    csv(&p.reference.id, &done)?;
    let mut failure = None;
    let report = assemble(scene, &p, &done, on_row, &mut |cx, emit| {
        for (i, o) in outcomes[1..].iter().enumerate() {
            match load_run(dir, o) {
                Ok(Ok(run)) => {
                    if let Err(e) = csv(&p.variants[i].id, &run) {
                        failure = Some(e);
                        return;
                    }
                    emit(i, compare_run(cx.reference, &run, cx.compared))
                }
                Ok(Err(why)) => emit(i, Err(why)),
                Err(e) => {
                    failure = Some(e);
                    return;
                }
            }
        }
    })?;
    match failure {
        Some(e) => Err(e),
        None => Ok(report),
    }
}
