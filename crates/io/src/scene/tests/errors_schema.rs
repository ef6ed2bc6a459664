//! Mistakes the TOML / serde layer catches: syntax, unknown keys, wrong types, missing keys,
//! bad enum values. Each message starts with `<file>:<line>:` and lists the valid choices.

use super::{with, Folder, BASE};
use crate::scene::ProblemKind;

#[test]
fn syntax_error_names_its_line() {
    let f = Folder::new();
    let text = with(BASE, "step = 1e-3", "step = = 1e-3");
    f.expect(
        &text,
        "step = = 1e-3",
        ProblemKind::Syntax,
        &["TOML syntax error"],
    );
    let text = with(BASE, "name = \"crank\"", "name = \"crank");
    f.expect(
        &text,
        "name = \"crank",
        ProblemKind::Syntax,
        &["TOML syntax error"],
    );
}

#[test]
fn unknown_key_at_every_level_lists_the_valid_keys() {
    let f = Folder::new();
    let cases: [(&str, &str, &str, &[&str]); 9] = [
        (
            "[simulation]",
            "bodies = 1\n[simulation]",
            "bodies",
            &["`bodies`", "`simulation`", "`body`", "`output`"],
        ),
        (
            "step = 1e-3",
            "step = 1e-3\ntime_step = 1",
            "time_step",
            &["`time_step`", "`end_time`", "`rho_inf`"],
        ),
        (
            "step = 1e-3",
            "step = 1e-3\nnewton = { tol = 1 }",
            "tol =",
            &[
                "`tol`",
                "`tolerance`",
                "`max_iterations`",
                "`jacobian`",
                "`modified`",
                "`linear_solver`",
                "`linear_tolerance`",
            ],
        ),
        (
            "file = \"arm.h5\"",
            "file = \"arm.h5\"\nmode = 3",
            "mode =",
            &["`mode`", "`modes`", "`formulation`"],
        ),
        (
            "file = \"arm.h5\"",
            "file = \"arm.h5\"\norientation = { axis = [0, 0, 1], angle = 3 }",
            "orientation",
            &["`angle`", "`angle_deg`", "`euler_parameters`", "`matrix`"],
        ),
        (
            "file = \"arm.h5\"",
            "file = \"arm.h5\"\ndamping = { ratio = 0.1 }",
            "damping",
            &["`ratio`", "`rayleigh`", "`modal`"],
        ),
        (
            "axis = [0.0, 0.0, 1.0]",
            "axis = [0.0, 0.0, 1.0]\nlimits = [0, 1]",
            "limits",
            &["`limits`", "`between`", "`lock`"],
        ),
        (
            "value = [0.0, -100.0, 0.0]",
            "value = [0.0, -100.0, 0.0]\nforce = 3",
            "force = 3",
            &["`force`", "`stiffness`", "`table`"],
        ),
        (
            "quantity = \"position\"",
            "quantity = \"position\"\nevery = 2",
            "every",
            &["`every`", "`name`", "`at`", "`quantity`"],
        ),
    ];
    for (old, new, at, needles) in cases {
        let text = with(BASE, old, new);
        let d = f.expect(&text, at, ProblemKind::UnknownKey, needles);
        assert!(d.message.contains("valid keys here"), "{}", d.message);
    }
}

#[test]
fn wrong_type_says_what_was_expected() {
    let f = Folder::new();
    let text = with(BASE, "end_time = 1.0", "end_time = \"one\"");
    f.expect(
        &text,
        "end_time",
        ProblemKind::WrongType,
        &["string \"one\"", "expected a number"],
    );
    let text = with(BASE, "com = [0.05, 0.0, 0.0]", "com = [0.05, 0.0]");
    f.expect(
        &text,
        "com =",
        ProblemKind::WrongType,
        &["wrong number of entries: 2", "length 3"],
    );
    let text = with(
        BASE,
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0.0, 0.0, 1.0]\nlock = [true, false]",
    );
    // `lock` is checked by type before the joint kind is looked at.
    f.expect(
        &text,
        "lock",
        ProblemKind::WrongType,
        &["wrong number of entries: 2", "length 6"],
    );
    let text = with(BASE, "[[output]]", "[output]");
    f.expect(&text, "[output]", ProblemKind::WrongType, &["wrong type"]);
    let text = with(BASE, "file = \"arm.h5\"", "file = \"arm.h5\"\nmodes = -2");
    f.expect(
        &text,
        "modes",
        ProblemKind::WrongType,
        &["-2", "integer ≥ 0"],
    );
}

#[test]
fn missing_required_key_is_named() {
    let f = Folder::new();
    let text = with(BASE, "step = 1e-3\n", "");
    f.expect(
        &text,
        "[simulation]",
        ProblemKind::MissingKey,
        &["missing required key `step`"],
    );
    let text = with(BASE, "name = \"crank\"\n", "");
    f.expect(
        &text,
        "[[body]]\nformulation = \"rigid\"",
        ProblemKind::MissingKey,
        &["`name`"],
    );
    let text = with(BASE, "at = \"arm#4\"\n", "");
    f.expect(&text, "[[output]]", ProblemKind::MissingKey, &["`at`"]);
    let text = BASE.replacen(
        "[simulation]\nend_time = 1.0\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n",
        "",
        1,
    );
    f.expect(
        &text,
        "\n",
        ProblemKind::MissingKey,
        &["`simulation`", "end_time, step and integrator"],
    );
    // Keys the schema requires only for some kinds.
    let text = with(BASE, "file = \"arm.h5\"\n", "");
    f.expect(
        &text,
        "formulation = \"ffrf\"",
        ProblemKind::MissingKey,
        &["ffrf body needs `file"],
    );
    let text = with(BASE, "axis = [0.0, 0.0, 1.0]\n", "");
    f.expect(
        &text,
        "kind = \"revolute\"",
        ProblemKind::MissingKey,
        &["revolute joint needs `axis"],
    );
    let text = with(
        BASE,
        "inertia = [[1e-3, 0, 0], [0, 4e-3, 0], [0, 0, 4e-3]]\n",
        "",
    );
    f.expect(
        &text,
        "formulation = \"rigid\"",
        ProblemKind::MissingKey,
        &["missing: inertia", "`file`"],
    );
    let text = with(BASE, "value = [0.0, -100.0, 0.0]\n", "");
    f.expect(
        &text,
        "kind = \"point\"",
        ProblemKind::MissingKey,
        &["`value", "`table"],
    );
    let text = with(BASE, "kind = \"revolute\"", "kind = \"generic\"").replacen(
        "axis = [0.0, 0.0, 1.0]\n",
        "",
        1,
    );
    f.expect(
        &text,
        "kind = \"generic\"",
        ProblemKind::MissingKey,
        &["`lock"],
    );
}

#[test]
fn bad_enum_value_lists_the_choices() {
    let f = Folder::new();
    let text = with(
        BASE,
        "integrator = \"generalized-alpha\"",
        "integrator = \"euler\"",
    );
    f.expect(
        &text,
        "integrator",
        ProblemKind::BadChoice,
        &["`euler`", "`generalized-alpha`", "`rk4`"],
    );
    let text = with(BASE, "kind = \"revolute\"", "kind = \"hinge\"");
    f.expect(
        &text,
        "kind = \"hinge\"",
        ProblemKind::BadChoice,
        &[
            "`hinge`",
            "`spherical`",
            "`revolute`",
            "`prismatic`",
            "`cylindrical`",
            "`fixed`",
            "`generic`",
        ],
    );
    let text = with(BASE, "kind = \"point\"", "kind = \"pointforce\"");
    f.expect(
        &text,
        "pointforce",
        ProblemKind::BadChoice,
        &[
            "`point`",
            "`torque`",
            "`spring-damper`",
            "`rotational-spring-damper`",
        ],
    );
    let text = with(
        BASE,
        "value = [0.0, -100.0, 0.0]",
        "value = [0.0, -100.0, 0.0]\nframe = \"local\"",
    );
    f.expect(
        &text,
        "frame",
        ProblemKind::BadChoice,
        &["`global`", "`marker`"],
    );
    let text = with(
        BASE,
        "integrator = \"generalized-alpha\"",
        "integrator = \"rk4\"\nnewton = { jacobian = \"numeric\" }",
    );
    f.expect(
        &text,
        "newton",
        ProblemKind::BadChoice,
        &["`analytic`", "`finite-difference`"],
    );
    let text = with(
        BASE,
        "formulation = \"rigid\"",
        "formulation = \"flexible\"",
    );
    f.expect(
        &text,
        "formulation = \"flexible\"",
        ProblemKind::BadChoice,
        &[&format!(
            "available: {}",
            crate::formulation::FormulationKind::names()
        )],
    );
    let text = with(BASE, "quantity = \"position\"", "quantity = \"pos\"");
    f.expect(
        &text,
        "quantity",
        ProblemKind::BadChoice,
        &[
            "\"pos\"",
            "position",
            "displacement_local",
            "modal_coordinates",
            "reaction_force",
            "energy",
        ],
    );
}
