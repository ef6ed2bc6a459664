//! Abaqus input: nodes and node sets of an `.inp` file (`*Node`, `*Nset` incl. `generate`), and
//! the coordinate form of `*MATRIX GENERATE` output (`.mtx` lines `node, dof, node, dof, value`).
//!
//! Only what a body needs is read: other keywords and their data lines are skipped. Node labels
//! are kept as in the file; the mapping to 0-based node indices (order of appearance) is done
//! by the consumer through [`InpModel::node_labels`].

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// Nodes and node sets of an Abaqus `.inp` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InpModel {
    /// Node labels in order of appearance; the position is the 0-based node index.
    pub node_labels: Vec<i64>,
    /// Node coordinates (file units, m expected), same order as `node_labels`.
    pub nodes: Vec<[f64; 3]>,
    /// Node sets: name (as written, case kept) → node labels in file order.
    pub node_sets: BTreeMap<String, Vec<i64>>,
}

impl InpModel {
    /// Map node label → 0-based node index.
    pub fn label_index(&self) -> HashMap<i64, usize> {
        self.node_labels
            .iter()
            .enumerate()
            .map(|(i, &l)| (l, i))
            .collect()
    }
}

/// One entry of a `*MATRIX GENERATE` coordinate file: `row node, row dof, col node, col dof, value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbaqusMatrixEntry {
    /// Row node label.
    pub row_node: i64,
    /// Row DOF (1..=3 translations, 4..=6 rotations).
    pub row_dof: u32,
    /// Column node label.
    pub col_node: i64,
    /// Column DOF.
    pub col_dof: u32,
    /// Value (kg or N/m for translational DOFs).
    pub value: f64,
}

/// Why an Abaqus file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AbaqusError {
    /// The file could not be opened or read.
    #[error("{path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// The operating-system error.
        message: String,
    },
    /// A line is malformed or refers to something unknown.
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

fn read(path: &Path) -> Result<String, AbaqusError> {
    std::fs::read_to_string(path).map_err(|e| AbaqusError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Reads the nodes and node sets of an Abaqus `.inp` file.
pub fn read_inp(path: &Path) -> Result<InpModel, AbaqusError> {
    parse_inp(&read(path)?, &path.display().to_string())
}

enum Section {
    Other,
    Node { nset: Option<String> },
    Nset { name: String, generate: bool },
}

/// The value of `key=value` among the keyword-line parameters (key case-insensitive).
fn parameter(params: &[&str], key: &str) -> Option<String> {
    params.iter().find_map(|p| {
        let (k, v) = p.split_once('=')?;
        k.trim()
            .eq_ignore_ascii_case(key)
            .then(|| v.trim().trim_matches('"').to_string())
    })
}

/// Parses the text of an `.inp` file; `file` names it in error messages.
pub fn parse_inp(text: &str, file: &str) -> Result<InpModel, AbaqusError> {
    let mut model = InpModel::default();
    let mut seen: HashMap<i64, usize> = HashMap::new();
    let mut section = Section::Other;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let err = |message: String| AbaqusError::Syntax {
            file: file.into(),
            line,
            message,
        };
        let t = raw.trim();
        if t.is_empty() || t.starts_with("**") {
            continue;
        }
        if let Some(kw) = t.strip_prefix('*') {
            let parts: Vec<&str> = kw.split(',').map(str::trim).collect();
            let name = parts[0].to_ascii_lowercase();
            let params = &parts[1..];
            section = match name.as_str() {
                "node" => Section::Node {
                    nset: parameter(params, "nset"),
                },
                "nset" => {
                    let set = parameter(params, "nset")
                        .ok_or_else(|| err("*Nset without 'nset=NAME'".into()))?;
                    model.node_sets.entry(set.clone()).or_default();
                    Section::Nset {
                        name: set,
                        generate: params.iter().any(|p| p.eq_ignore_ascii_case("generate")),
                    }
                }
                _ => Section::Other,
            };
            continue;
        }
        let fields: Vec<&str> = t
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        let label = |s: &str| {
            s.parse::<i64>()
                .map_err(|_| err(format!("'{s}' is not an integer node label (node-set references by name are not supported)")))
        };
        match &section {
            Section::Other => {}
            Section::Node { nset } => {
                if fields.len() != 4 {
                    return Err(err(format!("expected a node line 'label, x, y, z', found {} fields (3D solid nodes are required)", fields.len())));
                }
                let l = label(fields[0])?;
                let mut x = [0.0; 3];
                for c in 0..3 {
                    x[c] = fields[c + 1]
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            err(format!(
                                "coordinate '{}' of node {l} is not a finite number",
                                fields[c + 1]
                            ))
                        })?;
                }
                if seen.insert(l, model.nodes.len()).is_some() {
                    return Err(err(format!("node label {l} is defined twice")));
                }
                model.node_labels.push(l);
                model.nodes.push(x);
                if let Some(s) = nset {
                    model.node_sets.entry(s.clone()).or_default().push(l);
                }
            }
            Section::Nset { name, generate } => {
                let labels = model
                    .node_sets
                    .get_mut(name)
                    .expect("set created at its keyword");
                if *generate {
                    if fields.len() < 2 || fields.len() > 3 {
                        return Err(err(
                            "expected 'first, last[, increment]' in a *Nset, generate block".into(),
                        ));
                    }
                    let (a, b) = (label(fields[0])?, label(fields[1])?);
                    let step = if fields.len() == 3 {
                        label(fields[2])?
                    } else {
                        1
                    };
                    if step <= 0 || b < a {
                        return Err(err(format!("generate range {a}, {b}, {step} is empty or has a non-positive increment")));
                    }
                    labels.extend((a..=b).step_by(step as usize));
                } else {
                    for f in &fields {
                        labels.push(label(f)?);
                    }
                }
            }
        }
    }
    Ok(model)
}

/// Reads an Abaqus `*MATRIX GENERATE` coordinate file (lines `node, dof, node, dof, value`).
pub fn read_abaqus_mtx(path: &Path) -> Result<Vec<AbaqusMatrixEntry>, AbaqusError> {
    parse_abaqus_mtx(&read(path)?, &path.display().to_string())
}

/// Parses the text of an Abaqus coordinate matrix file; `file` names it in error messages.
/// Blank lines and `*`-comment lines are skipped; fields may be separated by commas or blanks.
pub fn parse_abaqus_mtx(text: &str, file: &str) -> Result<Vec<AbaqusMatrixEntry>, AbaqusError> {
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let err = |message: String| AbaqusError::Syntax {
            file: file.into(),
            line,
            message,
        };
        let t = raw.trim();
        if t.is_empty() || t.starts_with('*') {
            continue;
        }
        let f: Vec<&str> = t
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        if f.len() != 5 {
            return Err(err(format!(
                "expected 'node, dof, node, dof, value', found {} fields",
                f.len()
            )));
        }
        let node = |s: &str| {
            s.parse::<i64>()
                .map_err(|_| err(format!("node label '{s}' is not an integer")))
        };
        let dof = |s: &str| {
            s.parse::<u32>()
                .ok()
                .filter(|d| (1..=6).contains(d))
                .ok_or_else(|| err(format!("DOF '{s}' is not 1..6")))
        };
        let value = f[4]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| err(format!("value '{}' is not a finite number", f[4])))?;
        out.push(AbaqusMatrixEntry {
            row_node: node(f[0])?,
            row_dof: dof(f[1])?,
            col_node: node(f[2])?,
            col_dof: dof(f[3])?,
            value,
        });
    }
    if out.is_empty() {
        return Err(AbaqusError::Syntax {
            file: file.into(),
            line: 1,
            message: "no matrix entries 'node, dof, node, dof, value' found".into(),
        });
    }
    Ok(out)
}
