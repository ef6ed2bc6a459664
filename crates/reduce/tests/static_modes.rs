//! Static (attachment) and residual modes of the free block: unit wrenches, the free-body
//! solve against an independent dense saddle point, exactness of the augmented basis for a
//! tip load (with a negative control), orthonormality, dependence removal, errors.

use std::path::PathBuf;

use faer::linalg::solvers::Solve;
use faer::Mat;
use flexbody_io::Mesh;
use flexbody_reduce::assembly::{assemble, FeMatrices};
use flexbody_reduce::eigen::{free_free_modes, EigenOptions};
use flexbody_reduce::interface::{interface_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::modes::static_::{
    augment_with_static, free_body_response, rigid_modes, static_modes, unit_wrench_loads,
    AugmentedOrigin, StaticError,
};
use flexbody_reduce::reduced::{apply_mass, apply_stiffness, identity_defect, reduced_matrices};

fn block(name: &str) -> (Mesh, FeMatrices) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    let mesh = flexbody_io::msh::read_msh(&path).expect("mesh");
    let steel = Materials::uniform(Material::preset("steel").expect("steel"));
    let fe = assemble(&mesh, &steel).expect("assembly");
    (mesh, fe)
}

fn right(mesh: &Mesh) -> Interface {
    interface_from_mesh(mesh, "right", InterfaceKind::Rbe3, WeightRule::default()).expect("right")
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Each of the six patterns has resultant force e_a (forces) or 0 (moments) and moment about
/// p_B equal to 0 (forces) or e_a (moments).
#[test]
fn unit_wrenches_have_unit_resultants() {
    let (mesh, _) = block("block_tet10.msh");
    let itf = right(&mesh);
    let f = unit_wrench_loads(&mesh.nodes, &itf).expect("loads");
    let mut worst = 0.0f64;
    for col in 0..6 {
        let (mut force, mut moment) = ([0.0; 3], [0.0; 3]);
        for (a, x) in mesh.nodes.iter().enumerate() {
            let fa = [f[(3 * a, col)], f[(3 * a + 1, col)], f[(3 * a + 2, col)]];
            let r = [
                x[0] - itf.reference_point[0],
                x[1] - itf.reference_point[1],
                x[2] - itf.reference_point[2],
            ];
            let m = cross(r, fa);
            for d in 0..3 {
                force[d] += fa[d];
                moment[d] += m[d];
            }
        }
        let want: [f64; 6] = std::array::from_fn(|i| f64::from(u8::from(i == col)));
        for d in 0..3 {
            worst = worst.max((force[d] - want[d]).abs());
            worst = worst.max((moment[d] - want[3 + d]).abs());
        }
    }
    println!("max wrench error {worst:e}");
    assert!(worst < 1e-12, "unit wrench error {worst:e}");
}

/// The library's free-body solve (inertia relief + 3-2-1 support + M̄-projection) equals the
/// dense saddle point [K̄, M̄R; RᵀM̄, 0][u; μ] = [F; 0] solved by LU on the hex8 block.
#[test]
fn free_body_response_equals_dense_saddle_point() {
    let (mesh, fe) = block("block_hex8.msh");
    let itf = right(&mesh);
    let loads = unit_wrench_loads(&mesh.nodes, &itf).expect("loads");
    let (u, residual) = free_body_response(&fe, &mesh.nodes, loads.as_ref()).expect("solve");
    let n3 = 3 * mesh.nodes.len();
    // rigid motions about the origin, not normalised: independent of the library's R̂
    let r = Mat::from_fn(n3, 6, |row, col| {
        let x = mesh.nodes[row / 3];
        if col < 3 {
            f64::from(u8::from(row % 3 == col))
        } else {
            let e: [f64; 3] = std::array::from_fn(|i| f64::from(u8::from(i == col - 3)));
            cross(e, x)[row % 3]
        }
    });
    let mr = apply_mass(&fe.mass_scalar, r.as_ref());
    let eye = Mat::<f64>::identity(n3, n3);
    let kd = apply_stiffness(&fe.stiffness, eye.as_ref());
    let a = Mat::from_fn(n3 + 6, n3 + 6, |i, j| match (i < n3, j < n3) {
        (true, true) => kd[(i, j)],
        (true, false) => mr[(i, j - n3)],
        (false, true) => mr[(j, i - n3)],
        (false, false) => 0.0,
    });
    let rhs = Mat::from_fn(n3 + 6, 6, |i, j| if i < n3 { loads[(i, j)] } else { 0.0 });
    let sol = a.partial_piv_lu().solve(&rhs);
    let reference = sol.subrows(0, n3).to_owned();
    let err = (&u - &reference).norm_l2() / reference.norm_l2();
    println!("free-body solve vs dense saddle point: {err:e} (library residual {residual:e})");
    assert!(err < 1e-10, "free-body response differs: {err:e}");
    assert!(residual < 1e-10, "residual {residual:e}");
}

/// Eigenmodes + static modes of `right`: M̄-orthonormal, K̄-diagonal, M̄-orthogonal to the rigid
/// motions; the eigenmode part is unchanged; the reduced static response to a tip load equals
/// the full-order free-body response exactly, and without the static modes it does not.
#[test]
fn augmented_basis_reproduces_tip_load_response() {
    let (mesh, fe) = block("block_tet4.msh");
    let eo = EigenOptions {
        n_modes: 6,
        ..Default::default()
    };
    let eig = free_free_modes(&fe.stiffness, &fe.mass_scalar, &eo).expect("eigen");
    let itf = right(&mesh);
    let st = static_modes(&fe, &mesh.nodes, &itf).expect("static modes");
    println!("static-mode residual {:e}", st.residual);
    let aug = augment_with_static(
        &fe,
        &mesh.nodes,
        eig.vectors.as_ref(),
        std::slice::from_ref(&st),
        1e-12,
    )
    .expect("augment");
    let m = aug.vectors.ncols();
    assert_eq!(m, eig.vectors.ncols() + 6, "{:?}", aug.dropped_in_span);
    let (mm, kk) = reduced_matrices(&fe.stiffness, &fe.mass_scalar, aug.vectors.as_ref());
    let m_def = identity_defect(mm.as_ref());
    let lmax = aug.eigenvalues.iter().fold(0.0f64, |a, &b| a.max(b));
    let k_def = (0..m)
        .flat_map(|i| (0..m).map(move |j| (i, j)))
        .map(|(i, j)| {
            let t = if i == j { aug.eigenvalues[i] } else { 0.0 };
            (kk[(i, j)] - t).abs() / lmax
        })
        .fold(0.0f64, f64::max);
    let rh = rigid_modes(&fe.mass_scalar, &mesh.nodes);
    let rdef =
        identity_defect((rh.transpose() * apply_mass(&fe.mass_scalar, rh.as_ref())).as_ref());
    let coupling = (rh.transpose() * apply_mass(&fe.mass_scalar, aug.vectors.as_ref())).norm_max();
    println!(
        "ΨᵀM̄Ψ − I: {m_def:e}, ΨᵀK̄Ψ − Λ: {k_def:e}, R̂ᵀM̄R̂ − I: {rdef:e}, R̂ᵀM̄Ψ: {coupling:e}, cond {:e}",
        aug.cond_before
    );
    assert!(m_def < 1e-12 && k_def < 1e-12 && rdef < 1e-12);
    assert!(coupling < 1e-12, "rigid coupling {coupling:e}");
    // the eigenmodes come first, unchanged
    for (j, &l) in eig.eigenvalues.iter().enumerate() {
        assert_eq!(aug.kinds[j].origin, AugmentedOrigin::Eigen { index: j });
        assert!((aug.eigenvalues[j] - l).abs() < 1e-9 * l, "eigenvalue {j}");
    }
    assert!(aug.kinds[eig.eigenvalues.len()..]
        .iter()
        .all(|c| c.origin.kind() == "residual"));
    println!(
        "frequencies (Hz): {:?}",
        aug.eigenvalues
            .iter()
            .map(|l| l.sqrt() / (2.0 * std::f64::consts::PI))
            .collect::<Vec<_>>()
    );

    // tip load: 1 kN in −y and 20 N·m about x, distributed as the wrench patterns
    let f = Mat::from_fn(st.loads.nrows(), 1, |r, _| {
        -1000.0 * st.loads[(r, 1)] + 20.0 * st.loads[(r, 3)]
    });
    let (u_full, _) = free_body_response(&fe, &mesh.nodes, f.as_ref()).expect("full");
    let reduced = |psi: &Mat<f64>, lam: &[f64]| {
        let q = psi.transpose() * &f;
        let q = Mat::from_fn(q.nrows(), 1, |i, _| q[(i, 0)] / lam[i]);
        psi * &q
    };
    let u_aug = reduced(&aug.vectors, &aug.eigenvalues);
    let u_eig = reduced(&eig.vectors, &eig.eigenvalues);
    let e_aug = (&u_aug - &u_full).norm_l2() / u_full.norm_l2();
    let e_eig = (&u_eig - &u_full).norm_l2() / u_full.norm_l2();
    println!("tip-load response error: eigen+static {e_aug:e}, eigenmodes only {e_eig:e}");
    assert!(e_aug < 1e-9, "augmented basis error {e_aug:e}");
    assert!(e_eig > 1e-3, "negative control too good: {e_eig:e}");

    // augmenting again with the same static modes adds nothing: all six lie in the span
    let again = augment_with_static(
        &fe,
        &mesh.nodes,
        aug.vectors.as_ref(),
        std::slice::from_ref(&st),
        1e-12,
    )
    .expect("augment again");
    assert_eq!(again.dropped_in_span.len(), 6);
    assert_eq!(again.vectors.ncols(), m);
}

/// A node set on one edge cannot carry a moment about that edge: a clear error.
#[test]
fn collinear_node_set_is_rejected() {
    let (mesh, fe) = block("block_hex8.msh");
    let edge: Vec<u32> = (0..mesh.nodes.len() as u32)
        .filter(|&i| {
            let x = mesh.nodes[i as usize];
            x[1].abs() < 1e-12 && x[2].abs() < 1e-12
        })
        .collect();
    assert!(edge.len() >= 2);
    let itf = Interface::equal_weights("edge", InterfaceKind::Rbe3, edge, &mesh.nodes);
    let err = static_modes(&fe, &mesh.nodes, &itf).expect_err("collinear");
    assert!(matches!(err, StaticError::NoMomentArm { .. }), "{err}");
    println!("{err}");
    let empty = Interface::equal_weights("none", InterfaceKind::Rbe3, vec![], &mesh.nodes);
    let err = static_modes(&fe, &mesh.nodes, &empty).expect_err("empty");
    assert!(err.to_string().contains("`none`"), "{err}");
}
