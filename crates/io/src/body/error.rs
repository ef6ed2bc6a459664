//! Errors of the body file: each names the file and the dataset or attribute concerned.

use std::path::PathBuf;

/// Everything that can go wrong writing, opening or reading a body file.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The in-memory body is inconsistent; nothing was written.
    #[error("body not written: {dataset}: {reason}")]
    Invalid {
        /// HDF5 path of the dataset or attribute at fault, e.g. `/mesh/node_sets/left`.
        dataset: String,
        /// What is wrong, with the numbers found.
        reason: String,
    },
    /// A body file holds data that are inconsistent or have the wrong shape or type.
    #[error("{}: {dataset}: {reason}", path.display())]
    BadData {
        /// The body file.
        path: PathBuf,
        /// HDF5 path of the dataset or attribute at fault.
        dataset: String,
        /// What is wrong, with the numbers found.
        reason: String,
    },
    /// The file does not exist or cannot be read, or the output cannot be moved into place.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What flexbody tried to do.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file exists but is not HDF5 at all.
    #[error("{} is not an HDF5 file (no HDF5 signature); a body file is written by `reduce`", path.display())]
    NotHdf5 {
        /// The file concerned.
        path: PathBuf,
    },
    /// The file carries the HDF5 signature but HDF5 cannot open it (cut short, corrupted, or
    /// locked by a program writing it).
    #[error("{}: HDF5 cannot open this file ({detail}): it is a damaged or truncated HDF5 file — write it again with `reduce` — or another program holds it open for writing", path.display())]
    Damaged {
        /// The file concerned.
        path: PathBuf,
        /// HDF5's own description of the failure.
        detail: String,
    },
    /// An HDF5 file that is not a flexbody body file.
    #[error("{} is not a flexbody body file: root attribute `format` is {found} (expected \"flexbody-body\")", path.display())]
    NotABody {
        /// The file concerned.
        path: PathBuf,
        /// What the `format` attribute holds, or `missing`.
        found: String,
    },
    /// A body file written by a newer flexbody with an incompatible layout.
    #[error("{}: body file version {found} is newer than this flexbody reads ({supported}): upgrade flexbody", path.display())]
    NewerVersion {
        /// The file concerned.
        path: PathBuf,
        /// Major version found in the file.
        found: i64,
        /// Major version this build reads.
        supported: i64,
    },
    /// A root attribute that fixes a convention (version, units, DOF order) has a value this
    /// flexbody does not accept.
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
    #[error("{}: required {dataset} is missing; the file is incomplete — write it again with `reduce`", path.display())]
    Missing {
        /// The file concerned.
        path: PathBuf,
        /// HDF5 path of the missing object (attributes as `/group@name`).
        dataset: String,
    },
    /// A node set that the caller asked for does not exist.
    #[error(
        "{}: no node set named {name:?}{}; available: {}",
        path.display(),
        crate::spelling::did_you_mean(name, available),
        list_or_none(available)
    )]
    NoSuchNodeSet {
        /// The file concerned.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// Names of the node sets in the file.
        available: Vec<String>,
    },
    /// An interface that the caller asked for does not exist.
    #[error(
        "{}: no interface named {name:?}{}; available: {}",
        path.display(),
        crate::spelling::did_you_mean(name, available),
        list_or_none(available)
    )]
    NoSuchInterface {
        /// The file concerned.
        path: PathBuf,
        /// The name asked for.
        name: String,
        /// Names of the interfaces in the file.
        available: Vec<String>,
    },
    /// More modes were asked for than the file holds.
    #[error("{}: {requested} modes requested but /modes/basis holds {available}", path.display())]
    TooFewModes {
        /// The file concerned.
        path: PathBuf,
        /// Number of modes asked for.
        requested: usize,
        /// Number of modes in the file.
        available: usize,
    },
    /// The HDF5 library failed on an object (writing, or reading a dataset of unexpected type).
    #[error("{}: {dataset}: HDF5 error: {source}", path.display())]
    Hdf5 {
        /// The file concerned.
        path: PathBuf,
        /// HDF5 path of the object being handled.
        dataset: String,
        /// The library's error.
        source: hdf5::Error,
    },
}

fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names.join(", ")
    }
}
