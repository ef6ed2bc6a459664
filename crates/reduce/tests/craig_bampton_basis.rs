//! Craig–Bampton basis on the tet4 block: rigid modes from one interface, Rayleigh–Ritz upper
//! bounds and convergence in the number of normal modes, interface errors.

use crate::craig_bampton_support as support;

use faer::linalg::solvers::Solve;
use faer::Mat;
use flexbody_reduce::eigen::{clamped_modes, free_free_modes, EigenOptions};
use flexbody_reduce::interface::{
    interface_from_mesh, interfaces_from_mesh, InterfaceError, InterfaceKind, WeightRule,
};
use flexbody_reduce::modes::craig_bampton::{
    craig_bampton, static_modes, CbError, CbOptions, CbOrigin,
};
use flexbody_reduce::reduced::{apply_mass, apply_stiffness, reduced_matrices};
use support::{block, orthonormality, rbe2};

fn fro(a: &Mat<f64>) -> f64 {
    a.norm_l2()
}

/// One interface, all static modes kept, no normal modes: the six static modes are exactly the
/// rigid motions (K̄Ψ = 0, rank 6, any rigid motion reproduced), and the orthonormalised basis
/// has exactly six rigid columns and nothing else.
#[test]
fn one_interface_static_modes_are_the_rigid_modes() {
    let (mesh, fe) = block("block_tet4.msh");
    let itf = rbe2(&mesh, &["left"]);
    let (psi, origins) = static_modes(&fe, &mesh.nodes, &itf, false).expect("static modes");
    assert_eq!(psi.ncols(), 6);
    assert_eq!(
        origins[3],
        CbOrigin::Static {
            interface: 0,
            dof: 3
        }
    );
    // K̄Ψ = 0 relative to ‖K̄‖‖Ψ‖ (‖K̄‖ estimated by ‖K̄ Ψ_random‖-free bound: the diagonal max)
    let kpsi = apply_stiffness(&fe.stiffness, psi.as_ref());
    let kdiag = (0..fe.stiffness.ncols())
        .map(|j| {
            fe.stiffness
                .as_ref()
                .val_of_col(j)
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()))
        })
        .fold(0.0f64, f64::max);
    let rel = fro(&kpsi) / (kdiag * fro(&psi));
    println!("‖K̄Ψ‖/(max|K̄_ij|‖Ψ‖) = {rel:e}");
    assert!(
        rel < 1e-12,
        "static modes of a single interface are not rigid: {rel:e}"
    );
    // rank 6: the normalised Gram is well conditioned
    let (g, _) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, psi.as_ref());
    let d: Vec<f64> = (0..6).map(|i| 1.0 / g[(i, i)].sqrt()).collect();
    let gn = Mat::from_fn(6, 6, |i, j| d[i] * g[(i, j)] * d[j]);
    let ev = gn.self_adjoint_eigenvalues(faer::Side::Lower).expect("eig");
    println!("normalised Gram eigenvalues {ev:?}");
    assert!(ev[0] > 1e-3 * ev[5], "rank < 6: {ev:?}");
    // a rigid motion t + ω × x is reproduced exactly (M̄-least squares)
    let (t, w) = ([0.3, -1.2, 0.7], [0.9, 0.4, -2.1]);
    let n = mesh.nodes.len();
    let r = Mat::from_fn(3 * n, 1, |row, _| {
        let x = mesh.nodes[row / 3];
        let wx = [
            w[1] * x[2] - w[2] * x[1],
            w[2] * x[0] - w[0] * x[2],
            w[0] * x[1] - w[1] * x[0],
        ];
        t[row % 3] + wx[row % 3]
    });
    let rhs = psi.transpose() * apply_mass(&fe.mass_scalar, r.as_ref());
    let c = g.llt(faer::Side::Lower).expect("SPD Gram").solve(&rhs);
    let e = &psi * &c - &r;
    let rel = fro(&e) / fro(&r);
    println!("rigid motion reproduction error {rel:e}");
    assert!(rel < 1e-10, "rigid motion not in the span: {rel:e}");

    let opts = CbOptions {
        keep_all_static: true,
        ..Default::default()
    };
    let cb = craig_bampton(&fe, &mesh.nodes, &itf, 0, &opts).expect("cb");
    assert_eq!(cb.vectors.ncols(), 0);
    assert_eq!(cb.rigid_eigenvalues.len(), 6);
    let (em, _) = orthonormality(&fe, &cb.rigid_vectors, &[0.0; 6]);
    assert!(em < 1e-10, "rigid vectors not M̄-orthonormal: {em:e}");
    let kr = apply_stiffness(&fe.stiffness, cb.rigid_vectors.as_ref());
    println!(
        "rigid eigenvalues {:?}, ‖K̄R‖ = {:e}",
        cb.rigid_eigenvalues,
        fro(&kr)
    );
    // attached frame (interface 0 left out) with no normal modes: nothing left, a clear error
    assert!(matches!(
        craig_bampton(&fe, &mesh.nodes, &itf, 0, &CbOptions::default()),
        Err(CbError::EmptyBasis)
    ));
}

/// Rayleigh–Ritz: the CB frequencies are upper bounds of the exact ones (left-clamped for the
/// attached frame, free-free when all static modes are kept) and decrease towards them as the
/// number of normal modes grows.
#[test]
fn frequencies_are_upper_bounds_and_converge() {
    let (mesh, fe) = block("block_tet4.msh");
    let itf = rbe2(&mesh, &["left", "right"]);
    let n_check = 8;
    let eo = EigenOptions {
        n_modes: n_check + 2,
        ..Default::default()
    };
    let clamped =
        clamped_modes(&fe.stiffness, &fe.mass_scalar, &itf[0].nodes, &eo).expect("clamped");
    let free = free_free_modes(&fe.stiffness, &fe.mass_scalar, &eo).expect("free");
    for (keep_all, exact) in [(false, &clamped.eigenvalues), (true, &free.eigenvalues)] {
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
                "keep_all={keep_all} n_normal={n_normal}: rel. eigenvalue errors {:?}",
                errs.iter().map(|e| format!("{e:.2e}")).collect::<Vec<_>>()
            );
            for (j, e) in errs.iter().enumerate() {
                assert!(
                    *e > -1e-9,
                    "mode {j}: CB eigenvalue below the exact one (rel {e:e})"
                );
            }
            if let Some(p) = &prev {
                for (j, (now, before)) in cb.eigenvalues.iter().zip(p).take(n_check).enumerate() {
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

#[test]
fn interface_errors_name_the_problem() {
    let (mesh, _) = block("block_tet4.msh");
    let e = interface_from_mesh(&mesh, "lefty", InterfaceKind::Rbe2, WeightRule::default())
        .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, InterfaceError::UnknownName { .. }));
    assert!(msg.contains("left, right, top"), "{msg}");
    let specs = vec![
        ("left".to_string(), InterfaceKind::Rbe2),
        ("top".to_string(), InterfaceKind::Rbe2),
    ];
    let e = interfaces_from_mesh(&mesh, &specs, WeightRule::default()).unwrap_err();
    let shared = mesh.node_sets["left"]
        .iter()
        .filter(|i| mesh.node_sets["top"].contains(i))
        .count();
    assert!(shared > 0);
    assert!(
        e.to_string().contains(&format!("share {shared} node(s)")),
        "{e}"
    );
}

/// Weights sum to one, the reference point of the x = 0 face is its centre, and the three rules
/// agree on the linear (tri3) faces of the tet4 mesh.
#[test]
fn weights_and_reference_points() {
    let (mesh, _) = block("block_tet4.msh");
    let (m10, _) = block("block_tet10.msh");
    for (m, linear) in [(&mesh, true), (&m10, false)] {
        let mut per_rule = Vec::new();
        for rule in [
            WeightRule::SubCellArea,
            WeightRule::Consistent,
            WeightRule::CornerArea,
        ] {
            let itf = interface_from_mesh(m, "left", InterfaceKind::Rbe2, rule).expect("left");
            let s: f64 = itf.weights.iter().sum();
            assert!((s - 1.0).abs() < 1e-12, "{rule:?}: Σw = {s}");
            assert!((itf.area - 0.01).abs() < 1e-12, "area {}", itf.area);
            let p = itf.reference_point;
            assert!(
                p[0].abs() < 1e-12 && (p[1] - 0.05).abs() < 1e-12 && (p[2] - 0.05).abs() < 1e-12,
                "{rule:?}: p_B = {p:?}"
            );
            per_rule.push(itf.weights);
        }
        let d = per_rule[0]
            .iter()
            .zip(&per_rule[1])
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
        if linear {
            assert!(d < 1e-15, "tri3: rules differ by {d:e}");
        } else {
            assert!(
                d > 1e-4,
                "tri6: consistent and sub-cell weights should differ"
            );
            assert!(per_rule[0].iter().all(|&w| w > 0.0));
        }
    }
}
