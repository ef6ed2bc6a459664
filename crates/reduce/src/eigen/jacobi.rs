//! Cyclic Jacobi eigensolver for the small dense symmetric matrices of the Krylov method
//! (projected H, Rayleigh–Ritz). Chosen over faer's dense EVD for its high relative accuracy on
//! matrices with a wide eigenvalue range (faer 0.24's `self_adjoint_eigen` gave eigenvector
//! residuals ≈ 1e-6·‖A‖ on a 324×324 test pencil) and for bit-reproducibility.

use faer::Mat;

/// Eigen-decomposition of the symmetric `a` (only used for sizes up to a few hundred):
/// eigenvalues ascending and orthonormal eigenvectors as columns.
pub(crate) fn symmetric_eigen(a: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    let n = a.nrows();
    let mut a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let mut v = Mat::<f64>::identity(n, n);
    for _sweep in 0..100 {
        let mut off = 0.0f64;
        let mut diag = 0.0f64;
        for j in 0..n {
            diag += a[(j, j)] * a[(j, j)];
            for i in 0..j {
                off += a[(i, j)] * a[(i, j)];
            }
        }
        if off <= (f64::EPSILON * f64::EPSILON) * 1e-4 * diag || off == 0.0 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[(p, q)];
                if apq == 0.0 {
                    continue;
                }
                let (app, aqq) = (a[(p, p)], a[(q, q)]);
                let theta = (aqq - app) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_range_matrix_is_resolved() {
        let n = 40;
        let a = Mat::from_fn(n, n, |i, j| {
            if i == j {
                10f64.powi(i as i32 % 13)
            } else {
                1.0 / (1.0 + (i + j) as f64)
            }
        });
        let (vals, v) = symmetric_eigen(&a);
        let norm = vals.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (j, &l) in vals.iter().enumerate() {
            let r = &a * v.col(j) - v.col(j) * faer::Scale(l);
            assert!(r.norm_l2() < 1e-13 * norm, "residual {}", r.norm_l2());
        }
        let g = v.transpose() * &v;
        for i in 0..n {
            for j in 0..n {
                let t = if i == j { 1.0 } else { 0.0 };
                assert!((g[(i, j)] - t).abs() < 1e-13);
            }
        }
        assert!(vals.windows(2).all(|w| w[0] <= w[1]));
    }
}
