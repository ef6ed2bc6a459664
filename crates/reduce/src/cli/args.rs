//! Command-line arguments of `reduce`.

use clap::Parser;
use std::path::PathBuf;

/// Turn a solid mesh (Gmsh, Abaqus, Nastran) into a reduced flexible body file (HDF5).
///
/// Reads the mesh (Gmsh MSH 4.1 or 2.2, Abaqus .inp, Nastran bulk data), assembles the consistent mass matrix M̄ and the
/// linear-elastic stiffness matrix K̄, computes the lowest eigenmodes (free-free by default, or with
/// the nodes of a node set clamped) and writes them with the mesh to a body file whose schema is
/// documented in docs/body-format.md.
#[derive(Debug, Parser)]
#[command(name = "reduce", version, about, long_about = None)]
pub struct Args {
    /// Input mesh, format by extension. Gmsh .msh (4.1 or 2.2, ASCII or binary): physical
    /// volume groups are regions (materials), physical surface groups node sets (interfaces,
    /// supports). Abaqus .inp (*NODE, *ELEMENT C3D4/C3D10/C3D8/C3D20/C3D6/C3D15 and their
    /// R/H/M/I/S/T variants, assembled as flexbody's full-integration elements): regions = element
    /// sets of *SOLID SECTION (else of the 3D elements), node sets = *NSET, *SURFACE and element
    /// sets of shell/surface elements. Nastran .bdf/.nas/.dat/.fem (GRID, CTETRA, CHEXA, CPENTA;
    /// small, large and free field): regions pid_<PID>, node sets set1_<SID>, spc1_<SID>,
    /// rbe2_<EID>, rbe3_<EID>. Node index = position in the file, labels kept as node tags.
    /// Leave it out when the FE matrices come from another code (--mass, --stiffness, --nodes;
    /// docs/external-matrices.md).
    #[arg(required_unless_present_all = ["mass", "stiffness", "nodes"])]
    pub mesh: Option<PathBuf>,

    /// External mass matrix M̄ (3n×3n, kg), format told by its first line: MatrixMarket
    /// coordinate (`%%MatrixMarket …`, general or symmetric, 1-based DOF indices in the order of
    /// --dof-order; node k = k-th node of --nodes), or else Abaqus `*MATRIX GENERATE` coordinate
    /// output (`node, dof, node, dof, value` by node label; needs labels in --nodes). Checked
    /// before any work: square, symmetric, 3 DOFs per node, M̄ = M_s ⊗ I₃, positive definite.
    /// External matrices bring their own material and units (SI: kg, N/m, m), so the mesh-only
    /// options -E/--nu/--rho/--material/--region-material/--length-unit/--stress-modes/--vtu
    /// and area weight rules are refused with them (docs/external-matrices.md).
    #[arg(long, value_name = "M.mtx", requires_all = ["stiffness", "nodes"], conflicts_with = "mesh")]
    pub mass: Option<PathBuf>,

    /// External stiffness matrix K̄ (3n×3n, N/m), either format as for --mass (the two may
    /// differ); must be free (K̄ annihilates the rigid motions: no supports or MPCs).
    #[arg(long, value_name = "K.mtx", requires_all = ["mass", "nodes"], conflicts_with = "mesh")]
    pub stiffness: Option<PathBuf>,

    /// Node coordinates of external matrices (m): an Abaqus input file *.inp (`*Node`,
    /// `*Nset`; labels as in the file), or a node CSV: one node per row, `x,y,z` or
    /// `label,x,y,z`, with or without a header line (`x,y,z`, `id,x,y,z`, `node,x,y,z`,
    /// `i,x,y,z`, … any case, any column order; separators `,` `;` or blanks; `#` comments).
    /// Node k is the k-th data row whatever its label; labels (any integers, unique) name the
    /// nodes in --node-sets and Abaqus matrix files. Labels 0..n-1 or 1..n out of file order
    /// are refused with MatrixMarket matrices (ambiguous).
    #[arg(long, value_name = "nodes.csv|model.inp", requires_all = ["mass", "stiffness"], conflicts_with = "mesh")]
    pub nodes: Option<PathBuf>,

    /// DOF order of external MatrixMarket matrices: `interleaved` (x0 y0 z0 x1 …, the default)
    /// or `blocked` (all x, then all y, then all z, e.g. NGSolve's VectorH1 export). Refused
    /// with a mesh and when both matrices are Abaqus coordinate files (they map by label).
    #[arg(long = "dof-order", value_name = "ORDER", value_parser = ["interleaved", "blocked"])]
    pub dof_order: Option<String>,

    /// Node sets of external matrices, repeatable: CSV rows `name,node`, `name,node,weight`,
    /// or one set per file `node` / `node,weight` named after the file (`tip.csv` → `tip`),
    /// with or without header (`name,node,weight`, `set,id,w`, …). A node is a label when
    /// --nodes has labels (a label column, or an .inp), else its 0-based row. A weight column
    /// gives the interface weights of that set (≥ 0, normalised to Σ = 1, stored as rule
    /// `file`) instead of --weight-rule. Sets of an .inp (*Nset) are read as well.
    #[arg(long = "node-sets", value_name = "sets.csv")]
    pub node_sets: Vec<PathBuf>,

    /// Add a point mass to M̄, repeatable: NODE:KG (0-based node index = row of the nodes,
    /// not a label) or NODESET:KG (spread over the set by the weights of its node-set file,
    /// else by its sub-cell area weights, else equally without surface elements).
    #[arg(long = "add-mass", value_name = "NODE_OR_SET:KG")]
    pub added_masses: Vec<String>,

    /// Also write M_s, M̄, K̄ (MatrixMarket), the DOF map, nodes and node sets (CSV) into DIR,
    /// to check the matrices in another tool or re-import them.
    #[arg(long = "export-matrices", value_name = "DIR")]
    pub export_matrices: Option<PathBuf>,

    /// Output body file (HDF5). Written to a temporary file beside it, then renamed.
    #[arg(short, long, value_name = "BODY.h5")]
    pub output: PathBuf,

    /// Number of elastic eigenmodes to keep (the six rigid-body modes of a free body are removed
    /// and not counted). A degenerate pair at the cut is kept whole, so one more may be stored.
    /// With --basis cb it counts the fixed-interface normal modes; the file stores the static
    /// (constraint) modes besides them: six per interface after the first, whose motion is the
    /// body frame (--keep-all-static keeps the first interface's six too).
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub modes: usize,

    /// Material preset for every region of a mesh: steel (E=210 GPa, ν=0.3, ρ=7850 kg/m³;
    /// the default), aluminium (70 GPa, 0.33, 2700), titanium (110 GPa, 0.34, 4430).
    /// Overridden per property by -E/--nu/--rho.
    #[arg(long, value_name = "NAME")]
    pub material: Option<String>,

    /// Young's modulus in Pa (overrides the preset's value).
    #[arg(short = 'E', long = "youngs-modulus", value_name = "PA")]
    pub youngs_modulus: Option<f64>,

    /// Poisson's ratio (overrides the preset's value), -1 < ν < 0.5.
    #[arg(long = "nu", value_name = "NU")]
    pub poisson_ratio: Option<f64>,

    /// Density in kg/m³ (overrides the preset's value).
    #[arg(long = "rho", value_name = "KG_PER_M3")]
    pub density: Option<f64>,

    /// Material of one region (physical volume group), repeatable: REGION=PRESET or
    /// REGION=E,NU,RHO (SI units), e.g. --region-material hub=aluminium --region-material rim=2e11,0.3,7800.
    #[arg(long = "region-material", value_name = "REGION=SPEC")]
    pub region_materials: Vec<String>,

    /// Clamp every DOF of the nodes of this node set (Gmsh physical surface group, Abaqus
    /// *NSET/*SURFACE, Nastran set1_<SID>/spc1_<SID>, …) and compute the clamped eigenmodes
    /// instead of the free-free ones (for verification, e.g. a cantilever). Needs a --for
    /// list with a mode basis (ffrf, ffrf-lumped, fncf, rigid; e.g. `--for ffrf,ffrf-full` is
    /// accepted): the full-order formulations (acf, ffrf-full, linear, nonlinear) store no
    /// basis and are held by joints in the scene, so --fix (and --basis cb) is refused when
    /// --for names only them.
    #[arg(long, value_name = "NODESET")]
    pub fix: Option<String>,

    /// Local mode basis: `free` (free-free eigenmodes; clamped ones with --fix), `cb`
    /// (Craig–Bampton/Hurty modes on the --interface node sets: 6 static modes per interface,
    /// the first interface's left out so the body frame is attached to it, plus --modes
    /// fixed-interface normal modes, orthonormalised; the summary and the file label every
    /// column), or `gcms` (the free-free basis with --for gcms added). Everything derived —
    /// FFRF invariants, GCMS fields (--for gcms), stress modes — is built from the stored
    /// columns of this basis: `--basis cb --for gcms` builds the GCMS fields from the
    /// Craig–Bampton columns. The summary's "built from" line says which.
    #[arg(long, default_value = "free", value_parser = ["free", "cb", "gcms"])]
    pub basis: String,

    /// Interface node set (Gmsh physical surface group, Abaqus *NSET/*SURFACE, Nastran
    /// set1_<SID>/rbe2_<EID>, …), repeatable, in order: NAME, NAME:rbe2 (rigid, default) or
    /// NAME:rbe3 (averaging). Stored with area-based node weights (from the set's faces) and a
    /// reference point; the Craig–Bampton basis is built on them.
    #[arg(long = "interface", value_name = "NAME[:rbe2|:rbe3]")]
    pub interfaces: Vec<String>,

    /// Node weights of interfaces (RBE3 averaging, reference points, static-mode loads):
    /// `subcell` (area of the sub-cells on each face's nodes, all positive; the default with a
    /// mesh), `consistent` (∫N dA / A), `corner` (Exudyn's corner-triangle area/3; midside
    /// nodes get 0), `equal` (1/k per node). External matrices have no faces: their sets take
    /// the weights of the --node-sets weight column, else `equal` (the default there); area
    /// rules are refused, and so is any --weight-rule for a set whose file gives weights.
    #[arg(long = "weight-rule", value_name = "RULE", value_parser = ["subcell", "consistent", "corner", "equal"])]
    pub weight_rule: Option<String>,

    /// Craig–Bampton: keep the first interface's six static modes too; the six rigid modes are
    /// then removed from the span (Buckens frame instead of a frame attached to interface 1).
    #[arg(long = "keep-all-static")]
    pub keep_all_static: bool,

    /// Add residual (static) modes of six unit wrenches on this node set to the free-free basis
    /// (inertia relief, M̄-orthogonal to rigid and eigenmodes), repeatable. The set is not made
    /// an interface by this: to hold or load the body at it in a scene (`<body>:<set>`), add
    /// `--interface NAME` too. With `--basis cb` the interfaces' static modes are part of the
    /// basis and this option is refused.
    #[arg(long = "static-modes", value_name = "NODESET")]
    pub static_modes: Vec<String>,

    /// Store the nodal stress- and strain-recovery operators S, E (/stress_recovery: σ = S c̄_f,
    /// ε = E c̄_f, volume-weighted nodal averages per material region) for the runtime's stress,
    /// von_mises, principal_stress and strain outputs of any formulation, and with a basis the
    /// stress modes S·Ψ (σxx σyy σzz σyz σxz σxy per stored column, Pa per unit modal coordinate).
    #[arg(long = "stress-modes")]
    pub stress_modes: bool,

    /// Store the modal geometric stiffness of twelve unit inertial load cases
    /// (/geometric_stiffness: centrifugal ωᵢωⱼ, angular accelerations αₖ, translational
    /// accelerations aₖ − gₖ; each a k×k matrix Ψᵀ K_G Ψ of the static stress under the basis's
    /// reference conditions), for the scene key `geometric_stiffness = true` of ffrf bodies
    /// (centrifugal stiffening of rotating bodies). With ffrf-full in --for also the
    /// full-order matrices (/geometric_stiffness_nodal: per case a sparse n×n H_c, K_G = H_c ⊗ I₃,
    /// about 1.2 × the size of /fe) for ffrf-full bodies. Needs a mesh, and a mode
    /// basis or ffrf-full in --for.
    #[arg(long = "geometric-stiffness")]
    pub geometric_stiffness: bool,

    /// Formulations the file is for, comma-separated, named as in scene files: ffrf (mode
    /// basis, reduced matrices, FFRF invariants of the consistent mass), ffrf-lumped (the same
    /// modes and reduced matrices, FFRF invariants of a lumped mass as in the conventional FFRF
    /// of SID/MNF-type files, see --lumping; `--for ffrf,ffrf-lumped` stores both sets for one
    /// comparison), fncf and rigid (what ffrf stores), gcms (GCMS fields and matrices, built
    /// from the --basis columns), ffrf-full, acf and linear (the FE matrices M_s, K̄ as CSR),
    /// nonlinear (M_s, K̄ and the /nonlinear element tables of the total-Lagrangian SVK body:
    /// w·det J and ∂N/∂X at every quadrature point, λ, μ per element; needs a mesh).
    /// `full` is read as ffrf-full. Only what they need is computed and stored.
    #[arg(long = "for", default_value = "ffrf", value_name = "LIST")]
    pub uses: String,

    /// Lumped mass of --for ffrf-lumped (/invariants/ffrf_lumped): `hrz` (Hinton–Rock–
    /// Zienkiewicz: each element's consistent diagonal scaled to the element mass; positive
    /// for every element kind; the default) or `row-sum` (row sums of M̄; refused where it
    /// gives zero or negative nodal masses: the corners of tet10, hex20, wedge15). Lumped
    /// nodes carry no rotary inertia; the modes stay M̄-orthonormal (docs/theory.md §7).
    #[arg(long, value_name = "RULE", value_parser = ["hrz", "row-sum"])]
    pub lumping: Option<String>,

    /// Length unit of the mesh coordinates (m, the default, cm or mm); they are converted to
    /// metres on read. Not for external matrices (they must be SI throughout).
    #[arg(long = "length-unit", value_name = "UNIT", value_parser = ["m", "cm", "mm"])]
    pub length_unit: Option<String>,

    /// Convergence target of the Krylov iteration: a Ritz pair of the shift-inverted operator is
    /// accepted when its residual is below TOL times its Ritz value. The summary reports the
    /// largest residual ‖K̄φ − λM̄φ‖/‖K̄φ‖ of the eigen columns (free-free, clamped, or — for
    /// --basis cb — the fixed-interface modes against the problem with the interfaces fixed);
    /// the file stores one per column.
    #[arg(long, default_value_t = 1e-12, value_name = "TOL")]
    pub tol: f64,

    /// Engine of the eigen solve: `builtin` (flexbody's own shift-invert block Krylov–Schur,
    /// one process) or `slepc` (SLEPc's Krylov–Schur with MUMPS's Cholesky of K̄ − σM̄, same
    /// shift and --tol, across the ranks of `mpiexec -n N reduce … --engine slepc`; the
    /// Rayleigh–Ritz clean-up and checks after it are the built-in ones, so the body file is
    /// the same to round-off). SLEPc and PETSc are opened at run time: Debian packages
    /// petsc-dev slepc-dev libmumps-dev openmpi-bin; FLEXBODY_PETSC_LIB / FLEXBODY_SLEPC_LIB
    /// name other library files, PETSC_OPTIONS passes PETSc/SLEPc options. Applies to
    /// free-free and --fix eigenmodes and to Craig–Bampton's fixed-interface modes with RBE2
    /// interfaces (RBE3 interfaces are refused); static and residual modes are solved
    /// built-in. Only rank 0 writes files and prints. See docs/slepc.md.
    #[arg(long, default_value = "builtin", value_name = "ENGINE", value_parser = ["builtin", "slepc"])]
    pub engine: String,

    /// Precision of the stored Cholesky factor of K̄ − σM̄ in the built-in eigen solves:
    /// `double` (the default) or `single` (half the factor's memory: ≈ 1/3 less peak memory at
    /// 300k DOF; the numeric factorisation runs in single-precision arithmetic, and every solve
    /// is refined in double precision by conjugate gradients against K̄ − σM̄, the eigen
    /// iteration's columns to a relative correction of 1e-10 and the static modes to round-off,
    /// docs/theory.md §13.13 and §13.19, so the frequencies are those of the double factor to
    /// ≈ 1e-12; the refinement's extra solves cost more CPU time than the faster factorisation
    /// saves (BENCHMARKS.md): a memory option, not a speed-up). Applies to the
    /// free-free, --fix and Craig–Bampton (RBE2) eigen solves, the last with the static
    /// (constraint) modes, which are solved with the same factor and refined the same way
    /// (docs/theory.md §13.17); --static-modes residual modes keep a double factor. Refused with --engine slepc, RBE3
    /// interfaces, and formulations that need no mode basis. A single-precision Cholesky that
    /// fails (K̄ − σM̄ singular in single precision) falls back to double; the summary's
    /// "eigen solver" row and the body file's /modes@factor_precision say which was used.
    #[arg(long = "factor-precision", value_name = "PRECISION", value_parser = ["double", "single"])]
    pub factor_precision: Option<String>,

    /// Worker threads (default: all cores) for the element assembly, the triangular solves and
    /// M̄-orthogonalisation of the eigen iteration (two independent subtrees of the factor, two
    /// halves of the rows; docs/theory.md §13.15) and, for factors of 100 M entries or more, the
    /// numeric factorisation (below that it runs on one thread, where extra threads only cost).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Print no progress. Without it, progress goes to stderr: on a terminal a line per phase
    /// with its elapsed time that is redrawn as the phase goes (its step: read mesh, assemble,
    /// ordering, numeric factor, eigen iterations with converged/wanted eigenpairs and an ETA,
    /// Craig–Bampton static solves, write); when stderr is not a terminal (a log file, a
    /// pipe), plain lines as each step and phase ends, e.g. `reduce: mode basis: numeric
    /// factor 1.23 s`.
    #[arg(long)]
    pub quiet: bool,

    /// Also write the mode shapes for ParaView into DIR (created if missing): modes.vtu (the
    /// surface with every mode ψⱼ as point field mode_<j>, stress_<j>/von_mises_<j> with
    /// --stress-modes) and modes.pvd stepping through mode_<j>.vtu, each displaced by its
    /// mode scaled to 10 % of the bounding-box diagonal ("time" = mode number). See docs/vtu.md.
    #[arg(long, value_name = "DIR")]
    pub vtu: Option<PathBuf>,
}
