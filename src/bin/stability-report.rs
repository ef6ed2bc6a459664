//! Writes `docs/stability.md` from the rows the stability suite recorded
//! (`flexbody::stability::read_rows`): one table per group with what was checked, the measured
//! figure, the limit, the verdict and the note. Run by `make stability` after
//! `cargo test --release --test stability -- --include-ignored`, or alone by
//! `make stability-report`. Usage: `stability-report [-o docs/stability.md]`.

use std::path::PathBuf;
use std::process::ExitCode;

use flexbody::stability::{read_rows, rows_dir, Row};

/// Order and titles of the groups (rows of other groups follow under their own name).
const GROUPS: [(&str, &str); 7] = [
    ("stiff", "Stiff bodies"),
    ("spin", "High spin"),
    ("rotation", "Large rotations"),
    ("long", "Long runs"),
    ("conditioning", "Ill-conditioned inputs"),
    ("constraints", "Constraints"),
    ("step", "Step sizes"),
];

/// A Markdown table cell: no line breaks, `|` escaped.
fn cell(s: &str) -> String {
    s.replace('\n', " ").replace('|', "\\|")
}

/// Today's date (UTC) as YYYY-MM-DD, from the system clock (civil-from-days, Hinnant).
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

fn render(rows: &[Row]) -> String {
    let mut out = String::new();
    let count = |v: &str| rows.iter().filter(|r| r.verdict == v).count();
    let tiers = |t: &str| rows.iter().filter(|r| r.tier == t).count();
    out.push_str("# Numerical stability suite\n\n");
    out.push_str(&format!(
        "Generated on {} by `make stability`, which runs every case of `tests/stability/` \
         (`cargo test --release --test stability -- --include-ignored`: the fast tier, also part \
         of `make test`, and the long tier, `#[ignore]`d there) and then `stability-report` \
         (`src/bin/stability-report.rs`) on the rows the cases recorded. Each case asserts its \
         verdict: a `fail` fails the test; a `limitation` is documented in its note. Do not edit \
         by hand.\n\n",
        today()
    ));
    out.push_str(&format!(
        "{} cases ({} fast, {} long): {} pass, {} fail, {} limitation.\n",
        rows.len(),
        tiers("fast"),
        tiers("long"),
        count("pass"),
        count("fail"),
        count("limitation")
    ));
    let mut groups: Vec<(String, String)> = GROUPS
        .iter()
        .map(|(g, t)| (g.to_string(), t.to_string()))
        .collect();
    for r in rows {
        if !groups.iter().any(|(g, _)| *g == r.group) {
            groups.push((r.group.clone(), r.group.clone()));
        }
    }
    for (g, title) in groups {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.group == g).collect();
        if mine.is_empty() {
            continue;
        }
        out.push_str(&format!(
            "\n## {title}\n\n| case | tier | checked | measured | limit | verdict | note |\n|---|---|---|---|---|---|---|\n"
        ));
        for r in mine {
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | **{}** | {} |\n",
                cell(&r.id),
                cell(&r.tier),
                cell(&r.checked),
                cell(&r.measured),
                cell(&r.limit),
                cell(&r.verdict),
                cell(&r.note)
            ));
        }
    }
    out
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let mut out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/stability.md");
    while let Some(a) = args.next() {
        match (a.as_str(), args.next()) {
            ("-o" | "--output", Some(p)) => out = PathBuf::from(p),
            _ => {
                eprintln!("usage: stability-report [-o docs/stability.md]");
                return ExitCode::from(2);
            }
        }
    }
    let rows = match read_rows() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: reading the rows in {}: {e}", rows_dir().display());
            return ExitCode::FAILURE;
        }
    };
    if rows.is_empty() {
        eprintln!(
            "error: no rows in {}; run the cases first: cargo test --release --test stability -- --include-ignored",
            rows_dir().display()
        );
        return ExitCode::FAILURE;
    }
    let tmp = out.with_extension("md.tmp");
    if let Err(e) = std::fs::write(&tmp, render(&rows)).and_then(|_| std::fs::rename(&tmp, &out)) {
        eprintln!("error: writing {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    println!("{}: {} rows", out.display(), rows.len());
    ExitCode::SUCCESS
}
