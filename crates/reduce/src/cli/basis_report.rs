//! The mode-basis part of `reduce`'s summary: what the columns are, their frequencies, the
//! residual of the eigen columns, and what the derived data are built from.

use crate::pipeline::basis::Basis;
use crate::pipeline::{BasisChoice, ReduceOutcome, ReduceRequest};

use super::report::{frequency_list, Table};

/// Rows of the mode basis `b`.
pub fn basis_rows(t: &mut Table, req: &ReduceRequest, b: &Basis) {
    let what = match (req.basis, &req.fix, &b.craig_bampton) {
        (BasisChoice::CraigBampton, _, Some(cb)) => match &cb.frame_interface {
            Some(name) => format!(
                "Craig–Bampton, body frame attached to interface '{name}' (its six static modes left out)"
            ),
            None => format!(
                "Craig–Bampton, every interface's static modes kept, {} rigid modes removed (Buckens frame)",
                b.rigid_removed
            ),
        },
        (BasisChoice::CraigBampton, _, None) => "Craig–Bampton".to_string(),
        (_, Some(s), _) => format!("clamped at node set '{s}'"),
        _ => format!("free-free ({} rigid modes removed)", b.rigid_removed),
    };
    t.row("modes", format!("{} columns, {what}", b.vectors.ncols()));
    for note in &b.notes {
        t.row("", note.clone());
    }
    let f: Vec<f64> = b.table.iter().map(|r| r.freq_hz).collect();
    match &b.craig_bampton {
        Some(cb) => {
            frequency_rows(
                t,
                "fixed-interface [Hz]",
                &cb.fixed_interface_frequencies_hz,
            );
            frequency_rows(t, "basis [Hz]", &f);
            t.row(
                "",
                "(basis = the stored, orthonormalised columns: eigenvalues of ΨᵀK̄Ψ, ΨᵀM̄Ψ)",
            );
        }
        None => frequency_rows(t, "frequencies [Hz]", &f),
    }
    residual_rows(t, b, req.tol);
}

/// The labels of the raw and the stored columns of a combined basis (Craig–Bampton or with
/// residual modes), one line each.
pub fn column_rows(t: &mut Table, b: &Basis) {
    if let Some(cb) = &b.craig_bampton {
        let mut fixed = cb.fixed_interface_frequencies_hz.iter();
        for (k, raw) in cb.raw.iter().enumerate() {
            let freq = if raw.interface.is_none() {
                fixed
                    .next()
                    .map(|f| format!("  ({f:.4} Hz)"))
                    .unwrap_or_default()
            } else {
                String::new()
            };
            t.row(
                if k == 0 { "raw CB columns" } else { "" },
                format!("{:>3}  {}{freq}", k + 1, raw.label),
            );
        }
    } else if b.table.iter().all(|r| r.kind == "elastic") {
        return; // plain eigenmodes: the frequency list says it all
    }
    for (j, row) in b.table.iter().enumerate() {
        t.row(
            if j == 0 { "stored columns" } else { "" },
            format!("{:>3}  {}", j + 1, row.label.as_deref().unwrap_or("")),
        );
    }
}

fn frequency_rows(t: &mut Table, label: &str, freqs: &[f64]) {
    if freqs.is_empty() {
        t.row(label, "none");
    }
    for (i, line) in frequency_list(freqs, 5).into_iter().enumerate() {
        t.row(if i == 0 { label } else { "" }, line);
    }
}

/// The eigen residual row and what it measures against `--tol` (`tol`): the Krylov target is on
/// the shift-inverted operator, the reported residual on the original problem, whose round-off
/// floor is ε‖|K̄||φ|‖/‖K̄φ‖ ≈ ε λ_max/λ (docs/theory.md §13.1).
fn residual_rows(t: &mut Table, b: &Basis, tol: f64) {
    let r = &b.eigen_residual;
    match r.max {
        Some(max) => {
            t.row(
                "max residual",
                format!("{max:.2e}  (‖K̄φ−λM̄φ‖/‖K̄φ‖ of the {})", r.what),
            );
            t.row(
                "",
                format!(
                    "(of the original problem; --tol {tol:e} bounds the shift-inverted Ritz \
                     residual instead; round-off alone leaves about ε·λ_max/λ here \
                     (ε = 2.2e-16, λ_max the mesh's largest eigenvalue), docs/theory.md §13.1)"
                ),
            );
        }
        None => t.row("max residual", format!("none ({})", r.what)),
    }
    if let Some(note) = &r.note {
        t.row("", note.clone());
    }
}

/// The "built from" row: which basis the derived data (FFRF invariants, GCMS fields, stress
/// modes) were computed from.
pub fn derived_rows(t: &mut Table, out: &ReduceOutcome) {
    let Some(b) = &out.basis else {
        return;
    };
    let mut derived = Vec::new();
    if out.ffrf.is_some() {
        derived.push("FFRF invariants");
    }
    if out.gcms.is_some() {
        derived.push("GCMS fields");
    }
    if out.plan.stress_modes {
        derived.push("stress modes");
    }
    if out.geometric.is_some() {
        derived.push("geometric stiffness");
    }
    if !derived.is_empty() {
        t.row(
            "built from",
            format!("{}: {}", derived.join(", "), b.description),
        );
    }
    if let Some(g) = &out.geometric {
        t.row(
            "geometric stiffness",
            format!(
                "{} unit load cases × {}×{} (static stress {}; static-solve residual \
                 ‖K̄u − f‖/‖f‖ {:.1e})",
                g.matrices.len(),
                g.n_modes,
                g.n_modes,
                g.support,
                g.residual
            ),
        );
    }
}
