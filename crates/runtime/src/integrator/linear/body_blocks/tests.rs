//! The body-block factorisation (its Σ from `dense_schur`, its couplings as `couple` forms
//! them from the blocks' inverses) against the dense LU of the same whole matrix.

use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};

use super::{dense_schur, padded, Block, BodyBlocks, Sigma};
use crate::integrator::dense_lu::DenseLu;
use crate::kernels::gemv_columns;

/// Entries in [−0.5, 0.5) from a fixed linear congruential sequence.
fn numbers(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Two bodies (5 and 6 coordinates, one internal row each) and four joint rows: rows 0 and 1
/// on both bodies, row 2 on the first, row 3 on the second. Returns the factor by blocks and
/// the whole matrix in the solve's global order.
fn two_bodies() -> (BodyBlocks, DMatrix<f64>) {
    let mut next = numbers(7);
    let sizes = [5usize, 6];
    let links = [vec![0usize, 1, 2], vec![0, 1, 3]];
    let (n, n_body, nj) = (11, 2, 4);
    let dim = n + n_body + nj;
    let mut whole = DMatrix::zeros(dim, dim);
    let mut blocks = Vec::new();
    let mut start = 0;
    for (b, (&nbc, links)) in sizes.iter().zip(&links).enumerate() {
        let m = nbc + 1;
        // S_b symmetric positive definite, one internal row j_b
        let a = DMatrix::from_fn(nbc, nbc, |_, _| next());
        let s = &a * a.transpose() + DMatrix::identity(nbc, nbc) * 2.0;
        let mut bm = DMatrix::zeros(m, m);
        bm.view_mut((0, 0), (nbc, nbc)).copy_from(&s);
        for c in 0..nbc {
            let x = next() + 1.0;
            bm[(nbc, c)] = x;
            bm[(c, nbc)] = x;
        }
        let global = |i: usize| if i < nbc { start + i } else { n + b };
        for r in 0..m {
            for c in 0..m {
                whole[(global(r), global(c))] = bm[(r, c)];
            }
        }
        let k = links.len();
        let lu = DenseLu::new(&bm).with_inverse();
        let inv = lu.inverse().expect("with_inverse formed it").to_vec();
        let mut d = DMatrix::zeros(padded(k), nbc);
        let mut w = DMatrix::zeros(padded(m), k);
        for (i, &l) in links.iter().enumerate() {
            let mut col = vec![0.0; m];
            for (c, x) in col.iter_mut().take(nbc).enumerate() {
                *x = next();
                d[(i, c)] = *x;
                whole[(n + n_body + l, start + c)] = *x;
                whole[(start + c, n + n_body + l)] = *x;
            }
            // as `couple`: B_b⁻¹ C_b's column from the kept inverse
            let rows = padded(m);
            gemv_columns(&inv, &col, &mut w.as_mut_slice()[i * rows..(i + 1) * rows]);
        }
        blocks.push(Block {
            coords: start..start + nbc,
            rows: b..b + 1,
            lu,
            links: links.clone(),
            d,
            w,
        });
        start += nbc;
    }
    let sigma = Sigma::Dense(DenseLu::new(&dense_schur(&blocks, nj)).with_inverse());
    let mut f = BodyBlocks {
        blocks,
        sigma,
        n,
        n_body,
        dim,
        work: Mutex::new(Vec::new()),
    };
    f.work = Mutex::new(vec![0.0; f.work_len()]);
    (f, whole)
}

#[test]
fn body_blocks_solve_like_the_dense_lu_of_the_whole_matrix() {
    let (f, whole) = two_bodies();
    let mut next = numbers(11);
    let b = DVector::from_fn(f.dim, |_, _| next());
    let mut by_blocks = b.clone();
    assert!(f.solve_mut(&mut by_blocks));
    let mut dense = b.clone();
    assert!(DenseLu::new(&whole).solve_mut(dense.as_mut_slice()));
    let err = (&by_blocks - &dense).amax() / dense.amax();
    println!("body blocks against the dense LU: {err:.2e}");
    assert!(
        err < 1e-12,
        "body blocks differ from the dense LU by {err:.2e}"
    );
    // and the matrix times the solution gives the right-hand side back
    let back = (&whole * &by_blocks - &b).amax() / b.amax();
    assert!(back < 1e-12, "A x − b = {back:.2e}");
}

#[test]
fn dense_schur_is_minus_d_b_inverse_c() {
    let (f, whole) = two_bodies();
    let (n, nb, nj) = (f.n, f.n_body, f.dim - f.n - f.n_body);
    // Σ = −D B⁻¹ C from the whole matrix's blocks, B inverted densely
    let m = n + nb;
    let bm = whole.view((0, 0), (m, m)).into_owned();
    let binv = bm.try_inverse().expect("B is regular");
    let c = whole.view((0, m), (m, nj)).into_owned();
    let d = whole.view((m, 0), (nj, m)).into_owned();
    let expected = -(d * binv * c);
    let got = dense_schur(&f.blocks, nj);
    let err = (&got - &expected).amax() / expected.amax();
    assert!(err < 1e-12, "Σ differs by {err:.2e}");
}

#[test]
fn a_non_finite_right_hand_side_is_reported() {
    let (f, _) = two_bodies();
    let mut x = DVector::from_element(f.dim, 1.0);
    x[3] = f64::NAN;
    assert!(!f.solve_mut(&mut x));
}
