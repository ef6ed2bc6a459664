//! Helpers shared by the benchmark binaries (`src/bin/bench-*.rs`): their command-line frame
//! ([`main`], [`Args`], [`OptionError`]), generated meshes,
//! JSON exchange with the measuring subprocesses and the Python peers, table formatting.

use std::path::{Path, PathBuf};
use std::process::Command;

use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// The tet10 block mesh of size `h` in `out` (`block_tet10_h{h}.msh`), generated with
/// `scripts/gen-block.py` if it does not exist yet.
pub fn block_mesh(python: &Path, out: &Path, h: f64) -> Result<PathBuf, String> {
    let mesh = out.join(format!("block_tet10_h{h}.msh"));
    if mesh.exists() {
        return Ok(mesh);
    }
    eprintln!("generating {}", mesh.display());
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let st = Command::new(python)
        .arg(root.join("scripts/gen-block.py"))
        .args(["--size", &h.to_string(), "--order", "2", "--binary", "-o"])
        .arg(&mesh)
        .status()
        .map_err(|e| format!("{}: {e}", python.display()))?;
    if !st.success() {
        return Err(format!("gen-block.py failed for size {h}"));
    }
    Ok(mesh)
}

/// Read a JSON file written by a measuring subprocess or a peer script.
pub fn read_json(p: &Path) -> Result<Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))
}

/// Seconds with two decimals, or `–`.
pub fn secs(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2}")).unwrap_or_else(|| "–".into())
}

/// The numbers of a JSON array (non-numbers skipped; empty if not an array).
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// Peak resident memory of this process in MiB (Linux `VmHWM`), NaN if unknown.
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|x| x.parse::<f64>().ok())
            })
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// Runs a measuring process (child or peer) with a wall-clock limit of `timeout_s` seconds; its
/// JSON written to `json_path`, or a status record (`status` = error | timeout).
pub fn run_limited(mut cmd: Command, timeout_s: f64, json_path: &Path) -> Result<Value, String> {
    let _ = std::fs::remove_file(json_path);
    let t0 = Instant::now();
    let mut child = cmd.spawn().map_err(|e| format!("peer: {e}"))?;
    loop {
        if let Some(st) = child.try_wait().map_err(|e| e.to_string())? {
            if st.success() {
                return read_json(json_path);
            }
            return Ok(json!({"status": "error", "error": format!("exited with {st}")}));
        }
        if t0.elapsed().as_secs_f64() > timeout_s {
            let _ = child.kill();
            let _ = child.wait();
            return Ok(json!({"status": "timeout", "timeout_s": timeout_s}));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// CPU time of this process so far \[s\] (all threads, `CLOCK_PROCESS_CPUTIME_ID`): unlike the
/// wall clock it does not count the time the process waits for a core on a loaded machine.
pub fn process_cpu_seconds() -> f64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    /// Linux's `CLOCK_PROCESS_CPUTIME_ID`.
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    let mut t = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec (two 64-bit fields on 64-bit Linux) into `t`.
    let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// A bad command line of a benchmark binary: [`main`] prints it and the binary's usage and
/// exits with status 2.
#[derive(Debug, thiserror::Error)]
pub enum OptionError {
    /// An option given without its value.
    #[error("{0} needs a value")]
    MissingValue(String),
    /// A value that does not parse as what the option takes.
    #[error("{option}: cannot read {value:?}")]
    BadValue {
        /// The option.
        option: String,
        /// What was given.
        value: String,
    },
    /// An argument the binary does not know.
    #[error("unknown argument {0}")]
    Unknown(String),
    /// Values that are readable but not allowed (e.g. a zero repeat count), with the rule.
    #[error("{0}")]
    Invalid(String),
}

/// The command-line arguments of a benchmark binary (without the program name), read option
/// by option.
pub struct Args {
    args: std::iter::Peekable<std::vec::IntoIter<String>>,
}

impl Args {
    /// The arguments `args` (without the program name).
    pub fn new(args: Vec<String>) -> Args {
        Args {
            args: args.into_iter().peekable(),
        }
    }

    /// True (and the word consumed) if the next argument is `word` (a sub-command such as
    /// `--single` that must come first).
    pub fn take(&mut self, word: &str) -> bool {
        let found = self.args.peek().is_some_and(|a| a == word);
        if found {
            self.args.next();
        }
        found
    }

    /// The next argument (an option or a positional word), `None` after the last.
    pub fn next_arg(&mut self) -> Option<String> {
        self.args.next()
    }

    /// The value following `option`.
    pub fn value(&mut self, option: &str) -> Result<String, OptionError> {
        self.args
            .next()
            .ok_or_else(|| OptionError::MissingValue(option.to_string()))
    }

    /// The value following `option`, parsed (a number).
    pub fn parsed<T: std::str::FromStr>(&mut self, option: &str) -> Result<T, OptionError> {
        let v = self.value(option)?;
        parse_value(option, &v)
    }

    /// The value following `option` as a comma-separated list (`8,16,32`).
    pub fn list<T: std::str::FromStr>(&mut self, option: &str) -> Result<Vec<T>, OptionError> {
        let v = self.value(option)?;
        v.split(',')
            .map(|x| parse_value(option, x.trim()))
            .collect()
    }

    /// The remaining arguments (consumed).
    pub fn rest(&mut self) -> Vec<String> {
        self.args.by_ref().collect()
    }
}

/// `value` of `option` parsed, or [`OptionError::BadValue`].
pub fn parse_value<T: std::str::FromStr>(option: &str, value: &str) -> Result<T, OptionError> {
    value.parse().map_err(|_| OptionError::BadValue {
        option: option.to_string(),
        value: value.to_string(),
    })
}

/// The package folder (`CARGO_MANIFEST_DIR` of `flexbody`): data/, BENCHMARKS.md, bench-out/.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The Python of the peers: `FLEXBODY_PYTHON`, else `.venv/bin/python` in the package folder.
pub fn python() -> PathBuf {
    std::env::var_os("FLEXBODY_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv/bin/python"))
}

/// Replaces the section `heading` of the Markdown file `path` (from the heading up to the next
/// `## ` heading) by `md`, followed by one newline, or appends `md` at the end of the file.
pub fn write_section(path: &Path, heading: &str, md: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let new = match text.find(heading) {
        Some(start) => {
            let rest = &text[start + heading.len()..];
            let end = rest
                .find("\n## ")
                .map_or(text.len(), |e| start + heading.len() + e + 1);
            format!("{}{md}\n{}", &text[..start], &text[end..])
        }
        None => format!("{}\n{md}", text.trim_end_matches('\n').to_string() + "\n"),
    };
    std::fs::write(path, new).map_err(|e| format!("{}: {e}", path.display()))
}

/// The one-minute load average of the machine (`/proc/loadavg`, runnable and waiting tasks;
/// `None` where that file cannot be read), for saying how busy a timing run's machine was.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Writes the subsection `md` (starting with its own `### ` heading `sub`) into the section
/// `heading` (a `## ` heading) of the Markdown file `path`, keeping the rest of the section and
/// its other `### ` subsections: a subsection `sub` already there is replaced (up to the next
/// `### ` or `## ` heading), else `md` is appended at the end of the section. A file without the
/// section gets the section heading and `md` appended at its end.
pub fn write_subsection(path: &Path, heading: &str, sub: &str, md: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let md = md.trim_end_matches('\n');
    let new = match text.find(&format!("{heading}\n")) {
        None => format!(
            "{}\n{heading}\n\n{md}\n",
            text.trim_end_matches('\n').to_string() + "\n"
        ),
        Some(start) => {
            let body = start + heading.len();
            let end = text[body..]
                .find("\n## ")
                .map_or(text.len(), |e| body + e + 1);
            let section = &text[body..end];
            let (cut_from, cut_to) = match section.find(&format!("\n{sub}\n")) {
                Some(s) => {
                    let s = body + s + 1;
                    let after = s + sub.len();
                    let next = text[after..end]
                        .find("\n### ")
                        .map_or(end, |e| after + e + 1);
                    (s, next)
                }
                None => (end, end),
            };
            let before = text[..cut_from].trim_end_matches('\n');
            let rest = &text[cut_to..];
            let sep = if rest.is_empty() { "" } else { "\n" };
            format!("{before}\n\n{md}\n{sep}{rest}")
        }
    };
    std::fs::write(path, new).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reduces `mesh` to the body file `body`: a Craig–Bampton basis with `modes` fixed-interface
/// modes on the RBE2 interfaces `left` and `right`, steel, for ffrf and (for a peer's FE
/// matrices) ffrf-full — the two-interface link of the chain and slider-crank benches.
pub fn reduce_two_interface_link(mesh: &Path, body: &Path, modes: usize) -> Result<(), String> {
    use flexbody_reduce::interface::InterfaceKind;
    use flexbody_reduce::material::{Material, Materials};
    use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
    eprintln!("reducing {} → {}", mesh.display(), body.display());
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(mesh, body, modes, Materials::uniform(steel));
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe2),
        ("right".to_string(), InterfaceKind::Rbe2),
    ];
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    reduce(&req, &Silent).map_err(|e| format!("reduce {}: {e}", mesh.display()))?;
    Ok(())
}

/// The frame of every benchmark binary `name`: reads the command line with `parse`, then
/// calls `run`. A bad command line prints `name: <what is wrong>` and `usage` to stderr and
/// exits with status 2 (so does `--help`, which no binary takes as an option); an error of the
/// run prints `name: error: <error>` and exits with status 1.
pub fn main<O>(
    name: &str,
    usage: &str,
    parse: impl FnOnce(&mut Args) -> Result<O, OptionError>,
    run: impl FnOnce(O) -> Result<(), String>,
) {
    let mut args = Args::new(std::env::args().skip(1).collect());
    let opts = match parse(&mut args) {
        Ok(o) => o,
        Err(e) => {
            // `--help` is not an error to report, only a request for the usage
            if !matches!(&e, OptionError::Unknown(a) if a == "--help" || a == "-h") {
                eprintln!("{name}: {e}");
            }
            eprintln!("{usage}");
            std::process::exit(2)
        }
    };
    if let Err(e) = run(opts) {
        eprintln!("{name}: error: {e}");
        std::process::exit(1);
    }
}

/// Times several cases fairly on a shared host: one untimed warm-up run of case 0 (the first
/// timed run of a process pays the host's warm-up, measured 13.5 against 8.3 µs per step on
/// the stress bench), then `repeat` rounds in which every case runs once, in order. Returns each
/// case's best run, `better(new, kept)` deciding which is kept.
pub fn best_round_robin<T>(
    cases: usize,
    repeat: usize,
    mut run: impl FnMut(usize) -> Result<T, String>,
    better: impl Fn(&T, &T) -> bool,
) -> Result<Vec<T>, String> {
    if cases == 0 {
        return Ok(Vec::new());
    }
    run(0)?;
    let mut best: Vec<Option<T>> = (0..cases).map(|_| None).collect();
    for _ in 0..repeat.max(1) {
        for (case, kept) in best.iter_mut().enumerate() {
            let new = run(case)?;
            if kept.as_ref().is_none_or(|k| better(&new, k)) {
                *kept = Some(new);
            }
        }
    }
    Ok(best.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Args {
        Args::new(a.iter().map(|s| s.to_string()).collect())
    }

    #[test]
    fn a_section_is_replaced_up_to_the_next_heading_or_appended() {
        let dir = std::env::temp_dir().join(format!("bench-section-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("B.md");
        std::fs::write(&path, "# B\n\n## one\nold\n\n## two\nkept\n").unwrap();
        write_section(&path, "## one", "## one\nnew\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "# B\n\n## one\nnew\n\n## two\nkept\n");
        write_section(&path, "## three", "## three\nadded\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.ends_with("## two\nkept\n\n## three\nadded\n"),
            "{text}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_subsection_is_replaced_or_added_and_the_others_are_kept() {
        let dir = std::env::temp_dir().join(format!("bench-subsection-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("B.md");
        let start = "# B\n\n## one\nintro\n\n### a\nkept a\n\n### run\nold\n\n### b\nkept b\n\n## two\nkept\n";
        std::fs::write(&path, start).unwrap();
        write_subsection(&path, "## one", "### run", "### run\nnew\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "# B\n\n## one\nintro\n\n### a\nkept a\n\n### run\nnew\n\n### b\nkept b\n\n## two\nkept\n"
        );
        write_subsection(&path, "## two", "### run", "### run\nfirst\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.ends_with("## two\nkept\n\n### run\nfirst\n"), "{text}");
        assert!(text.contains("### run\nnew\n\n### b\nkept b\n"), "{text}");
        write_subsection(&path, "## three", "### run", "### run\nx\n").unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.ends_with("### run\nfirst\n\n## three\n\n### run\nx\n"),
            "{text}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn options_parse_and_bad_ones_are_named() {
        let mut a = args(&["--single", "--modes", "8,16", "--repeat", "x", "--out"]);
        assert!(!a.take("--measure"));
        assert!(a.take("--single"));
        assert_eq!(a.next_arg().as_deref(), Some("--modes"));
        assert_eq!(a.list::<usize>("--modes").unwrap(), vec![8, 16]);
        assert_eq!(a.next_arg().as_deref(), Some("--repeat"));
        let e = a.parsed::<usize>("--repeat").unwrap_err();
        assert_eq!(e.to_string(), "--repeat: cannot read \"x\"");
        assert_eq!(a.next_arg().as_deref(), Some("--out"));
        let e = a.value("--out").unwrap_err();
        assert_eq!(e.to_string(), "--out needs a value");
        assert_eq!(
            OptionError::Unknown("--fast".into()).to_string(),
            "unknown argument --fast"
        );
        let e = parse_value::<f64>("--sizes", "0.1;0.2").unwrap_err();
        assert_eq!(e.to_string(), "--sizes: cannot read \"0.1;0.2\"");
    }
}
