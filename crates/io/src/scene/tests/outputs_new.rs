//! The output keys a user plots with: `frame` of reactions and nodal displacements, orientation
//! quantities, node lists and nodes given by position — what they parse to and each message.

use super::{with, Folder, BASE};
use crate::scene::{MarkerRef, NodeSelection, OutputFrame, OutputTarget, ProblemKind, Quantity};

const TIP: &str = "at = \"arm#4\"\nquantity = \"position\"";

fn one_output(f: &Folder, body: &str) -> (OutputTarget, Quantity, OutputFrame) {
    let text = with(BASE, TIP, body);
    let scene = f.parse(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    let o = &scene.outputs[0];
    (o.target.value.clone(), o.quantity, o.frame)
}

#[test]
fn new_quantities_and_frames_parse() {
    let f = Folder::new();
    let (t, q, fr) = one_output(
        &f,
        "at = \"hinge\"\nquantity = \"reaction_force\"\nframe = \"marker\"",
    );
    assert_eq!(
        (t, q, fr),
        (
            OutputTarget::Joint("hinge".into()),
            Quantity::ReactionForce,
            OutputFrame::Marker
        )
    );
    let (_, _, fr) = one_output(&f, "at = \"hinge\"\nquantity = \"reaction_force\"");
    assert_eq!(fr, OutputFrame::Global);
    for (name, q) in [
        ("euler_parameters", Quantity::EulerParameters),
        ("tait_bryan", Quantity::TaitBryan),
    ] {
        let (t, got, _) = one_output(&f, &format!("at = \"crank:pin\"\nquantity = \"{name}\""));
        assert_eq!(got, q);
        assert!(matches!(t, OutputTarget::Marker(MarkerRef::Named { .. })));
    }
    let nodes =
        |body: &str| one_output(&f, &format!("{body}\nquantity = \"nodal_displacements\"")).0;
    assert_eq!(
        nodes("at = \"arm\""),
        OutputTarget::Nodes {
            body: "arm".into(),
            nodes: NodeSelection::All
        }
    );
    assert_eq!(
        nodes("at = \"arm:left\""),
        OutputTarget::Nodes {
            body: "arm".into(),
            nodes: NodeSelection::Named("left".into())
        }
    );
    assert_eq!(
        nodes("at = [\"arm#4\", \"arm@[1.0, 0, -2.5e-2]\", \"arm@~[0.2, 0, 0]\"]"),
        OutputTarget::Nodes {
            body: "arm".into(),
            nodes: NodeSelection::List(vec![
                MarkerRef::Node {
                    body: "arm".into(),
                    index: 4
                },
                MarkerRef::NodeAt {
                    body: "arm".into(),
                    point: [1.0, 0.0, -0.025],
                    nearest: false
                },
                MarkerRef::NodeAt {
                    body: "arm".into(),
                    point: [0.2, 0.0, 0.0],
                    nearest: true
                },
            ])
        }
    );
    let (_, _, fr) = one_output(
        &f,
        "at = \"arm\"\nquantity = \"nodal_displacements\"\nframe = \"body\"",
    );
    assert_eq!(fr, OutputFrame::Body);
    // a node by position works wherever a node index does
    let (t, _, _) = one_output(
        &f,
        "at = \"arm@[0.5, 0.05, 0.05]\"\nquantity = \"position\"",
    );
    assert_eq!(
        t,
        OutputTarget::Marker(MarkerRef::NodeAt {
            body: "arm".into(),
            point: [0.5, 0.05, 0.05],
            nearest: false
        })
    );
    // the nearest node at any distance: `@~`, written back the same way
    let (t, _, _) = one_output(
        &f,
        "at = \"arm@~[0.5, 0.05, 0.06]\"\nquantity = \"position\"",
    );
    let nearest = MarkerRef::NodeAt {
        body: "arm".into(),
        point: [0.5, 0.05, 0.06],
        nearest: true,
    };
    assert_eq!(t, OutputTarget::Marker(nearest.clone()));
    assert_eq!(nearest.to_string(), "arm@~[0.5, 0.05, 0.06]");
    assert_eq!(
        MarkerRef::NodeAt {
            body: "arm".into(),
            point: [0.5, 0.0, 1e-3],
            nearest: false
        }
        .to_string(),
        "arm@[0.5, 0, 0.001]"
    );
}

#[test]
fn frame_mistakes_are_named() {
    let f = Folder::new();
    let text = with(
        BASE,
        TIP,
        "at = \"hinge\"\nquantity = \"reaction_force\"\nframe = \"body\"",
    );
    f.expect(
        &text,
        "frame = \"body\"",
        ProblemKind::BadChoice,
        &["unknown `frame` \"body\"", "\"global\" or \"marker\""],
    );
    let text = with(
        BASE,
        TIP,
        "at = \"arm\"\nquantity = \"nodal_displacements\"\nframe = \"marker\"",
    );
    f.expect(
        &text,
        "frame = \"marker\"",
        ProblemKind::BadChoice,
        &["\"global\" or \"body\""],
    );
    let text = with(
        BASE,
        TIP,
        "at = \"arm#4\"\nquantity = \"position\"\nframe = \"marker\"",
    );
    f.expect(
        &text,
        "frame = \"marker\"",
        ProblemKind::Conflict,
        &["does not apply to a position output"],
    );
}

#[test]
fn node_list_and_position_mistakes_are_named() {
    let f = Folder::new();
    let q = "quantity = \"nodal_displacements\"";
    let cases: [(&str, ProblemKind, &[&str]); 8] = [
        (
            "at = [\"arm#4\", \"crank#1\"]",
            ProblemKind::UnknownReference,
            &["no mesh"],
        ),
        (
            "at = [\"arm#4\", \"arm:left\"]",
            ProblemKind::UnknownReference,
            &["is not a node", "\"<body>:<set>\""],
        ),
        ("at = []", ProblemKind::OutOfRange, &["empty list"]),
        (
            "at = \"crank\"",
            ProblemKind::UnknownReference,
            &["needs a body with a mesh", "\"crank\""],
        ),
        (
            "at = \"arm@[1, 0]\"",
            ProblemKind::UnknownReference,
            &[
                "a point [x, y, z]",
                "'@~' for the nearest node",
                "\"[1, 0]\"",
            ],
        ),
        (
            "at = \"arm@~[1, 0, 0, 0]\"",
            ProblemKind::UnknownReference,
            &["a point [x, y, z]", "\"[1, 0, 0, 0]\""],
        ),
        (
            "at = \"arm@1,0,0\"",
            ProblemKind::UnknownReference,
            &["after '@'"],
        ),
        (
            "at = \"crank@[0, 0, 0]\"",
            ProblemKind::UnknownReference,
            &["has no `file`"],
        ),
    ];
    for (at, kind, needles) in cases {
        let text = with(BASE, TIP, &format!("{at}\n{q}"));
        f.expect(&text, at, kind, needles);
    }
    let text = with(
        BASE,
        TIP,
        "at = \"crank@[0, 0, 0]\"\nquantity = \"position\"",
    );
    f.expect(
        &text,
        "at = \"crank@",
        ProblemKind::UnknownReference,
        &["has no mesh", "no node lies near"],
    );
    let text = with(BASE, TIP, "at = [\"arm#4\"]\nquantity = \"position\"");
    f.expect(
        &text,
        "at = [",
        ProblemKind::WrongType,
        &["a list of nodes is for nodal_displacements, stress, von_mises, principal_stress, strain and max_von_mises only"],
    );
}

#[test]
fn stress_quantities_parse_at_nodes_and_refuse_a_frame() {
    let f = Folder::new();
    for (name, q) in [
        ("stress", Quantity::Stress),
        ("von_mises", Quantity::VonMises),
        ("principal_stress", Quantity::PrincipalStress),
        ("strain", Quantity::Strain),
    ] {
        let (t, got, _) = one_output(&f, &format!("at = \"arm:left\"\nquantity = \"{name}\""));
        assert_eq!(got, q);
        assert_eq!(
            t,
            OutputTarget::Nodes {
                body: "arm".into(),
                nodes: NodeSelection::Named("left".into())
            }
        );
        let (t, _, _) = one_output(
            &f,
            &format!("at = [\"arm#4\", \"arm#2\"]\nquantity = \"{name}\""),
        );
        assert!(
            matches!(t, OutputTarget::Nodes { nodes: NodeSelection::List(ref l), .. } if l.len() == 2)
        );
        let (t, _, _) = one_output(&f, &format!("at = \"arm\"\nquantity = \"{name}\""));
        assert!(matches!(
            t,
            OutputTarget::Nodes {
                nodes: NodeSelection::All,
                ..
            }
        ));
    }
    assert!(Quantity::PLANNED.is_empty());
    let text = with(
        BASE,
        TIP,
        "at = \"arm#4\"\nquantity = \"stress\"\nframe = \"body\"",
    );
    f.expect(
        &text,
        "frame = ",
        ProblemKind::Conflict,
        &["`frame` does not apply to a stress output"],
    );
}

#[test]
fn stress_precision_parses_on_stress_outputs_and_is_refused_elsewhere() {
    use crate::scene::StressPrecision;
    let f = Folder::new();
    let precision = |extra: &str| {
        let text = with(
            BASE,
            TIP,
            &format!("at = \"arm\"\nquantity = \"von_mises\"{extra}"),
        );
        f.parse(&text)
            .unwrap_or_else(|e| panic!("{e}\n{text}"))
            .outputs[0]
            .stress_precision
    };
    assert_eq!(precision(""), StressPrecision::Double);
    assert_eq!(
        precision("\nstress_precision = \"double\""),
        StressPrecision::Double
    );
    assert_eq!(
        precision("\nstress_precision = \"single\""),
        StressPrecision::Single
    );
    let text = with(
        BASE,
        TIP,
        "at = \"arm#4\"\nquantity = \"stress\"\nstress_precision = \"half\"",
    );
    f.expect(
        &text,
        "\"half\"",
        ProblemKind::BadChoice,
        &[
            "`stress_precision` must be \"double\" (the body file's f64 rows, the default) or \
           \"single\" (rows rounded to f32, half the bytes read per step), found \"half\"",
        ],
    );
    let text = with(
        BASE,
        TIP,
        "at = \"arm#4\"\nquantity = \"position\"\nstress_precision = \"single\"",
    );
    f.expect(
        &text,
        "\"single\"",
        ProblemKind::Conflict,
        &[
            "`stress_precision` does not apply to a position output; it is a key of stress, \
           von_mises, principal_stress, strain and max_von_mises outputs",
        ],
    );
}

#[test]
fn stress_threads_parse_on_stress_outputs_and_are_refused_elsewhere_or_out_of_range() {
    let f = Folder::new();
    let threads = |extra: &str| {
        let text = with(
            BASE,
            TIP,
            &format!("at = \"arm\"\nquantity = \"max_von_mises\"{extra}"),
        );
        f.parse(&text)
            .unwrap_or_else(|e| panic!("{e}\n{text}"))
            .outputs[0]
            .stress_threads
    };
    assert_eq!(threads(""), 1);
    assert_eq!(threads("\nstress_threads = 2"), 2);
    assert_eq!(threads("\nstress_threads = 64"), 64);
    for n in ["0", "65", "-2"] {
        let text = with(
            BASE,
            TIP,
            &format!("at = \"arm#4\"\nquantity = \"stress\"\nstress_threads = {n}"),
        );
        f.expect(
            &text,
            &format!("stress_threads = {n}"),
            ProblemKind::OutOfRange,
            &[&format!(
                "`stress_threads` must be an integer from 1 (the default: the run's own \
                 thread) to 64, found {n}"
            )],
        );
    }
    let text = with(
        BASE,
        TIP,
        "at = \"arm#4\"\nquantity = \"velocity\"\nstress_threads = 2",
    );
    f.expect(
        &text,
        "stress_threads = 2",
        ProblemKind::Conflict,
        &["`stress_threads` does not apply to a velocity output; it is a key of stress"],
    );
}
