//! A small wall-clock-bounded mutation fuzzer shared by the reader fuzz tests.
//!
//! Each target gives seeds (the committed corpus), a mutator and a checker. The loop picks a
//! seed, stacks a few mutations, runs the checker under `catch_unwind` and records what came
//! out. Inputs that reach a new error kind join the seed pool (cheap feedback in place of
//! coverage guidance). Inputs that panic, break a checker rule, or take over a second are
//! written to `target/fuzz-crashes/` and fail the test.
//!
//! Environment: `FLEXBODY_FUZZ_SECONDS` (budget per target, default 15 s in release builds and
//! 5 s in debug builds; `make test-long` gives 600 s), `FLEXBODY_FUZZ_SEED` (u64, default
//! fixed), `FLEXBODY_FUZZ_SAVE_NEW` (a folder: the first input of each new error kind is written
//! there, to grow the corpus).

use std::cell::Cell;
use std::collections::{BTreeMap, BTreeSet};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::Once;
use std::time::{Duration, Instant};

/// xorshift64*: a small deterministic generator.
pub struct Rng(u64);

impl Rng {
    /// A generator from a non-zero seed (zero is replaced by a fixed constant).
    pub fn new(seed: u64) -> Rng {
        Rng(if seed == 0 {
            0x9e37_79b9_7f4a_7c15
        } else {
            seed
        })
    }

    /// The next 64 random bits.
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A uniform index in `0..n` (0 if `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    /// One element of a non-empty slice.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// What the checker concluded about one input that did not panic.
pub enum Verdict {
    /// The parser accepted the input.
    Accepted,
    /// The parser rejected it with an error of class `kind` and message `message`.
    Rejected { kind: String, message: String },
}

/// One seed file of the corpus.
pub struct Seed {
    /// File name (used as the source name given to the parser).
    pub name: String,
    /// File content.
    pub bytes: Vec<u8>,
}

/// The committed corpus folder of one target (`tests/fuzz-corpus/<target>`).
pub fn corpus_dir(target: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz-corpus")
        .join(target)
}

/// Every file of the corpus folder of `target` whose name ends in `extension`, sorted by name.
pub fn load_corpus(target: &str, extension: &str) -> Vec<Seed> {
    let dir = corpus_dir(target);
    let mut seeds: Vec<Seed> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("corpus folder {}: {e}", dir.display()))
        .map(|entry| entry.expect("corpus entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == extension))
        .map(|p| Seed {
            name: p.file_name().unwrap().to_string_lossy().into_owned(),
            bytes: std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
        })
        .collect();
    seeds.sort_by(|a, b| a.name.cmp(&b.name));
    assert!(
        !seeds.is_empty(),
        "no *.{extension} seeds in {}",
        dir.display()
    );
    seeds
}

/// The time budget of one target.
pub fn budget() -> Duration {
    let default = if cfg!(debug_assertions) { 5.0 } else { 15.0 };
    let seconds = std::env::var("FLEXBODY_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(default);
    Duration::from_secs_f64(seconds)
}

fn seed_from_env() -> u64 {
    std::env::var("FLEXBODY_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_f1e5_b0d1_0001)
}

/// What a fuzz run measured.
pub struct Report {
    /// Inputs run (mutants and seeds).
    pub executions: usize,
    /// Inputs the parser accepted.
    pub accepted: usize,
    /// How often each error kind was seen.
    pub kinds: BTreeMap<String, usize>,
    /// Distinct error messages after replacing digit runs by `#`.
    pub distinct_messages: usize,
    /// Files written for failing inputs (panics, rule violations, slow inputs).
    pub failures: Vec<(PathBuf, String)>,
    /// Wall-clock time used.
    pub elapsed: Duration,
}

impl Report {
    /// The one-line summary printed by the tests.
    pub fn summary(&self, target: &str) -> String {
        format!(
            "{target} fuzz: {} inputs in {:.0} s, {} accepted, {} distinct error kinds, {} distinct \
             messages, {} panics or rule violations",
            self.executions,
            self.elapsed.as_secs_f64(),
            self.accepted,
            self.kinds.len(),
            self.distinct_messages,
            self.failures.len()
        )
    }
}

/// Replaces every run of ASCII digits by `#`, so messages that differ only in numbers count once.
fn normalise(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut in_digits = false;
    for ch in message.chars() {
        if ch.is_ascii_digit() {
            if !in_digits {
                out.push('#');
            }
            in_digits = true;
        } else {
            out.push(ch);
            in_digits = false;
        }
    }
    out
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "non-string panic payload".to_string())
}

/// FNV-1a hash of an input, naming its crash file.
fn fingerprint(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn crash_dir() -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("target folder")
        .join("fuzz-crashes")
}

fn save(dir: &Path, stem: &str, extension: &str, bytes: &[u8]) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let path = dir.join(format!("{stem}-{:016x}.{extension}", fingerprint(bytes)));
    std::fs::write(&path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    path
}

/// Largest number of failing inputs written per run (the rest are counted only).
const MAX_SAVED_FAILURES: usize = 20;
/// Largest seed pool: the corpus plus inputs that found new error kinds.
const MAX_POOL: usize = 400;
/// An input that takes longer than this to check is a failure (a near-hang).
const SLOW: Duration = Duration::from_secs(1);

thread_local! {
    /// Whether panics on this thread are expected (a fuzz loop runs on it): no message.
    static QUIET: Cell<bool> = const { Cell::new(false) };
}

/// Silences the panic messages of the current thread while it lives. The panic hook is
/// process-wide and every test of the binary shares it: it is replaced once by a hook that
/// passes a panic to the previous one (the default hook, which prints into the panicking
/// test's captured output) unless the panicking thread is a quiet one.
struct QuietPanics;

impl QuietPanics {
    fn on_this_thread() -> QuietPanics {
        static INSTALL: Once = Once::new();
        INSTALL.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                if !QUIET.with(Cell::get) {
                    previous(info);
                }
            }));
        });
        QUIET.with(|q| q.set(true));
        QuietPanics
    }
}

impl Drop for QuietPanics {
    fn drop(&mut self) {
        QUIET.with(|q| q.set(false));
    }
}

/// Runs the fuzz loop for `budget` (usually [`budget()`]) over `seeds`. `mutate` derives one input from a pool
/// member; `check(input, source_name)` parses it (twice, for determinism) and returns its
/// verdict, or `Err(rule)` if a rule (message format, determinism) is broken.
pub fn run(
    target: &str,
    budget: Duration,
    extension: &str,
    seeds: Vec<Seed>,
    mutate: impl Fn(&mut Rng, &[u8]) -> Vec<u8>,
    check: impl Fn(&[u8], &str) -> Result<Verdict, String>,
) -> Report {
    let seed = seed_from_env();
    let save_new = std::env::var_os("FLEXBODY_FUZZ_SAVE_NEW").map(PathBuf::from);
    println!(
        "{target} fuzz: {} seeds, budget {:.0} s, FLEXBODY_FUZZ_SEED={seed}",
        seeds.len(),
        budget.as_secs_f64()
    );
    let mut rng = Rng::new(seed);
    let mut pool: Vec<(String, Vec<u8>)> = seeds.into_iter().map(|s| (s.name, s.bytes)).collect();
    let corpus_size = pool.len();
    let mut report = Report {
        executions: 0,
        accepted: 0,
        kinds: BTreeMap::new(),
        distinct_messages: 0,
        failures: Vec::new(),
        elapsed: Duration::ZERO,
    };
    let mut messages = BTreeSet::new();
    let mut failure_count = 0;
    // the panics of the mutants are expected: silent on this thread only (the other tests of
    // the binary run beside it and keep their messages)
    let _quiet = QuietPanics::on_this_thread();
    let start = Instant::now();
    while report.executions < corpus_size || start.elapsed() < budget {
        // the corpus itself first, then mutants of random pool members
        let (name, input) = if report.executions < corpus_size {
            pool[report.executions].clone()
        } else {
            let (name, base) = &pool[rng.below(pool.len())];
            (name.clone(), mutate(&mut rng, base))
        };
        report.executions += 1;
        let t0 = Instant::now();
        let outcome = catch_unwind(AssertUnwindSafe(|| check(&input, &name)));
        let took = t0.elapsed();
        let broken = match outcome {
            Err(payload) => Some(format!("panic: {}", panic_text(payload.as_ref()))),
            Ok(Err(rule)) => Some(rule),
            Ok(Ok(_)) if took > SLOW => Some(format!("slow: {:.1} s", took.as_secs_f64())),
            Ok(Ok(Verdict::Accepted)) => {
                report.accepted += 1;
                None
            }
            Ok(Ok(Verdict::Rejected { kind, message })) => {
                messages.insert(normalise(&message));
                let count = report.kinds.entry(kind.clone()).or_insert(0);
                *count += 1;
                if *count == 1 && report.executions > corpus_size {
                    if pool.len() < MAX_POOL {
                        pool.push((name.clone(), input.clone()));
                    }
                    if let Some(dir) = &save_new {
                        save(dir, &format!("err-{kind}"), extension, &input);
                    }
                }
                None
            }
        };
        if let Some(why) = broken {
            failure_count += 1;
            if report.failures.len() < MAX_SAVED_FAILURES {
                let path = save(&crash_dir(), target, extension, &input);
                report
                    .failures
                    .push((path, format!("(mutant of {name}) {why}")));
            }
        }
    }
    report.elapsed = start.elapsed();
    report.distinct_messages = messages.len();
    if failure_count > report.failures.len() {
        println!(
            "{target} fuzz: {} more failing inputs not written",
            failure_count - report.failures.len()
        );
    }
    report
}

/// Prints the report and fails the test if any input failed, naming the written files.
pub fn assert_clean(target: &str, report: &Report) {
    println!("{}", report.summary(target));
    for (kind, count) in &report.kinds {
        println!("  {kind}: {count}");
    }
    if !report.failures.is_empty() {
        let list: Vec<String> = report
            .failures
            .iter()
            .map(|(p, why)| format!("  {}: {why}", p.display()))
            .collect();
        panic!(
            "{target} fuzz: {} failing inputs:\n{}",
            report.failures.len(),
            list.join("\n")
        );
    }
}

/// Byte offsets of the starts of all lines (0 and every position after a `\n`).
pub fn line_starts(bytes: &[u8]) -> Vec<usize> {
    std::iter::once(0)
        .chain(
            bytes
                .iter()
                .enumerate()
                .filter(|(_, b)| **b == b'\n')
                .map(|(i, _)| i + 1),
        )
        .filter(|i| *i < bytes.len())
        .collect()
}

/// The byte range `[start, end)` of line `k` (including its `\n`), given [`line_starts`].
pub fn line_range(starts: &[usize], k: usize, len: usize) -> (usize, usize) {
    (starts[k], starts.get(k + 1).copied().unwrap_or(len))
}

/// Byte ranges of maximal runs of number-like characters (`0-9 . + - e E`, containing a digit).
pub fn number_tokens(bytes: &[u8]) -> Vec<(usize, usize)> {
    let numeric = |b: u8| b.is_ascii_digit() || matches!(b, b'.' | b'+' | b'-' | b'e' | b'E');
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if numeric(bytes[i]) && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
            let start = i;
            while i < bytes.len() && numeric(bytes[i]) {
                i += 1;
            }
            let alnum_after = i < bytes.len() && bytes[i].is_ascii_alphabetic();
            if !alnum_after && bytes[start..i].iter().any(u8::is_ascii_digit) {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

/// A replacement for the number `text`: edge values, off-by-one and scaled versions.
pub fn mutated_number(rng: &mut Rng, text: &[u8]) -> Vec<u8> {
    const EDGES: &[&str] = &[
        "0",
        "-1",
        "-0",
        "1",
        "2147483647",
        "2147483648",
        "4294967295",
        "4294967296",
        "9223372036854775807",
        "18446744073709551616",
        "1e308",
        "1e400",
        "-1e308",
        "1e-320",
        "nan",
        "NaN",
        "inf",
        "-inf",
        "",
        "0x10",
        "1.5",
    ];
    let value = std::str::from_utf8(text)
        .ok()
        .and_then(|s| s.parse::<i64>().ok());
    match (rng.below(3), value) {
        (0, Some(n)) => {
            let delta = [-1i64, 1, -2, 2][rng.below(4)];
            n.saturating_add(delta).to_string().into_bytes()
        }
        (1, Some(n)) => n.saturating_mul(1000).to_string().into_bytes(),
        _ => rng.pick(EDGES).as_bytes().to_vec(),
    }
}

/// Replaces `bytes[start..end]` by `with`.
pub fn splice(bytes: &mut Vec<u8>, start: usize, end: usize, with: &[u8]) {
    bytes.splice(start..end, with.iter().copied());
}
