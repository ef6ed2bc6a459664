//! HDF5 names of the schema v1 groups, datasets and attributes, shared by writer and reader.

pub const ATTR_FORMAT: &str = "format";
pub const ATTR_VERSION: &str = "version";
pub const ATTR_UNITS: &str = "units";
pub const ATTR_DOF_ORDER: &str = "dof_order";
pub const ATTR_CREATED_BY: &str = "created_by";
pub const ATTR_SOURCE_SHA256: &str = "source_sha256";
pub const ATTR_SOURCE_NAME: &str = "source_name";

pub const MESH: &str = "mesh";
pub const NODES: &str = "nodes";
pub const NODE_TAGS: &str = "node_tags";
pub const SURFACE: &str = "surface";
pub const ELEMENTS: &str = "elements";
pub const NODE_SETS: &str = "node_sets";

pub const MATERIAL: &str = "material";
pub const ATTR_E: &str = "E";
pub const ATTR_NU: &str = "nu";
pub const ATTR_RHO: &str = "rho";

pub const FE: &str = "fe";
pub const MASS_SCALAR: &str = "mass_scalar";
pub const STIFFNESS: &str = "stiffness";
pub const ATTR_MASS_KIND: &str = "mass_kind";
pub const INDPTR: &str = "indptr";
pub const INDICES: &str = "indices";
pub const DATA: &str = "data";
pub const ATTR_SHAPE: &str = "shape";

pub const MODES: &str = "modes";
pub const BASIS: &str = "basis";
pub const EIGENVALUES: &str = "eigenvalues";
pub const FREQUENCIES_HZ: &str = "frequencies_hz";
pub const RESIDUALS: &str = "residuals";
pub const TABLE: &str = "table";
pub const TABLE_KIND: &str = "kind";
pub const TABLE_INTERFACE: &str = "interface";
pub const TABLE_DOF: &str = "dof";
pub const TABLE_FREQ_HZ: &str = "freq_hz";
/// Optional column of `/modes/table`: what each stored column is, in words.
pub const TABLE_LABEL: &str = "label";
pub const ATTR_BASIS_KIND: &str = "basis_kind";
pub const ATTR_FIXED_NODE_SET: &str = "fixed_node_set";
pub const ATTR_RIGID_MODES_REMOVED: &str = "rigid_modes_removed";
/// Optional attribute of `/modes`: precision of the sparse factor of the eigen solve.
pub const ATTR_FACTOR_PRECISION: &str = "factor_precision";

/// Optional subgroup of `/modes`: what a Craig–Bampton basis is made of.
pub const CRAIG_BAMPTON: &str = "craig_bampton";
pub const RAW_KIND: &str = "raw_kind";
pub const RAW_INTERFACE: &str = "raw_interface";
pub const RAW_DOF: &str = "raw_dof";
pub const RAW_LABEL: &str = "raw_label";
pub const FI_EIGENVALUES: &str = "fixed_interface_eigenvalues";
pub const FI_FREQUENCIES_HZ: &str = "fixed_interface_frequencies_hz";
pub const FI_RESIDUALS: &str = "fixed_interface_residuals";
pub const COEFFICIENTS: &str = "coefficients";
pub const PARTICIPATION: &str = "participation";
pub const ATTR_FRAME_INTERFACE: &str = "frame_interface";

pub const REDUCED: &str = "reduced";
pub const MASS: &str = "mass";
pub const DAMPING: &str = "damping";

/// Rows of a basis chunk: chunks of (min(3n, BASIS_CHUNK_ROWS), m).
pub const BASIS_CHUNK_ROWS: usize = 4096;

pub const ATTR_USES: &str = "uses";
/// Root attribute: point masses added to M̄, `target:kg` entries separated by `;`.
pub const ATTR_ADDED_MASSES: &str = "added_masses";

pub const INTERFACES: &str = "interfaces";
pub const NODES_OF_INTERFACE: &str = "nodes";
pub const WEIGHTS: &str = "weights";
pub const ATTR_KIND: &str = "kind";
pub const ATTR_REFERENCE_POINT: &str = "reference_point";
pub const ATTR_AREA: &str = "area";
pub const ATTR_WEIGHT_RULE: &str = "weight_rule";

pub const INVARIANTS: &str = "invariants";
pub const FFRF: &str = "ffrf";
/// Subgroup of `/invariants`: the FFRF invariants of a lumped (diagonal) mass.
pub const FFRF_LUMPED: &str = "ffrf_lumped";
/// Dataset of `/invariants/ffrf_lumped`: the lumped nodal masses.
pub const NODAL_MASSES: &str = "nodal_masses";
/// Attribute of `/invariants/ffrf_lumped`: the lumping rule.
pub const ATTR_LUMPING: &str = "lumping";
pub const FIRST_MOMENT: &str = "first_moment";
pub const SECOND_MOMENT: &str = "second_moment";
pub const INERTIA: &str = "inertia";
pub const PHIT_PSI: &str = "phit_psi";
pub const X_PSI: &str = "x_psi";
pub const PSI_PSI: &str = "psi_psi";
pub const ATTR_FRAME_ORIGIN: &str = "frame_origin";
pub const ATTR_N_MODES: &str = "n_modes";

pub const GCMS: &str = "gcms";
pub const FIELDS: &str = "fields";
pub const FIELD_NAMES: &str = "field_names";
pub const GRAVITY: &str = "gravity";
pub const ATTR_REFERENCE_NODE: &str = "reference_node";
pub const ATTR_LENGTH_SCALE: &str = "length_scale";
pub const ATTR_COND_BEFORE: &str = "cond_before";
pub const ATTR_COND_AFTER: &str = "cond_after";
pub const ATTR_REMOVED_FIELDS: &str = "removed_fields";
pub const ATTR_DEPENDENCE_TOL: &str = "dependence_tol";

pub const STRESS: &str = "stress";
pub const STRESS_MODES: &str = "modes";
pub const ATTR_COMPONENTS: &str = "components";
pub const ATTR_AVERAGING: &str = "averaging";
/// Value of `/stress@components`: the Voigt order of the six columns of each mode.
pub const STRESS_COMPONENTS: &str = "xx yy zz yz xz xy";
