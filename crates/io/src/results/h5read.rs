//! Reading a results HDF5 file back: format markers first, then every item with its type
//! and shape checked; failures name the file and the object.

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5::{Attribute, Container, File, Location};

use super::error::ResultsError;
use super::names::*;
use super::spec::OutputSpec;
use super::summary::{HotSpot, HotSpots, RunSummary, HOT_SPOT_COLUMNS};

/// One output read back: its description and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputData {
    /// Name, quantity, location, columns and unit.
    pub spec: OutputSpec,
    /// Values, row-major `times.len() × spec.columns.len()`, in `spec.unit`.
    pub rows: Vec<f64>,
}

impl OutputData {
    /// Row `i` (values at time `i`).
    pub fn row(&self, i: usize) -> &[f64] {
        let k = self.spec.width();
        &self.rows[i * k..(i + 1) * k]
    }
}

/// A whole results file.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultsFile {
    /// Program and version that wrote the file.
    pub created_by: String,
    /// Scene file of the run.
    pub scene: String,
    /// Recorded times, s.
    pub times: Vec<f64>,
    /// Outputs in the order they were written (`/outputs@order`).
    pub outputs: Vec<OutputData>,
    /// The run summary.
    pub summary: RunSummary,
}

impl ResultsFile {
    /// The output named `name`, if present.
    pub fn output(&self, name: &str) -> Option<&OutputData> {
        self.outputs.iter().find(|o| o.spec.name == name)
    }
}

/// Reads a results file written by [`write_hdf5`](super::write_hdf5). Rejects files that are
/// not HDF5, not flexbody results, of another major version or not in SI units, and files
/// whose items are missing or have the wrong type or shape.
pub fn read_results(path: &Path) -> Result<ResultsFile, ResultsError> {
    if !has_hdf5_signature(path)? {
        return Err(ResultsError::NotHdf5 {
            path: path.to_path_buf(),
        });
    }
    let file = crate::h5file::open_read(path).map_err(|source| ResultsError::Hdf5 {
        path: path.to_path_buf(),
        object: "/".to_string(),
        source,
    })?;
    let r = Reader {
        path: path.to_path_buf(),
        file,
    };
    r.check_format()?;
    let times = r.times()?;
    let outputs = r.outputs(times.len())?;
    Ok(ResultsFile {
        created_by: r.string_attr(&r.file, "/", ATTR_CREATED_BY)?,
        scene: r.string_attr(&r.file, "/", ATTR_SCENE)?,
        times,
        outputs,
        summary: r.summary()?,
    })
}

/// True if the file carries the HDF5 signature at offset 0, 512, 1024, … (userblock).
fn has_hdf5_signature(path: &Path) -> Result<bool, ResultsError> {
    const SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";
    let io_err = |source| ResultsError::Io {
        path: path.to_path_buf(),
        action: "cannot read the results file",
        source,
    };
    let mut f = std::fs::File::open(path).map_err(io_err)?;
    let len = f.metadata().map_err(io_err)?.len();
    let mut offset = 0u64;
    let mut buf = [0u8; 8];
    while offset + 8 <= len {
        f.seek(SeekFrom::Start(offset)).map_err(io_err)?;
        f.read_exact(&mut buf).map_err(io_err)?;
        if &buf == SIGNATURE {
            return Ok(true);
        }
        offset = if offset == 0 { 512 } else { offset * 2 };
    }
    Ok(false)
}

struct Reader {
    path: PathBuf,
    file: File,
}

/// `<group>@<name>` for error messages (`/@name` at the root).
fn attr_path(group: &str, name: &str) -> String {
    format!("{group}@{name}")
}

impl Reader {
    fn h5(&self, object: &str) -> impl FnOnce(hdf5::Error) -> ResultsError + '_ {
        let object = object.to_string();
        move |source| ResultsError::Hdf5 {
            path: self.path.clone(),
            object,
            source,
        }
    }

    fn bad(&self, object: &str, reason: impl Into<String>) -> ResultsError {
        ResultsError::BadData {
            path: self.path.clone(),
            object: object.to_string(),
            reason: reason.into(),
        }
    }

    fn missing(&self, object: &str) -> ResultsError {
        ResultsError::Missing {
            path: self.path.clone(),
            object: object.to_string(),
        }
    }

    fn optional_attr(&self, loc: &Location, name: &str) -> Option<Attribute> {
        let names = loc.attr_names().ok()?;
        if names.iter().any(|n| n == name) {
            loc.attr(name).ok()
        } else {
            None
        }
    }

    fn attr(&self, loc: &Location, group: &str, name: &str) -> Result<Attribute, ResultsError> {
        self.optional_attr(loc, name)
            .ok_or_else(|| self.missing(&attr_path(group, name)))
    }

    fn read_string(&self, attr: &Attribute, abs: &str) -> Result<String, ResultsError> {
        if !attr.is_scalar() {
            return Err(self.bad(abs, "is not a scalar string"));
        }
        if let Ok(s) = attr.read_scalar::<VarLenUnicode>() {
            return Ok(s.as_str().to_string());
        }
        if let Ok(s) = attr.read_scalar::<VarLenAscii>() {
            return Ok(s.as_str().to_string());
        }
        Err(self.bad(abs, "is not a variable-length string"))
    }

    fn string_attr(&self, loc: &Location, group: &str, name: &str) -> Result<String, ResultsError> {
        let abs = attr_path(group, name);
        self.read_string(&self.attr(loc, group, name)?, &abs)
    }

    fn strings_attr(
        &self,
        loc: &Location,
        group: &str,
        name: &str,
    ) -> Result<Vec<String>, ResultsError> {
        let abs = attr_path(group, name);
        let attr = self.attr(loc, group, name)?;
        if attr.ndim() != 1 {
            return Err(self.bad(&abs, format!("has shape {:?}, expected 1-D", attr.shape())));
        }
        if let Ok(v) = attr.read_raw::<VarLenUnicode>() {
            return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
        }
        if let Ok(v) = attr.read_raw::<VarLenAscii>() {
            return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
        }
        Err(self.bad(&abs, "is not an array of variable-length strings"))
    }

    fn descriptor(&self, c: &Container, abs: &str) -> Result<TypeDescriptor, ResultsError> {
        c.dtype()
            .and_then(|t| t.to_descriptor())
            .map_err(self.h5(abs))
    }

    fn scalar_f64(&self, loc: &Location, group: &str, name: &str) -> Result<f64, ResultsError> {
        let abs = attr_path(group, name);
        let attr = self.attr(loc, group, name)?;
        let desc = self.descriptor(&attr, &abs)?;
        if !matches!(desc, TypeDescriptor::Float(_)) || !attr.is_scalar() {
            return Err(self.bad(
                &abs,
                format!("is {desc} {:?}, expected a scalar float", attr.shape()),
            ));
        }
        attr.read_scalar::<f64>().map_err(self.h5(&abs))
    }

    fn scalar_u64(&self, loc: &Location, group: &str, name: &str) -> Result<u64, ResultsError> {
        let abs = attr_path(group, name);
        let attr = self.attr(loc, group, name)?;
        let desc = self.descriptor(&attr, &abs)?;
        if !attr.is_scalar() {
            return Err(self.bad(
                &abs,
                format!("has shape {:?}, expected a scalar", attr.shape()),
            ));
        }
        match desc {
            TypeDescriptor::Unsigned(_) => attr.read_scalar::<u64>().map_err(self.h5(&abs)),
            TypeDescriptor::Integer(_) => {
                let v = attr.read_scalar::<i64>().map_err(self.h5(&abs))?;
                u64::try_from(v).map_err(|_| self.bad(&abs, format!("is {v}, expected ≥ 0")))
            }
            other => Err(self.bad(&abs, format!("has type {other}, expected an integer"))),
        }
    }

    fn check_format(&self) -> Result<(), ResultsError> {
        let path = self.path.clone();
        let root_string = |name| match self.optional_attr(&self.file, name) {
            Some(a) => self.read_string(&a, &attr_path("/", name)).map(Some),
            None => Ok(None),
        };
        let format = root_string(ATTR_FORMAT)?;
        if format.as_deref() != Some(FORMAT_NAME) {
            return Err(ResultsError::NotResults {
                path,
                found: format.map_or("missing".to_string(), |f| format!("{f:?}")),
            });
        }
        let bad_version = |found: String| ResultsError::BadConvention {
            path: path.clone(),
            attr: ATTR_VERSION,
            found,
            expected: format!("the integer {FORMAT_VERSION}"),
        };
        let version = match self.optional_attr(&self.file, ATTR_VERSION) {
            None => return Err(bad_version("missing".to_string())),
            Some(a) => {
                let desc = self.descriptor(&a, "/@version")?;
                if !matches!(
                    desc,
                    TypeDescriptor::Integer(_) | TypeDescriptor::Unsigned(_)
                ) || !a.is_scalar()
                {
                    return Err(bad_version("not a scalar integer".to_string()));
                }
                a.read_scalar::<i64>().map_err(self.h5("/@version"))?
            }
        };
        if version > FORMAT_VERSION {
            return Err(ResultsError::NewerVersion {
                path,
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        if version != FORMAT_VERSION {
            return Err(bad_version(version.to_string()));
        }
        let units = root_string(ATTR_UNITS)?;
        if units.as_deref() != Some(UNITS) {
            return Err(ResultsError::BadConvention {
                path,
                attr: ATTR_UNITS,
                found: units.map_or("missing".to_string(), |u| format!("{u:?}")),
                expected: format!("{UNITS:?}"),
            });
        }
        Ok(())
    }

    /// A float dataset of the given rank: values row-major and shape.
    fn floats(
        &self,
        loc: &hdf5::Group,
        name: &str,
        abs: &str,
        rank: usize,
    ) -> Result<(Vec<f64>, Vec<usize>), ResultsError> {
        if !loc.link_exists(name) {
            return Err(self.missing(abs));
        }
        let ds = loc
            .dataset(name)
            .map_err(|_| self.bad(abs, "exists but is not a dataset"))?;
        let desc = self.descriptor(&ds, abs)?;
        if !matches!(desc, TypeDescriptor::Float(_)) {
            return Err(self.bad(abs, format!("has type {desc}, expected float")));
        }
        let shape = ds.shape();
        if shape.len() != rank {
            return Err(self.bad(
                abs,
                format!("has shape {shape:?}, expected {rank} dimension(s)"),
            ));
        }
        let values = ds.read_raw::<f64>().map_err(self.h5(abs))?;
        Ok((values, shape))
    }

    fn times(&self) -> Result<Vec<f64>, ResultsError> {
        Ok(self.floats(&self.file, TIME, "/time", 1)?.0)
    }

    fn outputs(&self, n: usize) -> Result<Vec<OutputData>, ResultsError> {
        if !self.file.link_exists(OUTPUTS) {
            return Err(self.missing("/outputs"));
        }
        let g = self
            .file
            .group(OUTPUTS)
            .map_err(|_| self.bad("/outputs", "exists but is not a group"))?;
        let order = self.strings_attr(&g, "/outputs", ATTR_ORDER)?;
        let mut members = g.member_names().map_err(self.h5("/outputs"))?;
        members.sort();
        let mut listed = order.clone();
        listed.sort();
        if members != listed {
            return Err(self.bad(
                "/outputs@order",
                format!("lists {order:?} but the group holds {members:?}"),
            ));
        }
        order.iter().map(|name| self.output(&g, name, n)).collect()
    }

    fn output(&self, g: &hdf5::Group, name: &str, n: usize) -> Result<OutputData, ResultsError> {
        let abs = format!("/outputs/{name}");
        let (rows, shape) = self.floats(g, name, &abs, 2)?;
        let ds = g.dataset(name).map_err(self.h5(&abs))?;
        let columns = self.strings_attr(&ds, &abs, ATTR_COLUMNS)?;
        if shape != [n, columns.len()] {
            return Err(self.bad(
                &abs,
                format!(
                    "has shape {shape:?}, expected [{n}, {}] ({n} times of /time, {} columns of @columns)",
                    columns.len(),
                    columns.len()
                ),
            ));
        }
        Ok(OutputData {
            spec: OutputSpec {
                name: name.to_string(),
                quantity: self.string_attr(&ds, &abs, ATTR_QUANTITY)?,
                at: self.string_attr(&ds, &abs, ATTR_AT)?,
                columns,
                unit: self.string_attr(&ds, &abs, ATTR_UNIT)?,
            },
            rows,
        })
    }

    fn summary(&self) -> Result<RunSummary, ResultsError> {
        const G: &str = "/summary";
        if !self.file.link_exists(SUMMARY) {
            return Err(self.missing(G));
        }
        let g = self
            .file
            .group(SUMMARY)
            .map_err(|_| self.bad(G, "exists but is not a group"))?;
        Ok(RunSummary {
            steps: self.scalar_u64(&g, G, ATTR_STEPS)?,
            newton_iterations: self.scalar_u64(&g, G, ATTR_NEWTON_ITERATIONS)?,
            rejected_steps: self.scalar_u64(&g, G, ATTR_REJECTED_STEPS)?,
            wall_time_s: self.scalar_f64(&g, G, ATTR_WALL_TIME_S)?,
            simulated_time_s: self.scalar_f64(&g, G, ATTR_SIMULATED_TIME_S)?,
            real_time_factor: self.scalar_f64(&g, G, ATTR_REAL_TIME_FACTOR)?,
            energy_drift: self.scalar_f64(&g, G, ATTR_ENERGY_DRIFT)?,
            constraint_drift: self.scalar_f64(&g, G, ATTR_CONSTRAINT_DRIFT)?,
            integrator: self.string_attr(&g, G, ATTR_INTEGRATOR)?,
            step: self.scalar_f64(&g, G, ATTR_STEP)?,
            status: self.string_attr(&g, G, ATTR_STATUS)?,
            // both absent from files written before the monitor existed
            linearity: match self.optional_attr(&g, ATTR_LINEARITY) {
                Some(_) => self.scalar_f64(&g, G, ATTR_LINEARITY)?,
                None => f64::NAN,
            },
            warnings: match self.optional_attr(&g, ATTR_WARNINGS) {
                Some(_) => self.strings_attr(&g, G, ATTR_WARNINGS)?,
                None => Vec::new(),
            },
            hot_spots: self.hot_spots(&g)?,
        })
    }

    /// `/summary/hot_spots/<output>` (absent: no `max_von_mises` output), in the order of
    /// `/summary/hot_spots@order`.
    fn hot_spots(&self, summary: &hdf5::Group) -> Result<Vec<HotSpots>, ResultsError> {
        const G: &str = "/summary/hot_spots";
        if !summary.link_exists(HOT_SPOTS) {
            return Ok(Vec::new());
        }
        let g = summary
            .group(HOT_SPOTS)
            .map_err(|_| self.bad(G, "exists but is not a group"))?;
        let names = self.strings_attr(&g, G, ATTR_ORDER)?;
        let width = HOT_SPOT_COLUMNS.len();
        let mut out = Vec::with_capacity(names.len());
        for name in names {
            let abs = format!("{G}/{name}");
            let (values, shape) = self.floats(&g, &name, &abs, 2)?;
            if shape[1] != width {
                return Err(self.bad(
                    &abs,
                    format!("has shape {shape:?}, expected [N, {width}] (node peak time x y z)"),
                ));
            }
            let ds = g.dataset(&name).map_err(self.h5(&abs))?;
            let rows = values
                .chunks(width)
                .map(|r| HotSpot {
                    node: r[0] as usize,
                    peak: r[1],
                    time: r[2],
                    position: [r[3], r[4], r[5]],
                })
                .collect();
            out.push(HotSpots {
                at: self.string_attr(&ds, &abs, ATTR_AT)?,
                output: name,
                rows,
            });
        }
        Ok(out)
    }
}
