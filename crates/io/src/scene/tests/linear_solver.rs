//! `linear_solver` / `linear_tolerance` of `[simulation.newton]`: valid values parse, defaults
//! are filled in, bad values, out-of-range tolerances and a tolerance for the direct solver are
//! reported at their line.

use super::{with, Folder, BASE};
use crate::scene::{LinearSolverKind, Newton, ProblemKind};

/// The end of `[simulation]` in [`BASE`], where a `[simulation.newton]` table is inserted.
const SIM_END: &str = "integrator = \"generalized-alpha\"\n";

/// [`BASE`] with a `[simulation.newton]` table holding `keys` (one per line).
fn with_newton_table(keys: &str) -> String {
    with(
        BASE,
        SIM_END,
        &format!("{SIM_END}\n[simulation.newton]\n{keys}\n"),
    )
}

fn newton_of(f: &Folder, text: &str) -> Newton {
    f.parse(text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
        .simulation
        .newton
}

#[test]
fn valid_linear_solver_settings_parse() {
    let f = Folder::new();
    let n = newton_of(
        &f,
        &with_newton_table("linear_solver = \"iterative\"\nlinear_tolerance = 1e-6"),
    );
    assert_eq!(
        (n.linear_solver, n.linear_tolerance),
        (LinearSolverKind::Iterative, 1e-6)
    );
    // the bound itself is accepted
    let n = newton_of(
        &f,
        &with_newton_table("linear_solver = \"iterative\"\nlinear_tolerance = 0.1"),
    );
    assert_eq!(n.linear_tolerance, 0.1);
    // iterative without a tolerance: the default
    let n = newton_of(&f, &with_newton_table("linear_solver = \"iterative\""));
    assert_eq!(
        (n.linear_solver, n.linear_tolerance),
        (LinearSolverKind::Iterative, 1e-6)
    );
    // direct, written out, next to the other Newton keys
    let n = newton_of(
        &f,
        &with_newton_table("tolerance = 1e-9\nlinear_solver = \"direct\""),
    );
    assert_eq!(
        (n.linear_solver, n.tolerance, n.max_iterations),
        (LinearSolverKind::Direct, 1e-9, 12)
    );
    // the inline-table form
    let text = with(
        BASE,
        SIM_END,
        &format!(
            "{SIM_END}newton = {{ linear_solver = \"iterative\", linear_tolerance = 1e-10 }}\n"
        ),
    );
    let n = newton_of(&f, &text);
    assert_eq!(
        (n.linear_solver, n.linear_tolerance),
        (LinearSolverKind::Iterative, 1e-10)
    );
}

#[test]
fn linear_solver_defaults_to_direct() {
    let f = Folder::new();
    let n = newton_of(&f, BASE);
    assert_eq!(
        (n.linear_solver, n.linear_tolerance),
        (LinearSolverKind::Direct, 1e-6)
    );
    let n = newton_of(&f, &with_newton_table("max_iterations = 20"));
    assert_eq!(
        (n.linear_solver, n.linear_tolerance),
        (LinearSolverKind::Direct, 1e-6)
    );
}

#[test]
fn unknown_linear_solver_lists_the_choices() {
    let f = Folder::new();
    let text = with_newton_table("tolerance = 1e-9\nlinear_solver = \"cg\"");
    f.expect(
        &text,
        "linear_solver",
        ProblemKind::BadChoice,
        &["`cg`", "`direct`", "`iterative`"],
    );
}

#[test]
fn linear_tolerance_of_the_wrong_type_is_rejected() {
    let f = Folder::new();
    let text = with_newton_table("linear_solver = \"iterative\"\nlinear_tolerance = \"1e-8\"");
    f.expect(
        &text,
        "linear_tolerance",
        ProblemKind::WrongType,
        &["expected a number"],
    );
}

#[test]
fn out_of_range_linear_tolerance_is_rejected() {
    let f = Folder::new();
    for bad in ["0.0", "-1e-8", "0.5", "1", "nan", "inf"] {
        let text = with_newton_table(&format!(
            "linear_solver = \"iterative\"\nlinear_tolerance = {bad}"
        ));
        let d = f.expect(
            &text,
            "linear_tolerance",
            ProblemKind::OutOfRange,
            &["`newton.linear_tolerance`", "(0, 0.1]", "found"],
        );
        assert_eq!(
            f.parse(&text).unwrap_err().problems().len(),
            1,
            "{}",
            d.message
        );
    }
}

#[test]
fn linear_tolerance_with_the_direct_solver_is_rejected() {
    let f = Folder::new();
    let text = with_newton_table("linear_solver = \"direct\"\nlinear_tolerance = 1e-6");
    f.expect(
        &text,
        "linear_tolerance",
        ProblemKind::Conflict,
        &[
            "only applies to linear_solver = \"iterative\"",
            "`linear_solver` is \"direct\";",
            "remove linear_tolerance",
        ],
    );
    // the default solver is direct too
    let text = with_newton_table("tolerance = 1e-9\nlinear_tolerance = 1e-6");
    f.expect(
        &text,
        "linear_tolerance",
        ProblemKind::Conflict,
        &[
            "only applies to linear_solver = \"iterative\"",
            "\"direct\" by default",
        ],
    );
}

#[test]
fn misspelt_linear_keys_list_the_valid_keys() {
    let f = Folder::new();
    let text = with_newton_table("linear_solve = \"iterative\"");
    f.expect(
        &text,
        "linear_solve",
        ProblemKind::UnknownKey,
        &[
            "`linear_solve`",
            "valid keys here",
            "`linear_solver`",
            "`linear_tolerance`",
        ],
    );
    let text = with_newton_table("linear_solver = \"iterative\"\ncg_tolerance = 1e-8");
    f.expect(
        &text,
        "cg_tolerance",
        ProblemKind::UnknownKey,
        &["`cg_tolerance`", "`linear_tolerance`"],
    );
}

#[test]
fn broyden_updates_parse_and_a_huge_count_is_rejected() {
    let f = Folder::new();
    assert_eq!(
        newton_of(&f, &with_newton_table("tolerance = 1e-9")).broyden_updates,
        0
    );
    let n = newton_of(&f, &with_newton_table("broyden_updates = 8"));
    assert_eq!(n.broyden_updates, 8);
    assert_eq!(
        newton_of(&f, &with_newton_table("broyden_updates = 64")).broyden_updates,
        64
    );
    let text = with_newton_table("broyden_updates = 65");
    f.expect(
        &text,
        "broyden_updates",
        ProblemKind::OutOfRange,
        &["`newton.broyden_updates`", "[0, 64]", "found 65"],
    );
}
