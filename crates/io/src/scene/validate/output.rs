//! `[[output]]`: a quantity, where it is measured and in which axes; the target's kind must fit
//! the quantity (a marker for kinematics, a joint for reactions, a flexible body for modal
//! coordinates, a body or "system" for energy, "system" for work, mesh nodes of one body for
//! nodal displacements, a force for `force`).

use toml::Spanned;

use super::values::list;
use super::{names, refs, Checked, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::{RawAt, RawOutput};
use crate::scene::schema::{
    Body, Force, Joint, MarkerRef, NodeSelection, Output, OutputFrame, OutputTarget, Quantity,
    StressPrecision, DEFAULT_HOT_SPOTS, MAX_STRESS_THREADS,
};
use crate::scene::source::{Located, Span};
use crate::spelling::did_you_mean;

/// Validates all outputs, then the uniqueness of their names.
pub(crate) fn outputs(
    c: &mut Checker,
    raw: &[Spanned<RawOutput>],
    bodies: &Checked<Body>,
    joints: &Checked<Joint>,
    forces: &Checked<Force>,
) -> Vec<Output> {
    let mut out = Vec::new();
    for o in raw {
        if o.get_ref().quantity.get_ref() == "force" {
            if let Some(o) = force_output(c, o.get_ref(), forces) {
                out.push(o);
            }
            continue;
        }
        if let Some(o) = output(c, o.get_ref(), bodies, joints) {
            out.push(o);
        }
    }
    names::unique(c, "output", out.iter().map(|o: &Output| &o.name));
    out
}

fn output(
    c: &mut Checker,
    o: &RawOutput,
    bodies: &Checked<Body>,
    joints: &Checked<Joint>,
) -> Option<Output> {
    let name = names::file_name(c, "output", o.name.get_ref(), &o.name.span());
    let quantity = quantity(c, &o.quantity)?;
    let frame = frame(c, quantity, o.frame.as_ref());
    let hot_spots = hot_spots(c, quantity, o.hot_spots.as_ref());
    let precision = stress_precision(c, quantity, o.stress_precision.as_ref());
    let threads = stress_threads(c, quantity, o.stress_threads.as_ref());
    let target = match o.at.get_ref() {
        RawAt::One(s) => {
            let at = Spanned::new(o.at.span(), s.clone());
            target(c, quantity, &at, bodies, joints)
        }
        RawAt::List(items) => node_list(c, quantity, items, &o.at, bodies),
    };
    Some(Output {
        name: name?,
        target: Located::new(target?, o.at.span()),
        quantity,
        frame: frame?,
        hot_spots: hot_spots?,
        stress_precision: precision?,
        stress_threads: threads?,
    })
}

/// Whether `key` (a key of stress-like outputs, `meaning` what it sets) applies to `quantity`;
/// reported as a conflict where it does not.
fn stress_key_applies(
    c: &mut Checker,
    quantity: Quantity,
    key: &str,
    span: &Span,
    meaning: &str,
) -> bool {
    if quantity.is_stress_like() {
        return true;
    }
    c.report(
        span,
        ProblemKind::Conflict,
        format!(
            "`{key}` does not apply to a {} output; it is a key of stress, von_mises, \
             principal_stress, strain and max_von_mises outputs ({meaning})",
            quantity.name()
        ),
    );
    false
}

/// `stress_threads`: threads of a stress-like output's batched evaluation (integer 1 …
/// [`MAX_STRESS_THREADS`], default 1); refused on every other quantity. `None`: reported.
fn stress_threads(
    c: &mut Checker,
    quantity: Quantity,
    key: Option<&Spanned<i64>>,
) -> Option<usize> {
    let Some(key) = key else {
        return Some(1);
    };
    if !stress_key_applies(
        c,
        quantity,
        "stress_threads",
        &key.span(),
        "the threads that evaluate a batch of recorded rows",
    ) {
        return None;
    }
    let n = *key.get_ref();
    if (1..=MAX_STRESS_THREADS as i64).contains(&n) {
        return Some(n as usize);
    }
    c.report(
        &key.span(),
        ProblemKind::OutOfRange,
        format!(
            "`stress_threads` must be an integer from 1 (the default: the run's own thread) to \
             {MAX_STRESS_THREADS}, found {n}; 2 uses a second core for the batches of a modal \
             body's stress output, worth it only where that core is idle"
        ),
    );
    None
}

/// `stress_precision`: "double" (default) or "single" for stress-like outputs
/// (docs/theory.md §13.14); refused on every other quantity. `None`: reported.
fn stress_precision(
    c: &mut Checker,
    quantity: Quantity,
    key: Option<&Spanned<String>>,
) -> Option<StressPrecision> {
    let Some(key) = key else {
        return Some(StressPrecision::Double);
    };
    if !stress_key_applies(
        c,
        quantity,
        "stress_precision",
        &key.span(),
        "the precision of the recovery rows read every step",
    ) {
        return None;
    }
    let name = key.get_ref().as_str();
    if let Some((_, p)) = StressPrecision::AVAILABLE.iter().find(|(n, _)| *n == name) {
        return Some(*p);
    }
    c.report(
        &key.span(),
        ProblemKind::BadChoice,
        format!(
            "`stress_precision` must be \"double\" (the body file's f64 rows, the default) or \
             \"single\" (rows rounded to f32, half the bytes read per step), found {name:?}"
        ),
    );
    None
}

/// `hot_spots`: rows of the hot-spot table of a `max_von_mises` output (integer ≥ 1, default
/// [`DEFAULT_HOT_SPOTS`]); refused on every other quantity. `None`: reported.
fn hot_spots(
    c: &mut Checker,
    quantity: Quantity,
    n: Option<&Spanned<i64>>,
) -> Option<Option<usize>> {
    match (quantity, n) {
        (Quantity::MaxVonMises, None) => Some(Some(DEFAULT_HOT_SPOTS)),
        (Quantity::MaxVonMises, Some(n)) if *n.get_ref() >= 1 => Some(Some(*n.get_ref() as usize)),
        (Quantity::MaxVonMises, Some(n)) => {
            c.report(
                &n.span(),
                ProblemKind::OutOfRange,
                format!(
                    "`hot_spots` must be an integer ≥ 1 (the most loaded nodes listed in the \
                     run's summary; default {DEFAULT_HOT_SPOTS}), found {}",
                    n.get_ref()
                ),
            );
            None
        }
        (_, None) => Some(None),
        (q, Some(n)) => {
            c.report(
                &n.span(),
                ProblemKind::Conflict,
                format!(
                    "`hot_spots` does not apply to a {} output; it is a key of max_von_mises \
                     outputs (the number of most loaded nodes the summary lists)",
                    q.name()
                ),
            );
            None
        }
    }
}

fn quantity(c: &mut Checker, q: &Spanned<String>) -> Option<Quantity> {
    let name = q.get_ref().as_str();
    if let Some((_, q)) = Quantity::AVAILABLE.iter().find(|(n, _)| *n == name) {
        return Some(*q);
    }
    let available = list(Quantity::AVAILABLE.iter().map(|(n, _)| *n));
    if Quantity::PLANNED.contains(&name) {
        c.report(
            &q.span(),
            ProblemKind::NotImplemented,
            format!(
                "output quantity {name:?} is part of the design but not implemented in this \
                 version; available: {available}"
            ),
        );
    } else {
        c.report(
            &q.span(),
            ProblemKind::BadChoice,
            format!(
                "unknown output quantity {name:?}{}; available: {available}",
                did_you_mean(
                    name,
                    Quantity::AVAILABLE
                        .iter()
                        .map(|(n, _)| *n)
                        .chain(Quantity::PLANNED.iter().copied())
                )
            ),
        );
    }
    None
}

/// `frame`: "global" (default) or the one other frame the quantity has.
fn frame(c: &mut Checker, quantity: Quantity, f: Option<&Spanned<String>>) -> Option<OutputFrame> {
    let Some(f) = f else {
        return Some(OutputFrame::Global);
    };
    let other = match quantity {
        Quantity::ReactionForce | Quantity::Force => OutputFrame::Marker,
        Quantity::NodalDisplacements => OutputFrame::Body,
        q => {
            c.report(
                &f.span(),
                ProblemKind::Conflict,
                format!(
                    "`frame` does not apply to a {} output (its axes are fixed, see the \
                     quantity table); `frame` is a key of reaction_force and force (\"global\" \
                     or \"marker\") and nodal_displacements (\"global\" or \"body\") outputs",
                    q.name()
                ),
            );
            return None;
        }
    };
    match f.get_ref().as_str() {
        "global" => Some(OutputFrame::Global),
        s if s == other.name() => Some(other),
        s => {
            c.report(
                &f.span(),
                ProblemKind::BadChoice,
                format!(
                    "unknown `frame` {s:?} for a {} output; valid values: \"global\" or {:?}",
                    quantity.name(),
                    other.name()
                ),
            );
            None
        }
    }
}

fn target(
    c: &mut Checker,
    quantity: Quantity,
    at: &Spanned<String>,
    bodies: &Checked<Body>,
    joints: &Checked<Joint>,
) -> Option<OutputTarget> {
    let s = at.get_ref().as_str();
    let q = quantity.name();
    match quantity {
        Quantity::ReactionForce | Quantity::JointCoordinates | Quantity::Drive => {
            if let Some(j) = joints.valid.iter().find(|j| j.name.value == s) {
                if quantity == Quantity::Drive && j.drive.is_none() {
                    c.report(
                        &at.span(),
                        ProblemKind::UnknownReference,
                        format!(
                            "{q} is measured at a driven joint, and joint {s:?} has no `drive`; \
                             driven joints: {}",
                            list(
                                joints
                                    .valid
                                    .iter()
                                    .filter(|j| j.drive.is_some())
                                    .map(|j| j.name.value.as_str())
                            )
                        ),
                    );
                    return None;
                }
                return Some(OutputTarget::Joint(s.to_string()));
            }
            if !joints.failed.iter().any(|f| f == s) {
                c.report(
                    &at.span(),
                    ProblemKind::UnknownReference,
                    format!(
                        "{q} is measured at a joint, and there is no joint {s:?}{}; joints: {} \
                         (unnamed joints are joint1, joint2, ... in file order)",
                        did_you_mean(s, joints.valid.iter().map(|j| j.name.value.as_str())),
                        list(joints.valid.iter().map(|j| j.name.value.as_str()))
                    ),
                );
            }
            None
        }
        q if q.is_nodal() => nodes(c, quantity, at, bodies),
        Quantity::Energy if s == "system" => Some(OutputTarget::System),
        Quantity::Work => {
            if s == "system" {
                return Some(OutputTarget::System);
            }
            c.report(
                &at.span(),
                ProblemKind::UnknownReference,
                format!(
                    "{q} is measured at \"system\" (the work dissipated and supplied in the \
                     whole model), not at {s:?}; write at = \"system\""
                ),
            );
            None
        }
        Quantity::Energy | Quantity::ModalCoordinates => {
            let hint = if quantity == Quantity::Energy {
                "a body name or \"system\""
            } else {
                "the name of an ffrf or fncf body"
            };
            if s.contains([':', '#', '@']) {
                c.report(
                    &at.span(),
                    ProblemKind::UnknownReference,
                    format!("{q} is measured at {hint}, not at a marker ({s:?})"),
                );
                return None;
            }
            let body = refs::find_body(c, bodies, s, at)?;
            if quantity == Quantity::ModalCoordinates && !body.formulation().is_modal() {
                c.report(
                    &at.span(),
                    ProblemKind::UnknownReference,
                    format!(
                        "{q} needs a modal body (ffrf or fncf), and {s:?} is {}; ffrf and fncf bodies: {}",
                        body.formulation().name(),
                        list(
                            bodies
                                .valid
                                .iter()
                                .filter(|b| b.formulation().is_modal())
                                .map(|b| b.name.value.as_str())
                        )
                    ),
                );
                return None;
            }
            Some(OutputTarget::Body(s.to_string()))
        }
        _ => refs::marker_ref(c, bodies, "at", at, false).map(|m| OutputTarget::Marker(m.value)),
    }
}

/// `nodal_displacements` at one string: `"<body>"` (every node), `"<body>:<set>"` (a node set
/// or interface of the body file), or one node `"<body>#<i>"` / `"<body>@[x, y, z]"` /
/// `"<body>@~[x, y, z]"`.
fn nodes(
    c: &mut Checker,
    quantity: Quantity,
    at: &Spanned<String>,
    bodies: &Checked<Body>,
) -> Option<OutputTarget> {
    let s = at.get_ref().as_str();
    let split = s.find([':', '#', '@']);
    let body_name = split.map_or(s, |i| &s[..i]);
    let body = refs::find_body(c, bodies, body_name, at)?;
    if !has_mesh(body) {
        c.report(
            &at.span(),
            ProblemKind::UnknownReference,
            format!(
                "{} needs a body with a mesh, and rigid body {body_name:?} has \
                 no `file`; give it a body file or measure `displacement` at its markers",
                quantity.name()
            ),
        );
        return None;
    }
    let selection = match split {
        None => NodeSelection::All,
        Some(i) if s.as_bytes()[i] == b':' && i + 1 < s.len() => {
            NodeSelection::Named(s[i + 1..].to_string())
        }
        Some(_) => {
            let m = refs::marker_ref(c, bodies, "at", at, false)?;
            NodeSelection::List(vec![m.value])
        }
    };
    Some(OutputTarget::Nodes {
        body: body_name.to_string(),
        nodes: selection,
    })
}

/// `nodal_displacements` at a list of node references, all on one body.
fn node_list(
    c: &mut Checker,
    quantity: Quantity,
    items: &[String],
    at: &Spanned<RawAt>,
    bodies: &Checked<Body>,
) -> Option<OutputTarget> {
    if !quantity.is_nodal() {
        c.report(
            &at.span(),
            ProblemKind::WrongType,
            format!(
                "`at` of a {} output is one reference string; a list of nodes is for \
                 nodal_displacements, stress, von_mises, principal_stress, strain and max_von_mises only",
                quantity.name()
            ),
        );
        return None;
    }
    if items.is_empty() {
        c.report(
            &at.span(),
            ProblemKind::OutOfRange,
            "`at` is an empty list; name at least one node (\"<body>#<i>\", \
             \"<body>@[x, y, z]\" or \"<body>@~[x, y, z]\"), or the body for all of its nodes",
        );
        return None;
    }
    let mut refs_out = Vec::new();
    let mut ok = true;
    for item in items {
        let text = Spanned::new(at.span(), item.clone());
        match refs::marker_ref(c, bodies, "at", &text, false) {
            Some(m) if matches!(m.value, MarkerRef::Node { .. } | MarkerRef::NodeAt { .. }) => {
                refs_out.push(m.value)
            }
            Some(_) => {
                c.report(
                    &at.span(),
                    ProblemKind::UnknownReference,
                    format!(
                        "{item:?} in the `at` list is not a node; list nodes as \
                         \"<body>#<i>\", \"<body>@[x, y, z]\" or \"<body>@~[x, y, z]\" (a \
                         node set: at = \"<body>:<set>\")"
                    ),
                );
                ok = false;
            }
            None => ok = false,
        }
    }
    if !ok {
        return None;
    }
    let body = refs_out[0].body().unwrap_or_default().to_string();
    if let Some(other) = refs_out.iter().find(|r| r.body() != Some(body.as_str())) {
        c.report(
            &at.span(),
            ProblemKind::UnknownReference,
            format!(
                "the `at` list mixes bodies ({body:?} and {:?}); one {} output \
                 reports nodes of one body — write one output per body",
                other.body().unwrap_or_default(),
                quantity.name()
            ),
        );
        return None;
    }
    Some(OutputTarget::Nodes {
        body,
        nodes: NodeSelection::List(refs_out),
    })
}

fn has_mesh(body: &Body) -> bool {
    !matches!(
        body.model,
        crate::scene::schema::BodyModel::Rigid(crate::scene::schema::RigidMass::Given(_))
    )
}

/// `quantity = "force"`: the load of a force element, `at` its name.
fn force_output(c: &mut Checker, o: &RawOutput, forces: &Checked<Force>) -> Option<Output> {
    let name = names::file_name(c, "output", o.name.get_ref(), &o.name.span());
    let frame = frame(c, Quantity::Force, o.frame.as_ref());
    let precision = stress_precision(c, Quantity::Force, o.stress_precision.as_ref());
    let hot_spots = hot_spots(c, Quantity::Force, o.hot_spots.as_ref());
    let threads = stress_threads(c, Quantity::Force, o.stress_threads.as_ref());
    let target = match o.at.get_ref() {
        RawAt::One(s) if forces.valid.iter().any(|f| f.name.value == *s) => {
            Some(OutputTarget::Force(s.clone()))
        }
        RawAt::One(s) if forces.failed.contains(s) => None,
        at => {
            let shown = match at {
                RawAt::One(s) => format!(
                    "{s:?}{}",
                    did_you_mean(s, forces.valid.iter().map(|f| f.name.value.as_str()))
                ),
                RawAt::List(_) => "a list".to_string(),
            };
            c.report(
                &o.at.span(),
                ProblemKind::UnknownReference,
                format!(
                    "force is measured at a [[force]] by name, and there is no force {shown}; \
                     forces: {} (unnamed forces are force1, force2, ... in file order)",
                    list(forces.valid.iter().map(|f| f.name.value.as_str()))
                ),
            );
            None
        }
    };
    Some(Output {
        name: name?,
        target: Located::new(target?, o.at.span()),
        quantity: Quantity::Force,
        frame: frame?,
        hot_spots: hot_spots?,
        stress_precision: precision?,
        stress_threads: threads?,
    })
}
