//! The opaque simulation handle: open, close, step, run until, time.

use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use flexbody_runtime::Simulation;

use crate::guard::{fail, fail_with, guarded, out, text, FlexbodyStatus};

/// An open simulation (opaque to C): the facade and the C strings of its names.
pub struct FlexbodySimulation {
    pub(crate) sim: Simulation,
    /// A call panicked: the simulation's state is unknown, every later call is refused.
    poisoned: bool,
    pub(crate) names: Names,
}

/// The C strings handed out by the name queries (valid while the handle is open).
pub(crate) struct Names {
    pub(crate) outputs: Vec<CString>,
    pub(crate) output_units: Vec<CString>,
    pub(crate) columns: Vec<Vec<CString>>,
    pub(crate) inputs: Vec<CString>,
    pub(crate) input_units: Vec<CString>,
    pub(crate) variables: Vec<(CString, CString, bool)>,
}

fn c(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

impl Names {
    fn of(sim: &Simulation) -> Names {
        let built = sim.built();
        Names {
            outputs: built.outputs.iter().map(|o| c(&o.name)).collect(),
            output_units: built.outputs.iter().map(|o| c(&o.unit)).collect(),
            columns: built
                .outputs
                .iter()
                .map(|o| o.columns.iter().map(|x| c(x)).collect())
                .collect(),
            inputs: sim.inputs().iter().map(|i| c(&i.name)).collect(),
            input_units: sim.inputs().iter().map(|i| c(i.unit)).collect(),
            variables: sim
                .variables()
                .iter()
                .map(|v| (c(&v.name), c(&v.unit), v.input))
                .collect(),
        }
    }
}

/// Runs `f` on the handle `sim`: NULL and poisoned handles are refused, and a panic poisons
/// the handle.
pub(crate) fn with_handle(
    sim: *mut FlexbodySimulation,
    f: impl FnOnce(&mut FlexbodySimulation) -> FlexbodyStatus,
) -> FlexbodyStatus {
    if sim.is_null() {
        return fail(
            FlexbodyStatus::NullArgument,
            "the simulation handle is NULL; open one with flexbody_open",
        );
    }
    // SAFETY: a non-NULL handle comes from flexbody_open and is not closed (header rules)
    let h = unsafe { &mut *sim };
    if h.poisoned {
        return fail(
            FlexbodyStatus::Internal,
            "an earlier call on this simulation failed internally; close it and open the scene again",
        );
    }
    match catch_unwind(AssertUnwindSafe(|| f(h))) {
        Ok(s) => s,
        Err(_) => {
            // SAFETY: as above; the closure's borrow ended with the unwind
            unsafe { (*sim).poisoned = true };
            fail(
                FlexbodyStatus::Internal,
                "internal error (a bug of flexbody; please report it); the simulation handle is unusable now",
            )
        }
    }
}

fn opened(
    result: Result<Simulation, flexbody_runtime::SimulationError>,
    out_sim: *mut *mut FlexbodySimulation,
) -> FlexbodyStatus {
    match result {
        Ok(sim) => {
            let names = Names::of(&sim);
            let h = Box::new(FlexbodySimulation {
                sim,
                poisoned: false,
                names,
            });
            // SAFETY: checked non-NULL by the caller
            unsafe { *out_sim = Box::into_raw(h) };
            FlexbodyStatus::Ok
        }
        Err(e) => fail_with(e),
    }
}

/// Opens scene file `scene_path` (UTF-8 path; docs/scene-format.md) at its initial state and
/// stores the new handle in `*out_sim` (NULL on an error; the message is `simulate`'s).
/// Close it with `flexbody_close`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_open(
    scene_path: *const c_char,
    out_sim: *mut *mut FlexbodySimulation,
) -> FlexbodyStatus {
    guarded(|| {
        if let Err(s) = out(out_sim, "out_sim") {
            return s;
        }
        // SAFETY: checked non-NULL
        unsafe { *out_sim = std::ptr::null_mut() };
        let path = match unsafe { text(scene_path, "scene_path") } {
            Ok(p) => p,
            Err(s) => return s,
        };
        opened(Simulation::from_scene_file(path), out_sim)
    })
}

/// Opens the scene text `scene_toml`, with relative body file paths taken from the folder
/// `base_dir`; as `flexbody_open` otherwise.
#[no_mangle]
pub unsafe extern "C" fn flexbody_open_str(
    scene_toml: *const c_char,
    base_dir: *const c_char,
    out_sim: *mut *mut FlexbodySimulation,
) -> FlexbodyStatus {
    guarded(|| {
        if let Err(s) = out(out_sim, "out_sim") {
            return s;
        }
        // SAFETY: checked non-NULL
        unsafe { *out_sim = std::ptr::null_mut() };
        let (toml, dir) =
            match unsafe { (text(scene_toml, "scene_toml"), text(base_dir, "base_dir")) } {
                (Ok(t), Ok(d)) => (t, d),
                (Err(s), _) | (_, Err(s)) => return s,
            };
        opened(Simulation::from_scene_str(toml, dir), out_sim)
    })
}

/// Closes `sim` and frees it (NULL is ignored). Snapshots of it must be freed separately.
#[no_mangle]
pub unsafe extern "C" fn flexbody_close(sim: *mut FlexbodySimulation) {
    if sim.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: from flexbody_open, closed once (header rules)
        drop(unsafe { Box::from_raw(sim) });
    }));
}

/// One step of the scene's step size. After a failed step (`FLEXBODY_STATUS_RUNTIME`), every
/// later step or run returns `FLEXBODY_STATUS_FAILED` until `flexbody_restore`; the outputs
/// up to the failure stay readable.
#[no_mangle]
pub unsafe extern "C" fn flexbody_step(sim: *mut FlexbodySimulation) -> FlexbodyStatus {
    with_handle(sim, |h| match h.sim.step() {
        Ok(()) => FlexbodyStatus::Ok,
        Err(e) => fail_with(e),
    })
}

/// Steps until the time reaches `t` \[s\] (the first step-grid time ≥ t). NaN, infinite or a
/// time before the present one is `FLEXBODY_STATUS_BAD_VALUE`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_run_until(
    sim: *mut FlexbodySimulation,
    t: f64,
) -> FlexbodyStatus {
    with_handle(sim, |h| match h.sim.run_until(t, &mut |_| {}) {
        Ok(()) => FlexbodyStatus::Ok,
        Err(e) => fail_with(e),
    })
}

fn number(
    sim: *mut FlexbodySimulation,
    value: *mut f64,
    what: &str,
    f: impl FnOnce(&Simulation) -> f64,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        if let Err(s) = out(value, what) {
            return s;
        }
        // SAFETY: checked non-NULL
        unsafe { *value = f(&h.sim) };
        FlexbodyStatus::Ok
    })
}

/// The present time \[s\] into `*t`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_time(
    sim: *mut FlexbodySimulation,
    t: *mut f64,
) -> FlexbodyStatus {
    number(sim, t, "t", |s| s.time())
}

/// The scene's step size h \[s\] into `*h`.
#[no_mangle]
pub unsafe extern "C" fn flexbody_step_size(
    sim: *mut FlexbodySimulation,
    h: *mut f64,
) -> FlexbodyStatus {
    number(sim, h, "h", |s| s.step_size())
}

/// The scene's end time \[s\] into `*t` (stepping past it is allowed).
#[no_mangle]
pub unsafe extern "C" fn flexbody_end_time(
    sim: *mut FlexbodySimulation,
    t: *mut f64,
) -> FlexbodyStatus {
    number(sim, t, "t", |s| s.end_time())
}

/// `*failed` = 1 while the simulation is stopped by a failed step, else 0.
#[no_mangle]
pub unsafe extern "C" fn flexbody_failed(
    sim: *mut FlexbodySimulation,
    failed: *mut i32,
) -> FlexbodyStatus {
    with_handle(sim, |h| {
        if let Err(s) = out(failed, "failed") {
            return s;
        }
        // SAFETY: checked non-NULL
        unsafe { *failed = i32::from(h.sim.failure().is_some()) };
        FlexbodyStatus::Ok
    })
}
