//! Tests of the VTK writers: meshio reads every array of a mixed-cell `.vtu` bit for bit, the
//! Rust-side layout of the appended blocks, `.pvd` series stay valid when abandoned, and
//! bad input is refused with nothing written.
//!
//! The meshio checks need Python with meshio: `$FLEXBODY_PYTHON`, else the workspace venv
//! `.venv/bin/python`. Without it they print a notice and pass, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::*;

pub(super) fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    let notice = format!("{} not found: meshio cross-check skipped", py.display());
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

/// Runs `script` with the arguments `args` and returns its `key<TAB>value` lines.
pub(super) fn run_python(py: &Path, script: &str, args: &[&Path]) -> HashMap<String, String> {
    let out = Command::new(py)
        .arg("-c")
        .arg(script)
        .args(args)
        .env("PYTHONIOENCODING", "utf-8")
        .output()
        .expect("cannot start python");
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "python failed:\n{}\nstdout:\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

/// Reads a `.vtu` with meshio and prints every array as hex of its little-endian bytes.
/// It checks nothing.
pub(super) const MESHIO_PROBE: &str = r#"
import sys
import meshio
import numpy as np

def emit(key, value):
    print(f"{key}\t{value}")

def hexf(a):
    return np.ascontiguousarray(a, dtype="<f8").tobytes().hex()

m = meshio.read(sys.argv[1])
emit("npoints", len(m.points))
emit("points", hexf(m.points))
emit("blocks", " ".join(f"{c.type}:{len(c.data)}" for c in m.cells))
for k, c in enumerate(m.cells):
    emit(f"cells {k}", " ".join(str(int(i)) for i in np.asarray(c.data).ravel()))
emit("point names", "|".join(m.point_data.keys()))
for name, a in m.point_data.items():
    emit(f"point {name}", f"{a.dtype} {a.shape} {hexf(a)}")
emit("cell names", "|".join(m.cell_data.keys()))
for name, blocks in m.cell_data.items():
    emit(f"cell {name}", hexf(np.concatenate([np.asarray(b).reshape(len(b), -1) for b in blocks])))
emit("field names", "|".join(m.field_data.keys()))
for name, a in m.field_data.items():
    emit(f"field {name}", hexf(a))
"#;

/// Reads a `.pvd` with Python's XML parser and prints its data sets.
pub(super) const PVD_PROBE: &str = r#"
import sys
import xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
print(f"type\t{root.get('type')}")
sets = root.find("Collection").findall("DataSet")
print(f"count\t{len(sets)}")
for k, d in enumerate(sets):
    print(f"set {k}\t{d.get('timestep')} {d.get('part')} {d.get('file')}")
"#;

pub(super) fn hex(values: &[f64]) -> String {
    values
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Deterministic numbers with varied exponents and signs (bit patterns must survive).
pub(super) fn numbers(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let mantissa = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            mantissa * 10f64.powi(((s >> 3) % 13) as i32 - 6)
        })
        .collect()
}

/// A unit cube's 8 corners plus a far point: a hexahedron, two triangles, a quad.
pub(super) struct Sample {
    pub(super) points: Vec<[f64; 3]>,
    pub(super) cells: VtuCells,
}

pub(super) fn sample() -> Sample {
    let mut points: Vec<[f64; 3]> = (0..8)
        .map(|i| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64])
        .collect();
    points.push([0.1 + 1e-17, -2.5e-9, 3.0e6]);
    let mut cells = VtuCells::default();
    cells.push(cell_type::HEXAHEDRON, &[0, 1, 3, 2, 4, 5, 7, 6]);
    cells.push(cell_type::TRIANGLE, &[0, 1, 8]);
    cells.push(cell_type::TRIANGLE, &[1, 3, 8]);
    cells.push(cell_type::QUAD, &[4, 5, 7, 6]);
    Sample { points, cells }
}

#[test]
fn meshio_reads_points_cells_and_all_arrays_bit_for_bit() {
    let s = sample();
    let n = s.points.len();
    let scalar = numbers(n, 1);
    let vector = numbers(3 * n, 2);
    let tensor = numbers(6 * n, 3);
    let per_cell = numbers(s.cells.len(), 4);
    let global = [0.125, 7.5e-3];
    // Equal small blocks: their renumbered base64 offsets (0, 24, 48) would meet the raw
    // offsets (0, 16, 32, 48) of forward order and confuse meshio's reader.
    let (one, two, three) = ([1.0], [2.0], [3.0]);
    let odd_name = "σ <a&b> \"q\"";
    let point = [
        Field::new("temperature", 1, &scalar),
        Field::new("displacement", 3, &vector),
        Field::new(odd_name, 6, &tensor),
    ];
    let cell = [Field::new("area", 1, &per_cell)];
    let field = [
        Field::new("mode", 1, &one),
        Field::new("frequency_hz", 1, &two),
        Field::new("scale", 1, &three),
        Field::new("pair", 1, &global),
    ];
    let data = VtuData {
        point: &point,
        cell: &cell,
        field: &field,
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sample.vtu");
    write_vtu(&path, &s.cells.mesh(&s.points), &data).unwrap();
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names, ["sample.vtu"], "no temporary file is left behind");

    let Some(py) = python() else { return };
    let got = run_python(&py, MESHIO_PROBE, &[&path]);
    assert_eq!(got["npoints"], n.to_string());
    let flat: Vec<f64> = s.points.iter().flatten().copied().collect();
    assert_eq!(got["points"], hex(&flat));
    // meshio groups consecutive cells of one type into blocks.
    assert_eq!(got["blocks"], "hexahedron:1 triangle:2 quad:1");
    assert_eq!(got["cells 0"], "0 1 3 2 4 5 7 6");
    assert_eq!(got["cells 1"], "0 1 8 1 3 8");
    assert_eq!(got["cells 2"], "4 5 7 6");
    assert_eq!(
        got["point names"],
        format!("temperature|displacement|{odd_name}")
    );
    assert_eq!(
        got["point temperature"],
        format!("float64 ({n},) {}", hex(&scalar))
    );
    assert_eq!(
        got["point displacement"],
        format!("float64 ({n}, 3) {}", hex(&vector))
    );
    assert_eq!(
        got[&format!("point {odd_name}")],
        format!("float64 ({n}, 6) {}", hex(&tensor))
    );
    assert_eq!(got["cell names"], "area");
    assert_eq!(got["cell area"], hex(&per_cell));
    assert_eq!(got["field names"], "mode|frequency_hz|scale|pair");
    assert_eq!(got["field mode"], hex(&one));
    assert_eq!(got["field frequency_hz"], hex(&two));
    assert_eq!(got["field scale"], hex(&three));
    assert_eq!(got["field pair"], hex(&global));
}

#[test]
fn appended_blocks_are_counted_uint64_little_endian_at_the_stated_offsets() {
    let s = sample();
    let u = numbers(3 * s.points.len(), 9);
    let point = [Field::new("u", 3, &u)];
    let data = VtuData {
        point: &point,
        ..VtuData::default()
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("layout.vtu");
    write_vtu(&path, &s.cells.mesh(&s.points), &data).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("header_type=\"UInt64\""));
    assert!(text.contains("byte_order=\"LittleEndian\""));
    assert!(text.contains("<DataArray type=\"Int32\" Name=\"connectivity\""));
    assert!(text.contains("<DataArray type=\"Int32\" Name=\"offsets\""));
    let start = text.find("<AppendedData encoding=\"raw\">").unwrap();
    let underscore = start + bytes[start..].iter().position(|&b| b == b'_').unwrap() + 1;
    // Offsets in XML order: u, Points, connectivity, offsets, types.
    let offsets: Vec<usize> = text[..start]
        .split("offset=\"")
        .skip(1)
        .map(|t| t[..t.find('"').unwrap()].parse().unwrap())
        .collect();
    assert_eq!(offsets.len(), 5);
    let block = |k: usize| {
        let at = underscore + offsets[k];
        let len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        &bytes[at + 8..at + 8 + len]
    };
    let le = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    assert_eq!(block(0), le(&u));
    let flat: Vec<f64> = s.points.iter().flatten().copied().collect();
    assert_eq!(block(1), le(&flat));
    // Cells as Int32 (half the bytes of Int64; meshio and ParaView read both).
    let conn: Vec<u8> = s
        .cells
        .connectivity
        .iter()
        .flat_map(|&i| (i as i32).to_le_bytes())
        .collect();
    assert_eq!(block(2), conn);
    let ends: Vec<u8> = [8i32, 11, 14, 18]
        .iter()
        .flat_map(|o| o.to_le_bytes())
        .collect();
    assert_eq!(block(3), ends);
    assert_eq!(block(4), [12, 5, 5, 9]);
    // Blocks are appended in reverse document order (see write.rs): types first, u last.
    assert_eq!(offsets[4], 0);
    let after = underscore + offsets[0] + 8 + 8 * u.len();
    assert_eq!(&bytes[after..], b"\n  </AppendedData>\n</VTKFile>\n");
}

#[test]
fn an_abandoned_series_is_valid_and_lists_every_appended_file() {
    let dir = tempfile::tempdir().unwrap();
    let pvd = dir.path().join("run.pvd");
    let s = sample();
    {
        let mut series = PvdSeries::create(&pvd).unwrap();
        for (k, t) in [0.0, 1e-3, 0.1 + 0.2].into_iter().enumerate() {
            let name = format!("run_{k:06}.vtu");
            write_vtu(
                &dir.path().join(&name),
                &s.cells.mesh(&s.points),
                &VtuData::default(),
            )
            .unwrap();
            series.append_part(t, k as u32 % 2, &name).unwrap();
        }
        assert_eq!(series.entries().len(), 3);
        // Dropped here without any finishing call, as an interrupted run would.
    }
    let text = std::fs::read_to_string(&pvd).unwrap();
    assert_eq!(text.matches("<DataSet ").count(), 3);
    assert!(text.trim_end().ends_with("</VTKFile>"));
    let Some(py) = python() else { return };
    let got = run_python(&py, PVD_PROBE, &[&pvd]);
    assert_eq!(got["type"], "Collection");
    assert_eq!(got["count"], "3");
    assert_eq!(got["set 0"], "0.0 0 run_000000.vtu");
    assert_eq!(got["set 1"], "0.001 1 run_000001.vtu");
    // The time is stored in its shortest round-trip form.
    assert_eq!(got["set 2"], "0.30000000000000004 0 run_000002.vtu");
    for k in 0..3 {
        let vtu = dir.path().join(format!("run_{k:06}.vtu"));
        let m = run_python(&py, MESHIO_PROBE, &[&vtu]);
        assert_eq!(m["npoints"], s.points.len().to_string());
    }
}

#[test]
fn a_new_series_is_an_empty_valid_collection() {
    let dir = tempfile::tempdir().unwrap();
    let pvd = dir.path().join("empty.pvd");
    PvdSeries::create(&pvd).unwrap();
    let Some(py) = python() else { return };
    let got = run_python(&py, PVD_PROBE, &[&pvd]);
    assert_eq!(got["count"], "0");
}

#[test]
fn a_missing_folder_is_reported_with_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no/such/dir/a.vtu");
    let s = sample();
    let err = write_vtu(&path, &s.cells.mesh(&s.points), &VtuData::default()).unwrap_err();
    assert!(matches!(err, VtuError::FolderMissing { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("no/such/dir/a.vtu") && msg.contains("does not exist"),
        "{msg}"
    );
    let err = PvdSeries::create(&dir.path().join("gone/a.pvd")).unwrap_err();
    assert!(matches!(err, VtuError::FolderMissing { .. }), "{err:?}");
    let err = write_vtu(dir.path(), &s.cells.mesh(&s.points), &VtuData::default()).unwrap_err();
    assert!(err.to_string().contains("is a folder"), "{err}");
}

#[test]
fn a_series_whose_folder_vanished_reports_it_and_keeps_its_entries() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("out");
    std::fs::create_dir(&sub).unwrap();
    let mut series = PvdSeries::create(&sub.join("s.pvd")).unwrap();
    series.append(0.0, "a.vtu").unwrap();
    std::fs::remove_dir_all(&sub).unwrap();
    let err = series.append(1.0, "b.vtu").unwrap_err();
    assert!(err.to_string().contains("s.pvd"), "{err}");
    assert_eq!(series.entries().len(), 1);
    let err = series.append(f64::NAN, "c.vtu").unwrap_err();
    assert!(matches!(err, VtuError::BadEntry { .. }), "{err:?}");
}

#[test]
fn inconsistent_meshes_and_arrays_are_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.vtu");
    let s = sample();
    let mesh = s.cells.mesh(&s.points);
    let mut bad_index = s.cells.clone();
    bad_index.push(cell_type::TRIANGLE, &[0, 1, 9]);
    let mut bad_count = s.cells.clone();
    bad_count.push(cell_type::TETRA, &[0, 1, 2]);
    let mut short_types = s.cells.clone();
    short_types.types.pop();
    for (cells, expect) in [
        (&bad_index, "only 9 points"),
        (&bad_count, "VTK type 10 has 4 points"),
        (&short_types, "4 cell offsets but 3 cell types"),
    ] {
        let err = write_vtu(&path, &cells.mesh(&s.points), &VtuData::default()).unwrap_err();
        assert!(matches!(err, VtuError::BadMesh { .. }), "{err:?}");
        assert!(err.to_string().contains(expect), "{err}");
    }
    let short = vec![0.0; 3 * s.points.len() - 3];
    let ok = vec![0.0; 3 * s.points.len()];
    let cases: [(Vec<Field>, Vec<Field>, &str); 4] = [
        (
            vec![Field::new("u", 3, &short)],
            vec![],
            "8 tuples of 3 components, but the mesh has 9 points",
        ),
        (
            vec![Field::new("u", 3, &ok), Field::new("u", 3, &ok)],
            vec![],
            "used twice",
        ),
        (vec![Field::new("", 3, &ok)], vec![], "empty"),
        (
            vec![],
            vec![Field::new("c", 1, &ok)],
            "the mesh has 4 cells",
        ),
    ];
    for (point, cell, expect) in cases {
        let data = VtuData {
            point: &point,
            cell: &cell,
            ..VtuData::default()
        };
        let err = write_vtu(&path, &mesh, &data).unwrap_err();
        assert!(matches!(err, VtuError::BadField { .. }), "{err:?}");
        assert!(err.to_string().contains(expect), "{err}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn uniform_cells_split_the_connectivity() {
    let cells = VtuCells::uniform(cell_type::TRIANGLE, 3, &[0, 1, 2, 2, 1, 3]);
    assert_eq!(cells.offsets, [3, 6]);
    assert_eq!(cells.types, [5, 5]);
    assert_eq!(cells.len(), 2);
}
