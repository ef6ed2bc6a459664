//! Time-bounded structured fuzzing of the Gmsh reader over the committed corpus
//! `tests/fuzz-corpus/msh/` (MSH 4.1 and 2.2, ASCII and binary). Rules checked on every input:
//! no panic, every error starts with the source name and gives a line (ASCII) or byte offset
//! (binary), and parsing twice gives the same result. `--nocapture` prints the counts.

use crate::fuzz_support;

use flexbody_io::msh::{parse_msh, MshError};
use fuzz_support::{line_range, line_starts, mutated_number, number_tokens, splice, Rng, Verdict};

/// Fragments that steer the reader into interesting states.
const TOKENS: &[&str] = &[
    "$Nodes\n",
    "$EndNodes\n",
    "$Elements\n",
    "$EndElements\n",
    "$Entities\n",
    "$PhysicalNames\n",
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n",
    "$MeshFormat\n2.2 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n",
    "$PartitionedEntities\n",
    "$NodeData\n",
    "$End",
    "\n",
    " ",
    "\t",
    "\r\n",
    "\"",
    "-1 ",
    "0 ",
    "nan ",
    "99999999999 ",
    "\x00",
    "\u{feff}",
];

/// The `[start, end)` byte ranges of whole sections `$Name … $EndName\n`.
fn sections(bytes: &[u8], starts: &[usize]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (k, &s) in starts.iter().enumerate() {
        let (_, e) = line_range(starts, k, bytes.len());
        let line = bytes[s..e].trim_ascii_end();
        if line.len() < 2 || line[0] != b'$' || line.starts_with(b"$End") {
            continue;
        }
        let end_marker = [b"$End".as_slice(), &line[1..]].concat();
        let closing = (k + 1..starts.len()).find(|&j| {
            let (a, b) = line_range(starts, j, bytes.len());
            bytes[a..b].trim_ascii_end() == end_marker.as_slice()
        });
        if let Some(j) = closing {
            out.push((s, line_range(starts, j, bytes.len()).1));
        }
    }
    out
}

/// One structured mutation of `v` in place.
fn mutate_once(rng: &mut Rng, v: &mut Vec<u8>) {
    if v.is_empty() {
        v.extend_from_slice(rng.pick(TOKENS).as_bytes());
        return;
    }
    let starts = line_starts(v);
    let at = rng.below(v.len());
    match rng.below(13) {
        // byte level
        0 => v[at] ^= 1 << rng.below(8),
        1 => v[at] = rng.next() as u8,
        2 => splice(v, at, at, rng.pick(TOKENS).as_bytes()),
        3 => {
            let end = (at + 1 + rng.below(16)).min(v.len());
            v.drain(at..end);
        }
        // line level: duplicate, remove, swap
        4 => {
            let (a, b) = line_range(&starts, rng.below(starts.len()), v.len());
            let line = v[a..b].to_vec();
            splice(v, a, a, &line);
        }
        5 => {
            let (a, b) = line_range(&starts, rng.below(starts.len()), v.len());
            v.drain(a..b);
        }
        6 => {
            let (i, j) = (rng.below(starts.len()), rng.below(starts.len()));
            let ((a, b), (c, d)) = (
                line_range(&starts, i.min(j), v.len()),
                line_range(&starts, i.max(j), v.len()),
            );
            if b <= c {
                let mut out = v[..a].to_vec();
                out.extend_from_slice(&v[c..d]);
                out.extend_from_slice(&v[b..c]);
                out.extend_from_slice(&v[a..b]);
                out.extend_from_slice(&v[d..]);
                *v = out;
            }
        }
        // section level: swap two, duplicate, remove, truncate at a boundary
        7 => {
            let secs = sections(v, &starts);
            if secs.len() >= 2 {
                let (i, j) = (rng.below(secs.len()), rng.below(secs.len()));
                let ((a, b), (c, d)) = (secs[i.min(j)], secs[i.max(j)]);
                if b <= c {
                    let mut out = v[..a].to_vec();
                    out.extend_from_slice(&v[c..d]);
                    out.extend_from_slice(&v[b..c]);
                    out.extend_from_slice(&v[a..b]);
                    out.extend_from_slice(&v[d..]);
                    *v = out;
                }
            }
        }
        8 => {
            let secs = sections(v, &starts);
            if !secs.is_empty() {
                let (a, b) = *rng.pick(&secs);
                if rng.below(2) == 0 {
                    let copy = v[a..b].to_vec();
                    splice(v, b, b, &copy);
                } else {
                    v.drain(a..b);
                }
            }
        }
        9 => {
            let secs = sections(v, &starts);
            if !secs.is_empty() {
                let (a, b) = *rng.pick(&secs);
                let cut = [a, b, a + 1, b.saturating_sub(1), b.saturating_sub(2)][rng.below(5)];
                v.truncate(cut.min(v.len()));
            }
        }
        // numbers: edge values, off-by-one counts and tags
        10 | 11 => {
            let numbers = number_tokens(v);
            if !numbers.is_empty() {
                let (a, b) = *rng.pick(&numbers);
                let with = mutated_number(rng, &v[a..b]);
                splice(v, a, b, &with);
            }
        }
        // binary words: a little-endian i32 / u64 / f64 edge value at a random offset
        _ => {
            let words: [&[u8]; 8] = [
                &0i32.to_le_bytes(),
                &(-1i32).to_le_bytes(),
                &i32::MAX.to_le_bytes(),
                &u64::MAX.to_le_bytes(),
                &(1u64 << 40).to_le_bytes(),
                &f64::NAN.to_le_bytes(),
                &f64::INFINITY.to_le_bytes(),
                &1i32.to_le_bytes(),
            ];
            let w = *rng.pick(&words);
            let end = (at + w.len()).min(v.len());
            splice(v, at, end, &w[..end - at]);
        }
    }
}

/// A mutant of `base`: one to four stacked mutations.
fn mutate(rng: &mut Rng, base: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        mutate_once(rng, &mut v);
    }
    v
}

/// The error's class: the [`flexbody_io::msh::Problem`] variant name.
fn kind(e: &MshError) -> String {
    let debug = match e.problem() {
        Some(p) => format!("{p:?}"),
        None => "Io".to_string(),
    };
    debug
        .split(|c: char| !c.is_alphanumeric())
        .next()
        .unwrap_or("")
        .to_string()
}

/// Parses `input` twice and checks the rules.
fn check(input: &[u8], name: &str) -> Result<Verdict, String> {
    let first = parse_msh(input, name);
    let second = parse_msh(input, name);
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
    let prefix = format!("{name}, ");
    let rest = message
        .strip_prefix(&prefix)
        .ok_or_else(|| format!("error does not start with {prefix:?}: {message:?}"))?;
    let placed = rest.starts_with("line ") || rest.starts_with("byte offset ");
    if !placed || e.location().is_none() {
        return Err(format!("error gives no line or byte offset: {message:?}"));
    }
    let problem = e.problem().map(|p| p.to_string()).unwrap_or_default();
    if problem.trim().is_empty() {
        return Err(format!("error without a description: {message:?}"));
    }
    Ok(Verdict::Rejected {
        kind: kind(&e),
        message,
    })
}

#[test]
fn structured_mutations_of_the_corpus_never_panic() {
    let seeds = fuzz_support::load_corpus("msh", "msh");
    for s in &seeds {
        // `err-<Kind>.msh` keeps an input that first reached error kind <Kind>
        let expected = s
            .name
            .strip_prefix("err-")
            .and_then(|n| n.strip_suffix(".msh"));
        match (parse_msh(&s.bytes, &s.name), expected) {
            (Ok(_), None) => {}
            (Err(e), Some(k)) => assert_eq!(kind(&e), k, "{}: {e}", s.name),
            (Err(e), None) => panic!("valid seed {} must parse: {e}", s.name),
            (Ok(_), Some(k)) => panic!("seed {} must be rejected with {k}", s.name),
        }
    }
    let report = fuzz_support::run("msh", fuzz_support::budget(), "msh", seeds, mutate, check);
    fuzz_support::assert_clean("msh", &report);
    assert!(
        report.kinds.len() >= 8,
        "the mutations reach at least 8 error kinds (reached {:?})",
        report.kinds.keys().collect::<Vec<_>>()
    );
}

#[test]
fn the_harness_reports_a_panicking_input_and_writes_it() {
    // a checker that panics on every mutant whose first byte is not `$`
    let seeds = fuzz_support::load_corpus("msh", "msh");
    let report = fuzz_support::run(
        "harness-selftest",
        std::time::Duration::from_millis(300),
        "msh",
        seeds,
        mutate,
        |input, _| {
            assert!(input.first() == Some(&b'$'), "first byte changed");
            Ok(Verdict::Accepted)
        },
    );
    assert!(
        !report.failures.is_empty(),
        "{}",
        report.summary("selftest")
    );
    let (path, why) = &report.failures[0];
    assert!(why.contains("panic: first byte changed"), "{why}");
    assert!(
        path.is_file() && path.starts_with(env!("CARGO_TARGET_TMPDIR").trim_end_matches("/tmp"))
    );
    let written = std::fs::read(path).unwrap();
    assert_ne!(written.first(), Some(&b'$'));
    for (path, _) in &report.failures {
        // identical mutants share a file: it may already be gone
        let _ = std::fs::remove_file(path);
    }
}
