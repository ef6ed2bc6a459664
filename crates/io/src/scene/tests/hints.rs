//! "Did you mean" hints (crate::spelling): a misspelt key, value, formulation, quantity, body,
//! marker or drive profile names the closest valid spelling in its message; a name far from
//! every valid one gets no hint.

use super::{with, Folder, BASE};
use crate::scene::ProblemKind;

#[test]
fn a_misspelt_key_names_the_closest_key() {
    let f = Folder::new();
    let text = with(BASE, "step = 1e-3", "step = 1e-3\nrhoinf = 0.7");
    f.expect(
        &text,
        "rhoinf",
        ProblemKind::UnknownKey,
        &["unknown key `rhoinf` (did you mean `rho_inf`?); valid keys here: `end_time`"],
    );
    // a table name at the top level
    let text = with(BASE, "[[output]]", "[[outputs]]");
    f.expect(
        &text,
        "[[outputs]]",
        ProblemKind::UnknownKey,
        &["unknown key `outputs` (did you mean `output`?)"],
    );
    // far from every key: the list only
    let text = with(BASE, "step = 1e-3", "step = 1e-3\ncolour = 1");
    let d = f.expect(&text, "colour", ProblemKind::UnknownKey, &["`colour`"]);
    assert!(!d.message.contains("did you mean"), "{}", d.message);
}

#[test]
fn a_misspelt_choice_names_the_closest_value() {
    let f = Folder::new();
    let text = with(BASE, "kind = \"revolute\"", "kind = \"revolut\"");
    f.expect(
        &text,
        "revolut",
        ProblemKind::BadChoice,
        &["unknown value `revolut` (did you mean `revolute`?); valid values: `spherical`"],
    );
    let text = with(
        BASE,
        "integrator = \"generalized-alpha\"",
        "integrator = \"generalised-alpha\"",
    );
    f.expect(
        &text,
        "integrator",
        ProblemKind::BadChoice,
        &["(did you mean `generalized-alpha`?)"],
    );
}

#[test]
fn a_misspelt_formulation_or_quantity_names_the_closest() {
    let f = Folder::new();
    let text = with(BASE, "formulation = \"ffrf\"", "formulation = \"ffr\"");
    f.expect(
        &text,
        "formulation = \"ffr\"",
        ProblemKind::BadChoice,
        &["unknown formulation \"ffr\" (did you mean \"ffrf\"?); available: "],
    );
    // case differences count nothing
    let text = with(BASE, "formulation = \"rigid\"", "formulation = \"Rigid\"");
    f.expect(
        &text,
        "Rigid",
        ProblemKind::BadChoice,
        &["(did you mean \"rigid\"?)"],
    );
    let text = with(BASE, "quantity = \"position\"", "quantity = \"positon\"");
    f.expect(
        &text,
        "positon",
        ProblemKind::BadChoice,
        &["unknown output quantity \"positon\" (did you mean \"position\"?); available: "],
    );
    let text = with(BASE, "quantity = \"position\"", "quantity = \"colour\"");
    let d = f.expect(&text, "colour", ProblemKind::BadChoice, &["\"colour\""]);
    assert!(!d.message.contains("did you mean"), "{}", d.message);
}

#[test]
fn a_misspelt_body_or_marker_names_the_closest() {
    let f = Folder::new();
    let text = with(BASE, "\"arm:left\"", "\"armm:left\"");
    f.expect(
        &text,
        "armm:left",
        ProblemKind::UnknownReference,
        &["unknown body \"armm\" (did you mean \"arm\"?) in \"armm:left\"; bodies: arm, crank"],
    );
    let text = with(BASE, "\"arm:right\"", "\"crank:pn\"");
    f.expect(
        &text,
        "crank:pn",
        ProblemKind::UnknownReference,
        &["has no marker \"pn\" (did you mean \"pin\"?)"],
    );
}

#[test]
fn a_misspelt_drive_profile_names_the_closest() {
    let f = Folder::new();
    let text = with(
        BASE,
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0.0, 0.0, 1.0]\ndrive = { velocity = { profile = \"step\", table = [[0.0, 1.0]] } }",
    );
    f.expect(
        &text,
        "profile = \"step\"",
        ProblemKind::BadChoice,
        &["unknown drive profile \"step\" (did you mean \"steps\"?); valid profiles: "],
    );
}
