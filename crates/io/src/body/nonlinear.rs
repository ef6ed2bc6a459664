//! `/nonlinear`: what the total-Lagrangian (Saint Venant–Kirchhoff) formulation `nonlinear`
//! needs from the elements (docs/theory.md §10.2): per element its nodes and Lamé constants,
//! per quadrature point the weight w·det J and the reference gradients ∂N_a/∂X of the shape
//! functions. The runtime evaluates the elastic force and tangent from these alone (it knows no
//! shape functions or quadrature rules). Schema, writing, reading and the consistency check.

use hdf5::File;

use super::error::BodyError;
use super::h5write::{dataset_1d, dataset_2d, str_attr};
use super::read::BodyReader;
use super::validate::{check_finite, check_len, check_text, fail, Check};
use super::write::{at, create_group, WriteResult};

/// Group name.
pub const NONLINEAR: &str = "nonlinear";
/// Dataset: start of each element's nodes in `connectivity` (n_elements + 1).
pub const NL_NODE_OFFSETS: &str = "node_offsets";
/// Dataset: the elements' node indices (rows of `/mesh/nodes`), element after element.
pub const NL_CONNECTIVITY: &str = "connectivity";
/// Dataset: start of each element's quadrature points in `weights` (n_elements + 1).
pub const NL_POINT_OFFSETS: &str = "point_offsets";
/// Dataset: w·det J of every quadrature point \[m³\].
pub const NL_WEIGHTS: &str = "weights";
/// Dataset (rows × 3): ∂N_a/∂X at every point of every element, point-major then node \[1/m\].
pub const NL_GRADIENTS: &str = "gradients";
/// Dataset (n_elements × 2): Lamé constants λ, μ of every element \[Pa\].
pub const NL_LAME: &str = "lame";
/// Attribute: which quadrature rule the points are (text).
pub const ATTR_NL_RULE: &str = "rule";

/// The element tables of `/nonlinear` (docs/body-format.md).
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearElements {
    /// Start of element e's nodes in `connectivity` (n_elements + 1 entries, first 0).
    pub node_offsets: Vec<u64>,
    /// Node indices, element after element.
    pub connectivity: Vec<u32>,
    /// Start of element e's quadrature points (n_elements + 1 entries, first 0).
    pub point_offsets: Vec<u64>,
    /// w·det J per quadrature point \[m³\].
    pub weights: Vec<f64>,
    /// ∂N_a/∂X per point and node of the element (point-major), \[1/m\].
    pub gradients: Vec<[f64; 3]>,
    /// (λ, μ) per element \[Pa\].
    pub lame: Vec<[f64; 2]>,
    /// The quadrature rule, in words (e.g. "the stiffness rule of each family").
    pub rule: String,
}

impl NonlinearElements {
    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.lame.len()
    }

    /// Node indices of element `e`.
    pub fn nodes(&self, e: usize) -> &[u32] {
        &self.connectivity[self.node_offsets[e] as usize..self.node_offsets[e + 1] as usize]
    }

    /// The range of element `e`'s points in `weights`.
    pub fn points(&self, e: usize) -> std::ops::Range<usize> {
        self.point_offsets[e] as usize..self.point_offsets[e + 1] as usize
    }

    /// The first row of element `e`'s gradients: Σ over earlier elements of points × nodes.
    pub fn gradient_offsets(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.n_elements() + 1);
        let mut at = 0;
        out.push(0);
        for e in 0..self.n_elements() {
            at += self.points(e).len() * self.nodes(e).len();
            out.push(at);
        }
        out
    }
}

/// Writes `/nonlinear` (checked beforehand).
pub(super) fn write_nonlinear(file: &File, t: &NonlinearElements) -> WriteResult {
    let abs = format!("/{NONLINEAR}");
    let g = create_group(file, NONLINEAR, &abs)?;
    let path = |n: &str| format!("{abs}/{n}");
    dataset_1d(&g, NL_NODE_OFFSETS, &t.node_offsets).map_err(at(path(NL_NODE_OFFSETS)))?;
    dataset_1d(&g, NL_CONNECTIVITY, &t.connectivity).map_err(at(path(NL_CONNECTIVITY)))?;
    dataset_1d(&g, NL_POINT_OFFSETS, &t.point_offsets).map_err(at(path(NL_POINT_OFFSETS)))?;
    dataset_1d(&g, NL_WEIGHTS, &t.weights).map_err(at(path(NL_WEIGHTS)))?;
    let grads: Vec<f64> = t.gradients.iter().flatten().copied().collect();
    dataset_2d(&g, NL_GRADIENTS, &grads, t.gradients.len(), 3, None)
        .map_err(at(path(NL_GRADIENTS)))?;
    let lame: Vec<f64> = t.lame.iter().flatten().copied().collect();
    dataset_2d(&g, NL_LAME, &lame, t.lame.len(), 2, None).map_err(at(path(NL_LAME)))?;
    str_attr(&g, ATTR_NL_RULE, &t.rule).map_err(at(format!("{abs}@{ATTR_NL_RULE}")))
}

fn check_offsets(ds: &str, offsets: &[u64], n: usize, total: usize) -> Check {
    check_len(ds, offsets.len(), n + 1, "n_elements + 1 offsets")?;
    if offsets.first() != Some(&0) || offsets.last() != Some(&(total as u64)) {
        return fail(
            ds,
            format!("must run from 0 to {total} (the length of the indexed dataset)"),
        );
    }
    if let Some(e) = offsets.windows(2).position(|w| w[1] <= w[0]) {
        return fail(
            ds,
            format!("element {e} has no entries (offsets must increase)"),
        );
    }
    Ok(())
}

/// Checks the part: offsets that cover their datasets, node indices below `n_nodes`, finite
/// positive weights, finite gradients, Lamé constants with μ > 0 and 3λ + 2μ > 0.
pub(crate) fn check_nonlinear(t: &NonlinearElements, n_nodes: usize) -> Check {
    let abs = format!("/{NONLINEAR}");
    let path = |n: &str| format!("{abs}/{n}");
    let ne = t.lame.len();
    check_offsets(
        &path(NL_NODE_OFFSETS),
        &t.node_offsets,
        ne,
        t.connectivity.len(),
    )?;
    check_offsets(
        &path(NL_POINT_OFFSETS),
        &t.point_offsets,
        ne,
        t.weights.len(),
    )?;
    if let Some(&i) = t.connectivity.iter().find(|&&i| i as usize >= n_nodes) {
        return fail(
            path(NL_CONNECTIVITY),
            format!("node index {i} is not below the {n_nodes} nodes of /mesh/nodes"),
        );
    }
    let rows = *t.gradient_offsets().last().unwrap_or(&0);
    check_len(
        &path(NL_GRADIENTS),
        t.gradients.len(),
        rows,
        "points × nodes rows of every element",
    )?;
    check_finite(&path(NL_WEIGHTS), &t.weights)?;
    if let Some(p) = t.weights.iter().position(|w| *w <= 0.0) {
        return fail(
            path(NL_WEIGHTS),
            format!(
                "point {p} has w·det J = {:e} ≤ 0 (an inverted element)",
                t.weights[p]
            ),
        );
    }
    let flat: Vec<f64> = t.gradients.iter().flatten().copied().collect();
    check_finite(&path(NL_GRADIENTS), &flat)?;
    for (e, [l, m]) in t.lame.iter().enumerate() {
        if !(l.is_finite() && m.is_finite() && *m > 0.0 && 3.0 * l + 2.0 * m > 0.0) {
            return fail(
                path(NL_LAME),
                format!("element {e} has λ = {l:e}, μ = {m:e} Pa: need μ > 0 and 3λ + 2μ > 0"),
            );
        }
    }
    check_text(&format!("{abs}@{ATTR_NL_RULE}"), &t.rule)
}

impl BodyReader {
    /// True if the file has `/nonlinear`.
    pub fn has_nonlinear(&self) -> bool {
        self.file.link_exists(NONLINEAR)
    }

    /// The element tables of the nonlinear formulation (`/nonlinear`), or `None` if the file
    /// has none.
    pub fn nonlinear(&self) -> Result<Option<NonlinearElements>, BodyError> {
        let ctx = &self.ctx;
        let abs = format!("/{NONLINEAR}");
        let Some(g) = ctx.optional_group(&self.file, NONLINEAR, &abs)? else {
            return Ok(None);
        };
        let path = |n: &str| format!("{abs}/{n}");
        let ints_u64 = |name: &str| -> Result<Vec<u64>, BodyError> {
            let p = path(name);
            Ok(ctx.ints::<u64>(&ctx.dataset(&g, name, &p)?, 1, &p)?.0)
        };
        let node_offsets = ints_u64(NL_NODE_OFFSETS)?;
        let point_offsets = ints_u64(NL_POINT_OFFSETS)?;
        let p = path(NL_CONNECTIVITY);
        let connectivity = ctx
            .ints::<u32>(&ctx.dataset(&g, NL_CONNECTIVITY, &p)?, 1, &p)?
            .0;
        let p = path(NL_WEIGHTS);
        let weights = ctx.floats_1d(&ctx.dataset(&g, NL_WEIGHTS, &p)?, &p)?;
        let p = path(NL_GRADIENTS);
        let (grads, _, cols) = ctx.floats_2d(&ctx.dataset(&g, NL_GRADIENTS, &p)?, &p)?;
        if cols != 3 {
            return Err(ctx.bad(
                &p,
                format!("has {cols} columns; expected 3 (∂N/∂X, ∂N/∂Y, ∂N/∂Z)"),
            ));
        }
        let p = path(NL_LAME);
        let (lame, _, cols) = ctx.floats_2d(&ctx.dataset(&g, NL_LAME, &p)?, &p)?;
        if cols != 2 {
            return Err(ctx.bad(&p, format!("has {cols} columns; expected 2 (λ, μ)")));
        }
        let p = format!("{abs}@{ATTR_NL_RULE}");
        let rule = ctx.attr_string(&ctx.attr(&g, ATTR_NL_RULE, &p)?, &p)?;
        let out = NonlinearElements {
            node_offsets,
            connectivity,
            point_offsets,
            weights,
            gradients: grads.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            lame: lame.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
            rule,
        };
        check_nonlinear(&out, self.node_count()?).map_err(|e| ctx.bad(&e.dataset, e.reason))?;
        Ok(Some(out))
    }
}
