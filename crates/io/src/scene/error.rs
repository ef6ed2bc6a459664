//! Errors of the scene reader. Every problem found in the text starts with
//! `<file>:<line>:<col>:`, says what is wrong and lists the valid choices.

use std::fmt;
use std::path::PathBuf;

use super::source::Location;

/// The class of a problem found in a scene file (for programs that react to it; people read
/// the message).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProblemKind {
    /// The text is not valid TOML.
    Syntax,
    /// A key that the schema does not know at that place.
    UnknownKey,
    /// A value of the wrong type or length.
    WrongType,
    /// A required key is absent.
    MissingKey,
    /// A string that is not one of the allowed choices.
    BadChoice,
    /// A number outside its allowed range (or not finite).
    OutOfRange,
    /// A name that breaks the naming rule (characters, reserved words).
    BadName,
    /// Two entities of one kind share a name.
    Duplicate,
    /// A reference to a body, marker or joint that the scene does not define.
    UnknownReference,
    /// Keys that exclude each other, or a key that does not apply to this kind of entity.
    Conflict,
    /// A time table that is malformed.
    BadTable,
    /// An orientation that is not a rotation.
    BadOrientation,
    /// Rigid-body mass properties that are not physical.
    BadInertia,
    /// A referenced file does not exist.
    MissingFile,
    /// A name that belongs to the design but is not implemented in this version.
    NotImplemented,
}

/// One problem at one place of the scene file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Where it is (the offending key or value).
    pub location: Location,
    /// What class of mistake it is.
    pub kind: ProblemKind,
    /// What is wrong and what to do (without the location prefix).
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.message)
    }
}

/// Why a scene could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The scene file cannot be read.
    #[error("{}: cannot read the scene file: {source}; check the path", path.display())]
    Read {
        /// The path that was tried.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file was read but is not a valid scene: one or more problems, each with its place,
    /// in the order of the file.
    #[error("{}", Problems(.problems))]
    Invalid {
        /// All problems found (at least one).
        problems: Vec<Diagnostic>,
    },
}

impl SceneError {
    /// The problems found in the text (empty for a read error).
    pub fn problems(&self) -> &[Diagnostic] {
        match self {
            SceneError::Read { .. } => &[],
            SceneError::Invalid { problems } => problems,
        }
    }
}

/// Display helper: one problem per line.
struct Problems<'a>(&'a [Diagnostic]);

impl fmt::Display for Problems<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, p) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{p}")?;
        }
        Ok(())
    }
}
