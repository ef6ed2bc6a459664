//! Piecewise-linear tables t → 3-vector.

use nalgebra::Vector3;

use super::error::LoadError;

/// A piecewise-linear function of time t \[s\] with 3-vector values (unit of the quantity it
/// tabulates): linear between the rows, constant beyond the first and the last time.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeTable {
    times: Vec<f64>,
    values: Vec<Vector3<f64>>,
}

impl TimeTable {
    /// A table from strictly increasing finite `times` \[s\] and one finite value per time.
    pub fn new(times: Vec<f64>, values: Vec<Vector3<f64>>) -> Result<TimeTable, LoadError> {
        if times.len() != values.len() {
            return Err(LoadError::TableLengthMismatch {
                times: times.len(),
                values: values.len(),
            });
        }
        if times.is_empty() {
            return Err(LoadError::EmptyTable);
        }
        for (row, (t, v)) in times.iter().zip(&values).enumerate() {
            if !t.is_finite() || v.iter().any(|x| !x.is_finite()) {
                return Err(LoadError::NonFiniteTableEntry {
                    row,
                    time: *t,
                    value: [v.x, v.y, v.z],
                });
            }
            if row > 0 && times[row - 1] >= *t {
                return Err(LoadError::TimesNotIncreasing {
                    row,
                    previous: times[row - 1],
                    time: *t,
                });
            }
        }
        Ok(TimeTable { times, values })
    }

    /// A table from rows `[t, x, y, z]` (the scene-file layout).
    pub fn from_rows(rows: &[[f64; 4]]) -> Result<TimeTable, LoadError> {
        let times = rows.iter().map(|r| r[0]).collect();
        let values = rows
            .iter()
            .map(|r| Vector3::new(r[1], r[2], r[3]))
            .collect();
        TimeTable::new(times, values)
    }

    /// Times of the rows \[s\].
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Values of the rows.
    pub fn values(&self) -> &[Vector3<f64>] {
        &self.values
    }

    /// Interpolated value at time `t` \[s\] (NaN components for a NaN time).
    pub fn value(&self, t: f64) -> Vector3<f64> {
        let n = self.times.len();
        if t.is_nan() {
            return Vector3::repeat(f64::NAN);
        }
        if t <= self.times[0] {
            return self.values[0];
        }
        if t >= self.times[n - 1] {
            return self.values[n - 1];
        }
        // First row with time > t; 1 ≤ i ≤ n − 1 here.
        let i = self.times.partition_point(|&x| x <= t);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let s = (t - t0) / (t1 - t0);
        self.values[i - 1] * (1.0 - s) + self.values[i] * s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> TimeTable {
        TimeTable::from_rows(&[
            [0.0, 0.0, 10.0, -1.0],
            [0.5, 2.0, 10.0, 1.0],
            [2.0, -1.0, 0.0, 1.0],
        ])
        .unwrap()
    }

    #[test]
    fn interpolates_linearly_and_holds_beyond_the_ends() {
        let t = table();
        assert_eq!(t.value(-3.0), Vector3::new(0.0, 10.0, -1.0));
        assert_eq!(t.value(0.0), Vector3::new(0.0, 10.0, -1.0));
        assert!((t.value(0.25) - Vector3::new(1.0, 10.0, 0.0)).norm() < 1e-15);
        assert_eq!(t.value(0.5), Vector3::new(2.0, 10.0, 1.0));
        assert!((t.value(1.0) - Vector3::new(1.0, 10.0 * 2.0 / 3.0, 1.0)).norm() < 1e-14);
        assert_eq!(t.value(2.0), Vector3::new(-1.0, 0.0, 1.0));
        assert_eq!(t.value(1e9), Vector3::new(-1.0, 0.0, 1.0));
        assert!(t.value(f64::NAN).x.is_nan());
        let single = TimeTable::from_rows(&[[1.0, 3.0, 4.0, 5.0]]).unwrap();
        assert_eq!(single.value(-1.0), single.value(7.0));
    }

    #[test]
    fn rejects_bad_tables_with_the_row() {
        let err = TimeTable::from_rows(&[[0.0, 0.0, 0.0, 0.0], [1.0; 4], [1.0; 4]]).unwrap_err();
        assert_eq!(
            err,
            LoadError::TimesNotIncreasing {
                row: 2,
                previous: 1.0,
                time: 1.0
            }
        );
        assert!(err.to_string().contains("row 2"));
        assert_eq!(
            TimeTable::from_rows(&[]).unwrap_err(),
            LoadError::EmptyTable
        );
        assert!(matches!(
            TimeTable::from_rows(&[[0.0, f64::NAN, 0.0, 0.0]]),
            Err(LoadError::NonFiniteTableEntry { row: 0, .. })
        ));
        assert!(matches!(
            TimeTable::new(vec![0.0, 1.0], vec![Vector3::zeros()]),
            Err(LoadError::TableLengthMismatch {
                times: 2,
                values: 1
            })
        ));
        assert!(matches!(
            TimeTable::from_rows(&[[1.0; 4], [0.5; 4]]),
            Err(LoadError::TimesNotIncreasing { row: 1, .. })
        ));
    }
}
