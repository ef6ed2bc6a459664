//! Time integrators: generalized-α for the index-3 DAE (Arnold–Brüls, with Newton on scaled
//! constraint rows) and explicit RK4 for unconstrained, non-stiff systems.

mod amg;
mod broyden;
mod dense_lu;
mod generalized_alpha;
mod linear;
mod refresh;
mod rk4;
mod sparse_factor;
mod stall_hint;
mod start;

use nalgebra::DVector;

pub use generalized_alpha::GeneralizedAlpha;
pub use linear::BLOCK_SPARSE_MIN;
pub use rk4::Rk4;
pub use start::{initial_accelerations, initial_accelerations_with, struck_at_start_warning};

/// How Newton builds its iteration matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianMode {
    /// Analytic tangent pieces (elastic, damping, gyroscopic, loads, constraint Jacobians).
    #[default]
    Analytic,
    /// Central finite differences of the whole residual (fallback, slower).
    FiniteDifference,
}

/// How generalized-α treats the bodies' internal constraints (Euler-parameter norms).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InternalConstraints {
    /// Stabilized index 2 (GGL): the velocity rows θᵀθ̇ = 0 carry the multiplier, and the
    /// positions are put back on |θ| = 1 by the closed-form multiplier step (radial). Stable for
    /// every ρ∞ including 1.
    #[default]
    Stabilized,
    /// Index 3: the position rows |θ|² − 1 = 0, like the joints. Weakly unstable for ρ∞ = 1
    /// (the trapezoidal rule on index-3 constraints; Cardona & Géradin 1989).
    Index3,
}

/// How the sparse block A of the bordered Newton solve (the nodal coordinates of `acf`,
/// `linear` and `ffrf-full` bodies) is solved.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LinearSolver {
    /// Supernodal Cholesky (LU where A is not symmetric), factorised once per step size for the
    /// rotated S₀. Fastest up to several 100k DOF; memory and time grow with the factor's fill
    /// (≈ n^1.6 on 3-D meshes).
    #[default]
    Direct,
    /// Conjugate gradients preconditioned by smoothed-aggregation algebraic multigrid
    /// (`integrator/amg`), stopped at the relative residual `tolerance` \[-\]; memory and cost
    /// per solve O(nnz). Applies where A is the symmetric rotated S₀; other blocks (a spinning
    /// `ffrf-full` body's gyroscopic block) stay direct.
    Iterative {
        /// Relative residual ‖b − A x‖ / ‖b‖ at which CG stops \[-\].
        tolerance: f64,
    },
}

/// How the iteration matrix of a system without sparsely stored bodies is factorised (systems
/// with a full-order body always use the bordered sparse solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SystemSolve {
    /// Several dense bodies: [`SystemSolve::BodyBlocks`] where it applies and no body's kept
    /// matrix lives in body axes; otherwise dense LU for small systems, block-sparse LU from a
    /// measured size on (docs/runtime.md, "Many bodies: the block-sparse solve").
    #[default]
    Auto,
    /// Always the dense LU with its kept inverse.
    Dense,
    /// Always the sparse LU of the whole saddle-point matrix over the body graph.
    BlockSparse,
    /// Each body's block eliminated first, then the Schur complement over the joint rows
    /// (docs/theory.md §16.11), wherever the matrix has that structure (no load coupling two
    /// bodies); else as [`SystemSolve::Auto`] without it.
    BodyBlocks,
}

/// Settings of a run. Defaults ([`Settings::default`]) are given on each field; a scene's
/// `[simulation]` table overrides them (docs/scene-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Step size h \[s\] (outputs are written on this grid). Default 1e-3 s.
    pub step: f64,
    /// End time \[s\] of a run by [`crate::run::run`] and `simulate`. Default 1 s. The
    /// integrators' `step` does not read it: a program stepping the system itself decides when
    /// to stop (docs/runtime.md, "Embedding as a Rust library").
    pub end_time: f64,
    /// Spectral radius at infinity ρ∞ ∈ \[0, 1\] (generalized-α). Default 0.8.
    pub rho_inf: f64,
    /// Relative Newton tolerance on the coordinate increments and scaled constraint residuals
    /// \[-\]. Default 1e-10.
    pub tolerance: f64,
    /// Newton iterations per attempt before the step is halved. Default 12.
    pub max_iterations: usize,
    /// Reuse the factorised iteration matrix across iterations and steps while it converges.
    /// Default true.
    pub modified_newton: bool,
    /// How many times a failing step may be halved. Default 8.
    pub max_halvings: u32,
    /// Jacobian mode. Default [`JacobianMode::Analytic`].
    pub jacobian: JacobianMode,
    /// Treatment of the bodies' internal constraints. Default
    /// [`InternalConstraints::Stabilized`].
    pub internal_constraints: InternalConstraints,
    /// Offer Newton the positions extrapolated from the last two steps as a second start for the
    /// nodal coordinates of acf / linear FEM bodies (kept when its residual is smaller; default
    /// true, integrator/generalized_alpha.rs).
    pub extrapolated_predictor: bool,
    /// How the sparse block of the Newton matrix is solved. Default [`LinearSolver::Direct`].
    pub linear_solver: LinearSolver,
    /// The dense iteration matrix of docs/theory.md §16.7 (default true): kept in the body axes
    /// of the floating frames of unjointed reduced-FFRF and rigid bodies, so that it follows
    /// their rotation, and with the q-derivative of the velocity-level body rows. False: the
    /// earlier matrix (global axes, rows J only), for comparisons.
    pub body_axes: bool,
    /// Dense or block-sparse factorisation of systems of small bodies. Default
    /// [`SystemSolve::Auto`] (by size).
    pub system_solve: SystemSolve,
    /// Rank-one (good Broyden) updates of the kept iteration matrix between refreshes, at most
    /// this many before they are dropped (docs/theory.md §16.23). Default 0 (none).
    pub broyden_updates: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            step: 1e-3,
            end_time: 1.0,
            rho_inf: 0.8,
            tolerance: 1e-10,
            max_iterations: 12,
            modified_newton: true,
            max_halvings: 8,
            jacobian: JacobianMode::Analytic,
            internal_constraints: InternalConstraints::Stabilized,
            extrapolated_predictor: true,
            linear_solver: LinearSolver::Direct,
            body_axes: true,
            system_solve: SystemSolve::Auto,
            broyden_updates: 0,
        }
    }
}

/// State of the integration at time `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time \[s\].
    pub time: f64,
    /// Coordinates q.
    pub q: DVector<f64>,
    /// Velocities q̇.
    pub v: DVector<f64>,
    /// Accelerations q̈.
    pub a: DVector<f64>,
    /// Scaled Lagrange multipliers λ̃ (one per constraint row).
    pub lambda: DVector<f64>,
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Accepted steps (including sub-steps of halved steps).
    pub steps: u64,
    /// Newton iterations in total.
    pub newton_iterations: u64,
    /// Factorisations of the iteration matrix.
    pub factorizations: u64,
    /// Attempts that failed and were retried with half the step.
    pub rejected_steps: u64,
    /// Largest scaled constraint residual |g̃| after a step.
    pub max_constraint: f64,
    /// Attempts whose Newton started the nodal coordinates of acf / linear FEM bodies from the
    /// positions extrapolated from the last two steps (integrator/generalized_alpha.rs).
    pub linear_predictors: u64,
    /// CG iterations of the iterative linear solver ([`LinearSolver::Iterative`]), all solves.
    pub linear_iterations: u64,
    /// Iterative solves that stopped above their tolerance (at the iteration limit).
    pub linear_unconverged: u64,
}
