//! Checks of single numbers and vectors: finite, sign, range, non-zero axes. Each reports a
//! problem naming the key and returns the value only if it passes.

use toml::Spanned;

use super::Checker;
use crate::scene::error::ProblemKind;

/// A finite vector (any length).
pub(crate) fn finite<const N: usize>(
    c: &mut Checker,
    key: &str,
    v: &Spanned<[f64; N]>,
) -> Option<[f64; N]> {
    if v.get_ref().iter().all(|x| x.is_finite()) {
        Some(*v.get_ref())
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!(
                "`{key}` must contain finite numbers, found {:?}",
                v.get_ref()
            ),
        );
        None
    }
}

/// A finite vector, or `default` when the key is absent.
pub(crate) fn finite_or<const N: usize>(
    c: &mut Checker,
    key: &str,
    v: Option<&Spanned<[f64; N]>>,
    default: [f64; N],
) -> Option<[f64; N]> {
    match v {
        Some(v) => finite(c, key, v),
        None => Some(default),
    }
}

/// A finite number > 0.
pub(crate) fn positive(c: &mut Checker, key: &str, unit: &str, v: &Spanned<f64>) -> Option<f64> {
    let x = *v.get_ref();
    if x.is_finite() && x > 0.0 {
        Some(x)
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be a positive number{unit}, found {x}"),
        );
        None
    }
}

/// A finite number ≥ 0.
pub(crate) fn non_negative(
    c: &mut Checker,
    key: &str,
    unit: &str,
    v: &Spanned<f64>,
) -> Option<f64> {
    let x = *v.get_ref();
    if x.is_finite() && x >= 0.0 {
        Some(x)
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be a number ≥ 0{unit}, found {x}"),
        );
        None
    }
}

/// An integer ≥ 1.
pub(crate) fn at_least_one(c: &mut Checker, key: &str, v: &Spanned<usize>) -> Option<usize> {
    let n = *v.get_ref();
    if n >= 1 {
        Some(n)
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be an integer ≥ 1, found {n}"),
        );
        None
    }
}

/// A non-zero finite direction, returned as a unit vector.
pub(crate) fn unit_axis(c: &mut Checker, key: &str, v: &Spanned<[f64; 3]>) -> Option<[f64; 3]> {
    let a = finite(c, key, v)?;
    let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > 0.0 {
        Some(a.map(|x| x / norm))
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be a non-zero direction [x, y, z], found {a:?}"),
        );
        None
    }
}

/// Joins names for a message: `a, b, c` (or `(none)`).
pub(crate) fn list<S: AsRef<str>>(names: impl IntoIterator<Item = S>) -> String {
    let v: Vec<String> = names.into_iter().map(|s| s.as_ref().to_string()).collect();
    if v.is_empty() {
        "(none)".to_string()
    } else {
        v.join(", ")
    }
}

/// Reports `key` (present at `span`) as not applicable to `what`, listing the keys that are.
pub(crate) fn not_applicable(
    c: &mut Checker,
    span: &crate::scene::source::Span,
    key: &str,
    what: &str,
    valid: &[&str],
) {
    c.report(
        span,
        ProblemKind::Conflict,
        format!(
            "`{key}` does not apply to {what}; its keys are: {}",
            list(valid)
        ),
    );
}
