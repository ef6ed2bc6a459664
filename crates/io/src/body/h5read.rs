//! HDF5 reading helpers that turn every failure into a [`BodyError`] naming the file and
//! the dataset: presence, type class, rank and shape are checked before data are used.

use std::path::{Path, PathBuf};

use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5::{Attribute, Container, Dataset, Group, Location};

use super::error::BodyError;

/// Numeric class a dataset must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Signed or unsigned integer.
    Int,
    /// Floating point.
    Float,
}

/// The body file being read, for error messages.
#[derive(Debug, Clone)]
pub struct Ctx {
    pub path: PathBuf,
}

impl Ctx {
    pub fn new(path: &Path) -> Self {
        Ctx {
            path: path.to_path_buf(),
        }
    }

    pub fn h5(&self, dataset: &str) -> impl FnOnce(hdf5::Error) -> BodyError + '_ {
        let dataset = dataset.to_string();
        move |source| BodyError::Hdf5 {
            path: self.path.clone(),
            dataset,
            source,
        }
    }

    pub fn bad(&self, dataset: &str, reason: impl Into<String>) -> BodyError {
        BodyError::BadData {
            path: self.path.clone(),
            dataset: dataset.to_string(),
            reason: reason.into(),
        }
    }

    pub fn missing(&self, dataset: &str) -> BodyError {
        BodyError::Missing {
            path: self.path.clone(),
            dataset: dataset.to_string(),
        }
    }

    /// Sub-group `name` of `parent` (absolute path `abs`), if it exists.
    pub fn optional_group(
        &self,
        parent: &Group,
        name: &str,
        abs: &str,
    ) -> Result<Option<Group>, BodyError> {
        if !parent.link_exists(name) {
            return Ok(None);
        }
        parent
            .group(name)
            .map(Some)
            .map_err(|_| self.bad(abs, "exists but is not a group"))
    }

    /// Sub-group `name` of `parent` (absolute path `abs`), required.
    pub fn group(&self, parent: &Group, name: &str, abs: &str) -> Result<Group, BodyError> {
        self.optional_group(parent, name, abs)?
            .ok_or_else(|| self.missing(abs))
    }

    /// Dataset `name` of `parent`, if it exists.
    pub fn optional_dataset(
        &self,
        parent: &Group,
        name: &str,
        abs: &str,
    ) -> Result<Option<Dataset>, BodyError> {
        if !parent.link_exists(name) {
            return Ok(None);
        }
        parent
            .dataset(name)
            .map(Some)
            .map_err(|_| self.bad(abs, "exists but is not a dataset"))
    }

    /// Dataset `name` of `parent`, required.
    pub fn dataset(&self, parent: &Group, name: &str, abs: &str) -> Result<Dataset, BodyError> {
        self.optional_dataset(parent, name, abs)?
            .ok_or_else(|| self.missing(abs))
    }

    /// Attribute `name` of `loc`, if present.
    pub fn optional_attr(&self, loc: &Location, name: &str) -> Option<Attribute> {
        if loc
            .attr_names()
            .map(|names| names.iter().any(|n| n == name))
            .unwrap_or(false)
        {
            loc.attr(name).ok()
        } else {
            None
        }
    }

    /// Attribute `name` of `loc`, required; `abs` is reported as `<group>@<name>`.
    pub fn attr(&self, loc: &Location, name: &str, abs: &str) -> Result<Attribute, BodyError> {
        self.optional_attr(loc, name)
            .ok_or_else(|| self.missing(abs))
    }

    /// Checks the numeric class of `c` (integers are never read from floats and vice versa).
    pub fn expect_class(&self, c: &Container, class: Class, abs: &str) -> Result<(), BodyError> {
        let desc = c
            .dtype()
            .and_then(|t| t.to_descriptor())
            .map_err(self.h5(abs))?;
        let ok = match class {
            Class::Int => matches!(
                desc,
                TypeDescriptor::Integer(_) | TypeDescriptor::Unsigned(_)
            ),
            Class::Float => matches!(desc, TypeDescriptor::Float(_)),
        };
        if ok {
            Ok(())
        } else {
            Err(self.bad(abs, format!("has type {desc}, expected {class:?}")))
        }
    }

    /// Shape of `ds`, required to have `rank` dimensions.
    pub fn shape(&self, ds: &Container, rank: usize, abs: &str) -> Result<Vec<usize>, BodyError> {
        let shape = ds.get_shape().map_err(self.h5(abs))?;
        if shape.len() != rank {
            return Err(self.bad(
                abs,
                format!("has shape {shape:?}, expected {rank} dimension(s)"),
            ));
        }
        Ok(shape)
    }

    /// A 1-D float dataset.
    pub fn floats_1d(&self, ds: &Dataset, abs: &str) -> Result<Vec<f64>, BodyError> {
        self.expect_class(ds, Class::Float, abs)?;
        self.shape(ds, 1, abs)?;
        ds.read_raw::<f64>().map_err(self.h5(abs))
    }

    /// A 2-D float dataset with its shape (rows, cols), row-major.
    pub fn floats_2d(
        &self,
        ds: &Dataset,
        abs: &str,
    ) -> Result<(Vec<f64>, usize, usize), BodyError> {
        self.expect_class(ds, Class::Float, abs)?;
        let shape = self.shape(ds, 2, abs)?;
        let data = ds.read_raw::<f64>().map_err(self.h5(abs))?;
        Ok((data, shape[0], shape[1]))
    }

    /// A float dataset of the given rank with its shape, row-major (rank 0: one value).
    pub fn floats(
        &self,
        ds: &Dataset,
        rank: usize,
        abs: &str,
    ) -> Result<(Vec<f64>, Vec<usize>), BodyError> {
        self.expect_class(ds, Class::Float, abs)?;
        let shape = self.shape(ds, rank, abs)?;
        let data = if rank == 0 {
            vec![ds.read_scalar::<f64>().map_err(self.h5(abs))?]
        } else {
            ds.read_raw::<f64>().map_err(self.h5(abs))?
        };
        Ok((data, shape))
    }

    /// Integers of a dataset of any integer type and the given rank, converted to `T` with a
    /// range check (HDF5 would silently clamp).
    pub fn ints<T>(
        &self,
        ds: &Dataset,
        rank: usize,
        abs: &str,
    ) -> Result<(Vec<T>, Vec<usize>), BodyError>
    where
        T: TryFrom<i64> + TryFrom<u64>,
    {
        self.expect_class(ds, Class::Int, abs)?;
        let shape = self.shape(ds, rank, abs)?;
        let signed = matches!(
            ds.dtype()
                .and_then(|t| t.to_descriptor())
                .map_err(self.h5(abs))?,
            TypeDescriptor::Integer(_)
        );
        let out_of_range =
            |i: usize, v: String| self.bad(abs, format!("entry {i} = {v} is out of range"));
        let values = if signed {
            let raw = ds.read_raw::<i64>().map_err(self.h5(abs))?;
            raw.into_iter()
                .enumerate()
                .map(|(i, v)| T::try_from(v).map_err(|_| out_of_range(i, v.to_string())))
                .collect::<Result<Vec<T>, _>>()?
        } else {
            let raw = ds.read_raw::<u64>().map_err(self.h5(abs))?;
            raw.into_iter()
                .enumerate()
                .map(|(i, v)| T::try_from(v).map_err(|_| out_of_range(i, v.to_string())))
                .collect::<Result<Vec<T>, _>>()?
        };
        Ok((values, shape))
    }

    /// A 1-D dataset of strings.
    pub fn strings_1d(&self, ds: &Dataset, abs: &str) -> Result<Vec<String>, BodyError> {
        self.shape(ds, 1, abs)?;
        if let Ok(v) = ds.read_raw::<VarLenUnicode>() {
            return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
        }
        if let Ok(v) = ds.read_raw::<VarLenAscii>() {
            return Ok(v.iter().map(|s| s.as_str().to_string()).collect());
        }
        Err(self.bad(abs, "is not a dataset of variable-length strings"))
    }

    /// A scalar string attribute.
    pub fn attr_string(&self, attr: &Attribute, abs: &str) -> Result<String, BodyError> {
        if let Ok(s) = attr.read_scalar::<VarLenUnicode>() {
            return Ok(s.as_str().to_string());
        }
        if let Ok(s) = attr.read_scalar::<VarLenAscii>() {
            return Ok(s.as_str().to_string());
        }
        Err(self.bad(abs, "is not a scalar variable-length string"))
    }

    /// A scalar float attribute.
    pub fn attr_f64(&self, attr: &Attribute, abs: &str) -> Result<f64, BodyError> {
        self.expect_class(attr, Class::Float, abs)?;
        if !attr.is_scalar() {
            return Err(self.bad(
                abs,
                format!("has shape {:?}, expected a scalar", attr.shape()),
            ));
        }
        attr.read_scalar::<f64>().map_err(self.h5(abs))
    }

    /// A 1-D float attribute of exactly `len` entries.
    pub fn attr_f64s(
        &self,
        attr: &Attribute,
        len: usize,
        abs: &str,
    ) -> Result<Vec<f64>, BodyError> {
        self.expect_class(attr, Class::Float, abs)?;
        let shape = self.shape(attr, 1, abs)?;
        if shape[0] != len {
            return Err(self.bad(abs, format!("has {} entries, expected {len}", shape[0])));
        }
        attr.read_raw::<f64>().map_err(self.h5(abs))
    }

    /// A scalar integer attribute.
    pub fn attr_i64(&self, attr: &Attribute, abs: &str) -> Result<i64, BodyError> {
        self.expect_class(attr, Class::Int, abs)?;
        if !attr.is_scalar() {
            return Err(self.bad(
                abs,
                format!("has shape {:?}, expected a scalar", attr.shape()),
            ));
        }
        attr.read_scalar::<i64>().map_err(self.h5(abs))
    }
}
