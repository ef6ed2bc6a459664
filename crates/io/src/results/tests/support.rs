//! Sample specs, recorders and summaries for the result tests.

use crate::results::{HotSpot, HotSpots, OutputSpec, Recorder, ResultsSpec, RunSummary};

/// An output description.
pub fn output(name: &str, quantity: &str, at: &str, columns: &[&str], unit: &str) -> OutputSpec {
    OutputSpec {
        name: name.to_string(),
        quantity: quantity.to_string(),
        at: at.to_string(),
        columns: columns.iter().map(|c| c.to_string()).collect(),
        unit: unit.to_string(),
    }
}

/// Three outputs of widths 3, 1 and 6 whose names are not in sorted order, with non-ASCII
/// text in the provenance and a unit.
pub fn sample_spec() -> ResultsSpec {
    ResultsSpec {
        created_by: "flexbody-simulate 0.1.0".to_string(),
        scene: "scenes/pendulum-ü.toml".to_string(),
        outputs: vec![
            output("tip", "position", "arm#4", &["x", "y", "z"], "m"),
            output("angle", "rotation", "crank", &["phi"], "rad"),
            output(
                "modal",
                "modal_coordinates",
                "arm",
                &["q0", "q1", "q2", "q3", "q4", "q5"],
                "√kg·m",
            ),
        ],
    }
}

/// Deterministic 64-bit generator (SplitMix64).
pub struct Bits(u64);

impl Bits {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Bits(seed)
    }

    /// Next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A value from arbitrary bits: any exponent, subnormals, ±inf, NaN with any payload
    /// when `allow_non_finite`, else re-drawn until finite.
    pub fn value(&mut self, allow_non_finite: bool) -> f64 {
        loop {
            let x = f64::from_bits(self.next());
            if allow_non_finite || x.is_finite() {
                return x;
            }
        }
    }
}

/// Values that stress number formatting and storage.
pub const SPECIAL: [f64; 12] = [
    0.0,
    -0.0,
    0.1,
    -1.0 / 3.0,
    1e-5,
    9.999_999_999_999_999e-6,
    1e16,
    5e-324,
    f64::MAX,
    f64::MIN_POSITIVE,
    1e8 / 7.0,
    -2.5e-300,
];

/// A recorder of `rows` rows of [`sample_spec`]: times k·1e-3 (not exactly representable),
/// the first rows from [`SPECIAL`], the rest random bits (non-finite only if asked).
pub fn sample_recorder(rows: usize, allow_non_finite: bool) -> Recorder {
    let spec = sample_spec();
    let widths: Vec<usize> = spec.outputs.iter().map(OutputSpec::width).collect();
    let mut rec = Recorder::new(spec, rows).unwrap();
    let mut bits = Bits::new(7);
    let mut special = SPECIAL.iter().copied().cycle().take(2 * SPECIAL.len());
    for i in 0..rows {
        let values: Vec<Vec<f64>> = widths
            .iter()
            .map(|&k| {
                (0..k)
                    .map(|_| {
                        special
                            .next()
                            .unwrap_or_else(|| bits.value(allow_non_finite))
                    })
                    .collect()
            })
            .collect();
        let slices: Vec<&[f64]> = values.iter().map(Vec::as_slice).collect();
        rec.record(i as f64 * 1e-3, &slices);
    }
    rec
}

/// A summary with an unknown (NaN) energy drift.
pub fn sample_summary() -> RunSummary {
    RunSummary {
        steps: 1000,
        newton_iterations: 3217,
        rejected_steps: 2,
        wall_time_s: 0.731_25,
        simulated_time_s: 1.0,
        real_time_factor: 1.0 / 0.731_25,
        energy_drift: f64::NAN,
        constraint_drift: 3.2e-13,
        integrator: "generalized-alpha".to_string(),
        step: 1e-3,
        status: "complete".to_string(),
        linearity: 1.25e-3,
        warnings: vec![
            "energy drift 2.000e-2 above the limit 0.01: …".to_string(),
            "linearité ≥ 5 %".to_string(),
        ],
        hot_spots: vec![
            HotSpots {
                output: "peak".to_string(),
                at: "arm".to_string(),
                rows: vec![
                    HotSpot {
                        node: 17,
                        peak: 3.25e7,
                        time: 0.125,
                        position: [0.0, 0.05, -0.05],
                    },
                    HotSpot {
                        node: 3,
                        peak: 1.5e7,
                        time: 0.5,
                        position: [1.0, 0.0, 0.1],
                    },
                ],
            },
            HotSpots {
                output: "a_set_peak".to_string(),
                at: "arm:left".to_string(),
                rows: vec![],
            },
        ],
    }
}

/// Bits of every value, for exact comparison (NaN included).
pub fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

/// The summary's floats as bits, and its other fields, for exact comparison.
pub fn summary_key(s: &RunSummary) -> (Vec<u64>, [u64; 3], String, Vec<String>, Vec<HotSpots>) {
    (
        bits(&[
            s.wall_time_s,
            s.simulated_time_s,
            s.real_time_factor,
            s.energy_drift,
            s.constraint_drift,
            s.step,
            s.linearity,
        ]),
        [s.steps, s.newton_iterations, s.rejected_steps],
        s.integrator.clone(),
        s.warnings.clone(),
        s.hot_spots.clone(),
    )
}

/// Names of the entries of `dir`, sorted.
pub fn dir_entries(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}
