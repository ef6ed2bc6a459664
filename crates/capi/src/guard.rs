//! Status codes, the last error message of the calling thread, and the guard every entry
//! point runs in (NULL checks, `catch_unwind`).

use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use flexbody_runtime::SimulationError;

/// Result of a call. `FLEXBODY_STATUS_OK` (0) is success; every other code leaves a message in
/// `flexbody_last_error()`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlexbodyStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument was NULL.
    NullArgument = 1,
    /// A string argument was not valid UTF-8.
    BadString = 2,
    /// The scene file cannot be read or is invalid (the message is `simulate`'s).
    Scene = 3,
    /// The scene cannot be built, or a step failed (divergence, non-finite state).
    Runtime = 4,
    /// An earlier step failed: steps are refused until `flexbody_restore`.
    Failed = 5,
    /// No input, output or variable of that name or index.
    UnknownName = 6,
    /// A number was refused (NaN or infinite value, a time before the present one).
    BadValue = 7,
    /// A buffer is too small (the message gives the length needed).
    BufferTooSmall = 8,
    /// The results file cannot be written.
    Results = 9,
    /// The snapshot belongs to another simulation, or none can be taken now.
    Snapshot = 10,
    /// An internal error (a panic, caught); the simulation handle is unusable from then on.
    Internal = 11,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Stores `message` as the calling thread's last error and returns `status`.
pub(crate) fn fail(status: FlexbodyStatus, message: impl Into<String>) -> FlexbodyStatus {
    let text = message.into().replace('\0', " ");
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::new(text).unwrap_or_default());
    status
}

/// The status of a facade error, with its message stored.
pub(crate) fn fail_with(e: SimulationError) -> FlexbodyStatus {
    let status = match &e {
        SimulationError::Scene(_) => FlexbodyStatus::Scene,
        SimulationError::Runtime(_) => FlexbodyStatus::Runtime,
        SimulationError::Results(_) => FlexbodyStatus::Results,
        SimulationError::Failed { .. } => FlexbodyStatus::Failed,
        SimulationError::UnknownInput { .. } | SimulationError::UnknownOutput { .. } => {
            FlexbodyStatus::UnknownName
        }
        SimulationError::BadValue { .. } | SimulationError::Load(_) => FlexbodyStatus::BadValue,
        SimulationError::ForeignSnapshot | SimulationError::SingularPassage { .. } => {
            FlexbodyStatus::Snapshot
        }
    };
    fail(status, e.to_string())
}

/// The message of the last failed call on the calling thread (an empty string if none failed
/// yet). Successful calls leave it as it is. The pointer stays valid until the next failing
/// call on this thread; copy the text to keep it.
#[no_mangle]
pub extern "C" fn flexbody_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Runs `f` with panics caught: a panic becomes `Internal` with its message.
pub(crate) fn guarded(f: impl FnOnce() -> FlexbodyStatus) -> FlexbodyStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_string());
            fail(
                FlexbodyStatus::Internal,
                format!("internal error (a bug of flexbody; please report it): {what}"),
            )
        }
    }
}

/// The UTF-8 text of C string `s` (`what` names the argument in the message).
///
/// # Safety
/// `s` must be null or point to a NUL-terminated string that stays valid and unchanged for `'a`.
pub(crate) unsafe fn text<'a>(s: *const c_char, what: &str) -> Result<&'a str, FlexbodyStatus> {
    if s.is_null() {
        return Err(fail(
            FlexbodyStatus::NullArgument,
            format!("{what} is NULL; give a NUL-terminated UTF-8 string"),
        ));
    }
    // SAFETY: the caller passes a NUL-terminated string (header documentation)
    unsafe { CStr::from_ptr(s) }.to_str().map_err(|_| {
        fail(
            FlexbodyStatus::BadString,
            format!("{what} is not valid UTF-8"),
        )
    })
}

/// Checks an out-pointer for NULL.
pub(crate) fn out<T>(p: *mut T, what: &str) -> Result<(), FlexbodyStatus> {
    if p.is_null() {
        return Err(fail(
            FlexbodyStatus::NullArgument,
            format!("{what} is NULL; give a pointer to store the result"),
        ));
    }
    Ok(())
}
