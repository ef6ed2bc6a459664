//! C interface of the flexbody runtime (header `include/flexbody.h`, docs/embedding-c.md): an
//! opaque [`FlexbodySimulation`] over the runtime's `Simulation` facade — open a scene, step,
//! run until a time, read output names and values, list and set inputs, save and restore,
//! write the results file.
//!
//! Every entry point returns a [`FlexbodyStatus`] (or a count), checks its pointers for NULL
//! and its numbers for NaN, and runs inside `catch_unwind`, so no panic crosses into the host.
//! The message of the last failed call on the calling thread is [`flexbody_last_error`].

#![allow(clippy::missing_safety_doc)] // the safety rules are in the header's documentation

mod guard;
mod handle;
mod io;
mod snapshot;

pub use guard::{flexbody_last_error, FlexbodyStatus};
pub use handle::{
    flexbody_close, flexbody_end_time, flexbody_failed, flexbody_open, flexbody_open_str,
    flexbody_run_until, flexbody_step, flexbody_step_size, flexbody_time, FlexbodySimulation,
};
pub use io::{
    flexbody_get_input, flexbody_input_count, flexbody_input_name, flexbody_input_unit,
    flexbody_output_column, flexbody_output_columns, flexbody_output_count, flexbody_output_latest,
    flexbody_output_name, flexbody_output_rows, flexbody_output_times, flexbody_output_unit,
    flexbody_output_values, flexbody_set_input, flexbody_variable, flexbody_variable_count,
    flexbody_write_results,
};
pub use snapshot::{flexbody_restore, flexbody_save, flexbody_snapshot_free, FlexbodySnapshot};
