//! Consistency checks of the optional parts `uses`, `/interfaces`, `/invariants/ffrf`,
//! `/invariants/gcms` and `/stress`: sizes, finite values, index ranges, names. Each problem
//! names the HDF5 dataset or attribute it concerns.

use std::collections::BTreeSet;

use super::names::*;
use super::parts_schema::{
    FfrfInvariantsData, GcmsData, InterfaceData, LumpedFfrfData, StressModes, KNOWN_LUMPINGS,
};
use super::schema::{BodyFile, ModeBasis};
use super::validate::{
    check_finite, check_len, check_name, check_node_indices, check_text, fail, Check,
};
use crate::formulation::FormulationKind;

/// Tolerance on Σ wᵢ = 1, relative to Σ |wᵢ|.
const WEIGHT_SUM_TOL: f64 = 1e-9;

/// Checks the optional parts of `body` (the mesh has been checked).
pub(crate) fn check_parts(body: &BodyFile) -> Check {
    let n = body.mesh.node_count();
    check_interfaces(&body.interfaces, n)?;
    if let Some(inv) = &body.ffrf_invariants {
        check_ffrf(inv, body.modes.as_ref())?;
    }
    if let Some(lumped) = &body.ffrf_lumped {
        check_ffrf_lumped(lumped, body.modes.as_ref(), Some(n))?;
    }
    if let Some(gcms) = &body.gcms {
        check_gcms(gcms, n)?;
    }
    if let Some(stress) = &body.stress {
        check_stress(stress, n, body.modes.as_ref())?;
    }
    if let Some(rec) = &body.stress_recovery {
        super::recovery::check_recovery(rec, n)?;
    }
    if let Some(g) = &body.geometric_stiffness {
        super::geometric::check_geometric(g, body.modes.as_ref().map(|b| b.n_modes))?;
    }
    if let Some(g) = &body.geometric_stiffness_nodal {
        super::geometric_nodal::check_nodal(g, n)?;
    }
    if let Some(t) = &body.nonlinear {
        super::nonlinear::check_nonlinear(t, n)?;
    }
    Ok(())
}

/// The root attribute `uses`: known formulations, each at most once.
pub(crate) fn check_uses(uses: &[String]) -> Check {
    let ds = format!("/@{ATTR_USES}");
    let mut seen = BTreeSet::new();
    for u in uses {
        let Some(kind) = FormulationKind::from_name(u) else {
            return fail(
                ds,
                format!(
                    "{u:?} is not a formulation flexbody knows (one of {})",
                    FormulationKind::names()
                ),
            );
        };
        if !seen.insert(kind) {
            return fail(ds, format!("{u:?} appears twice"));
        }
    }
    Ok(())
}

fn check_interfaces(interfaces: &[InterfaceData], n: usize) -> Check {
    let mut seen = BTreeSet::new();
    for iface in interfaces {
        let ds = format!("/{INTERFACES}/{}", iface.name);
        check_name(&ds, &iface.name)?;
        if !seen.insert(iface.name.as_str()) {
            return fail(ds, "interface appears twice");
        }
        let nodes_ds = format!("{ds}/{NODES_OF_INTERFACE}");
        if iface.nodes.is_empty() {
            return fail(nodes_ds, "holds no node; an interface needs at least one");
        }
        check_node_indices(&nodes_ds, &iface.nodes, n)?;
        if let Some(i) = iface.nodes.windows(2).position(|w| w[0] >= w[1]) {
            return fail(
                nodes_ds,
                format!(
                    "not sorted and unique at entry {}: {} then {}",
                    i + 1,
                    iface.nodes[i],
                    iface.nodes[i + 1]
                ),
            );
        }
        let weights_ds = format!("{ds}/{WEIGHTS}");
        check_len(
            &weights_ds,
            iface.weights.len(),
            iface.nodes.len(),
            "one weight per node",
        )?;
        check_finite(&weights_ds, &iface.weights)?;
        let sum: f64 = iface.weights.iter().sum();
        let abs_sum: f64 = iface.weights.iter().map(|w| w.abs()).sum();
        if (sum - 1.0).abs() > WEIGHT_SUM_TOL * abs_sum.max(1.0) {
            return fail(
                weights_ds,
                format!("weights sum to {sum}, expected 1 (within {WEIGHT_SUM_TOL:e})"),
            );
        }
        check_finite(
            &format!("{ds}@{ATTR_REFERENCE_POINT}"),
            &iface.reference_point,
        )?;
        let area = iface.area;
        // Weights not made from face areas (`equal`, or `file`: a node-set file's weight
        // column; external matrices have no surface elements) may record area 0 = unknown.
        let unknown_area = matches!(iface.weight_rule.as_str(), "equal" | "file") && area == 0.0;
        let known_area = area.is_finite() && area > 0.0;
        if !(known_area || unknown_area) {
            return fail(
                format!("{ds}@{ATTR_AREA}"),
                format!("area {area} m² must be finite and > 0"),
            );
        }
        let rule_ds = format!("{ds}@{ATTR_WEIGHT_RULE}");
        check_text(&rule_ds, &iface.weight_rule)?;
        if iface.weight_rule.is_empty() {
            return fail(rule_ds, "is empty; name the rule that made the weights");
        }
    }
    Ok(())
}

pub(crate) fn check_ffrf(inv: &FfrfInvariantsData, modes: Option<&ModeBasis>) -> Check {
    check_grams(inv, modes, FFRF)
}

/// Relative tolerance on Σ mᵢ = mass of the lumped invariants.
const LUMPED_MASS_TOL: f64 = 1e-9;

/// `/invariants/ffrf_lumped`: the Grams as for `/invariants/ffrf`, a known rule, one positive
/// finite nodal mass per node (`nodes`: the mesh's node count when known) summing to the mass.
pub(crate) fn check_ffrf_lumped(
    lumped: &LumpedFfrfData,
    modes: Option<&ModeBasis>,
    nodes: Option<usize>,
) -> Check {
    let g = format!("/{INVARIANTS}/{FFRF_LUMPED}");
    check_grams(&lumped.invariants, modes, FFRF_LUMPED)?;
    if !KNOWN_LUMPINGS.contains(&lumped.lumping.as_str()) {
        return fail(
            format!("{g}@{ATTR_LUMPING}"),
            format!(
                "is {:?}, expected one of {}",
                lumped.lumping,
                KNOWN_LUMPINGS.join(", ")
            ),
        );
    }
    let ds = format!("{g}/{NODAL_MASSES}");
    let masses = &lumped.nodal_masses;
    if let Some(n) = nodes {
        check_len(&ds, masses.len(), n, "one mass per node of /mesh/nodes")?;
    }
    check_finite(&ds, masses)?;
    if let Some(i) = masses.iter().position(|&m| m <= 0.0) {
        return fail(
            ds,
            format!(
                "node {i} has lumped mass {:e} kg; lumped masses must be > 0",
                masses[i]
            ),
        );
    }
    let total: f64 = masses.iter().sum();
    let mass = lumped.invariants.mass;
    if (total - mass).abs() > LUMPED_MASS_TOL * mass {
        return fail(
            ds,
            format!("sums to {total:e} kg, but {g}/{MASS} is {mass:e} kg"),
        );
    }
    Ok(())
}

/// The Gram datasets of the group `/invariants/<name>`: sizes, finite values, mass > 0.
fn check_grams(inv: &FfrfInvariantsData, modes: Option<&ModeBasis>, name: &str) -> Check {
    let g = format!("/{INVARIANTS}/{name}");
    let m = inv.m;
    if let Some(modes) = modes {
        if modes.n_modes != m {
            return fail(
                format!("{g}@{ATTR_N_MODES}"),
                format!("is {m} but /modes/basis has {} modes", modes.n_modes),
            );
        }
    }
    let mass = inv.mass;
    if !(mass.is_finite() && mass > 0.0) {
        return fail(
            format!("{g}/{MASS}"),
            format!("mass {mass} kg must be finite and > 0"),
        );
    }
    for (name, values, len, what) in [
        (FIRST_MOMENT, &inv.first_moment, 3, "3 entries"),
        (SECOND_MOMENT, &inv.second_moment, 9, "3 × 3 entries"),
        (INERTIA, &inv.inertia, 9, "3 × 3 entries"),
        (PHIT_PSI, &inv.phit_psi, 3 * m, "3 × m entries"),
        (X_PSI, &inv.x_psi, 9 * m, "9 × m entries"),
        (PSI_PSI, &inv.psi_psi, 9 * m * m, "9 × m × m entries"),
    ] {
        let ds = format!("{g}/{name}");
        check_len(&ds, values.len(), len, what)?;
        check_finite(&ds, values)?;
    }
    check_finite(&format!("{g}@{ATTR_FRAME_ORIGIN}"), &inv.frame_origin)
}

fn check_gcms(gcms: &GcmsData, n: usize) -> Check {
    let g = format!("/{INVARIANTS}/{GCMS}");
    let s = gcms.n_fields;
    let fields_ds = format!("{g}/{FIELDS}");
    if gcms.n_nodes != n {
        return fail(
            fields_ds,
            format!("has {} rows but the mesh has {n} nodes", gcms.n_nodes),
        );
    }
    if s == 0 {
        return fail(fields_ds, "holds no field; leave the GCMS data out instead");
    }
    for (name, values, len, what) in [
        (FIELDS, &gcms.fields, n * s, "n × s entries"),
        (MASS, &gcms.mass, s * s, "s × s entries"),
        (STIFFNESS, &gcms.stiffness, 9 * s * s, "3s × 3s entries"),
        (GRAVITY, &gcms.gravity, s, "one per field"),
    ] {
        let ds = format!("{g}/{name}");
        check_len(&ds, values.len(), len, what)?;
        check_finite(&ds, values)?;
    }
    let names_ds = format!("{g}/{FIELD_NAMES}");
    check_len(&names_ds, gcms.field_names.len(), s, "one per field")?;
    let mut seen = BTreeSet::new();
    for (f, name) in gcms.field_names.iter().enumerate() {
        check_text(&names_ds, name)?;
        if name.is_empty() {
            return fail(names_ds, format!("field {f}: name is empty"));
        }
        if !seen.insert(name.as_str()) {
            return fail(names_ds, format!("field {f}: name {name:?} appears twice"));
        }
    }
    check_node_indices(
        &format!("{g}@{ATTR_REFERENCE_NODE}"),
        &[gcms.reference_node],
        n,
    )?;
    let positive = [
        (ATTR_LENGTH_SCALE, gcms.length_scale, "length scale (m)"),
        (ATTR_DEPENDENCE_TOL, gcms.dependence_tol, "tolerance"),
    ];
    for (attr, value, what) in positive {
        if !(value.is_finite() && value > 0.0) {
            return fail(
                format!("{g}@{attr}"),
                format!("{what} {value} must be finite and > 0"),
            );
        }
    }
    // NaN fails both comparisons; +∞ is a valid condition number before removal.
    let before = gcms.cond_before;
    if before.is_nan() || before < 1.0 {
        return fail(
            format!("{g}@{ATTR_COND_BEFORE}"),
            format!("condition number {before} must be ≥ 1 (+inf if singular)"),
        );
    }
    let after = gcms.cond_after;
    if !(after.is_finite() && after >= 1.0) {
        return fail(
            format!("{g}@{ATTR_COND_AFTER}"),
            format!("condition number {after} must be finite and ≥ 1"),
        );
    }
    Ok(())
}

fn check_stress(stress: &StressModes, n: usize, modes: Option<&ModeBasis>) -> Check {
    let ds = format!("/{STRESS}/{STRESS_MODES}");
    let m = stress.n_modes;
    if stress.n_nodes != n {
        return fail(
            ds,
            format!("has {} rows but the mesh has {n} nodes", stress.n_nodes),
        );
    }
    if m == 0 {
        return fail(ds, "holds no mode; leave the stress modes out instead");
    }
    if let Some(modes) = modes {
        if modes.n_modes != m {
            return fail(
                ds,
                format!(
                    "has {m} modes (6m = {} columns) but /modes/basis has {}",
                    6 * m,
                    modes.n_modes
                ),
            );
        }
    }
    check_len(&ds, stress.data.len(), n * 6 * m, "n × 6m entries")?;
    if let Some(i) = stress.data.iter().position(|v| !v.is_finite()) {
        let (node, col) = (i / (6 * m), i % (6 * m));
        return fail(
            ds,
            format!(
                "node {node}, mode {}, component {} is {} (values must be finite)",
                col / 6,
                STRESS_COMPONENTS.split(' ').nth(col % 6).unwrap_or("?"),
                stress.data[i]
            ),
        );
    }
    let avg_ds = format!("/{STRESS}@{ATTR_AVERAGING}");
    check_text(&avg_ds, &stress.averaging)?;
    if stress.averaging.is_empty() {
        return fail(avg_ds, "is empty; say how element values were averaged");
    }
    Ok(())
}
