//! Outputs (names, columns, units, recorded values), inputs (names, units, set and get), the
//! variables listing and the results file.

use std::ffi::{c_char, CString};

use crate::guard::{fail, fail_with, out, text, FlexbodyStatus};
use crate::handle::{with_handle, FlexbodySimulation};

/// Stores `value` in `*dst` (checked non-NULL).
fn put<T>(dst: *mut T, what: &str, value: T) -> FlexbodyStatus {
    if let Err(s) = out(dst, what) {
        return s;
    }
    // SAFETY: checked non-NULL
    unsafe { *dst = value };
    FlexbodyStatus::Ok
}

/// Stores the pointer of entry `i` of `list` in `*dst`.
fn name_at(list: &[CString], i: usize, what: &str, dst: *mut *const c_char) -> FlexbodyStatus {
    match list.get(i) {
        Some(s) => put(dst, "name", s.as_ptr()),
        None => fail(
            FlexbodyStatus::UnknownName,
            format!("{what} index {i} is out of range: there are {}", list.len()),
        ),
    }
}

/// Copies `values` into the caller's buffer `buffer` of `len` doubles.
fn copy_out(values: &[f64], buffer: *mut f64, len: usize, what: &str) -> FlexbodyStatus {
    if let Err(s) = out(buffer, "buffer") {
        return s;
    }
    if len < values.len() {
        return fail(
            FlexbodyStatus::BufferTooSmall,
            format!(
                "{what}: the buffer holds {len} values, {} are needed",
                values.len()
            ),
        );
    }
    // SAFETY: the caller's buffer holds `len` ≥ values.len() doubles (header rules)
    unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), buffer, values.len()) };
    FlexbodyStatus::Ok
}

/// Number of outputs into `*count`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_count(
    sim: *mut FlexbodySimulation,
    count: *mut usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| put(count, "count", h.names.outputs.len()))
}

/// Name of output `index` into `*name` (valid while `sim` is open).
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_name(
    sim: *mut FlexbodySimulation,
    index: usize,
    name: *mut *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| name_at(&h.names.outputs, index, "output", name))
}

/// Unit of output `index` (e.g. `m`) into `*unit` (valid while `sim` is open).
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_unit(
    sim: *mut FlexbodySimulation,
    index: usize,
    unit: *mut *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        name_at(&h.names.output_units, index, "output", unit)
    })
}

/// Number of columns of output `index` into `*columns`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_columns(
    sim: *mut FlexbodySimulation,
    index: usize,
    columns: *mut usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| match h.names.columns.get(index) {
        Some(c) => put(columns, "columns", c.len()),
        None => name_at(&h.names.outputs, index, "output", std::ptr::null_mut()),
    })
}

/// Name of column `column` of output `index` (e.g. `x`) into `*name`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_column(
    sim: *mut FlexbodySimulation,
    index: usize,
    column: usize,
    name: *mut *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| match h.names.columns.get(index) {
        Some(c) => name_at(c, column, "column", name),
        None => name_at(&h.names.outputs, index, "output", name),
    })
}

/// Number of recorded rows (the same for every output) into `*rows`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_rows(
    sim: *mut FlexbodySimulation,
    rows: *mut usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| put(rows, "rows", h.sim.times().len()))
}

/// The recorded times \[s\] into `buffer` (`len` ≥ rows).
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_times(
    sim: *mut FlexbodySimulation,
    buffer: *mut f64,
    len: usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| copy_out(h.sim.times(), buffer, len, "times"))
}

/// The recorded values of output `name`, row-major (rows × columns), into `buffer` (`len` ≥
/// rows × columns).
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_values(
    sim: *mut FlexbodySimulation,
    name: *const c_char,
    buffer: *mut f64,
    len: usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let name = match unsafe { text(name, "name") } {
            Ok(n) => n,
            Err(s) => return s,
        };
        match h.sim.recorder().outputs().find(|(o, _)| o.name == name) {
            Some((_, values)) => copy_out(values, buffer, len, name),
            None => match h.sim.output(name) {
                Err(e) => fail_with(e),
                Ok(_) => fail(FlexbodyStatus::UnknownName, name.to_string()),
            },
        }
    })
}

/// The last recorded row of output `name` (one value per column) into `buffer` (`len` ≥
/// columns): what a co-simulation loop reads after each step, without copying the history.
#[no_mangle]
pub unsafe extern "C" fn flexbody_output_latest(
    sim: *mut FlexbodySimulation,
    name: *const c_char,
    buffer: *mut f64,
    len: usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let name = match unsafe { text(name, "name") } {
            Ok(n) => n,
            Err(s) => return s,
        };
        match h.sim.latest_row(name) {
            Ok(row) => copy_out(row, buffer, len, name),
            Err(e) => fail_with(e),
        }
    })
}

/// Number of settable inputs (`<load>.fx` … `<load>.tz`, then `<joint>.position` /
/// `.velocity` / `.acceleration` of each driven joint) into `*count`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_input_count(
    sim: *mut FlexbodySimulation,
    count: *mut usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| put(count, "count", h.names.inputs.len()))
}

/// Name of input `index` (e.g. `push.fy`) into `*name`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_input_name(
    sim: *mut FlexbodySimulation,
    index: usize,
    name: *mut *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| name_at(&h.names.inputs, index, "input", name))
}

/// Unit of input `index` into `*unit`: `N` or `N*m` for a load component, the drive's unit
/// (`rad`, `rad/s`, `m/s`, …) for a set-point.
#[no_mangle]
pub unsafe extern "C" fn flexbody_input_unit(
    sim: *mut FlexbodySimulation,
    index: usize,
    unit: *mut *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| name_at(&h.names.input_units, index, "input", unit))
}

/// Sets input `name` to `value` from the next step on (held over each step). NaN or infinite
/// is `FLEXBODY_STATUS_BAD_VALUE` and leaves the input as it was.
#[no_mangle]
pub unsafe extern "C" fn flexbody_set_input(
    sim: *mut FlexbodySimulation,
    name: *const c_char,
    value: f64,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let name = match unsafe { text(name, "name") } {
            Ok(n) => n,
            Err(s) => return s,
        };
        match h.sim.set_input(name, value) {
            Ok(()) => FlexbodyStatus::Ok,
            Err(e) => fail_with(e),
        }
    })
}

/// The present value of input `name` into `*value`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_get_input(
    sim: *mut FlexbodySimulation,
    name: *const c_char,
    value: *mut f64,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let name = match unsafe { text(name, "name") } {
            Ok(n) => n,
            Err(s) => return s,
        };
        match h.sim.input(name) {
            Ok(v) => put(value, "value", v),
            Err(e) => fail_with(e),
        }
    })
}

/// Number of scalar variables (the inputs, then every output column) into `*count`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_variable_count(
    sim: *mut FlexbodySimulation,
    count: *mut usize,
) -> FlexbodyStatus {
    with_handle(sim, |h| put(count, "count", h.names.variables.len()))
}

/// Variable `index`: its name (`push.fy`, `tip.x`), unit and `*is_input` (1 for an input,
/// 0 for an output column); pointers valid while `sim` is open.
#[no_mangle]
pub unsafe extern "C" fn flexbody_variable(
    sim: *mut FlexbodySimulation,
    index: usize,
    name: *mut *const c_char,
    unit: *mut *const c_char,
    is_input: *mut i32,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let Some((n, u, input)) = h.names.variables.get(index) else {
            return fail(
                FlexbodyStatus::UnknownName,
                format!(
                    "variable index {index} is out of range: there are {}",
                    h.names.variables.len()
                ),
            );
        };
        for (p, what) in [(name, "name"), (unit, "unit")] {
            if let Err(s) = out(p, what) {
                return s;
            }
        }
        put(name, "name", n.as_ptr());
        put(unit, "unit", u.as_ptr());
        put(is_input, "is_input", i32::from(*input))
    })
}

/// Writes the recorded outputs and the run summary as the HDF5 results file of `simulate`
/// (docs/results-format.md) to `path`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_write_results(
    sim: *mut FlexbodySimulation,
    path: *const c_char,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        let path = match unsafe { text(path, "path") } {
            Ok(p) => p,
            Err(s) => return s,
        };
        match h.sim.write_results(path) {
            Ok(()) => FlexbodyStatus::Ok,
            Err(e) => fail_with(e),
        }
    })
}
