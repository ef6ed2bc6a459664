//! Sparse symmetric generalized eigensolver for `K̄ φ = λ M̄ φ` (docs/theory.md §13.1).
//!
//! Shift-invert block Krylov–Schur (thick-restart block Lanczos with locking) on faer's supernodal
//! Cholesky factor of `K̄ − σ M̄`, in the M̄-inner product, with full M̄-reorthogonalisation (block
//! classical Gram–Schmidt, twice). `M̄ = M_s ⊗ I₃` is never formed: it is applied through the
//! scalar mass matrix `M_s` acting on the three interleaved DOF components. The block solves with
//! the factor use the row-packed kernels of `supernodal_solve` (faer's factor, our substitution).
//!
//! Eigenvalues are `λ = ω²` in rad²/s²; vectors are M̄-orthonormal (`Φᵀ M̄ Φ = I`).
//!
//! * [`free_free_modes`]: `σ = −α` with `α = 1e-8 · max_i K̄_ii / M̄_ii` (a bound of the mesh's highest
//!   eigenvalue, so `K̄ + αM̄` is SPD with a condition number ≈ 1e8 independent of the mesh); the
//!   six rigid modes are detected (see [`rigid`]: a mode is rigid when its eigenvalue is at the
//!   round-off level `ε·|φ|ᵀ|K̄||φ|` of its own Rayleigh quotient) and removed. For very slender
//!   bodies (λ₁/λ_max ≈ 6e-13 for a 1:1000 beam) the lowest shift-inverted eigenvalues
//!   1/(λ+α) differ only by ≈ λ₁/α, so convergence needs more restarts (70 instead of 4 at 1:1000,
//!   still ≈ 1 s at 11k DOF), and the residuals sit at their floating-point floor
//!   `ε‖|K̄||φ|‖/‖K̄φ‖` (≈ 2e-4 at 1:1000, 5e-8 at 1:100).
//! * [`free_free_modes_with_nodes`]: the same with the six rigid motions built from the node
//!   coordinates and deflated (locked before the iteration starts; module `deflate`). Same rigid
//!   rule. Measured on the 1:1000 beam, the analytic rigid space is not the rounded K̄'s numerical
//!   null space to the precision of λ₁ and the residuals are 20–500 times their floor (plain
//!   solve: ≈ 5 times).
//! * [`clamped_modes`]: all three DOFs of the given nodes fixed; `σ = 0` by default (`K_ff` is SPD).
//!   A mode at the round-off level of its own Rayleigh quotient (same rule, [`rigid`]) is a
//!   mechanism and an error; a clamped 1:1000 beam (λ₁ ≈ 28 rad²/s², λ_max ≈ 1e15) is not one.
//! * [`clamped_modes_and_solves`]: the same, and `K_ff⁻¹ F` for given right-hand sides with the
//!   same factor of `K_ff` (one ordering, one symbolic and one numeric factorisation for the
//!   Craig–Bampton static modes and fixed-interface modes, docs/theory.md §13.17).
//!
//! Degenerate pairs are never split at the cut: if `λ_m` and `λ_{m+1}` agree to a relative
//! [`EigenOptions::cluster_tol`], the whole cluster is included and the number of extra modes is
//! reported in [`Eigenmodes::extended_for_cluster`] (so `eigenvalues.len()` may exceed `n_modes`).

mod clamp;
mod cluster;
mod deflate;
mod dense;
mod factor_cost;
pub(crate) mod jacobi;
mod krylov_schur;
mod multilevel;
mod ordering;
mod pencil;
pub mod rigid;
mod rng;
mod shift_invert;
pub mod slepc;
mod subtree_factor;
mod supernodal_solve;
mod tree_split;

use std::time::Instant;

use faer::sparse::SparseColMat;
use faer::Mat;

use krylov_schur::{KrylovSchur, KsParams};
use pencil::Pencil;
use shift_invert::ShiftInvert;
pub use shift_invert::{FactorPrecision, Ordering};

/// Phase of an eigen solve, reported to the progress callback.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EigenPhase {
    /// Building `K̄ − σM̄`, its fill-reducing ordering and the symbolic factorisation.
    Ordering,
    /// The numeric Cholesky factorisation of `K̄ − σM̄` (no count: faer reports no progress
    /// from inside it).
    Factorising,
    /// Krylov–Schur iterations (one report per restart).
    Iterating,
    /// Rayleigh–Ritz clean-up, residuals, rigid-mode and cluster checks.
    Finalising,
    /// Craig–Bampton static (constraint) mode solves: `converged` counts the right-hand-side
    /// columns solved, `wanted` all of them (six per interface whose static modes are kept).
    StaticSolves,
    /// Craig–Bampton after the eigen solve: the fixed-interface residuals, the orthonormalisation
    /// of the combined basis and its rigid-column check.
    Orthonormalising,
}

/// One progress report (for a progress bar).
#[derive(Debug, Clone, Copy)]
pub struct EigenProgress {
    /// Current phase.
    pub phase: EigenPhase,
    /// Restart (outer iteration) count so far.
    pub iteration: usize,
    /// Eigenpairs converged and locked so far (rigid modes included).
    pub converged: usize,
    /// Eigenpairs wanted in total (rigid modes and one look-ahead mode included).
    pub wanted: usize,
}

/// Progress callback type.
pub type ProgressFn<'a> = &'a (dyn Fn(EigenProgress) + Sync);

/// Which implementation runs the shift-invert Krylov–Schur iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EigenEngine {
    /// flexbody's own block Krylov–Schur on faer's supernodal Cholesky (one process, threads).
    #[default]
    BuiltIn,
    /// SLEPc's Krylov–Schur with MUMPS's Cholesky, across the MPI ranks of `mpiexec` (module
    /// [`slepc`], docs/theory.md §13.10); the libraries are opened at run time.
    Slepc,
}

/// Options of an eigen solve.
#[derive(Clone, Copy)]
pub struct EigenOptions<'a> {
    /// Number of elastic modes wanted (rigid modes are not counted).
    pub n_modes: usize,
    /// Convergence target: a Ritz pair `(θ, x)` of the shift-inverted operator is converged when its
    /// residual `‖OP x − θ x‖_M ≤ tol · θ`. Default 1e-12. The reported residuals of the original
    /// problem have a floating-point floor of about `ε · λ_max / λ` (ε = 2.2e-16).
    pub tol: f64,
    /// Shift σ (rad²/s²) overriding the automatic choice; `K̄ − σM̄` must be SPD (σ below the lowest
    /// eigenvalue, i.e. σ < 0 for a free body).
    pub shift: Option<f64>,
    /// Maximum number of Krylov–Schur restarts before [`EigenError::NotConverged`].
    pub max_restarts: usize,
    /// Threads for factorisation, solves and dense kernels (0 = rayon's global pool size).
    pub threads: usize,
    /// Block size of the block Krylov method (1 = plain Lanczos). Default 4.
    pub block_size: usize,
    /// Relative gap below which two eigenvalues count as one cluster at the cut. Default 1e-8.
    pub cluster_tol: f64,
    /// Relative threshold for zero modes, used besides the round-off rule of [`rigid`]:
    /// `|λ| < rigid_tol · λ_ref`. Default 1e-6.
    pub rigid_tol: f64,
    /// Fill-reducing ordering of the Cholesky factorisation.
    pub ordering: Ordering,
    /// Precision of the stored factor of K̄ − σM̄ (single: half its memory, each solve refined
    /// in double precision, docs/theory.md §13.13). Default double.
    pub factor_precision: FactorPrecision,
    /// Progress callback (phase, iteration, converged count).
    pub progress: Option<ProgressFn<'a>>,
    /// The implementation of the Krylov iteration; the Rayleigh–Ritz clean-up and the checks
    /// after it are the same for both.
    pub engine: EigenEngine,
}

impl Default for EigenOptions<'_> {
    fn default() -> Self {
        Self {
            n_modes: 20,
            tol: 1e-12,
            shift: None,
            max_restarts: 300,
            threads: 0,
            block_size: 4,
            cluster_tol: 1e-8,
            rigid_tol: 1e-6,
            ordering: Ordering::Auto,
            factor_precision: FactorPrecision::Double,
            progress: None,
            engine: EigenEngine::BuiltIn,
        }
    }
}

impl std::fmt::Debug for EigenOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EigenOptions")
            .field("n_modes", &self.n_modes)
            .field("tol", &self.tol)
            .field("shift", &self.shift)
            .field("max_restarts", &self.max_restarts)
            .field("threads", &self.threads)
            .field("block_size", &self.block_size)
            .field("cluster_tol", &self.cluster_tol)
            .field("rigid_tol", &self.rigid_tol)
            .field("ordering", &self.ordering)
            .field("factor_precision", &self.factor_precision)
            .field("progress", &self.progress.is_some())
            .field("engine", &self.engine)
            .finish()
    }
}

/// Wall-clock seconds per phase and work counters of one solve.
#[derive(Debug, Clone, Default)]
pub struct EigenStats {
    /// Building the shifted matrix `K̄ − σM̄` (s).
    pub assemble_shifted_seconds: f64,
    /// Fill-reducing ordering and symbolic factorisation (s).
    pub symbolic_seconds: f64,
    /// The fill-reducing ordering alone, part of [`Self::symbolic_seconds`] (s).
    pub ordering_seconds: f64,
    /// Numeric Cholesky factorisation (s).
    pub numeric_seconds: f64,
    /// Triangular solves with the factor (s).
    pub solve_seconds: f64,
    /// M̄ products (s).
    pub mass_seconds: f64,
    /// Orthogonalisation and restarts (dense block operations) (s).
    pub orthogonalisation_seconds: f64,
    /// Final Rayleigh–Ritz clean-up and residuals (s).
    pub finalise_seconds: f64,
    /// Whole call (s).
    pub total_seconds: f64,
    /// Shift σ used (rad²/s²).
    pub shift: f64,
    /// Stored entries of the Cholesky factor L.
    pub factor_nnz: usize,
    /// Bytes of the stored entries of L (8 or 4 per entry, [`FactorPrecision`]).
    pub factor_bytes: usize,
    /// Precision of the factor actually stored: the one asked for, except that a
    /// single-precision Cholesky that fails falls back to double; `None` when no sparse factor
    /// was made (a tiny problem solved densely, or the SLEPc engine).
    pub factor_precision: Option<FactorPrecision>,
    /// Share of the factor's entries in the smaller of the two subtree groups that the
    /// triangular solves run on two threads (docs/theory.md §13.15); `None`: one thread.
    pub split_balance: Option<f64>,
    /// Columns of the widest supernode of the factor (0 for a simplicial factor).
    pub widest_supernode: usize,
    /// Floating-point operations of the numeric factorisation, counted on the stored pattern of
    /// L (docs/theory.md §13.16); 0 for a simplicial factor.
    pub factor_flops: f64,
    /// Critical path of the numeric factorisation by subtrees in flop (docs/theory.md §13.16):
    /// two threads need at least max(F/2, this) of one thread's flop-time; 0 when simplicial.
    pub factor_critical_flops: f64,
    /// The same count split by the elimination tree's top separator (docs/theory.md §13.15):
    /// the two independent subtree groups and the top; `None` when the tree has no such split.
    pub subtree_flops: Option<[f64; 3]>,
    /// Threads of the numeric factorisation: the pool's on independent subtrees with two
    /// threads or more (docs/theory.md §13.16), else 1.
    pub numeric_threads: usize,
    /// Extra solves of the double-precision refinement of a single-precision factor
    /// (docs/theory.md §13.13; 0 with a double-precision factor).
    pub refinement_solves: usize,
    /// Geometric mean over the refined operator columns of the first CG correction relative
    /// to the column: the relative error e of the single-precision solve
    /// (docs/theory.md §13.21); `None` without refinement.
    pub refinement_first_correction: Option<f64>,
    /// Largest first CG correction of an operator column (relative), `None` without refinement.
    pub refinement_first_correction_max: Option<f64>,
    /// Geometric mean of the contraction of the CG correction per step
    /// (ρ of docs/theory.md §13.21); `None` without refinement or when every column stopped
    /// after one step.
    pub refinement_rate: Option<f64>,
    /// Solves of given right-hand sides with the factor before the iteration
    /// ([`clamped_modes_and_solves`]; the Craig–Bampton static modes) (s).
    pub static_solve_seconds: f64,
    /// Right-hand-side columns solved that way.
    pub static_columns: usize,
    /// Dimension of the factorised matrix.
    pub dofs: usize,
    /// Krylov–Schur restarts.
    pub restarts: usize,
    /// Operator applications (columns solved).
    pub operator_columns: usize,
    /// Passes over the stored entries of the factor L by the triangular solves (a forward and a
    /// backward substitution of one block of ≤ 8 columns are two; refinement solves included).
    pub factor_passes: usize,
    /// Block size used.
    pub block_size: usize,
    /// The external engine that ran the iteration, e.g. `SLEPc Krylov–Schur, MUMPS Cholesky,
    /// 2 MPI ranks`; `None` for the built-in one.
    pub engine: Option<String>,
}

/// Result of an eigen solve.
#[derive(Debug, Clone)]
pub struct Eigenmodes {
    /// Elastic eigenvalues λ = ω² (rad²/s²), ascending.
    pub eigenvalues: Vec<f64>,
    /// Mode shapes, 3n × m, M̄-orthonormal, interleaved DOFs (clamped: fixed DOFs are zero rows).
    pub vectors: Mat<f64>,
    /// Relative residual per mode: `‖K̄φ − λM̄φ‖ / ‖K̄φ‖`.
    pub residuals: Vec<f64>,
    /// Eigenvalues of the detected rigid modes (free-free only; ≈ 0, rad²/s²).
    pub rigid_eigenvalues: Vec<f64>,
    /// Relative residuals of the rigid modes: `‖K̄φ − λM̄φ‖ / (‖K̄φ‖ + |λ|‖M̄φ‖)`.
    pub rigid_residuals: Vec<f64>,
    /// Modes added beyond `n_modes` so that a degenerate cluster is not split at the cut.
    pub extended_for_cluster: usize,
    /// Timings and counters.
    pub stats: EigenStats,
}

impl Eigenmodes {
    /// Natural frequencies f = √λ / 2π (Hz) of the elastic modes.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|&l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }
}

/// Errors of the eigensolver.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    /// Matrix shapes do not fit together.
    #[error("shape mismatch: {what}")]
    Shape {
        /// Description naming the shapes.
        what: String,
    },
    /// A matrix holds NaN or infinite values.
    #[error("{matrix} holds a non-finite value at (row {row}, column {col}); check the material data and the mesh")]
    NonFinite {
        /// Which matrix.
        matrix: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// A diagonal entry of M_s is not positive, so M_s is not SPD.
    #[error("the scalar mass matrix M_s is not positive definite: diagonal entry of node {node} is {value:e}; check densities and element orientation")]
    MassNotPositive {
        /// Node index.
        node: usize,
        /// The diagonal value (kg).
        value: f64,
    },
    /// Invalid option value.
    #[error("invalid option: {0}")]
    Option(String),
    /// A clamped node index is out of range.
    #[error("fixed node {node} is out of range: the mesh has {n_nodes} nodes")]
    FixedNode {
        /// The offending node index.
        node: u32,
        /// Node count.
        n_nodes: usize,
    },
    /// The structure has fewer DOFs than the requested number of modes.
    #[error("{wanted} modes requested but the problem has only {dofs} free DOFs (rigid modes included); ask for fewer modes")]
    TooFewDofs {
        /// Modes requested (rigid modes included).
        wanted: usize,
        /// Free DOFs.
        dofs: usize,
    },
    /// Cholesky of `K̄ − σM̄` failed.
    #[error("the shifted stiffness K - ({shift:e})·M is not positive definite (Cholesky failed): {hint}")]
    NotPositiveDefinite {
        /// Shift used.
        shift: f64,
        /// What it probably means.
        hint: String,
    },
    /// More than six (near-)zero eigenvalues in a free-free solve.
    #[error("{count} rigid (zero-frequency) modes found where a free body has 6: the mesh has disconnected parts, duplicated nodes or a mechanism")]
    TooManyRigidModes {
        /// Rigid modes found (a lower bound when all computed modes were rigid).
        count: usize,
    },
    /// Fewer than six (near-)zero eigenvalues in a free-free solve.
    #[error("the body is supported somewhere (fewer than six rigid modes: {count}); free-free modes need an unsupported stiffness matrix")]
    TooFewRigidModes {
        /// Rigid modes found.
        count: usize,
    },
    /// A clamped solve found (near-)zero eigenvalues.
    #[error("the clamped structure still has {count} zero-frequency mode(s): the fixed nodes do not prevent all rigid motions (fix more nodes, not all on one line)")]
    Mechanism {
        /// Near-zero modes found.
        count: usize,
    },
    /// The Krylov iteration did not converge.
    #[error("eigensolver did not converge: {converged} of {wanted} eigenpairs after {restarts} restarts (raise max_restarts or loosen tol)")]
    NotConverged {
        /// Converged pairs.
        converged: usize,
        /// Wanted pairs.
        wanted: usize,
        /// Restarts done.
        restarts: usize,
    },
    /// Out of memory or index overflow inside faer.
    #[error("sparse factorisation failed: {0}")]
    Factorisation(String),
    /// A dense eigen/Cholesky decomposition of a small projected matrix failed.
    #[error("dense projected problem failed: {0}")]
    Dense(String),
    /// The SLEPc engine failed or is not installed.
    #[error(transparent)]
    Slepc(#[from] slepc::SlepcError),
}

/// Free-free eigenmodes of `K̄ φ = λ M̄ φ`: the `n_modes` lowest elastic modes, rigid modes removed.
///
/// `k` is K̄ (3n×3n, both triangles stored, symmetric PSD), `m_s` the scalar mass matrix (n×n, SPD).
pub fn free_free_modes(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    opts: &EigenOptions,
) -> Result<Eigenmodes, EigenError> {
    let t0 = Instant::now();
    validate(k, m_s, opts)?;
    let pencil = Pencil::new(k, m_s);
    let sigma = match opts.shift {
        Some(s) => s,
        None => -1e-8 * pencil.diagonal_ratio_max(),
    };
    solve(&pencil, sigma, Problem::FreeFree, opts, t0)
}

/// Free-free eigenmodes like [`free_free_modes`], with the six rigid motions built from the node
/// coordinates `nodes` (m, row = node index) and deflated: the Krylov iteration starts with them
/// locked, so it spends no operator columns on them. Same checks and results (rigid eigenvalues are
/// the Rayleigh quotients of the rigid space); a supported or disconnected body is still reported.
pub fn free_free_modes_with_nodes(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    nodes: &[[f64; 3]],
    opts: &EigenOptions,
) -> Result<Eigenmodes, EigenError> {
    let t0 = Instant::now();
    validate(k, m_s, opts)?;
    let pencil = Pencil::new(k, m_s);
    let rigid = deflate::rigid_space(&pencil, nodes)?;
    let sigma = match opts.shift {
        Some(s) => s,
        None => -1e-8 * pencil.diagonal_ratio_max(),
    };
    solve_deflated(
        &pencil,
        sigma,
        Problem::FreeFree,
        opts,
        t0,
        Some(&rigid),
        None,
    )
}

/// Clamped eigenmodes: all three DOFs of `fixed_nodes` are zero; the `n_modes` lowest modes.
///
/// Vectors are padded with zeros to 3n rows.
pub fn clamped_modes(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    fixed_nodes: &[u32],
    opts: &EigenOptions,
) -> Result<Eigenmodes, EigenError> {
    let t0 = Instant::now();
    validate(k, m_s, opts)?;
    let n = m_s.nrows();
    if fixed_nodes.is_empty() {
        return Err(EigenError::Option(
            "clamped_modes needs at least one fixed node (use free_free_modes for a free body)"
                .into(),
        ));
    }
    let reduction = clamp::Reduction::new(n, fixed_nodes)?;
    let (k_ff, m_ff) = reduction.reduce(k, m_s);
    let pencil = Pencil::new(&k_ff, &m_ff);
    let sigma = opts.shift.unwrap_or(0.0);
    let mut modes = solve(&pencil, sigma, Problem::Clamped, opts, t0)?;
    modes.vectors = reduction.pad(modes.vectors.as_ref());
    modes.stats.total_seconds = t0.elapsed().as_secs_f64();
    Ok(modes)
}

/// Result of [`clamped_modes_and_solves`].
#[derive(Debug, Clone)]
pub struct ClampedSolution {
    /// The clamped eigenmodes (`None` when `n_modes` was 0: the solves only).
    pub modes: Option<Eigenmodes>,
    /// `X` (3n × s): `K_ff X_f = F_f` on the free DOFs, zero rows at the fixed nodes' DOFs.
    pub solutions: Mat<f64>,
    /// Timings and counters of the factor and the solves when no eigenmodes were asked for
    /// (with eigenmodes they are in [`Eigenmodes::stats`]).
    pub stats: EigenStats,
}

/// The clamped eigenmodes of [`clamped_modes`] and the solutions `X_f = K_ff⁻¹ F_f` of the
/// right-hand sides `rhs` (3n × s, N; its rows at the fixed nodes' DOFs are ignored), both with
/// one factor of `K_ff`: one ordering, one symbolic and one numeric factorisation
/// (docs/theory.md §13.17). The solves run after the factor and before the Krylov iteration;
/// with a single-precision factor each is refined to double precision like the iteration's
/// (docs/theory.md §13.13). `opts.n_modes = 0` asks for the solves only. The shift must be 0
/// (the default): the factor is that of `K_ff` itself. With [`EigenEngine::Slepc`] the solves use
/// the built-in factor and SLEPc/MUMPS factorise again for their iteration.
pub fn clamped_modes_and_solves(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    fixed_nodes: &[u32],
    rhs: faer::MatRef<'_, f64>,
    opts: &EigenOptions,
) -> Result<ClampedSolution, EigenError> {
    let t0 = Instant::now();
    // n_modes = 0 is valid here (solves only); the other options are checked as usual
    validate(
        k,
        m_s,
        &EigenOptions {
            n_modes: opts.n_modes.max(1),
            ..*opts
        },
    )?;
    if rhs.nrows() != k.nrows() {
        return Err(EigenError::Shape {
            what: format!(
                "the right-hand sides have {} rows, the stiffness K is {}×{}",
                rhs.nrows(),
                k.nrows(),
                k.ncols()
            ),
        });
    }
    if opts.shift.is_some_and(|s| s != 0.0) {
        return Err(EigenError::Option(format!(
            "clamped_modes_and_solves solves with the factor of K_ff itself: the shift must be 0, got {:e}",
            opts.shift.unwrap_or_default()
        )));
    }
    if fixed_nodes.is_empty() {
        return Err(EigenError::Option(
            "clamped_modes_and_solves needs at least one fixed node".into(),
        ));
    }
    let reduction = clamp::Reduction::new(m_s.nrows(), fixed_nodes)?;
    let (k_ff, m_ff) = reduction.reduce(k, m_s);
    let pencil = Pencil::new(&k_ff, &m_ff);
    let mut x = reduction.restrict_rows(rhs);
    if opts.n_modes == 0 {
        let mut stats = EigenStats {
            dofs: pencil.dofs(),
            ..Default::default()
        };
        let phase = |phase: EigenPhase| {
            report(
                opts,
                EigenProgress {
                    phase,
                    iteration: 0,
                    converged: 0,
                    wanted: 0,
                },
            )
        };
        phase(EigenPhase::Ordering);
        let si = factor(&pencil, 0.0, Problem::Clamped, opts, &mut stats, &phase)?;
        solve_given(&si, x.as_mut(), opts, &mut stats)?;
        stats.total_seconds = t0.elapsed().as_secs_f64();
        return Ok(ClampedSolution {
            modes: None,
            solutions: reduction.pad(x.as_ref()),
            stats,
        });
    }
    let mut modes = solve_deflated(
        &pencil,
        0.0,
        Problem::Clamped,
        opts,
        t0,
        None,
        Some(x.as_mut()),
    )?;
    modes.vectors = reduction.pad(modes.vectors.as_ref());
    modes.stats.total_seconds = t0.elapsed().as_secs_f64();
    let stats = modes.stats.clone();
    Ok(ClampedSolution {
        modes: Some(modes),
        solutions: reduction.pad(x.as_ref()),
        stats,
    })
}

fn parallelism(opts: &EigenOptions) -> faer::Par {
    if opts.threads == 1 {
        faer::Par::Seq
    } else {
        faer::Par::rayon(opts.threads)
    }
}

/// The factor of `K̄ − σM̄` of `pencil` ([`ShiftInvert`]), its failures as [`EigenError`].
fn factor<'p>(
    pencil: &'p Pencil<'p>,
    sigma: f64,
    problem: Problem,
    opts: &EigenOptions,
    stats: &mut EigenStats,
    phase: &dyn Fn(EigenPhase),
) -> Result<ShiftInvert<'p>, EigenError> {
    ShiftInvert::new(
        pencil,
        sigma,
        opts.ordering,
        opts.factor_precision,
        parallelism(opts),
        stats,
        phase,
    )
    .map_err(|e| match e {
        shift_invert::FactorError::NotPositiveDefinite => EigenError::NotPositiveDefinite {
            shift: sigma,
            hint: match problem {
                Problem::FreeFree => "the stiffness is not positive semi-definite or the shift is above the lowest eigenvalue (check element orientation and material data)".into(),
                Problem::Clamped => "the fixed nodes do not prevent all rigid motions (mechanism) or the stiffness is indefinite".into(),
            },
        },
        shift_invert::FactorError::Faer(s) => EigenError::Factorisation(s),
    })
}

/// `rhs ← (K̄ − σM̄)⁻¹ rhs` with the factor `si` (the given right-hand sides of
/// [`clamped_modes_and_solves`]), reported as [`EigenPhase::StaticSolves`]; a single-precision
/// solve that does not refine is an error.
fn solve_given(
    si: &ShiftInvert,
    rhs: faer::MatMut<'_, f64>,
    opts: &EigenOptions,
    stats: &mut EigenStats,
) -> Result<(), EigenError> {
    let cols = rhs.ncols();
    let at = |converged| EigenProgress {
        phase: EigenPhase::StaticSolves,
        iteration: 0,
        converged,
        wanted: cols,
    };
    report(opts, at(0));
    let t = Instant::now();
    si.solve_exact_in_place(rhs);
    stats.static_solve_seconds += t.elapsed().as_secs_f64();
    stats.static_columns += cols;
    stats.refinement_solves = si.refinement_solves();
    stats.factor_passes = si.factor_passes();
    if let Some(left) = si.unrefined() {
        return Err(unrefined_error(left));
    }
    report(opts, at(cols));
    Ok(())
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Problem {
    FreeFree,
    Clamped,
}

fn validate(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    opts: &EigenOptions,
) -> Result<(), EigenError> {
    let n = m_s.nrows();
    if m_s.ncols() != n {
        return Err(EigenError::Shape {
            what: format!(
                "the scalar mass matrix M_s is {}×{}, it must be square (n×n)",
                n,
                m_s.ncols()
            ),
        });
    }
    if k.nrows() != 3 * n || k.ncols() != 3 * n {
        return Err(EigenError::Shape {
            what: format!(
                "the stiffness K is {}×{} but M_s is {}×{}: K must be 3n×3n = {}×{}",
                k.nrows(),
                k.ncols(),
                n,
                n,
                3 * n,
                3 * n
            ),
        });
    }
    if n == 0 {
        return Err(EigenError::Shape {
            what: "the matrices are empty (no nodes)".into(),
        });
    }
    pencil::check_finite(k, "the stiffness matrix K")?;
    pencil::check_finite(m_s, "the scalar mass matrix M_s")?;
    pencil::check_mass_diagonal(m_s)?;
    if opts.n_modes == 0 {
        return Err(EigenError::Option("n_modes must be at least 1".into()));
    }
    if !(opts.tol > 0.0 && opts.tol < 1.0) {
        return Err(EigenError::Option(format!(
            "tol must be in (0, 1), got {}",
            opts.tol
        )));
    }
    if opts.block_size == 0 || opts.block_size > 64 {
        return Err(EigenError::Option(format!(
            "block_size must be in 1..=64, got {}",
            opts.block_size
        )));
    }
    if let Some(s) = opts.shift {
        if !s.is_finite() {
            return Err(EigenError::Option(format!("shift must be finite, got {s}")));
        }
    }
    if !(opts.cluster_tol >= 0.0 && opts.rigid_tol > 0.0 && opts.rigid_tol < 1.0) {
        return Err(EigenError::Option(
            "cluster_tol must be >= 0 and rigid_tol in (0, 1)".into(),
        ));
    }
    Ok(())
}

fn report(opts: &EigenOptions, p: EigenProgress) {
    if let Some(cb) = opts.progress {
        cb(p);
    }
}

fn solve(
    pencil: &Pencil,
    sigma: f64,
    problem: Problem,
    opts: &EigenOptions,
    t0: Instant,
) -> Result<Eigenmodes, EigenError> {
    solve_deflated(pencil, sigma, problem, opts, t0, None, None)
}

/// The solve, with an optional known rigid space locked from the start, and optional
/// right-hand sides `given` solved in place with the factor before the iteration
/// ([`clamped_modes_and_solves`]).
fn solve_deflated(
    pencil: &Pencil,
    sigma: f64,
    problem: Problem,
    opts: &EigenOptions,
    t0: Instant,
    rigid: Option<&deflate::RigidSpace>,
    given: Option<faer::MatMut<'_, f64>>,
) -> Result<Eigenmodes, EigenError> {
    let par = parallelism(opts);
    let dofs = pencil.dofs();
    let n_rigid = if problem == Problem::FreeFree { 6 } else { 0 };
    // rigid modes + wanted + one look-ahead to see the gap at the cut
    let mut nev = n_rigid + opts.n_modes + 1;
    if n_rigid + opts.n_modes > dofs {
        return Err(EigenError::TooFewDofs {
            wanted: n_rigid + opts.n_modes,
            dofs,
        });
    }
    nev = nev.min(dofs);
    let mut stats = EigenStats {
        shift: sigma,
        dofs,
        block_size: opts.block_size,
        ..Default::default()
    };
    let phase = |phase: EigenPhase| {
        report(
            opts,
            EigenProgress {
                phase,
                iteration: 0,
                converged: 0,
                wanted: nev,
            },
        )
    };
    phase(EigenPhase::Ordering);
    if opts.engine == EigenEngine::Slepc {
        if rigid.is_some() {
            return Err(EigenError::Option(
                "the SLEPc engine computes the rigid modes itself: use free_free_modes, not free_free_modes_with_nodes".into(),
            ));
        }
        if let Some(rhs) = given {
            // the built-in factor for the given solves; SLEPc's MUMPS factorises again
            let si = factor(pencil, sigma, problem, opts, &mut stats, &phase)?;
            solve_given(&si, rhs, opts, &mut stats)?;
        }
        return solve_with_slepc(pencil, sigma, problem, opts, t0, nev, stats);
    }

    let window = KrylovSchur::window_for(nev, opts.block_size);
    // tiny problems: the Krylov window would not fit, solve densely
    let dense_all = if nev + window + 2 * opts.block_size >= dofs {
        let tf = Instant::now();
        let all = dense::all_modes(pencil, par)?;
        stats.finalise_seconds += tf.elapsed().as_secs_f64();
        Some(all)
    } else {
        None
    };
    // a tiny problem solved densely needs the factor only for given right-hand sides
    let si = match (&dense_all, &given) {
        (Some(_), None) => None,
        _ => Some(factor(pencil, sigma, problem, opts, &mut stats, &phase)?),
    };
    if let (Some(rhs), Some(si)) = (given, &si) {
        solve_given(si, rhs, opts, &mut stats)?;
    }

    // thin (3n × b) block products are memory-bound: faer's threads only added synchronisation
    // cost there (measured 5.2 s → 0.8 s of orthogonalisation at 53k DOF), so they run
    // sequentially, or with two threads or more as two halves of the rows (one join per product)
    let params = KsParams {
        block: opts.block_size,
        tol: opts.tol,
        max_restarts: opts.max_restarts,
        par: faer::Par::Seq,
        split_rows: par.degree() > 1,
    };
    let mut ks = si.as_ref().filter(|_| dense_all.is_none()).map(|si| {
        let mut ks = KrylovSchur::new(si, pencil, params, dofs, window);
        if let Some(r) = rigid {
            ks.lock_known(r.basis.as_ref(), r.mass_times_basis.as_ref());
        }
        ks
    });
    if ks.is_some() {
        // the factor is done: the iterations start (with the known rigid modes locked)
        report(
            opts,
            EigenProgress {
                phase: EigenPhase::Iterating,
                iteration: 0,
                converged: rigid.map_or(0, |r| r.basis.ncols()),
                wanted: nev,
            },
        );
    }
    loop {
        let ritz = if let Some(ks) = ks.as_mut() {
            ks.run(nev, &mut stats, &|it, conv| {
                report(
                    opts,
                    EigenProgress {
                        phase: EigenPhase::Iterating,
                        iteration: it,
                        converged: conv,
                        wanted: nev,
                    },
                )
            })?;
            report(
                opts,
                EigenProgress {
                    phase: EigenPhase::Finalising,
                    iteration: stats.restarts,
                    converged: nev,
                    wanted: nev,
                },
            );
            ks.release_active();
            let tf = Instant::now();
            let ritz = dense::rayleigh_ritz(pencil, ks.locked(nev), par)?;
            stats.finalise_seconds += tf.elapsed().as_secs_f64();
            ritz
        } else {
            let all = dense_all
                .as_ref()
                .expect("no Krylov iteration means the dense solution exists");
            dense::Ritz {
                eigenvalues: all.eigenvalues[..nev].to_vec(),
                vectors: all.vectors.as_ref().subcols(0, nev).to_owned(),
                residuals: all.residuals[..nev].to_vec(),
                rigid_residuals: all.rigid_residuals[..nev].to_vec(),
                abs_quotients: all.abs_quotients[..nev].to_vec(),
            }
        };
        if let Some(si) = &si {
            stats.refinement_solves = si.refinement_solves();
            stats.factor_passes = si.factor_passes();
            let prof = si.refinement_profile();
            stats.refinement_first_correction = prof.first_correction();
            stats.refinement_first_correction_max = (prof.columns > 0).then_some(prof.max_first);
            stats.refinement_rate = prof.rate();
            if let Some(left) = si.unrefined() {
                return Err(unrefined_error(left));
            }
        }
        match settle(&ritz, problem, opts, nev, dofs)? {
            Settled::Done { n_skip, end } => {
                stats.total_seconds = t0.elapsed().as_secs_f64();
                return Ok(finish(ritz, n_skip, end, opts.n_modes, stats));
            }
            Settled::More(more) => nev = more,
        }
    }
}

/// The error of a single-precision factor whose refinement stopped at relative update `left`.
fn unrefined_error(left: f64) -> EigenError {
    EigenError::Factorisation(format!(
        "the single-precision factor of K̄ − σM̄ does not refine to double precision (a solve \
         stopped at a relative update of {left:.1e} after its conjugate-gradient steps, \
         docs/theory.md §13.13): the matrix is too ill-conditioned for it; use the \
         double-precision factor"
    ))
}

/// Where the computed Ritz pairs are cut: done (`n_skip` zero modes, elastic ones up to `end`),
/// or more pairs are needed so that a degenerate cluster is not split at the cut.
enum Settled {
    Done { n_skip: usize, end: usize },
    More(usize),
}

/// Zero-mode classification (free-free rigid motions or clamped mechanisms, one round-off rule,
/// [`rigid`]) and the cluster cut of the Ritz pairs of `nev` wanted pairs.
fn settle(
    ritz: &dense::Ritz,
    problem: Problem,
    opts: &EigenOptions,
    nev: usize,
    dofs: usize,
) -> Result<Settled, EigenError> {
    let n_zero = rigid::count_zero_modes(&ritz.eigenvalues, &ritz.abs_quotients, opts.rigid_tol);
    let n_skip = match problem {
        Problem::FreeFree => {
            if n_zero > 6 {
                return Err(EigenError::TooManyRigidModes { count: n_zero });
            }
            if n_zero < 6 {
                return Err(EigenError::TooFewRigidModes { count: n_zero });
            }
            6
        }
        Problem::Clamped => {
            if n_zero > 0 {
                return Err(EigenError::Mechanism { count: n_zero });
            }
            0
        }
    };
    let cut = n_skip + opts.n_modes;
    Ok(
        match cluster::cut_after_cluster(&ritz.eigenvalues, cut, opts.cluster_tol) {
            cluster::Cut::At(end) => Settled::Done { n_skip, end },
            // the cluster reaches the end of the whole space: keep all
            cluster::Cut::NeedMore(_) if nev >= dofs => Settled::Done { n_skip, end: dofs },
            cluster::Cut::NeedMore(more) => Settled::More((nev + more).min(dofs)),
        },
    )
}

/// The iteration by SLEPc (docs/theory.md §13.10): the `nev` eigenvectors nearest σ from
/// SLEPc's shift-invert Krylov–Schur, then the same Rayleigh–Ritz clean-up, zero-mode and
/// cluster rules as the built-in iteration.
fn solve_with_slepc(
    pencil: &Pencil,
    sigma: f64,
    problem: Problem,
    opts: &EigenOptions,
    t0: Instant,
    mut nev: usize,
    mut stats: EigenStats,
) -> Result<Eigenmodes, EigenError> {
    let par = parallelism(opts);
    let dofs = pencil.dofs();
    loop {
        report(
            opts,
            EigenProgress {
                phase: EigenPhase::Iterating,
                iteration: 0,
                converged: 0,
                wanted: nev,
            },
        );
        let run = slepc::shift_invert_vectors(
            pencil.stiffness(),
            pencil.mass_scalar(),
            sigma,
            nev,
            opts.tol,
            opts.max_restarts,
        )?;
        stats.assemble_shifted_seconds += run.matrix_seconds;
        stats.numeric_seconds += run.solve_seconds;
        stats.finalise_seconds += run.gather_seconds;
        stats.restarts += run.restarts;
        stats.engine = Some(format!(
            "SLEPc Krylov–Schur, shift-invert with MUMPS Cholesky, {} MPI rank(s), {} pairs converged, {} used ({})",
            run.ranks, run.converged, nev, run.libraries
        ));
        report(
            opts,
            EigenProgress {
                phase: EigenPhase::Finalising,
                iteration: stats.restarts,
                converged: nev,
                wanted: nev,
            },
        );
        let tf = Instant::now();
        let ritz = dense::rayleigh_ritz(pencil, run.vectors.as_ref(), par)?;
        stats.finalise_seconds += tf.elapsed().as_secs_f64();
        match settle(&ritz, problem, opts, nev, dofs)? {
            Settled::Done { n_skip, end } => {
                stats.total_seconds = t0.elapsed().as_secs_f64();
                return Ok(finish(ritz, n_skip, end, opts.n_modes, stats));
            }
            Settled::More(more) => nev = more,
        }
    }
}

fn finish(
    ritz: dense::Ritz,
    n_skip: usize,
    end: usize,
    n_modes: usize,
    stats: EigenStats,
) -> Eigenmodes {
    let m = end - n_skip;
    let vectors = ritz.vectors.as_ref().subcols(n_skip, m).to_owned();
    Eigenmodes {
        eigenvalues: ritz.eigenvalues[n_skip..end].to_vec(),
        vectors,
        residuals: ritz.residuals[n_skip..end].to_vec(),
        rigid_eigenvalues: ritz.eigenvalues[..n_skip].to_vec(),
        rigid_residuals: ritz.rigid_residuals[..n_skip].to_vec(),
        extended_for_cluster: m.saturating_sub(n_modes),
        stats,
    }
}
