//! `[study]`: the reference run and the variants of `simulate --study`. Lists of `file`,
//! `modes`, `step` and `rho_inf` in one variant expand to their product (in that order of
//! nesting); names of bodies and formulations, and that body files exist, are checked here,
//! their data by the runtime.

use crate::formulation::{KINDS, PLANNED};
use std::path::PathBuf;

use toml::Spanned;

use super::body::{body_file, frame_key, rbe2_key};
use super::values::list;
use super::{Checked, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::raw::{CountOrList, FileOrList, NumberOrList, RawStudy, RawStudyRun};
use crate::scene::schema::{Body, BodyModel, FrameKey, Rbe2Key, Simulation, Study, StudyRun};
use crate::scene::source::{Located, Span};
use crate::spelling::did_you_mean;

/// The reference formulation when `reference` is not given: the full-order FFRF body.
pub(crate) const DEFAULT_REFERENCE: &str = "ffrf-full";

/// Validates `[study]` (absent: `None`). `bodies` are the scene's bodies, `simulation` its
/// (possibly invalid, then already reported) settings.
pub(crate) fn study(
    c: &mut Checker,
    raw: Option<&Spanned<RawStudy>>,
    bodies: &Checked<Body>,
    simulation: &Simulation,
) -> Option<Study> {
    let raw = raw?;
    let header = raw.span();
    let ctx = Context {
        bodies,
        end_time: simulation.end_time,
    };
    let reference = match &raw.get_ref().reference {
        Some(r) => reference(c, &ctx, r),
        None => Some(StudyRun {
            span: header.clone(),
            bodies: None,
            formulation: Some(Located::new(DEFAULT_REFERENCE.to_string(), header.clone())),
            modes: None,
            step: None,
            rho_inf: None,
            file: None,
            frame: None,
            rbe2: None,
        }),
    };
    let mut variants = Vec::new();
    match &raw.get_ref().variants {
        Some(v) if !v.get_ref().is_empty() => {
            for entry in v.get_ref() {
                variants.extend(variant(c, &ctx, entry));
            }
        }
        Some(v) => c.report(
            &v.span(),
            ProblemKind::MissingKey,
            "`variants` is empty; list the runs to compare, e.g. \
             variants = [{ formulation = \"ffrf\", modes = [4, 8, 16] }]",
        ),
        None => c.report(
            &header,
            ProblemKind::MissingKey,
            "`[study]` has no `variants`; list the runs to compare, e.g. \
             variants = [{ formulation = \"ffrf\", modes = [4, 8, 16] }]",
        ),
    }
    duplicates(c, &variants);
    let max_repeats = match &raw.get_ref().max_repeats {
        Some(n) if *n.get_ref() >= 1 => Some(Located::new(*n.get_ref() as usize, n.span())),
        Some(n) => {
            c.report(
                &n.span(),
                ProblemKind::OutOfRange,
                format!(
                    "`max_repeats` must be an integer ≥ 1 (1: every run once), found {}",
                    n.get_ref()
                ),
            );
            None
        }
        None => None,
    };
    Some(Study {
        reference: reference?,
        variants,
        max_repeats,
    })
}

/// What the checks of one entry need to know of the scene.
struct Context<'a> {
    bodies: &'a Checked<Body>,
    end_time: f64,
}

impl Context<'_> {
    fn has_flexible_body(&self) -> bool {
        self.bodies
            .valid
            .iter()
            .any(|b| !matches!(b.model, BodyModel::Rigid(_)))
            // a body that failed validation may be flexible; its error is reported already
            || !self.bodies.failed.is_empty()
    }
}

/// The values of one entry, checked, before expansion.
struct Checked1 {
    bodies: Option<Vec<Located<String>>>,
    formulation: Option<Located<String>>,
    modes: Vec<Located<usize>>,
    steps: Vec<Located<f64>>,
    rho_infs: Vec<Located<f64>>,
    files: Vec<Located<PathBuf>>,
    frame: Option<Located<FrameKey>>,
    rbe2: Option<Located<Rbe2Key>>,
}

fn reference(c: &mut Checker, ctx: &Context, r: &Spanned<RawStudyRun>) -> Option<StudyRun> {
    let e = entry(c, ctx, r, "the reference")?;
    for (key, n, span) in [
        (
            "file",
            e.files.len(),
            e.files.first().map(|f| f.span.clone()),
        ),
        (
            "modes",
            e.modes.len(),
            e.modes.first().map(|m| m.span.clone()),
        ),
        (
            "step",
            e.steps.len(),
            e.steps.first().map(|m| m.span.clone()),
        ),
        (
            "rho_inf",
            e.rho_infs.len(),
            e.rho_infs.first().map(|m| m.span.clone()),
        ),
    ] {
        if let (true, Some(span)) = (n > 1, span) {
            c.report(
                &span,
                ProblemKind::Conflict,
                format!(
                    "the reference is one run: give one value for `{key}` (lists belong in \
                     `variants`)"
                ),
            );
            return None;
        }
    }
    Some(StudyRun {
        span: r.span(),
        bodies: e.bodies,
        formulation: e.formulation,
        modes: e.modes.into_iter().next(),
        step: e.steps.into_iter().next(),
        rho_inf: e.rho_infs.into_iter().next(),
        file: e.files.into_iter().next(),
        frame: e.frame,
        rbe2: e.rbe2,
    })
}

fn variant(c: &mut Checker, ctx: &Context, r: &Spanned<RawStudyRun>) -> Vec<StudyRun> {
    let raw = r.get_ref();
    if raw.formulation.is_none()
        && raw.modes.is_none()
        && raw.step.is_none()
        && raw.rho_inf.is_none()
        && raw.file.is_none()
        && raw.frame.is_none()
        && raw.rbe2.is_none()
    {
        c.report(
            &r.span(),
            ProblemKind::MissingKey,
            "this variant changes nothing; give at least one of `formulation`, `modes`, \
             `file`, `step`, `rho_inf`, `frame`, `rbe2`",
        );
        return Vec::new();
    }
    let Some(e) = entry(c, ctx, r, "a variant") else {
        return Vec::new();
    };
    let one = |v: &[Located<usize>]| -> Vec<Option<Located<usize>>> {
        if v.is_empty() {
            vec![None]
        } else {
            v.iter().cloned().map(Some).collect()
        }
    };
    let one_f = |v: &[Located<f64>]| -> Vec<Option<Located<f64>>> {
        if v.is_empty() {
            vec![None]
        } else {
            v.iter().cloned().map(Some).collect()
        }
    };
    let files: Vec<Option<Located<PathBuf>>> = if e.files.is_empty() {
        vec![None]
    } else {
        e.files.iter().cloned().map(Some).collect()
    };
    let mut out = Vec::new();
    for file in files {
        for modes in one(&e.modes) {
            for step in one_f(&e.steps) {
                for rho_inf in one_f(&e.rho_infs) {
                    out.push(StudyRun {
                        span: r.span(),
                        bodies: e.bodies.clone(),
                        formulation: e.formulation.clone(),
                        modes: modes.clone(),
                        step: step.clone(),
                        rho_inf,
                        file: file.clone(),
                        frame: e.frame.clone(),
                        rbe2: e.rbe2.clone(),
                    });
                }
            }
        }
    }
    out
}

/// Checks every key of one entry; `what` names it in messages ("a variant", "the reference").
fn entry(c: &mut Checker, ctx: &Context, r: &Spanned<RawStudyRun>, what: &str) -> Option<Checked1> {
    let raw = r.get_ref();
    let changes_bodies = raw.formulation.is_some()
        || raw.modes.is_some()
        || raw.file.is_some()
        || raw.frame.is_some()
        || raw.rbe2.is_some();
    let bodies = match &raw.bodies {
        Some(b) => body_names(c, ctx, b, changes_bodies, what),
        None => {
            if changes_bodies && !ctx.has_flexible_body() {
                c.report(
                    &r.span(),
                    ProblemKind::MissingKey,
                    format!(
                        "{what} changes `formulation`, `modes` or `file` of every flexible \
                         body, but the scene has none; name the bodies with `bodies = [...]`"
                    ),
                );
                None
            } else {
                Some(None)
            }
        }
    };
    let formulation = match &raw.formulation {
        Some(f) => formulation(c, f).map(Some),
        None => Some(None),
    };
    if let (Some(Some(f)), Some(m)) = (&formulation, &raw.modes) {
        let f = &f.value;
        let modal = KINDS.iter().any(|k| k.name == f && k.modal);
        if !modal {
            c.report(
                &m.span(),
                ProblemKind::Conflict,
                format!(
                    "`modes` applies to formulations \"ffrf\", \"ffrf-lumped\" and \"fncf\" only; a {f:?} body has no mode \
                     count to choose here (rigid: none; gcms: fixed when the body file is made, \
                     `reduce --for gcms --modes K`; full order: every node); remove `modes`"
                ),
            );
            return None;
        }
    }
    let modes = match &raw.modes {
        Some(m) => modes(c, m),
        None => Some(Vec::new()),
    };
    let steps = match &raw.step {
        Some(s) => numbers(c, "step", s, |h| {
            if !(h.is_finite() && h > 0.0) {
                Some(format!("must be a positive number of seconds, found {h}"))
            } else if ctx.end_time.is_finite() && ctx.end_time > 0.0 && h > ctx.end_time {
                Some(format!(
                    "= {h} s is longer than `end_time` = {} s; make it ≤ end_time",
                    ctx.end_time
                ))
            } else {
                None
            }
        }),
        None => Some(Vec::new()),
    };
    let rho_infs = match &raw.rho_inf {
        Some(s) => numbers(c, "rho_inf", s, |x| {
            (!(0.0..=1.0).contains(&x))
                .then(|| format!("(spectral radius at infinity) must be in [0, 1], found {x}"))
        }),
        None => Some(Vec::new()),
    };
    let files = match &raw.file {
        Some(f) => files(c, f),
        None => Some(Vec::new()),
    };
    let frame = match &raw.frame {
        Some(f) => Some(frame_key(c, f)?),
        None => None,
    };
    let rbe2 = match &raw.rbe2 {
        Some(r) => Some(rbe2_key(c, r)?),
        None => None,
    };
    Some(Checked1 {
        frame,
        rbe2,
        files: files?,
        bodies: bodies?,
        formulation: formulation?,
        modes: modes?,
        steps: steps?,
        rho_infs: rho_infs?,
    })
}

fn body_names(
    c: &mut Checker,
    ctx: &Context,
    b: &Spanned<Vec<Spanned<String>>>,
    changes_bodies: bool,
    what: &str,
) -> Option<Option<Vec<Located<String>>>> {
    if !changes_bodies {
        c.report(
            &b.span(),
            ProblemKind::Conflict,
            format!(
                "`bodies` says which bodies `formulation`, `modes` and `file` change, but \
                 {what} sets none of them; remove `bodies` or add `formulation` / `modes` / \
                 `file`"
            ),
        );
        return None;
    }
    if b.get_ref().is_empty() {
        c.report(
            &b.span(),
            ProblemKind::OutOfRange,
            "`bodies` is empty; name at least one body, or remove `bodies` to change every \
             flexible body",
        );
        return None;
    }
    let known = |n: &str| {
        ctx.bodies.valid.iter().any(|x| x.name.value == n)
            || ctx.bodies.failed.iter().any(|x| x == n)
    };
    let mut out = Vec::new();
    let mut ok = true;
    for n in b.get_ref() {
        if !known(n.get_ref()) {
            c.report(
                &n.span(),
                ProblemKind::UnknownReference,
                format!(
                    "unknown body {:?}{} in `bodies`; bodies: {}",
                    n.get_ref(),
                    did_you_mean(
                        n.get_ref(),
                        ctx.bodies.valid.iter().map(|x| x.name.value.as_str())
                    ),
                    list(ctx.bodies.valid.iter().map(|x| x.name.value.as_str()))
                ),
            );
            ok = false;
        } else if out
            .iter()
            .any(|x: &Located<String>| &x.value == n.get_ref())
        {
            c.report(
                &n.span(),
                ProblemKind::Duplicate,
                format!("body {:?} is named twice in `bodies`", n.get_ref()),
            );
            ok = false;
        } else {
            out.push(Located::new(n.get_ref().clone(), n.span()));
        }
    }
    ok.then_some(Some(out))
}

/// A formulation name the design knows (implemented here or not: the runtime decides).
fn formulation(c: &mut Checker, f: &Spanned<String>) -> Option<Located<String>> {
    let name = f.get_ref().as_str();
    let known = KINDS.iter().map(|k| k.name).chain(PLANNED);
    if known.clone().any(|n| n == name) {
        return Some(Located::new(name.to_string(), f.span()));
    }
    c.report(
        &f.span(),
        ProblemKind::BadChoice,
        format!(
            "unknown formulation {name:?}{}; formulations: {}",
            did_you_mean(name, known.clone()),
            list(known)
        ),
    );
    None
}

fn modes(c: &mut Checker, m: &Spanned<CountOrList>) -> Option<Vec<Located<usize>>> {
    let values = match m.get_ref() {
        CountOrList::Count(k) => vec![*k],
        CountOrList::List(v) => v.clone(),
    };
    if values.is_empty() {
        c.report(
            &m.span(),
            ProblemKind::OutOfRange,
            "`modes` is an empty list; give at least one mode count",
        );
        return None;
    }
    if let Some(bad) = values.iter().find(|k| **k < 1) {
        c.report(
            &m.span(),
            ProblemKind::OutOfRange,
            format!("`modes` must be integers ≥ 1, found {bad}"),
        );
        return None;
    }
    Some(
        values
            .into_iter()
            .map(|k| Located::new(k as usize, m.span()))
            .collect(),
    )
}

/// A body file or list of body files, each relative to the scene's folder and required to
/// exist (reported at the `file` value).
fn files(c: &mut Checker, f: &Spanned<FileOrList>) -> Option<Vec<Located<PathBuf>>> {
    let paths = match f.get_ref() {
        FileOrList::One(p) => vec![p.clone()],
        FileOrList::List(v) => v.clone(),
    };
    if paths.is_empty() {
        c.report(
            &f.span(),
            ProblemKind::OutOfRange,
            "`file` is an empty list; give at least one body file",
        );
        return None;
    }
    let mut out = Vec::new();
    let mut ok = true;
    for p in &paths {
        match body_file(c, p, f.span()) {
            Some(x) => out.push(x),
            None => ok = false,
        }
    }
    ok.then_some(out)
}

/// A number or list of numbers; `bad` says what is wrong with a value (`None`: fine).
fn numbers(
    c: &mut Checker,
    key: &str,
    v: &Spanned<NumberOrList>,
    bad: impl Fn(f64) -> Option<String>,
) -> Option<Vec<Located<f64>>> {
    let values = match v.get_ref() {
        NumberOrList::Number(x) => vec![*x],
        NumberOrList::List(l) => l.clone(),
    };
    if values.is_empty() {
        c.report(
            &v.span(),
            ProblemKind::OutOfRange,
            format!("`{key}` is an empty list; give at least one value"),
        );
        return None;
    }
    if let Some(why) = values.iter().find_map(|x| bad(*x)) {
        c.report(&v.span(), ProblemKind::OutOfRange, format!("`{key}` {why}"));
        return None;
    }
    Some(
        values
            .into_iter()
            .map(|x| Located::new(x, v.span()))
            .collect(),
    )
}

/// Reports a variant that repeats an earlier one (same overrides after expansion).
fn duplicates(c: &mut Checker, variants: &[StudyRun]) {
    for (i, v) in variants.iter().enumerate() {
        if let Some(first) = variants[..i].iter().find(|w| w.same_overrides(v)) {
            let there: Span = first.span.clone();
            let line = c.source.location(&there).line;
            c.report(
                &v.span,
                ProblemKind::Duplicate,
                format!(
                    "this variant repeats one already listed (at line {line}) with the same \
                     formulation, modes, file, step and rho_inf; remove one"
                ),
            );
            return;
        }
    }
}
