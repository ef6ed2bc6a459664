//! Craig–Bampton (Hurty) basis with RBE2 interfaces, orthonormalised by the small reduced
//! eigenproblem (THEORY §11.2, §3.5, §12.1).
//!
//! DOFs are split into b (all nodes of all interfaces) and i (the rest). Per interface B with
//! reference point `p_B`, the six interface coordinates map to the boundary by
//! `T_B = [Φt_B, e_a × (x̄_j − p_B)]` (translations x, y, z, then rotations about x, y, z; the
//! NGSolve-variant sign). Static (constraint) modes `Ψ_s = [T_all; −K_ii⁻¹ K_ib T_all]` use one
//! sparse Cholesky of `K_ii`; every other interface is held fixed. The normal modes are the
//! fixed-interface modes `(K_ii − ω² M_ii) φ = 0` ([`crate::eigen::clamped_modes`] with all
//! interface nodes fixed). By default interface 0's six static modes are left out, which attaches
//! the body frame to interface 0 (§3.5); [`CbOptions::keep_all_static`] keeps them all.
//!
//! Orthonormalisation: with `G = ΨᵀM̄Ψ` and `D = diag(G)^{-1/2}`, the normalised Gram `DGD` is
//! eigen-decomposed and directions with eigenvalue `≤ dependence_tol · max` are dropped
//! (numerically dependent columns); on the rest `(ΨᵀK̄Ψ) V = (ΨᵀM̄Ψ) V Λ` is solved and
//! `Ψ ← ΨV`, so `ΨᵀM̄Ψ = I`, `ΨᵀK̄Ψ = Λ` and every column has a frequency. When all static modes
//! are kept, exactly six eigenvalues must be rigid (≈ 0, rule of [`crate::eigen::rigid`]); they
//! are removed from the basis and returned separately.
//!
//! Mode table: after orthonormalisation every column mixes static and normal modes, so its kind
//! is `"craig-bampton"` and its origin is the *dominant* original column: the one with the largest
//! M̄-norm share `(V_kj)² G_kk / Σ_l (V_lj)² G_ll` (a share, not an exact decomposition, since the
//! original columns are not M̄-orthogonal).

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};

use crate::assembly::FeMatrices;
use crate::eigen::{clamped_modes, rigid, EigenError, EigenOptions};
use crate::interface::{check_disjoint, Interface, InterfaceError, InterfaceKind};
use crate::reduced::{apply_stiffness, reduced_matrices};

use super::symmetric_eigen;

/// Kind recorded in the mode table for every column of a Craig–Bampton basis.
pub const KIND: &str = "craig-bampton";

/// Names of the six interface coordinates, in column order.
pub const INTERFACE_DOFS: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];

/// Options of [`craig_bampton`].
#[derive(Debug, Clone, Copy)]
pub struct CbOptions {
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
}

impl Default for CbOptions {
    fn default() -> Self {
        Self {
            keep_all_static: false,
            tol: 1e-12,
            threads: 0,
            dependence_tol: 1e-12,
            rigid_tol: 1e-6,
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
    /// Ψ (3n × m), M̄-orthonormal, columns ordered by ascending eigenvalue; rigid modes removed.
    pub vectors: Mat<f64>,
    /// λ = ω² of each column (rad²/s²): `ΨᵀK̄Ψ = diag(λ)`.
    pub eigenvalues: Vec<f64>,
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
    /// Static modes used (6 per interface, minus 6 unless `keep_all_static`).
    pub n_static: usize,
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
    /// RBE3 static modes are not available.
    #[error("interface `{name}` is rbe3: Craig–Bampton static modes are implemented for rbe2 interfaces only; use `{name}:rbe2`")]
    Rbe3NotSupported {
        /// Interface name.
        name: String,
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

/// The Craig–Bampton basis of `fe` with the given RBE2 interfaces and `n_normal` fixed-interface
/// normal modes, orthonormalised (see the module documentation). `nodes` are the reference
/// coordinates x̄ (m), one per mesh node.
pub fn craig_bampton(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> Result<CbBasis, CbError> {
    if let Some(i) = interfaces.iter().find(|i| i.kind == InterfaceKind::Rbe3) {
        return Err(CbError::Rbe3NotSupported {
            name: i.name.clone(),
        });
    }
    let (psi_s, mut origins) = static_modes(fe, nodes, interfaces, !opts.keep_all_static)?;
    let n_static = psi_s.ncols();
    let (phi, normal_eigenvalues) = if n_normal > 0 {
        let fixed: Vec<u32> = interfaces
            .iter()
            .flat_map(|i| i.nodes.iter().copied())
            .collect();
        let eo = EigenOptions {
            n_modes: n_normal,
            tol: opts.tol,
            threads: opts.threads,
            ..Default::default()
        };
        let modes = clamped_modes(&fe.stiffness, &fe.mass_scalar, &fixed, &eo)?;
        (modes.vectors, modes.eigenvalues)
    } else {
        (Mat::zeros(psi_s.nrows(), 0), Vec::new())
    };
    origins.extend((0..phi.ncols()).map(|index| CbOrigin::Normal { index }));
    let m0 = n_static + phi.ncols();
    if m0 == 0 {
        return Err(CbError::EmptyBasis);
    }
    let psi = Mat::from_fn(psi_s.nrows(), m0, |r, c| {
        if c < n_static {
            psi_s[(r, c)]
        } else {
            phi[(r, c - n_static)]
        }
    });
    let o = orthonormalise(fe, &psi, opts.dependence_tol)?;

    // rigid columns
    let scale = diagonal_ratio_max(fe);
    let found = rigid::count_rigid(&o.eigenvalues, opts.rigid_tol, scale);
    let expected = if opts.keep_all_static { 6 } else { 0 };
    if found != expected {
        return Err(CbError::RigidCount { found, expected });
    }
    let m = o.eigenvalues.len() - found;
    let vectors = &psi * o.v.as_ref().subcols(found, m);
    let rigid_vectors = &psi * o.v.as_ref().subcols(0, found);
    let eigenvalues = o.eigenvalues[found..].to_vec();
    let table = (found..o.eigenvalues.len())
        .map(|j| {
            let (k, share) = dominant(&o.v, &o.gram_diag, j);
            CbColumn {
                origin: origins[k],
                share,
                frequency_hz: hz(o.eigenvalues[j]),
            }
        })
        .collect();
    Ok(CbBasis {
        vectors,
        eigenvalues,
        table,
        cond_before: o.cond_before,
        removed_dependent: o.removed,
        rigid_eigenvalues: o.eigenvalues[..found].to_vec(),
        rigid_vectors,
        normal_eigenvalues,
        n_static,
    })
}

/// Index and M̄-norm share of the dominant original column of orthonormalised column `j`.
fn dominant(v: &Mat<f64>, gram_diag: &[f64], j: usize) -> (usize, f64) {
    let parts: Vec<f64> = (0..v.nrows())
        .map(|k| v[(k, j)] * v[(k, j)] * gram_diag[k])
        .collect();
    let total: f64 = parts.iter().sum();
    let (k, best) = parts.iter().enumerate().fold(
        (0, -1.0),
        |acc, (k, &p)| if p > acc.1 { (k, p) } else { acc },
    );
    (k, if total > 0.0 { best / total } else { 0.0 })
}

/// max_i K̄_ii / M̄_ii (≈ the mesh's highest eigenvalue; scale of the rigid-mode floor).
fn diagonal_ratio_max(fe: &FeMatrices) -> f64 {
    let k = fe.stiffness.as_ref();
    let m = fe.mass_scalar.as_ref();
    let diag = |a: faer::sparse::SparseColMatRef<'_, usize, f64>, j: usize| {
        a.row_idx_of_col(j)
            .zip(a.val_of_col(j))
            .find(|(r, _)| *r == j)
            .map_or(0.0, |(_, v)| *v)
    };
    (0..k.ncols())
        .map(|d| {
            let md = diag(m, d / 3);
            if md > 0.0 {
                diag(k, d) / md
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// Result of the small eigenproblem on a basis.
struct Orthonormalised {
    /// Coefficients (m0 × r): Ψ V is M̄-orthonormal.
    v: Mat<f64>,
    eigenvalues: Vec<f64>,
    gram_diag: Vec<f64>,
    cond_before: f64,
    removed: usize,
}

/// Dependence removal on the normalised Gram, then `(ΨᵀK̄Ψ) V = (ΨᵀM̄Ψ) V Λ`.
fn orthonormalise(
    fe: &FeMatrices,
    psi: &Mat<f64>,
    dependence_tol: f64,
) -> Result<Orthonormalised, CbError> {
    let (g, kr) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, psi.as_ref());
    let m0 = g.nrows();
    let gram_diag: Vec<f64> = (0..m0).map(|i| g[(i, i)]).collect();
    if let Some(i) = gram_diag.iter().position(|&d| d.is_nan() || d <= 0.0) {
        return Err(CbError::Shape(format!(
            "basis column {i} has zero mass norm (an all-zero mode)"
        )));
    }
    let d: Vec<f64> = gram_diag.iter().map(|x| 1.0 / x.sqrt()).collect();
    let gn = Mat::from_fn(m0, m0, |i, j| d[i] * g[(i, j)] * d[j]);
    let (sig, q) = symmetric_eigen(&gn);
    let smax = sig.last().copied().unwrap_or(0.0);
    let smin = sig.first().copied().unwrap_or(0.0);
    let cond_before = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let keep: Vec<usize> = (0..m0)
        .filter(|&k| sig[k] > dependence_tol * smax)
        .collect();
    let r = keep.len();
    // B = D Q_k Σ_k^{-1/2}: Ψ B is M̄-orthonormal (up to round-off)
    let b = Mat::from_fn(m0, r, |i, c| d[i] * q[(i, keep[c])] / sig[keep[c]].sqrt());
    let kt = b.transpose() * &kr * &b;
    let (lam, w) = symmetric_eigen(&kt);
    let v = &b * &w;
    Ok(Orthonormalised {
        v,
        eigenvalues: lam,
        gram_diag,
        cond_before,
        removed: m0 - r,
    })
}

/// The RBE2 static (constraint) modes `[T_all; −K_ii⁻¹ K_ib T_all]` (3n × 6·k), interleaved DOFs,
/// with the origin of every column. With `skip_first` interface 0's six columns are left out.
pub fn static_modes(
    fe: &FeMatrices,
    nodes: &[[f64; 3]],
    interfaces: &[Interface],
    skip_first: bool,
) -> Result<(Mat<f64>, Vec<CbOrigin>), CbError> {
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
    let first = usize::from(skip_first);
    let mut origins = Vec::new();
    for k in first..interfaces.len() {
        origins.extend((0..6).map(|dof| CbOrigin::Static { interface: k, dof }));
    }
    let ns = origins.len();
    let mut psi = Mat::<f64>::zeros(3 * n, ns);
    for (col, o) in origins.iter().enumerate() {
        let CbOrigin::Static { interface, dof } = *o else {
            unreachable!("only static origins here")
        };
        let itf = &interfaces[interface];
        for &a in &itf.nodes {
            let a = a as usize;
            let u = interface_motion(dof, nodes[a], itf.reference_point);
            for c in 0..3 {
                psi[(3 * a + c, col)] = u[c];
            }
        }
    }
    if ns == 0 {
        return Ok((psi, origins));
    }
    // interior part: K_ii x = −(K̄ T)_i
    let interior: Vec<usize> = (0..n).filter(|&a| !boundary[a]).collect();
    if interior.is_empty() {
        return Ok((psi, origins));
    }
    let kt = apply_stiffness(&fe.stiffness, psi.as_ref());
    let ni = interior.len();
    let mut rhs = Mat::from_fn(3 * ni, ns, |r, c| -kt[(3 * interior[r / 3] + r % 3, c)]);
    let kii = restrict_to_interior(&fe.stiffness, &boundary, &interior);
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
    Ok((psi, origins))
}

/// Displacement of a node at `x` for a unit value of interface coordinate `dof` about `p`:
/// translation e_a (dof 0..3) or rotation e_a × (x − p) (dof 3..6).
fn interface_motion(dof: usize, x: [f64; 3], p: [f64; 3]) -> [f64; 3] {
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
    boundary: &[bool],
    interior: &[usize],
) -> SparseColMat<usize, f64> {
    let mut new_of_old = vec![usize::MAX; boundary.len()];
    for (new, &a) in interior.iter().enumerate() {
        new_of_old[a] = new;
    }
    let k = k.as_ref();
    let size = 3 * interior.len();
    let mut col_ptr = Vec::with_capacity(size + 1);
    col_ptr.push(0usize);
    let (mut row_idx, mut val) = (Vec::new(), Vec::new());
    let mut buf: Vec<(usize, f64)> = Vec::new();
    for j in 0..size {
        let old = 3 * interior[j / 3] + j % 3;
        buf.clear();
        for (r, &v) in k.row_idx_of_col(old).zip(k.val_of_col(old)) {
            let a = new_of_old[r / 3];
            if a != usize::MAX {
                buf.push((3 * a + r % 3, v));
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
