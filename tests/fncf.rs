//! End to end, the flexible natural coordinates formulation (`fncf`, docs/theory.md §11)
//! against the reduced FFRF (`ffrf`) with the same modes of the same body file: the small
//! block `data/meshes/block_hex8.msh` (99 nodes), Craig–Bampton on the RBE2 interfaces `left`
//! (the frame) and `right`, 6 fixed-interface modes (12 columns).
//!
//! The two describe the same motion; generalized-α integrates different coordinates (Euler
//! parameters against three vectors), so the runs differ by the integrator's O(h²) error, not
//! by the model. The comparison is therefore made at a step where that error is below 1e-8 of
//! the motion, and each scene also checks that the difference shrinks as h² (the signature of
//! a discretisation difference; a modelling difference would not shrink).
//!
//! Scenes: (a) the pendulum (hinge at `left`, gravity); (b) a free tumbling body (no gravity,
//! spin about an oblique axis, initial modal coordinates); (c) a closed loop (the block as the
//! crank of an RSSR four-bar with rigid coupler and rocker, gravity). Energy with ρ∞ = 1 on (b)
//! and (c). Bad input: fncf on a body file without FFRF data. VTU frames: those of the same
//! motion in ffrf.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Craig–Bampton body file (made once per test binary).
fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let out = dir.path().join("block.h5");
            let mut req = ReduceRequest::new(
                root().join("data/meshes/block_hex8.msh"),
                &out,
                6,
                Materials::uniform(Material::preset("aluminium").expect("aluminium preset")),
            );
            req.basis = BasisChoice::CraigBampton;
            req.interfaces = vec![
                ("left".to_string(), InterfaceKind::Rbe2),
                ("right".to_string(), InterfaceKind::Rbe2),
            ];
            reduce(&req, &Silent).unwrap();
            (dir, out)
        })
        .1
}

/// Tip node of block_hex8 at (1, 0.05, 0.05) m.
const TIP: usize = 53;

/// The block as body "arm" with `formulation`, then `rest`; outputs: tip position, modal
/// coordinates, the `right` interface's orientation.
fn scene(formulation: &str, sim: &str, body: &str, rest: &str) -> String {
    format!(
        "[simulation]\n{sim}\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"arm\"\n\
         formulation = \"{formulation}\"\nfile = {file:?}\n{body}\n{rest}\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{TIP}\"\nquantity = \"position\"\n\n\
         [[output]]\nname = \"modal\"\nat = \"arm\"\nquantity = \"modal_coordinates\"\n\n\
         [[output]]\nname = \"flange\"\nat = \"arm:right\"\nquantity = \"euler_parameters\"\n",
        file = body_file().display().to_string()
    )
}

struct Run {
    outputs: Vec<(String, Vec<f64>)>,
    energy_drift: f64,
    newton_per_step: f64,
}

impl Run {
    fn output(&self, name: &str) -> &[f64] {
        &self.outputs.iter().find(|(n, _)| n == name).unwrap().1
    }
}

fn run(text: &str) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let r =
        flexbody_runtime::run::run(&built, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    Run {
        outputs: r
            .recorder
            .outputs()
            .map(|(o, rows)| (o.name.clone(), rows.to_vec()))
            .collect(),
        energy_drift: r.summary.energy_drift,
        newton_per_step: r.summary.newton_iterations as f64 / r.summary.steps as f64,
    }
}

/// Max |a(t) − b(t)| over time relative to b's range of motion max |b(t) − b(0)| (rows of
/// `width` values).
fn relative(a: &[f64], b: &[f64], width: usize) -> f64 {
    assert_eq!(a.len(), b.len());
    let (mut d, mut range) = (0.0f64, 0.0f64);
    for (x, y) in a.chunks_exact(width).zip(b.chunks_exact(width)) {
        for c in 0..width {
            d = d.max((x[c] - y[c]).abs());
            range = range.max((y[c] - b[c]).abs());
        }
    }
    d / range
}

/// Richardson's extrapolation (4 x(h/2) − x(h)) / 3 of a second-order run, row by row.
fn extrapolated(coarse: &[f64], fine: &[f64], width: usize) -> Vec<f64> {
    // the fine run has twice the rows (output every step): take every second row
    let rows: Vec<&[f64]> = fine.chunks_exact(width).step_by(2).collect();
    assert_eq!(rows.len() * width, coarse.len());
    coarse
        .chunks_exact(width)
        .zip(rows)
        .flat_map(|(c, f)| (0..width).map(move |k| (4.0 * f[k] - c[k]) / 3.0))
        .collect()
}

/// The differences of fncf from ffrf on one scene.
struct Agreement {
    /// Tip, at h/2, relative to the tip's range of motion.
    raw: f64,
    /// Ratio of the tip differences at h and h/2 (4 for a difference of O(h²)).
    ratio: f64,
    /// Tip, of the Richardson-extrapolated runs of each formulation.
    extrapolated: f64,
}

/// fncf against ffrf at steps h and h/2 of `sim(h)`; `modes` = the body's mode count.
fn compare(
    label: &str,
    sim: &dyn Fn(f64) -> String,
    h: f64,
    body: &str,
    rest: &str,
    modes: usize,
) -> Agreement {
    let go = |f: &str, h: f64| run(&scene(f, &sim(h), body, rest));
    let (nc, fc) = (go("fncf", h), go("ffrf", h));
    let (nf, ff) = (go("fncf", h / 2.0), go("ffrf", h / 2.0));
    let d_coarse = relative(nc.output("tip"), fc.output("tip"), 3);
    let raw = relative(nf.output("tip"), ff.output("tip"), 3);
    let ex_n = extrapolated(nc.output("tip"), nf.output("tip"), 3);
    let ex_f = extrapolated(fc.output("tip"), ff.output("tip"), 3);
    let extrapolated = relative(&ex_n, &ex_f, 3);
    let modal = relative(nf.output("modal"), ff.output("modal"), modes);
    let flange = relative(nf.output("flange"), ff.output("flange"), 4);
    println!(
        "{label}: tip fncf − ffrf {d_coarse:.3e} at h = {h:e} s, {raw:.3e} at h/2 (ratio {:.2}), \
         {extrapolated:.3e} extrapolated; at h/2 modal coordinates {modal:.3e} of their range, \
         flange Euler parameters {flange:.3e}; Newton/step fncf {:.2}, ffrf {:.2}; energy drift \
         fncf {:.3e}, ffrf {:.3e}",
        d_coarse / raw,
        nf.newton_per_step,
        ff.newton_per_step,
        nf.energy_drift,
        ff.energy_drift,
    );
    Agreement {
        raw,
        ratio: d_coarse / raw,
        extrapolated,
    }
}

/// The extrapolated motions agree to `extrapolated_below` and the raw difference is a
/// second-order discretisation difference (ratio ≈ 4), below `raw_below`.
fn check(label: &str, a: &Agreement, raw_below: f64, extrapolated_below: f64) {
    assert!(
        a.extrapolated < extrapolated_below,
        "{label}: extrapolated fncf − ffrf = {:.3e} of the motion (≥ {extrapolated_below:e})",
        a.extrapolated
    );
    assert!(
        (3.0..5.5).contains(&a.ratio),
        "{label}: the difference shrinks by {:.2} per halving of h (h² gives 4)",
        a.ratio
    );
    assert!(
        a.raw < raw_below,
        "{label}: fncf − ffrf = {:.3e} at h/2",
        a.raw
    );
}

#[test]
fn pendulum_equals_ffrf() {
    let sim = |h: f64| {
        format!(
            "end_time = 0.4\nstep = {h:e}\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n{NEWTON}"
        )
    };
    let rest = "[[joint]]\nname = \"hinge\"\nkind = \"revolute\"\n\
                between = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n";
    let r = compare("pendulum", &sim, 1e-4, "", rest, 12);
    check("pendulum", &r, 1e-8, 1e-8);
}

/// Spin about an oblique axis, the four lowest modes (all resolved by the steps used: an
/// unresolved mode excited at t = 0 is integrated differently by the two coordinate sets, not
/// to O(h²)) with initial modal coordinates.
const TUMBLE_BODY: &str = "angular_velocity = [2.0, 7.0, 3.0]\nmodes = 4\n\
    initial_modal_coordinates = [1e-4, -2e-4, 1e-4, 5e-5]";

/// Newton converged far below the differences compared (the default 1e-10 of the coordinate
/// scales accumulates to ~1e-7 of the motion over thousands of steps).
const NEWTON: &str = "newton = { tolerance = 1e-13 }";

/// Generalized-α integrates the spin differently in the two coordinate sets (Euler parameters
/// against three vectors whose orthonormality multipliers carry the centripetal forces): at
/// ρ∞ = 1 the difference is O(h²), at ρ∞ < 1 it shrinks more slowly. The model itself is
/// compared with RK4 (no joints here), whose error at h = 1e-5 s is far below 1e-8.
#[test]
fn tumbling_free_body_equals_ffrf() {
    let rk4 = |f: &str, h: f64| {
        let sim = format!("end_time = 0.2\nstep = {h:e}\ngravity = [0.0, 0.0, 0.0]");
        run(&scene(f, &sim, TUMBLE_BODY, "").replace("generalized-alpha", "rk4"))
    };
    let (n, f) = (rk4("fncf", 1e-5), rk4("ffrf", 1e-5));
    let tip = relative(n.output("tip"), f.output("tip"), 3);
    let modal = relative(n.output("modal"), f.output("modal"), 4);
    let flange = relative(n.output("flange"), f.output("flange"), 4);
    println!(
        "tumbling, rk4 at h = 1e-5 s: tip fncf − ffrf {tip:.3e}, modal coordinates {modal:.3e}, \
         flange Euler parameters {flange:.3e}; energy drift fncf {:.3e}, ffrf {:.3e}",
        n.energy_drift, f.energy_drift
    );
    assert!(
        tip < 1e-8 && modal < 1e-6 && flange < 1e-8,
        "rk4: {tip:.3e} {modal:.3e} {flange:.3e}"
    );
    // generalized-α at ρ∞ = 1: an O(h²) difference; each against the rk4 run
    let sim = |h: f64| {
        format!("end_time = 0.2\nstep = {h:e}\nrho_inf = 1.0\ngravity = [0.0, 0.0, 0.0]\n{NEWTON}")
    };
    let r = compare("tumbling, ρ∞ = 1", &sim, 4e-5, TUMBLE_BODY, "", 4);
    check("tumbling, ρ∞ = 1", &r, 2e-6, 5e-8);
    let ga = |f: &str| run(&scene(f, &sim(5e-5), TUMBLE_BODY, ""));
    let (gn, gf) = (ga("fncf"), ga("ffrf"));
    let every_fifth =
        |x: &[f64]| -> Vec<f64> { x.chunks_exact(3).step_by(5).flatten().copied().collect() };
    println!(
        "tumbling, generalized-α ρ∞ = 1 at h = 5e-5 s against rk4: fncf {:.3e}, ffrf {:.3e}",
        relative(gn.output("tip"), &every_fifth(n.output("tip")), 3),
        relative(gf.output("tip"), &every_fifth(f.output("tip")), 3)
    );
}

/// `initial_modal_velocities` (docs/scene-format.md): a free body at rest given ζ̇(0) starts
/// with the kinetic energy ½ ζ̇ᵀ ζ̇ of its mass-normalised modes (docs/theory.md §13.6), in
/// `ffrf` and in `fncf`, and its modal coordinates leave zero at that rate (ζ(h) = h ζ̇(0) to
/// O(h² ω²), ω h < 0.05 for the four modes at h = 1 µs).
#[test]
fn initial_modal_velocities_start_with_the_modal_kinetic_energy() {
    let rates = [0.02, -0.01, 0.015, 0.005];
    let expect = 0.5 * rates.iter().map(|z| z * z).sum::<f64>();
    let body = format!("modes = 4\ninitial_modal_velocities = {rates:?}");
    let rest = "[[output]]\nname = \"energy\"\nat = \"arm\"\nquantity = \"energy\"\n";
    let h = 1e-6;
    let sim = format!(
        "end_time = {:e}\nstep = {h:e}\nrho_inf = 1.0\ngravity = [0.0, 0.0, 0.0]",
        4.0 * h
    );
    for f in ["ffrf", "fncf"] {
        let r = run(&scene(f, &sim, &body, rest));
        // energy rows: kinetic elastic gravity springs total
        let kinetic = r.output("energy")[0];
        println!("{f}: T(0) = {kinetic:.15e} J, ½ ζ̇ᵀζ̇ = {expect:.15e} J");
        assert!(
            (kinetic - expect).abs() <= 1e-9 * expect,
            "{f}: T(0) = {kinetic:e} J, expected ½ ζ̇ᵀζ̇ = {expect:e} J"
        );
        let modal = r.output("modal");
        assert_eq!(&modal[..4], &[0.0; 4], "{f}: ζ(0) = 0");
        for (z, zd) in modal[4..8].iter().zip(rates) {
            assert!(
                (z - h * zd).abs() < 1e-2 * (h * zd).abs(),
                "{f}: ζ(h) = {z:e}, h ζ̇(0) = {:e}",
                h * zd
            );
        }
    }
}

/// RSSR four-bar: the block (crank) on a revolute z at `left`; a rigid coupler (0.5 m along y,
/// axisymmetric about its axis) with spherical joints to the block's `right` and to a rigid
/// rocker (0.6 m along x) hinged to the ground about z at (1.6, 0.55, 0.05).
const LOOP: &str = r#"
[[body]]
name = "coupler"
formulation = "rigid"
mass = 0.8
com = [0.0, 0.25, 0.0]
inertia = [[0.017, 0.0, 0.0], [0.0, 0.0004, 0.0], [0.0, 0.0, 0.017]]
position = [1.0, 0.05, 0.05]
markers = { bottom = [0.0, 0.0, 0.0], top = [0.0, 0.5, 0.0] }

[[body]]
name = "rocker"
formulation = "rigid"
mass = 1.2
com = [0.3, 0.0, 0.0]
inertia = [[0.0008, 0.0, 0.0], [0.0, 0.036, 0.0], [0.0, 0.0, 0.036]]
position = [1.0, 0.55, 0.05]
markers = { end = [0.0, 0.0, 0.0], pivot = [0.6, 0.0, 0.0] }

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[joint]]
name = "knee"
kind = "spherical"
between = ["arm:right", "coupler:bottom"]

[[joint]]
name = "elbow"
kind = "spherical"
between = ["coupler:top", "rocker:end"]

[[joint]]
name = "pivot"
kind = "revolute"
between = ["rocker:pivot", "ground"]
axis = [0.0, 0.0, 1.0]
"#;

#[test]
fn closed_loop_equals_ffrf() {
    let sim = |h: f64| {
        format!(
            "end_time = 0.3\nstep = {h:e}\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n{NEWTON}"
        )
    };
    let r = compare("four-bar from rest", &sim, 1e-4, "", LOOP, 12);
    check("four-bar from rest", &r, 1e-8, 1e-8);
    // started with a velocity the joints do not allow (projected at t = 0): at ρ∞ = 1 the
    // difference is O(h²) (the spin, as in the tumbling test)
    let spun = "angular_velocity = [0.0, 0.0, -1.0]\nmodes = 4";
    let sim1 = |h: f64| {
        format!(
            "end_time = 0.3\nstep = {h:e}\nrho_inf = 1.0\ngravity = [0.0, -9.81, 0.0]\n{NEWTON}"
        )
    };
    let r = compare("four-bar spun, ρ∞ = 1", &sim1, 2e-5, spun, LOOP, 4);
    check("four-bar spun, ρ∞ = 1", &r, 3e-8, 1e-8);
}

#[test]
fn energy_is_conserved_with_rho_inf_one() {
    for (label, sim, body, rest) in [
        (
            "tumbling",
            "end_time = 0.5\nstep = 5e-5\nrho_inf = 1.0\ngravity = [0.0, 0.0, 0.0]",
            TUMBLE_BODY,
            "",
        ),
        (
            "four-bar",
            "end_time = 0.5\nstep = 5e-5\nrho_inf = 1.0\ngravity = [0.0, -9.81, 0.0]",
            "",
            LOOP,
        ),
    ] {
        let fncf = run(&scene("fncf", sim, body, rest));
        let ffrf = run(&scene("ffrf", sim, body, rest));
        println!(
            "{label}, ρ∞ = 1: energy drift fncf {:.3e}, ffrf {:.3e}",
            fncf.energy_drift, ffrf.energy_drift
        );
        // the drift of generalized-α on a spinning body is O(h²) in either coordinate set
        assert!(
            fncf.energy_drift < 1e-4,
            "{label}: drift {:.3e}",
            fncf.energy_drift
        );
    }
}

#[test]
fn fncf_on_a_body_file_without_ffrf_data_says_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("acf.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &out,
        4,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![FormulationKind::Acf];
    reduce(&req, &Silent).unwrap();
    let text = format!(
        "[simulation]\nend_time = 0.01\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"arm\"\n\
         formulation = \"fncf\"\nfile = {:?}\n\n[[output]]\nname = \"tip\"\nat = \"arm#{TIP}\"\n\
         quantity = \"position\"\n",
        out.display().to_string()
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let err = match flexbody_runtime::scene::build(&scene) {
        Ok(_) => panic!("an fncf body without /invariants/ffrf was accepted"),
        Err(e) => e.to_string(),
    };
    println!("{err}");
    for part in [
        "scene.toml",
        "body 'arm'",
        "has no /invariants/ffrf",
        "reduce … --for ffrf",
        "\"fncf\" uses the reduced FFRF data",
    ] {
        assert!(err.contains(part), "{err:?} lacks {part:?}");
    }
}

#[test]
fn a_study_variant_switches_the_body_to_fncf() {
    let dir = tempfile::tempdir().unwrap();
    let sim = "end_time = 0.05\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let rest = "[[joint]]\nname = \"hinge\"\nkind = \"revolute\"\n\
                between = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n";
    let text = format!(
        "{}\n[study]\nreference = {{ formulation = \"ffrf\", step = 1e-4 }}\n\
         variants = [{{ formulation = \"fncf\", modes = [6, 12] }}]\n",
        scene("ffrf", sim, "", rest)
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let report =
        flexbody_runtime::study::run_study(&scene, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.variants.len(), 2);
    for (row, modes) in report.variants.iter().zip([6, 12]) {
        assert_eq!(row.formulation, "fncf");
        assert_eq!(row.modes, Some(modes));
        let figures = row.outcome.as_ref().unwrap_or_else(|e| panic!("{e}"));
        println!(
            "fncf with {modes} modes against ffrf at h/10: error {:.3e}",
            figures.error
        );
        assert!(
            figures.error > 0.0 && figures.error < 1e-3,
            "error {:.3e}",
            figures.error
        );
    }
    // the modal coordinates are recorded (fncf has them), not dropped
    assert!(report.left_out.iter().any(|l| l.name == "modal"));
}

/// The VTU frames of body "arm" written every 10th step of the swinging pendulum with
/// `formulation`: the number of `.vtu` files, the `.pvd` series' entries, the frames as the
/// writer evaluates them (point positions, global and local displacement, velocity), and the
/// largest distance of the drawn tip node from the `tip` output (node marker `arm#TIP`) \[m\].
fn vtu_frames(
    formulation: &str,
) -> (
    usize,
    usize,
    Vec<flexbody_runtime::animation::BodyFrame>,
    f64,
) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    let sim = "end_time = 0.02\nstep = 1e-4\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let rest = "[[joint]]\nname = \"hinge\"\nkind = \"revolute\"\n\
                between = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n";
    let body = "angular_velocity = [0.0, 0.0, -2.0]";
    std::fs::write(&path, scene(formulation, sim, body, rest)).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let vtu = dir.path().join("vtu");
    let mut anim = flexbody_runtime::animation::Animation::new(&scene, &built.system, &vtu, 10)
        .unwrap_or_else(|e| panic!("{e}"));
    let shape = anim.shapes()[0].clone();
    let mut frames = Vec::new();
    let result = flexbody_runtime::run::run_with(&built, "vtu", &mut |_| {}, &mut |sys, st, k| {
        if k % 10 == 0 {
            let body = &sys.bodies()[0];
            let n = body.n_coordinates();
            let f = shape
                .frame(body.as_ref(), &st.q.as_slice()[..n], &st.v.as_slice()[..n])
                .unwrap();
            frames.push(f);
        }
        anim.observe(sys, st, k)
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let files = anim.finish().unwrap_or_else(|e| panic!("{e}"));
    let pvd = std::fs::read_to_string(vtu.join("arm.pvd")).unwrap();
    let entries = pvd.matches("<DataSet").count();
    // the drawn points are the surface nodes in order of first use
    let mesh = flexbody_io::body::BodyReader::open(body_file())
        .and_then(|r| r.mesh())
        .unwrap();
    let mut order: Vec<u32> = Vec::new();
    for &n in mesh.surface.iter().flatten() {
        if !order.contains(&n) {
            order.push(n);
        }
    }
    let k = order.iter().position(|&n| n as usize == TIP).unwrap();
    let (_, tip) = result
        .recorder
        .outputs()
        .find(|(o, _)| o.name == "tip")
        .unwrap();
    let off = frames
        .iter()
        .zip(tip.chunks_exact(3).step_by(10))
        .map(|(f, t)| {
            (0..3)
                .map(|c| (f.points[k][c] - t[c]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    (files, entries, frames, off)
}

#[test]
fn vtu_frames_of_an_fncf_body_are_those_of_the_same_motion_in_ffrf() {
    let (files, entries, fncf, off) = vtu_frames("fncf");
    let (_, _, ffrf, _) = vtu_frames("ffrf");
    // 200 steps, every 10th written, step 0 included
    assert_eq!((files, entries, fncf.len()), (21, 21, 21));
    // the drawn tip node is where the node marker's `position` output puts it
    println!("drawn tip node − `tip` output: {off:.3e} m");
    assert!(off < 1e-12, "drawn tip node {off:e} m from the tip output");
    let max_abs = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let flat = |p: &[[f64; 3]]| p.iter().flatten().copied().collect::<Vec<f64>>();
    // step 0: the same initial state in both coordinates (A = A(θ₀), Ȧ = A w~)
    let (a, b) = (&fncf[0], &ffrf[0]);
    let d0 = max_abs(
        &flat(&a.points)
            .iter()
            .zip(flat(&b.points))
            .map(|(x, y)| x - y)
            .collect::<Vec<_>>(),
    );
    let v0 = max_abs(
        &a.velocity
            .iter()
            .zip(&b.velocity)
            .map(|(x, y)| x - y)
            .collect::<Vec<_>>(),
    );
    println!("step 0: points {d0:.3e} m, velocities {v0:.3e} m/s apart");
    assert!(d0 < 1e-14 && v0 < 1e-13, "step 0: {d0:e} m, {v0:e} m/s");
    // later: the integrators' O(h²) difference only, relative to the motion of the points
    let (mut travel, mut dp, mut du, mut u, mut dv, mut vmax) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let p0 = flat(&ffrf[0].points);
    for (a, b) in fncf.iter().zip(&ffrf) {
        let (pa, pb) = (flat(&a.points), flat(&b.points));
        for k in 0..pa.len() {
            travel = travel.max((pb[k] - p0[k]).abs());
            dp = dp.max((pa[k] - pb[k]).abs());
        }
        for (fa, fb) in [
            (&a.displacement, &b.displacement),
            (&a.displacement_local, &b.displacement_local),
        ] {
            for (x, y) in fa.iter().zip(fb.iter()) {
                du = du.max((x - y).abs());
                u = u.max(y.abs());
            }
        }
        for (x, y) in a.velocity.iter().zip(&b.velocity) {
            dv = dv.max((x - y).abs());
            vmax = vmax.max(y.abs());
        }
    }
    println!(
        "fncf − ffrf frames over 0.02 s: points {:.3e} of the travel {travel:.3e} m, \
         displacements {:.3e} of {u:.3e} m, velocities {:.3e} of {vmax:.3e} m/s",
        dp / travel,
        du / u,
        dv / vmax
    );
    assert!(u > 1e-9, "the elastic displacement is drawn ({u:e} m)");
    assert!(dp < 1e-7 * travel, "points {:.3e}", dp / travel);
    assert!(du < 1e-4 * u, "displacements {:.3e}", du / u);
    assert!(dv < 5e-6 * vmax, "velocities {:.3e}", dv / vmax);
}
