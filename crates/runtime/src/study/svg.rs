//! `study.svg`: error against wall time, log–log, one series per formulation (a line through
//! its points in order of wall time, a filled circle per variant, each labelled, e.g.
//! "16 modes"), the reference's wall time as a vertical grey line. Failed variants and
//! variants with zero error (equal to the reference) are not drawn (the CSV has them).

use std::path::Path;

use plotters::prelude::*;

use super::error::StudyError;
use super::StudyReport;

/// Width × height of the plot \[px\].
pub const SIZE: (u32, u32) = (900, 600);
/// Title of the x axis.
pub const X_TITLE: &str = "wall time [s]";
/// Title of the y axis.
pub const Y_TITLE: &str = "error (max |p − p_ref| / range of motion) [-]";

/// A drawn point: wall time, error, label.
type Point = (f64, f64, String);

/// The variants that can be drawn, grouped by formulation in order of first appearance.
pub fn series(report: &StudyReport) -> Vec<(String, Vec<Point>)> {
    let mut out: Vec<(String, Vec<Point>)> = Vec::new();
    for (row, label) in report.variants.iter().zip(&report.labels) {
        let Ok(r) = &row.outcome else { continue };
        if !(r.error.is_finite() && r.error > 0.0 && r.wall_time_s > 0.0) {
            continue;
        }
        let p = (r.wall_time_s, r.error, label.clone());
        match out.iter_mut().find(|(f, _)| *f == row.formulation) {
            Some((_, pts)) => pts.push(p),
            None => out.push((row.formulation.clone(), vec![p])),
        }
    }
    for (_, pts) in &mut out {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// A log axis range around `values` (a decade each way if there is one value or none).
fn log_range(values: impl Iterator<Item = f64>, fallback: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|x| x.is_finite() && *x > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo > hi {
        return fallback;
    }
    if hi / lo < 10.0 {
        let mid = (lo * hi).sqrt();
        return (mid / 10f64.sqrt() / 1.5, mid * 10f64.sqrt() * 1.5);
    }
    (lo / 1.5, hi * 1.5)
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    report: &StudyReport,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    area.fill(&WHITE).map_err(|x| e(&x))?;
    let groups = series(report);
    let points = || groups.iter().flat_map(|(_, p)| p.iter());
    let ref_wall = report
        .reference
        .outcome
        .as_ref()
        .ok()
        .map(|r| r.wall_time_s);
    let (x0, x1) = log_range(points().map(|p| p.0).chain(ref_wall), (1e-3, 1.0));
    let (y0, y1) = log_range(points().map(|p| p.1), (1e-6, 1.0));
    let scene = Path::new(&report.scene)
        .file_name()
        .map_or(report.scene.clone(), |n| n.to_string_lossy().to_string());
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("error against run time: {scene}"),
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(|x| e(&x))?;
    let sci = |v: &f64| format!("{v:.0e}");
    chart
        .configure_mesh()
        .x_desc(X_TITLE)
        .y_desc(Y_TITLE)
        .x_label_formatter(&sci)
        .y_label_formatter(&sci)
        .draw()
        .map_err(|x| e(&x))?;
    if let Some(t) = ref_wall {
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(LineSeries::new([(t, y0), (t, y1)], grey.stroke_width(1)))
            .map_err(|x| e(&x))?
            .label(format!("reference ({})", report.reference.formulation))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(1)));
    }
    for (i, (formulation, pts)) in groups.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                color.stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(formulation.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        chart
            .draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.0, p.1), 5, color.filled())),
            )
            .map_err(|x| e(&x))?;
        chart
            .draw_series(pts.iter().map(|p| {
                EmptyElement::at((p.0, p.1))
                    + Text::new(p.2.clone(), (8, -16), ("sans-serif", 13).into_font())
            }))
            .map_err(|x| e(&x))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    area.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The SVG text of the study plot; `path` names the file in errors.
pub fn study_svg(report: &StudyReport, path: &Path) -> Result<String, StudyError> {
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&area, report).map_err(|detail| StudyError::Draw {
            path: path.to_path_buf(),
            detail,
        })?;
    }
    Ok(svg)
}
