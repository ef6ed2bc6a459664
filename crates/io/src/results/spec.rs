//! What is recorded: the list of outputs with their columns and units, and provenance.

use super::error::ResultsError;

/// One recorded quantity: a table of `columns.len()` values per time step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSpec {
    /// Name of the output, unique in a run; it is the HDF5 dataset name `/outputs/<name>` and
    /// the CSV file name `<name>.csv`, so it must not be empty, start with `.`, or contain
    /// `/`, `\` or control characters.
    pub name: String,
    /// Quantity recorded, as in the scene file, e.g. `"position"`, `"modal_coordinates"`.
    pub quantity: String,
    /// Where it is taken, as in the scene file, e.g. `"arm#4"`, `"arm:right"`, `"arm"`.
    pub at: String,
    /// Column names, e.g. `["x", "y", "z"]`; at least one, unique, none empty, none named
    /// `time`, and without `,`, `"` or control characters (they head CSV columns).
    pub columns: Vec<String>,
    /// Unit of every column, SI, e.g. `"m"`, `"rad/s"`, `"1"` for dimensionless.
    pub unit: String,
}

impl OutputSpec {
    /// Number of values per time step.
    pub fn width(&self) -> usize {
        self.columns.len()
    }
}

/// Provenance and the outputs of a run, in the order they are recorded and written.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ResultsSpec {
    /// Program and version writing the results, e.g. `"flexbody-simulate 0.1.0"`.
    pub created_by: String,
    /// Path of the scene file the run came from, as given on the command line.
    pub scene: String,
    /// The outputs, in scene order.
    pub outputs: Vec<OutputSpec>,
}

fn bad(output: &str, reason: impl Into<String>) -> ResultsError {
    ResultsError::BadSpec {
        output: output.to_string(),
        reason: reason.into(),
    }
}

fn check_name(name: &str) -> Result<(), ResultsError> {
    if name.is_empty() {
        return Err(bad(
            name,
            "the output name is empty; give every output a name",
        ));
    }
    if name.starts_with('.') {
        return Err(bad(
            name,
            "an output name must not start with `.` (it names a file)",
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|&c| c == '/' || c == '\\' || c.is_control())
    {
        return Err(bad(
            name,
            format!("an output name must not contain {c:?} (it names an HDF5 dataset and a file)"),
        ));
    }
    Ok(())
}

fn check_columns(spec: &OutputSpec) -> Result<(), ResultsError> {
    let name = spec.name.as_str();
    if spec.columns.is_empty() {
        return Err(bad(
            name,
            "it has no columns; list at least one column name",
        ));
    }
    // a set, not a scan of the earlier names: a stress output at 1000 nodes has 6000 columns
    let mut seen = std::collections::HashSet::with_capacity(spec.columns.len());
    for (i, col) in spec.columns.iter().enumerate() {
        if col.is_empty() {
            return Err(bad(name, format!("column {i} has an empty name")));
        }
        if col == "time" {
            return Err(bad(
                name,
                format!("column {i} is named `time`, which is reserved for the time column"),
            ));
        }
        if let Some(c) = col
            .chars()
            .find(|&c| c == ',' || c == '"' || c.is_control())
        {
            return Err(bad(
                name,
                format!("column {i} ({col:?}) contains {c:?}, which a CSV header cannot hold"),
            ));
        }
        if !seen.insert(col.as_str()) {
            return Err(bad(name, format!("column name {col:?} appears twice")));
        }
    }
    Ok(())
}

fn check_text(output: &str, field: &str, text: &str) -> Result<(), ResultsError> {
    if text.contains('\0') {
        return Err(bad(output, format!("{field} contains a NUL character")));
    }
    Ok(())
}

impl ResultsSpec {
    /// Checks that every output can be stored: valid unique names, valid unique columns, no
    /// NUL characters in the strings (HDF5 strings cannot hold them).
    pub fn validate(&self) -> Result<(), ResultsError> {
        check_text("(provenance)", "created_by", &self.created_by)?;
        check_text("(provenance)", "scene", &self.scene)?;
        for (i, out) in self.outputs.iter().enumerate() {
            check_name(&out.name)?;
            check_columns(out)?;
            check_text(&out.name, "quantity", &out.quantity)?;
            check_text(&out.name, "at", &out.at)?;
            check_text(&out.name, "unit", &out.unit)?;
            if self.outputs[..i].iter().any(|o| o.name == out.name) {
                return Err(bad(
                    &out.name,
                    "two outputs have this name; output names must be unique",
                ));
            }
        }
        Ok(())
    }
}
