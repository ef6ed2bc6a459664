//! Joint rows that become dependent during a run (docs/theory.md §14.8), through the whole
//! chain (scene text → system → run):
//!
//! * a slider-crank whose crank equals its connecting rod (r = l), crank driven at a constant
//!   ω: when the crank stands at 90° the rod lies back along it, the slider passes the crank's
//!   pivot, and the two branches x = 2r cos θ and x = 0 of the loop cross (the in-plane rows
//!   lose a rank). The slider's inertia carries it on along x = 2r cos θ;
//! * a parallelogram four-bar (crank = rocker, coupler = ground link) at its change point,
//!   where all links are collinear and the parallelogram and the anti-parallelogram branches
//!   cross;
//! * the same slider-crank with a flexible slider (the bundled hex8 block, reduced FFRF with a
//!   Craig–Bampton interface `left` on which both the wrist pin and the guide act);
//! * a slider pushed by a drive beyond the linkage's reach: a true lock-up, refused.
//!
//! The runs pass with a warning that names the suspended row and the time of the singular
//! position, the joint points follow the exact loop closure, and the energy balance holds.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use flexbody_io::scene::parse_scene;
use flexbody_runtime::run::RunResult;

fn build(text: &str, dir: &Path) -> Result<flexbody_runtime::scene::Built, String> {
    let scene = parse_scene(text, &dir.join("singular.toml")).map_err(|e| e.to_string())?;
    flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())
}

fn run(text: &str, dir: &Path) -> Result<RunResult, String> {
    let built = build(text, dir)?;
    flexbody_runtime::run::run(&built, "singular", &mut |_| {}).map_err(|e| e.to_string())
}

fn column(r: &RunResult, name: &str) -> Vec<Vec<f64>> {
    let (spec, rows) = r.recorder.outputs().find(|(s, _)| s.name == name).unwrap();
    rows.chunks(spec.columns.len())
        .map(|c| c.to_vec())
        .collect()
}

fn singular_warning(r: &RunResult) -> String {
    r.summary
        .warnings
        .iter()
        .find(|w| w.starts_with("singular position"))
        .cloned()
        .unwrap_or_else(|| panic!("no singular-position warning: {:?}", r.summary.warnings))
}

/// A rigid body of mass `m` with a small diagonal inertia, frame at `at`, centre of mass at
/// `com` (frame axes), markers `markers`.
fn rigid(name: &str, m: f64, at: [f64; 2], com: [f64; 2], markers: &str) -> String {
    format!(
        "[[body]]\nname = \"{name}\"\nformulation = \"rigid\"\nmass = {m:?}\n\
         com = [{:?}, {:?}, 0.0]\ninertia = [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]]\n\
         position = [{:?}, {:?}, 0.0]\n{markers}\n",
        com[0], com[1], at[0], at[1]
    )
}

fn joint(name: &str, kind: &str, a: &str, b: &str, extra: &str) -> String {
    format!(
        "[[joint]]\nname = \"{name}\"\nkind = \"{kind}\"\nbetween = [\"{a}\", \"{b}\"]\n{extra}\n"
    )
}

fn output(name: &str, at: &str, quantity: &str) -> String {
    format!("[[output]]\nname = \"{name}\"\nat = \"{at}\"\nquantity = \"{quantity}\"\n\n")
}

const Z: &str = "axis = [0.0, 0.0, 1.0]";

/// Crank and rod length of the slider-crank, m.
const R: f64 = 0.1;

fn header(end: f64) -> String {
    format!(
        "[simulation]\nend_time = {end:?}\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 0.9\nnewton = {{ tolerance = 1e-10 }}\n\n"
    )
}

/// The r = l slider-crank, stretched along x at t = 0, crank driven by `drive`; `slider` is
/// the slider body's text (it must have a marker reference `slider_at` at (2r, 0, 0)).
fn slider_crank(end: f64, drive: &str, slider: &str, slider_at: &str) -> String {
    let mut s = header(end);
    s += &rigid(
        "crank",
        1.0,
        [0.0, 0.0],
        [R / 2.0, 0.0],
        &format!("markers = {{ pin = [{R:?}, 0.0, 0.0] }}"),
    );
    s += &rigid(
        "rod",
        1.0,
        [R, 0.0],
        [R / 2.0, 0.0],
        &format!("markers = {{ a = [0.0, 0.0, 0.0], b = [{R:?}, 0.0, 0.0] }}"),
    );
    s += slider;
    s += &joint(
        "main",
        "revolute",
        "ground",
        "crank",
        &format!("{Z}\ndrive = {drive}"),
    );
    s += &joint("pin", "revolute", "crank:pin", "rod:a", Z);
    s += &joint("wrist", "revolute", "rod:b", slider_at, Z);
    s += &joint(
        "slide",
        "prismatic",
        "ground",
        slider_at,
        "axis = [1.0, 0.0, 0.0]",
    );
    s += &output("slider", slider_at, "position");
    s += &output("drive", "main", "drive");
    s += &output("energy", "system", "energy");
    s
}

/// Largest distance of the slider's joint point from the exact x = 2r cos θ (θ the crank's
/// driven angle), m, and the largest crank angle reached, rad.
fn slider_error(r: &RunResult) -> (f64, f64) {
    let (x, drive) = (column(r, "slider"), column(r, "drive"));
    let mut worst = 0.0f64;
    let mut turned = 0.0f64;
    for (p, d) in x.iter().zip(&drive) {
        let theta = d[0];
        turned = turned.max(theta);
        let e = ((p[0] - 2.0 * R * theta.cos()).powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
        worst = worst.max(e);
    }
    (worst, turned)
}

#[test]
fn slider_crank_with_crank_equal_to_rod_passes_the_slider_through_the_pivot() {
    let dir = tempfile::tempdir().unwrap();
    let slider = rigid("slider", 2.0, [2.0 * R, 0.0], [0.0, 0.0], "");
    let text = slider_crank(1.0, &format!("{{ velocity = {PI:?} }}"), &slider, "slider");
    let r = run(&text, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    let warning = singular_warning(&r);
    println!("{warning}");
    let (error, turned) = slider_error(&r);
    println!(
        "slider-crank r = l: crank turned {turned:.4} rad, |x − 2r cos θ| ≤ {error:.3e} m, \
         energy drift {:.3e}, rejected steps {}",
        r.summary.energy_drift, r.summary.rejected_steps
    );
    // the crank passed 90° (t = 0.5 s) and went on to 180°
    assert!((turned - PI).abs() < 1e-9, "{turned}");
    assert!(error < 1e-8, "{error}");
    // the singular position is at θ = 90°, t = 0.5 s; the named row is one of the loop's
    assert!(
        warning.contains("singular position at t ≈ 0.50"),
        "{warning}"
    );
    assert!(warning.contains("joint '"), "{warning}");
    assert!(r.summary.energy_drift < 1e-4, "{}", r.summary.energy_drift);
}

/// The parallelogram four-bar A = (0, 0), D = (1, 0), crank AB and rocker DC 0.5 m, coupler
/// BC 1 m, crank at 90°, turning at π rad/s: by a drive (`driven`), else by inertia alone from
/// consistent initial velocities, with `halvings` step halvings allowed; at t = 0.5 s all links
/// lie on the x axis. Returns the run and the largest distance of C from the parallelogram
/// branch C = D + 0.5 (cos θ, sin θ), θ = 90° + π t, m.
fn parallelogram(driven: bool, halvings: u32) -> (RunResult, f64) {
    let dir = tempfile::tempdir().unwrap();
    let mut s = header(1.0).replace(
        "rho_inf = 0.9\n",
        &format!("rho_inf = 0.9\nmax_step_halvings = {halvings}\n"),
    );
    let spin = |v: &str| {
        if driven {
            String::new()
        } else {
            format!("\n{v}")
        }
    };
    s += &rigid(
        "crank",
        1.0,
        [0.0, 0.0],
        [0.0, 0.25],
        &format!(
            "markers = {{ b = [0.0, 0.5, 0.0] }}{}",
            spin(&format!("angular_velocity = [0.0, 0.0, {PI:?}]"))
        ),
    );
    s += &rigid(
        "coupler",
        1.0,
        [0.0, 0.5],
        [0.5, 0.0],
        &format!(
            "markers = {{ b = [0.0, 0.0, 0.0], c = [1.0, 0.0, 0.0] }}{}",
            spin(&format!("velocity = [{:?}, 0.0, 0.0]", -0.5 * PI))
        ),
    );
    s += &rigid(
        "rocker",
        1.0,
        [1.0, 0.0],
        [0.0, 0.25],
        &format!(
            "markers = {{ c = [0.0, 0.5, 0.0] }}{}",
            spin(&format!("angular_velocity = [0.0, 0.0, {PI:?}]"))
        ),
    );
    let drive = if driven {
        format!("{Z}\ndrive = {{ velocity = {PI:?} }}")
    } else {
        Z.to_string()
    };
    s += &joint("A", "revolute", "ground", "crank", &drive);
    s += &joint("B", "revolute", "crank:b", "coupler:b", Z);
    s += &joint("C", "revolute", "coupler:c", "rocker:c", Z);
    s += &joint("D", "revolute", "ground", "rocker", Z);
    s += &output("C", "rocker:c", "position");
    let r = run(&s, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    let mut error = 0.0f64;
    for (k, c) in column(&r, "C").iter().enumerate() {
        let th = 0.5 * PI + PI * 1e-3 * k as f64;
        error = error.max((c[0] - 1.0 - 0.5 * th.cos()).hypot(c[1] - 0.5 * th.sin()));
    }
    (r, error)
}

#[test]
fn parallelogram_four_bar_passes_its_change_point() {
    for (driven, halvings) in [(true, 8), (false, 0)] {
        let (r, error) = parallelogram(driven, halvings);
        let warning = singular_warning(&r);
        println!("{warning}");
        println!(
            "parallelogram four-bar (driven {driven}, {halvings} halvings): |C − C_exact| ≤ \
             {error:.3e} m, energy drift {:.3e}",
            r.summary.energy_drift
        );
        // by inertia alone θ̇ = π rad/s is kept by the integrator only (the parallelogram's
        // kinetic energy does not depend on θ): measured 9.7e-7 m after the 1 s turn
        assert!(error < if driven { 1e-7 } else { 5e-6 }, "{error}");
        assert!(
            warning.contains("singular position at t ≈ 0.50"),
            "{warning}"
        );
        assert!(r.summary.energy_drift < 1e-4, "{}", r.summary.energy_drift);
    }
}

#[test]
fn slider_driven_beyond_the_linkage_reach_is_refused_as_a_lock_up() {
    // crank 0.1 m at 60°, rod 0.2 m, the slider driven outwards at 0.1 m/s: the links stretch
    // at x = 0.3 m (t ≈ 0.697 s), beyond which no configuration exists
    let dir = tempfile::tempdir().unwrap();
    let (r, l) = (0.1, 0.2);
    let a = [r * (PI / 3.0).cos(), r * (PI / 3.0).sin()];
    let x = a[0] + (l * l - a[1] * a[1]).sqrt();
    let mut s = header(1.0);
    s += &rigid(
        "crank",
        1.0,
        [0.0, 0.0],
        [a[0] / 2.0, a[1] / 2.0],
        &format!("markers = {{ pin = [{:?}, {:?}, 0.0] }}", a[0], a[1]),
    );
    s += &rigid(
        "rod",
        1.0,
        a,
        [(x - a[0]) / 2.0, -a[1] / 2.0],
        &format!(
            "markers = {{ a = [0.0, 0.0, 0.0], b = [{:?}, {:?}, 0.0] }}",
            x - a[0],
            -a[1]
        ),
    );
    s += &rigid("slider", 2.0, [x, 0.0], [0.0, 0.0], "");
    s += &joint("main", "revolute", "ground", "crank", Z);
    s += &joint("pin", "revolute", "crank:pin", "rod:a", Z);
    s += &joint("wrist", "revolute", "rod:b", "slider", Z);
    s += &joint(
        "ram",
        "prismatic",
        "ground",
        "slider",
        "axis = [1.0, 0.0, 0.0]\ndrive = { velocity = 0.1 }",
    );
    let err = match run(&s, dir.path()) {
        Ok(r) => panic!("the run went on beyond the reach: {:?}", r.summary.status),
        Err(e) => e,
    };
    println!("{err}");
    let at = (0.3 - x) / 0.1;
    let time: f64 = err
        .strip_prefix("t = ")
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no time in: {err}"));
    assert!((time - at).abs() < 2e-3, "{time} against {at}");
    assert!(
        err.contains("the mechanism locks or bifurcates at a singular position"),
        "{err}"
    );
    assert!(err.contains("joints 'ram'"), "{err}");
    assert!(
        err.contains("the drive of joint 'ram' prescribes a coordinate the other joints fix there"),
        "{err}"
    );
    assert!(err.contains("beyond the linkage's reach"), "{err}");
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn slider_crank_with_a_flexible_slider_passes_the_pivot() {
    use flexbody_reduce::interface::InterfaceKind;
    use flexbody_reduce::material::{Material, Materials};
    use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
    // the slider is the hex8 block (1 × 0.1 × 0.1 m steel, 78.5 kg) as a Craig–Bampton body on
    // its face `left` (x = 0), on which the wrist pin and the guide both act; the face centre
    // (mesh (0, 0.05, 0.05)) starts at (2r, 0, 0)
    let dir = tempfile::tempdir().unwrap();
    let body = dir.path().join("slider.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &body,
        6,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![FormulationKind::Ffrf];
    reduce(&req, &Silent).expect("reduce the hex8 block");
    let slider = format!(
        "[[body]]\nname = \"slider\"\nformulation = \"ffrf\"\nfile = \"{}\"\n\
         position = [{:?}, -0.05, -0.05]\n\n",
        body.display(),
        2.0 * R
    );
    // brought up to π rad/s smoothly in 0.2 s (the block is not struck): θ = 90° at ≈ 0.6 s
    let drive =
        format!("{{ velocity = {{ profile = \"spin-up\", value = {PI:?}, duration = 0.2 }} }}");
    let text = slider_crank(0.8, &drive, &slider, "slider:left");
    let r = run(&text, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    let (error, turned) = slider_error(&r);
    let warning = singular_warning(&r);
    println!("{warning}");
    println!(
        "flexible slider: crank turned {turned:.4} rad, |x − 2r cos θ| ≤ {error:.3e} m, energy \
         drift {:.3e}, rejected steps {}",
        r.summary.energy_drift, r.summary.rejected_steps
    );
    assert!(turned > 0.6 * PI, "{turned}");
    assert!(error < 1e-8, "{error}");
    assert!(
        warning.contains("singular position at t ≈ 0.6"),
        "{warning}"
    );
    assert!(r.summary.energy_drift < 1e-3, "{}", r.summary.energy_drift);
}
