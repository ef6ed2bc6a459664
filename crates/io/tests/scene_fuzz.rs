//! Time-bounded structured fuzzing of the scene reader over the committed corpus
//! `tests/fuzz-corpus/scene/` (every table and key). Rules checked on every input: no panic,
//! every rejection lists at least one problem and every problem line starts with
//! `<file>:<line>:<col>:`, and parsing twice gives the same result. `--nocapture` prints counts.

use crate::fuzz_support;

use std::path::{Path, PathBuf};

use flexbody_io::scene::{parse_scene, SceneError};
use fuzz_support::{line_range, line_starts, mutated_number, number_tokens, splice, Rng, Verdict};

/// Fragments that steer a TOML/scene parser into interesting states.
const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    "\"",
    "'",
    "'''",
    "\"\"\"",
    "#",
    "\n",
    ".",
    "\"ground\"",
    "\"arm:left\"",
    "\"arm#999999999999999999999\"",
    "\"arm#-1\"",
    "\"x:y:z\"",
    "\"system\"",
    "[body]",
    "[[body]]",
    "[[joint]]",
    "[simulation]",
    "[study]",
    "[[output]]",
    "modes = 0",
    "step = 0",
    "kind = \"revolute\"",
    "between = [\"ground\"]",
];

/// Values of every TOML type, for type swaps.
const VALUES: &[&str] = &[
    "\"text\"",
    "\"\"",
    "1",
    "-3",
    "1.5",
    "true",
    "[1.0, 2.0]",
    "[]",
    "[[1, 2], [3]]",
    "{ a = 1 }",
    "{}",
    "1979-05-27T07:32:00Z",
    "[\"a\", 1]",
    "[true, false, true, false, false, true]",
    "[0.0, 0.0, 0.0]",
    "[1.0, 2.0, 3.0, 4.0]",
    "{ axis = [0,0,0], angle_deg = 1 }",
];

/// Characters outside ASCII (and control characters) for names and values.
const UNICODE: &[&str] = &[
    "é", "名", "🦀", "\u{202e}", "\u{0301}", "\u{feff}", "\u{0}", "\u{fffd}", "\r", "\t", "\u{7f}",
    "\u{2028}", "ß", "\u{1f}",
];

/// A value nested `depth` levels deep (arrays or inline tables).
fn nested(rng: &mut Rng) -> String {
    let depth = *rng.pick(&[8, 64, 200, 1000, 5000]);
    if rng.below(2) == 0 {
        format!("{}1{}", "[".repeat(depth), "]".repeat(depth))
    } else {
        format!("{}1{}", "{ a = ".repeat(depth), " }".repeat(depth))
    }
}

/// The byte range of the value of a `key = value` line, if line `k` is one.
fn value_range(v: &[u8], starts: &[usize], k: usize) -> Option<(usize, usize)> {
    let (a, b) = line_range(starts, k, v.len());
    let eq = v[a..b].iter().position(|c| *c == b'=')? + a + 1;
    let end = v[eq..b]
        .iter()
        .position(|c| *c == b'#')
        .map_or(b, |p| p + eq);
    Some((eq, end))
}

/// One structured mutation of `v` in place.
fn mutate_once(rng: &mut Rng, v: &mut Vec<u8>) {
    if v.is_empty() {
        v.extend_from_slice(rng.pick(TOKENS).as_bytes());
        return;
    }
    let starts = line_starts(v);
    let k = rng.below(starts.len());
    let at = rng.below(v.len() + 1);
    match rng.below(12) {
        // key deletion and line (key or table) duplication
        0 => {
            let (a, b) = line_range(&starts, k, v.len());
            v.drain(a..b);
        }
        1 => {
            let (a, b) = line_range(&starts, k, v.len());
            let line = v[a..b].to_vec();
            let to = line_range(&starts, rng.below(starts.len()), v.len()).1;
            splice(v, to, to, &line);
        }
        // type swap
        2 => {
            if let Some((a, b)) = value_range(v, &starts, k) {
                splice(v, a, b, format!(" {}\n", rng.pick(VALUES)).as_bytes());
            }
        }
        // numbers out of range
        3 | 4 => {
            let numbers = number_tokens(v);
            if !numbers.is_empty() {
                let (a, b) = *rng.pick(&numbers);
                let with = mutated_number(rng, &v[a..b]);
                splice(v, a, b, &with);
            }
        }
        // unknown keys, top level or inside an inline table
        5 => {
            let (a, _) = line_range(&starts, k, v.len());
            let key = rng.pick(&[
                "bogus = 1\n",
                "Name = \"x\"\n",
                "modes.x = 2\n",
                "\"\" = 0\n",
            ]);
            splice(v, a, a, key.as_bytes());
        }
        // unicode
        6 => {
            let at = (0..=at)
                .rev()
                .find(|i| std::str::from_utf8(&v[..*i]).is_ok());
            let at = at.unwrap_or(0);
            splice(v, at, at, rng.pick(UNICODE).as_bytes());
        }
        // deep nesting
        7 => {
            if let Some((a, b)) = value_range(v, &starts, k) {
                let deep = format!(" {}\n", nested(rng));
                splice(v, a, b, deep.as_bytes());
            }
        }
        // token insertions, deletions, byte flips
        8 | 9 => splice(v, at, at, rng.pick(TOKENS).as_bytes()),
        10 => {
            let end = (at + 1 + rng.below(12)).min(v.len());
            if at < end {
                v.drain(at..end);
            }
        }
        _ => {
            let at = at.min(v.len() - 1);
            v[at] ^= 1 << rng.below(8);
        }
    }
}

/// A mutant of `base`: one to three stacked mutations.
fn mutate(rng: &mut Rng, base: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(3) {
        mutate_once(rng, &mut v);
    }
    v
}

/// Where the fuzzed scenes claim to live: beside the corpus, so `file = "arm.h5"` resolves.
fn scene_path() -> PathBuf {
    fuzz_support::corpus_dir("scene").join("fuzz.toml")
}

/// Checks that every problem line of `message` starts with `<file>:<line>:<col>:`.
fn check_message(message: &str, path: &Path) -> Result<(), String> {
    let prefix = format!("{}:", path.display());
    for line in message
        .lines()
        .filter(|l| !l.starts_with(' ') && !l.is_empty())
    {
        let rest = line
            .strip_prefix(&prefix)
            .ok_or_else(|| format!("problem line without {prefix:?}: {line:?}"))?;
        let mut parts = rest.splitn(3, ':');
        let (l, c) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
        let text = parts.next().unwrap_or("").trim();
        if l.parse::<usize>().is_err() || c.parse::<usize>().is_err() || text.is_empty() {
            return Err(format!("problem line without line:col: message: {line:?}"));
        }
    }
    Ok(())
}

/// Parses `input` (invalid UTF-8 replaced, as a text editor would) twice and checks the rules.
fn check(input: &[u8], _seed: &str) -> Result<Verdict, String> {
    let text = String::from_utf8_lossy(input);
    let path = scene_path();
    let first = parse_scene(&text, &path);
    let second = parse_scene(&text, &path);
    let same = match (&first, &second) {
        (Ok(a), Ok(b)) => format!("{a:?}") == format!("{b:?}"),
        (Err(a), Err(b)) => a.to_string() == b.to_string(),
        _ => false,
    };
    if !same {
        return Err("two parses of the same input differ".to_string());
    }
    let e = match first {
        Ok(_) => return Ok(Verdict::Accepted),
        Err(e) => e,
    };
    let message = e.to_string();
    let problems = match &e {
        SceneError::Invalid { problems } => problems,
        SceneError::Read { .. } => return Err(format!("read error from text: {message}")),
    };
    if problems.is_empty() || message.trim().is_empty() {
        return Err("rejection without any problem".to_string());
    }
    check_message(&message, &path)?;
    Ok(Verdict::Rejected {
        kind: format!("{:?}", problems[0].kind),
        message,
    })
}

#[test]
fn structured_mutations_of_the_corpus_never_panic() {
    let seeds = fuzz_support::load_corpus("scene", "toml");
    for s in &seeds {
        // `err-<Kind>.toml` keeps an input whose first problem first had kind <Kind>
        let expected = s
            .name
            .strip_prefix("err-")
            .and_then(|n| n.strip_suffix(".toml"));
        let text = String::from_utf8_lossy(&s.bytes);
        match (parse_scene(&text, &scene_path()), expected) {
            (Ok(_), None) => {}
            (Err(e), Some(k)) => {
                let first = e.problems().first().map(|p| format!("{:?}", p.kind));
                assert_eq!(first.as_deref(), Some(k), "{}: {e}", s.name);
            }
            (Err(e), None) => panic!("valid seed {} must parse: {e}", s.name),
            (Ok(_), Some(k)) => panic!("seed {} must be rejected with {k}", s.name),
        }
    }
    let report = fuzz_support::run(
        "scene",
        fuzz_support::budget(),
        "toml",
        seeds,
        mutate,
        check,
    );
    fuzz_support::assert_clean("scene", &report);
    assert!(
        report.kinds.len() >= 8,
        "the mutations reach at least 8 problem kinds (reached {:?})",
        report.kinds.keys().collect::<Vec<_>>()
    );
}
