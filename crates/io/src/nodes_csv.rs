//! Node coordinates and node sets as CSV, for bodies built from external FE matrices.
//!
//! `nodes.csv`: one node per row, `x,y,z` in metres; the 0-based data row is the node index.
//! `sets.csv`: one `name,node` pair per row (node = 0-based index). In both files blank lines and
//! lines starting with `#` are skipped, and a first line that is not data (e.g. `x,y,z` or
//! `name,node`) is taken as a header.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Why a CSV file could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CsvError {
    /// The file could not be opened, read or written.
    #[error("{path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// The operating-system error.
        message: String,
    },
    /// A line is malformed.
    #[error("{file}:{line}: {message}")]
    Syntax {
        /// File path.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong and what is expected.
        message: String,
    },
}

fn read(path: &Path) -> Result<String, CsvError> {
    std::fs::read_to_string(path).map_err(|e| CsvError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

fn write(path: &Path, text: &str) -> Result<(), CsvError> {
    std::fs::write(path, text).map_err(|e| CsvError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Data lines `(1-based line number, fields)`, skipping blanks, `#` comments and a header.
fn data_lines(
    text: &str,
    is_data: impl Fn(&[&str]) -> bool,
) -> impl Iterator<Item = (usize, Vec<&str>)> {
    let mut first = true;
    text.lines().enumerate().filter_map(move |(i, l)| {
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            return None;
        }
        let f: Vec<&str> = t.split(',').map(str::trim).collect();
        let header = first && !is_data(&f);
        first = false;
        (!header).then_some((i + 1, f))
    })
}

/// Reads `nodes.csv` (x,y,z per row, m): the node coordinates, row = node index.
pub fn read_nodes_csv(path: &Path) -> Result<Vec<[f64; 3]>, CsvError> {
    parse_nodes_csv(&read(path)?, &path.display().to_string())
}

/// Parses the text of a `nodes.csv`; `file` names it in error messages.
pub fn parse_nodes_csv(text: &str, file: &str) -> Result<Vec<[f64; 3]>, CsvError> {
    let is_data = |f: &[&str]| f.iter().all(|s| s.parse::<f64>().is_ok());
    let mut nodes = Vec::new();
    for (line, f) in data_lines(text, is_data) {
        let err = |message: String| CsvError::Syntax {
            file: file.into(),
            line,
            message,
        };
        if f.len() != 3 {
            return Err(err(format!(
                "expected 'x,y,z' (3 numbers, m), found {} fields",
                f.len()
            )));
        }
        let mut x = [0.0; 3];
        for (c, s) in f.iter().enumerate() {
            x[c] = s
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    err(format!(
                        "coordinate {} '{s}' is not a finite number",
                        ["x", "y", "z"][c]
                    ))
                })?;
        }
        nodes.push(x);
    }
    if nodes.is_empty() {
        return Err(CsvError::Syntax {
            file: file.into(),
            line: 1,
            message: "no node rows 'x,y,z' found".into(),
        });
    }
    Ok(nodes)
}

/// Reads `sets.csv` (name,node per row): node sets as sorted, unique 0-based node indices.
/// `node_count` is the number of nodes; larger indices are an error.
pub fn read_sets_csv(
    path: &Path,
    node_count: usize,
) -> Result<BTreeMap<String, Vec<u32>>, CsvError> {
    parse_sets_csv(&read(path)?, &path.display().to_string(), node_count)
}

/// Parses the text of a `sets.csv`; `file` names it in error messages.
pub fn parse_sets_csv(
    text: &str,
    file: &str,
    node_count: usize,
) -> Result<BTreeMap<String, Vec<u32>>, CsvError> {
    let is_data = |f: &[&str]| f.len() == 2 && f[1].parse::<u32>().is_ok();
    let mut sets: BTreeMap<String, Vec<u32>> = BTreeMap::new();
    for (line, f) in data_lines(text, is_data) {
        let err = |message: String| CsvError::Syntax {
            file: file.into(),
            line,
            message,
        };
        if f.len() != 2 || f[0].is_empty() {
            return Err(err(
                "expected 'name,node' (set name, 0-based node index)".into()
            ));
        }
        let node = f[1]
            .parse::<u32>()
            .map_err(|_| err(format!("node '{}' is not a non-negative integer", f[1])))?;
        if node as usize >= node_count {
            return Err(err(format!("node {node} of set '{}' is out of range: nodes.csv has {node_count} nodes (indices are 0-based)", f[0])));
        }
        sets.entry(f[0].to_string()).or_default().push(node);
    }
    for v in sets.values_mut() {
        v.sort_unstable();
        v.dedup();
    }
    Ok(sets)
}

/// Writes `nodes` as `nodes.csv` (header `x,y,z`, 17 significant digits).
pub fn write_nodes_csv(path: &Path, nodes: &[[f64; 3]]) -> Result<(), CsvError> {
    let mut s = String::from("x,y,z\n");
    for x in nodes {
        let _ = writeln!(s, "{:.16e},{:.16e},{:.16e}", x[0], x[1], x[2]);
    }
    write(path, &s)
}

/// Writes node sets as `sets.csv` (header `name,node`).
pub fn write_sets_csv(path: &Path, sets: &BTreeMap<String, Vec<u32>>) -> Result<(), CsvError> {
    let mut s = String::from("name,node\n");
    for (name, nodes) in sets {
        for n in nodes {
            let _ = writeln!(s, "{name},{n}");
        }
    }
    write(path, &s)
}
