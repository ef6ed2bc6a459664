//! The recorder: rows of every output at each recorded time, kept compactly in memory.

use super::error::ResultsError;
use super::spec::{OutputSpec, ResultsSpec};

/// Size of a transparent huge page on x86-64 and aarch64 Linux \[bytes\].
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// Asks the kernel to back the reserved memory of `store` with transparent huge pages
/// (the 2 MiB-aligned part of an allocation of at least two of them). A hint: the values and
/// the validity of the memory do not change, and where the kernel refuses (huge pages
/// disabled) the memory stays in 4 KiB pages.
#[cfg(target_os = "linux")]
fn advise_huge_pages(store: &mut Vec<f64>) {
    let bytes = store.capacity() * std::mem::size_of::<f64>();
    if bytes < 2 * HUGE_PAGE {
        return;
    }
    let start = store.as_mut_ptr() as usize;
    let first = start.next_multiple_of(HUGE_PAGE);
    let end = (start + bytes) / HUGE_PAGE * HUGE_PAGE;
    if end > first {
        // SAFETY: [first, end) lies inside the allocation of `store` (capacity `bytes`);
        // MADV_HUGEPAGE changes only how the kernel backs those pages, never their contents,
        // and its result (0, or an error where huge pages are off) needs no action.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

/// No huge-page hint outside Linux.
#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_store: &mut Vec<f64>) {}

/// Collects the values of every output at each recorded time (row-major, one `Vec<f64>` per
/// output), to be written by [`write_hdf5`](super::write_hdf5) or
/// [`write_csv`](super::write_csv).
#[derive(Debug, Clone)]
pub struct Recorder {
    spec: ResultsSpec,
    times: Vec<f64>,
    rows: Vec<Vec<f64>>,
}

impl Recorder {
    /// A recorder for `spec`, with room for `capacity_hint` rows (e.g. steps + 1) reserved.
    /// On Linux an output's storage of 4 MiB or more is backed by transparent huge pages
    /// where the kernel allows them (`madvise(MADV_HUGEPAGE)`): recording it then takes one
    /// first-touch page fault per 2 MiB instead of per 4 KiB (BENCHMARKS.md "Stress output
    /// cost"). Fails with [`ResultsError::BadSpec`] if the spec cannot be stored (see
    /// [`ResultsSpec::validate`]).
    pub fn new(spec: ResultsSpec, capacity_hint: usize) -> Result<Self, ResultsError> {
        spec.validate()?;
        let rows = spec
            .outputs
            .iter()
            .map(|o| {
                let mut store = Vec::with_capacity(capacity_hint.saturating_mul(o.width()));
                advise_huge_pages(&mut store);
                store
            })
            .collect();
        Ok(Recorder {
            spec,
            times: Vec::with_capacity(capacity_hint),
            rows,
        })
    }

    /// Appends one row: `time` in s and one slice per output (in spec order) with exactly
    /// that output's number of columns. Values are stored as given (NaN and ±∞ included).
    ///
    /// # Panics
    /// If the number of slices or a slice length does not match the spec (a programming
    /// error of the caller, not of the user's input).
    pub fn record(&mut self, time: f64, values: &[&[f64]]) {
        assert_eq!(
            values.len(),
            self.spec.outputs.len(),
            "Recorder::record: {} value slices for {} outputs",
            values.len(),
            self.spec.outputs.len()
        );
        for ((out, row), store) in self.spec.outputs.iter().zip(values).zip(&mut self.rows) {
            assert_eq!(
                row.len(),
                out.width(),
                "Recorder::record: output {:?} has {} columns, got {} values",
                out.name,
                out.width(),
                row.len()
            );
            store.extend_from_slice(row);
        }
        self.times.push(time);
    }

    /// Appends one row at `time` \[s\] written in place: `fill(k, row)` is called for each
    /// output k in spec order with that output's slot of the new row (its width, zeros), so
    /// a row goes straight into the recorder's storage (reserved by [`Recorder::new`]).
    pub fn record_with(&mut self, time: f64, mut fill: impl FnMut(usize, &mut [f64])) {
        for (k, (out, store)) in self.spec.outputs.iter().zip(&mut self.rows).enumerate() {
            let start = store.len();
            store.resize(start + out.width(), 0.0);
            fill(k, &mut store[start..]);
        }
        self.times.push(time);
    }

    /// Rows `first .. first + count` of output `output` (spec order), row-major (`count ×
    /// width` values), to overwrite values recorded earlier: the runtime records the rows of a
    /// modal stress output as zeros and writes a batch of them at once.
    ///
    /// # Panics
    /// If there is no such output or the rows are not all recorded (a programming error of
    /// the caller).
    pub fn rows_mut(&mut self, output: usize, first: usize, count: usize) -> &mut [f64] {
        assert!(
            first + count <= self.times.len(),
            "Recorder::rows_mut: rows {first}..{} of {} recorded",
            first + count,
            self.times.len()
        );
        let w = self.spec.outputs[output].width();
        &mut self.rows[output][first * w..(first + count) * w]
    }

    /// Keeps the first `rows` rows and drops the later ones (nothing if it has fewer), e.g.
    /// when a simulation goes back to a saved state.
    pub fn truncate(&mut self, rows: usize) {
        if rows >= self.times.len() {
            return;
        }
        for (out, store) in self.spec.outputs.iter().zip(&mut self.rows) {
            store.truncate(rows * out.width());
        }
        self.times.truncate(rows);
    }

    /// The spec this recorder was made for.
    pub fn spec(&self) -> &ResultsSpec {
        &self.spec
    }

    /// Recorded times, s.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True if nothing has been recorded.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Outputs with their rows: (spec, values row-major `len() × width`).
    pub fn outputs(&self) -> impl Iterator<Item = (&OutputSpec, &[f64])> {
        self.spec
            .outputs
            .iter()
            .zip(self.rows.iter().map(Vec::as_slice))
    }
}
