//! CSV results: one file `<dir>/<name>.csv` per output, header `time,<columns…>`, one line
//! per recorded time, numbers in shortest round-trip form.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::atomic::TempFile;
use super::error::ResultsError;
use super::recorder::Recorder;
use super::spec::OutputSpec;

/// Shortest decimal text of `x` that parses back to the same bits: Rust's `{}` for
/// magnitudes in [1e-5, 1e16) and for 0, ±inf, NaN; `{:e}` (e.g. `1.25e-9`) otherwise, so
/// tiny and huge values do not become hundreds of digits.
pub fn format_value(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// Writes one CSV file per output into `dir` (created if missing) and returns their paths in
/// output order. Each file is written to a temporary file in `dir`; all are renamed into
/// place only when every one is complete, and on any error the temporary files are removed.
pub fn write_csv(dir: &Path, recorder: &Recorder) -> Result<Vec<PathBuf>, ResultsError> {
    std::fs::create_dir_all(dir).map_err(|source| ResultsError::Io {
        path: dir.to_path_buf(),
        action: "cannot create the CSV folder; check the path and that its parent is writable",
        source,
    })?;
    let mut pending = Vec::with_capacity(recorder.spec().outputs.len());
    for (out, rows) in recorder.outputs() {
        let path = dir.join(format!("{}.csv", out.name));
        let tmp = TempFile::create(&path)?;
        write_table(tmp.path(), out, recorder.times(), rows).map_err(|source| {
            ResultsError::Io {
                path: path.clone(),
                action: "cannot write the CSV file; check free space and permissions",
                source,
            }
        })?;
        pending.push((tmp, path));
    }
    let mut written = Vec::with_capacity(pending.len());
    for (tmp, path) in pending {
        tmp.commit()?;
        written.push(path);
    }
    Ok(written)
}

fn write_table(tmp: &Path, out: &OutputSpec, times: &[f64], rows: &[f64]) -> std::io::Result<()> {
    let mut w = BufWriter::new(std::fs::File::create(tmp)?);
    write!(w, "time")?;
    for col in &out.columns {
        write!(w, ",{col}")?;
    }
    writeln!(w)?;
    let k = out.width();
    for (i, &t) in times.iter().enumerate() {
        write!(w, "{}", format_value(t))?;
        for &v in &rows[i * k..(i + 1) * k] {
            write!(w, ",{}", format_value(v))?;
        }
        writeln!(w)?;
    }
    w.into_inner().map_err(|e| e.into_error())?.sync_all()
}

/// A CSV results file read back.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    /// Column names after `time`.
    pub columns: Vec<String>,
    /// The time column, s.
    pub times: Vec<f64>,
    /// The other columns, row-major `times.len() × columns.len()`.
    pub rows: Vec<f64>,
}

/// Reads a CSV file written by [`write_csv`]; errors name the file and the line.
pub fn read_csv(path: &Path) -> Result<CsvTable, ResultsError> {
    let text = std::fs::read_to_string(path).map_err(|source| ResultsError::Io {
        path: path.to_path_buf(),
        action: "cannot read the CSV file",
        source,
    })?;
    let bad = |line: usize, reason: String| ResultsError::BadCsv {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate();
    let header = match lines.next() {
        Some((_, h)) => h,
        None => {
            return Err(bad(
                1,
                "the file is empty; expected a header `time,…`".into(),
            ))
        }
    };
    let mut names = header.split(',');
    if names.next() != Some("time") {
        return Err(bad(
            1,
            format!("header {header:?} does not start with `time`"),
        ));
    }
    let columns: Vec<String> = names.map(str::to_string).collect();
    let (mut times, mut rows) = (Vec::new(), Vec::new());
    for (i, line) in lines {
        let number = i + 1;
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != columns.len() + 1 {
            return Err(bad(
                number,
                format!(
                    "{} fields, expected {} (time and {} columns)",
                    fields.len(),
                    columns.len() + 1,
                    columns.len()
                ),
            ));
        }
        for (j, field) in fields.iter().enumerate() {
            let v: f64 = field.trim().parse().map_err(|_| {
                bad(
                    number,
                    format!("field {} ({field:?}) is not a number", j + 1),
                )
            })?;
            if j == 0 {
                times.push(v);
            } else {
                rows.push(v);
            }
        }
    }
    Ok(CsvTable {
        columns,
        times,
        rows,
    })
}
