//! The FMI 2.0 co-simulation interface of the flexbody runtime (docs/embedding-fmu.md): the
//! shared library that `simulate system.toml --fmu out.fmu` copies into the FMU as
//! `binaries/linux64/<modelIdentifier>.so`. Every function is a thin layer on the
//! [`flexbody_runtime::simulation::Simulation`] facade (no second run loop): an instance opens
//! `resources/scene.toml`, `fmi2DoStep` takes the scene's steps, `fmi2SetReal` sets the facade's
//! inputs (point-load components, drive set-points), `fmi2GetReal` reads inputs and the output
//! columns at the present time, `fmi2GetFMUstate` / `fmi2SetFMUstate` are the facade's save and
//! restore. Errors go to the importer's logger with the facade's message and return
//! `fmi2Error`; a panic is caught and returns `fmi2Fatal` — never a crash of the host.

pub mod instance;
pub mod types;

use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use instance::{resource_folder, text, Instance, SavedState};
use types::{
    Boolean, CallbackFunctions, Component, FmiString, FmuState, FmuType, Integer, Real, Status,
    StatusKind, ValueReference, CO_SIMULATION,
};

/// Runs `f` on the instance behind `c`; null is fmi2Error, a panic fmi2Fatal.
fn with(c: Component, f: impl FnOnce(&mut Instance) -> Status) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null component is one this library returned from fmi2Instantiate and the
    // importer has not freed (FMI 2.0 standard, section 2.1.5).
    let inst = unsafe { &mut *(c as *mut Instance) };
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(_) => Status::Fatal,
    }
}

/// `fmi2GetTypesPlatform`: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`: accepted (errors and warnings are always logged).
#[no_mangle]
pub extern "C" fn fmi2SetDebugLogging(
    c: Component,
    _on: Boolean,
    _n: usize,
    _categories: *const FmiString,
) -> Status {
    with(c, |_| Status::Ok)
}

/// `fmi2Instantiate`: opens `<resources>/scene.toml` (co-simulation only). A bad scene is
/// logged with `simulate`'s message and returns null.
///
/// # Safety
/// The strings are null or NUL-terminated; `functions` is null or valid for the call.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: FmiString,
    kind: FmuType,
    _guid: FmiString,
    resources: FmiString,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    _logging_on: Boolean,
) -> Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller's promise
        let (name, resources) = unsafe { (text(name), text(resources)) };
        // SAFETY: the caller's promise
        let (logger, env) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let report = |message: &str| {
            if let Some(logger) = logger {
                let m = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
                let n = std::ffi::CString::new(name.replace('\0', "")).unwrap_or_default();
                // SAFETY: the importer's logger; the message is passed through "%s"
                unsafe {
                    logger(
                        env,
                        n.as_ptr(),
                        Status::Error,
                        c"logStatusError".as_ptr(),
                        c"%s".as_ptr(),
                        m.as_ptr(),
                    )
                };
            }
        };
        if kind != CO_SIMULATION {
            report("fmi2Instantiate: this FMU supports co-simulation only (fmi2CoSimulation)");
            return std::ptr::null_mut();
        }
        match Instance::open(&name, &resource_folder(&resources), logger, env) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as Component,
            Err(message) => {
                report(&format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: Component) {
    if !c.is_null() {
        // SAFETY: a component this library returned, freed once by the importer
        let _ = catch_unwind(|| drop(unsafe { Box::from_raw(c as *mut Instance) }));
    }
}

/// `fmi2SetupExperiment`: the start time must be 0; tolerance and stop time are not used (the
/// scene's step and Newton tolerance apply; stepping past the scene's end time is allowed).
#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tol_defined: Boolean,
    _tol: Real,
    start: Real,
    _stop_defined: Boolean,
    _stop: Real,
) -> Status {
    with(c, |i| i.setup(start))
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: Component) -> Status {
    with(c, |i| i.enter_initialization())
}

/// `fmi2ExitInitializationMode`: inputs set at t = 0 enter the consistent start.
#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: Component) -> Status {
    with(c, |i| i.exit_initialization())
}

/// `fmi2Terminate`.
#[no_mangle]
pub extern "C" fn fmi2Terminate(c: Component) -> Status {
    with(c, |i| i.terminate())
}

/// `fmi2Reset`: the scene opened again at t = 0 (set up and initialize it again).
#[no_mangle]
pub extern "C" fn fmi2Reset(c: Component) -> Status {
    with(c, |i| i.reset())
}

/// `fmi2GetReal`.
///
/// # Safety
/// `vr` and `value` hold `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *mut Real,
) -> Status {
    with(c, |i| {
        if n > 0 && (vr.is_null() || value.is_null()) {
            return i.log(Status::Error, "fmi2GetReal: null array");
        }
        for k in 0..n {
            // SAFETY: the caller's promise
            let r = unsafe { *vr.add(k) };
            match i.get(r) {
                // SAFETY: the caller's promise
                Ok(v) => unsafe { *value.add(k) = v },
                Err(s) => return s,
            }
        }
        Status::Ok
    })
}

/// `fmi2SetReal`: inputs from the next step on (held over the communication step); NaN or ∞
/// is refused with fmi2Error and leaves the input as it was.
///
/// # Safety
/// `vr` and `value` hold `n` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Component,
    vr: *const ValueReference,
    n: usize,
    value: *const Real,
) -> Status {
    with(c, |i| {
        if n > 0 && (vr.is_null() || value.is_null()) {
            return i.log(Status::Error, "fmi2SetReal: null array");
        }
        for k in 0..n {
            // SAFETY: the caller's promise
            let (r, v) = unsafe { (*vr.add(k), *value.add(k)) };
            let s = i.set(r, v);
            if s != Status::Ok {
                return s;
            }
        }
        Status::Ok
    })
}

/// The FMU has Real variables only: any Integer, Boolean or String reference is an error.
fn no_such_type(c: Component, what: &str, n: usize) -> Status {
    with(c, |i| {
        if n == 0 {
            Status::Ok
        } else {
            i.log(
                Status::Error,
                &format!("{what}: the FMU has Real variables only"),
            )
        }
    })
}

/// `fmi2GetInteger`: no Integer variables.
#[no_mangle]
pub extern "C" fn fmi2GetInteger(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *mut Integer,
) -> Status {
    no_such_type(c, "fmi2GetInteger", n)
}

/// `fmi2GetBoolean`: no Boolean variables.
#[no_mangle]
pub extern "C" fn fmi2GetBoolean(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *mut Boolean,
) -> Status {
    no_such_type(c, "fmi2GetBoolean", n)
}

/// `fmi2GetString`: no String variables.
#[no_mangle]
pub extern "C" fn fmi2GetString(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *mut FmiString,
) -> Status {
    no_such_type(c, "fmi2GetString", n)
}

/// `fmi2SetInteger`: no Integer variables.
#[no_mangle]
pub extern "C" fn fmi2SetInteger(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *const Integer,
) -> Status {
    no_such_type(c, "fmi2SetInteger", n)
}

/// `fmi2SetBoolean`: no Boolean variables.
#[no_mangle]
pub extern "C" fn fmi2SetBoolean(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *const Boolean,
) -> Status {
    no_such_type(c, "fmi2SetBoolean", n)
}

/// `fmi2SetString`: no String variables.
#[no_mangle]
pub extern "C" fn fmi2SetString(
    c: Component,
    _vr: *const ValueReference,
    n: usize,
    _v: *const FmiString,
) -> Status {
    no_such_type(c, "fmi2SetString", n)
}

/// `fmi2GetFMUstate`: the facade's snapshot (a new one, or overwriting `*state`).
///
/// # Safety
/// `state` is valid; `*state` is null or a state of this instance.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut FmuState) -> Status {
    with(c, |i| {
        if state.is_null() {
            return i.log(Status::Error, "fmi2GetFMUstate: null state pointer");
        }
        match i.save() {
            Ok(s) => {
                // SAFETY: the caller's promise
                let old = unsafe { *state };
                if !old.is_null() {
                    // SAFETY: a state this library made
                    drop(unsafe { Box::from_raw(old as *mut SavedState) });
                }
                // SAFETY: the caller's promise
                unsafe { *state = Box::into_raw(Box::new(s)) as FmuState };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// `fmi2SetFMUstate`: back to a saved state (state, integrator history, recorded rows, inputs).
///
/// # Safety
/// `state` is a state this library returned and not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: FmuState) -> Status {
    with(c, |i| {
        if state.is_null() {
            return i.log(Status::Error, "fmi2SetFMUstate: null state");
        }
        // SAFETY: the caller's promise
        let s = unsafe { &*(state as *const SavedState) };
        i.restore(s)
    })
}

/// `fmi2FreeFMUstate`.
///
/// # Safety
/// `state` is valid; `*state` is null or a state this library returned.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut FmuState) -> Status {
    with(c, |_| {
        if !state.is_null() {
            // SAFETY: the caller's promise
            let s = unsafe { *state };
            if !s.is_null() {
                // SAFETY: a state this library made
                drop(unsafe { Box::from_raw(s as *mut SavedState) });
            }
            // SAFETY: the caller's promise
            unsafe { *state = std::ptr::null_mut() };
        }
        Status::Ok
    })
}

/// Refuses a capability the FMU does not declare, with a message.
fn unsupported(c: Component, what: &str) -> Status {
    with(c, |i| {
        i.log(
            Status::Error,
            &format!("{what} is not supported by this FMU (see its modelDescription.xml)"),
        )
    })
}

/// `fmi2SerializedFMUstateSize`: not supported (canSerializeFMUstate = false).
#[no_mangle]
pub extern "C" fn fmi2SerializedFMUstateSize(
    c: Component,
    _s: FmuState,
    _size: *mut usize,
) -> Status {
    unsupported(c, "fmi2SerializedFMUstateSize")
}

/// `fmi2SerializeFMUstate`: not supported.
#[no_mangle]
pub extern "C" fn fmi2SerializeFMUstate(
    c: Component,
    _s: FmuState,
    _b: *mut c_char,
    _size: usize,
) -> Status {
    unsupported(c, "fmi2SerializeFMUstate")
}

/// `fmi2DeSerializeFMUstate`: not supported.
#[no_mangle]
pub extern "C" fn fmi2DeSerializeFMUstate(
    c: Component,
    _b: *const c_char,
    _size: usize,
    _s: *mut FmuState,
) -> Status {
    unsupported(c, "fmi2DeSerializeFMUstate")
}

/// `fmi2GetDirectionalDerivative`: not supported.
#[no_mangle]
pub extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _u: *const ValueReference,
    _nu: usize,
    _z: *const ValueReference,
    _nz: usize,
    _dv: *const Real,
    _dz: *mut Real,
) -> Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

/// `fmi2SetRealInputDerivatives`: not supported (canInterpolateInputs = false: inputs are held
/// over a communication step).
#[no_mangle]
pub extern "C" fn fmi2SetRealInputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const Integer,
    _v: *const Real,
) -> Status {
    unsupported(c, "fmi2SetRealInputDerivatives")
}

/// `fmi2GetRealOutputDerivatives`: not supported (maxOutputDerivativeOrder = 0).
#[no_mangle]
pub extern "C" fn fmi2GetRealOutputDerivatives(
    c: Component,
    _vr: *const ValueReference,
    _n: usize,
    _order: *const Integer,
    _v: *mut Real,
) -> Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

/// `fmi2DoStep`: from the communication point (the FMU's time) over a whole number of the
/// scene's steps; synchronous.
#[no_mangle]
pub extern "C" fn fmi2DoStep(c: Component, t: Real, h: Real, _no_set_prior: Boolean) -> Status {
    with(c, |i| i.do_step(t, h))
}

/// `fmi2CancelStep`: steps are synchronous, nothing to cancel.
#[no_mangle]
pub extern "C" fn fmi2CancelStep(c: Component) -> Status {
    unsupported(c, "fmi2CancelStep (steps are synchronous)")
}

/// `fmi2GetStatus`: fmi2DoStepStatus is fmi2OK (synchronous steps).
///
/// # Safety
/// `value` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Component,
    kind: StatusKind,
    value: *mut Status,
) -> Status {
    with(c, |i| {
        if kind != 0 || value.is_null() {
            return Status::Discard;
        }
        let _ = i;
        // SAFETY: the caller's promise
        unsafe { *value = Status::Ok };
        Status::Ok
    })
}

/// `fmi2GetRealStatus`: fmi2LastSuccessfulTime is the FMU's time.
///
/// # Safety
/// `value` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Component,
    kind: StatusKind,
    value: *mut Real,
) -> Status {
    with(c, |i| {
        if kind != 2 || value.is_null() {
            return Status::Discard;
        }
        // SAFETY: the caller's promise
        unsafe { *value = i.time() };
        Status::Ok
    })
}

/// `fmi2GetIntegerStatus`: no integer status.
#[no_mangle]
pub extern "C" fn fmi2GetIntegerStatus(c: Component, _k: StatusKind, _v: *mut Integer) -> Status {
    with(c, |_| Status::Discard)
}

/// `fmi2GetBooleanStatus`: fmi2Terminated is false (the FMU never asks to stop).
///
/// # Safety
/// `value` is null or valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Component,
    kind: StatusKind,
    value: *mut Boolean,
) -> Status {
    with(c, |_| {
        if kind != 3 || value.is_null() {
            return Status::Discard;
        }
        // SAFETY: the caller's promise
        unsafe { *value = 0 };
        Status::Ok
    })
}

/// `fmi2GetStringStatus`: no string status.
#[no_mangle]
pub extern "C" fn fmi2GetStringStatus(c: Component, _k: StatusKind, _v: *mut FmiString) -> Status {
    with(c, |_| Status::Discard)
}
