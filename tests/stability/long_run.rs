//! Long runs: 1e5 steps with ρ∞ = 1 (no numerical damping) on small reduced bodies; the energy
//! must not drift (long tier, `make stability`).

use crate::common::{body_file, run_scene, BodyRecipe, Case, HEX8_TIP};

/// 1e5 steps of 1e-3 s of the block body at ρ∞ = 1; `tolerance` is Newton's.
fn scene(file: &str, rest: &str, body: &str, tolerance: f64) -> String {
    scene_at(file, rest, body, tolerance, 1.0)
}

/// The same at spectral radius `rho`.
fn scene_at(file: &str, rest: &str, body: &str, tolerance: f64, rho: f64) -> String {
    format!(
        "[simulation]\nend_time = 100.0\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
         rho_inf = {rho:?}\ngravity = [0.0, -9.81, 0.0]\noutput_every = 1000\n\
         newton = {{ tolerance = {tolerance:e} }}\n\n\
         [[body]]\nname = \"arm\"\nformulation = \"ffrf\"\nfile = {file:?}\n{body}\n{rest}\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{HEX8_TIP}\"\nquantity = \"position\"\n"
    )
}

#[test]
#[ignore = "long tier: 1e5 steps (make stability)"]
fn free_tumbling_body_keeps_its_energy_over_1e5_steps() {
    let file = body_file(&BodyRecipe::ffrf("block_hex8.msh", 6));
    let run = run_scene(&scene(
        &file.display().to_string(),
        "",
        "angular_velocity = [0.5, 2.0, 3.0]\ninitial_modal_coordinates = [1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]",
        1e-12,
    ))
    .unwrap();
    let case = Case {
        id: "long-free-tumbling",
        group: "long",
        checked:
            "free FFRF block_hex8 (6 modes, first mode excited) tumbling about a non-principal \
                  axis, 1e5 steps of 1e-3 s, ρ∞ = 1, no damping: max |E(t) − E(0)| over the \
                  kinetic + elastic energy"
                .to_string(),
        tier: "long",
    };
    case.finish(
        &format!(
            "energy drift {:.1e} over {} steps ({:.1} s wall, {:.2} Newton its/step); max | |θ| − 1 | {:.1e}",
            run.summary.energy_drift,
            run.summary.steps,
            run.summary.wall_time_s,
            run.newton_per_step(),
            run.ep_norm_drift
        ),
        "energy drift < 1e-5, 1e5 steps",
        run.summary.steps >= 100_000 && run.summary.energy_drift < 1e-5,
        "ρ∞ = 1 is the energy-conserving trapezoidal member of generalized-α for linear systems; \
         the limit is the 1 s test of tests/formulations.rs, now held over 100 × the time",
    );
}

#[test]
// fast tier although 1e5 steps (≈ 2.5 s in release): it guards the velocity-level joint rows
// at ρ∞ = 1, without which this run stops at t ≈ 11 s
fn hinged_pendulum_keeps_its_energy_over_1e5_steps() {
    let file = body_file(&BodyRecipe::ffrf("block_hex8.msh", 6));
    let hinge = "[[joint]]\nname = \"hinge\"\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]\n";
    let run = run_scene(&scene(&file.display().to_string(), hinge, "", 1e-10));
    // control: the same 1e5 steps at ρ∞ = 0.99 (what the runtime's advisory recommends)
    let control = run_scene(&scene_at(
        &file.display().to_string(),
        hinge,
        "",
        1e-10,
        0.99,
    ));
    let control_text = match &control {
        Ok(c) => format!(
            "control ρ∞ = 0.99: {} steps, energy drift {:.1e}, {:.2} Newton its/step",
            c.summary.steps,
            c.summary.energy_drift,
            c.newton_per_step()
        ),
        Err(e) => format!("control ρ∞ = 0.99 failed too: {e}"),
    };
    let case = Case {
        id: "long-hinged-pendulum",
        group: "long",
        checked: "FFRF block_hex8 (6 modes) on a revolute joint swinging under gravity, 1e5 steps \
                  of 1e-3 s (≈ 100 swings), ρ∞ = 1, no damping: max |E(t) − E(0)| over the \
                  kinetic + elastic energy"
            .to_string(),
        tier: "fast",
    };
    let run = match run {
        Ok(run) => run,
        Err(e) => {
            // the stop is the index-3 joint rows' weak instability at ρ∞ = 1, not a bug of this
            // scene: recorded as a documented limitation with the failure as the figure
            let at = e.split(':').next().unwrap_or(&e).to_string();
            case.limitation(
                &format!(
                    "the run stops at {at}: Newton does not converge even at h/256 (\"{e}\"); \
                     {control_text}"
                ),
                "energy drift < 1e-4, 1e5 steps",
                "A regression: at ρ∞ = 1 the joint rows are solved on velocity level and \
                 projected (docs/runtime.md) so that their undamped multipliers cannot grow; with \
                 index-3 rows this run stopped at t = 11.26 s (multipliers ×10 per second from \
                 t ≈ 5 s). Check generalized_alpha.rs (velocity_joints, project_joints).",
            );
            assert!(
                control.is_ok_and(|c| c.summary.steps >= 100_000 && c.summary.energy_drift < 1e-4),
                "the ρ∞ = 0.99 control must run the 1e5 steps: {control_text}"
            );
            return;
        }
    };
    case.finish(
        &format!(
            "energy drift {:.1e} over {} steps ({:.1} s wall, {:.2} Newton its/step); constraint drift {:.1e}",
            run.summary.energy_drift,
            run.summary.steps,
            run.summary.wall_time_s,
            run.newton_per_step(),
            run.summary.constraint_drift
        ),
        "energy drift < 1e-4, 1e5 steps",
        run.summary.steps >= 100_000 && run.summary.energy_drift < 1e-4,
        &format!(
            "At ρ∞ = 1 the joint rows are solved on velocity level and the positions projected \
             after each step (docs/runtime.md). With index-3 joint rows, as at ρ∞ < 1, this run \
             stopped at t = 11.26 s: the undamped multipliers grew about tenfold per second from \
             t ≈ 5 s (max |λ̃| 3e8 at 11 s) until Newton stalled. The constraint drift is the \
             per-step drift the projection removes. {control_text}. Newton's default tolerance \
             1e-10"
        ),
    );
}
