//! Optional SLEPc/PETSc/MPI engine of the eigen solve (`reduce --engine slepc`,
//! docs/theory.md §13.10).
//!
//! SLEPc's Krylov–Schur on the shift-inverted pencil `(K̄ − σM̄)⁻¹M̄`, with the same shift σ and
//! tolerance as the built-in solver and a distributed Cholesky factor of `K̄ − σM̄` by MUMPS.
//! PETSc and SLEPc are opened at run time ([`library`]): flexbody builds and runs without them,
//! and `--engine slepc` without them fails with a message naming the Debian packages.
//!
//! Under `mpiexec -n N reduce … --engine slepc` every rank runs the same program: each reads the
//! mesh and assembles K̄ and M_s (cheap next to the factorisation), hands PETSc only its own block
//! of rows ([`rows`]), and receives the converged eigenvectors in full. The Rayleigh–Ritz clean-up,
//! the rigid-mode and cluster checks are then the built-in ones, so the body file is the same as
//! with the built-in engine to round-off; only rank 0 writes files.

pub(crate) mod library;
pub(crate) mod rows;
mod solve;

use std::sync::{Mutex, OnceLock};

pub use library::DEBIAN_PACKAGES;
pub(crate) use solve::shift_invert_vectors;

/// Why the SLEPc engine cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SlepcError {
    /// libpetsc or libslepc could not be opened.
    #[error("--engine slepc needs the PETSc and SLEPc libraries, which were not found (tried {tried}): install the Debian packages with `apt-get install {pkgs}`, or set {variable} to the library's path; or leave out --engine slepc to use the built-in solver", pkgs = DEBIAN_PACKAGES)]
    NotInstalled {
        /// Names tried, each with the loader's reason.
        tried: String,
        /// The environment variable that overrides the search.
        variable: String,
    },
    /// A needed function is missing from the library (another PETSc/SLEPc version).
    #[error("the PETSc/SLEPc library lacks {name} ({detail}); flexbody binds PETSc/SLEPc 3.18 or later as Debian packages them ({})", DEBIAN_PACKAGES)]
    Symbol {
        /// C name of the function.
        name: &'static str,
        /// The loader's message.
        detail: String,
    },
    /// The library is of a build flexbody does not bind.
    #[error("unsupported PETSc build: {0}")]
    Build(String),
    /// A PETSc/SLEPc call returned an error code.
    #[error("{function} failed: {message} (PETSc error {code}; PETSc printed the details above)")]
    Call {
        /// C function.
        function: &'static str,
        /// PETSc error code.
        code: i32,
        /// PETSc's text for it.
        message: String,
    },
    /// The problem does not fit PETSc's 32-bit indices.
    #[error("{what} = {value} does not fit the 32-bit PetscInt of this PETSc build; use the built-in solver (leave out --engine slepc)")]
    IndexOverflow {
        /// Which count.
        what: &'static str,
        /// Its value.
        value: usize,
    },
    /// SLEPc stopped with fewer converged pairs than wanted.
    #[error("SLEPc converged {converged} of {wanted} eigenpairs in {iterations} restarts (raise the restart limit, loosen --tol, or set PETSC_OPTIONS=\"-eps_max_it N\")")]
    NotConverged {
        /// Converged pairs.
        converged: usize,
        /// Wanted pairs.
        wanted: usize,
        /// Restarts done.
        iterations: usize,
    },
    /// PETSc was finalised already in this process.
    #[error("the SLEPc engine was already shut down in this process (MPI cannot be started twice); run reduce again")]
    Finalised,
}

/// An initialised PETSc/SLEPc (and MPI) in this process.
pub struct Session {
    libs: library::Libraries,
    rank: usize,
    size: usize,
}

impl Session {
    /// This process's MPI rank in `PETSC_COMM_WORLD` (0 without mpiexec).
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// Number of MPI ranks (1 without mpiexec).
    pub fn size(&self) -> usize {
        self.size
    }

    /// The library files opened, `petsc, slepc`.
    pub fn libraries(&self) -> String {
        self.libs.opened.join(", ")
    }

    /// `PETSC_COMM_WORLD`.
    fn comm(&self) -> library::Comm {
        // SAFETY: the global is set by PetscInitialize, which `start` ran.
        unsafe { *self.libs.api.comm_world }
    }

    /// Turns a PETSc error code into [`SlepcError::Call`].
    fn check(&self, function: &'static str, code: library::Code) -> Result<(), SlepcError> {
        if code == 0 {
            Ok(())
        } else {
            Err(SlepcError::Call {
                function,
                code,
                message: self.libs.message(code),
            })
        }
    }
}

enum State {
    Running(&'static Session),
    Finalised,
}

static STATE: OnceLock<Mutex<Option<State>>> = OnceLock::new();

/// The process's PETSc/SLEPc session, started (libraries opened, `SlepcInitialize`, which starts
/// MPI) on first use. Reads PETSc options from the `PETSC_OPTIONS` environment variable.
pub fn session() -> Result<&'static Session, SlepcError> {
    let mut state = STATE
        .get_or_init(|| Mutex::new(None))
        .lock()
        .unwrap_or_else(|p| p.into_inner());
    match &*state {
        Some(State::Running(s)) => return Ok(s),
        Some(State::Finalised) => return Err(SlepcError::Finalised),
        None => {}
    }
    let libs = library::Libraries::open()?;
    libs.check_types()?;
    let mut s = Session {
        libs,
        rank: 0,
        size: 1,
    };
    // SAFETY: first and only initialisation in this process (guarded by STATE).
    let rc = unsafe { (s.libs.api.SlepcInitializeNoArguments)() };
    s.check("SlepcInitializeNoArguments", rc)?;
    let (mut rank, mut size) = (0, 1);
    // SAFETY: MPI is initialised; the communicator is PETSc's world.
    unsafe {
        s.check(
            "MPI_Comm_rank",
            (s.libs.api.MPI_Comm_rank)(s.comm(), &mut rank),
        )?;
        s.check(
            "MPI_Comm_size",
            (s.libs.api.MPI_Comm_size)(s.comm(), &mut size),
        )?;
    }
    s.rank = rank.max(0) as usize;
    s.size = size.max(1) as usize;
    let leaked: &'static Session = Box::leak(Box::new(s));
    *state = Some(State::Running(leaked));
    Ok(leaked)
}

/// Opens the PETSc and SLEPc libraries and checks their build without starting them (no MPI);
/// returns the library files found. For tests and diagnostics.
pub fn probe() -> Result<String, SlepcError> {
    let libs = library::Libraries::open()?;
    libs.check_types()?;
    Ok(libs.opened.join(", "))
}

/// Ends the session (`SlepcFinalize`, which ends MPI) if one is running; call once before the
/// process exits. Later calls and later [`session`] calls do nothing / fail with
/// [`SlepcError::Finalised`].
pub fn finalize() -> Result<(), SlepcError> {
    let Some(lock) = STATE.get() else {
        return Ok(());
    };
    let mut state = lock.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(State::Running(s)) = *state {
        // SAFETY: initialised and not yet finalised; no PETSc object is alive (each solve
        // destroys its objects).
        let rc = unsafe { (s.libs.api.SlepcFinalize)() };
        *state = Some(State::Finalised);
        return s.check("SlepcFinalize", rc);
    }
    Ok(())
}
