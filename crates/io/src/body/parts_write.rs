//! Writing the optional parts `/interfaces`, `/invariants/ffrf`, `/invariants/gcms` and
//! `/stress` (validated beforehand); a part that is `None` or empty leaves no trace.

use hdf5::{File, Group};

use super::h5write::{
    array_attr, dataset_1d, dataset_2d, dataset_3d, dataset_scalar, scalar_attr, str_attr,
    strings_1d,
};
use super::names::*;
use super::parts_schema::{
    FfrfInvariantsData, GcmsData, InterfaceData, LumpedFfrfData, StressModes,
};
use super::schema::BodyFile;
use super::write::{at, create_group, WriteResult};

/// Writes every optional part of `body` that is present.
pub(super) fn write_parts(file: &File, body: &BodyFile) -> WriteResult {
    if !body.interfaces.is_empty() {
        write_interfaces(file, &body.interfaces)?;
    }
    if body.ffrf_invariants.is_some() || body.ffrf_lumped.is_some() || body.gcms.is_some() {
        let g = create_group(file, INVARIANTS, "/invariants")?;
        if let Some(inv) = &body.ffrf_invariants {
            write_ffrf(&g, FFRF, inv)?;
        }
        if let Some(lumped) = &body.ffrf_lumped {
            write_ffrf_lumped(&g, lumped)?;
        }
        if let Some(gcms) = &body.gcms {
            write_gcms(&g, gcms)?;
        }
    }
    if let Some(stress) = &body.stress {
        write_stress(file, stress)?;
    }
    if let Some(rec) = &body.stress_recovery {
        super::recovery::write_recovery(file, rec)?;
    }
    if let Some(g) = &body.geometric_stiffness {
        super::geometric::write_geometric(file, g)?;
    }
    if let Some(g) = &body.geometric_stiffness_nodal {
        super::geometric_nodal::write_nodal(file, g)?;
    }
    if let Some(t) = &body.nonlinear {
        super::nonlinear::write_nonlinear(file, t)?;
    }
    Ok(())
}

fn write_interfaces(file: &File, interfaces: &[InterfaceData]) -> WriteResult {
    let g = create_group(file, INTERFACES, "/interfaces")?;
    for iface in interfaces {
        let abs = format!("/{INTERFACES}/{}", iface.name);
        let ig = create_group(&g, &iface.name, &abs)?;
        dataset_1d(&ig, NODES_OF_INTERFACE, &iface.nodes)
            .map_err(at(format!("{abs}/{NODES_OF_INTERFACE}")))?;
        dataset_1d(&ig, WEIGHTS, &iface.weights).map_err(at(format!("{abs}/{WEIGHTS}")))?;
        str_attr(&ig, ATTR_KIND, iface.kind.as_str()).map_err(at(format!("{abs}@{ATTR_KIND}")))?;
        array_attr(&ig, ATTR_REFERENCE_POINT, &iface.reference_point)
            .map_err(at(format!("{abs}@{ATTR_REFERENCE_POINT}")))?;
        scalar_attr(&ig, ATTR_AREA, iface.area).map_err(at(format!("{abs}@{ATTR_AREA}")))?;
        str_attr(&ig, ATTR_WEIGHT_RULE, &iface.weight_rule)
            .map_err(at(format!("{abs}@{ATTR_WEIGHT_RULE}")))?;
    }
    Ok(())
}

/// The Grams of `inv` into the new group `/invariants/<name>`; returns the group.
fn write_ffrf(
    invariants: &Group,
    name: &str,
    inv: &FfrfInvariantsData,
) -> Result<Group, (String, hdf5::Error)> {
    let abs = format!("/{INVARIANTS}/{name}");
    let g = create_group(invariants, name, &abs)?;
    let p = |name: &str| format!("{abs}/{name}");
    let m = inv.m;
    dataset_scalar(&g, MASS, inv.mass).map_err(at(p(MASS)))?;
    dataset_1d(&g, FIRST_MOMENT, &inv.first_moment).map_err(at(p(FIRST_MOMENT)))?;
    dataset_2d(&g, SECOND_MOMENT, &inv.second_moment, 3, 3, None).map_err(at(p(SECOND_MOMENT)))?;
    dataset_2d(&g, INERTIA, &inv.inertia, 3, 3, None).map_err(at(p(INERTIA)))?;
    dataset_2d(&g, PHIT_PSI, &inv.phit_psi, 3, m, None).map_err(at(p(PHIT_PSI)))?;
    dataset_2d(&g, X_PSI, &inv.x_psi, 9, m, None).map_err(at(p(X_PSI)))?;
    dataset_3d(&g, PSI_PSI, &inv.psi_psi, [9, m, m]).map_err(at(p(PSI_PSI)))?;
    array_attr(&g, ATTR_FRAME_ORIGIN, &inv.frame_origin)
        .map_err(at(format!("{abs}@{ATTR_FRAME_ORIGIN}")))?;
    scalar_attr(&g, ATTR_N_MODES, m as u64).map_err(at(format!("{abs}@{ATTR_N_MODES}")))?;
    Ok(g)
}

/// `/invariants/ffrf_lumped`: the Grams of the lumped mass, its nodal masses and its rule.
fn write_ffrf_lumped(invariants: &Group, lumped: &LumpedFfrfData) -> WriteResult {
    let abs = format!("/{INVARIANTS}/{FFRF_LUMPED}");
    let g = write_ffrf(invariants, FFRF_LUMPED, &lumped.invariants)?;
    dataset_1d(&g, NODAL_MASSES, &lumped.nodal_masses)
        .map_err(at(format!("{abs}/{NODAL_MASSES}")))?;
    str_attr(&g, ATTR_LUMPING, &lumped.lumping).map_err(at(format!("{abs}@{ATTR_LUMPING}")))
}

fn write_gcms(invariants: &Group, gcms: &GcmsData) -> WriteResult {
    let abs = format!("/{INVARIANTS}/{GCMS}");
    let g = create_group(invariants, GCMS, &abs)?;
    let p = |name: &str| format!("{abs}/{name}");
    let (n, s) = (gcms.n_nodes, gcms.n_fields);
    dataset_2d(&g, FIELDS, &gcms.fields, n, s, Some(BASIS_CHUNK_ROWS)).map_err(at(p(FIELDS)))?;
    let names: Vec<&str> = gcms.field_names.iter().map(String::as_str).collect();
    strings_1d(&g, FIELD_NAMES, &names).map_err(at(p(FIELD_NAMES)))?;
    dataset_2d(&g, MASS, &gcms.mass, s, s, None).map_err(at(p(MASS)))?;
    dataset_2d(&g, STIFFNESS, &gcms.stiffness, 3 * s, 3 * s, None).map_err(at(p(STIFFNESS)))?;
    dataset_1d(&g, GRAVITY, &gcms.gravity).map_err(at(p(GRAVITY)))?;
    let a = |name: &str| format!("{abs}@{name}");
    scalar_attr(&g, ATTR_REFERENCE_NODE, gcms.reference_node)
        .map_err(at(a(ATTR_REFERENCE_NODE)))?;
    scalar_attr(&g, ATTR_REMOVED_FIELDS, gcms.removed_fields)
        .map_err(at(a(ATTR_REMOVED_FIELDS)))?;
    for (name, value) in [
        (ATTR_LENGTH_SCALE, gcms.length_scale),
        (ATTR_COND_BEFORE, gcms.cond_before),
        (ATTR_COND_AFTER, gcms.cond_after),
        (ATTR_DEPENDENCE_TOL, gcms.dependence_tol),
    ] {
        scalar_attr(&g, name, value).map_err(at(a(name)))?;
    }
    Ok(())
}

fn write_stress(file: &File, stress: &StressModes) -> WriteResult {
    let abs = format!("/{STRESS}");
    let g = create_group(file, STRESS, &abs)?;
    let (n, m) = (stress.n_nodes, stress.n_modes);
    dataset_2d(
        &g,
        STRESS_MODES,
        &stress.data,
        n,
        6 * m,
        Some(BASIS_CHUNK_ROWS),
    )
    .map_err(at(format!("{abs}/{STRESS_MODES}")))?;
    str_attr(&g, ATTR_COMPONENTS, STRESS_COMPONENTS)
        .map_err(at(format!("{abs}@{ATTR_COMPONENTS}")))?;
    str_attr(&g, ATTR_AVERAGING, &stress.averaging).map_err(at(format!("{abs}@{ATTR_AVERAGING}")))
}
