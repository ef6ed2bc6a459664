//! The `.pvd` collection writer: a ParaView data-set series (`<Collection>` of `<DataSet
//! timestep= part= file=/>`), rewritten whole (temporary file + rename) at every append so
//! that the file on disk is always a complete, valid series.

use std::path::{Path, PathBuf};

use super::atomic::{check_target, write_atomically};
use super::error::VtuError;
use super::xml::escape;

/// One data set of a series.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// The `timestep` attribute: time in seconds for a simulation, any ordering number
    /// otherwise (the mode number for `reduce --vtu`).
    pub time: f64,
    /// The `part` attribute: which body (block) of a multi-body scene, 0 for a single one.
    pub part: u32,
    /// The data-set file, relative to the folder of the `.pvd` (as ParaView resolves it).
    pub file: String,
}

/// A `.pvd` collection being written: create it, then [`PvdSeries::append`] data sets as
/// their files are written. After [`PvdSeries::create`] and after every append the file on
/// disk is a complete series, so an interrupted run leaves a valid file and ParaView can
/// open (and reload) a series still being written. Dropping the series needs no finishing.
#[derive(Debug)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<PvdEntry>,
    /// The `<DataSet …/>` lines of `entries`, formatted once.
    lines: String,
}

impl PvdSeries {
    /// Starts the series `path` (replacing an existing file) and writes it empty.
    pub fn create(path: &Path) -> Result<PvdSeries, VtuError> {
        check_target(path)?;
        let series = PvdSeries {
            path: path.to_path_buf(),
            entries: Vec::new(),
            lines: String::new(),
        };
        series.write()?;
        Ok(series)
    }

    /// Adds the data set `file` (relative to the `.pvd`'s folder) at `time` as part 0 and
    /// rewrites the `.pvd`.
    pub fn append(&mut self, time: f64, file: &str) -> Result<(), VtuError> {
        self.append_part(time, 0, file)
    }

    /// Adds the data set `file` at `time` as part `part` (one part per body; ParaView
    /// shows the parts of one time step as blocks of one data set) and rewrites the `.pvd`.
    pub fn append_part(&mut self, time: f64, part: u32, file: &str) -> Result<(), VtuError> {
        let bad = |reason: &str| VtuError::BadEntry {
            path: self.path.clone(),
            file: file.to_string(),
            reason: reason.to_string(),
        };
        if !time.is_finite() {
            return Err(bad("the time step is not finite"));
        }
        if file.is_empty() {
            return Err(bad("the file name is empty"));
        }
        if file.chars().any(char::is_control) {
            return Err(bad("the file name contains a control character"));
        }
        let entry = PvdEntry {
            time,
            part,
            file: file.replace('\\', "/"),
        };
        let before = self.lines.len();
        // `{:?}` of an f64 is its shortest round-trip decimal form.
        self.lines.push_str(&format!(
            "    <DataSet timestep=\"{:?}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
            entry.time,
            entry.part,
            escape(&entry.file)
        ));
        if let Err(e) = self.write() {
            self.lines.truncate(before);
            return Err(e);
        }
        self.entries.push(entry);
        Ok(())
    }

    /// The `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The data sets listed so far, in the order appended.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Writes the whole collection.
    fn write(&self) -> Result<(), VtuError> {
        write_atomically(&self.path, |out| {
            use std::io::Write;
            writeln!(out, "<?xml version=\"1.0\"?>")?;
            writeln!(
                out,
                "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            )?;
            writeln!(out, "  <Collection>")?;
            out.write_all(self.lines.as_bytes())?;
            writeln!(out, "  </Collection>")?;
            writeln!(out, "</VTKFile>")
        })
    }
}
