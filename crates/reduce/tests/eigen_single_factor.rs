//! The single-precision factor with double-precision refinement (`FactorPrecision::SingleRefined`,
//! docs/theory.md §13.13): on the bundled meshes the free-free and clamped frequencies equal those of
//! the double-precision factor to 1e-10 relative and the factor takes half the bytes; where the
//! single-precision Cholesky fails (hex8 block) the double factor is used.

use std::path::Path;

use flexbody_reduce::eigen::{
    clamped_modes, free_free_modes, EigenOptions, Eigenmodes, FactorPrecision,
};
use flexbody_reduce::material::{Material, Materials};

fn bundled(name: &str) -> flexbody_reduce::assembly::FeMatrices {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    let mesh = flexbody_io::msh::read_msh(&path).expect("bundled mesh");
    let steel = Materials::uniform(Material::preset("steel").expect("steel"));
    flexbody_reduce::assembly::assemble(&mesh, &steel).expect("assembly")
}

fn opts(precision: FactorPrecision) -> EigenOptions<'static> {
    EigenOptions {
        n_modes: 20,
        factor_precision: precision,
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
fn single_factor_gives_the_double_frequencies_on_the_bundled_meshes() {
    for name in ["block_tet10.msh", "block_tet4.msh", "block_hex8.msh"] {
        let fe = bundled(name);
        let double = free_free_modes(
            &fe.stiffness,
            &fe.mass_scalar,
            &opts(FactorPrecision::Double),
        )
        .expect("double");
        let single = free_free_modes(
            &fe.stiffness,
            &fe.mass_scalar,
            &opts(FactorPrecision::SingleRefined),
        )
        .expect("single, refined");
        let diff = max_rel_diff(&single, &double);
        println!(
            "{name}: {} DOF, max rel. eigenvalue diff {diff:.2e}, factor {} → {} bytes, {} refinement solves for {} operator columns",
            double.stats.dofs,
            double.stats.factor_bytes,
            single.stats.factor_bytes,
            single.stats.refinement_solves,
            single.stats.operator_columns
        );
        assert!(diff <= 1e-10, "{name}: {diff:e}");
        assert_eq!(double.stats.refinement_solves, 0);
        if name == "block_hex8.msh" {
            // K̄ − σM̄ at the automatic shift is singular in single precision there: the
            // factor falls back to double precision
            assert_eq!(
                single.stats.factor_bytes, double.stats.factor_bytes,
                "{name}"
            );
            assert_eq!(single.stats.refinement_solves, 0, "{name}");
        } else {
            assert_eq!(
                2 * single.stats.factor_bytes,
                double.stats.factor_bytes,
                "{name}"
            );
            assert!(
                single.stats.refinement_solves > 0,
                "{name}: no refinement made"
            );
        }
    }
}

#[test]
fn single_factor_gives_the_double_clamped_frequencies() {
    let fe = bundled("block_tet10.msh");
    let mesh = flexbody_io::msh::read_msh(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes/block_tet10.msh"),
    )
    .unwrap();
    let fixed: Vec<u32> = (0..mesh.node_count() as u32)
        .filter(|&i| mesh.nodes[i as usize][0] < 1e-9)
        .collect();
    assert!(!fixed.is_empty());
    let double = clamped_modes(
        &fe.stiffness,
        &fe.mass_scalar,
        &fixed,
        &opts(FactorPrecision::Double),
    )
    .unwrap();
    let single = clamped_modes(
        &fe.stiffness,
        &fe.mass_scalar,
        &fixed,
        &opts(FactorPrecision::SingleRefined),
    )
    .unwrap();
    let diff = max_rel_diff(&single, &double);
    println!("clamped block_tet10: max rel. diff {diff:.2e}");
    assert!(diff <= 1e-10, "{diff:e}");
}
