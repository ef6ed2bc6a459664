//! Mistakes only the validator catches: references, duplicates, tables, files, planned
//! features, orientations, inertias, ranges and conflicting keys.

use super::{line_of, with, Folder, BASE};
use crate::scene::{load_scene, ProblemKind, SceneError};

#[test]
fn unknown_body_in_a_reference_lists_the_bodies() {
    let f = Folder::new();
    let text = with(
        BASE,
        "[\"ground\", \"arm:left\"]",
        "[\"ground\", \"arn:left\"]",
    );
    f.expect(
        &text,
        "between",
        ProblemKind::UnknownReference,
        &["unknown body \"arn\"", "bodies: arm, crank"],
    );
    let text = with(BASE, "at = \"arm#4\"", "at = \"beam#4\"");
    f.expect(
        &text,
        "at = \"beam#4\"",
        ProblemKind::UnknownReference,
        &["\"beam\"", "bodies: arm, crank"],
    );
    let text = with(BASE, "at = \"arm#4\"", "at = \"arm#tip\"");
    f.expect(
        &text,
        "at = \"arm#tip\"",
        ProblemKind::UnknownReference,
        &["0-based mesh node index"],
    );
    // A rigid body without a file has only its named markers and no mesh nodes.
    let text = with(BASE, "at = \"arm#4\"", "at = \"crank:pinn\"");
    f.expect(
        &text,
        "at = \"crank:pinn\"",
        ProblemKind::UnknownReference,
        &["no marker \"pinn\"", "its markers: pin"],
    );
    let text = with(BASE, "at = \"arm#4\"", "at = \"crank#0\"");
    f.expect(
        &text,
        "at = \"crank#0\"",
        ProblemKind::UnknownReference,
        &["has no mesh"],
    );
    // Outputs whose target does not fit the quantity.
    let text = with(
        BASE,
        "at = \"arm#4\"\nquantity = \"position\"",
        "at = \"hinj\"\nquantity = \"reaction_force\"",
    );
    f.expect(
        &text,
        "at = \"hinj\"",
        ProblemKind::UnknownReference,
        &["no joint \"hinj\"", "joints: hinge"],
    );
    let text = with(
        BASE,
        "at = \"arm#4\"\nquantity = \"position\"",
        "at = \"crank\"\nquantity = \"modal_coordinates\"",
    );
    f.expect(
        &text,
        "at = \"crank\"",
        ProblemKind::UnknownReference,
        &["modal body (ffrf or fncf)", "ffrf and fncf bodies: arm"],
    );
    let text = with(
        BASE,
        "at = \"arm#4\"\nquantity = \"position\"",
        "at = \"arm\"\nquantity = \"work\"",
    );
    f.expect(
        &text,
        "at = \"arm\"",
        ProblemKind::UnknownReference,
        &[
            "work is measured at \"system\"",
            "not at \"arm\"",
            "write at = \"system\"",
        ],
    );
    let text = with(BASE, "at = \"arm:right\"", "at = \"ground\"");
    f.expect(
        &text,
        "at = \"ground\"",
        ProblemKind::UnknownReference,
        &["cannot be \"ground\""],
    );
}

#[test]
fn joint_between_ground_and_ground_or_one_body_twice_is_rejected() {
    let f = Folder::new();
    let text = with(
        BASE,
        "[\"ground\", \"arm:left\"]",
        "[\"ground\", \"ground\"]",
    );
    f.expect(
        &text,
        "between",
        ProblemKind::UnknownReference,
        &["ground and ground"],
    );
    let text = with(
        BASE,
        "[\"ground\", \"arm:left\"]",
        "[\"arm:left\", \"arm#3\"]",
    );
    f.expect(
        &text,
        "between",
        ProblemKind::UnknownReference,
        &["body \"arm\" to itself"],
    );
    let text = with(
        BASE,
        "[\"ground\", \"arm:left\"]",
        "[\"ground\", \"arm:left\", \"crank\"]",
    );
    f.expect(
        &text,
        "between",
        ProblemKind::WrongType,
        &["exactly 2", "found 3"],
    );
}

#[test]
fn duplicate_names_are_rejected() {
    let f = Folder::new();
    let text = with(BASE, "name = \"crank\"", "name = \"arm\"");
    let d = f.expect(
        &text,
        "name = \"arm\"\nformulation = \"rigid\"",
        ProblemKind::Duplicate,
        &["body name \"arm\" is used twice"],
    );
    assert!(
        d.message
            .contains(&format!("line {}", line_of(&text, "name = \"arm\""))),
        "{}",
        d.message
    );
    // An explicit name that collides with a default one ("joint3" is the third joint's).
    let extra = "[[joint]]\nname = \"joint3\"\nkind = \"fixed\"\nbetween = [\"ground\", \"crank\"]\n\n[[joint]]\nkind = \"spherical\"\nbetween = [\"arm:right\", \"crank:pin\"]\n\n[[force]]";
    let text = with(BASE, "[[force]]", extra);
    f.expect(
        &text,
        "[[joint]]\nkind = \"spherical\"",
        ProblemKind::Duplicate,
        &["joint name \"joint3\""],
    );
    let text = with(BASE, "quantity = \"position\"\n", "quantity = \"position\"\n\n[[output]]\nname = \"tip\"\nat = \"arm\"\nquantity = \"velocity\"\n");
    f.expect(
        &text,
        "name = \"tip\"\nat = \"arm\"",
        ProblemKind::Duplicate,
        &["output name \"tip\""],
    );
}

#[test]
fn reserved_and_malformed_names_are_rejected() {
    let f = Folder::new();
    let text = with(BASE, "name = \"crank\"", "name = \"ground\"");
    f.expect(
        &text,
        "name = \"ground\"",
        ProblemKind::BadName,
        &["cannot be called \"ground\""],
    );
    let text = with(BASE, "name = \"crank\"", "name = \"crank:1\"");
    f.expect(
        &text,
        "name = \"crank:1\"",
        ProblemKind::BadName,
        &["letters, digits, '_' and '-'"],
    );
    let text = with(BASE, "name = \"tip\"", "name = \"tip/x\"");
    f.expect(
        &text,
        "name = \"tip/x\"",
        ProblemKind::BadName,
        &["output name", "'.'"],
    );
}

#[test]
fn bad_tables_are_rejected() {
    let f = Folder::new();
    let table = |rows: &str| {
        with(
            BASE,
            "value = [0.0, -100.0, 0.0]",
            &format!("table = [\n  [0.0, 0.0, 0.0, 0.0],\n  {rows}\n]"),
        )
    };
    let text = table("[0.5, 1.0, 0.0, 0.0],\n  [0.5, 2.0, 0.0, 0.0],");
    f.expect(
        &text,
        "[0.5, 2.0",
        ProblemKind::BadTable,
        &["increase strictly", "row 3", "t = 0.5 after t = 0.5"],
    );
    let text = table("[0.2, 1.0, 0.0, 0.0],\n  [0.1, 2.0, 0.0, 0.0],");
    f.expect(
        &text,
        "[0.1, 2.0",
        ProblemKind::BadTable,
        &["increase strictly"],
    );
    let text = table("[0.5, 1.0, 0.0],");
    f.expect(
        &text,
        "[0.5, 1.0, 0.0]",
        ProblemKind::BadTable,
        &["row 2 has 3 numbers", "[t, x, y, z]"],
    );
    let text = with(BASE, "value = [0.0, -100.0, 0.0]", "table = []");
    f.expect(&text, "table = []", ProblemKind::BadTable, &["empty"]);
    let text = with(
        BASE,
        "value = [0.0, -100.0, 0.0]",
        "value = [0.0, -100.0, 0.0]\ntable = [[0.0, 1, 2, 3]]",
    );
    f.expect(
        &text,
        "value =",
        ProblemKind::Conflict,
        &["exactly one of `value` and `table`"],
    );
}

#[test]
fn missing_body_file_names_the_resolved_path() {
    let f = Folder::new();
    let text = with(BASE, "file = \"arm.h5\"", "file = \"bodies/arm.h5\"");
    let d = f.expect(
        &text,
        "file = \"bodies/arm.h5\"",
        ProblemKind::MissingFile,
        &["does not exist", "reduce"],
    );
    let resolved = f.path().join("bodies/arm.h5");
    assert!(
        d.message.contains(&resolved.display().to_string()),
        "{}",
        d.message
    );
    let err = load_scene(&f.path().join("nowhere.toml")).expect_err("no scene file");
    assert!(matches!(err, SceneError::Read { .. }), "{err}");
    assert!(
        err.to_string()
            .contains("nowhere.toml: cannot read the scene file"),
        "{err}"
    );
}

#[test]
fn load_scene_reads_a_file_from_disk() {
    let f = Folder::new();
    std::fs::write(f.scene_path(), BASE).unwrap();
    let scene = load_scene(&f.scene_path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.path(), f.scene_path());
    assert_eq!(
        scene.body("arm").unwrap().file().unwrap().value,
        f.path().join("arm.h5")
    );
}

#[test]
fn stress_at_a_rigid_body_without_a_file_is_refused() {
    let f = Folder::new();
    let text = with(
        BASE,
        "at = \"arm#4\"\nquantity = \"position\"",
        "at = \"crank\"\nquantity = \"stress\"",
    );
    f.expect(
        &text,
        "at = \"crank",
        ProblemKind::UnknownReference,
        &["stress needs a body with a mesh", "rigid body \"crank\""],
    );
}

#[test]
fn bad_orientations_are_rejected() {
    let f = Folder::new();
    let cases: [(&str, ProblemKind, &[&str]); 6] = [
        (
            "{ euler_parameters = [1.0, 0.0, 0.0, 0.01] }",
            ProblemKind::BadOrientation,
            &["norm 1", "1.0000"],
        ),
        (
            "{ matrix = [[1, 0, 0], [0, 1, 0], [0, 0, -1]] }",
            ProblemKind::BadOrientation,
            &["not a rotation", "det A = -1"],
        ),
        (
            "{ matrix = [[0.7071, -0.7071, 0], [0.7071, 0.7071, 0], [0, 0, 1]] }",
            ProblemKind::BadOrientation,
            &["not a rotation", "give all digits"],
        ),
        (
            "{ axis = [0, 0, 0], angle_deg = 30 }",
            ProblemKind::OutOfRange,
            &["non-zero direction"],
        ),
        (
            "{ axis = [0, 0, 1] }",
            ProblemKind::MissingKey,
            &["`angle_deg"],
        ),
        (
            "{ axis = [0, 0, 1], angle_deg = 3, euler_parameters = [1, 0, 0, 0] }",
            ProblemKind::Conflict,
            &["exactly one of", "euler_parameters", "matrix"],
        ),
    ];
    for (orientation, kind, needles) in cases {
        let text = with(
            BASE,
            "file = \"arm.h5\"",
            &format!("file = \"arm.h5\"\norientation = {orientation}"),
        );
        f.expect(&text, "orientation", kind, needles);
    }
}

#[test]
fn bad_inertias_are_rejected() {
    let f = Folder::new();
    let cases: [(&str, &[&str]); 3] = [
        (
            "[[1e-3, 1e-4, 0], [0, 4e-3, 0], [0, 0, 4e-3]]",
            &["symmetric"],
        ),
        (
            "[[1e-3, 0, 0], [0, -4e-3, 0], [0, 0, 4e-3]]",
            &["positive definite", "principal moments"],
        ),
        (
            "[[1e-3, 0, 0], [0, 1e-3, 0], [0, 0, 4e-3]]",
            &["triangle inequality"],
        ),
    ];
    for (inertia, needles) in cases {
        let text = with(
            BASE,
            "inertia = [[1e-3, 0, 0], [0, 4e-3, 0], [0, 0, 4e-3]]",
            &format!("inertia = {inertia}"),
        );
        f.expect(&text, "inertia", ProblemKind::BadInertia, needles);
    }
    // A thin plate sits exactly on the triangle inequality (I_z = I_x + I_y) and is accepted.
    let text = with(
        BASE,
        "inertia = [[1e-3, 0, 0], [0, 4e-3, 0], [0, 0, 4e-3]]",
        "inertia = [[1e-3, 0, 0], [0, 3e-3, 0], [0, 0, 4e-3]]",
    );
    f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    let text = with(BASE, "mass = 2.0", "mass = 0.0");
    f.expect(
        &text,
        "mass = 0.0",
        ProblemKind::OutOfRange,
        &["positive number in kg"],
    );
}

#[test]
fn principal_moments_match_a_rotated_diagonal_tensor() {
    // diag(1, 2, 3) rotated by 30° about z: same eigenvalues.
    let (s, c) = (30f64.to_radians().sin(), 30f64.to_radians().cos());
    let j = [
        [c * c + 2.0 * s * s, (1.0 - 2.0) * c * s, 0.0],
        [(1.0 - 2.0) * c * s, s * s + 2.0 * c * c, 0.0],
        [0.0, 0.0, 3.0],
    ];
    let e = crate::scene::validate::inertia_principal_moments(&j);
    for (got, want) in e.iter().zip([1.0, 2.0, 3.0]) {
        assert!((got - want).abs() < 1e-12, "{e:?}");
    }
}

#[test]
fn keys_that_do_not_apply_or_conflict_are_rejected() {
    let f = Folder::new();
    let text = with(
        BASE,
        "file = \"arm.h5\"",
        "file = \"arm.h5\"\nframe = \"buckens\"",
    );
    f.expect(
        &text,
        "frame = ",
        ProblemKind::Conflict,
        &["`frame` does not apply to an ffrf body", "ffrf-full"],
    );
    let text = with(
        BASE,
        "formulation = \"ffrf\"\nfile = \"arm.h5\"",
        "formulation = \"acf\"\nfile = \"arm.h5\"\nrbe2 = \"rigid\"",
    );
    f.expect(
        &text,
        "rbe2 = ",
        ProblemKind::Conflict,
        &["`rbe2` does not apply to an acf body"],
    );
    let text = with(
        BASE,
        "formulation = \"ffrf\"\nfile = \"arm.h5\"",
        "formulation = \"ffrf-full\"\nfile = \"arm.h5\"\nframe = \"left\"",
    );
    f.expect(
        &text,
        "frame = ",
        ProblemKind::BadChoice,
        &["frame = \"left\"", "\"interface:<name>\""],
    );
    let text = with(
        BASE,
        "formulation = \"ffrf\"\nfile = \"arm.h5\"",
        "formulation = \"ffrf-full\"\nfile = \"arm.h5\"\nframe = \"interface:left\"\nrbe2 = \"averaged\"",
    );
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    match &scene.bodies[0].model {
        crate::scene::BodyModel::Full(b) => {
            assert_eq!(
                b.frame.as_ref().unwrap().value,
                crate::scene::FrameKey::Interface("left".into())
            );
            assert_eq!(
                b.rbe2.as_ref().unwrap().value,
                crate::scene::Rbe2Key::Averaged
            );
        }
        other => panic!("{other:?}"),
    }
    let text = with(BASE, "file = \"arm.h5\"", "file = \"arm.h5\"\nmass = 3.0");
    f.expect(
        &text,
        "mass = 3.0",
        ProblemKind::Conflict,
        &["`mass` does not apply to an ffrf body"],
    );
    let text = with(
        BASE,
        "com = [0.05, 0.0, 0.0]",
        "com = [0.05, 0.0, 0.0]\nfile = \"arm.h5\"\n",
    );
    f.expect(
        &text,
        "mass = 2.0",
        ProblemKind::Conflict,
        &["conflicts with `file`"],
    );
    let text = with(
        BASE,
        "com = [0.05, 0.0, 0.0]",
        "com = [0.05, 0.0, 0.0]\nmodes = 4",
    );
    f.expect(
        &text,
        "modes = 4",
        ProblemKind::Conflict,
        &["`modes` does not apply to a rigid body"],
    );
    let text = with(BASE, "kind = \"revolute\"", "kind = \"spherical\"");
    f.expect(
        &text,
        "axis = [0.0, 0.0, 1.0]",
        ProblemKind::Conflict,
        &[
            "`axis` does not apply to a spherical joint",
            "name, kind, between, position",
        ],
    );
    let text = with(
        BASE,
        "value = [0.0, -100.0, 0.0]",
        "value = [0.0, -100.0, 0.0]\nstiffness = 3",
    );
    f.expect(
        &text,
        "stiffness",
        ProblemKind::Conflict,
        &["a point force", "at, value, table, profile, frame"],
    );
    let text = with(
        BASE,
        "file = \"arm.h5\"",
        "file = \"arm.h5\"\nmodes = 2\ninitial_modal_coordinates = [0.0, 0.0, 0.0]",
    );
    f.expect(
        &text,
        "initial_modal_coordinates",
        ProblemKind::WrongType,
        &["3 entries", "`modes` = 2"],
    );
    let text = with(
        BASE,
        "file = \"arm.h5\"",
        "file = \"arm.h5\"\nmodes = 2\ninitial_modal_velocities = [0.5]",
    );
    f.expect(
        &text,
        "initial_modal_velocities",
        ProblemKind::WrongType,
        &["`initial_modal_velocities` has 1 entries but `modes` = 2"],
    );
    let text = with(
        BASE,
        "file = \"arm.h5\"",
        "file = \"arm.h5\"\ninitial_modal_velocities = [0.5, nan]",
    );
    f.expect(
        &text,
        "initial_modal_velocities",
        ProblemKind::OutOfRange,
        &["`initial_modal_velocities` must contain finite numbers"],
    );
}

#[test]
fn initial_modal_velocities_are_refused_where_there_are_no_modes() {
    let f = Folder::new();
    for (name, article, why) in [
        ("ffrf-full", "an", "every node of its mesh"),
        ("acf", "an", "every node of its mesh"),
        ("gcms", "a", "its fields are fixed"),
    ] {
        let body = format!(
            "formulation = \"{name}\"\nfile = \"arm.h5\"\ninitial_modal_velocities = [1.0]"
        );
        let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", &body);
        f.expect(
            &text,
            "initial_modal_velocities",
            ProblemKind::Conflict,
            &[
                &format!("`initial_modal_velocities` does not apply to {article} {name} body"),
                why,
            ],
        );
    }
    let body = "formulation = \"rigid\"\nfile = \"arm.h5\"\ninitial_modal_velocities = [1.0]";
    let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", body);
    f.expect(
        &text,
        "initial_modal_velocities",
        ProblemKind::Conflict,
        &["`initial_modal_velocities` does not apply to a rigid body (it has no modes)"],
    );
}

#[test]
fn out_of_range_numbers_are_rejected() {
    let f = Folder::new();
    let cases: [(&str, &str, &str, &[&str]); 5] = [
        (
            "step = 1e-3",
            "step = 2.0",
            "step",
            &["longer than `end_time`"],
        ),
        (
            "end_time = 1.0",
            "end_time = -1.0",
            "end_time",
            &["positive number of seconds"],
        ),
        (
            "step = 1e-3",
            "step = 1e-3\nrho_inf = 1.5",
            "rho_inf",
            &["[0, 1]"],
        ),
        (
            "step = 1e-3",
            "step = 1e-3\noutput_every = 0",
            "output_every",
            &["≥ 1"],
        ),
        (
            "axis = [0.0, 0.0, 1.0]",
            "axis = [0.0, 0.0, 0.0]",
            "axis",
            &["non-zero direction"],
        ),
    ];
    for (old, new, at, needles) in cases {
        f.expect(&with(BASE, old, new), at, ProblemKind::OutOfRange, needles);
    }
    let text = with(
        BASE,
        "file = \"arm.h5\"",
        "file = \"arm.h5\"\ndamping = { modal = -0.1 }",
    );
    f.expect(
        &text,
        "damping",
        ProblemKind::OutOfRange,
        &["≥ 0", "damping ratio"],
    );
}

#[test]
fn all_problems_are_reported_in_file_order() {
    let f = Folder::new();
    let text = with(BASE, "step = 1e-3", "step = -1e-3");
    let text = with(&text, "mass = 2.0", "mass = -2.0");
    let text = with(&text, "quantity = \"position\"", "quantity = \"stresses\"");
    let err = f.parse(&text).expect_err("invalid");
    let lines: Vec<usize> = err.problems().iter().map(|p| p.location.line).collect();
    assert_eq!(
        lines,
        [
            line_of(&text, "step ="),
            line_of(&text, "mass ="),
            line_of(&text, "quantity =")
        ]
    );
    assert_eq!(err.to_string().lines().count(), 3, "{err}");
}

#[test]
fn columns_count_characters() {
    let f = Folder::new();
    let text = with(
        BASE,
        "name = \"tip\"",
        "name = \"tip\" # Spitze, Länge ü\nbad = 1",
    );
    let err = f.parse(&text).expect_err("invalid");
    let loc = &err.problems()[0].location;
    assert_eq!((loc.line, loc.column), (line_of(&text, "bad = 1"), 1));
    let text = with(BASE, "name = \"tip\"", "name = \"tïp\"");
    let err = f.parse(&text).expect_err("invalid");
    let loc = &err.problems()[0].location;
    assert_eq!(
        (loc.line, loc.column),
        (line_of(&text, "name = \"tïp\""), 8)
    );
    let text = with(BASE, "at = \"arm#4\"", "at = \"ärm#4\"");
    let scene_err = f.parse(&text).expect_err("invalid");
    assert!(
        scene_err.to_string().contains(&format!(
            ":{}:6: unknown body \"ärm\"",
            line_of(&text, "ärm")
        )),
        "{scene_err}"
    );
}

#[test]
fn full_order_and_gcms_bodies_take_their_keys_only() {
    let f = Folder::new();
    for (name, article) in [("acf", "an"), ("ffrf-full", "an"), ("linear", "a")] {
        let body = format!("formulation = \"{name}\"\nfile = \"arm.h5\"\nmodes = 4");
        let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", &body);
        f.expect(
            &text,
            "modes = 4",
            ProblemKind::Conflict,
            &[
                &format!("`modes` does not apply to {article} {name} body"),
                "every node of its mesh",
            ],
        );
    }
    let body = "formulation = \"gcms\"\nfile = \"arm.h5\"\ndamping = { modal = 0.01 }";
    let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", body);
    f.expect(
        &text,
        "damping",
        ProblemKind::BadChoice,
        &["a gcms body takes `damping = { rayleigh = [alpha, beta] }` only"],
    );
    let body = "formulation = \"acf\"";
    let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", body);
    f.expect(
        &text,
        "formulation = \"acf\"",
        ProblemKind::MissingKey,
        &["an acf body needs `file", "--for acf"],
    );
    // the valid forms are read with their formulation
    let body = "formulation = \"acf\"\nfile = \"arm.h5\"\ndamping = { rayleigh = [0.0, 1e-4] }";
    let text = with(BASE, "formulation = \"ffrf\"\nfile = \"arm.h5\"", body);
    let scene = f.parse(&text).unwrap();
    let arm = &scene.bodies[0];
    assert_eq!(arm.formulation(), crate::scene::Formulation::Acf);
    assert!(arm.formulation().is_full_order());
}

#[test]
fn geometric_stiffness_on_full_order_bodies_gives_the_formulations_own_reason() {
    let f = Folder::new();
    let body = |formulation: &str, key: &str| {
        with(
            BASE,
            "formulation = \"ffrf\"\nfile = \"arm.h5\"",
            &format!("formulation = \"{formulation}\"\nfile = \"arm.h5\"\n{key}"),
        )
    };
    for (formulation, needles) in [
        (
            "nonlinear",
            &["stiffening built in", "Green–Lagrange", "remove the key"][..],
        ),
        (
            "acf",
            &["no geometric stiffening", "Craig–Bampton", "\"nonlinear\""][..],
        ),
        (
            "linear",
            &["no geometric stiffening", "small displacements"][..],
        ),
        ("gcms", &["not for gcms"][..]),
    ] {
        let d = f.expect(
            &body(formulation, "geometric_stiffness = true"),
            "geometric_stiffness = ",
            ProblemKind::Conflict,
            needles,
        );
        assert!(
            d.message.contains("set it false") || d.message.contains("key false"),
            "{d:?}"
        );
        // an explicit false asks for nothing and is accepted on every formulation
        f.parse(&body(formulation, "geometric_stiffness = false"))
            .unwrap_or_else(|e| panic!("{formulation}: false is accepted: {e}"));
    }
    f.parse(&body("rigid", "geometric_stiffness = false"))
        .unwrap_or_else(|e| panic!("rigid: false is accepted: {e}"));
    f.parse(&body("ffrf-full", "geometric_stiffness = false"))
        .unwrap_or_else(|e| panic!("ffrf-full: false is accepted: {e}"));
    // the key list of a nonlinear body holds only keys it takes (no `damping`)
    let d = f.expect(
        &body("nonlinear", "modes = 4"),
        "modes = 4",
        ProblemKind::Conflict,
        &["`modes` does not apply to a nonlinear body", "markers"],
    );
    assert!(!d.message.contains("damping"), "{}", d.message);
}
