//! Best of N: a run shorter than the point budget is repeated so that a study point costs
//! about that long, and its best wall time is kept (the minimum is the run least disturbed by
//! the rest of the machine). A run at or over the budget runs once.

/// How a study measures wall time, and which runs' results it keeps as files.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Wall time one study point may cost in repeats \[s\] (default 1 s).
    pub point_budget_s: f64,
    /// Most runs per point (default 20; 1 turns repeats off).
    pub max_repeats: usize,
    /// Variants run at the same time, each on its own thread (`simulate --study --jobs N`;
    /// default 1, 0 counts as 1). The rows are the same as serially; the wall times of runs that
    /// share the cores include that contention.
    pub jobs: usize,
    /// Folder to keep the reference run's results in, as `reference.h5` (the results format
    /// of `simulate -o`, written whole: no half-written file on failure); `None` (default):
    /// kept in memory only. `simulate --study` keeps it beside study.csv.
    pub results_dir: Option<std::path::PathBuf>,
    /// With `results_dir`: keep every variant's results too, as `v1.h5`, `v2.h5`, … (default
    /// off; `simulate --study --keep-variants`).
    pub keep_variants: bool,
    /// Folder for the runs' outputs as CSV (`simulate --study --csv DIR`): the reference's
    /// in `<dir>/reference/<output>.csv`, with `keep_variants` each variant's in
    /// `<dir>/v1/<output>.csv`, … (the files of `simulate --csv`); `None` (default): none.
    pub csv_dir: Option<std::path::PathBuf>,
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            point_budget_s: 1.0,
            max_repeats: 20,
            jobs: 1,
            results_dir: None,
            keep_variants: false,
            csv_dir: None,
        }
    }
}

/// How many times to make a run whose first run took `first_wall_s`: ⌈budget / first⌉, at
/// least 1, at most `max_repeats`; 1 when the first run took the budget or longer (or its
/// time is not a positive number).
pub fn count(first_wall_s: f64, options: &StudyOptions) -> usize {
    let cap = options.max_repeats.max(1);
    if !(first_wall_s > 0.0 && first_wall_s.is_finite()) || first_wall_s >= options.point_budget_s {
        return 1;
    }
    let n = (options.point_budget_s / first_wall_s).ceil();
    if n >= cap as f64 {
        cap
    } else {
        (n as usize).max(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_runs_repeat_to_the_budget_and_long_ones_run_once() {
        let o = StudyOptions::default();
        assert_eq!(count(2.0, &o), 1, "over the budget");
        assert_eq!(count(1.0, &o), 1, "at the budget");
        assert_eq!(count(0.6, &o), 2);
        assert_eq!(count(0.3, &o), 4);
        assert_eq!(count(0.05, &o), 20);
        assert_eq!(count(0.03, &o), 20, "capped");
        assert_eq!(count(1e-6, &o), 20, "capped");
        assert_eq!(count(0.0, &o), 1);
        assert_eq!(count(f64::NAN, &o), 1);
        let off = StudyOptions {
            max_repeats: 1,
            ..o.clone()
        };
        assert_eq!(count(0.01, &off), 1, "repeats turned off");
        let zero = StudyOptions {
            max_repeats: 0,
            ..o
        };
        assert_eq!(count(0.01, &zero), 1, "0 means once, not never");
    }
}
