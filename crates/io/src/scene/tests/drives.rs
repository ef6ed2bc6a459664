//! `drive = { ... }` of a joint: the valid forms and one test per message.

use super::{with, Folder, BASE};
use crate::scene::{DriveLevel, DriveProfile, JointKind, ProblemKind};

const HINGE: &str = "axis = [0.0, 0.0, 1.0]\n";

fn driven(drive: &str) -> String {
    with(BASE, HINGE, &format!("{HINGE}drive = {drive}\n"))
}

#[test]
fn valid_drives_parse_into_level_profile_and_coordinate() {
    let f = Folder::new();
    let cases: [(&str, DriveLevel, DriveProfile); 6] = [
        (
            "{ velocity = 20 }",
            DriveLevel::Velocity,
            DriveProfile::Constant(20.0),
        ),
        (
            "{ coordinate = \"angle\", velocity = { profile = \"spin-up\", value = 314.0, duration = 0.5 } }",
            DriveLevel::Velocity,
            DriveProfile::SpinUp {
                value: 314.0,
                duration: 0.5,
            },
        ),
        (
            "{ position = { profile = \"harmonic\", amplitude = 0.2, frequency = 2.0 } }",
            DriveLevel::Position,
            DriveProfile::Harmonic {
                amplitude: 0.2,
                frequency: 2.0,
                phase: 0.0,
            },
        ),
        (
            "{ acceleration = { profile = \"ramp\", value = 5.0, duration = 0.1 }, initial_velocity = 1.5 }",
            DriveLevel::Acceleration {
                initial_velocity: 1.5,
            },
            DriveProfile::Ramp {
                value: 5.0,
                duration: 0.1,
            },
        ),
        (
            "{ position = { table = [[0, 0], [0.5, 1.0], [1.0, 0.0]] } }",
            DriveLevel::Position,
            DriveProfile::Table(vec![[0.0, 0.0], [0.5, 1.0], [1.0, 0.0]]),
        ),
        (
            "{ velocity = { profile = \"constant\", value = -3.0 } }",
            DriveLevel::Velocity,
            DriveProfile::Constant(-3.0),
        ),
    ];
    for (text, level, profile) in cases {
        let scene = f
            .parse(&driven(text))
            .unwrap_or_else(|e| panic!("{text}: {e}"));
        let d = scene.joints[0]
            .drive
            .as_ref()
            .expect("a drive")
            .value
            .clone();
        assert_eq!(d.coordinate, 5, "{text}");
        assert_eq!(d.level, level, "{text}");
        assert_eq!(d.profile, profile, "{text}");
    }
    // prismatic travel, cylindrical by name, generic axis
    let text = with(
        &driven("{ velocity = 0.1 }"),
        "kind = \"revolute\"",
        "kind = \"prismatic\"",
    );
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.joints[0].drive.as_ref().unwrap().value.coordinate, 2);
    let text = with(
        &driven("{ coordinate = \"travel\", velocity = 0.1 }"),
        "kind = \"revolute\"",
        "kind = \"cylindrical\"",
    );
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.joints[0].drive.as_ref().unwrap().value.coordinate, 2);
    let text = with(
        &driven("{ coordinate = \"ry\", velocity = 0.1 }"),
        "kind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]",
        "kind = \"generic\"\nbetween = [\"ground\", \"arm:left\"]\nlock = [true, true, true, true, false, true]",
    );
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert!(matches!(scene.joints[0].kind, JointKind::Generic { .. }));
    assert_eq!(scene.joints[0].drive.as_ref().unwrap().value.coordinate, 4);
}

#[test]
fn a_locked_or_unknown_coordinate_is_refused_with_the_free_ones() {
    let f = Folder::new();
    f.expect(
        &driven("{ coordinate = \"travel\", velocity = 1.0 }"),
        "drive",
        ProblemKind::BadChoice,
        &["a revolute joint locks `travel`", "leaves free: angle"],
    );
    f.expect(
        &driven("{ coordinate = \"spin\", velocity = 1.0 }"),
        "drive",
        ProblemKind::BadChoice,
        &["unknown drive coordinate \"spin\"", "leaves free: angle"],
    );
    let text = with(
        &driven("{ velocity = 1.0 }"),
        "kind = \"revolute\"",
        "kind = \"cylindrical\"",
    );
    f.expect(
        &text,
        "drive",
        ProblemKind::MissingKey,
        &["several coordinates free", "\"angle\", \"travel\""],
    );
    let text = with(
        &driven("{ velocity = 1.0 }"),
        "kind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]",
        "kind = \"generic\"\nbetween = [\"ground\", \"arm:left\"]\nlock = [true, true, true, true, true, false]",
    );
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.joints[0].drive.as_ref().unwrap().value.coordinate, 5);
    let text = with(
        &text,
        "{ velocity = 1.0 }",
        "{ coordinate = \"x\", velocity = 1.0 }",
    );
    f.expect(
        &text,
        "drive",
        ProblemKind::BadChoice,
        &["a generic joint locks `x`", "leaves free: rz"],
    );
}

#[test]
fn a_drive_on_a_joint_without_free_coordinates_is_refused() {
    let f = Folder::new();
    let text = with(
        &driven("{ velocity = 1.0 }"),
        "kind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\naxis = [0.0, 0.0, 1.0]",
        "kind = \"spherical\"\nbetween = [\"ground\", \"arm:left\"]",
    );
    f.expect(
        &text,
        "drive",
        ProblemKind::Conflict,
        &[
            "a spherical joint has no coordinate a drive can prescribe",
            "kind = \"generic\"",
        ],
    );
}

#[test]
fn levels_must_be_exactly_one_and_initial_velocity_needs_acceleration() {
    let f = Folder::new();
    f.expect(
        &driven("{ coordinate = \"angle\" }"),
        "drive",
        ProblemKind::MissingKey,
        &["one of `position`, `velocity` or `acceleration`"],
    );
    f.expect(
        &driven("{ position = 0.0, velocity = 1.0 }"),
        "drive",
        ProblemKind::Conflict,
        &["both `position` and `velocity`; keep one"],
    );
    f.expect(
        &driven("{ velocity = 1.0, initial_velocity = 2.0 }"),
        "drive",
        ProblemKind::Conflict,
        &["`initial_velocity` applies to an `acceleration` drive only"],
    );
    f.expect(
        &driven("{ velocity = 1.0, speed = 2.0 }"),
        "drive",
        ProblemKind::UnknownKey,
        &["unknown key `speed`", "coordinate", "initial_velocity"],
    );
}

#[test]
fn profile_mistakes_name_the_profile_and_its_keys() {
    let f = Folder::new();
    f.expect(
        &driven("{ velocity = { profile = \"sine\", amplitude = 1.0 } }"),
        "drive",
        ProblemKind::BadChoice,
        &[
            "unknown drive profile \"sine\"",
            "constant, ramp, spin-up, smooth-step, harmonic, table, steps",
        ],
    );
    f.expect(
        &driven("{ velocity = { profile = \"ramp\", value = 1.0 } }"),
        "drive",
        ProblemKind::MissingKey,
        &[
            "a \"ramp\" drive profile needs `duration`",
            "profile, value, duration",
        ],
    );
    f.expect(
        &driven("{ velocity = { profile = \"spin-up\", value = 1.0, duration = 0.5, frequency = 2.0 } }"),
        "drive",
        ProblemKind::Conflict,
        &["`frequency` does not apply to a \"spin-up\" drive profile"],
    );
    f.expect(
        &driven("{ velocity = { profile = \"spin-up\", value = 1.0, duration = 0.0 } }"),
        "drive",
        ProblemKind::OutOfRange,
        &["`duration` must be a positive number in s, found 0"],
    );
    f.expect(
        &driven("{ velocity = { profile = \"harmonic\", amplitude = 1.0, frequency = -2.0 } }"),
        "drive",
        ProblemKind::OutOfRange,
        &["`frequency` must be a positive number in Hz"],
    );
    f.expect(
        &driven("{ velocity = { value = 1.0 } }"),
        "drive",
        ProblemKind::MissingKey,
        &["needs `profile` = one of"],
    );
    f.expect(
        &driven("{ velocity = { wobble = 1.0 } }"),
        "drive",
        ProblemKind::UnknownKey,
        &["unknown key `wobble`", "profile"],
    );
    f.expect(
        &driven("{ velocity = \"fast\" }"),
        "drive",
        ProblemKind::WrongType,
        &["a number (constant) or a table"],
    );
}

#[test]
fn wrong_table_shapes_are_refused_with_the_row() {
    let f = Folder::new();
    f.expect(
        &driven("{ position = { table = [[0, 0]] } }"),
        "drive",
        ProblemKind::BadTable,
        &["at least 2 rows [t, value]", "found 1"],
    );
    f.expect(
        &driven("{ position = { table = [[0, 0], [0.5, 1.0, 2.0]] } }"),
        "drive",
        ProblemKind::BadTable,
        &["row 2 of the drive `table` has 3 entries; each row is [t, value]"],
    );
    f.expect(
        &driven("{ position = { table = [[0.1, 0], [0.5, 1.0]] } }"),
        "drive",
        ProblemKind::BadTable,
        &["starts at t = 0 s; its first row has t = 0.1"],
    );
    f.expect(
        &driven("{ position = { table = [[0, 0], [0.5, 1.0], [0.5, 2.0]] } }"),
        "drive",
        ProblemKind::BadTable,
        &["must increase strictly: row 3 has t = 0.5 after t = 0.5"],
    );
    f.expect(
        &driven("{ position = { profile = \"table\" } }"),
        "drive",
        ProblemKind::MissingKey,
        &["needs `table` = [[t, value], ...]"],
    );
}

#[test]
fn drive_output_needs_a_driven_joint_and_joint_coordinates_any_joint() {
    let f = Folder::new();
    let out = "[[output]]\nname = \"tip\"\nat = \"arm#4\"\nquantity = \"position\"\n";
    let text = with(
        BASE,
        out,
        &format!("{out}\n[[output]]\nname = \"motor\"\nat = \"hinge\"\nquantity = \"drive\"\n"),
    );
    f.expect(
        &text,
        "at = \"hinge\"",
        ProblemKind::UnknownReference,
        &[
            "drive is measured at a driven joint",
            "joint \"hinge\" has no `drive`",
        ],
    );
    let text = with(
        &text,
        "quantity = \"drive\"",
        "quantity = \"joint_coordinates\"",
    );
    f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
    let text = with(
        &driven("{ velocity = 1.0 }"),
        out,
        &format!("{out}\n[[output]]\nname = \"motor\"\nat = \"hinge\"\nquantity = \"drive\"\n"),
    );
    f.parse(&text).unwrap_or_else(|e| panic!("{e}"));
}
