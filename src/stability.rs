//! Rows of the stability report (`docs/stability.md`, issue 6): every case of `tests/stability/`
//! records what it checked, the measured figure, the limit and whether it passed, as one JSON file
//! per case in `target/stability/` (or `$FLEXBODY_STABILITY_DIR`); `make stability-report`
//! gathers them into the Markdown table.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// One case of the stability suite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Short unique identifier, e.g. `stiff-rho08` (file name of the row).
    pub id: String,
    /// Group of the list: `stiff`, `spin`, `rotation`, `long`, `conditioning`,
    /// `constraints`, `step`.
    pub group: String,
    /// What was run and checked, one sentence.
    pub checked: String,
    /// The measured figure with its unit, e.g. `energy drift 3.1e-7`.
    pub measured: String,
    /// The limit the figure is held to, e.g. `< 1e-5`.
    pub limit: String,
    /// `pass`, `fail` or `limitation` (documented, explained in `note`).
    pub verdict: String,
    /// Explanation (required for `limitation`), may be empty.
    pub note: String,
    /// `fast` (part of `make test`) or `long` (`make stability` only).
    pub tier: String,
}

/// Folder the rows are written to.
pub fn rows_dir() -> PathBuf {
    std::env::var_os("FLEXBODY_STABILITY_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/stability"))
}

/// Writes `row` as `<rows_dir>/<id>.json` (through a temporary file, then renamed).
pub fn record(row: &Row) -> std::io::Result<()> {
    let dir = rows_dir();
    std::fs::create_dir_all(&dir)?;
    let path = dir.join(format!("{}.json", row.id));
    let tmp = dir.join(format!(".{}.json.tmp", row.id));
    std::fs::write(
        &tmp,
        serde_json::to_string_pretty(row).map_err(std::io::Error::other)?,
    )?;
    std::fs::rename(tmp, path)
}

/// All rows recorded so far, sorted by group then id.
pub fn read_rows() -> std::io::Result<Vec<Row>> {
    let mut rows = Vec::new();
    let Ok(entries) = std::fs::read_dir(rows_dir()) else {
        return Ok(rows);
    };
    for e in entries {
        let p = e?.path();
        if p.extension().is_some_and(|x| x == "json") {
            let text = std::fs::read_to_string(&p)?;
            let row: Row = serde_json::from_str(&text)
                .map_err(|e| std::io::Error::other(format!("{}: {e}", p.display())))?;
            rows.push(row);
        }
    }
    rows.sort_by(|a, b| (&a.group, &a.id).cmp(&(&b.group, &b.id)));
    Ok(rows)
}
