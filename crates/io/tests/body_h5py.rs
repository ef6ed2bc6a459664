//! A body file written by flexbody is read by h5py (no flexbody involved): attributes, dtypes,
//! shapes, values, the mode table and Gram sums ΨᵀΨ, ΨᵀM̄Ψ computed by NumPy/SciPy agree with
//! the data in Rust. The h5py snippet of docs/body-format.md is run on the same file.
//!
//! Needs Python with h5py, NumPy, SciPy: `$FLEXBODY_PYTHON`, else the workspace venv
//! `.venv/bin/python`. Without it the tests print a notice and pass, unless
//! `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use crate::body_support;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use body_support::{synthetic_body, MODES, NODES};
use flexbody_io::body::{write_body, BodyFile, Csr};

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
        // A child inherits the HDF5 file descriptors another test thread holds open at the
        // moment of the fork (HDF5 opens without O_CLOEXEC), and with them that thread's file
        // lock; h5py would then refuse to open that file. The children only read.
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

/// Reads the file with h5py and prints `key<TAB>value` lines; it computes, but checks nothing.
const H5PY_PROBE: &str = r#"
import sys
import h5py
import numpy as np
import scipy.sparse as sp

def emit(key, value):
    print(f"{key}\t{value}")

def floats(values):
    return " ".join(repr(float(v)) for v in np.ravel(values))

def ints(values):
    return " ".join(str(int(v)) for v in np.ravel(values))

f = h5py.File(sys.argv[1], "r")
for name in ["format", "units", "dof_order", "created_by", "source_sha256", "source_name"]:
    emit(f"attr {name}", f.attrs[name])
    emit(f"attr type {name}", type(f.attrs[name]).__name__)
version = f.attrs["version"]
emit("attr version", int(version))
emit("attr version is integer", isinstance(version, (int, np.integer)))
for path in ["mesh/nodes", "mesh/node_tags", "mesh/surface", "mesh/elements/tet4", "mesh/elements/tet10",
             "mesh/node_sets/left", "fe/mass_scalar/indptr", "fe/stiffness/indices", "fe/stiffness/data",
             "modes/basis", "modes/eigenvalues", "modes/residuals", "modes/table/kind", "modes/table/dof",
             "modes/table/freq_hz", "reduced/mass", "reduced/damping"]:
    emit(f"shape {path}", ",".join(str(s) for s in f[path].shape))
    emit(f"dtype {path}", f[path].dtype if f[path].dtype.kind != "O" else "str")
emit("chunks modes/basis", ",".join(str(c) for c in f["modes/basis"].chunks))
emit("groups", " ".join(sorted(f.keys())))
emit("nodes 0 1", floats(f["mesh/nodes"][:2]))
emit("node_tags", ints(f["mesh/node_tags"][:]))
emit("node_sets/left", ints(f["mesh/node_sets/left"][:]))
emit("tet10 row 4", ints(f["mesh/elements/tet10"][4]))
steel = f["material/steel"].attrs
emit("steel", floats([steel["E"], steel["nu"], steel["rho"]]))
modes = f["modes"]
emit("basis_kind", modes.attrs["basis_kind"])
emit("rigid_modes_removed", int(modes.attrs["rigid_modes_removed"]))
emit("has fixed_node_set", "fixed_node_set" in modes.attrs)
emit("fe mass_kind", f["fe"].attrs["mass_kind"])
emit("stiffness shape", ints(f["fe/stiffness"].attrs["shape"]))
psi = modes["basis"][:]
emit("basis 4 2", repr(float(psi[4, 2])))
emit("basis last", repr(float(psi[-1, -1])))
emit("eigenvalues", floats(modes["eigenvalues"][:]))
table = modes["table"]
emit("table kind", " ".join(table["kind"].asstr()[:]))
emit("table interface", " ".join(s or "-" for s in table["interface"].asstr()[:]))
emit("table dof", ints(table["dof"][:]))
emit("table freq_hz", floats(table["freq_hz"][:]))
def csr(g):
    return sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]), shape=tuple(g.attrs["shape"]))
m_bar = sp.kron(csr(f["fe/mass_scalar"]), sp.identity(3), format="csr")
emit("gram psi psi", floats(psi.T @ psi))
emit("gram psi mbar psi", floats(psi.T @ (m_bar @ psi)))
emit("stiffness row sums", floats(csr(f["fe/stiffness"]) @ np.ones(psi.shape[0])))
emit("reduced damping", floats(f["reduced/damping"][:]))
"#;

fn parse_lines(stdout: &str) -> HashMap<String, String> {
    stdout
        .lines()
        .filter_map(|l| l.split_once('\t'))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn parse_floats(s: &str) -> Vec<f64> {
    s.split(' ')
        .map(|t| t.parse().unwrap_or_else(|_| panic!("bad float {t:?}")))
        .collect()
}

fn ints_line<T: ToString>(values: &[T]) -> String {
    values
        .iter()
        .map(T::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

/// The floats of `key` must equal `expected` bit for bit.
fn assert_same_bits(got: &HashMap<String, String>, key: &str, expected: &[f64]) {
    let values = parse_floats(&got[key]);
    let a: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
    let b: Vec<u64> = expected.iter().map(|v| v.to_bits()).collect();
    assert_eq!(a, b, "{key}: h5py {values:?} vs Rust {expected:?}");
}

/// The floats of `key` must equal `expected` to rounding (different summation order).
fn assert_close(got: &HashMap<String, String>, key: &str, expected: &[f64]) {
    let values = parse_floats(&got[key]);
    assert_eq!(values.len(), expected.len(), "{key}: length");
    let scale = expected.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for (i, (a, b)) in values.iter().zip(expected).enumerate() {
        assert!(
            (a - b).abs() <= 1e-12 * scale,
            "{key}[{i}]: numpy {a:e} vs Rust {b:e}"
        );
    }
}

/// Ψᵀ A Ψ (m×m, row-major) with A applied to each column by `apply`.
fn gram(body: &BodyFile, apply: impl Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let modes = body.modes.as_ref().unwrap();
    let (rows, m) = (modes.n_dofs, modes.n_modes);
    let cols: Vec<Vec<f64>> = (0..m)
        .map(|j| (0..rows).map(|i| modes.at(i, j)).collect())
        .collect();
    let applied: Vec<Vec<f64>> = cols.iter().map(|c| apply(c)).collect();
    let mut g = vec![0.0; m * m];
    for a in 0..m {
        for b in 0..m {
            g[a * m + b] = (0..rows).map(|i| cols[a][i] * applied[b][i]).sum();
        }
    }
    g
}

/// M̄ x with M̄ = M_s ⊗ I₃.
fn mbar_times(ms: &Csr, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; x.len()];
    for r in 0..ms.nrows {
        for e in ms.indptr[r]..ms.indptr[r + 1] {
            for d in 0..3 {
                y[3 * r + d] += ms.data[e] * x[3 * ms.indices[e] + d];
            }
        }
    }
    y
}

#[test]
fn h5py_reads_what_flexbody_wrote() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(40);
    write_body(&path, &body).unwrap();
    let got = parse_lines(&run_python(&py, H5PY_PROBE, &path));

    let meta = &body.meta;
    for (name, value) in [
        ("format", "flexbody-body"),
        ("units", "SI"),
        ("dof_order", "interleaved xyz"),
        ("created_by", meta.created_by.as_str()),
        ("source_sha256", meta.source_sha256.as_str()),
        ("source_name", meta.source_name.as_str()),
    ] {
        assert_eq!(got[&format!("attr {name}")], value, "attr {name}");
        assert_eq!(
            got[&format!("attr type {name}")],
            "str",
            "attr {name} must read as str"
        );
    }
    assert_eq!(got["attr version"], "1");
    assert_eq!(got["attr version is integer"], "True");

    let (n, m) = (NODES, MODES);
    let t = body.mesh.surface.len();
    let fe = body.fe.as_ref().unwrap();
    let nnz_k = fe.stiffness.nnz();
    for (path, shape, dtype) in [
        ("mesh/nodes", format!("{n},3"), "float64"),
        ("mesh/node_tags", format!("{n}"), "int64"),
        ("mesh/surface", format!("{t},3"), "uint32"),
        ("mesh/elements/tet4", "12,4".to_string(), "uint32"),
        ("mesh/elements/tet10", "5,10".to_string(), "uint32"),
        ("mesh/node_sets/left", "6".to_string(), "uint32"),
        ("fe/mass_scalar/indptr", format!("{}", n + 1), "uint64"),
        ("fe/stiffness/indices", format!("{nnz_k}"), "uint64"),
        ("fe/stiffness/data", format!("{nnz_k}"), "float64"),
        ("modes/basis", format!("{},{m}", 3 * n), "float64"),
        ("modes/eigenvalues", format!("{m}"), "float64"),
        ("modes/residuals", format!("{m}"), "float64"),
        ("modes/table/kind", format!("{m}"), "str"),
        ("modes/table/dof", format!("{m}"), "int32"),
        ("modes/table/freq_hz", format!("{m}"), "float64"),
        ("reduced/mass", format!("{m},{m}"), "float64"),
        ("reduced/damping", format!("{m},{m}"), "float64"),
    ] {
        assert_eq!(got[&format!("shape {path}")], shape, "shape of {path}");
        assert_eq!(got[&format!("dtype {path}")], dtype, "dtype of {path}");
    }
    assert_eq!(got["chunks modes/basis"], format!("{},{m}", 3 * n));
    assert_eq!(
        got["groups"],
        "fe interfaces invariants material mesh modes reduced stress"
    );

    let mesh = &body.mesh;
    assert_same_bits(&got, "nodes 0 1", mesh.nodes[..2].as_flattened());
    assert_eq!(got["node_tags"], ints_line(&mesh.node_tags));
    assert_eq!(got["node_sets/left"], ints_line(&mesh.node_sets["left"]));
    assert_eq!(got["tet10 row 4"], ints_line(&mesh.elements[1].1[40..50]));
    let steel = &body.materials[1];
    assert_eq!(steel.region, "steel");
    assert_same_bits(
        &got,
        "steel",
        &[steel.youngs_modulus, steel.poisson_ratio, steel.density],
    );

    let modes = body.modes.as_ref().unwrap();
    assert_eq!(got["basis_kind"], "craig-bampton");
    assert_eq!(got["rigid_modes_removed"], "0");
    assert_eq!(got["has fixed_node_set"], "False");
    assert_eq!(got["fe mass_kind"], "consistent");
    assert_eq!(got["stiffness shape"], format!("{} {}", 3 * n, 3 * n));
    assert_same_bits(&got, "basis 4 2", &[modes.at(4, 2)]);
    assert_same_bits(&got, "basis last", &[modes.at(3 * n - 1, m - 1)]);
    assert_same_bits(&got, "eigenvalues", &modes.eigenvalues);
    let kinds: Vec<&str> = modes.table.iter().map(|r| r.kind.as_str()).collect();
    assert_eq!(got["table kind"], kinds.join(" "));
    let ifaces: Vec<&str> = modes
        .table
        .iter()
        .map(|r| r.interface.as_deref().unwrap_or("-"))
        .collect();
    assert_eq!(got["table interface"], ifaces.join(" "));
    let dofs: Vec<i32> = modes.table.iter().map(|r| r.dof.unwrap_or(-1)).collect();
    assert_eq!(got["table dof"], ints_line(&dofs));
    let freqs: Vec<f64> = modes.table.iter().map(|r| r.freq_hz).collect();
    assert_same_bits(&got, "table freq_hz", &freqs);
    assert_same_bits(
        &got,
        "reduced damping",
        body.reduced.as_ref().unwrap().damping.as_ref().unwrap(),
    );

    assert_close(&got, "gram psi psi", &gram(&body, |x| x.to_vec()));
    assert_close(
        &got,
        "gram psi mbar psi",
        &gram(&body, |x| mbar_times(&fe.mass_scalar, x)),
    );
    let k = &fe.stiffness;
    let row_sums: Vec<f64> = (0..k.nrows)
        .map(|r| k.data[k.indptr[r]..k.indptr[r + 1]].iter().sum())
        .collect();
    assert_close(&got, "stiffness row sums", &row_sums);
}

/// Reads the optional parts with h5py: dtypes, shapes, attributes and a few entries picked by
/// the documented index conventions; it computes, but checks nothing.
const H5PY_PARTS_PROBE: &str = r#"
import sys
import h5py
import numpy as np

def emit(key, value):
    print(f"{key}\t{value}")

def floats(values):
    return " ".join(repr(float(v)) for v in np.ravel(values))

f = h5py.File(sys.argv[1], "r")
emit("uses", f.attrs["uses"])
emit("uses type", type(f.attrs["uses"]).__name__)
emit("interfaces", " ".join(sorted(f["interfaces"].keys())))
emit("invariants", " ".join(sorted(f["invariants"].keys())))
for path in ["interfaces/left/nodes", "interfaces/left/weights", "interfaces/right/nodes",
             "invariants/ffrf/mass", "invariants/ffrf/first_moment", "invariants/ffrf/second_moment",
             "invariants/ffrf/inertia", "invariants/ffrf/phit_psi", "invariants/ffrf/x_psi",
             "invariants/ffrf/psi_psi", "invariants/gcms/fields", "invariants/gcms/field_names",
             "invariants/gcms/mass", "invariants/gcms/stiffness", "invariants/gcms/gravity",
             "stress/modes"]:
    emit(f"shape {path}", ",".join(str(s) for s in f[path].shape))
    emit(f"dtype {path}", f[path].dtype if f[path].dtype.kind != "O" else "str")
right = f["interfaces/right"]
emit("right kind", right.attrs["kind"])
emit("right weight_rule", right.attrs["weight_rule"])
emit("right reference_point", floats(right.attrs["reference_point"]))
emit("right area", floats([right.attrs["area"]]))
emit("right weight sum", floats([right["weights"][:].sum()]))
emit("left kind", f["interfaces/left"].attrs["kind"])
ffrf = f["invariants/ffrf"]
emit("ffrf mass", floats([ffrf["mass"][()]]))
emit("ffrf n_modes", int(ffrf.attrs["n_modes"]))
emit("ffrf frame_origin", floats(ffrf.attrs["frame_origin"]))
emit("ffrf inertia 1 2", floats([ffrf["inertia"][1, 2]]))
emit("ffrf x_psi zy 4", floats([ffrf["x_psi"][3 * 2 + 1, 4]]))
emit("ffrf psi_psi yz 2 5", floats([ffrf["psi_psi"][3 * 1 + 2, 2, 5]]))
lumped = f["invariants/ffrf_lumped"]
emit("lumped lumping", lumped.attrs["lumping"])
emit("lumped nodal_masses shape", ",".join(str(s) for s in lumped["nodal_masses"].shape))
emit("lumped nodal_masses sum", floats([lumped["nodal_masses"][:].sum()]))
emit("lumped mass", floats([lumped["mass"][()]]))
emit("lumped psi_psi xy 1 3", floats([lumped["psi_psi"][1, 1, 3]]))
gcms = f["invariants/gcms"]
emit("gcms field_names", "|".join(gcms["field_names"].asstr()[:]))
for a in ["reference_node", "removed_fields"]:
    emit(f"gcms {a}", int(gcms.attrs[a]))
for a in ["length_scale", "cond_before", "cond_after", "dependence_tol"]:
    emit(f"gcms {a}", floats([gcms.attrs[a]]))
emit("gcms fields 3 4", floats([gcms["fields"][3, 4]]))
emit("gcms stiffness 13 2", floats([gcms["stiffness"][13, 2]]))
stress = f["stress"]
emit("stress components", stress.attrs["components"])
emit("stress averaging", stress.attrs["averaging"])
emit("stress chunks", ",".join(str(c) for c in stress["modes"].chunks))
sigma = stress["modes"][:].reshape(stress["modes"].shape[0], -1, 6)  # (n, m, 6)
emit("stress node 9 mode 3 yz", floats([sigma[9, 3, 3]]))
emit("stress node 0 mode 1 xx", floats([sigma[0, 1, 0]]))
"#;

#[test]
fn h5py_reads_the_optional_parts() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("parts.h5");
    let body = synthetic_body(43);
    write_body(&path, &body).unwrap();
    let got = parse_lines(&run_python(&py, H5PY_PARTS_PROBE, &path));

    assert_eq!(got["uses"], "ffrf,gcms,full");
    assert_eq!(got["uses type"], "str");
    assert_eq!(got["interfaces"], "left right");
    assert_eq!(got["invariants"], "ffrf ffrf_lumped gcms");
    let (n, m) = (NODES, MODES);
    let left = &body.interfaces[0];
    let right = &body.interfaces[1];
    let gcms = body.gcms.as_ref().unwrap();
    let s = gcms.n_fields;
    for (path, shape, dtype) in [
        (
            "interfaces/left/nodes",
            format!("{}", left.nodes.len()),
            "uint32",
        ),
        (
            "interfaces/left/weights",
            format!("{}", left.nodes.len()),
            "float64",
        ),
        (
            "interfaces/right/nodes",
            format!("{}", right.nodes.len()),
            "uint32",
        ),
        ("invariants/ffrf/mass", String::new(), "float64"),
        ("invariants/ffrf/first_moment", "3".to_string(), "float64"),
        (
            "invariants/ffrf/second_moment",
            "3,3".to_string(),
            "float64",
        ),
        ("invariants/ffrf/inertia", "3,3".to_string(), "float64"),
        ("invariants/ffrf/phit_psi", format!("3,{m}"), "float64"),
        ("invariants/ffrf/x_psi", format!("9,{m}"), "float64"),
        ("invariants/ffrf/psi_psi", format!("9,{m},{m}"), "float64"),
        ("invariants/gcms/fields", format!("{n},{s}"), "float64"),
        ("invariants/gcms/field_names", format!("{s}"), "str"),
        ("invariants/gcms/mass", format!("{s},{s}"), "float64"),
        (
            "invariants/gcms/stiffness",
            format!("{},{}", 3 * s, 3 * s),
            "float64",
        ),
        ("invariants/gcms/gravity", format!("{s}"), "float64"),
        ("stress/modes", format!("{n},{}", 6 * m), "float64"),
    ] {
        assert_eq!(got[&format!("shape {path}")], shape, "shape of {path}");
        assert_eq!(got[&format!("dtype {path}")], dtype, "dtype of {path}");
    }

    assert_eq!(got["right kind"], "rbe3");
    assert_eq!(got["left kind"], "rbe2");
    assert_eq!(got["right weight_rule"], right.weight_rule);
    assert_same_bits(&got, "right reference_point", &right.reference_point);
    assert_same_bits(&got, "right area", &[right.area]);
    assert_close(&got, "right weight sum", &[1.0]);

    let ffrf = body.ffrf_invariants.as_ref().unwrap();
    assert_same_bits(&got, "ffrf mass", &[ffrf.mass]);
    assert_eq!(got["ffrf n_modes"], m.to_string());
    assert_same_bits(&got, "ffrf frame_origin", &ffrf.frame_origin);
    assert_same_bits(&got, "ffrf inertia 1 2", &[ffrf.inertia[3 + 2]]);
    assert_same_bits(&got, "ffrf x_psi zy 4", &[ffrf.x_psi[(3 * 2 + 1) * m + 4]]);
    assert_same_bits(
        &got,
        "ffrf psi_psi yz 2 5",
        &[ffrf.psi_psi[((3 + 2) * m + 2) * m + 5]],
    );

    let lumped = body.ffrf_lumped.as_ref().unwrap();
    assert_eq!(got["lumped lumping"], lumped.lumping);
    assert_eq!(got["lumped nodal_masses shape"], n.to_string());
    assert_same_bits(&got, "lumped mass", &[lumped.invariants.mass]);
    assert_close(&got, "lumped nodal_masses sum", &[lumped.invariants.mass]);
    assert_same_bits(
        &got,
        "lumped psi_psi xy 1 3",
        &[lumped.invariants.psi_psi[(m + 1) * m + 3]],
    );

    assert_eq!(got["gcms field_names"], gcms.field_names.join("|"));
    assert_eq!(got["gcms reference_node"], gcms.reference_node.to_string());
    assert_eq!(got["gcms removed_fields"], gcms.removed_fields.to_string());
    assert_same_bits(&got, "gcms length_scale", &[gcms.length_scale]);
    assert_same_bits(&got, "gcms cond_before", &[gcms.cond_before]);
    assert_same_bits(&got, "gcms cond_after", &[gcms.cond_after]);
    assert_same_bits(&got, "gcms dependence_tol", &[gcms.dependence_tol]);
    assert_same_bits(&got, "gcms fields 3 4", &[gcms.fields[3 * s + 4]]);
    assert_same_bits(
        &got,
        "gcms stiffness 13 2",
        &[gcms.stiffness[13 * 3 * s + 2]],
    );

    let stress = body.stress.as_ref().unwrap();
    assert_eq!(got["stress components"], "xx yy zz yz xz xy");
    assert_eq!(got["stress averaging"], "volume-weighted");
    assert_eq!(got["stress chunks"], format!("{n},{}", 6 * m));
    assert_same_bits(&got, "stress node 9 mode 3 yz", &[stress.at(9, 3, 3)]);
    assert_same_bits(&got, "stress node 0 mode 1 xx", &[stress.at(0, 1, 0)]);
}

/// The first ```python block after the heading "## Reading without flexbody".
fn doc_snippet() -> String {
    let doc_path = workspace_root().join("docs/body-format.md");
    let doc = std::fs::read_to_string(&doc_path)
        .unwrap_or_else(|e| panic!("{}: {e}", doc_path.display()));
    let section = doc
        .split("## Reading without flexbody")
        .nth(1)
        .expect("section missing in docs/body-format.md");
    let code = section
        .split("```python\n")
        .nth(1)
        .expect("no python block in the section");
    code.split("\n```").next().unwrap().to_string()
}

#[test]
fn the_documented_h5py_snippet_reads_a_body() {
    let Some(py) = python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(41);
    write_body(&path, &body).unwrap();
    let out = run_python(&py, &doc_snippet(), &path);
    assert!(
        out.contains(&format!(
            "synthetic-ü.msh: {NODES} nodes, node sets ['clamp', 'left', 'right']"
        )),
        "{out}"
    );
    assert!(
        out.contains("region steel: E = 2.1e+11 Pa, nu = 0.3, rho = 7850.0 kg/m3"),
        "{out}"
    );
    assert!(
        out.contains(&format!("modes: {MODES} (craig-bampton)")),
        "{out}"
    );
    assert!(out.contains("constraint       left:1"), "{out}");
    assert!(
        out.contains(&format!(
            "fe: M_s ({NODES}, {NODES}) nnz {}",
            body.fe.as_ref().unwrap().mass_scalar.nnz()
        )),
        "{out}"
    );
    assert!(out.contains("max |PsiT Mbar Psi - I| = "), "{out}");
    assert!(
        out.contains(&format!("reduced: ({MODES}, {MODES}), damping True")),
        "{out}"
    );

    assert!(out.contains("uses: ffrf,gcms,full"), "{out}");
    for iface in &body.interfaces {
        assert!(
            out.contains(&format!(
                "interface {}: {}, {} nodes, sum w = 1.000000000000",
                iface.name,
                iface.kind.as_str(),
                iface.nodes.len()
            )),
            "{out}"
        );
    }
    let ffrf = body.ffrf_invariants.as_ref().unwrap();
    assert!(
        out.contains(&format!("ffrf: mass {} kg", ffrf.mass))
            && out.contains(&format!("psi_psi (9, {MODES}, {MODES})")),
        "{out}"
    );
    let lumped = body.ffrf_lumped.as_ref().unwrap();
    assert!(
        out.contains(&format!("ffrf_lumped ({}): ", lumped.lumping))
            && out.contains(&format!(" kg on {NODES} nodes, max |Psi^T M_L Psi - I| = ")),
        "{out}"
    );
    assert!(
        out.contains(
            "gcms: 5 fields ['1', 'x', 'y', 'mode3.y', 'combination 7'], cond inf -> 41.5"
        ),
        "{out}"
    );
    let stress = body.stress.as_ref().unwrap();
    let max_sxx = (0..NODES)
        .flat_map(|i| (0..MODES).map(move |j| (i, j)))
        .map(|(i, j)| stress.at(i, j, 0).abs())
        .fold(0.0f64, f64::max);
    assert!(
        out.contains(&format!(
            "stress: {MODES} modes at {NODES} nodes, max |sxx| = {} Pa",
            py_g3(max_sxx)
        )),
        "{out}"
    );

    // A body with only mesh and materials is read by the same snippet.
    let minimal = dir.path().join("minimal.h5");
    write_body(&minimal, &body_support::minimal_body(42)).unwrap();
    let out = run_python(&py, &doc_snippet(), &minimal);
    assert!(
        out.contains(&format!("{NODES} nodes")) && !out.contains("modes:"),
        "{out}"
    );
    assert!(out.contains("uses: (not stated)"), "{out}");
    for part in ["interface ", "ffrf:", "gcms:", "stress:"] {
        assert!(
            !out.contains(part),
            "{part} printed for a minimal body: {out}"
        );
    }
}

/// Python's `f"{x:.3g}"` for a positive `x` of magnitude 1e5 … 1e15 (exponent form, trailing
/// zeros of the mantissa dropped).
fn py_g3(x: f64) -> String {
    let s = format!("{x:.2e}"); // e.g. 9.87e7, 1.00e8
    let (mantissa, exp) = s.split_once('e').unwrap();
    let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
    let exp: i32 = exp.parse().unwrap();
    format!("{mantissa}e+{exp:02}")
}
