//! Mode bases beyond the free-free eigenmodes: Craig–Bampton (Hurty) with RBE2/RBE3 interfaces,
//! residual (static) modes, GCMS fields, stress modes, and the small dense eigenproblem that
//! orthonormalises a combined basis (THEORY §8, §11.2–11.5).

pub mod craig_bampton;
pub mod gcms;
pub mod orthonormal;
pub mod static_;
pub mod stress;

use faer::Mat;

/// Eigen-decomposition of the small symmetric `a` by cyclic Jacobi rotations: eigenvalues
/// ascending and orthonormal eigenvectors as columns. Used for the reduced Gram and stiffness
/// matrices (a few hundred columns at most) for its high relative accuracy on matrices whose
/// eigenvalues span many decades (static-mode pseudo-frequencies next to the lowest modes).
pub(crate) fn symmetric_eigen(a: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    let n = a.nrows();
    let mut a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let mut v = Mat::<f64>::identity(n, n);
    for _sweep in 0..100 {
        let (mut off, mut diag) = (0.0f64, 0.0f64);
        for j in 0..n {
            diag += a[(j, j)] * a[(j, j)];
            for i in 0..j {
                off += a[(i, j)] * a[(i, j)];
            }
        }
        if off == 0.0 || off <= f64::EPSILON * f64::EPSILON * 1e-4 * diag {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * apq);
                let t = if theta == 0.0 {
                    1.0
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                    v[(k, p)] = c * vkp - s * vkq;
                    v[(k, q)] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[(i, i)].total_cmp(&a[(j, j)]));
    let vals = order.iter().map(|&i| a[(i, i)]).collect();
    let vecs = Mat::from_fn(n, n, |i, j| v[(i, order[j])]);
    (vals, vecs)
}
