//! `drive = { ... }` of a `[[joint]]`: the coordinate (one the joint leaves free), exactly one of
//! `position` / `velocity` / `acceleration`, and its profile (a number, a named profile or a
//! table of rows [t, value]).

use toml::Spanned;

use super::values::{list, not_applicable};
use super::Checker;
use crate::scene::error::ProblemKind;
use crate::scene::raw::{RawDrive, RawProfile, RawProfileTable};
use crate::scene::schema::{Drive, DriveLevel, DriveProfile, JointKind};
use crate::scene::source::Located;
use crate::spelling::did_you_mean;

/// Names of the six joint-frame coordinates in lock order.
const AXES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The named profiles.
const PROFILES: [&str; 7] = [
    "constant",
    "ramp",
    "spin-up",
    "smooth-step",
    "harmonic",
    "table",
    "steps",
];

/// What a time profile is read for: the words of its messages, and whether a named profile's
/// end value may be left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ProfileUse {
    /// A drive's prescribed coordinate, rate or acceleration: every value is given.
    Drive,
    /// The dimensionless factor of a point force or torque: `value` defaults to 1.
    LoadFactor,
}

impl ProfileUse {
    fn noun(self) -> &'static str {
        match self {
            ProfileUse::Drive => "drive profile",
            ProfileUse::LoadFactor => "load profile",
        }
    }
}

/// The coordinates a joint of `kind` leaves free, as (name, index in x y z rx ry rz).
fn free_coordinates(kind: &JointKind) -> Vec<(&'static str, usize)> {
    match kind {
        JointKind::Revolute { .. } => vec![("angle", 5)],
        JointKind::Prismatic { .. } => vec![("travel", 2)],
        JointKind::Cylindrical { .. } => vec![("angle", 5), ("travel", 2)],
        JointKind::Spherical | JointKind::Fixed => vec![],
        JointKind::Generic { lock } => (0..6).filter(|&i| !lock[i]).map(|i| (AXES[i], i)).collect(),
    }
}

/// The validated drive of a joint of `kind` (`what` = "a revolute joint" etc.).
pub(crate) fn drive(
    c: &mut Checker,
    raw: &Spanned<RawDrive>,
    kind: &JointKind,
    what: &str,
) -> Option<Located<Drive>> {
    let d = raw.get_ref();
    let coordinate = coordinate(c, raw, kind, what);
    let levels: Vec<(&str, &Spanned<RawProfile>)> = [
        ("position", &d.position),
        ("velocity", &d.velocity),
        ("acceleration", &d.acceleration),
    ]
    .into_iter()
    .filter_map(|(n, p)| p.as_ref().map(|p| (n, p)))
    .collect();
    let (level_name, raw_profile) = match levels.as_slice() {
        [one] => *one,
        [] => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                "a drive needs one of `position`, `velocity` or `acceleration` (what its profile \
                 prescribes)",
            );
            return None;
        }
        [_, second, ..] => {
            c.report(
                &second.1.span(),
                ProblemKind::Conflict,
                format!(
                    "a drive prescribes one level, but gives both `{}` and `{}`; keep one",
                    levels[0].0, second.0
                ),
            );
            return None;
        }
    };
    let level = match (level_name, &d.initial_velocity) {
        ("acceleration", v) => DriveLevel::Acceleration {
            initial_velocity: match v {
                Some(v) => finite(c, "initial_velocity", v)?,
                None => 0.0,
            },
        },
        (_, Some(v)) => {
            c.report(
                &v.span(),
                ProblemKind::Conflict,
                format!(
                    "`initial_velocity` applies to an `acceleration` drive only (a {level_name} \
                     drive fixes the rate itself); remove it"
                ),
            );
            return None;
        }
        ("position", None) => DriveLevel::Position,
        _ => DriveLevel::Velocity,
    };
    let profile = profile(c, raw_profile, level_name, ProfileUse::Drive)?;
    Some(Located::new(
        Drive {
            coordinate: coordinate?,
            level,
            profile,
        },
        raw.span(),
    ))
}

fn finite(c: &mut Checker, key: &str, v: &Spanned<f64>) -> Option<f64> {
    let x = *v.get_ref();
    if x.is_finite() {
        Some(x)
    } else {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` must be a finite number, found {x}"),
        );
        None
    }
}

/// The coordinate index: named, or the only one the joint leaves free.
fn coordinate(
    c: &mut Checker,
    raw: &Spanned<RawDrive>,
    kind: &JointKind,
    what: &str,
) -> Option<usize> {
    let free = free_coordinates(kind);
    let names: Vec<&str> = free.iter().map(|(n, _)| *n).collect();
    if free.is_empty() {
        let hint = match kind {
            JointKind::Spherical => {
                " (to drive a rotation, use kind = \"generic\" with lock = [true, true, true, \
                 false, false, false] and coordinate = \"rx\", \"ry\" or \"rz\")"
            }
            _ => "",
        };
        c.report(
            &raw.span(),
            ProblemKind::Conflict,
            format!("{what} has no coordinate a drive can prescribe{hint}"),
        );
        return None;
    }
    match &raw.get_ref().coordinate {
        Some(name) => {
            let n = name.get_ref().as_str();
            if let Some((_, i)) = free.iter().find(|(f, _)| *f == n) {
                return Some(*i);
            }
            let known = matches!(kind, JointKind::Generic { .. }) && AXES.contains(&n)
                || ["angle", "travel"].contains(&n) && !matches!(kind, JointKind::Generic { .. });
            let message = if known {
                format!(
                    "{what} locks `{n}`, so a drive cannot prescribe it; the coordinates it \
                     leaves free: {}",
                    list(&names)
                )
            } else {
                format!(
                    "unknown drive coordinate \"{n}\"{}; {what} leaves free: {}",
                    did_you_mean(n, &names),
                    list(&names)
                )
            };
            c.report(&name.span(), ProblemKind::BadChoice, message);
            None
        }
        None if free.len() == 1 => Some(free[0].1),
        None => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                format!(
                    "{what} leaves several coordinates free; name the driven one with \
                     `coordinate` = one of {}",
                    list(names.iter().map(|n| format!("\"{n}\"")))
                ),
            );
            None
        }
    }
}

/// A time profile: a number (constant) or `{ profile = "...", ... }` / `{ table = [...] }`;
/// `level` names the key it was given under, for the messages.
pub(crate) fn profile(
    c: &mut Checker,
    raw: &Spanned<RawProfile>,
    level: &str,
    use_: ProfileUse,
) -> Option<DriveProfile> {
    match raw.get_ref() {
        RawProfile::Constant(v) => {
            if v.is_finite() {
                Some(DriveProfile::Constant(*v))
            } else {
                c.report(
                    &raw.span(),
                    ProblemKind::OutOfRange,
                    format!("`{level}` must be a finite number, found {v}"),
                );
                None
            }
        }
        RawProfile::Table(t) => named_profile(c, raw, t, use_),
    }
}

fn named_profile(
    c: &mut Checker,
    raw: &Spanned<RawProfile>,
    t: &RawProfileTable,
    use_: ProfileUse,
) -> Option<DriveProfile> {
    let noun = use_.noun();
    let name = match (&t.profile, &t.table) {
        (Some(p), _) => p.get_ref().as_str(),
        (None, Some(_)) => "table",
        (None, None) => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                format!(
                    "a {noun} table needs `profile` = one of {} (or `table` = [[t, value], \
                     ...])",
                    list(PROFILES.iter().map(|n| format!("\"{n}\"")))
                ),
            );
            return None;
        }
    };
    let keys: &[&str] = match name {
        "constant" => &["profile", "value"],
        "ramp" | "spin-up" | "smooth-step" => &["profile", "value", "duration"],
        "harmonic" => &["profile", "amplitude", "frequency", "phase"],
        "table" | "steps" => &["profile", "table"],
        other => {
            let span = t.profile.as_ref().map_or(raw.span(), |p| p.span());
            c.report(
                &span,
                ProblemKind::BadChoice,
                format!(
                    "unknown {noun} \"{other}\"{}; valid profiles: {}",
                    did_you_mean(other, PROFILES),
                    list(PROFILES)
                ),
            );
            return None;
        }
    };
    let what = format!("a \"{name}\" {noun}");
    let mut ok = true;
    let given = [
        ("value", t.value.as_ref().map(|v| v.span())),
        ("duration", t.duration.as_ref().map(|v| v.span())),
        ("amplitude", t.amplitude.as_ref().map(|v| v.span())),
        ("frequency", t.frequency.as_ref().map(|v| v.span())),
        ("phase", t.phase.as_ref().map(|v| v.span())),
        ("table", t.table.as_ref().map(|v| v.span())),
    ];
    for (key, span) in given {
        if let Some(span) = span {
            if !keys.contains(&key) {
                not_applicable(c, &span, key, &what, keys);
                ok = false;
            }
        }
    }
    let mut need = |c: &mut Checker, key: &str, v: &Option<Spanned<f64>>| match v {
        Some(v) => finite(c, key, v),
        None => {
            c.report(
                &raw.span(),
                ProblemKind::MissingKey,
                format!("{what} needs `{key}`; its keys are: {}", list(keys)),
            );
            ok = false;
            None
        }
    };
    // A load factor's named profiles end at 1 unless told otherwise.
    let mut end_value = |c: &mut Checker| match (&t.value, use_) {
        (None, ProfileUse::LoadFactor) => Some(1.0),
        _ => need(c, "value", &t.value),
    };
    let profile = match name {
        "constant" => DriveProfile::Constant(end_value(c)?),
        "ramp" | "spin-up" | "smooth-step" => {
            let value = end_value(c);
            let duration = need(c, "duration", &t.duration);
            let duration = positive_duration(c, t, duration?)?;
            if name == "ramp" {
                DriveProfile::Ramp {
                    value: value?,
                    duration,
                }
            } else {
                DriveProfile::SpinUp {
                    value: value?,
                    duration,
                }
            }
        }
        "harmonic" => {
            let amplitude = need(c, "amplitude", &t.amplitude);
            let frequency = need(c, "frequency", &t.frequency);
            let phase = match &t.phase {
                Some(p) => finite(c, "phase", p)?,
                None => 0.0,
            };
            let frequency = frequency?;
            if frequency <= 0.0 {
                let span = t.frequency.as_ref().map_or(raw.span(), |f| f.span());
                c.report(
                    &span,
                    ProblemKind::OutOfRange,
                    format!("`frequency` must be a positive number in Hz, found {frequency}"),
                );
                return None;
            }
            DriveProfile::Harmonic {
                amplitude: amplitude?,
                frequency,
                phase,
            }
        }
        _ => match &t.table {
            Some(rows) if name == "steps" => DriveProfile::Steps(table(c, rows, 1)?),
            Some(rows) => DriveProfile::Table(table(c, rows, 2)?),
            None => {
                c.report(
                    &raw.span(),
                    ProblemKind::MissingKey,
                    format!(
                        "a \"{name}\" {noun} needs `table` = [[t, value], ...] (t in s from 0)"
                    ),
                );
                return None;
            }
        },
    };
    ok.then_some(profile)
}

fn positive_duration(c: &mut Checker, t: &RawProfileTable, d: f64) -> Option<f64> {
    if d > 0.0 {
        return Some(d);
    }
    if let Some(s) = &t.duration {
        c.report(
            &s.span(),
            ProblemKind::OutOfRange,
            format!("`duration` must be a positive number in s, found {d}"),
        );
    }
    None
}

/// Rows [t, value]: at least `min_rows` (2 for a spline, 1 for steps), finite, t = 0 first,
/// strictly increasing.
fn table(
    c: &mut Checker,
    t: &Spanned<Vec<Spanned<Vec<f64>>>>,
    min_rows: usize,
) -> Option<Vec<[f64; 2]>> {
    let rows = t.get_ref();
    if rows.len() < min_rows {
        let what = if min_rows == 2 {
            "2 rows [t, value] (a cubic spline through them)"
        } else {
            "1 row [t, value]"
        };
        c.report(
            &t.span(),
            ProblemKind::BadTable,
            format!(
                "a drive `table` needs at least {what}, found {}",
                rows.len()
            ),
        );
        return None;
    }
    let mut out: Vec<[f64; 2]> = Vec::with_capacity(rows.len());
    for (i, row) in rows.iter().enumerate() {
        let r = row.get_ref();
        let problem = if r.len() != 2 {
            Some(format!(
                "row {} of the drive `table` has {} entries; each row is [t, value]",
                i + 1,
                r.len()
            ))
        } else if !r.iter().all(|x| x.is_finite()) {
            Some(format!(
                "row {} of the drive `table` must contain finite numbers",
                i + 1
            ))
        } else if i == 0 && r[0] != 0.0 {
            Some(format!(
                "a drive `table` starts at t = 0 s; its first row has t = {}",
                r[0]
            ))
        } else if i > 0 && r[0] <= out[i - 1][0] {
            Some(format!(
                "drive `table` times must increase strictly: row {} has t = {} after t = {}",
                i + 1,
                r[0],
                out[i - 1][0]
            ))
        } else {
            None
        };
        if let Some(message) = problem {
            c.report(&row.span(), ProblemKind::BadTable, message);
            return None;
        }
        out.push([r[0], r[1]]);
    }
    Some(out)
}
