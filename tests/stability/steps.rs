//! Step sizes: tiny steps (h = 1e-7 s) lose no accuracy to round-off in the residual (it is
//! M q̈ − f with q̈ the unknown, nothing is divided by h²), and large steps (h near the period
//! of the first elastic mode) keep the rigid-like motion and stay bounded.

use crate::common::{
    body_file, distance, mode_frequencies, relative_difference, run_scene, BodyRecipe, Case,
    HEX8_TIP,
};

const MODES: usize = 6;

/// A free block spinning and vibrating in its first mode, under gravity, for `end` s.
fn free_scene(file: &str, integrator: &str, h: f64, end: f64) -> String {
    format!(
        "[simulation]\nend_time = {end:e}\nstep = {h:e}\nintegrator = \"{integrator}\"\n\
         rho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\noutput_every = {every}\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = {file:?}\n\
         angular_velocity = [0.0, 1.0, 2.0]\n\
         initial_modal_coordinates = [1e-2, 0.0, 0.0, 0.0, 0.0, 0.0]\n\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{HEX8_TIP}\"\nquantity = \"position\"\n",
        every = ((end / h).round() as usize).max(1)
    )
}

#[test]
fn tiny_steps_lose_no_accuracy_to_round_off() {
    let file = body_file(&BodyRecipe::ffrf("block_hex8.msh", MODES));
    let f = file.display().to_string();
    let end = 1e-3;
    let at_end = |r: &crate::common::Run| r.output("tip").last().unwrap().clone();
    let start = run_scene(&free_scene(&f, "rk4", 1e-7, end)).unwrap();
    let x0 = start.output("tip")[0].clone();
    let reference = at_end(&start);
    let rk4_coarse = at_end(&run_scene(&free_scene(&f, "rk4", 1e-6, end)).unwrap());
    let range = distance(&reference, &x0);
    let rk4_roundoff = distance(&rk4_coarse, &reference) / range;
    let mut errors = Vec::new();
    let mut newton = Vec::new();
    for h in [1e-5, 1e-6, 1e-7] {
        let r = run_scene(&free_scene(&f, "generalized-alpha", h, end)).unwrap();
        errors.push(distance(&at_end(&r), &reference) / range);
        newton.push(r.newton_per_step());
    }
    let case = Case {
        id: "step-tiny",
        group: "step",
        checked: format!(
            "free spinning block_hex8 ({MODES} modes, first mode excited) for 1 ms, generalized-α \
             (ρ∞ = 0.8) at h = 1e-5, 1e-6, 1e-7 s against RK4 at h = 1e-7 s: tip position at \
             t = 1 ms over the tip's travel ({range:.2e} m)"
        ),
        tier: "fast",
    };
    let (e5, e6, e7) = (errors[0], errors[1], errors[2]);
    let pass = e7 < e6 && e6 < e5 && e7 <= (e6 / 30.0).max(1e-9) && newton[2] <= 3.0;
    case.finish(
        &format!(
            "error {e5:.1e} / {e6:.1e} / {e7:.1e} at h = 1e-5 / 1e-6 / 1e-7 (ratios {:.0}, {:.0}); \
             Newton its/step {:.2} / {:.2} / {:.2}; RK4 1e-6 vs 1e-7: {rk4_roundoff:.1e}",
            e5 / e6,
            e6 / e7,
            newton[0],
            newton[1],
            newton[2]
        ),
        "error falls with h, second order down to 1e-7 (e(1e-7) ≤ e(1e-6)/30 or ≤ 1e-9); ≤ 3 Newton its/step",
        pass,
        "second order gives ratios of 100 per decade of h; a residual that divided by h² would \
         lose 14 digits at h = 1e-7 and the error would grow instead",
    );
}

/// The block hinged at `left` about z, swinging from horizontal under gravity.
fn pendulum(file: &str, h: f64, end: f64, every: usize) -> String {
    format!(
        "[simulation]\nend_time = {end:e}\nstep = {h:e}\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\noutput_every = {every}\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = {file:?}\n\n\
         [[joint]]\nname = \"hinge\"\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\n\
         axis = [0.0, 0.0, 1.0]\n\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{HEX8_TIP}\"\nquantity = \"position\"\n"
    )
}

#[test]
fn large_steps_near_the_first_period_stay_bounded_and_accurate() {
    let file = body_file(&BodyRecipe::ffrf("block_hex8.msh", MODES));
    let f = file.display().to_string();
    let f1 = mode_frequencies(&file, 1)[0];
    let period = 1.0 / f1;
    let mut measured = Vec::new();
    let mut worst = 0.0f64;
    let mut bounded = true;
    for factor in [1.0, 4.0] {
        let h = factor * period;
        let n = (0.5 / h).ceil();
        let end = n * h;
        let sub = 100;
        let big = run_scene(&pendulum(&f, h, end, 1)).unwrap();
        let fine = run_scene(&pendulum(&f, h / sub as f64, end, sub)).unwrap();
        let e = relative_difference(big.output("tip"), fine.output("tip"));
        bounded &= big.summary.status == "complete"
            && big.output("tip").iter().flatten().all(|x| x.is_finite());
        worst = worst.max(e);
        measured.push(format!(
            "h = {factor} T₁: {e:.1e} ({:.2} Newton its/step)",
            big.newton_per_step()
        ));
    }
    let case = Case {
        id: "step-large",
        group: "step",
        checked: format!(
            "hinged block_hex8 pendulum ({MODES} modes, first mode {f1:.0} Hz, T₁ = {period:.2e} s) \
             swinging 0.5 s under gravity with h = T₁ and 4 T₁ (ρ∞ = 0.8) against h/100: tip over \
             the swing"
        ),
        tier: "fast",
    };
    case.finish(
        &measured.join("; "),
        "< 1e-2 of the swing, run completes",
        bounded && worst < 1e-2,
        "the swing (≈ 1 Hz) is resolved at any of these steps; the elastic modes are not and are \
         damped by ρ∞ = 0.8, and the static sag they carry is ~1e-5 of the swing",
    );
}
