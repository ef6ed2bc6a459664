//! Comparing a run with the reference: output times on a common grid (the coarser run's), the
//! error of positions relative to the reference's range of motion, and the relative error of
//! stresses.

use flexbody_io::results::Recorder;
use flexbody_io::scene::Quantity;

/// Outputs whose reference range of motion is below this fraction of the largest one do not
/// move (e.g. a point on a fixed hinge) and are left out of the error.
pub const STILL_FRACTION: f64 = 1e-9;

/// Quantity name of stress outputs (compared as relative stress error).
pub const STRESS: &str = "stress";

/// Quantities whose outputs enter the stress error (docs/theory.md §13.9): the stress
/// tensor, von Mises and principal stresses at nodes, and a body's peak von Mises stress.
pub const STRESS_QUANTITIES: [&str; 4] = [STRESS, "von_mises", "principal_stress", "max_von_mises"];

/// True if outputs of quantity `q` enter the stress error.
pub fn is_stress_compared(q: &str) -> bool {
    STRESS_QUANTITIES.contains(&q)
}

/// The columns of a stress output of quantity `q` that the stress error compares: all of
/// them, except for `max_von_mises`, whose value only (column 0) is compared (its node and
/// position say where the peak is, not how large).
fn stress_columns(q: &str, width: usize) -> std::ops::Range<usize> {
    if q == "max_von_mises" {
        0..1.min(width)
    } else {
        0..width
    }
}

/// True if outputs of quantity `q` (as written in scene files) enter the position error: global
/// `position` and global `displacement` (p(t) − p(0), the same motion from another origin, so
/// its error relative to its range of motion is the position's). Body-frame quantities
/// (`displacement_local`) depend on the frame definition, which differs between formulations
/// (an interface-attached Craig–Bampton frame, the Buckens frame of `ffrf-full`, the best-fit
/// frame of ACF/GCMS), so they are not comparable across them.
pub fn is_compared(q: &str) -> bool {
    q == Quantity::Position.name() || q == Quantity::Displacement.name()
}

/// Why outputs of quantity `q` are left out of the comparison (`None`: positions and stresses,
/// which are compared). Each run records them with its own columns; the study does not compare
/// them across formulations.
pub fn left_out_reason(q: &str) -> Option<&'static str> {
    if is_compared(q) || is_stress_compared(q) {
        return None;
    }
    Some(if q == Quantity::ModalCoordinates.name() {
        "its columns are the body's modal coordinates, whose number and meaning change with the \
         formulation and the mode count"
    } else if q == Quantity::DisplacementLocal.name() {
        "it is measured in the body frame, which each formulation defines differently \
         (interface-attached, Buckens, best-fit)"
    } else {
        "the error is measured on positions and displacements only"
    })
}

/// Index of the output called `name` in a recorder.
fn index_of(rec: &Recorder, name: &str) -> Option<usize> {
    rec.outputs().position(|(spec, _)| spec.name == name)
}

/// The output times a run records: every `every`-th multiple of `step` from 0, and the end
/// (the rule of [`crate::run::run`]).
pub fn output_times(end_time: f64, step: f64, every: usize) -> Vec<f64> {
    let n_steps = (end_time / step - 1e-9).ceil().max(0.0) as usize;
    let every = every.max(1);
    (0..=n_steps)
        .filter(|k| k % every == 0 || *k == n_steps)
        .map(|k| k as f64 * step)
        .collect()
}

/// Index pairs (reference row, variant row) at the times of the run with fewer output times
/// (the coarser step); every one of them must be a time of the other run (to 1e-6 of the
/// smallest spacing). `Err` says which time is missing.
pub fn common_times(reference: &[f64], variant: &[f64]) -> Result<Vec<(usize, usize)>, String> {
    let (coarse, fine, coarse_is_ref) = if reference.len() <= variant.len() {
        (reference, variant, true)
    } else {
        (variant, reference, false)
    };
    let spacing = |t: &[f64]| {
        t.windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    };
    let tol = 1e-6 * spacing(fine).min(spacing(coarse)).min(1.0);
    let mut pairs = Vec::with_capacity(coarse.len());
    let mut j = 0;
    for (i, &t) in coarse.iter().enumerate() {
        while j < fine.len() && fine[j] < t - tol {
            j += 1;
        }
        if j == fine.len() || (fine[j] - t).abs() > tol {
            let (who, other) = if coarse_is_ref {
                ("the reference", "the variant")
            } else {
                ("the variant", "the reference")
            };
            return Err(format!(
                "{who} records t = {t} s, which {other} (output times {}) does not",
                describe(fine)
            ));
        }
        pairs.push(if coarse_is_ref { (i, j) } else { (j, i) });
    }
    Ok(pairs)
}

/// `0, h, 2h, …, T` in words, for messages.
fn describe(t: &[f64]) -> String {
    match t {
        [] => "none".to_string(),
        [a] => format!("{a} s"),
        [a, b, .., z] => format!("{a}, {b}, … {z} s"),
        [a, b] => format!("{a}, {b} s"),
    }
}

/// What the error of a compared output is relative to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// A `position` or `displacement` output: relative to the reference's range of motion.
    Motion,
    /// A stress output of a scene without `position` outputs: relative to the reference's
    /// peak row norm at the common times (the stress error's measure, docs/theory.md §13.9).
    Peak,
}

/// One output that enters the `error` column: the scene's `position` outputs, or, in a scene
/// without them, its stress outputs ([`STRESS_QUANTITIES`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ComparedOutput {
    /// Output name.
    pub name: String,
    /// Index in the recorder's outputs.
    pub index: usize,
    /// [`Measure::Motion`]: the reference's range of motion max_t |p_ref(t) − p_ref(0)| \[m\];
    /// [`Measure::Peak`]: the reference's peak row norm max_t |σ_ref(t)| over all its rows
    /// \[Pa\] (what leaves an output without stress out).
    pub range: f64,
    /// What the error is relative to.
    pub measure: Measure,
    /// The columns compared (all, or the value of a `max_von_mises` output).
    pub columns: std::ops::Range<usize>,
}

/// The rows of output `index` of a recorder, as (width, row-major values).
fn rows(rec: &Recorder, index: usize) -> Option<(usize, &[f64])> {
    rec.outputs()
        .nth(index)
        .map(|(spec, values)| (spec.width(), values))
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The outputs of the reference the `error` column compares, and the names of those left out
/// because they do not move (range below [`STILL_FRACTION`] of the largest): its `position`
/// outputs with their range of motion; if it has none, its stress outputs
/// ([`STRESS_QUANTITIES`]) with their peak row norm ([`Measure::Peak`]; an output whose peak is
/// below [`STILL_FRACTION`] of the largest has no stress to compare and is left out the same
/// way).
pub fn compared_outputs(reference: &Recorder) -> (Vec<ComparedOutput>, Vec<String>) {
    let has_positions = reference
        .outputs()
        .any(|(spec, _)| is_compared(&spec.quantity));
    let mut all = Vec::new();
    for (index, (spec, values)) in reference.outputs().enumerate() {
        let w = spec.width();
        let (measure, columns) = if is_compared(&spec.quantity) {
            (Measure::Motion, 0..w)
        } else if !has_positions && is_stress_compared(&spec.quantity) {
            (Measure::Peak, stress_columns(&spec.quantity, w))
        } else {
            continue;
        };
        if values.is_empty() || w == 0 {
            continue;
        }
        let first = &values[..w];
        let zero = vec![0.0; w];
        let origin = match measure {
            Measure::Motion => first,
            Measure::Peak => &zero[..],
        };
        let range = values
            .chunks(w)
            .map(|row| distance(&row[columns.clone()], &origin[columns.clone()]))
            .fold(0.0, f64::max);
        all.push(ComparedOutput {
            name: spec.name.clone(),
            index,
            range,
            measure,
            columns,
        });
    }
    let largest = all.iter().map(|o| o.range).fold(0.0, f64::max);
    let (moving, still): (Vec<_>, Vec<_>) = all
        .into_iter()
        .partition(|o| largest > 0.0 && o.range.is_finite() && o.range > STILL_FRACTION * largest);
    (moving, still.into_iter().map(|o| o.name).collect())
}

/// The reference's stress outputs ([`STRESS_QUANTITIES`]) that have no error column of their
/// own among `compared` and are not left out as `still`: in a scene with `position` outputs,
/// every stress output (its error enters `stress_error` only, and gets a column
/// `error_<output>` of its own).
pub fn stress_columns_of(
    reference: &Recorder,
    compared: &[ComparedOutput],
    still: &[String],
) -> Vec<String> {
    reference
        .outputs()
        .map(|(spec, _)| spec)
        .filter(|spec| is_stress_compared(&spec.quantity))
        .filter(|spec| !compared.iter().any(|o| o.name == spec.name))
        .filter(|spec| !still.contains(&spec.name))
        .map(|spec| spec.name.clone())
        .collect()
}

/// `dev / size`, or `dev` when the reference's peak `size` is zero.
fn relative(dev: f64, size: f64) -> f64 {
    if size > 0.0 {
        dev / size
    } else {
        dev
    }
}

/// Errors of a variant against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Errors {
    /// max over outputs of [`Errors::per_output`] (NaN if any is NaN).
    pub error: f64,
    /// Per compared output: max_t |p_var(t) − p_ref(t)| / range of motion (positions), or
    /// max_t |σ_var − σ_ref| / max_t |σ_ref| (stress outputs of a scene without positions).
    pub per_output: Vec<f64>,
    /// max over stress outputs ([`STRESS_QUANTITIES`]) of max_t |σ_var − σ_ref| / max_t
    /// |σ_ref| (row norms; `max_von_mises`: its value only), docs/theory.md §13.9; `None`
    /// when the runs have no stress output.
    pub stress: Option<f64>,
    /// Per stress output of the reference (name, max_t |σ_var − σ_ref| / max_t |σ_ref|), in
    /// the reference's order: the terms of [`Errors::stress`].
    pub per_stress: Vec<(String, f64)>,
}

/// max over the common times of the row distance of output `index` of the reference and the
/// variant's output of the same name, and of the reference's row norm, over the columns
/// `columns` of each row only (all when `None`). `Err` if the variant does not record it or
/// records it with other columns.
fn max_deviation_of(
    reference: &Recorder,
    variant: &Recorder,
    index: usize,
    pairs: &[(usize, usize)],
    columns: Option<std::ops::Range<usize>>,
) -> Result<(f64, f64), String> {
    let (w, r) = rows(reference, index).ok_or("the reference lost an output")?;
    let name = &reference.spec().outputs[index].name;
    let j = index_of(variant, name)
        .ok_or_else(|| format!("output '{name}' is not recorded by the variant"))?;
    let (wv, v) = rows(variant, j).ok_or("the variant lost an output")?;
    if w != wv {
        return Err(format!(
            "output '{name}' has {wv} columns in the variant and {w} in the reference"
        ));
    }
    let cols = columns.unwrap_or(0..w);
    let zero = vec![0.0; cols.len()];
    let (mut dev, mut size) = (0.0f64, 0.0f64);
    for &(i, j) in pairs {
        let (a, b) = (&r[i * w..(i + 1) * w], &v[j * w..(j + 1) * w]);
        let (a, b) = (&a[cols.clone()], &b[cols.clone()]);
        let d = distance(a, b);
        dev = if d.is_nan() { f64::NAN } else { dev.max(d) };
        size = size.max(distance(a, &zero));
    }
    Ok((dev, size))
}

/// The errors of `variant` against `reference` at the row pairs `pairs` (from
/// [`common_times`]); `outputs` from [`compared_outputs`] of the reference. Outputs are
/// matched by name; only the compared ones (and stresses) must be in both, with the same
/// columns. Other outputs may differ between the runs (e.g. modal coordinates of another
/// mode count). `Err` names a compared output the variant lacks or records otherwise.
pub fn errors(
    reference: &Recorder,
    variant: &Recorder,
    outputs: &[ComparedOutput],
    pairs: &[(usize, usize)],
) -> Result<Errors, String> {
    let mut per_output = Vec::with_capacity(outputs.len());
    for o in outputs {
        let cols = Some(o.columns.clone());
        let (dev, size) = max_deviation_of(reference, variant, o.index, pairs, cols)?;
        per_output.push(match o.measure {
            Measure::Motion => dev / o.range,
            // the stress error's own ratio (below), so that the two columns agree
            Measure::Peak => relative(dev, size),
        });
    }
    let error = per_output.iter().fold(0.0f64, |m, e| {
        if e.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(*e)
        }
    });
    let mut stress: Option<f64> = None;
    let mut per_stress = Vec::new();
    for (index, (spec, _)) in reference.outputs().enumerate() {
        if !is_stress_compared(&spec.quantity) {
            continue;
        }
        let cols = stress_columns(&spec.quantity, spec.columns.len());
        let (dev, size) = max_deviation_of(reference, variant, index, pairs, Some(cols))?;
        let rel = relative(dev, size);
        stress = Some(stress.map_or(rel, |s| s.max(rel)));
        per_stress.push((spec.name.clone(), rel));
    }
    Ok(Errors {
        error,
        per_output,
        stress,
        per_stress,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use flexbody_io::results::{OutputSpec, ResultsSpec};

    fn spec(name: &str, quantity: &str) -> OutputSpec {
        OutputSpec {
            name: name.into(),
            quantity: quantity.into(),
            at: "arm#1".into(),
            columns: vec!["x".into(), "y".into(), "z".into()],
            unit: "m".into(),
        }
    }

    /// A recorder with outputs tip (position), still (position), sigma (stress), speed
    /// (velocity) at times `t`, values from `f(t)` per output.
    fn recorder(t: &[f64], f: impl Fn(usize, f64) -> [f64; 3]) -> Recorder {
        let s = ResultsSpec {
            created_by: "test".into(),
            scene: "test".into(),
            outputs: vec![
                spec("tip", "position"),
                spec("still", "position"),
                spec("sigma", STRESS),
                spec("speed", "velocity"),
            ],
        };
        let mut r = Recorder::new(s, t.len()).unwrap();
        for &ti in t {
            let v: Vec<[f64; 3]> = (0..4).map(|o| f(o, ti)).collect();
            let refs: Vec<&[f64]> = v.iter().map(|x| x.as_slice()).collect();
            r.record(ti, &refs);
        }
        r
    }

    #[test]
    fn output_times_follow_the_run_grid() {
        assert_eq!(output_times(1.0, 0.25, 1), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(output_times(1.0, 0.25, 3), vec![0.0, 0.75, 1.0]);
        // a step that does not divide the end: the last step goes past it
        assert_eq!(output_times(1.0, 0.3, 1).len(), 5);
    }

    #[test]
    fn common_times_take_the_coarser_grid_and_refuse_others() {
        let fine = output_times(0.01, 5e-4, 1);
        let coarse = output_times(0.01, 1e-3, 1);
        let pairs = common_times(&fine, &coarse).unwrap();
        assert_eq!(pairs.len(), coarse.len());
        assert!(pairs
            .iter()
            .all(|&(i, j)| (fine[i] - coarse[j]).abs() < 1e-15));
        assert_eq!(pairs[3], (6, 3));
        let pairs = common_times(&coarse, &fine).unwrap();
        assert_eq!(pairs[3], (3, 6));
        let odd = output_times(0.01, 3e-4, 1);
        let e = common_times(&coarse, &odd).unwrap_err();
        assert!(e.contains("the reference records t = 0.001 s"), "{e}");
    }

    #[test]
    fn position_error_is_relative_to_the_reference_motion() {
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        // reference: tip moves along x by t (range 1), still sits at 1 (range 0)
        let reference = recorder(&t, |o, t| match o {
            0 => [t, 0.0, 0.0],
            1 => [1.0, 0.0, 0.0],
            2 => [100.0 * (1.0 + t), 0.0, 0.0],
            _ => [t, t, t],
        });
        // variant: tip off by 0.02·t in y (max 0.02), stress 1 % high, velocity way off
        let variant = recorder(&t, |o, t| match o {
            0 => [t, 0.02 * t, 0.0],
            1 => [1.0, 1e-3, 0.0],
            2 => [101.0 * (1.0 + t), 0.0, 0.0],
            _ => [0.0; 3],
        });
        let (outputs, still) = compared_outputs(&reference);
        assert_eq!(still, vec!["still".to_string()]);
        assert_eq!(outputs.len(), 1);
        assert_eq!(stress_columns_of(&reference, &outputs, &still), ["sigma"]);
        assert!((outputs[0].range - 1.0).abs() < 1e-15);
        let pairs = common_times(reference.times(), variant.times()).unwrap();
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        assert!((e.error - 0.02).abs() < 1e-15, "{e:?}");
        assert!((e.stress.unwrap() - 0.01).abs() < 1e-12, "{e:?}");
        assert_eq!(e.per_stress.len(), 1);
        assert_eq!(e.per_stress[0].0, "sigma");
        assert!((e.per_stress[0].1 - 0.01).abs() < 1e-12, "{e:?}");
        // against itself: zero
        let z = errors(&reference, &reference, &outputs, &pairs).unwrap();
        assert_eq!((z.error, z.stress), (0.0, Some(0.0)));
    }

    /// A global `displacement` output is compared as a position (docs/scene-format.md, "What
    /// is compared"): relative to its reference's range of motion, with its own column, and
    /// its error equals that of the position of the same point.
    #[test]
    fn displacement_is_compared_as_the_motion_it_is() {
        let t: Vec<f64> = (0..=8).map(|k| k as f64 * 0.125).collect();
        let make = |dy: f64| {
            let s = ResultsSpec {
                created_by: "test".into(),
                scene: "test".into(),
                outputs: vec![
                    spec("tip", "position"),
                    spec("tip_disp", "displacement"),
                    spec("tip_local", "displacement_local"),
                ],
            };
            let mut r = Recorder::new(s, t.len()).unwrap();
            for &ti in &t {
                // the tip starts at (1, 0.1, 0) and moves by (0.5 t², −0.2 t + dy·t, 0)
                let u = [0.5 * ti * ti, -0.2 * ti + dy * ti, 0.0];
                let p = [1.0 + u[0], 0.1 + u[1], u[2]];
                r.record(ti, &[&p, &u, &[9.0 * dy, 0.0, 0.0]]);
            }
            r
        };
        let reference = make(0.0);
        let (outputs, still) = compared_outputs(&reference);
        let names: Vec<&str> = outputs.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["tip", "tip_disp"]);
        assert!(still.is_empty());
        assert!(left_out_reason("displacement").is_none());
        assert!(left_out_reason("displacement_local").is_some());
        // range of motion: |(0.5, −0.2, 0)| at t = 1, for both
        let range = (0.25f64 + 0.04).sqrt();
        assert!(outputs.iter().all(|o| (o.range - range).abs() < 1e-15));
        let variant = make(0.01);
        let pairs = common_times(reference.times(), variant.times()).unwrap();
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        // off by 0.01·t in y: 0.01 at t = 1
        let expected = 0.01 / range;
        assert!((e.per_output[1] - expected).abs() < 1e-14, "{e:?}");
        assert!((e.per_output[0] - e.per_output[1]).abs() < 1e-14, "{e:?}");
        assert!((e.error - expected).abs() < 1e-14, "{e:?}");
    }

    #[test]
    fn peak_von_mises_is_compared_on_its_value_and_von_mises_on_every_column() {
        let t: Vec<f64> = (0..=4).map(|k| k as f64 * 0.25).collect();
        let make = |peak: &dyn Fn(f64) -> [f64; 5], vm: &dyn Fn(f64) -> [f64; 2]| {
            let s = ResultsSpec {
                created_by: "test".into(),
                scene: "test".into(),
                outputs: vec![
                    spec("tip", "position"),
                    OutputSpec {
                        columns: ["value", "node", "x", "y", "z"].map(String::from).to_vec(),
                        ..spec("peak", "max_von_mises")
                    },
                    OutputSpec {
                        columns: vec!["n1.von_mises".into(), "n2.von_mises".into()],
                        ..spec("vm", "von_mises")
                    },
                ],
            };
            let mut r = Recorder::new(s, t.len()).unwrap();
            for &ti in &t {
                r.record(ti, &[&[ti, 0.0, 0.0], &peak(ti), &vm(ti)]);
            }
            r
        };
        // reference peak 200 at node 7; the variant finds 202 at another node elsewhere
        let reference = make(&|_| [200.0, 7.0, 1.0, 0.0, 0.0], &|_| [30.0, 40.0]);
        let variant = make(&|_| [202.0, 9.0, 0.5, 0.1, 0.0], &|_| [30.0, 40.0]);
        let (outputs, _) = compared_outputs(&reference);
        let pairs = common_times(reference.times(), variant.times()).unwrap();
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        assert!((e.stress.unwrap() - 0.01).abs() < 1e-15, "{e:?}");
        // von Mises at nodes: the row distance over its reference's largest row norm (50)
        let variant = make(&|_| [200.0, 7.0, 1.0, 0.0, 0.0], &|_| [33.0, 44.0]);
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        assert!((e.stress.unwrap() - 0.1).abs() < 1e-12, "{e:?}");
        assert!(
            left_out_reason("von_mises").is_none() && left_out_reason("max_von_mises").is_none()
        );
    }

    /// A scene without `position` outputs: its stress outputs are the compared ones, each
    /// relative to the reference's peak row norm, and `error` equals the stress error.
    #[test]
    fn without_positions_the_stress_outputs_are_compared_to_their_peak() {
        let t: Vec<f64> = (0..=4).map(|k| k as f64 * 0.25).collect();
        let make = |scale: f64, node: f64, zero: f64| {
            let s = ResultsSpec {
                created_by: "test".into(),
                scene: "test".into(),
                outputs: vec![
                    spec("sigma", STRESS),
                    OutputSpec {
                        columns: ["value", "node", "x", "y", "z"].map(String::from).to_vec(),
                        ..spec("peak", "max_von_mises")
                    },
                    spec("quiet", "von_mises"),
                    spec("speed", "velocity"),
                ],
            };
            let mut r = Recorder::new(s, t.len()).unwrap();
            for &ti in &t {
                // sigma: (3, 4, 0)·100·(1 + ti)·scale, peak 500 (1 + ti), quiet zero
                let k = 100.0 * (1.0 + ti) * scale;
                let p = 500.0 * (1.0 + ti) * scale;
                r.record(
                    ti,
                    &[
                        &[3.0 * k, 4.0 * k, 0.0],
                        &[p, node, 1.0, 2.0, 3.0],
                        &[zero; 3],
                        &[9.0 * ti; 3],
                    ],
                );
            }
            r
        };
        let reference = make(1.0, 7.0, 0.0);
        let (outputs, still) = compared_outputs(&reference);
        let names: Vec<&str> = outputs.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(names, ["sigma", "peak"]);
        assert_eq!(still, ["quiet"]);
        // each already has its column
        assert!(stress_columns_of(&reference, &outputs, &still).is_empty());
        assert!(outputs.iter().all(|o| o.measure == Measure::Peak));
        // peaks: |(300, 400, 0)|·2 = 1000 at t = 1; the value column only: 1000
        assert_eq!((outputs[0].range, outputs[1].range), (1000.0, 1000.0));
        assert_eq!(
            (outputs[0].columns.clone(), outputs[1].columns.clone()),
            (0..3, 0..1)
        );
        // the variant 2 % high everywhere, its peak at another node (not compared)
        let variant = make(1.02, 9.0, 0.0);
        let pairs = common_times(reference.times(), variant.times()).unwrap();
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        for x in e.per_output.iter().chain([&e.error, &e.stress.unwrap()]) {
            assert!((x - 0.02).abs() < 1e-14, "{e:?}");
        }
        assert_eq!(e.error, e.stress.unwrap());
        // with a position output, the stresses are not in `error` (as before)
        let mixed = recorder(&t, |o, t| if o == 0 { [t, 0.0, 0.0] } else { [1.0; 3] });
        let (outputs, _) = compared_outputs(&mixed);
        assert!(outputs.iter().all(|o| o.measure == Measure::Motion));
        assert_eq!(outputs.len(), 1);
    }

    #[test]
    fn outputs_are_matched_by_name_and_others_may_differ() {
        let t: Vec<f64> = (0..=4).map(|k| k as f64 * 0.25).collect();
        let reference = recorder(&t, |o, t| if o == 0 { [t, 0.0, 0.0] } else { [1.0; 3] });
        let (outputs, _) = compared_outputs(&reference);
        // a variant with the outputs in another order and a modal output of its own width
        let s = ResultsSpec {
            created_by: "test".into(),
            scene: "test".into(),
            outputs: vec![
                OutputSpec {
                    columns: vec!["zeta1".into(), "zeta2".into()],
                    ..spec("modal", "modal_coordinates")
                },
                spec("sigma", STRESS),
                spec("tip", "position"),
            ],
        };
        let mut variant = Recorder::new(s, t.len()).unwrap();
        for &ti in &t {
            variant.record(ti, &[&[0.0, 0.0], &[1.0; 3], &[ti, 0.01, 0.0]]);
        }
        let pairs = common_times(reference.times(), variant.times()).unwrap();
        let e = errors(&reference, &variant, &outputs, &pairs).unwrap();
        assert!((e.error - 0.01).abs() < 1e-15, "{e:?}");
        assert_eq!(e.stress, Some(0.0));
        // a compared output the variant lacks, or records with other columns: named
        let s = ResultsSpec {
            created_by: "test".into(),
            scene: "test".into(),
            outputs: vec![OutputSpec {
                columns: vec!["x".into(), "y".into()],
                ..spec("tip", "position")
            }],
        };
        let mut narrow = Recorder::new(s, 1).unwrap();
        for &ti in &t {
            narrow.record(ti, &[&[ti, 0.0]]);
        }
        let why = errors(&reference, &narrow, &outputs, &pairs).unwrap_err();
        assert!(
            why.contains("'tip' has 2 columns in the variant and 3"),
            "{why}"
        );
        let empty = Recorder::new(
            ResultsSpec {
                created_by: "test".into(),
                scene: "test".into(),
                outputs: vec![],
            },
            1,
        )
        .unwrap();
        let why = errors(&reference, &empty, &outputs, &pairs).unwrap_err();
        assert!(
            why.contains("'tip' is not recorded by the variant"),
            "{why}"
        );
        // the reasons for what is left out
        assert!(left_out_reason("position").is_none() && left_out_reason(STRESS).is_none());
        assert!(left_out_reason("modal_coordinates")
            .unwrap()
            .contains("mode count"));
        assert!(left_out_reason("displacement_local")
            .unwrap()
            .contains("body frame"));
        assert!(left_out_reason("energy")
            .unwrap()
            .contains("positions and displacements only"));
    }
}
