//! Markers of a built [`System`] found by the reference strings of the scene format
//! (`"ground"`, `"ground:<name>"`, `"<body>"`, `"<body>:<marker or interface>"`,
//! `"<body>#<node>"`), for a program that embeds the runtime (docs/runtime.md).

use flexbody_io::spelling::did_you_mean;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use super::{MarkerRef, System};
use crate::error::RuntimeError;
use crate::marker::{MarkerKinematics, MarkerSpec};

/// The reference forms, for messages (as the scene validator lists them).
const FORMS: &str = "\"ground\", \"ground:<name>\" (a ground frame), \"<body>\" (body frame), \
                     \"<body>:<marker or interface>\", \"<body>#<node>\"";

/// A marker reference string that names no marker of the system.
#[derive(Debug, Error)]
pub enum MarkerLookupError {
    /// The string is not of one of the reference forms.
    #[error("marker reference {reference:?}: {what}")]
    Syntax {
        /// The reference as given.
        reference: String,
        /// What is wrong and the forms accepted.
        what: String,
    },
    /// No body of that name.
    #[error("unknown body {body:?}{hint} in {reference:?}; bodies: {bodies}")]
    UnknownBody {
        /// The reference as given.
        reference: String,
        /// The body name it contains.
        body: String,
        /// The system's bodies.
        bodies: String,
        /// The closest valid spellings, ` (did you mean "…"?)`, or empty.
        hint: String,
    },
    /// No ground frame of that name.
    #[error("unknown ground frame {name:?}{hint} in {reference:?}; ground frames: {defined}")]
    UnknownGroundFrame {
        /// The reference as given.
        reference: String,
        /// The ground frame name it contains.
        name: String,
        /// The ground frames defined.
        defined: String,
        /// The closest valid spellings, ` (did you mean "…"?)`, or empty.
        hint: String,
    },
    /// The body has no such marker, interface or node.
    #[error("marker reference {reference:?}: {source}")]
    Marker {
        /// The reference as given.
        reference: String,
        /// The body's message.
        source: Box<RuntimeError>,
    },
}

/// Names of a list, quoted and comma separated, or "none".
fn listed<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let v: Vec<String> = names.map(|n| format!("{n:?}")).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

impl System {
    /// Defines the ground frame `name` at `position` \[m\] with axes `rotation` (columns,
    /// global), found afterwards as `"ground:<name>"`. Names must be unique.
    pub fn add_ground_frame(
        &mut self,
        name: &str,
        position: Vector3<f64>,
        rotation: Matrix3<f64>,
    ) -> Result<(), RuntimeError> {
        if self.ground_frames.iter().any(|(n, _)| n == name) {
            return Err(RuntimeError::System(format!(
                "two ground frames are named '{name}'"
            )));
        }
        let m = MarkerKinematics::at_rest(position, rotation);
        self.ground_frames.push((name.to_string(), m));
        Ok(())
    }

    /// Names the point `point` \[m, body coordinates\] of body `body` (axes: the body axes), found
    /// afterwards as `"<body>:<name>"`; the marker itself is made on first lookup.
    pub fn name_marker_point(
        &mut self,
        body: usize,
        name: &str,
        point: Vector3<f64>,
    ) -> Result<(), RuntimeError> {
        let b = self.bodies[body].name().to_string();
        if self
            .marker_names
            .iter()
            .any(|(i, n, _)| *i == body && n == name)
        {
            return Err(RuntimeError::System(format!(
                "body '{b}' has two markers named '{name}'"
            )));
        }
        self.marker_names.push((body, name.to_string(), point));
        Ok(())
    }

    /// Remembers `marker` under `reference` (the scene builder records every reference it
    /// resolved, including `"<body>@[x, y, z]"` and `"<body>@~[x, y, z]"`).
    pub(crate) fn remember_marker(&mut self, reference: String, marker: MarkerRef) {
        self.marker_cache.insert(reference, marker);
    }

    /// The marker a reference string names, in the syntax of the scene format:
    /// `"ground"` (global origin and axes), `"ground:<name>"` (a frame of
    /// [`System::add_ground_frame`] or a scene `[[ground]]`), `"<body>"` (the body frame
    /// origin), `"<body>:<name>"` (a point of [`System::name_marker_point`] or a scene marker,
    /// else an interface of the body file), `"<body>#<node>"` (a mesh node, 0-based), and the
    /// `"<body>@[x, y, z]"` / `"<body>@~[x, y, z]"` references the scene used. A marker not made yet is added to its
    /// body (markers add no coordinates; this may be done between steps). The same string
    /// always gives the same marker.
    pub fn find_marker(&mut self, reference: &str) -> Result<MarkerRef, MarkerLookupError> {
        if let Some(m) = self.marker_cache.get(reference) {
            return Ok(m.clone());
        }
        let syntax = |what: String| MarkerLookupError::Syntax {
            reference: reference.to_string(),
            what,
        };
        if reference == "ground" {
            return Ok(MarkerRef::ground(Vector3::zeros(), Matrix3::identity()));
        }
        if let Some(name) = reference.strip_prefix("ground:") {
            return self.ground_frame(reference, name);
        }
        let split = reference.find([':', '#', '@']);
        let body_name = split.map_or(reference, |i| &reference[..i]);
        if body_name.is_empty() {
            return Err(syntax(format!("names no body; write one of {FORMS}")));
        }
        let body = self
            .body_index(body_name)
            .ok_or_else(|| MarkerLookupError::UnknownBody {
                reference: reference.to_string(),
                body: body_name.to_string(),
                bodies: listed(self.bodies.iter().map(|b| b.name())),
                hint: did_you_mean(body_name, self.bodies.iter().map(|b| b.name())),
            })?;
        let spec = match split {
            None => MarkerSpec::Frame {
                point: Vector3::zeros(),
                orientation: Matrix3::identity(),
            },
            Some(i) => {
                let rest = &reference[i + 1..];
                match reference.as_bytes()[i] {
                    b':' => self.named_spec(body, rest).map_err(syntax)?,
                    b'#' => MarkerSpec::Node(rest.parse::<usize>().map_err(|_| {
                        syntax(format!(
                            "after '#' comes a 0-based mesh node index (an integer ≥ 0), \
                             found {rest:?}"
                        ))
                    })?),
                    _ => {
                        return Err(syntax(format!(
                            "a position reference \"<body>@[x, y, z]\" or \"<body>@~[x, y, z]\" \
                             is resolved against the mesh by the scene builder; this system's \
                             scene used none such — \
                             name the node as \"{body_name}#<node>\""
                        )))
                    }
                }
            }
        };
        let m = self
            .add_marker(body, &spec)
            .map_err(|source| MarkerLookupError::Marker {
                reference: reference.to_string(),
                source: Box::new(source),
            })?;
        self.marker_cache.insert(reference.to_string(), m.clone());
        Ok(m)
    }

    fn ground_frame(&self, reference: &str, name: &str) -> Result<MarkerRef, MarkerLookupError> {
        match self.ground_frames.iter().find(|(n, _)| n == name) {
            Some((_, m)) => Ok(MarkerRef::Ground(Box::new(m.clone()))),
            None => Err(MarkerLookupError::UnknownGroundFrame {
                reference: reference.to_string(),
                name: name.to_string(),
                hint: did_you_mean(name, self.ground_frames.iter().map(|(n, _)| n.as_str())),
                defined: if self.ground_frames.is_empty() {
                    "none (define one with a scene [[ground]] table or \
                     System::add_ground_frame)"
                        .to_string()
                } else {
                    listed(self.ground_frames.iter().map(|(n, _)| n.as_str()))
                },
            }),
        }
    }

    /// A named point of `body`, else its interface `name`.
    fn named_spec(&self, body: usize, name: &str) -> Result<MarkerSpec, String> {
        if name.is_empty() {
            let names = self
                .marker_names
                .iter()
                .filter(|(b, _, _)| *b == body)
                .map(|(_, n, _)| n.as_str());
            return Err(format!(
                "has nothing after ':'; markers of {:?}: {}",
                self.bodies[body].name(),
                listed(names)
            ));
        }
        let point = self
            .marker_names
            .iter()
            .find(|(b, n, _)| *b == body && n == name)
            .map(|(_, _, p)| *p);
        Ok(match point {
            Some(point) => MarkerSpec::Frame {
                point,
                orientation: Matrix3::identity(),
            },
            None => MarkerSpec::Interface(name.to_string()),
        })
    }
}
