//! Opening and creating HDF5 files without HDF5's advisory file lock.
//!
//! HDF5 (1.10.7 and later) places an `flock` on every file it opens. The descriptor is opened
//! without close-on-exec, so a child process started while a file is open (a Python checker,
//! an FMU importer, a test helper) inherits the lock and keeps it after flexbody has closed the
//! file; a later open of the same file then fails with "unable to lock file, errno = 11". The
//! lock buys nothing here: body and result files are written to a fresh temporary file and
//! renamed into place only when complete, so no reader ever sees a file being written.

use std::path::Path;

use hdf5::File;

/// Opens the HDF5 file at `path` read-only, without the advisory lock.
pub fn open_read(path: &Path) -> hdf5::Result<File> {
    let mut builder = File::with_options();
    builder.fapl().file_locking(false);
    builder.open(path)
}

/// Creates (truncating) the HDF5 file at `path` for writing, without the advisory lock.
pub fn create(path: &Path) -> hdf5::Result<File> {
    let mut builder = File::with_options();
    builder.fapl().file_locking(false);
    builder.create(path)
}

/// [`create`] with the HDF5 1.8 object format as the earliest one written, so an attribute
/// may exceed the 64 KiB of the compact format (stored densely instead): the column names of
/// a stress output at a thousand nodes (6000 names) are about 96 KiB. Readers since HDF5 1.8
/// (2008; h5py, MATLAB, ParaView) read it.
pub fn create_large_attributes(path: &Path) -> hdf5::Result<File> {
    let mut builder = File::with_options();
    builder.fapl().file_locking(false).libver_v18();
    builder.create(path)
}

/// Opens the existing HDF5 file at `path` for reading and writing, without the advisory lock.
pub fn open_rw(path: &Path) -> hdf5::Result<File> {
    let mut builder = File::with_options();
    builder.fapl().file_locking(false);
    builder.open_rw(path)
}
