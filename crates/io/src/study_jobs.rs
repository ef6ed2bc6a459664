//! The files of a study split into batch jobs (`simulate study.toml --emit-jobs DIR`, one job
//! per run, `simulate --run-job FILE`, `simulate study.toml --collect DIR`): the job input
//! `DIR/jobs/job-<K>.toml` that names the scene and the run, and the job's outcome
//! `DIR/results/job-<K>.toml`, written last, next to its results file `job-<K>.h5`. Layout and
//! keys: docs/scene-format.md, "Studies as batch jobs".

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// `format` of a job input file.
pub const JOB_FORMAT: &str = "flexbody-study-job";
/// `format` of a job outcome file.
pub const OUTCOME_FORMAT: &str = "flexbody-study-job-outcome";
/// Version of both files (an integer; another one is refused).
pub const JOBS_VERSION: u32 = 1;

/// Folder of the job inputs in a jobs folder.
pub const JOBS_FOLDER: &str = "jobs";
/// Folder of the job results and outcomes in a jobs folder.
pub const RESULTS_FOLDER: &str = "results";
/// Folder of the job logs (standard output and error of each job) in a jobs folder.
pub const LOGS_FOLDER: &str = "logs";

/// Where job `index` keeps its files in the jobs folder `dir`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobPaths {
    /// The job input, `dir/jobs/job-<index>.toml`.
    pub input: PathBuf,
    /// The run's results file, `dir/results/job-<index>.h5`.
    pub results: PathBuf,
    /// The outcome, `dir/results/job-<index>.toml` (written after the results file).
    pub outcome: PathBuf,
    /// The log the runners write, `dir/logs/job-<index>.log`.
    pub log: PathBuf,
}

impl JobPaths {
    /// The files of job `index` (0: the reference, K: variant vK) in `dir`.
    pub fn of(dir: &Path, index: usize) -> JobPaths {
        let name = format!("job-{index}");
        JobPaths {
            input: dir.join(JOBS_FOLDER).join(format!("{name}.toml")),
            results: dir.join(RESULTS_FOLDER).join(format!("{name}.h5")),
            outcome: dir.join(RESULTS_FOLDER).join(format!("{name}.toml")),
            log: dir.join(LOGS_FOLDER).join(format!("{name}.log")),
        }
    }
}

/// A job input: which run of which study this job makes, and where its files go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobInput {
    /// [`JOB_FORMAT`].
    pub format: String,
    /// [`JOBS_VERSION`].
    pub version: u32,
    /// The scene file as given to `--emit-jobs` (relative to `working_dir` unless absolute).
    pub scene: PathBuf,
    /// [`fingerprint`] of the scene file when the jobs were emitted.
    pub scene_fingerprint: String,
    /// The folder `simulate --emit-jobs` ran in; a job runs there, so that its messages name
    /// the files as a serial study does.
    pub working_dir: PathBuf,
    /// 0 for the reference, K for variant vK.
    pub index: usize,
    /// `reference` or `vK`.
    pub run: String,
    /// `file:line:col` of the study entry the run comes from.
    pub location: String,
    /// The jobs folder, absolute (its `results/` receives the results and the outcome).
    pub folder: PathBuf,
}

/// What a finished job reports (the file exists only for a job that ended).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobOutcome {
    /// [`OUTCOME_FORMAT`].
    pub format: String,
    /// [`JOBS_VERSION`].
    pub version: u32,
    /// As in the job input.
    pub index: usize,
    /// As in the job input.
    pub run: String,
    /// As in the job input: the scene the run was made from.
    pub scene_fingerprint: String,
    /// `ok` (the results file holds the run) or `failed` (see `reason`).
    pub status: String,
    /// Why the run could not be made or failed (with `status = "failed"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Best wall time of build + integration over the repeats, measured by the job itself \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_time_s: Option<f64>,
    /// How many times the job made the run for its best wall time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repeats: Option<usize>,
    /// Host the job ran on (`HOSTNAME`), for the record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub host: Option<String>,
}

/// `status` of a job whose run finished.
pub const STATUS_OK: &str = "ok";
/// `status` of a job whose run could not be made or failed.
pub const STATUS_FAILED: &str = "failed";

/// Why a job file cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum JobFileError {
    /// The operating system refused.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was tried and what to check.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// Not valid TOML, or keys missing, unknown or of the wrong type.
    #[error("{}: not a valid {what}: {detail}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// `study job input` or `study job outcome`.
        what: &'static str,
        /// The TOML reader's message.
        detail: String,
    },
    /// Another `format` or `version`.
    #[error(
        "{}: `format` = {found:?}, `version` = {version}: expected {expected:?} version \
         {JOBS_VERSION}; emit the jobs again with this simulate (`--emit-jobs`)",
        path.display()
    )]
    Format {
        /// The file.
        path: PathBuf,
        /// The `format` found.
        found: String,
        /// The `version` found.
        version: u32,
        /// The `format` expected.
        expected: &'static str,
    },
}

/// FNV-1a (64 bit) of `bytes` as `fnv1a64:<16 hex digits>`: tells whether a scene file changed
/// between emitting the jobs, running them and collecting them (not a cryptographic hash).
pub fn fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// [`fingerprint`] of the file at `path`.
pub fn fingerprint_file(path: &Path) -> Result<String, JobFileError> {
    std::fs::read(path)
        .map(|b| fingerprint(&b))
        .map_err(|source| JobFileError::Io {
            path: path.to_path_buf(),
            action: "cannot read the scene file",
            source,
        })
}

fn write_toml<T: Serialize>(path: &Path, value: &T, head: &str) -> Result<(), JobFileError> {
    let body = toml::to_string(value).map_err(|e| JobFileError::Parse {
        path: path.to_path_buf(),
        what: "job file",
        detail: e.to_string(),
    })?;
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = |action, source| JobFileError::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    std::fs::write(&tmp, format!("{head}{body}")).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io(
            "cannot write the job file; check the folder, free space and permissions",
            s,
        )
    })?;
    std::fs::rename(&tmp, path).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot move the finished job file into place", s)
    })
}

fn read_toml<T: for<'de> Deserialize<'de>>(
    path: &Path,
    what: &'static str,
    action: &'static str,
) -> Result<T, JobFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| JobFileError::Io {
        path: path.to_path_buf(),
        action,
        source,
    })?;
    toml::from_str(&text).map_err(|e| JobFileError::Parse {
        path: path.to_path_buf(),
        what,
        detail: e.to_string().trim().replace('\n', " "),
    })
}

fn check_format(
    path: &Path,
    format: &str,
    version: u32,
    expected: &'static str,
) -> Result<(), JobFileError> {
    if format == expected && version == JOBS_VERSION {
        return Ok(());
    }
    Err(JobFileError::Format {
        path: path.to_path_buf(),
        found: format.to_string(),
        version,
        expected,
    })
}

impl JobInput {
    /// Writes the job input to `path` (whole, via a temporary file).
    pub fn write(&self, path: &Path) -> Result<(), JobFileError> {
        let head = format!(
            "# One run of the study of {}: run it with `simulate --run-job <this file>`.\n",
            self.scene.display()
        );
        write_toml(path, self, &head)
    }

    /// Reads a job input; refuses another format or version.
    pub fn read(path: &Path) -> Result<JobInput, JobFileError> {
        let job: JobInput = read_toml(
            path,
            "study job input",
            "cannot read the job input; check the path (simulate --run-job DIR/jobs/job-<K>.toml)",
        )?;
        check_format(path, &job.format, job.version, JOB_FORMAT)?;
        Ok(job)
    }
}

impl JobOutcome {
    /// Writes the outcome to `path` (whole, via a temporary file).
    pub fn write(&self, path: &Path) -> Result<(), JobFileError> {
        write_toml(
            path,
            self,
            "# The outcome of one study job (simulate --run-job).\n",
        )
    }

    /// Reads an outcome; refuses another format or version.
    pub fn read(path: &Path) -> Result<JobOutcome, JobFileError> {
        let o: JobOutcome = read_toml(path, "study job outcome", "cannot read the job outcome")?;
        check_format(path, &o.format, o.version, OUTCOME_FORMAT)?;
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(dir: &Path) -> JobInput {
        JobInput {
            format: JOB_FORMAT.into(),
            version: JOBS_VERSION,
            scene: dir.join("study.toml"),
            scene_fingerprint: fingerprint(b"[simulation]\n"),
            working_dir: dir.to_path_buf(),
            index: 3,
            run: "v3".into(),
            location: "study.toml:12:3".into(),
            folder: dir.to_path_buf(),
        }
    }

    #[test]
    fn job_files_read_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("job-3.toml");
        let job = input(dir.path());
        job.write(&p).unwrap();
        assert_eq!(JobInput::read(&p).unwrap(), job);
        let o = JobOutcome {
            format: OUTCOME_FORMAT.into(),
            version: JOBS_VERSION,
            index: 3,
            run: "v3".into(),
            scene_fingerprint: job.scene_fingerprint.clone(),
            status: STATUS_OK.into(),
            reason: None,
            wall_time_s: Some(0.1 + 0.2),
            repeats: Some(7),
            host: Some("node-1".into()),
        };
        let q = dir.path().join("out.toml");
        o.write(&q).unwrap();
        assert_eq!(
            JobOutcome::read(&q).unwrap(),
            o,
            "floats round-trip exactly"
        );
    }

    #[test]
    fn fingerprints_tell_files_apart() {
        assert_eq!(fingerprint(b""), "fnv1a64:cbf29ce484222325");
        assert_eq!(fingerprint(b"a"), "fnv1a64:af63dc4c8601ec8c");
        assert_ne!(fingerprint(b"step = 1e-3"), fingerprint(b"step = 1e-4"));
    }

    #[test]
    fn other_formats_and_broken_files_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("job-3.toml");
        let mut job = input(dir.path());
        job.version = 2;
        job.write(&p).unwrap();
        let e = JobInput::read(&p).unwrap_err().to_string();
        assert!(
            e.contains("job-3.toml") && e.contains("version 1") && e.contains("--emit-jobs"),
            "{e}"
        );
        std::fs::write(&p, "format = \"flexbody-study-job\"\nindex = \"x\"\n").unwrap();
        let e = JobInput::read(&p).unwrap_err().to_string();
        assert!(
            e.contains("job-3.toml") && e.contains("not a valid study job input"),
            "{e}"
        );
        let e = JobOutcome::read(&dir.path().join("none.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("none.toml") && e.contains("cannot read the job outcome"),
            "{e}"
        );
    }
}
