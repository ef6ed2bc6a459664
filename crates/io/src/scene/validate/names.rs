//! Naming rules (characters, reserved words) and uniqueness within one kind of entity.

use std::collections::HashMap;

use toml::Spanned;

use super::Checker;
use crate::scene::error::ProblemKind;
use crate::scene::source::{Located, Span};

/// Names a body cannot have: they mean something else in references and outputs.
pub(crate) const RESERVED_BODY_NAMES: [&str; 2] = ["ground", "system"];

fn is_word_char(ch: char) -> bool {
    ch.is_ascii_alphanumeric() || ch == '_' || ch == '-'
}

/// A body name: `[A-Za-z0-9_-]+`, not reserved.
pub(crate) fn body_name(c: &mut Checker, name: &Spanned<String>) -> Option<Located<String>> {
    let n = name.get_ref();
    if n.is_empty() || !n.chars().all(is_word_char) {
        c.report(
            &name.span(),
            ProblemKind::BadName,
            format!(
                "body name {n:?} may only contain letters, digits, '_' and '-' \
                 (':' and '#' start marker and node references)"
            ),
        );
        return None;
    }
    if RESERVED_BODY_NAMES.contains(&n.as_str()) {
        c.report(
            &name.span(),
            ProblemKind::BadName,
            format!(
                "a body cannot be called {n:?}: \"ground\" is the fixed frame and \"system\" the \
                 whole system in outputs; choose another name"
            ),
        );
        return None;
    }
    Some(Located::new(n.clone(), name.span()))
}

/// A name that is also a file name (outputs, markers): `[A-Za-z0-9_.-]+`, not only dots.
pub(crate) fn file_name(
    c: &mut Checker,
    what: &str,
    name: &str,
    span: &Span,
) -> Option<Located<String>> {
    let ok = !name.is_empty()
        && name.chars().all(|ch| is_word_char(ch) || ch == '.')
        && !name.chars().all(|ch| ch == '.');
    if ok {
        Some(Located::new(name.to_string(), span.clone()))
    } else {
        c.report(
            span,
            ProblemKind::BadName,
            format!(
                "{what} name {name:?} may only contain letters, digits, '_', '-' and '.' \
                 (and not only dots)"
            ),
        );
        None
    }
}

/// A free-form entity name (joints, forces): not empty, no surrounding blanks.
pub(crate) fn plain_name(
    c: &mut Checker,
    what: &str,
    name: &Spanned<String>,
) -> Option<Located<String>> {
    let n = name.get_ref();
    if n.is_empty() || n.trim() != n {
        c.report(
            &name.span(),
            ProblemKind::BadName,
            format!("{what} name {n:?} must not be empty or start/end with blanks"),
        );
        return None;
    }
    Some(Located::new(n.clone(), name.span()))
}

/// Reports every repeated name among `names` (the later occurrences), naming the first.
pub(crate) fn unique<'n>(
    c: &mut Checker,
    what: &str,
    names: impl IntoIterator<Item = &'n Located<String>>,
) {
    let mut first: HashMap<&str, &Span> = HashMap::new();
    for n in names {
        if let Some(at) = first.get(n.value.as_str()) {
            let there = c.source.location(at);
            c.report(
                &n.span,
                ProblemKind::Duplicate,
                format!(
                    "{what} name {:?} is used twice (first at line {}); {what} names must be unique",
                    n.value, there.line
                ),
            );
        } else {
            first.insert(&n.value, &n.span);
        }
    }
}
