//! Stability, high spin: a free-free rotor spun at and above its first bending frequency, and
//! Kane's spin-up beam (a cantilever on a hub driven to Ω below and above its first clamped
//! bending frequency), with modal reduction (ffrf) and without (ffrf-full, acf).

use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::pipeline::{
    reduce, BasisChoice, FormulationKind, ReduceOutcome, ReduceRequest, Silent,
};

use crate::support_b::{frequencies, limitation, reduce_to, row, steel, try_simulate, Sim};

const GROUP: &str = "spin";
/// Tip node of block_hex8 at (1, 0.05, 0.05) m.
const TIP: usize = 53;

fn block() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/meshes/block_hex8.msh")
}

/// Amplitude of the lateral (y, z) tip vibration about its mean over samples `a..b`.
fn amplitude(u: &[Vec<f64>], a: usize, b: usize) -> f64 {
    let s = &u[a..b];
    let n = s.len() as f64;
    let mean = [1, 2].map(|c| s.iter().map(|x| x[c]).sum::<f64>() / n);
    s.iter()
        .map(|x| ((x[1] - mean[0]).powi(2) + (x[2] - mean[1]).powi(2)).sqrt())
        .fold(0.0, f64::max)
}

/// The block (steel, 1 × 0.1 × 0.1 m, free) spun about its long axis x at `ratio` × its first
/// free-free bending frequency, knocked sideways at the tip by a 0.2 ms pulse, 15 bending periods
/// with ρ∞ = 1: the lateral vibration must not grow and the energy after the pulse must stay.
#[test]
#[ignore = "long: `make stability`"]
fn free_free_rotor_at_and_above_its_first_bending_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rotor.h5");
    let o = reduce_to(&block(), &file, 12, steel(), |r| {
        r.uses = vec![
            FormulationKind::Ffrf,
            FormulationKind::Acf,
            FormulationKind::FfrfFull,
        ]
    });
    let w1 = 2.0 * PI * frequencies(&o)[0];
    let mut lines = Vec::new();
    let mut all_ok = true;
    for ratio in [1.0, 1.5] {
        let omega = ratio * w1;
        let h = 0.02 / omega;
        let periods = 15.0;
        let end = periods * 2.0 * PI / w1;
        let pulse = 2e-4;
        for f in ["ffrf", "ffrf-full", "acf"] {
            let text = format!(
                "[simulation]\nend_time = {end:e}\nstep = {h:e}\nintegrator = \"generalized-alpha\"\n\
                 rho_inf = 1.0\nnewton = {{ tolerance = 1e-11 }}\n\n\
                 [[body]]\nname = \"rotor\"\nformulation = \"{f}\"\nfile = {:?}\n\
                 angular_velocity = [{omega:e}, 0.0, 0.0]\n\n\
                 [[force]]\nname = \"knock\"\nkind = \"point\"\nat = \"rotor#{TIP}\"\n\
                 table = [[0.0, 0.0, 2000.0, 0.0], [{pulse:e}, 0.0, 2000.0, 0.0], [{:e}, 0.0, 0.0, 0.0]]\n\n\
                 [[output]]\nname = \"u\"\nat = \"rotor#{TIP}\"\nquantity = \"displacement_local\"\n\n\
                 [[output]]\nname = \"e\"\nat = \"system\"\nquantity = \"energy\"\n",
                file.display().to_string(),
                pulse + h
            );
            match try_simulate(dir.path(), &text) {
                Ok(sim) => {
                    let (growth, drift) = rotor_figures(&sim, pulse + 2.0 * h);
                    let ok = growth < 1.5 && drift < 4e-4;
                    all_ok &= ok;
                    lines.push(format!(
                        "{f} at {ratio} ω₁: growth {growth:.2}, energy drift {drift:.1e} ({:.2} its/step)",
                        sim.newton_per_step()
                    ));
                }
                Err(e) => {
                    all_ok = false;
                    lines.push(format!("{f} at {ratio} ω₁: run failed: {e}"));
                }
            }
        }
    }
    row(
        "spin-rotor-free-free",
        GROUP,
        "long",
        &format!(
            "block_hex8 rotor (ω₁ = {w1:.0} rad/s free-free bending) spun about its axis at 1.0 and \
             1.5 ω₁, 0.2 ms lateral tip pulse, 15 periods, h = 0.02/Ω, ρ∞ = 1; ffrf (12 modes), ffrf-full, acf"
        ),
        lines.join("; "),
        "vibration amplitude growth (last third / first third) < 1.5, energy drift after the pulse < (Ω h)² = 4e-4 (the O(h²) energy error of ρ∞ = 1 at h = 0.02/Ω)",
        all_ok,
        "An axisymmetric rotor is gyroscopically stable above its bending frequency (in the rotating \
         frame the modes split into ω₁ ± Ω); the centrifugal softening of linear FFRF does not make \
         it diverge.",
    );
    assert!(all_ok, "rotor: {lines:?}");
}

/// (growth of the lateral vibration, energy drift) after time `t0`.
fn rotor_figures(sim: &Sim, t0: f64) -> (f64, f64) {
    let start = sim.times.iter().position(|&t| t >= t0).unwrap_or(0);
    let n = sim.times.len();
    let third = (n - start) / 3;
    let u = sim.get("u");
    let growth = amplitude(u, n - third, n) / amplitude(u, start, start + third);
    let e = sim.get("e");
    let e0 = e[start][4];
    let drift = e[start..]
        .iter()
        .map(|x| (x[4] - e0).abs())
        .fold(0.0, f64::max)
        / e0.abs();
    (growth, drift)
}

/// Prescribed spin-up speed at t.
fn spin_up_speed(t: f64, omega: f64, period: f64) -> f64 {
    if t < period {
        omega / period * (t - period / (2.0 * PI) * (2.0 * PI * t / period).sin())
    } else {
        omega
    }
}

/// Tip deflection in the hub frame (lateral, in the plane of rotation) over time, relative to
/// the initial one, and the largest hub-speed error relative to Ω.
fn kane_figures(sim: &Sim, omega: f64, period: f64) -> (Vec<f64>, f64) {
    let (p, r, w) = (
        sim.get("tip"),
        sim.get("hub_rotation"),
        sim.get("hub_speed"),
    );
    let local_y = |k: usize| {
        // p_hub = Rᵀ p, R row-major
        let (p, r) = (&p[k], &r[k]);
        r[1] * p[0] + r[4] * p[1] + r[7] * p[2]
    };
    let y0 = local_y(0);
    let defl = (0..p.len()).map(|k| local_y(k) - y0).collect();
    let speed = sim
        .times
        .iter()
        .zip(w)
        .map(|(&t, w)| (w[2] - spin_up_speed(t, omega, period)).abs())
        .fold(0.0, f64::max)
        / omega;
    (defl, speed)
}

/// Kane's spin-up load case: the hub driven to `omega` over `period`, run to 1.5 periods.
struct SpinUp {
    /// Final hub speed Ω, rad/s.
    omega: f64,
    /// Spin-up time T, s.
    period: f64,
    /// Time step, s.
    step: f64,
    /// Hub inertia about the axle, kg·m².
    j_hub: f64,
}

impl SpinUp {
    /// The scene: the rigid hub on a revolute joint driven by Kane's spin-up profile
    /// (`drive = { velocity = { profile = "spin-up", ... } }`), the beam `file` of formulation
    /// `f` welded to it at `left`, tip and hub outputs.
    /// `extra`: lines added to the beam's body table.
    fn scene_with(&self, file: &Path, f: &str, extra: &str) -> String {
        let (omega, period, h, j_hub) = (self.omega, self.period, self.step, self.j_hub);
        let end = 1.5 * period;
        // the full-order reference of this case: Buckens frame, averaged clamp (ffrf-full's own
        // default is now the basis's model: the clamp frame and a rigid clamp); lines given in
        // `extra` choose the ffrf-full model themselves
        let model = if f == "ffrf-full" && extra.is_empty() {
            "frame = \"buckens\"\nrbe2 = \"averaged\"\n".to_string()
        } else {
            extra.to_string()
        };
        format!(
            "[simulation]\nend_time = {end:e}\nstep = {h:e}\nintegrator = \"generalized-alpha\"\n\
             rho_inf = 0.9\n\n\
             [[body]]\nname = \"hub\"\nformulation = \"rigid\"\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\n\
             inertia = [[{j_hub:e}, 0.0, 0.0], [0.0, {j_hub:e}, 0.0], [0.0, 0.0, {j_hub:e}]]\n\n\
             [[body]]\nname = \"beam\"\nformulation = \"{f}\"\nfile = {:?}\nposition = [0.0, -0.05, -0.05]\n{model}\n\
             [[joint]]\nname = \"axle\"\nkind = \"revolute\"\nbetween = [\"ground\", \"hub\"]\naxis = [0.0, 0.0, 1.0]\n\
             drive = {{ velocity = {{ profile = \"spin-up\", value = {omega:e}, duration = {period:e} }} }}\n\n\
             [[joint]]\nname = \"clamp\"\nkind = \"fixed\"\nbetween = [\"hub\", \"beam:left\"]\n\n\
             [[output]]\nname = \"tip\"\nat = \"beam#{TIP}\"\nquantity = \"position\"\n\n\
             [[output]]\nname = \"hub_rotation\"\nat = \"hub\"\nquantity = \"rotation\"\n\n\
             [[output]]\nname = \"hub_speed\"\nat = \"hub\"\nquantity = \"angular_velocity\"\n",
            file.display().to_string(),
        )
    }

    /// Runs [`SpinUp::scene_with`] (no extra lines) in `dir`; the error text of the stage that failed.
    fn run(&self, dir: &Path, file: &Path, f: &str) -> Result<KaneRun, String> {
        self.run_with(dir, file, f, "")
    }

    /// [`SpinUp::run`] with the lines `extra` in the beam's body table.
    fn run_with(&self, dir: &Path, file: &Path, f: &str, extra: &str) -> Result<KaneRun, String> {
        let sim = try_simulate(dir, &self.scene_with(file, f, extra))?;
        let (deflection, speed_error) = kane_figures(&sim, self.omega, self.period);
        Ok(KaneRun {
            deflection,
            speed_error,
            newton: sim.newton_per_step(),
            us_per_step: 1e6 * sim.summary.wall_time_s / sim.summary.steps.max(1) as f64,
        })
    }
}

/// What one spin-up run measured.
#[derive(Clone)]
struct KaneRun {
    /// In-plane tip deflection in the hub frame at every output time, m.
    deflection: Vec<f64>,
    /// Largest hub-speed error over the run, relative to Ω.
    speed_error: f64,
    /// Newton iterations per step.
    newton: f64,
    /// Wall time per step of the whole run (outputs included), µs.
    us_per_step: f64,
}

impl KaneRun {
    /// Largest |δ|, m.
    fn peak(&self) -> f64 {
        self.deflection.iter().fold(0.0f64, |m, d| m.max(d.abs()))
    }

    /// max_t |δ(t) − δ_ref(t)| relative to the reference's peak |δ| (NaN if the output times
    /// differ).
    fn off(&self, reference: &KaneRun) -> f64 {
        if self.deflection.len() != reference.deflection.len() {
            return f64::NAN;
        }
        self.deflection
            .iter()
            .zip(&reference.deflection)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / reference.peak()
    }

    /// The run's figures for the measured text.
    fn describe(&self, label: &str) -> String {
        format!(
            "{label}: peak |δ| {:.2e} m, δ(1.5T) {:+.2e} m, hub speed error {:.1e} Ω ({:.2} its/step)",
            self.peak(),
            self.deflection.last().copied().unwrap_or(f64::NAN),
            self.speed_error,
            self.newton
        )
    }
}

/// A Craig–Bampton basis of the cantilever with the clamp `left` as its only interface.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CbBasis {
    /// Fixed-interface normal modes.
    modes: usize,
    /// Coupling of the clamp face: RBE2 (rigid face) or RBE3 (averaged, as the interface marker
    /// of ffrf-full and acf).
    clamp: InterfaceKind,
    /// Keep the clamp's six static modes (Buckens frame, as ffrf-full) instead of leaving them
    /// out (frame attached to the clamp).
    keep_all_static: bool,
}

impl CbBasis {
    /// The basis of the original case and of `spin-kane-above`: 8 modes, RBE2 clamp, frame on it.
    const DEFAULT_8: CbBasis = CbBasis {
        modes: 8,
        clamp: InterfaceKind::Rbe2,
        keep_all_static: false,
    };

    /// Reduces the block into `out` with this basis for `uses`; the reduction's error text.
    fn reduce(&self, out: &Path, uses: Vec<FormulationKind>) -> Result<ReduceOutcome, String> {
        self.reduce_with(out, uses, false)
    }

    /// [`CbBasis::reduce`], with the unit-case geometric stiffness (`--geometric-stiffness`,
    /// docs/theory.md §13.11) if `geometric`.
    fn reduce_with(
        &self,
        out: &Path,
        uses: Vec<FormulationKind>,
        geometric: bool,
    ) -> Result<ReduceOutcome, String> {
        let mut req = ReduceRequest::new(block(), out, self.modes, steel());
        req.basis = BasisChoice::CraigBampton;
        req.interfaces = vec![("left".to_string(), self.clamp)];
        req.keep_all_static = self.keep_all_static;
        req.geometric_stiffness = geometric;
        req.uses = uses;
        reduce(&req, &Silent).map_err(|e| e.to_string())
    }
}

/// Families of Craig–Bampton bases swept below ω₁: (label, clamp coupling, keep the clamp's
/// static modes, fixed-interface mode counts).
const SWEEP: [(&str, InterfaceKind, bool, &[usize]); 3] = [
    (
        "CB with RBE2 clamp, frame on the clamp (default)",
        InterfaceKind::Rbe2,
        false,
        &[8, 16, 32, 64, 128],
    ),
    (
        "CB + clamp static modes, RBE2 clamp (Buckens frame)",
        InterfaceKind::Rbe2,
        true,
        &[8, 32],
    ),
    (
        "CB + clamp static modes, RBE3 clamp (Buckens frame and averaged clamp, as ffrf-full)",
        InterfaceKind::Rbe3,
        true,
        &[8, 16, 32, 64],
    ),
];

/// The basis the verdict is taken on (chosen from the sweep): 16 fixed-interface modes plus the
/// clamp's static modes, RBE3 clamp.
const VERDICT_BASIS: CbBasis = CbBasis {
    modes: 16,
    clamp: InterfaceKind::Rbe3,
    keep_all_static: true,
};

/// The basis whose axial modes are listed in the measured text.
const AXIAL_LISTED: CbBasis = CbBasis {
    modes: 32,
    clamp: InterfaceKind::Rbe2,
    keep_all_static: false,
};

/// 1-based numbers of the basis columns whose axial (x) share of Σψ² exceeds one half.
fn axial_modes(o: &ReduceOutcome) -> Vec<usize> {
    let Some(basis) = o.basis.as_ref() else {
        return Vec::new();
    };
    let psi = &basis.vectors;
    (0..psi.ncols())
        .filter(|&c| {
            let (mut axial, mut all) = (0.0, 0.0);
            for r in 0..psi.nrows() {
                let v = psi[(r, c)] * psi[(r, c)];
                all += v;
                if r % 3 == 0 {
                    axial += v;
                }
            }
            axial > 0.5 * all
        })
        .map(|c| c + 1)
        .collect()
}

/// One basis of the sweep: reduced, run with `spin` as ffrf and compared with `reference`;
/// the disagreement (max |Δδ| / peak) and the basis' axial mode numbers, or what failed.
fn sweep_one(
    dir: &Path,
    spin: &SpinUp,
    reference: &KaneRun,
    b: CbBasis,
) -> Result<(f64, Vec<usize>), String> {
    let file = dir.join(format!(
        "cb-{}-{:?}-{}.h5",
        b.modes, b.clamp, b.keep_all_static
    ));
    let o = b
        .reduce(&file, vec![FormulationKind::Ffrf])
        .map_err(|e| format!("reduce failed: {e}"))?;
    let run = spin
        .run(dir, &file, "ffrf")
        .map_err(|e| format!("run failed: {}", e.lines().next().unwrap_or("")))?;
    Ok((run.off(reference), axial_modes(&o)))
}

/// First clamped bending frequency ω₁ of the block (rad/s), from a 2-mode clamped reduction in
/// `dir`.
fn clamped_first_frequency(dir: &Path) -> f64 {
    let clamped = reduce_to(&block(), &dir.join("clamped.h5"), 2, steel(), |r| {
        r.fix = Some("left".into())
    });
    2.0 * PI * frequencies(&clamped)[0]
}

/// Kane's load case at `ratio` × ω₁ (`w1`, rad/s) for a beam of `mass` (kg): T = 57/ω₁,
/// h = min(0.02/Ω, 0.05/ω₁), hub inertia 1e4 × the beam's about the axle.
fn kane_case(w1: f64, mass: f64, ratio: f64) -> SpinUp {
    let j_beam = mass * (1.0 / 3.0 + 0.01 / 12.0);
    SpinUp {
        omega: ratio * w1,
        period: 57.0 / w1,
        step: (0.02 / (ratio * w1)).min(0.05 / w1),
        j_hub: 1e4 * j_beam,
    }
}

/// Folder and body file of the geometrically nonlinear reference (block_hex8, steel, clamp
/// `left`, `--for nonlinear`, docs/theory.md §10.2), reduced once per test binary.
fn reference_body() -> &'static (tempfile::TempDir, PathBuf) {
    static BODY: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    BODY.get_or_init(|| {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let file = dir.path().join("nonlinear.h5");
        // a full-order file stores no mode basis, so no --basis cb (reduce refuses it); the
        // interface only names the clamp face for the scene's markers
        let mut req = ReduceRequest::new(block(), &file, 8, steel());
        req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
        req.uses = vec![FormulationKind::Nonlinear];
        reduce(&req, &Silent).unwrap_or_else(|e| panic!("reducing the nonlinear reference: {e}"));
        (dir, file)
    })
}

/// Kane's spin-up `spin` of the nonlinear reference: run once per load case per test binary
/// (both Kane cases compare with it; a run costs several times acf's) and reused.
fn nonlinear_reference(spin: &SpinUp) -> Result<KaneRun, String> {
    static RUNS: OnceLock<Mutex<HashMap<String, Result<KaneRun, String>>>> = OnceLock::new();
    let mut runs = RUNS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    let key = format!(
        "{:e} {:e} {:e} {:e}",
        spin.omega, spin.period, spin.step, spin.j_hub
    );
    if let Some(r) = runs.get(&key) {
        return r.clone();
    }
    let (dir, file) = reference_body();
    let r = spin.run(dir.path(), file, "nonlinear");
    runs.insert(key, r.clone());
    r
}

/// The first line of a run's error, or for a Newton failure only where it happened
/// (`Newton fails at t = … s`).
fn failure(e: &str) -> String {
    let line = e.lines().next().unwrap_or("");
    match line.find("t = ").and_then(|i| {
        let rest = &line[i + 4..];
        rest.find(" s:").map(|j| &rest[..j])
    }) {
        Some(t) if line.contains("Newton did not converge") => {
            format!("diverged (Newton fails at t = {t} s)")
        }
        _ => format!("run failed ({line})"),
    }
}

/// The runs of one speed: the formulation name and its run (failed runs left out) and the
/// measured texts of all of them.
struct SpeedRuns {
    runs: Vec<(&'static str, KaneRun)>,
    texts: Vec<String>,
}

impl SpeedRuns {
    /// The run of formulation `f`, if it ran.
    fn find(&self, f: &str) -> Option<&KaneRun> {
        self.runs.iter().find(|(g, _)| *g == f).map(|(_, r)| r)
    }

    /// `a`'s disagreement with `b` (NaN if either did not run).
    fn off(&self, a: &str, b: &str) -> f64 {
        match (self.find(a), self.find(b)) {
            (Some(a), Some(b)) => a.off(b),
            _ => f64::NAN,
        }
    }
}

/// ffrf (the 8-mode default basis in `file`), ffrf-full, acf and the nonlinear reference at
/// `spin`; `ffrf_label` names the ffrf run in the texts.
fn run_speed(dir: &Path, file: &Path, spin: &SpinUp, ffrf_label: &str) -> SpeedRuns {
    let mut out = SpeedRuns {
        runs: Vec::new(),
        texts: Vec::new(),
    };
    for f in ["ffrf", "ffrf-full", "acf", "nonlinear"] {
        let label = if f == "ffrf" { ffrf_label } else { f };
        let run = if f == "nonlinear" {
            nonlinear_reference(spin)
        } else {
            spin.run(dir, file, f)
        };
        match run {
            Ok(run) => {
                out.texts.push(run.describe(label));
                out.runs.push((f, run));
            }
            Err(e) => out.texts.push(format!(
                "{label}: run failed ({})",
                e.lines().next().unwrap_or("")
            )),
        }
    }
    out
}

/// What the sweep of [`SWEEP`] below ω₁ measured.
struct Sweep {
    /// The [`VERDICT_BASIS`] against ffrf-full.
    agree: f64,
    /// The [`VERDICT_BASIS`] against the nonlinear reference.
    agree_nonlinear: f64,
    /// One text per family of [`SWEEP`].
    families: Vec<String>,
    /// Axial modes of [`AXIAL_LISTED`].
    axial: String,
}

/// The reduced ffrf over the bases of [`SWEEP`] at `spin` against `full` (and the verdict
/// basis against `nonlinear`).
fn sweep_below(dir: &Path, spin: &SpinUp, full: &KaneRun, nonlinear: Option<&KaneRun>) -> Sweep {
    let mut out = Sweep {
        agree: f64::NAN,
        agree_nonlinear: f64::NAN,
        families: Vec::new(),
        axial: String::from("not measured"),
    };
    for (label, clamp, keep_all_static, sizes) in SWEEP {
        let mut figures = Vec::new();
        for &modes in sizes {
            let b = CbBasis {
                modes,
                clamp,
                keep_all_static,
            };
            match sweep_one(dir, spin, full, b) {
                Ok((off, ax)) => {
                    if b == AXIAL_LISTED {
                        out.axial = format!("{ax:?}");
                    }
                    figures.push(format!("{modes} modes {off:.1e}"));
                    if b == VERDICT_BASIS {
                        out.agree = off;
                    }
                }
                Err(e) => figures.push(format!("{modes} modes: {e}")),
            }
        }
        out.families
            .push(format!("{label}: {}", figures.join(", ")));
    }
    if let Some(nl) = nonlinear {
        let file = dir.join(format!(
            "cb-{}-{:?}-{}.h5",
            VERDICT_BASIS.modes, VERDICT_BASIS.clamp, VERDICT_BASIS.keep_all_static
        ));
        if let Ok(run) = spin.run(dir, &file, "ffrf") {
            out.agree_nonlinear = run.off(nl);
        }
    }
    out
}

/// Kane's spin-up beam on block_hex8: a cantilever welded to a rigid hub (2.6e5 kg·m², 1e4 × the
/// beam's) on a revolute joint whose drive prescribes Kane's speed profile, with
/// T = 57/ω₁ (Kane's ω₁T) to Ω = 0.5 ω₁ and 1.5 ω₁, 1.5 T; ffrf (Craig–Bampton), ffrf-full, acf
/// and the geometrically nonlinear reference (`nonlinear`, docs/theory.md §10.2). Below ω₁ the
/// reduced ffrf is swept over basis size, clamp coupling and frame, and must agree with
/// ffrf-full with the basis of [`VERDICT_BASIS`], and ffrf-full and acf with `nonlinear`; above
/// ω₁ the 8-mode default basis diverges and ffrf-full and acf, bounded, miss the stiffening
/// (documented limitation; the stiffened ffrf is `spin-kane-stiffened`).
#[test]
#[ignore = "long: `make stability`"]
fn kane_spin_up_beam_with_and_without_modal_reduction() {
    let dir = tempfile::tempdir().unwrap();
    let w1 = clamped_first_frequency(dir.path());
    let file = dir.path().join("beam.h5");
    let o = CbBasis::DEFAULT_8
        .reduce(
            &file,
            vec![
                FormulationKind::Ffrf,
                FormulationKind::Acf,
                FormulationKind::FfrfFull,
            ],
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let spin = |ratio: f64| kane_case(w1, o.mass, ratio);
    // the above-ω₁ row keeps its original labels
    let below = run_speed(dir.path(), &file, &spin(0.5), "ffrf (CB, 8 modes)");
    let above = run_speed(dir.path(), &file, &spin(1.5), "ffrf");
    let sweep = match below.find("ffrf-full") {
        Some(full) => sweep_below(dir.path(), &spin(0.5), full, below.find("nonlinear")),
        None => Sweep {
            agree: f64::NAN,
            agree_nonlinear: f64::NAN,
            families: Vec::new(),
            axial: String::from("not measured"),
        },
    };
    let agree_acf = below.off("acf", "ffrf-full");
    let vs_nl = |r: &SpeedRuns, f: &str| r.off(f, "nonlinear");
    let below_nl = [
        ("ffrf-full", vs_nl(&below, "ffrf-full")),
        ("acf", vs_nl(&below, "acf")),
        (
            "ffrf (CB, 8 modes, frame on the clamp)",
            vs_nl(&below, "ffrf"),
        ),
        ("ffrf (verdict basis)", sweep.agree_nonlinear),
    ];
    let ok = below.runs.len() == 4
        && sweep.agree < 0.05
        && agree_acf < 0.05
        && below_nl[0].1 < 0.05
        && below_nl[1].1 < 0.05;
    let list = |v: &[(&str, f64)]| {
        v.iter()
            .map(|(l, x)| format!("{l} {x:.1e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    row(
        "spin-kane-below",
        GROUP,
        "long",
        &format!(
            "Kane's spin-up of the block_hex8 cantilever (ω₁ = {w1:.0} rad/s clamped) on a driven \
             hub to Ω = 0.5 ω₁, T = 57/ω₁, 1.5 T; ffrf-full, acf, the geometrically nonlinear \
             reference (`nonlinear`, total-Lagrangian SVK on the same mesh) and ffrf with \
             Craig–Bampton bases of 8 to 128 fixed-interface modes; verdict on ffrf with {} \
             fixed-interface modes + the clamp's 6 static modes, RBE3 clamp (Buckens frame and \
             averaged clamp, as ffrf-full); disagreement = max_t |δ − δ_ref| / peak |δ_ref|",
            VERDICT_BASIS.modes
        ),
        format!(
            "{}; ffrf vs ffrf-full — {}; acf vs ffrf-full {agree_acf:.1e}; against nonlinear: \
             {}; axial modes (x share of Σψ² > ½) of the default 32-mode basis: {}",
            below.texts.join("; "),
            sweep.families.join("; "),
            list(&below_nl),
            sweep.axial
        ),
        "all four run; ffrf (verdict basis) and acf differ from ffrf-full, and ffrf-full and acf \
         from nonlinear, < 5 % of the peak deflection",
        ok,
        &below_note(),
    );
    let above_nl = [
        ("ffrf-full", vs_nl(&above, "ffrf-full")),
        ("acf", vs_nl(&above, "acf")),
    ];
    limitation(
        "spin-kane-above",
        GROUP,
        "long",
        &format!(
            "the same spin-up to Ω = 1.5 ω₁ (ω₁ = {w1:.0} rad/s), ffrf (CB, 8 modes), ffrf-full, \
             acf, against the nonlinear reference"
        ),
        format!(
            "{}; against nonlinear: {}",
            above.texts.join("; "),
            list(&above_nl)
        ),
        "reported",
        ABOVE_NOTE,
    );
    assert!(
        ok,
        "Kane below ω₁: {:?}; ffrf ({} modes + clamp static, RBE3) vs ffrf-full {:e}, acf vs \
         ffrf-full {agree_acf:e}; vs nonlinear {below_nl:?}; {:?}",
        below.texts, VERDICT_BASIS.modes, sweep.agree, sweep.families
    );
}

/// The note of `spin-kane-below`.
fn below_note() -> String {
    format!(
        "Prescribed speed: the hub's revolute joint is driven, drive = {{ velocity = {{ \
         profile = \"spin-up\", value = Ω, duration = T }} }} (Kane's ω(t), \
         docs/theory.md §14.4; before the driven joint existed, a hub of 1e4 × the beam's inertia was driven by \
         the torque table (J_hub + J_beam) α(t), hub speed error 1.9e-5 Ω); the hub-speed error \
         left is that of the index-3 velocities. The default basis (the clamp's static modes \
         left out, so the frame is attached to the RBE2 clamp) is off by the same figure at \
         every size swept (and, in a one-off run, with all 270 fixed-interface modes, the \
         complete basis of the clamped mesh) and holds axial modes (listed): not a truncation \
         error. It is the frame dependence of linear-strain FFRF: ffrf-full (and acf's best-fit \
         frame) use the Buckens frame, in which the beam's mean rotation is exact rigid-body \
         kinematics, so part of the centrifugal loading acts through the rotated frame; in the \
         clamp-attached frame all of the deflection is linear elastic and only the centrifugal \
         softening acts (larger peak). Keeping the clamp's static modes (Buckens frame) leaves a \
         smaller disagreement, again independent of the mode count: the RBE2 clamp keeps the \
         clamp face rigid, whereas the interface marker of ffrf-full averages the face \
         (RBE3-like). With both matched (RBE3 clamp + static modes) the reduced ffrf converges to \
         ffrf-full as modes are added; the verdict basis has {} fixed-interface modes. Against \
         the geometrically nonlinear reference (same mesh, same clamp marker), the Buckens-frame \
         linear formulations are the closer ones below ω₁ (listed: a few per cent, the \
         centrifugal stiffening they lack), the clamp-attached default basis the farthest; with \
         the centrifugal geometric stiffness the clamp-attached basis comes closer still \
         (spin-kane-stiffened, docs/theory.md §18.15).",
        VERDICT_BASIS.modes
    )
}

/// The note of `spin-kane-above`.
const ABOVE_NOTE: &str = "Linear strain has no geometric (centrifugal) stiffening \
     (docs/theory.md §18.2). In the clamp-attached frame of the default Craig–Bampton basis \
     (ffrf, 8 modes) all of the deflection is linear elastic, the centrifugal softening −Ω²M \
     exceeds the bending stiffness above the first clamped bending frequency, and the tip \
     deflection grows without bound (measured: with the drive holding the hub at Kane's speed, \
     Newton fails on the growing deflection at t ≈ 0.083 s, listed as the failed run; with the \
     former torque-driven hub the deflection reached 1.1e2 m). ffrf-full and acf, whose Buckens \
     / best-fit frame carries the beam's mean rotation as exact rigid-body kinematics, stay \
     bounded, but against the geometrically nonlinear reference (total-Lagrangian SVK on the \
     same mesh, which has the stiffening through its exact strain) they are off by the figures \
     listed: bounded is not right above ω₁. The reduced ffrf with the centrifugal geometric \
     stiffness (`geometric_stiffness = true`) matches the nonlinear reference to a few per cent \
     there: spin-kane-stiffened, docs/theory.md §18.15.";

/// A stiffened variant of the Kane case: label, basis, the scene's `geometric_stiffness` value
/// and the speeds (× ω₁) it is run at.
type Stiffened = (&'static str, CbBasis, &'static str, &'static [f64]);

/// The stiffened variants compared with the nonlinear reference; the first is the verdict's
/// (the 8-mode default basis, frame on the RBE2 clamp), the fourth the clamp as the nonlinear
/// body's marker (RBE3, frame on it), which the verdict also bounds.
const STIFFENED: [Stiffened; 8] = [
    (
        "CB 8 modes, RBE2 clamp, frame on the clamp",
        CbBasis::DEFAULT_8,
        "true",
        &[0.5, 1.5],
    ),
    (
        "CB 8 modes, RBE2 clamp, frame on the clamp",
        CbBasis::DEFAULT_8,
        "\"all\"",
        &[1.5],
    ),
    (
        "CB 32 modes, RBE2 clamp, frame on the clamp",
        CbBasis {
            modes: 32,
            clamp: InterfaceKind::Rbe2,
            keep_all_static: false,
        },
        "true",
        &[1.5],
    ),
    (
        "CB 8 modes, RBE3 clamp, frame on the clamp",
        CbBasis {
            modes: 8,
            clamp: InterfaceKind::Rbe3,
            keep_all_static: false,
        },
        "true",
        &[0.5, 1.5],
    ),
    (
        "CB 8 modes + clamp static modes, RBE2 clamp (Buckens frame)",
        CbBasis {
            modes: 8,
            clamp: InterfaceKind::Rbe2,
            keep_all_static: true,
        },
        "true",
        &[1.5],
    ),
    (
        "CB 8 modes + clamp static modes, RBE2 clamp (Buckens frame)",
        CbBasis {
            modes: 8,
            clamp: InterfaceKind::Rbe2,
            keep_all_static: true,
        },
        "\"all\"",
        &[1.5],
    ),
    (
        "CB 16 modes + clamp static modes, RBE3 clamp (Buckens frame)",
        VERDICT_BASIS,
        "true",
        &[1.5],
    ),
    (
        "CB 16 modes + clamp static modes, RBE3 clamp (Buckens frame)",
        VERDICT_BASIS,
        "\"all\"",
        &[0.5, 1.5],
    ),
];

/// Body files of `bases`, each reduced once with `--geometric-stiffness` into `dir`, and the
/// beam's mass (kg).
fn stiffened_files(
    dir: &Path,
    bases: impl Iterator<Item = CbBasis>,
) -> (Vec<(CbBasis, PathBuf)>, f64) {
    let mut files: Vec<(CbBasis, PathBuf)> = Vec::new();
    let mut mass = f64::NAN;
    for b in bases {
        if files.iter().any(|(c, _)| *c == b) {
            continue;
        }
        let file = dir.join(format!(
            "geo-{}-{:?}-{}.h5",
            b.modes, b.clamp, b.keep_all_static
        ));
        let o = b
            .reduce_with(&file, vec![FormulationKind::Ffrf], true)
            .unwrap_or_else(|e| panic!("{e}"));
        mass = o.mass;
        files.push((b, file));
    }
    (files, mass)
}

/// Every variant of [`STIFFENED`] at its speeds against the nonlinear reference of `spin`:
/// per variant its text and its disagreement at each speed (NaN where a run failed).
fn stiffened_sweep(
    dir: &Path,
    files: &[(CbBasis, PathBuf)],
    spin: impl Fn(f64) -> SpinUp,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for (label, basis, key, ratios) in STIFFENED {
        let file = &files.iter().find(|(b, _)| *b == basis).expect("reduced").1;
        let mut figures = Vec::new();
        let mut offs = Vec::new();
        for &ratio in ratios {
            let s = spin(ratio);
            let reference = nonlinear_reference(&s);
            let run = s.run_with(dir, file, "ffrf", &format!("geometric_stiffness = {key}\n"));
            let (text, off) = match (run, reference) {
                (Ok(run), Ok(nl)) => {
                    let off = run.off(&nl);
                    (format!("{ratio} ω₁ {off:.1e}"), off)
                }
                (Err(e), _) => (format!("{ratio} ω₁ {}", failure(&e)), f64::NAN),
                (_, Err(e)) => (format!("{ratio} ω₁ nonlinear {}", failure(&e)), f64::NAN),
            };
            figures.push(text);
            offs.push((ratio, off));
        }
        out.push((
            format!(
                "{label}, `geometric_stiffness = {key}`: {}",
                figures.join(", ")
            ),
            offs,
        ));
    }
    out
}

/// Largest relative difference between the bundled scene data/scenes/kane_spin_up.toml (the
/// bench's) and `spin` (its end time, step, drive speed and spin-up time, hub inertia); its
/// body file is replaced by `body`, which must exist.
fn bundled_scene_difference(spin: &SpinUp, body: &Path) -> Result<f64, String> {
    use flexbody_io::scene::{BodyModel, DriveProfile, RigidMass};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/kane_spin_up.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let text = text
        .lines()
        .map(|l| match l.split('=').next().map(str::trim) {
            Some("file") => format!("file = {:?}", body.display().to_string()),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let scene = flexbody_io::scene::parse_scene(&text, &path).map_err(|e| e.to_string())?;
    let drive = scene
        .joints
        .iter()
        .find_map(|j| j.drive.as_ref())
        .ok_or("no drive")?;
    let DriveProfile::SpinUp { value, duration } = drive.value.profile else {
        return Err("the drive is not a spin-up".into());
    };
    let hub = scene
        .bodies
        .iter()
        .find_map(|b| match &b.model {
            BodyModel::Rigid(RigidMass::Given(m)) => Some(m.inertia[2][2]),
            _ => None,
        })
        .ok_or("no rigid hub")?;
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    Ok([
        rel(scene.simulation.end_time, 1.5 * spin.period),
        rel(scene.simulation.step, spin.step),
        rel(value, spin.omega),
        rel(duration, spin.period),
        rel(hub, spin.j_hub),
    ]
    .into_iter()
    .fold(0.0, f64::max))
}

/// Kane's spin-up beam of [`kane_spin_up_beam_with_and_without_modal_reduction`] with the
/// centrifugal geometric stiffness (docs/theory.md §6.5, §13.11): the default 8-mode
/// Craig–Bampton basis (frame on the RBE2 clamp) reduced with `--geometric-stiffness`, run as
/// ffrf with and without `geometric_stiffness = true` to Ω = 0.5 ω₁ and 1.5 ω₁, and the
/// variants of [`STIFFENED`] (frame, clamp coupling, mode count, unit cases), all against the
/// geometrically nonlinear reference (`nonlinear`, docs/theory.md §10.2, §18.15).
#[test]
#[ignore = "long: `make stability`"]
fn kane_spin_up_beam_with_geometric_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let w1 = clamped_first_frequency(dir.path());
    let (files, mass) = stiffened_files(dir.path(), STIFFENED.iter().map(|v| v.1));
    let spin = |ratio: f64| kane_case(w1, mass, ratio);
    let file = &files[0].1;
    // the bench's scene (bench-geometric) is this case at 1.5 ω₁
    let bundled = bundled_scene_difference(&spin(1.5), file).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        bundled < 1e-9,
        "data/scenes/kane_spin_up.toml differs from the case at 1.5 ω₁ by {bundled:e}: update its numbers"
    );
    let mut texts = Vec::new();
    let mut below = (None, None);
    for ratio in [0.5, 1.5] {
        let s = spin(ratio);
        match nonlinear_reference(&s) {
            Ok(nl) => texts.push(nl.describe(&format!("nonlinear at {ratio} ω₁"))),
            Err(e) => texts.push(format!("nonlinear at {ratio} ω₁: {}", failure(&e))),
        }
        for (label, extra) in [("plain", ""), ("stiffened", "geometric_stiffness = true\n")] {
            let label = format!("ffrf (CB, 8 modes) {label} at {ratio} ω₁");
            match s.run_with(dir.path(), file, "ffrf", extra) {
                Ok(run) => {
                    texts.push(format!(
                        "{}, {:.1} µs/step",
                        run.describe(&label),
                        run.us_per_step
                    ));
                    if ratio < 1.0 {
                        if extra.is_empty() {
                            below.0 = Some(run);
                        } else {
                            below.1 = Some(run);
                        }
                    }
                }
                Err(e) => texts.push(format!("{label}: {}", failure(&e))),
            }
        }
    }
    let change_below = match &below {
        (Some(plain), Some(stiff)) => stiff.off(plain),
        _ => f64::NAN,
    };
    texts.push(format!(
        "below ω₁, stiffened vs plain: max |Δδ| / peak {change_below:.1e}"
    ));
    let sweep = stiffened_sweep(dir.path(), &files, spin);
    texts.push(format!(
        "against nonlinear (max_t |δ − δ_nl| / peak |δ_nl|) — {}",
        sweep
            .iter()
            .map(|(t, _)| t.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    ));
    // the verdict: every speed of the default basis within 5 %, of the RBE3 clamp within 1 %
    let within = |v: usize, limit: f64| sweep[v].1.iter().all(|&(_, off)| off < limit);
    let ok = within(0, 0.05) && within(3, 0.01);
    row(
        "spin-kane-stiffened",
        GROUP,
        "long",
        &format!(
            "Kane's spin-up (as spin-kane-*, ω₁ = {w1:.0} rad/s) to 0.5 and 1.5 ω₁ of the 8-mode \
             Craig–Bampton ffrf (frame on the RBE2 clamp) with the centrifugal geometric \
             stiffness (`reduce --geometric-stiffness`, scene `geometric_stiffness = true`), \
             against the same body without it and against the geometrically nonlinear reference \
             (`nonlinear`, total-Lagrangian SVK on the same mesh); variants: 32 modes, an RBE3 \
             clamp, the Buckens frame (clamp static modes kept), `geometric_stiffness = \"all\"`; \
             disagreement = max_t |δ − δ_nl| / peak |δ_nl|"
        ),
        texts.join("; "),
        "the default basis, stiffened, within 5 % of nonlinear at 0.5 and 1.5 ω₁; with the RBE3 \
         clamp (frame on it) within 1 %",
        ok,
        STIFFENED_NOTE,
    );
    assert!(ok, "{texts:?}");
}

/// The note of `spin-kane-stiffened`.
const STIFFENED_NOTE: &str = "The centrifugal geometric stiffness (docs/theory.md §6.5, §13.11) \
     adds Ω² K_G,zz to the bending stiffness of the rotating beam, which outweighs the softening \
     −Ω²M above ω₁: the linear-strain ffrf no longer diverges, and it follows the geometrically \
     nonlinear reference (which has the stiffening through its exact strain) at both speeds. \
     What is left with the default basis is the clamp: the RBE2 clamp keeps the clamp face \
     rigid, the nonlinear body's interface marker averages it (best-fit frame of the face); the \
     same figure at 32 modes says it is not truncation, and with an RBE3 clamp (the face \
     averaged, as by the marker) the disagreement is ten times smaller above ω₁ and a hundred \
     times below (listed). `\"all\"` changes nothing here: the frame origin on the clamp lies on the \
     spin axis, so the translational load factors vanish. With the clamp's static modes kept \
     (Buckens frame), `geometric_stiffness = true` diverges above ω₁: the frame origin is then \
     the beam's centre of mass, off the axis, the centrifugal unit cases load the beam about \
     that origin (a fraction of the tension), and the rest of the centrifugal tension comes \
     from the origin's centripetal acceleration, a translational case that only `\"all\"` \
     takes; with `\"all\"` the Buckens-frame bases stay bounded and follow nonlinear (listed). \
     docs/theory.md §18.15. The term itself is checked in tests/geometric_stiffening.rs \
     against the exact rotating Euler–Bernoulli beam at every speed up to 3 ω₀ (4.4e-4). Below \
     ω₁ the key is off by default, so the runs of spin-kane-below are unchanged; the stiffened \
     run differs from the plain one by the figure given. Times per step: one run each on a \
     shared machine; BENCHMARKS.md `## Geometric stiffening cost` has the measured cost.";

/// The stiffened ffrf-full variants of [`kane_spin_up_beam_full_order_with_geometric_stiffness`]:
/// label, the lines added to the body table, the speeds (× ω₁).
const FULL_STIFFENED: [(&str, &str, &[f64]); 4] = [
    (
        "ffrf-full, frame on the RBE2 clamp (the basis's model), `true`",
        "geometric_stiffness = true\n",
        &[0.5, 1.5],
    ),
    (
        "ffrf-full, frame on the RBE2 clamp, `\"all\"`",
        "geometric_stiffness = \"all\"\n",
        &[1.5],
    ),
    (
        "ffrf-full, Buckens frame, averaged clamp, `true`",
        "frame = \"buckens\"\nrbe2 = \"averaged\"\ngeometric_stiffness = true\n",
        &[1.5],
    ),
    (
        "ffrf-full, Buckens frame, averaged clamp, `\"all\"`",
        "frame = \"buckens\"\nrbe2 = \"averaged\"\ngeometric_stiffness = \"all\"\n",
        &[0.5, 1.5],
    ),
];

/// Kane's spin-up beam of [`kane_spin_up_beam_with_geometric_stiffness`] without modal
/// reduction: the block reduced `--for ffrf,ffrf-full --geometric-stiffness` (the 8-mode
/// default basis, so the unit cases' stress is that of the beam clamped at `left`), run as
/// ffrf-full with the full-order unit-case geometric stiffness (docs/theory.md §5.7) in the
/// variants of [`FULL_STIFFENED`], and as the stiffened 8-mode ffrf, all against the
/// geometrically nonlinear reference (docs/theory.md §18.15, §18.16).
#[test]
#[ignore = "long: `make stability`"]
fn kane_spin_up_beam_full_order_with_geometric_stiffness() {
    let dir = tempfile::tempdir().unwrap();
    let w1 = clamped_first_frequency(dir.path());
    let file = dir.path().join("full-geo.h5");
    let o = CbBasis::DEFAULT_8
        .reduce_with(
            &file,
            vec![FormulationKind::Ffrf, FormulationKind::FfrfFull],
            true,
        )
        .unwrap_or_else(|e| panic!("{e}"));
    let spin = |ratio: f64| kane_case(w1, o.mass, ratio);
    let mut texts = Vec::new();
    let mut offs: Vec<Vec<(f64, f64)>> = Vec::new();
    let variants = FULL_STIFFENED
        .iter()
        .map(|(l, e, r)| (*l, "ffrf-full", *e, *r))
        .chain([(
            "ffrf, CB 8 modes, RBE2 clamp, frame on the clamp, `true`",
            "ffrf",
            "geometric_stiffness = true\n",
            &[0.5, 1.5][..],
        )]);
    for (label, f, extra, ratios) in variants {
        let mut figures = Vec::new();
        let mut off_v = Vec::new();
        for &ratio in ratios {
            let s = spin(ratio);
            let reference = nonlinear_reference(&s);
            let (text, off) = match (s.run_with(dir.path(), &file, f, extra), reference) {
                (Ok(run), Ok(nl)) => {
                    let off = run.off(&nl);
                    (
                        format!(
                            "{ratio} ω₁ {off:.1e} ({:.2} its/step, {:.0} µs/step)",
                            run.newton, run.us_per_step
                        ),
                        off,
                    )
                }
                (Err(e), _) => (format!("{ratio} ω₁ {}", failure(&e)), f64::NAN),
                (_, Err(e)) => (format!("{ratio} ω₁ nonlinear {}", failure(&e)), f64::NAN),
            };
            figures.push(text);
            off_v.push((ratio, off));
        }
        texts.push(format!("{label}: {}", figures.join(", ")));
        offs.push(off_v);
    }
    // the verdict: the basis's model with `true` and the Buckens model with "all" within 5 %
    let within = |v: usize, limit: f64| offs[v].iter().all(|&(_, off)| off < limit);
    let ok = within(0, 0.05) && within(3, 0.05);
    row(
        "spin-kane-full-stiffened",
        GROUP,
        "long",
        &format!(
            "Kane's spin-up (as spin-kane-*, ω₁ = {w1:.0} rad/s) to 0.5 and 1.5 ω₁ of ffrf-full \
             with the full-order unit-case geometric stiffness (`reduce --for ffrf,ffrf-full \
             --geometric-stiffness`, stress of the beam clamped at its RBE2 clamp; scene \
             `geometric_stiffness`), in the basis's model (frame on the rigid clamp) and in the \
             Buckens frame with the averaged clamp, and the stiffened 8-mode ffrf of the same file, \
             against the geometrically nonlinear reference; disagreement = max_t |δ − δ_nl| / \
             peak |δ_nl|"
        ),
        format!(
            "against nonlinear (max_t |δ − δ_nl| / peak |δ_nl|) — {}",
            texts.join("; ")
        ),
        "ffrf-full stiffened within 5 % of nonlinear at 0.5 and 1.5 ω₁ with `true` in the \
         basis's model and with `\"all\"` in the Buckens frame",
        ok,
        FULL_STIFFENED_NOTE,
    );
    assert!(ok, "{texts:?}");
}

/// The note of `spin-kane-full-stiffened`.
const FULL_STIFFENED_NOTE: &str = "ffrf-full combines the full-order unit-case matrices \
     K_G,c = H_c ⊗ I₃ of `/geometric_stiffness_nodal` with the frame's ω ⊗ ω (and, with \
     `\"all\"`, its accelerations and gravity) exactly as ffrf combines their projections \
     Ψᵀ K_G,c Ψ (docs/theory.md §5.7); in the basis's model it is the stiffened ffrf with a \
     complete basis. Unstiffened, ffrf-full is 0.36 off above ω₁ (spin-kane-above). In the \
     Buckens frame the centrifugal cases alone are incomplete (the frame origin is not the \
     spin axis's point of the beam; docs/theory.md §18.15), `\"all\"` adds the translational \
     cases. acf has no geometric stiffness (docs/theory.md §18.16): use ffrf-full stiffened or \
     nonlinear.";
