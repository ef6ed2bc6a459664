//! The centrifugal geometric stiffening term of a reduced FFRF body (docs/theory.md §6.5) and its
//! analytic tangents against the finite-difference harness: the term alone is the difference of
//! two bodies from one body file, with and without `geometric_stiffness`,
//! f_G = f_with − f_without and K_G = K_with − K_without (likewise C), compared along the
//! harness's directions (tangent to the Euler-parameter sphere) at a moving, turned, deformed
//! state. The body file is the coarse tet10 block reduced free-free (inertia-relief stress
//! states, docs/theory.md §13.11) with 6 modes.

#[allow(dead_code)]
use crate::fd_harness;

use std::path::Path;

use fd_harness::{
    fd1, fd_noise, on_sphere, root, state, tangent_directions, worst, Comparison, EPS, MODES,
};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};
use flexbody_runtime::formulation::{FfrfBody, Formulation, InitialState, ModalDamping};
use flexbody_runtime::load::{
    enable_acceleration_stiffness, enable_geometric_stiffness, load_ffrf_body, FfrfRequest,
};
use flexbody_runtime::rotation::axis_angle;
use flexbody_runtime::rotation::ep_g_local;
use flexbody_runtime::system::System;
use nalgebra::{DMatrix, DVector, Vector3, Vector4};

fn block(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &out,
        MODES,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.geometric_stiffness = true;
    let outcome = reduce(&req, &Silent).expect("reduce");
    let g = outcome.geometric.unwrap();
    assert!(g.support.starts_with("free"), "{}", g.support);
    out
}

fn body(file: &Path, on: bool) -> FfrfBody {
    let req = FfrfRequest {
        modes: Some(MODES),
        damping: ModalDamping::None,
        initial: InitialState {
            position: Vector3::new(0.1, -0.05, 0.2),
            rotation: axis_angle(&Vector3::new(0.2, 0.4, 1.0), 0.3),
            ..InitialState::default()
        },
    };
    let mut b = load_ffrf_body(file, "block", &req).unwrap();
    if on {
        enable_geometric_stiffness(file, &mut b).unwrap();
    }
    b
}

fn term_forces(a: &FfrfBody, b: &FfrfBody, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    let n = q.len();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
    a.forces(q.as_slice(), v.as_slice(), &g, &mut fa);
    b.forces(q.as_slice(), v.as_slice(), &g, &mut fb);
    DVector::from_vec(fa) - DVector::from_vec(fb)
}

fn term_tangent(
    a: &FfrfBody,
    b: &FfrfBody,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = q.len();
    let (mut ka, mut ca) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    let (mut kb, mut cb) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    a.tangent(q.as_slice(), v.as_slice(), &mut ka, &mut ca);
    b.tangent(q.as_slice(), v.as_slice(), &mut kb, &mut cb);
    (ka - kb, ca - cb)
}

/// The largest force component either body evaluates at (q, q̇) (the differences' round-off
/// scales with it).
fn magnitude(a: &FfrfBody, b: &FfrfBody, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    let n = q.len();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (mut fa, mut fb) = (vec![0.0; n], vec![0.0; n]);
    a.forces(q.as_slice(), v.as_slice(), &g, &mut fa);
    b.forces(q.as_slice(), v.as_slice(), &g, &mut fb);
    fa.iter().chain(&fb).fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn centrifugal_stiffening_tangents_match_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let file = block(dir.path());
    let on = body(&file, true);
    let off = body(&file, false);
    let mut sys = System::new();
    sys.add_body(Box::new(body(&file, true))).unwrap();
    let (q, v) = state(&sys, true);
    let f0 = term_forces(&on, &off, &q, &v);
    assert!(f0.norm() > 0.0, "the term is zero at the moving state");
    let (k, c) = term_tangent(&on, &off, &q, &v);
    let pairs: Vec<_> = tangent_directions(&sys, &q)
        .into_iter()
        .map(|d| {
            let fd = -fd1(
                |s| term_forces(&on, &off, &on_sphere(&sys, &q, &d, s), &v),
                EPS,
            );
            (&k * &d, fd)
        })
        .collect();
    let noise = fd_noise(magnitude(&on, &off, &q, &v));
    let err_k = worst(
        "geometric stiffening, stiffness",
        &Comparison { pairs, noise },
        1e-6,
    );
    let n = q.len();
    let pairs: Vec<_> = (0..n)
        .map(|j| {
            let mut d = DVector::zeros(n);
            d[j] = 1.0;
            (
                &c * &d,
                -fd1(|s| term_forces(&on, &off, &q, &(&v + &d * s)), EPS),
            )
        })
        .collect();
    let err_c = worst(
        "geometric stiffening, damping",
        &Comparison { pairs, noise },
        1e-6,
    );
    println!(
        "geometric stiffening term: |f_G| {:.3e}; stiffness {err_k:.2e}, damping {err_c:.2e} \
         beyond the round-off",
        f0.norm()
    );
    // the residual form carries the same term with the opposite sign
    let a = DVector::zeros(n);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
    on.dynamic_residual(q.as_slice(), v.as_slice(), a.as_slice(), &g, &mut ra);
    off.dynamic_residual(q.as_slice(), v.as_slice(), a.as_slice(), &g, &mut rb);
    let r = DVector::from_vec(ra) - DVector::from_vec(rb);
    let scale = magnitude(&on, &off, &q, &v);
    assert!(
        (r + &f0).norm() <= 1e-12 * scale,
        "residual and forces disagree"
    );
    // the term evaluated alone (no difference of two large forces): f_G = −Σ λ_c(ω) K_G,c ζ
    // with ω = G_b(θ) θ̇, differenced along the same directions against the tangent columns
    let term = on.geometric_stiffness().unwrap();
    let alone = |q: &DVector<f64>, v: &DVector<f64>| {
        let th = Vector4::new(q[3], q[4], q[5], q[6]);
        let w = ep_g_local(&th) * Vector4::new(v[3], v[4], v[5], v[6]);
        let z = DVector::from_column_slice(&q.as_slice()[7..]);
        let mut f = DVector::zeros(n);
        f.rows_mut(7, z.len())
            .copy_from(&(-(term.combined(&w) * z)));
        f
    };
    assert!((alone(&q, &v) - &f0).norm() <= 1e-12 * scale);
    let pairs: Vec<_> = tangent_directions(&sys, &q)
        .into_iter()
        .map(|d| {
            (
                &k * &d,
                -fd1(|s| alone(&on_sphere(&sys, &q, &d, s), &v), EPS),
            )
        })
        .collect();
    let noise = fd_noise(f0.amax());
    let direct_k = worst(
        "geometric stiffening alone, stiffness",
        &Comparison { pairs, noise },
        1e-7,
    );
    let pairs: Vec<_> = (0..n)
        .map(|j| {
            let mut d = DVector::zeros(n);
            d[j] = 1.0;
            (&c * &d, -fd1(|s| alone(&q, &(&v + &d * s)), EPS))
        })
        .collect();
    let direct_c = worst(
        "geometric stiffening alone, damping",
        &Comparison { pairs, noise },
        1e-7,
    );
    println!("term alone: stiffness {direct_k:.2e}, damping {direct_c:.2e}");
}

/// The coarse tet10 block clamped at its face "left" (clamped modes, so the translational
/// cases have a stress; a free body relieves them entirely), with the geometric stiffness.
fn clamped_block(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("clamped.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &out,
        MODES,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.fix = Some("left".into());
    req.geometric_stiffness = true;
    let g = reduce(&req, &Silent).expect("reduce").geometric.unwrap();
    assert!(g.support.contains("left"), "{}", g.support);
    out
}

/// The clamped block with only the acceleration stiffening (`on`) or without it.
fn accelerated_body(file: &Path, on: bool) -> FfrfBody {
    let mut b = body(file, false);
    if on {
        enable_acceleration_stiffness(file, &mut b).unwrap();
    }
    b
}

/// Residual difference r_G(q, q̇, q̈) = r_with − r_without (the acceleration term alone).
fn term_residual(
    a: &FfrfBody,
    b: &FfrfBody,
    q: &DVector<f64>,
    v: &DVector<f64>,
    acc: &DVector<f64>,
) -> DVector<f64> {
    let n = q.len();
    let g = Vector3::new(3.0, -4.0, -9.81);
    let (mut ra, mut rb) = (vec![0.0; n], vec![0.0; n]);
    a.dynamic_residual(q.as_slice(), v.as_slice(), acc.as_slice(), &g, &mut ra);
    b.dynamic_residual(q.as_slice(), v.as_slice(), acc.as_slice(), &g, &mut rb);
    DVector::from_vec(ra) - DVector::from_vec(rb)
}

#[test]
fn acceleration_stiffening_residual_and_tangents_match_finite_differences() {
    let dir = tempfile::tempdir().unwrap();
    let file = clamped_block(dir.path());
    let on = accelerated_body(&file, true);
    let off = accelerated_body(&file, false);
    let mut sys = System::new();
    sys.add_body(Box::new(accelerated_body(&file, true)))
        .unwrap();
    let (q, v) = state(&sys, true);
    let n = q.len();
    // frame accelerations of a few hundred m/s² and rad/s², modal accelerations
    let mut acc = DVector::zeros(n);
    acc.rows_mut(0, 3)
        .copy_from(&Vector3::new(200.0, -150.0, 300.0));
    let th = Vector4::new(q[3], q[4], q[5], q[6]);
    let alpha_body = Vector3::new(-120.0, 250.0, 80.0);
    acc.rows_mut(3, 4)
        .copy_from(&(ep_g_local(&th).transpose() * alpha_body * 0.25));
    for j in 7..n {
        acc[j] = 40.0 * (j as f64).cos();
    }
    let r0 = term_residual(&on, &off, &q, &v, &acc);
    assert!(r0.rows(7, n - 7).norm() > 0.0, "the term is zero");
    assert!(r0.rows(0, 7).norm() == 0.0, "the term has frame rows");
    // the differences' round-off scales with the whole residual (the frame's inertia)
    let g = Vector3::new(3.0, -4.0, -9.81);
    let mut r = vec![0.0; n];
    on.dynamic_residual(q.as_slice(), v.as_slice(), acc.as_slice(), &g, &mut r);
    let big = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // ∂/∂q̈ = N = M_with − M_without (the residual is linear in q̈: unit steps)
    let (mut ma, mut mb) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    on.mass(q.as_slice(), &mut ma);
    off.mass(q.as_slice(), &mut mb);
    let nmat = &ma - &mb;
    assert!(nmat.amax() > 0.0);
    let pairs: Vec<_> = (0..n)
        .map(|j| {
            let mut d = DVector::zeros(n);
            d[j] = 1.0;
            (
                &nmat * &d,
                fd1(|s| term_residual(&on, &off, &q, &v, &(&acc + &d * s)), 1.0),
            )
        })
        .collect();
    let noise = fd_noise(big) * EPS;
    let err_m = worst(
        "acceleration stiffening, mass block N",
        &Comparison { pairs, noise },
        1e-7,
    );
    // ∂/∂q̇ = 0 (unit steps)
    let mut rate = 0.0f64;
    for j in 0..n {
        let mut d = DVector::zeros(n);
        d[j] = 1.0;
        let fd = fd1(|s| term_residual(&on, &off, &q, &(&v + &d * s), &acc), 1.0);
        rate = rate.max(fd.norm());
    }
    assert!(rate <= 10.0 * noise, "the term depends on q̇: {rate:.3e}");
    // ∂/∂q along the tangent directions against the analytic stiffness at (q, q̈, g)
    let noise = fd_noise(big);
    let mut k = DMatrix::zeros(n, n);
    on.add_acceleration_stiffness_tangent(q.as_slice(), acc.as_slice(), &g, &mut k);
    let pairs: Vec<_> = tangent_directions(&sys, &q)
        .into_iter()
        .map(|d| {
            (
                &k * &d,
                fd1(
                    |s| term_residual(&on, &off, &on_sphere(&sys, &q, &d, s), &v, &acc),
                    EPS,
                ),
            )
        })
        .collect();
    let err_k = worst(
        "acceleration stiffening, stiffness",
        &Comparison { pairs, noise },
        1e-6,
    );
    // the one-pass residual equals M q̈ − f of the same body (start, RK4 and the finite-
    // difference Newton matrix use those), and the matrix-free product equals the matrix
    let mut f = vec![0.0; n];
    on.forces(q.as_slice(), v.as_slice(), &g, &mut f);
    let split = &ma * &acc - DVector::from_vec(f);
    assert!(
        (split - DVector::from_vec(r)).amax() <= 1e-11 * big,
        "M q̈ − f differs from the residual"
    );
    let mut mt = vec![0.0; n];
    on.mass_times(q.as_slice(), acc.as_slice(), &mut mt);
    assert!((DVector::from_vec(mt) - &ma * &acc).amax() <= 1e-11 * big);
    println!(
        "acceleration term: |r_G| {:.3e} (residual {big:.3e}); mass block {err_m:.2e}, stiffness {err_k:.2e} beyond \
         the round-off; ∂/∂q̇ {rate:.1e}",
        r0.norm()
    );
}
