//! `reduce --engine slepc` (SLEPc/PETSc/MPI, docs/slepc.md) against the built-in solver on the
//! bundled meshes: frequencies to 1e-10 relative, and the same body file — mode shapes up to
//! sign (up to a rotation within an exactly degenerate pair), invariants and reduced matrices
//! transformed alike — with 1 and 2 MPI ranks.
//!
//! Needs the Debian packages petsc-dev slepc-dev libmumps-dev openmpi-bin (`make sysdeps`).
//! Without them the engine tests print a notice and are skipped, unless
//! `FLEXBODY_REQUIRE_SLEPC=1` (set by `make test` after installing them).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use faer::prelude::Solve;
use faer::{Mat, Side};
use flexbody_io::body::{read_body, BodyFile};
use flexbody_reduce::eigen::slepc;

fn mesh(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name)
}

/// True when the engine can run here (libraries, and `mpiexec` when `ranks` > 1); a notice or,
/// under FLEXBODY_REQUIRE_SLEPC=1, a failure otherwise.
fn engine_available(ranks: usize) -> bool {
    let missing = match slepc::probe() {
        Err(e) => Some(e.to_string()),
        Ok(_) if ranks > 1 && !has_mpiexec() => {
            Some("mpiexec not found (Debian package openmpi-bin)".to_string())
        }
        Ok(_) => None,
    };
    let Some(why) = missing else { return true };
    if std::env::var("FLEXBODY_REQUIRE_SLEPC").as_deref() == Ok("1") {
        panic!("the SLEPc engine is required (FLEXBODY_REQUIRE_SLEPC=1) but unavailable: {why}");
    }
    eprintln!("NOTICE: SLEPc engine test skipped: {why} (set FLEXBODY_REQUIRE_SLEPC=1 to make this a failure)");
    false
}

fn has_mpiexec() -> bool {
    Command::new("mpiexec")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// `reduce ARGS` directly (`ranks` = 0) or under `mpiexec -n RANKS`; one thread per process
/// (two cores shared by the ranks).
fn reduce(ranks: usize, args: &[&str]) -> Output {
    let exe = env!("CARGO_BIN_EXE_reduce");
    let mut cmd = if ranks == 0 {
        Command::new(exe)
    } else {
        let mut c = Command::new("mpiexec");
        c.args(["-n", &ranks.to_string(), "--oversubscribe"]).args([
            "--mca",
            "mpi_yield_when_idle",
            "1",
            exe,
        ]);
        c
    };
    cmd.args(args)
        .args(["--quiet", "--threads", "1"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1");
    let out = cmd.output().expect("run reduce");
    assert!(
        out.status.success(),
        "reduce {args:?} (ranks {ranks}) failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Reduces `mesh_name` with `extra` options by the built-in engine and by SLEPc on each rank
/// count of `ranks` (0 = no mpiexec), and compares the body files.
fn compare_engines(mesh_name: &str, extra: &[&str], ranks: &[usize]) {
    let dir = tempfile::tempdir().unwrap();
    let m = mesh(mesh_name);
    let run = |engine: &str, r: usize| {
        let out = dir.path().join(format!("{engine}-{r}.h5"));
        let mut args = vec![
            m.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--engine",
            engine,
        ];
        args.extend_from_slice(extra);
        let o = reduce(r, &args);
        (
            read_body(&out).expect("body file"),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (reference, _) = run("builtin", 0);
    for &r in ranks {
        let (body, summary) = run("slepc", r);
        let engine = format!(
            "SLEPc Krylov–Schur, shift-invert with MUMPS Cholesky, {} MPI rank(s)",
            r.max(1)
        );
        assert!(
            summary.contains(&engine),
            "summary names the engine:\n{summary}"
        );
        let how = match r {
            0 => "SLEPc without mpiexec".to_string(),
            _ => format!("SLEPc under mpiexec -n {r}"),
        };
        same_body(&reference, &body, &format!("{mesh_name} {extra:?}, {how}"));
    }
}

/// Eigen columns of a basis grouped into clusters of (numerically) equal eigenvalues.
fn clusters(eigenvalues: &[f64]) -> Vec<std::ops::Range<usize>> {
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for (j, &l) in eigenvalues.iter().enumerate() {
        match out.last_mut() {
            Some(c) if (l - eigenvalues[c.end - 1]).abs() <= 1e-8 * l.abs() => c.end = j + 1,
            _ => out.push(j..j + 1),
        }
    }
    out
}

/// The m×m matrix C with Ψ_b ≈ Ψ_a C, block diagonal over the clusters of equal eigenvalues
/// (least squares per cluster: ±1 for a single mode, a rotation within a degenerate pair).
fn alignment(a: &Mat<f64>, b: &Mat<f64>, eigenvalues: &[f64]) -> Mat<f64> {
    let m = a.ncols();
    let mut c = Mat::<f64>::zeros(m, m);
    for cl in clusters(eigenvalues) {
        let pa = a.as_ref().subcols(cl.start, cl.len());
        let pb = b.as_ref().subcols(cl.start, cl.len());
        let gram = pa.transpose() * pa;
        let rhs = pa.transpose() * pb;
        let block = gram
            .llt(Side::Lower)
            .expect("independent modes")
            .solve(&rhs);
        for i in 0..cl.len() {
            for j in 0..cl.len() {
                c[(cl.start + i, cl.start + j)] = block[(i, j)];
            }
        }
    }
    c
}

fn mat(rows: usize, cols: usize, data: &[f64]) -> Mat<f64> {
    assert_eq!(data.len(), rows * cols);
    Mat::from_fn(rows, cols, |i, j| data[i * cols + j])
}

fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    let scale = a.norm_max().max(1e-300);
    (a - b).norm_max() / scale
}

/// Everything a body file holds, compared between the engines.
fn same_body(a: &BodyFile, b: &BodyFile, what: &str) {
    assert_eq!(a.mesh.nodes, b.mesh.nodes, "{what}: mesh");
    let (ma, mb) = (a.modes.as_ref().unwrap(), b.modes.as_ref().unwrap());
    assert_eq!(
        (ma.n_dofs, ma.n_modes),
        (mb.n_dofs, mb.n_modes),
        "{what}: basis shape"
    );
    assert_eq!(ma.rigid_modes_removed, mb.rigid_modes_removed, "{what}");
    let m = ma.n_modes;
    let mut worst = 0.0f64;
    for (j, (x, y)) in ma.eigenvalues.iter().zip(&mb.eigenvalues).enumerate() {
        worst = worst.max((x - y).abs() / x.abs());
        assert!(
            (x - y).abs() <= 1e-10 * x.abs(),
            "{what}: λ_{j} built-in {x} vs SLEPc {y}"
        );
    }
    for (x, y) in ma.frequencies_hz.iter().zip(&mb.frequencies_hz) {
        assert!(
            (x - y).abs() <= 1e-10 * x.abs(),
            "{what}: f built-in {x} vs SLEPc {y} Hz"
        );
    }
    let psi_a = mat(ma.n_dofs, m, &ma.basis);
    let psi_b = mat(mb.n_dofs, m, &mb.basis);
    let c = alignment(&psi_a, &psi_b, &ma.eigenvalues);
    let d = rel_diff(&psi_b, &(&psi_a * &c));
    eprintln!("{what}: max |λ_slepc/λ_builtin − 1| {worst:.2e}, aligned mode difference {d:.2e}");
    assert!(
        d < 1e-7,
        "{what}: mode shapes differ by {d:.2e} after sign/rotation alignment"
    );
    // C is orthogonal (both bases M̄-orthonormal)
    let ctc = c.transpose() * &c;
    assert!(
        rel_diff(&Mat::identity(m, m), &ctc) < 1e-7,
        "{what}: alignment not orthogonal"
    );

    let (ra, rb) = (a.reduced.as_ref().unwrap(), b.reduced.as_ref().unwrap());
    let ct = c.transpose();
    let k_a = ct * mat(m, m, &ra.stiffness) * &c;
    assert!(
        rel_diff(&mat(m, m, &rb.stiffness), &k_a) < 1e-9,
        "{what}: reduced stiffness"
    );
    let m_a = ct * mat(m, m, &ra.mass) * &c;
    assert!(
        rel_diff(&mat(m, m, &rb.mass), &m_a) < 1e-9,
        "{what}: reduced mass"
    );

    let (ia, ib) = match (&a.ffrf_invariants, &b.ffrf_invariants) {
        (Some(x), Some(y)) => (x, y),
        (None, None) => return,
        _ => panic!("{what}: FFRF invariants present in one file only"),
    };
    assert_eq!(ia.mass, ib.mass, "{what}: mass");
    assert_eq!(ia.inertia, ib.inertia, "{what}: inertia");
    assert_eq!(ia.frame_origin, ib.frame_origin, "{what}: frame origin");
    let tol = 1e-7;
    let phit = mat(3, m, &ia.phit_psi) * &c;
    // Φtᵀ M̄ Ψ vanishes for free-free modes: compare against the body's mass scale
    let scale = ia.mass.sqrt();
    let err = (mat(3, m, &ib.phit_psi) - phit).norm_max() / scale;
    assert!(
        err < tol,
        "{what}: Φtᵀ M̄ Ψ differs by {err:.2e} √kg (relative)"
    );
    let x_psi = mat(9, m, &ia.x_psi) * &c;
    assert!(
        rel_diff(&mat(9, m, &ib.x_psi), &x_psi) < tol,
        "{what}: x̄–Ψ Grams"
    );
    for k in 0..9 {
        let block = |v: &[f64]| mat(m, m, &v[k * m * m..(k + 1) * m * m]);
        let pa = ct * block(&ia.psi_psi) * &c;
        let err = (block(&ib.psi_psi) - pa).norm_max();
        assert!(err < tol, "{what}: Ψ–Ψ Gram {k} differs by {err:.2e}");
    }
}

#[test]
fn free_free_modes_match_the_built_in_solver_on_one_and_two_ranks() {
    if !engine_available(2) {
        return;
    }
    compare_engines("block_tet4.msh", &["--modes", "10"], &[0, 2]);
}

#[test]
fn degenerate_pairs_and_clamped_modes_match() {
    if !engine_available(1) {
        return;
    }
    // the structured hex mesh has exactly degenerate bending pairs
    compare_engines("block_hex8.msh", &["--modes", "10"], &[1]);
    compare_engines("block_hex8.msh", &["--modes", "8", "--fix", "left"], &[0]);
}

#[test]
fn craig_bampton_fixed_interface_modes_match() {
    if !engine_available(1) {
        return;
    }
    compare_engines(
        "block_hex8.msh",
        &[
            "--basis",
            "cb",
            "--interface",
            "left",
            "--interface",
            "right",
            "--modes",
            "6",
        ],
        &[0],
    );
}

#[test]
fn rbe3_interfaces_are_refused_with_the_slepc_engine() {
    if !engine_available(1) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cb.h5");
    let o = Command::new(env!("CARGO_BIN_EXE_reduce"))
        .arg(mesh("block_hex8.msh"))
        .args([
            "-o",
            out.to_str().unwrap(),
            "--basis",
            "cb",
            "--interface",
            "left:rbe3",
        ])
        .args(["--modes", "4", "--engine", "slepc", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("interface(s) 'left' are RBE3") && err.contains("drop --engine slepc"),
        "{err}"
    );
    assert!(!out.exists());
}

/// Runs everywhere: a missing library is a one-line error naming the Debian packages.
#[test]
fn missing_libraries_name_the_debian_packages() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.h5");
    let o = Command::new(env!("CARGO_BIN_EXE_reduce"))
        .arg(mesh("block_hex8.msh"))
        .args([
            "-o",
            out.to_str().unwrap(),
            "--modes",
            "4",
            "--engine",
            "slepc",
            "--quiet",
        ])
        .env("FLEXBODY_PETSC_LIB", dir.path().join("libpetsc_missing.so"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("apt-get install petsc-dev slepc-dev libmumps-dev openmpi-bin"),
        "{err}"
    );
    assert!(
        err.contains("FLEXBODY_PETSC_LIB") && err.contains("libpetsc_missing.so"),
        "{err}"
    );
    assert!(!out.exists(), "no body file after the error");
}
