//! Marker references: `"ground"`, `"<body>"`, `"<body>:<name>"`, `"<body>#<node>"`,
//! `"<body>@[x, y, z]"` (the mesh node at a point), `"<body>@~[x, y, z]"` (the mesh node
//! nearest to a point, at any distance), checked against the scene's bodies. Interfaces of body
//! files stay unresolved (the runtime knows them); named markers of rigid bodies without a file
//! are checked here.

use toml::Spanned;

use super::values::list;
use super::{Checked, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::schema::{Body, BodyModel, MarkerRef, RigidMass};
use crate::scene::source::Located;
use crate::spelling::did_you_mean;

/// The reference forms, for messages.
pub(crate) const FORMS: &str =
    "\"ground\", \"ground:<name>\" (a [[ground]] frame), \"<body>\" (body frame), \"<body>:<marker or interface>\", \
     \"<body>#<node>\", \"<body>@[x, y, z]\" (the node at a mesh point), \"<body>@~[x, y, z]\" \
     (the node nearest to a point, at any distance)";

/// Looks up a body by name; reports an unknown one (unless it failed validation itself).
pub(crate) fn find_body<'b>(
    c: &mut Checker,
    bodies: &'b Checked<Body>,
    name: &str,
    text: &Spanned<String>,
) -> Option<&'b Body> {
    if let Some(b) = bodies.valid.iter().find(|b| b.name.value == name) {
        return Some(b);
    }
    if !bodies.failed.iter().any(|f| f == name) {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "unknown body {name:?}{} in {:?}; bodies: {}",
                did_you_mean(name, bodies.valid.iter().map(|b| b.name.value.as_str())),
                text.get_ref(),
                list(bodies.valid.iter().map(|b| b.name.value.as_str()))
            ),
        );
    }
    None
}

/// A named ground frame `"ground:<name>"`: known if a `[[ground]]` of that name is written
/// (one that failed validation is not reported twice).
fn ground_frame(c: &mut Checker, name: &str, text: &Spanned<String>) -> Option<MarkerRef> {
    if c.grounds().iter().any(|g| g == name) {
        return Some(MarkerRef::GroundFrame {
            name: name.to_string(),
        });
    }
    let defined = if c.grounds().is_empty() {
        "none (define one with a [[ground]] table: name, position, orientation)".to_string()
    } else {
        list(c.grounds().iter())
    };
    c.report(
        &text.span(),
        ProblemKind::UnknownReference,
        format!(
            "unknown ground frame {name:?}{} in {:?}; ground frames: {defined}",
            did_you_mean(name, c.grounds().iter()),
            text.get_ref()
        ),
    );
    None
}

/// Parses and checks one marker reference; `key` names it in messages, plain `"ground"` only
/// if allowed (named ground frames `"ground:<name>"` always: they have a place and axes).
pub(crate) fn marker_ref(
    c: &mut Checker,
    bodies: &Checked<Body>,
    key: &str,
    text: &Spanned<String>,
    allow_ground: bool,
) -> Option<Located<MarkerRef>> {
    let s = text.get_ref().as_str();
    let span = text.span();
    if s == "ground" {
        if !allow_ground {
            c.report(
                &span,
                ProblemKind::UnknownReference,
                format!(
                    "`{key}` cannot be \"ground\" (it does not move); name a body marker: {FORMS}"
                ),
            );
            return None;
        }
        return Some(Located::new(MarkerRef::Ground, span));
    }
    if let Some(name) = s.strip_prefix("ground:") {
        return ground_frame(c, name, text).map(|m| Located::new(m, span));
    }
    let split = s.find([':', '#', '@']);
    let body_name = split.map_or(s, |i| &s[..i]);
    if body_name.is_empty() {
        c.report(
            &span,
            ProblemKind::UnknownReference,
            format!("`{key}` = {s:?} names no body; write one of {FORMS}"),
        );
        return None;
    }
    let body = find_body(c, bodies, body_name, text)?;
    let marker = match split {
        None => MarkerRef::Frame {
            body: body_name.to_string(),
        },
        Some(i) if s.as_bytes()[i] == b':' => named(c, body, &s[i + 1..], key, text)?,
        Some(i) if s.as_bytes()[i] == b'@' => node_at(c, body, &s[i + 1..], key, text)?,
        Some(i) => node(c, body, &s[i + 1..], key, text)?,
    };
    Some(Located::new(marker, span))
}

fn has_mesh(body: &Body) -> bool {
    !matches!(body.model, BodyModel::Rigid(RigidMass::Given(_)))
}

fn named(
    c: &mut Checker,
    body: &Body,
    name: &str,
    key: &str,
    text: &Spanned<String>,
) -> Option<MarkerRef> {
    let markers = list(body.markers.iter().map(|m| m.name.as_str()));
    if name.is_empty() {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "`{key}` = {:?} has nothing after ':'; markers of {:?}: {markers}",
                text.get_ref(),
                body.name.value
            ),
        );
        return None;
    }
    if !has_mesh(body) && body.marker(name).is_none() {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "rigid body {:?} has no marker {name:?}{} (and no body file with interfaces); \
                 its markers: {markers}",
                body.name.value,
                did_you_mean(name, body.markers.iter().map(|m| m.name.as_str()))
            ),
        );
        return None;
    }
    Some(MarkerRef::Named {
        body: body.name.value.clone(),
        name: name.to_string(),
    })
}

fn node(
    c: &mut Checker,
    body: &Body,
    index: &str,
    key: &str,
    text: &Spanned<String>,
) -> Option<MarkerRef> {
    let Ok(index) = index.parse::<usize>() else {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "`{key}` = {:?}: after '#' comes a 0-based mesh node index (an integer ≥ 0), \
                 found {index:?}",
                text.get_ref()
            ),
        );
        return None;
    };
    if !has_mesh(body) {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "rigid body {:?} has no mesh (no `file`), so it has no node {index}; \
                 use a named marker \"{}:<marker>\" instead",
                body.name.value, body.name.value
            ),
        );
        return None;
    }
    Some(MarkerRef::Node {
        body: body.name.value.clone(),
        index,
    })
}

/// Parses `[x, y, z]` (three finite numbers, m).
pub(crate) fn parse_point(text: &str) -> Option<[f64; 3]> {
    let inner = text.trim().strip_prefix('[')?.strip_suffix(']')?;
    let v: Vec<f64> = inner
        .split(',')
        .map(|x| x.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
        .collect::<Option<_>>()?;
    <[f64; 3]>::try_from(v).ok()
}

fn node_at(
    c: &mut Checker,
    body: &Body,
    point: &str,
    key: &str,
    text: &Spanned<String>,
) -> Option<MarkerRef> {
    let (nearest, point) = match point.strip_prefix('~') {
        Some(rest) => (true, rest),
        None => (false, point),
    };
    let Some(p) = parse_point(point) else {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "`{key}` = {:?}: after '@' (or '@~' for the nearest node at any distance) comes \
                 a point [x, y, z] in mesh coordinates (m, three numbers), found {point:?}",
                text.get_ref()
            ),
        );
        return None;
    };
    if !has_mesh(body) {
        c.report(
            &text.span(),
            ProblemKind::UnknownReference,
            format!(
                "rigid body {:?} has no mesh (no `file`), so no node lies near {point}; \
                 use a named marker \"{}:<marker>\" instead",
                body.name.value, body.name.value
            ),
        );
        return None;
    }
    Some(MarkerRef::NodeAt {
        body: body.name.value.clone(),
        point: p,
        nearest,
    })
}
