//! Assembly timing and peak memory on generated tet10 boxes (~60k and ~300k DOF).
//! Benchmarks, not checks of numbers: run with
//! `cargo test -p flexbody-reduce --test integration assembly_bench:: -- --ignored --nocapture --test-threads=1`.

use crate::element_support;

use std::time::Instant;

use element_support::box_mesh;
use flexbody_io::ElementKind;
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::material::{Material, Materials};

/// Peak resident set size of this process (VmHWM), MiB.
fn peak_rss_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|kb| kb.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn run(kind: ElementKind, cells: [usize; 3]) {
    let mesh = box_mesh(kind, cells, [1.0, 0.2, 0.2], 0.15, 1, None);
    let mats = Materials::uniform(Material::preset("steel").unwrap());
    let before = peak_rss_mib();
    let t = Instant::now();
    let fe = assemble(&mesh, &mats).unwrap();
    let dt = t.elapsed().as_secs_f64();
    let exact = 7850.0 * 0.04;
    assert!((fe.mass - exact).abs() < 1e-12 * exact);
    println!(
        "{kind:?} {cells:?}: {} nodes, {} DOF, {} elements, {} colours, nnz(M_s) {}, nnz(K) {}: \
         assembly {dt:.3} s ({:?}), peak RSS {before:.0} MiB before, {:.0} MiB after",
        mesh.node_count(),
        3 * mesh.node_count(),
        mesh.volume_element_count(),
        fe.colours,
        fe.mass_scalar.compute_nnz(),
        fe.stiffness.compute_nnz(),
        fe.timings,
        peak_rss_mib()
    );
}

#[test]
#[ignore = "benchmark"]
fn bench_tet10_60k_dof() {
    run(ElementKind::Tet10, [36, 8, 8]);
}

#[test]
#[ignore = "benchmark"]
fn bench_tet10_300k_dof() {
    run(ElementKind::Tet10, [65, 13, 13]);
}

#[test]
#[ignore = "benchmark"]
fn bench_hex20_60k_dof() {
    run(ElementKind::Hex20, [40, 8, 8]);
}

#[test]
#[ignore = "benchmark"]
fn bench_block_tet10_mesh() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes/block_tet10.msh");
    let mesh = flexbody_io::msh::read_msh(&path).unwrap();
    let mats = Materials::uniform(Material::preset("steel").unwrap());
    for run in 0..3 {
        let t = Instant::now();
        let fe = assemble(&mesh, &mats).unwrap();
        println!(
            "block_tet10.msh run {run}: {} DOF, assembly {:.1} ms ({:?})",
            3 * mesh.node_count(),
            t.elapsed().as_secs_f64() * 1e3,
            fe.timings
        );
    }
}
