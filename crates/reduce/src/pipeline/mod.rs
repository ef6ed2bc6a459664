//! The offline pipeline behind `reduce`: mesh (Gmsh, Abaqus, Nastran) → M̄, K̄ → mode basis → invariants → body file.
//!
//! Library form so that tests, benchmarks and embedding code run exactly what the binary runs.
//! What is computed follows the [`plan::Plan`] made from `--for`: nothing a named formulation
//! does not need is computed or stored.

pub mod basis;
mod body;
pub mod external_files;
pub mod labels;
pub mod plan;
pub mod source;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use faer::{Mat, MatRef};
use flexbody_io::body::{group_sizes, write_body, BodyError, BodyFile};
use flexbody_io::fe_input::FeInputError;
use flexbody_io::msh::MshError;
use flexbody_io::Mesh;

use crate::assembly::AssemblyError;
use crate::eigen::{EigenEngine, EigenError, EigenOptions, EigenProgress, FactorPrecision};
use crate::external::{normalised_weights, AddedMass, ExternalError, StructureChecks};
use crate::interface::{
    check_disjoint, interface_from_mesh, Interface, InterfaceError, InterfaceKind, WeightRule,
    FILE_WEIGHT_RULE,
};
use crate::invariants::{ffrf_invariants, FfrfInvariants};
use crate::lumping::{
    add_point_masses, check_positive, hrz_masses, lumped_invariants, row_sum_masses, Lumping,
    LumpingError,
};
use crate::material::Materials;
use crate::modes::craig_bampton::{CbError, CbOptions};
use crate::modes::gcms::{gcms_basis, GcmsBasis, GcmsError, GcmsOptions};
use crate::modes::static_::{augment_with_static, static_modes, StaticError};
use crate::modes::stress::{
    apply_to_modes, recovery_operators, RecoveryOperators, StressError, StressModes,
};
use crate::reduced::{identity_defect, reduced_matrices};
use basis::Basis;
pub use body::ffrf as ffrf_invariants_data;
pub use plan::{parse_uses, BasisChoice, BodyData, FormulationKind, Plan};
pub use source::ExternalInput;

/// Region name stored for volume elements that belong to no physical group.
pub const UNNAMED_REGION: &str = "default";

/// What to reduce and how.
#[derive(Debug, Clone)]
pub struct ReduceRequest {
    /// Input mesh: Gmsh `.msh`, Abaqus `.inp` or Nastran `.bdf`/`.nas`/`.dat`/`.fem` (by extension).
    pub mesh_path: PathBuf,
    /// Output body file.
    pub output: PathBuf,
    /// Elastic eigenmodes wanted (free-free / clamped), or fixed-interface normal modes (CB).
    pub n_modes: usize,
    /// Materials per region.
    pub materials: Materials,
    /// Node set to clamp (clamped eigenmodes, for verification) or `None`.
    pub fix: Option<String>,
    /// Factor converting mesh coordinates to metres (1 for m, 1e-3 for mm).
    pub length_scale: f64,
    /// Convergence target of the shift-inverted Ritz pairs (`EigenOptions::tol`, default 1e-12).
    pub tol: f64,
    /// Threads for assembly and factorisation (0 = all).
    pub threads: usize,
    /// Local basis.
    pub basis: BasisChoice,
    /// Interfaces (node set name, coupling kind), in order; the first one carries the frame of a
    /// Craig–Bampton basis.
    pub interfaces: Vec<(String, InterfaceKind)>,
    /// Node weights of the interfaces (`--weight-rule`). `None`: the default — sub-cell areas
    /// for a mesh; for external matrices the node-set file's weight column, else equal weights.
    pub weight_rule: Option<WeightRule>,
    /// Craig–Bampton: keep the first interface's static modes too (Buckens frame).
    pub keep_all_static: bool,
    /// Node sets whose static (residual) modes augment a free-free basis.
    pub static_modes: Vec<String>,
    /// Compute and store stress modes.
    pub stress_modes: bool,
    /// Compute and store the modal geometric stiffness of the unit inertial load cases
    /// (`/geometric_stiffness`, docs/theory.md §13.11); needs a mode basis and a mesh.
    pub geometric_stiffness: bool,
    /// Formulations the file is for.
    pub uses: Vec<FormulationKind>,
    /// Lumping rule of the `ffrf-lumped` invariants (`--lumping`); `None` = not given (HRZ).
    pub lumping: Option<Lumping>,
    /// External matrices instead of the mesh (`mesh_path` then names the nodes file).
    pub external: Option<ExternalInput>,
    /// Point masses `NODE_OR_SET:KG` added to M_s.
    pub added_masses: Vec<String>,
    /// Write M_s, M̄, K̄, the DOF map, nodes and node sets as MatrixMarket/CSV into this folder.
    pub export_matrices: Option<PathBuf>,
    /// Engine of the eigen solves (`--engine`).
    pub engine: EigenEngine,
    /// Precision of the stored factor of the built-in eigen solves (`--factor-precision`,
    /// docs/theory.md §13.13); recorded as `/modes@factor_precision`.
    pub factor_precision: FactorPrecision,
    /// Write the body file (true); false on the MPI ranks other than 0 of an `--engine slepc`
    /// run, which compute the same result but leave the writing to rank 0.
    pub write_files: bool,
}

impl ReduceRequest {
    /// A free-free FFRF reduction of `mesh` with `n_modes` modes and defaults for everything else.
    pub fn new(
        mesh: impl Into<PathBuf>,
        output: impl Into<PathBuf>,
        n_modes: usize,
        materials: Materials,
    ) -> Self {
        ReduceRequest {
            mesh_path: mesh.into(),
            output: output.into(),
            n_modes,
            materials,
            fix: None,
            length_scale: 1.0,
            tol: EigenOptions::default().tol,
            threads: 0,
            basis: BasisChoice::Free,
            interfaces: Vec::new(),
            weight_rule: None,
            keep_all_static: false,
            static_modes: Vec::new(),
            stress_modes: false,
            geometric_stiffness: false,
            uses: vec![FormulationKind::Ffrf],
            lumping: None,
            external: None,
            added_masses: Vec::new(),
            export_matrices: None,
            engine: EigenEngine::BuiltIn,
            factor_precision: FactorPrecision::Double,
            write_files: true,
        }
    }
}

/// Phase hooks for progress display (no-ops by default).
pub trait Observer: Sync {
    /// A phase starts.
    fn begin(&self, _phase: &'static str) {}
    /// A named step inside the current phase starts (work without a count, e.g. `read mesh`).
    fn step(&self, _what: &'static str) {}
    /// Eigen-solver progress (its steps, and the counts of the Krylov iteration).
    fn eigen(&self, _p: EigenProgress) {}
    /// The phase ends.
    fn end(&self, _phase: &'static str, _time: Duration) {}
}

/// An observer that shows nothing.
pub struct Silent;
impl Observer for Silent {}

/// Everything `reduce` measured, for the summary table.
#[derive(Debug, Clone)]
pub struct ReduceOutcome {
    /// The mesh as read (after unit conversion).
    pub mesh: Mesh,
    /// What was computed.
    pub plan: Plan,
    /// Total mass ∑ M_s (kg).
    pub mass: f64,
    /// Volume of the mesh (m³).
    pub volume: f64,
    /// Non-zeros of K̄.
    pub stiffness_nnz: usize,
    /// The mode basis, if the plan has one.
    pub basis: Option<Basis>,
    /// max |ΨᵀM̄Ψ − I| of the basis.
    pub orthonormality_defect: Option<f64>,
    /// FFRF invariants, if computed.
    pub ffrf: Option<FfrfInvariants>,
    /// FFRF invariants of a lumped mass (`ffrf-lumped`), if computed.
    pub ffrf_lumped: Option<LumpedFfrf>,
    /// GCMS basis, if computed.
    pub gcms: Option<GcmsBasis>,
    /// Modal geometric stiffness of the unit inertial loads (`--geometric-stiffness`).
    pub geometric: Option<crate::geometric::GeometricStiffness>,
    /// Full-order geometric stiffness of the unit inertial loads (`--geometric-stiffness`
    /// with `--for ffrf-full`, docs/theory.md §5.7).
    pub geometric_nodal: Option<crate::geometric::NodalGeometricStiffness>,
    /// Interfaces with their weights.
    pub interfaces: Vec<Interface>,
    /// The rule that made each interface's weights, as stored in the file (`sub-cell-area`, …,
    /// `equal`, `file`), aligned with `interfaces`.
    pub weight_rules: Vec<&'static str>,
    /// External input files as `(role, "path (format)")`; empty for a mesh.
    pub inputs: Vec<(String, String)>,
    /// Structure-check figures of external matrices.
    pub checks: Option<StructureChecks>,
    /// Point masses added to M_s.
    pub added_masses: Vec<AddedMass>,
    /// Timed phases in order.
    pub phases: Vec<(&'static str, Duration)>,
    /// What of an Abaqus/Nastran input was not used, one sentence each.
    pub notes: Vec<String>,
    /// Bytes written.
    pub file_size: u64,
    /// Storage bytes per top-level group of the written file.
    pub group_sizes: Vec<(String, u64)>,
}

/// The invariants of a lumped mass (`/invariants/ffrf_lumped`, docs/theory.md §7.1).
#[derive(Debug, Clone)]
pub struct LumpedFfrf {
    /// The lumping rule.
    pub lumping: Lumping,
    /// Nodal masses mᵢ (kg), point masses included, all > 0.
    pub masses: Vec<f64>,
    /// The Grams of diag(mᵢ) with the stored modes.
    pub invariants: FfrfInvariants,
}

/// Why a reduction failed. Each message names the file or entity and what to do.
#[derive(Debug, thiserror::Error)]
pub enum ReduceError {
    /// The mesh could not be read.
    #[error(transparent)]
    Mesh(#[from] MshError),
    /// An Abaqus or Nastran mesh could not be read.
    #[error(transparent)]
    FeInput(#[from] FeInputError),
    /// A requested node set does not exist.
    #[error("node set '{name}' is not in {mesh}{hint}; node sets there (Gmsh physical surface groups, Abaqus *NSET / *SURFACE, Nastran SET1 …): {available}")]
    UnknownNodeSet {
        /// The name asked for.
        name: String,
        /// Mesh file.
        mesh: String,
        /// Comma-separated names that exist.
        available: String,
        /// `" (names are case-sensitive: did you mean 'X'?)"` when a set differs only in case.
        hint: String,
    },
    /// Options that do not fit together.
    #[error("{0}")]
    Options(String),
    /// An interface could not be built.
    #[error("{mesh}: {source}")]
    Interface {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: InterfaceError,
    },
    /// Assembly failed (inverted element, bad material, …).
    #[error("{mesh}: {source}")]
    Assembly {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: AssemblyError,
    },
    /// The eigen solve failed.
    #[error("{mesh}: eigen solve failed: {source}")]
    Eigen {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: EigenError,
    },
    /// The Craig–Bampton basis failed.
    #[error("{mesh}: Craig–Bampton basis: {source}")]
    CraigBampton {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: CbError,
    },
    /// Static modes failed.
    #[error("{mesh}: static modes: {source}")]
    Static {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: StaticError,
    },
    /// The GCMS basis failed.
    #[error("{mesh}: GCMS basis: {source}")]
    Gcms {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: GcmsError,
    },
    /// The lumped masses of `ffrf-lumped` could not be made.
    #[error("{mesh}: lumped mass for --for ffrf-lumped: {source}")]
    Lumping {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: LumpingError,
    },
    /// The geometric stiffness failed.
    #[error("{mesh}: geometric stiffness (--geometric-stiffness): {source}")]
    Geometric {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: crate::geometric::GeometricError,
    },
    /// The element tables of the nonlinear formulation failed.
    #[error("{mesh}: nonlinear element tables: {source}")]
    Nonlinear {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: crate::nonlinear::NonlinearError,
    },
    /// Stress modes failed.
    #[error("{mesh}: stress modes: {source}")]
    Stress {
        /// Mesh file.
        mesh: String,
        /// Cause.
        source: StressError,
    },
    /// External matrices refused by a structure check, a bad added mass, or a failed export.
    #[error("{source_name}: {source}")]
    External {
        /// Source named in the message (mesh or nodes file).
        source_name: String,
        /// Cause.
        source: ExternalError,
    },
    /// An external input file could not be read, or the files do not fit together.
    #[error(transparent)]
    Input(#[from] external_files::InputError),
    /// External matrices refused by an import or structure check; names every input file with
    /// the format it was read as.
    #[error("{source} (inputs read: {inputs})")]
    ExternalInputs {
        /// `role path (format)` of every input file.
        inputs: String,
        /// Cause.
        source: ExternalError,
    },
    /// The body file could not be written.
    #[error(transparent)]
    Body(#[from] BodyError),
    /// Reading the mesh file for its checksum failed.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
}

/// Check option combinations before any work; returns the plan.
pub fn plan(req: &ReduceRequest) -> Result<Plan, ReduceError> {
    let opt = |s: String| Err(ReduceError::Options(s));
    if req.n_modes == 0 && req.basis == BasisChoice::Free {
        return opt("--modes must be at least 1 for a free-free or clamped basis".into());
    }
    let plan = Plan::new(&req.uses, req.stress_modes, !req.static_modes.is_empty())
        .map_err(ReduceError::Options)?;
    if req.basis == BasisChoice::CraigBampton {
        if req.interfaces.is_empty() {
            return opt("--basis cb needs at least one --interface NODESET".into());
        }
        if req.fix.is_some() {
            return opt("--fix goes with the free basis (clamped eigenmodes); a Craig–Bampton basis fixes its interfaces itself".into());
        }
        if !req.static_modes.is_empty() {
            return opt("--static-modes augments a free-free basis; a Craig–Bampton basis already holds its interfaces' static modes".into());
        }
    }
    if req.fix.is_some() && !req.static_modes.is_empty() {
        return opt(
            "--static-modes augments a free-free basis, not a clamped one (drop --fix)".into(),
        );
    }
    if req.external.is_some() && req.stress_modes {
        return opt(
            "--stress-modes needs the elements of a mesh; external matrices have none".into(),
        );
    }
    if req.external.is_some() && plan.nonlinear_elements {
        return opt("--for nonlinear needs the elements of a mesh (its elastic force is evaluated per element and quadrature point); external matrices have none: use --for acf or linear, or give the mesh".into());
    }
    if req.geometric_stiffness && req.external.is_some() {
        return opt("--geometric-stiffness needs the elements of a mesh (the stress of the unit inertial loads comes from shape functions); external matrices have none: drop --geometric-stiffness".into());
    }
    if req.geometric_stiffness && !plan.modes && !plan.uses.contains(&FormulationKind::FfrfFull) {
        return opt(format!("--geometric-stiffness is projected on a mode basis (ffrf, ffrf-lumped) or assembled full-order (ffrf-full), and --for {} uses neither: add ffrf or ffrf-full to --for, or drop --geometric-stiffness", plan.uses.iter().map(|u| u.name()).collect::<Vec<_>>().join(",")));
    }
    if let (Some(_), Some(rule)) = (&req.external, req.weight_rule) {
        if rule.needs_surfaces() {
            return opt(format!("--weight-rule {} computes node weights from surface element areas, and external matrices come without elements: give the weights in the node-set file (a weight column: node,weight or name,node,weight), or use --weight-rule equal", rule.cli_name()));
        }
    }
    if let (Some(rule), false) = (req.lumping, plan.ffrf_lumped) {
        return opt(format!("--lumping {} chooses the lumped mass of --for ffrf-lumped, which --for {} does not name: add ffrf-lumped to --for (e.g. --for ffrf,ffrf-lumped), or drop --lumping", rule.name(), plan.uses.iter().map(|u| u.name()).collect::<Vec<_>>().join(",")));
    }
    if req.fix.is_some() && plan.gcms {
        return opt("GCMS needs a free-floating local basis: drop --fix, or use --basis cb".into());
    }
    if let Some(message) = basis_options_without_basis(req, &plan) {
        return opt(message);
    }
    Ok(plan)
}

/// `--fix` and `--basis cb` choose the mode basis; with a `--for` list that stores none
/// (acf, ffrf-full, linear, nonlinear) they would be ignored, so they are refused.
fn basis_options_without_basis(req: &ReduceRequest, plan: &Plan) -> Option<String> {
    if plan.modes {
        return None;
    }
    let uses = plan
        .uses
        .iter()
        .map(|u| u.name())
        .collect::<Vec<_>>()
        .join(",");
    if let Some(set) = &req.fix {
        return Some(format!("--fix {set} clamps the eigenmodes of a mode basis, and --for {uses} stores none (its bodies use every node of the mesh): drop --fix and hold the body in the scene with a joint, e.g. [[joint]] kind = \"fixed\", between = [\"ground\", \"BODY:{set}\"] (give --interface {set} so the file names the face), or add ffrf to --for for clamped eigenmodes"));
    }
    if req.basis == BasisChoice::CraigBampton {
        return Some(format!("--basis cb builds a Craig–Bampton mode basis, and --for {uses} stores none (its bodies use every node of the mesh): drop --basis cb (keep --interface to name faces for markers), or add ffrf to --for"));
    }
    None
}

/// Run the whole offline pipeline and write the body file.
pub fn reduce(req: &ReduceRequest, obs: &dyn Observer) -> Result<ReduceOutcome, ReduceError> {
    let plan = plan(req)?;
    let mut phases = Vec::new();
    let mesh_name = req.mesh_path.display().to_string();
    let timed = |name: &'static str, phases: &mut Vec<(&'static str, Duration)>, t: Instant| {
        let d = t.elapsed();
        obs.end(name, d);
        phases.push((name, d));
    };

    let read_phase = if req.external.is_some() {
        "read and check matrices"
    } else {
        "read mesh and assemble"
    };
    obs.begin(read_phase);
    let t = Instant::now();
    let loaded = source::load(req, &mesh_name, obs)?;
    let mesh = &loaded.mesh;
    let fe = &loaded.fe;
    let fixed_nodes = match &req.fix {
        Some(name) => Some(node_set(mesh, name, &mesh_name)?),
        None => None,
    };
    for name in &req.static_modes {
        node_set(mesh, name, &mesh_name)?;
    }
    let weights = WeightSource {
        rule: req.weight_rule,
        file_weights: &loaded.set_weights,
    };
    let (interfaces, weight_rules) = build_interfaces(mesh, &req.interfaces, &weights, &mesh_name)?;
    let static_specs: Vec<(String, InterfaceKind)> = req
        .static_modes
        .iter()
        .map(|n| (n.clone(), InterfaceKind::Rbe3))
        .collect();
    let (static_sets, _) = build_interfaces(mesh, &static_specs, &weights, &mesh_name)?;
    // before the mode basis: a rule that gives non-positive masses is refused at once
    let lumped_masses = match plan.ffrf_lumped {
        true => Some(
            lumped_masses(req, &loaded).map_err(|source| ReduceError::Lumping {
                mesh: mesh_name.clone(),
                source,
            })?,
        ),
        false => None,
    };
    timed(read_phase, &mut phases, t);

    let mut basis = None;
    if plan.modes {
        obs.begin("mode basis");
        let t = Instant::now();
        let progress = |p: EigenProgress| obs.eigen(p);
        let eopts = EigenOptions {
            n_modes: req.n_modes,
            tol: req.tol,
            threads: req.threads,
            progress: Some(&progress),
            engine: req.engine,
            factor_precision: req.factor_precision,
            ..EigenOptions::default()
        };
        let b = match req.basis {
            BasisChoice::Free => {
                let fixed = fixed_nodes
                    .as_deref()
                    .map(|n| (req.fix.as_deref().unwrap_or_default(), n));
                let b = basis::eigen_basis(fe, fixed, &eopts, &mesh_name)?;
                if static_sets.is_empty() {
                    b
                } else {
                    obs.step("residual (static) modes");
                    with_static_modes(fe, mesh, b, &static_sets, &mesh_name)?
                }
            }
            BasisChoice::CraigBampton => {
                let copts = CbOptions {
                    keep_all_static: req.keep_all_static,
                    tol: req.tol,
                    threads: req.threads,
                    engine: req.engine,
                    factor_precision: req.factor_precision,
                    progress: Some(&progress),
                    ..CbOptions::default()
                };
                basis::cb_basis(
                    fe,
                    &mesh.nodes,
                    &interfaces,
                    req.n_modes,
                    &copts,
                    &mesh_name,
                )?
            }
        };
        basis = Some(b);
        timed("mode basis", &mut phases, t);
    }

    let mut reduced = None;
    let mut orthonormality_defect = None;
    if let Some(b) = &basis {
        obs.begin("reduced matrices");
        let t = Instant::now();
        let (m_red, k_red) = match &b.reduced {
            Some(r) => r.clone(),
            None => reduced_matrices(&fe.stiffness, &fe.mass_scalar, b.vectors.as_ref()),
        };
        orthonormality_defect = Some(identity_defect(m_red.as_ref()));
        reduced = Some((m_red, k_red));
        timed("reduced matrices", &mut phases, t);
    }

    let mut ffrf = None;
    if let (true, Some(b)) = (plan.ffrf_invariants, &basis) {
        obs.begin("FFRF invariants");
        let t = Instant::now();
        ffrf = Some(ffrf_invariants(
            &fe.mass_scalar,
            &mesh.nodes,
            b.vectors.as_ref(),
        ));
        timed("FFRF invariants", &mut phases, t);
    }

    let mut ffrf_lumped = None;
    if let (Some((lumping, masses)), Some(b)) = (lumped_masses, &basis) {
        obs.begin("lumped FFRF invariants");
        let t = Instant::now();
        let invariants = lumped_invariants(&masses, &mesh.nodes, b.vectors.as_ref());
        ffrf_lumped = Some(LumpedFfrf {
            lumping,
            masses,
            invariants,
        });
        timed("lumped FFRF invariants", &mut phases, t);
    }

    let mut gcms = None;
    let gopts = GcmsOptions::default();
    if let (true, Some(b)) = (plan.gcms, &basis) {
        obs.begin("GCMS fields");
        let t = Instant::now();
        gcms = Some(
            gcms_basis(fe, &mesh.nodes, b.vectors.as_ref(), &gopts).map_err(|source| {
                ReduceError::Gcms {
                    mesh: mesh_name.clone(),
                    source,
                }
            })?,
        );
        timed("GCMS fields", &mut phases, t);
    }

    let mut stress: Option<StressModes> = None;
    let mut recovery: Option<RecoveryOperators> = None;
    if plan.stress_modes {
        obs.begin("stress recovery");
        let t = Instant::now();
        let ops =
            recovery_operators(mesh, &req.materials).map_err(|source| ReduceError::Stress {
                mesh: mesh_name.clone(),
                source,
            })?;
        // the stress modes are S applied to the stored columns: one code path
        // (docs/theory.md §13.7)
        stress = basis
            .as_ref()
            .map(|b| apply_to_modes(&ops, b.vectors.as_ref()));
        recovery = Some(ops);
        timed("stress recovery", &mut phases, t);
    }

    let geometric_start = Instant::now();
    if req.geometric_stiffness {
        obs.begin("geometric stiffness");
    }
    let (geometric, geometric_nodal) = geometric_parts(
        req,
        &plan,
        fe,
        mesh,
        basis.as_ref().map(|b| b.vectors.as_ref()),
        fixed_nodes.as_deref(),
        &interfaces,
    )
    .map_err(|source| ReduceError::Geometric {
        mesh: mesh_name.clone(),
        source,
    })?;
    if req.geometric_stiffness {
        timed("geometric stiffness", &mut phases, geometric_start);
    }

    let mut nonlinear = None;
    if plan.nonlinear_elements {
        obs.begin("nonlinear element tables");
        let t = Instant::now();
        nonlinear = Some(
            crate::nonlinear::element_tables(mesh, &req.materials).map_err(|source| {
                ReduceError::Nonlinear {
                    mesh: mesh_name.clone(),
                    source,
                }
            })?,
        );
        timed("nonlinear element tables", &mut phases, t);
    }

    obs.begin("write body file");
    let t = Instant::now();
    let file = BodyFile {
        meta: body::meta(
            &loaded.sha256,
            source_name(&req.mesh_path),
            plan.uses.iter().map(|u| u.name().to_string()).collect(),
            loaded.mass_kind,
            &loaded.added_masses,
        ),
        mesh: body::body_mesh(mesh),
        materials: body::materials(mesh, &req.materials),
        fe: plan.fe_matrices.then(|| body::fe(fe, loaded.mass_kind)),
        modes: basis.as_ref().map(|b| body::modes(b, req.fix.clone())),
        reduced: reduced.as_ref().map(|(m, k)| body::reduced(m, k)),
        interfaces: interfaces
            .iter()
            .zip(&weight_rules)
            .map(|(i, rule)| body::interface(i, rule))
            .collect(),
        ffrf_invariants: ffrf.as_ref().map(body::ffrf),
        ffrf_lumped: ffrf_lumped.as_ref().map(body::ffrf_lumped),
        gcms: gcms.as_ref().map(|g| body::gcms(g, gopts.dependence_tol)),
        stress: stress.as_ref().map(body::stress),
        stress_recovery: recovery.as_ref().map(body::stress_recovery),
        geometric_stiffness: geometric.as_ref().map(body::geometric),
        geometric_stiffness_nodal: geometric_nodal.as_ref().map(body::geometric_nodal),
        nonlinear,
    };
    let (file_size, group_sizes) = match req.write_files {
        true => (write_body(&req.output, &file)?, group_sizes(&req.output)?),
        false => (0, Vec::new()),
    };
    timed("write body file", &mut phases, t);

    Ok(ReduceOutcome {
        mass: fe.mass,
        volume: fe.volume,
        stiffness_nnz: fe.stiffness.compute_nnz(),
        plan,
        checks: loaded.checks,
        added_masses: loaded.added_masses.clone(),
        notes: loaded.notes.clone(),
        mesh: loaded.mesh.clone(),
        basis,
        orthonormality_defect,
        ffrf,
        ffrf_lumped,
        gcms,
        geometric,
        geometric_nodal,
        interfaces,
        weight_rules,
        inputs: loaded.inputs.clone(),
        phases,
        file_size,
        group_sizes,
    })
}

/// The geometric stiffness of the unit inertial loads when `--geometric-stiffness` asks for
/// it (docs/theory.md §13.11): projected on `basis` when there is one, and full-order
/// (docs/theory.md §5.7) when the file is for ffrf-full. The static states are solved once
/// for both, under the reference conditions of the basis, or of a free body (the Buckens
/// frame of an ffrf-full body without a basis).
#[allow(clippy::type_complexity)]
fn geometric_parts(
    req: &ReduceRequest,
    plan: &Plan,
    fe: &crate::assembly::FeMatrices,
    mesh: &Mesh,
    basis: Option<MatRef<'_, f64>>,
    fixed: Option<&[u32]>,
    interfaces: &[Interface],
) -> Result<
    (
        Option<crate::geometric::GeometricStiffness>,
        Option<crate::geometric::NodalGeometricStiffness>,
    ),
    crate::geometric::GeometricError,
> {
    let full = plan.uses.contains(&FormulationKind::FfrfFull);
    if !req.geometric_stiffness || (basis.is_none() && !full) {
        return Ok((None, None));
    }
    let support = match basis {
        Some(_) => geometric_support(req, fixed, interfaces),
        None => crate::geometric::Support::Free,
    };
    let states = crate::geometric::unit_states(fe, mesh, &support)?;
    let projected = match basis {
        Some(b) => Some(crate::geometric::projected(
            mesh,
            &req.materials,
            &states,
            b,
        )?),
        None => None,
    };
    let nodal = match full {
        true => Some(crate::geometric::nodal(mesh, &req.materials, &states)?),
        false => None,
    };
    Ok((projected, nodal))
}

/// The reference conditions of the geometric stiffness's static solves: those of the basis
/// (docs/theory.md §13.11) — the `--fix` node set clamped, the nodes of every interface of a
/// Craig–Bampton basis clamped, or a free body under inertia relief.
fn geometric_support(
    req: &ReduceRequest,
    fixed: Option<&[u32]>,
    interfaces: &[Interface],
) -> crate::geometric::Support {
    use crate::geometric::Support;
    if let (Some(name), Some(nodes)) = (&req.fix, fixed) {
        return Support::Clamped {
            what: format!("node set '{name}' (the --fix of the basis)"),
            nodes: nodes.to_vec(),
        };
    }
    if req.basis == BasisChoice::CraigBampton {
        let mut nodes: Vec<u32> = interfaces.iter().flat_map(|i| i.nodes.clone()).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let names: Vec<String> = interfaces.iter().map(|i| format!("'{}'", i.name)).collect();
        return Support::Clamped {
            what: format!(
                "every node of the interfaces {} (the fixed-interface conditions of the Craig–Bampton basis)",
                names.join(", ")
            ),
            nodes,
        };
    }
    Support::Free
}

/// The nodal masses of `--for ffrf-lumped` (docs/theory.md §7.1) with their rule: HRZ from the
/// mesh's elements plus the added point masses, or the row sums of the final M_s (point masses
/// included); refused when a mass is not positive or HRZ has no elements.
fn lumped_masses(
    req: &ReduceRequest,
    loaded: &source::Loaded,
) -> Result<(Lumping, Vec<f64>), LumpingError> {
    let rule = req.lumping.unwrap_or_default();
    let masses = match rule {
        Lumping::RowSum => row_sum_masses(&loaded.fe.mass_scalar),
        Lumping::Hrz if req.external.is_some() => return Err(LumpingError::HrzWithoutElements),
        Lumping::Hrz => {
            let mut m = hrz_masses(&loaded.mesh, &req.materials)?;
            add_point_masses(&mut m, &loaded.added_masses);
            m
        }
    };
    check_positive(&masses, rule, &loaded.mesh)?;
    Ok((rule, masses))
}

fn with_static_modes(
    fe: &crate::assembly::FeMatrices,
    mesh: &Mesh,
    eigen: Basis,
    sets: &[Interface],
    mesh_name: &str,
) -> Result<Basis, ReduceError> {
    let err = |source| ReduceError::Static {
        mesh: mesh_name.to_string(),
        source,
    };
    let statics = sets
        .iter()
        .map(|s| static_modes(fe, &mesh.nodes, s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(err)?;
    let aug = augment_with_static(fe, &mesh.nodes, eigen.vectors.as_ref(), &statics, 1e-10)
        .map_err(err)?;
    basis::from_augmented(fe, eigen, aug)
}

/// Where interface weights come from: `--weight-rule`, and the node-set file's weight column.
struct WeightSource<'a> {
    rule: Option<WeightRule>,
    file_weights: &'a BTreeMap<String, Vec<f64>>,
}

/// Interfaces from node sets, each with the name of the rule that made its weights: the
/// node-set file's weights (normalised to Σ = 1, `file`) when it has them for the set — a
/// `--weight-rule` as well is refused; else the rule's weights from the mesh's surface elements
/// (default sub-cell areas); else, without surface elements (external matrices), equal weights.
fn build_interfaces(
    mesh: &Mesh,
    specs: &[(String, InterfaceKind)],
    weights: &WeightSource,
    mesh_name: &str,
) -> Result<(Vec<Interface>, Vec<&'static str>), ReduceError> {
    let iface_err = |source| ReduceError::Interface {
        mesh: mesh_name.to_string(),
        source,
    };
    let mut list = Vec::with_capacity(specs.len());
    let mut rules = Vec::with_capacity(specs.len());
    for (name, kind) in specs {
        let nodes = node_set(mesh, name, mesh_name)?;
        if let Some(w) = weights.file_weights.get(name) {
            if let Some(rule) = weights.rule {
                return Err(ReduceError::Options(format!("node set '{name}' has weights in its node-set file (weight column) and --weight-rule {} was given too: drop --weight-rule to use the file's weights, or drop the weight column to use the rule", rule.cli_name())));
            }
            let normalised = normalised_weights(w);
            list.push(Interface::new(name, *kind, nodes, normalised, &mesh.nodes));
            rules.push(FILE_WEIGHT_RULE);
        } else if mesh.surfaces.is_empty() {
            list.push(Interface::equal_weights(name, *kind, nodes, &mesh.nodes));
            rules.push(WeightRule::Equal.file_name());
        } else {
            let rule = weights.rule.unwrap_or_default();
            list.push(interface_from_mesh(mesh, name, *kind, rule).map_err(iface_err)?);
            rules.push(rule.file_name());
        }
    }
    check_disjoint(&list).map_err(iface_err)?;
    Ok((list, rules))
}

fn node_set(mesh: &Mesh, name: &str, mesh_name: &str) -> Result<Vec<u32>, ReduceError> {
    match mesh.node_sets.get(name) {
        Some(nodes) => Ok(nodes.clone()),
        None => Err(ReduceError::UnknownNodeSet {
            name: name.to_string(),
            mesh: mesh_name.to_string(),
            hint: mesh
                .node_sets
                .keys()
                .find(|k| k.eq_ignore_ascii_case(name))
                .map_or_else(String::new, |k| {
                    format!(" (set names are case-sensitive: did you mean '{k}'?)")
                }),
            available: if mesh.node_sets.is_empty() {
                "none (add physical surface groups in gmsh, *NSET or *SURFACE in Abaqus, SET1 in Nastran)"
                    .to_string()
            } else {
                mesh.node_sets
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        }),
    }
}

fn source_name(path: &Path) -> String {
    path.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "mesh".to_string())
}

/// The invariants in the body file's plain form (`/invariants/ffrf` or the Grams of
/// `/invariants/ffrf_lumped`), frame origin at the coordinate origin of the nodes.
pub fn invariants_data(inv: &FfrfInvariants) -> flexbody_io::body::FfrfInvariantsData {
    body::ffrf(inv)
}

/// Convenience for callers holding a dense basis: its orthonormality defect.
pub fn defect(m_red: &Mat<f64>) -> f64 {
    identity_defect(m_red.as_ref())
}
