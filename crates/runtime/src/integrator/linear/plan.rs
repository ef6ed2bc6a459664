//! The plan of a factorisation, built from what the system says of its bodies
//! ([`crate::system::System::dense_coordinates`], [`crate::system::System::rotated_blocks`]):
//! which unknowns go to the sparse block A and which to the border, and whether A is the
//! rotated S₀ of the bodies' rotated blocks (`rotated.rs`) or its own sparse factorisation.

use std::sync::Arc;

use faer::sparse::{SparseColMat, Triplet};
use nalgebra::{Matrix3, Vector3};

use super::super::amg::CgCounts;
use super::super::sparse_factor::SymbolicCache;
use super::super::{LinearSolver, SystemSolve};
use super::bordered::{finish, finish_solved, push_constraints, ASolve};
use super::corrected::Correction;
use super::rotated::{structured_border, RotatedS0};
use super::Factor;
use crate::formulation::Triplets;
use crate::system::{ConstraintSet, RotatedAt, System};

/// How the iteration matrix of a system is factorised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SolvePath {
    /// Dense LU of the whole matrix (`../dense_lu.rs`): small systems of dense bodies.
    Dense,
    /// The bordered solve around the sparse block of full-order bodies (`bordered.rs`).
    Bordered,
    /// Sparse LU of the whole saddle-point matrix over the body graph (`block_sparse.rs`):
    /// systems of many dense bodies.
    BlockSparse,
}

/// Systems of several dense bodies with at least this many unknowns (coordinates and constraint
/// rows) are solved block-sparse under [`SystemSolve::Auto`]. Measured on the chain of flexible
/// links (bench-chain, 16 modes per link, 29 unknowns per link; CPU µs per step dense /
/// block-sparse): 3 links (87 unknowns) 31.7 / 44.8, 4 (116) 49.8 / 59.8, 6 (174) 81.0 / 80.4,
/// 16 (464) 519 / 219 (docs/runtime.md "Many bodies: the block-sparse solve").
pub const BLOCK_SPARSE_MIN: usize = 150;

/// The factorisation of `system`'s iteration matrix under the run's choice `choice` (the
/// bordered solve whenever a body is stored sparsely; else dense or block-sparse).
pub(crate) fn system_solve(system: &System, choice: SystemSolve) -> SolvePath {
    if system.is_sparse() {
        return SolvePath::Bordered;
    }
    match choice {
        SystemSolve::Dense => SolvePath::Dense,
        SystemSolve::BlockSparse => SolvePath::BlockSparse,
        // the path when the body blocks do not apply (`body_blocks_first`)
        SystemSolve::Auto | SystemSolve::BodyBlocks => {
            let unknowns = system.n_coordinates() + system.n_constraints();
            if system.bodies().len() > 1 && unknowns >= BLOCK_SPARSE_MIN {
                SolvePath::BlockSparse
            } else {
                SolvePath::Dense
            }
        }
    }
}

/// Whether the body-block solve (`body_blocks.rs`) is tried before [`system_solve`]'s path:
/// under [`SystemSolve::BodyBlocks`], and under [`SystemSolve::Auto`] for systems of several
/// dense bodies unless `body_axes` (a kept matrix in body axes, which the dense LU gives).
/// Measured (callgrind, docs/runtime.md): a refresh of the slider-crank's 54 × 54 matrix 4.5e5 →
/// 2.6e5 instructions, a solve of the 16-link chain 2.3e5 → 6.8e4.
pub(crate) fn body_blocks_first(system: &System, choice: SystemSolve, body_axes: bool) -> bool {
    if system.is_sparse() {
        return false;
    }
    match choice {
        SystemSolve::BodyBlocks => true,
        SystemSolve::Auto => system.bodies().len() > 1 && !body_axes,
        SystemSolve::Dense | SystemSolve::BlockSparse => false,
    }
}

/// Reuses the symbolic analysis of the factorisation of A while its pattern recurs, and the
/// factorisation of the constant S₀ of rotated bodies while the coefficients stay the same.
#[derive(Default)]
pub(crate) struct SparseCache {
    /// How S₀ is solved.
    pub(super) solver: LinearSolver,
    /// CG iterations of the iterative S₀ solves.
    pub(super) cg_counts: Arc<CgCounts>,
    pub(super) symbolic: SymbolicCache,
    /// The same for the joint-row Schur complement Σ of the body-block solve (`body_blocks.rs`).
    pub(super) sigma_symbolic: SymbolicCache,
    pub(super) triplets: Triplets,
    /// S₀ of the last [`ROTATED_KEPT`] step sizes (a halved step and the step it returns to
    /// each keep theirs).
    pub(super) rotated: Vec<RotatedS0>,
}

/// Coordinates whose column has more entries than this fraction of the dimension (and at
/// least [`DENSE_MIN`]) go to the border.
const DENSE_FRACTION: usize = 8;
/// Smallest entry count of a border column.
const DENSE_MIN: usize = 500;

/// The unknowns split into the sparse block and the border: `place[j]` = Ok(index in A) or
/// Err(index in the border), with the global index of each A and border unknown.
pub(super) struct Partition {
    pub(super) place: Vec<Result<usize, usize>>,
    pub(super) a_index: Vec<usize>,
    pub(super) b_index: Vec<usize>,
}

impl Partition {
    /// A partition from a predicate on the n coordinates; the dim − n multipliers go to the
    /// border.
    pub(super) fn new(n: usize, dim: usize, in_a: impl Fn(usize) -> bool) -> Partition {
        let mut place = Vec::with_capacity(dim);
        let (mut a_index, mut b_index) = (Vec::new(), Vec::new());
        for j in 0..dim {
            if j < n && in_a(j) {
                place.push(Ok(a_index.len()));
                a_index.push(j);
            } else {
                place.push(Err(b_index.len()));
                b_index.push(j);
            }
        }
        Partition {
            place,
            a_index,
            b_index,
        }
    }
}

/// The rotation of each coordinate triple of A (first index in A, rotation).
pub(super) fn rotation_blocks(
    rot: &[RotatedAt],
    part: &Partition,
) -> Option<Vec<(usize, Matrix3<f64>)>> {
    rot.iter()
        .flat_map(|r| {
            (r.first..r.first + r.len)
                .step_by(3)
                .map(move |k| (k, r.rotation))
        })
        .map(|(k, a)| {
            let first = part.place[k].ok()?;
            let whole = (1..3).all(|d| part.place[k + d] == Ok(first + d));
            whole.then_some((first, a))
        })
        .collect()
}

/// The reference position of every coordinate triple of A (the bodies' rotated blocks `rot`),
/// for the near-null space of the iterative solver; `None` if a block does not give them or
/// they do not cover A by triples.
pub(super) fn block_nodes(
    system: &System,
    part: &Partition,
    rot: &[RotatedAt],
) -> Option<Vec<Vector3<f64>>> {
    let mut out = vec![Vector3::zeros(); part.a_index.len() / 3];
    let mut filled = 0;
    for r in rot {
        let nodes = system.rotated_block_nodes(r)?;
        if nodes.len() * 3 != r.len {
            return None;
        }
        for (t, x) in nodes.into_iter().enumerate() {
            let k = part.place[r.first + 3 * t].ok()?;
            if !k.is_multiple_of(3) {
                return None;
            }
            out[k / 3] = x;
            filled += 1;
        }
    }
    (filled * 3 == part.a_index.len()).then_some(out)
}

impl SparseCache {
    /// A cache whose rotated S₀ blocks are solved by `solver`.
    pub(crate) fn new(solver: LinearSolver) -> SparseCache {
        SparseCache {
            solver,
            ..Default::default()
        }
    }

    /// An empty cache for the same solver that starts from this one's CG counts (for a
    /// snapshot of the integrator: the kept factorisations are recomputed from the same
    /// matrices when needed, so they give the same numbers).
    pub(crate) fn detached(&self) -> SparseCache {
        use std::sync::atomic::AtomicU64;
        let (iterations, solves, unconverged) = self.cg_counts.get();
        SparseCache {
            solver: self.solver,
            cg_counts: Arc::new(super::super::amg::CgCounts {
                iterations: AtomicU64::new(iterations),
                solves: AtomicU64::new(solves),
                unconverged: AtomicU64::new(unconverged),
            }),
            ..Default::default()
        }
    }

    /// (CG iterations, solves, unconverged solves) of the iterative S₀ solves so far.
    pub(crate) fn cg_counts(&self) -> (u64, u64, u64) {
        self.cg_counts.get()
    }

    /// Factorises `[c_m M + c_d C + c_k K, J̃ᵀ; J̃, 0]` of `system` at (t, q, q̇) by the bordered
    /// sparse solve; `None` if it is singular. First the cheap refresh of a kept rotated S₀,
    /// else the partition of the assembled matrix and the solve of its block.
    pub(crate) fn factor(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
    ) -> Option<Factor> {
        let rot = system.rotated_blocks(q, v, coeffs);
        if let Some(f) = rot
            .as_deref()
            .and_then(|rot| self.refresh_rotated(system, t, q, v, c, coeffs, rot))
        {
            return Some(f);
        }
        let n = system.n_coordinates();
        self.triplets.clear();
        system.iteration_triplets(t, q, v, coeffs, &mut self.triplets);
        push_constraints(&mut self.triplets, c, n);
        let part = self.partition(system, n + c.residual.len(), rot.as_deref());
        let na = part.a_index.len();
        let mut cheap = false;
        let mut kept = None;
        // a block with a state-dependent rest E is solved by iterating with S₀ if it lies
        // contiguously in A (docs/theory.md §16.12), else A is factorised itself
        let corrected = rot.as_deref().map(|rot| Correction::of(rot, &part));
        let rotated_usable = !matches!(corrected, Some(Err(())));
        let correction = corrected.and_then(Result::ok).flatten();
        let lu_a = if na == 0 {
            None
        } else if let Some((s0, blocks, whole, k)) = rot
            .as_deref()
            .filter(|_| rotated_usable)
            .and_then(|rot| self.rotated_s0(system, t, q, v, coeffs, &part, rot))
        {
            cheap = whole;
            kept = Some(k);
            Some(ASolve::Rotated {
                lu: s0,
                blocks,
                correction,
            })
        } else {
            let tr = &self.triplets;
            let a_entries: Vec<Triplet<usize, usize, f64>> = (0..tr.len())
                .filter_map(|e| match (part.place[tr.rows[e]], part.place[tr.cols[e]]) {
                    (Ok(r), Ok(s)) => Some(Triplet::new(r, s, tr.vals[e])),
                    _ => None,
                })
                .collect();
            let mat = SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &a_entries).ok()?;
            Some(ASolve::Own(Box::new(self.symbolic.factor(&mat)?)))
        };
        match kept {
            // the rotated S₀'s kept border solve serves this factorisation too
            Some(k) => {
                let border = &mut self.rotated[k].border;
                finish_solved(&self.triplets, part, lu_a, cheap, |lu_a, b| match lu_a {
                    Some(ASolve::Rotated {
                        lu,
                        blocks,
                        correction: None,
                    }) => structured_border(lu, blocks, border, b),
                    Some(lu) => lu.solve_in_place(b),
                    None => {}
                })
            }
            None => finish(&self.triplets, part, lu_a, cheap),
        }
    }

    /// The border of the assembled matrix (`self.triplets`, `dim` unknowns): the dense
    /// coordinates the system names, coordinate columns with many entries, and every
    /// multiplier.
    fn partition(&self, system: &System, dim: usize, rot: Option<&[RotatedAt]>) -> Partition {
        let n = system.n_coordinates();
        let border = system.dense_coordinates();
        let mut count = vec![0usize; n];
        for &j in &self.triplets.cols {
            if j < n {
                count[j] += 1;
            }
        }
        // the nodal coordinates of rotated bodies stay in A however many neighbours a node
        // has (a tet10 vertex of high valence has ≈ 660 entries per column)
        for r in rot.into_iter().flatten() {
            count[r.first..r.first + r.len]
                .iter_mut()
                .for_each(|x| *x = 0);
        }
        let limit = (dim / DENSE_FRACTION).max(DENSE_MIN);
        Partition::new(n, dim, |j| !border[j] && count[j] <= limit)
    }
}
