//! `orientation = { axis, angle_deg } | { euler_parameters } | { matrix }`: exactly one form,
//! and it must be a proper rotation.

use toml::Spanned;

use super::{values, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::RawOrientation;
use crate::scene::schema::Orientation;

/// Allowed deviation of |e| from 1 for Euler parameters (then they are normalised).
pub(crate) const EULER_NORM_TOLERANCE: f64 = 1e-6;
/// Allowed deviation of AᵀA from I and of det A from 1 for a rotation matrix.
pub(crate) const MATRIX_TOLERANCE: f64 = 1e-9;

const FORMS: &str = "{ axis = [x, y, z], angle_deg = a }, { euler_parameters = [e0, e1, e2, e3] } \
or { matrix = [[..], [..], [..]] }";

/// Validates an orientation table; `None` in the file means identity.
pub(crate) fn orientation(
    c: &mut Checker,
    raw: Option<&Spanned<RawOrientation>>,
) -> Option<Orientation> {
    let Some(raw) = raw else {
        return Some(Orientation::EulerParameters([1.0, 0.0, 0.0, 0.0]));
    };
    let o = raw.get_ref();
    let forms = [
        o.axis.is_some() || o.angle_deg.is_some(),
        o.euler_parameters.is_some(),
        o.matrix.is_some(),
    ];
    match forms.iter().filter(|f| **f).count() {
        0 => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                format!("`orientation` is empty; write one of {FORMS}"),
            );
            return None;
        }
        1 => {}
        _ => {
            c.report(
                &raw.span(),
                ProblemKind::Conflict,
                format!("`orientation` mixes several forms; write exactly one of {FORMS}"),
            );
            return None;
        }
    }
    if let Some(e) = &o.euler_parameters {
        return euler_parameters(c, e);
    }
    if let Some(m) = &o.matrix {
        return matrix(c, m);
    }
    match (&o.axis, &o.angle_deg) {
        (Some(axis), Some(angle)) => {
            let axis = values::unit_axis(c, "orientation.axis", axis);
            let a = *angle.get_ref();
            if !a.is_finite() {
                c.report(
                    &angle.span(),
                    ProblemKind::OutOfRange,
                    format!("`orientation.angle_deg` must be a finite angle in degrees, found {a}"),
                );
                return None;
            }
            Some(Orientation::AxisAngle {
                axis: axis?,
                angle: a.to_radians(),
            })
        }
        _ => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                "an axis-angle orientation needs both `axis = [x, y, z]` and `angle_deg = a`",
            );
            None
        }
    }
}

fn euler_parameters(c: &mut Checker, e: &Spanned<[f64; 4]>) -> Option<Orientation> {
    let v = values::finite(c, "orientation.euler_parameters", e)?;
    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > EULER_NORM_TOLERANCE {
        c.report(
            &e.span(),
            ProblemKind::BadOrientation,
            format!(
                "`euler_parameters` must have norm 1 (within {EULER_NORM_TOLERANCE:e}), found \
                 norm {norm}; e.g. [cos(φ/2), sin(φ/2) n] for angle φ about unit axis n"
            ),
        );
        return None;
    }
    Some(Orientation::EulerParameters(v.map(|x| x / norm)))
}

fn matrix(c: &mut Checker, m: &Spanned<[[f64; 3]; 3]>) -> Option<Orientation> {
    let a = *m.get_ref();
    if !a.iter().flatten().all(|x| x.is_finite()) {
        c.report(
            &m.span(),
            ProblemKind::OutOfRange,
            "`orientation.matrix` must contain finite numbers",
        );
        return None;
    }
    let mut off = 0.0_f64;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| a[k][i] * a[k][j]).sum();
            let target = if i == j { 1.0 } else { 0.0 };
            off = off.max((dot - target).abs());
        }
    }
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    if off > MATRIX_TOLERANCE || (det - 1.0).abs() > MATRIX_TOLERANCE {
        c.report(
            &m.span(),
            ProblemKind::BadOrientation,
            format!(
                "`orientation.matrix` is not a rotation: max |AᵀA − I| = {off:.3e}, det A = {det} \
                 (both must hold to {MATRIX_TOLERANCE:e}, det = +1); give all digits, or use \
                 `axis`/`angle_deg`"
            ),
        );
        return None;
    }
    Some(Orientation::Matrix(a))
}
