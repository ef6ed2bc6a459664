//! The `reduce` command line: arguments, progress display, summary table.

pub mod args;
mod basis_report;
mod options;
mod progress;
pub mod report;
pub mod vtu;

use std::io::IsTerminal;

use crate::eigen::{EigenEngine, FactorPrecision};
use crate::external::DofOrder;
use crate::interface::{parse_spec, WeightRule};
use crate::lumping::Lumping;
use crate::material::{Material, MaterialError, Materials};
use crate::pipeline::{
    parse_uses, plan, reduce, BasisChoice, ExternalInput, FormulationKind, ReduceOutcome,
    ReduceRequest,
};
pub use args::Args;
use report::{human_bytes, peak_rss_bytes, Table};

/// Run `reduce` with parsed arguments; returns the summary text or a one-line error.
pub fn run(args: &Args) -> Result<String, String> {
    let mut req = request(args)?;
    if req.engine == EigenEngine::Slepc {
        // started before any work, so that missing libraries are reported at once
        let session = crate::eigen::slepc::session().map_err(|e| e.to_string())?;
        if session.rank() != 0 {
            // the other ranks share the eigen solves and leave files and output to rank 0
            req.write_files = false;
            req.export_matrices = None;
            let observer = progress::Progress::new(progress::Style::Quiet);
            reduce(&req, &observer).map_err(|e| e.to_string())?;
            return Ok(String::new());
        }
    }
    if let Some(t) = args.threads {
        // A second call (tests) keeps the first pool; that is fine.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let style = if args.quiet {
        progress::Style::Quiet
    } else if std::io::stderr().is_terminal() {
        progress::Style::Bars
    } else {
        progress::Style::Lines
    };
    let observer = progress::Progress::new(style);
    if let Some(dir) = &args.vtu {
        vtu::prepare_folder(dir).map_err(|e| e.to_string())?;
    }
    let outcome = reduce(&req, &observer).map_err(|e| e.to_string())?;
    let mut text = summary(&req, &outcome);
    if let Some(dir) = &args.vtu {
        let files = vtu::write_mode_shapes(&args.output, dir).map_err(|e| e.to_string())?;
        text.push_str(&format!(
            "mode shapes: {} and {} ({} modes)\n",
            files.all_modes.display(),
            files.series.display(),
            files.modes
        ));
    }
    Ok(text)
}

fn request(args: &Args) -> Result<ReduceRequest, String> {
    let refused = if args.mesh.is_some() {
        options::external_only(args)
    } else {
        options::mesh_only(args)
    };
    if !refused.is_empty() {
        return Err(refused.join("; "));
    }
    let materials = materials(args).map_err(|e| format!("material: {e}"))?;
    let length_scale = match args.length_unit.as_deref().unwrap_or("m") {
        "m" => 1.0,
        "cm" => 1e-2,
        "mm" => 1e-3,
        other => return Err(format!("--length-unit {other}: use m, cm or mm")),
    };
    if !(args.tol > 0.0 && args.tol < 1e-3) {
        return Err(format!(
            "--tol {}: give a relative residual between 0 and 1e-3",
            args.tol
        ));
    }
    let mut uses = parse_uses(&args.uses)?;
    let basis = match args.basis.as_str() {
        "cb" => BasisChoice::CraigBampton,
        "gcms" => {
            if !uses.contains(&FormulationKind::Gcms) {
                uses.push(FormulationKind::Gcms);
                uses.sort();
            }
            BasisChoice::Free
        }
        _ => BasisChoice::Free,
    };
    let interfaces = args
        .interfaces
        .iter()
        .map(|s| parse_spec(s).map_err(|e| format!("--interface: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    let weight_rule = match args.weight_rule.as_deref() {
        None => None,
        Some(name) => Some(WeightRule::from_cli(name).ok_or_else(|| {
            format!("--weight-rule {name}: use subcell, consistent, corner or equal")
        })?),
    };
    let dof_order = match args.dof_order.as_deref() {
        None => None,
        Some("interleaved") => Some(DofOrder::Interleaved),
        Some("blocked") => Some(DofOrder::Blocked),
        Some(other) => return Err(format!("--dof-order {other}: use interleaved or blocked")),
    };
    let (source, external) = match (&args.mesh, &args.mass, &args.stiffness, &args.nodes) {
        (Some(mesh), None, None, None) => (mesh.clone(), None),
        (None, Some(m), Some(k), Some(n)) => (
            n.clone(),
            Some(ExternalInput {
                mass: m.clone(),
                stiffness: k.clone(),
                nodes: n.clone(),
                node_sets: args.node_sets.clone(),
                dof_order,
            }),
        ),
        _ => return Err("give a mesh, or all of --mass, --stiffness and --nodes".into()),
    };
    let mut req = ReduceRequest::new(source, &args.output, args.modes, materials);
    req.external = external;
    req.added_masses = args.added_masses.clone();
    req.export_matrices = args.export_matrices.clone();
    req.fix = args.fix.clone();
    req.length_scale = length_scale;
    req.tol = args.tol;
    req.threads = args.threads.unwrap_or(0);
    req.engine = match args.engine.as_str() {
        "builtin" => EigenEngine::BuiltIn,
        "slepc" => EigenEngine::Slepc,
        other => return Err(format!("--engine {other}: use builtin or slepc")),
    };
    req.basis = basis;
    req.interfaces = interfaces;
    req.weight_rule = weight_rule;
    req.keep_all_static = args.keep_all_static;
    req.static_modes = args.static_modes.clone();
    req.stress_modes = args.stress_modes;
    req.geometric_stiffness = args.geometric_stiffness;
    req.uses = uses;
    req.lumping =
        match args.lumping.as_deref() {
            None => None,
            Some(name) => Some(Lumping::parse(name).ok_or_else(|| {
                format!("--lumping: unknown rule '{name}'; choose hrz or row-sum")
            })?),
        };
    req.factor_precision = factor_precision(args, &req)?;
    Ok(req)
}

/// `--factor-precision`, refused where no built-in sparse factor would use it.
fn factor_precision(args: &Args, req: &ReduceRequest) -> Result<FactorPrecision, String> {
    let Some(name) = args.factor_precision.as_deref() else {
        return Ok(FactorPrecision::Double);
    };
    let precision = FactorPrecision::parse(name)
        .ok_or_else(|| format!("--factor-precision {name}: use double or single"))?;
    if precision != FactorPrecision::Double && req.engine == EigenEngine::Slepc {
        return Err(format!("--factor-precision {name} sets the factor of the built-in eigen solve; --engine slepc factorises with MUMPS in double precision: drop one of them"));
    }
    if !plan(req).map_err(|e| e.to_string())?.modes {
        return Err(format!("--factor-precision {name} sets the factor of the eigen solve, but --for {} needs no mode basis: drop --factor-precision", args.uses));
    }
    Ok(precision)
}

fn materials(args: &Args) -> Result<Materials, String> {
    let mut base =
        Material::preset(args.material.as_deref().unwrap_or("steel")).map_err(|e| e.to_string())?;
    if let Some(e) = args.youngs_modulus {
        base.youngs_modulus = e;
    }
    if let Some(nu) = args.poisson_ratio {
        base.poisson_ratio = nu;
    }
    if let Some(rho) = args.density {
        base.density = rho;
    }
    let mut mats = Materials::uniform(base);
    for spec in &args.region_materials {
        let (region, value) = spec.split_once('=').ok_or_else(|| {
            format!("--region-material '{spec}': write REGION=PRESET or REGION=E,NU,RHO")
        })?;
        mats = mats.with_region(
            region.trim(),
            region_material(value.trim())
                .map_err(|e| format!("--region-material '{spec}': {e}"))?,
        );
    }
    mats.validate().map_err(|(region, e)| match region {
        Some(r) => format!("region '{r}': {e}"),
        None => e.to_string(),
    })?;
    Ok(mats)
}

fn region_material(value: &str) -> Result<Material, String> {
    let parts: Vec<&str> = value.split(',').map(str::trim).collect();
    if parts.len() == 3 {
        let num = |s: &str, what: &str| {
            s.parse::<f64>()
                .map_err(|_| format!("{what} '{s}' is not a number"))
        };
        return Ok(Material {
            youngs_modulus: num(parts[0], "E")?,
            poisson_ratio: num(parts[1], "nu")?,
            density: num(parts[2], "rho")?,
        });
    }
    Material::preset(value).map_err(|e: MaterialError| e.to_string())
}

/// A number in the summary's extents: six significant digits, trailing zeros dropped (m).
fn short_coordinate(v: f64) -> String {
    let t = format!("{:.6}", v);
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".to_string()
    } else {
        t.to_string()
    }
}

/// The extent of points per axis for the summary (e.g. the mesh's bounding box
/// `x 0…1, y 0…0.1, z 0…0.1`): `x = a` where the points share a coordinate (within 1e-9 of
/// the diagonal), else `x a…b` (m). `None` for no point.
fn extent_of(points: impl Iterator<Item = [f64; 3]>) -> Option<String> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    if !lo[0].is_finite() {
        return None;
    }
    let diag = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt();
    let axes = ["x", "y", "z"];
    Some(
        (0..3)
            .map(|a| {
                if hi[a] - lo[a] <= 1e-9 * diag.max(f64::MIN_POSITIVE) {
                    format!("{} = {}", axes[a], short_coordinate(lo[a]))
                } else {
                    format!(
                        "{} {}…{}",
                        axes[a],
                        short_coordinate(lo[a]),
                        short_coordinate(hi[a])
                    )
                }
            })
            .collect::<Vec<_>>()
            .join(", "),
    )
}

/// A node set for the summary: its name, node count and extent, e.g.
/// `left (66 nodes: x = 0, y 0…0.1, z 0…0.1)`; an index outside the mesh is left out of the
/// extent (the set's checks report it).
fn node_set_text(name: &str, set: &[u32], nodes: &[[f64; 3]]) -> String {
    let points = set.iter().filter_map(|&i| nodes.get(i as usize).copied());
    match extent_of(points) {
        Some(e) => format!("{name} ({} nodes: {e})", set.len()),
        None => format!("{name} ({} nodes)", set.len()),
    }
}

fn summary(req: &ReduceRequest, out: &ReduceOutcome) -> String {
    let mut t = Table::default();
    let mesh = &out.mesh;
    if out.inputs.is_empty() {
        t.row("mesh", req.mesh_path.display().to_string());
    }
    for (role, what) in &out.inputs {
        t.row(role.clone(), what.clone());
    }
    t.row(
        "nodes / DOFs",
        format!("{} / {}", mesh.node_count(), 3 * mesh.node_count()),
    );
    let mut by_kind: Vec<(String, usize)> = Vec::new();
    for b in &mesh.volumes {
        match by_kind.iter_mut().find(|(k, _)| k == b.kind.name()) {
            Some((_, c)) => *c += b.len(),
            None => by_kind.push((b.kind.name().to_string(), b.len())),
        }
    }
    let kinds: Vec<String> = by_kind.iter().map(|(k, c)| format!("{c} {k}")).collect();
    t.row("elements", kinds.join(", "));
    t.row("regions", mesh.region_names().join(", "));
    if out.inputs.is_empty() {
        t.row("material", material_text(&req.materials));
    }
    if let Some(b) = extent_of(mesh.nodes.iter().copied()) {
        t.row("bounding box [m]", b);
    }
    if mesh.node_sets.is_empty() {
        t.row("node sets", "none");
    }
    for (i, (name, set)) in mesh.node_sets.iter().enumerate() {
        t.row(
            if i == 0 { "node sets" } else { "" },
            node_set_text(name, set, &mesh.nodes),
        );
    }
    for (i, note) in out.notes.iter().enumerate() {
        t.row(if i == 0 { "notes" } else { "" }, note.clone());
    }
    if out.volume.is_finite() {
        t.row(
            "volume / mass",
            format!("{:.6e} m³ / {:.6e} kg", out.volume, out.mass),
        );
    } else {
        t.row("mass", format!("{:.6e} kg (external matrices)", out.mass));
    }
    if let Some(c) = &out.checks {
        t.row(
            "matrix checks",
            format!(
                "asymmetry M {:.1e} K {:.1e}, ‖M̄ − M_s⊗I₃‖ {:.1e}, ‖K̄R‖ {:.1e} (relative)",
                c.mass_asymmetry, c.stiffness_asymmetry, c.kronecker_defect, c.rigid_residual
            ),
        );
    }
    for a in &out.added_masses {
        t.row(
            "added mass",
            format!("{} kg at {} ({} nodes)", a.mass, a.target, a.nodes.len()),
        );
    }
    t.row("stiffness non-zeros", out.stiffness_nnz.to_string());
    t.row(
        "for",
        out.plan
            .uses
            .iter()
            .map(|u| u.name())
            .collect::<Vec<_>>()
            .join(", "),
    );
    for (i, rule) in out.interfaces.iter().zip(&out.weight_rules) {
        t.row(
            format!("interface {}", i.name),
            format!(
                "{}, {} nodes, {rule} weights, area {:.4e} m², reference point ({:.4}, {:.4}, {:.4}) m",
                i.kind.name(),
                i.nodes.len(),
                i.area,
                i.reference_point[0],
                i.reference_point[1],
                i.reference_point[2]
            ),
        );
    }
    match &out.basis {
        None => t.row("modes", "none (not needed for these formulations)"),
        Some(b) => {
            basis_report::basis_rows(&mut t, req, b);
            if let Some(d) = out.orthonormality_defect {
                t.row("orthonormality", format!("{d:.2e}  (max |ΨᵀM̄Ψ − I|)"));
            }
            if let Some(engine) = b.stats.as_ref().and_then(|s| s.engine.as_ref()) {
                let s = b.stats.as_ref().expect("engine implies stats");
                t.row(
                    "eigen solver",
                    format!("{engine}; shift {:.3e}, {} restarts", s.shift, s.restarts),
                );
            } else if let Some(s) = &b.stats {
                t.row(
                    "eigen solver",
                    format!(
                        "shift {:.3e}, factor nnz {}{}, {} restarts, {} operator columns",
                        s.shift,
                        s.factor_nnz,
                        factor_text(s),
                        s.restarts,
                        s.operator_columns
                    ),
                );
            }
            basis_report::column_rows(&mut t, b);
        }
    }
    if let Some(inv) = &out.ffrf {
        let c = inv.centre_of_mass();
        t.row(
            "FFRF invariants",
            format!(
                "mass {:.6e} kg, COM ({:.4e}, {:.4e}, {:.4e}) m",
                inv.mass, c[0], c[1], c[2]
            ),
        );
    }
    if let Some(l) = &out.ffrf_lumped {
        lumped_rows(&mut t, l);
    }
    if let Some(g) = &out.gcms {
        t.row(
            "GCMS fields",
            format!(
                "{} kept ({} removed), cond(SᵀM_sS) {:.3e} (before removal {:.3e})",
                g.fields.ncols(),
                g.removed_fields,
                g.cond_after,
                g.cond_before
            ),
        );
    }
    basis_report::derived_rows(&mut t, out);
    for (name, d) in &out.phases {
        t.row(format!("time: {name}"), format!("{:.3} s", d.as_secs_f64()));
    }
    if let Some(b) = peak_rss_bytes() {
        t.row("peak memory", human_bytes(b));
    }
    t.row(
        "body file",
        format!("{} ({})", req.output.display(), human_bytes(out.file_size)),
    );
    let width = out
        .group_sizes
        .iter()
        .map(|(g, _)| g.chars().count())
        .fold(18, usize::max);
    for (group, bytes) in &out.group_sizes {
        t.row("", format!("{group:<width$} {}", human_bytes(*bytes)));
    }
    format!("reduce: done\n{}", t.render())
}

/// The factor precision used and, for a single-precision factor, its refinement solves.
fn factor_text(s: &crate::eigen::EigenStats) -> String {
    match s.factor_precision {
        Some(FactorPrecision::SingleRefined) => format!(
            " (single precision, {} refinement solves)",
            s.refinement_solves
        ),
        Some(FactorPrecision::Double) => " (double precision)".to_string(),
        None => String::new(),
    }
}

/// The summary's material row: E, ν, ρ of the default material and of each region override
/// (the mesh file's own material data is never read: `--material`, `-E/--nu/--rho`,
/// `--region-material` set it).
/// Summary rows of the `ffrf-lumped` invariants: rule, mass properties, nodal mass range and
/// how far the lumped modal mass is from the identity.
fn lumped_rows(t: &mut Table, l: &crate::pipeline::LumpedFfrf) {
    let inv = &l.invariants;
    let c = inv.centre_of_mass();
    let (lo, hi) = l
        .masses
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &m| {
            (lo.min(m), hi.max(m))
        });
    t.row(
        "lumped FFRF invariants",
        format!(
            "{}: mass {:.6e} kg, COM ({:.4e}, {:.4e}, {:.4e}) m, nodal masses {lo:.4e} … {hi:.4e} kg",
            l.lumping.name(),
            inv.mass,
            c[0],
            c[1],
            c[2]
        ),
    );
    t.row(
        "lumped modal mass",
        format!(
            "{:.2e}  (max |ΨᵀM_LΨ − I|: the modes are M̄-orthonormal; ffrf-lumped uses ΨᵀM_LΨ as stored)",
            crate::reduced::identity_defect(inv.mass_psi_psi.as_ref())
        ),
    );
}

fn material_text(m: &Materials) -> String {
    let one = |x: &Material| {
        format!(
            "E = {:e} Pa, ν = {}, ρ = {} kg/m³",
            x.youngs_modulus, x.poisson_ratio, x.density
        )
    };
    let mut text = one(&m.default);
    if let Some((name, _)) = crate::material::PRESETS
        .iter()
        .find(|(_, p)| *p == m.default)
    {
        text.push_str(&format!(" ({name})"));
    }
    for (region, x) in &m.per_region {
        text.push_str(&format!("; region {region}: {}", one(x)));
    }
    text
}

#[cfg(test)]
mod summary_tests {
    use super::{extent_of, node_set_text};

    #[test]
    fn extents_name_flat_axes_and_ranges_in_metres() {
        let nodes = [
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [1.0, 0.0, 0.1],
            [0.5, -0.0, 0.05],
        ];
        assert_eq!(
            extent_of(nodes.iter().copied()).unwrap(),
            "x 0…1, y 0…0.1, z 0…0.1"
        );
        // a face: the flat axis as `x = 1`; an index outside the mesh is left out
        assert_eq!(
            node_set_text("right", &[1, 2, 99], &nodes),
            "right (3 nodes: x = 1, y 0…0.1, z 0…0.1)"
        );
        assert_eq!(node_set_text("none", &[], &nodes), "none (0 nodes)");
        assert!(extent_of(std::iter::empty()).is_none());
    }
}
