//! h5py reads a results file written by flexbody (no flexbody involved): dtypes, shapes,
//! attributes and every value bit for bit; the snippet of docs/results-format.md runs on it.
//!
//! Needs Python with h5py and NumPy: `$FLEXBODY_PYTHON`, else the workspace venv
//! `.venv/bin/python`. Without it the tests print a notice and pass, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::support::*;
use crate::results::*;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The venv's Python, or `None` (after a notice) if it is missing and not required.
fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => workspace_root().join(".venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    let notice = format!("{} not found: h5py cross-check skipped", py.display());
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

fn run_python(py: &Path, script: &str, file: &Path) -> String {
    let out = Command::new(py)
        .arg("-c")
        .arg(script)
        .arg(file)
        .env("PYTHONIOENCODING", "utf-8")
        // A child inherits HDF5 file descriptors other test threads hold open (HDF5 opens
        // without O_CLOEXEC) and with them their locks; the children only read.
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("cannot start python");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "python failed:\n{stderr}\nstdout:\n{stdout}"
    );
    stdout
}

/// Reads the file with h5py and prints `key<TAB>value` lines; floats as their 64-bit
/// patterns. It checks nothing.
const H5PY_PROBE: &str = r#"
import sys
import h5py
import numpy as np

def emit(key, value):
    print(f"{key}\t{value}")

def bits(a):
    a = np.ascontiguousarray(a, dtype="<f8")
    return " ".join(str(int(b)) for b in a.view("<u8").ravel())

f = h5py.File(sys.argv[1], "r")
for a in ["format", "units", "created_by", "scene"]:
    emit(a, f.attrs[a])
    emit(f"type {a}", type(f.attrs[a]).__name__)
emit("version", int(f.attrs["version"]))
emit("dtype version", f.attrs["version"].dtype)
emit("groups", " ".join(sorted(f.keys())))
emit("dtype time", f["time"].dtype)
emit("shape time", ",".join(map(str, f["time"].shape)))
emit("time", bits(f["time"][:]))
outputs = f["outputs"]
order = list(outputs.attrs["order"])
emit("order", "|".join(order))
emit("type order", type(order[0]).__name__)
emit("members", "|".join(sorted(outputs.keys())))
for name in order:
    ds = outputs[name]
    emit(f"dtype {name}", ds.dtype)
    emit(f"shape {name}", ",".join(map(str, ds.shape)))
    for a in ["quantity", "at", "unit"]:
        emit(f"{name} {a}", ds.attrs[a])
    columns = list(ds.attrs["columns"])
    emit(f"{name} columns", "|".join(columns))
    emit(f"{name} columns type", type(columns[0]).__name__)
    emit(f"{name} values", bits(ds[:]))
s = f["summary"].attrs
for a in ["steps", "newton_iterations", "rejected_steps"]:
    emit(f"summary {a}", int(s[a]))
    emit(f"summary dtype {a}", s[a].dtype)
for a in ["wall_time_s", "simulated_time_s", "real_time_factor", "energy_drift",
          "constraint_drift", "step", "linearity"]:
    emit(f"summary {a}", bits([s[a]]))
    emit(f"summary dtype {a}", np.asarray(s[a]).dtype)
emit("summary integrator", s["integrator"])
emit("summary warnings", "|".join(str(w) for w in s["warnings"]) if "warnings" in s else "-")
"#;

fn parse_lines(out: &str) -> HashMap<String, String> {
    out.lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn bits_line(values: &[f64]) -> String {
    bits(values)
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn h5py_reads_every_item_bit_for_bit() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.h5");
    let rec = sample_recorder(120, true);
    let summary = sample_summary();
    write_hdf5(&path, &rec, &summary).unwrap();
    let got = parse_lines(&run_python(&py, H5PY_PROBE, &path));

    let spec = rec.spec();
    for (key, value) in [
        ("format", "flexbody-results"),
        ("units", "SI"),
        ("created_by", spec.created_by.as_str()),
        ("scene", spec.scene.as_str()),
    ] {
        assert_eq!(got[key], value, "{key}");
        assert_eq!(got[&format!("type {key}")], "str", "{key}");
    }
    assert_eq!(got["version"], "1");
    assert_eq!(got["dtype version"], "int64");
    assert_eq!(got["groups"], "outputs summary time");
    assert_eq!(got["dtype time"], "float64");
    assert_eq!(got["shape time"], "120");
    assert_eq!(got["time"], bits_line(rec.times()));
    assert_eq!(got["order"], "tip|angle|modal");
    assert_eq!(got["type order"], "str");
    assert_eq!(got["members"], "angle|modal|tip");
    for (out, rows) in rec.outputs() {
        let n = &out.name;
        assert_eq!(got[&format!("dtype {n}")], "float64");
        assert_eq!(got[&format!("shape {n}")], format!("120,{}", out.width()));
        assert_eq!(got[&format!("{n} quantity")], out.quantity);
        assert_eq!(got[&format!("{n} at")], out.at);
        assert_eq!(got[&format!("{n} unit")], out.unit);
        assert_eq!(got[&format!("{n} columns")], out.columns.join("|"));
        assert_eq!(got[&format!("{n} columns type")], "str");
        assert_eq!(got[&format!("{n} values")], bits_line(rows), "{n}");
    }
    for (key, value) in [
        ("steps", summary.steps),
        ("newton_iterations", summary.newton_iterations),
        ("rejected_steps", summary.rejected_steps),
    ] {
        assert_eq!(got[&format!("summary {key}")], value.to_string());
        assert_eq!(got[&format!("summary dtype {key}")], "uint64");
    }
    for (key, value) in [
        ("wall_time_s", summary.wall_time_s),
        ("simulated_time_s", summary.simulated_time_s),
        ("real_time_factor", summary.real_time_factor),
        ("energy_drift", summary.energy_drift),
        ("constraint_drift", summary.constraint_drift),
        ("step", summary.step),
        ("linearity", summary.linearity),
    ] {
        assert_eq!(got[&format!("summary {key}")], bits_line(&[value]), "{key}");
        assert_eq!(got[&format!("summary dtype {key}")], "float64");
    }
    assert_eq!(got["summary integrator"], summary.integrator);
    assert_eq!(got["summary warnings"], summary.warnings.join("|"));
}

/// The first ```python block after the heading "## Reading without flexbody".
fn doc_snippet() -> String {
    let doc_path = workspace_root().join("docs/results-format.md");
    let doc = std::fs::read_to_string(&doc_path)
        .unwrap_or_else(|e| panic!("{}: {e}", doc_path.display()));
    let section = doc
        .split("## Reading without flexbody")
        .nth(1)
        .expect("section missing in docs/results-format.md");
    let code = section
        .split("```python\n")
        .nth(1)
        .expect("no python block in the section");
    code.split("\n```").next().unwrap().to_string()
}

/// A small physical-looking run: a point on a circle, an angle, an energy.
fn pendulum_recorder() -> Recorder {
    let spec = ResultsSpec {
        created_by: "flexbody-simulate 0.1.0".to_string(),
        scene: "pendulum.toml".to_string(),
        outputs: vec![
            output("tip", "position", "arm#4", &["x", "y", "z"], "m"),
            output("angle", "rotation", "crank", &["phi"], "rad"),
        ],
    };
    let mut rec = Recorder::new(spec, 11).unwrap();
    for i in 0..=10 {
        let t = i as f64 * 0.1;
        let phi = 0.5 * t;
        rec.record(t, &[&[phi.cos(), phi.sin(), 0.0], &[phi]]);
    }
    rec
}

#[test]
fn the_documented_h5py_snippet_reads_results() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.h5");
    let rec = pendulum_recorder();
    let summary = RunSummary {
        steps: 10,
        newton_iterations: 31,
        rejected_steps: 0,
        wall_time_s: 0.002,
        simulated_time_s: 1.0,
        real_time_factor: 500.0,
        energy_drift: f64::NAN,
        constraint_drift: 2.5e-12,
        integrator: "generalized-alpha".to_string(),
        step: 0.1,
        status: "complete".to_string(),
        linearity: f64::NAN,
        warnings: Vec::new(),
        hot_spots: Vec::new(),
    };
    write_hdf5(&path, &rec, &summary).unwrap();
    let out = run_python(&py, &doc_snippet(), &path);
    for line in [
        "scene pendulum.toml, written by flexbody-simulate 0.1.0",
        "11 times from 0 s to 1 s",
        "tip: position at arm#4 [m], columns ['x', 'y', 'z'], shape (11, 3)",
        &format!(
            "  at t = 1 s: x = {:.6}, y = {:.6}, z = 0",
            0.5f64.cos(),
            0.5f64.sin()
        ),
        "angle: rotation at crank [rad], columns ['phi'], shape (11, 1)",
        "  at t = 1 s: phi = 0.5",
        "summary: 10 steps of 0.1 s (generalized-alpha), 31 Newton iterations, 0 rejected, \
         wall 0.002 s, real-time factor 500, energy drift unknown, constraint drift 2.5e-12",
    ] {
        assert!(
            out.lines().any(|l| l == line),
            "missing {line:?} in:\n{out}"
        );
    }
    let tip = out.find("tip:").unwrap();
    assert!(tip < out.find("angle:").unwrap(), "scene order: {out}");

    // Zero recorded times: the snippet still runs.
    let empty = dir.path().join("empty.h5");
    write_hdf5(
        &empty,
        &Recorder::new(rec.spec().clone(), 0).unwrap(),
        &summary,
    )
    .unwrap();
    let out = run_python(&py, &doc_snippet(), &empty);
    assert!(
        out.contains("no times recorded") && out.contains("shape (0, 3)"),
        "{out}"
    );
}

/// Loads a CSV file with NumPy as documented and prints its header and value bits.
const NUMPY_CSV_PROBE: &str = r#"
import sys
import numpy as np

path = sys.argv[1]
with open(path, encoding="utf-8") as fh:
    print("header\t" + fh.readline().rstrip("\n"))
a = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
print("shape\t" + ",".join(map(str, a.shape)))
print("bits\t" + " ".join(str(int(b)) for b in np.ascontiguousarray(a).view("<u8").ravel()))
"#;

#[test]
fn numpy_loadtxt_reads_the_csv_bit_for_bit() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut rec = sample_recorder(60, false);
    rec.record(
        1.0,
        &[
            &[f64::INFINITY, f64::NEG_INFINITY, f64::NAN],
            &[-0.0],
            &[5e-324, -1e300, 1e-7, 2.0, 1e15, 3e16],
        ],
    );
    let written = write_csv(dir.path(), &rec).unwrap();
    for ((out, rows), path) in rec.outputs().zip(&written) {
        let got = parse_lines(&run_python(&py, NUMPY_CSV_PROBE, path));
        assert_eq!(got["header"], format!("time,{}", out.columns.join(",")));
        assert_eq!(got["shape"], format!("61,{}", out.width() + 1));
        let table: Vec<f64> = rec
            .times()
            .iter()
            .enumerate()
            .flat_map(|(i, &t)| {
                std::iter::once(t).chain(rows[i * out.width()..(i + 1) * out.width()].to_vec())
            })
            .collect();
        // NumPy's NaN is the canonical quiet NaN, as is Rust's f64::NAN.
        assert_eq!(got["bits"], bits_line(&table), "{}", path.display());
    }
}
