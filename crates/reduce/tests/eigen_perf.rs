//! Performance probes of the eigensolver (ignored; run with
//! `cargo test -p flexbody-reduce --release --test integration eigen_perf:: -- --ignored --nocapture`).
//! They report timings, factor size and peak memory; nothing is asserted about speed.
//! `FLEXBODY_EIGEN_MESH=/path/block.msh` adds a run on a real mesh assembled by the crate.

use crate::eigen_support as support;

use std::time::Instant;

use faer::sparse::SparseColMat;
use flexbody_reduce::eigen::{free_free_modes, EigenOptions, Ordering};

fn peak_rss_mib() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn run(label: &str, k: &SparseColMat<usize, f64>, m_s: &SparseColMat<usize, f64>) {
    let blocks: Vec<usize> = std::env::var("FLEXBODY_EIGEN_BLOCKS")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![4]);
    let ordering = match std::env::var("FLEXBODY_EIGEN_ORDERING").as_deref() {
        Ok("dof") => Ordering::DofAmd,
        _ => Ordering::NodeAmd,
    };
    for b in blocks {
        let opts = EigenOptions {
            n_modes: 20,
            block_size: b,
            ordering,
            threads: env_usize("FLEXBODY_EIGEN_THREADS", 0),
            ..Default::default()
        };
        let t = Instant::now();
        let modes = free_free_modes(k, m_s, &opts).expect("eigen solve");
        let s = &modes.stats;
        println!(
            "{label}: dofs {} block {b} {ordering:?}: total {:.2} s (shifted {:.2}, symbolic {:.2}, numeric {:.2}, solves {:.2}, mass {:.2}, orth {:.2}, finalise {:.2}), wall {:.2} s; factor nnz {} ({:.0} MiB); restarts {} operator columns {}; max residual {:.1e}; peak RSS {:.0} MiB",
            s.dofs, s.total_seconds, s.assemble_shifted_seconds, s.symbolic_seconds, s.numeric_seconds, s.solve_seconds, s.mass_seconds,
            s.orthogonalisation_seconds, s.finalise_seconds, t.elapsed().as_secs_f64(), s.factor_nnz, s.factor_nnz as f64 * 8.0 / 1048576.0,
            s.restarts, s.operator_columns, modes.residuals.iter().fold(0.0f64, |a, &r| a.max(r)), peak_rss_mib()
        );
        let f = modes.frequencies_hz();
        println!("  first frequencies (Hz): {:?}", &f[..f.len().min(8)]);
    }
}

#[test]
#[ignore = "performance probe"]
fn lattice_tet4_60k() {
    let t = Instant::now();
    let lat = support::lattice(&support::Box3 {
        cells: [100, 13, 13],
        h: 0.01,
        ..Default::default()
    });
    println!(
        "assembled test lattice in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    run("tet4 lattice", &lat.k, &lat.m_s);
}

#[test]
#[ignore = "performance probe"]
fn lattice_tet4_300k() {
    let lat = support::lattice(&support::Box3 {
        cells: [200, 22, 22],
        h: 0.005,
        ..Default::default()
    });
    run("tet4 lattice", &lat.k, &lat.m_s);
}

#[test]
#[ignore = "performance probe; needs FLEXBODY_EIGEN_MESH"]
fn real_mesh() {
    let Ok(path) = std::env::var("FLEXBODY_EIGEN_MESH") else {
        println!("FLEXBODY_EIGEN_MESH not set: nothing to measure");
        return;
    };
    let t = Instant::now();
    let mesh = flexbody_io::msh::read_msh(std::path::Path::new(&path)).expect("mesh");
    let mats = flexbody_reduce::material::Materials::uniform(
        flexbody_reduce::material::Material::preset("steel").unwrap(),
    );
    let fe = flexbody_reduce::assembly::assemble(&mesh, &mats).expect("assembly");
    println!(
        "read + assembled {path} in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    run("mesh", &fe.stiffness, &fe.mass_scalar);
}
