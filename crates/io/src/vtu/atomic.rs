//! Whole-file writes: data go to a temporary file next to the target, which is renamed onto
//! the target when complete and removed on any failure (also on panic, by `Drop`). A reader
//! (ParaView, meshio) therefore sees either the old file or the new one, never half of one.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::VtuError;

/// Serial number of temporary files made by this process.
static TEMP_SERIAL: AtomicU64 = AtomicU64::new(0);

/// The folder of `path` (`.` for a bare file name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Checks that `target` can be written: its folder exists and it is not itself a folder.
pub(super) fn check_target(target: &Path) -> Result<(), VtuError> {
    let folder = folder_of(target);
    if !folder.is_dir() {
        return Err(VtuError::FolderMissing {
            path: target.to_path_buf(),
            folder,
        });
    }
    let io = |action, kind| VtuError::Io {
        path: target.to_path_buf(),
        action,
        source: std::io::Error::from(kind),
    };
    if target.file_name().is_none() {
        return Err(io(
            "the output path has no file name; give a file name",
            std::io::ErrorKind::InvalidInput,
        ));
    }
    if target.is_dir() {
        return Err(io(
            "the output path is a folder; give a file name",
            std::io::ErrorKind::IsADirectory,
        ));
    }
    Ok(())
}

/// Writes a whole file: `fill` writes the content into a buffered temporary file next to
/// `target`, which is then flushed and renamed onto `target`.
pub(super) fn write_atomically(
    target: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), VtuError> {
    check_target(target)?;
    let io = |action, source| VtuError::Io {
        path: target.to_path_buf(),
        action,
        source,
    };
    let name = target.file_name().unwrap_or_default().to_string_lossy();
    let serial = TEMP_SERIAL.fetch_add(1, Ordering::Relaxed);
    let tmp =
        TempPath(target.with_file_name(format!(".{name}.tmp-{}-{serial}", std::process::id())));
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.0)
        .map_err(|e| {
            io(
                "cannot create a file in its folder; check that the folder is writable",
                e,
            )
        })?;
    let mut out = BufWriter::with_capacity(1 << 16, file);
    fill(&mut out)
        .and_then(|()| out.flush())
        .map_err(|e| io("cannot write the file; check free disk space", e))?;
    // No fsync: the rename protects against an interrupted process (the case that matters
    // for a series written while a run goes on), and syncing every step would cost more
    // than the writing itself.
    drop(out);
    std::fs::rename(&tmp.0, target)
        .map_err(|e| io("cannot move the finished file into place", e))?;
    std::mem::forget(tmp);
    Ok(())
}

/// A temporary file removed when dropped (i.e. unless the write completed).
struct TempPath(PathBuf);

impl Drop for TempPath {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}
