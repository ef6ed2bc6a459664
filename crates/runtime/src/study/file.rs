//! Writing a study file whole: to a temporary file in the same folder, then renamed into place,
//! so a reader never sees half a file.

use std::path::Path;

use super::error::StudyError;

/// Writes `bytes` to `path` via a temporary file beside it.
pub(crate) fn write_whole(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = |action, source| StudyError::Io {
        path: path.to_path_buf(),
        action,
        source,
    };
    std::fs::write(&tmp, bytes).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io(
            "cannot write the study file; check free space and permissions",
            s,
        )
    })?;
    std::fs::rename(&tmp, path).map_err(|s| {
        let _ = std::fs::remove_file(&tmp);
        io("cannot move the finished study file into place", s)
    })
}
