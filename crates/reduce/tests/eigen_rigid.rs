//! Rigid-mode detection, degenerate clusters at the cut, determinism and input errors.

use crate::eigen_support as support;

use flexbody_reduce::eigen::{free_free_modes, EigenError, EigenOptions};
use support::{disjoint_union, lattice, triplets, Box3};

#[test]
fn two_disconnected_bodies_are_rejected() {
    let a = lattice(&Box3 {
        cells: [5, 2, 2],
        ..Default::default()
    });
    let b = lattice(&Box3 {
        cells: [4, 2, 3],
        ..Default::default()
    });
    let (k, m) = disjoint_union(&a, &b);
    for n_modes in [2, 10] {
        let err = free_free_modes(
            &k,
            &m,
            &EigenOptions {
                n_modes,
                ..Default::default()
            },
        )
        .unwrap_err();
        match err {
            EigenError::TooManyRigidModes { count } => {
                // n_modes = 2 computes 9 pairs, all of them rigid; n_modes = 10 sees all 12
                assert_eq!(count, if n_modes == 2 { 9 } else { 12 });
            }
            other => panic!("expected TooManyRigidModes, got {other}"),
        }
        assert!(err_message(&k, &m, n_modes).contains("disconnected"));
    }
}

fn err_message(
    k: &faer::sparse::SparseColMat<usize, f64>,
    m: &faer::sparse::SparseColMat<usize, f64>,
    n_modes: usize,
) -> String {
    free_free_modes(
        k,
        m,
        &EigenOptions {
            n_modes,
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string()
}

#[test]
fn supported_body_is_rejected() {
    let lat = lattice(&Box3 {
        cells: [6, 2, 2],
        ..Default::default()
    });
    // ground springs on the three DOFs of the nodes of the x = 0 face
    let mut t = triplets(&lat.k, 0);
    let kd = lat.k.as_ref().to_dense();
    for a in 0..lat.coords.len() {
        if lat.coords[a][0] == 0.0 {
            for c in 0..3 {
                t.push(faer::sparse::Triplet::new(
                    3 * a + c,
                    3 * a + c,
                    10.0 * kd[(3 * a + c, 3 * a + c)],
                ));
            }
        }
    }
    let n3 = lat.k.nrows();
    let k = faer::sparse::SparseColMat::try_new_from_triplets(n3, n3, &t).unwrap();
    let err = free_free_modes(
        &k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 6,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, EigenError::TooFewRigidModes { count: 0 }),
        "{err}"
    );
    assert!(err.to_string().contains("fewer than six"));
}

#[test]
fn square_section_bending_pair_is_not_split() {
    // square section: bending in y and z is degenerate by symmetry of the lattice
    let lat = lattice(&Box3 {
        cells: [12, 2, 2],
        ..Default::default()
    });
    let one = free_free_modes(
        &lat.k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 1,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(one.eigenvalues.len(), 2, "{:?}", one.eigenvalues);
    assert_eq!(one.extended_for_cluster, 1);
    let (l0, l1) = (one.eigenvalues[0], one.eigenvalues[1]);
    assert!((l0 - l1).abs() <= 1e-8 * l1, "{l0} {l1}");
    // asking for the pair exactly needs no extension
    let two = free_free_modes(
        &lat.k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 2,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(two.eigenvalues.len(), 2);
    assert_eq!(two.extended_for_cluster, 0);
    // both members are resolved and M̄-orthonormal
    let md = support::dense_mass_bar(&lat.m_s);
    assert!(support::orthonormality_error(&one.vectors, &md) < 1e-10);
    assert!(one.residuals.iter().all(|&r| r < 1e-8));
}

#[test]
fn repeated_runs_are_bit_identical() {
    let lat = lattice(&Box3 {
        cells: [10, 3, 2],
        ..Default::default()
    });
    let opts = EigenOptions {
        n_modes: 12,
        threads: 2,
        ..Default::default()
    };
    let a = free_free_modes(&lat.k, &lat.m_s, &opts).unwrap();
    let b = free_free_modes(&lat.k, &lat.m_s, &opts).unwrap();
    assert_eq!(
        a.eigenvalues
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        b.eigenvalues
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.vectors.ncols(), b.vectors.ncols());
    for j in 0..a.vectors.ncols() {
        for i in 0..a.vectors.nrows() {
            assert_eq!(a.vectors[(i, j)].to_bits(), b.vectors[(i, j)].to_bits());
        }
    }
}

#[test]
fn shape_and_value_errors_name_the_problem() {
    let lat = lattice(&Box3 {
        cells: [3, 2, 2],
        ..Default::default()
    });
    let small = faer::sparse::SparseColMat::<usize, f64>::try_new_from_triplets(
        3,
        3,
        &[faer::sparse::Triplet::new(0, 0, 1.0)],
    )
    .unwrap();
    let err = free_free_modes(&lat.k, &small, &EigenOptions::default()).unwrap_err();
    assert!(matches!(err, EigenError::Shape { .. }));
    assert!(err.to_string().contains("3n×3n"), "{err}");

    let mut t = triplets(&lat.k, 0);
    t.push(faer::sparse::Triplet::new(4, 4, f64::NAN));
    let n3 = lat.k.nrows();
    let bad = faer::sparse::SparseColMat::try_new_from_triplets(n3, n3, &t).unwrap();
    let err = free_free_modes(&bad, &lat.m_s, &EigenOptions::default()).unwrap_err();
    assert!(
        matches!(err, EigenError::NonFinite { row: 4, col: 4, .. }),
        "{err}"
    );

    let err = free_free_modes(
        &lat.k,
        &lat.m_s,
        &EigenOptions {
            n_modes: 0,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(err, EigenError::Option(_)));
}

#[test]
fn clamping_a_single_node_is_a_mechanism() {
    let lat = lattice(&Box3 {
        cells: [6, 2, 2],
        ..Default::default()
    });
    let err = flexbody_reduce::eigen::clamped_modes(
        &lat.k,
        &lat.m_s,
        &[0],
        &EigenOptions {
            n_modes: 4,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            EigenError::Mechanism { .. } | EigenError::NotPositiveDefinite { .. }
        ),
        "{err}"
    );
    let err = flexbody_reduce::eigen::clamped_modes(
        &lat.k,
        &lat.m_s,
        &[100_000],
        &EigenOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(err, EigenError::FixedNode { node: 100_000, .. }));
}
