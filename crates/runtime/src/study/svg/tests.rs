//! The figure on a made-up study: labels by formulation and modes, series in mode order, tick
//! labels unique per axis, point labels and the legend clear of every point. The SVG is read
//! back with a small tag scanner (plotters writes one element per line, attributes quoted).

use super::*;
use crate::study::{RunFigures, StudyRow};

fn row(id: &str, formulation: &str, modes: Option<usize>, wall: f64, error: f64) -> StudyRow {
    StudyRow {
        id: id.into(),
        location: "s.toml:1:1".into(),
        formulation: formulation.into(),
        modes,
        file: None,
        model: None,
        step: 1e-3,
        rho_inf: 0.8,
        outcome: Ok(RunFigures {
            wall_time_s: wall,
            repeats: 1,
            steps: 1000,
            rejected_steps: 0,
            newton_iterations: 3000,
            energy_drift: 1e-6,
            linearity: 1e-3,
            error,
            output_errors: vec![error],
            stress_error: None,
            stress_errors: vec![],
        }),
    }
}

/// ffrf 2, 8, 4, 16 modes in the order the machine ran them (wall time 2 → 8 → 4 → 16), and
/// acf, gcms, linear points; the labels and series as `run_study` makes them.
fn report() -> StudyReport {
    let variants = vec![
        row("v1", "ffrf", Some(2), 0.010, 3e-2),
        row("v2", "ffrf", Some(8), 0.020, 2e-3),
        row("v3", "ffrf", Some(4), 0.030, 9e-3),
        row("v4", "ffrf", Some(16), 0.050, 4e-4),
        row("v5", "acf", None, 2.0, 1e-3),
        row("v6", "gcms", None, 0.2, 5e-3),
        row("v7", "linear", None, 0.8, 4e-2),
    ];
    let labels = variants
        .iter()
        .map(|r| match r.modes {
            Some(m) => format!("{} {m} modes", r.formulation),
            None => r.formulation.clone(),
        })
        .collect();
    let series = variants.iter().map(|r| r.formulation.clone()).collect();
    StudyReport {
        scene: "slider_crank.toml".into(),
        compared: vec!["tip".into()],
        stress_columns: vec![],
        still: vec![],
        left_out: vec![],
        warnings: vec![],
        reference: row("reference", "ffrf-full", None, 40.0, 0.0),
        variants,
        labels,
        series,
    }
}

/// Every `<tag .../>` or `<tag ...>text</tag>` of the SVG: (attributes, text).
fn elements(svg: &str, tag: &str) -> Vec<(Vec<(String, String)>, String)> {
    let open = format!("<{tag} ");
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find(&open) {
        rest = &rest[i + open.len()..];
        let end = rest.find('>').unwrap();
        let head = &rest[..end];
        let mut attrs = Vec::new();
        let mut h = head;
        while let Some(eq) = h.find("=\"") {
            let key = h[..eq].trim().to_string();
            let after = &h[eq + 2..];
            let close = after.find('"').unwrap();
            attrs.push((key, after[..close].to_string()));
            h = &after[close + 1..];
        }
        let text = if head.ends_with('/') {
            String::new()
        } else {
            let body = &rest[end + 1..];
            body[..body.find('<').unwrap()].trim().to_string()
        };
        out.push((attrs, text));
    }
    out
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str) -> &'a str {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no attribute {key} in {attrs:?}"))
}

fn num(attrs: &[(String, String)], key: &str) -> i32 {
    attr(attrs, key).parse::<f64>().unwrap().round() as i32
}

#[test]
fn series_follow_the_mode_count_not_the_wall_time() {
    let s = series(&report());
    let names: Vec<&str> = s.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["ffrf", "acf", "gcms", "linear"]);
    let ffrf: Vec<&str> = s[0].1.iter().map(|p| p.label.as_str()).collect();
    assert_eq!(
        ffrf,
        [
            "ffrf 2 modes",
            "ffrf 4 modes",
            "ffrf 8 modes",
            "ffrf 16 modes"
        ]
    );
}

#[test]
fn tick_labels_are_short_and_tell_ticks_apart() {
    assert_eq!(tick_label(1e-3), "1e-3");
    assert_eq!(tick_label(2e-3), "2e-3");
    assert_eq!(tick_label(2.5e-3), "2.5e-3");
    assert_eq!(tick_label(0.0030000000000000005), "3e-3");
    assert_eq!(tick_label(1.25), "1.25e0");
}

#[test]
fn the_figure_labels_points_by_formulation_and_keeps_them_clear() {
    let report = report();
    let svg = study_svg(&report, Path::new("study.svg")).unwrap();
    let texts = elements(&svg, "text");
    let content: Vec<&str> = texts.iter().map(|(_, t)| t.as_str()).collect();
    for label in &report.labels {
        assert!(
            content.contains(&label.as_str()),
            "no {label:?}: {content:?}"
        );
    }
    assert!(
        !content
            .iter()
            .any(|t| t.starts_with('v') && t[1..].parse::<u32>().is_ok()),
        "a point is labelled by its variant id: {content:?}"
    );
    // tick labels: numbers, unique on each axis (y right-aligned, x centred)
    for anchor in ["end", "middle"] {
        let ticks: Vec<&str> = texts
            .iter()
            .filter(|(a, t)| attr(a, "text-anchor") == anchor && t.parse::<f64>().is_ok())
            .map(|(_, t)| t.as_str())
            .collect();
        assert!(ticks.len() >= 2, "axis {anchor}: {ticks:?}");
        let mut unique = ticks.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(
            unique.len(),
            ticks.len(),
            "duplicate tick labels: {ticks:?}"
        );
    }
    // one circle per point in the plot (the legend's markers are right of it); no label box
    // touches any circle
    let all_circles: Vec<(i32, i32, i32)> = elements(&svg, "circle")
        .iter()
        .map(|(a, _)| (num(a, "cx"), num(a, "cy"), num(a, "r")))
        .collect();
    let circles: Vec<(i32, i32, i32)> = all_circles
        .iter()
        .copied()
        .filter(|c| c.0 < PLOT_WIDTH as i32)
        .collect();
    assert_eq!(circles.len(), report.variants.len());
    assert_eq!(
        all_circles.len(),
        circles.len() + 4,
        "a marker per series in the legend"
    );
    let right = circles.iter().map(|c| c.0 + c.2).max().unwrap();
    for (a, t) in &texts {
        if !report.labels.contains(t) || attr(a, "text-anchor") != "start" {
            continue;
        }
        let b = label_box(t, (num(a, "x"), num(a, "y")));
        for c in &circles {
            assert!(
                !circle_touches(b, (c.0, c.1), c.2),
                "label {t:?} at {b:?} covers the point at {c:?}"
            );
        }
    }
    // the legend (its own font size) is right of the plot, past every point
    let legend: Vec<&(Vec<(String, String)>, String)> = texts
        .iter()
        .filter(|(a, _)| (attr(a, "font-size").parse::<f64>().unwrap() - 14.0 / 1.24).abs() < 1e-6)
        .collect();
    for name in ["reference (ffrf-full)", "ffrf", "acf", "gcms", "linear"] {
        assert!(
            legend.iter().any(|(_, t)| t == name),
            "no legend entry {name:?}: {legend:?}"
        );
    }
    for (a, t) in &legend {
        assert!(
            num(a, "x") > PLOT_WIDTH as i32 && num(a, "x") > right,
            "{t}: {a:?}"
        );
    }
    // the ffrf line runs through 2, 4, 8, 16 modes: x goes right, right, left (8 modes ran
    // faster than 4), right
    let lines: Vec<Vec<(f64, f64)>> = elements(&svg, "polyline")
        .iter()
        .map(|(a, _)| {
            attr(a, "points")
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect();
    let ffrf = lines
        .iter()
        .find(|l| l.len() == 4)
        .unwrap_or_else(|| panic!("no 4-point line: {lines:?}"));
    let dx: Vec<bool> = ffrf.windows(2).map(|w| w[1].0 > w[0].0).collect();
    assert_eq!(dx, [true, false, true], "{ffrf:?}");
    // and down in error every step
    assert!(ffrf.windows(2).all(|w| w[1].1 > w[0].1), "{ffrf:?}");
}

#[test]
fn labels_move_off_crowded_points() {
    // three points in a row 12 px apart: no label may sit on a neighbour
    let pts: Vec<((i32, i32), String)> = (0..3)
        .map(|k| ((200 + 12 * k, 200), format!("ffrf {} modes", 2 << k)))
        .collect();
    let at = place_labels(&pts, (0, 0, 700, 500));
    for ((_, text), c) in pts.iter().zip(&at) {
        let b = label_box(text, *c);
        for (p, _) in &pts {
            assert!(
                !circle_touches(b, *p, POINT_RADIUS),
                "{text} at {b:?} on {p:?}"
            );
        }
    }
}

/// A series of one point (a variant naming another body file) is its marker alone, with its
/// label, and its legend entry shows that marker in its colour; a failed variant and one equal
/// to the reference are named under "not drawn".
#[test]
fn a_one_point_series_has_its_marker_label_and_legend_entry() {
    let mut file_variant = row("v1", "ffrf", Some(12), 0.03, 2e-3);
    file_variant.file = Some("free.h5".into());
    let mut failed = row("v2", "acf", None, 0.0, 0.0);
    failed.outcome = Err("no /invariants/acf".into());
    let same = row("v3", "ffrf", Some(12), 0.02, 0.0);
    let report = StudyReport {
        scene: "plate.toml".into(),
        compared: vec!["tip".into()],
        stress_columns: vec![],
        still: vec![],
        left_out: vec![],
        warnings: vec![],
        reference: row("reference", "ffrf", Some(12), 0.02, 0.0),
        labels: vec![
            "ffrf 12 modes, free.h5".into(),
            "acf".into(),
            "ffrf 12 modes".into(),
        ],
        series: vec!["ffrf, free.h5".into(), "acf".into(), "ffrf".into()],
        variants: vec![file_variant, failed, same],
    };
    assert_eq!(
        not_drawn(&report),
        ["v2: failed", "v3: error 0 (= reference)"]
    );
    let svg = study_svg(&report, Path::new("study.svg")).unwrap();
    assert!(
        elements(&svg, "polyline")
            .iter()
            .all(|(a, _)| attr(a, "points").split_whitespace().count() > 1),
        "a one-point line: {svg}"
    );
    let circles = elements(&svg, "circle");
    let (plot, legend): (Vec<_>, Vec<_>) = circles
        .iter()
        .partition(|(a, _)| num(a, "cx") < PLOT_WIDTH as i32);
    assert_eq!((plot.len(), legend.len()), (1, 1), "{circles:?}");
    assert_eq!(attr(&plot[0].0, "fill"), attr(&legend[0].0, "fill"));
    let texts: Vec<String> = elements(&svg, "text").into_iter().map(|(_, t)| t).collect();
    for want in [
        "ffrf 12 modes, free.h5",
        "ffrf, free.h5",
        "reference (ffrf)",
        "not drawn (see study.csv):",
        "v2: failed",
        "v3: error 0 (= reference)",
    ] {
        assert!(texts.iter().any(|t| t == want), "no {want:?}: {texts:?}");
    }
}

/// `report()` with the variants' wall times and errors replaced by `points` (ffrf, modes
/// 1, 2, …) and the reference's wall time `reference`.
fn report_with(points: &[(f64, f64)], reference: f64) -> StudyReport {
    let mut r = report();
    r.variants = points
        .iter()
        .enumerate()
        .map(|(i, &(w, e))| row(&format!("v{}", i + 1), "ffrf", Some(i + 1), w, e))
        .collect();
    r.labels = r
        .variants
        .iter()
        .map(|v| format!("ffrf {} modes", v.modes.unwrap()))
        .collect();
    r.series = vec!["ffrf".into(); r.variants.len()];
    r.reference = row("reference", "ffrf-full", None, reference, 0.0);
    r
}

/// The tick values an axis of the SVG labels (`anchor` "end": y, "middle": x).
fn tick_values(svg: &str, anchor: &str) -> Vec<f64> {
    elements(svg, "text")
        .iter()
        .filter(|(a, _)| attr(a, "text-anchor") == anchor)
        .filter_map(|(_, t)| t.parse::<f64>().ok())
        .collect()
}

#[test]
fn log_ticks_label_every_range() {
    // inside one decade: 1, 2, 5 × 10^k
    let (labelled, grid) = log_ticks(1.5e-3, 8e-3);
    assert_eq!(labelled, [2e-3, 5e-3]);
    assert_eq!(grid, [2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 7e-3, 8e-3]);
    // the newcomer's axis, 1.2e-4 … 0.15: ticks down to 2e-4 (was 1e-3 the lowest)
    let (labelled, _) = log_ticks(1.18e-4, 0.147);
    assert_eq!(labelled.first(), Some(&2e-4));
    assert_eq!(labelled.last(), Some(&0.1));
    assert_eq!(labelled.len(), 9);
    // wide: powers of ten, at most MAX_POWER_TICKS
    let (labelled, _) = log_ticks(1e-12, 1.0);
    assert_eq!(labelled.len(), 7, "every second power: {labelled:?}");
    assert!(labelled.iter().all(|v| tick_label(*v).starts_with("1e")));
    assert!(log_ticks(0.0, 1.0).0.is_empty());
}

/// Every log axis of study.svg has labelled ticks near both of its ends, whatever its range
/// (the case of the report: an error axis from 1.2e-4 to 0.15 had no label below 1e-3, a wall
/// time axis from 0.011 s to 6.8 s none below 0.1 s; an axis inside one decade had one or none).
#[test]
fn every_axis_is_labelled_near_both_ends() {
    let cases = [
        // (wall time, error) of 16 variants of the clamped hex20 block, reference 1.04 s
        report_with(
            &[
                (0.0167, 0.0976),
                (0.0174, 0.0336),
                (0.0179, 7.78e-3),
                (0.0185, 4.22e-3),
                (0.0212, 2.53e-3),
                (0.0244, 1.77e-4),
                (0.106, 2.15e-3),
                (0.338, 1.70e-3),
                (4.54, 1.03e-3),
            ],
            1.04,
        ),
        // every figure inside one decade
        report_with(&[(0.5, 2e-3), (0.6, 2.5e-3), (0.7, 3e-3)], 0.55),
    ];
    for report in &cases {
        let svg = study_svg(report, Path::new("study.svg")).unwrap();
        let walls = report
            .variants
            .iter()
            .chain([&report.reference])
            .map(|r| r.outcome.as_ref().unwrap().wall_time_s);
        let errors = report
            .variants
            .iter()
            .map(|r| r.outcome.as_ref().unwrap().error);
        let axes = [
            ("middle", log_range(walls, (1e-3, 1.0))),
            ("end", log_range(errors, (1e-6, 1.0))),
        ];
        for (anchor, (lo, hi)) in axes {
            let ticks = tick_values(&svg, anchor);
            assert!(ticks.len() >= 2, "axis {anchor} {lo}…{hi}: {ticks:?}");
            let (first, last) = ticks
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(*t), b.max(*t)));
            assert!(
                first <= 2.5 * lo && last >= hi / 2.5,
                "axis {anchor} {lo:.3e}…{hi:.3e}: labelled {ticks:?}"
            );
        }
    }
}
