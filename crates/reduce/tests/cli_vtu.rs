//! `reduce --vtu DIR`: meshio reads every file written; the undeformed surface is the body
//! file's nodes, every `mode_<j>` field is Ψ's column j bit for bit, the stress fields are
//! /stress reordered for ParaView, each `mode_<j>.vtu` is the surface displaced by its scaled
//! mode, and the `.pvd` lists them all. A bad `--vtu` is refused before any work.
//!
//! Needs Python with meshio: `$FLEXBODY_PYTHON`, else the workspace venv `.venv/bin/python`.
//! Without it the meshio checks print a notice and are skipped, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cli_support::reduce;
use flexbody_io::body::BodyReader;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn coarse_mesh() -> PathBuf {
    workspace().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh")
}

fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => workspace().join(".venv/bin/python"),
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

/// Reads every `.vtu` named on the command line with meshio and the `.pvd` with the XML
/// parser, and prints `file key<TAB>value` lines, arrays as hex of little-endian f64. It
/// checks nothing.
const PROBE: &str = r#"
import sys
import xml.etree.ElementTree as ET
import meshio
import numpy as np

def hexf(a):
    return np.ascontiguousarray(a, dtype="<f8").tobytes().hex()

pvd = ET.parse(sys.argv[1]).getroot()
for k, d in enumerate(pvd.find("Collection").findall("DataSet")):
    print(f"pvd {k}\t{d.get('timestep')} {d.get('file')}")
for path in sys.argv[2:]:
    name = path.rsplit("/", 1)[-1]
    m = meshio.read(path)
    print(f"{name} npoints\t{len(m.points)}")
    print(f"{name} points\t{hexf(m.points)}")
    print(f"{name} blocks\t{' '.join(f'{c.type}:{len(c.data)}' for c in m.cells)}")
    print(f"{name} cells\t{' '.join(str(int(i)) for c in m.cells for i in np.asarray(c.data).ravel())}")
    print(f"{name} point names\t{'|'.join(m.point_data)}")
    for key, a in m.point_data.items():
        print(f"{name} point {key}\t{a.shape} {hexf(a)}")
    for key, a in m.field_data.items():
        print(f"{name} field {key}\t{hexf(a)}")
"#;

fn probe(py: &Path, pvd: &Path, files: &[PathBuf]) -> HashMap<String, String> {
    let out = Command::new(py)
        .arg("-c")
        .arg(PROBE)
        .arg(pvd)
        .args(files)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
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

fn hex(values: impl IntoIterator<Item = f64>) -> String {
    values
        .into_iter()
        .flat_map(|x| x.to_le_bytes())
        .map(|b| format!("{b:02x}"))
        .collect()
}

fn unhex(text: &str) -> Vec<f64> {
    let bytes: Vec<u8> = (0..text.len() / 2)
        .map(|k| u8::from_str_radix(&text[2 * k..2 * k + 2], 16).unwrap())
        .collect();
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// The hex part of a `(shape) hex` point-data line, after checking the shape.
fn array<'a>(got: &'a HashMap<String, String>, key: &str, shape: &str) -> &'a str {
    let line = got.get(key).unwrap_or_else(|| panic!("{key} missing"));
    let (s, h) = line.rsplit_once(' ').unwrap();
    assert_eq!(s, shape, "{key}");
    h
}

#[test]
fn meshio_reads_the_mode_shapes_and_they_equal_the_body_file() {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("body.h5");
    let vtu = dir.path().join("vtu/nested");
    let m = coarse_mesh();
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        body.to_str().unwrap(),
        "--modes",
        "4",
        "--stress-modes",
        "--quiet",
        "--vtu",
        vtu.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("modes.pvd"));

    let reader = BodyReader::open(&body).unwrap();
    let mesh = reader.mesh().unwrap();
    let basis = reader.modes().unwrap().unwrap();
    let stress = reader.stress().unwrap().unwrap();
    let nm = basis.n_modes;
    assert!(nm >= 4);
    let mut files = vec![vtu.join("modes.vtu")];
    files.extend((0..nm).map(|j| vtu.join(format!("mode_{j}.vtu"))));
    for f in &files {
        assert!(f.is_file(), "{} missing", f.display());
    }
    let Some(py) = python() else { return };
    let got = probe(&py, &vtu.join("modes.pvd"), &files);

    // The surface points are the nodes used by /mesh/surface, in increasing node order.
    let mut used: Vec<usize> = mesh.surface.iter().flatten().map(|&i| i as usize).collect();
    used.sort_unstable();
    used.dedup();
    let np = used.len();
    assert!(np < mesh.node_count(), "a tet10 block has interior nodes");
    assert_eq!(got["modes.vtu npoints"], np.to_string());
    assert_eq!(
        got["modes.vtu points"],
        hex(used.iter().flat_map(|&i| mesh.nodes[i]))
    );
    assert_eq!(
        got["modes.vtu blocks"],
        format!("triangle:{}", mesh.surface.len())
    );
    let renumbered: Vec<String> = mesh
        .surface
        .iter()
        .flatten()
        .map(|&i| used.binary_search(&(i as usize)).unwrap().to_string())
        .collect();
    assert_eq!(got["modes.vtu cells"], renumbered.join(" "));
    assert_eq!(
        got["modes.vtu field frequency_hz"],
        hex(basis.frequencies_hz.iter().copied())
    );
    let diag = {
        let lo: Vec<f64> = (0..3)
            .map(|c| {
                mesh.nodes
                    .iter()
                    .map(|p| p[c])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let hi: Vec<f64> = (0..3)
            .map(|c| {
                mesh.nodes
                    .iter()
                    .map(|p| p[c])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt()
    };
    for j in 0..nm {
        let psi: Vec<f64> = used
            .iter()
            .flat_map(|&i| (0..3).map(move |c| (i, c)))
            .map(|(i, c)| basis.basis[(3 * i + c) * nm + j])
            .collect();
        let key = format!("modes.vtu point mode_{j}");
        assert_eq!(
            array(&got, &key, &format!("({np}, 3)")),
            hex(psi.iter().copied()),
            "{key}"
        );
        // ParaView's symmetric-tensor order xx yy zz xy yz xz from /stress's xx yy zz yz xz xy.
        let sigma: Vec<f64> = used
            .iter()
            .flat_map(|&i| [0, 1, 2, 5, 3, 4].map(|c| stress.at(i, j, c)))
            .collect();
        let key = format!("modes.vtu point stress_{j}");
        assert_eq!(
            array(&got, &key, &format!("({np}, 6)")),
            hex(sigma.iter().copied()),
            "{key}"
        );
        let vm = unhex(array(
            &got,
            &format!("modes.vtu point von_mises_{j}"),
            &format!("({np},)"),
        ));
        for (k, &i) in used.iter().enumerate() {
            let s: Vec<f64> = (0..6).map(|c| stress.at(i, j, c)).collect();
            // Deviatoric invariant J2 from the principal-free form, an independent formula.
            let mean = (s[0] + s[1] + s[2]) / 3.0;
            let dev = [s[0] - mean, s[1] - mean, s[2] - mean];
            let j2 = 0.5 * (dev[0] * dev[0] + dev[1] * dev[1] + dev[2] * dev[2])
                + s[3] * s[3]
                + s[4] * s[4]
                + s[5] * s[5];
            let expected = (3.0 * j2).sqrt();
            assert!(
                (vm[k] - expected).abs() <= 1e-12 * expected.max(1.0),
                "mode {j} node {i}: {} vs {expected}",
                vm[k]
            );
        }

        // mode_<j>.vtu: the surface displaced by scale·ψⱼ, largest displacement 10 % of diag.
        let name = format!("mode_{j}.vtu");
        assert_eq!(got[&format!("pvd {j}")], format!("{j}.0 {name}"));
        let scale = unhex(&got[&format!("{name} field scale")])[0];
        assert_eq!(unhex(&got[&format!("{name} field mode")]), [j as f64]);
        assert_eq!(
            unhex(&got[&format!("{name} field frequency_hz")]),
            [basis.frequencies_hz[j]]
        );
        let u = unhex(array(
            &got,
            &format!("{name} point displacement"),
            &format!("({np}, 3)"),
        ));
        let largest = u
            .chunks_exact(3)
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .fold(0.0, f64::max);
        assert!(
            (largest - 0.1 * diag).abs() <= 1e-14 * diag,
            "mode {j}: max |u| {largest}, diag {diag}"
        );
        for (a, b) in u.iter().zip(&psi) {
            assert_eq!(*a, scale * b);
        }
        let x = unhex(&got[&format!("{name} points")]);
        for (k, &i) in used.iter().enumerate() {
            for c in 0..3 {
                assert_eq!(x[3 * k + c], mesh.nodes[i][c] + u[3 * k + c]);
            }
        }
        assert_eq!(got[&format!("{name} cells")], got["modes.vtu cells"]);
    }
    assert!(
        !got.contains_key(&format!("pvd {nm}")),
        "the pvd lists exactly the modes"
    );
}

#[test]
fn a_vtu_path_that_is_a_file_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("body.h5");
    let not_a_dir = dir.path().join("taken");
    std::fs::write(&not_a_dir, "x").unwrap();
    let m = coarse_mesh();
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        body.to_str().unwrap(),
        "--quiet",
        "--vtu",
        not_a_dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--vtu") && err.contains("taken") && err.contains("not a folder"),
        "{err}"
    );
    assert!(
        !body.exists(),
        "no body file is written when --vtu is unusable"
    );
}

#[test]
fn without_vtu_no_vtk_file_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("body.h5");
    let m = coarse_mesh();
    let o = reduce(&[
        m.to_str().unwrap(),
        "-o",
        body.to_str().unwrap(),
        "--modes",
        "2",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["body.h5"]);
}
