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
    /// Energy balance error of the integration, dimensionless: max over t of
    /// |E(t) + W_diss(t) − W_ext(t) − E(0)| / max over t of max(T + U, |V − V(0)|, W_diss,
    /// |W_ext|), with V the potentials of gravity and of the loads and the dissipated work
    /// W_diss and the work W_ext of loads without a potential booked over the accepted steps
    /// (docs/results-format.md); NaN if the scale is 0 (nothing moves).
    pub energy_drift: f64,
    /// Largest scaled constraint violation max |g| over the run (position level), as scaled
    /// by the integrator; 0 without constraints.
    pub constraint_drift: f64,
    /// Integrator, as in the scene file, e.g. `"generalized-alpha"`.
    pub integrator: String,
    /// Nominal time step, s.
    pub step: f64,
    /// Linearity figure of the run, dimensionless: the largest over its flexible bodies of
    /// max over t of the peak elastic displacement / the body's size (docs/results-format.md,
    /// "Warnings"); NaN without flexible bodies (and in files written before it existed).
    pub linearity: f64,
    /// Warnings of the run, one sentence each with its figure (linearity above its limit,
    /// energy drift above its limit); empty when there are none.
    pub warnings: Vec<String>,
    /// `"complete"`, or why the run ended early (`"failed at t = … s: <error>"`,
    /// `"interrupted at t = … s"`); the outputs then hold the steps up to that time.
    pub status: String,
    /// The hot-spot table of every `max_von_mises` output, in output order (empty without
    /// such outputs); stored as `/summary/hot_spots/<output>`.
    pub hot_spots: Vec<HotSpots>,
}

/// The most loaded nodes of one `max_von_mises` output over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct HotSpots {
    /// Name of the output.
    pub output: String,
    /// Its `at` (a body, or `<body>:<set>`).
    pub at: String,
    /// The nodes with the largest peak von Mises stress, largest first.
    pub rows: Vec<HotSpot>,
}

/// One node of a hot-spot table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HotSpot {
    /// Mesh node (row of `/mesh/nodes` of the body file).
    pub node: usize,
    /// Its largest von Mises stress over the run \[Pa\].
    pub peak: f64,
    /// When it was reached \[s\] (the first time, if several steps reach it).
    pub time: f64,
    /// The node's mesh position (undeformed, body file coordinates) \[m\].
    pub position: [f64; 3],
}

/// Columns of a `/summary/hot_spots/<output>` dataset.
pub const HOT_SPOT_COLUMNS: [&str; 6] = ["node", "peak", "time", "x", "y", "z"];

/// The status of a run that reached its end time.
pub const STATUS_COMPLETE: &str = "complete";

/// `x` with `digits` significant digits (≥ 1) for printing, e.g. a real-time factor:
/// 0.045 → `0.0450`, 60.27 → `60.3`, 1234.5 → `1230` (plain decimals from 1e-3 to below 1e6),
/// 4.2e-5 → `4.20e-5`, 3.1e7 → `3.10e7`; `NaN`, `inf`, `-inf` as such.
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return if x.is_nan() {
            "NaN".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let digits = digits.max(1);
    if x == 0.0 {
        return format!("{:.*}", digits - 1, 0.0);
    }
    // the exponent after rounding to `digits` (9.996 → 10.0 has exponent 1)
    let rounded: f64 = format!("{:.*e}", digits - 1, x).parse().unwrap_or(x);
    let exponent = rounded.abs().log10().floor() as i32;
    if !(-3..6).contains(&exponent) {
        return format!("{:.*e}", digits - 1, x);
    }
    let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
    format!("{rounded:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn significant_digits_keep_small_and_large_factors_readable() {
        let cases = [
            (0.045, "0.0450"),
            (0.04567, "0.0457"),
            (60.27, "60.3"),
            (1.0, "1.00"),
            (9.996, "10.0"),
            (0.0099996, "0.0100"),
            (1234.5, "1230"),
            (999_999.0, "1.00e6"),
            (4.2e-5, "4.20e-5"),
            (3.1e7, "3.10e7"),
            (-0.5, "-0.500"),
            (0.0, "0.00"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
        ];
        for (x, want) in cases {
            assert_eq!(significant(x, 3), want, "{x}");
        }
        assert_eq!(significant(0.045, 1), "0.04");
        assert_eq!(significant(0.045, 2), "0.045");
    }
}
