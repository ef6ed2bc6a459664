//! The layout of the test suites: every integration-test file is compiled.
//!
//! The integration tests of `flexbody-io`, `flexbody-reduce`, `flexbody-runtime` and of this
//! package are one test binary per package (`tests/integration.rs`, one `mod` per file), so
//! that `make test` links four binaries instead of one per file. Their `Cargo.toml` sets
//! `autotests = false`, so Cargo no longer finds a new file by itself: a file of such a
//! `tests/` folder without its `mod <name>;` line in `tests/integration.rs` would never be
//! compiled, and its tests would silently not run. This test fails, naming the file and the
//! line to add, on such a file (also on a helper folder `<name>/mod.rs`, and on a suite folder
//! `<name>/main.rs` that is not a `[[test]]` of its package). It also fails on a `#[test]` in a
//! binary whose `[[bin]]` entry says `test = false` (Cargo would not run it).

use std::collections::BTreeSet;
use std::path::Path;

/// The suites: a `tests/` folder (relative to the workspace root) and its package's manifest.
const SUITES: [(&str, &str); 4] = [
    ("crates/io/tests", "crates/io/Cargo.toml"),
    ("crates/reduce/tests", "crates/reduce/Cargo.toml"),
    ("crates/runtime/tests", "crates/runtime/Cargo.toml"),
    ("tests", "Cargo.toml"),
];

/// The root file of each suite's test binary, in its `tests/` folder.
const ROOT: &str = "integration.rs";

/// The module names a Rust source declares with `mod <name>;` (one per line, optionally
/// preceded by `pub`), ignoring inline modules `mod name { … }`.
fn declared_modules(source: &str) -> BTreeSet<String> {
    source
        .lines()
        .map(str::trim)
        .filter_map(|l| l.strip_prefix("pub ").unwrap_or(l).strip_prefix("mod "))
        .filter_map(|rest| rest.strip_suffix(';'))
        .map(|name| name.trim().to_string())
        .collect()
}

/// What a folder entry of a suite is.
enum Entry {
    /// `<name>.rs`
    File(String),
    /// `<name>/mod.rs`
    Helper(String),
    /// `<name>/main.rs`: a test binary of its own
    Suite(String),
}

/// The problems of one suite: `folder` is the suite's path (for the messages), `root` the text
/// of its `integration.rs`, `manifest` the text of its `Cargo.toml`.
fn problems(folder: &str, root: &str, manifest: &str, entries: &[Entry]) -> Vec<String> {
    let declared = declared_modules(root);
    let mut out = Vec::new();
    for entry in entries {
        match entry {
            Entry::File(name) if !declared.contains(name) => out.push(format!(
                "{folder}/{name}.rs is not compiled: add `mod {name};` to {folder}/{ROOT} \
                 (Cargo.toml sets autotests = false)"
            )),
            Entry::Helper(name) if !declared.contains(name) => out.push(format!(
                "{folder}/{name}/mod.rs is not compiled: add `mod {name};` to {folder}/{ROOT} \
                 (the files then use it with `use crate::{name};`)"
            )),
            Entry::Suite(name) => {
                let path = format!("\"{}/{name}/main.rs\"", folder_in_package(folder));
                if !manifest.contains(&path) {
                    out.push(format!(
                        "{folder}/{name}/main.rs is not compiled: declare it as a [[test]] with \
                         path = {path} in its Cargo.toml, or make it a module of {folder}/{ROOT}"
                    ));
                }
            }
            _ => {}
        }
    }
    out
}

/// A suite folder as its manifest names it (relative to the package root).
fn folder_in_package(folder: &str) -> &str {
    folder.rsplit_once('/').map_or(folder, |(_, tail)| tail)
}

/// The entries of a suite folder, sorted by name.
fn entries(dir: &Path) -> Vec<Entry> {
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("folder entry").path())
        .collect();
    names.sort();
    names
        .into_iter()
        .filter_map(|p| {
            let name = p.file_stem()?.to_string_lossy().into_owned();
            if p.is_dir() {
                if p.join("mod.rs").is_file() {
                    Some(Entry::Helper(name))
                } else if p.join("main.rs").is_file() {
                    Some(Entry::Suite(name))
                } else {
                    None
                }
            } else if p.extension().is_some_and(|x| x == "rs") && p.file_name()? != ROOT {
                Some(Entry::File(name))
            } else {
                None
            }
        })
        .collect()
}

/// The `path` of every `[[bin]]` entry of a manifest that says `test = false`.
fn untested_bins(manifest: &str) -> Vec<String> {
    manifest
        .split("[[bin]]")
        .skip(1)
        .map(|block| block.split("\n[").next().unwrap_or(block))
        .filter(|block| {
            block
                .lines()
                .any(|l| l.split('#').next().unwrap().replace(' ', "") == "test=false")
        })
        .filter_map(|block| {
            block
                .lines()
                .find_map(|l| l.trim().strip_prefix("path"))
                .and_then(|rest| rest.split('"').nth(1))
                .map(str::to_string)
        })
        .collect()
}

#[test]
fn every_test_file_is_a_module_of_its_suite_binary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut all = Vec::new();
    for (folder, manifest) in SUITES {
        let read = |p: &Path| {
            std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        };
        let manifest_text = read(&root.join(manifest));
        let root_text = read(&root.join(folder).join(ROOT));
        all.extend(problems(
            folder,
            &root_text,
            &manifest_text,
            &entries(&root.join(folder)),
        ));
    }
    assert!(all.is_empty(), "{}", all.join("\n"));
}

#[test]
fn binaries_without_a_test_harness_have_no_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut bad = Vec::new();
    for manifest in [
        "Cargo.toml",
        "crates/reduce/Cargo.toml",
        "crates/runtime/Cargo.toml",
    ] {
        let text = std::fs::read_to_string(root.join(manifest)).unwrap();
        let package = Path::new(manifest).parent().unwrap();
        let bins = untested_bins(&text);
        assert!(
            !bins.is_empty(),
            "{manifest}: no [[bin]] with test = false found"
        );
        for bin in bins {
            let path = package.join(&bin);
            let source = std::fs::read_to_string(root.join(&path))
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            if source.contains("#[test]") || source.contains("#[cfg(test)]") {
                bad.push(format!(
                    "{} has tests, but its [[bin]] in {manifest} says test = false: Cargo would \
                     not run them; move them into the library or set test = true",
                    path.display()
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn a_file_without_its_mod_line_is_named_with_the_line_to_add() {
    let root = "// helpers\nmod support;\n\n// files\nmod alpha;\npub mod beta;\nmod inline {\n}\n";
    let manifest = "[[test]]\nname = \"stability\"\npath = \"tests/stability/main.rs\"\n";
    let entries = [
        Entry::File("alpha".into()),
        Entry::File("beta".into()),
        Entry::File("gamma".into()),
        Entry::Helper("support".into()),
        Entry::Helper("inline".into()),
        Entry::Suite("stability".into()),
        Entry::Suite("other".into()),
    ];
    let found = problems("crates/x/tests", root, manifest, &entries);
    assert_eq!(
        found,
        [
            "crates/x/tests/gamma.rs is not compiled: add `mod gamma;` to \
             crates/x/tests/integration.rs (Cargo.toml sets autotests = false)",
            "crates/x/tests/inline/mod.rs is not compiled: add `mod inline;` to \
             crates/x/tests/integration.rs (the files then use it with `use crate::inline;`)",
            "crates/x/tests/other/main.rs is not compiled: declare it as a [[test]] with path = \
             \"tests/other/main.rs\" in its Cargo.toml, or make it a module of \
             crates/x/tests/integration.rs",
        ]
    );
    let bins = "[[bin]]\nname = \"a\"\npath = \"src/bin/a.rs\"\ntest = false # no tests\n\n\
                [[bin]]\nname = \"b\"\npath = \"src/bin/b.rs\"\n\n[dependencies]\ntest = false\n";
    assert_eq!(untested_bins(bins), ["src/bin/a.rs"]);
}
