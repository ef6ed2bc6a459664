//! Every section reference and every relative documentation link resolves.
//!
//! Scans every tracked text file (`git ls-files`; without git, the tree without `target/`,
//! `.venv/`, `.git/` and `out/`) and fails, naming `file:line`, on
//!
//! 1. a mention of the retired design and theory notes (their file names, their section-sign
//!    citations, or the path of the shared background folder; the exact strings are built in
//!    [`forbidden`] so that this file does not contain them);
//! 2. a section reference that does not resolve. The rule (also stated in the introduction of
//!    `docs/theory.md`):
//!    * a reference is the section sign followed by a number `N(.M)*`;
//!    * it names its file right before the sign, separated by spaces: `docs/theory.md` or, from a
//!      file in `docs/`, `theory.md` (a path is looked up relative to the citing file, then to the
//!      repository root, then to `docs/`; a Markdown link `[text](path)` counts as the name);
//!    * further references may follow the first in a list, separated only by `,`, `;`, `/`, `–`,
//!      `-`, `and`, `or`, `to` (also across a line break, after the comment marker): they cite
//!      the same file;
//!    * a reference without a file name is allowed only in a Markdown file under `docs/` and
//!      means a heading of that file; drafts under `docs/theory-parts/` refer to `docs/theory.md`;
//!    * the cited number must be a numbered Markdown heading (`## 6.2 Title`, outside code
//!      fences) of the cited file;
//! 3. a relative Markdown link in `README.md` or `docs/**.md` to a file that does not exist;
//! 4. a list the docs keep by hand that differs from the code it lists: the formulation names of
//!    README.md's "Formulations" table and of the `formulation` row of docs/scene-format.md's
//!    `[[body]]` table against the kind table (`flexbody_io::formulation::KINDS`), and the
//!    `Kinematics` methods of docs/runtime.md (between `<!-- kinematics-methods -->` markers)
//!    against the trait in crates/runtime/src/framework/kinematics.rs.
//!
//! The parser is unit-tested below on strings that must pass and strings that must fail.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The section sign.
const SECTION: char = '\u{a7}';

/// Words that may separate the references of one list.
const LIST_SEPARATORS: [&str; 10] = [",", ";", "/", "–", "-", "and", "or", "to", ", and", ", or"];

/// Strings that must not appear anywhere (built here so that this file does not contain them).
fn forbidden() -> Vec<String> {
    let theory = ["THEO", "RY"].concat();
    let design = ["DESI", "GN"].concat();
    let mut v = Vec::new();
    for w in [&theory, &design] {
        v.push(format!("{w}.md"));
        v.push(format!("{w} {SECTION}"));
        for d in 0..10 {
            v.push(format!("{w} {d}"));
        }
    }
    v.push(["../", "shared"].concat());
    v
}

/// Numbers of the numbered Markdown headings of `text` (outside fenced code blocks).
fn numbered_headings(text: &str) -> HashSet<String> {
    let mut out = HashSet::new();
    let mut fence = false;
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with("```") || t.starts_with("~~~") {
            fence = !fence;
            continue;
        }
        if fence || !t.starts_with('#') {
            continue;
        }
        let rest = t.trim_start_matches('#');
        if rest.len() == t.len() || !rest.starts_with(' ') || t.len() - rest.len() > 6 {
            continue;
        }
        let word = rest.split_whitespace().next().unwrap_or("");
        let number = word.trim_end_matches('.');
        if is_section_number(number) {
            out.insert(number.to_string());
        }
    }
    out
}

/// `N(.M)*` with decimal digits.
fn is_section_number(s: &str) -> bool {
    !s.is_empty()
        && s.split('.')
            .all(|p| !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()))
}

/// The Markdown files of the repository (path relative to the root, with `/`) and their numbered
/// headings.
type Docs = HashMap<String, HashSet<String>>;

/// Directory part of a relative path ("" at the root).
fn parent(path: &str) -> &str {
    path.rfind('/').map_or("", |i| &path[..i])
}

/// `a/b/../c` → `a/c`, `./x` → `x`; None if it leaves the repository.
fn normalise(path: &str) -> Option<String> {
    let mut parts: Vec<&str> = Vec::new();
    for p in path.split('/') {
        match p {
            "" | "." => {}
            ".." => {
                parts.pop()?;
            }
            _ => parts.push(p),
        }
    }
    Some(parts.join("/"))
}

fn join(dir: &str, name: &str) -> Option<String> {
    if dir.is_empty() {
        normalise(name)
    } else {
        normalise(&format!("{dir}/{name}"))
    }
}

/// The Markdown file `name` cited from `citing`: relative to the citing file, the root, `docs/`.
fn resolve(docs: &Docs, citing: &str, name: &str) -> Option<String> {
    [
        join(parent(citing), name),
        normalise(name),
        join("docs", name),
    ]
    .into_iter()
    .flatten()
    .find(|c| docs.contains_key(c))
}

/// The file whose headings a reference without a file name means, if it may have one.
fn bare_target(citing: &str) -> Option<String> {
    if citing.starts_with("docs/theory-parts/") {
        Some("docs/theory.md".to_string())
    } else if citing.starts_with("docs/") && citing.ends_with(".md") {
        Some(citing.to_string())
    } else {
        None
    }
}

/// The Markdown file named by the word ending right before `before` (trailing spaces skipped):
/// `docs/theory.md`, `` `theory.md` ``, `(theory.md`, `[text](theory.md)`.
fn file_before(before: &str) -> Option<String> {
    let t = before.trim_end();
    if t.len() == before.len() && !before.is_empty() {
        return None; // the sign is glued to the word before it
    }
    let word = t.rsplit(char::is_whitespace).next().unwrap_or("");
    let word = word.trim_end_matches(['`', '*', '"', '\'']);
    let word = match word.strip_suffix(')').and_then(|w| w.rsplit_once("](")) {
        Some((_, target)) => target,
        None => word,
    };
    let word = word.trim_start_matches(['(', '[', '`', '*', '"', '\'']);
    (word.ends_with(".md") && word.len() > 3).then(|| word.to_string())
}

/// True if `gap` (the text between two references) only separates list items.
fn is_separator(gap: &str) -> bool {
    let g = gap.trim();
    g.is_empty() || LIST_SEPARATORS.contains(&g)
}

/// The text of a line before its first reference, without comment markers and quotes.
fn without_comment_marker(s: &str) -> &str {
    s.trim_start()
        .trim_start_matches(['/', '!', '#', '*', '>', '"', ' '])
        .trim_start()
}

/// One problem found, with its 1-based line.
#[derive(Debug, Clone, PartialEq)]
struct Problem {
    line: usize,
    what: String,
}

/// Section references of `text` (the file `citing`) that do not resolve, and forbidden strings.
fn check_references(docs: &Docs, citing: &str, text: &str) -> Vec<Problem> {
    let forbidden = forbidden();
    let mut problems = Vec::new();
    // file of the last reference and whether only a separator followed it (list across lines)
    let mut carry: Option<String> = None;
    for (k, line) in text.lines().enumerate() {
        let no = k + 1;
        for f in &forbidden {
            if line.contains(f.as_str()) {
                problems.push(Problem {
                    line: no,
                    what: format!("mentions `{f}`: cite docs/theory.md or the project doc instead"),
                });
            }
        }
        let mut last: Option<(usize, String)> = None; // (end byte, file) of the previous reference
        let mut first = true;
        for (at, _) in line.match_indices(SECTION) {
            let rest = &line[at + SECTION.len_utf8()..];
            let number: String = rest
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let number = number.trim_end_matches('.').to_string();
            if !is_section_number(&number) {
                continue; // a sign not followed by a number is no reference
            }
            let end = at + SECTION.len_utf8() + number.len();
            let before = &line[..at];
            let named = file_before(before);
            let inherited = match &last {
                Some((e, f)) if is_separator(&line[*e..at]) => Some(f.clone()),
                None if first && is_separator(without_comment_marker(before)) => carry.clone(),
                _ => None,
            };
            first = false;
            let target = match (named, inherited) {
                (Some(name), _) => match resolve(docs, citing, &name) {
                    Some(t) => Some(t),
                    None => {
                        problems.push(Problem {
                            line: no,
                            what: format!(
                                "`{name} {SECTION}{number}` names a Markdown file that does not exist"
                            ),
                        });
                        last = None;
                        continue;
                    }
                },
                (None, Some(f)) => Some(f),
                (None, None) => bare_target(citing),
            };
            let Some(target) = target else {
                problems.push(Problem {
                    line: no,
                    what: format!(
                        "`{SECTION}{number}` names no file: write `docs/theory.md {SECTION}{number}` (or the doc it belongs to)"
                    ),
                });
                last = None;
                continue;
            };
            if !docs.get(&target).is_some_and(|h| h.contains(&number)) {
                problems.push(Problem {
                    line: no,
                    what: format!("`{SECTION}{number}` is not a numbered heading of {target}"),
                });
            }
            last = Some((end, target));
        }
        carry = match last {
            Some((e, f)) if is_separator(&line[e..]) && line[e..].trim() != "" => Some(f),
            _ => None,
        };
    }
    problems
}

/// Relative link targets of a Markdown text that do not exist (`exists` says whether a path
/// relative to the root exists).
fn check_links(citing: &str, text: &str, exists: &dyn Fn(&str) -> bool) -> Vec<Problem> {
    let mut problems = Vec::new();
    let mut fence = false;
    for (k, line) in text.lines().enumerate() {
        let t = line.trim_start();
        if t.starts_with("```") || t.starts_with("~~~") {
            fence = !fence;
            continue;
        }
        if fence {
            continue;
        }
        let mut targets: Vec<&str> = Vec::new();
        let mut rest = line;
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            targets.push(&after[..j]);
            rest = &after[j..];
        }
        if let Some(def) = t.strip_prefix('[') {
            if let Some((_, target)) = def.split_once("]:") {
                targets.push(target.trim());
            }
        }
        for raw in targets {
            let target = raw.split_whitespace().next().unwrap_or("");
            let target = target.trim_start_matches('<').trim_end_matches('>');
            let path = target.split('#').next().unwrap_or("");
            if path.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let ok = join(parent(citing), path).is_some_and(|p| exists(&p));
            if !ok {
                problems.push(Problem {
                    line: k + 1,
                    what: format!("link to `{target}`, which does not exist"),
                });
            }
        }
    }
    problems
}

/// Tracked files relative to the root, with `/` separators.
fn tracked_files(root: &Path) -> Vec<String> {
    let git = Command::new("git")
        .arg("ls-files")
        .arg("-z")
        .current_dir(root)
        .output();
    if let Ok(out) = git {
        if out.status.success() && !out.stdout.is_empty() {
            return out
                .stdout
                .split(|b| *b == 0)
                .filter(|p| !p.is_empty())
                .map(|p| String::from_utf8_lossy(p).into_owned())
                .collect();
        }
    }
    let mut files = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(root.join(&dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let rel = dir.join(&name);
            match e.file_type() {
                Ok(t)
                    if t.is_dir()
                        && !matches!(name.as_str(), "target" | ".venv" | ".git" | "out") =>
                {
                    stack.push(rel);
                }
                Ok(t) if t.is_file() => files.push(rel.to_string_lossy().replace('\\', "/")),
                _ => {}
            }
        }
    }
    files
}

/// The UTF-8 text of a file, or None for binary / unreadable / vanished files.
fn text_of(path: &Path) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.contains(&0) {
        return None;
    }
    String::from_utf8(bytes).ok()
}

#[test]
fn every_reference_and_link_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = tracked_files(root);
    assert!(
        files.iter().any(|f| f == "docs/theory.md"),
        "docs/theory.md is not among the {} files found under {}",
        files.len(),
        root.display()
    );
    let texts: Vec<(String, String)> = files
        .iter()
        .filter_map(|f| text_of(&root.join(f)).map(|t| (f.clone(), t)))
        .collect();
    let docs: Docs = texts
        .iter()
        .filter(|(f, _)| f.ends_with(".md"))
        .map(|(f, t)| (f.clone(), numbered_headings(t)))
        .collect();
    let exists = |p: &str| root.join(p).exists();
    let mut report = Vec::new();
    for (f, t) in &texts {
        for p in check_references(&docs, f, t) {
            report.push(format!("{f}:{}: {}", p.line, p.what));
        }
        let linked = f == "README.md" || (f.starts_with("docs/") && f.ends_with(".md"));
        if linked {
            for p in check_links(f, t, &exists) {
                report.push(format!("{f}:{}: {}", p.line, p.what));
            }
        }
    }
    assert!(
        report.is_empty(),
        "{} unresolved references or links (rule: tests/doc_references.rs, docs/theory.md introduction):\n{}",
        report.len(),
        report.join("\n")
    );
}

/// The text of `path` under the repository root.
fn repo_text(path: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The names of the kind table, in table order.
fn kind_names() -> Vec<String> {
    flexbody_io::formulation::KINDS
        .iter()
        .map(|k| k.name.to_string())
        .collect()
}

/// The backticked names in the first column of the table under the heading `heading`.
fn first_column_names(text: &str, heading: &str) -> Vec<String> {
    let section = text
        .split_once(&format!("\n{heading}\n"))
        .unwrap_or_else(|| panic!("no heading {heading:?}"))
        .1;
    let section = section.split("\n## ").next().unwrap_or(section);
    section
        .lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`').map(|(n, _)| n.to_string()))
        .collect()
}

/// The double-quoted names of the `formulation` row of the `[[body]]` key table.
fn scene_format_formulation_names(text: &str) -> Vec<String> {
    let body = text
        .split_once("\n## `[[body]]`")
        .expect("docs/scene-format.md has a `[[body]]` section")
        .1;
    let row = body
        .lines()
        .find(|l| l.starts_with("| `formulation` |"))
        .expect("the `[[body]]` table has a `formulation` row");
    // the alternatives are separated by an escaped bar, `\|`, inside the cell
    let row = row.replace("\\|", " or ");
    let cell = row.split('|').nth(2).expect("the row has a type cell");
    cell.split('"')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The method names (`fn name`) of `pub trait <name>` in Rust source `text`.
fn trait_methods(text: &str, name: &str) -> Vec<String> {
    let body = text
        .split_once(&format!("pub trait {name}"))
        .unwrap_or_else(|| panic!("no trait {name}"))
        .1;
    let body = body.split("\n}\n").next().unwrap_or(body);
    body.lines()
        .filter_map(|l| l.trim_start().strip_prefix("fn "))
        .map(|l| {
            l.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect()
        })
        .collect()
}

/// The backticked lower-case identifiers between `<!-- {marker} -->` and `<!-- /{marker} -->`.
fn marked_identifiers(text: &str, marker: &str) -> Vec<String> {
    let inner = text
        .split_once(&format!("<!-- {marker} -->"))
        .and_then(|(_, r)| r.split_once(&format!("<!-- /{marker} -->")))
        .unwrap_or_else(|| panic!("no <!-- {marker} --> block"))
        .0;
    inner
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        .map(str::to_string)
        .collect()
}

#[test]
fn the_formulation_lists_of_the_docs_are_the_kind_table() {
    let kinds = kind_names();
    assert_eq!(
        first_column_names(&repo_text("README.md"), "## Formulations"),
        kinds,
        "README.md \"Formulations\": one row per row of KINDS (crates/io/src/formulation.rs), in its order"
    );
    assert_eq!(
        scene_format_formulation_names(&repo_text("docs/scene-format.md")),
        kinds,
        "docs/scene-format.md `[[body]]` table, `formulation` row: every name of KINDS, in its order"
    );
}

#[test]
fn the_kinematics_methods_of_runtime_md_are_the_trait_s() {
    let mut documented = marked_identifiers(&repo_text("docs/runtime.md"), "kinematics-methods");
    let mut declared = trait_methods(
        &repo_text("crates/runtime/src/framework/kinematics.rs"),
        "Kinematics",
    );
    assert!(declared.len() >= 10, "parsed {declared:?}");
    documented.sort();
    documented.dedup();
    declared.sort();
    assert_eq!(
        documented, declared,
        "docs/runtime.md \"Adding a formulation\" step 1 lists the methods of framework::Kinematics"
    );
}

#[test]
fn the_list_parsers_read_what_they_should() {
    let readme = "x\n## Formulations\n\n| kind | what |\n|---|---|\n| `a` | one |\n| `b-c` | two |\n\n## Next\n| `z` | no |\n";
    assert_eq!(first_column_names(readme, "## Formulations"), ["a", "b-c"]);
    let scene = "| `formulation` | `\"q\"` |\n## `[[body]]` (one)\n\n| `formulation` | `\"a\"` \\| `\"b-c\"` | — | required | see \"x\" |\n";
    assert_eq!(scene_format_formulation_names(scene), ["a", "b-c"]);
    let src = "pub trait T: Send {\n    /// doc\n    fn one(&self) -> usize;\n    fn two_x<S>(&self) {\n        0\n    }\n}\nfn three() {}\n";
    assert_eq!(trait_methods(src, "T"), ["one", "two_x"]);
    let md = "`out` <!-- m --> `kind`, `Foo`, `a::b`, `two_x` <!-- /m --> `after`";
    assert_eq!(marked_identifiers(md, "m"), ["kind", "two_x"]);
}

/// `$` stands for the section sign in the samples, so that this file holds no references.
fn s(x: &str) -> String {
    x.replace('$', &SECTION.to_string())
}

/// A small documentation set: a theory file with sections 1, 1.2, 6, 6.2, 6.3, 13.2–13.5, a doc
/// without numbered headings and one with its own numbered heading.
fn sample_docs() -> Docs {
    let theory = "# Theory\n## 1 Notation\n### 1.2 Mass\n## 6 Reduced\n### 6.2 Invariants\n\
                  ### 6.3. Mass matrix\n### 13.2 CB\n### 13.3 S\n### 13.4 W\n### 13.5 Stress\n\
                  ```text\n# 99 not a heading\n```\n";
    let mut d = Docs::new();
    d.insert("docs/theory.md".into(), numbered_headings(theory));
    d.insert(
        "docs/runtime.md".into(),
        numbered_headings("# Runtime\n## Pieces\n"),
    );
    d.insert(
        "docs/own.md".into(),
        numbered_headings("# Own\n## 3 Three\n"),
    );
    d
}

fn problems(citing: &str, text: &str) -> Vec<Problem> {
    check_references(&sample_docs(), citing, &s(text))
}

#[test]
fn headings_are_numbered_titles_outside_code_fences() {
    let h = sample_docs()["docs/theory.md"].clone();
    for n in ["1", "1.2", "6", "6.2", "6.3", "13.5"] {
        assert!(h.contains(n), "{n} in {h:?}");
    }
    assert!(!h.contains("99"), "a code-fence line is no heading");
    assert!(!h.contains("Theory"));
    assert!(sample_docs()["docs/runtime.md"].is_empty());
}

#[test]
fn references_that_must_resolve() {
    let ok = [
        ("src/a.rs", "// see docs/theory.md $6.2 for the invariants"),
        ("src/a.rs", "//! (docs/theory.md $6.2, $6.3 and $13.2)"),
        ("src/a.rs", "//! docs/theory.md $13.2–$13.5 and $1.2; $6"),
        ("src/a.rs", "//! the `docs/theory.md` $6.2 table"),
        ("src/a.rs", "/// (docs/theory.md $6.2,\n/// $6.3) both"),
        ("docs/x.md", "(theory.md $1.2) and [theory](theory.md) $6"),
        ("docs/own.md", "see $3 above"),
        ("docs/theory.md", "as in $6.3/$13.4"),
        ("docs/theory-parts/branch.md", "Target: $6.2"),
        (
            "README.md",
            "a sign $ alone, or $ and text, is no reference",
        ),
        ("tests/t.rs", "\"(docs/theory.md $1.2)\""),
    ];
    for (f, t) in ok {
        let p = problems(f, t);
        assert!(p.is_empty(), "{f}: {:?} → {p:?}", s(t));
    }
}

#[test]
fn references_that_must_fail() {
    const H: &str = "not a numbered heading";
    const N: &str = "names no file";
    const X: &str = "does not exist";
    let bad = [
        ("src/a.rs", "// docs/theory.md $99.1", H),
        ("src/a.rs", "// docs/theory.md $6.2.7", H),
        ("src/a.rs", "// see $6.2 there", N),
        ("README.md", "(docs/runtime.md $1)", H),
        ("src/a.rs", "// missing.md $1", X),
        ("docs/own.md", "see $4", H),
        ("src/a.rs", "// docs/theory.md $6.2 and $13.9", H),
        ("src/a.rs", "// docs/theory.md $6.2 and later text $6.3", N),
        ("src/a.rs", "// docs/theory.md$6.2", N),
    ];
    for (f, t, want) in bad {
        let p = problems(f, t);
        assert!(
            p.len() == 1 && p[0].what.contains(want),
            "{f}: {:?} should fail with '{want}', got {p:?}",
            s(t)
        );
    }
    // the line number is reported
    let p = problems("src/a.rs", "// fine docs/theory.md $6\n// bad $6");
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].line, 2);
}

#[test]
fn retired_notes_are_refused() {
    let theory = ["THEO", "RY"].concat();
    let design = ["DESI", "GN"].concat();
    for t in [
        format!("// see {theory}.md"),
        format!("// {design}.md section 4"),
        format!("// ({theory} $5.2)"),
        format!("// ({design} $8)"),
        format!("// ({theory} 5.4)"),
        format!("// copied from ../{}/notes", "shared"),
    ] {
        let p = problems("src/a.rs", &t);
        assert!(
            p.iter().any(|p| p.what.starts_with("mentions")),
            "{t:?} should be refused, got {p:?}"
        );
    }
    assert!(problems("src/a.rs", "// THEORY-free text, DESIGNER, theory.md").is_empty());
}

#[test]
fn links_that_must_and_must_not_resolve() {
    let files: HashSet<&str> = ["docs/theory.md", "docs/img/a.png", "BENCHMARKS.md"]
        .into_iter()
        .collect();
    let exists = |p: &str| files.contains(p);
    let ok = "[t](docs/theory.md) ![i](docs/img/a.png) [b](BENCHMARKS.md#top) [h](#x) \
              [w](https://example.org/a.md) [r]( docs/theory.md \"title\")\n\
              ```\n[not a link](nope.md)\n```\n[ref]: docs/theory.md";
    assert_eq!(check_links("README.md", ok, &exists), vec![]);
    assert!(check_links(
        "docs/x.md",
        "[t](theory.md) [up](../BENCHMARKS.md)",
        &exists
    )
    .is_empty());
    let p = check_links("README.md", "line\n[gone](docs/nope.md)", &exists);
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].line, 2);
    assert!(p[0].what.contains("docs/nope.md"));
    assert_eq!(
        check_links("docs/x.md", "[t](docs/theory.md)", &exists).len(),
        1
    );
    assert_eq!(
        check_links("docs/x.md", "[out](../../x.md)", &exists).len(),
        1
    );
}
