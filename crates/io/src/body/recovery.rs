//! `/stress_recovery`: the sparse nodal stress- and strain-recovery operators of a body
//! (σ_nodal = S c̄_f, ε_nodal = E c̄_f; docs/theory.md §13.7), for the runtime's `stress`,
//! `von_mises`, `principal_stress` and `strain` outputs of any formulation. Schema, writing,
//! reading (whole, or only the rows of some nodes) and the consistency check.

use hdf5::File;

use super::error::BodyError;
use super::h5write::str_attr;
use super::names::*;
use super::read::BodyReader;
use super::schema::Csr;
use super::validate::{check_csr, check_finite, check_text, fail, Check};
use super::write::{at, create_group, write_csr, WriteResult};

/// Group name of the recovery operators.
pub const STRESS_RECOVERY: &str = "stress_recovery";
/// CSR group of S (6n × 3n, Pa/m).
pub const RECOVERY_STRESS: &str = "stress";
/// CSR group of E (6n × 3n, 1/m).
pub const RECOVERY_STRAIN: &str = "strain";
/// Attribute naming the strain components and their shear convention.
pub const ATTR_STRAIN_COMPONENTS: &str = "strain_components";
/// Value of `@strain_components`: engineering shear strains γ = 2ε.
pub const STRAIN_COMPONENTS: &str = "xx yy zz yz xz xy (engineering shear: gamma = 2 eps)";

/// Nodal stress- and strain-recovery operators (`/stress_recovery`). Row `6i + c` of either
/// operator is component c (xx yy zz yz xz xy) at node i; column `3j + d` is direction d of
/// node j of the elastic displacement in body axes c̄_f (interleaved DOFs).
#[derive(Debug, Clone, PartialEq)]
pub struct StressRecovery {
    /// S \[Pa/m\]: σ_nodal = S c̄_f, per-region nodal averaging included.
    pub stress: Csr,
    /// E \[1/m\]: ε_nodal = E c̄_f (engineering shear γ = 2ε in the last three rows of a node).
    pub strain: Csr,
    /// How element values were averaged at shared nodes (same text as `/stress@averaging`).
    pub averaging: String,
}

/// The rows of the recovery operators that belong to some nodes (what one output needs).
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryRows {
    /// S rows `6i … 6i+5` of each node i asked for, in that order (6k × 3n) \[Pa/m\].
    pub stress: Csr,
    /// E rows of the same nodes (6k × 3n) \[1/m\].
    pub strain: Csr,
}

/// Rows `6i … 6i+5` of `csr` for each node i of `nodes`, in that order.
pub fn node_rows(csr: &Csr, nodes: &[usize]) -> Csr {
    let mut out = Csr {
        nrows: 6 * nodes.len(),
        ncols: csr.ncols,
        indptr: vec![0],
        indices: Vec::new(),
        data: Vec::new(),
    };
    for &i in nodes {
        for r in 6 * i..6 * i + 6 {
            let (a, b) = (csr.indptr[r], csr.indptr[r + 1]);
            out.indices.extend_from_slice(&csr.indices[a..b]);
            out.data.extend_from_slice(&csr.data[a..b]);
            out.indptr.push(out.data.len());
        }
    }
    out
}

/// Writes `/stress_recovery` (checked beforehand).
pub(super) fn write_recovery(file: &File, rec: &StressRecovery) -> WriteResult {
    let abs = format!("/{STRESS_RECOVERY}");
    let g = create_group(file, STRESS_RECOVERY, &abs)?;
    write_csr(&g, &abs, RECOVERY_STRESS, &rec.stress)?;
    write_csr(&g, &abs, RECOVERY_STRAIN, &rec.strain)?;
    str_attr(&g, ATTR_COMPONENTS, STRESS_COMPONENTS)
        .map_err(at(format!("{abs}@{ATTR_COMPONENTS}")))?;
    str_attr(&g, ATTR_STRAIN_COMPONENTS, STRAIN_COMPONENTS)
        .map_err(at(format!("{abs}@{ATTR_STRAIN_COMPONENTS}")))?;
    str_attr(&g, ATTR_AVERAGING, &rec.averaging).map_err(at(format!("{abs}@{ATTR_AVERAGING}")))
}

/// Checks both operators: 6n × 3n CSR structure, finite values, a non-empty averaging text.
pub(crate) fn check_recovery(rec: &StressRecovery, n: usize) -> Check {
    let abs = format!("/{STRESS_RECOVERY}");
    for (name, csr) in [
        (RECOVERY_STRESS, &rec.stress),
        (RECOVERY_STRAIN, &rec.strain),
    ] {
        let ds = format!("{abs}/{name}");
        check_csr(&ds, csr, 6 * n, 3 * n)?;
        check_finite(&format!("{ds}/{DATA}"), &csr.data)?;
    }
    let avg = format!("{abs}@{ATTR_AVERAGING}");
    check_text(&avg, &rec.averaging)?;
    if rec.averaging.is_empty() {
        return fail(
            avg,
            "is empty; say how element values were averaged at the nodes",
        );
    }
    Ok(())
}

impl BodyReader {
    /// True if the file has `/stress_recovery`.
    pub fn has_stress_recovery(&self) -> bool {
        self.file.link_exists(STRESS_RECOVERY)
    }

    /// True if the file has stress modes (`/stress`), without reading them.
    pub fn has_stress_modes(&self) -> bool {
        self.file.link_exists(STRESS)
    }

    /// The recovery operators (`/stress_recovery`), or `None` if the file has none.
    pub fn stress_recovery(&self) -> Result<Option<StressRecovery>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{STRESS_RECOVERY}");
        let Some(g) = ctx.optional_group(&self.file, STRESS_RECOVERY, &abs)? else {
            return Ok(None);
        };
        let stress = self.csr(&g, &abs, RECOVERY_STRESS)?;
        let strain = self.csr(&g, &abs, RECOVERY_STRAIN)?;
        for (key, expected) in [
            (ATTR_COMPONENTS, STRESS_COMPONENTS),
            (ATTR_STRAIN_COMPONENTS, STRAIN_COMPONENTS),
        ] {
            let a_abs = format!("{abs}@{key}");
            let text = ctx.attr_string(&ctx.attr(&g, key, &a_abs)?, &a_abs)?;
            if text != expected {
                return Err(ctx.bad(&a_abs, format!("is {text:?}, expected {expected:?}")));
            }
        }
        let avg_abs = format!("{abs}@{ATTR_AVERAGING}");
        let averaging = ctx.attr_string(&ctx.attr(&g, ATTR_AVERAGING, &avg_abs)?, &avg_abs)?;
        let rec = StressRecovery {
            stress,
            strain,
            averaging,
        };
        let n = rec.stress.nrows / 6;
        check_recovery(&rec, n).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(Some(rec))
    }

    /// The rows of S and E of the mesh nodes `nodes` (in that order), or `None` if the file
    /// has no `/stress_recovery`. Reads only those rows (HDF5 hyperslabs of `indices` and
    /// `data`, node by node) unless the nodes are a good part of the mesh, when one read of the
    /// whole operators is faster. An error names a node beyond the operators' rows.
    pub fn stress_recovery_rows(&self, nodes: &[usize]) -> Result<Option<RecoveryRows>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{STRESS_RECOVERY}");
        let Some(g) = ctx.optional_group(&self.file, STRESS_RECOVERY, &abs)? else {
            return Ok(None);
        };
        let n = self.csr_rows_count(&g, &abs, RECOVERY_STRESS)? / 6;
        if let Some(&i) = nodes.iter().find(|&&i| i >= n) {
            return Err(self.ctx.bad(
                &format!("/{STRESS_RECOVERY}/{RECOVERY_STRESS}"),
                format!(
                    "has no node {i}: node indices are 0 … {}",
                    n.saturating_sub(1)
                ),
            ));
        }
        if 4 * nodes.len() > n {
            let rec = self
                .stress_recovery()?
                .expect("the group exists (checked above)");
            return Ok(Some(RecoveryRows {
                stress: node_rows(&rec.stress, nodes),
                strain: node_rows(&rec.strain, nodes),
            }));
        }
        Ok(Some(RecoveryRows {
            stress: self.csr_node_rows(&g, &abs, RECOVERY_STRESS, nodes)?,
            strain: self.csr_node_rows(&g, &abs, RECOVERY_STRAIN, nodes)?,
        }))
    }

    /// Rows of the CSR group `name` (its `@shape`'s first entry).
    fn csr_rows_count(
        &self,
        parent: &hdf5::Group,
        parent_abs: &str,
        name: &str,
    ) -> Result<usize, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("{parent_abs}/{name}");
        let g = ctx.group(parent, name, &abs)?;
        let shape_abs = format!("{abs}@{ATTR_SHAPE}");
        let shape = ctx
            .attr(&g, ATTR_SHAPE, &shape_abs)?
            .read_raw::<u64>()
            .map_err(ctx.h5(&shape_abs))?;
        match shape[..] {
            [rows, _] => usize::try_from(rows).map_err(|_| ctx.bad(&shape_abs, "too large")),
            _ => Err(ctx.bad(&shape_abs, format!("is {shape:?}, expected [nrows, ncols]"))),
        }
    }

    /// Rows `6i … 6i+5` of the CSR group `name` for each node i of `nodes`, read as hyperslabs
    /// (the whole `indptr`, then per node its slice of `indices` and `data`); checked as a CSR
    /// of 6·nodes rows.
    fn csr_node_rows(
        &self,
        parent: &hdf5::Group,
        parent_abs: &str,
        name: &str,
        nodes: &[usize],
    ) -> Result<Csr, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("{parent_abs}/{name}");
        let g = ctx.group(parent, name, &abs)?;
        let shape_abs = format!("{abs}@{ATTR_SHAPE}");
        let shape = ctx
            .attr(&g, ATTR_SHAPE, &shape_abs)?
            .read_raw::<u64>()
            .map_err(ctx.h5(&shape_abs))?;
        let [nrows, ncols] = shape[..] else {
            return Err(ctx.bad(&shape_abs, format!("is {shape:?}, expected [nrows, ncols]")));
        };
        let (nrows, ncols) = (nrows as usize, ncols as usize);
        let p = format!("{abs}/{INDPTR}");
        let indptr = ctx.ints::<usize>(&ctx.dataset(&g, INDPTR, &p)?, 1, &p)?.0;
        if indptr.len() != nrows + 1 {
            return Err(ctx.bad(
                &p,
                format!("has {} entries, expected {}", indptr.len(), nrows + 1),
            ));
        }
        let pi = format!("{abs}/{INDICES}");
        let pd = format!("{abs}/{DATA}");
        let ds_i = ctx.dataset(&g, INDICES, &pi)?;
        let ds_d = ctx.dataset(&g, DATA, &pd)?;
        let mut out = Csr {
            nrows: 6 * nodes.len(),
            ncols,
            indptr: vec![0],
            indices: Vec::new(),
            data: Vec::new(),
        };
        for &i in nodes {
            let (a, b) = (indptr[6 * i], indptr[6 * i + 6]);
            if a > b {
                return Err(ctx.bad(&p, format!("decreases in the rows of node #{i}")));
            }
            let idx = ds_i.read_slice_1d::<u64, _>(a..b).map_err(ctx.h5(&pi))?;
            let val = ds_d.read_slice_1d::<f64, _>(a..b).map_err(ctx.h5(&pd))?;
            out.indices.extend(idx.iter().map(|&c| c as usize));
            out.data.extend(val.iter().copied());
            for r in 6 * i + 1..=6 * i + 6 {
                out.indptr
                    .push(out.indptr.last().copied().unwrap_or(0) + indptr[r] - indptr[r - 1]);
            }
        }
        check_csr(&abs, &out, out.nrows, out.ncols).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        check_finite(&pd, &out.data).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(out)
    }
}
