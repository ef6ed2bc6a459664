//! `[[body]]`: name, formulation, body file, initial state, markers, and the data only one
//! formulation takes (modes and damping for ffrf, mass properties for rigid).

use std::path::PathBuf;

use toml::Spanned;

use super::values::{self, list, not_applicable};
use super::{inertia, names, orientation, Checked, Checker};
use crate::formulation::{KINDS, PLANNED};
use crate::scene::error::ProblemKind;
use crate::scene::raw::{FlagOrName, NumberOrList, RawBody, RawDamping};
use crate::scene::schema::{
    Body, BodyModel, Damping, FfrfBody, Formulation, FrameKey, FullBody, GeometricCases,
    NamedMarker, Rbe2Key, RigidMass,
};
use crate::scene::source::{Located, Span};
use crate::spelling::did_you_mean;

/// Keys of an ffrf body.
const FFRF_KEYS: [&str; 13] = [
    "name",
    "formulation",
    "file",
    "modes",
    "position",
    "orientation",
    "velocity",
    "angular_velocity",
    "initial_modal_coordinates",
    "initial_modal_velocities",
    "damping",
    "geometric_stiffness",
    "markers",
];
/// Keys of a full-order or GCMS body.
const FULL_KEYS: [&str; 9] = [
    "name",
    "formulation",
    "file",
    "position",
    "orientation",
    "velocity",
    "angular_velocity",
    "damping",
    "markers",
];
/// Keys of an ffrf-full body: those of [`FULL_KEYS`] and the model choices.
const FFRF_FULL_KEYS: [&str; 12] = [
    "name",
    "formulation",
    "file",
    "position",
    "orientation",
    "velocity",
    "angular_velocity",
    "damping",
    "markers",
    "frame",
    "rbe2",
    "geometric_stiffness",
];
/// Keys of a rigid body.
const RIGID_KEYS: [&str; 11] = [
    "name",
    "formulation",
    "file",
    "mass",
    "com",
    "inertia",
    "position",
    "orientation",
    "velocity",
    "angular_velocity",
    "markers",
];

/// Validates all bodies (at least one), then the uniqueness of their names.
pub(crate) fn bodies(c: &mut Checker, raw: &[Spanned<RawBody>], at: Span) -> Checked<Body> {
    if raw.is_empty() {
        c.report(
            &at,
            ProblemKind::MissingKey,
            "the scene has no body: add at least one [[body]] table",
        );
    }
    let mut out = Checked {
        valid: Vec::new(),
        failed: Vec::new(),
    };
    for b in raw {
        match body(c, b.get_ref()) {
            Some(body) => out.valid.push(body),
            None => out.failed.push(b.get_ref().name.get_ref().clone()),
        }
    }
    names::unique(c, "body", out.valid.iter().map(|b| &b.name));
    out
}

fn body(c: &mut Checker, b: &RawBody) -> Option<Body> {
    let name = names::body_name(c, &b.name);
    let formulation = formulation(c, &b.formulation);
    let position = values::finite_or(c, "position", b.position.as_ref(), [0.0; 3]);
    let orientation = orientation::orientation(c, b.orientation.as_ref());
    let velocity = values::finite_or(c, "velocity", b.velocity.as_ref(), [0.0; 3]);
    let angular_velocity =
        values::finite_or(c, "angular_velocity", b.angular_velocity.as_ref(), [0.0; 3]);
    let markers = markers(c, b);
    let model = match formulation? {
        f if f.is_modal() => ffrf(c, b, f).map(BodyModel::Ffrf),
        Formulation::Rigid => rigid(c, b).map(BodyModel::Rigid),
        f => full(c, b, f).map(BodyModel::Full),
    };
    Some(Body {
        name: name?,
        model: model?,
        position: position?,
        orientation: orientation?,
        velocity: velocity?,
        angular_velocity: angular_velocity?,
        markers: markers?,
    })
}

fn formulation(c: &mut Checker, f: &Spanned<String>) -> Option<Formulation> {
    let name = f.get_ref().as_str();
    // the scene takes the current names only (`full` is an earlier spelling of `--for`)
    if let Some(f) = KINDS.iter().find(|k| k.name == name) {
        return Some(f.kind);
    }
    let available = Formulation::names();
    if PLANNED.contains(&name) {
        c.report(
            &f.span(),
            ProblemKind::NotImplemented,
            format!(
                "formulation {name:?} is part of the design but not implemented in this version; \
                 available: {available}"
            ),
        );
    } else {
        let hint = did_you_mean(
            name,
            KINDS.iter().map(|k| k.name).chain(PLANNED.iter().copied()),
        );
        c.report(
            &f.span(),
            ProblemKind::BadChoice,
            if PLANNED.is_empty() {
                format!("unknown formulation {name:?}{hint}; available: {available}")
            } else {
                format!(
                    "unknown formulation {name:?}{hint}; available: {available} (planned, not \
                     yet implemented: {})",
                    list(PLANNED)
                )
            },
        );
    }
    None
}

fn markers(c: &mut Checker, b: &RawBody) -> Option<Vec<NamedMarker>> {
    let mut out = Vec::new();
    let mut ok = true;
    for (name, point) in b.markers.iter().flatten() {
        let name = names::file_name(c, "marker", name, &point.span());
        let p = values::finite(c, "markers", point);
        match (name, p) {
            (Some(name), Some(p)) => out.push(NamedMarker {
                name: name.value,
                point: Located::new(p, point.span()),
            }),
            _ => ok = false,
        }
    }
    ok.then_some(out)
}

/// The body file: resolved against the scene's folder and required to exist.
fn file(c: &mut Checker, f: &Spanned<String>) -> Option<Located<PathBuf>> {
    body_file(c, f.get_ref(), f.span())
}

/// A body file path written at `span`: resolved against the scene's folder and required to
/// exist (else reported at `span`).
pub(crate) fn body_file(c: &mut Checker, path: &str, span: Span) -> Option<Located<PathBuf>> {
    let resolved = c.folder().join(path);
    if resolved.is_file() {
        return Some(Located::new(resolved, span));
    }
    let why = if resolved.exists() {
        "is not a file"
    } else {
        "does not exist"
    };
    c.report(
        &span,
        ProblemKind::MissingFile,
        format!(
            "body file {} {why} (`file` = {path:?} is relative to the scene file's folder {}); \
             write it with `reduce` or fix the path",
            resolved.display(),
            c.folder().display()
        ),
    );
    None
}

fn ffrf(c: &mut Checker, b: &RawBody, formulation: Formulation) -> Option<FfrfBody> {
    let name = formulation.name();
    let mut ok = true;
    for (key, span) in [
        ("mass", b.mass.as_ref().map(|v| v.span())),
        ("com", b.com.as_ref().map(|v| v.span())),
        ("inertia", b.inertia.as_ref().map(|v| v.span())),
        ("frame", b.frame.as_ref().map(|v| v.span())),
        ("rbe2", b.rbe2.as_ref().map(|v| v.span())),
    ] {
        if let Some(span) = span {
            let what = if matches!(key, "frame" | "rbe2") {
                format!("an {name} body (its frame and interfaces are those of its basis; `frame` and `rbe2` choose them for formulation = \"ffrf-full\")")
            } else {
                format!("an {name} body (its mass comes from its file)")
            };
            not_applicable(c, &span, key, &what, &FFRF_KEYS);
            ok = false;
        }
    }
    let Some(raw_file) = &b.file else {
        c.report(
            &b.formulation.span(),
            ProblemKind::MissingKey,
            format!(
                "an {name} body needs `file = \"<body>.h5\"` (a body file written by `reduce`, \
                 relative to the scene file's folder)"
            ),
        );
        return None;
    };
    let file = file(c, raw_file);
    let modes = match &b.modes {
        Some(m) => Some(Located::new(values::at_least_one(c, "modes", m)?, m.span())),
        None => None,
    };
    let count = modes.as_ref().map(|m| m.value);
    let initial = match &b.initial_modal_coordinates {
        Some(q) => Some(initial_modal(c, "initial_modal_coordinates", q, count)?),
        None => None,
    };
    let initial_rates = match &b.initial_modal_velocities {
        Some(q) => Some(initial_modal(c, "initial_modal_velocities", q, count)?),
        None => None,
    };
    let damping = match &b.damping {
        Some(d) => Some(Located::new(damping(c, d, count)?, d.span())),
        None => None,
    };
    let geometric_stiffness = match &b.geometric_stiffness {
        Some(g) => match geometric_cases(c, g) {
            Some(cases) => Some(Located::new(cases, g.span())),
            None => {
                ok = false;
                None
            }
        },
        None => None,
    };
    if let (Some(g), Formulation::Fncf) = (&geometric_stiffness, formulation) {
        c.report(
            &g.span,
            ProblemKind::Conflict,
            "`geometric_stiffness` is implemented for formulation = \"ffrf\", \"ffrf-lumped\" and \
             \"ffrf-full\" (docs/theory.md §6.5), not for fncf: use formulation = \"ffrf\", or drop \
             the key"
                .to_string(),
        );
        ok = false;
    }
    ok.then_some(FfrfBody {
        formulation,
        file: file?,
        modes,
        initial_modal_coordinates: initial,
        initial_modal_velocities: initial_rates,
        damping,
        geometric_stiffness,
    })
}

fn full(c: &mut Checker, b: &RawBody, formulation: Formulation) -> Option<FullBody> {
    let name = formulation.name();
    // "an acf body", "an ffrf-full body", "a gcms body", "a linear body"
    let a = if name.starts_with(['a', 'e', 'f', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    let what = if formulation == Formulation::Gcms {
        format!("{a} {name} body (its fields are fixed when the file is made: `reduce --for gcms --modes K`)")
    } else {
        format!("{a} {name} body (it uses every node of its mesh)")
    };
    let mut ok = true;
    for (key, span) in [
        ("modes", b.modes.as_ref().map(|v| v.span())),
        (
            "initial_modal_coordinates",
            b.initial_modal_coordinates.as_ref().map(|v| v.span()),
        ),
        (
            "initial_modal_velocities",
            b.initial_modal_velocities.as_ref().map(|v| v.span()),
        ),
        ("mass", b.mass.as_ref().map(|v| v.span())),
        ("com", b.com.as_ref().map(|v| v.span())),
        ("inertia", b.inertia.as_ref().map(|v| v.span())),
    ] {
        if let Some(span) = span {
            not_applicable(c, &span, key, &what, &full_keys(formulation));
            ok = false;
        }
    }
    let Some(raw_file) = &b.file else {
        let make = format!("--for {}", formulation.name());
        c.report(
            &b.formulation.span(),
            ProblemKind::MissingKey,
            format!(
                "{a} {name} body needs `file = \"<body>.h5\"` (a body file written by `reduce … {make}`, \
                 relative to the scene file's folder)"
            ),
        );
        return None;
    };
    let file = file(c, raw_file);
    let damping = match &b.damping {
        Some(d) => {
            let value = damping(c, d, None)?;
            if !matches!(value, Damping::Rayleigh { .. }) {
                c.report(
                    &d.span(),
                    ProblemKind::BadChoice,
                    format!(
                        "{a} {name} body takes `damping = {{ rayleigh = [alpha, beta] }}` only \
                         (modal ratios need modes: use formulation = \"ffrf\")"
                    ),
                );
                return None;
            }
            Some(Located::new(value, d.span()))
        }
        None => None,
    };
    let (frame, rbe2) = model_keys(c, b, formulation, &what)?;
    let geometric_stiffness = full_geometric(c, b, formulation, &mut ok);
    ok.then_some(FullBody {
        formulation,
        file: file?,
        damping,
        frame,
        rbe2,
        geometric_stiffness,
    })
}

/// `geometric_stiffness` of a full-order body: the cases for ffrf-full (docs/theory.md §5.7);
/// for the other full-order formulations `false` is accepted and anything else refused with the
/// formulation's own reason (acf: docs/theory.md §18.16). Clears `ok` on a refusal.
fn full_geometric(
    c: &mut Checker,
    b: &RawBody,
    formulation: Formulation,
    ok: &mut bool,
) -> Option<Located<GeometricCases>> {
    let g = b.geometric_stiffness.as_ref()?;
    match formulation {
        Formulation::FfrfFull => match geometric_cases(c, g) {
            Some(cases) => Some(Located::new(cases, g.span())),
            None => {
                *ok = false;
                None
            }
        },
        _ => {
            if !geometric_stiffness_on_full(c, g, formulation) {
                *ok = false;
            }
            None
        }
    }
}

/// `frame` and `rbe2` of a full-order body: checked values for ffrf-full, refused for the
/// other full-order formulations.
#[allow(clippy::type_complexity)]
fn model_keys(
    c: &mut Checker,
    b: &RawBody,
    formulation: Formulation,
    what: &str,
) -> Option<(Option<Located<FrameKey>>, Option<Located<Rbe2Key>>)> {
    if formulation != Formulation::FfrfFull {
        let mut ok = true;
        for (key, span) in [
            ("frame", b.frame.as_ref().map(|v| v.span())),
            ("rbe2", b.rbe2.as_ref().map(|v| v.span())),
        ] {
            if let Some(span) = span {
                not_applicable(c, &span, key, what, &FULL_KEYS);
                ok = false;
            }
        }
        return ok.then_some((None, None));
    }
    let frame = match &b.frame {
        Some(f) => Some(frame_key(c, f)?),
        None => None,
    };
    let rbe2 = match &b.rbe2 {
        Some(r) => Some(rbe2_key(c, r)?),
        None => None,
    };
    Some((frame, rbe2))
}

/// `frame = "buckens" | "interface:<name>"`.
pub(crate) fn frame_key(c: &mut Checker, f: &Spanned<String>) -> Option<Located<FrameKey>> {
    match FrameKey::parse(f.get_ref()) {
        Some(k) => Some(Located::new(k, f.span())),
        None => {
            c.report(
                &f.span(),
                ProblemKind::BadChoice,
                format!(
                    "frame = {:?}: expected \"buckens\" (mean-axis frame) or \"interface:<name>\" \
                     (attached to an interface of the body file, e.g. \"interface:left\"); without \
                     `frame` the body uses the frame its basis implies",
                    f.get_ref()
                ),
            );
            None
        }
    }
}

/// `rbe2 = "rigid" | "averaged"`.
pub(crate) fn rbe2_key(c: &mut Checker, r: &Spanned<String>) -> Option<Located<Rbe2Key>> {
    match Rbe2Key::parse(r.get_ref()) {
        Some(k) => Some(Located::new(k, r.span())),
        None => {
            c.report(
                &r.span(),
                ProblemKind::BadChoice,
                format!(
                    "rbe2 = {:?}: expected \"rigid\" (the face's nodes follow the interface) or \
                     \"averaged\" (the interface is a weighted-mean marker only)",
                    r.get_ref()
                ),
            );
            None
        }
    }
}

/// The list `key` (`initial_modal_coordinates` or `initial_modal_velocities`): finite numbers,
/// one per used mode.
fn initial_modal(
    c: &mut Checker,
    key: &str,
    q: &Spanned<Vec<f64>>,
    modes: Option<usize>,
) -> Option<Located<Vec<f64>>> {
    let v = q.get_ref();
    if !v.iter().all(|x| x.is_finite()) {
        c.report(
            &q.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must contain finite numbers"),
        );
        return None;
    }
    if let Some(m) = modes {
        if v.len() != m {
            c.report(
                &q.span(),
                ProblemKind::WrongType,
                format!(
                    "`{key}` has {} entries but `modes` = {m}; give one per mode",
                    v.len()
                ),
            );
            return None;
        }
    }
    Some(Located::new(v.clone(), q.span()))
}

fn damping(c: &mut Checker, d: &Spanned<RawDamping>, modes: Option<usize>) -> Option<Damping> {
    let forms = "{ rayleigh = [alpha, beta] }, { modal = ratio } or { modal = [ratio per mode] }";
    let raw = d.get_ref();
    match (&raw.rayleigh, &raw.modal) {
        (Some(r), None) => {
            let [a, b] = *r.get_ref();
            let unit = " (rayleigh = [alpha in 1/s, beta in s])";
            let alpha =
                values::non_negative(c, "damping.rayleigh", unit, &Spanned::new(r.span(), a));
            let beta =
                values::non_negative(c, "damping.rayleigh", unit, &Spanned::new(r.span(), b));
            Some(Damping::Rayleigh {
                alpha: alpha?,
                beta: beta?,
            })
        }
        (None, Some(m)) => {
            match m.get_ref() {
                NumberOrList::Number(z) => values::non_negative(
                    c,
                    "damping.modal",
                    " (damping ratio)",
                    &Spanned::new(m.span(), *z),
                )
                .map(Damping::ModalUniform),
                NumberOrList::List(z) => {
                    if let Some(n) = modes.filter(|n| *n != z.len()) {
                        c.report(
                        &m.span(),
                        ProblemKind::WrongType,
                        format!("`damping.modal` has {} ratios but `modes` = {n}; give one per mode", z.len()),
                    );
                        return None;
                    }
                    if z.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                        c.report(
                            &m.span(),
                            ProblemKind::OutOfRange,
                            format!("`damping.modal` ratios must be numbers ≥ 0, found {z:?}"),
                        );
                        return None;
                    }
                    Some(Damping::ModalPerMode(z.clone()))
                }
            }
        }
        (Some(_), Some(_)) => {
            c.report(
                &d.span(),
                ProblemKind::Conflict,
                format!("`damping` mixes two forms; write one of {forms}"),
            );
            None
        }
        (None, None) => {
            c.report(
                &d.span(),
                ProblemKind::MissingKey,
                format!("`damping` is empty; write one of {forms}"),
            );
            None
        }
    }
}

fn rigid(c: &mut Checker, b: &RawBody) -> Option<RigidMass> {
    let mut ok = true;
    for (key, span) in [
        ("modes", b.modes.as_ref().map(|v| v.span())),
        (
            "initial_modal_coordinates",
            b.initial_modal_coordinates.as_ref().map(|v| v.span()),
        ),
        (
            "initial_modal_velocities",
            b.initial_modal_velocities.as_ref().map(|v| v.span()),
        ),
        ("damping", b.damping.as_ref().map(|v| v.span())),
        ("frame", b.frame.as_ref().map(|v| v.span())),
        ("rbe2", b.rbe2.as_ref().map(|v| v.span())),
        (
            // an explicit `false` asks for nothing and is accepted
            "geometric_stiffness",
            b.geometric_stiffness
                .as_ref()
                .filter(|g| !matches!(g.get_ref(), FlagOrName::Flag(false)))
                .map(|v| v.span()),
        ),
    ] {
        if let Some(span) = span {
            not_applicable(c, &span, key, "a rigid body (it has no modes)", &RIGID_KEYS);
            ok = false;
        }
    }
    let given = [
        ("mass", b.mass.as_ref().map(|v| v.span())),
        ("com", b.com.as_ref().map(|v| v.span())),
        ("inertia", b.inertia.as_ref().map(|v| v.span())),
    ];
    if let Some(f) = &b.file {
        for (key, span) in given.iter().filter_map(|(k, s)| s.clone().map(|s| (k, s))) {
            c.report(
                &span,
                ProblemKind::Conflict,
                format!(
                    "`{key}` conflicts with `file`: this rigid body takes mass, com and inertia \
                     from its body file; remove `{key}` or remove `file`"
                ),
            );
            ok = false;
        }
        let file = file(c, f)?;
        return ok.then_some(RigidMass::FromFile(file));
    }
    match (&b.mass, &b.com, &b.inertia) {
        (Some(m), Some(x), Some(j)) => {
            let props = inertia::mass_properties(c, m, x, j)?;
            ok.then_some(RigidMass::Given(props))
        }
        _ => {
            let missing: Vec<&str> = given
                .iter()
                .filter(|(_, s)| s.is_none())
                .map(|(k, _)| *k)
                .collect();
            c.report(
                &b.formulation.span(),
                ProblemKind::MissingKey,
                format!(
                    "a rigid body needs `mass`, `com` and `inertia` (missing: {}), or `file` to \
                     take them from a body file",
                    list(missing)
                ),
            );
            None
        }
    }
}

/// The keys a full-order body of `formulation` takes (nonlinear takes no `damping`).
fn full_keys(formulation: Formulation) -> Vec<&'static str> {
    match formulation {
        Formulation::FfrfFull => FFRF_FULL_KEYS.to_vec(),
        Formulation::Nonlinear => FULL_KEYS.into_iter().filter(|k| *k != "damping").collect(),
        _ => FULL_KEYS.to_vec(),
    }
}

/// `geometric_stiffness` on a full-order body: `false` is accepted (it asks for nothing);
/// anything else is refused with the formulation's own reason. Returns whether it is accepted.
fn geometric_stiffness_on_full(
    c: &mut Checker,
    g: &Spanned<FlagOrName>,
    formulation: Formulation,
) -> bool {
    if matches!(g.get_ref(), FlagOrName::Flag(false)) {
        return true;
    }
    let reason = match formulation {
        Formulation::Nonlinear => "a nonlinear body has the stiffening built in: its exact \
             (Green–Lagrange) strain stiffens it under any prestress (docs/theory.md §10.2); \
             remove the key or set it false"
            .to_string(),
        Formulation::Acf => "an acf body has no geometric stiffening: the ACF frame is only a \
             measurement of the nodal positions, so the centrifugal prestress would depend on q̇ \
             through that frame (docs/theory.md §18.16); use formulation = \"ffrf-full\" with \
             `geometric_stiffness` (file made with `reduce … --for ffrf-full \
             --geometric-stiffness`), formulation = \"ffrf\" with a Craig–Bampton basis \
             (`reduce --basis cb --geometric-stiffness`), or formulation = \"nonlinear\"; or set \
             the key false"
            .to_string(),
        Formulation::Linear => "a linear body has no geometric stiffening (linear FE about the \
             undeformed mesh, small displacements): use formulation = \"ffrf-full\" or \"ffrf\" \
             with `reduce --geometric-stiffness`, or formulation = \"nonlinear\"; or set the key \
             false"
            .to_string(),
        other => format!(
            "`geometric_stiffness` is implemented for formulation = \"ffrf\", \"ffrf-lumped\" \
             and \"ffrf-full\" (docs/theory.md §6.5), not for {}: use formulation = \"ffrf\" \
             or \"ffrf-full\", or set the key false",
            other.name()
        ),
    };
    c.report(
        &g.span(),
        ProblemKind::Conflict,
        format!("`geometric_stiffness`: {reason}"),
    );
    false
}

/// `geometric_stiffness = true | false | "centrifugal" | "all"` (docs/scene-format.md).
fn geometric_cases(c: &mut Checker, g: &Spanned<FlagOrName>) -> Option<GeometricCases> {
    match g.get_ref() {
        FlagOrName::Flag(true) => Some(GeometricCases::Centrifugal),
        FlagOrName::Flag(false) => Some(GeometricCases::Off),
        FlagOrName::Name(n) if n == "centrifugal" => Some(GeometricCases::Centrifugal),
        FlagOrName::Name(n) if n == "all" => Some(GeometricCases::All),
        FlagOrName::Name(n) => {
            c.report(
                &g.span(),
                ProblemKind::BadChoice,
                format!(
                    "unknown geometric_stiffness {n:?}{}; use true (= \"centrifugal\"), false or \
                     one of {}",
                    did_you_mean(n, GeometricCases::NAMES),
                    GeometricCases::NAMES.map(|x| format!("{x:?}")).join(", ")
                ),
            );
            None
        }
    }
}
