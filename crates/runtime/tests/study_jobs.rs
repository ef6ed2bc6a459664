//! `simulate --study --jobs N`: variants run at the same time give the same study.csv as a
//! serial study (every column but the wall time and its repeat count, which measure the
//! machine), the same result lines in the same order, and `--jobs 0` is refused; a study emitted
//! as a Slurm job array (`--emit-jobs`), its tasks run by a shell loop, collects (`--collect`)
//! to the serial study.csv, and unfinished, broken or stale jobs are named.

use crate::support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use flexbody_io::body::BodyReader;
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};
use support::workspace_root as root;

/// The coarse block, Craig–Bampton on "left" with 8 modes, in `dir`; returns the tip node.
fn body_file(dir: &Path) -> u32 {
    let body = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh"),
        &body,
        8,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).expect("reduce the coarse block");
    let mesh = BodyReader::open(&body).unwrap().mesh().unwrap();
    mesh.surface
        .iter()
        .flatten()
        .copied()
        .max_by(|a, b| mesh.nodes[*a as usize][0].total_cmp(&mesh.nodes[*b as usize][0]))
        .unwrap()
}

/// A hinged block swinging under gravity with a study of five variants, one of which fails.
fn scene(dir: &Path, tip: u32) -> PathBuf {
    let text = format!(
        r#"
[simulation]
end_time = 0.03
step = 1e-3
integrator = "generalized-alpha"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "arm"
formulation = "ffrf"
file = "block.h5"
modes = 8
orientation = {{ axis = [0.0, 0.0, 1.0], angle_deg = 20.0 }}

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "arm:left"]
axis = [0.0, 0.0, 1.0]

[[output]]
name = "tip"
at = "arm#{tip}"
quantity = "position"

[study]
max_repeats = 1
reference = {{ formulation = "ffrf", modes = 8 }}
variants = [
  {{ formulation = "ffrf", modes = [1, 2, 4] }},
  {{ formulation = "gcms" }},
  {{ modes = 4, step = 5e-4 }},
]
"#
    );
    let path = dir.join("system.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn simulate(scene: &Path, out: &Path, jobs: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .arg(scene)
        .args(["--study", "-q", "--jobs", jobs, "-o"])
        .arg(out)
        .output()
        .unwrap()
}

/// study.csv without the columns that measure the machine (wall_time_s, repeats).
fn table_without_times(csv: &str) -> Vec<Vec<String>> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let drop: Vec<usize> = ["wall_time_s", "repeats"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).expect("column"))
        .collect();
    std::iter::once(header.join(","))
        .chain(lines.map(str::to_string))
        .map(|l| {
            support_split(&l)
                .into_iter()
                .enumerate()
                .filter(|(i, _)| !drop.contains(i))
                .map(|(_, f)| f)
                .collect()
        })
        .collect()
}

/// Splits a CSV line on commas outside double quotes.
fn support_split(line: &str) -> Vec<String> {
    let (mut out, mut field, mut quoted) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => {
                quoted = !quoted;
                field.push(c);
            }
            ',' if !quoted => out.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    out.push(field);
    out
}

/// The result lines without their wall times (`study  v1 …: 0.123 s (best of 1), …`).
fn result_lines(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .filter(|l| l.starts_with("study  "))
        .map(|l| match (l.find(": "), l.find(" s (best of")) {
            (Some(a), Some(b)) if a < b => format!("{}{}", &l[..a + 2], &l[b..]),
            _ => l.to_string(),
        })
        .collect()
}

#[test]
fn parallel_variants_give_the_serial_study() {
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let scene = scene(dir.path(), tip);
    let mut tables = Vec::new();
    let mut lines = Vec::new();
    for (jobs, sub) in [("1", "serial"), ("3", "parallel")] {
        let out = dir.path().join(sub).join("results.h5");
        let o = simulate(&scene, &out, jobs);
        let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(
            o.status.success(),
            "--jobs {jobs}: {}\n{stdout}",
            String::from_utf8_lossy(&o.stderr)
        );
        let csv = std::fs::read_to_string(dir.path().join(sub).join("study.csv")).unwrap();
        println!("--jobs {jobs}:\n{csv}");
        tables.push(table_without_times(&csv));
        lines.push(result_lines(&stdout));
        assert!(dir.path().join(sub).join("study.svg").is_file());
    }
    assert_eq!(tables[0].len(), 7, "header, reference and five variants");
    assert!(
        tables[0]
            .iter()
            .any(|r| r.iter().any(|f| f.contains("gcms"))),
        "the failing variant is a row"
    );
    assert_eq!(
        tables[0], tables[1],
        "study.csv with --jobs 3 differs from the serial one"
    );
    assert_eq!(lines[0].len(), 6, "one result line per run");
    assert_eq!(
        lines[0], lines[1],
        "result lines in the same order with the same figures"
    );
}

#[test]
fn zero_jobs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path(), 0);
    let o = simulate(&scene, &dir.path().join("r.h5"), "0");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--jobs 0") && err.contains("at least 1"),
        "{err}"
    );
}

/// `simulate` with `args`, run in `cwd`.
fn simulate_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn ok(what: &str, o: &Output) -> String {
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{what}: {}\n{stdout}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

fn failed(what: &str, o: &Output) -> String {
    assert!(!o.status.success(), "{what} should fail");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs jobs `k` of the emitted array as Slurm would, one task after the other in a shell loop:
/// `SLURM_ARRAY_TASK_ID=k bash study.sbatch`.
fn run_tasks(jobs: &Path, tasks: &[usize]) {
    let list: Vec<String> = tasks.iter().map(|k| k.to_string()).collect();
    let o = Command::new("sh")
        .arg("-c")
        .arg(r#"for k in $TASKS; do SLURM_ARRAY_TASK_ID=$k bash "$1" || exit 1; done"#)
        .arg("sh")
        .arg(jobs.join("study.sbatch"))
        .env("TASKS", list.join(" "))
        .output()
        .unwrap();
    ok("the job array in a shell loop", &o);
}

#[test]
fn emitted_job_array_collects_to_the_serial_table() {
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    scene(dir.path(), tip);
    let d = dir.path();
    let serial = ok(
        "serial study",
        &simulate_in(d, &["system.toml", "--study", "-q", "-o", "serial/r.h5"]),
    );
    let emitted = ok(
        "--emit-jobs",
        &simulate_in(d, &["system.toml", "--emit-jobs", "batch"]),
    );
    assert!(
        emitted.contains("sbatch") && emitted.contains("--collect"),
        "{emitted}"
    );
    let sbatch = std::fs::read_to_string(d.join("batch/study.sbatch")).unwrap();
    assert!(
        sbatch.contains("#SBATCH --array=0-5\n"),
        "six runs: {sbatch}"
    );
    for k in 0..6 {
        assert!(
            d.join(format!("batch/jobs/job-{k}.toml")).is_file(),
            "job {k}"
        );
    }
    run_tasks(&d.join("batch"), &[0, 1, 2, 3, 4, 5]);
    let collected = ok(
        "--collect",
        &simulate_in(d, &["system.toml", "--collect", "batch", "-q"]),
    );
    let table = |p: &str| table_without_times(&std::fs::read_to_string(d.join(p)).unwrap());
    let (want, got) = (table("serial/study.csv"), table("batch/study.csv"));
    println!(
        "{}",
        std::fs::read_to_string(d.join("batch/study.csv")).unwrap()
    );
    assert_eq!(want.len(), 7, "header, reference and five variants");
    assert!(
        got.iter()
            .any(|r| r.iter().any(|f| f.starts_with("failed: variant v4"))),
        "the failing variant is a failed row: {got:?}"
    );
    assert_eq!(got, want, "collected study.csv differs from the serial one");
    assert_eq!(result_lines(&collected), result_lines(&serial));
    assert!(d.join("batch/study.svg").is_file());
    // both keep the reference's results beside study.csv, the same data
    let kept = |p: &str| flexbody_io::results::read_results(&d.join(p)).unwrap();
    let (a, b) = (kept("serial/reference.h5"), kept("batch/reference.h5"));
    assert_eq!(a.times, b.times);
    assert!(!a.outputs.is_empty());
    for (x, y) in a.outputs.iter().zip(&b.outputs) {
        assert_eq!(x.spec, y.spec);
        for i in 0..a.times.len() {
            assert_eq!(x.row(i), y.row(i), "output {} row {i}", x.spec.name);
        }
    }
    // the plain shell runner makes the same jobs
    ok(
        "run-jobs.sh",
        &Command::new("sh")
            .arg(d.join("batch/run-jobs.sh"))
            .output()
            .unwrap(),
    );
    assert!(d.join("batch/logs/job-5.log").is_file());
    ok(
        "--collect after run-jobs.sh",
        &simulate_in(d, &["system.toml", "--collect", "batch", "-q"]),
    );
    assert_eq!(table("batch/study.csv"), want);
}

#[test]
fn unfinished_stale_and_broken_jobs_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let tip = body_file(dir.path());
    let scene_file = scene(dir.path(), tip);
    let d = dir.path();
    ok(
        "--emit-jobs",
        &simulate_in(d, &["system.toml", "--emit-jobs", "batch", "-q"]),
    );
    run_tasks(&d.join("batch"), &[0, 2, 3, 5]);
    let e = failed(
        "collect with jobs 1 and 4 missing",
        &simulate_in(d, &["system.toml", "--collect", "batch"]),
    );
    assert!(
        e.contains("2 of 6 jobs have not finished")
            && e.contains("job 1 (v1): no ")
            && e.contains("results/job-1.toml")
            && e.contains("logs/job-1.log")
            && e.contains("job 4 (v4)"),
        "{e}"
    );
    let e = failed(
        "emit into a folder with results",
        &simulate_in(d, &["system.toml", "--emit-jobs", "batch"]),
    );
    assert!(
        e.contains("already holds job results") && e.contains("batch/results"),
        "{e}"
    );
    // a results file that cannot be read names its job
    std::fs::write(d.join("batch/results/job-2.h5"), b"not hdf5").unwrap();
    run_tasks(&d.join("batch"), &[1, 4]);
    let e = failed(
        "collect a broken result",
        &simulate_in(d, &["system.toml", "--collect", "batch"]),
    );
    assert!(
        e.contains("job 2 (v2)") && e.contains("job-2.h5") && e.contains("--run-job"),
        "{e}"
    );
    // a scene edited after emitting: the jobs and the collection refuse it
    let text = std::fs::read_to_string(&scene_file).unwrap();
    std::fs::write(
        &scene_file,
        text.replace("end_time = 0.03", "end_time = 0.02"),
    )
    .unwrap();
    let e = failed(
        "collect after the scene changed",
        &simulate_in(d, &["system.toml", "--collect", "batch"]),
    );
    assert!(
        e.contains("job-0.toml") && e.contains("changed since `--emit-jobs`"),
        "{e}"
    );
    let e = failed(
        "a job after the scene changed",
        &simulate_in(d, &["--run-job", "batch/jobs/job-3.toml"]),
    );
    assert!(
        e.contains("jobs/job-3.toml") && e.contains("changed since `--emit-jobs`"),
        "{e}"
    );
    // options that would be ignored are refused
    let e = failed(
        "--emit-jobs with --study",
        &simulate_in(d, &["system.toml", "--emit-jobs", "x", "--study"]),
    );
    assert!(e.contains("cannot be used with"), "{e}");
}
