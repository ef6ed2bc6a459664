//! What `reduce` says it made: the Craig–Bampton columns labelled in the summary and the body
//! file, the fixed-interface and basis frequencies checked against independent solves, the
//! residual line on eigen columns only, and the basis the derived data are built from.
//!
//! The SciPy cross-check needs Python with h5py and SciPy: `$FLEXBODY_PYTHON`, else the
//! workspace venv `.venv/bin/python`. Without it that check prints a notice and is skipped,
//! unless `FLEXBODY_REQUIRE_PYTHON=1` (set by `make test`).

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::cli_support::reduce;
use flexbody_io::body::{BodyReader, ModeBasis, RAW_FIXED_INTERFACE, RAW_STATIC};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn mesh() -> String {
    workspace()
        .join("data/meshes/block_tet4.msh")
        .to_str()
        .unwrap()
        .to_string()
}

/// Runs `reduce <block_tet4> -o <dir>/<name> --quiet <extra>`; returns the summary and the modes.
fn run(dir: &Path, name: &str, extra: &[&str]) -> (String, ModeBasis) {
    let out = dir.join(name);
    let m = mesh();
    let mut args = vec![m.as_str(), "-o", out.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let o = reduce(&args);
    assert!(
        o.status.success(),
        "{extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let modes = BodyReader::open(&out)
        .expect("open")
        .modes()
        .expect("modes")
        .expect("a mode basis");
    (String::from_utf8_lossy(&o.stdout).into_owned(), modes)
}

/// The value column of the summary row `label` (first line).
fn row<'a>(summary: &'a str, label: &str) -> &'a str {
    summary
        .lines()
        .find_map(|l| l.trim_start().strip_prefix(label))
        .unwrap_or_else(|| panic!("no row '{label}' in:\n{summary}"))
        .trim()
}

/// The figure of the `max residual` row.
fn max_residual(summary: &str) -> f64 {
    let value = row(summary, "max residual");
    value
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no figure in 'max residual {value}'"))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// The "built from" line names the basis the GCMS fields come from: the free-free eigenmodes
/// for the free basis, the Craig–Bampton columns for `--basis cb`; `--help` says the same.
#[test]
fn summary_says_which_basis_the_gcms_fields_are_built_from() {
    let dir = tempfile::tempdir().unwrap();
    let (free, _) = run(dir.path(), "free.h5", &["--for", "gcms", "--modes", "4"]);
    assert_eq!(
        row(&free, "built from"),
        "GCMS fields: the 4 free-free eigenmodes"
    );
    let (cb, modes) = run(
        dir.path(),
        "cb.h5",
        &[
            "--for",
            "gcms",
            "--basis",
            "cb",
            "--interface",
            "left",
            "--interface",
            "right",
            "--modes",
            "4",
        ],
    );
    assert_eq!(
        row(&cb, "built from"),
        format!(
            "GCMS fields: the {} stored Craig–Bampton columns (orthonormalised static and fixed-interface modes)",
            modes.n_modes
        )
    );
    let (ffrf, _) = run(
        dir.path(),
        "stress.h5",
        &["--modes", "4", "--fix", "left", "--stress-modes"],
    );
    assert_eq!(
        row(&ffrf, "built from"),
        "FFRF invariants, stress modes: the 4 clamped eigenmodes"
    );

    let help = reduce(&["--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(
            "`--basis cb --for gcms` builds the GCMS fields from the Craig–Bampton columns"
        ),
        "{text}"
    );
    assert!(!flat.contains("built from the free-free basis"), "{text}");
}

/// RBE2 interface `left`: the fixed-interface frequencies in the file and the summary equal the
/// clamped eigenfrequencies of `--fix left` on the same mesh, with and without
/// `--keep-all-static`; the residual line reports the fixed-interface modes (small) and says the
/// stored columns are not eigenvectors of the full problem; every column has its label.
#[test]
fn fixed_interface_frequencies_equal_the_clamped_solve() {
    let dir = tempfile::tempdir().unwrap();
    let (_, clamped) = run(dir.path(), "fix.h5", &["--modes", "6", "--fix", "left"]);
    for (name, extra) in [
        ("cb.h5", &[][..]),
        ("cb_all.h5", &["--keep-all-static"][..]),
    ] {
        let mut args = vec!["--basis", "cb", "--interface", "left", "--modes", "6"];
        args.extend_from_slice(extra);
        let (summary, modes) = run(dir.path(), name, &args);
        let cb = modes.craig_bampton.as_ref().expect("/modes/craig_bampton");
        assert_eq!(cb.fixed_interface_frequencies_hz.len(), clamped.n_modes);
        for (f, g) in cb
            .fixed_interface_frequencies_hz
            .iter()
            .zip(&clamped.frequencies_hz)
        {
            assert!(
                rel(*f, *g) < 1e-9,
                "{name}: fixed-interface {f} Hz vs clamped {g} Hz"
            );
        }
        let first = row(&summary, "fixed-interface [Hz]");
        assert!(
            first.contains(&format!("{:.4}", clamped.frequencies_hz[0])),
            "{first}"
        );
        let r = max_residual(&summary);
        assert!(r < 1e-6, "{name}: max residual {r}:\n{summary}");
        // the summary prints three significant digits: the stored residuals lie at or below
        // the printed maximum up to its rounding
        assert!(
            cb.fixed_interface_residuals
                .iter()
                .all(|&x| x <= r * (1.0 + 5e-3)),
            "{name}: stored {:?} against the printed {r}",
            cb.fixed_interface_residuals
        );
        assert!(
            row(&summary, "max residual").contains("6 fixed-interface normal modes"),
            "{summary}"
        );
        assert!(summary.contains("not the full one"), "{summary}");
        // the stored columns are not eigenvectors of the full problem, and the file says so
        // through their residuals; the summary never shows those as the residual
        assert!(modes.residuals.iter().any(|&x| x > 1e-3));

        let keep_all = !extra.is_empty();
        assert_eq!(cb.frame_interface.is_none(), keep_all);
        let statics: Vec<_> = cb.raw.iter().filter(|c| c.kind == RAW_STATIC).collect();
        assert_eq!(statics.len(), if keep_all { 6 } else { 0 });
        if keep_all {
            assert_eq!(statics[0].label, "static mode of interface left, ux");
            assert_eq!(statics[5].label, "static mode of interface left, rz");
            assert!(summary.contains("every interface's static modes kept, 6 rigid modes removed"));
        } else {
            assert!(summary.contains("body frame attached to interface 'left'"));
        }
        let fixed: Vec<_> = cb
            .raw
            .iter()
            .filter(|c| c.kind == RAW_FIXED_INTERFACE)
            .collect();
        assert_eq!(fixed[2].label, "fixed-interface mode 3");
        assert!(summary.contains(&format!(
            "fixed-interface mode 3  ({:.4} Hz)",
            clamped.frequencies_hz[2]
        )));
        for (j, r) in modes.table.iter().enumerate() {
            let label = r.label.as_deref().expect("label");
            let head = format!(
                "reduced mode {}, {:.4} Hz: ",
                j + 1,
                modes.frequencies_hz[j]
            );
            assert!(label.starts_with(&head), "{label}");
            assert!(summary.contains(label), "summary lacks {label}");
        }
    }
}

/// Two RBE2 interfaces: the rows of V = `/modes/craig_bampton/coefficients` of the static modes
/// of `right` are the interface coordinates of every stored column — the stored Ψ moves the
/// nodes of `right` rigidly by exactly that translation and rotation about the reference point;
/// the largest participation share is the table's dominant column.
#[test]
fn coefficients_give_the_interface_motion_of_every_column() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cb.h5");
    let m = mesh();
    let o = reduce(&[
        &m,
        "-o",
        out.to_str().unwrap(),
        "--basis",
        "cb",
        "--interface",
        "left",
        "--interface",
        "right",
        "--modes",
        "5",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = BodyReader::open(&out).unwrap();
    let modes = r.modes().unwrap().unwrap();
    let cb = modes.craig_bampton.as_ref().unwrap();
    let nodes = r.mesh().unwrap().nodes;
    let right = r
        .interfaces()
        .unwrap()
        .into_iter()
        .find(|i| i.name == "right")
        .unwrap();
    let m = modes.n_modes;
    let p = right.reference_point;
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for j in 0..m {
        let q: Vec<f64> = (0..6).map(|d| cb.coefficients[d * m + j]).collect();
        assert_eq!(cb.raw[0].interface.as_deref(), Some("right"));
        for &a in &right.nodes {
            let x = nodes[a as usize];
            let rr = [x[0] - p[0], x[1] - p[1], x[2] - p[2]];
            let want = [
                q[0] + q[4] * rr[2] - q[5] * rr[1],
                q[1] + q[5] * rr[0] - q[3] * rr[2],
                q[2] + q[3] * rr[1] - q[4] * rr[0],
            ];
            for (c, w) in want.iter().enumerate() {
                let got = modes.at(3 * a as usize + c, j);
                worst = worst.max((got - w).abs());
                scale = scale.max(got.abs());
            }
        }
        let best = (0..cb.raw_count())
            .max_by(|&k, &l| cb.share(k, j, m).total_cmp(&cb.share(l, j, m)))
            .unwrap();
        let row = &modes.table[j];
        assert_eq!(
            (row.interface.as_deref(), row.dof),
            (cb.raw[best].interface.as_deref(), cb.raw[best].dof),
            "column {j}"
        );
    }
    assert!(
        worst < 1e-12 * scale,
        "interface motion from V differs by {worst} (max |ψ| {scale})"
    );
}

/// `--static-modes`: the residual line covers the eigenmode columns only and says what the
/// others are; the stored columns are labelled.
#[test]
fn residual_line_of_a_basis_with_residual_modes_covers_eigen_columns_only() {
    let dir = tempfile::tempdir().unwrap();
    let (summary, modes) = run(
        dir.path(),
        "static.h5",
        &["--modes", "4", "--static-modes", "right"],
    );
    let r = max_residual(&summary);
    assert!(r < 1e-6, "{summary}");
    assert!(
        row(&summary, "max residual").contains("4 columns led by a free-free eigenmode"),
        "{summary}"
    );
    assert!(summary.contains("the 6 columns led by a residual mode are not eigenvectors"));
    let labels: Vec<&str> = modes
        .table
        .iter()
        .map(|r| r.label.as_deref().unwrap())
        .collect();
    assert!(labels
        .iter()
        .any(|l| l.contains("residual mode of node set right, fx")));
    assert!(labels.iter().any(|l| l.contains("% free-free eigenmode 1")));
    assert!(modes.craig_bampton.is_none());
}

fn python() -> Option<PathBuf> {
    let py = match std::env::var_os("FLEXBODY_PYTHON") {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => workspace().join(".venv/bin/python"),
    };
    if py.exists() {
        return Some(py);
    }
    let notice = format!("{} not found: SciPy cross-check skipped", py.display());
    if std::env::var("FLEXBODY_REQUIRE_PYTHON").as_deref() == Ok("1") {
        panic!("{notice}, but FLEXBODY_REQUIRE_PYTHON=1");
    }
    eprintln!("NOTICE: {notice} (set FLEXBODY_REQUIRE_PYTHON=1 to make this a failure)");
    None
}

/// Builds the raw Craig–Bampton basis from the body file's /fe matrices and /interfaces with
/// SciPy alone (RBE2 nodes prescribed, RBE3 rows w_j [I; Skew(r_j)] as Lagrange constraints,
/// same span as reduce's), then prints the fixed-interface frequencies (the lowest as many as
/// the file holds) and the Rayleigh–Ritz frequencies of the raw basis from
/// scipy.linalg.eigh(ΨᵀK̄Ψ, ΨᵀM̄Ψ) (`keep` = every interface's static modes; the six rigid ones
/// dropped). It checks nothing.
const SCIPY_CB: &str = r#"
import json, sys
import h5py, numpy as np, scipy.linalg as la, scipy.sparse as sp, scipy.sparse.linalg as sla

path, order, keep = sys.argv[1], sys.argv[2].split(","), sys.argv[3] == "keep"
with h5py.File(path, "r") as f:
    csr = lambda g: sp.csr_matrix((g["data"][:], g["indices"][:], g["indptr"][:]), shape=tuple(g.attrs["shape"]))
    K, Ms = csr(f["fe/stiffness"]), csr(f["fe/mass_scalar"])
    X = f["mesh/nodes"][:]
    itf = {name: (g.attrs["kind"], g["nodes"][:], g["weights"][:], g.attrs["reference_point"])
           for name, g in f["interfaces"].items()}
    cbg = f["modes/craig_bampton"]
    n_fixed = len(cbg["fixed_interface_frequencies_hz"])
    stored_psi, V = f["modes/basis"][:], cbg["coefficients"][:]
    raw_kind = cbg["raw_kind"].asstr()[:]
    lam_stored = cbg["fixed_interface_eigenvalues"][:]
n = len(X)
M = sp.kron(Ms, sp.identity(3)).tocsr()
rbe2 = sorted(a for name in order if itf[name][0] == "rbe2" for a in itf[name][1])
pres = np.array([3 * a + c for a in rbe2 for c in range(3)], dtype=int)
free = np.setdiff1d(np.arange(3 * n), pres)
col = {d: i for i, d in enumerate(free)}

def rigid(dof, x, p):
    u = np.zeros(3)
    if dof < 3:
        u[dof] = 1.0
    else:
        u = np.cross(np.eye(3)[dof - 3], x - p)
    return u

def rows(name):
    _, nodes, w, p = itf[name]
    C = np.zeros((6, len(free)))
    for a, wj in zip(nodes, w):
        r = X[a] - p
        S = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
        for c in range(3):
            C[c, col[3 * a + c]] = wj
            C[3:, col[3 * a + c]] = wj * S[:, c]
    return C

rbe3 = [name for name in order if itf[name][0] == "rbe3"]
C = np.vstack([rows(name) for name in rbe3]) if rbe3 else np.zeros((0, len(free)))
Kff, Mff, Kfp = K[free][:, free], M[free][:, free], K[free][:, pres]
if C.shape[0]:
    saddle = sp.bmat([[Kff, sp.csr_matrix(C).T], [sp.csr_matrix(C), None]]).tocsc()
else:
    saddle = Kff.tocsc()
lu = sla.splu(saddle)
cols = []
for k, name in enumerate(order):
    if k == 0 and not keep:
        continue
    kind, nodes, w, p = itf[name]
    for dof in range(6):
        up = np.zeros(3 * n)
        g = np.zeros(C.shape[0])
        if kind == "rbe2":
            for a in nodes:
                up[3 * a:3 * a + 3] = rigid(dof, X[a], p)
        else:
            g[6 * rbe3.index(name) + dof] = 1.0
        rhs = np.concatenate([-Kfp @ up[pres], g])
        u = up.copy()
        u[free] = lu.solve(rhs)[:len(free)]
        cols.append(u)
if C.shape[0]:
    Z = la.null_space(C)
    lam, y = la.eigh(Z.T @ (Kff @ Z), Z.T @ (Mff @ Z), subset_by_index=[0, n_fixed - 1])
    phi_f = Z @ y
else:
    lam, phi_f = sla.eigsh(Kff.tocsc(), k=n_fixed, M=Mff.tocsc(), sigma=0.0, which="LM")
    idx = np.argsort(lam)
    lam, phi_f = lam[idx], phi_f[:, idx]
for j in range(n_fixed):
    u = np.zeros(3 * n)
    u[free] = phi_f[:, j]
    cols.append(u)
Psi = np.array(cols).T
rr = la.eigh(Psi.T @ (K @ Psi), Psi.T @ (M @ Psi), eigvals_only=True)
if keep:
    rr = rr[6:]
hz = lambda l: (np.sqrt(np.maximum(l, 0.0)) / (2 * np.pi)).tolist()
# with V square (no rigid or dependent column dropped) the raw fixed-interface modes are
# Ψ V⁻¹; their residual with the best multipliers of all interface constraints (lstsq)
residuals = []
if V.shape[0] == V.shape[1]:
    raw = np.linalg.solve(V.T, stored_psi.T).T[:, raw_kind == "fixed-interface"]
    Cfull = [np.eye(3 * n)[pres]] if len(pres) else []
    for name in rbe3:
        Cb = np.zeros((6, 3 * n))
        Cb[:, free] = rows(name)
        Cfull.append(Cb)
    Ct = np.vstack(Cfull).T
    proj = lambda v: v - Ct @ np.linalg.lstsq(Ct, v, rcond=None)[0]
    for j in range(raw.shape[1]):
        kp = K @ raw[:, j]
        r = proj(kp - lam_stored[j] * (M @ raw[:, j]))
        residuals.append(float(np.linalg.norm(r) / np.linalg.norm(proj(kp))))
print(json.dumps({"fixed": hz(lam), "basis": hz(rr), "residuals": residuals}))
"#;

/// The fixed-interface frequencies and the frequencies of the stored (orthonormalised) basis
/// equal SciPy's on the same FE matrices for RBE2, mixed RBE2 + RBE3 and all-static-modes
/// Craig–Bampton bases.
#[test]
fn craig_bampton_frequencies_match_scipy() {
    let Some(py) = python() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str], &str); 3] = [
        (
            "rbe2.h5",
            &["--interface", "left", "--interface", "right"],
            "left,right",
        ),
        (
            "rbe3.h5",
            &["--interface", "left", "--interface", "right:rbe3"],
            "left,right",
        ),
        (
            "keep.h5",
            &["--interface", "left", "--keep-all-static"],
            "left",
        ),
    ];
    for (name, itf, order) in cases {
        let mut args = vec!["--basis", "cb", "--modes", "6", "--for", "ffrf,full"];
        args.extend_from_slice(itf);
        let (_, modes) = run(dir.path(), name, &args);
        let keep = if itf.contains(&"--keep-all-static") {
            "keep"
        } else {
            "frame"
        };
        let o = Command::new(&py)
            .arg("-c")
            .arg(SCIPY_CB)
            .arg(dir.path().join(name))
            .arg(order)
            .arg(keep)
            .env("HDF5_USE_FILE_LOCKING", "FALSE")
            .output()
            .expect("cannot start python");
        assert!(
            o.status.success(),
            "python failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        let floats = |k: &str| -> Vec<f64> {
            v[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let cb = modes.craig_bampton.as_ref().unwrap();
        let (fixed, basis) = (floats("fixed"), floats("basis"));
        assert_eq!(
            fixed.len(),
            cb.fixed_interface_frequencies_hz.len(),
            "{name}"
        );
        assert_eq!(basis.len(), modes.n_modes, "{name}");
        let worst_fixed = fixed
            .iter()
            .zip(&cb.fixed_interface_frequencies_hz)
            .map(|(a, b)| rel(*b, *a))
            .fold(0.0, f64::max);
        let worst_basis = basis
            .iter()
            .zip(&modes.frequencies_hz)
            .map(|(a, b)| rel(*b, *a))
            .fold(0.0, f64::max);
        eprintln!("{name}: fixed-interface {worst_fixed:.2e}, basis {worst_basis:.2e} (relative to SciPy)");
        assert!(
            worst_fixed < 1e-8,
            "{name}: {fixed:?} vs {:?}",
            cb.fixed_interface_frequencies_hz
        );
        assert!(
            worst_basis < 1e-8,
            "{name}: {basis:?} vs {:?}",
            modes.frequencies_hz
        );
        // the stored residuals of the fixed-interface modes against SciPy's, on the raw modes
        // rebuilt from the stored Ψ and V (V is square unless rigid columns were dropped)
        let res = floats("residuals");
        if keep == "frame" {
            assert_eq!(res.len(), cb.fixed_interface_residuals.len(), "{name}");
        }
        for (py, ours) in res.iter().zip(&cb.fixed_interface_residuals) {
            eprintln!("{name}: fixed-interface residual {ours:.3e}, SciPy on Ψ V⁻¹ {py:.3e}");
            assert!(
                *ours < 1e-8 && (py - ours).abs() <= 0.05 * ours + 1e-11,
                "{name}: {ours} vs {py}"
            );
        }
    }
}
