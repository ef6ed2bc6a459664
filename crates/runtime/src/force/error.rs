//! Errors raised while building a load from user data.

use thiserror::Error;

/// Why a load or a time table could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LoadError {
    /// A time table without rows.
    #[error("time table is empty; give at least one row [t, x, y, z]")]
    EmptyTable,
    /// Times and values of a time table differ in number.
    #[error("time table has {times} times but {values} values; give one value [x, y, z] per time")]
    TableLengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of values.
        values: usize,
    },
    /// A time or value of a time table is NaN or infinite.
    #[error("time table row {row} (0-based) has a non-finite entry (t = {time}, value = {value:?}); use finite numbers")]
    NonFiniteTableEntry {
        /// Row index, 0-based.
        row: usize,
        /// Its time \[s\].
        time: f64,
        /// Its value.
        value: [f64; 3],
    },
    /// Times of a time table that do not strictly increase.
    #[error("time table row {row} (0-based): time {time} s is not after the previous time {previous} s; times must be strictly increasing")]
    TimesNotIncreasing {
        /// Row index, 0-based.
        row: usize,
        /// Time of the row before \[s\].
        previous: f64,
        /// Time of this row \[s\].
        time: f64,
    },
    /// A scalar parameter outside its range (negative, NaN or infinite).
    #[error("{what} must be a finite number >= 0, got {value}")]
    InvalidParameter {
        /// Parameter name with unit, e.g. "spring stiffness [N/m]".
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A point load with a potential cannot be set between steps.
    #[error("the load is a constant global force with a potential (counted in the energy balance), so its value cannot change between steps; create it with LoadValue::External (in a scene: a `table` instead of `value`) to set it")]
    HasPotential,
    /// A vector with a NaN or infinite component.
    #[error("{what} must have finite components, got {value:?}")]
    NonFiniteVector {
        /// Vector name with unit, e.g. "point force [N]".
        what: &'static str,
        /// The value given.
        value: [f64; 3],
    },
}

/// `Ok` if `value` is finite and ≥ 0, else [`LoadError::InvalidParameter`] naming `what`.
pub(crate) fn check_non_negative(what: &'static str, value: f64) -> Result<(), LoadError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(LoadError::InvalidParameter { what, value })
    }
}
