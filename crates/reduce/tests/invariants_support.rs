//! Test-only brute-force helpers for the FFRF invariant tests: dense M̄ = M_s ⊗ I₃, the dense
//! special tilde, the dense FFRF Jacobian L, mesh loading and a deterministic random generator.
//! Included by the invariants_* tests with `#[path]`.
#![allow(dead_code)]

use std::path::PathBuf;

use faer::sparse::SparseColMat;
use faer::Mat;
use flexbody_io::mesh::Mesh;
use flexbody_io::msh::read_msh;
use flexbody_reduce::assembly::{assemble, FeMatrices};
use flexbody_reduce::material::{Material, Materials};

/// Steel (ρ = 7850 kg/m³).
pub fn steel() -> Material {
    Material::preset("steel").expect("steel preset")
}

/// Reads `data/meshes/<name>` and assembles it with steel.
pub fn load(name: &str) -> (Mesh, FeMatrices) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    let mesh = read_msh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let fe = assemble(&mesh, &Materials::uniform(steel())).expect("assembly");
    (mesh, fe)
}

/// Deterministic uniform numbers in [-1, 1) (splitmix64).
pub struct Rng(pub u64);

impl Rng {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    pub fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| self.uniform())
    }

    pub fn vec(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.uniform()).collect()
    }
}

/// Dense M̄ = M_s ⊗ I₃ (3n×3n), interleaved DOFs.
pub fn dense_mbar(m_s: &SparseColMat<usize, f64>) -> Mat<f64> {
    let d = m_s.as_ref().to_dense();
    let n = d.nrows();
    Mat::from_fn(3 * n, 3 * n, |i, j| {
        if i % 3 == j % 3 {
            d[(i / 3, j / 3)]
        } else {
            0.0
        }
    })
}

/// Stacked reference positions x̄ (3n×1).
pub fn stacked(nodes: &[[f64; 3]]) -> Mat<f64> {
    Mat::from_fn(3 * nodes.len(), 1, |i, _| nodes[i / 3][i % 3])
}

/// Φt = 1_n ⊗ I₃ (3n×3).
pub fn phit(n: usize) -> Mat<f64> {
    Mat::from_fn(3 * n, 3, |i, j| if i % 3 == j { 1.0 } else { 0.0 })
}

/// Special tilde: for V (3n×k) the 3n×3k matrix [v_1~, …, v_k~] of stacked node skew blocks.
pub fn special_tilde(v: &Mat<f64>) -> Mat<f64> {
    let n = v.nrows() / 3;
    let mut out = Mat::<f64>::zeros(3 * n, 3 * v.ncols());
    for j in 0..v.ncols() {
        for i in 0..n {
            let (a, b, c) = (v[(3 * i, j)], v[(3 * i + 1, j)], v[(3 * i + 2, j)]);
            let s = [[0.0, -c, b], [c, 0.0, -a], [-b, a, 0.0]];
            for r in 0..3 {
                for q in 0..3 {
                    out[(3 * i + r, 3 * j + q)] = s[r][q];
                }
            }
        }
    }
    out
}

/// Rotation matrix of Euler parameters, written independently of the crate (Rodrigues form
/// A = (2 p_s² − 1) I + 2 p_s p~ + 2 p pᵀ for a normalised θ).
pub fn rotation(theta: &[f64]) -> [[f64; 3]; 3] {
    let nrm = theta.iter().map(|t| t * t).sum::<f64>().sqrt();
    let (s, p) = (
        theta[0] / nrm,
        [theta[1] / nrm, theta[2] / nrm, theta[3] / nrm],
    );
    let pt = [[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]];
    let mut a = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            a[i][j] = if i == j { 2.0 * s * s - 1.0 } else { 0.0 }
                + 2.0 * s * pt[i][j]
                + 2.0 * p[i] * p[j];
        }
    }
    a
}

/// Global nodal positions r(q) = Φt r0 + A_bd (x̄ + Ψ ζ) for q = [r0, θ, ζ] (3n×1).
pub fn positions(q: &[f64], xbar: &Mat<f64>, psi: &Mat<f64>) -> Mat<f64> {
    let a = rotation(&q[3..7]);
    let n = xbar.nrows() / 3;
    let mut out = Mat::<f64>::zeros(3 * n, 1);
    for i in 0..n {
        let mut p = [0.0; 3];
        for c in 0..3 {
            p[c] = xbar[(3 * i + c, 0)]
                + (0..psi.ncols())
                    .map(|j| psi[(3 * i + c, j)] * q[7 + j])
                    .sum::<f64>();
        }
        for r in 0..3 {
            out[(3 * i + r, 0)] = q[r] + (0..3).map(|c| a[r][c] * p[c]).sum::<f64>();
        }
    }
    out
}

/// Jacobian L = ∂r/∂q (3n×(7+m)) by 4th-order central differences of `positions` with step h.
/// `positions` uses θ/|θ|, so at |θ| = 1 the θ-columns are the derivatives with the radial part
/// removed — what the analytic −A p~ G_b gives, since G_b θ = 0.
pub fn jacobian_fd(q: &[f64], xbar: &Mat<f64>, psi: &Mat<f64>, h: f64) -> Mat<f64> {
    let dim = q.len();
    let rows = xbar.nrows();
    let mut l = Mat::<f64>::zeros(rows, dim);
    for k in 0..dim {
        let shifted = |s: f64| {
            let mut qq = q.to_vec();
            qq[k] += s;
            positions(&qq, xbar, psi)
        };
        let (p1, m1, p2, m2) = (shifted(h), shifted(-h), shifted(2.0 * h), shifted(-2.0 * h));
        for i in 0..rows {
            l[(i, k)] = (8.0 * (p1[(i, 0)] - m1[(i, 0)]) - (p2[(i, 0)] - m2[(i, 0)])) / (12.0 * h);
        }
    }
    l
}

/// Analytic Jacobian L = [Φt, −A_bd p~ G_b, A_bd Ψ] (3n×(7+m)), p = x̄ + Ψζ, G_b = 2[−p, p_s I − p~].
pub fn jacobian(q: &[f64], xbar: &Mat<f64>, psi: &Mat<f64>) -> Mat<f64> {
    let th = &q[3..7];
    let a = rotation(th);
    let gb = [
        [-2.0 * th[1], 2.0 * th[0], 2.0 * th[3], -2.0 * th[2]],
        [-2.0 * th[2], -2.0 * th[3], 2.0 * th[0], 2.0 * th[1]],
        [-2.0 * th[3], 2.0 * th[2], -2.0 * th[1], 2.0 * th[0]],
    ];
    let n = xbar.nrows() / 3;
    let m = psi.ncols();
    let zeta = Mat::from_fn(m, 1, |j, _| q[7 + j]);
    let p = xbar + psi * &zeta;
    let pt = special_tilde(&p);
    let mut l = Mat::<f64>::zeros(3 * n, 7 + m);
    for i in 0..n {
        for r in 0..3 {
            l[(3 * i + r, r)] = 1.0;
            for k in 0..4 {
                // −(A p_i~ G_b)_{r k}
                let mut s = 0.0;
                for c in 0..3 {
                    for d in 0..3 {
                        s += a[r][c] * pt[(3 * i + c, d)] * gb[d][k];
                    }
                }
                l[(3 * i + r, 3 + k)] = -s;
            }
            for j in 0..m {
                l[(3 * i + r, 7 + j)] = (0..3).map(|c| a[r][c] * psi[(3 * i + c, j)]).sum::<f64>();
            }
        }
    }
    l
}

/// ‖a − b‖_F / ‖b‖_F.
pub fn rel(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!(
        (a.nrows(), a.ncols()),
        (b.nrows(), b.ncols()),
        "rel: shapes differ"
    );
    (a - b).norm_l2() / b.norm_l2()
}

/// A 3×3 array as a faer matrix.
pub fn mat3(a: &[[f64; 3]; 3]) -> Mat<f64> {
    Mat::from_fn(3, 3, |i, j| a[i][j])
}
