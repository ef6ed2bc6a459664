//! Whole-file writes: data go to a temporary file next to the target, which is renamed onto
//! the target when complete and removed on any failure (also on panic, by `Drop`). A reader
//! (ParaView, meshio) therefore sees either the old file or the new one, never half of one.

use std::io::Write;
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

/// Writes the whole file `target` with the bytes `content`: one `write_all` into a fresh
/// temporary file next to `target`, which is then renamed onto `target`. The target is not
/// checked beforehand (that costs two `stat` calls per file, noticeable at one file per
/// simulation step); when creating or renaming fails, [`check_target`] names the cause.
pub(super) fn write_atomically(target: &Path, content: &[u8]) -> Result<(), VtuError> {
    let io = |action, source| VtuError::Io {
        path: target.to_path_buf(),
        action,
        source,
    };
    let Some(name) = target.file_name() else {
        return Err(check_target(target).err().unwrap_or_else(|| {
            io(
                "the output path has no file name; give a file name",
                std::io::ErrorKind::InvalidInput.into(),
            )
        }));
    };
    let name = name.to_string_lossy();
    let serial = TEMP_SERIAL.fetch_add(1, Ordering::Relaxed);
    let tmp =
        TempPath(target.with_file_name(format!(".{name}.tmp-{}-{serial}", std::process::id())));
    let mut file = match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp.0)
    {
        Ok(f) => f,
        Err(e) => {
            std::mem::forget(tmp); // nothing was created
            check_target(target)?;
            return Err(io(
                "cannot create a file in its folder; check that the folder is writable",
                e,
            ));
        }
    };
    // The content is assembled in memory by the caller: one write, no buffering layer.
    file.write_all(content)
        .map_err(|e| io("cannot write the file; check free disk space", e))?;
    // No fsync: the rename protects against an interrupted process (the case that matters
    // for a series written while a run goes on), and syncing every step would cost more
    // than the writing itself.
    drop(file);
    if let Err(e) = std::fs::rename(&tmp.0, target) {
        check_target(target)?;
        return Err(io("cannot move the finished file into place", e));
    }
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
