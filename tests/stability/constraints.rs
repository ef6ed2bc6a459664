//! Stability, constraints: a redundant (over-constrained) planar four-bar, a slider-crank driven
//! by its flywheel through its dead centres, and a joint between a soft and a ×1e4 stiffer body.

use crate::support_b::{limitation, material, norm3, reduce_to, row, simulate, try_simulate};

const GROUP: &str = "constraints";

/// A rigid rod from `p` to `q` (global, m) of mass `m` (kg): frame origin at `p`, identity
/// orientation, markers `a` (at p) and `b` (at q), inertia of a slender rod plus 1e-4 kg·m²
/// about every axis (so that it is positive definite).
fn rod(name: &str, p: [f64; 3], q: [f64; 3], m: f64) -> String {
    let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let l = norm3(&d);
    let u = [d[0] / l, d[1] / l, d[2] / l];
    let i = |r: usize, c: usize| {
        m * l * l / 12.0 * (f64::from(u8::from(r == c)) - u[r] * u[c])
            + if r == c { 1e-4 } else { 0.0 }
    };
    let row = |r: usize| format!("[{:e}, {:e}, {:e}]", i(r, 0), i(r, 1), i(r, 2));
    format!(
        "[[body]]\nname = \"{name}\"\nformulation = \"rigid\"\nmass = {m:e}\n\
         com = [{:e}, {:e}, {:e}]\ninertia = [{}, {}, {}]\nposition = [{:e}, {:e}, {:e}]\n\
         markers = {{ a = [0.0, 0.0, 0.0], b = [{:e}, {:e}, {:e}] }}\n\n",
        d[0] / 2.0,
        d[1] / 2.0,
        d[2] / 2.0,
        row(0),
        row(1),
        row(2),
        p[0],
        p[1],
        p[2],
        d[0],
        d[1],
        d[2]
    )
}

fn joint(name: &str, kind: &str, a: &str, b: &str, axis: Option<[f64; 3]>) -> String {
    let axis = axis
        .map(|x| format!("axis = [{:e}, {:e}, {:e}]\n", x[0], x[1], x[2]))
        .unwrap_or_default();
    format!(
        "[[joint]]\nname = \"{name}\"\nkind = \"{kind}\"\nbetween = [\"{a}\", \"{b}\"]\n{axis}\n"
    )
}

fn output(name: &str, at: &str, quantity: &str) -> String {
    format!("[[output]]\nname = \"{name}\"\nat = \"{at}\"\nquantity = \"{quantity}\"\n\n")
}

/// Four-bar A = (0,0), B = (0,1), C, D = (3,0) m with AB = 1, BC = 3, CD = 2 m (Grashof crank–
/// rocker), in the plane z = 0, gravity −y. `kinds` are the joint kinds at A, B, C, D.
fn four_bar(kinds: [&str; 4], end_time: f64) -> String {
    let (a, b, d) = ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [3.0, 0.0, 0.0]);
    let c = [2.8309475019311128, 1.9928425057933374, 0.0];
    let z = Some([0.0, 0.0, 1.0]);
    let axis = |k: &str| if k == "revolute" { z } else { None };
    let mut s = format!(
        "[simulation]\nend_time = {end_time}\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 1.0\ngravity = [0.0, -9.81, 0.0]\nnewton = {{ tolerance = 1e-12 }}\n\n"
    );
    s += &rod("crank", a, b, 1.0);
    s += &rod("coupler", b, c, 1.0);
    s += &rod("rocker", d, c, 1.0);
    s += &joint("A", kinds[0], "ground", "crank:a", axis(kinds[0]));
    s += &joint("B", kinds[1], "crank:b", "coupler:a", axis(kinds[1]));
    s += &joint("C", kinds[2], "coupler:b", "rocker:b", axis(kinds[2]));
    s += &joint("D", kinds[3], "ground", "rocker:a", axis(kinds[3]));
    s += &output("B", "crank:b", "position");
    s += &output("C", "coupler:b", "position");
    s += &output("Cr", "rocker:b", "position");
    s += &output("energy", "system", "energy");
    s
}

/// The over-constrained four-bar (4 revolute joints: 20 equations on 18 coordinates of a
/// 1-DOF mechanism, 3 redundant) is refused before the first step with a message; the same
/// mechanism with two spherical joints at B and C (16 equations, no redundancy) runs, closes the
/// loop and conserves energy.
#[test]
fn redundant_four_bar_is_refused_and_the_non_redundant_one_runs() {
    let dir = tempfile::tempdir().unwrap();
    let refused = try_simulate(dir.path(), &four_bar(["revolute"; 4], 2.0));
    let msg = match &refused {
        Ok(_) => String::new(),
        Err(e) => e.clone(),
    };
    let names_joints = ["A", "B", "C", "D"].iter().any(|j| {
        msg.contains(&format!("\"{j}\""))
            || msg.contains(&format!("joint {j}"))
            || msg.contains(&format!("joint '{j}'"))
    });
    // the non-redundant variant: revolute at the ground pivots, spherical at the coupler ends
    let sim = simulate(
        dir.path(),
        &four_bar(["revolute", "spherical", "spherical", "revolute"], 2.0),
    );
    let (c1, c2) = (sim.get("C"), sim.get("Cr"));
    let closure = c1
        .iter()
        .zip(c2)
        .map(|(x, y)| norm3(&[x[0] - y[0], x[1] - y[1], x[2] - y[2]]))
        .fold(0.0, f64::max);
    let b = sim.get("B");
    let crank_turn = b
        .iter()
        .map(|p| p[1].atan2(p[0]))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), a| {
            (lo.min(a), hi.max(a))
        });
    let swing = (crank_turn.1 - crank_turn.0).to_degrees();
    let e = sim.get("energy");
    let e0 = e[0][4];
    let drift = e.iter().map(|x| (x[4] - e0).abs()).fold(0.0, f64::max)
        / e.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    assert!(
        refused.is_err(),
        "the over-constrained four-bar ran without a word"
    );
    let ok = closure < 1e-9 && drift < 1e-4 && swing > 30.0;
    limitation(
        "constraints-redundant-fourbar",
        GROUP,
        "fast",
        "planar four-bar of rigid links with 4 revolute joints (3 redundant equations); control: \
         revolute–spherical–spherical–revolute (no redundancy), 2 s, h = 1e-3, ρ∞ = 1",
        format!(
            "4 revolute: refused before the first step ({}); control: loop closure {closure:.1e} m, \
             energy drift {drift:.1e} of the kinetic energy, crank swing {swing:.0}°",
            msg.trim()
        ),
        "refused with a message, never a wrong answer; control closure < 1e-9 m, drift < 1e-4",
        &format!(
            "Redundant joints are refused, not handled (no rank-deficient solve): the start-up \
             finds the bordered matrix singular and {}. Model planar loops with spherical joints \
             at the coupler (as the control does).",
            if names_joints {
                "names the first joint row that depends on the rows before it (Gram–Schmidt over \
                 the constraint Jacobian's rows)"
            } else {
                "does not name the joints"
            }
        ),
    );
    assert!(
        msg.contains("redundant") && names_joints,
        "the refusal should say the constraints are redundant and name the joint: {msg}"
    );
    assert!(
        ok,
        "non-redundant four-bar: closure {closure:.3e}, drift {drift:.3e}, swing {swing:.1}°"
    );
}

/// Slider-crank (crank 0.1 m with a flywheel, rod 0.3 m, slider on a prismatic joint along x,
/// no gravity), started at 20 rad/s: it starts at and passes 4 dead centres (crank along the slide) in 1.6 turns;
/// with ρ∞ = 1 the energy must stay, the slider stay on its line and Newton not stall.
#[test]
fn slider_crank_passes_its_dead_centres() {
    let dir = tempfile::tempdir().unwrap();
    let (r, l, w) = (0.1, 0.3, 20.0);
    let mut s = String::from(
        "[simulation]\nend_time = 0.5\nstep = 5e-4\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 1.0\nnewton = { tolerance = 1e-12 }\n\n",
    );
    // flywheel crank: 5 kg·m² about z, starting at θ = 0 (a dead centre: crank along the slide)
    s += &format!(
        "[[body]]\nname = \"crank\"\nformulation = \"rigid\"\nmass = 10.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[2.5, 0.0, 0.0], [0.0, 2.5, 0.0], [0.0, 0.0, 5.0]]\n\
         angular_velocity = [0.0, 0.0, {w}]\nmarkers = {{ pin = [{r}, 0.0, 0.0] }}\n\n"
    );
    s += &rod("rod", [r, 0.0, 0.0], [r + l, 0.0, 0.0], 1.0);
    s += &format!(
        "[[body]]\nname = \"slider\"\nformulation = \"rigid\"\nmass = 2.0\ncom = [0.0, 0.0, 0.0]\n\
         inertia = [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]]\n\
         position = [{}, 0.0, 0.0]\n\n",
        r + l
    );
    s += &joint("main", "revolute", "ground", "crank", Some([0.0, 0.0, 1.0]));
    s += &joint("pin", "spherical", "crank:pin", "rod:a", None);
    s += &joint("wrist", "spherical", "rod:b", "slider", None);
    s += &joint(
        "slide",
        "prismatic",
        "ground",
        "slider",
        Some([1.0, 0.0, 0.0]),
    );
    s += &output("slider", "slider", "position");
    s += &output("pin", "crank:pin", "position");
    s += &output("energy", "system", "energy");
    let sim = simulate(dir.path(), &s);
    let pin = sim.get("pin");
    let turned = {
        let mut total = 0.0;
        for p in pin.windows(2) {
            let (a0, a1) = (p[0][1].atan2(p[0][0]), p[1][1].atan2(p[1][0]));
            let mut d = a1 - a0;
            if d > std::f64::consts::PI {
                d -= 2.0 * std::f64::consts::PI;
            } else if d < -std::f64::consts::PI {
                d += 2.0 * std::f64::consts::PI;
            }
            total += d;
        }
        total
    };
    let dead_centres = (turned / std::f64::consts::PI).floor() as i64 + 1;
    let e = sim.get("energy");
    let e0 = e[0][4];
    let drift = e.iter().map(|x| (x[4] - e0).abs()).fold(0.0, f64::max) / e0.abs();
    // slider x from the loop closure x = r cos θ + √(l² − r² sin² θ)
    let slide_err = sim
        .get("slider")
        .iter()
        .zip(pin)
        .map(|(x, p)| {
            let (c, s) = (p[0] / r, p[1] / r);
            (x[0] - (r * c + (l * l - r * r * s * s).sqrt())).abs() + x[1].abs() + x[2].abs()
        })
        .fold(0.0, f64::max);
    let ok = dead_centres >= 4 && drift < 1e-6 && slide_err < 1e-8;
    row(
        "constraints-dead-centre",
        GROUP,
        "fast",
        "slider-crank (crank 0.1 m with a 5 kg·m² flywheel, rod 0.3 m, prismatic slider) spun at \
         20 rad/s from a dead centre, 0.5 s, h = 5e-4, ρ∞ = 1",
        format!(
            "{dead_centres} dead centres passed ({:.2} turns), energy drift {drift:.1e}, slider \
             off the closure {slide_err:.1e} m, {:.2} Newton its/step, {} rejected steps",
            turned / (2.0 * std::f64::consts::PI),
            sim.newton_per_step(),
            sim.summary.rejected_steps
        ),
        "≥ 4 dead centres, drift < 1e-6, closure < 1e-8 m",
        ok,
        "",
    );
    assert!(
        ok,
        "slider-crank: {dead_centres} dead centres, drift {drift:.3e}, closure {slide_err:.3e}"
    );
}

/// A soft steel-block pendulum (E = 2.1e9 Pa) with a ×1e4 stiffer block (2.1e13 Pa) welded to its
/// free end by a fixed joint between the two RBE2 interfaces, swinging under gravity: Newton
/// converges, and replacing the stiff block by a rigid body with the same mass properties changes
/// the tip motion by less than 1 % of its range (the stiff block's own deformation is 1e-4 of
/// the soft one's).
#[test]
fn joint_between_soft_and_stiff_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("block.msh");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/meshes/block_hex8.msh"),
        &mesh,
    )
    .unwrap();
    let soft = dir.path().join("soft.h5");
    let stiff = dir.path().join("stiff.h5");
    reduce_to(&mesh, &soft, 12, material(2.1e9, 0.3, 7850.0), |_| {});
    reduce_to(&mesh, &stiff, 12, material(2.1e13, 0.3, 7850.0), |_| {});
    let scene = |second: &str| {
        format!(
            "[simulation]\nend_time = 0.3\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
             rho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n\n\
             [[body]]\nname = \"soft\"\nformulation = \"ffrf\"\nfile = {soft:?}\n\n\
             [[body]]\nname = \"stiff\"\nformulation = \"{second}\"\nfile = {stiff:?}\n\
             position = [1.0, 0.0, 0.0]\n{}\n{}{}{}{}",
            if second == "rigid" {
                // the face centre of the interface `left` (a rigid body has no interfaces)
                "markers = { left = [0.0, 0.05, 0.05], tip = [1.0, 0.05, 0.05] }\n"
            } else {
                "markers = { tip = [1.0, 0.05, 0.05] }\n"
            },
            joint(
                "hinge",
                "revolute",
                "ground",
                "soft:left",
                Some([0.0, 0.0, 1.0])
            ),
            joint("weld", "fixed", "soft:right", "stiff:left", None),
            output("tip", "stiff:tip", "position"),
            output("weld", "weld", "reaction_force"),
            soft = soft.display().to_string(),
            stiff = stiff.display().to_string(),
        )
    };
    let flex = simulate(dir.path(), &scene("ffrf"));
    let rigid = simulate(dir.path(), &scene("rigid"));
    let (a, b) = (flex.get("tip"), rigid.get("tip"));
    let range = b
        .iter()
        .map(|p| norm3(&[p[0] - b[0][0], p[1] - b[0][1], p[2] - b[0][2]]))
        .fold(0.0, f64::max);
    let diff = a
        .iter()
        .zip(b)
        .map(|(p, q)| norm3(&[p[0] - q[0], p[1] - q[1], p[2] - q[2]]))
        .fold(0.0, f64::max);
    let rel = diff / range;
    let ok = rel < 1e-2 && flex.summary.rejected_steps == 0 && flex.newton_per_step() < 6.0;
    row(
        "constraints-soft-stiff",
        GROUP,
        "fast",
        "two block_hex8 bodies welded (fixed joint between RBE2 interfaces), E = 2.1e9 Pa and \
         2.1e13 Pa, hinged pendulum under gravity, 0.3 s, h = 1e-3; stiff body ffrf vs rigid",
        format!(
            "tip difference ffrf/rigid stiff body {rel:.1e} of the swing; {:.2} Newton its/step \
             ({:.2} with the rigid body), {} rejected steps",
            flex.newton_per_step(),
            rigid.newton_per_step(),
            flex.summary.rejected_steps
        ),
        "< 1e-2 of the swing, no rejected step, < 6 its/step",
        ok,
        "",
    );
    assert!(
        ok,
        "soft/stiff: {rel:.3e}, {:.2} its/step",
        flex.newton_per_step()
    );
}
