//! Rigid-space deflation (`free_free_modes_with_nodes`): same spectrum and vectors as the plain
//! free-free solve, fewer operator columns, and the rigid-mode checks still catch a supported and a
//! disconnected body. The ignored probe `deflation_on_mesh` times both on `FLEXBODY_EIGEN_MESH`.

use crate::eigen_support as support;

use flexbody_reduce::eigen::{
    free_free_modes, free_free_modes_with_nodes, EigenError, EigenOptions, Eigenmodes,
};
use support::{disjoint_union, lattice, triplets, Box3};

fn opts(n_modes: usize) -> EigenOptions<'static> {
    EigenOptions {
        n_modes,
        ..Default::default()
    }
}

fn max_rel_diff(a: &Eigenmodes, b: &Eigenmodes) -> f64 {
    assert_eq!(a.eigenvalues.len(), b.eigenvalues.len());
    a.eigenvalues
        .iter()
        .zip(&b.eigenvalues)
        .map(|(x, y)| (x - y).abs() / y.abs())
        .fold(0.0, f64::max)
}

#[test]
fn deflated_spectrum_matches_plain_solve() {
    let lat = lattice(&Box3 {
        cells: [10, 3, 2],
        ..Default::default()
    });
    let plain = free_free_modes(&lat.k, &lat.m_s, &opts(12)).unwrap();
    let defl = free_free_modes_with_nodes(&lat.k, &lat.m_s, &lat.coords, &opts(12)).unwrap();
    assert!(
        max_rel_diff(&defl, &plain) < 1e-10,
        "{}",
        max_rel_diff(&defl, &plain)
    );
    assert_eq!(defl.rigid_eigenvalues.len(), 6);
    let lambda1 = defl.eigenvalues[0];
    assert!(defl
        .rigid_eigenvalues
        .iter()
        .all(|l| l.abs() < 1e-6 * lambda1));
    assert!(
        defl.residuals.iter().all(|&r| r < 1e-8),
        "{:?}",
        defl.residuals
    );
    let md = support::dense_mass_bar(&lat.m_s);
    assert!(support::orthonormality_error(&defl.vectors, &md) < 1e-10);
    // the same subspaces: |φ_plain ᵀ M̄ φ_defl| = 1 column by column (no degenerate pairs here)
    let cross = plain.vectors.transpose() * &md * &defl.vectors;
    for j in 0..cross.ncols() {
        assert!(
            (cross[(j, j)].abs() - 1.0).abs() < 1e-8,
            "mode {j}: {}",
            cross[(j, j)]
        );
    }
    assert!(
        defl.stats.operator_columns <= plain.stats.operator_columns,
        "{} > {}",
        defl.stats.operator_columns,
        plain.stats.operator_columns
    );
}

#[test]
fn deflated_solve_rejects_a_supported_body() {
    let lat = lattice(&Box3 {
        cells: [6, 2, 2],
        ..Default::default()
    });
    let mut t = triplets(&lat.k, 0);
    let kd = lat.k.as_ref().to_dense();
    for a in 0..lat.coords.len() {
        if lat.coords[a][0] == 0.0 {
            for c in 0..3 {
                let i = 3 * a + c;
                t.push(faer::sparse::Triplet::new(i, i, 10.0 * kd[(i, i)]));
            }
        }
    }
    let n3 = lat.k.nrows();
    let k = faer::sparse::SparseColMat::try_new_from_triplets(n3, n3, &t).unwrap();
    let err = free_free_modes_with_nodes(&k, &lat.m_s, &lat.coords, &opts(6)).unwrap_err();
    assert!(
        matches!(err, EigenError::TooFewRigidModes { count: 0 }),
        "{err}"
    );
}

#[test]
fn deflated_solve_rejects_disconnected_bodies() {
    let a = lattice(&Box3 {
        cells: [5, 2, 2],
        ..Default::default()
    });
    let b = lattice(&Box3 {
        cells: [4, 2, 3],
        ..Default::default()
    });
    let (k, m) = disjoint_union(&a, &b);
    let mut coords = a.coords.clone();
    coords.extend(b.coords.iter().map(|p| [p[0] + 1.0, p[1], p[2]]));
    for (n_modes, expected) in [(2, 9), (10, 12)] {
        let err = free_free_modes_with_nodes(&k, &m, &coords, &opts(n_modes)).unwrap_err();
        match err {
            EigenError::TooManyRigidModes { count } => assert_eq!(count, expected),
            other => panic!("expected TooManyRigidModes, got {other}"),
        }
    }
}

#[test]
fn wrong_coordinate_count_is_a_shape_error() {
    let lat = lattice(&Box3::default());
    let err = free_free_modes_with_nodes(&lat.k, &lat.m_s, &lat.coords[1..], &opts(4)).unwrap_err();
    assert!(matches!(err, EigenError::Shape { .. }), "{err}");
}

#[test]
#[ignore = "performance probe; needs FLEXBODY_EIGEN_MESH"]
fn deflation_on_mesh() {
    let Ok(path) = std::env::var("FLEXBODY_EIGEN_MESH") else {
        println!("FLEXBODY_EIGEN_MESH not set: nothing to measure");
        return;
    };
    let mesh = flexbody_io::msh::read_msh(std::path::Path::new(&path)).expect("mesh");
    let mats = flexbody_reduce::material::Materials::uniform(
        flexbody_reduce::material::Material::preset("steel").unwrap(),
    );
    let fe = flexbody_reduce::assembly::assemble(&mesh, &mats).expect("assembly");
    let o = opts(20);
    let plain = free_free_modes(&fe.stiffness, &fe.mass_scalar, &o).unwrap();
    let defl = free_free_modes_with_nodes(&fe.stiffness, &fe.mass_scalar, &mesh.nodes, &o).unwrap();
    for (label, m) in [("plain", &plain), ("deflated", &defl)] {
        let s = &m.stats;
        println!(
            "{label}: dofs {} total {:.2} s (numeric {:.2}, solves {:.2}, orth {:.2}, finalise {:.2}); restarts {} columns {}; max residual {:.1e}",
            s.dofs, s.total_seconds, s.numeric_seconds, s.solve_seconds, s.orthogonalisation_seconds,
            s.finalise_seconds, s.restarts, s.operator_columns,
            m.residuals.iter().fold(0.0f64, |a, &r| a.max(r))
        );
    }
    println!(
        "max relative eigenvalue difference {:.2e}",
        max_rel_diff(&defl, &plain)
    );
}
