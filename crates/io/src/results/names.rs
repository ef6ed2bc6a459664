//! Names in the results file (schema v1, see `docs/results-format.md`).

/// Value of the root attribute `format`.
pub const FORMAT_NAME: &str = "flexbody-results";
/// Major schema version written and read (root attribute `version`).
pub const FORMAT_VERSION: i64 = 1;
/// Value of the root attribute `units`.
pub const UNITS: &str = "SI";

pub(super) const ATTR_FORMAT: &str = "format";
pub(super) const ATTR_VERSION: &str = "version";
pub(super) const ATTR_UNITS: &str = "units";
pub(super) const ATTR_CREATED_BY: &str = "created_by";
pub(super) const ATTR_SCENE: &str = "scene";

pub(super) const TIME: &str = "time";
pub(super) const OUTPUTS: &str = "outputs";
pub(super) const ATTR_ORDER: &str = "order";
pub(super) const ATTR_QUANTITY: &str = "quantity";
pub(super) const ATTR_AT: &str = "at";
pub(super) const ATTR_UNIT: &str = "unit";
pub(super) const ATTR_COLUMNS: &str = "columns";

pub(super) const SUMMARY: &str = "summary";
pub(super) const ATTR_STEPS: &str = "steps";
pub(super) const ATTR_NEWTON_ITERATIONS: &str = "newton_iterations";
pub(super) const ATTR_REJECTED_STEPS: &str = "rejected_steps";
pub(super) const ATTR_WALL_TIME_S: &str = "wall_time_s";
pub(super) const ATTR_SIMULATED_TIME_S: &str = "simulated_time_s";
pub(super) const ATTR_REAL_TIME_FACTOR: &str = "real_time_factor";
pub(super) const ATTR_ENERGY_DRIFT: &str = "energy_drift";
pub(super) const ATTR_CONSTRAINT_DRIFT: &str = "constraint_drift";
pub(super) const ATTR_INTEGRATOR: &str = "integrator";
pub(super) const ATTR_STATUS: &str = "status";
pub(super) const ATTR_STEP: &str = "step";
pub(super) const ATTR_LINEARITY: &str = "linearity";
pub(super) const ATTR_WARNINGS: &str = "warnings";
pub(super) const HOT_SPOTS: &str = "hot_spots";
