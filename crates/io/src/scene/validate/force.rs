//! `[[force]]`: point forces and torques (constant or tabulated), translational and rotational
//! spring-dampers. Which keys apply depends on `kind`.

use toml::Spanned;

use super::joint::{between, name_or};
use super::values::{self, not_applicable};
use super::{names, refs, Checked, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::{NumberOrList, RawForce, RawForceKind};
use crate::scene::schema::{
    AppliedLoad, Body, Force, ForceFrame, ForceKind, LoadHistory, RotationalSpringDamper,
    SpringDamper,
};
use crate::scene::source::Span;

const LOAD_KEYS: [&str; 6] = ["name", "kind", "at", "value", "table", "frame"];
const SPRING_KEYS: [&str; 6] = ["name", "kind", "between", "stiffness", "damping", "length"];
const ROTATIONAL_KEYS: [&str; 5] = ["name", "kind", "between", "stiffness", "damping"];

/// Validates all forces, then the uniqueness of their names.
pub(crate) fn forces(
    c: &mut Checker,
    raw: &[Spanned<RawForce>],
    bodies: &Checked<Body>,
) -> Vec<Force> {
    let mut out = Vec::new();
    for (i, f) in raw.iter().enumerate() {
        if let Some(force) = force(c, f, bodies, &format!("force{}", i + 1)) {
            out.push(force);
        }
    }
    names::unique(c, "force", out.iter().map(|f: &Force| &f.name));
    out
}

fn kind_name(k: RawForceKind) -> &'static str {
    match k {
        RawForceKind::Point => "point",
        RawForceKind::Torque => "torque",
        RawForceKind::SpringDamper => "spring-damper",
        RawForceKind::RotationalSpringDamper => "rotational-spring-damper",
    }
}

fn force(
    c: &mut Checker,
    raw: &Spanned<RawForce>,
    bodies: &Checked<Body>,
    default: &str,
) -> Option<Force> {
    let f = raw.get_ref();
    let name = name_or(c, "force", f.name.as_ref(), default, raw.span());
    let k = *f.kind.get_ref();
    let what = format!("a {} force", kind_name(k));
    let valid: &[&str] = match k {
        RawForceKind::Point | RawForceKind::Torque => &LOAD_KEYS,
        RawForceKind::SpringDamper => &SPRING_KEYS,
        RawForceKind::RotationalSpringDamper => &ROTATIONAL_KEYS,
    };
    let present: [(&str, Option<Span>); 8] = [
        ("at", f.at.as_ref().map(|v| v.span())),
        ("value", f.value.as_ref().map(|v| v.span())),
        ("table", f.table.as_ref().map(|v| v.span())),
        ("frame", f.frame.as_ref().map(|v| v.span())),
        ("between", f.between.as_ref().map(|v| v.span())),
        ("stiffness", f.stiffness.as_ref().map(|v| v.span())),
        ("damping", f.damping.as_ref().map(|v| v.span())),
        ("length", f.length.as_ref().map(|v| v.span())),
    ];
    let mut ok = true;
    for (key, span) in present
        .iter()
        .filter_map(|(k, s)| s.clone().map(|s| (*k, s)))
    {
        if !valid.contains(&key) {
            not_applicable(c, &span, key, &what, valid);
            ok = false;
        }
    }
    let kind = match k {
        RawForceKind::Point => applied(c, f, bodies, &what).map(ForceKind::Point),
        RawForceKind::Torque => applied(c, f, bodies, &what).map(ForceKind::Torque),
        RawForceKind::SpringDamper => spring(c, f, bodies, &what).map(ForceKind::SpringDamper),
        RawForceKind::RotationalSpringDamper => {
            rotational(c, f, bodies, &what).map(ForceKind::RotationalSpringDamper)
        }
    };
    if !ok {
        return None;
    }
    Some(Force {
        name: name?,
        kind: kind?,
    })
}

fn missing(c: &mut Checker, f: &RawForce, what: &str, key_help: &str) {
    c.report(
        &f.kind.span(),
        ProblemKind::MissingKey,
        format!("{what} needs {key_help}"),
    );
}

fn applied(
    c: &mut Checker,
    f: &RawForce,
    bodies: &Checked<Body>,
    what: &str,
) -> Option<AppliedLoad> {
    let Some(at) = &f.at else {
        missing(
            c,
            f,
            what,
            &format!("`at = \"<marker>\"`, one of {}", refs::FORMS),
        );
        return None;
    };
    let at = refs::marker_ref(c, bodies, "at", at, false);
    let history = match (&f.value, &f.table) {
        (Some(v), None) => values::finite(c, "value", v).map(LoadHistory::Constant),
        (None, Some(t)) => table(c, t).map(LoadHistory::Table),
        (Some(v), Some(_)) => {
            c.report(
                &v.span(),
                ProblemKind::Conflict,
                format!("{what} takes exactly one of `value` and `table`, not both"),
            );
            None
        }
        (None, None) => {
            missing(
                c,
                f,
                what,
                "`value = [x, y, z]` or `table = [[t, x, y, z], ...]`",
            );
            None
        }
    };
    Some(AppliedLoad {
        at: at?,
        history: history?,
        frame: f
            .frame
            .as_ref()
            .map_or(ForceFrame::Global, |v| *v.get_ref()),
    })
}

/// A time table: rows `[t, x, y, z]`, finite, strictly increasing t, at least one row.
fn table(c: &mut Checker, t: &Spanned<Vec<Spanned<Vec<f64>>>>) -> Option<Vec<[f64; 4]>> {
    let rows = t.get_ref();
    if rows.is_empty() {
        c.report(
            &t.span(),
            ProblemKind::BadTable,
            "`table` is empty; give rows [t, x, y, z]",
        );
        return None;
    }
    let mut out: Vec<[f64; 4]> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let r = row.get_ref();
        let Ok(r4) = <[f64; 4]>::try_from(r.as_slice()) else {
            c.report(
                &row.span(),
                ProblemKind::BadTable,
                format!(
                    "`table` row {} has {} numbers; each row is [t, x, y, z]",
                    i + 1,
                    r.len()
                ),
            );
            return None;
        };
        if !r4.iter().all(|x| x.is_finite()) {
            c.report(
                &row.span(),
                ProblemKind::BadTable,
                format!("`table` row {} has a non-finite number", i + 1),
            );
            return None;
        }
        if let Some(prev) = out.last() {
            if r4[0] <= prev[0] {
                c.report(
                    &row.span(),
                    ProblemKind::BadTable,
                    format!(
                        "`table` times must increase strictly: row {} has t = {} after t = {}",
                        i + 1,
                        r4[0],
                        prev[0]
                    ),
                );
                return None;
            }
        }
        out.push(r4);
    }
    Some(out)
}

fn spring(
    c: &mut Checker,
    f: &RawForce,
    bodies: &Checked<Body>,
    what: &str,
) -> Option<SpringDamper> {
    let Some(b) = &f.between else {
        missing(c, f, what, "`between = [\"<marker>\", \"<marker>\"]`");
        return None;
    };
    let between = between(c, bodies, b, what);
    let Some(k) = &f.stiffness else {
        missing(c, f, what, "`stiffness` in N/m");
        return None;
    };
    let stiffness = scalar(c, "stiffness", " in N/m", k);
    let damping = match &f.damping {
        Some(d) => scalar(c, "damping", " in N·s/m", d),
        None => Some(0.0),
    };
    let length = match &f.length {
        Some(l) => Some(values::non_negative(c, "length", " in m", l)?),
        None => None,
    };
    Some(SpringDamper {
        between: between?,
        stiffness: stiffness?,
        damping: damping?,
        length,
    })
}

fn scalar(c: &mut Checker, key: &str, unit: &str, v: &Spanned<NumberOrList>) -> Option<f64> {
    match v.get_ref() {
        NumberOrList::Number(x) => values::non_negative(c, key, unit, &Spanned::new(v.span(), *x)),
        NumberOrList::List(_) => {
            c.report(
                &v.span(),
                ProblemKind::WrongType,
                format!("`{key}` of a spring-damper is one number{unit}"),
            );
            None
        }
    }
}

fn per_axis(c: &mut Checker, key: &str, unit: &str, v: &Spanned<NumberOrList>) -> Option<[f64; 3]> {
    let x = match v.get_ref() {
        NumberOrList::Number(x) => [*x; 3],
        NumberOrList::List(l) => match <[f64; 3]>::try_from(l.as_slice()) {
            Ok(x) => x,
            Err(_) => {
                c.report(
                    &v.span(),
                    ProblemKind::WrongType,
                    format!(
                        "`{key}` is one number or [x, y, z]{unit}, found {} numbers",
                        l.len()
                    ),
                );
                return None;
            }
        },
    };
    if x.iter().all(|k| k.is_finite() && *k >= 0.0) {
        Some(x)
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be ≥ 0{unit}, found {x:?}"),
        );
        None
    }
}

fn rotational(
    c: &mut Checker,
    f: &RawForce,
    bodies: &Checked<Body>,
    what: &str,
) -> Option<RotationalSpringDamper> {
    let Some(b) = &f.between else {
        missing(c, f, what, "`between = [\"<marker>\", \"<marker>\"]`");
        return None;
    };
    let between = between(c, bodies, b, what);
    let Some(k) = &f.stiffness else {
        missing(
            c,
            f,
            what,
            "`stiffness` in N·m/rad (one number or [x, y, z])",
        );
        return None;
    };
    let stiffness = per_axis(c, "stiffness", " in N·m/rad", k);
    let damping = match &f.damping {
        Some(d) => per_axis(c, "damping", " in N·m·s/rad", d),
        None => Some([0.0; 3]),
    };
    Some(RotationalSpringDamper {
        between: between?,
        stiffness: stiffness?,
        damping: damping?,
    })
}
