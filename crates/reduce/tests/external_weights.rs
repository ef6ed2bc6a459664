//! Node-set files with a weight column give the interfaces their weights: stored in the body
//! file as the file's weights normalised to Σ = 1 (to 1e-15), used by the Craig–Bampton basis
//! (the mesh's own sub-cell weights written into the file reproduce the mesh-built body) and by
//! `--add-mass` on the set; `--weight-rule` combinations that cannot apply are refused.

use crate::external_cli_support as support;

use std::fmt::Write as _;

use flexbody_io::body::InterfaceData;
use flexbody_io::matrix_market::read_matrix_market;
use support::{frequencies, max_rel_diff, reduce, stderr, Fixture, CB};

fn cb_args(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = CB.iter().map(|s| s.to_string()).collect();
    v.push("6".into());
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

/// The Craig–Bampton options without `--modes` (which [`Fixture::external`] adds).
fn cb_external(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = CB[..6].iter().map(|s| s.to_string()).collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

fn interface(f: &Fixture, body: &str, name: &str) -> InterfaceData {
    f.body(body).interface(name).expect("interface")
}

#[test]
fn file_weights_reproduce_the_mesh_built_interfaces() {
    let f = Fixture::exported();
    let mesh_body = f.body("mesh_cb.h5");
    let mut text = String::from("name,node,weight\n");
    for name in ["left", "right"] {
        let i = mesh_body.interface(name).unwrap();
        assert_eq!(i.weight_rule, "sub-cell-area");
        for (n, w) in i.nodes.iter().zip(&i.weights) {
            let _ = writeln!(text, "{name},{n},{w:.17e}");
        }
    }
    let sets = f.write("weighted.csv", &text);
    let b = f.external_ok(
        &f.p("fe/nodes.csv"),
        "ext_cb.h5",
        &refs(&cb_external(&["--node-sets", &sets])),
    );
    for name in ["left", "right"] {
        let (got, want) = (
            interface(&f, "ext_cb.h5", name),
            interface(&f, "mesh_cb.h5", name),
        );
        assert_eq!(got.weight_rule, "file");
        assert_eq!(got.area, 0.0, "area unknown without surface elements");
        assert_eq!(got.nodes, want.nodes);
        let dw = got
            .weights
            .iter()
            .zip(&want.weights)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let dp = (0..3)
            .map(|c| (got.reference_point[c] - want.reference_point[c]).abs())
            .fold(0.0, f64::max);
        println!(
            "{name}: weights deviate {dw:.1e}, reference point {dp:.1e} m from the mesh-built body"
        );
        assert!(dw <= 1e-15 && dp <= 1e-15, "{name}: {dw:e} {dp:e}");
    }
    let d = max_rel_diff(&frequencies(&b), &frequencies(&mesh_body));
    println!("Craig–Bampton frequencies with the file's weights deviate {d:.1e} from the mesh-built body");
    assert!(d <= 1e-9, "{d:e}");
    // equal weights give a different RBE3 interface and a different basis: the weights matter
    let eq = f.external_ok(
        &f.p("fe/nodes.csv"),
        "eq_cb.h5",
        &refs(&cb_external(&["--node-sets", &f.p("fe/sets.csv")])),
    );
    assert_eq!(interface(&f, "eq_cb.h5", "right").weight_rule, "equal");
    let d_eq = max_rel_diff(&frequencies(&eq), &frequencies(&mesh_body));
    println!("with equal weights instead: {d_eq:.1e}");
    assert!(
        d_eq > 1e3 * d.max(1e-12),
        "equal weights change the basis: {d_eq:e}"
    );
}

#[test]
fn arbitrary_file_weights_round_trip_normalised_and_spread_added_mass() {
    let f = Fixture::exported();
    let right = f.body("mesh_cb.h5").mesh().unwrap().node_sets["right"].clone();
    let coords = f.body("mesh_cb.h5").mesh().unwrap().nodes;
    // one set per file, named after it, written in reverse node order with a header
    let raw: Vec<f64> = (0..right.len())
        .map(|k| 1.0 + 0.25 * (k % 7) as f64 + 1e-3 / (k + 1) as f64)
        .collect();
    let mut text = String::from("Node ID, Weight\n");
    for (n, w) in right.iter().zip(&raw).rev() {
        let _ = writeln!(text, "{n}, {w:.17e}");
    }
    let sets = f.write("right.csv", &text);
    let b = f.external_ok(
        &f.p("fe/nodes.csv"),
        "w.h5",
        &[
            "--interface",
            "right:rbe3",
            "--node-sets",
            &sets,
            "--add-mass",
            "right:0.5",
            "--export-matrices",
            &f.p("fe2"),
        ],
    );
    drop(b);
    let sum: f64 = raw.iter().sum();
    let want: Vec<f64> = raw.iter().map(|w| w / sum).collect();
    let got = interface(&f, "w.h5", "right");
    assert_eq!(got.nodes, right);
    assert_eq!(got.weight_rule, "file");
    let dw = got
        .weights
        .iter()
        .zip(&want)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let mut p = [0.0; 3];
    for (&n, w) in right.iter().zip(&want) {
        for c in 0..3 {
            p[c] += w * coords[n as usize][c];
        }
    }
    let dp = (0..3)
        .map(|c| (got.reference_point[c] - p[c]).abs())
        .fold(0.0, f64::max);
    println!("stored weights deviate {dw:.1e} from w/Σw of the file, reference point {dp:.1e} m");
    assert!(dw <= 1e-15 && dp <= 1e-15, "{dw:e} {dp:e}");
    // --add-mass right:0.5 puts 0.5 w_i/Σw on each node's M_s diagonal, nothing elsewhere
    let diag = |path: &str| {
        let m = read_matrix_market(std::path::Path::new(&f.p(path)))
            .unwrap()
            .matrix;
        let mut d = vec![0.0; m.nrows];
        let mut off = 0.0;
        for (i, j, v) in m.entries {
            if i == j {
                d[i] += v;
            } else {
                off += v.abs();
            }
        }
        (d, off)
    };
    let ((before, off0), (after, off1)) = (diag("fe/mass_scalar.mtx"), diag("fe2/mass_scalar.mtx"));
    assert_eq!(
        off0.to_bits(),
        off1.to_bits(),
        "off-diagonal mass unchanged"
    );
    let mut expected = vec![0.0; before.len()];
    for (&n, w) in right.iter().zip(&want) {
        expected[n as usize] = 0.5 * w;
    }
    let dev = before
        .iter()
        .zip(&after)
        .zip(&expected)
        .map(|((b, a), e)| ((a - b) - e).abs() / b)
        .fold(0.0, f64::max);
    println!("added mass per node deviates {dev:.1e} (relative to the nodal mass) from 0.5 w_i/Σw");
    assert!(dev <= 1e-12, "{dev:e}");
}

#[test]
fn weight_rules_that_cannot_apply_are_refused() {
    let f = Fixture::exported();
    let (m, k, nodes) = (
        f.p("fe/mass.mtx"),
        f.p("fe/stiffness.mtx"),
        f.p("fe/nodes.csv"),
    );
    for rule in ["subcell", "consistent", "corner"] {
        let o = f.external(
            &m,
            &k,
            &nodes,
            "r.h5",
            &["--interface", "right:rbe3", "--weight-rule", rule],
        );
        f.refused(o, "r.h5", &[
            &format!("--weight-rule {rule} computes node weights from surface element areas, and external matrices come without elements"),
            "give the weights in the node-set file (a weight column: node,weight or name,node,weight), or use --weight-rule equal",
        ]);
    }
    let sets = f.write("right.csv", "node,weight\n1,1\n2,3\n");
    let o = f.external(
        &m,
        &k,
        &nodes,
        "r.h5",
        &[
            "--interface",
            "right",
            "--node-sets",
            &sets,
            "--weight-rule",
            "equal",
        ],
    );
    f.refused(o, "r.h5", &["node set 'right' has weights in its node-set file (weight column) and --weight-rule equal was given too: drop --weight-rule to use the file's weights, or drop the weight column"]);
    // equal weights without a weight column, by rule or by default
    let plain_sets = f.p("fe/sets.csv");
    for extra in [&["--weight-rule", "equal"][..], &[][..]] {
        let mut args = vec![
            "--interface",
            "right:rbe3",
            "--node-sets",
            plain_sets.as_str(),
        ];
        args.extend_from_slice(extra);
        f.external_ok(&nodes, "eq.h5", &args);
        let i = interface(&f, "eq.h5", "right");
        assert_eq!(i.weight_rule, "equal");
        assert!(i
            .weights
            .iter()
            .all(|w| (w - 1.0 / i.nodes.len() as f64).abs() <= 1e-16));
        std::fs::remove_file(f.p("eq.h5")).unwrap();
    }
    // a mesh with --weight-rule equal: 1/k, and the area is still measured
    let mesh = support::mesh("block_tet4.msh");
    let o = reduce(&refs(
        &[
            vec![
                mesh.to_str().unwrap().to_string(),
                "-o".into(),
                f.p("mesh_eq.h5"),
                "--quiet".into(),
                "--weight-rule".into(),
                "equal".into(),
            ],
            cb_args(&[]),
        ]
        .concat(),
    ));
    assert!(o.status.success(), "{}", stderr(&o));
    let (i, area) = (
        interface(&f, "mesh_eq.h5", "right"),
        interface(&f, "mesh_cb.h5", "right").area,
    );
    assert_eq!(i.weight_rule, "equal");
    assert!(i
        .weights
        .iter()
        .all(|w| (w - 1.0 / i.nodes.len() as f64).abs() <= 1e-16));
    assert!(
        (i.area - area).abs() <= 1e-15 && (area - 0.01).abs() < 1e-12,
        "{} {area}",
        i.area
    );
    // --help names the rules and the defaults
    let help = String::from_utf8_lossy(&reduce(&["--help"]).stdout).into_owned();
    for s in [
        "`subcell`",
        "`equal`",
        "the default with a mesh",
        "(the default there)",
    ] {
        assert!(help.contains(s), "--help lacks '{s}'");
    }
}
