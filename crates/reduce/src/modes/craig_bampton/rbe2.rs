//! RBE2 (rigid) interfaces: the interface motion `T_B` and the static modes
//! `[T_all; −K_ii⁻¹ K_ib T_all]` (docs/theory.md §13.2). [`static_modes`] factorises `K_ii` on
//! its own (faer's sparse Cholesky: the free-function path); the Craig–Bampton basis solves the
//! same right-hand sides with the factor of its fixed-interface eigen solve (docs/theory.md §13.17).

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};

use crate::assembly::FeMatrices;
use crate::interface::Interface;
use crate::reduced::apply_stiffness;

use super::{CbError, CbOrigin};

/// RBE2 static modes (all interfaces rigid) for the columns `origins`; every other interface
/// is held fixed. `boundary[a]` marks the nodes of all interfaces.
pub(super) fn static_modes(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    boundary: &[bool],
    origins: &[CbOrigin],
) -> Result<Mat<f64>, CbError> {
    let n = boundary.len();
    let ns = origins.len();
    let mut psi = interface_motions(nodes, interfaces, origins);
    if ns == 0 {
        return Ok(psi);
    }
    // interior part: K_ii x = −(K̄ T)_i
    let interior: Vec<usize> = (0..n).filter(|&a| !boundary[a]).collect();
    if interior.is_empty() {
        return Ok(psi);
    }
    let kt = apply_stiffness(&fe.stiffness, psi.as_ref());
    let ni = interior.len();
    let mut rhs = Mat::from_fn(3 * ni, ns, |r, c| -kt[(3 * interior[r / 3] + r % 3, c)]);
    let kii = restrict_to_interior(&fe.stiffness, &interior);
    let sym = SymbolicLlt::try_new(kii.symbolic(), Side::Lower).map_err(|e| {
        CbError::InteriorNotPositiveDefinite(format!("symbolic factorisation: {e:?}"))
    })?;
    let llt = Llt::try_new_with_symbolic(sym, kii.as_ref(), Side::Lower)
        .map_err(|e| CbError::InteriorNotPositiveDefinite(format!("{e:?}")))?;
    llt.solve_in_place(rhs.as_mut());
    for (new, &a) in interior.iter().enumerate() {
        for c in 0..3 {
            for col in 0..ns {
                psi[(3 * a + c, col)] = rhs[(3 * new + c, col)];
            }
        }
    }
    Ok(psi)
}

/// The interface motions `T` (3n × s) of the static columns `origins`: the rigid motion of
/// each column's interface for its unit coordinate on that interface's nodes, zero elsewhere.
pub(super) fn interface_motions(
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    origins: &[CbOrigin],
) -> Mat<f64> {
    let mut t = Mat::<f64>::zeros(3 * nodes.len(), origins.len());
    for (col, o) in origins.iter().enumerate() {
        let CbOrigin::Static { interface, dof } = *o else {
            unreachable!("only static origins here")
        };
        let itf = &interfaces[interface];
        for &a in &itf.nodes {
            let a = a as usize;
            let u = interface_motion(dof, nodes[a], itf.reference_point);
            for c in 0..3 {
                t[(3 * a + c, col)] = u[c];
            }
        }
    }
    t
}

/// Displacement of a node at `x` for a unit value of interface coordinate `dof` about `p`:
/// translation e_a (dof 0..3) or rotation e_a × (x − p) (dof 3..6).
pub(super) fn interface_motion(dof: usize, x: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let mut u = [0.0; 3];
    if dof < 3 {
        u[dof] = 1.0;
    } else {
        let r = [x[0] - p[0], x[1] - p[1], x[2] - p[2]];
        let a = dof - 3;
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        // e_a × r: component b = −r_c, component c = r_b
        u[b] = -r[c];
        u[c] = r[b];
    }
    u
}

/// K_ii: rows and columns of the interior nodes' DOFs (interleaved, interior node order).
fn restrict_to_interior(
    k: &SparseColMat<usize, f64>,
    interior: &[usize],
) -> SparseColMat<usize, f64> {
    let keep: Vec<usize> = interior
        .iter()
        .flat_map(|&a| (0..3).map(move |c| 3 * a + c))
        .collect();
    restrict_dofs(k, &keep)
}

/// The principal submatrix of `k` on the DOFs `keep` (in that order; both triangles kept).
pub(super) fn restrict_dofs(
    k: &SparseColMat<usize, f64>,
    keep: &[usize],
) -> SparseColMat<usize, f64> {
    let mut new_of_old = vec![usize::MAX; k.nrows()];
    for (new, &d) in keep.iter().enumerate() {
        new_of_old[d] = new;
    }
    let k = k.as_ref();
    let size = keep.len();
    let mut col_ptr = Vec::with_capacity(size + 1);
    col_ptr.push(0usize);
    let (mut row_idx, mut val) = (Vec::new(), Vec::new());
    let mut buf: Vec<(usize, f64)> = Vec::new();
    for &old in keep {
        buf.clear();
        for (r, &v) in k.row_idx_of_col(old).zip(k.val_of_col(old)) {
            let nr = new_of_old[r];
            if nr != usize::MAX {
                buf.push((nr, v));
            }
        }
        buf.sort_unstable_by_key(|e| e.0);
        for &(r, v) in &buf {
            row_idx.push(r);
            val.push(v);
        }
        col_ptr.push(row_idx.len());
    }
    let symbolic = SymbolicSparseColMat::new_checked(size, size, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, val)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_columns_are_e_cross_r() {
        let x = [1.0, 2.0, 3.0];
        let p = [0.0; 3];
        assert_eq!(interface_motion(3, x, p), [0.0, -3.0, 2.0]);
        assert_eq!(interface_motion(4, x, p), [3.0, 0.0, -1.0]);
        assert_eq!(interface_motion(5, x, p), [-2.0, 1.0, 0.0]);
        assert_eq!(interface_motion(1, x, p), [0.0, 1.0, 0.0]);
    }
}
