//! Writing the results HDF5 file: root attributes, `/time`, `/outputs/<name>`, `/summary`.

use std::path::Path;

use hdf5::types::VarLenUnicode;
use hdf5::{File, Group, H5Type, Location};
use ndarray::{ArrayView1, ArrayView2};

use super::atomic::TempFile;
use super::error::ResultsError;
use super::names::*;
use super::recorder::Recorder;
use super::summary::{HotSpots, RunSummary, HOT_SPOT_COLUMNS};

/// Writes the recorded results and the run summary to `path` (HDF5, results schema v1,
/// `docs/results-format.md`).
///
/// The data go to a temporary file `.<name>.tmp-<pid>-<n>` in the folder of `path`, renamed
/// onto `path` when complete (replacing an existing file); on any error the temporary file
/// is removed and `path` is left as it was. A missing folder gives
/// [`ResultsError::FolderMissing`], a folder that is not writable [`ResultsError::Io`].
pub fn write_hdf5(
    path: &Path,
    recorder: &Recorder,
    summary: &RunSummary,
) -> Result<(), ResultsError> {
    let tmp = TempFile::create(path)?;
    let h5 = |object: &str| {
        let object = object.to_string();
        move |source| ResultsError::Hdf5 {
            path: path.to_path_buf(),
            object,
            source,
        }
    };
    // columns of wide outputs (a stress output at many nodes) exceed a compact attribute
    let file = crate::h5file::create_large_attributes(tmp.path()).map_err(h5("/"))?;
    write_all(&file, recorder, summary).map_err(|(object, source)| ResultsError::Hdf5 {
        path: path.to_path_buf(),
        object,
        source,
    })?;
    file.flush().map_err(h5("/"))?;
    file.close().map_err(h5("/"))?;
    tmp.commit()
}

/// An HDF5 failure with the path of the object being written.
type WriteResult = Result<(), (String, hdf5::Error)>;

fn at(object: impl Into<String>) -> impl FnOnce(hdf5::Error) -> (String, hdf5::Error) {
    let object = object.into();
    move |e| (object, e)
}

fn vlen(text: &str) -> hdf5::Result<VarLenUnicode> {
    text.parse::<VarLenUnicode>()
        .map_err(|e| hdf5::Error::from(format!("string {text:?}: {e}")))
}

fn str_attr(loc: &Location, name: &str, value: &str) -> hdf5::Result<()> {
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)?
        .write_scalar(&vlen(value)?)
}

fn strings_attr(loc: &Location, name: &str, values: &[String]) -> hdf5::Result<()> {
    let strings = values
        .iter()
        .map(|s| vlen(s))
        .collect::<hdf5::Result<Vec<_>>>()?;
    loc.new_attr::<VarLenUnicode>()
        .shape(strings.len())
        .create(name)?
        .write_raw(&strings)
}

fn scalar_attr<T: H5Type>(loc: &Location, name: &str, value: T) -> hdf5::Result<()> {
    loc.new_attr::<T>()
        .shape(())
        .create(name)?
        .write_scalar(&value)
}

fn write_all(file: &File, recorder: &Recorder, summary: &RunSummary) -> WriteResult {
    let spec = recorder.spec();
    for (name, value) in [
        (ATTR_FORMAT, FORMAT_NAME),
        (ATTR_UNITS, UNITS),
        (ATTR_CREATED_BY, spec.created_by.as_str()),
        (ATTR_SCENE, spec.scene.as_str()),
    ] {
        str_attr(file, name, value).map_err(at(format!("/@{name}")))?;
    }
    scalar_attr(file, ATTR_VERSION, FORMAT_VERSION).map_err(at("/@version"))?;

    let n = recorder.len();
    file.new_dataset_builder()
        .with_data(ArrayView1::from(recorder.times()))
        .create(TIME)
        .map_err(at("/time"))?;

    let outputs = file.create_group(OUTPUTS).map_err(at("/outputs"))?;
    let order: Vec<String> = spec.outputs.iter().map(|o| o.name.clone()).collect();
    strings_attr(&outputs, ATTR_ORDER, &order).map_err(at("/outputs@order"))?;
    for (out, rows) in recorder.outputs() {
        let abs = format!("/outputs/{}", out.name);
        let view = ArrayView2::from_shape((n, out.width()), rows)
            .map_err(|e| (abs.clone(), hdf5::Error::from(e.to_string())))?;
        let ds = outputs
            .new_dataset_builder()
            .with_data(view)
            .create(out.name.as_str())
            .map_err(at(&abs))?;
        for (name, value) in [
            (ATTR_QUANTITY, &out.quantity),
            (ATTR_AT, &out.at),
            (ATTR_UNIT, &out.unit),
        ] {
            str_attr(&ds, name, value).map_err(at(format!("{abs}@{name}")))?;
        }
        strings_attr(&ds, ATTR_COLUMNS, &out.columns).map_err(at(format!("{abs}@columns")))?;
    }
    write_summary(file, summary)
}

fn write_summary(file: &File, s: &RunSummary) -> WriteResult {
    let g: Group = file.create_group(SUMMARY).map_err(at("/summary"))?;
    for (name, value) in [
        (ATTR_STEPS, s.steps),
        (ATTR_NEWTON_ITERATIONS, s.newton_iterations),
        (ATTR_REJECTED_STEPS, s.rejected_steps),
    ] {
        scalar_attr(&g, name, value).map_err(at(format!("/summary@{name}")))?;
    }
    for (name, value) in [
        (ATTR_WALL_TIME_S, s.wall_time_s),
        (ATTR_SIMULATED_TIME_S, s.simulated_time_s),
        (ATTR_REAL_TIME_FACTOR, s.real_time_factor),
        (ATTR_ENERGY_DRIFT, s.energy_drift),
        (ATTR_CONSTRAINT_DRIFT, s.constraint_drift),
        (ATTR_STEP, s.step),
        (ATTR_LINEARITY, s.linearity),
    ] {
        scalar_attr(&g, name, value).map_err(at(format!("/summary@{name}")))?;
    }
    str_attr(&g, ATTR_INTEGRATOR, &s.integrator).map_err(at("/summary@integrator"))?;
    // written only when there are warnings (an attribute holds at least one element)
    if !s.warnings.is_empty() {
        strings_attr(&g, ATTR_WARNINGS, &s.warnings).map_err(at("/summary@warnings"))?;
    }
    str_attr(&g, ATTR_STATUS, &s.status).map_err(at("/summary@status"))?;
    write_hot_spots(&g, &s.hot_spots)
}

/// `/summary/hot_spots/<output>`: one row `node peak time x y z` per hot spot (written only
/// when the run has `max_von_mises` outputs).
fn write_hot_spots(summary: &Group, tables: &[HotSpots]) -> WriteResult {
    if tables.is_empty() {
        return Ok(());
    }
    let g = summary
        .create_group(HOT_SPOTS)
        .map_err(at("/summary/hot_spots"))?;
    let order: Vec<String> = tables.iter().map(|t| t.output.clone()).collect();
    strings_attr(&g, ATTR_ORDER, &order).map_err(at("/summary/hot_spots@order"))?;
    for t in tables {
        let abs = format!("/summary/hot_spots/{}", t.output);
        let rows: Vec<f64> = t
            .rows
            .iter()
            .flat_map(|r| {
                let [x, y, z] = r.position;
                [r.node as f64, r.peak, r.time, x, y, z]
            })
            .collect();
        let view = ArrayView2::from_shape((t.rows.len(), HOT_SPOT_COLUMNS.len()), &rows)
            .map_err(|e| (abs.clone(), hdf5::Error::from(e.to_string())))?;
        let ds = g
            .new_dataset_builder()
            .with_data(view)
            .create(t.output.as_str())
            .map_err(at(&abs))?;
        let columns: Vec<String> = HOT_SPOT_COLUMNS.iter().map(|c| c.to_string()).collect();
        strings_attr(&ds, ATTR_COLUMNS, &columns).map_err(at(format!("{abs}@columns")))?;
        str_attr(&ds, ATTR_UNIT, "1, Pa, s, m, m, m").map_err(at(format!("{abs}@unit")))?;
        str_attr(&ds, ATTR_AT, &t.at).map_err(at(format!("{abs}@at")))?;
    }
    Ok(())
}
