//! The `.pvd` collection writer: a ParaView data-set series (`<Collection>` of `<DataSet
//! timestep= part= file=/>`), always rewritten whole (temporary file + rename) so that the
//! file on disk is at every moment a complete, valid series. It is rewritten at every
//! append ([`PvdSeries::create`]) or at most once per wall-time interval
//! ([`PvdSeries::create_throttled`], for one entry per simulation step) plus on
//! [`PvdSeries::flush`] and drop.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
/// their files are written. The file on disk is always a complete series listing only data
/// sets already appended (append a file after it is complete), so an interrupted run leaves
/// a valid file and ParaView can open (and reload) a series still being written.
///
/// Made by [`PvdSeries::create`] the file is rewritten at every append and lists every
/// entry. Made by [`PvdSeries::create_throttled`] it is rewritten at the first append and
/// then at an append only once `interval` wall time has passed since the last rewrite, and
/// at [`PvdSeries::flush`] and on drop: a process killed without unwinding leaves a file
/// lacking only the entries of its last `interval`.
#[derive(Debug)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<PvdEntry>,
    /// The `<DataSet …/>` lines of `entries`, formatted once.
    lines: String,
    /// Least wall time between two rewrites (zero: rewrite at every append).
    interval: Duration,
    /// When the file was last rewritten.
    written_at: Instant,
    /// Entries listed in the file on disk.
    on_disk: usize,
}

impl PvdSeries {
    /// Starts the series `path` (replacing an existing file) and writes it empty; every
    /// append rewrites it.
    pub fn create(path: &Path) -> Result<PvdSeries, VtuError> {
        PvdSeries::create_throttled(path, Duration::ZERO)
    }

    /// Starts the series `path` (replacing an existing file) and writes it empty; appends
    /// rewrite it at most once per `interval` of wall time (the first append always), and
    /// [`PvdSeries::flush`] or dropping the series writes what is pending.
    pub fn create_throttled(path: &Path, interval: Duration) -> Result<PvdSeries, VtuError> {
        check_target(path)?;
        let series = PvdSeries {
            path: path.to_path_buf(),
            entries: Vec::new(),
            lines: String::new(),
            interval,
            written_at: Instant::now(),
            on_disk: 0,
        };
        series.write()?;
        Ok(series)
    }

    /// Adds the data set `file` (relative to the `.pvd`'s folder) at `time` as part 0 and
    /// rewrites the `.pvd` (if due, see [`PvdSeries::create_throttled`]).
    pub fn append(&mut self, time: f64, file: &str) -> Result<(), VtuError> {
        self.append_part(time, 0, file)
    }

    /// Adds the data set `file` at `time` as part `part` (one part per body; ParaView
    /// shows the parts of one time step as blocks of one data set) and rewrites the `.pvd`
    /// (if due). If that rewrite fails the entry is not added and the error returned.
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
        self.entries.push(entry);
        let due = self.on_disk == 0 || self.written_at.elapsed() >= self.interval;
        if due {
            if let Err(e) = self.write_pending() {
                self.lines.truncate(before);
                self.entries.pop();
                return Err(e);
            }
        }
        Ok(())
    }

    /// Rewrites the `.pvd` if entries were appended since the last rewrite, so that it lists
    /// every entry.
    pub fn flush(&mut self) -> Result<(), VtuError> {
        if self.on_disk == self.entries.len() {
            return Ok(());
        }
        self.write_pending()
    }

    /// Number of entries listed in the file on disk (all of them after [`PvdSeries::flush`]).
    pub fn entries_on_disk(&self) -> usize {
        self.on_disk
    }

    fn write_pending(&mut self) -> Result<(), VtuError> {
        self.write()?;
        self.written_at = Instant::now();
        self.on_disk = self.entries.len();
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
        const HEAD: &str = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n";
        const TAIL: &str = "  </Collection>\n</VTKFile>\n";
        let mut text = String::with_capacity(HEAD.len() + self.lines.len() + TAIL.len());
        text.push_str(HEAD);
        text.push_str(&self.lines);
        text.push_str(TAIL);
        write_atomically(&self.path, text.as_bytes())
    }
}

impl Drop for PvdSeries {
    /// Lists the pending entries (best effort: an error here is not reported; call
    /// [`PvdSeries::flush`] to see it).
    fn drop(&mut self) {
        let _ = self.flush();
    }
}
