//! The FMI 2.0 types this library exchanges with an importer, written from the signatures the
//! standard publishes (fmi2TypesPlatform.h, fmi2FunctionTypes.h: "default" platform, 64-bit
//! Linux).

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: an instance handle.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's pointer handed back to its callbacks.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: a saved state handle.
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Real`.
pub type Real = f64;
/// `fmi2Integer`.
pub type Integer = c_int;
/// `fmi2Boolean` (0 = false).
pub type Boolean = c_int;
/// `fmi2String`.
pub type FmiString = *const c_char;

/// `fmi2Status`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// fmi2OK.
    Ok = 0,
    /// fmi2Warning.
    Warning = 1,
    /// fmi2Discard.
    Discard = 2,
    /// fmi2Error.
    Error = 3,
    /// fmi2Fatal.
    Fatal = 4,
    /// fmi2Pending.
    Pending = 5,
}

/// `fmi2Type` (0 = model exchange, 1 = co-simulation).
pub type FmuType = c_int;
/// The co-simulation `fmi2Type`.
pub const CO_SIMULATION: FmuType = 1;

/// `fmi2StatusKind` (0 do-step status, 1 pending status, 2 last successful time, 3 terminated).
pub type StatusKind = c_int;

/// `fmi2CallbackLogger` (variadic: the message is a printf format).
pub type Logger = Option<
    unsafe extern "C" fn(
        env: ComponentEnvironment,
        instance_name: FmiString,
        status: Status,
        category: FmiString,
        message: FmiString,
        ...
    ),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Logger,
    /// `allocateMemory` (not used: this library allocates with Rust's allocator).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (not used).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (not used: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(ComponentEnvironment, Status)>,
    /// The importer's environment pointer.
    pub component_environment: ComponentEnvironment,
}
