//! Fill-reducing orderings: nested dissection gives the same spectrum as node AMD, and a probe
//! comparing factor size and timings (`FLEXBODY_EIGEN_MESH=/path/block.msh cargo test --release
//! -p flexbody-reduce --test integration eigen_ordering:: -- --ignored --nocapture`).

use crate::eigen_support as support;

use faer::sparse::SparseColMat;
use flexbody_reduce::eigen::{free_free_modes, EigenOptions, Eigenmodes, Ordering};
use support::{lattice, Box3};

fn solve(
    k: &SparseColMat<usize, f64>,
    m_s: &SparseColMat<usize, f64>,
    ordering: Ordering,
) -> Eigenmodes {
    free_free_modes(
        k,
        m_s,
        &EigenOptions {
            n_modes: 20,
            ordering,
            ..Default::default()
        },
    )
    .expect("eigen solve")
}

/// Largest |λ_a − λ_b| / λ_max over the elastic modes, both lists sorted.
fn max_rel_diff(a: &Eigenmodes, b: &Eigenmodes) -> f64 {
    assert_eq!(a.eigenvalues.len(), b.eigenvalues.len());
    let scale = a.eigenvalues.iter().fold(0.0f64, |m, &l| m.max(l.abs()));
    a.eigenvalues
        .iter()
        .zip(&b.eigenvalues)
        .map(|(x, y)| (x - y).abs() / scale)
        .fold(0.0, f64::max)
}

#[test]
fn nested_dissection_matches_node_amd_spectrum() {
    // large enough (≈ 6k nodes) that the dissection recurses several levels
    let lat = lattice(&Box3 {
        cells: [60, 8, 8],
        h: 0.01,
        ..Default::default()
    });
    let amd = solve(&lat.k, &lat.m_s, Ordering::NodeAmd);
    let nd = solve(&lat.k, &lat.m_s, Ordering::NestedDissection);
    let d = max_rel_diff(&amd, &nd);
    assert!(d < 1e-10, "eigenvalues differ by {d:.2e} (relative)");
    assert!(
        nd.residuals.iter().all(|&r| r < 1e-8),
        "residuals {:?}",
        nd.residuals
    );
    let ml = solve(&lat.k, &lat.m_s, Ordering::MultilevelDissection);
    let d = max_rel_diff(&amd, &ml);
    assert!(
        d < 1e-10,
        "multilevel: eigenvalues differ by {d:.2e} (relative)"
    );
    assert!(
        ml.residuals.iter().all(|&r| r < 1e-8),
        "residuals {:?}",
        ml.residuals
    );
    // Auto keeps whichever of the two has the smaller factor (the multilevel dissection is a
    // candidate from 50k nodes on only)
    let auto = solve(&lat.k, &lat.m_s, Ordering::Auto);
    assert_eq!(
        auto.stats.factor_nnz,
        amd.stats.factor_nnz.min(nd.stats.factor_nnz),
        "Auto factor nnz vs AMD {} / ND {}",
        amd.stats.factor_nnz,
        nd.stats.factor_nnz
    );
    assert!(max_rel_diff(&amd, &auto) < 1e-10);
    println!(
        "lattice factor nnz: AMD {} ND {} multilevel ND {}",
        amd.stats.factor_nnz, nd.stats.factor_nnz, ml.stats.factor_nnz
    );
}

#[test]
fn nested_dissection_is_deterministic() {
    let lat = lattice(&Box3 {
        cells: [30, 6, 5],
        h: 0.02,
        ..Default::default()
    });
    let a = solve(&lat.k, &lat.m_s, Ordering::NestedDissection);
    let b = solve(&lat.k, &lat.m_s, Ordering::NestedDissection);
    assert_eq!(a.stats.factor_nnz, b.stats.factor_nnz);
    assert_eq!(a.eigenvalues, b.eigenvalues);
}

#[test]
#[ignore = "performance probe; needs FLEXBODY_EIGEN_MESH"]
fn compare_orderings_on_mesh() {
    let Ok(path) = std::env::var("FLEXBODY_EIGEN_MESH") else {
        println!("FLEXBODY_EIGEN_MESH not set: nothing to measure");
        return;
    };
    let mesh = flexbody_io::msh::read_msh(std::path::Path::new(&path)).expect("mesh");
    let mats = flexbody_reduce::material::Materials::uniform(
        flexbody_reduce::material::Material::preset("steel").unwrap(),
    );
    let fe = flexbody_reduce::assembly::assemble(&mesh, &mats).expect("assembly");
    let mut runs = Vec::new();
    for ordering in [
        Ordering::NodeAmd,
        Ordering::NestedDissection,
        Ordering::Auto,
    ] {
        let m = solve(&fe.stiffness, &fe.mass_scalar, ordering);
        let s = &m.stats;
        println!(
            "{path}: dofs {} {ordering:?}: factor nnz {} | symbolic {:.2} s numeric {:.2} s solves {:.2} s ({} columns) total {:.2} s",
            s.dofs, s.factor_nnz, s.symbolic_seconds, s.numeric_seconds, s.solve_seconds, s.operator_columns, s.total_seconds
        );
        runs.push(m);
    }
    println!(
        "max relative eigenvalue difference {:.2e}",
        max_rel_diff(&runs[0], &runs[1])
    );
}
