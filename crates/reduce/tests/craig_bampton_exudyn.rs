//! Craig–Bampton on the tet10 block with RBE2 interfaces `left` and `right` and 16 normal modes
//! against Exudyn's `FEMinterface.ComputeHurtyCraigBamptonModes` on the same matrices, both
//! orthonormalised the same way (reference: tests/reference/exudyn_cb.py → exudyn_cb_block.json).

use crate::craig_bampton_support as support;

use flexbody_reduce::modes::craig_bampton::{craig_bampton, CbOptions, KIND};
use serde_json::Value;
use support::{block, floats, max_rel_diff, orthonormality, rbe2, root};

fn sha256_hex(path: &std::path::Path) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(std::fs::read(path).expect("mesh"))
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn block_two_interfaces_matches_exudyn() {
    let path = root().join("tests/reference/exudyn_cb_block.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let r: Value = serde_json::from_str(&text).expect("JSON");
    let mesh_name = r["mesh"].as_str().expect("mesh");
    assert_eq!(
        r["mesh_sha256"].as_str().expect("sha"),
        sha256_hex(&root().join("data/meshes").join(mesh_name)),
        "exudyn_cb_block.json was made from another version of {mesh_name}: rerun tests/reference/exudyn_cb.py"
    );
    let n_normal = r["n_normal"].as_u64().expect("n_normal") as usize;
    let (mesh, fe) = block(mesh_name);
    let itf = rbe2(&mesh, &["left", "right"]);
    for (key, keep_all) in [("attached", false), ("keep_all", true)] {
        let opts = CbOptions {
            keep_all_static: keep_all,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let cb = craig_bampton(&fe, &mesh.nodes, &itf, n_normal, &opts).expect("cb");
        let secs = t.elapsed().as_secs_f64();
        let refr = &r[key];
        assert_eq!(
            cb.normal_eigenvalues.len(),
            n_normal,
            "a degenerate cluster extended the normal modes"
        );
        // fixed-interface eigenvalues
        let fi = floats(&refr["fixed_interface_eigenvalues"]);
        let worst_fi = max_rel_diff(&cb.normal_eigenvalues, &fi);
        // orthonormalised frequencies
        let f_ref = floats(&refr["frequencies_hz"]);
        let f = cb.frequencies_hz();
        assert_eq!(f.len(), f_ref.len(), "{key}: column counts differ");
        let worst = max_rel_diff(&f, &f_ref);
        println!(
            "{key}: {} columns in {secs:.2} s (Exudyn {:.2} s); max rel. freq. diff {worst:.2e}, fixed-interface λ {worst_fi:.2e}; cond_before {:.3e}",
            f.len(),
            refr["exudyn_seconds"].as_f64().unwrap_or(f64::NAN),
            cb.cond_before
        );
        for (j, (a, b)) in f.iter().zip(&f_ref).enumerate() {
            assert!(
                (a / b - 1.0).abs() < 1e-6,
                "{key} column {j}: {a} Hz vs Exudyn {b} Hz"
            );
        }
        assert!(
            worst_fi < 1e-8,
            "{key}: fixed-interface eigenvalues differ by {worst_fi:e}"
        );
        let (em, ek) = orthonormality(&fe, &cb.vectors, &cb.eigenvalues);
        assert!(
            em < 1e-10 && ek < 1e-10,
            "{key}: ‖ΨᵀM̄Ψ − I‖ = {em:e}, ‖ΨᵀK̄Ψ − Λ‖/λmax = {ek:e}"
        );
        assert_eq!(cb.table.len(), f.len());
        assert!(cb.table.iter().all(|c| c.share > 0.0 && c.share <= 1.0));
        assert_eq!(KIND, "craig-bampton");
        if keep_all {
            assert_eq!(cb.rigid_eigenvalues.len(), 6);
        }
        // the attached frame: interface 0 does not move in any column
        if !keep_all {
            let moved = itf[0]
                .nodes
                .iter()
                .flat_map(|&a| (0..3).map(move |c| 3 * a as usize + c))
                .fold(0.0f64, |m, row| {
                    (0..cb.vectors.ncols()).fold(m, |m, j| m.max(cb.vectors[(row, j)].abs()))
                });
            assert_eq!(moved, 0.0, "interface 0 moves in the attached-frame basis");
        }
    }
}
