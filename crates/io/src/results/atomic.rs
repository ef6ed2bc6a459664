//! Whole-file writes: data go to a temporary file next to the target, which is renamed onto
//! the target when complete and removed on any failure (also on panic, by `Drop`).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::ResultsError;

/// Serial number of temporary files made by this process.
static TEMP_SERIAL: AtomicU64 = AtomicU64::new(0);

/// A temporary file `.<name>.tmp-<pid>-<n>` in the folder of `target`, created empty; removed
/// when dropped unless [`TempFile::commit`] moved it onto the target.
#[derive(Debug)]
pub(super) struct TempFile {
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

/// The folder of `path` (`.` for a bare file name).
pub(super) fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

impl TempFile {
    /// Creates the temporary file for `target`; fails if the folder is missing or not
    /// writable, or if `target` has no file name or is a folder.
    pub(super) fn create(target: &Path) -> Result<TempFile, ResultsError> {
        let folder = folder_of(target);
        if !folder.is_dir() {
            return Err(ResultsError::FolderMissing {
                path: target.to_path_buf(),
                folder,
            });
        }
        let io = |action, source| ResultsError::Io {
            path: target.to_path_buf(),
            action,
            source,
        };
        let Some(name) = target.file_name() else {
            return Err(io(
                "the output path has no file name; give a file name",
                std::io::Error::from(std::io::ErrorKind::InvalidInput),
            ));
        };
        if target.is_dir() {
            return Err(io(
                "the output path is a folder; give a file name",
                std::io::Error::from(std::io::ErrorKind::IsADirectory),
            ));
        }
        let serial = TEMP_SERIAL.fetch_add(1, Ordering::Relaxed);
        let tmp = target.with_file_name(format!(
            ".{}.tmp-{}-{serial}",
            name.to_string_lossy(),
            std::process::id()
        ));
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| {
                io(
                    "cannot create a file in its folder; check that the folder is writable",
                    e,
                )
            })?;
        Ok(TempFile {
            tmp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// Path of the temporary file.
    pub(super) fn path(&self) -> &Path {
        &self.tmp
    }

    /// Renames the finished temporary file onto the target (replacing an existing file).
    pub(super) fn commit(mut self) -> Result<(), ResultsError> {
        std::fs::rename(&self.tmp, &self.target).map_err(|source| ResultsError::Io {
            path: self.target.clone(),
            action: "cannot move the finished file into place",
            source,
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
