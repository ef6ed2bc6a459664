//! One shift-invert Krylov–Schur solve with SLEPc (docs/theory.md §13.10): the rank's rows of K̄
//! and M̄ into PETSc matrices, `EPSSolve` with `ST = sinvert` at the target σ, the Cholesky
//! factor of `K̄ − σM̄` by MUMPS, and the converged eigenvectors gathered on every rank.

use std::ffi::{c_int, CStr};
use std::time::Instant;

use faer::sparse::SparseColMat;
use faer::Mat;

use super::library::{consts, Handle, PetscInt};
use super::rows::{mass_rows, node_range, stiffness_rows, CsrRows};
use super::{session, Session, SlepcError};

/// What one SLEPc solve returned.
#[derive(Debug, Clone)]
pub(crate) struct SlepcRun {
    /// The `nev` converged eigenvectors nearest σ (3n × nev, on every rank), in SLEPc's order.
    pub vectors: Mat<f64>,
    /// Krylov–Schur restarts (`EPSGetIterationNumber`).
    pub restarts: usize,
    /// Eigenpairs SLEPc reported converged (≥ nev).
    pub converged: usize,
    /// MPI ranks that shared the solve.
    pub ranks: usize,
    /// Seconds to build the PETSc matrices of this rank's rows.
    pub matrix_seconds: f64,
    /// Seconds in `EPSSolve` (factorisation included).
    pub solve_seconds: f64,
    /// Seconds to gather the eigenvectors.
    pub gather_seconds: f64,
    /// The PETSc and SLEPc library files.
    pub libraries: String,
}

/// A PETSc object destroyed on drop.
struct Owned<'s> {
    handle: Handle,
    destroy: unsafe extern "C" fn(*mut Handle) -> c_int,
    _session: &'s Session,
}

impl Drop for Owned<'_> {
    fn drop(&mut self) {
        if !self.handle.is_null() {
            // SAFETY: the handle was created by PETSc and is destroyed once.
            unsafe { (self.destroy)(&mut self.handle) };
        }
    }
}

fn cstr(s: &'static [u8]) -> *const std::ffi::c_char {
    CStr::from_bytes_with_nul(s)
        .expect("literal is NUL-terminated")
        .as_ptr()
}

/// The `nev` eigenvectors of `K̄φ = λM̄φ` nearest `sigma` (below the spectrum), converged to the
/// relative tolerance `tol` in at most `max_restarts` restarts, by SLEPc on all MPI ranks.
pub(crate) fn shift_invert_vectors(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    sigma: f64,
    nev: usize,
    tol: f64,
    max_restarts: usize,
) -> Result<SlepcRun, SlepcError> {
    let s = session()?;
    let api = &s.libs.api;
    let n = m_s.nrows();
    let range = node_range(n, s.rank, s.size);
    let t = Instant::now();
    let kmat = matrix(s, 3 * n, &stiffness_rows(k, range)?)?;
    let mmat = matrix(s, 3 * n, &mass_rows(m_s, range)?)?;
    let matrix_seconds = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut eps = Owned {
        handle: std::ptr::null_mut(),
        destroy: api.EPSDestroy,
        _session: s,
    };
    let int = |v: usize, what| {
        PetscInt::try_from(v).map_err(|_| SlepcError::IndexOverflow { what, value: v })
    };
    // SAFETY: every handle passed was created by PETSc above and is alive; strings are static.
    unsafe {
        s.check("EPSCreate", (api.EPSCreate)(s.comm(), &mut eps.handle))?;
        s.check(
            "EPSSetOperators",
            (api.EPSSetOperators)(eps.handle, kmat.handle, mmat.handle),
        )?;
        s.check(
            "EPSSetProblemType",
            (api.EPSSetProblemType)(eps.handle, consts::EPS_GHEP),
        )?;
        s.check(
            "EPSSetType",
            (api.EPSSetType)(eps.handle, cstr(b"krylovschur\0")),
        )?;
        s.check(
            "EPSSetDimensions",
            (api.EPSSetDimensions)(
                eps.handle,
                int(nev, "eigenpairs")?,
                consts::PETSC_DEFAULT,
                consts::PETSC_DEFAULT,
            ),
        )?;
        s.check(
            "EPSSetTolerances",
            (api.EPSSetTolerances)(eps.handle, tol, int(max_restarts, "restarts")?),
        )?;
        s.check("EPSSetTarget", (api.EPSSetTarget)(eps.handle, sigma))?;
        s.check(
            "EPSSetWhichEigenpairs",
            (api.EPSSetWhichEigenpairs)(eps.handle, consts::EPS_TARGET_MAGNITUDE),
        )?;
        let mut st: Handle = std::ptr::null_mut();
        s.check("EPSGetST", (api.EPSGetST)(eps.handle, &mut st))?;
        s.check("STSetType", (api.STSetType)(st, cstr(b"sinvert\0")))?;
        let mut ksp: Handle = std::ptr::null_mut();
        s.check("STGetKSP", (api.STGetKSP)(st, &mut ksp))?;
        s.check("KSPSetType", (api.KSPSetType)(ksp, cstr(b"preonly\0")))?;
        let mut pc: Handle = std::ptr::null_mut();
        s.check("KSPGetPC", (api.KSPGetPC)(ksp, &mut pc))?;
        s.check("PCSetType", (api.PCSetType)(pc, cstr(b"cholesky\0")))?;
        s.check(
            "PCFactorSetMatSolverType",
            (api.PCFactorSetMatSolverType)(pc, cstr(b"mumps\0")),
        )?;
        // PETSC_OPTIONS (e.g. -eps_ncv, -st_pc_factor_mat_solver_type) may refine the set-up
        s.check("EPSSetFromOptions", (api.EPSSetFromOptions)(eps.handle))?;
        s.check("EPSSolve", (api.EPSSolve)(eps.handle))?;
    }
    let (mut nconv, mut its) = (0, 0);
    // SAFETY: eps is alive and solved.
    unsafe {
        s.check(
            "EPSGetConverged",
            (api.EPSGetConverged)(eps.handle, &mut nconv),
        )?;
        s.check(
            "EPSGetIterationNumber",
            (api.EPSGetIterationNumber)(eps.handle, &mut its),
        )?;
    }
    let solve_seconds = t.elapsed().as_secs_f64();
    let converged = nconv.max(0) as usize;
    if converged < nev {
        return Err(SlepcError::NotConverged {
            converged,
            wanted: nev,
            iterations: its.max(0) as usize,
        });
    }
    let t = Instant::now();
    let vectors = gather(s, &eps, &kmat, 3 * n, nev)?;
    Ok(SlepcRun {
        vectors,
        restarts: its.max(0) as usize,
        converged,
        ranks: s.size,
        matrix_seconds,
        solve_seconds,
        gather_seconds: t.elapsed().as_secs_f64(),
        libraries: s.libraries(),
    })
}

/// A PETSc AIJ matrix (3n × 3n, symmetric) from this rank's rows.
fn matrix<'s>(s: &'s Session, dofs: usize, rows: &CsrRows) -> Result<Owned<'s>, SlepcError> {
    let api = &s.libs.api;
    let local = rows.row_ptr.len() - 1;
    let mut a = Owned {
        handle: std::ptr::null_mut(),
        destroy: api.MatDestroy,
        _session: s,
    };
    // sizes were checked to fit PetscInt when the rows were built
    let (local, dofs) = (local as PetscInt, dofs as PetscInt);
    // SAFETY: the CSR arrays outlive the calls; PETSc copies them.
    unsafe {
        s.check("MatCreate", (api.MatCreate)(s.comm(), &mut a.handle))?;
        s.check(
            "MatSetSizes",
            (api.MatSetSizes)(a.handle, local, local, dofs, dofs),
        )?;
        s.check("MatSetType", (api.MatSetType)(a.handle, cstr(b"aij\0")))?;
        let (i, j, v) = (
            rows.row_ptr.as_ptr(),
            rows.cols.as_ptr(),
            rows.vals.as_ptr(),
        );
        // only the one matching the matrix's actual type (one rank: seq, else mpi) acts
        s.check(
            "MatSeqAIJSetPreallocationCSR",
            (api.MatSeqAIJSetPreallocationCSR)(a.handle, i, j, v),
        )?;
        s.check(
            "MatMPIAIJSetPreallocationCSR",
            (api.MatMPIAIJSetPreallocationCSR)(a.handle, i, j, v),
        )?;
        s.check(
            "MatAssemblyBegin",
            (api.MatAssemblyBegin)(a.handle, consts::MAT_FINAL_ASSEMBLY),
        )?;
        s.check(
            "MatAssemblyEnd",
            (api.MatAssemblyEnd)(a.handle, consts::MAT_FINAL_ASSEMBLY),
        )?;
        s.check(
            "MatSetOption",
            (api.MatSetOption)(a.handle, consts::MAT_SYMMETRIC, consts::PETSC_TRUE),
        )?;
    }
    Ok(a)
}

/// The first `nev` eigenvectors, each scattered to every rank (3n × nev).
fn gather(
    s: &Session,
    eps: &Owned,
    kmat: &Owned,
    dofs: usize,
    nev: usize,
) -> Result<Mat<f64>, SlepcError> {
    let api = &s.libs.api;
    let mut x = Owned {
        handle: std::ptr::null_mut(),
        destroy: api.VecDestroy,
        _session: s,
    };
    let mut all = Owned {
        handle: std::ptr::null_mut(),
        destroy: api.VecDestroy,
        _session: s,
    };
    let mut scatter = Owned {
        handle: std::ptr::null_mut(),
        destroy: api.VecScatterDestroy,
        _session: s,
    };
    let mut out = Mat::zeros(dofs, nev);
    // SAFETY: handles alive; the array read is `dofs` long (a sequential copy of the whole
    // vector on every rank) and released before the next scatter.
    unsafe {
        s.check(
            "MatCreateVecs",
            (api.MatCreateVecs)(kmat.handle, &mut x.handle, std::ptr::null_mut()),
        )?;
        s.check(
            "VecScatterCreateToAll",
            (api.VecScatterCreateToAll)(x.handle, &mut scatter.handle, &mut all.handle),
        )?;
        for j in 0..nev {
            let (mut re, mut im) = (0.0, 0.0);
            s.check(
                "EPSGetEigenpair",
                (api.EPSGetEigenpair)(
                    eps.handle,
                    j as PetscInt,
                    &mut re,
                    &mut im,
                    x.handle,
                    std::ptr::null_mut(),
                ),
            )?;
            let mode = (consts::INSERT_VALUES, consts::SCATTER_FORWARD);
            s.check(
                "VecScatterBegin",
                (api.VecScatterBegin)(scatter.handle, x.handle, all.handle, mode.0, mode.1),
            )?;
            s.check(
                "VecScatterEnd",
                (api.VecScatterEnd)(scatter.handle, x.handle, all.handle, mode.0, mode.1),
            )?;
            let mut p: *const f64 = std::ptr::null();
            s.check("VecGetArrayRead", (api.VecGetArrayRead)(all.handle, &mut p))?;
            let col = std::slice::from_raw_parts(p, dofs);
            for (i, &v) in col.iter().enumerate() {
                out[(i, j)] = v;
            }
            s.check(
                "VecRestoreArrayRead",
                (api.VecRestoreArrayRead)(all.handle, &mut p),
            )?;
        }
    }
    Ok(out)
}
