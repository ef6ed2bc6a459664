//! Geometric stiffening of a reduced FFRF body (docs/theory.md §6.5, §6.6, §13.11): the
//! rotating cantilever (Southwell), and the cantilever under an axial gravity or frame
//! acceleration (Euler buckling, Greenhill's self-weight load), linearised and in a run.
//!
//! The slender beam of data/meshes/beam_tet10.msh (1 × 0.02 × 0.02 m, 992 tet10, steel) is
//! reduced clamped at its face x = 0 (`--fix left`, 12 modes) with `--geometric-stiffness`, and
//! loaded as an FFRF body whose frame spins at a constant Ω about the body z axis through the
//! root (the prescribed rotation of the Southwell problem; the flapwise direction is z). The
//! first flapwise frequency is measured from the **linearised system's eigenvalues**: the modal
//! stiffness K = −∂f_ζ/∂ζ of the body's own forces (central differences, exact since f_ζ is
//! linear in ζ), the modal mass M_ζζ, and the symmetric problem K v = ω² M v; the flapwise mode
//! is the one whose displacement Ψv is (almost) all along z, which the Coriolis term does not
//! touch (checked: ‖C v‖ ≪ ‖K v‖).
//!
//! Reference, independent of the solid model: the Euler–Bernoulli cantilever with the exact
//! centrifugal tension T(x) = ρAΩ²(L² − x²)/2, solved here by 60 Hermite beam elements. Its
//! Southwell coefficient κ = (ω² − ω₀²)/Ω² tends to 1.1934 for small Ω — the literature value
//! of the first flapwise mode of a uniform cantilever rotating about its root is 1.193 (Wright,
//! Smith, Thresher & Wang, J. Appl. Mech. 49 (1982) 197–202; Hodges & Rutkowski, AIAA J. 19
//! (1981) 1459–1466) — and falls to 1.128 at Ω = 3ω₀: the Southwell relation with a constant κ
//! is itself only a small-speed law (at Ω = 3ω₀ it is 2.6 % above the beam's frequency). So the
//! solid model is checked against the beam's frequency at every speed (1 % up to Ω = 3ω₀) and its
//! small-speed κ against 1.193 (1 %).

use std::path::Path;

use flexbody_io::body::BodyReader;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};
use flexbody_runtime::formulation::{
    FfrfBody, FfrfFullBody, Formulation, InitialState, ModalDamping, Triplets,
};
use flexbody_runtime::load::{
    enable_acceleration_stiffness, enable_geometric_stiffness, load_ffrf_body, FfrfRequest,
};
use flexbody_runtime::load_ffrf_full::{
    enable_geometric_stiffness as enable_full, load_ffrf_full_body, FfrfFullRequest,
};
use flexbody_runtime::rotation::ep_g_local;
use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3, Vector4};

const MODES: usize = 12;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn beam_file(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("beam.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/beam_tet10.msh"),
        &out,
        MODES,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.fix = Some("left".into());
    req.geometric_stiffness = true;
    let outcome = reduce(&req, &Silent).expect("reduce the beam");
    let g = outcome.geometric.expect("geometric stiffness computed");
    assert!(g.support.contains("left"), "support: {}", g.support);
    assert!(g.residual < 1e-6, "static residual {}", g.residual);
    out
}

fn body(file: &Path, stiffened: bool) -> FfrfBody {
    let req = FfrfRequest {
        modes: None,
        damping: ModalDamping::None,
        initial: InitialState::default(),
    };
    let mut b = load_ffrf_body(file, "beam", &req).expect("load the beam");
    if stiffened {
        enable_geometric_stiffness(file, &mut b).expect("the file has the geometric stiffness");
    }
    b
}

/// State of the frame spinning at Ω about body z (θ = identity), undeformed.
fn spinning(omega: f64) -> (Vec<f64>, Vec<f64>) {
    let n = 7 + MODES;
    let mut q = vec![0.0; n];
    q[3] = 1.0;
    let th = Vector4::new(1.0, 0.0, 0.0, 0.0);
    let td = ep_g_local(&th).transpose() * Vector3::new(0.0, 0.0, omega) * 0.25;
    let mut v = vec![0.0; n];
    v[3..7].copy_from_slice(td.as_slice());
    (q, v)
}

/// (K, C, M) of the modal rows: −∂f_ζ/∂ζ, −∂f_ζ/∂ζ̇ by central differences, and M_ζζ.
fn linearised(b: &FfrfBody, omega: f64) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (q, v) = spinning(omega);
    let n = q.len();
    let f = |q: &[f64], v: &[f64]| {
        let mut out = vec![0.0; n];
        b.forces(q, v, &Vector3::zeros(), &mut out);
        DVector::from_column_slice(&out[7..])
    };
    let h = 1e-6;
    let mut k = DMatrix::zeros(MODES, MODES);
    let mut c = DMatrix::zeros(MODES, MODES);
    for j in 0..MODES {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[7 + j] += h;
        qm[7 + j] -= h;
        k.set_column(j, &(-(f(&qp, &v) - f(&qm, &v)) / (2.0 * h)));
        let (mut vp, mut vm) = (v.clone(), v.clone());
        vp[7 + j] += h;
        vm[7 + j] -= h;
        c.set_column(j, &(-(f(&q, &vp) - f(&q, &vm)) / (2.0 * h)));
    }
    let mut mm = DMatrix::zeros(n, n);
    b.mass(&q, &mut mm);
    let m = mm.view((7, 7), (MODES, MODES)).into_owned();
    (k, c, m)
}

/// The first flapwise (z) frequency of the spinning body \[rad/s\], with ‖Cv‖/‖Kv‖ of its mode.
fn flapwise(b: &FfrfBody, psi: &DMatrix<f64>, omega: f64) -> (f64, f64) {
    let (k, c, m) = linearised(b, omega);
    lowest_z_mode(&k, &c, &m, psi)
}

/// The lowest mode of K v = ω² M v (symmetric part of K) whose displacement Ψv is (almost)
/// all along z \[rad/s\], with ‖Cv‖/‖Kv‖ of that mode.
fn lowest_z_mode(
    k: &DMatrix<f64>,
    c: &DMatrix<f64>,
    m: &DMatrix<f64>,
    psi: &DMatrix<f64>,
) -> (f64, f64) {
    let ks = (k + k.transpose()) * 0.5;
    let l = m.clone().cholesky().expect("positive modal mass").l();
    let li = l.clone().try_inverse().unwrap();
    let a = &li * &ks * li.transpose();
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    let mut best: Option<(f64, f64)> = None;
    for (i, &lam) in eig.eigenvalues.iter().enumerate() {
        let v = li.transpose() * eig.eigenvectors.column(i);
        let u = psi * &v;
        let (mut z, mut all) = (0.0, 0.0);
        for (r, x) in u.iter().enumerate() {
            all += x * x;
            if r % 3 == 2 {
                z += x * x;
            }
        }
        if z / all > 0.99 && best.is_none_or(|(w, _)| lam.sqrt() < w) {
            let coriolis = (c * &v).norm() / (k * &v).norm();
            best = Some((lam.sqrt(), coriolis));
        }
    }
    best.expect("a flapwise mode")
}

/// First bending frequency of the Euler–Bernoulli cantilever (EI = ρA = L = 1) spinning at the
/// dimensionless speed `lambda` about its root, with the tension λ²(1 − x²)/2; 60 Hermite
/// elements.
fn beam_reference(lambda: f64) -> f64 {
    beam_frequency(|x| lambda * lambda * (1.0 - x * x) / 2.0)
}

/// First bending frequency of the Euler–Bernoulli cantilever (EI = ρA = L = 1, clamped at
/// x = 0) with the axial tension `tension(x)` (negative: compression); 60 Hermite elements.
fn beam_frequency(tension: impl Fn(f64) -> f64) -> f64 {
    let ne = 60;
    let h = 1.0 / ne as f64;
    let n = 2 * (ne + 1);
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut m = DMatrix::<f64>::zeros(n, n);
    // 4-point Gauss–Legendre mapped to [0, 1]: exact for the degree-6 integrands here
    let (gp, gw) = flexbody_reduce::element::quadrature::gauss_legendre(4);
    let g: Vec<(f64, f64)> = gp
        .iter()
        .zip(&gw)
        .map(|(p, w)| (0.5 * (p + 1.0), 0.5 * w))
        .collect();
    for e in 0..ne {
        let x0 = e as f64 * h;
        for &(s, w) in &g {
            let x = x0 + s * h;
            let wh = w * h;
            let nn = [
                1.0 - 3.0 * s * s + 2.0 * s.powi(3),
                h * (s - 2.0 * s * s + s.powi(3)),
                3.0 * s * s - 2.0 * s.powi(3),
                h * (-s * s + s.powi(3)),
            ];
            let d1 = [
                (-6.0 * s + 6.0 * s * s) / h,
                1.0 - 4.0 * s + 3.0 * s * s,
                (6.0 * s - 6.0 * s * s) / h,
                -2.0 * s + 3.0 * s * s,
            ];
            let d2 = [
                (-6.0 + 12.0 * s) / (h * h),
                (-4.0 + 6.0 * s) / h,
                (6.0 - 12.0 * s) / (h * h),
                (-2.0 + 6.0 * s) / h,
            ];
            let t = tension(x);
            for a in 0..4 {
                for b in 0..4 {
                    let (r, c) = (2 * e + a, 2 * e + b);
                    k[(r, c)] += wh * (d2[a] * d2[b] + t * d1[a] * d1[b]);
                    m[(r, c)] += wh * nn[a] * nn[b];
                }
            }
        }
    }
    let kf = k.view((2, 2), (n - 2, n - 2)).into_owned();
    let mf = m.view((2, 2), (n - 2, n - 2)).into_owned();
    let li = mf.cholesky().unwrap().l().try_inverse().unwrap();
    let a = &li * kf * li.transpose();
    let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
    eig.eigenvalues
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

#[test]
fn rotating_cantilever_follows_the_beam_and_southwell() {
    let dir = tempfile::tempdir().unwrap();
    let file = beam_file(dir.path());
    let modes = BodyReader::open(&file).unwrap().modes().unwrap().unwrap();
    let psi = DMatrix::from_row_slice(modes.n_dofs, modes.n_modes, &modes.basis);
    let stiff = body(&file, true);
    let plain = body(&file, false);
    let (w0, _) = flapwise(&stiff, &psi, 0.0);
    let b0 = beam_reference(0.0);
    println!("ω₀ = {w0:.4} rad/s (solid), Euler–Bernoulli ω₀ L² √(ρA/EI) = {b0:.5}");
    // small speed: the Southwell coefficient
    let r = 0.05;
    let (w, _) = flapwise(&stiff, &psi, r * w0);
    let kappa = (w * w - w0 * w0) / (r * w0).powi(2);
    let kappa_beam = (beam_reference(r * b0).powi(2) - b0 * b0) / (r * b0).powi(2);
    println!("Southwell κ at Ω = {r} ω₀: solid {kappa:.4}, beam {kappa_beam:.4}, literature 1.193");
    assert!(
        (kappa_beam - 1.193).abs() < 0.002,
        "beam reference κ {kappa_beam}"
    );
    assert!((kappa / 1.193 - 1.0).abs() < 0.01, "κ = {kappa}");
    for r in [0.5, 1.0, 2.0, 3.0] {
        let omega = r * w0;
        let (w, coriolis) = flapwise(&stiff, &psi, omega);
        let beam = beam_reference(r * b0) / b0;
        let southwell = (1.0 + 1.193 * r * r).sqrt();
        let (wp, _) = flapwise(&plain, &psi, omega);
        let err = w / w0 / beam - 1.0;
        println!(
            "Ω = {r} ω₀: ω/ω₀ solid {:.4}, beam {beam:.4} ({err:+.2e}), Southwell κ = 1.193 \
             {southwell:.4}, unstiffened {:.4}; ‖Cv‖/‖Kv‖ = {coriolis:.1e}",
            w / w0,
            wp / w0
        );
        assert!(
            coriolis < 1e-3,
            "the flapwise mode is touched by Coriolis: {coriolis}"
        );
        assert!(
            err.abs() < 0.01,
            "Ω = {r} ω₀: ω/ω₀ {} vs beam {beam}",
            w / w0
        );
        assert!(
            (wp / w0 - 1.0).abs() < 0.01,
            "without stiffening the flap frequency moved"
        );
    }
}

#[test]
fn a_body_file_without_the_data_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plain.h5");
    let req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &out,
        4,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    reduce(&req, &Silent).unwrap();
    let mut b = body_of(&out);
    let err = enable_geometric_stiffness(&out, &mut b)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/geometric_stiffness") && err.contains("--geometric-stiffness"),
        "{err}"
    );
}

fn body_of(file: &Path) -> FfrfBody {
    let req = FfrfRequest {
        modes: None,
        damping: ModalDamping::None,
        initial: InitialState::default(),
    };
    load_ffrf_body(file, "block", &req).unwrap()
}

#[test]
fn reduce_refuses_the_option_without_a_mode_basis() {
    let dir = tempfile::tempdir().unwrap();
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        dir.path().join("acf.h5"),
        4,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.uses = vec![flexbody_reduce::pipeline::FormulationKind::Acf];
    req.geometric_stiffness = true;
    let err = reduce(&req, &Silent).unwrap_err().to_string();
    assert!(
        err.contains("--geometric-stiffness") && err.contains("add ffrf or ffrf-full to --for"),
        "{err}"
    );
}

#[test]
fn the_scene_key_is_refused_where_it_does_not_apply() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.h5"), b"").unwrap();
    for (formulation, words) in [
        ("fncf", "not for fncf"),
        ("acf", "an acf body has no geometric stiffening"),
        ("acf", "use formulation = \"ffrf-full\""),
        ("gcms", "not for gcms"),
    ] {
        let text = format!(
            "[simulation]\nend_time = 0.1\nstep = 0.01\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"b\"\n\
             formulation = \"{formulation}\"\nfile = \"b.h5\"\ngeometric_stiffness = true\n"
        );
        let err = flexbody_io::scene::parse_scene(&text, &dir.path().join("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(words), "{formulation}: {err}");
    }
}

/// Greenhill's critical self-weight of a uniform cantilever standing on its clamp,
/// (q L³ / EI)_cr = 7.837 (Timoshenko & Gere, *Theory of Elastic Stability*, 2nd ed. (1961),
/// section 2.10).
const GREENHILL: f64 = 7.837;

/// First-order coefficient of the frequency under a distributed axial load, ω²/ω₀² ≈ 1 + c γ
/// with γ = q L³/EI (q > 0 a tension towards the free end): Rayleigh's quotient
/// c = ∫(1 − x) φ'² dx / (β₁⁴ ∫ φ² dx) of the exact first cantilever mode φ (β₁ = 1.8751),
/// integrated with scipy for this test: 0.12707, so c·7.837 = 0.996 — the Euler-buckling
/// relation ω² ≈ ω₀²(1 − P/P_cr) with P/P_cr = −γ/7.837 holds to 0.4 % in its slope.
const AXIAL_SLOPE: f64 = 0.12707;

/// The beam's modal stiffness ∂r_ζ/∂ζ and modal mass with its frame at rest (θ = identity,
/// undeformed), the frame origin accelerating at `accel` and gravity `gravity` (m/s², body =
/// global axes): central differences of the dynamic residual at q̈ = (accel, 0, 0), exact
/// since the residual is linear in ζ.
fn axial_linearised(b: &FfrfBody, accel: Vector3<f64>, gravity: Vector3<f64>) -> [DMatrix<f64>; 2] {
    let n = 7 + MODES;
    let mut q = vec![0.0; n];
    q[3] = 1.0;
    let v = vec![0.0; n];
    let mut a = vec![0.0; n];
    a[..3].copy_from_slice(accel.as_slice());
    let r = |q: &[f64]| {
        let mut out = vec![0.0; n];
        b.dynamic_residual(q, &v, &a, &gravity, &mut out);
        DVector::from_column_slice(&out[7..])
    };
    let h = 1e-6;
    let mut k = DMatrix::zeros(MODES, MODES);
    for j in 0..MODES {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[7 + j] += h;
        qm[7 + j] -= h;
        k.set_column(j, &((r(&qp) - r(&qm)) / (2.0 * h)));
    }
    let mut mm = DMatrix::zeros(n, n);
    b.mass(&q, &mut mm);
    [k, mm.view((7, 7), (MODES, MODES)).into_owned()]
}

/// The first z-bending frequency of the beam under the axial case of [`axial_linearised`].
fn axial_frequency(
    b: &FfrfBody,
    psi: &DMatrix<f64>,
    accel: Vector3<f64>,
    gravity: Vector3<f64>,
) -> f64 {
    let [k, m] = axial_linearised(b, accel, gravity);
    lowest_z_mode(&k, &DMatrix::zeros(MODES, MODES), &m, psi).0
}

#[test]
fn axially_loaded_cantilever_follows_the_beam_and_euler_buckling() {
    let dir = tempfile::tempdir().unwrap();
    let file = beam_file(dir.path());
    let modes = BodyReader::open(&file).unwrap().modes().unwrap().unwrap();
    let psi = DMatrix::from_row_slice(modes.n_dofs, modes.n_modes, &modes.basis);
    let mut stiff = body(&file, false);
    enable_acceleration_stiffness(&file, &mut stiff).expect("the acceleration cases");
    let plain = body(&file, false);
    let zero = Vector3::zeros();
    let w0 = axial_frequency(&stiff, &psi, zero, zero);
    // the reference beam: its buckling load and first-order slope
    let b0 = beam_frequency(|_| 0.0);
    let at_greenhill = beam_frequency(|x| -GREENHILL * (1.0 - x)) / b0;
    let g_small = 0.01;
    let slope = ((beam_frequency(|x| g_small * (1.0 - x)) / b0).powi(2) - 1.0) / g_small;
    println!(
        "beam: ω/ω₀ at Greenhill's load {at_greenhill:.2e}, slope c = {slope:.5} (Rayleigh \
         {AXIAL_SLOPE})"
    );
    assert!(at_greenhill < 0.03, "the beam does not buckle at 7.837");
    assert!(
        (slope / AXIAL_SLOPE - 1.0).abs() < 2e-3,
        "beam slope {slope}"
    );
    // the solid: γ = q L³/EI = g ρA L³/EI = g β₁⁴/(ω₀² L) with its own ω₀ (L = 1 m)
    let to_g = |gamma: f64| gamma * w0 * w0 / (b0 * b0);
    let gamma = 0.05 * GREENHILL;
    let w = axial_frequency(&stiff, &psi, zero, Vector3::new(to_g(gamma), 0.0, 0.0));
    let c = ((w / w0).powi(2) - 1.0) / gamma;
    println!("solid: ω₀ = {w0:.3} rad/s, slope c = {c:.5} at γ = {gamma:.3}");
    assert!((c / AXIAL_SLOPE - 1.0).abs() < 2e-3, "solid slope {c}");
    for frac in [-0.5, -0.2, 0.2, 0.5, 1.0] {
        let gamma = frac * GREENHILL;
        let g = to_g(gamma);
        // gravity along +x pulls the free end away from the clamp (tension for g > 0); a frame
        // accelerating at −g is the same load (λ = Aᵀ(r̈₀ − g))
        let by_gravity = axial_linearised(&stiff, zero, Vector3::new(g, 0.0, 0.0));
        let by_frame = axial_linearised(&stiff, Vector3::new(-g, 0.0, 0.0), zero);
        let diff = (&by_gravity[0] - &by_frame[0]).amax() / by_gravity[0].amax();
        assert!(
            diff < 1e-8,
            "gravity and frame acceleration differ by {diff:.1e}"
        );
        let w = axial_frequency(&stiff, &psi, zero, Vector3::new(g, 0.0, 0.0));
        let wp = axial_frequency(&plain, &psi, zero, Vector3::new(g, 0.0, 0.0));
        let beam = beam_frequency(|x| gamma * (1.0 - x)) / b0;
        let euler = (1.0 + gamma / GREENHILL).max(0.0).sqrt();
        let err = w / w0 / beam - 1.0;
        println!(
            "P/P_cr = {:+.2} (g = {g:.0} m/s²): ω/ω₀ solid {:.4}, beam {beam:.4} ({err:+.2e}), \
             √(1 − P/P_cr) {euler:.4}, unstiffened {:.4}",
            -frac,
            w / w0,
            wp / w0
        );
        assert!(err.abs() < 1e-3, "P/P_cr = {}: {} vs {beam}", -frac, w / w0);
        assert!((wp / w0 - 1.0).abs() < 1e-9, "unstiffened moved");
    }
}

/// Newton iterations, steps, and the first modal coordinate's mean period \[s\] from its
/// zero crossings, of the beam clamped through its frame (a generic joint locking all six
/// coordinates to the ground) under gravity `g` along its axis, started in its first mode.
fn clamped_run(dir: &Path, key: &str, g: f64, jacobian: &str) -> (u64, u64, f64) {
    let mut modal = ["0.0"; MODES];
    modal[0] = "1e-3";
    let text = format!(
        "[simulation]\nend_time = 0.34\nstep = 5e-4\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 0.95\ngravity = [{g}, 0.0, 0.0]\nnewton = {{ jacobian = \"{jacobian}\" }}\n\n\
         [[body]]\nname = \"beam\"\nformulation = \"ffrf\"\nfile = \"beam.h5\"\n\
         initial_modal_coordinates = [{}]\n{key}\n\n\
         [[joint]]\nname = \"clamp\"\nkind = \"generic\"\nbetween = [\"ground\", \"beam\"]\n\
         lock = [true, true, true, true, true, true]\n\n\
         [[output]]\nname = \"modes\"\nat = \"beam\"\nquantity = \"modal_coordinates\"\n",
        modal.join(", ")
    );
    let scene = flexbody_io::scene::parse_scene(&text, &dir.join("clamped.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r = flexbody_runtime::run::run(&built, "clamped", &mut |_| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let (_, rows) = r.recorder.outputs().next().unwrap();
    let times = r.recorder.times();
    let z0: Vec<f64> = rows.chunks_exact(MODES).map(|row| row[0]).collect();
    let mut crossings = Vec::new();
    for i in 1..z0.len() {
        if z0[i - 1] * z0[i] < 0.0 {
            let s = z0[i - 1] / (z0[i - 1] - z0[i]);
            crossings.push(times[i - 1] + s * (times[i] - times[i - 1]));
        }
    }
    assert!(crossings.len() >= 4, "{} zero crossings", crossings.len());
    let period =
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    (r.stats.newton_iterations, r.stats.steps, period)
}

#[test]
fn a_clamped_beam_under_axial_gravity_rings_at_the_stiffened_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let file = beam_file(dir.path());
    assert_eq!(file, dir.path().join("beam.h5"));
    let modes = BodyReader::open(&file).unwrap().modes().unwrap().unwrap();
    let psi = DMatrix::from_row_slice(modes.n_dofs, modes.n_modes, &modes.basis);
    let mut stiff = body(&file, false);
    enable_acceleration_stiffness(&file, &mut stiff).unwrap();
    let zero = Vector3::zeros();
    let w0 = axial_frequency(&stiff, &psi, zero, zero);
    let b0 = beam_frequency(|_| 0.0);
    // compression to half of Greenhill's load: gravity towards the clamp
    let g = -0.5 * GREENHILL * w0 * w0 / (b0 * b0);
    let expected = axial_frequency(&stiff, &psi, zero, Vector3::new(g, 0.0, 0.0));
    let two_pi = 2.0 * std::f64::consts::PI;
    let (its, steps, period) =
        clamped_run(dir.path(), "geometric_stiffness = \"all\"", g, "analytic");
    let (its_fd, _, period_fd) = clamped_run(
        dir.path(),
        "geometric_stiffness = \"all\"",
        g,
        "finite-difference",
    );
    let (_, _, period_centrifugal) =
        clamped_run(dir.path(), "geometric_stiffness = true", g, "analytic");
    let (w, w_fd, w_c) = (
        two_pi / period,
        two_pi / period_fd,
        two_pi / period_centrifugal,
    );
    println!(
        "g = {g:.0} m/s² (P/P_cr = 0.5): ω from the run {w:.3} rad/s ({:.2} Newton its/step, \
         analytic; finite-difference matrix {w_fd:.3}, {:.2} its/step), linearised {expected:.3}; \
         centrifugal cases only {w_c:.3} (ω₀ = {w0:.3})",
        its as f64 / steps as f64,
        its_fd as f64 / steps as f64
    );
    assert!(
        (w / expected - 1.0).abs() < 5e-3,
        "run {w} vs linearised {expected}"
    );
    assert!(
        (w_fd / w - 1.0).abs() < 1e-6,
        "the Newton matrix changed the answer"
    );
    assert!(
        (w_c / w0 - 1.0).abs() < 5e-3,
        "without the acceleration cases {w_c} vs {w0}"
    );
}

#[test]
fn the_scene_key_names_the_cases_and_refuses_other_names() {
    use flexbody_io::scene::{BodyModel, GeometricCases};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.h5"), b"").unwrap();
    let scene = |value: &str| {
        format!(
            "[simulation]\nend_time = 0.1\nstep = 0.01\nintegrator = \"generalized-alpha\"\n\n\
             [[body]]\nname = \"b\"\nformulation = \"ffrf\"\nfile = \"b.h5\"\n\
             geometric_stiffness = {value}\n"
        )
    };
    for (value, cases) in [
        ("true", GeometricCases::Centrifugal),
        ("false", GeometricCases::Off),
        ("\"centrifugal\"", GeometricCases::Centrifugal),
        ("\"all\"", GeometricCases::All),
    ] {
        let s = flexbody_io::scene::parse_scene(&scene(value), &dir.path().join("s.toml"))
            .unwrap_or_else(|e| panic!("{value}: {e}"));
        let BodyModel::Ffrf(f) = &s.bodies[0].model else {
            panic!("not an ffrf body")
        };
        assert_eq!(f.geometric_stiffness.as_ref().map(|g| g.value), Some(cases));
    }
    let err = flexbody_io::scene::parse_scene(&scene("\"gravity\""), &dir.path().join("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("s.toml:10:")
            && err.contains("unknown geometric_stiffness \"gravity\"")
            && err.contains("\"centrifugal\", \"all\""),
        "{err}"
    );
}

/// The beam clamped at `left` for ffrf and ffrf-full with the unit-case geometric stiffness,
/// projected and full-order (docs/theory.md §5.7).
fn full_beam_file(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("beam-full.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/beam_tet10.msh"),
        &out,
        MODES,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.fix = Some("left".into());
    req.geometric_stiffness = true;
    req.uses = vec![
        flexbody_reduce::pipeline::FormulationKind::Ffrf,
        flexbody_reduce::pipeline::FormulationKind::FfrfFull,
    ];
    let o = reduce(&req, &Silent).expect("reduce the beam");
    assert!(o
        .geometric_nodal
        .expect("full-order part")
        .support
        .contains("left"));
    out
}

/// A sparse matrix as summed triplets, with its product.
struct Entries(Vec<(usize, usize, f64)>);

impl Entries {
    fn times(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(x.nrows(), x.ncols());
        for &(i, j, v) in &self.0 {
            for c in 0..x.ncols() {
                out[(i, c)] += v * x[(j, c)];
            }
        }
        out
    }
}

/// The nodal block (coordinates ≥ 7) of `c_m M + c_k K` of the iteration matrix at (q, v).
fn nodal_block(b: &FfrfFullBody, q: &[f64], v: &[f64], coeffs: [f64; 3]) -> Entries {
    let mut t = Triplets::new();
    b.sparse()
        .expect("ffrf-full is sparse")
        .iteration_matrix(q, v, coeffs, 0, &mut t);
    Entries(
        (0..t.len())
            .filter(|&e| t.rows[e] >= 7 && t.cols[e] >= 7)
            .map(|e| (t.rows[e] - 7, t.cols[e] - 7, t.vals[e]))
            .collect(),
    )
}

/// The first flapwise (z) frequency \[rad/s\] of the full-order clamped beam spinning at Ω about
/// body z: the lowest z-dominant eigenpair of K(Ω) v = ω² M̄_r v, K(Ω) = the nodal stiffness
/// of the analytic tangent (K̄_r + Σ λ_c K_G,c,r) plus the centrifugal q-derivative it leaves
/// out, M̄_r (I ⊗ w~w~) = −Ω² M̄_r on the x and y components; by subspace iteration with the
/// sparse Cholesky factor of K(Ω), started from the file's modes `start` (rows of q_r).
fn full_flapwise(b: &FfrfFullBody, start: &DMatrix<f64>, omega: f64) -> f64 {
    use faer::linalg::solvers::Solve;
    use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
    use faer::sparse::{SparseColMat, Triplet};
    let n = b.n_coordinates();
    let nr = n - 7;
    let (mut q, mut v) = (vec![0.0; n], vec![0.0; n]);
    q[3] = 1.0;
    let th = Vector4::new(1.0, 0.0, 0.0, 0.0);
    let td = ep_g_local(&th).transpose() * Vector3::new(0.0, 0.0, omega) * 0.25;
    v[3..7].copy_from_slice(td.as_slice());
    let m = nodal_block(b, &q, &v, [1.0, 0.0, 0.0]);
    let mut k = nodal_block(b, &q, &v, [0.0, 0.0, 1.0]);
    for &(i, j, x) in &m.0 {
        if i % 3 == j % 3 && i % 3 < 2 {
            k.0.push((i, j, -omega * omega * x));
        }
    }
    let trip: Vec<Triplet<usize, usize, f64>> =
        k.0.iter().map(|&(i, j, x)| Triplet::new(i, j, x)).collect();
    let ks = SparseColMat::<usize, f64>::try_new_from_triplets(nr, nr, &trip).unwrap();
    let sym = SymbolicLlt::try_new(ks.symbolic(), faer::Side::Lower).unwrap();
    let llt = Llt::try_new_with_symbolic(sym, ks.as_ref(), faer::Side::Lower)
        .expect("K(Ω) is positive definite up to 3 ω₀");
    let mut x = start.clone();
    let mut best = f64::NAN;
    for _ in 0..12 {
        let mx = m.times(&x);
        let mut y = faer::Mat::<f64>::from_fn(nr, x.ncols(), |r, c| mx[(r, c)]);
        llt.solve_in_place(y.as_mut());
        let y = DMatrix::from_fn(nr, x.ncols(), |r, c| y[(r, c)]);
        // Rayleigh–Ritz on span(y)
        let kr = y.transpose() * k.times(&y);
        let mr = y.transpose() * m.times(&y);
        let l = ((&mr + mr.transpose()) * 0.5).cholesky().unwrap().l();
        let li = l.try_inverse().unwrap();
        let a = &li * ((&kr + kr.transpose()) * 0.5) * li.transpose();
        let eig = SymmetricEigen::new((&a + a.transpose()) * 0.5);
        let vecs = li.transpose() * eig.eigenvectors;
        x = &y * &vecs;
        best = f64::NAN;
        for (c, &lam) in eig.eigenvalues.iter().enumerate() {
            let col = x.column(c);
            let (mut z, mut all) = (0.0, 0.0);
            for (r, s) in col.iter().enumerate() {
                all += s * s;
                if r % 3 == 2 {
                    z += s * s;
                }
            }
            if z / all > 0.99 && (best.is_nan() || lam.sqrt() < best) {
                best = lam.sqrt();
            }
        }
        for c in 0..x.ncols() {
            let nrm = x.column(c).norm();
            x.column_mut(c).scale_mut(1.0 / nrm);
        }
    }
    best
}

/// The rotating cantilever of [`rotating_cantilever_follows_the_beam_and_southwell`] without
/// modal reduction: ffrf-full (frame clamped at `left`, every free node a coordinate) with the
/// full-order unit-case geometric stiffness (docs/theory.md §5.7), its first flapwise
/// frequency from the full sparse eigenproblem against the Euler–Bernoulli beam with the exact
/// centrifugal tension (1 % up to Ω = 3 ω₀) and its small-speed Southwell coefficient against
/// 1.193 (1 %).
#[test]
fn rotating_cantilever_without_reduction_follows_the_beam_and_southwell() {
    let dir = tempfile::tempdir().unwrap();
    let file = full_beam_file(dir.path());
    let r = BodyReader::open(&file).unwrap();
    let modes = r.modes().unwrap().unwrap();
    let fixed = r.node_set("left").unwrap();
    let req = FfrfFullRequest {
        damping: ModalDamping::None,
        initial: InitialState::default(),
        model: Default::default(),
    };
    let mut stiff = load_ffrf_full_body(&file, "beam", &req).unwrap();
    enable_full(&file, &mut stiff, false).unwrap();
    let free: Vec<usize> = (0..modes.n_dofs)
        .filter(|d| !fixed.contains(&((d / 3) as u32)))
        .collect();
    assert_eq!(stiff.n_coordinates(), 7 + free.len(), "the clamped model");
    let start = DMatrix::from_fn(free.len(), 8, |i, j| {
        modes.basis[free[i] * modes.n_modes + j]
    });
    let w0 = full_flapwise(&stiff, &start, 0.0);
    let b0 = beam_reference(0.0);
    let rs = 0.05;
    let w = full_flapwise(&stiff, &start, rs * w0);
    let kappa = (w * w - w0 * w0) / (rs * w0).powi(2);
    println!(
        "ffrf-full: ω₀ = {w0:.4} rad/s, Southwell κ at Ω = {rs} ω₀: {kappa:.4} (literature 1.193)"
    );
    assert!((kappa / 1.193 - 1.0).abs() < 0.01, "κ = {kappa}");
    for ratio in [0.5, 1.0, 2.0, 3.0] {
        let w = full_flapwise(&stiff, &start, ratio * w0);
        let beam = beam_reference(ratio * b0) / b0;
        let err = w / w0 / beam - 1.0;
        println!(
            "ffrf-full Ω = {ratio} ω₀: ω/ω₀ {:.4}, beam {beam:.4} ({err:+.2e})",
            w / w0
        );
        assert!(err.abs() < 0.01, "Ω = {ratio} ω₀: {} vs {beam}", w / w0);
    }
}

#[test]
fn the_scene_key_is_read_for_ffrf_full() {
    use flexbody_io::scene::{BodyModel, GeometricCases};
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("b.h5"), b"").unwrap();
    for (value, cases) in [
        ("true", GeometricCases::Centrifugal),
        ("\"all\"", GeometricCases::All),
        ("false", GeometricCases::Off),
    ] {
        let text = format!(
            "[simulation]\nend_time = 0.1\nstep = 0.01\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"b\"\n\
             formulation = \"ffrf-full\"\nfile = \"b.h5\"\ngeometric_stiffness = {value}\n"
        );
        let scene = flexbody_io::scene::parse_scene(&text, &dir.path().join("s.toml")).unwrap();
        let BodyModel::Full(f) = &scene.bodies[0].model else {
            panic!("not a full-order body")
        };
        assert_eq!(f.geometric_stiffness.as_ref().map(|g| g.value), Some(cases));
    }
}
