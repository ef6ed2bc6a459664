//! The Craig–Bampton basis with one factorisation (docs/theory.md §13.17): the basis of
//! `craig_bampton` (static modes solved with the factor of the fixed-interface eigen solve, or
//! with the one saddle-point factor of RBE3 interfaces) against the two-factor result built in
//! the test from the free functions — `static_modes` (its own sparse Cholesky of K_ii, faer's)
//! and `fixed_interface_modes` (its own factor) — orthonormalised the same way: the same
//! fixed-interface frequencies to 1e-10 and the same stored columns to round-off; with the
//! single-precision factor too. Also the messages of the shared-factor entry point.

use crate::craig_bampton_support as support;

use faer::Mat;
use flexbody_io::Mesh;
use flexbody_reduce::assembly::FeMatrices;
use flexbody_reduce::eigen::{clamped_modes_and_solves, EigenError, EigenOptions, FactorPrecision};
use flexbody_reduce::interface::{interfaces_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::modes::craig_bampton::{
    craig_bampton, fixed_interface_modes, static_modes, CbBasis, CbError, CbOptions,
};
use flexbody_reduce::modes::orthonormal::orthonormalise;
use flexbody_reduce::reduced::apply_mass;
use support::{block, max_rel_diff};

fn interfaces(mesh: &Mesh, spec: &[(&str, InterfaceKind)]) -> Vec<Interface> {
    let specs: Vec<(String, InterfaceKind)> =
        spec.iter().map(|(n, k)| (n.to_string(), *k)).collect();
    interfaces_from_mesh(mesh, &specs, WeightRule::default()).expect("interfaces")
}

/// The two-factor basis: free-function static modes and fixed-interface modes, each with its
/// own factorisation, orthonormalised like `craig_bampton` (no rigid column expected).
/// Returns (fixed-interface eigenvalues, stored columns, their eigenvalues).
fn two_factor_basis(
    fe: &FeMatrices,
    mesh: &Mesh,
    itf: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> (Vec<f64>, Mat<f64>, Vec<f64>) {
    let (psi_s, _) = static_modes(fe, &mesh.nodes, itf, true).expect("static modes");
    let (phi, lam) = if n_normal == 0 {
        (Mat::zeros(psi_s.nrows(), 0), Vec::new())
    } else {
        fixed_interface_modes(fe, &mesh.nodes, itf, n_normal, opts).expect("normal modes")
    };
    let ns = psi_s.ncols();
    let psi = Mat::from_fn(psi_s.nrows(), ns + phi.ncols(), |r, c| {
        if c < ns {
            psi_s[(r, c)]
        } else {
            phi[(r, c - ns)]
        }
    });
    let o = orthonormalise(fe, psi.as_ref(), 1e-12).expect("orthonormalise");
    (lam, &psi * &o.coefficients, o.eigenvalues)
}

/// Largest |CᵀC − I| of C = Ψ_aᵀ M̄ Ψ_b (both M̄-orthonormal: 0 when they span the same space)
/// and the smallest |C_jj| over the columns whose eigenvalue is apart from its neighbours by
/// more than 1e-6 relative (1 when those columns are the same up to sign).
fn alignment(fe: &FeMatrices, a: &Mat<f64>, b: &Mat<f64>, lam: &[f64]) -> (f64, f64) {
    let c = a.transpose() * apply_mass(&fe.mass_scalar, b.as_ref());
    let ctc = c.transpose() * &c;
    let mut span = 0.0f64;
    for i in 0..ctc.nrows() {
        for j in 0..ctc.ncols() {
            let target = if i == j { 1.0 } else { 0.0 };
            span = span.max((ctc[(i, j)] - target).abs());
        }
    }
    let apart = |j: usize| {
        let near = |k: usize| (lam[k] - lam[j]).abs() <= 1e-6 * lam[j].abs();
        let below = j > 0 && near(j - 1);
        let above = j + 1 < lam.len() && near(j + 1);
        !below && !above
    };
    let diag = (0..lam.len())
        .filter(|&j| apart(j))
        .map(|j| c[(j, j)].abs())
        .fold(1.0f64, f64::min);
    (span, diag)
}

/// The one-factor basis against the two-factor one (frequencies, stored columns).
fn check_against_two_factors(
    what: &str,
    fe: &FeMatrices,
    mesh: &Mesh,
    itf: &[Interface],
    n_normal: usize,
    opts: &CbOptions,
) -> CbBasis {
    let cb = craig_bampton(fe, &mesh.nodes, itf, n_normal, opts).expect("craig_bampton");
    let (lam_ref, vectors_ref, eig_ref) = two_factor_basis(fe, mesh, itf, n_normal, opts);
    assert_eq!(cb.normal_eigenvalues.len(), lam_ref.len(), "{what}");
    assert_eq!(cb.eigenvalues.len(), eig_ref.len(), "{what}");
    let fixed = max_rel_diff(&cb.normal_eigenvalues, &lam_ref);
    let stored = max_rel_diff(&cb.eigenvalues, &eig_ref);
    let (span, diag) = alignment(fe, &cb.vectors, &vectors_ref, &cb.eigenvalues);
    println!(
        "{what}: fixed-interface λ {fixed:.1e}, stored λ {stored:.1e}, |CᵀC − I| {span:.1e}, \
         min |C_jj| 1 − {:.1e}",
        1.0 - diag
    );
    assert!(
        fixed < 1e-10,
        "{what}: fixed-interface eigenvalues differ by {fixed:e}"
    );
    assert!(
        stored < 1e-10,
        "{what}: stored eigenvalues differ by {stored:e}"
    );
    assert!(span < 1e-9, "{what}: spans differ, |CᵀC − I| = {span:e}");
    assert!(
        1.0 - diag < 1e-9,
        "{what}: a column differs, |C_jj| = {diag}"
    );
    cb
}

#[test]
fn rbe2_basis_with_one_factor_is_the_two_factor_basis() {
    let (mesh, fe) = block("block_tet10.msh");
    let itf = support::rbe2(&mesh, &["left", "right"]);
    let cb = check_against_two_factors("rbe2, double", &fe, &mesh, &itf, 10, &CbOptions::default());
    // the static solves ran on the eigen solve's factor (they are in its statistics)
    let stats = cb.eigen_stats.expect("eigen statistics");
    assert_eq!(stats.static_columns, 6);
    assert_eq!(stats.factor_precision, Some(FactorPrecision::Double));
    // the stored reduced matrices formed from the raw columns' products are those of Ψ
    let (m, k) = flexbody_reduce::reduced::reduced_matrices(
        &fe.stiffness,
        &fe.mass_scalar,
        cb.vectors.as_ref(),
    );
    let lmax = cb.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l));
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            assert!(
                (m[(i, j)] - cb.reduced_mass[(i, j)]).abs() < 1e-12,
                "M ({i}, {j})"
            );
            assert!(
                (k[(i, j)] - cb.reduced_stiffness[(i, j)]).abs() < 1e-11 * lmax,
                "K ({i}, {j})"
            );
        }
    }
}

#[test]
fn rbe2_basis_with_one_single_precision_factor_is_the_two_factor_basis() {
    let (mesh, fe) = block("block_tet10.msh");
    let itf = support::rbe2(&mesh, &["left", "right"]);
    let opts = CbOptions {
        factor_precision: FactorPrecision::SingleRefined,
        ..CbOptions::default()
    };
    let cb = check_against_two_factors("rbe2, single", &fe, &mesh, &itf, 10, &opts);
    let stats = cb.eigen_stats.expect("eigen statistics");
    assert_eq!(stats.factor_precision, Some(FactorPrecision::SingleRefined));
    assert!(stats.refinement_solves > 0);
}

#[test]
fn rbe2_static_modes_only_and_mixed_rbe3_with_one_factor() {
    let (mesh, fe) = block("block_tet10.msh");
    let itf = support::rbe2(&mesh, &["left", "right"]);
    let cb = check_against_two_factors(
        "rbe2, no normal modes",
        &fe,
        &mesh,
        &itf,
        0,
        &CbOptions::default(),
    );
    assert!(cb.eigen_stats.is_none());
    let mixed = interfaces(
        &mesh,
        &[
            ("left", InterfaceKind::Rbe2),
            ("right", InterfaceKind::Rbe3),
        ],
    );
    check_against_two_factors("rbe2 + rbe3", &fe, &mesh, &mixed, 8, &CbOptions::default());
}

#[test]
fn shared_factor_entry_point_refuses_what_it_cannot_do() {
    let (mesh, fe) = block("block_tet4.msh");
    let itf = support::rbe2(&mesh, &["left"]);
    let fixed: Vec<u32> = itf[0].nodes.clone();
    let rhs = Mat::<f64>::zeros(fe.stiffness.nrows(), 2);
    let call = |rhs: &Mat<f64>, fixed: &[u32], opts: &EigenOptions| {
        clamped_modes_and_solves(&fe.stiffness, &fe.mass_scalar, fixed, rhs.as_ref(), opts)
            .expect_err("refused")
            .to_string()
    };
    let shifted = EigenOptions {
        n_modes: 2,
        shift: Some(-10.0),
        ..Default::default()
    };
    let msg = call(&rhs, &fixed, &shifted);
    assert!(msg.contains("the shift must be 0"), "{msg}");
    let short = Mat::<f64>::zeros(5, 1);
    let msg = call(&short, &fixed, &EigenOptions::default());
    assert!(msg.contains("the right-hand sides have 5 rows"), "{msg}");
    let msg = call(&rhs, &[], &EigenOptions::default());
    assert!(msg.contains("needs at least one fixed node"), "{msg}");
    // every node on an interface: no interior left for the static solves' factor
    let all: Vec<u32> = (0..mesh.nodes.len() as u32).collect();
    let e = clamped_modes_and_solves(
        &fe.stiffness,
        &fe.mass_scalar,
        &all,
        rhs.as_ref(),
        &EigenOptions::default(),
    )
    .expect_err("nothing free");
    assert!(matches!(e, EigenError::Option(_)), "{e}");
    let mut whole = itf[0].clone();
    whole.nodes = all;
    let e = craig_bampton(
        &fe,
        &mesh.nodes,
        &[whole],
        2,
        &CbOptions {
            keep_all_static: true,
            ..CbOptions::default()
        },
    )
    .expect_err("every node on the interface");
    assert!(matches!(e, CbError::Eigen(_)), "{e}");
    assert!(
        e.to_string().contains("every node is on an interface"),
        "{e}"
    );
}
