//! Sparse shift-invert Krylov–Schur against a dense reference (faer's symmetric EVD after a
//! Cholesky transform) on small tet4 lattices built inside the tests.

use crate::eigen_support as support;

use flexbody_reduce::eigen::{clamped_modes, free_free_modes, EigenOptions};
use support::{
    dense, dense_mass_bar, dense_reference, dense_reference_values, lattice, orthonormality_error,
    Box3,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn free_free_matches_dense_reference() {
    let lat = lattice(&Box3 {
        cells: [8, 3, 2],
        ..Default::default()
    });
    let opts = EigenOptions {
        n_modes: 15,
        ..Default::default()
    };
    let modes = free_free_modes(&lat.k, &lat.m_s, &opts).unwrap();
    let kd = dense(&lat.k);
    let md = dense_mass_bar(&lat.m_s);
    let ref_vals = dense_reference_values(&kd, &md);
    let (_, ref_vecs) = dense_reference(&kd, &md);
    assert!(modes.eigenvalues.len() >= 15);
    for (i, &l) in modes.eigenvalues.iter().enumerate() {
        let r = ref_vals[6 + i];
        assert!(
            rel(l, r) < 1e-10,
            "mode {i}: {l} vs dense {r} (rel {:e})",
            rel(l, r)
        );
    }
    assert_eq!(modes.rigid_eigenvalues.len(), 6);
    let scale = ref_vals[6];
    for &l in &modes.rigid_eigenvalues {
        assert!(
            l.abs() < 1e-8 * scale,
            "rigid eigenvalue {l} vs first elastic {scale}"
        );
    }
    let e = orthonormality_error(&modes.vectors, &md);
    assert!(e < 1e-10, "‖ΨᵀMΨ − I‖ = {e:e}");
    for (i, &r) in modes.residuals.iter().enumerate() {
        assert!(r < 1e-8, "mode {i}: residual {r:e}");
    }
    // simple eigenvalues: the vectors agree with the reference up to sign
    for i in 0..modes.eigenvalues.len() {
        let l = ref_vals[6 + i];
        let isolated =
            (ref_vals[5 + i] - l).abs() > 1e-6 * l && (ref_vals[7 + i] - l).abs() > 1e-6 * l;
        if isolated {
            let dot = (ref_vecs.col(6 + i).transpose() * &md * modes.vectors.col(i)).abs();
            assert!((dot - 1.0).abs() < 1e-5, "mode {i}: |φ_refᵀ M φ| = {dot}");
        }
    }
}

#[test]
fn clamped_matches_dense_reduced_problem() {
    let lat = lattice(&Box3 {
        cells: [8, 3, 2],
        ..Default::default()
    });
    let fixed: Vec<u32> = (0..lat.coords.len())
        .filter(|&a| lat.coords[a][0] == 0.0)
        .map(|a| a as u32)
        .collect();
    let opts = EigenOptions {
        n_modes: 12,
        ..Default::default()
    };
    let modes = clamped_modes(&lat.k, &lat.m_s, &fixed, &opts).unwrap();
    assert!(modes.rigid_eigenvalues.is_empty());
    // dense reduced problem
    let free: Vec<usize> = (0..3 * lat.coords.len())
        .filter(|d| lat.coords[d / 3][0] != 0.0)
        .collect();
    let kd = dense(&lat.k);
    let md = dense_mass_bar(&lat.m_s);
    let kf = faer::Mat::from_fn(free.len(), free.len(), |i, j| kd[(free[i], free[j])]);
    let mf = faer::Mat::from_fn(free.len(), free.len(), |i, j| md[(free[i], free[j])]);
    let ref_vals = dense_reference_values(&kf, &mf);
    for (i, &l) in modes.eigenvalues.iter().enumerate() {
        assert!(
            rel(l, ref_vals[i]) < 1e-10,
            "clamped mode {i}: {l} vs {}",
            ref_vals[i]
        );
    }
    // padded: fixed DOFs are exactly zero, M̄-orthonormal on the full space
    for &a in &fixed {
        for c in 0..3 {
            for j in 0..modes.vectors.ncols() {
                assert_eq!(modes.vectors[(3 * a as usize + c, j)], 0.0);
            }
        }
    }
    assert!(orthonormality_error(&modes.vectors, &md) < 1e-10);
    assert!(
        modes.residuals.iter().all(|&r| r < 1e-8),
        "{:?}",
        modes.residuals
    );
}

#[test]
fn block_sizes_agree() {
    let lat = lattice(&Box3 {
        cells: [9, 3, 2],
        ..Default::default()
    });
    let mut all = Vec::new();
    for b in [1, 3, 4, 8] {
        let opts = EigenOptions {
            n_modes: 10,
            block_size: b,
            ..Default::default()
        };
        all.push(
            free_free_modes(&lat.k, &lat.m_s, &opts)
                .unwrap()
                .eigenvalues,
        );
    }
    for v in &all[1..] {
        assert_eq!(v.len(), all[0].len());
        for (a, b) in v.iter().zip(&all[0]) {
            assert!(rel(*a, *b) < 1e-10, "{a} vs {b}");
        }
    }
}

#[test]
fn explicit_shift_gives_same_spectrum() {
    let lat = lattice(&Box3 {
        cells: [8, 3, 2],
        ..Default::default()
    });
    let base = free_free_modes(
        &lat.k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 8,
            ..Default::default()
        },
    )
    .unwrap();
    let shifted = free_free_modes(
        &lat.k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 8,
            shift: Some(-0.3 * base.eigenvalues[0]),
            ..Default::default()
        },
    )
    .unwrap();
    for (a, b) in shifted.eigenvalues.iter().zip(&base.eigenvalues) {
        assert!(rel(*a, *b) < 1e-10);
    }
}
