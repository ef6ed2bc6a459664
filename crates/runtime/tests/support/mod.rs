//! Helpers shared by the animation and study tests: the Python interpreter with meshio, and a probe that
//! reads VTU/PVD files with meshio and ElementTree (so no flexbody code reads what flexbody wrote).
#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The Python with meshio (`$FLEXBODY_PYTHON`, else the workspace venv); `None` (with a notice)
/// if it is missing, a panic if `FLEXBODY_REQUIRE_PYTHON=1`.
pub fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => workspace_root().join(".venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    let notice = format!(
        "{} not found: the Python cross-check is skipped",
        py.display()
    );
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

/// Reads every `.vtu` and `.pvd` of a folder with meshio / ElementTree and prints JSON; it
/// checks nothing.
pub const PROBE: &str = r#"
import sys, os, json
import xml.etree.ElementTree as ET
import meshio
d = sys.argv[1]
out = {"vtu": {}, "pvd": {}}
for f in sorted(os.listdir(d)):
    p = os.path.join(d, f)
    if f.endswith(".vtu"):
        m = meshio.read(p)
        out["vtu"][f] = {
            "points": m.points.tolist(),
            "cells": [[c.type, c.data.tolist()] for c in m.cells],
            "point_data": {k: v.tolist() for k, v in m.point_data.items()},
        }
    elif f.endswith(".pvd"):
        root = ET.parse(p).getroot()
        out["pvd"][f] = [[float(e.get("timestep")), e.get("file")] for e in root.iter("DataSet")]
print(json.dumps(out))
"#;

/// Runs `script` with `args` and parses what it prints as JSON.
pub fn run_python(py: &Path, script: &str, args: &[&Path]) -> Value {
    let out = Command::new(py)
        .arg("-c")
        .arg(script)
        .args(args)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("cannot start python");
    assert!(
        out.status.success(),
        "python failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("python printed JSON")
}

/// The VTU and PVD files of `dir` as JSON (see [`PROBE`]).
pub fn read_folder(py: &Path, dir: &Path) -> Value {
    run_python(py, PROBE, &[dir])
}

/// The numbers of a JSON array of numbers or of arrays of numbers, flattened.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .flat_map(|x| match x.as_array() {
            Some(a) => a.iter().map(|y| y.as_f64().unwrap()).collect::<Vec<_>>(),
            None => vec![x.as_f64().unwrap()],
        })
        .collect()
}
