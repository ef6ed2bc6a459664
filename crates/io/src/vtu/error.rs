//! Errors of the VTK writers: each names the file and what to do.

use std::path::PathBuf;

/// Everything that can go wrong writing a `.vtu` file or a `.pvd` collection.
#[derive(Debug, thiserror::Error)]
pub enum VtuError {
    /// The folder the file should go into does not exist.
    #[error("{}: cannot write: folder {} does not exist; create it or choose another output folder", path.display(), folder.display())]
    FolderMissing {
        /// The file asked for.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// An operating-system error creating, writing or renaming a file.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What flexbody tried to do, and what to check.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The mesh (points, cells) is inconsistent; nothing was written.
    #[error("{}: invalid mesh: {reason}", path.display())]
    BadMesh {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong (with the cell index where there is one).
        reason: String,
    },
    /// A data array does not fit the mesh or is badly named; nothing was written.
    #[error("{}: {kind} data array {name:?}: {reason}", path.display())]
    BadField {
        /// The file that was to be written.
        path: PathBuf,
        /// `point`, `cell` or `field`.
        kind: &'static str,
        /// Name of the array at fault.
        name: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// A collection entry cannot be stored (non-finite time, empty file name).
    #[error("{}: collection entry {file:?}: {reason}", path.display())]
    BadEntry {
        /// The `.pvd` file.
        path: PathBuf,
        /// The data-set file name given.
        file: String,
        /// What is wrong.
        reason: String,
    },
}
