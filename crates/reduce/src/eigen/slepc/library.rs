//! Run-time binding of the PETSc and SLEPc C libraries (`dlopen`, no build-time dependency).
//!
//! Only the few C functions the shift-invert eigen solve needs are bound, by hand, with the
//! types of PETSc/SLEPc 3.18 as Debian builds them (`petsc-dev`/`slepc-dev`, real double scalars,
//! 32-bit `PetscInt`, Open MPI, where `MPI_Comm` is a pointer). Both facts are checked at load
//! time (`PetscDataTypeGetSize`), so another build is refused with a message, never misread.

use std::ffi::{c_char, c_int, c_void, CStr};

use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};

use super::SlepcError;

/// PETSc's error code (0 = success).
pub(crate) type Code = c_int;
/// `PetscInt` of the supported build (32-bit indices).
pub(crate) type PetscInt = i32;
/// An opaque PETSc object handle (`Mat`, `Vec`, `EPS`, `ST`, `KSP`, `PC`, `VecScatter`).
pub(crate) type Handle = *mut c_void;
/// Open MPI's `MPI_Comm` (a pointer to the communicator structure).
pub(crate) type Comm = *mut c_void;

/// The Debian packages that provide the libraries, named in every "not found" message.
pub const DEBIAN_PACKAGES: &str = "petsc-dev slepc-dev libmumps-dev openmpi-bin";

/// Library names tried in order (after `FLEXBODY_PETSC_LIB` / `FLEXBODY_SLEPC_LIB`).
const PETSC_NAMES: &[&str] = &["libpetsc_real.so.3.18", "libpetsc_real.so", "libpetsc.so"];
const SLEPC_NAMES: &[&str] = &["libslepc_real.so.3.18", "libslepc_real.so", "libslepc.so"];

macro_rules! api {
    ($( $lib:ident $name:ident : fn($($arg:ty),*) ; )*) => {
        /// The bound C functions (field = C name).
        #[allow(non_snake_case)]
        pub(crate) struct Api {
            $( pub(crate) $name: unsafe extern "C" fn($($arg),*) -> Code, )*
            /// `PETSC_COMM_WORLD` (address of the global).
            pub(crate) comm_world: *const Comm,
        }

        impl Api {
            fn bind(petsc: &Library, slepc: &Library) -> Result<Self, SlepcError> {
                // SAFETY: each symbol is a C function of the declared signature in PETSc/SLEPc
                // 3.18 (checked against the installed headers); the libraries outlive `Api`
                // because `Libraries` owns both.
                unsafe {
                    Ok(Self {
                        $( $name: {
                            let lib = if stringify!($lib) == "slepc" { slepc } else { petsc };
                            *lib.get(concat!(stringify!($name), "\0").as_bytes()).map_err(|e| {
                                SlepcError::Symbol { name: stringify!($name), detail: e.to_string() }
                            })?
                        }, )*
                        comm_world: *petsc.get::<*const Comm>(b"PETSC_COMM_WORLD\0").map_err(|e| {
                            SlepcError::Symbol { name: "PETSC_COMM_WORLD", detail: e.to_string() }
                        })?,
                    })
                }
            }
        }
    };
}

api! {
    slepc SlepcInitializeNoArguments: fn();
    slepc SlepcFinalize: fn();
    petsc PetscDataTypeGetSize: fn(c_int, *mut usize);
    petsc PetscErrorMessage: fn(c_int, *mut *const c_char, *mut *mut c_char);
    petsc MPI_Comm_rank: fn(Comm, *mut c_int);
    petsc MPI_Comm_size: fn(Comm, *mut c_int);
    petsc MatCreate: fn(Comm, *mut Handle);
    petsc MatSetSizes: fn(Handle, PetscInt, PetscInt, PetscInt, PetscInt);
    petsc MatSetType: fn(Handle, *const c_char);
    petsc MatSeqAIJSetPreallocationCSR: fn(Handle, *const PetscInt, *const PetscInt, *const f64);
    petsc MatMPIAIJSetPreallocationCSR: fn(Handle, *const PetscInt, *const PetscInt, *const f64);
    petsc MatSetOption: fn(Handle, c_int, c_int);
    petsc MatAssemblyBegin: fn(Handle, c_int);
    petsc MatAssemblyEnd: fn(Handle, c_int);
    petsc MatCreateVecs: fn(Handle, *mut Handle, *mut Handle);
    petsc MatDestroy: fn(*mut Handle);
    petsc VecDestroy: fn(*mut Handle);
    petsc VecScatterCreateToAll: fn(Handle, *mut Handle, *mut Handle);
    petsc VecScatterBegin: fn(Handle, Handle, Handle, c_int, c_int);
    petsc VecScatterEnd: fn(Handle, Handle, Handle, c_int, c_int);
    petsc VecScatterDestroy: fn(*mut Handle);
    petsc VecGetArrayRead: fn(Handle, *mut *const f64);
    petsc VecRestoreArrayRead: fn(Handle, *mut *const f64);
    petsc KSPSetType: fn(Handle, *const c_char);
    petsc KSPGetPC: fn(Handle, *mut Handle);
    petsc PCSetType: fn(Handle, *const c_char);
    petsc PCFactorSetMatSolverType: fn(Handle, *const c_char);
    slepc EPSCreate: fn(Comm, *mut Handle);
    slepc EPSSetOperators: fn(Handle, Handle, Handle);
    slepc EPSSetProblemType: fn(Handle, c_int);
    slepc EPSSetType: fn(Handle, *const c_char);
    slepc EPSSetDimensions: fn(Handle, PetscInt, PetscInt, PetscInt);
    slepc EPSSetTolerances: fn(Handle, f64, PetscInt);
    slepc EPSSetTarget: fn(Handle, f64);
    slepc EPSSetWhichEigenpairs: fn(Handle, c_int);
    slepc EPSGetST: fn(Handle, *mut Handle);
    slepc STSetType: fn(Handle, *const c_char);
    slepc STGetKSP: fn(Handle, *mut Handle);
    slepc EPSSetFromOptions: fn(Handle);
    slepc EPSSolve: fn(Handle);
    slepc EPSGetConverged: fn(Handle, *mut PetscInt);
    slepc EPSGetIterationNumber: fn(Handle, *mut PetscInt);
    slepc EPSGetEigenpair: fn(Handle, PetscInt, *mut f64, *mut f64, Handle, Handle);
    slepc EPSDestroy: fn(*mut Handle);
}

/// PETSc enum values used (petscmat.h, petscvec.h, slepceps.h of 3.18).
pub(crate) mod consts {
    use std::ffi::c_int;
    /// `MAT_FINAL_ASSEMBLY`.
    pub const MAT_FINAL_ASSEMBLY: c_int = 0;
    /// `MAT_SYMMETRIC` (a `MatOption`).
    pub const MAT_SYMMETRIC: c_int = 1;
    /// `PETSC_TRUE`.
    pub const PETSC_TRUE: c_int = 1;
    /// `INSERT_VALUES`.
    pub const INSERT_VALUES: c_int = 1;
    /// `SCATTER_FORWARD`.
    pub const SCATTER_FORWARD: c_int = 0;
    /// `EPS_GHEP`: generalized Hermitian problem, B positive definite.
    pub const EPS_GHEP: c_int = 2;
    /// `EPS_TARGET_MAGNITUDE`: eigenvalues closest to the target.
    pub const EPS_TARGET_MAGNITUDE: c_int = 7;
    /// `PETSC_DEFAULT`.
    pub const PETSC_DEFAULT: i32 = -2;
    /// `PETSC_DOUBLE` and `PETSC_INT` of `PetscDataType`.
    pub const PETSC_DOUBLE: c_int = 1;
    /// See [`PETSC_DOUBLE`].
    pub const PETSC_INT: c_int = 16;
}

/// The loaded libraries and their bound functions.
pub(crate) struct Libraries {
    pub(crate) api: Api,
    /// Paths or names that were opened, for messages and the summary.
    pub(crate) opened: [String; 2],
    _petsc: Library,
    _slepc: Library,
}

// SAFETY: the function pointers and the address of PETSC_COMM_WORLD are plain addresses; the
// libraries are only called from the thread that runs the solve (a Mutex serialises sessions).
unsafe impl Send for Libraries {}
unsafe impl Sync for Libraries {}

impl Libraries {
    /// Opens libpetsc then libslepc (both `RTLD_GLOBAL`, so that Open MPI's plugins find the
    /// MPI symbols) and binds the functions.
    pub(crate) fn open() -> Result<Self, SlepcError> {
        let (petsc, petsc_name) = open_first("FLEXBODY_PETSC_LIB", PETSC_NAMES)?;
        let (slepc, slepc_name) = open_first("FLEXBODY_SLEPC_LIB", SLEPC_NAMES)?;
        let api = Api::bind(&petsc, &slepc)?;
        Ok(Self {
            api,
            opened: [petsc_name, slepc_name],
            _petsc: petsc,
            _slepc: slepc,
        })
    }

    /// PETSc's text for an error code.
    pub(crate) fn message(&self, code: Code) -> String {
        let mut text: *const c_char = std::ptr::null();
        // SAFETY: PetscErrorMessage writes a pointer to a static string (or leaves it null).
        let rc = unsafe { (self.api.PetscErrorMessage)(code, &mut text, std::ptr::null_mut()) };
        if rc != 0 || text.is_null() {
            return format!("PETSc error {code}");
        }
        // SAFETY: non-null, NUL-terminated static text owned by PETSc.
        unsafe { CStr::from_ptr(text) }
            .to_string_lossy()
            .into_owned()
    }

    /// Refuses a PETSc build whose scalar is not a real double or whose `PetscInt` is not 32-bit.
    pub(crate) fn check_types(&self) -> Result<(), SlepcError> {
        let size = |t| {
            let mut s = 0usize;
            // SAFETY: PetscDataTypeGetSize only writes the size; callable before initialisation.
            let rc = unsafe { (self.api.PetscDataTypeGetSize)(t, &mut s) };
            (rc == 0).then_some(s)
        };
        let int = size(consts::PETSC_INT);
        if int != Some(std::mem::size_of::<PetscInt>()) {
            return Err(SlepcError::Build(format!(
                "{} has PetscInt of {int:?} bytes; flexbody binds the 32-bit-index build (Debian's petsc-dev, not petsc64-dev)",
                self.opened[0]
            )));
        }
        if size(consts::PETSC_DOUBLE) != Some(8) {
            return Err(SlepcError::Build(format!(
                "{} does not have 8-byte doubles",
                self.opened[0]
            )));
        }
        Ok(())
    }
}

fn open_first(env: &str, names: &[&str]) -> Result<(Library, String), SlepcError> {
    let mut tried = Vec::new();
    let from_env = std::env::var(env).ok().filter(|s| !s.is_empty());
    let candidates: Vec<String> = match &from_env {
        Some(path) => vec![path.clone()],
        None => names.iter().map(|s| s.to_string()).collect(),
    };
    for name in candidates {
        // SAFETY: opening a shared library runs its initialisers; PETSc's and SLEPc's only
        // register their classes.
        match unsafe { Library::open(Some(&name), RTLD_NOW | RTLD_GLOBAL) } {
            Ok(lib) => return Ok((lib, name)),
            Err(e) => tried.push(format!("{name} ({e})")),
        }
    }
    Err(SlepcError::NotInstalled {
        tried: tried.join("; "),
        variable: env.to_string(),
    })
}
