//! `[[force]]`: point forces and torques (constant or tabulated), translational (one stiffness
//! along the line, or one per global axis) and rotational spring-dampers, bushings. Which keys
//! apply depends on `kind`.

use toml::Spanned;

use super::drive::{profile, ProfileUse};
use super::joint::{between, name_or};
use super::values::{self, not_applicable};
use super::{names, refs, Checked, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::{NumberOrList, RawForce, RawForceKind};
use crate::scene::schema::{
    AppliedLoad, AxisSpringDamper, Body, Bushing, Force, ForceFrame, ForceKind, LoadHistory,
    RotationalSpringDamper, SpringDamper,
};
use crate::scene::source::Span;

const LOAD_KEYS: [&str; 7] = ["name", "kind", "at", "value", "table", "profile", "frame"];
const SPRING_KEYS: [&str; 6] = ["name", "kind", "between", "stiffness", "damping", "length"];
const ROTATIONAL_KEYS: [&str; 5] = ["name", "kind", "between", "stiffness", "damping"];
const BUSHING_KEYS: [&str; 8] = [
    "name",
    "kind",
    "between",
    "stiffness",
    "damping",
    "frame",
    "preload",
    "offset",
];

/// Validates all forces, then the uniqueness of their names.
pub(crate) fn forces(
    c: &mut Checker,
    raw: &[Spanned<RawForce>],
    bodies: &Checked<Body>,
) -> Checked<Force> {
    let mut out = Checked {
        valid: Vec::new(),
        failed: Vec::new(),
    };
    for (i, f) in raw.iter().enumerate() {
        let default = format!("force{}", i + 1);
        match force(c, f, bodies, &default) {
            Some(force) => out.valid.push(force),
            None => out.failed.push(
                f.get_ref()
                    .name
                    .as_ref()
                    .map_or(default, |n| n.get_ref().clone()),
            ),
        }
    }
    names::unique(c, "force", out.valid.iter().map(|f: &Force| &f.name));
    out
}

fn kind_name(k: RawForceKind) -> &'static str {
    match k {
        RawForceKind::Point => "point",
        RawForceKind::Torque => "torque",
        RawForceKind::SpringDamper => "spring-damper",
        RawForceKind::RotationalSpringDamper => "rotational-spring-damper",
        RawForceKind::Bushing => "bushing",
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
        RawForceKind::Bushing => &BUSHING_KEYS,
    };
    let present: [(&str, Option<Span>); 11] = [
        ("at", f.at.as_ref().map(|v| v.span())),
        ("value", f.value.as_ref().map(|v| v.span())),
        ("table", f.table.as_ref().map(|v| v.span())),
        ("profile", f.profile.as_ref().map(|v| v.span())),
        ("frame", f.frame.as_ref().map(|v| v.span())),
        ("between", f.between.as_ref().map(|v| v.span())),
        ("stiffness", f.stiffness.as_ref().map(|v| v.span())),
        ("damping", f.damping.as_ref().map(|v| v.span())),
        ("length", f.length.as_ref().map(|v| v.span())),
        ("preload", f.preload.as_ref().map(|v| v.span())),
        ("offset", f.offset.as_ref().map(|v| v.span())),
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
        RawForceKind::SpringDamper => spring(c, f, bodies, &what),
        RawForceKind::RotationalSpringDamper => {
            rotational(c, f, bodies, &what).map(ForceKind::RotationalSpringDamper)
        }
        RawForceKind::Bushing => bushing(c, f, bodies, &what).map(ForceKind::Bushing),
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
    let at = refs::marker_ref(c, bodies, "at", at, false).filter(|m| {
        if m.value.is_ground() {
            c.report(
                &m.span,
                ProblemKind::UnknownReference,
                format!(
                    "{what} at the ground frame {:?} acts on nothing (the ground does not move); \
                     name a body marker: {}",
                    m.value.to_string(),
                    refs::FORMS
                ),
            );
        }
        !m.value.is_ground()
    });
    let history = match (&f.value, &f.table) {
        (Some(v), None) => {
            let value = values::finite(c, "value", v);
            match &f.profile {
                None => value.map(LoadHistory::Constant),
                Some(p) => {
                    let profile = profile(c, p, "profile", ProfileUse::LoadFactor);
                    Some(LoadHistory::Profiled {
                        value: value?,
                        profile: profile?,
                    })
                }
            }
        }
        (None, Some(t)) => {
            if let Some(p) = &f.profile {
                c.report(
                    &p.span(),
                    ProblemKind::Conflict,
                    format!(
                        "{what} scales its `value` by `profile`; a `table` gives the values \
                         itself: drop `profile`, or give `value = [x, y, z]` with it"
                    ),
                );
                return None;
            }
            table(c, t).map(LoadHistory::Table)
        }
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

/// A spring-damper: along the line between the markers (`stiffness` one number), or per global
/// axis (`stiffness = [kx, ky, kz]`, then `length` does not apply).
fn spring(c: &mut Checker, f: &RawForce, bodies: &Checked<Body>, what: &str) -> Option<ForceKind> {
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
            "`stiffness` in N/m (one number along the line, or [kx, ky, kz] per global axis)",
        );
        return None;
    };
    if let NumberOrList::List(_) = k.get_ref() {
        if let Some(l) = &f.length {
            c.report(
                &l.span(),
                ProblemKind::Conflict,
                "`length` does not apply to a spring-damper with per-axis `stiffness = [kx, ky, \
                 kz]` (it acts on the displacement from the initial relative position along \
                 each global axis, not on a length); remove `length`, or give one stiffness \
                 along the line",
            );
            return None;
        }
        let stiffness = per_axis_exactly(c, "stiffness", " in N/m per global axis", k);
        let damping = match &f.damping {
            Some(d) => per_axis(c, "damping", " in N·s/m", d),
            None => Some([0.0; 3]),
        };
        return Some(ForceKind::AxisSpringDamper(AxisSpringDamper {
            between: between?,
            stiffness: stiffness?,
            damping: damping?,
        }));
    }
    let stiffness = scalar(c, "stiffness", " in N/m", k);
    let damping = match &f.damping {
        Some(d) => scalar(c, "damping", " in N·s/m", d),
        None => Some(0.0),
    };
    let length = match &f.length {
        Some(l) => Some(values::non_negative(c, "length", " in m", l)?),
        None => None,
    };
    Some(ForceKind::SpringDamper(SpringDamper {
        between: between?,
        stiffness: stiffness?,
        damping: damping?,
        length,
    }))
}

fn scalar(c: &mut Checker, key: &str, unit: &str, v: &Spanned<NumberOrList>) -> Option<f64> {
    match v.get_ref() {
        NumberOrList::Number(x) => values::non_negative(c, key, unit, &Spanned::new(v.span(), *x)),
        NumberOrList::List(_) => {
            c.report(
                &v.span(),
                ProblemKind::WrongType,
                format!("`{key}` of a spring-damper along its line is one number{unit}"),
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

/// `[x, y, z]` (a list of exactly three numbers, each ≥ 0).
fn per_axis_exactly(
    c: &mut Checker,
    key: &str,
    unit: &str,
    v: &Spanned<NumberOrList>,
) -> Option<[f64; 3]> {
    match v.get_ref() {
        NumberOrList::List(l) if l.len() != 3 => {
            c.report(
                &v.span(),
                ProblemKind::WrongType,
                format!("`{key}` is [x, y, z]{unit}, found {} numbers", l.len()),
            );
            None
        }
        _ => per_axis(c, key, unit, v),
    }
}

/// Six numbers `[x, y, z, rx, ry, rz]`, finite, and ≥ 0 if `non_negative`.
fn six(
    c: &mut Checker,
    key: &str,
    unit: &str,
    v: &Spanned<Vec<f64>>,
    non_negative: bool,
) -> Option<[f64; 6]> {
    let Ok(x) = <[f64; 6]>::try_from(v.get_ref().as_slice()) else {
        c.report(
            &v.span(),
            ProblemKind::WrongType,
            format!(
                "`{key}` of a bushing is [x, y, z, rx, ry, rz]{unit}, found {} numbers",
                v.get_ref().len()
            ),
        );
        return None;
    };
    let bad = x
        .iter()
        .any(|k| !k.is_finite() || (non_negative && *k < 0.0));
    if bad {
        let rule = if non_negative {
            "finite and ≥ 0"
        } else {
            "finite"
        };
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be {rule}{unit}, found {x:?}"),
        );
        return None;
    }
    Some(x)
}

/// `stiffness` / `damping` of a bushing: six numbers (a single number is refused: the
/// translational and rotational entries have different units).
fn six_from(c: &mut Checker, key: &str, unit: &str, v: &Spanned<NumberOrList>) -> Option<[f64; 6]> {
    match v.get_ref() {
        NumberOrList::List(l) => six(c, key, unit, &Spanned::new(v.span(), l.clone()), true),
        NumberOrList::Number(_) => {
            c.report(
                &v.span(),
                ProblemKind::WrongType,
                format!(
                    "`{key}` of a bushing is six numbers [x, y, z, rx, ry, rz]{unit} (one per \
                     axis; translational and rotational entries have different units)"
                ),
            );
            None
        }
    }
}

fn bushing(c: &mut Checker, f: &RawForce, bodies: &Checked<Body>, what: &str) -> Option<Bushing> {
    let Some(b) = &f.between else {
        missing(c, f, what, "`between = [\"<marker>\", \"<marker>\"]`");
        return None;
    };
    let between = between(c, bodies, b, what);
    const K_UNIT: &str = " in N/m (x, y, z) and N·m/rad (rx, ry, rz)";
    let Some(k) = &f.stiffness else {
        missing(
            c,
            f,
            what,
            &format!("`stiffness = [x, y, z, rx, ry, rz]`{K_UNIT}"),
        );
        return None;
    };
    let stiffness = six_from(c, "stiffness", K_UNIT, k);
    let damping = match &f.damping {
        Some(d) => six_from(
            c,
            "damping",
            " in N·s/m (x, y, z) and N·m·s/rad (rx, ry, rz)",
            d,
        ),
        None => Some([0.0; 6]),
    };
    let preload = match &f.preload {
        Some(p) => six(
            c,
            "preload",
            " in N (x, y, z) and N·m (rx, ry, rz)",
            p,
            false,
        ),
        None => Some([0.0; 6]),
    };
    let offset = match &f.offset {
        Some(o) => Some(six(
            c,
            "offset",
            " in m (x, y, z) and rad (rx, ry, rz)",
            o,
            false,
        )?),
        None => None,
    };
    Some(Bushing {
        between: between?,
        stiffness: stiffness?,
        damping: damping?,
        frame: f
            .frame
            .as_ref()
            .map_or(ForceFrame::Marker, |v| *v.get_ref()),
        preload: preload?,
        offset,
    })
}
