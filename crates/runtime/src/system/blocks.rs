//! What the linear solver and the predictor learn of the bodies, through the system and in
//! global indices: which bodies are sparse, which coordinates have dense columns, the rotated
//! iteration blocks ([`crate::formulation::RotatedBlock`]) and their pieces, and which
//! coordinates are absolute nodal positions. The integrator builds its plan from these
//! descriptions (integrator/linear/plan.rs) and never reaches into a body.

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};

use super::System;
use crate::formulation::{capability, BlockCorrection, RotatedBlock, Triplets};

/// The rotated iteration block of one body at one state, in global indices.
#[derive(Debug, Clone)]
pub(crate) struct RotatedAt {
    /// Index of the body.
    pub body: usize,
    /// First global coordinate of the block.
    pub first: usize,
    /// Number of coordinates of the block (a multiple of 3).
    pub len: usize,
    /// The rotation A of every coordinate triple.
    pub rotation: Matrix3<f64>,
    /// Whether the block is the whole body.
    pub whole: bool,
    /// The state-dependent rest E of the block, `R (S₀ + E) Rᵀ` ([`RotatedBlock::correction`],
    /// docs/theory.md §16.12); `None` if the block is `R S₀ Rᵀ`.
    pub correction: Option<Arc<dyn BlockCorrection>>,
}

impl System {
    /// True if a body is too large for dense matrices ([`crate::formulation::SparseBody`]); the
    /// integrators then use [`System::dynamic_residual`] and [`System::iteration_triplets`].
    pub fn is_sparse(&self) -> bool {
        self.bodies.iter().any(|b| b.sparse().is_some())
    }

    /// Coordinates (n) that a sparse factorisation must keep out of its block: every coordinate
    /// of a dense body, and the dense coordinates of sparse ones.
    pub(crate) fn dense_coordinates(&self) -> Vec<bool> {
        let mut dense = vec![false; self.n];
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            match b.sparse() {
                None => dense[r].iter_mut().for_each(|x| *x = true),
                Some(s) => s
                    .dense_coordinates()
                    .into_iter()
                    .for_each(|k| dense[r.start + k] = true),
            }
        }
        dense
    }

    /// The rotated iteration blocks of the sparse bodies at (q, q̇) for the coefficients
    /// `[c_m, c_d, c_k]`; `None` if a sparse body has none at this state (it then needs its own
    /// factorisation). Dense bodies have none and are left out.
    pub(crate) fn rotated_blocks(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
    ) -> Option<Vec<RotatedAt>> {
        let mut out = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            let Some(sparse) = b.sparse() else { continue };
            let block = sparse.rotated_block()?;
            let r = self.range(i);
            let (nb, first) = (r.len(), block.first());
            let rotation = block.rotation(&q[r.clone()], &v[r.clone()], coeffs)?;
            if first > nb || (nb - first) % 3 != 0 {
                return None;
            }
            let correction = block.correction(&q[r.clone()], &v[r.clone()], coeffs);
            out.push(RotatedAt {
                body: i,
                first: r.start + first,
                len: nb - first,
                rotation,
                whole: first == 0,
                correction,
            });
        }
        Some(out)
    }

    /// The block of body `body` (which has one, see [`System::rotated_blocks`]).
    fn block_of(&self, body: usize) -> &dyn RotatedBlock {
        self.bodies[body]
            .sparse()
            .and_then(|s| s.rotated_block())
            .expect("a body listed by rotated_blocks has a rotated block")
    }

    /// The reference position \[m\] of the node of every coordinate triple of `block`;
    /// `None` if its triples are not all nodes ([`RotatedBlock::nodes`]).
    pub(crate) fn rotated_block_nodes(&self, block: &RotatedAt) -> Option<Vec<Vector3<f64>>> {
        self.block_of(block.body).nodes()
    }

    /// Appends the constant S₀ of every block in `blocks` (global indices).
    pub(crate) fn rotated_s0(&self, blocks: &[RotatedAt], coeffs: [f64; 3], out: &mut Triplets) {
        for b in blocks {
            self.block_of(b.body).s0(coeffs, self.offsets[b.body], out);
        }
    }

    /// Appends the bodies' part of `c_m M + c_d C + c_k K` outside the blocks `blocks`: the
    /// whole iteration matrix of a body without a block, the entries outside its block of one
    /// with a block (no loads).
    pub(crate) fn iteration_outside_blocks(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
        blocks: &[RotatedAt],
        out: &mut Triplets,
    ) {
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            let (qb, vb) = (&q[r.clone()], &v[r.clone()]);
            if blocks.iter().any(|k| k.body == i) {
                self.block_of(i).outside(qb, vb, coeffs, r.start, out);
            } else {
                capability::iteration_triplets(b.as_ref(), qb, vb, coeffs, r.start, out);
            }
        }
    }

    /// The floating frames (global indices of r₀ and θ) of the dense bodies whose kept iteration
    /// matrix may follow their rotation in body axes (docs/theory.md §16.7): bodies offering
    /// [`crate::formulation::FloatingFrameCoordinates`] that no joint holds. A joint's rows are
    /// written in its own (often global) axes, so for a jointed body the body-axes form would
    /// turn the rows' translation columns instead of the frame block; such bodies keep the
    /// global form.
    pub(crate) fn body_axes_frames(&self) -> Vec<(usize, usize)> {
        let jointed = |i: usize| {
            self.joints.iter().any(|j| {
                j.markers
                    .iter()
                    .any(|m| matches!(m, super::MarkerRef::Body { body, .. } if *body == i))
            })
        };
        self.bodies
            .iter()
            .enumerate()
            .filter(|(i, b)| b.sparse().is_none() && !jointed(*i))
            .filter_map(|(i, b)| {
                let f = b.floating_frame()?;
                let start = self.offsets[i];
                Some((start + f.position, start + f.euler))
            })
            .collect()
    }

    /// Coordinates (n) that are absolute nodal positions of a mesh (acf, linear FEM bodies,
    /// without their dense coordinates), for the position-extrapolating predictor.
    pub fn absolute_nodal_coordinates(&self) -> Vec<bool> {
        let mut mask = vec![false; self.n];
        for (i, b) in self.bodies.iter().enumerate() {
            if !b.kind().has_absolute_nodal_coordinates() {
                continue;
            }
            let r = self.range(i);
            mask[r.clone()].iter_mut().for_each(|m| *m = true);
            for k in b
                .sparse()
                .map(|s| s.dense_coordinates())
                .unwrap_or_default()
            {
                mask[r.start + k] = false;
            }
        }
        mask
    }

    /// Name of body `i`, or `?` if there is none.
    pub fn body_name(&self, i: usize) -> &str {
        self.bodies.get(i).map_or("?", |b| b.name())
    }
}
