//! `simulate` makes the folders it writes into: `-o dir/…/x.h5` creates the results file's
//! folder and its parents before the run (the file is still written to a temporary file and
//! renamed), `--csv` its folder; a parent that is a file is refused before the run, naming it.
//! The scene is a rigid crank driven by a harmonic position profile, so the files also carry
//! the drive output's `prescribed_rate` column, checked against the profile's derivative.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexbody_io::results::read_results;

/// Amplitude \[rad\] and frequency \[Hz\] of the crank's harmonic position profile.
const AMPLITUDE: f64 = 0.5;
const FREQUENCY: f64 = 2.0;
const STEP: f64 = 1e-3;

const SCENE: &str = r#"
[simulation]
end_time = 0.25
step = 1e-3
integrator = "generalized-alpha"
rho_inf = 1.0
gravity = [0.0, -9.81, 0.0]
newton = { tolerance = 1e-12 }

[[body]]
name = "crank"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]

[[joint]]
name = "hinge"
kind = "revolute"
between = ["ground", "crank"]
axis = [0.0, 0.0, 1.0]
drive = { position = { profile = "harmonic", amplitude = 0.5, frequency = 2.0 } }

[[output]]
name = "drive"
at = "hinge"
quantity = "drive"
"#;

fn write_scene(dir: &Path) -> PathBuf {
    let scene = dir.join("crank.toml");
    std::fs::write(&scene, SCENE).unwrap();
    scene
}

fn simulate(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_simulate"))
        .args(args)
        .arg("-q")
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("start simulate")
}

/// The names in folder `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn results_and_csv_folders_are_created_and_carry_the_prescribed_rate() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path());
    let out = dir.path().join("runs/today/crank.h5");
    let csv = dir.path().join("tables/crank");
    let run = simulate(&[
        scene.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--csv".as_ref(),
        csv.as_os_str(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // the file only, no temporary file left beside it
    assert_eq!(listing(out.parent().unwrap()), vec!["crank.h5".to_string()]);
    assert_eq!(listing(&csv), vec!["drive.csv".to_string()]);

    let file = read_results(&out).expect("a complete results file");
    let drive = file.output("drive").expect("the drive output");
    assert_eq!(
        drive.spec.columns,
        [
            "coordinate",
            "prescribed",
            "rate",
            "reaction",
            "power",
            "prescribed_rate"
        ]
    );
    assert_eq!(drive.spec.unit, "rad, rad, rad/s, N*m, W, rad/s");
    let w = 2.0 * std::f64::consts::PI * FREQUENCY;
    let (mut exact, mut differences, mut measured) = (0.0f64, 0.0f64, 0.0f64);
    let n = file.times.len();
    for i in 0..n {
        let (t, row) = (file.times[i], drive.row(i));
        // the profile's derivative A ω cos(ω t), in closed form
        exact = exact.max((row[5] - AMPLITUDE * w * (w * t).cos()).abs());
        // and the central difference of the recorded prescribed s(t) (O(h²))
        if i > 0 && i + 1 < n {
            let fd = (drive.row(i + 1)[1] - drive.row(i - 1)[1]) / (2.0 * STEP);
            differences = differences.max((row[5] - fd).abs());
        }
        measured = measured.max((row[2] - row[5]).abs());
    }
    let peak = AMPLITUDE * w;
    println!(
        "prescribed_rate: off A ω cos ω t by {exact:.2e}, off the central difference of \
         `prescribed` by {differences:.2e}, the measured `rate` off it by {measured:.2e} \
         (peak {peak:.3} rad/s)"
    );
    assert!(exact < 1e-12 * peak, "{exact:.2e}");
    // (ω h)² / 6 of the peak is the central difference's own error
    assert!(
        differences < 0.5 * (w * STEP).powi(2) * peak,
        "{differences:.2e}"
    );
    assert!(measured < 1e-6 * peak, "{measured:.2e}");

    // the CSV file has the same column, same values
    let text = std::fs::read_to_string(csv.join("drive.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,coordinate,prescribed,rate,reaction,power,prescribed_rate"
    );
    for (i, line) in lines.enumerate() {
        let last: f64 = line.rsplit(',').next().unwrap().parse().unwrap();
        assert!(
            (last - drive.row(i)[5]).abs() <= 1e-12 * peak,
            "row {i}: {line}"
        );
    }
}

#[test]
fn a_results_folder_that_is_a_file_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path());
    let blocker = dir.path().join("runs");
    std::fs::write(&blocker, "not a folder").unwrap();
    let out = blocker.join("crank.h5");
    let run = simulate(&[scene.as_os_str(), "-o".as_ref(), out.as_os_str()]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    println!("{err}");
    assert!(
        err.contains(&format!(
            "{} exists and is not a folder; choose another output path",
            blocker.display()
        )),
        "{err}"
    );
}
