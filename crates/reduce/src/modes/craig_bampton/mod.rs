//! Craig–Bampton (Hurty) basis with RBE2 (rigid) and RBE3 (averaging) interfaces, in any mix,
//! orthonormalised by the small reduced eigenproblem (docs/theory.md §13.2, §4.2, §13.6).
//!
//! Every interface B has six coordinates (translations x, y, z, then rotations about x, y, z, the
//! NGSolve-variant sign `e_a × (x̄_j − p_B)`):
//! * **RBE2**: the nodes follow the rigid motion `T_B` of the reference point `p_B`;
//! * **RBE3**: the weighted least-squares rigid fit of the node motion equals the coordinates
//!   (rows `w_j [I; J⁻¹ Skew(x̄_j − p_B)]`, see [`rbe3`]); the nodes stay free otherwise.
//!
//! Static (constraint) modes: unit value of one coordinate, every other interface coordinate
//! held at zero, `K̄u + Cᵀλ = 0` elsewhere. With RBE2 interfaces only, `[T_all; −K_ii⁻¹K_ib T_all]`
//! ([`rbe2`]); with an RBE3 interface the saddle point is solved by the sparse Cholesky of
//! `K_rr` plus a 6-per-RBE3-interface Schur complement ([`constrained`]; a 3-2-1 support and the
//! rigid modes close the system of a body with RBE3 interfaces only). Normal modes: the
//! fixed-interface modes — RBE2 nodes clamped, RBE3 weighted mean motions zero — by shift-invert
//! at σ = 0 on the same factor of `K_ii` ([`crate::eigen::clamped_modes_and_solves`], RBE2
//! only) or by block Lanczos on the same factorised saddle point ([`lanczos`], sparse
//! throughout, never densified at 3n): one factorisation per basis (docs/theory.md §13.17). By default
//! interface 0's six static modes are left out, which attaches the body frame to interface 0's
//! (rigid or mean) motion (docs/theory.md §4.2); [`CbOptions::keep_all_static`] keeps them all.
//!
//! Orthonormalisation: with `G = ΨᵀM̄Ψ` and `D = diag(G)^{-1/2}`, the normalised Gram `DGD` is
//! eigen-decomposed and directions with eigenvalue `≤ dependence_tol · max` are dropped
//! (numerically dependent columns); on the rest `(ΨᵀK̄Ψ) V = (ΨᵀM̄Ψ) V Λ` is solved and
//! `Ψ ← ΨV`, so `ΨᵀM̄Ψ = I`, `ΨᵀK̄Ψ = Λ` and every column has a frequency. When all static modes
//! are kept, exactly six eigenvalues must be rigid (at the round-off of their own reduced Rayleigh
//! quotient, rule of [`crate::eigen::rigid`]); they are removed from the basis and returned
//! separately. Otherwise none may be (a rigid column means a mechanism or a disconnected part).
//!
//! Mode table: after orthonormalisation every column mixes static and normal modes; its table row
//! names the *dominant* original column (the largest M̄-norm share
//! `(V_kj)² G_kk / Σ_l (V_lj)² G_ll`, a share, not an exact decomposition, since the original
//! columns are not M̄-orthogonal). [`CbBasis`] also keeps what the body file stores in
//! `/modes/craig_bampton` (docs/theory.md §13.6): the raw columns' origins, the coefficients V with
//! `Ψ = Ψ_raw V` (the static rows are the interface coordinates of each column), the full share
//! matrix, and the fixed-interface modes' residuals against the constrained problem (docs/theory.md §13.2,
//! [`fixed_interface_residuals`]).

mod constrained;
mod lanczos;
mod rbe2;
mod rbe3;
mod residual;

pub use residual::fixed_interface_residuals;

use faer::Mat;

use crate::assembly::FeMatrices;
use faer::MatRef;

use crate::eigen::{
    clamped_modes, clamped_modes_and_solves, rigid, EigenEngine, EigenError, EigenOptions,
    EigenPhase, EigenProgress, EigenStats, FactorPrecision, ProgressFn,
};
use crate::interface::{check_disjoint, Interface, InterfaceError, InterfaceKind};
use crate::reduced::{apply_mass, apply_stiffness, symmetrise, tall_gram, tall_times_small};

use super::orthonormal::{
    dominant, orthonormalise, orthonormalise_gram, participation, ZeroColumn,
};

/// Kind recorded in the mode table for every column of a Craig–Bampton basis.
pub const KIND: &str = "craig-bampton";

/// Names of the six interface coordinates, in column order.
pub const INTERFACE_DOFS: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// Options of [`craig_bampton`].
#[derive(Clone, Copy)]
pub struct CbOptions<'a> {
    /// Keep the static modes of every interface (Buckens frame after removing the six rigid
    /// modes) instead of leaving out interface 0's (frame attached to interface 0). Default false.
    pub keep_all_static: bool,
    /// Convergence tolerance of the fixed-interface eigensolver (see [`EigenOptions::tol`]).
    pub tol: f64,
    /// Threads for the eigensolver (0 = rayon's pool size).
    pub threads: usize,
    /// Relative eigenvalue of the normalised Gram below which a direction counts as dependent
    /// and is dropped. Default 1e-12.
    pub dependence_tol: f64,
    /// Rigid-mode threshold (see [`crate::eigen::rigid`]). Default 1e-6.
    pub rigid_tol: f64,
    /// Engine of the fixed-interface eigen solve of RBE2 interfaces (clamped nodes); RBE3
    /// interfaces have no SLEPc path and refuse [`EigenEngine::Slepc`]. The static (interior)
    /// solves are always built-in (with SLEPc: on the built-in factor of `K_ii`, and SLEPc's
    /// MUMPS factorises again for its iteration).
    pub engine: EigenEngine,
    /// Precision of the one stored factor of `K_ii` (RBE2 interfaces; see
    /// [`EigenOptions::factor_precision`]), used by the static-mode solves and the
    /// fixed-interface eigen solve, each solve refined to double precision with a single one.
    /// The RBE3 Lanczos refuses single precision ([`CbError::SingleFactorRbe3`]).
    pub factor_precision: FactorPrecision,
    /// Progress callback: the phases of the fixed-interface eigen solve with
    /// [`EigenPhase::StaticSolves`] between its factor and its iteration (RBE2; with RBE3 the
    /// static solves come first), then [`EigenPhase::Orthonormalising`].
    pub progress: Option<ProgressFn<'a>>,
}

impl std::fmt::Debug for CbOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CbOptions")
            .field("keep_all_static", &self.keep_all_static)
            .field("tol", &self.tol)
            .field("threads", &self.threads)
            .field("dependence_tol", &self.dependence_tol)
            .field("rigid_tol", &self.rigid_tol)
            .field("engine", &self.engine)
            .field("factor_precision", &self.factor_precision)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

impl Default for CbOptions<'_> {
    fn default() -> Self {
        Self {
            keep_all_static: false,
            tol: 1e-12,
            threads: 0,
            dependence_tol: 1e-12,
            rigid_tol: 1e-6,
            engine: EigenEngine::BuiltIn,
            factor_precision: FactorPrecision::Double,
            progress: None,
        }
    }
}

/// Where a column of the original (not yet orthonormalised) Craig–Bampton basis comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CbOrigin {
    /// Static mode of interface `interface` (index into the interface list) for coordinate `dof`
    /// (0..6, see [`INTERFACE_DOFS`]).
    Static {
        /// Interface index.
        interface: usize,
        /// Interface coordinate 0..6 (ux uy uz rx ry rz).
        dof: usize,
    },
    /// Fixed-interface normal mode number `index` (0-based, ascending frequency).
    Normal {
        /// Mode number.
        index: usize,
    },
}

/// One row of the mode table of a Craig–Bampton basis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CbColumn {
    /// Dominant original column.
    pub origin: CbOrigin,
    /// M̄-norm share of the dominant original column (0..1].
    pub share: f64,
    /// Frequency of the orthonormalised column (Hz).
    pub frequency_hz: f64,
}

/// A Craig–Bampton basis.
#[derive(Debug, Clone)]
pub struct CbBasis {
    /// Statistics of the fixed-interface eigen solve when it ran through [`clamped_modes`]
    /// (RBE2 interfaces only; `None` for the RBE3 Lanczos or without normal modes).
    pub eigen_stats: Option<EigenStats>,
    /// Ψ (3n × m), M̄-orthonormal, columns ordered by ascending eigenvalue; rigid modes removed.
    pub vectors: Mat<f64>,
    /// λ = ω² of each column (rad²/s²): `ΨᵀK̄Ψ = diag(λ)`.
    pub eigenvalues: Vec<f64>,
    /// ‖K̄ψ − λM̄ψ‖ / ‖K̄ψ‖ of each column against the full (free) FE problem: not small, the
    /// columns solve the reduced problem only.
    pub residuals: Vec<f64>,
    /// ΨᵀM̄Ψ of the stored columns (m × m, symmetrised; I up to round-off), formed as
    /// `Ψᵀ((M̄Ψ_raw)V)` from the product of the raw columns.
    pub reduced_mass: Mat<f64>,
    /// ΨᵀK̄Ψ of the stored columns (m × m, rad²/s², symmetrised; diag(λ) up to round-off),
    /// formed as `Ψᵀ((K̄Ψ_raw)V)`.
    pub reduced_stiffness: Mat<f64>,
    /// Mode table, one row per column.
    pub table: Vec<CbColumn>,
    /// Condition number of the normalised Gram `D ΨᵀM̄Ψ D` of the original columns (∞ if singular).
    pub cond_before: f64,
    /// Number of numerically dependent directions dropped.
    pub removed_dependent: usize,
    /// Eigenvalues of the removed rigid modes (≈ 0; only with `keep_all_static`).
    pub rigid_eigenvalues: Vec<f64>,
    /// The removed rigid modes (3n × 6, M̄-orthonormal; 3n × 0 unless `keep_all_static`).
    pub rigid_vectors: Mat<f64>,
    /// Fixed-interface eigenvalues λ (rad²/s²) of the normal modes used.
    pub normal_eigenvalues: Vec<f64>,
    /// ‖P(K̄φ − λM̄φ)‖ / ‖P K̄φ‖ of each fixed-interface normal mode against the constrained
    /// problem ([`fixed_interface_residuals`]).
    pub normal_residuals: Vec<f64>,
    /// Static modes used (6 per interface, minus 6 unless `keep_all_static`).
    pub n_static: usize,
    /// Origin of every raw column Ψ_raw (m0 = static modes, then the normal modes ascending).
    pub raw_origins: Vec<CbOrigin>,
    /// V (m0 × m): `vectors = Ψ_raw V`. The row of a static mode (B, c) gives interface B's
    /// coordinate c per unit modal coordinate of each column (other interface coordinates of a
    /// static mode and all of a normal mode are zero).
    pub coefficients: Mat<f64>,
    /// M̄-norm share of raw column k in column j (m0 × m, columns sum to 1), see
    /// [`participation`].
    pub participation: Mat<f64>,
}

impl CbBasis {
    /// Frequencies f = √λ / 2π (Hz) of the columns.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues.iter().map(|&l| hz(l)).collect()
    }
}

fn hz(l: f64) -> f64 {
    l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// Errors of the Craig–Bampton computation.
#[derive(Debug, thiserror::Error)]
pub enum CbError {
    /// No interface given.
    #[error("Craig–Bampton needs at least one interface (--interface NAME)")]
    NoInterface,
    /// Interface problem (overlap, …).
    #[error(transparent)]
    Interface(#[from] InterfaceError),
    /// An interface references a node outside the mesh, or has no node.
    #[error("interface `{name}`: {what}")]
    BadInterface {
        /// Interface name.
        name: String,
        /// What is wrong.
        what: String,
    },
    /// Shapes of matrices and coordinates disagree.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// An RBE3 node set cannot define six independent mean motions (collinear nodes, …).
    #[error("RBE3 interface `{name}`: {what}")]
    DegenerateInterface {
        /// Interface name(s).
        name: String,
        /// What is wrong and what to do.
        what: String,
    },
    /// The fixed-interface Lanczos iteration (RBE3) did not converge within its basis limit.
    #[error("fixed-interface normal modes (RBE3): {wanted} modes not converged with a Krylov basis of {basis} vectors; ask for fewer modes or loosen the tolerance")]
    NotConverged {
        /// Modes wanted.
        wanted: usize,
        /// Krylov basis size reached.
        basis: usize,
    },
    /// The Krylov basis became dependent before convergence.
    #[error("fixed-interface normal modes (RBE3): Krylov breakdown (the constrained problem has fewer independent DOFs than asked for); ask for fewer modes")]
    KrylovBreakdown,
    /// `--engine slepc` with RBE3 interfaces, whose constrained fixed-interface problem only the
    /// built-in Lanczos solves.
    #[error("--engine slepc solves the fixed-interface modes with the interface nodes clamped (RBE2); interface(s) {names} are RBE3, whose mean-motion constraints only the built-in solver handles: drop --engine slepc, or give them as NAME:rbe2")]
    EngineRbe3 {
        /// Names of the RBE3 interfaces.
        names: String,
    },
    /// `--factor-precision single` with RBE3 interfaces, whose fixed-interface Lanczos has
    /// only a double-precision factor.
    #[error("--factor-precision single applies to the fixed-interface eigen solve with the interface nodes clamped (RBE2); interface(s) {names} are RBE3, whose constrained Lanczos solve has only a double-precision factor: drop --factor-precision single, or give them as NAME:rbe2")]
    SingleFactorRbe3 {
        /// Names of the RBE3 interfaces.
        names: String,
    },
    /// `K_ii` is not positive definite.
    #[error("the interior stiffness K_ii is not positive definite ({0}); the interfaces do not hold the body (check the mesh for disconnected parts)")]
    InteriorNotPositiveDefinite(String),
    /// The fixed-interface eigensolve failed.
    #[error("fixed-interface normal modes: {0}")]
    Eigen(#[from] EigenError),
    /// The basis would be empty.
    #[error("the Craig–Bampton basis is empty: interface 0's static modes are left out and no normal modes were asked for (add --modes N, another interface, or keep all static modes)")]
    EmptyBasis,
    /// The number of rigid modes in the orthonormalised basis is not what the frame choice implies.
    #[error("{found} rigid (zero-frequency) column(s) in the Craig–Bampton basis where {expected} were expected: the mesh has disconnected parts or a mechanism")]
    RigidCount {
        /// Rigid columns found.
        found: usize,
        /// Expected: 6 with all static modes kept, else 0.
        expected: usize,
    },
}

/// The Craig–Bampton basis of `fe` with the given RBE2/RBE3 interfaces and `n_normal` fixed-interface
/// normal modes, orthonormalised (see the module documentation). `nodes` are the reference
/// coordinates x̄ (m), one per mesh node.
///
/// One factorisation serves the static modes and the fixed-interface modes
/// (docs/theory.md §13.17): with RBE2 interfaces only, the factor of `K_ii` of the eigen solve
/// ([`clamped_modes_and_solves`]); with an RBE3 interface, one saddle-point factorisation
/// ([`constrained`]). After the solve `K̄Ψ` and `M̄Ψ` of the raw columns are formed once, for the
/// fixed-interface residuals, the orthonormalisation and the full-problem residuals of the
/// stored columns ([`CbBasis::residuals`]).
pub fn craig_bampton(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<CbBasis, CbError> {
    if n_normal > 0 {
        // refused before any work (the same check guards fixed_interface_modes)
        refuse_for_rbe3(interfaces, opts)?;
    }
    let boundary = validate(fe, nodes, interfaces)?;
    let mut origins = static_origins(interfaces, !opts.keep_all_static);
    let n_static = origins.len();
    if n_static + n_normal == 0 {
        return Err(CbError::EmptyBasis);
    }
    let raw = if has_rbe3(interfaces) {
        rbe3_columns(fe, nodes, interfaces, &origins, n_normal, opts)?
    } else {
        rbe2_columns(fe, nodes, interfaces, &boundary, &origins, n_normal, opts)?
    };
    if let Some(cb) = opts.progress {
        cb(EigenProgress {
            phase: EigenPhase::Orthonormalising,
            iteration: 0,
            converged: 0,
            wanted: 0,
        });
    }
    let RawColumns {
        psi_s,
        phi,
        normal_eigenvalues,
        eigen_stats,
    } = raw;
    origins.extend((0..phi.ncols()).map(|index| CbOrigin::Normal { index }));
    let m0 = n_static + phi.ncols();
    let psi = Mat::from_fn(psi_s.nrows(), m0, |r, c| {
        if c < n_static {
            psi_s[(r, c)]
        } else {
            phi[(r, c - n_static)]
        }
    });
    drop((psi_s, phi));
    // one K̄ and one M̄ product of the raw columns for everything below
    let kpsi = apply_stiffness(&fe.stiffness, psi.as_ref());
    let mpsi = apply_mass(&fe.mass_scalar, psi.as_ref());
    let normal_residuals = residual::residuals_of_products(
        nodes,
        interfaces,
        kpsi.as_ref().subcols(n_static, m0 - n_static),
        mpsi.as_ref().subcols(n_static, m0 - n_static),
        &normal_eigenvalues,
    )?;
    let g = symmetrise(tall_gram(psi.as_ref(), mpsi.as_ref()));
    let kr = symmetrise(tall_gram(psi.as_ref(), kpsi.as_ref()));
    let o = orthonormalise_gram(&g, &kr, opts.dependence_tol).map_err(zero_column)?;

    // rigid columns: eigenvalues at the round-off of their own reduced Rayleigh quotient
    let bounds = rigid::reduced_bounds(
        &rigid::abs_gram(&fe.stiffness, psi.as_ref()),
        o.coefficients.as_ref(),
        &o.eigenvalues,
    );
    let found = rigid::count_zero_modes(&o.eigenvalues, &bounds, opts.rigid_tol);
    let expected = if opts.keep_all_static { 6 } else { 0 };
    if found != expected {
        return Err(CbError::RigidCount { found, expected });
    }
    let m = o.eigenvalues.len() - found;
    let coefficients = o.coefficients.as_ref().subcols(found, m).to_owned();
    let vectors = tall_times_small(psi.as_ref(), coefficients.as_ref());
    let rigid_vectors = tall_times_small(psi.as_ref(), o.coefficients.as_ref().subcols(0, found));
    let eigenvalues = o.eigenvalues[found..].to_vec();
    // K̄(ΨV) = (K̄Ψ)V, M̄(ΨV) = (M̄Ψ)V: no further sparse products for the residuals and the
    // reduced matrices of the stored columns
    let kv = tall_times_small(kpsi.as_ref(), coefficients.as_ref());
    drop(kpsi);
    let mv = tall_times_small(mpsi.as_ref(), coefficients.as_ref());
    drop(mpsi);
    let residuals = column_residuals(kv.as_ref(), mv.as_ref(), &eigenvalues);
    let reduced_mass = symmetrise(tall_gram(vectors.as_ref(), mv.as_ref()));
    let reduced_stiffness = symmetrise(tall_gram(vectors.as_ref(), kv.as_ref()));
    let table = (found..o.eigenvalues.len())
        .map(|j| {
            let (k, share) = dominant(&o.coefficients, &o.gram_diag, j);
            CbColumn {
                origin: origins[k],
                share,
                frequency_hz: hz(o.eigenvalues[j]),
            }
        })
        .collect();
    Ok(CbBasis {
        eigen_stats,
        vectors,
        eigenvalues,
        residuals,
        reduced_mass,
        reduced_stiffness,
        table,
        cond_before: o.cond_before,
        removed_dependent: o.removed,
        rigid_eigenvalues: o.eigenvalues[..found].to_vec(),
        rigid_vectors,
        normal_eigenvalues,
        normal_residuals,
        n_static,
        participation: participation(&coefficients, &o.gram_diag),
        coefficients,
        raw_origins: origins,
    })
}

/// `‖K̄ψ − λM̄ψ‖ / ‖K̄ψ‖` per column from the products `kv = K̄Ψ`, `mv = M̄Ψ` (3n × m).
fn column_residuals(kv: MatRef<'_, f64>, mv: MatRef<'_, f64>, lambda: &[f64]) -> Vec<f64> {
    (0..kv.ncols())
        .map(|j| {
            let (mut r2, mut k2) = (0.0, 0.0);
            for i in 0..kv.nrows() {
                let r = kv[(i, j)] - lambda[j] * mv[(i, j)];
                r2 += r * r;
                k2 += kv[(i, j)] * kv[(i, j)];
            }
            if k2 > 0.0 {
                (r2 / k2).sqrt()
            } else {
                r2.sqrt()
            }
        })
        .collect()
}

/// The raw columns of a Craig–Bampton basis before orthonormalisation.
struct RawColumns {
    /// Static modes (3n × n_static).
    psi_s: Mat<f64>,
    /// Fixed-interface normal modes (3n × k, M̄-orthonormal, ascending).
    phi: Mat<f64>,
    /// Their eigenvalues λ (rad²/s²).
    normal_eigenvalues: Vec<f64>,
    /// Statistics of the eigen solve ([`clamped_modes_and_solves`], RBE2 only).
    eigen_stats: Option<EigenStats>,
}

/// Origins of the static columns: six per interface, interface 0's left out with `skip_first`.
fn static_origins(interfaces: &[Interface], skip_first: bool) -> Vec<CbOrigin> {
    (usize::from(skip_first)..interfaces.len())
        .flat_map(|k| (0..6).map(move |dof| CbOrigin::Static { interface: k, dof }))
        .collect()
}

/// RBE2 interfaces only: the static modes `T + K_ii⁻¹(−K̄T)_i` solved with the factor of the
/// fixed-interface eigen solve, which runs right after the solves (docs/theory.md §13.17).
fn rbe2_columns(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    boundary: &[bool],
    origins: &[CbOrigin],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<RawColumns, CbError> {
    let t = rbe2::interface_motions(nodes, interfaces, origins);
    let none = |t: Mat<f64>| RawColumns {
        phi: Mat::zeros(t.nrows(), 0),
        psi_s: t,
        normal_eigenvalues: Vec::new(),
        eigen_stats: None,
    };
    if boundary.iter().all(|&b| b) {
        // no interior node: the static modes are the interface motions (no normal mode exists)
        if n_normal > 0 {
            return Err(CbError::Eigen(EigenError::Option(
                "every node is on an interface: nothing left to vibrate".into(),
            )));
        }
        return Ok(none(t));
    }
    let mut rhs = apply_stiffness(&fe.stiffness, t.as_ref());
    rhs *= faer::Scale(-1.0);
    let fixed = interface_nodes(interfaces);
    let eo = fixed_interface_options(n_normal, opts);
    let solved =
        clamped_modes_and_solves(&fe.stiffness, &fe.mass_scalar, &fixed, rhs.as_ref(), &eo)
            .map_err(|e| match e {
                // the factor of K_ii failed: the static modes cannot exist either
                EigenError::NotPositiveDefinite { .. } => {
                    CbError::InteriorNotPositiveDefinite(e.to_string())
                }
                e => CbError::Eigen(e),
            })?;
    drop(rhs);
    // T is zero on the interior rows, the solutions on the interface rows
    let psi_s = t + &solved.solutions;
    Ok(match solved.modes {
        Some(modes) => RawColumns {
            psi_s,
            phi: modes.vectors,
            normal_eigenvalues: modes.eigenvalues,
            eigen_stats: Some(modes.stats),
        },
        None => none(psi_s),
    })
}

/// With an RBE3 interface: one saddle-point factorisation ([`constrained::Constrained`]) for
/// the static modes and the fixed-interface Lanczos.
fn rbe3_columns(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    origins: &[CbOrigin],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<RawColumns, CbError> {
    let report = |converged: usize| {
        if let Some(cb) = opts.progress {
            cb(EigenProgress {
                phase: EigenPhase::StaticSolves,
                iteration: 0,
                converged,
                wanted: origins.len(),
            });
        }
    };
    report(0);
    let cs = constrained::Constrained::new(fe, nodes, interfaces)?;
    let psi_s = cs.static_modes(nodes, interfaces, origins);
    report(origins.len());
    let (phi, normal_eigenvalues) = if n_normal == 0 {
        (Mat::zeros(psi_s.nrows(), 0), Vec::new())
    } else {
        rbe3_normal_modes(fe, &cs, n_normal, opts)?
    };
    Ok(RawColumns {
        psi_s,
        phi,
        normal_eigenvalues,
        eigen_stats: None,
    })
}

/// The static (constraint) modes (3n × 6·k, interleaved DOFs) with the origin of every column:
/// unit value of one interface coordinate, all other interface coordinates zero (RBE2: rigid
/// interface motion; RBE3: weighted least-squares mean motion, the nodes otherwise free). With
/// `skip_first` interface 0's six columns are left out. A free function with its own
/// factorisation ([`craig_bampton`] shares one with the normal modes).
pub fn static_modes(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    skip_first: bool,
) -> Result<(Mat<f64>, Vec<CbOrigin>), CbError> {
    let boundary = validate(fe, nodes, interfaces)?;
    let origins = static_origins(interfaces, skip_first);
    let psi = if has_rbe3(interfaces) {
        constrained::Constrained::new(fe, nodes, interfaces)?
            .static_modes(nodes, interfaces, &origins)
    } else {
        rbe2::static_modes(fe, nodes, interfaces, &boundary, &origins)?
    };
    Ok((psi, origins))
}

/// The `n_normal` lowest fixed-interface normal modes (3n × m, M̄-orthonormal, ascending) and
/// their eigenvalues λ (rad²/s²): RBE2 nodes clamped, RBE3 weighted mean translations and
/// rotations zero, all other DOFs free. A degenerate cluster at the cut is kept whole.
pub fn fixed_interface_modes(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<(Mat<f64>, Vec<f64>), CbError> {
    fixed_interface_solve(fe, nodes, interfaces, n_normal, opts).map(|(v, l, _)| (v, l))
}

/// Fixed-interface modes (3n × m), their eigenvalues λ (rad²/s²) and the eigen-solve statistics.
type FixedInterfaceSolve = (Mat<f64>, Vec<f64>, Option<EigenStats>);

/// [`fixed_interface_modes`] with the statistics of the eigen solve when it ran through
/// [`clamped_modes`] (RBE2 interfaces only).
fn fixed_interface_solve(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<FixedInterfaceSolve, CbError> {
    validate(fe, nodes, interfaces)?;
    if !has_rbe3(interfaces) {
        let fixed = interface_nodes(interfaces);
        let eo = fixed_interface_options(n_normal, opts);
        let modes = clamped_modes(&fe.stiffness, &fe.mass_scalar, &fixed, &eo)?;
        return Ok((modes.vectors, modes.eigenvalues, Some(modes.stats)));
    }
    refuse_for_rbe3(interfaces, opts)?;
    let cs = constrained::Constrained::new(fe, nodes, interfaces)?;
    let (vectors, eigenvalues) = rbe3_normal_modes(fe, &cs, n_normal, opts)?;
    Ok((vectors, eigenvalues, None))
}

/// The fixed-interface modes with an RBE3 interface: block Lanczos on the constrained inverse
/// of the factorised saddle point `cs`, then Rayleigh–Ritz with (K̄, M̄).
fn rbe3_normal_modes(
    fe: &FeMatrices,
    cs: &constrained::Constrained,
    n_normal: usize,
    opts: &CbOptions,
) -> Result<(Mat<f64>, Vec<f64>), CbError> {
    let op = |x: faer::MatRef<'_, f64>| {
        let f = apply_mass(&fe.mass_scalar, x);
        cs.solve(x.ncols(), Some(f.as_ref()), None, None)
    };
    let params = lanczos::LanczosParams {
        n_wanted: n_normal,
        block: 4,
        tol: opts.tol.max(1e-13),
        cluster_tol: 1e-8,
        dofs: cs.dofs(),
    };
    let x = lanczos::lowest_modes(&op, &fe.mass_scalar, &params)?;
    // Rayleigh–Ritz with (K̄, M̄) on the converged subspace
    let o = orthonormalise(fe, x.as_ref(), 1e-12).map_err(zero_column)?;
    let r = o.eigenvalues.len();
    if r < x.ncols() {
        return Err(CbError::KrylovBreakdown);
    }
    Ok((&x * &o.coefficients, o.eigenvalues))
}

/// The options the RBE3 Lanczos cannot honour: the SLEPc engine and a single-precision factor
/// (no-op without RBE3 interfaces).
fn refuse_for_rbe3(interfaces: &[Interface], opts: &CbOptions) -> Result<(), CbError> {
    if !has_rbe3(interfaces) {
        return Ok(());
    }
    let names = || {
        let names: Vec<String> = interfaces
            .iter()
            .filter(|i| i.kind == InterfaceKind::Rbe3)
            .map(|i| format!("'{}'", i.name))
            .collect();
        names.join(", ")
    };
    if opts.engine == EigenEngine::Slepc {
        return Err(CbError::EngineRbe3 { names: names() });
    }
    if opts.factor_precision != FactorPrecision::Double {
        return Err(CbError::SingleFactorRbe3 { names: names() });
    }
    Ok(())
}

/// Every interface node, in interface order: the nodes held in the fixed-interface problem.
fn interface_nodes(interfaces: &[Interface]) -> Vec<u32> {
    interfaces
        .iter()
        .flat_map(|i| i.nodes.iter().copied())
        .collect()
}

/// Eigen options of the fixed-interface problem: `n_normal` modes with the basis's tolerance,
/// threads, engine, factor precision and progress.
fn fixed_interface_options<'a>(n_normal: usize, opts: &CbOptions<'a>) -> EigenOptions<'a> {
    EigenOptions {
        n_modes: n_normal,
        tol: opts.tol,
        threads: opts.threads,
        engine: opts.engine,
        factor_precision: opts.factor_precision,
        progress: opts.progress,
        ..Default::default()
    }
}

fn has_rbe3(interfaces: &[Interface]) -> bool {
    interfaces.iter().any(|i| i.kind == InterfaceKind::Rbe3)
}

/// Checks shapes and interfaces; returns the boundary-node mask (nodes of all interfaces).
fn validate(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
) -> Result<Vec<bool>, CbError> {
    let n = fe.mass_scalar.nrows();
    if nodes.len() != n || fe.stiffness.nrows() != 3 * n || fe.stiffness.ncols() != 3 * n {
        return Err(CbError::Shape(format!(
            "{} node coordinates, M_s {}×{}, K {}×{}: expected n coordinates, n×n and 3n×3n",
            nodes.len(),
            n,
            fe.mass_scalar.ncols(),
            fe.stiffness.nrows(),
            fe.stiffness.ncols()
        )));
    }
    if interfaces.is_empty() {
        return Err(CbError::NoInterface);
    }
    check_disjoint(interfaces)?;
    let mut boundary = vec![false; n];
    for i in interfaces {
        if i.nodes.is_empty() {
            return Err(CbError::BadInterface {
                name: i.name.clone(),
                what: "it has no node".into(),
            });
        }
        if let Some(&bad) = i.nodes.iter().find(|&&a| a as usize >= n) {
            return Err(CbError::BadInterface {
                name: i.name.clone(),
                what: format!("node {bad} is out of range (the mesh has {n} nodes)"),
            });
        }
        for &a in &i.nodes {
            boundary[a as usize] = true;
        }
    }
    Ok(boundary)
}

fn zero_column(ZeroColumn(i): ZeroColumn) -> CbError {
    CbError::Shape(format!(
        "basis column {i} has zero mass norm (an all-zero mode)"
    ))
}
