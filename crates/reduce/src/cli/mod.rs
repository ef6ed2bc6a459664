//! The `reduce` command line: arguments, progress display, summary table.

pub mod args;
mod progress;
pub mod report;

use std::io::IsTerminal;

use crate::material::{Material, MaterialError, Materials};
use crate::pipeline::{reduce, ReduceOutcome, ReduceRequest};
pub use args::Args;
use report::{frequency_list, human_bytes, peak_rss_bytes, Table};

/// Run `reduce` with parsed arguments; returns the summary text or a one-line error.
pub fn run(args: &Args) -> Result<String, String> {
    let req = request(args)?;
    if let Some(t) = args.threads {
        // A second call (tests) keeps the first pool; that is fine.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global();
    }
    let show = !args.quiet && std::io::stderr().is_terminal();
    let observer = progress::Bars::new(show);
    let outcome = reduce(&req, &observer).map_err(|e| e.to_string())?;
    Ok(summary(&req, &outcome))
}

fn request(args: &Args) -> Result<ReduceRequest, String> {
    let materials = materials(args).map_err(|e| format!("material: {e}"))?;
    if args.modes == 0 {
        return Err("--modes must be at least 1".into());
    }
    let length_scale = match args.length_unit.as_str() {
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
    Ok(ReduceRequest {
        mesh_path: args.mesh.clone(),
        output: args.output.clone(),
        n_modes: args.modes,
        materials,
        fix: args.fix.clone(),
        length_scale,
        tol: args.tol,
        threads: args.threads.unwrap_or(0),
    })
}

fn materials(args: &Args) -> Result<Materials, String> {
    let mut base = Material::preset(&args.material).map_err(|e| e.to_string())?;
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

fn summary(req: &ReduceRequest, out: &ReduceOutcome) -> String {
    let mut t = Table::default();
    let mesh = &out.mesh;
    t.row("mesh", req.mesh_path.display().to_string());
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
    t.row(
        "node sets",
        mesh.node_sets
            .keys()
            .cloned()
            .collect::<Vec<_>>()
            .join(", "),
    );
    t.row(
        "volume / mass",
        format!("{:.6e} m³ / {:.6e} kg", out.volume, out.mass),
    );
    t.row("stiffness non-zeros", out.stiffness_nnz.to_string());
    let basis = match &req.fix {
        Some(s) => format!("clamped at node set '{s}'"),
        None => format!(
            "free-free ({} rigid modes removed)",
            out.modes.rigid_eigenvalues.len()
        ),
    };
    t.row(
        "modes",
        format!("{} elastic, {basis}", out.modes.eigenvalues.len()),
    );
    if out.modes.extended_for_cluster > 0 {
        t.row(
            "",
            format!(
                "+{} kept so that a degenerate pair is not split",
                out.modes.extended_for_cluster
            ),
        );
    }
    for (i, line) in frequency_list(&out.modes.frequencies_hz(), 5)
        .into_iter()
        .enumerate()
    {
        t.row(if i == 0 { "frequencies [Hz]" } else { "" }, line);
    }
    let worst = out.modes.residuals.iter().cloned().fold(0.0, f64::max);
    t.row("max residual", format!("{worst:.2e}  (‖K̄φ−λM̄φ‖/‖K̄φ‖)"));
    t.row(
        "orthonormality",
        format!("{:.2e}  (max |ΨᵀM̄Ψ − I|)", out.orthonormality_defect),
    );
    let s = &out.modes.stats;
    t.row(
        "eigen solver",
        format!(
            "shift {:.3e}, factor nnz {}, {} restarts, {} operator columns",
            s.shift, s.factor_nnz, s.restarts, s.operator_columns
        ),
    );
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
    format!("reduce: done\n{}", t.render())
}
