//! The geometrically nonlinear formulation (`nonlinear`, docs/theory.md §10.2) in time, end to
//! end through scene files, on `data/meshes/block_hex8.msh` (99 nodes, steel), made once
//! `--for nonlinear,acf` with the interface `left`:
//!
//! - energy with ρ∞ = 1 and no damping: on a free tumbling block (spin about a non-principal
//!   axis: centrifugal stretching) the drift stays below 1e-5 (measured 3.3e-6); on a block
//!   swinging on a spherical joint under gravity it is 5.1e-4 for `nonlinear` and for `acf`
//!   alike (the same to 1e-2 of itself), the trapezoidal rule's own error: it falls with h²
//!   (order 1.95 measured), and its size comes from the ringing that the start's projection of
//!   the velocities onto the joint leaves in the flexible block (with the pivot still at t = 0:
//!   1.2e-5); on a rigid block the `energy` output equals T + V computed by hand from the
//!   recorded motion (docs/theory.md §16.15);
//! - on a large-rotation, small-strain swing (past 121°), `nonlinear` and `acf` are the same
//!   motion to O(strain) (both are objective; they differ by the SVK terms quadratic in the
//!   strain; measured 3.3e-8 of the motion), while `linear` is far off (5.6);
//! - `nonlinear` is accepted as the `[study]` reference: a study of `acf` and `linear` against it
//!   runs (acf 2.3e-8, linear 0.21 on a 0.2 s swing).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_io::results::RunSummary;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::study::{run_study_with, StudyOptions};

use crate::hex8_block;
use hex8_block::{relative, run, TIP};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The body file (made once per run of the tests) of the block (`hex8_block`).
fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            hex8_block::reduce_block(
                1,
                vec![
                    FormulationKind::Acf,
                    FormulationKind::Linear,
                    FormulationKind::Nonlinear,
                ],
            )
        })
        .1
}

/// A scene on the block with `formulation`; `extra` goes into `[[body]]`, `rest` after it.
fn scene(formulation: &str, sim: &str, extra: &str, rest: &str) -> String {
    hex8_block::scene(body_file(), formulation, sim, extra, rest)
}

const SWING_BODY: &str = "angular_velocity = [0.0, 1.5, 0.0]";
const SWING_REST: &str = "[[joint]]\nname = \"ball\"\nkind = \"spherical\"\n\
    between = [\"ground\", \"arm:left\"]\n";

/// `[simulation]` of the spherical swing at ρ∞ = 1 with step `h` (0.5 s, gravity, tight Newton).
fn swing_sim(h: f64) -> String {
    format!(
        "end_time = 0.5\nstep = {h:e}\nrho_inf = 1.0\ngravity = [0.0, -9.81, 0.0]\n\
         newton = {{ tolerance = 1e-12 }}"
    )
}

/// The summary of the spherical swing of `formulation` at step `h`; `extra` goes into
/// `[[body]]` after the swing's angular velocity.
fn swing(formulation: &str, h: f64, extra: &str) -> RunSummary {
    let body = format!("{SWING_BODY}\n{extra}");
    let (s, _) = run_outputs(&scene(formulation, &swing_sim(h), &body, SWING_REST));
    println!(
        "{formulation}, spherical swing, h = {h:e} s{}{extra}: energy drift {:.3e} \
         ({:.2} Newton its/step, {:.2} s)",
        if extra.is_empty() { "" } else { ", " },
        s.energy_drift,
        s.newton_iterations as f64 / s.steps as f64,
        s.wall_time_s
    );
    s
}

/// The energy drift of [`swing`].
fn swing_drift(formulation: &str, h: f64, extra: &str) -> f64 {
    swing(formulation, h, extra).energy_drift
}

/// The summary of the acf swing at h = 1 ms (shared by the tests of this binary).
fn acf_swing() -> &'static RunSummary {
    static SUMMARY: OnceLock<RunSummary> = OnceLock::new();
    SUMMARY.get_or_init(|| swing("acf", 1e-3, ""))
}

/// The drift of [`acf_swing`].
fn acf_swing_drift() -> f64 {
    acf_swing().energy_drift
}

#[test]
fn energy_is_conserved_with_rho_inf_one() {
    let free = "end_time = 0.5\nstep = 1e-3\nrho_inf = 1.0\nnewton = { tolerance = 1e-12 }";
    let r = run(&scene(
        "nonlinear",
        free,
        "angular_velocity = [0.5, 2.0, 3.0]",
        "",
    ));
    println!(
        "nonlinear, free tumbling: energy drift {:.2e} ({:.2} Newton its/step, {:.2} s)",
        r.energy_drift, r.newton_per_step, r.wall
    );
    assert!(
        r.energy_drift.is_finite() && r.energy_drift < 1e-5,
        "free tumbling: {:.3e}",
        r.energy_drift
    );
    // the hinged swing: the same for acf and nonlinear (5.1e-4 measured): both carry the rigid
    // swing and the ringing that the start's projection leaves (below) alike
    let (acf, nonlinear) = (acf_swing_drift(), swing_drift("nonlinear", 1e-3, ""));
    assert!(
        (nonlinear - acf).abs() <= 1e-2 * acf,
        "hinged swing: nonlinear {nonlinear:.3e} against acf {acf:.3e}"
    );
}

/// The hinged swing's energy error at ρ∞ = 1 is the trapezoidal rule's own, second order in
/// the step (docs/theory.md §16.15): measured 5.09e-4 → 1.32e-4 at h = 1 → 0.5 ms (order 1.95;
/// sampled at every step 3.97, 3.95 and 3.93 for three halvings), and bounded over time (the
/// largest error over 2 s is that of the first 0.5 s).
#[test]
fn hinged_swing_energy_error_falls_with_the_step_squared() {
    let (coarse, fine) = (acf_swing_drift(), swing_drift("acf", 5e-4, ""));
    let order = (coarse / fine).log2();
    println!("acf swing: drift {coarse:.3e} → {fine:.3e} at h/2, order {order:.2}");
    assert!(
        (1.8..2.2).contains(&order),
        "energy error order {order:.2} (drift {coarse:.3e} at 1 ms, {fine:.3e} at 0.5 ms)"
    );
}

/// Where the size of the hinged swing's energy error comes from: the scene spins the block
/// about its frame origin, so the joint's point starts moving axially at 0.075 m/s and the
/// start projects the velocities onto the joint (docs/theory.md §16.4); for a flexible body
/// that is a blow on the pivot, which leaves ½ m v² ≈ 0.22 J ringing in the stiff axial mode
/// (1.2 kHz, ωh ≈ 7.5: unresolved), and the trapezoidal rule's O(h²) energy error grows with
/// it. With the velocity of the frame origin that keeps the pivot still (−ω × (0, 0.05, 0.05))
/// nothing rings and the drift is 1.23e-5 (41 times smaller, measured); the joint's treatment
/// (velocity-level rows and projection, or index 3 at ρ∞ = 0.9999) changes none of it.
#[test]
fn hinged_swing_energy_error_comes_from_the_ringing_left_by_the_start() {
    let struck = acf_swing();
    let still = swing("acf", 1e-3, "velocity = [-0.075, 0.0, 0.0]");
    let (d_struck, d_still) = (struck.energy_drift, still.energy_drift);
    println!("acf swing: drift {d_struck:.3e} struck at the pivot, {d_still:.3e} with it still");
    assert!(
        d_still < d_struck / 20.0,
        "pivot still at t = 0: drift {d_still:.3e}, struck: {d_struck:.3e}"
    );
    // the struck run says so, naming the joint, the body and what to do; the still one does not
    println!("{:?}", struck.warnings);
    assert_eq!(struck.warnings.len(), 1, "{:?}", struck.warnings);
    let w = &struck.warnings[0];
    for part in [
        "the initial velocities violate joint 'ball'",
        "docs/theory.md §16.4",
        "kinetic energy 2.97319e1 → 2.97255e1 J",
        "strikes flexible body 'arm' at the joint",
        "give the bodies velocities the joints allow",
    ] {
        assert!(w.contains(part), "'{part}' missing in: {w}");
    }
    assert!(still.warnings.is_empty(), "{:?}", still.warnings);
}

/// A rigid block (mass and inertia of the 1 × 0.1 × 0.1 m steel block given in the scene) on
/// the spherical swing: the recorded `energy` output is T + V computed by hand from the
/// recorded motion — ½ m |v_c|² + ½ ωᵀ R I_c Rᵀ ω and m g y_c from the centre's position and
/// velocity, the frame's angular velocity and rotation — and the summary's drift is that
/// balance's (docs/theory.md §17.3), so the hinged swing's drift is not an artefact of the
/// bookkeeping; and it falls with h² as well (2.26e-6 → 5.66e-7 measured).
#[test]
fn energy_output_of_a_rigid_swing_is_t_plus_v_of_its_recorded_motion() {
    const MASS: f64 = 78.5;
    const G: f64 = 9.81;
    let inertia = [MASS / 12.0 * 0.02, MASS / 12.0 * 1.01, MASS / 12.0 * 1.01];
    let text = |h: f64| {
        format!(
            "[simulation]\n{}\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"arm\"\n\
             formulation = \"rigid\"\nmass = {MASS:?}\ncom = [0.5, 0.05, 0.05]\n\
             inertia = [[{:?}, 0.0, 0.0], [0.0, {:?}, 0.0], [0.0, 0.0, {:?}]]\n\
             markers = {{ pivot = [0.0, 0.05, 0.05], centre = [0.5, 0.05, 0.05] }}\n\
             {SWING_BODY}\n\n[[joint]]\nname = \"ball\"\nkind = \"spherical\"\n\
             between = [\"ground\", \"arm:pivot\"]\n\n\
             [[output]]\nname = \"c\"\nat = \"arm:centre\"\nquantity = \"position\"\n\n\
             [[output]]\nname = \"cv\"\nat = \"arm:centre\"\nquantity = \"velocity\"\n\n\
             [[output]]\nname = \"w\"\nat = \"arm\"\nquantity = \"angular_velocity\"\n\n\
             [[output]]\nname = \"R\"\nat = \"arm\"\nquantity = \"rotation\"\n\n\
             [[output]]\nname = \"e\"\nat = \"system\"\nquantity = \"energy\"\n",
            swing_sim(h),
            inertia[0],
            inertia[1],
            inertia[2]
        )
    };
    let mut drifts = Vec::new();
    for h in [1e-3, 5e-4] {
        let (summary, rows) = run_outputs(&text(h));
        let col = |name: &str| rows.iter().find(|(n, _)| n == name).unwrap().1.clone();
        let (c, cv, w, rot, e) = (col("c"), col("cv"), col("w"), col("R"), col("e"));
        let n = e.len() / 5;
        let (mut t_hand, mut v_hand) = (Vec::new(), Vec::new());
        for k in 0..n {
            let vc = nalgebra::Vector3::from_column_slice(&cv[3 * k..3 * k + 3]);
            let om = nalgebra::Vector3::from_column_slice(&w[3 * k..3 * k + 3]);
            let r = nalgebra::Matrix3::from_row_slice(&rot[9 * k..9 * k + 9]);
            let i_global = r * nalgebra::Matrix3::from_diagonal(&inertia.into()) * r.transpose();
            t_hand.push(0.5 * MASS * vc.norm_squared() + 0.5 * om.dot(&(i_global * om)));
            v_hand.push(MASS * G * c[3 * k + 1]);
        }
        // the balance of docs/theory.md §17.3 by hand: every 10th step and the last, the scale
        // from T(0) on
        let checked: Vec<usize> = (0..n).filter(|k| k % 10 == 0 || *k == n - 1).collect();
        let e_hand = |k: usize| t_hand[k] + v_hand[k];
        let (mut worst, mut scale, mut mismatch) = (0.0f64, t_hand[0], 0.0f64);
        for &k in &checked {
            worst = worst.max((e_hand(k) - e_hand(0)).abs());
            scale = scale.max(t_hand[k]).max((v_hand[k] - v_hand[0]).abs());
        }
        for k in 0..n {
            let (kinetic, total) = (e[5 * k], e[5 * k + 4]);
            mismatch = mismatch
                .max((kinetic - t_hand[k]).abs())
                .max((total - e[4] - (e_hand(k) - e_hand(0))).abs());
        }
        let by_hand = worst / scale;
        println!(
            "rigid swing, h = {h:e} s: drift by hand {by_hand:.4e}, summary {:.4e}; \
             |energy output − T − V by hand| ≤ {:.1e} of the scale",
            summary.energy_drift,
            mismatch / scale
        );
        assert!(
            mismatch <= 1e-12 * scale,
            "energy output off by {mismatch:.3e} J"
        );
        assert!(
            (by_hand - summary.energy_drift).abs() <= 1e-6 * by_hand,
            "drift by hand {by_hand:.6e}, summary {:.6e}",
            summary.energy_drift
        );
        // the start projects this block's velocities too (its pivot moves at t = 0), but a
        // rigid body takes that exactly: no warning
        assert!(summary.warnings.is_empty(), "{:?}", summary.warnings);
        drifts.push(by_hand);
    }
    let order = (drifts[0] / drifts[1]).log2();
    assert!((1.8..2.2).contains(&order), "rigid swing: order {order:.2}");
}

/// Runs scene text `text` and returns its summary and every output by name (rows flattened).
fn run_outputs(text: &str) -> (RunSummary, Vec<(String, Vec<f64>)>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let rows = r
        .recorder
        .outputs()
        .map(|(spec, v)| (spec.name.clone(), v.to_vec()))
        .collect();
    (r.summary, rows)
}

#[test]
fn nonlinear_matches_acf_at_large_rotation_and_small_strain() {
    let sim = "end_time = 1.0\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let rest = format!(
        "{SWING_REST}\n[[force]]\nname = \"push\"\nkind = \"point\"\nat = \"arm#{TIP}\"\n\
         value = [0.0, -200.0, 0.0]\n"
    );
    let nl = run(&scene("nonlinear", sim, SWING_BODY, &rest));
    let acf = run(&scene("acf", sim, SWING_BODY, &rest));
    let linear = run(&scene("linear", sim, SWING_BODY, &rest));
    let pivot = [0.0, 0.05, 0.05];
    let dir = |p: &[f64; 3]| {
        let d = [p[0] - pivot[0], p[1] - pivot[1], p[2] - pivot[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let (a, b) = (dir(&nl.tip[0]), dir(nl.tip.last().unwrap()));
    let angle = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .acos()
        .to_degrees();
    let e_acf = relative(&acf, &nl);
    let e_lin = relative(&linear, &nl);
    println!(
        "swing past {angle:.0}°: acf vs nonlinear {e_acf:.2e}, linear vs nonlinear {e_lin:.2e} \
         (Newton its/step: nonlinear {:.2}, acf {:.2}; wall {:.2} / {:.2} s)",
        nl.newton_per_step, acf.newton_per_step, nl.wall, acf.wall
    );
    assert!(angle > 90.0, "the swing reached only {angle:.1}°");
    assert!(e_acf < 1e-3, "acf vs nonlinear: {e_acf:.3e}");
    assert!(e_lin > 0.3, "linear should be far off: {e_lin:.3e}");
}

#[test]
fn nonlinear_is_accepted_as_the_study_reference() {
    let dir = tempfile::tempdir().unwrap();
    let sim = "end_time = 0.2\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let text = format!(
        "{}\n[study]\nreference = {{ formulation = \"nonlinear\" }}\n\
         variants = [{{ formulation = \"acf\" }}, {{ formulation = \"linear\" }}]\n",
        scene("acf", sim, SWING_BODY, SWING_REST)
    );
    let path = dir.path().join("study.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let one = StudyOptions {
        max_repeats: 1,
        ..StudyOptions::default()
    };
    let report = run_study_with(&scene, &one, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    println!("{}", flexbody_runtime::study::csv::study_csv(&report));
    let fig = |i: usize| {
        report.variants[i]
            .outcome
            .clone()
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let (acf, linear) = (fig(0), fig(1));
    println!(
        "against the nonlinear reference: acf {:.3e}, linear {:.3e}",
        acf.error, linear.error
    );
    assert!(acf.error > 0.0 && acf.error < 1e-3, "acf: {}", acf.error);
    assert!(linear.error > 10.0 * acf.error, "linear: {}", linear.error);
}

#[test]
fn a_body_file_without_tables_and_the_damping_key_are_refused_with_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let acf_only = dir.path().join("acf.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &acf_only,
        1,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![FormulationKind::Acf];
    reduce(&req, &Silent).unwrap();
    let build = |text: String| {
        let path = dir.path().join("scene.toml");
        std::fs::write(&path, text).unwrap();
        let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
        match flexbody_runtime::scene::build(&scene) {
            Ok(_) => panic!("the scene should be refused"),
            Err(e) => e.to_string(),
        }
    };
    let sim = "[simulation]\nend_time = 0.01\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n";
    let e = build(format!(
        "{sim}\n[[body]]\nname = \"arm\"\nformulation = \"nonlinear\"\nfile = {:?}\n",
        acf_only.display().to_string()
    ));
    println!("{e}");
    assert!(
        e.contains("has no /nonlinear element tables") && e.contains("--for nonlinear"),
        "{e}"
    );
    // a mode-basis file has neither /fe nor /nonlinear: the hint names --for nonlinear, not acf
    let ffrf_only = dir.path().join("ffrf.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &ffrf_only,
        3,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![FormulationKind::Ffrf];
    reduce(&req, &Silent).unwrap();
    let e = build(format!(
        "{sim}\n[[body]]\nname = \"arm\"\nformulation = \"nonlinear\"\nfile = {:?}\n",
        ffrf_only.display().to_string()
    ));
    println!("{e}");
    assert!(
        e.contains("has no /fe matrices (M_s, K̄) and no /nonlinear element tables")
            && e.contains("`reduce … --for nonlinear`")
            && !e.contains("--for acf"),
        "{e}"
    );
    let e = build(format!(
        "{sim}\n[[body]]\nname = \"arm\"\nformulation = \"nonlinear\"\nfile = {:?}\n\
         damping = {{ rayleigh = [0.0, 1e-4] }}\n",
        body_file().display().to_string()
    ));
    println!("{e}");
    assert!(
        e.contains("'arm'") && e.contains("takes no `damping`") && e.contains("remove the key"),
        "{e}"
    );
}
