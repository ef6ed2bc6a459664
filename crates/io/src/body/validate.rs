//! Consistency checks of a [`BodyFile`] before writing and after reading: shapes, index
//! ranges, finite values, names. Each problem names the HDF5 dataset it concerns.

use std::collections::{BTreeMap, BTreeSet};

use super::names::*;
use super::parts_validate::{check_parts, check_uses};
use super::schema::{BasisKind, BodyFile, BodyMesh, BodyMeta, Csr, ModeBasis, ReducedMatrices};
use super::schema::{FeMatrices, InterfaceData, MassKind, RegionMaterial};

/// One inconsistency: the dataset concerned and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Problem {
    pub dataset: String,
    pub reason: String,
}

pub(crate) type Check = Result<(), Problem>;

pub(crate) fn fail(dataset: impl Into<String>, reason: impl Into<String>) -> Check {
    Err(Problem {
        dataset: dataset.into(),
        reason: reason.into(),
    })
}

/// Checks every part of `body`; the first problem found is returned.
pub(crate) fn validate(body: &BodyFile) -> Check {
    check_meta(&body.meta)?;
    check_mesh(&body.mesh)?;
    check_materials(&body.materials)?;
    let n = body.mesh.node_count();
    if let Some(fe) = &body.fe {
        check_fe(fe, n)?;
    }
    if let Some(modes) = &body.modes {
        check_modes(modes, &body.mesh.node_sets, &body.interfaces, n)?;
    }
    if let Some(reduced) = &body.reduced {
        check_reduced(reduced, body.modes.as_ref())?;
    }
    check_parts(body)
}

/// A text stored as an HDF5 string: no NUL character.
pub(crate) fn check_text(dataset: &str, text: &str) -> Check {
    if text.contains('\0') {
        return fail(dataset, format!("text {text:?} contains a NUL character"));
    }
    Ok(())
}

/// A name used as an HDF5 link name (region, node set): non-empty, no `/`, not `.`.
pub(crate) fn check_name(dataset: &str, name: &str) -> Check {
    check_text(dataset, name)?;
    if name.is_empty() {
        return fail(dataset, "name is empty; name it (a physical group in Gmsh)");
    }
    if name == "." || name.contains('/') {
        return fail(
            dataset,
            format!(
                "name {name:?} is not usable as an HDF5 name (must not be \".\" or contain '/')"
            ),
        );
    }
    Ok(())
}

fn check_meta(meta: &BodyMeta) -> Check {
    let at = |a: &str| format!("/@{a}");
    check_text(&at(ATTR_CREATED_BY), &meta.created_by)?;
    if meta.created_by.is_empty() {
        return fail(
            at(ATTR_CREATED_BY),
            "is empty; give the program and version",
        );
    }
    check_text(&at(ATTR_SOURCE_NAME), &meta.source_name)?;
    if meta.source_name.is_empty() {
        return fail(at(ATTR_SOURCE_NAME), "is empty; give the mesh file name");
    }
    let h = &meta.source_sha256;
    if h.len() != 64
        || !h
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
    {
        return fail(
            at(ATTR_SOURCE_SHA256),
            format!("{h:?} is not a SHA-256 digest (64 lower-case hex digits)"),
        );
    }
    if let Some(kind) = &meta.mass_kind {
        if MassKind::parse(kind).is_none() {
            return fail(
                at(ATTR_MASS_KIND),
                format!("'{kind}' is not a mass kind (consistent, lumped)"),
            );
        }
    }
    if meta
        .added_masses
        .iter()
        .any(|a| a.is_empty() || a.contains(';'))
    {
        return fail(
            at(ATTR_ADDED_MASSES),
            "entries must be non-empty `target:kg` without ';'",
        );
    }
    check_uses(&meta.uses)
}

/// Index of the first non-finite value, if any.
fn first_non_finite(values: &[f64]) -> Option<usize> {
    values.iter().position(|v| !v.is_finite())
}

pub(crate) fn check_finite(dataset: &str, values: &[f64]) -> Check {
    match first_non_finite(values) {
        Some(i) => fail(
            dataset,
            format!("entry {i} is {} (values must be finite)", values[i]),
        ),
        None => Ok(()),
    }
}

pub(crate) fn check_node_indices(dataset: &str, indices: &[u32], n: usize) -> Check {
    if let Some(i) = indices.iter().position(|&v| v as usize >= n) {
        return fail(
            dataset,
            format!(
                "entry {i} is node {} but the mesh has {n} nodes",
                indices[i]
            ),
        );
    }
    Ok(())
}

fn check_mesh(mesh: &BodyMesh) -> Check {
    let p = |name: &str| format!("/{MESH}/{name}");
    let n = mesh.node_count();
    if n == 0 {
        return fail(p(NODES), "the mesh has no nodes");
    }
    if let Some(i) = first_non_finite(mesh.nodes.as_flattened()) {
        return fail(
            p(NODES),
            format!(
                "node {} has a non-finite coordinate {:?}",
                i / 3,
                mesh.nodes[i / 3]
            ),
        );
    }
    if mesh.node_tags.len() != n {
        return fail(
            p(NODE_TAGS),
            format!("has {} tags for {n} nodes", mesh.node_tags.len()),
        );
    }
    check_node_indices(&p(SURFACE), mesh.surface.as_flattened(), n)?;
    let mut kinds = BTreeSet::new();
    for (kind, conn) in &mesh.elements {
        let ds = format!("/{MESH}/{ELEMENTS}/{}", kind.name());
        if !kinds.insert(*kind) {
            return fail(
                ds,
                "appears twice; give one connectivity table per element kind",
            );
        }
        let k = kind.node_count();
        if conn.len() % k != 0 {
            return fail(
                ds,
                format!(
                    "has {} node indices, not a multiple of {k} nodes per element",
                    conn.len()
                ),
            );
        }
        check_node_indices(&ds, conn, n)?;
    }
    for (name, set) in &mesh.node_sets {
        let ds = format!("/{MESH}/{NODE_SETS}/{name}");
        check_name(&ds, name)?;
        check_node_indices(&ds, set, n)?;
        if let Some(i) = set.windows(2).position(|w| w[0] >= w[1]) {
            return fail(
                ds,
                format!(
                    "not sorted and unique at entry {}: {} then {}",
                    i + 1,
                    set[i],
                    set[i + 1]
                ),
            );
        }
    }
    Ok(())
}

fn check_materials(materials: &[RegionMaterial]) -> Check {
    let mut seen = BTreeSet::new();
    for mat in materials {
        let ds = format!("/{MATERIAL}/{}", mat.region);
        check_name(&ds, &mat.region)?;
        if !seen.insert(mat.region.as_str()) {
            return fail(ds, "region appears twice");
        }
        let e = mat.youngs_modulus;
        if !(e.is_finite() && e > 0.0) {
            return fail(
                format!("{ds}@{ATTR_E}"),
                format!("Young's modulus {e} Pa must be finite and > 0"),
            );
        }
        let nu = mat.poisson_ratio;
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return fail(
                format!("{ds}@{ATTR_NU}"),
                format!("Poisson's ratio {nu} must lie in (-1, 0.5)"),
            );
        }
        let rho = mat.density;
        if !(rho.is_finite() && rho > 0.0) {
            return fail(
                format!("{ds}@{ATTR_RHO}"),
                format!("density {rho} kg/m³ must be finite and > 0"),
            );
        }
    }
    Ok(())
}

/// Structure of a CSR matrix of the expected shape.
pub(crate) fn check_csr(ds: &str, csr: &Csr, nrows: usize, ncols: usize) -> Check {
    if csr.nrows != nrows || csr.ncols != ncols {
        return fail(
            ds,
            format!(
                "shape {}×{}, expected {nrows}×{ncols}",
                csr.nrows, csr.ncols
            ),
        );
    }
    let nnz = csr.data.len();
    if csr.indptr.len() != nrows + 1 {
        return fail(
            format!("{ds}/{INDPTR}"),
            format!(
                "length {}, expected nrows + 1 = {}",
                csr.indptr.len(),
                nrows + 1
            ),
        );
    }
    if csr.indices.len() != nnz {
        return fail(
            format!("{ds}/{INDICES}"),
            format!(
                "length {} differs from {ds}/{DATA} length {nnz}",
                csr.indices.len()
            ),
        );
    }
    if csr.indptr[0] != 0 || csr.indptr[nrows] != nnz {
        return fail(
            format!("{ds}/{INDPTR}"),
            format!(
                "must start at 0 and end at nnz = {nnz}; found {} … {}",
                csr.indptr[0], csr.indptr[nrows]
            ),
        );
    }
    for r in 0..nrows {
        let (a, b) = (csr.indptr[r], csr.indptr[r + 1]);
        if a > b {
            return fail(
                format!("{ds}/{INDPTR}"),
                format!("decreases at row {r}: {a} then {b}"),
            );
        }
        let row = &csr.indices[a..b];
        if let Some(&c) = row.iter().find(|&&c| c >= ncols) {
            return fail(
                format!("{ds}/{INDICES}"),
                format!("row {r} has column {c} but the matrix has {ncols} columns"),
            );
        }
        if let Some(i) = row.windows(2).position(|w| w[0] >= w[1]) {
            return fail(
                format!("{ds}/{INDICES}"),
                format!(
                    "row {r}: columns not strictly increasing ({} then {})",
                    row[i],
                    row[i + 1]
                ),
            );
        }
    }
    check_finite(&format!("{ds}/{DATA}"), &csr.data)
}

fn check_fe(fe: &FeMatrices, n: usize) -> Check {
    check_csr(&format!("/{FE}/{MASS_SCALAR}"), &fe.mass_scalar, n, n)?;
    check_csr(&format!("/{FE}/{STIFFNESS}"), &fe.stiffness, 3 * n, 3 * n)
}

pub(crate) fn check_len(ds: &str, len: usize, expected: usize, what: &str) -> Check {
    if len != expected {
        return fail(ds, format!("length {len}, expected {expected} ({what})"));
    }
    Ok(())
}

fn check_modes(
    modes: &ModeBasis,
    node_sets: &BTreeMap<String, Vec<u32>>,
    interfaces: &[InterfaceData],
    n: usize,
) -> Check {
    let p = |name: &str| format!("/{MODES}/{name}");
    let m = modes.n_modes;
    if m == 0 {
        return fail(p(BASIS), "holds no mode; leave the mode basis out instead");
    }
    if modes.n_dofs != 3 * n {
        return fail(
            p(BASIS),
            format!(
                "has {} rows but the mesh has {n} nodes (3n = {} DOFs)",
                modes.n_dofs,
                3 * n
            ),
        );
    }
    check_len(
        &p(BASIS),
        modes.basis.len(),
        modes.n_dofs * m,
        "3n × m entries",
    )?;
    if let Some(i) = first_non_finite(&modes.basis) {
        return fail(
            p(BASIS),
            format!(
                "DOF {} of mode {} is {} (values must be finite)",
                i / m,
                i % m,
                modes.basis[i]
            ),
        );
    }
    for (name, values) in [
        (EIGENVALUES, &modes.eigenvalues),
        (FREQUENCIES_HZ, &modes.frequencies_hz),
        (RESIDUALS, &modes.residuals),
    ] {
        check_len(&p(name), values.len(), m, "one per mode")?;
        check_finite(&p(name), values)?;
    }
    let table = format!("/{MODES}/{TABLE}");
    check_len(&table, modes.table.len(), m, "one row per mode")?;
    for (j, row) in modes.table.iter().enumerate() {
        let at = |col: &str| format!("{table}/{col}");
        check_text(&at(TABLE_KIND), &row.kind)?;
        if row.kind.is_empty() {
            return fail(at(TABLE_KIND), format!("row {j}: kind is empty"));
        }
        if let Some(iface) = &row.interface {
            let known =
                node_sets.contains_key(iface) || interfaces.iter().any(|i| &i.name == iface);
            if !known {
                return fail(
                    at(TABLE_INTERFACE),
                    format!(
                        "row {j}: interface {iface:?} is not a node set of the mesh nor an interface"
                    ),
                );
            }
        }
        if let Some(dof) = row.dof {
            if dof < 0 {
                return fail(at(TABLE_DOF), format!("row {j}: dof {dof} is negative"));
            }
        }
        if !row.freq_hz.is_finite() {
            return fail(
                at(TABLE_FREQ_HZ),
                format!("row {j}: frequency is {}", row.freq_hz),
            );
        }
        if let Some(label) = &row.label {
            check_text(&at(TABLE_LABEL), label)?;
            if label.is_empty() {
                return fail(at(TABLE_LABEL), format!("row {j}: label is empty"));
            }
        }
    }
    let labelled = modes.table.iter().filter(|r| r.label.is_some()).count();
    if labelled != 0 && labelled != m {
        return fail(
            format!("{table}/{TABLE_LABEL}"),
            format!("{labelled} of {m} rows have a label: label every row or none"),
        );
    }
    if let Some(cb) = &modes.craig_bampton {
        if modes.basis_kind != BasisKind::CraigBampton {
            return fail(
                format!("/{MODES}/{CRAIG_BAMPTON}"),
                format!(
                    "present but the basis is {}, not craig-bampton",
                    modes.basis_kind.as_str()
                ),
            );
        }
        let known =
            |name: &str| node_sets.contains_key(name) || interfaces.iter().any(|i| i.name == name);
        super::modes_cb::check_cb(cb, m, &known)?;
    }
    if let Some(p) = modes.factor_precision.as_deref() {
        if !matches!(p, "double" | "single") {
            return fail(
                format!("/{MODES}@{ATTR_FACTOR_PRECISION}"),
                format!("is {p:?}, expected double or single"),
            );
        }
    }
    let fixed = format!("/{MODES}@{ATTR_FIXED_NODE_SET}");
    match (&modes.fixed_node_set, modes.basis_kind) {
        (None, BasisKind::Clamped) => fail(fixed, "a clamped basis needs the clamped node set")?,
        (Some(set), BasisKind::Clamped) => {
            if !node_sets.contains_key(set) {
                return fail(fixed, format!("{set:?} is not a node set of the mesh"));
            }
        }
        (Some(set), kind) => fail(
            fixed,
            format!(
                "given ({set:?}) but the basis is {}, not clamped",
                kind.as_str()
            ),
        )?,
        (None, _) => {}
    }
    Ok(())
}

fn check_reduced(reduced: &ReducedMatrices, modes: Option<&ModeBasis>) -> Check {
    let p = |name: &str| format!("/{REDUCED}/{name}");
    let m = reduced.m;
    if m == 0 {
        return fail(p(MASS), "is 0×0; leave the reduced matrices out instead");
    }
    if let Some(modes) = modes {
        if modes.n_modes != m {
            return fail(
                p(MASS),
                format!("is {m}×{m} but /modes/basis has {} modes", modes.n_modes),
            );
        }
    }
    let mut parts = vec![(MASS, &reduced.mass), (STIFFNESS, &reduced.stiffness)];
    if let Some(d) = &reduced.damping {
        parts.push((DAMPING, d));
    }
    for (name, values) in parts {
        check_len(&p(name), values.len(), m * m, "m × m entries")?;
        check_finite(&p(name), values)?;
    }
    Ok(())
}
