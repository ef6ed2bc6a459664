//! `/geometric_stiffness`: the modal geometric stiffness of the unit inertial load cases of a
//! body (docs/theory.md §13.11), combined at run time with the current load factors
//! (docs/theory.md §6.5). Schema, writing, reading (whole, or the leading k × k blocks) and the
//! consistency check.

use hdf5::File;

use super::error::BodyError;
use super::h5write::{dataset_3d, scalar_attr, str_attr, strings_1d};
use super::read::BodyReader;
use super::validate::{check_finite, check_len, check_text, fail, Check};
use super::write::{at, create_group, WriteResult};

/// Group name.
pub const GEOMETRIC_STIFFNESS: &str = "geometric_stiffness";
/// Dataset of the matrices (cases × m × m).
pub const GEOMETRIC_MATRICES: &str = "matrices";
/// Dataset of the case names.
pub const GEOMETRIC_CASE_NAMES: &str = "cases";
/// Attribute: the reference conditions of the static solves, in words.
pub const ATTR_SUPPORT: &str = "support";
/// Attribute: largest relative residual of the static solves.
pub const ATTR_STATIC_RESIDUAL: &str = "static_residual";

/// The unit load cases in storage order: centrifugal ωᵢωⱼ (load factor in (rad/s)²), angular
/// acceleration αₖ (rad/s²), translational acceleration (a₀ − g)ₖ (m/s²), all in body axes.
pub const GEOMETRIC_CASES: [&str; 12] = [
    "ww_xx", "ww_yy", "ww_zz", "ww_yz", "ww_xz", "ww_xy", "alpha_x", "alpha_y", "alpha_z",
    "accel_x", "accel_y", "accel_z",
];

/// Relative asymmetry max |K − Kᵀ| / max |K| above which a stored matrix is refused.
pub const SYMMETRY_TOL: f64 = 1e-9;

/// Modal geometric stiffness of the unit load cases (`/geometric_stiffness`).
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricStiffnessData {
    /// Number of modes m (the matrices are m × m).
    pub n_modes: usize,
    /// One m × m row-major symmetric matrix per case of [`GEOMETRIC_CASES`], N/m per unit load
    /// factor.
    pub matrices: Vec<Vec<f64>>,
    /// Reference conditions of the static solves, in words.
    pub support: String,
    /// Largest relative residual of the static solves.
    pub static_residual: f64,
}

impl GeometricStiffnessData {
    /// The leading k × k block of every case (the first k modes).
    pub fn leading(&self, k: usize) -> GeometricStiffnessData {
        let m = self.n_modes;
        GeometricStiffnessData {
            n_modes: k,
            matrices: self
                .matrices
                .iter()
                .map(|a| (0..k * k).map(|r| a[(r / k) * m + r % k]).collect())
                .collect(),
            support: self.support.clone(),
            static_residual: self.static_residual,
        }
    }
}

/// Writes `/geometric_stiffness` (checked beforehand).
pub(super) fn write_geometric(file: &File, g: &GeometricStiffnessData) -> WriteResult {
    let abs = format!("/{GEOMETRIC_STIFFNESS}");
    let grp = create_group(file, GEOMETRIC_STIFFNESS, &abs)?;
    let m = g.n_modes;
    let flat: Vec<f64> = g.matrices.iter().flatten().copied().collect();
    dataset_3d(&grp, GEOMETRIC_MATRICES, &flat, [g.matrices.len(), m, m])
        .map_err(at(format!("{abs}/{GEOMETRIC_MATRICES}")))?;
    strings_1d(&grp, GEOMETRIC_CASE_NAMES, &GEOMETRIC_CASES)
        .map_err(at(format!("{abs}/{GEOMETRIC_CASE_NAMES}")))?;
    str_attr(&grp, ATTR_SUPPORT, &g.support).map_err(at(format!("{abs}@{ATTR_SUPPORT}")))?;
    scalar_attr(&grp, ATTR_STATIC_RESIDUAL, g.static_residual)
        .map_err(at(format!("{abs}@{ATTR_STATIC_RESIDUAL}")))
}

/// Checks the part: twelve m × m matrices (m = the basis's column count), finite, symmetric,
/// and a non-empty support text.
pub(crate) fn check_geometric(g: &GeometricStiffnessData, modes: Option<usize>) -> Check {
    let abs = format!("/{GEOMETRIC_STIFFNESS}");
    let ds = format!("{abs}/{GEOMETRIC_MATRICES}");
    let m = g.n_modes;
    match modes {
        None => return fail(ds, "is present but the file has no /modes to project on"),
        Some(b) if b != m => {
            return fail(
                ds,
                format!("is for {m} modes but /modes/basis has {b} columns"),
            )
        }
        Some(_) => {}
    }
    check_len(
        &ds,
        g.matrices.len(),
        GEOMETRIC_CASES.len(),
        "one matrix per load case",
    )?;
    for (c, a) in g.matrices.iter().enumerate() {
        check_len(&ds, a.len(), m * m, "m × m entries per case")?;
        check_finite(&ds, a)?;
        let big = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let asym = (0..m * m).fold(0.0f64, |s, r| {
            let (i, j) = (r / m, r % m);
            s.max((a[i * m + j] - a[j * m + i]).abs())
        });
        if asym > SYMMETRY_TOL * big {
            return fail(
                ds,
                format!(
                    "case {} is not symmetric (max |K − Kᵀ| = {asym:e}, max |K| = {big:e})",
                    GEOMETRIC_CASES[c]
                ),
            );
        }
    }
    let sup = format!("{abs}@{ATTR_SUPPORT}");
    check_text(&sup, &g.support)?;
    if g.support.is_empty() {
        return fail(
            sup,
            "is empty; say under which reference conditions the stress was solved",
        );
    }
    Ok(())
}

/// Start of the `@support` text of unit cases solved for a free body under inertia relief
/// (a free-free basis, or `ffrf-full` without a basis); clamped supports start with
/// `"clamped:"` (docs/body-format.md).
pub const FREE_SUPPORT_PREFIX: &str = "free:";

/// True if the `@support` text `support` says the unit cases were solved for a free body
/// under inertia relief.
pub fn is_free_support(support: &str) -> bool {
    support.starts_with(FREE_SUPPORT_PREFIX)
}

impl BodyReader {
    /// True if the file has `/geometric_stiffness`.
    pub fn has_geometric_stiffness(&self) -> bool {
        self.file.link_exists(GEOMETRIC_STIFFNESS)
    }

    /// The `@support` text of the geometric-stiffness group `part` (`/geometric_stiffness` or
    /// `/geometric_stiffness_nodal`) without reading its matrices; `None` if the file has no
    /// such group.
    pub fn geometric_support(&self, part: &str) -> Result<Option<String>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{part}");
        let Some(g) = ctx.optional_group(&self.file, part, &abs)? else {
            return Ok(None);
        };
        let sup_abs = format!("{abs}@{ATTR_SUPPORT}");
        Ok(Some(ctx.attr_string(
            &ctx.attr(&g, ATTR_SUPPORT, &sup_abs)?,
            &sup_abs,
        )?))
    }

    /// The modal geometric stiffness (`/geometric_stiffness`), or `None` if the file has none.
    pub fn geometric_stiffness(&self) -> Result<Option<GeometricStiffnessData>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{GEOMETRIC_STIFFNESS}");
        let Some(g) = ctx.optional_group(&self.file, GEOMETRIC_STIFFNESS, &abs)? else {
            return Ok(None);
        };
        let ds_abs = format!("{abs}/{GEOMETRIC_MATRICES}");
        let (data, shape) =
            ctx.floats(&ctx.dataset(&g, GEOMETRIC_MATRICES, &ds_abs)?, 3, &ds_abs)?;
        if shape[1] != shape[2] {
            return Err(ctx.bad(&ds_abs, format!("has shape {shape:?}; expected (12, m, m)")));
        }
        let names_abs = format!("{abs}/{GEOMETRIC_CASE_NAMES}");
        let names = ctx.strings_1d(
            &ctx.dataset(&g, GEOMETRIC_CASE_NAMES, &names_abs)?,
            &names_abs,
        )?;
        if names != GEOMETRIC_CASES {
            return Err(ctx.bad(
                &names_abs,
                format!("is {names:?}, expected {GEOMETRIC_CASES:?}"),
            ));
        }
        let sup_abs = format!("{abs}@{ATTR_SUPPORT}");
        let support = ctx.attr_string(&ctx.attr(&g, ATTR_SUPPORT, &sup_abs)?, &sup_abs)?;
        let res_abs = format!("{abs}@{ATTR_STATIC_RESIDUAL}");
        let static_residual =
            ctx.attr_f64(&ctx.attr(&g, ATTR_STATIC_RESIDUAL, &res_abs)?, &res_abs)?;
        let m = shape[1];
        let out = GeometricStiffnessData {
            n_modes: m,
            matrices: data.chunks(m * m).map(<[f64]>::to_vec).collect(),
            support,
            static_residual,
        };
        if shape[0] != GEOMETRIC_CASES.len() {
            return Err(ctx.bad(&ds_abs, format!("has {} cases; expected 12", shape[0])));
        }
        check_geometric(&out, self.mode_count()?).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(Some(out))
    }
}
