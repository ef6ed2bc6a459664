//! The linearity monitor (docs/theory.md §18.9): how far each flexible body gets from the
//! small-deformation assumption of its linear strain, and the run's warnings (that figure past
//! [`LINEARITY_LIMIT`], the energy drift past [`ENERGY_DRIFT_LIMIT`], docs/theory.md §17.4).
//!
//! The figure of a body is its peak elastic displacement over its size,
//! max over t and over the probed nodes i of |uᵢ(t)| / L, with uᵢ the elastic displacement in
//! the body's own axes (what `displacement_local` records; for `linear`, which has no frame, the
//! displacement from the translated, unrotated reference, so a rotation counts) and L the largest
//! extent of the mesh's bounding box. Full-order bodies (`ffrf-full`, `acf`, `linear`) are probed
//! at every node; reduced ones (`ffrf`, `ffrf-lumped`, `fncf`, `gcms`) at the node of largest
//! amplitude of each mode of the file and the nodes nearest the eight corners of the bounding
//! box, chosen once when the scene is built; for the modal bodies (`ffrf`, `ffrf-lumped`,
//! `fncf`: uᵢ = Ψᵢ ζ) the rows Ψᵢ of those nodes are kept, so a step costs a bound
//! Σⱼ aⱼ |ζⱼ| (m flops) and, only when that bound exceeds the peak so far, the 3 × m rows of each
//! probed node. What a body file gives (size, probed nodes, rows) is read once per file and mode
//! count in a process (a study builds the same scene for every repeat). Rigid bodies have no
//! figure.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::SystemTime;

use flexbody_io::body::BodyReader;
use flexbody_io::formulation::BodyData;
use flexbody_io::scene::{Formulation as SceneFormulation, Scene};

use crate::error::RuntimeError;
use crate::integrator::State;
use crate::system::System;

/// Limit of the linearity figure (peak elastic displacement / body size, –): above it the
/// neglected quadratic strain terms change the displacement by a few per cent
/// (docs/theory.md §18.9).
pub const LINEARITY_LIMIT: f64 = 0.05;

/// Limit of the energy drift (docs/theory.md §17.3, dimensionless): above it the integrator
/// has made or lost more than 1 % of the energy that goes through the model
/// (docs/theory.md §17.4).
pub const ENERGY_DRIFT_LIMIT: f64 = 1e-2;

/// Which nodes of a flexible body the monitor looks at, and the body's size.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearityProbe {
    /// Index of the body in the system.
    pub body: usize,
    /// Body name.
    pub name: String,
    /// Largest extent of the mesh's bounding box \[m\].
    pub size: f64,
    /// Mesh nodes probed (rows of `/mesh/nodes`), ascending.
    pub nodes: Vec<usize>,
    /// For reduced FFRF bodies, the mode rows of the probed nodes (uᵢ = Ψᵢ ζ without going
    /// through the body); `None`: ask the body for the nodes' elastic displacements.
    pub modal: Option<ModalRows>,
}

/// The rows Ψᵢ of the probed nodes of a reduced FFRF body, and a bound per mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalRows {
    /// Modes m (the body's modal coordinates ζ).
    pub modes: usize,
    /// Ψᵢ of every probed node, row-major: 3 rows of m per node, in probe order.
    pub rows: Vec<f64>,
    /// aⱼ = max over the probed nodes of |Ψᵢ φⱼ| \[m per unit ζⱼ\]: |uᵢ| ≤ Σⱼ aⱼ |ζⱼ|.
    pub bound: Vec<f64>,
}

impl ModalRows {
    fn new(basis: &flexbody_io::body::ModeBasis, nodes: &[usize]) -> ModalRows {
        let m = basis.n_modes;
        let mut rows = Vec::with_capacity(3 * m * nodes.len());
        let mut bound = vec![0.0f64; m];
        for &i in nodes {
            let r = &basis.basis[3 * i * m..3 * (i + 1) * m];
            for (j, b) in bound.iter_mut().enumerate() {
                *b = b.max((r[j].powi(2) + r[m + j].powi(2) + r[2 * m + j].powi(2)).sqrt());
            }
            rows.extend_from_slice(r);
        }
        ModalRows {
            modes: m,
            rows,
            bound,
        }
    }

    /// Σⱼ aⱼ |ζⱼ| ≥ every probed |uᵢ| \[m\].
    fn upper_bound(&self, zeta: &[f64]) -> f64 {
        self.bound.iter().zip(zeta).map(|(a, z)| a * z.abs()).sum()
    }

    /// (probe index, |uᵢ|²) of the probed node with the largest |Ψᵢ ζ|.
    fn peak(&self, zeta: &[f64]) -> (usize, f64) {
        let m = self.modes;
        let mut best = (0, 0.0);
        for (k, r) in self.rows.chunks_exact(3 * m).enumerate() {
            let dot = |row: &[f64]| row.iter().zip(zeta).map(|(a, b)| a * b).sum::<f64>();
            let d2 = dot(&r[..m]).powi(2) + dot(&r[m..2 * m]).powi(2) + dot(&r[2 * m..]).powi(2);
            if d2 > best.1 {
                best = (k, d2);
            }
        }
        best
    }
}

/// The largest figure a body reached, where and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearityPeak {
    /// Peak elastic displacement / size (–).
    pub figure: f64,
    /// Peak elastic displacement \[m\].
    pub displacement: f64,
    /// Time of the peak \[s\].
    pub time: f64,
    /// Mesh node of the peak.
    pub node: usize,
}

/// The probes of the flexible bodies of a built `scene` (bodies in scene order =
/// system order); prepares the node motion of the sampled nodes of reduced bodies.
pub fn plan(scene: &Scene, system: &mut System) -> Result<Vec<LinearityProbe>, RuntimeError> {
    let mut probes = Vec::new();
    for (b, body) in scene.bodies.iter().enumerate() {
        let formulation = body.formulation();
        if formulation == SceneFormulation::Rigid {
            continue;
        }
        let Some(file) = body.file() else { continue };
        let modes = crate::study::variant::body_modes(body);
        let plan = body_plan(&file.value, formulation, modes)?;
        let (size, sampled, modal) = (*plan).clone();
        if modal.is_none() {
            system.prepare_node_motion(b, &sampled)?;
        }
        probes.push(LinearityProbe {
            body: b,
            name: body.name.value.clone(),
            size,
            nodes: sampled,
            modal,
        });
    }
    Ok(probes)
}

/// What [`plan`] reads from a body file for one body: size, probed nodes, mode rows.
type BodyPlan = (f64, Vec<usize>, Option<ModalRows>);

/// Identity of a body file's content for the plan cache: path, length, modification time, and
/// the formulation and mode count the plan is for.
type PlanKey = (
    PathBuf,
    u64,
    Option<SystemTime>,
    &'static str,
    Option<usize>,
);

/// Plans already made in this process: a study builds the same scene for every repeat of a run,
/// and the probes depend only on the body file and the mode count.
fn plan_cache() -> &'static Mutex<HashMap<PlanKey, Arc<BodyPlan>>> {
    static CACHE: OnceLock<Mutex<HashMap<PlanKey, Arc<BodyPlan>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The plan of one body, from the cache when its file is unchanged.
fn body_plan(
    path: &Path,
    formulation: SceneFormulation,
    modes: Option<usize>,
) -> Result<Arc<BodyPlan>, RuntimeError> {
    let meta = std::fs::metadata(path).ok();
    let key: PlanKey = (
        path.to_path_buf(),
        meta.as_ref().map_or(0, |m| m.len()),
        meta.and_then(|m| m.modified().ok()),
        formulation.name(),
        modes,
    );
    if let Some(p) = plan_cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
        return Ok(p);
    }
    let reader = BodyReader::open(path)?;
    let nodes = reader.all_node_coordinates()?;
    let size = bounding_box_size(&nodes);
    // every formulation reading a mode basis (the modal ones and GCMS) probes the corner and
    // peak-mode nodes, the others every node
    let plan = if formulation.needs().contains(&BodyData::ModeBasis) {
        let k = match modes {
            Some(k) => k,
            None => reader.mode_count()?.unwrap_or(0),
        };
        let basis = reader.leading_modes(k)?;
        let mut s = corner_nodes(&nodes);
        s.extend(peak_mode_nodes(&basis, nodes.len()));
        s.sort_unstable();
        s.dedup();
        // the modal bodies' elastic displacement in body axes is uᵢ = Ψᵢ ζ in each of
        // them (ffrf, ffrf-lumped: the same modes; fncf: ζ after its natural coordinates)
        let modal =
            (formulation.is_modal() && basis.n_modes > 0).then(|| ModalRows::new(&basis, &s));
        (size, s, modal)
    } else {
        (size, (0..nodes.len()).collect(), None)
    };
    let plan = Arc::new(plan);
    if let Ok(mut c) = plan_cache().lock() {
        c.insert(key, plan.clone());
    }
    Ok(plan)
}

/// Largest extent of the bounding box of `nodes` \[m\] (0 for no nodes).
pub fn bounding_box_size(nodes: &[[f64; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for n in nodes {
        for k in 0..3 {
            lo[k] = lo[k].min(n[k]);
            hi[k] = hi[k].max(n[k]);
        }
    }
    (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max)
}

/// The node nearest each of the eight corners of the bounding box of `nodes`.
fn corner_nodes(nodes: &[[f64; 3]]) -> Vec<usize> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for n in nodes {
        for k in 0..3 {
            lo[k] = lo[k].min(n[k]);
            hi[k] = hi[k].max(n[k]);
        }
    }
    let mut out = Vec::with_capacity(8);
    for c in 0..8 {
        let corner: [f64; 3] = std::array::from_fn(|k| if c >> k & 1 == 1 { hi[k] } else { lo[k] });
        let d2 = |x: &[f64; 3]| (0..3).map(|k| (x[k] - corner[k]).powi(2)).sum::<f64>();
        if let Some((i, _)) = nodes
            .iter()
            .enumerate()
            .min_by(|a, b| d2(a.1).total_cmp(&d2(b.1)))
        {
            out.push(i);
        }
    }
    out
}

/// For each mode of `basis`, the node whose displacement |Ψᵢ φⱼ| is largest.
fn peak_mode_nodes(basis: &flexbody_io::body::ModeBasis, n_nodes: usize) -> Vec<usize> {
    let m = basis.n_modes;
    let mut best = vec![(0usize, -1.0f64); m];
    for i in 0..n_nodes.min(basis.n_dofs / 3) {
        let rows = &basis.basis[3 * i * m..3 * (i + 1) * m];
        for (j, b) in best.iter_mut().enumerate() {
            let a = rows[j].powi(2) + rows[m + j].powi(2) + rows[2 * m + j].powi(2);
            if a > b.1 {
                *b = (i, a);
            }
        }
    }
    best.into_iter().map(|(i, _)| i).collect()
}

/// Tracks the peak figure of every probed body over a run.
#[derive(Debug, Clone)]
pub struct LinearityMonitor {
    probes: Vec<LinearityProbe>,
    peaks: Vec<Option<LinearityPeak>>,
}

impl LinearityMonitor {
    /// A monitor of `probes` with no state seen yet.
    pub fn new(probes: &[LinearityProbe]) -> LinearityMonitor {
        LinearityMonitor {
            probes: probes.to_vec(),
            peaks: vec![None; probes.len()],
        }
    }

    /// Looks at the accepted state `s`: per body O(probed nodes × coordinates per node); for a
    /// reduced FFRF body O(modes) when the bound Σⱼ aⱼ |ζⱼ| shows no probed node can pass the
    /// peak so far, else O(probed nodes × modes).
    pub fn observe(&mut self, system: &System, s: &State) {
        let (q, v) = (s.q.as_slice(), s.v.as_slice());
        for (p, peak) in self.probes.iter().zip(self.peaks.iter_mut()) {
            let found = match &p.modal {
                Some(rows) => {
                    let (o, n) = (
                        system.offset(p.body),
                        system.bodies()[p.body].n_coordinates(),
                    );
                    let zeta = system.bodies()[p.body].modal_coordinates(&q[o..o + n]);
                    if peak.is_some_and(|pk| rows.upper_bound(zeta) <= pk.displacement) {
                        continue;
                    }
                    let (k, d2) = rows.peak(zeta);
                    Some((k, d2.sqrt()))
                }
                None => match system.node_local_displacements(p.body, q, v, &p.nodes) {
                    Ok(u) => u
                        .iter()
                        .map(|u| u.norm())
                        .enumerate()
                        .max_by(|a, b| a.1.total_cmp(&b.1)),
                    Err(_) => None,
                },
            };
            let Some((k, d)) = found else { continue };
            let figure = if p.size > 0.0 { d / p.size } else { 0.0 };
            if peak.is_none_or(|pk| figure > pk.figure) {
                *peak = Some(LinearityPeak {
                    figure,
                    displacement: d,
                    time: s.time,
                    node: p.nodes[k],
                });
            }
        }
    }

    /// The peak of each probed body (probe order), `None` for a body never observed.
    pub fn peaks(&self) -> impl Iterator<Item = (&LinearityProbe, Option<LinearityPeak>)> {
        self.probes.iter().zip(self.peaks.iter().copied())
    }

    /// The largest figure over the bodies (NaN without flexible bodies).
    pub fn figure(&self) -> f64 {
        self.peaks
            .iter()
            .flatten()
            .map(|p| p.figure)
            .fold(f64::NAN, f64::max)
    }

    /// One warning per body whose figure passed [`LINEARITY_LIMIT`], naming the body, the figure,
    /// the displacement, the node and the time.
    pub fn warnings(&self) -> Vec<String> {
        self.peaks()
            .filter_map(|(p, peak)| {
                let pk = peak.filter(|pk| pk.figure > LINEARITY_LIMIT)?;
                Some(format!(
                    "linearity {:.3e} above the limit {LINEARITY_LIMIT}: body '{}' has an elastic \
                     displacement of {:.4e} m at node #{} at t = {} s, {:.1} % of its size {:.4e} m; \
                     its linear strain no longer holds (docs/theory.md §18.9): stiffen the model, \
                     or trust the motion only qualitatively",
                    pk.figure,
                    p.name,
                    pk.displacement,
                    pk.node,
                    pk.time,
                    100.0 * pk.figure,
                    p.size
                ))
            })
            .collect()
    }
}

/// The warning for an energy drift above [`ENERGY_DRIFT_LIMIT`], if it is. `rho_inf` is the
/// generalized-α spectral radius at infinity (`None` for RK4): with ρ∞ < 1 the drift includes
/// the numerical dissipation chosen on purpose (docs/theory.md §17.3), and the advice says so.
pub fn energy_drift_warning(drift: f64, rho_inf: Option<f64>) -> Option<String> {
    (drift > ENERGY_DRIFT_LIMIT).then(|| {
        let head = format!(
            "energy drift {drift:.3e} above the limit {ENERGY_DRIFT_LIMIT}: the energy balance \
             E + W_diss − W_ext missed more than 1 % of the energy that went through the model \
             (docs/theory.md §17.3, §17.4)"
        );
        match rho_inf {
            Some(rho) if rho < 1.0 => format!(
                "{head}; with rho_inf = {rho} < 1 the integrator damps the motions that the step \
                 does not resolve on purpose, and this drift includes that numerical \
                 dissipation: in a run meant to damp (a quasi-static load ramp with a step far \
                 above the periods) it is expected; in a dynamic run, reduce the step, or raise \
                 rho_inf towards 1 to keep the energy"
            ),
            _ => format!("{head}; reduce the step"),
        }
    })
}

#[cfg(test)]
mod drift_tests {
    use super::energy_drift_warning;

    #[test]
    fn the_advice_depends_on_the_numerical_damping_chosen() {
        assert!(energy_drift_warning(1e-3, Some(0.5)).is_none());
        let damped = energy_drift_warning(7.9e-2, Some(0.0)).unwrap();
        assert!(
            damped.starts_with("energy drift 7.900e-2 above the limit 0.01"),
            "{damped}"
        );
        assert!(damped.contains("rho_inf = 0 < 1") && damped.contains("numerical dissipation"));
        assert!(
            damped.contains("quasi-static") && damped.contains("raise rho_inf"),
            "{damped}"
        );
        for (rho, what) in [(Some(1.0), "rho_inf = 1"), (None, "rk4")] {
            let w = energy_drift_warning(7.9e-2, rho).unwrap();
            assert!(w.ends_with("reduce the step"), "{what}: {w}");
            let cite = "docs/theory.md §17.3";
            assert!(!w.contains("rho_inf") && w.contains(cite), "{what}: {w}");
        }
    }
}
