//! Plots of the outputs of a run: one SVG per output, its value against time, one line per
//! column with a legend of the column names, axis titles with quantity and unit
//! (`position [m]`, `time [s]`). Drawn with plotters' SVG backend (no fonts or Python
//! needed: text is left to the SVG viewer). Files are written whole via a temporary file.

use std::path::{Path, PathBuf};

use flexbody_io::results::{OutputSpec, Recorder};
use plotters::prelude::*;

/// Width × height of a plot \[px\].
pub const PLOT_SIZE: (u32, u32) = (900, 540);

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

/// Axis title of an output's values: `<quantity> [<unit>]` (`[-]` when dimensionless).
pub fn value_axis_title(out: &OutputSpec) -> String {
    let unit = if out.unit.is_empty() {
        "-"
    } else {
        out.unit.as_str()
    };
    format!("{} [{unit}]", out.quantity.replace('_', " "))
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
    let width = out.width();
    let (t0, t1) = range(times.iter().copied());
    let (t0, t1) = match (times.first(), times.last()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        _ => (t0, t1),
    };
    let (y0, y1) = range(rows.iter().copied());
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
    for (c, column) in out.columns.iter().enumerate() {
        let color = Palette99::pick(c).to_rgba();
        let points = times
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, rows[i * width + c]))
            .filter(|(_, y)| y.is_finite());
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(column.as_str())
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
