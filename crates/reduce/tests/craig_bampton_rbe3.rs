//! Craig–Bampton with RBE3 (averaging) interfaces, alone and mixed with RBE2: rigid modes from
//! one interface, fixed-interface modes against a dense null-space solve, Rayleigh–Ritz upper
//! bounds and convergence, and Exudyn's RBE3 variant on the tet10 block
//! (tests/reference/exudyn_cb.py → exudyn_cb_block.json, key "rbe3").

use crate::craig_bampton_support as support;

use faer::{Mat, Side};
use flexbody_io::Mesh;
use flexbody_reduce::assembly::FeMatrices;
use flexbody_reduce::eigen::{clamped_modes, free_free_modes, EigenOptions};
use flexbody_reduce::interface::{interfaces_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::modes::craig_bampton::{
    craig_bampton, fixed_interface_modes, static_modes, CbError, CbOptions,
};
use flexbody_reduce::reduced::apply_stiffness;
use serde_json::Value;
use support::{block, floats, max_rel_diff, orthonormality, root};

fn interfaces(mesh: &Mesh, spec: &[(&str, InterfaceKind)]) -> Vec<Interface> {
    let specs: Vec<(String, InterfaceKind)> =
        spec.iter().map(|(n, k)| (n.to_string(), *k)).collect();
    interfaces_from_mesh(mesh, &specs, WeightRule::default()).expect("interfaces")
}

const RBE2: InterfaceKind = InterfaceKind::Rbe2;
const RBE3: InterfaceKind = InterfaceKind::Rbe3;

/// Rigid motion of interface coordinate `dof` about `p` (translation e_a, rotation e_a × (x − p)).
fn rigid(dof: usize, x: [f64; 3], p: [f64; 3]) -> [f64; 3] {
    let mut u = [0.0; 3];
    if dof < 3 {
        u[dof] = 1.0;
    } else {
        let r = [x[0] - p[0], x[1] - p[1], x[2] - p[2]];
        let a = dof - 3;
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        u[b] = -r[c];
        u[c] = r[b];
    }
    u
}

/// One RBE3 interface, all static modes kept, no normal modes: each static mode *is* the rigid
/// motion of its coordinate (unit mean translation / rotation of the interface), so the basis
/// spans the six rigid modes exactly and the orthonormalised basis is six rigid columns.
#[test]
fn one_rbe3_interface_static_modes_are_the_rigid_modes() {
    for mesh_name in ["block_tet4.msh", "block_tet10.msh"] {
        let (mesh, fe) = block(mesh_name);
        let itf = interfaces(&mesh, &[("left", RBE3)]);
        let (psi, _) = static_modes(&fe, &mesh.nodes, &itf, false).expect("static modes");
        assert_eq!(psi.ncols(), 6);
        let p = itf[0].reference_point;
        let mut worst = 0.0f64;
        for dof in 0..6 {
            let (mut err, mut scale) = (0.0f64, 0.0f64);
            for (a, x) in mesh.nodes.iter().enumerate() {
                let r = rigid(dof, *x, p);
                for c in 0..3 {
                    err = err.max((psi[(3 * a + c, dof)] - r[c]).abs());
                    scale = scale.max(r[c].abs());
                }
            }
            worst = worst.max(err / scale);
        }
        println!("{mesh_name}: max |ψ − rigid motion| / max|rigid| = {worst:.2e}");
        assert!(
            worst < 1e-9,
            "{mesh_name}: static modes are not the rigid motions: {worst:e}"
        );
        let kpsi = apply_stiffness(&fe.stiffness, psi.as_ref());
        let rel = kpsi.norm_l2() / psi.norm_l2();
        println!("{mesh_name}: ‖K̄Ψ‖/‖Ψ‖ = {rel:.2e} N/m");

        let opts = CbOptions {
            keep_all_static: true,
            ..Default::default()
        };
        let cb = craig_bampton(&fe, &mesh.nodes, &itf, 0, &opts).expect("cb");
        assert_eq!(cb.vectors.ncols(), 0);
        assert_eq!(cb.rigid_eigenvalues.len(), 6);
        let (em, _) = orthonormality(&fe, &cb.rigid_vectors, &[0.0; 6]);
        assert!(em < 1e-10, "rigid vectors not M̄-orthonormal: {em:e}");
        assert!(matches!(
            craig_bampton(&fe, &mesh.nodes, &itf, 0, &CbOptions::default()),
            Err(CbError::EmptyBasis)
        ));
    }
}

fn dense(a: &faer::sparse::SparseColMat<usize, f64>) -> Mat<f64> {
    let a = a.as_ref();
    let mut d = Mat::zeros(a.nrows(), a.ncols());
    for j in 0..a.ncols() {
        for (i, &v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
            d[(i, j)] += v;
        }
    }
    d
}

/// Exact constrained eigenvalues by brute force: dense K̄, M̄ projected on an orthonormal basis of
/// {u : RBE2 nodes fixed, Σ w_j u_j = 0 and Σ w_j (x̄_j − p) × u_j = 0 per RBE3 interface}
/// (null space of Exudyn's rows from a full SVD), then a dense generalized eigensolve.
fn dense_constrained_eigenvalues(mesh: &Mesh, fe: &FeMatrices, itf: &[Interface]) -> Vec<f64> {
    let n3 = 3 * mesh.nodes.len();
    let mut fixed = vec![false; n3];
    let mut cols: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut on_rbe3 = vec![false; n3];
    for i in itf {
        let dofs: Vec<usize> = i
            .nodes
            .iter()
            .flat_map(|&a| (0..3).map(move |c| 3 * a as usize + c))
            .collect();
        match i.kind {
            InterfaceKind::Rbe2 => dofs.iter().for_each(|&d| fixed[d] = true),
            InterfaceKind::Rbe3 => {
                let nb = i.nodes.len();
                let mut c = Mat::<f64>::zeros(6, 3 * nb);
                for (j, (&a, &w)) in i.nodes.iter().zip(&i.weights).enumerate() {
                    let x = mesh.nodes[a as usize];
                    let r = [
                        x[0] - i.reference_point[0],
                        x[1] - i.reference_point[1],
                        x[2] - i.reference_point[2],
                    ];
                    let s = [[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]];
                    for q in 0..3 {
                        c[(q, 3 * j + q)] = w;
                        for p in 0..3 {
                            c[(3 + p, 3 * j + q)] = w * s[p][q];
                        }
                    }
                }
                let svd = c.svd().expect("svd");
                let v = svd.V();
                for k in 6..3 * nb {
                    cols.push((0..3 * nb).map(|r| (dofs[r], v[(r, k)])).collect());
                }
                dofs.iter().for_each(|&d| on_rbe3[d] = true);
            }
        }
    }
    for d in 0..n3 {
        if !fixed[d] && !on_rbe3[d] {
            cols.push(vec![(d, 1.0)]);
        }
    }
    let mut nb = Mat::<f64>::zeros(n3, cols.len());
    for (j, col) in cols.iter().enumerate() {
        for &(r, v) in col {
            nb[(r, j)] = v;
        }
    }
    let k = dense(&fe.stiffness);
    let m = Mat::from_fn(n3, n3, |i, j| {
        if i % 3 == j % 3 {
            dense(&fe.mass_scalar)[(i / 3, j / 3)]
        } else {
            0.0
        }
    });
    let kp = nb.transpose() * &k * &nb;
    let mp = nb.transpose() * &m * &nb;
    let l = mp.llt(Side::Lower).expect("M SPD");
    // C = L⁻¹ K L⁻ᵀ
    let lmat = l.L().to_owned();
    let mut a = kp.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        lmat.as_ref(),
        a.as_mut(),
        faer::Par::Seq,
    );
    let mut c = a.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        lmat.as_ref(),
        c.as_mut(),
        faer::Par::Seq,
    );
    let c = Mat::from_fn(c.nrows(), c.ncols(), |i, j| 0.5 * (c[(i, j)] + c[(j, i)]));
    c.self_adjoint_eigenvalues(Side::Lower).expect("eig")
}

/// The sparse fixed-interface modes (saddle-point Lanczos) equal a dense null-space solve on the
/// hex8 block for rbe3+rbe3, rbe2+rbe3 and a single rbe3 interface; the modes satisfy the
/// constraints and are M̄-orthonormal.
#[test]
fn fixed_interface_modes_match_dense_null_space_solve() {
    let (mesh, fe) = block("block_hex8.msh");
    let n_modes = 12;
    for spec in [
        vec![("left", RBE3), ("right", RBE3)],
        vec![("left", RBE2), ("right", RBE3)],
        vec![("left", RBE3)],
    ] {
        let itf = interfaces(&mesh, &spec);
        let (phi, lam) =
            fixed_interface_modes(&fe, &mesh.nodes, &itf, n_modes, &CbOptions::default())
                .expect("fixed-interface modes");
        let exact = dense_constrained_eigenvalues(&mesh, &fe, &itf);
        let worst = lam
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a / b - 1.0).abs())
            .fold(0.0, f64::max);
        println!(
            "{spec:?}: {} modes, max rel. λ error vs dense {worst:.2e}; λ0 = {:.6e}",
            lam.len(),
            lam[0]
        );
        assert!(lam.len() >= n_modes);
        assert!(
            worst < 1e-9,
            "{spec:?}: λ differ from the dense solve by {worst:e}"
        );
        let (em, ek) = orthonormality(&fe, &phi, &lam);
        assert!(
            em < 1e-10 && ek < 1e-10,
            "{spec:?}: orthonormality {em:e} {ek:e}"
        );
        // constraints: RBE2 nodes at rest, RBE3 weighted mean translation and moment zero
        for i in &itf {
            let mut worst_c = 0.0f64;
            for j in 0..phi.ncols() {
                let (mut t, mut mo, mut umax) = ([0.0; 3], [0.0; 3], 0.0f64);
                for (&a, &w) in i.nodes.iter().zip(&i.weights) {
                    let a = a as usize;
                    let u = [phi[(3 * a, j)], phi[(3 * a + 1, j)], phi[(3 * a + 2, j)]];
                    let x = mesh.nodes[a];
                    let r = [
                        x[0] - i.reference_point[0],
                        x[1] - i.reference_point[1],
                        x[2] - i.reference_point[2],
                    ];
                    let rxu = [
                        r[1] * u[2] - r[2] * u[1],
                        r[2] * u[0] - r[0] * u[2],
                        r[0] * u[1] - r[1] * u[0],
                    ];
                    for c in 0..3 {
                        t[c] += w * u[c];
                        mo[c] += w * rxu[c] / 0.1;
                        umax = umax.max(u[c].abs());
                    }
                }
                let defect = match i.kind {
                    InterfaceKind::Rbe2 => umax,
                    InterfaceKind::Rbe3 => t.iter().chain(&mo).fold(0.0f64, |m, v| m.max(v.abs())),
                };
                let col_max = (0..phi.nrows()).fold(0.0f64, |m, r| m.max(phi[(r, j)].abs()));
                worst_c = worst_c.max(defect / col_max);
            }
            assert!(
                worst_c < 1e-12,
                "{spec:?} {}: constraint defect {worst_c:e}",
                i.name
            );
        }
    }
}

/// Rayleigh–Ritz on the tet4 block, interfaces left and right, both rbe3 and mixed
/// (left rbe2, right rbe3): the CB eigenvalues are upper bounds of the exact ones — free-free
/// with all static modes kept; with interface 0 left out, the body with interface 0 held
/// (clamped for rbe2; zero weighted mean motion for rbe3, from the fixed-interface solver with
/// that interface only, itself checked against a dense solve above) — and decrease towards them
/// as the number of normal modes grows.
#[test]
fn rbe3_frequencies_are_upper_bounds_and_converge() {
    let (mesh, fe) = block("block_tet4.msh");
    let n_check = 8;
    let eo = EigenOptions {
        n_modes: n_check + 2,
        ..Default::default()
    };
    let free = free_free_modes(&fe.stiffness, &fe.mass_scalar, &eo).expect("free");
    for spec in [
        vec![("left", RBE3), ("right", RBE3)],
        vec![("left", RBE2), ("right", RBE3)],
    ] {
        let itf = interfaces(&mesh, &spec);
        let held = match itf[0].kind {
            InterfaceKind::Rbe2 => {
                clamped_modes(&fe.stiffness, &fe.mass_scalar, &itf[0].nodes, &eo)
                    .expect("clamped")
                    .eigenvalues
            }
            InterfaceKind::Rbe3 => {
                fixed_interface_modes(
                    &fe,
                    &mesh.nodes,
                    &itf[..1],
                    n_check + 2,
                    &CbOptions::default(),
                )
                .expect("held")
                .1
            }
        };
        for (keep_all, exact) in [(false, &held), (true, &free.eigenvalues)] {
            let opts = CbOptions {
                keep_all_static: keep_all,
                ..Default::default()
            };
            let mut prev: Option<Vec<f64>> = None;
            for n_normal in [4usize, 8, 16, 32] {
                let cb = craig_bampton(&fe, &mesh.nodes, &itf, n_normal, &opts).expect("cb");
                let (em, ek) = orthonormality(&fe, &cb.vectors, &cb.eigenvalues);
                assert!(em < 1e-10 && ek < 1e-10, "orthonormality {em:e} {ek:e}");
                assert_eq!(
                    cb.vectors.ncols(),
                    cb.n_static + cb.normal_eigenvalues.len() - if keep_all { 6 } else { 0 }
                );
                let errs: Vec<f64> = (0..n_check)
                    .map(|j| cb.eigenvalues[j] / exact[j] - 1.0)
                    .collect();
                println!(
                    "{spec:?} keep_all={keep_all} n_normal={n_normal}: rel. eigenvalue errors {:?}",
                    errs.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>()
                );
                for (j, e) in errs.iter().enumerate() {
                    assert!(
                        *e > -1e-9,
                        "mode {j}: CB eigenvalue below the exact one (rel {e:e})"
                    );
                }
                if let Some(p) = &prev {
                    for (j, (now, before)) in cb.eigenvalues.iter().zip(p).take(n_check).enumerate()
                    {
                        assert!(
                            *now <= before * (1.0 + 1e-9),
                            "mode {j} did not decrease: {now} > {before}"
                        );
                    }
                }
                if n_normal == 32 {
                    assert!(
                        errs.iter().all(|e| *e < 1e-2),
                        "32 normal modes: errors {errs:?}"
                    );
                }
                prev = Some(cb.eigenvalues.clone());
            }
        }
    }
}

/// Against Exudyn's `ComputeHurtyCraigBamptonModes(computationMode=RBE3)` on the same tet10
/// matrices, both interfaces rbe3 with equal node weights 1/n_B (Exudyn's default; ours set
/// the same way), 16 normal modes, both orthonormalised the same way: frequencies to 1e-6.
#[test]
fn rbe3_block_matches_exudyn() {
    let path = root().join("tests/reference/exudyn_cb_block.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let r: Value = serde_json::from_str(&text).expect("JSON");
    let refr = &r["rbe3"];
    assert!(
        refr.is_object(),
        "{} has no \"rbe3\" record: rerun tests/reference/exudyn_cb.py",
        path.display()
    );
    assert_eq!(refr["weights"].as_str(), Some("equal"));
    let mesh_name = r["mesh"].as_str().expect("mesh");
    let n_normal = r["n_normal"].as_u64().expect("n_normal") as usize;
    let (mesh, fe) = block(mesh_name);
    let itf: Vec<Interface> = ["left", "right"]
        .iter()
        .map(|n| Interface::equal_weights(n, RBE3, mesh.node_sets[*n].clone(), &mesh.nodes))
        .collect();
    for (key, keep_all) in [("attached", false), ("keep_all", true)] {
        let opts = CbOptions {
            keep_all_static: keep_all,
            ..Default::default()
        };
        let t = std::time::Instant::now();
        let cb = craig_bampton(&fe, &mesh.nodes, &itf, n_normal, &opts).expect("cb");
        let secs = t.elapsed().as_secs_f64();
        let rk = &refr[key];
        let fi = floats(&rk["fixed_interface_eigenvalues"]);
        assert_eq!(cb.normal_eigenvalues.len(), n_normal);
        let worst_fi = max_rel_diff(&cb.normal_eigenvalues, &fi);
        let f_ref = floats(&rk["frequencies_hz"]);
        let f = cb.frequencies_hz();
        assert_eq!(f.len(), f_ref.len(), "{key}: column counts differ");
        let worst = max_rel_diff(&f, &f_ref);
        println!(
            "rbe3 {key}: {} columns in {secs:.2} s (Exudyn {:.2} s); max rel. freq. diff {worst:.2e}, fixed-interface λ {worst_fi:.2e}; cond_before {:.3e} (Exudyn basis {:.3e})",
            f.len(),
            rk["exudyn_seconds"].as_f64().unwrap_or(f64::NAN),
            cb.cond_before,
            rk["cond_normalised_gram"].as_f64().unwrap_or(f64::NAN),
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
        assert!(em < 1e-10 && ek < 1e-10, "{key}: {em:e} {ek:e}");
        // attached frame: interface 0's weighted mean displacement is zero in every column
        if !keep_all {
            let w = 1.0 / itf[0].nodes.len() as f64;
            let mut worst_t = 0.0f64;
            for j in 0..cb.vectors.ncols() {
                for c in 0..3 {
                    let t: f64 = itf[0]
                        .nodes
                        .iter()
                        .map(|&a| w * cb.vectors[(3 * a as usize + c, j)])
                        .sum();
                    worst_t = worst_t.max(t.abs());
                }
            }
            assert!(
                worst_t < 1e-12,
                "{key}: interface 0 mean translation {worst_t:e}"
            );
        }
    }
}
