//! `bench-fncf`: cost per step of the flexible natural coordinates formulation (`fncf`)
//! against the reduced FFRF (`ffrf`) on the bundled pendulum (data/scenes/pendulum.toml:
//! Craig–Bampton body of the tet10 block on `left`, 32 fixed-interface modes in the file,
//! revolute hinge, gravity, generalized-α ρ∞ = 0.8, h = 1 ms, 1 s) for several mode counts.
//! The two runs of a pair alternate (ffrf, fncf, ffrf, …) so that a change of the machine's
//! load hits both; the table gives the median and the minimum of `run::run` (initial
//! accelerations and 1000 steps) per step, the ratio of the medians, Newton iterations per
//! step and the largest tip difference relative to the tip's travel. Writes a Markdown table
//! to stdout and `OUT/fncf.md`.
//!
//! ```text
//! cargo run --release --bin bench-fncf -- --out bench-out [--modes 8,16,32] [--repeat 7]
//! ```

use std::path::{Path, PathBuf};
use std::time::Instant;

use flexbody::bench::{self, root, Args, OptionError};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, ReduceRequest, Silent};

const SCENE: &str = "data/scenes/pendulum.toml";
const MESH: &str = "data/meshes/block_tet10.msh";
const FILE_MODES: usize = 32;

struct Opts {
    out: PathBuf,
    modes: Vec<usize>,
    repeat: usize,
}

const USAGE: &str = "usage: bench-fncf [--out DIR] [--modes 8,16,32] [--repeat N]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        modes: vec![8, 16, 32],
        repeat: 7,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--modes" => o.modes = args.list(&a)?,
            "--repeat" => o.repeat = args.parsed(&a)?,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if o.repeat == 0 || o.modes.iter().any(|&m| m == 0 || m > FILE_MODES) {
        return Err(OptionError::Invalid(format!(
            "--repeat ≥ 1 and 1 ≤ modes ≤ {FILE_MODES}"
        )));
    }
    Ok(o)
}

fn main() {
    bench::main("bench-fncf", USAGE, parse, |o| run(&o));
}

/// The bundled scene with `file`, `modes` and `formulation` replaced and its `[study]` removed.
fn scene_text(template: &str, body: &Path, modes: usize, formulation: &str) -> String {
    let mut out = String::new();
    for l in template.lines() {
        let key = l.split('=').next().unwrap_or("").trim();
        if l.trim_start().starts_with("[study]") {
            break;
        }
        let line = match key {
            "file" => format!("file = {:?}", body.display().to_string()),
            "modes" => format!("modes = {modes}"),
            "formulation" => format!("formulation = \"{formulation}\""),
            _ => l.to_string(),
        };
        out.push_str(&line);
        out.push('\n');
    }
    out
}

/// One timed run: (seconds of `run::run`, steps, Newton iterations, tip positions).
fn once(scene: &flexbody_io::scene::Scene) -> Result<(f64, u64, u64, Vec<f64>), String> {
    let built = flexbody_runtime::scene::build(scene).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let r =
        flexbody_runtime::run::run(&built, "pendulum", &mut |_| {}).map_err(|e| e.to_string())?;
    let s = t.elapsed().as_secs_f64();
    let tip = r
        .recorder
        .outputs()
        .find(|(o, _)| o.name == "tip")
        .map(|(_, rows)| rows.to_vec())
        .ok_or("the scene has no output `tip`")?;
    Ok((s, r.summary.steps, r.summary.newton_iterations, tip))
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    let n = x.len();
    if n % 2 == 1 {
        x[n / 2]
    } else {
        0.5 * (x[n / 2 - 1] + x[n / 2])
    }
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let out = std::fs::canonicalize(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let body = out.join("fncf-pendulum.h5");
    let mut req = ReduceRequest::new(
        root().join(MESH),
        &body,
        FILE_MODES,
        Materials::uniform(Material::preset("steel").map_err(|e| e.to_string())?),
    );
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    reduce(&req, &Silent).map_err(|e| e.to_string())?;
    let template =
        std::fs::read_to_string(root().join(SCENE)).map_err(|e| format!("{SCENE}: {e}"))?;
    let mut table = String::from(
        "| modes | ffrf µs/step (median, min) | fncf µs/step (median, min) | fncf / ffrf (medians) | \
         Newton/step ffrf, fncf | tip fncf − ffrf / travel |\n|---|---|---|---|---|---|\n",
    );
    for &k in &o.modes {
        let scenes = ["ffrf", "fncf"].map(|f| {
            flexbody_io::scene::parse_scene(
                &scene_text(&template, &body, k, f),
                &root().join(SCENE),
            )
            .map_err(|e| e.to_string())
        });
        let [sf, sn] = scenes;
        let (sf, sn) = (sf?, sn?);
        let (mut tf, mut tn) = (Vec::new(), Vec::new());
        let mut last = None;
        for _ in 0..o.repeat {
            let f = once(&sf)?;
            let n = once(&sn)?;
            tf.push(f.0 / f.1 as f64 * 1e6);
            tn.push(n.0 / n.1 as f64 * 1e6);
            last = Some((f, n));
        }
        let (f, n) = last.expect("repeat ≥ 1");
        let (mut d, mut travel) = (0.0f64, 0.0f64);
        for (a, b) in n.3.chunks_exact(3).zip(f.3.chunks_exact(3)) {
            for c in 0..3 {
                d = d.max((a[c] - b[c]).abs());
                travel = travel.max((b[c] - f.3[c]).abs());
            }
        }
        let min = |x: &[f64]| x.iter().copied().fold(f64::INFINITY, f64::min);
        let (mf, mn) = (median(tf.clone()), median(tn.clone()));
        table.push_str(&format!(
            "| {k} | {mf:.1}, {:.1} | {mn:.1}, {:.1} | {:.2} | {:.2}, {:.2} | {:.1e} |\n",
            min(&tf),
            min(&tn),
            mn / mf,
            f.2 as f64 / f.1 as f64,
            n.2 as f64 / n.1 as f64,
            d / travel
        ));
    }
    print!("{table}");
    let path = out.join("fncf.md");
    std::fs::write(&path, &table).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(())
}
