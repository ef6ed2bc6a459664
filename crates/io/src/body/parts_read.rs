//! Reading the optional parts one at a time: root attribute `uses`, `/interfaces`,
//! `/invariants/ffrf`, `/invariants/gcms`, `/stress`. Each method reads only its group.

use hdf5::{Dataset, Group, Location};

use super::error::BodyError;
use super::h5read::Ctx;
use super::names::*;
use super::parts_schema::{
    FfrfInvariantsData, GcmsData, InterfaceData, InterfaceKind, LumpedFfrfData, StressModes,
};
use super::parts_validate::{check_ffrf, check_ffrf_lumped, check_uses};
use super::read::BodyReader;

impl BodyReader {
    /// Formulations the file was made for (root attribute `uses`); empty if not written.
    pub fn uses(&self) -> Result<Vec<String>, BodyError> {
        let Some(text) = self.root_string(ATTR_USES)? else {
            return Ok(Vec::new());
        };
        let uses: Vec<String> = text.split(',').map(|u| u.trim().to_string()).collect();
        check_uses(&uses).map_err(|p| self.ctx.bad(&p.dataset, p.reason))?;
        Ok(uses)
    }

    fn interfaces_group(&self) -> Result<Option<Group>, BodyError> {
        self.ctx
            .optional_group(&self.file, INTERFACES, "/interfaces")
    }

    /// Names of the interfaces, sorted; empty if the file has none.
    pub fn interface_names(&self) -> Result<Vec<String>, BodyError> {
        let Some(g) = self.interfaces_group()? else {
            return Ok(Vec::new());
        };
        let mut names = g.member_names().map_err(self.ctx.h5("/interfaces"))?;
        names.sort();
        Ok(names)
    }

    /// Interface `name` (`/interfaces/<name>`); the error lists the interfaces there are.
    pub fn interface(&self, name: &str) -> Result<InterfaceData, BodyError> {
        let group = self.interfaces_group()?;
        let found = group
            .as_ref()
            .filter(|g| !name.is_empty() && !name.contains('/') && g.link_exists(name));
        let Some(g) = found else {
            return Err(BodyError::NoSuchInterface {
                path: self.ctx.path.clone(),
                name: name.to_string(),
                available: self.interface_names()?,
            });
        };
        read_interface(&self.ctx, g, name)
    }

    /// All interfaces, sorted by name; empty if the file has none.
    pub fn interfaces(&self) -> Result<Vec<InterfaceData>, BodyError> {
        let Some(g) = self.interfaces_group()? else {
            return Ok(Vec::new());
        };
        self.interface_names()?
            .iter()
            .map(|name| read_interface(&self.ctx, &g, name))
            .collect()
    }

    fn invariants_part(&self, name: &str, abs: &str) -> Result<Option<Group>, BodyError> {
        let Some(g) = self
            .ctx
            .optional_group(&self.file, INVARIANTS, "/invariants")?
        else {
            return Ok(None);
        };
        self.ctx.optional_group(&g, name, abs)
    }

    /// FFRF invariants (`/invariants/ffrf`), or `None` if the file has none.
    pub fn ffrf_invariants(&self) -> Result<Option<FfrfInvariantsData>, BodyError> {
        let abs = format!("/{INVARIANTS}/{FFRF}");
        let Some(g) = self.invariants_part(FFRF, &abs)? else {
            return Ok(None);
        };
        let inv = self.grams(&g, &abs)?;
        // the same checks as on writing: finite values, positive mass (a NaN here would
        // otherwise surface as a "diverged" simulation)
        check_ffrf(&inv, None).map_err(|p| self.ctx.bad(&p.dataset, p.reason))?;
        Ok(Some(inv))
    }

    /// FFRF invariants of a lumped mass (`/invariants/ffrf_lumped`: Grams, nodal masses,
    /// rule), or `None` if the file has none.
    pub fn ffrf_lumped(&self) -> Result<Option<LumpedFfrfData>, BodyError> {
        let abs = format!("/{INVARIANTS}/{FFRF_LUMPED}");
        let Some(g) = self.invariants_part(FFRF_LUMPED, &abs)? else {
            return Ok(None);
        };
        let ctx = &self.ctx;
        let invariants = self.grams(&g, &abs)?;
        let masses_abs = format!("{abs}/{NODAL_MASSES}");
        let nodal_masses =
            ctx.floats_1d(&ctx.dataset(&g, NODAL_MASSES, &masses_abs)?, &masses_abs)?;
        let rule_abs = format!("{abs}@{ATTR_LUMPING}");
        let lumping = ctx.attr_string(&ctx.attr(&g, ATTR_LUMPING, &rule_abs)?, &rule_abs)?;
        let lumped = LumpedFfrfData {
            lumping,
            nodal_masses,
            invariants,
        };
        check_ffrf_lumped(&lumped, None, None).map_err(|p| ctx.bad(&p.dataset, p.reason))?;
        Ok(Some(lumped))
    }

    /// The Gram datasets and attributes of an FFRF invariants group `g` at `abs`.
    fn grams(&self, g: &Group, abs: &str) -> Result<FfrfInvariantsData, BodyError> {
        let ctx = &self.ctx;
        let m_abs = format!("{abs}@{ATTR_N_MODES}");
        let m = attr_count(ctx, g, ATTR_N_MODES, &m_abs)?;
        let part = Part { ctx, g, abs };
        let mass = part.floats(MASS, &[])?.remove(0);
        Ok(FfrfInvariantsData {
            m,
            mass,
            first_moment: part.floats(FIRST_MOMENT, &[3])?,
            second_moment: part.floats(SECOND_MOMENT, &[3, 3])?,
            inertia: part.floats(INERTIA, &[3, 3])?,
            phit_psi: part.floats(PHIT_PSI, &[3, m])?,
            x_psi: part.floats(X_PSI, &[9, m])?,
            psi_psi: part.floats(PSI_PSI, &[9, m, m])?,
            frame_origin: attr_point(ctx, g, ATTR_FRAME_ORIGIN, abs)?,
        })
    }

    /// GCMS fields and matrices (`/invariants/gcms`), or `None` if the file has none.
    pub fn gcms(&self) -> Result<Option<GcmsData>, BodyError> {
        let abs = format!("/{INVARIANTS}/{GCMS}");
        let Some(g) = self.invariants_part(GCMS, &abs)? else {
            return Ok(None);
        };
        let ctx = &self.ctx;
        let part = Part {
            ctx,
            g: &g,
            abs: &abs,
        };
        let fields_abs = format!("{abs}/{FIELDS}");
        let (fields, shape) = ctx.floats(&ctx.dataset(&g, FIELDS, &fields_abs)?, 2, &fields_abs)?;
        let (n, s) = (shape[0], shape[1]);
        let names_abs = format!("{abs}/{FIELD_NAMES}");
        let field_names = ctx.strings_1d(&ctx.dataset(&g, FIELD_NAMES, &names_abs)?, &names_abs)?;
        if field_names.len() != s {
            return Err(ctx.bad(
                &names_abs,
                format!(
                    "length {}, expected {s} (one per column of {fields_abs})",
                    field_names.len()
                ),
            ));
        }
        let a = |name: &str| format!("{abs}@{name}");
        let f64_attr = |name: &str| ctx.attr_f64(&ctx.attr(&g, name, &a(name))?, &a(name));
        let u32_attr = |name: &str| {
            let v = ctx.attr_i64(&ctx.attr(&g, name, &a(name))?, &a(name))?;
            u32::try_from(v).map_err(|_| ctx.bad(&a(name), format!("is {v}, expected 0 … 2³²−1")))
        };
        Ok(Some(GcmsData {
            n_nodes: n,
            n_fields: s,
            fields,
            field_names,
            mass: part.floats(MASS, &[s, s])?,
            stiffness: part.floats(STIFFNESS, &[3 * s, 3 * s])?,
            gravity: part.floats(GRAVITY, &[s])?,
            reference_node: u32_attr(ATTR_REFERENCE_NODE)?,
            length_scale: f64_attr(ATTR_LENGTH_SCALE)?,
            cond_before: f64_attr(ATTR_COND_BEFORE)?,
            cond_after: f64_attr(ATTR_COND_AFTER)?,
            removed_fields: u32_attr(ATTR_REMOVED_FIELDS)?,
            dependence_tol: f64_attr(ATTR_DEPENDENCE_TOL)?,
        }))
    }

    /// Nodal stress modes (`/stress`), or `None` if the file has none.
    pub fn stress(&self) -> Result<Option<StressModes>, BodyError> {
        let Some((g, ds, n, n_modes)) = self.stress_dataset()? else {
            return Ok(None);
        };
        let ctx = &self.ctx;
        let abs = format!("/{STRESS}");
        let (data, _) = ctx.floats(&ds, 2, &format!("{abs}/{STRESS_MODES}"))?;
        let avg_abs = format!("{abs}@{ATTR_AVERAGING}");
        let averaging = ctx.attr_string(&ctx.attr(&g, ATTR_AVERAGING, &avg_abs)?, &avg_abs)?;
        Ok(Some(StressModes {
            n_nodes: n,
            n_modes,
            data,
            averaging,
        }))
    }

    /// Number of stress modes in `/stress/modes` (checked as [`BodyReader::stress`] checks
    /// them), or `None` if the file has none; reads no values.
    pub fn stress_mode_count(&self) -> Result<Option<usize>, BodyError> {
        Ok(self.stress_dataset()?.map(|(_, _, _, m)| m))
    }

    /// The stress-mode rows of the mesh nodes `nodes` (in that order) for the first `k` modes:
    /// `nodes.len() × k × 6` values, `[p, j, c]` = component c (`@components` order) of mode j
    /// at node `nodes[p]` \[Pa per unit modal coordinate\], or `None` if the file has no
    /// `/stress`. Reads only the first `k` modes of the rows from the first to the last node
    /// asked for, in bands of at most 4096 rows (HDF5 hyperslabs): a few scattered
    /// nodes cost a few small reads, never the whole dataset. An error names a node beyond the
    /// rows, or `k` above the modes stored.
    pub fn stress_mode_rows(
        &self,
        nodes: &[usize],
        k: usize,
    ) -> Result<Option<Vec<f64>>, BodyError> {
        let Some((_, ds, n, stored)) = self.stress_dataset()? else {
            return Ok(None);
        };
        let ctx = &self.ctx;
        let abs = format!("/{STRESS}/{STRESS_MODES}");
        if k > stored {
            return Err(ctx.bad(&abs, format!("has {stored} modes; {k} were asked for")));
        }
        if let Some(&i) = nodes.iter().find(|&&i| i >= n) {
            return Err(ctx.bad(
                &abs,
                format!(
                    "has no node {i}: node indices are 0 … {}",
                    n.saturating_sub(1)
                ),
            ));
        }
        let w = 6 * k;
        let mut out = vec![0.0; w * nodes.len()];
        if k == 0 {
            return Ok(Some(out));
        }
        // nodes in row order, read as bands of at most STRESS_BAND consecutive rows (the
        // first to the last node asked for in the band): few reads, never the whole dataset
        let mut order: Vec<usize> = (0..nodes.len()).collect();
        order.sort_by_key(|&p| nodes[p]);
        let mut q = 0;
        while q < order.len() {
            let first = nodes[order[q]];
            let r = q + order[q..].partition_point(|&p| nodes[p] < first + STRESS_BAND);
            let last = nodes[order[r - 1]];
            let band = ds
                .read_slice_2d::<f64, _>((first..last + 1, 0..w))
                .map_err(ctx.h5(&abs))?;
            let band = band.as_standard_layout();
            let band = band.as_slice().expect("standard layout");
            for &p in &order[q..r] {
                let i = nodes[p] - first;
                out[p * w..(p + 1) * w].copy_from_slice(&band[i * w..(i + 1) * w]);
            }
            q = r;
        }
        Ok(Some(out))
    }

    /// `/stress` and its `modes` dataset, checked (six columns per mode, `@components` as
    /// written), with the node count n and the mode count; `None` if the file has no `/stress`.
    fn stress_dataset(&self) -> Result<Option<(Group, Dataset, usize, usize)>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{STRESS}");
        let Some(g) = ctx.optional_group(&self.file, STRESS, &abs)? else {
            return Ok(None);
        };
        let ds_abs = format!("{abs}/{STRESS_MODES}");
        let ds = ctx.dataset(&g, STRESS_MODES, &ds_abs)?;
        let shape = ctx.shape(&ds, 2, &ds_abs)?;
        let (n, cols) = (shape[0], shape[1]);
        if cols % 6 != 0 {
            return Err(ctx.bad(
                &ds_abs,
                format!("has {cols} columns, not a multiple of 6 (six components per mode)"),
            ));
        }
        let comp_abs = format!("{abs}@{ATTR_COMPONENTS}");
        let components = ctx.attr_string(&ctx.attr(&g, ATTR_COMPONENTS, &comp_abs)?, &comp_abs)?;
        if components != STRESS_COMPONENTS {
            return Err(ctx.bad(
                &comp_abs,
                format!("is {components:?}, expected {STRESS_COMPONENTS:?}"),
            ));
        }
        Ok(Some((g, ds, n, cols / 6)))
    }
}

/// Rows of `/stress/modes` one read of [`BodyReader::stress_mode_rows`] spans at most (the
/// writer's chunk height).
const STRESS_BAND: usize = 4096;

/// A group being read: float datasets of a required shape.
struct Part<'a> {
    ctx: &'a Ctx,
    g: &'a Group,
    abs: &'a str,
}

impl Part<'_> {
    /// Float dataset `name` of exactly `shape` (row-major data).
    fn floats(&self, name: &str, shape: &[usize]) -> Result<Vec<f64>, BodyError> {
        let abs = format!("{}/{name}", self.abs);
        let ds: Dataset = self.ctx.dataset(self.g, name, &abs)?;
        let (data, found) = self.ctx.floats(&ds, shape.len(), &abs)?;
        if found != shape {
            return Err(self
                .ctx
                .bad(&abs, format!("has shape {found:?}, expected {shape:?}")));
        }
        Ok(data)
    }
}

/// A scalar non-negative integer attribute as a count.
fn attr_count(ctx: &Ctx, loc: &Location, name: &str, abs: &str) -> Result<usize, BodyError> {
    let v = ctx.attr_i64(&ctx.attr(loc, name, abs)?, abs)?;
    usize::try_from(v).map_err(|_| ctx.bad(abs, format!("is {v}, expected a count ≥ 0")))
}

/// A 3-vector float attribute of the group `group_abs`.
fn attr_point(
    ctx: &Ctx,
    loc: &Location,
    name: &str,
    group_abs: &str,
) -> Result<[f64; 3], BodyError> {
    let abs = format!("{group_abs}@{name}");
    let v = ctx.attr_f64s(&ctx.attr(loc, name, &abs)?, 3, &abs)?;
    Ok([v[0], v[1], v[2]])
}

fn read_interface(ctx: &Ctx, interfaces: &Group, name: &str) -> Result<InterfaceData, BodyError> {
    let abs = format!("/{INTERFACES}/{name}");
    let g = ctx.group(interfaces, name, &abs)?;
    let nodes_abs = format!("{abs}/{NODES_OF_INTERFACE}");
    let nodes = ctx
        .ints::<u32>(
            &ctx.dataset(&g, NODES_OF_INTERFACE, &nodes_abs)?,
            1,
            &nodes_abs,
        )?
        .0;
    let weights_abs = format!("{abs}/{WEIGHTS}");
    let weights = ctx.floats_1d(&ctx.dataset(&g, WEIGHTS, &weights_abs)?, &weights_abs)?;
    if weights.len() != nodes.len() {
        return Err(ctx.bad(
            &weights_abs,
            format!(
                "length {}, expected {} (one weight per node of {nodes_abs})",
                weights.len(),
                nodes.len()
            ),
        ));
    }
    let a = |attr: &str| format!("{abs}@{attr}");
    let kind_text = ctx.attr_string(&ctx.attr(&g, ATTR_KIND, &a(ATTR_KIND))?, &a(ATTR_KIND))?;
    let kind = InterfaceKind::parse(&kind_text).ok_or_else(|| {
        ctx.bad(
            &a(ATTR_KIND),
            format!("is {kind_text:?}, expected \"rbe2\" or \"rbe3\""),
        )
    })?;
    let area = ctx.attr_f64(&ctx.attr(&g, ATTR_AREA, &a(ATTR_AREA))?, &a(ATTR_AREA))?;
    let weight_rule = ctx.attr_string(
        &ctx.attr(&g, ATTR_WEIGHT_RULE, &a(ATTR_WEIGHT_RULE))?,
        &a(ATTR_WEIGHT_RULE),
    )?;
    Ok(InterfaceData {
        name: name.to_string(),
        kind,
        nodes,
        weights,
        reference_point: attr_point(ctx, &g, ATTR_REFERENCE_POINT, &abs)?,
        area,
        weight_rule,
    })
}
