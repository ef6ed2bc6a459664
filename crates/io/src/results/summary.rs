//! The summary of a run, stored with its results.

/// Counters and measures of one run, stored as attributes of `/summary`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Accepted time steps.
    pub steps: u64,
    /// Newton iterations over all steps (accepted and rejected).
    pub newton_iterations: u64,
    /// Steps rejected (Newton failure, NaN) and retried with a smaller step.
    pub rejected_steps: u64,
    /// Wall-clock time of the time integration, s.
    pub wall_time_s: f64,
    /// Simulated time reached, s.
    pub simulated_time_s: f64,
    /// `simulated_time_s / wall_time_s` (> 1: faster than real time).
    pub real_time_factor: f64,
    /// Relative energy drift |E_end − E_0| / max(|E_0|, scale), dimensionless; NaN if unknown
    /// (forces that do work, damping, no energy output).
    pub energy_drift: f64,
    /// Largest scaled constraint violation max |g| over the run (position level), as scaled
    /// by the integrator; 0 without constraints.
    pub constraint_drift: f64,
    /// Integrator, as in the scene file, e.g. `"generalized-alpha"`.
    pub integrator: String,
    /// Nominal time step, s.
    pub step: f64,
    /// `"complete"`, or why the run ended early (`"failed at t = … s: <error>"`,
    /// `"interrupted at t = … s"`); the outputs then hold the steps up to that time.
    pub status: String,
}

/// The status of a run that reached its end time.
pub const STATUS_COMPLETE: &str = "complete";
