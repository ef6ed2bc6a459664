//! Shared helpers of the Craig–Bampton tests: the block meshes, steel matrices, interfaces.

#![allow(dead_code)]

use std::path::PathBuf;

use faer::Mat;
use flexbody_io::Mesh;
use flexbody_reduce::assembly::{assemble, FeMatrices};
use flexbody_reduce::interface::{interfaces_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::reduced::reduced_matrices;

/// Repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A committed block mesh and its steel FE matrices.
pub fn block(name: &str) -> (Mesh, FeMatrices) {
    let path = root().join("data/meshes").join(name);
    let mesh =
        flexbody_io::msh::read_msh(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let fe = assemble(
        &mesh,
        &Materials::uniform(Material::preset("steel").expect("steel")),
    )
    .expect("assembly");
    (mesh, fe)
}

/// RBE2 interfaces on the named node sets (default weights).
pub fn rbe2(mesh: &Mesh, names: &[&str]) -> Vec<Interface> {
    let specs: Vec<(String, InterfaceKind)> = names
        .iter()
        .map(|n| (n.to_string(), InterfaceKind::Rbe2))
        .collect();
    interfaces_from_mesh(mesh, &specs, WeightRule::default()).expect("interfaces")
}

/// max |ΨᵀM̄Ψ − I| and max |ΨᵀK̄Ψ − diag(λ)| / max λ.
pub fn orthonormality(fe: &FeMatrices, psi: &Mat<f64>, lam: &[f64]) -> (f64, f64) {
    let (m, k) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, psi.as_ref());
    let lmax = lam.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let (mut em, mut ek) = (0.0f64, 0.0f64);
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            let (tm, tk) = if i == j { (1.0, lam[i]) } else { (0.0, 0.0) };
            em = em.max((m[(i, j)] - tm).abs());
            ek = ek.max((k[(i, j)] - tk).abs() / lmax);
        }
    }
    (em, ek)
}

/// The numbers of a JSON array (panics on anything else: reference files are ours).
pub fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// max |a/b − 1| over the common entries.
pub fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x / y - 1.0).abs())
        .fold(0.0, f64::max)
}
