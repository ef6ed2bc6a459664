//! Test-only structured tet4 assembly (independent of the crate's element library) and a dense
//! reference generalized eigensolver. Included by the eigen_* tests with `#[path]`.
#![allow(dead_code)]

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Par, Side};

/// A box of nx×ny×nz cubes (edge h), each cut into 6 Kuhn tets, mirrored cell by cell (conforming,
/// with the box's reflection symmetries); linear isotropic tet4, consistent mass. Node (i,j,k) = i + (nx+1)(j + (ny+1)k).
pub struct Lattice {
    pub k: SparseColMat<usize, f64>,
    pub m_s: SparseColMat<usize, f64>,
    pub coords: Vec<[f64; 3]>,
}

pub struct Box3 {
    pub cells: [usize; 3],
    pub h: f64,
    pub e: f64,
    pub nu: f64,
    pub rho: f64,
}

impl Default for Box3 {
    fn default() -> Self {
        Self {
            cells: [6, 2, 2],
            h: 0.05,
            e: 2.1e11,
            nu: 0.3,
            rho: 7850.0,
        }
    }
}

fn tet_stiffness(x: &[[f64; 3]; 4], e: f64, nu: f64) -> ([[f64; 12]; 12], f64) {
    let a = [
        [x[1][0] - x[0][0], x[2][0] - x[0][0], x[3][0] - x[0][0]],
        [x[1][1] - x[0][1], x[2][1] - x[0][1], x[3][1] - x[0][1]],
        [x[1][2] - x[0][2], x[2][2] - x[0][2], x[3][2] - x[0][2]],
    ];
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    let vol = det / 6.0;
    // inverse of a (columns = edge vectors): grad of barycentric λ1..3 are rows of a^{-1}
    let inv = [
        [
            (a[1][1] * a[2][2] - a[1][2] * a[2][1]) / det,
            (a[0][2] * a[2][1] - a[0][1] * a[2][2]) / det,
            (a[0][1] * a[1][2] - a[0][2] * a[1][1]) / det,
        ],
        [
            (a[1][2] * a[2][0] - a[1][0] * a[2][2]) / det,
            (a[0][0] * a[2][2] - a[0][2] * a[2][0]) / det,
            (a[0][2] * a[1][0] - a[0][0] * a[1][2]) / det,
        ],
        [
            (a[1][0] * a[2][1] - a[1][1] * a[2][0]) / det,
            (a[0][1] * a[2][0] - a[0][0] * a[2][1]) / det,
            (a[0][0] * a[1][1] - a[0][1] * a[1][0]) / det,
        ],
    ];
    let mut g = [[0.0; 3]; 4];
    for d in 0..3 {
        g[1][d] = inv[0][d];
        g[2][d] = inv[1][d];
        g[3][d] = inv[2][d];
        g[0][d] = -(g[1][d] + g[2][d] + g[3][d]);
    }
    let lam = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = e / (2.0 * (1.0 + nu));
    let mut ke = [[0.0; 12]; 12];
    for a_ in 0..4 {
        for b in 0..4 {
            for i in 0..3 {
                for j in 0..3 {
                    let mut v = lam * g[a_][i] * g[b][j] + mu * g[a_][j] * g[b][i];
                    if i == j {
                        v += mu * (0..3).map(|d| g[a_][d] * g[b][d]).sum::<f64>();
                    }
                    ke[3 * a_ + i][3 * b + j] = v * vol.abs();
                }
            }
        }
    }
    (ke, vol)
}

/// Assembles the lattice; `offset` shifts every node (to build disconnected copies).
pub fn lattice(b: &Box3) -> Lattice {
    let [nx, ny, nz] = b.cells;
    let (px, py) = (nx + 1, ny + 1);
    let n = px * py * (nz + 1);
    let node = |i: usize, j: usize, k: usize| i + px * (j + py * k);
    let mut coords = vec![[0.0; 3]; n];
    for k in 0..=nz {
        for j in 0..=ny {
            for i in 0..=nx {
                coords[node(i, j, k)] = [i as f64 * b.h, j as f64 * b.h, k as f64 * b.h];
            }
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut kt = Vec::new();
    let mut mt = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                // Kuhn cube mirrored in every odd cell index, so the mesh has the symmetries of the
                // box (reflections about the mid-planes, y↔z for a square section: group D4)
                let flip = [i % 2, j % 2, k % 2];
                let corner = |d: [usize; 3]| {
                    node(
                        i + (d[0] ^ flip[0]),
                        j + (d[1] ^ flip[1]),
                        k + (d[2] ^ flip[2]),
                    )
                };
                for p in perms {
                    let mut d = [0usize; 3];
                    let mut tet = [corner(d); 4];
                    for (s, &ax) in p.iter().enumerate() {
                        d[ax] = 1;
                        tet[s + 1] = corner(d);
                    }
                    let x = [
                        coords[tet[0]],
                        coords[tet[1]],
                        coords[tet[2]],
                        coords[tet[3]],
                    ];
                    let (ke, vol) = tet_stiffness(&x, b.e, b.nu);
                    for a_ in 0..4 {
                        for bb in 0..4 {
                            for i3 in 0..3 {
                                for j3 in 0..3 {
                                    kt.push(Triplet::new(
                                        3 * tet[a_] + i3,
                                        3 * tet[bb] + j3,
                                        ke[3 * a_ + i3][3 * bb + j3],
                                    ));
                                }
                            }
                            let mv = b.rho * vol.abs() / 20.0 * if a_ == bb { 2.0 } else { 1.0 };
                            mt.push(Triplet::new(tet[a_], tet[bb], mv));
                        }
                    }
                }
            }
        }
    }
    let k = SparseColMat::try_new_from_triplets(3 * n, 3 * n, &kt).expect("valid triplets");
    let m_s = SparseColMat::try_new_from_triplets(n, n, &mt).expect("valid triplets");
    Lattice { k, m_s, coords }
}

/// Block-diagonal union of two pencils (two disconnected bodies).
pub fn disjoint_union(
    a: &Lattice,
    b: &Lattice,
) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let (na, nb) = (a.m_s.nrows(), b.m_s.nrows());
    let mut kt = triplets(&a.k, 0);
    kt.extend(triplets(&b.k, 3 * na));
    let mut mt = triplets(&a.m_s, 0);
    mt.extend(triplets(&b.m_s, na));
    (
        SparseColMat::try_new_from_triplets(3 * (na + nb), 3 * (na + nb), &kt).unwrap(),
        SparseColMat::try_new_from_triplets(na + nb, na + nb, &mt).unwrap(),
    )
}

/// All stored entries as triplets, indices shifted by `off`.
pub fn triplets(a: &SparseColMat<usize, f64>, off: usize) -> Vec<Triplet<usize, usize, f64>> {
    let a = a.as_ref();
    let mut t = Vec::new();
    for j in 0..a.ncols() {
        for (&r, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            t.push(Triplet::new(r + off, j + off, v));
        }
    }
    t
}

/// Dense copy.
pub fn dense(a: &SparseColMat<usize, f64>) -> Mat<f64> {
    a.as_ref().to_dense()
}

/// Dense M̄ = M_s ⊗ I3.
pub fn dense_mass_bar(m_s: &SparseColMat<usize, f64>) -> Mat<f64> {
    let ms = dense(m_s);
    let n = ms.nrows();
    Mat::from_fn(3 * n, 3 * n, |i, j| {
        if i % 3 == j % 3 {
            ms[(i / 3, j / 3)]
        } else {
            0.0
        }
    })
}

/// Reference eigenvalues of K x = λ M x: Cholesky transform C = L⁻¹KL⁻ᵀ and faer's values-only
/// symmetric EVD (accurate; faer 0.24's eigenvector path is not, see `dense_reference`).
pub fn dense_reference_values(k: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    let n = k.nrows();
    let l = m.llt(Side::Lower).expect("M SPD").L().to_owned();
    let mut x = k.clone();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    c.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

/// Reference eigenpairs (faer's EVD with vectors; its vectors are only accurate to ≈1e-6 relative
/// residual on wide-range pencils, so tests compare vectors loosely).
pub fn dense_reference(k: &Mat<f64>, m: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    let n = k.nrows();
    let l = m.llt(Side::Lower).expect("M SPD").L().to_owned();
    let mut x = k.clone();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), c.as_mut(), Par::Seq);
    let c = Mat::from_fn(n, n, |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    let evd = c.self_adjoint_eigen(Side::Lower).unwrap();
    let vals = (0..n).map(|i| evd.S()[i]).collect();
    let mut z = evd.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), z.as_mut(), Par::Seq);
    (vals, z)
}

/// max |ΨᵀM̄Ψ − I| (entrywise).
pub fn orthonormality_error(psi: &Mat<f64>, m_bar: &Mat<f64>) -> f64 {
    let g = psi.transpose() * m_bar * psi;
    let mut e = 0.0f64;
    for i in 0..g.nrows() {
        for j in 0..g.ncols() {
            let t = if i == j { 1.0 } else { 0.0 };
            e = e.max((g[(i, j)] - t).abs());
        }
    }
    e
}
