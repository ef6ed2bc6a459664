//! Errors of the result files: each names the file (or the output) and what to do.

use std::path::PathBuf;

/// Everything that can go wrong describing, writing or reading results.
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// An output description cannot be stored (bad name, no columns, repeated name).
    #[error("output {output:?}: {reason}")]
    BadSpec {
        /// Name of the output at fault (as given).
        output: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The folder the file should go into does not exist.
    #[error("{}: cannot write results: folder {} does not exist; create it or choose another output path", path.display(), folder.display())]
    FolderMissing {
        /// The output file asked for.
        path: PathBuf,
        /// Its folder.
        folder: PathBuf,
    },
    /// An operating-system error creating, writing, renaming or reading a file.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What flexbody tried to do, and what to check.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The HDF5 library failed on an object.
    #[error("{}: {object}: HDF5 error: {source}", path.display())]
    Hdf5 {
        /// The file concerned.
        path: PathBuf,
        /// HDF5 path of the object being handled (attributes as `/group@name`).
        object: String,
        /// The library's error.
        source: hdf5::Error,
    },
    /// The file exists but is not HDF5.
    #[error("{} is not an HDF5 file (no HDF5 signature); a results file is written by `simulate`", path.display())]
    NotHdf5 {
        /// The file concerned.
        path: PathBuf,
    },
    /// An HDF5 file that is not a flexbody results file.
    #[error("{} is not a flexbody results file: root attribute `format` is {found} (expected \"flexbody-results\")", path.display())]
    NotResults {
        /// The file concerned.
        path: PathBuf,
        /// Value found (quoted) or `missing`.
        found: String,
    },
    /// A results file of a newer major version.
    #[error("{}: results file version {found} is newer than this flexbody reads ({supported}): upgrade flexbody", path.display())]
    NewerVersion {
        /// The file concerned.
        path: PathBuf,
        /// Major version found in the file.
        found: i64,
        /// Major version this build reads.
        supported: i64,
    },
    /// A root attribute that fixes a convention (version, units) has a value not accepted.
    #[error("{}: root attribute `{attr}` is {found}, expected {expected}", path.display())]
    BadConvention {
        /// The file concerned.
        path: PathBuf,
        /// Attribute name.
        attr: &'static str,
        /// Value found (quoted) or `missing`.
        found: String,
        /// Value(s) accepted.
        expected: String,
    },
    /// A required group, dataset or attribute is absent.
    #[error("{}: required {object} is missing; the file is incomplete — run `simulate` again", path.display())]
    Missing {
        /// The file concerned.
        path: PathBuf,
        /// HDF5 path of the missing object (attributes as `/group@name`).
        object: String,
    },
    /// A dataset or attribute has the wrong type or shape, or data disagree.
    #[error("{}: {object}: {reason}", path.display())]
    BadData {
        /// The file concerned.
        path: PathBuf,
        /// HDF5 path of the object at fault.
        object: String,
        /// What is wrong, with the numbers found.
        reason: String,
    },
    /// A CSV results file that cannot be parsed.
    #[error("{}:{line}: {reason}", path.display())]
    BadCsv {
        /// The file concerned.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}
