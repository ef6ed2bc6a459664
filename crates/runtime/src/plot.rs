//! Plots of the outputs of a run: one SVG per output, its value against time, one line per
//! column with a legend of the column names, axis titles with quantity and unit
//! (`position [m]`, `time [s]`). An output whose columns carry different units (`max_von_mises`:
//! `Pa, 1, m, m, m`) is drawn with the columns of its first unit only; an output of more than
//! [`MAX_LINES`] columns (a stress output at many nodes) is drawn as its envelope: the largest
//! and smallest value at each time of each component (`sxx`, `von_mises`, …) over the nodes.
//! Drawn with plotters' SVG backend (no fonts or Python needed: text is left to the SVG
//! viewer). Files are written whole via a temporary file.

use std::path::{Path, PathBuf};

use flexbody_io::results::{OutputSpec, Recorder};
use plotters::prelude::*;

/// Width × height of a plot \[px\].
pub const PLOT_SIZE: (u32, u32) = (900, 540);

/// Most lines drawn one per column; above it an output is drawn as its envelope.
pub const MAX_LINES: usize = 12;

/// Errors of writing plots; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters could not draw the chart.
    #[error("{}: cannot draw the plot of output '{output}': {detail}", path.display())]
    Draw {
        /// The plot file.
        path: PathBuf,
        /// Output name.
        output: String,
        /// plotters' message.
        detail: String,
    },
    /// The file or its folder could not be written.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or folder concerned.
        path: PathBuf,
        /// What flexbody tried to do and what to check.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// Axis title of an output's values: `<quantity> [<unit>]` (`[-]` when dimensionless); for
/// columns of several units, the first (the one drawn, see [`plotted_series`]).
pub fn value_axis_title(out: &OutputSpec) -> String {
    let unit = column_units(out).first().copied().unwrap_or("");
    let unit = if unit.is_empty() { "-" } else { unit };
    format!("{} [{unit}]", out.quantity.replace('_', " "))
}

/// The unit of each column: `out.unit` split at commas when it lists one per column, else the
/// one unit of every column.
fn column_units(out: &OutputSpec) -> Vec<&str> {
    let parts: Vec<&str> = out.unit.split(',').map(str::trim).collect();
    if parts.len() == out.columns.len() {
        parts
    } else {
        vec![out.unit.trim(); out.columns.len()]
    }
}

/// One line of a plot: its legend label and its points (time \[s\], value).
pub type Series = (String, Vec<(f64, f64)>);

/// The lines drawn for `out` (`rows`: `times.len() × width`, row-major): the columns of the
/// first unit, one line each, or, above [`MAX_LINES`] of them, for each component (the column
/// name after its last `.`, e.g. `sxx` of `n12.sxx`) the largest and the smallest value over
/// its columns at each time. Non-finite values are left out.
pub fn plotted_series(out: &OutputSpec, times: &[f64], rows: &[f64]) -> Vec<Series> {
    let width = out.width();
    let units = column_units(out);
    let kept: Vec<usize> = (0..out.columns.len())
        .filter(|&c| units.get(c) == units.first())
        .collect();
    let value = |i: usize, c: usize| rows[i * width + c];
    if kept.len() <= MAX_LINES {
        return kept
            .iter()
            .map(|&c| {
                let points = times
                    .iter()
                    .enumerate()
                    .map(|(i, &t)| (t, value(i, c)))
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                (out.columns[c].clone(), points)
            })
            .collect();
    }
    let mut groups: Vec<(&str, Vec<usize>)> = Vec::new();
    for &c in &kept {
        let name = out.columns[c].as_str();
        let component = name.rsplit_once('.').map_or(name, |(_, s)| s);
        match groups.iter_mut().find(|(g, _)| *g == component) {
            Some((_, cols)) => cols.push(c),
            None => groups.push((component, vec![c])),
        }
    }
    let mut series = Vec::with_capacity(2 * groups.len());
    for (component, cols) in &groups {
        let (mut hi, mut lo) = (Vec::new(), Vec::new());
        for (i, &t) in times.iter().enumerate() {
            let finite = cols.iter().map(|&c| value(i, c)).filter(|y| y.is_finite());
            let (a, b) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
                (a.min(y), b.max(y))
            });
            if a <= b {
                lo.push((t, a));
                hi.push((t, b));
            }
        }
        let n = cols.len();
        series.push((format!("max {component} of {n} columns"), hi));
        series.push((format!("min {component} of {n} columns"), lo));
    }
    series
}

/// Range of the finite values, widened so that a constant still gets an axis.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.05 * lo.abs().max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// Tick label of `y` on an axis whose values reach `span` in magnitude: plain decimals for
/// spans in 1e-2 … 1e4, otherwise scientific notation (so 1e-5 m deflections do not all read
/// "0.0").
fn tick_label(y: f64, span: f64) -> String {
    if y == 0.0 {
        return "0".to_string();
    }
    if (1e-2..1e4).contains(&span) {
        format!("{y:.3}")
    } else {
        format!("{y:.2e}")
    }
}

/// Draws one output (`rows`: `times.len() × width`, row-major) on `area`.
fn draw_output<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    out: &OutputSpec,
    times: &[f64],
    rows: &[f64],
) -> Result<(), String> {
    let e = |x: &dyn std::fmt::Display| x.to_string();
    area.fill(&WHITE).map_err(|x| e(&x))?;
    let series = plotted_series(out, times, rows);
    let (t0, t1) = range(times.iter().copied());
    let (t0, t1) = match (times.first(), times.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        _ => (t0, t1),
    };
    let (y0, y1) = range(series.iter().flat_map(|(_, p)| p.iter().map(|&(_, y)| y)));
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{} at {}", out.name, out.at), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(|x| e(&x))?;
    let span = (y1 - y0).abs().max(y0.abs()).max(y1.abs());
    let y_format = move |y: &f64| tick_label(*y, span);
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(value_axis_title(out))
        .y_label_formatter(&y_format)
        .draw()
        .map_err(|x| e(&x))?;
    for (c, (label, points)) in series.into_iter().enumerate() {
        let color = Palette99::pick(c).to_rgba();
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    area.present().map_err(|x| e(&x))?;
    Ok(())
}

/// The SVG text of the plot of one output.
pub fn output_svg(
    out: &OutputSpec,
    times: &[f64],
    rows: &[f64],
    path_for_errors: &Path,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let area = SVGBackend::with_string(&mut svg, PLOT_SIZE).into_drawing_area();
        draw_output(&area, out, times, rows).map_err(|detail| PlotError::Draw {
            path: path_for_errors.to_path_buf(),
            output: out.name.clone(),
            detail,
        })?;
    }
    Ok(svg)
}

/// Writes `bytes` to `path` via a temporary file in the same folder.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = |action, source| PlotError::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    std::fs::write(&tmp, bytes).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot write the plot; check free space and permissions", s)
    })?;
    std::fs::rename(&tmp, path).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot move the finished plot into place", s)
    })
}

/// Writes one SVG per output of `recorder` into `dir` (created if missing), named
/// `<prefix><output>.svg` (e.g. prefix `pendulum.results_`), and returns their paths in
/// output order.
pub fn write_plots(
    dir: &Path,
    prefix: &str,
    recorder: &Recorder,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        action: "cannot create the plot folder; check the path and that its parent is writable",
        source,
    })?;
    let mut written = Vec::new();
    for (out, rows) in recorder.outputs() {
        let path = dir.join(format!("{prefix}{}.svg", out.name));
        let svg = output_svg(out, recorder.times(), rows, &path)?;
        write_whole(&path, svg.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(quantity: &str, unit: &str, columns: &[&str]) -> OutputSpec {
        OutputSpec {
            name: "o".into(),
            quantity: quantity.into(),
            at: "arm".into(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            unit: unit.into(),
        }
    }

    #[test]
    fn columns_of_other_units_are_not_drawn() {
        let out = spec(
            "max_von_mises",
            "Pa, 1, m, m, m",
            &["value", "node", "x", "y", "z"],
        );
        let rows = [5.0, 12.0, 0.1, 0.0, 0.0, 7.0, 3.0, 0.2, 0.0, 0.0];
        let s = plotted_series(&out, &[0.0, 1.0], &rows);
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].0, "value");
        assert_eq!(s[0].1, vec![(0.0, 5.0), (1.0, 7.0)]);
        assert_eq!(value_axis_title(&out), "max von mises [Pa]");
    }

    #[test]
    fn many_columns_are_drawn_as_the_envelope_of_each_component() {
        let names: Vec<String> = (0..10)
            .flat_map(|n| [format!("n{n}.sxx"), format!("n{n}.syy")])
            .collect();
        let cols: Vec<&str> = names.iter().map(String::as_str).collect();
        let out = spec("stress", "Pa", &cols);
        // node n: sxx = n·t, syy = −n (t = 0, 1); one NaN left out
        let mut rows = Vec::new();
        for t in [0.0, 1.0] {
            for n in 0..10 {
                rows.push(n as f64 * t);
                rows.push(-(n as f64));
            }
        }
        rows[2 * 10 + 2 * 9] = f64::NAN; // sxx of node 9 at t = 1
        let s = plotted_series(&out, &[0.0, 1.0], &rows);
        let labels: Vec<&str> = s.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(
            labels,
            [
                "max sxx of 10 columns",
                "min sxx of 10 columns",
                "max syy of 10 columns",
                "min syy of 10 columns"
            ]
        );
        assert_eq!(s[0].1, vec![(0.0, 0.0), (1.0, 8.0)]);
        assert_eq!(s[1].1, vec![(0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(s[2].1, vec![(0.0, 0.0), (1.0, 0.0)]);
        assert_eq!(s[3].1, vec![(0.0, -9.0), (1.0, -9.0)]);
    }

    #[test]
    fn few_columns_are_drawn_one_line_each() {
        let out = spec("position", "m", &["x", "y", "z"]);
        let rows = [1.0, 2.0, 3.0];
        let s = plotted_series(&out, &[0.0], &rows);
        let labels: Vec<&str> = s.iter().map(|(l, _)| l.as_str()).collect();
        assert_eq!(labels, ["x", "y", "z"]);
    }
}
