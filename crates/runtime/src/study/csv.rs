//! `study.csv`: one line per run (reference first), header
//! `variant,formulation,modes,file,model,step,rho_inf,wall_time_s,repeats,steps,rejected_steps,`
//! `newton_iterations,energy_drift,linearity,error,stress_error,status` followed by
//! `error_<output>` per compared output, then per stress output whose error enters only
//! `stress_error` ([`StudyReport::stress_columns`]). Empty fields: not applicable (no stress
//! output, no flexible body for `linearity`, failed run, mode count not one number, no body
//! file named); `status` is `ok` or `failed: <why>`.

use flexbody_io::results::format_value;

use super::{StudyReport, StudyRow};

/// The fixed leading columns of `study.csv`.
pub const COLUMNS: [&str; 17] = [
    "variant",
    "formulation",
    "modes",
    "file",
    "model",
    "step",
    "rho_inf",
    "wall_time_s",
    "repeats",
    "steps",
    "rejected_steps",
    "newton_iterations",
    "energy_drift",
    "linearity",
    "error",
    "stress_error",
    "status",
];

/// Columns between `rho_inf` and `status` that a failed run leaves empty.
const FIGURES: usize = 9;

/// A CSV field, quoted (RFC 4180) when it holds a comma, quote or line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn line(row: &StudyRow, n_outputs: usize, stress_columns: &[String]) -> String {
    let opt = |x: Option<String>| x.unwrap_or_default();
    let mut f = vec![
        field(&row.id),
        field(&row.formulation),
        opt(row.modes.map(|m| m.to_string())),
        field(row.file.as_deref().unwrap_or("")),
        field(row.model.as_deref().unwrap_or("")),
        format_value(row.step),
        format_value(row.rho_inf),
    ];
    match &row.outcome {
        Ok(r) => {
            f.push(format_value(r.wall_time_s));
            f.push(r.repeats.to_string());
            f.push(r.steps.to_string());
            f.push(r.rejected_steps.to_string());
            f.push(r.newton_iterations.to_string());
            f.push(format_value(r.energy_drift));
            f.push(if r.linearity.is_finite() {
                format_value(r.linearity)
            } else {
                String::new()
            });
            f.push(format_value(r.error));
            f.push(opt(r.stress_error.map(format_value)));
            f.push("ok".to_string());
            f.extend(r.output_errors.iter().map(|e| format_value(*e)));
            f.extend(stress_columns.iter().map(|name| {
                r.stress_errors
                    .iter()
                    .find(|(n, _)| n == name)
                    .map_or(String::new(), |(_, e)| format_value(*e))
            }));
        }
        Err(why) => {
            f.extend(std::iter::repeat_n(String::new(), FIGURES));
            f.push(field(&format!(
                "failed: {}",
                why.replace(['\n', '\r'], " ")
            )));
            f.extend(std::iter::repeat_n(
                String::new(),
                n_outputs + stress_columns.len(),
            ));
        }
    }
    f.join(",")
}

/// The text of `study.csv`.
pub fn study_csv(report: &StudyReport) -> String {
    let mut header: Vec<String> = COLUMNS.iter().map(|c| c.to_string()).collect();
    let errors = report.compared.iter().chain(&report.stress_columns);
    header.extend(errors.map(|o| format!("error_{o}")));
    let mut out = header.join(",");
    out.push('\n');
    for row in report.rows() {
        out.push_str(&line(row, report.compared.len(), &report.stress_columns));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_with_commas_or_quotes_are_quoted() {
        assert_eq!(field("ffrf"), "ffrf");
        assert_eq!(field("a, b"), "\"a, b\"");
        assert_eq!(field("say \"x\""), "\"say \"\"x\"\"\"");
    }

    #[test]
    fn failed_rows_have_every_column() {
        let row = StudyRow {
            id: "v1".into(),
            location: "s.toml:1:1".into(),
            formulation: "acf".into(),
            modes: None,
            file: None,
            model: None,
            step: 1e-3,
            rho_inf: 0.8,
            outcome: Err("no /fe".into()),
        };
        let l = line(&row, 2, &["peak".to_string()]);
        assert_eq!(l.split(',').count(), COLUMNS.len() + 3, "{l}");
        assert_eq!(
            l.split(',').nth(COLUMNS.len() - 1),
            Some("failed: no /fe"),
            "{l}"
        );
    }
}
