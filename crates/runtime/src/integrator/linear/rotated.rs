//! The rotated block `A = R S₀ Rᵀ` of bodies with a [`crate::formulation::RotatedBlock`]: S₀
//! factorised once per set of coefficients (the last [`ROTATED_KEPT`] kept), the cheap refresh
//! that recomputes only the rotations and the border, and the structured border solve.

use std::sync::Arc;

use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, MatMut};
use nalgebra::{DMatrix, Matrix3, Vector3};

use super::super::amg::AmgCg;
use super::super::sparse_factor::{is_symmetric, SparseFactor};
use super::super::LinearSolver;
use super::bordered::{finish_solved, push_constraints, rotate, ASolve};
use super::corrected::Correction;
use super::plan::{block_nodes, rotation_blocks, Partition, SparseCache};
use super::Factor;
use crate::formulation::Triplets;
use crate::system::{ConstraintSet, RotatedAt, System};

/// Factorisations of S₀ kept for different step sizes.
pub(super) const ROTATED_KEPT: usize = 3;

/// The factorisation of S₀ for one set of coefficients.
pub(super) struct RotatedS0 {
    pub(super) coeffs: [f64; 3],
    /// Global index of each A unknown.
    pub(super) a_index: Vec<usize>,
    /// Largest |diagonal entry| of S₀ (the scale of [`NEGLIGIBLE_LOAD`]).
    pub(super) diag_max: f64,
    pub(super) factor: Arc<SparseFactor>,
    /// S₀⁻¹ (w ⊗ I₃) of the last translation-like border (node weights w), see
    /// [`structured_border`].
    pub(super) border: Option<(Vec<f64>, Mat<f64>)>,
}

/// Load-tangent entries inside the block of rotated bodies that are smaller than this fraction
/// of S₀'s largest diagonal entry are left out of the iteration matrix (e.g. the frame part
/// F·lever of a force on an averaging interface), so that the block keeps its rotated form;
/// modified Newton converges to the same solution. Larger ones make A its own factorisation.
const NEGLIGIBLE_LOAD: f64 = 1e-9;

impl SparseCache {
    /// The solver of S₀ (`mat`, the A block of the bodies `rot`): AMG-CG with the bodies'
    /// reference node positions if asked for and S₀ is symmetric, else its factorisation.
    pub(super) fn s0_solver(
        &mut self,
        system: &System,
        part: &Partition,
        rot: &[RotatedAt],
        mat: &SparseColMat<usize, f64>,
    ) -> Option<SparseFactor> {
        if let LinearSolver::Iterative { tolerance } = self.solver {
            if is_symmetric(mat) {
                let nodes = block_nodes(system, part, rot);
                if let Some(amg) =
                    AmgCg::new(mat, nodes.as_deref(), tolerance, self.cg_counts.clone())
                {
                    return Some(SparseFactor::Iterative(Box::new(amg)));
                }
            }
        }
        self.symbolic.factor(mat)
    }

    /// The cheap refresh of a system whose sparse block is the rotated S₀ of an earlier
    /// factorisation at the same coefficients: only the rotations and the border are recomputed
    /// (the bodies' sparse matrices are not assembled again); `None` if that does not apply.
    #[allow(clippy::too_many_arguments)] // the state and the rotated blocks of one factorisation
    pub(super) fn refresh_rotated(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        c: &ConstraintSet,
        coeffs: [f64; 3],
        rot: &[RotatedAt],
    ) -> Option<Factor> {
        if rot.is_empty() {
            return None;
        }
        let n = system.n_coordinates();
        let dim = n + c.residual.len();
        let mut in_a = vec![false; n];
        for r in rot {
            in_a[r.first..r.first + r.len]
                .iter_mut()
                .for_each(|x| *x = true);
        }
        let part = Partition::new(n, dim, |j| in_a[j]);
        let cached = self
            .rotated
            .iter()
            .position(|r| r.coeffs == coeffs && r.a_index == part.a_index)?;
        let (s0, diag_max) = (
            self.rotated[cached].factor.clone(),
            self.rotated[cached].diag_max,
        );
        self.triplets.clear();
        system.iteration_outside_blocks(q, v, coeffs, rot, &mut self.triplets);
        system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut self.triplets);
        push_constraints(&mut self.triplets, c, n);
        let tr = &self.triplets;
        let inside = |e: usize| part.place[tr.rows[e]].is_ok() && part.place[tr.cols[e]].is_ok();
        if (0..tr.len()).any(|e| inside(e) && tr.vals[e].abs() > NEGLIGIBLE_LOAD * diag_max) {
            return None;
        }
        let blocks = rotation_blocks(rot, &part)?;
        let correction = Correction::of(rot, &part).ok()?;
        let cheap = rot.iter().all(|r| r.whole);
        let border = &mut self.rotated[cached].border;
        finish_solved(
            &self.triplets,
            part,
            Some(ASolve::Rotated {
                lu: s0,
                blocks,
                correction,
            }),
            cheap,
            |lu_a, b| match lu_a {
                Some(ASolve::Rotated {
                    lu,
                    blocks,
                    correction: None,
                }) => structured_border(lu, blocks, border, b),
                Some(lu) => lu.solve_in_place(b),
                None => {}
            },
        )
    }

    /// S₀'s factorisation, the rotation blocks, whether the blocks are whole bodies and S₀'s
    /// index in the cache, if every A unknown belongs to a body with a rotated iteration block
    /// and the loads add at most negligible entries to A (S₀ cached per coefficients).
    #[allow(clippy::type_complexity, clippy::too_many_arguments)] // one rotated factorisation
    pub(super) fn rotated_s0(
        &mut self,
        system: &System,
        t: f64,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
        part: &Partition,
        rot: &[RotatedAt],
    ) -> Option<(Arc<SparseFactor>, Vec<(usize, Matrix3<f64>)>, bool, usize)> {
        let covered: usize = rot.iter().map(|r| r.len).sum();
        if covered != part.a_index.len() {
            return None;
        }
        let blocks = rotation_blocks(rot, part)?;
        let found = self
            .rotated
            .iter()
            .position(|r| r.coeffs == coeffs && r.a_index == part.a_index);
        let k = match found {
            Some(k) => k,
            None => {
                let mut s0 = Triplets::new();
                system.rotated_s0(rot, coeffs, &mut s0);
                let mut diag_max = 0.0f64;
                let mut entries = Vec::with_capacity(s0.len());
                for e in 0..s0.len() {
                    let (r, c) = (part.place[s0.rows[e]].ok()?, part.place[s0.cols[e]].ok()?);
                    if r == c {
                        diag_max = diag_max.max(s0.vals[e].abs());
                    }
                    entries.push(Triplet::new(r, c, s0.vals[e]));
                }
                let na = part.a_index.len();
                let mat =
                    SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &entries).ok()?;
                let factor = Arc::new(self.s0_solver(system, part, rot, &mat)?);
                if self.rotated.len() >= ROTATED_KEPT {
                    self.rotated.remove(0);
                }
                self.rotated.push(RotatedS0 {
                    coeffs,
                    a_index: part.a_index.clone(),
                    diag_max,
                    factor,
                    border: None,
                });
                self.rotated.len() - 1
            }
        };
        let r = &self.rotated[k];
        let mut loads = Triplets::new();
        system.load_triplets(t, q, v, coeffs[1], coeffs[2], &mut loads);
        let limit = NEGLIGIBLE_LOAD * r.diag_max;
        let inside = |e: usize| {
            part.place[loads.rows[e]].is_ok()
                && part.place[loads.cols[e]].is_ok()
                && loads.vals[e].abs() > limit
        };
        if (0..loads.len()).any(inside) {
            return None;
        }
        Some((r.factor.clone(), blocks, rot.iter().all(|r| r.whole), k))
    }
}

/// A⁻¹ B in place for A = R S₀ Rᵀ (the rotated block: `lu` = S₀, `blocks` = the rotation of
/// each coordinate triple of A). When every triple t of B is w_t C (one 3×k block C; e.g. the
/// constant J̃ᵀ rows w ⊗ I₃ of a joint on an averaging marker) and all triples share one
/// rotation A, then A⁻¹ B = R S₀⁻¹ (w ⊗ I₃) Aᵀ C, and S₀⁻¹ (w ⊗ I₃) is kept in `cache` for the
/// next refresh with the same weights: a cheap refresh then solves nothing (measured on the
/// 60k bench-full acf scene: 87 ms of a 290 ms step). Otherwise the general rotated solve.
pub(super) fn structured_border(
    lu: &SparseFactor,
    blocks: &[(usize, Matrix3<f64>)],
    cache: &mut Option<(Vec<f64>, Mat<f64>)>,
    mut b: MatMut<'_, f64>,
) {
    let (na, k) = (b.nrows(), b.ncols());
    let general = |mut b: MatMut<'_, f64>| {
        rotate(&mut b, blocks, true);
        lu.solve_in_place(b.as_mut());
        rotate(&mut b, blocks, false);
    };
    let Some(&(_, a)) = blocks.first() else {
        return general(b);
    };
    if k == 0 || blocks.len() * 3 != na || blocks.iter().any(|(_, r)| *r != a) {
        return general(b);
    }
    // C = the largest triple block, w_t = <B_t, C> / |C|²
    let block_norm = |s: usize| -> f64 {
        (0..3)
            .map(|d| (0..k).map(|c| b[(s + d, c)].powi(2)).sum::<f64>())
            .sum()
    };
    let (mut top, mut top_norm) = (blocks[0].0, 0.0f64);
    for &(s, _) in blocks {
        let x = block_norm(s);
        if x > top_norm {
            (top, top_norm) = (s, x);
        }
    }
    if top_norm == 0.0 {
        return; // B = 0: A⁻¹ B = 0
    }
    let cmat = DMatrix::from_fn(3, k, |d, c| b[(top + d, c)]);
    let mut w = Vec::with_capacity(blocks.len());
    for &(s, _) in blocks {
        let dot: f64 = (0..3)
            .map(|d| (0..k).map(|c| b[(s + d, c)] * cmat[(d, c)]).sum::<f64>())
            .sum();
        let wt = dot / top_norm;
        let off: f64 = (0..3)
            .map(|d| {
                (0..k)
                    .map(|c| (b[(s + d, c)] - wt * cmat[(d, c)]).powi(2))
                    .sum::<f64>()
            })
            .sum();
        if off > 1e-26 * top_norm {
            return general(b);
        }
        w.push(wt);
    }
    let y = match cache {
        Some((cw, y)) if *cw == w => y,
        _ => {
            let mut y = Mat::<f64>::zeros(na, 3);
            for (&(s, _), &wt) in blocks.iter().zip(&w) {
                for d in 0..3 {
                    y[(s + d, d)] = wt;
                }
            }
            lu.solve_in_place(y.as_mut());
            if !(0..3).all(|c| (0..na).all(|r| y[(r, c)].is_finite())) {
                *cache = None;
                return general(b);
            }
            &cache.insert((w, y)).1
        }
    };
    let atc = a.transpose() * cmat;
    for &(s, _) in blocks {
        let yt = Matrix3::from_fn(|r, c| y[(s + r, c)]);
        let ay = a * yt;
        for c in 0..k {
            let v = ay * Vector3::new(atc[(0, c)], atc[(1, c)], atc[(2, c)]);
            for d in 0..3 {
                b[(s + d, c)] = v[d];
            }
        }
    }
}
