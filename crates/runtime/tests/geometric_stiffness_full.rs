//! The geometric stiffening of the unreduced FFRF body `ffrf-full` (docs/theory.md §5.7) from the
//! full-order unit-case matrices of `/geometric_stiffness_nodal`:
//!
//! * equal to the stiffened reduced ffrf with a complete basis: the hex8 block as a
//!   Craig–Bampton body on its RBE2 clamp `left` with all 270 fixed-interface modes (the 90
//!   free nodes), so q_r = Ψ_r ζ with Ψ_r square and regular; the stiffening term's force, mass
//!   block N and tangents of ffrf-full projected with Ψ_r equal the reduced body's
//!   (Ψ_rᵀ K_G Ψ_r is the only difference), to round-off;
//! * its analytic tangents (the centrifugal term's K and C, the acceleration term's mass block
//!   N) against central differences at a moving, turned, deformed state, with the Buckens frame
//!   (no faces) and with the clamped frame face.
//!
//! The term alone is the difference of two bodies from one file, with and without the key.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::{
    FfrfBody, FfrfFullBody, Formulation, InitialState, ModalDamping,
};
use flexbody_runtime::load::{
    enable_acceleration_stiffness, enable_geometric_stiffness, load_ffrf_body, FfrfRequest,
};
use flexbody_runtime::load_ffrf_full::{
    enable_geometric_stiffness as enable_full, load_ffrf_full_body, FfrfFullRequest, FrameChoice,
    ModelChoice,
};
use flexbody_runtime::rotation::axis_angle;
use nalgebra::{DMatrix, DVector, Vector3, Vector4};

/// Fixed-interface modes of the complete basis of the hex8 block clamped at `left` (90 free
/// nodes).
const COMPLETE: usize = 270;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The hex8 block, Craig–Bampton on the RBE2 clamp `left` with `modes` modes, for ffrf and
/// ffrf-full, with the unit-case geometric stiffness.
fn block(dir: &Path, modes: usize) -> PathBuf {
    let out = dir.join(format!("block-{modes}.h5"));
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &out,
        modes,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    req.geometric_stiffness = true;
    let o = reduce(&req, &Silent).expect("reduce the block");
    let g = o
        .geometric_nodal
        .expect("the full-order geometric stiffness");
    assert!(g.support.contains("left"), "{}", g.support);
    assert_eq!(g.matrices.len(), 12);
    out
}

fn initial() -> InitialState {
    InitialState {
        position: Vector3::new(0.1, -0.05, 0.2),
        rotation: axis_angle(&Vector3::new(0.2, 0.4, 1.0), 0.3),
        ..InitialState::default()
    }
}

/// The ffrf-full body of `file` (`model`: the scene's choice), stiffened with `cases`
/// (None: off; Some(false): centrifugal; Some(true): all).
fn full(file: &Path, model: ModelChoice, cases: Option<bool>) -> FfrfFullBody {
    let req = FfrfFullRequest {
        damping: ModalDamping::None,
        initial: initial(),
        model,
    };
    let mut b = load_ffrf_full_body(file, "block", &req).unwrap();
    if let Some(all) = cases {
        enable_full(file, &mut b, all).unwrap();
    }
    b
}

fn reduced(file: &Path, cases: Option<bool>) -> FfrfBody {
    let req = FfrfRequest {
        modes: None,
        damping: ModalDamping::None,
        initial: initial(),
    };
    let mut b = load_ffrf_body(file, "block", &req).unwrap();
    if cases.is_some() {
        enable_geometric_stiffness(file, &mut b).unwrap();
    }
    if cases == Some(true) {
        enable_acceleration_stiffness(file, &mut b).unwrap();
    }
    b
}

/// A moving, turned state on the Euler-parameter sphere with nodal (or modal) part `elastic`
/// and its rates `rates`.
fn state(elastic: &[f64], rates: &[f64]) -> (DVector<f64>, DVector<f64>) {
    let n = 7 + elastic.len();
    let theta = Vector4::new(0.9, 0.2, -0.3, 0.25).normalize();
    let mut q = DVector::zeros(n);
    q.rows_mut(0, 3).copy_from(&Vector3::new(0.1, -0.05, 0.2));
    q.rows_mut(3, 4).copy_from(&theta);
    q.rows_mut(7, elastic.len()).copy_from_slice(elastic);
    let mut v = DVector::zeros(n);
    v.rows_mut(0, 3).copy_from(&Vector3::new(0.4, -0.2, 0.3));
    // θ̇ tangent to the sphere: ω = (40, -70, 120) rad/s in body axes
    let td = flexbody_runtime::rotation::ep_g_local(&theta).transpose()
        * Vector3::new(40.0, -70.0, 120.0)
        * 0.25;
    v.rows_mut(3, 4).copy_from(&td);
    v.rows_mut(7, rates.len()).copy_from_slice(rates);
    (q, v)
}

/// A smooth pseudo-random vector of length n with entries of size `scale`.
fn wiggle(n: usize, scale: f64, seed: f64) -> Vec<f64> {
    (0..n)
        .map(|i| scale * ((i as f64 + 1.0) * 0.731 + seed).sin())
        .collect()
}

fn forces(
    b: &dyn Formulation,
    q: &DVector<f64>,
    v: &DVector<f64>,
    g: &Vector3<f64>,
) -> DVector<f64> {
    let mut f = vec![0.0; q.len()];
    b.forces(q.as_slice(), v.as_slice(), g, &mut f);
    DVector::from_vec(f)
}

fn tangents(
    b: &dyn Formulation,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = q.len();
    let (mut k, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    b.tangent(q.as_slice(), v.as_slice(), &mut k, &mut c);
    (k, c)
}

fn mass(b: &dyn Formulation, q: &DVector<f64>) -> DMatrix<f64> {
    let n = q.len();
    let mut m = DMatrix::zeros(n, n);
    b.mass(q.as_slice(), &mut m);
    m
}

/// ‖a − b‖_max / ‖b‖_max.
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

/// The expansion T = diag(I₇, Ψ_r) of the reduced coordinates into ffrf-full's (7 + 3n_r).
fn expansion(psi_r: &DMatrix<f64>) -> DMatrix<f64> {
    let (nr, m) = psi_r.shape();
    let mut t = DMatrix::zeros(7 + nr, 7 + m);
    for i in 0..7 {
        t[(i, i)] = 1.0;
    }
    t.view_mut((7, 7), (nr, m)).copy_from(psi_r);
    t
}

#[test]
fn ffrf_full_stiffened_equals_ffrf_stiffened_with_a_complete_basis() {
    let dir = tempfile::tempdir().unwrap();
    let file = block(dir.path(), COMPLETE);
    let r = flexbody_io::body::BodyReader::open(&file).unwrap();
    let modes = r.modes().unwrap().unwrap();
    assert_eq!(modes.n_modes, COMPLETE);
    let left = r.interface("left").unwrap();
    // Ψ_r: the rows of the free nodes (the basis's model clamps `left`, so q_r = those nodes)
    let free: Vec<usize> = (0..modes.n_dofs)
        .filter(|d| !left.nodes.contains(&((d / 3) as u32)))
        .collect();
    let psi = DMatrix::from_row_slice(modes.n_dofs, modes.n_modes, &modes.basis);
    let psi_r = DMatrix::from_fn(free.len(), COMPLETE, |i, j| psi[(free[i], j)]);
    let t = expansion(&psi_r);
    let g = Vector3::new(1.0, -9.81, 3.0);
    let zeta = wiggle(COMPLETE, 2e-4, 0.3);
    let zeta_dot = wiggle(COMPLETE, 1e-2, 1.1);
    let (qm, vm) = state(&zeta, &zeta_dot);
    let (qf, vf) = (&t * &qm, &t * &vm);
    let mut worst = 0.0f64;
    for all in [false, true] {
        let (fs, fp) = (
            full(&file, ModelChoice::default(), Some(all)),
            full(&file, ModelChoice::default(), None),
        );
        let (rs, rp) = (reduced(&file, Some(all)), reduced(&file, None));
        assert_eq!(fs.n_coordinates(), 7 + free.len(), "the clamp model");
        // the term's force, projected: Tᵀ Δf_full = Δf_reduced
        let df_full = forces(&fs, &qf, &vf, &g) - forces(&fp, &qf, &vf, &g);
        let df_red = forces(&rs, &qm, &vm, &g) - forces(&rp, &qm, &vm, &g);
        let e_f = rel(
            &DMatrix::from_column_slice(7 + COMPLETE, 1, (t.transpose() * &df_full).as_slice()),
            &DMatrix::from_column_slice(7 + COMPLETE, 1, df_red.as_slice()),
        );
        // the tangents and the mass block: Tᵀ ΔX_full T = ΔX_reduced
        let (kfs, cfs) = tangents(&fs, &qf, &vf);
        let (kfp, cfp) = tangents(&fp, &qf, &vf);
        let (krs, crs) = tangents(&rs, &qm, &vm);
        let (krp, crp) = tangents(&rp, &qm, &vm);
        let e_k = rel(&(t.transpose() * (kfs - kfp) * &t), &(krs - krp));
        let e_c = rel(&(t.transpose() * (cfs - cfp) * &t), &(crs - crp));
        let mut line = format!(
            "cases {}: force {e_f:.1e}, K {e_k:.1e}, C {e_c:.1e}",
            if all { "all" } else { "centrifugal" }
        );
        worst = worst.max(e_f).max(e_k).max(e_c);
        if all {
            let dm_full = mass(&fs, &qf) - mass(&fp, &qf);
            let dm_red = mass(&rs, &qm) - mass(&rp, &qm);
            let e_m = rel(&(t.transpose() * dm_full * &t), &dm_red);
            line += &format!(", N {e_m:.1e}");
            worst = worst.max(e_m);
        }
        println!("{line}");
    }
    assert!(worst < 1e-9, "ffrf-full vs complete-basis ffrf: {worst:e}");
}

/// Central differences of `f` along coordinate `j` with step `h`.
fn column(
    f: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    x: &DVector<f64>,
    j: usize,
    h: f64,
) -> DVector<f64> {
    let (mut p, mut m) = (x.clone(), x.clone());
    p[j] += h;
    m[j] -= h;
    (f(&p) - f(&m)) / (2.0 * h)
}

/// Largest relative column error of the term's analytic (K, C, N) against central differences
/// of its force (stiffened minus plain) and, for N, of its residual M a − f in a.
fn fd_errors(file: &Path, model: ModelChoice) -> [f64; 3] {
    let cent = full(file, model.clone(), Some(false));
    let all = full(file, model.clone(), Some(true));
    let plain = full(file, model, None);
    let nr = plain.n_coordinates() - 7;
    let (q, v) = state(&wiggle(nr, 1e-5, 0.7), &wiggle(nr, 1e-3, 2.1));
    let g = Vector3::new(0.5, -9.81, 2.0);
    let term =
        |q: &DVector<f64>, v: &DVector<f64>| forces(&cent, q, v, &g) - forces(&plain, q, v, &g);
    let (ks, cs) = tangents(&cent, &q, &v);
    let (kp, cp) = tangents(&plain, &q, &v);
    let (dk, dc) = (ks - kp, cs - cp);
    let mut worst = [0.0f64; 3];
    // θ columns (3..7), a few nodal columns; K = −∂f/∂q, C = −∂f/∂q̇
    let cols: Vec<usize> = (3..7).chain([7, 8, 7 + nr / 2, 6 + nr]).collect();
    for &j in &cols {
        let h = if j < 7 { 1e-6 } else { 1e-7 };
        let fd_k = -column(&|x| term(x, &v), &q, j, h);
        let fd_c = -column(&|x| term(&q, x), &v, j, 1e-4);
        let ek = (dk.column(j) - &fd_k).amax() / dk.amax();
        let ec = (dc.column(j) - &fd_c).amax() / dc.amax().max(1e-300);
        worst[0] = worst[0].max(ek);
        worst[1] = worst[1].max(ec);
    }
    // N = ∂(M a − f)/∂a of the acceleration cases: the residual is linear in a
    let n = q.len();
    let residual = |a: &DVector<f64>, b: &FfrfFullBody| {
        let mut out = vec![0.0; n];
        b.dynamic_residual(q.as_slice(), v.as_slice(), a.as_slice(), &g, &mut out);
        DVector::from_vec(out)
    };
    let dm = mass(&all, &q) - mass(&plain, &q);
    let a0 = DVector::from_vec(wiggle(n, 3.0, 0.1));
    for j in 0..7 {
        let fd = column(&|a| residual(a, &all) - residual(a, &plain), &a0, j, 1.0);
        worst[2] = worst[2].max((dm.column(j) - fd).amax() / dm.amax());
    }
    worst
}

#[test]
fn ffrf_full_stiffening_tangents_match_central_differences() {
    let dir = tempfile::tempdir().unwrap();
    let file = block(dir.path(), 8);
    for (label, model) in [
        ("clamp frame, RBE2 clamp", ModelChoice::default()),
        (
            "Buckens frame, averaged clamp",
            ModelChoice {
                frame: Some(FrameChoice::Buckens),
                rigid_rbe2: Some(false),
            },
        ),
    ] {
        let [ek, ec, en] = fd_errors(&file, model);
        println!("{label}: K {ek:.1e}, C {ec:.1e}, N {en:.1e}");
        assert!(
            ek < 1e-6 && ec < 1e-6 && en < 1e-7,
            "{label}: {ek:e} {ec:e} {en:e}"
        );
    }
}

#[test]
fn a_file_without_the_full_order_part_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plain.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &out,
        4,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).unwrap();
    let mut b = full(&out, ModelChoice::default(), None);
    let err = enable_full(&out, &mut b, false).unwrap_err().to_string();
    assert!(
        err.contains("/geometric_stiffness_nodal")
            && err.contains("--for ffrf-full --geometric-stiffness"),
        "{err}"
    );
}
