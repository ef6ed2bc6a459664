//! Save and restore: a snapshot of the whole simulation, including the integrator's history.

use std::panic::{catch_unwind, AssertUnwindSafe};

use flexbody_runtime::Snapshot;

use crate::guard::{fail, fail_with, out, FlexbodyStatus};
use crate::handle::{with_handle, FlexbodySimulation};

/// A saved point of one simulation (opaque to C); free it with `flexbody_snapshot_free`.
pub struct FlexbodySnapshot {
    snapshot: Snapshot,
}

/// Saves the simulation now into a new snapshot `*out_snapshot` (state, integrator history,
/// energy balance, input values, number of recorded rows).
#[no_mangle]
pub unsafe extern "C" fn flexbody_save(
    sim: *mut FlexbodySimulation,
    out_snapshot: *mut *mut FlexbodySnapshot,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        if let Err(s) = out(out_snapshot, "out_snapshot") {
            return s;
        }
        match h.sim.save() {
            Ok(snapshot) => {
                let b = Box::new(FlexbodySnapshot { snapshot });
                // SAFETY: checked non-NULL
                unsafe { *out_snapshot = Box::into_raw(b) };
                FlexbodyStatus::Ok
            }
            Err(e) => fail_with(e),
        }
    })
}

/// Goes back to `snapshot` (saved from `sim`): later recorded rows are dropped and the next
/// step repeats the one taken after the save bit for bit. Clears a failed step's stop. The
/// snapshot stays valid (restore it again, or free it).
#[no_mangle]
pub unsafe extern "C" fn flexbody_restore(
    sim: *mut FlexbodySimulation,
    snapshot: *const FlexbodySnapshot,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        if snapshot.is_null() {
            return fail(
                FlexbodyStatus::NullArgument,
                "snapshot is NULL; give one from flexbody_save",
            );
        }
        // SAFETY: a non-NULL snapshot comes from flexbody_save and is not freed (header rules)
        let s = unsafe { &*snapshot };
        match h.sim.restore(&s.snapshot) {
            Ok(()) => FlexbodyStatus::Ok,
            Err(e) => fail_with(e),
        }
    })
}

/// Frees `snapshot` (NULL is ignored).
#[no_mangle]
pub unsafe extern "C" fn flexbody_snapshot_free(snapshot: *mut FlexbodySnapshot) {
    if snapshot.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: from flexbody_save, freed once (header rules)
        drop(unsafe { Box::from_raw(snapshot) });
    }));
}
