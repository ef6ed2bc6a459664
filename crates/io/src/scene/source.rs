//! Source locations: byte spans of the scene text, their `file:line:col` form, and values that
//! keep the span they were read from.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A byte range `start..end` of the scene text (0-based byte offsets).
pub type Span = Range<usize>;

/// A value read from the scene file together with the span of its text, so a later stage (the
/// runtime, checking it against a body file) can name the place of a mistake.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T> {
    /// The validated value.
    pub value: T,
    /// Where it was written (byte span of the value in the scene text).
    pub span: Span,
}

impl<T> Located<T> {
    /// Wraps `value` read at `span`.
    pub fn new(value: T, span: Span) -> Located<T> {
        Located { value, span }
    }
}

/// A place in the scene file, as shown at the start of every message: `file:line:col`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The scene file as the user named it.
    pub file: String,
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// The scene text and its file name: turns byte offsets into [`Location`]s.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceMap {
    file: String,
    path: PathBuf,
    line_starts: Vec<usize>,
    text: String,
}

impl SourceMap {
    /// Indexes `text`, the content of the scene file `path`.
    pub fn new(text: &str, path: &Path) -> SourceMap {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceMap {
            file: path.display().to_string(),
            path: path.to_path_buf(),
            line_starts,
            text: text.to_string(),
        }
    }

    /// The scene file's path as given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The location of the start of `span` (offsets past the end clamp to the end).
    pub fn location(&self, span: &Span) -> Location {
        let offset = span.start.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset);
        let start = self.line_starts[line - 1];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count())
            + 1;
        Location {
            file: self.file.clone(),
            line,
            column,
        }
    }
}
