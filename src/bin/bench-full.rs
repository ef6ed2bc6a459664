//! `bench-full`: time per step of the full-order formulations `ffrf-full` (unreduced nodal FFRF)
//! and `acf` (absolute coordinates, co-rotated best-fit frame) on generated steel blocks
//! (`scripts/gen-block.py`, tet10) of several mesh sizes, and Exudyn's unreduced `ObjectFFRF` on
//! the smallest one (`benches/peers/full_peers.py`), in the same run. Scene: the block hanging
//! from its `left` face on a spherical joint, gravity −y, a tip point load, generalized-α
//! ρ∞ = 0.8, h = 1 ms, `--steps` steps. Writes a Markdown table to stdout and `OUT/full.md`.
//!
//! ```text
//! cargo run --release --bin bench-full -- --out bench-out [--sizes 0.048,0.0163] [--steps 30]
//!     [--steps-large 10] [--peer-steps 20] [--peer-timeout 300] [--child-timeout 600]
//!     [--skip-peers] [--python PY] [--linear-solver direct|iterative|both]
//!     [--linear-tolerance 1e-6]
//! ```
//! `--sizes 0.048,0.0163,0.009` adds the ≈ 300k DOF mesh (`OUT/block_tet10_h0.009.msh`, made by
//! `scripts/gen-block.py` if absent). `--linear-solver` picks how the sparse block of the Newton
//! matrix is solved (`[simulation.newton] linear_solver` of the scene): `direct` (default),
//! `iterative` (AMG-preconditioned CG to the relative residual `--linear-tolerance`), or `both`
//! (one row of each per mesh and formulation).
//!
//! Each (mesh, formulation, linear solver) runs in a child process of this binary
//! (`--measure FORMULATION BODY TIP STEPS JSON [--linear-solver S] [--linear-tolerance T]`; the
//! trailing options default to direct), so that the peak RSS is the run's own. The child builds
//! the scene through the library, times `run::run` alone, then times the pieces of a Newton
//! iteration at the final state with the same calls the sparse path makes
//! (`System::dynamic_residual` + `constraints_into`; `iteration_triplets` + the constraint
//! border; for direct rows faer's sparse Cholesky / LU with the symbolic analysis reused and its
//! solve — the iterative solver has no public API, so its setup and solve are not timed apart).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::MatMut;
use flexbody::bench::{self, block_mesh, peak_rss_mb, root, run_limited, Args, OptionError};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::capability::iteration_triplets;
use flexbody_runtime::formulation::Triplets;
use flexbody_runtime::integrator::{initial_accelerations_with, GeneralizedAlpha};
use flexbody_runtime::run::evaluate_output;
use flexbody_runtime::system::System;
use serde_json::{json, Value};

/// Formulations measured, in table order.
const FORMULATIONS: [&str; 2] = ["ffrf-full", "acf"];
/// Point load at the tip node, N (global).
const TIP_LOAD: [f64; 3] = [0.0, -200.0, 0.0];
/// The tip: the mesh node nearest to this point, m (free end, on the top edge's middle).
const TIP_POINT: [f64; 3] = [1.0, 0.05, 0.05];
/// Time step, s.
const STEP: f64 = 1e-3;
/// Meshes with more DOFs than this run `--steps-large` steps instead of `--steps`.
const LARGE_DOFS: usize = 20_000;
/// Default relative residual of the iterative linear solver (the scene's default).
const LINEAR_TOLERANCE: f64 = 1e-6;

/// How the sparse block of the Newton matrix is solved in a run
/// (`[simulation.newton] linear_solver`).
#[derive(Debug, Clone, Copy, PartialEq)]
enum LinearChoice {
    /// Sparse direct factorisation (the scene default; nothing is written to the scene).
    Direct,
    /// AMG-preconditioned CG stopped at this relative residual.
    Iterative { tolerance: f64 },
}

impl LinearChoice {
    /// `direct` / `iterative`, as in the scene and the table.
    fn name(self) -> &'static str {
        match self {
            LinearChoice::Direct => "direct",
            LinearChoice::Iterative { .. } => "iterative",
        }
    }

    /// The relative residual of the iterative solver (`None` for direct).
    fn tolerance(self) -> Option<f64> {
        match self {
            LinearChoice::Direct => None,
            LinearChoice::Iterative { tolerance } => Some(tolerance),
        }
    }

    /// Part of the child's JSON file name: empty for direct (the names of earlier runs),
    /// `_iterative` otherwise.
    fn file_tag(self) -> &'static str {
        match self {
            LinearChoice::Direct => "",
            LinearChoice::Iterative { .. } => "_iterative",
        }
    }

    /// The child's trailing arguments that select this solver (none for direct).
    fn child_args(self) -> Vec<String> {
        match self {
            LinearChoice::Direct => Vec::new(),
            LinearChoice::Iterative { tolerance } => vec![
                "--linear-solver".into(),
                "iterative".into(),
                "--linear-tolerance".into(),
                format!("{tolerance:e}"),
            ],
        }
    }
}

/// A `--linear-tolerance` value: finite, in (0, 0.1] (what the scene accepts).
fn parse_tolerance(text: &str) -> Option<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|t| t.is_finite() && *t > 0.0 && *t <= 0.1)
}

struct Opts {
    out: PathBuf,
    sizes: Vec<f64>,
    steps: usize,
    steps_large: usize,
    peer_steps: usize,
    peer_timeout: f64,
    child_timeout: f64,
    python: PathBuf,
    skip_peers: bool,
    /// The linear solvers measured, in table order (direct before iterative).
    linear_solvers: Vec<LinearChoice>,
}

const USAGE: &str = "usage: bench-full [--out DIR] [--sizes H1,H2,..] [--steps N] [--steps-large N] [--peer-steps N]\n\
                     \x20                 [--peer-timeout S] [--child-timeout S] [--python PY] [--skip-peers]\n\
                     \x20                 [--linear-solver direct|iterative|both] [--linear-tolerance T (0 < T ≤ 0.1)]";

/// What the command line asks for: the table, or one measured run (`--measure`, the child).
enum Mode {
    Table(Opts),
    Measure(Vec<String>),
}

fn main() {
    bench::main("bench-full", USAGE, parse, |mode| match mode {
        Mode::Table(o) => run(&o),
        Mode::Measure(args) => measure_child(&args),
    });
}

fn parse(args: &mut Args) -> Result<Mode, OptionError> {
    if args.take("--measure") {
        // the child's own arguments (positional); its errors are errors of the run
        return Ok(Mode::Measure(args.rest()));
    }
    let mut o = Opts {
        out: root().join("bench-out"),
        sizes: vec![0.048, 0.0163],
        steps: 30,
        steps_large: 10,
        peer_steps: 20,
        peer_timeout: 300.0,
        child_timeout: 600.0,
        python: bench::python(),
        skip_peers: false,
        linear_solvers: Vec::new(),
    };
    let mut solver = "direct".to_string();
    let mut tolerance = None;
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--sizes" => o.sizes = args.list(&a)?,
            "--steps" => o.steps = args.parsed(&a)?,
            "--steps-large" => o.steps_large = args.parsed(&a)?,
            "--peer-steps" => o.peer_steps = args.parsed(&a)?,
            "--peer-timeout" => o.peer_timeout = args.parsed(&a)?,
            "--child-timeout" => o.child_timeout = args.parsed(&a)?,
            "--python" => o.python = PathBuf::from(args.value(&a)?),
            "--skip-peers" => o.skip_peers = true,
            "--linear-solver" => solver = args.value(&a)?,
            "--linear-tolerance" => {
                let v = args.value(&a)?;
                tolerance = Some(parse_tolerance(&v).ok_or(OptionError::BadValue {
                    option: a,
                    value: v,
                })?)
            }
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    if solver == "direct" && tolerance.is_some() {
        return Err(OptionError::Invalid(
            "--linear-tolerance only applies to --linear-solver iterative or both".into(),
        ));
    }
    let iterative = LinearChoice::Iterative {
        tolerance: tolerance.unwrap_or(LINEAR_TOLERANCE),
    };
    o.linear_solvers = match solver.as_str() {
        "direct" => vec![LinearChoice::Direct],
        "iterative" => vec![iterative],
        "both" => vec![LinearChoice::Direct, iterative],
        _ => {
            return Err(OptionError::BadValue {
                option: "--linear-solver".into(),
                value: solver,
            })
        }
    };
    if o.steps == 0 || o.steps_large == 0 || o.peer_steps == 0 || o.sizes.is_empty() {
        return Err(OptionError::Invalid(
            "--steps, --peer-steps ≥ 1 and at least one size".into(),
        ));
    }
    Ok(Mode::Table(o))
}

/// One generated mesh: its facts, the body file and the measurements on it.
struct SizeRow {
    h: f64,
    dofs: usize,
    tip: usize,
    reduce_s: f64,
    nnz_k: usize,
    nnz_ms: usize,
    runs: Vec<Run>,
    peer: Option<Value>,
}

/// One child run: formulation, linear solver, and the child's JSON (or a status record).
struct Run {
    formulation: String,
    solver: LinearChoice,
    v: Value,
}

fn run(o: &Opts) -> Result<(), String> {
    std::fs::create_dir_all(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let out = std::fs::canonicalize(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("this executable: {e}"))?;
    let mut rows = Vec::new();
    for (i, &h) in o.sizes.iter().enumerate() {
        let mesh_path = block_mesh(&o.python, &out, h)?;
        let mesh = flexbody_io::msh::read_msh(&mesh_path)
            .map_err(|e| format!("{}: {e}", mesh_path.display()))?;
        let tip = nearest_node(&mesh.nodes, TIP_POINT);
        let body = out.join(format!("full_h{h}.h5"));
        let reduce_s = make_body(&mesh_path, &body)?;
        let (nnz_k, nnz_ms) = fe_sizes(&body)?;
        let mut runs = Vec::new();
        let steps = if 3 * mesh.node_count() > LARGE_DOFS {
            o.steps_large
        } else {
            o.steps
        };
        for (f, &solver) in FORMULATIONS
            .iter()
            .flat_map(|f| o.linear_solvers.iter().map(move |s| (*f, s)))
        {
            eprintln!(
                "flexbody {f} ({} linear solver{}): {} DOFs, {} steps (child process)",
                solver.name(),
                solver
                    .tolerance()
                    .map_or(String::new(), |t| format!(", relative residual {t:e}")),
                3 * mesh.node_count(),
                steps
            );
            let json_path = out.join(format!("full_{f}{}_h{h}.json", solver.file_tag()));
            let _ = std::fs::remove_file(&json_path);
            let mut cmd = Command::new(&exe);
            cmd.arg("--measure")
                .arg(f)
                .arg(&body)
                .arg(tip.to_string())
                .arg(steps.to_string())
                .arg(&json_path)
                .args(solver.child_args());
            let v = run_limited(cmd, o.child_timeout, &json_path)?;
            if v["status"].is_null() {
                eprintln!(
                    "  {:.1} ms/step, {:.2} Newton its/step, {} factorisations",
                    1e3 * num(&v, "run_s") / steps as f64,
                    num(&v, "newton_iterations") / steps as f64,
                    v["factorizations"]
                );
            } else {
                eprintln!("  {}", status_text(&v));
            }
            runs.push(Run {
                formulation: f.to_string(),
                solver,
                v,
            });
        }
        let peer = if o.skip_peers || i > 0 {
            None
        } else {
            let json_path = out.join(format!("full_peer_h{h}.json"));
            eprintln!(
                "peer (Exudyn ObjectFFRF): {}, {} steps",
                mesh_path.display(),
                o.peer_steps
            );
            let mut cmd = Command::new(&o.python);
            cmd.current_dir(root())
                .arg(root().join("benches/peers/full_peers.py"))
                .arg("--mesh")
                .arg(&mesh_path)
                .args(["--tip", &tip.to_string()])
                .args(["--steps", &o.peer_steps.to_string()])
                .args(["--load", &TIP_LOAD[1].to_string()])
                .arg("--out")
                .arg(&json_path);
            Some(run_limited(cmd, o.peer_timeout, &json_path)?)
        };
        rows.push(SizeRow {
            h,
            dofs: 3 * mesh.node_count(),
            tip,
            reduce_s,
            nnz_k,
            nnz_ms,
            runs,
            peer,
        });
    }
    let table = render(o, &rows);
    let md = o.out.join("full.md");
    std::fs::write(&md, &table).map_err(|e| format!("{}: {e}", md.display()))?;
    print!("{table}");
    eprintln!("table written to {}", md.display());
    Ok(())
}

/// 0-based index of the node of `nodes` nearest to `at` (m).
fn nearest_node(nodes: &[[f64; 3]], at: [f64; 3]) -> usize {
    let d2 = |p: &[f64; 3]| (0..3).map(|i| (p[i] - at[i]).powi(2)).sum::<f64>();
    (0..nodes.len())
        .min_by(|&a, &b| d2(&nodes[a]).total_cmp(&d2(&nodes[b])))
        .unwrap_or(0)
}

/// `reduce MESH -o BODY --for acf,ffrf-full --interface left --material steel`; its wall time, s.
fn make_body(mesh: &Path, body: &Path) -> Result<f64, String> {
    eprintln!(
        "reducing {} → {} (--for acf,ffrf-full)",
        mesh.display(),
        body.display()
    );
    let steel = Material::preset("steel").map_err(|e| e.to_string())?;
    let mut req = ReduceRequest::new(mesh, body, 1, Materials::uniform(steel)); // modes: not computed for acf,full
    req.uses = vec![FormulationKind::Acf, FormulationKind::FfrfFull];
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    let t = Instant::now();
    reduce(&req, &Silent).map_err(|e| format!("reduce {}: {e}", mesh.display()))?;
    Ok(t.elapsed().as_secs_f64())
}

/// Stored non-zeros of K̄ (3n×3n) and of M_s (n×n) in the body file's `/fe`.
fn fe_sizes(body: &Path) -> Result<(usize, usize), String> {
    let reader = flexbody_io::body::BodyReader::open(body).map_err(|e| e.to_string())?;
    let fe = reader
        .fe()
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("{}: no /fe group", body.display()))?;
    Ok((fe.stiffness.indices.len(), fe.mass_scalar.indices.len()))
}

/// The bench scene for `formulation` on `body` with the tip node `tip`, `steps` steps, the
/// sparse block solved by `solver` (direct: no `[simulation.newton]` table, the default).
fn scene_text(
    formulation: &str,
    body: &Path,
    tip: usize,
    steps: usize,
    solver: LinearChoice,
) -> Result<String, String> {
    let body = body.to_str().filter(|s| !s.contains('\'')).ok_or_else(|| {
        format!(
            "body path {} is not representable as a TOML literal string",
            body.display()
        )
    })?;
    let newton = match solver {
        LinearChoice::Direct => String::new(),
        LinearChoice::Iterative { tolerance } => format!(
            "[simulation.newton]\nlinear_solver = \"iterative\"\nlinear_tolerance = {tolerance:e}\n\n"
        ),
    };
    Ok(format!(
        "[simulation]\nend_time = {end}\nstep = {STEP}\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n\n{newton}\
         [[body]]\nname = \"arm\"\nformulation = \"{formulation}\"\nfile = '{body}'\n\n\
         [[joint]]\nname = \"ball\"\nkind = \"spherical\"\nbetween = [\"ground\", \"arm:left\"]\n\n\
         [[force]]\nname = \"push\"\nkind = \"point\"\nat = \"arm#{tip}\"\n\
         value = [{}, {}, {}]\n\n\
         [[output]]\nname = \"tip\"\nat = \"arm#{tip}\"\nquantity = \"position\"\n",
        TIP_LOAD[0],
        TIP_LOAD[1],
        TIP_LOAD[2],
        end = steps as f64 * STEP,
    ))
}

/// The child's usage.
const MEASURE_USAGE: &str = "--measure FORMULATION BODY TIP STEPS JSON \
     [--linear-solver direct|iterative] [--linear-tolerance T]";

/// The child's optional trailing arguments: the linear solver (default direct) and the
/// relative residual of the iterative one (default [`LINEAR_TOLERANCE`]).
fn child_solver(args: &[String]) -> Result<LinearChoice, String> {
    let mut solver = "direct";
    let mut tolerance = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let val = it
            .next()
            .ok_or_else(|| format!("{a} needs a value; {MEASURE_USAGE}"))?;
        match a.as_str() {
            "--linear-solver" => solver = val,
            "--linear-tolerance" => {
                tolerance = Some(parse_tolerance(val).ok_or_else(|| {
                    format!("bad --linear-tolerance {val} (0 < T ≤ 0.1); {MEASURE_USAGE}")
                })?)
            }
            _ => return Err(format!("unknown argument {a}; {MEASURE_USAGE}")),
        }
    }
    match (solver, tolerance) {
        ("direct", None) => Ok(LinearChoice::Direct),
        ("direct", Some(_)) => {
            Err("--linear-tolerance only applies to --linear-solver iterative".into())
        }
        ("iterative", t) => Ok(LinearChoice::Iterative {
            tolerance: t.unwrap_or(LINEAR_TOLERANCE),
        }),
        (s, _) => Err(format!(
            "unknown linear solver {s}; use direct or iterative"
        )),
    }
}

/// Child: `--measure FORMULATION BODY TIP STEPS JSON [--linear-solver S] [--linear-tolerance T]`.
fn measure_child(args: &[String]) -> Result<(), String> {
    let [formulation, body, tip, steps, json_path, rest @ ..] = args else {
        return Err(MEASURE_USAGE.into());
    };
    let solver = child_solver(rest)?;
    let tip: usize = tip.parse().map_err(|_| format!("bad tip node {tip}"))?;
    let steps: usize = steps
        .parse()
        .map_err(|_| format!("bad step count {steps}"))?;
    let text = scene_text(formulation, Path::new(body), tip, steps, solver)?;
    let scene_path = Path::new(json_path).with_extension("toml");
    let scene = flexbody_io::scene::parse_scene(&text, &scene_path).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
    let build_s = t.elapsed().as_secs_f64();
    let sys = &built.system;
    let t = Instant::now();
    let (q0, v0) = sys.initial_state();
    let mut state = initial_accelerations_with(sys, 0.0, q0, v0, built.settings.linear_solver)
        .map_err(|e| e.to_string())?;
    let start_s = t.elapsed().as_secs_f64();
    let mut gen_alpha = GeneralizedAlpha::new(built.settings.clone(), sys, &state);
    let mut step_s = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        gen_alpha
            .step(sys, &mut state)
            .map_err(|e| format!("{formulation}: {e}"))?;
        step_s.push(t.elapsed().as_secs_f64());
    }
    let rss_run = peak_rss_mb();
    let tip_marker = built
        .outputs
        .iter()
        .find(|o| o.name == "tip")
        .map(|o| evaluate_output(sys, &o.source, &state))
        .unwrap_or_default();
    let pieces = time_pieces(sys, &state, gen_alpha.parameters(), solver)?;
    let s = gen_alpha.stats();
    let v = json!({
        "formulation": formulation,
        "linear_solver": solver.name(),
        "linear_tolerance": solver.tolerance(),
        "coordinates": sys.n_coordinates(),
        "constraints": sys.n_constraints(),
        "build_s": build_s,
        "start_s": start_s,
        "run_s": step_s.iter().sum::<f64>(),
        "first_step_s": step_s.first().copied().unwrap_or(f64::NAN),
        "median_step_s": median(&step_s),
        "step_s": step_s,
        "steps": steps,
        "accepted_substeps": s.steps,
        "newton_iterations": s.newton_iterations,
        "factorizations": s.factorizations,
        "rejected_steps": s.rejected_steps,
        "linear_predictors": s.linear_predictors,
        "cg_iterations": s.linear_iterations,
        "cg_unconverged": s.linear_unconverged,
        "peak_rss_mb": rss_run,
        "tip_end": tip_marker,
        "pieces": pieces,
    });
    std::fs::write(
        json_path,
        serde_json::to_string_pretty(&v).unwrap_or_default(),
    )
    .map_err(|e| format!("{json_path}: {e}"))
}

/// Seconds per call of `f`, the mean over `reps` calls after one warm-up call.
fn per_call(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t = Instant::now();
    for _ in 0..reps {
        f();
    }
    t.elapsed().as_secs_f64() / reps as f64
}

/// Median of `x` (NaN if empty).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Seconds of one call of `f` (for the expensive pieces: no warm-up, no repeat).
fn once(f: impl FnOnce()) -> f64 {
    let t = Instant::now();
    f();
    t.elapsed().as_secs_f64()
}

/// Times the pieces of one Newton iteration of generalized-α at `state` with the calls of the
/// sparse path: the residual (`dynamic_residual` + `constraints_into`), the iteration-matrix
/// triplets (`iteration_triplets` + constraint border), the compressed-column matrix, and for
/// `solver` = direct the numeric factorisation with the symbolic analysis reused, the symbolic
/// analysis, and a solve. The iterative solver (AMG + CG) is internal to the integrator, so for
/// it the setup and solve are left out (null).
fn time_pieces(
    sys: &System,
    state: &flexbody_runtime::integrator::State,
    (am, af, b, g): (f64, f64, f64, f64),
    solver: LinearChoice,
) -> Result<Value, String> {
    let (t, q, v, a) = (
        state.time,
        state.q.as_slice(),
        state.v.as_slice(),
        state.a.as_slice(),
    );
    let n = sys.n_coordinates();
    let bp = b * (1.0 - af) / (1.0 - am);
    let gp = g * (1.0 - af) / (1.0 - am);
    let coeffs = [1.0, gp * STEP, bp * STEP * STEP];
    let mut f = vec![0.0; n];
    let mut work = sys.constraint_work();
    let mut c = sys.constraint_set();
    let residual_s = per_call(10, || {
        sys.dynamic_residual(t, q, v, a, &mut f);
        sys.constraints_into(t, q, v, &mut work, &mut c);
    });
    let mut tr = Triplets::new();
    let triplets_s = once(|| {
        tr.clear();
        sys.iteration_triplets(t, q, v, coeffs, &mut tr);
    });
    // the sparse block the integrator factorises: every coordinate the bodies do not put in
    // the border (ffrf-full's frame coordinates), constraint rows left out
    let mut in_block = vec![true; n];
    for (i, b) in sys.bodies().iter().enumerate() {
        let o = sys.offset(i);
        match b.sparse() {
            Some(sp) => sp
                .dense_coordinates()
                .into_iter()
                .for_each(|k| in_block[o + k] = false),
            None => in_block[o..o + b.n_coordinates()]
                .iter_mut()
                .for_each(|x| *x = false),
        }
    }
    let mut index = vec![usize::MAX; n];
    let mut na = 0;
    for (k, &inside) in in_block.iter().enumerate() {
        if inside {
            index[k] = na;
            na += 1;
        }
    }
    // a body with a rotated block contributes its S₀ (what the integrator factorises), the
    // others their iteration matrix
    let mut own = Triplets::new();
    for (i, b) in sys.bodies().iter().enumerate() {
        let o = sys.offset(i);
        let r = o..o + b.n_coordinates();
        let block = b.sparse().and_then(|sp| sp.rotated_block());
        match block {
            Some(rb) if rb.rotation(&q[r.clone()], &v[r.clone()], coeffs).is_some() => {
                rb.s0(coeffs, o, &mut own)
            }
            _ => iteration_triplets(b.as_ref(), &q[r.clone()], &v[r], coeffs, o, &mut own),
        }
    }
    let entries: Vec<Triplet<usize, usize, f64>> = (0..own.len())
        .filter(|&e| in_block[own.rows[e]] && in_block[own.cols[e]])
        .map(|e| Triplet::new(index[own.rows[e]], index[own.cols[e]], own.vals[e]))
        .collect();
    let block = SparseColMat::<usize, f64>::try_new_from_triplets(na, na, &entries)
        .map_err(|e| format!("sparse block: {e:?}"))?;
    let transposed = block
        .as_ref()
        .transpose()
        .to_col_major()
        .map_err(|e| format!("{e:?}"))?;
    let scale = block.val().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let symmetric = block.symbolic().row_idx() == transposed.symbolic().row_idx()
        && block.symbolic().col_ptr() == transposed.symbolic().col_ptr()
        && block
            .val()
            .iter()
            .zip(transposed.val())
            .all(|(a, b)| (a - b).abs() <= 1e-13 * scale);
    if let LinearChoice::Iterative { .. } = solver {
        return Ok(json!({
            "block_dim": na,
            "nnz_block": block.compute_nnz(),
            "block_symmetric": symmetric,
            "triplets": tr.len(),
            "block_factor": "amg-cg",
            "nnz_l_block_cholesky": null,
            "residual_s": residual_s,
            "triplets_s": triplets_s,
            "symbolic_s": null,
            "numeric_s": null,
            "solve_s": null,
        }));
    }
    let mut rhs = vec![1.0; na];
    use faer::linalg::solvers::SolveCore;
    let (kind, symbolic_s, numeric_s, solve_s, nnz_l) = if symmetric {
        let ts = Instant::now();
        let sym = SymbolicLlt::try_new(block.symbolic(), faer::Side::Lower)
            .map_err(|e| format!("{e:?}"))?;
        let symbolic_s = ts.elapsed().as_secs_f64();
        let mut f = None;
        let numeric_s = once(|| {
            f = Llt::try_new_with_symbolic(sym.clone(), block.as_ref(), faer::Side::Lower).ok();
        });
        let f = f.ok_or("the sparse block is not positive definite")?;
        let solve_s = per_call(5, || {
            let x = MatMut::from_column_major_slice_mut(&mut rhs, na, 1);
            f.solve_in_place_with_conj(faer::Conj::No, x);
        });
        let nnz_l = faer::sparse::linalg::cholesky::factorize_symbolic_cholesky(
            block.symbolic(),
            faer::Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| format!("{e:?}"))?
        .len_val();
        ("cholesky", symbolic_s, numeric_s, solve_s, nnz_l as f64)
    } else {
        let ts = Instant::now();
        let sym = SymbolicLu::try_new(block.symbolic()).map_err(|e| format!("{e:?}"))?;
        let symbolic_s = ts.elapsed().as_secs_f64();
        let mut f = None;
        let numeric_s = once(|| {
            f = Lu::try_new_with_symbolic(sym.clone(), block.as_ref()).ok();
        });
        let f = f.ok_or("the sparse block is singular")?;
        let solve_s = per_call(5, || {
            let x = MatMut::from_column_major_slice_mut(&mut rhs, na, 1);
            f.solve_in_place_with_conj(faer::Conj::No, x);
        });
        ("lu", symbolic_s, numeric_s, solve_s, f64::NAN)
    };
    Ok(json!({
        "block_dim": na,
        "nnz_block": block.compute_nnz(),
        "block_symmetric": symmetric,
        "triplets": tr.len(),
        "block_factor": kind,
        "nnz_l_block_cholesky": nnz_l,
        "residual_s": residual_s,
        "triplets_s": triplets_s,
        "symbolic_s": symbolic_s,
        "numeric_s": numeric_s,
        "solve_s": solve_s,
    }))
}

/// "timeout (> N s)" or "error: …" of a status record.
fn status_text(v: &Value) -> String {
    match v["status"].as_str() {
        Some("timeout") => format!("timeout (> {:.0} s)", num(v, "timeout_s")),
        Some(s) => format!("{s}: {}", v["error"].as_str().unwrap_or("")),
        None => "–".into(),
    }
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or(f64::NAN)
}

/// `1e3 · v[key]` (seconds → ms) with `digits` decimals, or `–` when absent / not a number.
fn ms(v: &Value, key: &str, digits: usize) -> String {
    let x = num(v, key);
    if x.is_finite() {
        format!("{:.*}", digits, 1e3 * x)
    } else {
        "–".into()
    }
}

/// A JSON value as the table shows it: `–` for null.
fn cell(v: &Value) -> String {
    if v.is_null() {
        "–".into()
    } else {
        v.to_string()
    }
}

/// The solvers of the table header: the direct wording, and the iterative one if measured.
fn solver_text(o: &Opts) -> String {
    let mut t = "sparse block by supernodal Cholesky where symmetric, LU otherwise, symbolic \
                 analysis reused"
        .to_string();
    if let Some(tol) = o.linear_solvers.iter().find_map(|s| s.tolerance()) {
        t.push_str(&format!(
            "; rows with linear solver `iterative`: `linear_solver = \"iterative\"`, \
             AMG-preconditioned CG on the symmetric sparse block to the relative residual {tol:e}"
        ));
    }
    t
}

fn render(o: &Opts, rows: &[SizeRow]) -> String {
    let mut s = format!(
        "Scene: steel tet10 block 1.0×0.1×0.1 m (`scripts/gen-block.py --size H --order 2`), body file\n\
         `reduce --for acf,ffrf-full --interface left` (M_s and K̄ only), spherical joint ground–`arm:left`,\n\
         gravity −y, point load {TIP_LOAD:?} N at the node nearest {TIP_POINT:?} m, generalized-α\n\
         ρ∞ = 0.8, h = 1 ms, {steps} steps ({large} above {LARGE_DOFS} DOFs), Newton tolerance 1e-10, modified Newton (bordered solve:\n\
         {solvers}). Child process per row (peak RSS = its VmHWM after the steps): the calls of\n\
         `run::run` without output recording — `initial_accelerations` (consistent start, timed\n\
         alone) then `GeneralizedAlpha::step` timed per step; ms/step = mean over all steps (the\n\
         factorisations included), median step = a typical step without a factorisation.\n\
         Pieces: one call each at the final state, the same calls as the sparse path (mean of repeats).\n\n",
        steps = o.steps,
        large = o.steps_large,
        solvers = solver_text(o),
    );
    s.push_str(
        "| H [m] | DOFs | formulation | linear solver | coordinates + constraints | nnz K̄ | nnz sparse block | nnz L (AMD Cholesky of the block) | consistent start [s] | first step [ms] | median step [ms] | ms/step (mean) | ns/step per nnz(K̄) | Newton its/step | factorisations | peak RSS [MiB] |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        for Run {
            formulation: f,
            solver,
            v,
        } in &r.runs
        {
            let solver = solver.name();
            if !v["status"].is_null() {
                s.push_str(&format!(
                    "| {} | {} | {f} | {solver} | – | {} | – | – | – | – | – | {} | – | – | – | – |\n",
                    r.h,
                    r.dofs,
                    r.nnz_k,
                    status_text(v)
                ));
                continue;
            }
            let p = &v["pieces"];
            let ms = 1e3 * num(v, "run_s") / num(v, "steps");
            let cg = if solver == "iterative" {
                format!(
                    "; {:.1} CG its per Newton it, {} unconverged",
                    num(v, "cg_iterations") / num(v, "newton_iterations"),
                    v["cg_unconverged"]
                )
            } else {
                String::new()
            };
            s.push_str(&format!(
                "| {} | {} | {f} | {solver} | {} + {} | {} | {} | {} | {:.1} | {:.0} | {:.1} | {:.1} | {:.2} | {:.2} ({} rejected{cg}) | {} | {:.0} |\n",
                r.h,
                r.dofs,
                v["coordinates"],
                v["constraints"],
                r.nnz_k,
                p["nnz_block"],
                cell(&p["nnz_l_block_cholesky"]),
                num(v, "start_s"),
                1e3 * num(v, "first_step_s"),
                1e3 * num(v, "median_step_s"),
                ms,
                1e6 * ms / r.nnz_k as f64,
                num(v, "newton_iterations") / num(v, "steps"),
                v["rejected_steps"],
                v["factorizations"],
                num(v, "peak_rss_mb"),
            ));
        }
    }
    s.push_str(
        "\nWhere a step's time goes (one call each at the final state, ms): the residual of a Newton\n\
         iteration, the assembly of the iteration triplets, and the symbolic analysis, numeric\n\
         factorisation (setup) and one solve of the sparse block the bordered solve factorises\n\
         (– for the iterative solver: its AMG setup and CG solve are internal to the integrator\n\
         and not timed apart):\n\n\
         | H [m] | formulation | linear solver | residual | triplets | block factor | symbolic | numeric (setup) | solve |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        for run in r.runs.iter().filter(|run| run.v["status"].is_null()) {
            let p = &run.v["pieces"];
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                r.h,
                run.formulation,
                run.solver.name(),
                ms(p, "residual_s", 2),
                ms(p, "triplets_s", 1),
                p["block_factor"].as_str().unwrap_or("–"),
                ms(p, "symbolic_s", 0),
                ms(p, "numeric_s", 0),
                ms(p, "solve_s", 2),
            ));
        }
    }
    if rows.len() >= 2 {
        let (a, b) = (&rows[0], &rows[rows.len() - 1]);
        s.push_str(&format!(
            "\nScaling H = {} → {}: nnz(K̄) × {:.1}, DOFs × {:.1}",
            a.h,
            b.h,
            b.nnz_k as f64 / a.nnz_k as f64,
            b.dofs as f64 / a.dofs as f64
        ));
        for (i, ra) in a.runs.iter().enumerate() {
            if let Some(rb) = b
                .runs
                .get(i)
                .filter(|rb| rb.v["status"].is_null() && ra.v["status"].is_null())
            {
                let (va, vb) = (&ra.v, &rb.v);
                let ta = num(va, "run_s") / num(va, "steps");
                let tb = num(vb, "run_s") / num(vb, "steps");
                let la = num(&va["pieces"], "nnz_l_block_cholesky");
                let lb = num(&vb["pieces"], "nnz_l_block_cholesky");
                s.push_str(&format!(
                    "; {} ({}): time/step × {:.1}",
                    ra.formulation,
                    ra.solver.name(),
                    tb / ta
                ));
                if (lb / la).is_finite() {
                    s.push_str(&format!(", nnz(L) × {:.1}", lb / la));
                }
            }
        }
        s.push_str(".\n");
    }
    for r in rows {
        let Some(p) = &r.peer else { continue };
        s.push_str(&format!(
            "\nPeer on H = {} ({} DOFs, tip node {}): ",
            r.h, r.dofs, r.tip
        ));
        if let Some(st) = p["status"].as_str() {
            s.push_str(&format!(
                "Exudyn `ObjectFFRF`: {st} {}\n",
                p["error"].as_str().map_or_else(
                    || format!("(> {:.0} s)", p["timeout_s"].as_f64().unwrap_or(0.0)),
                    str::to_string
                )
            ));
            continue;
        }
        let peer_ms = 1e3 * num(p, "solve_s") / num(p, "steps");
        s.push_str(&format!(
            "Exudyn {} `ObjectFFRF` ({}): {} coordinates, {} steps, {:.1} ms/step, {:.2} Newton its/step, \
             {} Jacobians, build {:.1} s, peak RSS {:.0} MiB",
            p["exudyn_version"].as_str().unwrap_or("?"),
            p["solver"].as_str().unwrap_or("?"),
            p["coordinates"],
            p["steps"],
            peer_ms,
            num(p, "newton_iterations") / num(p, "steps"),
            p["jacobians"],
            num(p, "build_s"),
            num(p, "peak_rss_mb"),
        ));
        for run in &r.runs {
            let ours = 1e3 * num(&run.v, "run_s") / num(&run.v, "steps");
            s.push_str(&format!(
                "; Exudyn ÷ {} ({}) = {:.1}×",
                run.formulation,
                run.solver.name(),
                peer_ms / ours
            ));
        }
        s.push_str(".\n");
    }
    s.push_str(&format!(
        "\nReduce (assembly only, `--for acf,ffrf-full`): {}.\n",
        rows.iter()
            .map(|r| format!("H = {}: {:.1} s, nnz M_s {}", r.h, r.reduce_s, r.nnz_ms))
            .collect::<Vec<_>>()
            .join("; ")
    ));
    s
}
