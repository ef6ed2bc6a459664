//! The two scripts of an emitted study: `study.sbatch`, a Slurm job array whose task K runs job
//! K, and `run-jobs.sh`, which runs every job in turn on the machine it is started on.

use std::path::Path;

use flexbody_io::study_jobs::{JOBS_FOLDER, LOGS_FOLDER};

/// What both scripts need to know.
pub(super) struct Jobs<'a> {
    /// The jobs folder, absolute.
    pub folder: &'a Path,
    /// The scene as given to `--emit-jobs`.
    pub scene: &'a str,
    /// Where the jobs run (the folder `--emit-jobs` ran in).
    pub working_dir: &'a Path,
    /// The `simulate` binary.
    pub simulate: &'a Path,
    /// Number of jobs.
    pub count: usize,
}

/// `s` as one word of a POSIX shell: single-quoted, inner `'` as `'\''`.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

impl Jobs<'_> {
    fn vars(&self) -> String {
        format!(
            "simulate={}\nfolder={}\ncd {} || exit 1\n",
            quoted(&self.simulate.display().to_string()),
            quoted(&self.folder.display().to_string()),
            quoted(&self.working_dir.display().to_string()),
        )
    }

    fn collect_hint(&self) -> String {
        format!(
            "(in {}) simulate {} --collect {}",
            self.working_dir.display(),
            self.scene,
            self.folder.display()
        )
    }

    /// The Slurm job-array script: `#SBATCH --array=0-(count−1)`, one log per task.
    pub fn sbatch(&self) -> String {
        let log = self.folder.join(LOGS_FOLDER).join("job-%a.log");
        format!(
            "#!/bin/bash\n\
             # The study of {scene} as a Slurm job array, written by `simulate --emit-jobs`:\n\
             # task 0 runs the reference, task K variant vK ({n} tasks). Submit it with\n\
             #   sbatch {sbatch}\n\
             # and when every task has ended, collect study.csv and study.svg with\n\
             #   {collect}\n\
             # Each task measures its own wall time. Add what your cluster asks for (--partition,\n\
             # --time, --mem); the folders must be on a file system that every node sees.\n\
             #SBATCH --job-name=flexbody-study\n\
             #SBATCH --array=0-{last}\n\
             #SBATCH --ntasks=1\n\
             #SBATCH --cpus-per-task=1\n\
             #SBATCH --output=\"{log}\"\n\
             {vars}\
             task=\"${{SLURM_ARRAY_TASK_ID:?submit this script with sbatch (or set SLURM_ARRAY_TASK_ID to a job index)}}\"\n\
             exec \"$simulate\" --run-job \"$folder/{jobs}/job-$task.toml\"\n",
            scene = self.scene,
            n = self.count,
            sbatch = self.folder.join("study.sbatch").display(),
            collect = self.collect_hint(),
            last = self.count.saturating_sub(1),
            log = log.display(),
            vars = self.vars(),
            jobs = JOBS_FOLDER,
        )
    }

    /// The plain shell runner: every job in turn, each one's output in its log; exit status 1
    /// if any job could not record its outcome.
    pub fn runner(&self) -> String {
        format!(
            "#!/bin/sh\n\
             # Runs the {n} jobs of the study of {scene} one after the other on this machine (the\n\
             # tasks of study.sbatch); the output of job K goes to logs/job-K.log. Then collect with\n\
             #   {collect}\n\
             {vars}\
             failed=0\n\
             k=0\n\
             while [ \"$k\" -lt {n} ]; do\n\
             \x20 if ! \"$simulate\" --run-job \"$folder/{jobs}/job-$k.toml\" >\"$folder/{logs}/job-$k.log\" 2>&1; then\n\
             \x20   echo \"job $k did not finish: see $folder/{logs}/job-$k.log\" >&2\n\
             \x20   failed=1\n\
             \x20 fi\n\
             \x20 k=$((k + 1))\n\
             done\n\
             exit \"$failed\"\n",
            n = self.count,
            scene = self.scene,
            collect = self.collect_hint(),
            vars = self.vars(),
            jobs = JOBS_FOLDER,
            logs = LOGS_FOLDER,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_survive_the_shell() {
        assert_eq!(quoted("/a b/c"), "'/a b/c'");
        assert_eq!(quoted("it's"), r"'it'\''s'");
    }

    #[test]
    fn the_array_covers_every_job_and_names_its_logs() {
        let jobs = Jobs {
            folder: Path::new("/scratch/study jobs"),
            scene: "study.toml",
            working_dir: Path::new("/home/me"),
            simulate: Path::new("/opt/flexbody/bin/simulate"),
            count: 7,
        };
        let s = jobs.sbatch();
        assert!(s.starts_with("#!/bin/bash\n"));
        assert!(s.contains("#SBATCH --array=0-6\n"), "{s}");
        assert!(
            s.contains("#SBATCH --output=\"/scratch/study jobs/logs/job-%a.log\""),
            "{s}"
        );
        assert!(s.contains("folder='/scratch/study jobs'"), "{s}");
        assert!(s.contains("$SLURM_ARRAY_TASK_ID") || s.contains("${SLURM_ARRAY_TASK_ID"));
        // every #SBATCH line comes before the first command (Slurm stops reading there)
        let lines: Vec<&str> = s.lines().collect();
        let first_command = lines.iter().position(|l| !l.starts_with('#')).unwrap();
        let last_directive = lines
            .iter()
            .rposition(|l| l.starts_with("#SBATCH"))
            .unwrap();
        assert!(last_directive < first_command, "{s}");
        let r = jobs.runner();
        assert!(r.contains("-lt 7 ]"), "{r}");
        assert!(r.contains("cd '/home/me'"), "{r}");
    }
}
