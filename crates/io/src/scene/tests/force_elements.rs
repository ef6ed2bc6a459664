//! Ground frames (`[[ground]]`, `"ground:<name>"`), bushings, per-axis spring-dampers and the
//! `force` output: what they parse to, and each of their messages.

use super::{with, Folder, BASE};
use crate::scene::{
    DriveProfile, ForceFrame, ForceKind, LoadHistory, MarkerRef, Orientation, OutputFrame,
    OutputTarget, ProblemKind, Quantity,
};

const POINT: &str = "[[force]]\nkind = \"point\"\nat = \"arm:right\"\nvalue = [0.0, -100.0, 0.0]\n";

/// BASE with two ground frames and `force` in place of its point load.
fn scene(force: &str) -> String {
    let grounds = "[[ground]]\nname = \"bearing_a\"\nposition = [0.0, 0.0, -0.5]\n\n\
                   [[ground]]\nname = \"tilted\"\norientation = { axis = [0, 0, 1], angle_deg = 90 }\n\n";
    with(BASE, POINT, &format!("{grounds}{force}"))
}

const BUSHING: &str = "[[force]]\nname = \"mount\"\nkind = \"bushing\"\nbetween = [\"ground:bearing_a\", \"crank:pin\"]\nstiffness = [1e6, 2e6, 3e6, 10, 20, 30]\n";

#[test]
fn ground_frames_bushings_and_per_axis_springs_parse() {
    let f = Folder::new();
    let text = scene(&format!(
        "{BUSHING}damping = [1, 2, 3, 0.1, 0.2, 0.3]\npreload = [0, 0, -5, 0, 0, 0]\n\
         offset = [0, 0, 0.001, 0, 0, 0]\nframe = \"global\"\n\n\
         [[force]]\nname = \"bearing\"\nkind = \"spring-damper\"\nbetween = [\"ground:tilted\", \"arm:right\"]\n\
         stiffness = [2e8, 2e8, 0]\ndamping = 50\n\n\
         [[force]]\nkind = \"bushing\"\nbetween = [\"arm:left\", \"crank\"]\nstiffness = [1, 1, 1, 1, 1, 1]\n"
    ));
    let s = f.parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(s.grounds.len(), 2);
    assert_eq!(s.ground("bearing_a").unwrap().position, [0.0, 0.0, -0.5]);
    assert!(matches!(
        s.ground("tilted").unwrap().orientation,
        Orientation::AxisAngle { .. }
    ));
    let ForceKind::Bushing(b) = &s.forces[0].kind else {
        panic!("{:?}", s.forces[0].kind)
    };
    assert_eq!(
        b.between[0].value,
        MarkerRef::GroundFrame {
            name: "bearing_a".into()
        }
    );
    assert_eq!(b.between[0].value.to_string(), "ground:bearing_a");
    assert_eq!(b.stiffness, [1e6, 2e6, 3e6, 10.0, 20.0, 30.0]);
    assert_eq!(b.damping, [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
    assert_eq!(b.preload[2], -5.0);
    assert_eq!(b.offset, Some([0.0, 0.0, 0.001, 0.0, 0.0, 0.0]));
    assert_eq!(b.frame, ForceFrame::Global);
    let ForceKind::AxisSpringDamper(a) = &s.forces[1].kind else {
        panic!("{:?}", s.forces[1].kind)
    };
    assert_eq!(a.stiffness, [2e8, 2e8, 0.0]);
    assert_eq!(a.damping, [50.0; 3]);
    // defaults: marker axes, no damping, no preload, relaxed in the initial pose
    let ForceKind::Bushing(b) = &s.forces[2].kind else {
        panic!()
    };
    assert_eq!(
        (b.frame, b.damping, b.preload, b.offset),
        (ForceFrame::Marker, [0.0; 6], [0.0; 6], None)
    );
}

#[test]
fn ground_frames_serve_joints_and_outputs_and_force_outputs_parse() {
    let f = Folder::new();
    let text = with(
        &scene(BUSHING),
        "between = [\"ground\", \"arm:left\"]",
        "between = [\"ground:tilted\", \"arm:left\"]",
    );
    let text = with(
        &text,
        "at = \"arm#4\"\nquantity = \"position\"",
        "at = \"ground:bearing_a\"\nquantity = \"position\"\n\n\
         [[output]]\nname = \"mount_load\"\nat = \"mount\"\nquantity = \"force\"\nframe = \"marker\"",
    );
    let s = f.parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(
        s.joints[0].between[0].value,
        MarkerRef::GroundFrame {
            name: "tilted".into()
        }
    );
    assert_eq!(
        s.outputs[0].target.value,
        OutputTarget::Marker(MarkerRef::GroundFrame {
            name: "bearing_a".into()
        })
    );
    let o = &s.outputs[1];
    assert_eq!(
        (&o.target.value, o.quantity, o.frame),
        (
            &OutputTarget::Force("mount".into()),
            Quantity::Force,
            OutputFrame::Marker
        )
    );
}

#[test]
fn unknown_ground_frames_list_the_defined_ones() {
    let f = Folder::new();
    let text = scene(&BUSHING.replace("ground:bearing_a", "ground:bearing_b"));
    f.expect(
        &text,
        "between = [\"ground:bearing_b\"",
        ProblemKind::UnknownReference,
        &[
            "unknown ground frame \"bearing_b\"",
            "ground frames: bearing_a, tilted",
        ],
    );
    let text = with(
        BASE,
        "between = [\"ground\", \"arm:left\"]",
        "between = [\"ground:a\", \"arm:left\"]",
    );
    f.expect(
        &text,
        "ground:a",
        ProblemKind::UnknownReference,
        &[
            "unknown ground frame \"a\"",
            "none (define one with a [[ground]] table",
        ],
    );
}

#[test]
fn ground_frame_table_errors() {
    let f = Folder::new();
    let text = scene("").replace("name = \"tilted\"", "name = \"bearing_a\"");
    f.expect(
        &text,
        "name = \"bearing_a\"\norientation",
        ProblemKind::Duplicate,
        &["ground frame name \"bearing_a\" is used twice"],
    );
    let text = scene("").replace(
        "angle_deg = 90 }",
        "angle_deg = 90, euler_parameters = [1, 0, 0, 0] }",
    );
    f.expect(
        &text,
        "orientation = { axis",
        ProblemKind::Conflict,
        &["mixes several forms"],
    );
    let text = scene("").replace(
        "name = \"tilted\"",
        "name = \"tilted\"\nvelocity = [1, 0, 0]",
    );
    f.expect(
        &text,
        "velocity",
        ProblemKind::UnknownKey,
        &["`name`, `position`, `orientation`"],
    );
    let text = scene("").replace("name = \"tilted\"", "name = \"a b\"");
    f.expect(&text, "name = \"a b\"", ProblemKind::BadName, &["\"a b\""]);
}

#[test]
fn joints_and_points_refuse_ground_only() {
    let f = Folder::new();
    let text = with(
        &scene(""),
        "between = [\"ground\", \"arm:left\"]",
        "between = [\"ground:tilted\", \"ground:bearing_a\"]",
    );
    f.expect(
        &text,
        "between = [\"ground:tilted\"",
        ProblemKind::UnknownReference,
        &["between ground and ground connects nothing"],
    );
    let text = scene(&POINT.replace("arm:right", "ground:tilted"));
    f.expect(
        &text,
        "at = \"ground:tilted\"",
        ProblemKind::UnknownReference,
        &["a point force at the ground frame \"ground:tilted\" acts on nothing"],
    );
}

#[test]
fn bushing_key_errors() {
    let f = Folder::new();
    let bad = |old: &str, new: &str| scene(&with(BUSHING, old, new));
    let k = "stiffness = [1e6, 2e6, 3e6, 10, 20, 30]";
    f.expect(
        &bad(k, "stiffness = [1e6, 2e6, 3e6]"),
        "stiffness",
        ProblemKind::WrongType,
        &[
            "`stiffness` of a bushing is [x, y, z, rx, ry, rz]",
            "found 3 numbers",
        ],
    );
    f.expect(
        &bad(k, "stiffness = 1e6"),
        "stiffness",
        ProblemKind::WrongType,
        &["six numbers", "different units"],
    );
    f.expect(
        &bad(k, "stiffness = [1e6, 2e6, -3e6, 10, 20, 30]"),
        "stiffness",
        ProblemKind::OutOfRange,
        &["`stiffness` must be finite and ≥ 0", "N·m/rad"],
    );
    f.expect(
        &bad(k, "stiffness = [1, 1, 1, 1, 1, 1]\npreload = [1, 2]"),
        "preload",
        ProblemKind::WrongType,
        &["`preload` of a bushing", "found 2 numbers"],
    );
    f.expect(
        &bad(k, "stiffness = [1, 1, 1, 1, 1, 1]\nlength = 0.1"),
        "length",
        ProblemKind::Conflict,
        &[
            "`length` does not apply to a bushing force",
            "preload",
            "offset",
        ],
    );
    f.expect(
        &bad(k, "damping = [1, 1, 1, 1, 1, 1]"),
        "kind = \"bushing\"",
        ProblemKind::MissingKey,
        &["a bushing force needs `stiffness = [x, y, z, rx, ry, rz]`"],
    );
    f.expect(
        &bad(k, "stiffness = [1, 1, 1, 1, 1, 1]\nframe = \"body\""),
        "frame = \"body\"",
        ProblemKind::BadChoice,
        &["`global`", "`marker`"],
    );
}

#[test]
fn per_axis_spring_damper_errors() {
    let f = Folder::new();
    let spring = "[[force]]\nkind = \"spring-damper\"\nbetween = [\"ground:bearing_a\", \"arm:right\"]\nstiffness = [2e8, 2e8, 0]\n";
    f.expect(
        &scene(&format!("{spring}length = 0.5\n")),
        "length",
        ProblemKind::Conflict,
        &["`length` does not apply to a spring-damper with per-axis `stiffness"],
    );
    f.expect(
        &scene(&spring.replace("[2e8, 2e8, 0]", "[2e8, 2e8]")),
        "stiffness",
        ProblemKind::WrongType,
        &["`stiffness` is [x, y, z] in N/m per global axis, found 2 numbers"],
    );
    f.expect(
        &scene(&format!("{spring}damping = [1, 2]\n")),
        "damping",
        ProblemKind::WrongType,
        &["`damping` is one number or [x, y, z] in N·s/m, found 2 numbers"],
    );
    f.expect(
        &scene(&format!("{spring}preload = [1, 2, 3, 4, 5, 6]\n")),
        "preload",
        ProblemKind::Conflict,
        &["`preload` does not apply to a spring-damper force"],
    );
}

#[test]
fn force_output_errors() {
    let f = Folder::new();
    let out = |body: &str| {
        with(
            &scene(BUSHING),
            "at = \"arm#4\"\nquantity = \"position\"",
            body,
        )
    };
    f.expect(
        &out("at = \"mont\"\nquantity = \"force\""),
        "at = \"mont\"",
        ProblemKind::UnknownReference,
        &["there is no force \"mont\"", "forces: mount"],
    );
    f.expect(
        &out("at = \"mount\"\nquantity = \"force\"\nframe = \"body\""),
        "frame = \"body\"",
        ProblemKind::BadChoice,
        &["unknown `frame` \"body\" for a force output", "\"marker\""],
    );
    f.expect(
        &out("at = \"crank:pin\"\nquantity = \"position\"\nframe = \"marker\""),
        "frame = \"marker\"",
        ProblemKind::Conflict,
        &["reaction_force and force"],
    );
}

#[test]
fn a_profile_scales_a_point_load_and_its_end_value_defaults_to_one() {
    let f = Folder::new();
    let smooth = with(
        BASE,
        POINT,
        &format!("{POINT}profile = {{ profile = \"smooth-step\", duration = 0.05 }}\n"),
    );
    let s = f.parse(&smooth).unwrap_or_else(|e| panic!("{e}\n{smooth}"));
    let ForceKind::Point(p) = &s.forces[0].kind else {
        panic!("{:?}", s.forces[0].kind)
    };
    assert_eq!(
        p.history,
        LoadHistory::Profiled {
            value: [0.0, -100.0, 0.0],
            profile: DriveProfile::SpinUp {
                value: 1.0,
                duration: 0.05
            }
        }
    );
    let harmonic = with(
        BASE,
        POINT,
        &format!(
            "{POINT}profile = {{ profile = \"harmonic\", amplitude = 0.5, frequency = 20 }}\n"
        ),
    );
    let s = f
        .parse(&harmonic)
        .unwrap_or_else(|e| panic!("{e}\n{harmonic}"));
    let ForceKind::Point(p) = &s.forces[0].kind else {
        panic!()
    };
    assert!(matches!(
        p.history,
        LoadHistory::Profiled {
            profile: DriveProfile::Harmonic { frequency, .. },
            ..
        } if frequency == 20.0
    ));
}

#[test]
fn load_profile_errors_name_the_key_and_what_to_do() {
    let f = Folder::new();
    let table =
        "[[force]]\nkind = \"point\"\nat = \"arm:right\"\ntable = [[0, 0, 0, 0], [1, 0, -1, 0]]\n";
    f.expect(
        &with(
            BASE,
            POINT,
            &format!("{table}profile = {{ profile = \"ramp\", duration = 1 }}\n"),
        ),
        "profile =",
        ProblemKind::Conflict,
        &["scales its `value` by `profile`", "drop `profile`"],
    );
    f.expect(
        &with(
            BASE,
            POINT,
            &format!("{POINT}profile = {{ profile = \"smoothstep\", duration = 1 }}\n"),
        ),
        "profile =",
        ProblemKind::BadChoice,
        &["unknown load profile \"smoothstep\"", "smooth-step"],
    );
    f.expect(
        &with(
            BASE,
            POINT,
            &format!("{POINT}profile = {{ profile = \"ramp\" }}\n"),
        ),
        "profile =",
        ProblemKind::MissingKey,
        &["a \"ramp\" load profile needs `duration`"],
    );
    f.expect(
        &scene(&format!("{BUSHING}profile = 2.0\n")),
        "profile = 2.0",
        ProblemKind::Conflict,
        &["`profile` does not apply to a bushing force"],
    );
}
