//! `study.svg`: error against wall time, log–log, one series per formulation (with the body
//! file, step and ρ∞ when a run overrides them): a line through its points in order of mode
//! count (then wall time), a filled circle per variant labelled by formulation and modes
//! ("ffrf 16 modes", "acf"), the reference's wall time as a vertical grey line. The legend sits
//! in a panel right of the plot, each series' entry with its line and its point marker (a series
//! of one point is drawn as that marker alone, with its label); point labels are placed where
//! they cover no point and no other label; a run whose linearity figure passed its limit says so
//! in its label. Failed variants and variants with zero error (equal to the reference) are not
//! drawn; the legend names them under "not drawn" (the CSV has them).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::error::StudyError;
use super::StudyReport;

/// Width × height of the figure \[px\].
pub const SIZE: (u32, u32) = (1000, 600);
/// Width of the plot; the legend panel takes the rest \[px\].
pub const PLOT_WIDTH: u32 = 760;
/// Title of the x axis.
pub const X_TITLE: &str = "wall time [s]";
/// Title of the y axis.
pub const Y_TITLE: &str = "error (max |p − p_ref| / range of motion) [-]";
/// Radius of a point's circle \[px\].
pub const POINT_RADIUS: i32 = 5;
/// Font size of point labels as given to plotters (the SVG's font-size is this / 1.24).
pub const LABEL_FONT: f64 = 13.0;

/// A drawn point.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// Best wall time \[s\].
    pub wall: f64,
    /// Error \[-\].
    pub error: f64,
    /// Label, e.g. "ffrf 16 modes".
    pub label: String,
    /// Mode count, if one.
    pub modes: Option<usize>,
}

/// The variants that can be drawn, grouped by series in order of first appearance, each
/// series in order of mode count (runs without one last), ties by wall time: the line of a
/// series is its cost–accuracy curve, not the order in which the machine happened to run.
pub fn series(report: &StudyReport) -> Vec<(String, Vec<Point>)> {
    series_of(report, |r| Some(r.error))
}

/// [`series`] of the stress error (docs/theory.md §13.9): the variants with a positive
/// stress error; empty when the scene has no stress output.
pub fn stress_series(report: &StudyReport) -> Vec<(String, Vec<Point>)> {
    series_of(report, |r| r.stress_error)
}

/// Title of the y axis when stress errors are drawn too.
pub const Y_TITLE_WITH_STRESS: &str =
    "error: position ● (max |p − p_ref| / range), stress ○ (max |σ − σ_ref| / max |σ_ref|) [-]";

/// [`series`] of the figure `pick` of each run (`None`: not drawn).
fn series_of(
    report: &StudyReport,
    pick: impl Fn(&super::RunFigures) -> Option<f64>,
) -> Vec<(String, Vec<Point>)> {
    let mut out: Vec<(String, Vec<Point>)> = Vec::new();
    let rows = report
        .variants
        .iter()
        .zip(&report.labels)
        .zip(&report.series);
    for ((row, label), name) in rows {
        let Ok(r) = &row.outcome else { continue };
        let Some(error) = pick(r) else { continue };
        if !(error.is_finite() && error > 0.0 && r.wall_time_s > 0.0) {
            continue;
        }
        let p = Point {
            wall: r.wall_time_s,
            error,
            label: with_linearity(label, r.linearity),
            modes: row.modes,
        };
        match out.iter_mut().find(|(s, _)| s == name) {
            Some((_, pts)) => pts.push(p),
            None => out.push((name.clone(), vec![p])),
        }
    }
    for (_, pts) in &mut out {
        pts.sort_by(|a, b| {
            let m = |p: &Point| p.modes.unwrap_or(usize::MAX);
            m(a).cmp(&m(b)).then(a.wall.total_cmp(&b.wall))
        });
    }
    out
}

/// The variants [`series`] leaves out, each with why, e.g. "v3: failed", "v4: error 0
/// (= reference)"; listed in the legend.
pub fn not_drawn(report: &StudyReport) -> Vec<String> {
    report
        .variants
        .iter()
        .filter_map(|row| {
            let why = match &row.outcome {
                Err(_) => "failed",
                Ok(r) if r.wall_time_s <= 0.0 || !r.wall_time_s.is_finite() => "no wall time",
                Ok(r) if r.error == 0.0 => "error 0 (= reference)",
                Ok(r) if !r.error.is_finite() || r.error < 0.0 => "error not a number",
                Ok(_) => return None,
            };
            Some(format!("{}: {why}", row.id))
        })
        .collect()
}

/// `label`, with the run's linearity figure when it passed its limit (docs/theory.md §18.9),
/// e.g. "linear, linearity 1.4 > 0.05".
pub fn with_linearity(label: &str, linearity: f64) -> String {
    use crate::linearity::LINEARITY_LIMIT;
    if linearity > LINEARITY_LIMIT {
        format!(
            "{label}, linearity {} > {LINEARITY_LIMIT}",
            flexbody_io::results::significant(linearity, 2)
        )
    } else {
        label.to_string()
    }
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

/// Axes spanning fewer decades than this label 1, 2 and 5 × 10^k; wider ones the powers of ten
/// (every one, or every second when there are more than [`MAX_POWER_TICKS`]).
pub const DENSE_TICK_DECADES: f64 = 4.0;
/// Most powers of ten labelled on one axis.
pub const MAX_POWER_TICKS: usize = 12;

/// The ticks of a log axis over `[lo, hi]` (`0 < lo < hi`): (labelled ticks, grid lines). The
/// labels are 1, 2, 5 × 10^k when the axis spans fewer than [`DENSE_TICK_DECADES`] decades —
/// so an axis of any range has a labelled tick within a factor 2.5 of each end (plotters' own
/// log axis labels powers of ten only: none at all on a range inside one decade, none near an
/// end a decade away from the next power) — else the powers of ten. The grid has a line at
/// every d × 10^k, d = 1 … 9.
pub fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let within = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    let at = |k: i32, digits: &[f64]| -> Vec<f64> {
        digits
            .iter()
            // a decimal literal, so that a tick's label reads back as the tick (2e-3, not
            // 2.0000000000000004e-3)
            .filter_map(|d| format!("{d}e{k}").parse::<f64>().ok())
            .filter(|v| within(*v))
            .collect()
    };
    let grid: Vec<f64> = (first..=last)
        .flat_map(|k| at(k, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]))
        .collect();
    let labelled: Vec<f64> = if (hi / lo).log10() < DENSE_TICK_DECADES {
        (first..=last)
            .flat_map(|k| at(k, &[1.0, 2.0, 5.0]))
            .collect()
    } else {
        let powers: Vec<f64> = (first..=last).flat_map(|k| at(k, &[1.0])).collect();
        let every = powers.len().div_ceil(MAX_POWER_TICKS).max(1);
        powers.into_iter().step_by(every).collect()
    };
    (labelled, grid)
}

/// A tick label: the shortest scientific form (up to 3 decimals) that reads back as `v` to
/// 1e-9, so two different ticks never get the same label ("2e-3", "2.5e-3").
pub fn tick_label(v: f64) -> String {
    for digits in 0..=3 {
        let s = format!("{v:.digits$e}");
        if let Ok(back) = s.parse::<f64>() {
            if (back - v).abs() <= 1e-9 * v.abs() {
                return s;
            }
        }
    }
    format!("{v:.3e}")
}

/// A pixel rectangle (left, top, right, bottom).
type Rect = (i32, i32, i32, i32);

/// The box a point label of `text` takes with its top-left corner at `(x, y)` (plotters'
/// SVG text has no font metrics: about 0.62 em per character, 1 em high).
pub fn label_box(text: &str, (x, y): (i32, i32)) -> Rect {
    let em = LABEL_FONT / 1.24;
    let w = (0.62 * em * text.chars().count() as f64).ceil() as i32;
    (x, y, x + w, y + em.ceil() as i32)
}

/// True if the circle at `c` with radius `r` touches `b`.
pub fn circle_touches(b: Rect, c: (i32, i32), r: i32) -> bool {
    let dx = (b.0 - c.0).max(0).max(c.0 - b.2);
    let dy = (b.1 - c.1).max(0).max(c.1 - b.3);
    dx * dx + dy * dy <= r * r
}

fn overlap(a: Rect, b: Rect) -> bool {
    a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
}

/// Top-left corners for the labels of `points` (pixels, in order), each where its box stays
/// inside `area`, covers no point (radius + 2 px) and no label placed before it; the
/// candidate with the fewest conflicts when none is free.
pub fn place_labels(points: &[((i32, i32), String)], area: Rect) -> Vec<(i32, i32)> {
    let r = POINT_RADIUS + 2;
    let mut placed: Vec<Rect> = Vec::new();
    let mut out = Vec::new();
    for ((px, py), text) in points {
        let (_, _, w, h) = label_box(text, (0, 0));
        let mut candidates = Vec::new();
        for d in [1, 2, 4] {
            let g = (r + 1) * d;
            candidates.extend([
                (px + g, py - h - g / 2),
                (px + g, py + g / 2),
                (px - w - g, py - h - g / 2),
                (px - w - g, py + g / 2),
                (px - w / 2, py - h - g),
                (px - w / 2, py + g),
            ]);
        }
        let conflicts = |c: (i32, i32)| {
            let b = label_box(text, c);
            let outside = b.0 < area.0 || b.1 < area.1 || b.2 > area.2 || b.3 > area.3;
            let on_points = points
                .iter()
                .filter(|(p, _)| circle_touches(b, *p, r))
                .count();
            let on_labels = placed.iter().filter(|q| overlap(b, **q)).count();
            usize::from(outside) * 1000 + on_points * 10 + on_labels
        };
        let best = candidates
            .iter()
            .copied()
            .min_by_key(|c| conflicts(*c))
            .unwrap_or((*px, *py));
        placed.push(label_box(text, best));
        out.push(best);
    }
    out
}

const GREY: RGBColor = RGBColor(120, 120, 120);

/// A log axis over `[lo, hi]` with the ticks of [`log_ticks`].
fn log_axis(
    lo: f64,
    hi: f64,
) -> plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>> {
    let (labelled, grid) = log_ticks(lo, hi);
    (lo..hi)
        .log_scale()
        .with_key_points(labelled)
        .with_light_points(grid)
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    report: &StudyReport,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    area.fill(&WHITE).map_err(|x| e(&x))?;
    let (plot, legend) = area.split_horizontally(PLOT_WIDTH);
    let groups = series(report);
    let stress = stress_series(report);
    let points = || groups.iter().flat_map(|(_, p)| p.iter());
    let stress_points = || stress.iter().flat_map(|(_, p)| p.iter());
    let ref_wall = report
        .reference
        .outcome
        .as_ref()
        .ok()
        .map(|r| r.wall_time_s);
    let (x0, x1) = log_range(points().map(|p| p.wall).chain(ref_wall), (1e-3, 1.0));
    let (y0, y1) = log_range(
        points().chain(stress_points()).map(|p| p.error),
        (1e-6, 1.0),
    );
    let scene = Path::new(&report.scene)
        .file_name()
        .map_or(report.scene.clone(), |n| n.to_string_lossy().to_string());
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            format!("error against run time: {scene}"),
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(log_axis(x0, x1), log_axis(y0, y1))
        .map_err(|x| e(&x))?;
    let ticks = |v: &f64| tick_label(*v);
    chart
        .configure_mesh()
        .x_desc(X_TITLE)
        .y_desc(if stress.is_empty() {
            Y_TITLE
        } else {
            Y_TITLE_WITH_STRESS
        })
        .x_label_formatter(&ticks)
        .y_label_formatter(&ticks)
        .draw()
        .map_err(|x| e(&x))?;
    if let Some(t) = ref_wall {
        chart
            .draw_series(LineSeries::new([(t, y0), (t, y1)], GREY.stroke_width(1)))
            .map_err(|x| e(&x))?;
    }
    let color = |i: usize| Palette99::pick(i).to_rgba();
    for (i, (_, pts)) in groups.iter().enumerate() {
        // a one-point series has no line: its marker (and the legend's) says which it is
        if pts.len() > 1 {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.wall, p.error)),
                    color(i).stroke_width(2),
                ))
                .map_err(|x| e(&x))?;
        }
        chart
            .draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.wall, p.error), POINT_RADIUS, color(i).filled())),
            )
            .map_err(|x| e(&x))?;
    }
    // stress errors: the same series' colours, a thin line through hollow circles
    for (name, pts) in &stress {
        let i = groups
            .iter()
            .position(|(g, _)| g == name)
            .unwrap_or(groups.len());
        if pts.len() > 1 {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.wall, p.error)),
                    color(i).stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
        }
        chart
            .draw_series(
                pts.iter().map(|p| {
                    Circle::new((p.wall, p.error), POINT_RADIUS, color(i).stroke_width(2))
                }),
            )
            .map_err(|x| e(&x))?;
    }
    let pixels: Vec<((i32, i32), String)> = points()
        .map(|p| (chart.backend_coord(&(p.wall, p.error)), p.label.clone()))
        .collect();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let corners = place_labels(&pixels, (xr.start, yr.start, xr.end, yr.end));
    let font = ("sans-serif", LABEL_FONT).into_font();
    for ((_, text), at) in pixels.iter().zip(corners) {
        plot.draw(&Text::new(text.clone(), at, font.clone()))
            .map_err(|x| e(&x))?;
    }
    draw_legend(
        &legend,
        report,
        groups.iter().map(|(s, _)| s.as_str()),
        ref_wall,
        !stress.is_empty(),
    )?;
    area.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The legend panel: the reference's grey line, then one coloured line with its filled point
/// marker per series, with `stress` what filled and hollow circles are, and the variants that
/// are not drawn.
fn draw_legend<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    report: &StudyReport,
    names: impl Iterator<Item = &'a str>,
    ref_wall: Option<f64>,
    stress: bool,
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    let font = ("sans-serif", 14).into_font();
    // (name, colour, with the point marker)
    let mut entries: Vec<(String, RGBAColor, bool)> = Vec::new();
    if ref_wall.is_some() {
        entries.push((
            format!("reference ({})", report.reference.formulation),
            GREY.to_rgba(),
            false,
        ));
    }
    entries.extend(
        names
            .enumerate()
            .map(|(i, n)| (n.to_string(), Palette99::pick(i).to_rgba(), true)),
    );
    for (k, (name, c, marker)) in entries.iter().enumerate() {
        let y = 60 + 24 * k as i32;
        area.draw(&PathElement::new([(8, y), (36, y)], c.stroke_width(3)))
            .map_err(|x| e(&x))?;
        if *marker {
            area.draw(&Circle::new((22, y), POINT_RADIUS, c.filled()))
                .map_err(|x| e(&x))?;
        }
        area.draw(&Text::new(name.clone(), (44, y - 8), font.clone()))
            .map_err(|x| e(&x))?;
    }
    let mut next = 60 + 24 * entries.len() as i32 + 12;
    if stress {
        let y = next;
        next += 2 * 24 + 12;
        for (k, (text, filled)) in [("position error", true), ("stress error", false)]
            .into_iter()
            .enumerate()
        {
            let y = y + 24 * k as i32;
            let style = if filled {
                GREY.filled()
            } else {
                GREY.stroke_width(2)
            };
            area.draw(&Circle::new((22, y), POINT_RADIUS, style))
                .map_err(|x| e(&x))?;
            area.draw(&Text::new(text, (44, y - 8), font.clone()))
                .map_err(|x| e(&x))?;
        }
    }
    let skipped = not_drawn(report);
    if !skipped.is_empty() {
        area.draw(&Text::new(
            "not drawn (see study.csv):",
            (8, next - 8),
            font.clone(),
        ))
        .map_err(|x| e(&x))?;
        for (k, line) in skipped.iter().enumerate() {
            let y = next + 20 * (k as i32 + 1);
            area.draw(&Text::new(line.clone(), (16, y - 8), font.clone()))
                .map_err(|x| e(&x))?;
        }
    }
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

#[cfg(test)]
mod tests;
