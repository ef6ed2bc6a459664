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
///
/// Each output's storage holds zeros beyond the recorded rows, allocated zeroed (fresh pages
/// from the kernel for large outputs, zero without a fill): a new row's slot is zeros without
/// being written, so a row whose values come later costs nothing when it is recorded.
#[derive(Debug)]
pub struct Recorder {
    spec: ResultsSpec,
    times: Vec<f64>,
    /// Per output `capacity × width` values: the recorded rows, then zeros.
    rows: Vec<Vec<f64>>,
    /// Rows every output's storage holds.
    capacity: usize,
}

/// `rows × width` zeros, allocated zeroed and backed by huge pages where the kernel allows
/// ([`advise_huge_pages`]).
fn zeroed_store(rows: usize, width: usize) -> Vec<f64> {
    let mut store = vec![0.0; rows.saturating_mul(width)];
    advise_huge_pages(&mut store);
    store
}

impl Clone for Recorder {
    /// A copy of the recorded rows, with storage for as many rows as this one (zeros beyond
    /// them, untouched).
    fn clone(&self) -> Recorder {
        let n = self.times.len();
        let rows = self
            .spec
            .outputs
            .iter()
            .zip(&self.rows)
            .map(|(o, store)| {
                let mut copy = zeroed_store(self.capacity, o.width());
                copy[..n * o.width()].copy_from_slice(&store[..n * o.width()]);
                copy
            })
            .collect();
        Recorder {
            spec: self.spec.clone(),
            times: self.times.clone(),
            rows,
            capacity: self.capacity,
        }
    }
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
            .map(|o| zeroed_store(capacity_hint, o.width()))
            .collect();
        Ok(Recorder {
            spec,
            times: Vec::with_capacity(capacity_hint),
            rows,
            capacity: capacity_hint,
        })
    }

    /// Makes room for one more row: when the storage is full, every output's storage doubles
    /// (zeros beyond the recorded rows, as [`Recorder::new`] makes it).
    fn grow_for_row(&mut self) {
        let n = self.times.len();
        if n < self.capacity {
            return;
        }
        let capacity = (2 * self.capacity).max(16);
        for (o, store) in self.spec.outputs.iter().zip(&mut self.rows) {
            let mut bigger = zeroed_store(capacity, o.width());
            bigger[..n * o.width()].copy_from_slice(&store[..n * o.width()]);
            *store = bigger;
        }
        self.capacity = capacity;
    }

    /// Output `k`'s slot of row `row` (its width).
    fn slot(&mut self, k: usize, row: usize) -> &mut [f64] {
        let w = self.spec.outputs[k].width();
        &mut self.rows[k][row * w..(row + 1) * w]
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
        for (out, row) in self.spec.outputs.iter().zip(values) {
            assert_eq!(
                row.len(),
                out.width(),
                "Recorder::record: output {:?} has {} columns, got {} values",
                out.name,
                out.width(),
                row.len()
            );
        }
        self.grow_for_row();
        let n = self.times.len();
        for (k, row) in values.iter().enumerate() {
            self.slot(k, n).copy_from_slice(row);
        }
        self.times.push(time);
    }

    /// Appends one row at `time` \[s\] written in place: `fill(k, row)` is called for each
    /// output k in spec order with that output's slot of the new row (its width, zeros), so
    /// a row goes straight into the recorder's storage (reserved by [`Recorder::new`]). The
    /// slot is zeros without being written: an output whose values come later
    /// ([`Recorder::rows_mut`]) costs nothing here if `fill` leaves its slot alone.
    pub fn record_with(&mut self, time: f64, mut fill: impl FnMut(usize, &mut [f64])) {
        self.grow_for_row();
        let n = self.times.len();
        for k in 0..self.rows.len() {
            fill(k, self.slot(k, n));
        }
        self.times.push(time);
    }

    /// Rows `first .. first + count` of output `output` (spec order), row-major (`count ×
    /// width` values), to overwrite values recorded earlier: the runtime records the rows of a
    /// modal stress output as zeros (leaving their slots alone) and writes a batch of them at
    /// once.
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
        let n = self.times.len();
        if rows >= n {
            return;
        }
        // the dropped rows back to zeros: a new row's slot is zeros
        for (out, store) in self.spec.outputs.iter().zip(&mut self.rows) {
            store[rows * out.width()..n * out.width()].fill(0.0);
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
        let n = self.times.len();
        self.spec
            .outputs
            .iter()
            .zip(&self.rows)
            .map(move |(o, store)| (o, &store[..n * o.width()]))
    }
}
