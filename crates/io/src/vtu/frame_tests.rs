//! Tests of the animation path: [`FrameTemplate`] frames are byte for byte the files
//! [`write_vtu`] writes for the same data (and meshio reads them, Int32 cells included), a
//! badly filled frame writes nothing, and a throttled [`PvdSeries`] is always a valid series
//! listing only appended files, complete after `flush` or drop.

use std::path::Path;
use std::time::Duration;

use super::tests::{hex, numbers, python, run_python, sample, MESHIO_PROBE, PVD_PROBE};
use super::*;

const FIELDS: [(&str, usize); 3] = [("displacement", 3), ("temperature", 1), ("stress", 6)];

/// Frame `k` of the sample: moved points and three point arrays.
fn frame_data(k: u64, n: usize) -> (Vec<[f64; 3]>, Vec<Vec<f64>>) {
    let p = numbers(3 * n, 100 + k);
    let points = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let fields = FIELDS
        .iter()
        .enumerate()
        .map(|(j, &(_, c))| numbers(c * n, 10 * k + j as u64))
        .collect();
    (points, fields)
}

fn reference_file(dir: &Path, name: &str, points: &[[f64; 3]], fields: &[Vec<f64>]) -> Vec<u8> {
    let s = sample();
    let point: Vec<Field> = FIELDS
        .iter()
        .zip(fields)
        .map(|(&(name, c), v)| Field::new(name, c, v))
        .collect();
    let data = VtuData {
        point: &point,
        ..VtuData::default()
    };
    let path = dir.join(name);
    write_vtu(&path, &s.cells.mesh(points), &data).unwrap();
    std::fs::read(path).unwrap()
}

#[test]
fn template_frames_equal_write_vtu_files_and_meshio_reads_them() {
    let s = sample();
    let n = s.points.len();
    let dir = tempfile::tempdir().unwrap();
    let mut t = FrameTemplate::new(&dir.path().join("s.pvd"), &s.cells, n, &FIELDS).unwrap();
    assert_eq!(t.n_points(), n);
    for k in 0..3u64 {
        let (points, fields) = frame_data(k, n);
        let expect = reference_file(dir.path(), "ref.vtu", &points, &fields);
        assert_eq!(t.file_size(), expect.len());
        // the slice-copy path
        let a = dir.path().join(format!("a_{k}.vtu"));
        let views: Vec<&[f64]> = fields.iter().map(Vec::as_slice).collect();
        t.write(&a, &points, &views).unwrap();
        assert!(std::fs::read(&a).unwrap() == expect, "frame {k} (write)");
        // the point-by-point path
        let b = dir.path().join(format!("b_{k}.vtu"));
        t.write_with(&b, |f| {
            for (i, p) in points.iter().enumerate() {
                let values: Vec<f64> = FIELDS
                    .iter()
                    .zip(&fields)
                    .flat_map(|(&(_, c), v)| v[c * i..c * (i + 1)].iter().copied())
                    .collect();
                f.push(*p, &values);
            }
        })
        .unwrap();
        assert!(
            std::fs::read(&b).unwrap() == expect,
            "frame {k} (write_with)"
        );
    }
    let Some(py) = python() else { return };
    let (points, fields) = frame_data(2, n);
    let got = run_python(&py, MESHIO_PROBE, &[&dir.path().join("b_2.vtu")]);
    let flat: Vec<f64> = points.iter().flatten().copied().collect();
    assert_eq!(got["points"], hex(&flat));
    assert_eq!(got["blocks"], "hexahedron:1 triangle:2 quad:1");
    assert_eq!(got["cells 0"], "0 1 3 2 4 5 7 6");
    assert_eq!(got["cells 1"], "0 1 8 1 3 8");
    assert_eq!(got["cells 2"], "4 5 7 6");
    assert_eq!(
        got["point displacement"],
        format!("float64 ({n}, 3) {}", hex(&fields[0]))
    );
    assert_eq!(
        got["point temperature"],
        format!("float64 ({n},) {}", hex(&fields[1]))
    );
    assert_eq!(
        got["point stress"],
        format!("float64 ({n}, 6) {}", hex(&fields[2]))
    );
}

#[test]
fn a_badly_filled_frame_is_refused_and_nothing_is_written() {
    let s = sample();
    let n = s.points.len();
    let dir = tempfile::tempdir().unwrap();
    let mut t = FrameTemplate::new(&dir.path().join("s.pvd"), &s.cells, n, &FIELDS).unwrap();
    let path = dir.path().join("bad.vtu");
    let values = [0.0; 10];
    let too_few = t.write_with(&path, |f| {
        for _ in 0..n - 1 {
            f.push([0.0; 3], &values);
        }
    });
    assert!(
        too_few
            .unwrap_err()
            .to_string()
            .contains("set 8 of 9 points"),
        "short frame"
    );
    let wrong_len = t.write_with(&path, |f| {
        for _ in 0..n {
            f.push([0.0; 3], &values[..9]);
        }
    });
    assert!(wrong_len.unwrap_err().to_string().contains("wrong-length"));
    let err = t.write(&path, &s.points[1..], &[]).unwrap_err();
    assert!(
        err.to_string().contains("8 points, but the template has 9"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // a bad mesh or array layout is refused when the template is made
    let mut bad = s.cells.clone();
    bad.push(cell_type::TRIANGLE, &[0, 1, 9]);
    let err = FrameTemplate::new(&dir.path().join("s.pvd"), &bad, n, &FIELDS).unwrap_err();
    assert!(err.to_string().contains("s.pvd") && err.to_string().contains("only 9 points"));
    let twice = [("u", 3), ("u", 3)];
    let err = FrameTemplate::new(&dir.path().join("s.pvd"), &s.cells, n, &twice).unwrap_err();
    assert!(err.to_string().contains("used twice"), "{err}");
}

/// The data sets listed in the `.pvd` on disk (file names), read by Python's XML parser
/// when available, else by counting.
fn listed(pvd: &Path) -> usize {
    let text = std::fs::read_to_string(pvd).unwrap();
    assert!(text.trim_end().ends_with("</VTKFile>"), "{text}");
    let count = text.matches("<DataSet ").count();
    if let Some(py) = python() {
        let got = run_python(&py, PVD_PROBE, &[pvd]);
        assert_eq!(got["count"], count.to_string());
    }
    count
}

#[test]
fn a_throttled_series_on_disk_is_valid_at_every_moment_and_complete_after_flush_or_drop() {
    let dir = tempfile::tempdir().unwrap();
    let pvd = dir.path().join("run.pvd");
    let s = sample();
    let hour = Duration::from_secs(3600);
    let mut series = PvdSeries::create_throttled(&pvd, hour).unwrap();
    assert_eq!(listed(&pvd), 0);
    for k in 0..5 {
        let name = format!("run_{k:06}.vtu");
        let mesh = s.cells.mesh(&s.points);
        write_vtu(&dir.path().join(&name), &mesh, &VtuData::default()).unwrap();
        series.append(k as f64 * 1e-3, &name).unwrap();
        // the first append is listed at once, the others wait for the interval
        assert_eq!(series.entries_on_disk(), 1);
        assert_eq!(listed(&pvd), 1);
    }
    // what a killed run leaves: a valid series of complete files (here the first)
    let Some(py) = python() else {
        series.flush().unwrap();
        assert_eq!(listed(&pvd), 5);
        return;
    };
    let got = run_python(&py, PVD_PROBE, &[&pvd]);
    assert_eq!(got["set 0"], "0.0 0 run_000000.vtu");
    series.flush().unwrap();
    assert_eq!(series.entries_on_disk(), 5);
    let got = run_python(&py, PVD_PROBE, &[&pvd]);
    assert_eq!(got["count"], "5");
    assert_eq!(got["set 4"], "0.004 0 run_000004.vtu");
    for k in 0..5 {
        let vtu = dir.path().join(format!("run_{k:06}.vtu"));
        let m = run_python(&py, MESHIO_PROBE, &[&vtu]);
        assert_eq!(m["npoints"], s.points.len().to_string());
    }
    // dropping lists the pending entries too (an interrupted run that unwinds)
    series.append(1.0, "late.vtu").unwrap();
    assert_eq!(listed(&pvd), 5);
    drop(series);
    assert_eq!(listed(&pvd), 6);
}

#[test]
fn a_throttled_series_rewrites_once_the_interval_has_passed() {
    let dir = tempfile::tempdir().unwrap();
    let pvd = dir.path().join("run.pvd");
    let mut series = PvdSeries::create_throttled(&pvd, Duration::from_millis(30)).unwrap();
    series.append(0.0, "a.vtu").unwrap();
    series.append(1.0, "b.vtu").unwrap();
    assert_eq!(listed(&pvd), 1);
    std::thread::sleep(Duration::from_millis(40));
    series.append(2.0, "c.vtu").unwrap();
    assert_eq!(series.entries_on_disk(), 3);
    assert_eq!(listed(&pvd), 3);
    // an unthrottled series lists every entry at once
    let plain = dir.path().join("plain.pvd");
    let mut series = PvdSeries::create(&plain).unwrap();
    for k in 0..3 {
        series.append(k as f64, "x.vtu").unwrap();
        assert_eq!(listed(&plain), k + 1);
    }
}
