//! Assembly of the committed block meshes (1.0 × 0.1 × 0.1 m, written by
//! scripts/make-meshes.py with Gmsh, read with flexbody_io::msh::read_msh): exact mass and
//! volume, symmetric K̄ that annihilates the six rigid motions.

use crate::element_support;

use std::path::PathBuf;
use std::time::Instant;

use element_support::{norm, rigid_modes, spmv};
use flexbody_io::msh::read_msh;
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::material::{Material, Materials};

fn mesh_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name)
}

fn check(name: &str) {
    let mesh = read_msh(&mesh_path(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mats = Materials::uniform(Material::preset("steel").unwrap());
    let t = Instant::now();
    let fe = assemble(&mesh, &mats).unwrap_or_else(|e| panic!("{name}: {e}"));
    let dt = t.elapsed();
    let exact = 7850.0 * 1.0 * 0.1 * 0.1;
    let rel_mass = (fe.mass - exact).abs() / exact;
    let sum: f64 = fe.mass_scalar.val().iter().sum();
    let rel_sum = (sum - exact).abs() / exact;
    let rel_vol = (fe.volume - 0.01).abs() / 0.01;
    let kmax = fe
        .stiffness
        .val()
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let rigid = rigid_modes(&mesh.nodes)
        .iter()
        .map(|r| norm(&spmv(&fe.stiffness, r)) / (kmax * norm(r)))
        .fold(0.0f64, f64::max);
    println!(
        "{name}: {} nodes ({} DOF), {} elements, {} colours, assembly {:.1} ms; \
         mass rel err {rel_mass:.1e} (ΣM_s {rel_sum:.1e}), volume {rel_vol:.1e}, rigid {rigid:.1e}",
        mesh.node_count(),
        3 * mesh.node_count(),
        mesh.volume_element_count(),
        fe.colours,
        dt.as_secs_f64() * 1e3
    );
    assert!(
        rel_mass < 1e-12 && rel_sum < 1e-12 && rel_vol < 1e-12,
        "{name}"
    );
    assert!(rigid < 1e-12, "{name}: {rigid}");
}

#[test]
fn block_tet4() {
    check("block_tet4.msh");
}

#[test]
fn block_tet10() {
    check("block_tet10.msh");
}

#[test]
fn block_hex8() {
    check("block_hex8.msh");
}

#[test]
fn block_hex20() {
    check("block_hex20.msh");
}

#[test]
fn block_hex27() {
    check("block_hex27.msh");
}

#[test]
fn block_wedge6() {
    check("block_wedge6.msh");
}

#[test]
fn block_wedge15() {
    check("block_wedge15.msh");
}

#[test]
fn block_coarse_tet10_in_every_format() {
    for name in [
        "block_coarse_tet10_gmsh_22_ascii.msh",
        "block_coarse_tet10_gmsh_22_bin.msh",
        "block_coarse_tet10_gmsh_41_ascii.msh",
        "block_coarse_tet10_gmsh_41_bin.msh",
        "block_coarse_tet10_meshio_22_ascii.msh",
        "block_coarse_tet10_meshio_22_bin.msh",
        "block_coarse_tet10_meshio_41_ascii.msh",
        "block_coarse_tet10_meshio_41_bin.msh",
    ] {
        check(name);
    }
}
