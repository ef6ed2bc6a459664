//! Small HDF5 writing helpers: typed attributes and 1-D / 2-D datasets from flat slices.

use hdf5::types::VarLenUnicode;
use hdf5::{Dataset, Group, H5Type, Location};
use ndarray::{ArrayView1, ArrayView2, ArrayView3};

/// An HDF5 string (validation has excluded NUL characters).
pub fn vlen(text: &str) -> hdf5::Result<VarLenUnicode> {
    text.parse::<VarLenUnicode>()
        .map_err(|e| hdf5::Error::from(format!("string {text:?}: {e}")))
}

/// Scalar variable-length UTF-8 string attribute (h5py reads it as `str`).
pub fn str_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&vlen(value)?)
}

/// Scalar numeric attribute.
pub fn scalar_attr<T: H5Type>(loc: &Location, name: &str, value: T) -> hdf5::Result<()> {
    loc.new_attr::<T>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}

/// 1-D numeric attribute.
pub fn array_attr<T: H5Type>(loc: &Location, name: &str, values: &[T]) -> hdf5::Result<()> {
    loc.new_attr_builder()
        .with_data(ArrayView1::from(values))
        .create(name)
        .map(|_| ())
}

/// Scalar (rank-0) dataset.
pub fn dataset_scalar<T: H5Type>(group: &Group, name: &str, value: T) -> hdf5::Result<Dataset> {
    let ds = group.new_dataset::<T>().shape(()).create(name)?;
    ds.write_scalar(&value)?;
    Ok(ds)
}

/// 1-D dataset.
pub fn dataset_1d<T: H5Type>(group: &Group, name: &str, values: &[T]) -> hdf5::Result<Dataset> {
    group
        .new_dataset_builder()
        .with_data(ArrayView1::from(values))
        .create(name)
}

/// 2-D dataset of `rows × cols`, `values` row-major; `chunk` rows per chunk if given.
pub fn dataset_2d<T: H5Type>(
    group: &Group,
    name: &str,
    values: &[T],
    rows: usize,
    cols: usize,
    chunk_rows: Option<usize>,
) -> hdf5::Result<Dataset> {
    let view = ArrayView2::from_shape((rows, cols), values)
        .map_err(|e| hdf5::Error::from(format!("{name}: {e}")))?;
    let builder = group.new_dataset_builder().with_data(view);
    match chunk_rows {
        Some(r) if rows > 0 && cols > 0 => builder.chunk((r.clamp(1, rows), cols)).create(name),
        _ => builder.create(name),
    }
}

/// 3-D dataset of shape `shape`, `values` row-major (C order).
pub fn dataset_3d<T: H5Type>(
    group: &Group,
    name: &str,
    values: &[T],
    shape: [usize; 3],
) -> hdf5::Result<Dataset> {
    let view = ArrayView3::from_shape(shape, values)
        .map_err(|e| hdf5::Error::from(format!("{name}: {e}")))?;
    group.new_dataset_builder().with_data(view).create(name)
}

/// 1-D dataset of variable-length UTF-8 strings.
pub fn strings_1d(group: &Group, name: &str, values: &[&str]) -> hdf5::Result<Dataset> {
    let strings = values
        .iter()
        .map(|s| vlen(s))
        .collect::<hdf5::Result<Vec<_>>>()?;
    dataset_1d(group, name, &strings)
}
