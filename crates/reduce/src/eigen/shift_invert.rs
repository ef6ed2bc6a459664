//! Sparse Cholesky of K̄ − σM̄ (faer supernodal) and block solves: the shift-invert operator.

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::pencil::Pencil;
use super::supernodal_solve::SupernodalFactor;
use super::EigenStats;

/// Fill-reducing ordering of the factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    /// AMD on the n×n node graph, expanded to the 3 DOFs of each node (cheaper ordering, DOF
    /// triplets stay together in supernodes).
    NodeAmd,
    /// faer's AMD on the full 3n×3n pattern.
    DofAmd,
    /// Nested dissection (recursive BFS level-structure bisection with minimum-vertex-cover
    /// separators) of the node graph, AMD on the leaves, expanded to the 3 DOFs of each node.
    /// Less fill than node AMD on large 3-D meshes (≈300k DOF), more on small slender ones.
    NestedDissection,
    /// Multilevel nested dissection of the node graph (heavy-edge-matching coarsening, greedy
    /// initial bisections, vertex-separator Fiduccia–Mattheyses refinement at every level, AMD on
    /// the leaves), expanded to the 3 DOFs of each node. METIS-like quality.
    MultilevelDissection,
    /// Node AMD and the BFS nested dissection, and from 50k nodes on also the multilevel one;
    /// keeps the one with the smallest factor, counted on the node graph (costs the extra
    /// orderings and one elimination-tree pass each). Default.
    #[default]
    Auto,
}

/// Why the factorisation failed.
pub(crate) enum FactorError {
    /// A non-positive pivot.
    NotPositiveDefinite,
    /// Out of memory / index overflow.
    Faer(String),
}

/// The Cholesky factor of K̄ − σM̄ with its symbolic structure.
pub(crate) struct ShiftInvert {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// Fill-reducing permutation (`perm[k]` = row eliminated k-th), for the supernodal solve.
    perm: Vec<usize>,
}

impl ShiftInvert {
    /// Builds K̄ − σM̄, orders, and factorises it.
    pub(crate) fn new(
        pencil: &Pencil,
        sigma: f64,
        ordering: Ordering,
        par: Par,
        stats: &mut EigenStats,
    ) -> Result<Self, FactorError> {
        let t = Instant::now();
        let a = pencil.shifted_lower(sigma);
        stats.assemble_shifted_seconds += t.elapsed().as_secs_f64();

        let t = Instant::now();
        let symbolic = symbolic_factor(pencil, &a, ordering)?;
        stats.symbolic_seconds += t.elapsed().as_secs_f64();

        let t = Instant::now();
        let mut values = Vec::new();
        values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|_| FactorError::Faer("out of memory for the Cholesky factor".into()))?;
        values.resize(symbolic.len_val(), 0.0);
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
        let mut mem = MemBuffer::try_new(req)
            .map_err(|_| FactorError::Faer("out of memory (scratch)".into()))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|_| FactorError::NotPositiveDefinite)?;
        stats.numeric_seconds += t.elapsed().as_secs_f64();
        stats.factor_nnz = values.len();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(FactorError::NotPositiveDefinite);
        }
        let perm = match symbolic.perm() {
            Some(p) => p.arrays().0.to_vec(),
            None => (0..symbolic.nrows()).collect(),
        };
        Ok(Self {
            symbolic,
            values,
            perm,
        })
    }

    /// rhs ← (K̄ − σM̄)⁻¹ rhs for a block of right-hand sides.
    ///
    /// Sequential: a supernodal factor goes through the row-packed kernels of
    /// [`super::supernodal_solve`] (at 60k DOF, b = 4: ≈ 50 ms per block against 93 ms with faer's
    /// multi-right-hand-side solve, whose threads did not help either); a simplicial one (small
    /// problems) through faer.
    pub(crate) fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        if let SymbolicCholeskyRaw::Supernodal(sym) = self.symbolic.raw() {
            SupernodalFactor {
                symbolic: sym,
                values: &self.values,
                perm: &self.perm,
            }
            .solve_in_place(rhs);
            return;
        }
        self.solve_in_place_faer(rhs);
    }

    /// rhs ← (K̄ − σM̄)⁻¹ rhs with faer's own solve (any factor kind).
    fn solve_in_place_faer(&self, rhs: MatMut<'_, f64>) {
        let k = rhs.ncols();
        let req = self.symbolic.solve_in_place_scratch::<f64>(k, Par::Seq);
        let mut mem = MemBuffer::new(req);
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut mem),
        );
    }
}

/// Node count from which [`Ordering::Auto`] also tries the multilevel nested dissection
/// (≈ 150k DOF; the 60k-DOF block has 20k nodes, the 300k one 100k).
const MULTILEVEL_MIN_NODES: usize = 50_000;

/// Fill-reducing ordering and symbolic Cholesky of `a` (lower triangle of K̄ − σM̄).
///
/// [`Ordering::Auto`] computes its candidate node orders on one node graph and keeps the one with the
/// smallest node-level factor (exactly 9 × its strict lower part + 6n entries at DOF level, before
/// supernode relaxation), so only one DOF-level symbolic factorisation is done (≈ 0.12 s at 60k).
fn symbolic_factor(
    pencil: &Pencil,
    a: &SparseColMat<usize, f64>,
    ordering: Ordering,
) -> Result<SymbolicCholesky<usize>, FactorError> {
    let nd = pencil.dofs();
    let node_order = match ordering {
        Ordering::DofAmd => None,
        Ordering::NodeAmd => Some(node_amd(pencil.node_graph().as_ref())?),
        Ordering::NestedDissection => Some(super::ordering::nested_dissection(
            pencil.node_graph().as_ref(),
        )?),
        Ordering::MultilevelDissection => Some(super::multilevel::multilevel_nested_dissection(
            pencil.node_graph().as_ref(),
        )?),
        Ordering::Auto => {
            let g = pencil.node_graph();
            let mut best: Option<(usize, Vec<usize>)> = None;
            // candidates in order of preference on ties; the multilevel dissection only on large
            // graphs, where it pays for its ordering time (measured, eigen_split: 300k DOF fill
            // −16.5 % against the BFS dissection, numeric factor 53 → 36 s, total 78.6 → 60.2 s;
            // 60k DOF fill −5.9 % against AMD but 0.3 s more ordering for 0.03 s less factor)
            let mut candidates = vec![node_amd(g.as_ref())?];
            if g.nrows() >= MULTILEVEL_MIN_NODES {
                candidates.push(super::multilevel::multilevel_nested_dissection(g.as_ref())?);
            }
            candidates.push(super::ordering::nested_dissection(g.as_ref())?);
            for order in candidates {
                let fill = super::ordering::factor_nnz(g.as_ref(), &order)?;
                if best.as_ref().is_none_or(|(f, _)| fill < *f) {
                    best = Some((fill, order));
                }
            }
            best.map(|(_, order)| order)
        }
    };
    let node_perm = node_order.map(|o| expand_to_dofs(&o));
    let ord = match &node_perm {
        None => SymmetricOrdering::Amd,
        Some((fwd, inv)) => {
            SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(fwd, inv, nd))
        }
    };
    factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        ord,
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))
}

/// AMD order of the node graph `g` (`fwd[k]` = node eliminated k-th).
fn node_amd(g: SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>, FactorError> {
    let n = g.nrows();
    let mut fwd = vec![0usize; n];
    let mut inv = vec![0usize; n];
    let nnz = g.compute_nnz();
    let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(n, nnz))
        .map_err(|_| FactorError::Faer("out of memory (ordering)".into()))?;
    amd::order(
        &mut fwd,
        &mut inv,
        g,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|e| FactorError::Faer(format!("{e:?}")))?;
    Ok(fwd)
}

/// Node permutation (`fwd[k]` = k-th node) to (forward, inverse) DOF permutations.
fn expand_to_dofs(fwd: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n = fwd.len();
    let mut fwd3 = vec![0usize; 3 * n];
    let mut inv3 = vec![0usize; 3 * n];
    for (k, &node) in fwd.iter().enumerate() {
        for c in 0..3 {
            fwd3[3 * k + c] = 3 * node + c;
            inv3[3 * node + c] = 3 * k + c;
        }
    }
    (fwd3, inv3)
}
