//! What is written is read back exactly: HDF5 and CSV, including degenerate recorders.

use super::support::*;
use crate::results::*;

fn assert_same_file(file: &ResultsFile, rec: &Recorder, summary: &RunSummary) {
    let spec = rec.spec();
    assert_eq!(file.created_by, spec.created_by);
    assert_eq!(file.scene, spec.scene);
    assert_eq!(bits(&file.times), bits(rec.times()));
    let names: Vec<&str> = file.outputs.iter().map(|o| o.spec.name.as_str()).collect();
    let expected: Vec<&str> = spec.outputs.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, expected, "outputs come back in spec order");
    for (got, (out, rows)) in file.outputs.iter().zip(rec.outputs()) {
        assert_eq!(&got.spec, out);
        assert_eq!(bits(&got.rows), bits(rows), "values of {}", out.name);
    }
    assert_eq!(summary_key(&file.summary), summary_key(summary));
}

#[test]
fn hdf5_round_trip_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.h5");
    // Arbitrary bit patterns: subnormals, ±inf, NaNs with payloads.
    let rec = sample_recorder(257, true);
    let summary = sample_summary();
    write_hdf5(&path, &rec, &summary).unwrap();
    let file = read_results(&path).unwrap();
    assert_same_file(&file, &rec, &summary);
    assert!(file.summary.energy_drift.is_nan());
    let tip = file.output("tip").unwrap();
    assert_eq!(tip.row(0), &[0.0, -0.0, 0.1][..]);
    assert_eq!(tip.row(0)[1].to_bits(), (-0.0f64).to_bits());
    assert_eq!(
        dir_entries(dir.path()),
        ["results.h5"],
        "no temporary file left"
    );
}

#[test]
fn hdf5_write_replaces_an_existing_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.h5");
    write_hdf5(&path, &sample_recorder(50, false), &sample_summary()).unwrap();
    let rec = sample_recorder(3, false);
    write_hdf5(&path, &rec, &sample_summary()).unwrap();
    assert_eq!(read_results(&path).unwrap().times.len(), 3);
    assert_eq!(dir_entries(dir.path()), ["results.h5"]);
}

#[test]
fn zero_step_run_has_one_row_at_t0() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t0.h5");
    let rec = sample_recorder(1, false);
    let summary = RunSummary {
        steps: 0,
        newton_iterations: 0,
        wall_time_s: 0.0,
        simulated_time_s: 0.0,
        real_time_factor: f64::NAN,
        ..sample_summary()
    };
    write_hdf5(&path, &rec, &summary).unwrap();
    let file = read_results(&path).unwrap();
    assert_eq!(file.times, [0.0]);
    assert_eq!(file.output("modal").unwrap().rows.len(), 6);
    assert_same_file(&file, &rec, &summary);

    let csv_dir = dir.path().join("csv");
    write_csv(&csv_dir, &rec).unwrap();
    let text = std::fs::read_to_string(csv_dir.join("tip.csv")).unwrap();
    assert_eq!(text, "time,x,y,z\n0,0,-0,0.1\n");
}

#[test]
fn empty_recorder_and_no_outputs_are_written_and_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.h5");
    let rec = Recorder::new(sample_spec(), 0).unwrap();
    assert!(rec.is_empty());
    write_hdf5(&path, &rec, &sample_summary()).unwrap();
    let file = read_results(&path).unwrap();
    assert!(file.times.is_empty());
    assert_eq!(file.outputs.len(), 3);
    assert!(file.outputs.iter().all(|o| o.rows.is_empty()));
    let csv = write_csv(&dir.path().join("csv"), &rec).unwrap();
    let table = read_csv(&csv[2]).unwrap();
    assert_eq!(table.columns, ["q0", "q1", "q2", "q3", "q4", "q5"]);
    assert!(table.times.is_empty());

    let spec = ResultsSpec {
        outputs: vec![],
        ..sample_spec()
    };
    let mut rec = Recorder::new(spec, 4).unwrap();
    rec.record(0.0, &[]);
    rec.record(0.5, &[]);
    write_hdf5(&path, &rec, &sample_summary()).unwrap();
    let file = read_results(&path).unwrap();
    assert_eq!(file.times, [0.0, 0.5]);
    assert!(file.outputs.is_empty());
}

#[test]
fn csv_parse_back_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let csv_dir = dir.path().join("new").join("csv"); // created by write_csv
    let rec = sample_recorder(301, false);
    let written = write_csv(&csv_dir, &rec).unwrap();
    assert_eq!(
        written,
        ["tip", "angle", "modal"].map(|n| csv_dir.join(format!("{n}.csv")))
    );
    assert_eq!(
        dir_entries(&csv_dir),
        ["angle.csv", "modal.csv", "tip.csv"],
        "only the CSV files, no temporary file"
    );
    for ((out, rows), path) in rec.outputs().zip(&written) {
        let table = read_csv(path).unwrap();
        assert_eq!(table.columns, out.columns);
        assert_eq!(bits(&table.times), bits(rec.times()));
        assert_eq!(bits(&table.rows), bits(rows), "{}", path.display());
    }
    let modal = std::fs::read_to_string(&written[2]).unwrap();
    assert_eq!(
        modal.lines().nth(1).unwrap(),
        "0,0.00001,9.999999999999999e-6,1e16,5e-324,1.7976931348623157e308,2.2250738585072014e-308"
    );
}

#[test]
fn format_value_is_short_and_round_trips() {
    for (x, text) in [
        (0.1, "0.1"),
        (-0.0, "-0"),
        (1.5, "1.5"),
        (1e-300, "1e-300"),
        (-2.5e20, "-2.5e20"),
        (0.1 + 0.2, "0.30000000000000004"),
        (1e8 / 7.0, "14285714.285714285"),
        (f64::INFINITY, "inf"),
        (f64::NEG_INFINITY, "-inf"),
        (f64::NAN, "NaN"),
    ] {
        assert_eq!(format_value(x), text);
    }
    let mut bits = Bits::new(99);
    for _ in 0..20_000 {
        let x = bits.value(false);
        let text = format_value(x);
        assert!(text.len() <= 24, "{x:e} printed as {text}");
        assert_eq!(
            text.parse::<f64>().unwrap().to_bits(),
            x.to_bits(),
            "{text}"
        );
    }
    assert!(format_value(f64::NAN).parse::<f64>().unwrap().is_nan());
}

#[test]
fn rows_written_in_place_equal_rows_recorded_from_slices() {
    let given = sample_recorder(7, false);
    let mut in_place = Recorder::new(sample_spec(), 2).unwrap();
    for (r, &t) in given.times().iter().enumerate() {
        in_place.record_with(t, |k, row| {
            let (_, values) = given.outputs().nth(k).unwrap();
            let w = row.len();
            row.copy_from_slice(&values[r * w..(r + 1) * w]);
        });
    }
    assert_eq!(bits(in_place.times()), bits(given.times()));
    for ((a, ra), (b, rb)) in in_place.outputs().zip(given.outputs()) {
        assert_eq!(a.name, b.name);
        assert_eq!(bits(ra), bits(rb), "{}", a.name);
    }
}

/// Rows recorded as zeros and written later through `rows_mut` (a batch of rows of one
/// output) equal rows recorded with their values; the other outputs are untouched.
#[test]
fn rows_written_later_equal_rows_recorded_with_their_values() {
    let given = sample_recorder(7, false);
    let mut later = Recorder::new(sample_spec(), 2).unwrap();
    let (k, w) = (2, given.spec().outputs[2].width());
    for (r, &t) in given.times().iter().enumerate() {
        later.record_with(t, |o, row| {
            if o != k {
                let (_, values) = given.outputs().nth(o).unwrap();
                row.copy_from_slice(&values[r * row.len()..(r + 1) * row.len()]);
            }
        });
    }
    let (_, values) = given.outputs().nth(k).unwrap();
    later
        .rows_mut(k, 2, 5)
        .copy_from_slice(&values[2 * w..7 * w]);
    later.rows_mut(k, 0, 2).copy_from_slice(&values[..2 * w]);
    for ((a, ra), (_, rb)) in later.outputs().zip(given.outputs()) {
        assert_eq!(bits(ra), bits(rb), "{}", a.name);
    }
}

/// The column names of a stress output at 1000 nodes (6000 names, about 96 KiB: more than a
/// compact HDF5 attribute holds) are written and read back.
#[test]
fn an_output_with_six_thousand_columns_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("wide.h5");
    let names: Vec<String> = (0..1000)
        .flat_map(|i| ["sxx", "syy", "szz", "syz", "sxz", "sxy"].map(|c| format!("n{i}.{c}")))
        .collect();
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let spec = ResultsSpec {
        outputs: vec![output("s", "stress", "arm", &refs, "Pa")],
        ..sample_spec()
    };
    let mut rec = Recorder::new(spec, 2).unwrap();
    for t in [0.0, 1e-3] {
        rec.record_with(t, |_, row| {
            for (c, x) in row.iter_mut().enumerate() {
                *x = t * c as f64;
            }
        });
    }
    let summary = sample_summary();
    write_hdf5(&path, &rec, &summary).unwrap();
    let file = read_results(&path).unwrap();
    assert_same_file(&file, &rec, &summary);
    assert_eq!(file.output("s").unwrap().spec.columns, names);
}

/// A new row's slot is zeros without being written: at first, past the reserved rows (the
/// storage grows), and after `truncate` dropped rows that held values; a clone keeps the
/// recorded rows and records on its own.
#[test]
fn new_slots_are_zeros_after_growth_truncation_and_cloning() {
    let mut rec = Recorder::new(sample_spec(), 2).unwrap();
    let zeros_seen = |rec: &mut Recorder, t: f64| {
        let mut all_zero = true;
        rec.record_with(t, |_, row| {
            all_zero &= row.iter().all(|&x| x.to_bits() == 0)
        });
        all_zero
    };
    let fill = |rec: &mut Recorder, t: f64| rec.record_with(t, |_, row| row.fill(t + 1.0));
    assert!(zeros_seen(&mut rec, 0.0));
    for r in 1..40 {
        fill(&mut rec, r as f64);
    }
    assert!(zeros_seen(&mut rec, 40.0), "past the reserved rows");
    rec.truncate(5);
    assert_eq!(rec.len(), 5);
    assert!(zeros_seen(&mut rec, 5.0), "after truncate");
    let copy = rec.clone();
    fill(&mut rec, 6.0);
    assert_eq!(copy.len(), 6);
    for ((_, a), (o, b)) in copy.outputs().zip(rec.outputs()) {
        let w = o.width();
        assert_eq!(a.len(), 6 * w);
        assert_eq!(bits(a), bits(&b[..6 * w]));
        assert!(b[6 * w..].iter().all(|&x| x == 7.0));
        // rows 1 … 4 hold their values, rows 0 and 5 zeros
        assert!(a[w..5 * w]
            .chunks(w)
            .enumerate()
            .all(|(r, row)| row.iter().all(|&x| x == r as f64 + 2.0)));
        assert!(a[..w].iter().chain(&a[5 * w..]).all(|&x| x == 0.0));
    }
}
