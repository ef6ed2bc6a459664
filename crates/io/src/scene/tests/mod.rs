//! Tests of the scene reader: a full valid scene, the bundled example, and one test per class
//! of mistake, each asserting the `<file>:<line>:` prefix and the listed choices.

mod drives;
mod errors_schema;
mod errors_semantic;
mod force_elements;
mod hints;
mod linear_solver;
mod outputs_new;
mod study;
mod valid;

use std::path::{Path, PathBuf};

use super::{parse_scene, Diagnostic, ProblemKind, Scene, SceneError};

/// A folder with a scene path `system.toml` and an (empty) body file `arm.h5` beside it.
pub(super) struct Folder {
    dir: tempfile::TempDir,
}

impl Folder {
    pub(super) fn new() -> Folder {
        let dir = tempfile::tempdir().expect("temporary folder");
        std::fs::write(dir.path().join("arm.h5"), b"body file stand-in").expect("write arm.h5");
        Folder { dir }
    }

    pub(super) fn path(&self) -> &Path {
        self.dir.path()
    }

    pub(super) fn scene_path(&self) -> PathBuf {
        self.dir.path().join("system.toml")
    }

    pub(super) fn parse(&self, text: &str) -> Result<Scene, SceneError> {
        parse_scene(text, &self.scene_path())
    }

    /// Parses `text`, expects failure, and checks the first problem: it is on the line of the
    /// first occurrence of `at` in `text`, has `kind`, and its message contains every needle.
    pub(super) fn expect(
        &self,
        text: &str,
        at: &str,
        kind: ProblemKind,
        needles: &[&str],
    ) -> Diagnostic {
        let err = match self.parse(text) {
            Ok(_) => panic!("scene should be rejected (expected {kind:?} at {at:?}):\n{text}"),
            Err(e) => e,
        };
        let shown = err.to_string();
        let first = err
            .problems()
            .first()
            .cloned()
            .unwrap_or_else(|| panic!("no problems: {shown}"));
        let line = line_of(text, at);
        let prefix = format!("{}:{line}:", self.scene_path().display());
        assert!(
            shown.starts_with(&prefix),
            "expected prefix {prefix:?}, got:\n{shown}"
        );
        assert_eq!(first.kind, kind, "kind of:\n{shown}");
        for n in needles {
            assert!(first.message.contains(n), "message lacks {n:?}:\n{shown}");
        }
        first
    }
}

/// 1-based line of the first occurrence of `needle` in `text`.
pub(super) fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in the scene"));
    text[..at].matches('\n').count() + 1
}

/// `text` with the single occurrence of `old` replaced by `new`.
pub(super) fn with(text: &str, old: &str, new: &str) -> String {
    assert_eq!(text.matches(old).count(), 1, "{old:?} must occur once");
    text.replacen(old, new, 1)
}

/// A small valid scene that the error tests mutate.
pub(super) const BASE: &str = r#"[simulation]
end_time = 1.0
step = 1e-3
integrator = "generalized-alpha"

[[body]]
name = "arm"
formulation = "ffrf"
file = "arm.h5"

[[body]]
name = "crank"
formulation = "rigid"
mass = 2.0
com = [0.05, 0.0, 0.0]
inertia = [[1e-3, 0, 0], [0, 4e-3, 0], [0, 0, 4e-3]]
markers = { pin = [0.1, 0.0, 0.0] }

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[force]]
kind = "point"
at = "arm:right"
value = [0.0, -100.0, 0.0]

[[output]]
name = "tip"
at = "arm#4"
quantity = "position"
"#;

#[test]
fn base_scene_is_valid() {
    let f = Folder::new();
    let scene = f.parse(BASE).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.bodies.len(), 2);
    assert_eq!(scene.forces[0].name.value, "force1");
}
