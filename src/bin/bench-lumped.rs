//! `bench-lumped`: the error the conventional lumped-mass FFRF (`ffrf-lumped`,
//! docs/theory.md §7) introduces against the exact nodal-based invariants (`ffrf`,
//! docs/theory.md §6.2), per element type and
//! lumping rule, on the tet10, hex20 and hex8 versions of the bundled block. Writes a Markdown
//! table (BENCHMARKS.md, "Conventional FFRF with lumped-mass invariants").
//!
//! ```text
//! cargo run --release --bin bench-lumped -- [--out DIR] [--modes 16] [--end 1.0]
//! ```
//!
//! Per mesh: one Craig–Bampton body (interface `left`, `--modes` fixed-interface modes) with
//! both invariant sets, `reduce --for ffrf,ffrf-lumped`; the invariant differences of the
//! lumped set against the consistent one; then the bundled pendulum swing (hinge at `left`,
//! released horizontally under gravity) run with `ffrf` and with `ffrf-lumped` on that file:
//! the largest tip position difference relative to the tip's range of motion, and the largest
//! difference of the elastic tip deflection (body axes) relative to its largest value. Rules
//! that `reduce` refuses (row-sum with non-positive nodal masses) get their invariant errors
//! computed from the same masses anyway, and no run.

use std::path::{Path, PathBuf};

use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;
use flexbody::bench::{self, root, Args, OptionError};
use flexbody_io::body::{read_body, BodyFile, FfrfInvariantsData};
use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::lumping::{lumped_invariants, row_sum_masses, Lumping};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{
    invariants_data, reduce, BasisChoice, FormulationKind, ReduceRequest, Silent,
};

struct Opts {
    out: PathBuf,
    modes: usize,
    end: f64,
}

const USAGE: &str = "usage: bench-lumped [--out DIR] [--modes N] [--end SECONDS]";

fn parse(args: &mut Args) -> Result<Opts, OptionError> {
    let mut o = Opts {
        out: root().join("bench-out"),
        modes: 16,
        end: 1.0,
    };
    while let Some(a) = args.next_arg() {
        match a.as_str() {
            "--out" => o.out = PathBuf::from(args.value(&a)?),
            "--modes" => o.modes = args.parsed(&a)?,
            "--end" => o.end = args.parsed(&a)?,
            _ => return Err(OptionError::Unknown(a)),
        }
    }
    Ok(o)
}

/// Relative differences of the lumped invariants against the consistent ones.
struct InvariantErrors {
    /// |Δ mass| / mass.
    mass: f64,
    /// |Δ first moment| / |first moment|.
    first_moment: f64,
    /// max |Δ Θ_com| / max |Θ_com| (inertia about the centre of mass).
    inertia: f64,
    /// max |Ψᵀ M_L Ψ − I| (the consistent modal mass is I).
    modal_mass: f64,
    /// ‖Δ M_ΦtΨ‖ / ‖M_ΦtΨ‖.
    phit_psi: f64,
    /// ‖Δ x̄–Ψ Grams‖ / ‖x̄–Ψ Grams‖ (M_x~Ψ, M_x~Ψ~ come from them).
    x_psi: f64,
    /// ‖Δ S_ab‖ / ‖S_ab‖ over the blocks a ≠ b (M_Ψ~Ψ, M_Ψ~Ψ~ come from them).
    psi_psi_cross: f64,
}

fn norm(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

fn rel_norm(a: &[f64], b: &[f64]) -> f64 {
    norm(a.iter().zip(b).map(|(x, y)| x - y)) / norm(b.iter().copied())
}

fn inertia_about_com(inv: &FfrfInvariantsData) -> [f64; 9] {
    let chi: Vec<f64> = inv.first_moment.iter().map(|s| s / inv.mass).collect();
    let c2: f64 = chi.iter().map(|x| x * x).sum();
    std::array::from_fn(|ab| {
        let (a, b) = (ab / 3, ab % 3);
        let shift = if a == b { c2 } else { 0.0 } - chi[a] * chi[b];
        inv.inertia[ab] - inv.mass * shift
    })
}

/// Entry (0, 0) of the modal mass Σ_a S_aa: ψ₁ᵀ M ψ₁.
fn modal_mass_00(inv: &FfrfInvariantsData) -> f64 {
    let m = inv.m;
    (0..3).map(|a| inv.psi_psi[4 * a * m * m]).sum()
}

fn errors(lumped: &FfrfInvariantsData, exact: &FfrfInvariantsData) -> InvariantErrors {
    let m = exact.m;
    let (tl, te) = (inertia_about_com(lumped), inertia_about_com(exact));
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0_f64, |s, x| s.max(x.abs()));
    let modal = max(&mut (0..m * m).map(|kl| {
        let s: f64 = (0..3).map(|a| lumped.psi_psi[4 * a * m * m + kl]).sum();
        s - if kl / m == kl % m { 1.0 } else { 0.0 }
    }));
    let cross = |inv: &FfrfInvariantsData| -> Vec<f64> {
        (0..9)
            .filter(|ab| ab % 4 != 0)
            .flat_map(|ab| inv.psi_psi[ab * m * m..(ab + 1) * m * m].to_vec())
            .collect()
    };
    InvariantErrors {
        mass: (lumped.mass - exact.mass).abs() / exact.mass,
        first_moment: rel_norm(&lumped.first_moment, &exact.first_moment),
        inertia: max(&mut tl.iter().zip(&te).map(|(a, b)| a - b)) / max(&mut te.iter().copied()),
        modal_mass: modal,
        phit_psi: rel_norm(&lumped.phit_psi, &exact.phit_psi),
        x_psi: rel_norm(&lumped.x_psi, &exact.x_psi),
        psi_psi_cross: rel_norm(&cross(lumped), &cross(exact)),
    }
}

/// Why a row has no motion figures.
enum Refusal {
    /// `reduce` refused the rule (its message).
    Reduce(String),
    /// A run failed (its message).
    Run(String),
}

/// One table row.
struct Row {
    mesh: String,
    rule: Lumping,
    nodes: usize,
    min_mass: f64,
    non_positive: usize,
    inv: InvariantErrors,
    /// First frequency of the basis (consistent) \[Hz\].
    f1: f64,
    /// Rayleigh estimate of the lumped model's first frequency, relative change:
    /// (ψ₁ᵀ M_L ψ₁)^(−1/2) − 1 (ψ₁ᵀ M̄ ψ₁ = 1).
    f1_shift: f64,
    /// (tip position error / range, deflection error / max deflection), or why not run.
    motion: Result<(f64, f64), Refusal>,
}

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").expect("steel preset"))
}

fn reduce_body(mesh: &Path, out: &Path, modes: usize, rule: Lumping) -> Result<(), String> {
    let mut req = ReduceRequest::new(mesh, out, modes, steel());
    req.basis = BasisChoice::CraigBampton;
    req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::FfrfLumped,
        FormulationKind::FfrfFull,
    ];
    req.lumping = Some(rule);
    reduce(&req, &Silent).map(|_| ()).map_err(|e| e.to_string())
}

/// The lumped invariants of `masses` for the basis of `body` (reduce's own code path, used for
/// the rules `reduce` refuses).
fn invariants_of(body: &BodyFile, masses: &[f64]) -> FfrfInvariantsData {
    let modes = body.modes.as_ref().unwrap();
    let psi = Mat::from_fn(modes.n_dofs, modes.n_modes, |i, j| modes.at(i, j));
    invariants_data(&lumped_invariants(masses, &body.mesh.nodes, psi.as_ref()))
}

fn row_sums(body: &BodyFile) -> Vec<f64> {
    let m = &body.fe.as_ref().unwrap().mass_scalar;
    let t: Vec<Triplet<usize, usize, f64>> = (0..m.nrows)
        .flat_map(|r| (m.indptr[r]..m.indptr[r + 1]).map(move |p| (r, p)))
        .map(|(r, p)| Triplet::new(r, m.indices[p], m.data[p]))
        .collect();
    let s = SparseColMat::try_new_from_triplets(m.nrows, m.ncols, &t).expect("CSR of the file");
    row_sum_masses(&s)
}

/// The pendulum swing with `formulation`: (tip positions, tip deflections), 3 per output row.
fn swing(
    dir: &Path,
    file: &Path,
    formulation: &str,
    modes: usize,
    end: f64,
    tip: usize,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let text = format!(
        "[simulation]\nend_time = {end}\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\
         rho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]\n\n[[body]]\nname = \"arm\"\n\
         formulation = \"{formulation}\"\nfile = {file:?}\nmodes = {modes}\n\n[[joint]]\n\
         name = \"hinge\"\nkind = \"revolute\"\nbetween = [\"ground\", \"arm:left\"]\n\
         axis = [0.0, 0.0, 1.0]\n\n[[output]]\nname = \"tip\"\nat = \"arm#{tip}\"\n\
         quantity = \"position\"\n\n[[output]]\nname = \"deflection\"\nat = \"arm#{tip}\"\n\
         quantity = \"displacement_local\"\n",
        file = file.display().to_string()
    );
    let path = dir.join(format!("{formulation}.toml"));
    std::fs::write(&path, text).map_err(|e| e.to_string())?;
    let scene = flexbody_io::scene::load_scene(&path).map_err(|e| e.to_string())?;
    let built = flexbody_runtime::scene::build(&scene).map_err(|e| e.to_string())?;
    let r = flexbody_runtime::run::run(&built, "bench", &mut |_| {}).map_err(|e| e.to_string())?;
    let mut out = r.recorder.outputs().map(|(_, v)| v.to_vec());
    let tip = out.next().ok_or("no tip output")?;
    let deflection = out.next().ok_or("no deflection output")?;
    Ok((tip, deflection))
}

fn max_distance(a: &[f64], b: &[f64]) -> f64 {
    a.chunks_exact(3)
        .zip(b.chunks_exact(3))
        .map(|(p, q)| norm((0..3).map(|d| p[d] - q[d])))
        .fold(0.0, f64::max)
}

/// The mesh node nearest to the middle of the free end (1, 0.05, 0.05) m.
fn tip_node(body: &BodyFile) -> usize {
    let d = |p: &[f64; 3]| norm([p[0] - 1.0, p[1] - 0.05, p[2] - 0.05].into_iter());
    (0..body.mesh.nodes.len())
        .min_by(|&a, &b| d(&body.mesh.nodes[a]).total_cmp(&d(&body.mesh.nodes[b])))
        .unwrap_or(0)
}

fn motion(dir: &Path, file: &Path, o: &Opts, tip: usize) -> Result<(f64, f64), Refusal> {
    run_pair(dir, file, o, tip).map_err(Refusal::Run)
}

fn run_pair(dir: &Path, file: &Path, o: &Opts, tip: usize) -> Result<(f64, f64), String> {
    let (tip_c, def_c) = swing(dir, file, "ffrf", o.modes, o.end, tip)?;
    let (tip_l, def_l) = swing(dir, file, "ffrf-lumped", o.modes, o.end, tip)?;
    let start = [tip_c[0], tip_c[1], tip_c[2]].repeat(tip_c.len() / 3);
    let range = max_distance(&tip_c, &start);
    let zero = vec![0.0; def_c.len()];
    let deflection = max_distance(&def_c, &zero);
    Ok((
        max_distance(&tip_l, &tip_c) / range,
        max_distance(&def_l, &def_c) / deflection,
    ))
}

fn measure(o: &Opts, mesh: &str) -> Result<Vec<Row>, String> {
    let path = root().join("data/meshes").join(mesh);
    let dir = o.out.join("lumped");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let hrz_file = dir.join(format!("{mesh}.hrz.h5"));
    reduce_body(&path, &hrz_file, o.modes, Lumping::Hrz)?;
    let body = read_body(&hrz_file).map_err(|e| e.to_string())?;
    let exact = body.ffrf_invariants.clone().unwrap();
    let tip = tip_node(&body);
    let f1 = body.modes.as_ref().unwrap().frequencies_hz[0];
    for rule in [Lumping::Hrz, Lumping::RowSum] {
        eprintln!("bench-lumped: {mesh} {}", rule.name());
        let (masses, inv, motion) = match rule {
            Lumping::Hrz => {
                let l = body.ffrf_lumped.clone().unwrap();
                (
                    l.nodal_masses,
                    l.invariants,
                    motion(&dir, &hrz_file, o, tip),
                )
            }
            Lumping::RowSum => {
                let masses = row_sums(&body);
                let inv = invariants_of(&body, &masses);
                let file = dir.join(format!("{mesh}.row-sum.h5"));
                let motion = match reduce_body(&path, &file, o.modes, rule) {
                    Ok(()) => motion(&dir, &file, o, tip),
                    Err(e) => Err(Refusal::Reduce(e)),
                };
                (masses, inv, motion)
            }
        };
        rows.push(Row {
            mesh: mesh.to_string(),
            rule,
            nodes: masses.len(),
            min_mass: masses.iter().copied().fold(f64::INFINITY, f64::min),
            non_positive: masses.iter().filter(|&&m| m <= 0.0).count(),
            f1_shift: 1.0 / modal_mass_00(&inv).sqrt() - 1.0,
            f1,
            inv: errors(&inv, &exact),
            motion,
        });
    }
    Ok(rows)
}

fn table(rows: &[Row], o: &Opts) -> String {
    let mut t = format!(
        "Craig–Bampton body on `left`, {} fixed-interface modes, steel; errors of the lumped invariants \
         against the consistent ones (relative; modal mass: max |ΨᵀM_LΨ − I|), and of the {} s pendulum \
         swing run as `ffrf-lumped` against `ffrf` on the same file and modes (tip position: max |Δr| / \
         range of motion; deflection: max |Δu| / max |u| of the elastic tip displacement in body axes).\n\n\
         | mesh | lumping | nodes | min mᵢ [kg] | mᵢ ≤ 0 | mass | first moment | Θ about COM | modal mass | M_ΦtΨ | x̄–Ψ Grams | S_ab, a≠b | f₁ shift | tip position | tip deflection |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        o.modes, o.end
    );
    for r in rows {
        let e = &r.inv;
        let (pos, def) = match &r.motion {
            Ok((p, d)) => (format!("{p:.2e}"), format!("{d:.2e}")),
            Err(Refusal::Reduce(_)) => ("refused by reduce".to_string(), "–".to_string()),
            Err(Refusal::Run(_)) => ("run failed".to_string(), "–".to_string()),
        };
        t.push_str(&format!(
            "| {} | {} | {} | {:.3e} | {} | {:.1e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:+.2e} (f₁ = {:.2} Hz) | {pos} | {def} |\n",
            r.mesh, r.rule.name(), r.nodes, r.min_mass, r.non_positive, e.mass, e.first_moment,
            e.inertia, e.modal_mass, e.phit_psi, e.x_psi, e.psi_psi_cross, r.f1_shift, r.f1
        ));
    }
    for r in rows {
        if let Err(Refusal::Reduce(why) | Refusal::Run(why)) = &r.motion {
            t.push_str(&format!("\n{} {}: {why}\n", r.mesh, r.rule.name()));
        }
    }
    t
}

fn main() {
    bench::main("bench-lumped", USAGE, parse, |o| run(&o));
}

/// Measures the three meshes, writes the table to `OUT/lumped.md` and prints it.
fn run(o: &Opts) -> Result<(), String> {
    let mut rows = Vec::new();
    for mesh in ["block_tet10.msh", "block_hex20.msh", "block_hex8.msh"] {
        rows.extend(measure(o, mesh).map_err(|e| format!("{mesh}: {e}"))?);
    }
    let text = table(&rows, o);
    let path = o.out.join("lumped.md");
    std::fs::write(&path, &text).map_err(|e| format!("{}: {e}", path.display()))?;
    println!("{text}");
    eprintln!("bench-lumped: table in {}", path.display());
    Ok(())
}
