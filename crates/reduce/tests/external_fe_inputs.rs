//! External matrices as other FE tools write them, through the `reduce` binary: node CSVs with
//! header lines and label columns, and every combination of reader formats (MatrixMarket or
//! Abaqus coordinate matrices, node CSV or Abaqus `.inp`). Each accepted variant gives the same
//! free-free frequencies as the plain export; each refused one names the file, the line and the
//! format every file was read as.

use crate::external_cli_support as support;

use support::{frequencies, max_rel_diff, stderr, stdout, Fixture};

#[test]
fn node_csvs_with_headers_and_labels_give_the_same_body() {
    let f = Fixture::exported();
    let base = f.external_ok(&f.p("fe/nodes.csv"), "base.h5", &[]);
    let f0 = frequencies(&base);
    let n = base.node_count().unwrap();
    assert_eq!(
        base.mesh().unwrap().node_tags,
        (0..n as i64).collect::<Vec<_>>()
    );

    let one_based = |k: usize| k as i64 + 1;
    let zero_based = |k: usize| k as i64;
    let arbitrary = |k: usize| 1000 + 3 * k as i64;
    for (file, header, label, tags) in [
        (
            "n1.csv",
            Some("id,x,y,z"),
            Some(&one_based as &dyn Fn(usize) -> i64),
            1,
        ),
        (
            "n2.csv",
            Some("Node , X , Y , Z"),
            Some(&zero_based as &dyn Fn(usize) -> i64),
            0,
        ),
        ("n3.csv", None, Some(&arbitrary as &dyn Fn(usize) -> i64), 2),
        ("n4.csv", Some("x,y,z"), None, 3),
    ] {
        let path = f.nodes_file(file, header, label);
        let b = f.external_ok(&path, &format!("{file}.h5"), &[]);
        let d = max_rel_diff(&frequencies(&b), &f0);
        println!("{file}: frequencies deviate {d:.1e} from the plain export");
        assert!(d <= 1e-12, "{file}: {d:e}");
        let want: Vec<i64> = match tags {
            1 => (1..=n as i64).collect(),
            2 => (0..n).map(|k| 1000 + 3 * k as i64).collect(),
            _ => (0..n as i64).collect(),
        };
        assert_eq!(b.mesh().unwrap().node_tags, want, "{file}: /mesh/node_tags");
    }
    // sets by label go with the label column; the body's sets are the mesh's
    let path = f.nodes_file("lab.csv", None, Some(&arbitrary));
    let mesh_sets = f.body("mesh_cb.h5").mesh().unwrap().node_sets;
    let mut sets = String::from("name,node\n");
    for (name, nodes) in &mesh_sets {
        for &k in nodes.iter().rev() {
            sets.push_str(&format!("{name},{}\n", arbitrary(k as usize)));
        }
    }
    let sets = f.write("lab_sets.csv", &sets);
    let b = f.external_ok(&path, "lab.h5", &["--node-sets", &sets]);
    assert_eq!(b.mesh().unwrap().node_sets, mesh_sets);
    // …and a 0-based set file against labelled nodes is refused with the label range
    let o = f.external(
        &f.p("fe/mass.mtx"),
        &f.p("fe/stiffness.mtx"),
        &path,
        "bad.h5",
        &["--node-sets", &f.p("fe/sets.csv")],
    );
    f.refused(
        o,
        "bad.h5",
        &[
            "sets.csv:2: node",
            "is not a node label of",
            "lab.csv (its 1074 labels lie in 1000..=4219; with labels, set files refer to nodes by label)",
        ],
    );
}

#[test]
fn inconsistent_node_files_are_refused_naming_file_and_line() {
    let f = Fixture::exported();
    let (m, k) = (f.p("fe/mass.mtx"), f.p("fe/stiffness.mtx"));
    // labels 1..n out of file order: ambiguous with MatrixMarket rows
    let swapped = |k: usize| match k {
        4 => 6,
        5 => 5,
        6 => 7,
        7 => 8,
        k => k as i64 + 1,
    };
    let path = f.nodes_file("swap.csv", Some("node,x,y,z"), Some(&swapped));
    let o = f.external(&m, &k, &path, "swap.h5", &[]);
    let e = f.refused(
        o,
        "swap.h5",
        &[
            "swap.csv:6: node label 6 in node row 4 (0-based, file order): the labels are 1..=1074 but not in file order",
            "mass.mtx and ",
            "stiffness.mtx are read as MatrixMarket, which is mapped to nodes in file order",
            "sort the nodes by label",
        ],
    );
    println!("{e}");
    // a duplicate label, a row with a missing field
    let dup = |k: usize| if k == 9 { 3 } else { k as i64 + 1 };
    let path = f.nodes_file("dup.csv", Some("id,x,y,z"), Some(&dup));
    let o = f.external(&m, &k, &path, "dup.h5", &[]);
    f.refused(
        o,
        "dup.h5",
        &["dup.csv:11: node label 3 appears again (first on line 4); node labels must be unique (", "was read as node CSV)"],
    );
    let text = f.read("fe/nodes.csv").replacen('\n', "\n1,", 1);
    let long = f.write("long.csv", &text);
    let o = f.external(&m, &k, &long, "long.h5", &[]);
    f.refused(
        o,
        "long.h5",
        &["long.csv:2: expected 'x,y,z' (3 numbers, m), found 4 fields"],
    );
    let o = f.external(
        &m,
        &k,
        &f.write("abq.csv", "*Heading\n*Node\n1, 0, 0, 0\n"),
        "abq.h5",
        &[],
    );
    f.refused(o, "abq.h5", &["abq.csv:1: '*Heading' is an Abaqus keyword line, not a CSV header: name an Abaqus input file *.inp"]);
}

#[test]
fn every_combination_of_reader_formats_works_or_names_the_formats() {
    let f = Fixture::exported();
    let (m, k) = (f.p("fe/mass.mtx"), f.p("fe/stiffness.mtx"));
    let base = f.external_ok(&f.p("fe/nodes.csv"), "base.h5", &[]);
    let f0 = frequencies(&base);
    let mesh_sets = f.body("mesh_cb.h5").mesh().unwrap().node_sets;
    let right = mesh_sets["right"].clone();
    let inp = f.inp_file("block.inp", &[("right", right.clone())]);
    let m_abq = f.abaqus_matrix("mass", "mass_abq.mtx");
    let k_abq = f.abaqus_matrix("stiffness", "stiff_abq.mtx");
    let one_based = |k: usize| k as i64 + 1;
    let labelled = f.nodes_file("lab.csv", Some("id,x,y,z"), Some(&one_based));
    let plain = f.p("fe/nodes.csv");

    // accepted combinations: (mass, stiffness, nodes, formats in the summary)
    for (name, mass, stiff, nodes, shown) in [
        (
            "mm_csv",
            &m,
            &k,
            &plain,
            [
                "mass.mtx (MatrixMarket, interleaved DOFs)",
                "nodes.csv (node CSV without a label column, nodes by row)",
            ],
        ),
        (
            "mm_inp",
            &m,
            &k,
            &inp,
            [
                "stiffness.mtx (MatrixMarket, interleaved DOFs)",
                "block.inp (Abaqus input, *Node and *Nset)",
            ],
        ),
        (
            "abq_inp",
            &m_abq,
            &k_abq,
            &inp,
            [
                "mass_abq.mtx (Abaqus *MATRIX GENERATE coordinate output)",
                "block.inp (Abaqus input",
            ],
        ),
        (
            "abq_csv",
            &m_abq,
            &k_abq,
            &labelled,
            [
                "stiff_abq.mtx (Abaqus *MATRIX GENERATE coordinate output)",
                "lab.csv (node CSV with a label column)",
            ],
        ),
        (
            "mixed_inp",
            &m,
            &k_abq,
            &inp,
            [
                "mass.mtx (MatrixMarket, interleaved DOFs)",
                "stiff_abq.mtx (Abaqus *MATRIX GENERATE coordinate output)",
            ],
        ),
        (
            "mixed_csv",
            &m_abq,
            &k,
            &labelled,
            [
                "mass_abq.mtx (Abaqus *MATRIX GENERATE coordinate output)",
                "stiffness.mtx (MatrixMarket",
            ],
        ),
    ] {
        let o = f.external(mass, stiff, nodes, &format!("{name}.h5"), &[]);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let summary = stdout(&o);
        for s in shown {
            assert!(
                summary.contains(s),
                "{name}: summary lacks '{s}':\n{summary}"
            );
        }
        let b = f.body(&format!("{name}.h5"));
        let d = max_rel_diff(&frequencies(&b), &f0);
        println!("{name}: frequencies deviate {d:.1e} from MatrixMarket + CSV");
        assert!(d <= 1e-12, "{name}: {d:e}");
    }
    // an .inp's *Nset are node sets, and node-set CSVs refer to its labels
    let b = f.body("abq_inp.h5");
    assert_eq!(b.mesh().unwrap().node_sets["right"], right);
    let top: String = mesh_sets["top"]
        .iter()
        .map(|i| format!("{}\n", i + 1))
        .collect();
    let top = f.write("top.csv", &format!("node\n{top}"));
    let b = f.external_ok(&inp, "inp_sets.h5", &["--node-sets", &top]);
    let sets = b.mesh().unwrap().node_sets;
    assert_eq!((&sets["right"], &sets["top"]), (&right, &mesh_sets["top"]));

    // refused combinations, each naming the formats
    let cases: Vec<(Vec<String>, Vec<&str>)> = vec![
        (
            vec![m_abq.clone(), k_abq.clone(), plain.clone()],
            vec![
                "the mass matrix was read as Abaqus *MATRIX GENERATE coordinate output, whose entries name nodes by label, but the nodes file has no label column: add one",
                "inputs read: mass ",
                "mass_abq.mtx (Abaqus *MATRIX GENERATE coordinate output)",
                "nodes.csv (node CSV without a label column, nodes by row)",
            ],
        ),
        (
            vec![m.clone(), k_abq.clone(), plain.clone()],
            vec!["the stiffness matrix was read as Abaqus *MATRIX GENERATE coordinate output", "mass.mtx (MatrixMarket, interleaved DOFs)"],
        ),
        (
            vec![m_abq.clone(), k_abq.clone(), inp.clone(), "--dof-order".into(), "blocked".into()],
            vec!["--dof-order blocked applies to MatrixMarket matrices, but", "were both read as Abaqus *MATRIX GENERATE coordinate output", "drop --dof-order"],
        ),
        (
            vec![m.clone(), k.clone(), inp.clone(), "--node-sets".into(), f.write("right.csv", "node\n1\n")],
            vec!["node set 'right' is defined in both", "block.inp (*Nset) and", "right.csv: rename one of them"],
        ),
        (
            vec![f.write("headless.mtx", &f.read("fe/mass.mtx").lines().filter(|l| !l.starts_with('%')).collect::<Vec<_>>().join("\n")), k.clone(), plain.clone()],
            vec!["headless.mtx:1: expected 'node, dof, node, dof, value', found 3 fields", "headless.mtx was read as Abaqus *MATRIX GENERATE coordinate output because its first line is not a '%%MatrixMarket' header"],
        ),
        (
            vec![m.clone(), f.write("bad_mm.mtx", "%%MatrixMarket matrix coordinate real general\n3 3 1\n1 1 x\n"), plain.clone()],
            vec!["bad_mm.mtx:3: value 'x' is not a real number", "bad_mm.mtx was read as MatrixMarket because its first line is a '%%MatrixMarket' header"],
        ),
    ];
    for (i, (args, needles)) in cases.iter().enumerate() {
        let out = format!("refused{i}.h5");
        let o = f.external(
            &args[0],
            &args[1],
            &args[2],
            &out,
            &args[3..].iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let e = f.refused(o, &out, needles);
        println!("case {i}: {e}");
    }
}
