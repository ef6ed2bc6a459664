//! MatrixMarket coordinate files (`%%MatrixMarket matrix coordinate real general|symmetric`):
//! reader and writer of sparse real matrices. Indices are 1-based in the file and 0-based in
//! memory; a symmetric file stores one triangle and is expanded to both on reading. Values are
//! written with 17 significant digits, so a written matrix reads back bit for bit.

use std::fmt::Write as _;
use std::path::Path;

/// A sparse matrix as coordinate triplets `(row, col, value)`, 0-based; duplicates are allowed
/// (consumers sum them, as in FE assembly).
#[derive(Debug, Clone, PartialEq)]
pub struct CooMatrix {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Entries `(row, col, value)`, 0-based indices.
    pub entries: Vec<(usize, usize, f64)>,
}

/// The symmetry qualifier of a MatrixMarket file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MmSymmetry {
    /// Every stored entry is written.
    General,
    /// Only one triangle is written; the reader mirrors the off-diagonal entries.
    Symmetric,
}

/// A matrix read from a MatrixMarket file.
#[derive(Debug, Clone, PartialEq)]
pub struct MatrixMarket {
    /// The matrix with both triangles (a symmetric file is expanded).
    pub matrix: CooMatrix,
    /// The qualifier the file declared.
    pub symmetry: MmSymmetry,
}

/// Why a MatrixMarket file could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MatrixMarketError {
    /// The file could not be opened, read or written.
    #[error("{path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// The operating-system error.
        message: String,
    },
    /// A line of the file is malformed.
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// File path (or a name given by the caller).
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong and what is expected.
        message: String,
    },
}

/// Reads a MatrixMarket coordinate file (real or integer values, general or symmetric).
pub fn read_matrix_market(path: &Path) -> Result<MatrixMarket, MatrixMarketError> {
    let text = std::fs::read_to_string(path).map_err(|e| MatrixMarketError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_matrix_market(&text, &path.display().to_string())
}

/// Parses the text of a MatrixMarket coordinate file; `file` names it in error messages.
pub fn parse_matrix_market(text: &str, file: &str) -> Result<MatrixMarket, MatrixMarketError> {
    let err = |line: usize, message: String| MatrixMarketError::Syntax {
        file: file.to_string(),
        line,
        message,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (_, header) = lines.next().ok_or_else(|| {
        err(
            1,
            "empty file: expected a '%%MatrixMarket matrix coordinate real general' header".into(),
        )
    })?;
    let symmetry = parse_header(header).map_err(|m| err(1, m))?;
    let mut size: Option<(usize, usize, usize)> = None;
    let mut entries = Vec::new();
    let mut read = 0usize;
    for (no, line) in lines {
        let t = line.trim();
        if t.is_empty() || t.starts_with('%') {
            continue;
        }
        let fields: Vec<&str> = t.split_whitespace().collect();
        let Some((nrows, ncols, nnz)) = size else {
            if fields.len() != 3 {
                return Err(err(
                    no,
                    format!("expected the size line 'rows columns entries', found '{t}'"),
                ));
            }
            let p = |s: &str, what: &str| {
                s.parse::<usize>().map_err(|_| {
                    err(
                        no,
                        format!("size line: {what} '{s}' is not a non-negative integer"),
                    )
                })
            };
            let dims = (
                p(fields[0], "rows")?,
                p(fields[1], "columns")?,
                p(fields[2], "entries")?,
            );
            if symmetry == MmSymmetry::Symmetric && dims.0 != dims.1 {
                return Err(err(
                    no,
                    format!(
                        "a symmetric matrix must be square, the size line says {}×{}",
                        dims.0, dims.1
                    ),
                ));
            }
            size = Some(dims);
            entries.reserve(dims.2);
            continue;
        };
        if fields.len() != 3 {
            return Err(err(
                no,
                format!("expected an entry 'row column value', found '{t}'"),
            ));
        }
        if read == nnz {
            return Err(err(
                no,
                format!("more entries than the {nnz} announced on the size line"),
            ));
        }
        let index = |s: &str, what: &str, max: usize| -> Result<usize, MatrixMarketError> {
            let v = s
                .parse::<usize>()
                .map_err(|_| err(no, format!("{what} index '{s}' is not a positive integer")))?;
            if v == 0 || v > max {
                return Err(err(
                    no,
                    format!("{what} index {v} is outside 1..={max} (indices are 1-based)"),
                ));
            }
            Ok(v - 1)
        };
        let i = index(fields[0], "row", nrows)?;
        let j = index(fields[1], "column", ncols)?;
        let v = fields[2]
            .parse::<f64>()
            .map_err(|_| err(no, format!("value '{}' is not a real number", fields[2])))?;
        if !v.is_finite() {
            return Err(err(no, format!("value '{}' is not finite", fields[2])));
        }
        entries.push((i, j, v));
        if symmetry == MmSymmetry::Symmetric && i != j {
            entries.push((j, i, v));
        }
        read += 1;
    }
    let Some((nrows, ncols, nnz)) = size else {
        return Err(err(
            text.lines().count().max(1),
            "no size line 'rows columns entries' found".into(),
        ));
    };
    if read != nnz {
        return Err(err(text.lines().count().max(1), format!("the size line announces {nnz} entries but the file has {read}: the file is truncated")));
    }
    Ok(MatrixMarket {
        matrix: CooMatrix {
            nrows,
            ncols,
            entries,
        },
        symmetry,
    })
}

fn parse_header(header: &str) -> Result<MmSymmetry, String> {
    let f: Vec<String> = header
        .split_whitespace()
        .map(|s| s.to_ascii_lowercase())
        .collect();
    if f.first().map(String::as_str) != Some("%%matrixmarket") || f.len() != 5 {
        return Err(format!("expected the header '%%MatrixMarket matrix coordinate real general' (or 'symmetric'), found '{}'", header.trim()));
    }
    if f[1] != "matrix" || f[2] != "coordinate" {
        return Err(format!(
            "only sparse 'matrix coordinate' files are supported, this is '{} {}'",
            f[1], f[2]
        ));
    }
    if f[3] != "real" && f[3] != "integer" {
        return Err(format!(
            "only 'real' (or 'integer') values are supported, this file is '{}'",
            f[3]
        ));
    }
    match f[4].as_str() {
        "general" => Ok(MmSymmetry::General),
        "symmetric" => Ok(MmSymmetry::Symmetric),
        other => Err(format!(
            "symmetry '{other}' is not supported: use 'general' or 'symmetric'"
        )),
    }
}

/// The text of a MatrixMarket coordinate file holding `matrix` (1-based indices, 17 significant
/// digits). With [`MmSymmetry::Symmetric`] only the entries with row ≥ column are written (the
/// caller asserts the matrix is symmetric). Each `comments` line is written after the header as
/// a `%` comment.
pub fn format_matrix_market(matrix: &CooMatrix, symmetry: MmSymmetry, comments: &[&str]) -> String {
    let kept: Vec<&(usize, usize, f64)> = matrix
        .entries
        .iter()
        .filter(|(i, j, _)| symmetry == MmSymmetry::General || i >= j)
        .collect();
    let mut s = String::with_capacity(40 * kept.len() + 200);
    let sym = match symmetry {
        MmSymmetry::General => "general",
        MmSymmetry::Symmetric => "symmetric",
    };
    let _ = writeln!(s, "%%MatrixMarket matrix coordinate real {sym}");
    for c in comments {
        for l in c.lines() {
            let _ = writeln!(s, "% {l}");
        }
    }
    let _ = writeln!(s, "{} {} {}", matrix.nrows, matrix.ncols, kept.len());
    for (i, j, v) in kept {
        let _ = writeln!(s, "{} {} {:.16e}", i + 1, j + 1, v);
    }
    s
}

/// Writes `matrix` as a MatrixMarket coordinate file (see [`format_matrix_market`]).
pub fn write_matrix_market(
    path: &Path,
    matrix: &CooMatrix,
    symmetry: MmSymmetry,
    comments: &[&str],
) -> Result<(), MatrixMarketError> {
    std::fs::write(path, format_matrix_market(matrix, symmetry, comments)).map_err(|e| {
        MatrixMarketError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    })
}
