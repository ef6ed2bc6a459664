//! Test-only helpers for the external-input CLI tests: the bundled block_tet4 reduced with a
//! Craig–Bampton basis and exported (`--export-matrices fe/`), the exported files rewritten the
//! way other FE tools write them, and runs of the `reduce` binary. Included with `#[path]`.
#![allow(dead_code)]

use std::fmt::Write as _;

use std::process::Output;

use flexbody_io::body::BodyReader;

pub use crate::cli_support::{mesh, reduce, stderr};

/// A temporary folder holding `mesh_cb.h5` (block_tet4, `--basis cb --interface left
/// --interface right:rbe3 --modes 6`) and its export `fe/` (mass.mtx, stiffness.mtx,
/// nodes.csv, sets.csv, …).
pub struct Fixture {
    pub dir: tempfile::TempDir,
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The Craig–Bampton options of the fixture's mesh run.
pub const CB: [&str; 7] = [
    "--basis",
    "cb",
    "--interface",
    "left",
    "--interface",
    "right:rbe3",
    "--modes",
];

impl Fixture {
    pub fn exported() -> Fixture {
        let dir = tempfile::tempdir().expect("tempdir");
        let f = Fixture { dir };
        let m = mesh("block_tet4.msh");
        let mut args = vec![
            m.to_str().unwrap().to_string(),
            "-o".into(),
            f.p("mesh_cb.h5"),
        ];
        args.extend(CB.iter().map(|s| s.to_string()));
        args.extend(["6", "--export-matrices", &f.p("fe"), "--quiet"].map(String::from));
        let o = reduce(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", stderr(&o));
        f
    }

    /// Path of `name` in the folder, as a string.
    pub fn p(&self, name: &str) -> String {
        self.dir.path().join(name).to_str().unwrap().to_string()
    }

    pub fn write(&self, name: &str, text: &str) -> String {
        std::fs::write(self.dir.path().join(name), text).expect("write");
        self.p(name)
    }

    pub fn read(&self, name: &str) -> String {
        std::fs::read_to_string(self.dir.path().join(name)).expect("read")
    }

    pub fn body(&self, name: &str) -> BodyReader {
        BodyReader::open(&self.dir.path().join(name)).expect("open body")
    }

    /// Exported node coordinates as written (strings, bit-exact), one `[x, y, z]` per node.
    pub fn node_fields(&self) -> Vec<[String; 3]> {
        self.read("fe/nodes.csv")
            .lines()
            .skip(1)
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                [f[0].into(), f[1].into(), f[2].into()]
            })
            .collect()
    }

    /// A nodes file: `header` (if any), then `label(k), x, y, z` per node (label column
    /// first) or `x, y, z` (labels `None`).
    pub fn nodes_file(
        &self,
        name: &str,
        header: Option<&str>,
        label: Option<&dyn Fn(usize) -> i64>,
    ) -> String {
        let mut s = String::new();
        if let Some(h) = header {
            let _ = writeln!(s, "{h}");
        }
        for (k, x) in self.node_fields().iter().enumerate() {
            match label {
                Some(l) => writeln!(s, "{},{},{},{}", l(k), x[0], x[1], x[2]),
                None => writeln!(s, "{},{},{}", x[0], x[1], x[2]),
            }
            .unwrap();
        }
        self.write(name, &s)
    }

    /// An Abaqus `.inp` with the exported nodes, labels k+1, and `*Nset` for `sets`.
    pub fn inp_file(&self, name: &str, sets: &[(&str, Vec<u32>)]) -> String {
        let mut s = String::from("*Heading\n** from the flexbody export\n*Node\n");
        for (k, x) in self.node_fields().iter().enumerate() {
            let _ = writeln!(s, "{}, {}, {}, {}", k + 1, x[0], x[1], x[2]);
        }
        for (set, nodes) in sets {
            let _ = writeln!(s, "*Nset, nset={set}");
            for n in nodes {
                let _ = writeln!(s, "{},", n + 1);
            }
        }
        self.write(name, &s)
    }

    /// The exported MatrixMarket `fe/<what>.mtx` rewritten as Abaqus coordinate lines
    /// `label, dof, label, dof, value` with labels k+1 (values copied verbatim).
    pub fn abaqus_matrix(&self, what: &str, name: &str) -> String {
        let text = self.read(&format!("fe/{what}.mtx"));
        let mut s = String::from("** Abaqus-style coordinate matrix\n");
        let mut size_seen = false;
        for l in text.lines().filter(|l| !l.starts_with('%')) {
            if !size_seen {
                size_seen = true;
                continue;
            }
            let f: Vec<&str> = l.split_whitespace().collect();
            let (i, j): (usize, usize) = (f[0].parse().unwrap(), f[1].parse().unwrap());
            let _ = writeln!(
                s,
                "{}, {}, {}, {}, {}",
                (i - 1) / 3 + 1,
                (i - 1) % 3 + 1,
                (j - 1) / 3 + 1,
                (j - 1) % 3 + 1,
                f[2]
            );
        }
        self.write(name, &s)
    }

    /// Runs `reduce` on external files with `--modes 6 --quiet` and `extra` options.
    pub fn external(
        &self,
        mass: &str,
        stiffness: &str,
        nodes: &str,
        out: &str,
        extra: &[&str],
    ) -> Output {
        let mut args = vec![
            "--mass".to_string(),
            mass.into(),
            "--stiffness".into(),
            stiffness.into(),
            "--nodes".into(),
            nodes.into(),
            "-o".into(),
            self.p(out),
            "--modes".into(),
            "6".into(),
            "--quiet".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        reduce(&args.iter().map(String::as_str).collect::<Vec<_>>())
    }

    /// Like [`Fixture::external`] with the exported MatrixMarket matrices; must succeed.
    pub fn external_ok(&self, nodes: &str, out: &str, extra: &[&str]) -> BodyReader {
        let o = self.external(
            &self.p("fe/mass.mtx"),
            &self.p("fe/stiffness.mtx"),
            nodes,
            out,
            extra,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        self.body(out)
    }

    /// Runs external and expects exit code 2, no body file, and a message containing every
    /// needle; returns the message.
    pub fn refused(&self, o: Output, out: &str, needles: &[&str]) -> String {
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(!e.contains("panicked"), "{e}");
        for n in needles {
            assert!(e.contains(n), "'{e}' lacks '{n}'");
        }
        assert!(!self.dir.path().join(out).exists(), "{out} was written");
        e
    }
}

/// Frequencies of a body file's modes (Hz).
pub fn frequencies(b: &BodyReader) -> Vec<f64> {
    b.modes().expect("modes").expect("has modes").frequencies_hz
}

/// Largest relative difference of two frequency lists of equal length.
pub fn max_rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / y.abs())
        .fold(0.0, f64::max)
}
