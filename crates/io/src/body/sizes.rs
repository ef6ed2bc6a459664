//! Storage used by each top-level part of a body file, for the summary `reduce` prints.

use std::path::Path;

use hdf5::Group;

use super::error::BodyError;
use super::read::BodyReader;

/// The parts whose sizes [`group_sizes`] reports, in this order.
const PARTS: [&str; 14] = [
    "/mesh",
    "/material",
    "/fe",
    "/modes",
    "/reduced",
    "/interfaces",
    "/invariants/ffrf",
    "/invariants/ffrf_lumped",
    "/invariants/gcms",
    "/stress",
    "/stress_recovery",
    "/geometric_stiffness",
    "/geometric_stiffness_nodal",
    "/nonlinear",
];

/// For each part of the body file at `path` that is present (`/mesh`, `/material`, `/fe`,
/// `/modes`, `/reduced`, `/interfaces`, `/invariants/ffrf`, `/invariants/ffrf_lumped`, `/invariants/gcms`,
/// `/stress`, `/stress_recovery`, `/geometric_stiffness`, `/geometric_stiffness_nodal`, `/nonlinear`, in this order): its group path and the bytes of file storage allocated to all datasets in it
/// (recursively; HDF5's `H5Dget_storage_size`, excluding attributes, metadata and the
/// heap data of variable-length strings).
pub fn group_sizes(path: &Path) -> Result<Vec<(String, u64)>, BodyError> {
    let reader = BodyReader::open(path)?;
    let ctx = &reader.ctx;
    let mut out = Vec::new();
    for part in PARTS {
        let rel = &part[1..];
        // `link_exists` on "a/b" needs "a" to exist.
        let present = rel
            .split('/')
            .scan(String::new(), |prefix, piece| {
                if !prefix.is_empty() {
                    prefix.push('/');
                }
                prefix.push_str(piece);
                Some(prefix.clone())
            })
            .all(|p| reader.file.link_exists(&p));
        if !present {
            continue;
        }
        let g = reader
            .file
            .group(rel)
            .map_err(|_| ctx.bad(part, "exists but is not a group"))?;
        out.push((part.to_string(), storage_of(&g).map_err(ctx.h5(part))?));
    }
    Ok(out)
}

/// Bytes of storage of every dataset under `group`.
fn storage_of(group: &Group) -> hdf5::Result<u64> {
    let mut total: u64 = group.datasets()?.iter().map(|d| d.storage_size()).sum();
    for sub in group.groups()? {
        total += storage_of(&sub)?;
    }
    Ok(total)
}
