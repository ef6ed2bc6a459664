//! What a study's summary tells beside its rows: runs whose `modes` split a degenerate pair of
//! frequencies (their result depends on an arbitrary choice of the eigen solver,
//! [`crate::scene::degenerate`]), and variants that cost more than the reference.

use flexbody_io::results::significant;
use flexbody_io::scene::Scene;

use super::StudyReport;

/// One warning per body of a run whose `modes` splits a group of equal frequencies, prefixed
/// with the run's id, e.g. ``v1: body 'blk': `modes = 1` keeps 1 of the degenerate pair …``;
/// runs whose scene cannot be made are skipped (their row fails with the reason).
pub fn degenerate_warnings<'a>(
    runs: impl Iterator<Item = (&'a str, Option<&'a Scene>)>,
) -> Vec<String> {
    runs.filter_map(|(id, s)| s.map(|s| (id, s)))
        .flat_map(|(id, s)| {
            crate::scene::degenerate::degenerate_cuts(s)
                .into_iter()
                .map(move |c| format!("{id}: {c}"))
        })
        .collect()
}

/// The hint for variants whose wall time is longer than the reference's, naming each (id,
/// label, wall time) and the reference's formulation and wall time; `None` when every variant
/// is cheaper (or the reference has no time). Wall times as in study.csv (best of the repeats;
/// with `--jobs N` including the contention of runs that share the cores).
pub fn cost_hint(report: &StudyReport) -> Option<String> {
    let reference = report.reference.outcome.as_ref().ok()?.wall_time_s;
    if !(reference > 0.0 && reference.is_finite()) {
        return None;
    }
    let seconds = |t: f64| format!("{} s", significant(t, 3));
    let slower: Vec<String> = report
        .variants
        .iter()
        .zip(&report.labels)
        .filter_map(|(row, label)| {
            let wall = row.outcome.as_ref().ok()?.wall_time_s;
            (wall > reference).then(|| format!("{} ({label}, {})", row.id, seconds(wall)))
        })
        .collect();
    if slower.is_empty() {
        return None;
    }
    let (n, verb) = if slower.len() == 1 {
        ("1 variant".to_string(), "costs")
    } else {
        (format!("{} variants", slower.len()), "cost")
    };
    Some(format!(
        "{n} {verb} more than the reference ({}, {}), whose error is zero by definition: {}; \
         for this scene the reference's formulation is the cheaper choice than those \
         (docs/scene-format.md, \"When full order is cheaper\")",
        report.reference.formulation,
        seconds(reference),
        slower.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::{RunFigures, StudyRow};

    fn row(id: &str, formulation: &str, wall: f64) -> StudyRow {
        StudyRow {
            id: id.into(),
            location: "s.toml:1:1".into(),
            formulation: formulation.into(),
            modes: None,
            file: None,
            model: None,
            step: 1e-4,
            rho_inf: 0.8,
            outcome: Ok(RunFigures {
                wall_time_s: wall,
                repeats: 1,
                steps: 2000,
                rejected_steps: 0,
                newton_iterations: 2000,
                energy_drift: 4.5e-6,
                linearity: 1.9e-4,
                error: 1e-3,
                output_errors: vec![1e-3],
                stress_error: None,
                stress_errors: vec![],
            }),
        }
    }

    fn report(walls: &[f64], reference: f64) -> StudyReport {
        let variants: Vec<StudyRow> = walls
            .iter()
            .enumerate()
            .map(|(i, w)| row(&format!("v{}", i + 1), "ffrf", *w))
            .collect();
        StudyReport {
            scene: "cantilever.toml".into(),
            compared: vec!["tip".into()],
            stress_columns: vec![],
            still: vec![],
            left_out: vec![],
            warnings: vec![],
            labels: (1..=walls.len())
                .map(|i| format!("ffrf {i} modes"))
                .collect(),
            series: vec!["ffrf".into(); walls.len()],
            reference: row("reference", "ffrf-full", reference),
            variants,
        }
    }

    /// The case of the report: 300 modes 4.5 s against the full-order reference's 1.0 s.
    #[test]
    fn variants_dearer_than_the_reference_are_named_with_its_time() {
        let r = report(&[0.0167, 0.0332, 0.338, 4.5356], 1.0446);
        let hint = cost_hint(&r).expect("v4 costs more");
        assert!(
            hint.starts_with(
                "1 variant costs more than the reference (ffrf-full, 1.04 s), whose error is zero"
            ),
            "{hint}"
        );
        assert!(hint.contains(": v4 (ffrf 4 modes, 4.54 s);"), "{hint}");
        assert!(!hint.contains("v3"), "{hint}");
        let two = cost_hint(&report(&[2.0, 0.5, 1.5], 1.0)).unwrap();
        assert!(
            two.starts_with("2 variants cost more")
                && two.contains("v1 (ffrf 1 modes, 2.00 s), v3 (ffrf 3 modes, 1.50 s)"),
            "{two}"
        );
        // every variant cheaper, or a failed one: no hint
        assert_eq!(cost_hint(&report(&[0.5, 0.9], 1.0)), None);
        let mut failed = report(&[0.5, 3.0], 1.0);
        failed.variants[1].outcome = Err("no /fe".into());
        assert_eq!(cost_hint(&failed), None);
    }
}
