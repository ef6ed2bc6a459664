//! `/geometric_stiffness_nodal`: the full-order geometric stiffness of the twelve unit inertial
//! load cases (docs/theory.md §13.11, §5.7) for the unreduced FFRF body `ffrf-full`. The element
//! geometric stiffness is δᵢⱼ ∫ ∇N_a · σ ∇N_b dV, so every case is K_G,c = H_c ⊗ I₃ with a
//! scalar n × n matrix H_c on the node graph (the pattern of M_s); one CSR group per case.
//! Schema, writing, reading and the consistency check.

use hdf5::File;

use super::error::BodyError;
use super::geometric::{ATTR_STATIC_RESIDUAL, ATTR_SUPPORT, GEOMETRIC_CASES, SYMMETRY_TOL};
use super::h5write::{scalar_attr, str_attr};
use super::read::BodyReader;
use super::schema::Csr;
use super::validate::{check_csr, check_finite, check_len, check_text, fail, Check};
use super::write::{at, create_group, write_csr, WriteResult};

/// Group name.
pub const GEOMETRIC_STIFFNESS_NODAL: &str = "geometric_stiffness_nodal";

/// Full-order geometric stiffness of the unit load cases (`/geometric_stiffness_nodal`).
#[derive(Debug, Clone, PartialEq)]
pub struct NodalGeometricStiffness {
    /// One scalar n × n symmetric CSR matrix H_c per case of [`GEOMETRIC_CASES`] (N/m per unit
    /// load factor); the case's geometric stiffness on the 3n interleaved DOFs is H_c ⊗ I₃.
    pub matrices: Vec<Csr>,
    /// Reference conditions of the static solves, in words.
    pub support: String,
    /// Largest relative residual of the static solves.
    pub static_residual: f64,
}

/// Writes `/geometric_stiffness_nodal` (checked beforehand): one CSR group per case, named
/// as the case.
pub(super) fn write_nodal(file: &File, g: &NodalGeometricStiffness) -> WriteResult {
    let abs = format!("/{GEOMETRIC_STIFFNESS_NODAL}");
    let grp = create_group(file, GEOMETRIC_STIFFNESS_NODAL, &abs)?;
    for (name, m) in GEOMETRIC_CASES.iter().zip(&g.matrices) {
        write_csr(&grp, &abs, name, m)?;
    }
    str_attr(&grp, ATTR_SUPPORT, &g.support).map_err(at(format!("{abs}@{ATTR_SUPPORT}")))?;
    scalar_attr(&grp, ATTR_STATIC_RESIDUAL, g.static_residual)
        .map_err(at(format!("{abs}@{ATTR_STATIC_RESIDUAL}")))
}

/// Checks the part: twelve n × n CSR matrices (n = the mesh's node count), finite, symmetric
/// (to [`SYMMETRY_TOL`] of the largest entry), and a non-empty support text.
pub(crate) fn check_nodal(g: &NodalGeometricStiffness, n: usize) -> Check {
    let abs = format!("/{GEOMETRIC_STIFFNESS_NODAL}");
    check_len(
        &abs,
        g.matrices.len(),
        GEOMETRIC_CASES.len(),
        "one matrix per load case",
    )?;
    for (name, m) in GEOMETRIC_CASES.iter().zip(&g.matrices) {
        let ds = format!("{abs}/{name}");
        check_csr(&ds, m, n, n)?;
        check_finite(&format!("{ds}/data"), &m.data)?;
        let asym = asymmetry(m);
        let big = m.data.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        if asym > SYMMETRY_TOL * big {
            return fail(
                ds,
                format!("is not symmetric (max |H − Hᵀ| = {asym:e}, max |H| = {big:e})"),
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

/// max |H_ij − H_ji| over the stored entries (an entry without its transpose counts fully).
fn asymmetry(m: &Csr) -> f64 {
    let value = |i: usize, j: usize| {
        let (a, b) = (m.indptr[i], m.indptr[i + 1]);
        m.indices[a..b]
            .binary_search(&j)
            .map_or(0.0, |k| m.data[a + k])
    };
    let mut worst = 0.0f64;
    for i in 0..m.nrows {
        for k in m.indptr[i]..m.indptr[i + 1] {
            let j = m.indices[k];
            worst = worst.max((m.data[k] - value(j, i)).abs());
        }
    }
    worst
}

impl BodyReader {
    /// True if the file has `/geometric_stiffness_nodal`.
    pub fn has_nodal_geometric_stiffness(&self) -> bool {
        self.file.link_exists(GEOMETRIC_STIFFNESS_NODAL)
    }

    /// The full-order geometric stiffness (`/geometric_stiffness_nodal`), or `None` if the file
    /// has none.
    pub fn nodal_geometric_stiffness(&self) -> Result<Option<NodalGeometricStiffness>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{GEOMETRIC_STIFFNESS_NODAL}");
        let Some(g) = ctx.optional_group(&self.file, GEOMETRIC_STIFFNESS_NODAL, &abs)? else {
            return Ok(None);
        };
        let matrices = GEOMETRIC_CASES
            .iter()
            .map(|name| self.csr(&g, &abs, name))
            .collect::<Result<Vec<_>, _>>()?;
        let sup_abs = format!("{abs}@{ATTR_SUPPORT}");
        let support = ctx.attr_string(&ctx.attr(&g, ATTR_SUPPORT, &sup_abs)?, &sup_abs)?;
        let res_abs = format!("{abs}@{ATTR_STATIC_RESIDUAL}");
        let static_residual =
            ctx.attr_f64(&ctx.attr(&g, ATTR_STATIC_RESIDUAL, &res_abs)?, &res_abs)?;
        let out = NodalGeometricStiffness {
            matrices,
            support,
            static_residual,
        };
        check_nodal(&out, self.node_count()?).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(Some(out))
    }
}
