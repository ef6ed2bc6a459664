//! Residuals of the fixed-interface normal modes against the problem they solve: the
//! constrained eigenproblem `K̄φ − λM̄φ + Cᵀμ = 0, Cφ = 0` (docs/theory.md §13.2), with C the
//! interface constraints — every DOF of an RBE2 node, the six mean-motion rows of an RBE3
//! interface. With the best multipliers μ the residual is the part of `K̄φ − λM̄φ` outside the
//! range of Cᵀ, `P(K̄φ − λM̄φ)`, P the orthogonal projector that zeroes the RBE2 node DOFs and
//! removes `G_Bᵀ(G_B G_Bᵀ)⁻¹G_B` on each RBE3 interface's nodes (interfaces are disjoint, so
//! the projections are independent). Reported relative to `‖P K̄φ‖`.

use faer::{Mat, MatRef};

use crate::assembly::FeMatrices;
use crate::interface::{Interface, InterfaceKind};
use crate::reduced::{apply_mass, apply_stiffness};

use super::rbe3::Rbe3Rows;
use super::CbError;

/// One RBE3 interface's rows with the inverse of `G Gᵀ` (6×6).
struct Rbe3Projector {
    rows: Rbe3Rows,
    inv_ggt: Mat<f64>,
}

impl Rbe3Projector {
    fn new(itf: &Interface, coords: &[[f64; 3]]) -> Result<Self, CbError> {
        let rows = Rbe3Rows::new(itf, coords)?;
        let ggt = &rows.g * rows.g.transpose();
        let (ev, q) = crate::modes::symmetric_eigen(&ggt);
        let inv_ggt = Mat::from_fn(6, 6, |a, b| {
            (0..6).map(|k| q[(a, k)] * q[(b, k)] / ev[k]).sum()
        });
        Ok(Self { rows, inv_ggt })
    }

    /// v ← v − Gᵀ (G Gᵀ)⁻¹ G v on the interface's DOFs.
    fn project(&self, v: &mut [f64]) {
        let g = &self.rows.g;
        let x: Vec<f64> = self
            .rows
            .nodes
            .iter()
            .flat_map(|&a| (0..3).map(move |c| 3 * a + c))
            .map(|d| v[d])
            .collect();
        let y: Vec<f64> = (0..6)
            .map(|r| (0..x.len()).map(|c| g[(r, c)] * x[c]).sum())
            .collect();
        let z: Vec<f64> = (0..6)
            .map(|a| (0..6).map(|b| self.inv_ggt[(a, b)] * y[b]).sum())
            .collect();
        for (k, &a) in self.rows.nodes.iter().enumerate() {
            for c in 0..3 {
                let col = 3 * k + c;
                v[3 * a + c] -= (0..6).map(|r| g[(r, col)] * z[r]).sum::<f64>();
            }
        }
    }
}

/// `‖P(K̄φ − λM̄φ)‖ / ‖P K̄φ‖` of each column φ of `phi` (3n × k) with eigenvalue `lambda`
/// (rad²/s²) against the problem with `interfaces` fixed (see the module documentation).
pub fn fixed_interface_residuals(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    phi: &Mat<f64>,
    lambda: &[f64],
) -> Result<Vec<f64>, CbError> {
    let kp = apply_stiffness(&fe.stiffness, phi.as_ref());
    let mp = apply_mass(&fe.mass_scalar, phi.as_ref());
    residuals_of_products(nodes, interfaces, kp.as_ref(), mp.as_ref(), lambda)
}

/// [`fixed_interface_residuals`] from the products `K̄φ` and `M̄φ` (3n × k each) of the modes,
/// for a caller that has formed them anyway.
pub(super) fn residuals_of_products(
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    kp: MatRef<'_, f64>,
    mp: MatRef<'_, f64>,
    lambda: &[f64],
) -> Result<Vec<f64>, CbError> {
    let projectors = interfaces
        .iter()
        .filter(|i| i.kind == InterfaceKind::Rbe3)
        .map(|i| Rbe3Projector::new(i, nodes))
        .collect::<Result<Vec<_>, _>>()?;
    let clamped: Vec<usize> = interfaces
        .iter()
        .filter(|i| i.kind == InterfaceKind::Rbe2)
        .flat_map(|i| i.nodes.iter().map(|&a| a as usize))
        .collect();
    let project = |v: &mut [f64]| {
        for &a in &clamped {
            v[3 * a..3 * a + 3].fill(0.0);
        }
        for p in &projectors {
            p.project(v);
        }
    };
    let n3 = kp.nrows();
    Ok((0..kp.ncols())
        .map(|j| {
            let mut r: Vec<f64> = (0..n3)
                .map(|i| kp[(i, j)] - lambda[j] * mp[(i, j)])
                .collect();
            let mut k: Vec<f64> = (0..n3).map(|i| kp[(i, j)]).collect();
            project(&mut r);
            project(&mut k);
            let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let (nr, nk) = (norm(&r), norm(&k));
            if nk > 0.0 {
                nr / nk
            } else {
                nr
            }
        })
        .collect())
}
