//! Scene files (`system.toml`): what `simulate` runs — bodies, joints, forces, integrator
//! settings and outputs. User documentation: `docs/scene-format.md`.
//!
//! [`load_scene`] / [`parse_scene`] read the TOML with serde ([`raw`] types that deny unknown
//! keys), then validate everything that can be checked without body files and return a typed
//! [`Scene`]. Every problem message starts with `<file>:<line>:<col>:`. Values that the runtime
//! must still check against body files (file paths, mode counts, marker references, output
//! targets) keep their [`Located`] span; [`Scene::locate`] turns a span into `file:line:col`.

mod error;
mod raw;
mod schema;
mod source;
mod validate;

#[cfg(test)]
mod tests;

use std::path::Path;

pub use error::{Diagnostic, ProblemKind, SceneError};
pub use schema::{
    AppliedLoad, AxisSpringDamper, Body, BodyModel, Bushing, Damping, Drive, DriveLevel,
    DriveProfile, FfrfBody, Force, ForceFrame, ForceKind, Formulation, FrameKey, FullBody,
    GeometricCases, GroundFrame, Integrator, JacobianKind, Joint, JointKind, LinearSolverKind,
    LoadHistory, MarkerRef, MassProperties, NamedMarker, Newton, NodeSelection, Orientation,
    Output, OutputFrame, OutputTarget, Quantity, Rbe2Key, RigidMass, RotationalSpringDamper, Scene,
    Simulation, SpringDamper, StressPrecision, Study, StudyRun, DEFAULT_HOT_SPOTS,
    MAX_STRESS_THREADS,
};
pub use source::{Located, Location, Span};

use source::SourceMap;

/// Reads and validates the scene file at `path`. Body files named in it are resolved against
/// the folder of `path` and must exist.
pub fn load_scene(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_scene(&text, path)
}

/// Validates scene `text`; `path` names the file in messages and is the base of relative body
/// file paths (its folder).
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let source = SourceMap::new(text, path);
    match toml::from_str::<raw::RawScene>(text) {
        Ok(raw) => validate::validate(raw, source),
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let (kind, message) = describe_toml_error(e.message());
            Err(SceneError::Invalid {
                problems: vec![Diagnostic {
                    location: source.location(&span),
                    kind,
                    message,
                }],
            })
        }
    }
}

/// Classifies a TOML / serde message and words it for scene authors.
fn describe_toml_error(message: &str) -> (ProblemKind, String) {
    let m = message.trim();
    let expected_keys = |rest: &str| {
        rest.replacen(", expected one of ", "; valid keys here: ", 1)
            .replacen(", expected ", "; valid keys here: ", 1)
            .replacen(", there are no fields", "; this table takes no keys", 1)
    };
    if let Some(rest) = m.strip_prefix("unknown field ") {
        (
            ProblemKind::UnknownKey,
            format!("unknown key {}", with_hint(rest, expected_keys(rest))),
        )
    } else if let Some(rest) = m.strip_prefix("missing field ") {
        let hint = if rest == "`simulation`" {
            " (add a [simulation] table with end_time, step and integrator)"
        } else {
            ""
        };
        (
            ProblemKind::MissingKey,
            format!("missing required key {rest}{hint}"),
        )
    } else if let Some(rest) = m.strip_prefix("unknown variant ") {
        (
            ProblemKind::BadChoice,
            format!(
                "unknown value {}",
                with_hint(
                    rest,
                    rest.replacen(", expected one of ", "; valid values: ", 1)
                        .replacen(", expected ", "; valid values: ", 1)
                )
            ),
        )
    } else if let Some(rest) = ["invalid type: ", "invalid length ", "invalid value: "]
        .iter()
        .find_map(|p| m.strip_prefix(p).map(|r| (*p, r)))
    {
        let (prefix, rest) = rest;
        let words = rest
            .replace("expected f64", "expected a number")
            .replace("expected usize", "expected an integer ≥ 0")
            .replace("expected u32", "expected an integer ≥ 0")
            .replace("expected a boolean", "expected true or false");
        let what = match prefix {
            "invalid type: " => "wrong type: ",
            "invalid length " => "wrong number of entries: ",
            _ => "invalid value: ",
        };
        let hint = if words.starts_with("map, expected a sequence") {
            " (a list of tables is written with double brackets: [[body]], [[joint]], ...)"
        } else {
            ""
        };
        (ProblemKind::WrongType, format!("{what}{words}{hint}"))
    } else {
        (ProblemKind::Syntax, format!("TOML syntax error: {m}"))
    }
}

/// Inserts the "did you mean" hint after the first backticked name of a serde message `rest`
/// (`` `rhoinf`, expected one of `end_time`, … ``) into its reworded form `words`, the
/// candidates being the other backticked names.
fn with_hint(rest: &str, words: String) -> String {
    let quoted: Vec<&str> = rest.split('`').skip(1).step_by(2).collect();
    let Some((name, candidates)) = quoted.split_first() else {
        return words;
    };
    let hint = crate::spelling::did_you_mean_key(name, candidates);
    let head = format!("`{name}`");
    match words.strip_prefix(&head) {
        Some(tail) if !hint.is_empty() => format!("{head}{hint}{tail}"),
        _ => words,
    }
}
