//! A step table (zero-order hold) through rows (t_i, y_i): y = y_i after t_i up to and
//! including the next row's time, the last row's value after it — the piecewise-constant
//! signal a co-simulation master feeds an input, held over each communication step
//! (t_i, t_{i+1}] (docs/theory.md §14.9). Left-continuous, so that the step that ends at t_i
//! still sees the value before it. Its first two antiderivatives are exact (piecewise linear
//! and quadratic); its derivatives are zero (the jumps are not impulses).

use super::error::JointError;

/// Times within this × (1 + |tᵢ|) \[s\] of a row's time tᵢ count as that time: the integrator's
/// step end tₙ + h and the grid time (n + 1) h differ in their last bits.
pub const SWITCH_TOLERANCE: f64 = 1e-12;

/// Whether `t` is after the switch time `at` (by more than [`SWITCH_TOLERANCE`]).
pub fn after_switch(t: f64, at: f64) -> bool {
    t > at + SWITCH_TOLERANCE * (1.0 + at.abs())
}

/// One constant piece from `start` on, with the table's first and second antiderivatives
/// (from t = 0) at its start.
#[derive(Debug, Clone, PartialEq)]
struct Step {
    start: f64,
    value: f64,
    integral: f64,
    integral2: f64,
}

impl Step {
    /// [∫∫y, ∫y, y, 0, 0] at local time τ ≥ 0.
    fn at(&self, tau: f64) -> [f64; 5] {
        let y = self.value;
        [
            self.integral2 + self.integral * tau + y * tau * tau / 2.0,
            self.integral + y * tau,
            y,
            0.0,
            0.0,
        ]
    }
}

/// A piecewise-constant table held from each row to the next.
#[derive(Debug, Clone, PartialEq)]
pub struct StepTable {
    steps: Vec<Step>,
}

impl StepTable {
    /// The steps of `rows` = [(t, y)]: at least 1 row, t strictly increasing from t = 0,
    /// finite values. Errors name the offending row (1-based).
    pub fn new(rows: &[(f64, f64)]) -> Result<StepTable, JointError> {
        let bad = |what: String| Err(JointError::DriveTable(what));
        if rows.is_empty() {
            return bad("a drive step table needs at least 1 row [t, value]".to_string());
        }
        if let Some(i) = rows
            .iter()
            .position(|(t, y)| !(t.is_finite() && y.is_finite()))
        {
            return bad(format!("row {} of the drive table is not finite", i + 1));
        }
        if rows[0].0 != 0.0 {
            return bad(format!(
                "a drive table starts at t = 0 s, its first row has t = {}",
                rows[0].0
            ));
        }
        if let Some(i) = (1..rows.len()).find(|&i| rows[i].0 <= rows[i - 1].0) {
            return bad(format!(
                "drive table times must increase strictly: row {} has t = {} after t = {}",
                i + 1,
                rows[i].0,
                rows[i - 1].0
            ));
        }
        let mut steps: Vec<Step> = Vec::with_capacity(rows.len());
        for &(start, value) in rows {
            let (integral, integral2) = match steps.last() {
                Some(s) => {
                    let [i2, i1, ..] = s.at(start - s.start);
                    (i1, i2)
                }
                None => (0.0, 0.0),
            };
            steps.push(Step {
                start,
                value,
                integral,
                integral2,
            });
        }
        Ok(StepTable { steps })
    }

    /// [∫₀ᵗ∫₀^τ y, ∫₀ᵗ y, y, 0, 0] at time `t` ≥ 0 \[s\]; at a row's time the value before
    /// it (the left-hand one; the first row's at t = 0).
    pub fn at(&self, t: f64) -> [f64; 5] {
        let k = self
            .steps
            .partition_point(|s| after_switch(t, s.start))
            .saturating_sub(1);
        let s = &self.steps[k];
        s.at(t - s.start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_each_value_and_integrates_it_exactly() {
        let s = StepTable::new(&[(0.0, 2.0), (0.5, -1.0), (1.25, 4.0)]).unwrap();
        // hand-integrated: ∫y = 2t to 0.5 (1.0), then 1.0 − (t − 0.5) to 1.25 (0.25), then +4
        let cases = [
            (0.25, [0.0625, 0.5, 2.0]),
            (0.5, [0.25, 1.0, 2.0]),
            (0.5 + 1e-9, [0.25 + 1e-9, 1.0 - 1e-9, -1.0]),
            (1.0, [0.25 + 0.5 - 0.125, 0.5, -1.0]),
            (1.25, [0.25 + 0.75 - 0.28125, 0.25, -1.0]),
            (2.0, [0.71875 + 0.25 * 0.75 + 2.0 * 0.5625, 3.25, 4.0]),
        ];
        for (t, want) in cases {
            let got = s.at(t);
            for k in 0..3 {
                assert!((got[k] - want[k]).abs() < 1e-11, "t {t} k {k}: {got:?}");
            }
            assert_eq!((got[3], got[4]), (0.0, 0.0));
        }
        let h = 1e-6;
        let (a, b) = (s.at(0.8 + h), s.at(0.8 - h));
        assert!(((a[0] - b[0]) / (2.0 * h) - s.at(0.8)[1]).abs() < 1e-8);
    }

    #[test]
    fn bad_tables_are_refused_with_the_row() {
        let e = StepTable::new(&[(0.0, 1.0), (0.5, 2.0), (0.5, 3.0)]).unwrap_err();
        assert!(
            e.to_string().contains("row 3 has t = 0.5 after t = 0.5"),
            "{e}"
        );
        let e = StepTable::new(&[(0.1, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("first row has t = 0.1"), "{e}");
        assert!(StepTable::new(&[]).is_err());
    }
}
