//! Stress modes: the nodal Cauchy stress of each mode shape (docs/theory.md §13.5), Pa per unit
//! modal coordinate, components `σxx σyy σzz σyz σxz σxy` ([`STRESS_COMPONENTS`]).
//!
//! Method, for every supported solid element (tet4, tet10, hex8, hex20, hex27, wedge6, wedge15):
//! * per element e and each of its nodes i, the strain `ε = sym(∇u)` is evaluated **at the node's
//!   reference coordinates** (the element's own polynomial field, i.e. exact extrapolation of the
//!   element field to its nodes), and `σ = λ tr(ε) I + 2με` with the material of e's region;
//! * nodal value = `Σ_e V_e σ_e(node) / Σ_e V_e` over the elements e containing the node
//!   (volume-weighted average; `V_e` from the mass quadrature rule).
//!
//! **Material regions.** Values are never averaged across a material interface. A *material
//! region* is the set of elements whose material has the same (E, ν) (physical volume groups with
//! equal elastic constants are one region, since the stress field is continuous between them). A
//! node touching several regions gets the average over the elements of **one** region only: the
//! one with the largest attached volume (ties, equal to 1e-12 relative: the region met first in
//! the mesh's block order).
//! The count of such nodes is reported ([`StressModes::multi_region_nodes`]); their value is the
//! one-sided limit from that region.
//!
//! The method is stored as two sparse operators ([`recovery_operators`]): S (6n × 3n, Pa/m) and
//! E (6n × 3n, 1/m) with σ_nodal = S c̄_f, ε_nodal = E c̄_f for any elastic displacement c̄_f in
//! body axes (docs/theory.md §13.7); the stress modes are S applied to the columns of the basis
//! ([`apply_to_modes`]), so the modal and full-order stresses come from one code path.
//!
//! Parallelism: element volumes and Jacobian checks run in parallel over elements; the rows of
//! each node are gathered by one task, in a fixed order, so the result is deterministic.

use faer::MatRef;
use flexbody_io::body::Csr;
use flexbody_io::Mesh;
use rayon::prelude::*;

use crate::element::{family, physical_gradients, ElementFamily, JacobianError};
use crate::material::{Material, MaterialError, Materials};

/// Names of the six stress components, in storage order (Pa).
pub const STRESS_COMPONENTS: [&str; 6] = ["sxx", "syy", "szz", "syz", "sxz", "sxy"];

/// Nodal stress of every mode.
#[derive(Debug, Clone, PartialEq)]
pub struct StressModes {
    /// Number of nodes n.
    pub n_nodes: usize,
    /// Number of modes m.
    pub n_modes: usize,
    /// n × 6m row-major: `data[i·6m + 6j + c]` = component c of mode j at node i (Pa per unit
    /// modal coordinate).
    pub data: Vec<f64>,
    /// Nodes that touch more than one material region (see the module documentation).
    pub multi_region_nodes: usize,
}

impl StressModes {
    /// The six stress components of mode `mode` at node `node` (Pa per unit modal coordinate).
    pub fn at(&self, node: usize, mode: usize) -> [f64; 6] {
        let s = node * 6 * self.n_modes + 6 * mode;
        std::array::from_fn(|c| self.data[s + c])
    }
}

/// Why stress modes could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum StressError {
    /// The basis does not have 3n rows.
    #[error("shape mismatch: the basis has {rows} rows, the mesh {n_nodes} nodes (3n = {} rows expected)", 3 * n_nodes)]
    Shape {
        /// Basis rows.
        rows: usize,
        /// Mesh nodes.
        n_nodes: usize,
    },
    /// A volume block is not a supported solid element.
    #[error("region '{region}' holds {kind} elements, which are not solid elements; supported: tet4, tet10, hex8, hex20, hex27, wedge6, wedge15")]
    UnsupportedKind {
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
    },
    /// An element references a node outside the mesh.
    #[error("element {tag} in region '{region}' references node index {index}, but the mesh has {n_nodes} nodes: the mesh file is inconsistent")]
    NodeOutOfRange {
        /// Gmsh element tag.
        tag: i64,
        /// Region name.
        region: String,
        /// The bad index.
        index: u32,
        /// Node count.
        n_nodes: usize,
    },
    /// A material is invalid.
    #[error("material of {what}: {source}")]
    Material {
        /// `region 'name'` or `the default material`.
        what: String,
        /// The problem.
        source: MaterialError,
    },
    /// The Jacobian at a node of an element is bad.
    #[error("element {tag} ({kind}) in region '{region}': {source}")]
    BadElement {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// The Jacobian problem.
        source: Box<JacobianError>,
    },
    /// A node belongs to no volume element.
    #[error("node {node_tag} belongs to no volume element, so it has no stress: remove unused nodes (Mesh.SaveAll = 0)")]
    OrphanNode {
        /// Gmsh tag of the node.
        node_tag: i64,
    },
}

struct Block<'m> {
    family: &'static ElementFamily,
    material: Material,
    region_id: usize,
    group: &'m str,
    tags: &'m [i64],
    connectivity: &'m [u32],
}

impl Block<'_> {
    fn nodes(&self, e: usize) -> &[u32] {
        let k = self.family.node_count();
        &self.connectivity[e * k..(e + 1) * k]
    }
}

/// The nodal stress- and strain-recovery operators of a mesh (docs/theory.md §13.7): for the
/// elastic displacement c̄_f in body axes (3n, interleaved, m), σ_nodal = S c̄_f and
/// ε_nodal = E c̄_f, rows `6i + c` = component c (xx yy zz yz xz xy) at node i, with the
/// per-region volume-weighted nodal averaging of the module documentation baked in.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoveryOperators {
    /// Number of nodes n.
    pub n_nodes: usize,
    /// S, 6n × 3n \[Pa/m\]; exact zeros are not stored.
    pub stress: Csr,
    /// E, 6n × 3n \[1/m\], engineering shear strains γ = 2ε in rows `6i+3 … 6i+5`.
    pub strain: Csr,
    /// Nodes that touch more than one material region (see the module documentation).
    pub multi_region_nodes: usize,
}

/// The rows of S and E of one node: for each neighbour node k (sorted), the 6 × 3 blocks.
struct NodeRows {
    neighbours: Vec<usize>,
    strain: Vec<[[f64; 3]; 6]>,
    stress: Vec<[[f64; 3]; 6]>,
    multi_region: bool,
}

/// The recovery operators S and E of `mesh` with `materials` (docs/theory.md §13.7).
pub fn recovery_operators(
    mesh: &Mesh,
    materials: &Materials,
) -> Result<RecoveryOperators, StressError> {
    let n = mesh.node_count();
    let blocks = collect_blocks(mesh, materials)?;
    let ids: Vec<(usize, usize)> = blocks
        .iter()
        .enumerate()
        .flat_map(|(b, blk)| (0..blk.tags.len()).map(move |e| (b, e)))
        .collect();
    // phase 1, parallel over elements: node range, Jacobian at every node, volume
    let volumes: Vec<Result<f64, StressError>> = ids
        .par_iter()
        .map(|&(b, e)| element_volume(&blocks[b], e, &mesh.nodes))
        .collect();
    let volumes: Vec<f64> = volumes.into_iter().collect::<Result<_, _>>()?;
    let incidence = Incidence::new(&blocks, &ids, n);
    if let Some(i) = (0..n).find(|&i| incidence.of(i).is_empty()) {
        return Err(StressError::OrphanNode {
            node_tag: mesh.node_tags.get(i).copied().unwrap_or(i as i64 + 1),
        });
    }
    // phase 2, parallel over nodes: the averaged rows of each node
    let n_regions = blocks.iter().map(|b| b.region_id + 1).max().unwrap_or(1);
    let rows: Vec<NodeRows> = (0..n)
        .into_par_iter()
        .map(|node| node_rows(mesh, &blocks, &ids, &volumes, incidence.of(node), n_regions))
        .collect();
    let multi = rows.iter().filter(|r| r.multi_region).count();
    Ok(RecoveryOperators {
        n_nodes: n,
        stress: to_csr(&rows, n, |r| &r.stress),
        strain: to_csr(&rows, n, |r| &r.strain),
        multi_region_nodes: multi,
    })
}

/// Nodal stress modes of `basis` (3n × m, m per unit modal coordinate, interleaved DOFs) on
/// `mesh` with `materials`: S applied to every column (see the module documentation).
pub fn stress_modes(
    mesh: &Mesh,
    materials: &Materials,
    basis: MatRef<'_, f64>,
) -> Result<StressModes, StressError> {
    let n = mesh.node_count();
    if basis.nrows() != 3 * n {
        return Err(StressError::Shape {
            rows: basis.nrows(),
            n_nodes: n,
        });
    }
    let ops = recovery_operators(mesh, materials)?;
    Ok(apply_to_modes(&ops, basis))
}

/// S applied to each column of `basis` (3n × m): the stress modes (n × 6m table).
pub fn apply_to_modes(ops: &RecoveryOperators, basis: MatRef<'_, f64>) -> StressModes {
    let (n, m) = (ops.n_nodes, basis.ncols());
    let s = &ops.stress;
    let mut data = vec![0.0; n * 6 * m];
    data.par_chunks_mut((6 * m).max(1))
        .enumerate()
        .for_each(|(node, row)| {
            for c in 0..6 {
                let r = 6 * node + c;
                for k in s.indptr[r]..s.indptr[r + 1] {
                    let (col, v) = (s.indices[k], s.data[k]);
                    for j in 0..m {
                        row[6 * j + c] += v * basis[(col, j)];
                    }
                }
            }
        });
    StressModes {
        n_nodes: n,
        n_modes: m,
        data,
        multi_region_nodes: ops.multi_region_nodes,
    }
}

/// Node → (element id, local index) incidence, CSR-like.
struct Incidence {
    start: Vec<usize>,
    incident: Vec<(u32, u8)>,
}

impl Incidence {
    fn new(blocks: &[Block], ids: &[(usize, usize)], n: usize) -> Incidence {
        let mut start = vec![0usize; n + 1];
        for &(b, e) in ids {
            for &i in blocks[b].nodes(e) {
                start[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut incident = vec![(0u32, 0u8); start[n]];
        for (id, &(b, e)) in ids.iter().enumerate() {
            for (local, &i) in blocks[b].nodes(e).iter().enumerate() {
                incident[fill[i as usize]] = (id as u32, local as u8);
                fill[i as usize] += 1;
            }
        }
        Incidence { start, incident }
    }

    fn of(&self, node: usize) -> &[(u32, u8)] {
        &self.incident[self.start[node]..self.start[node + 1]]
    }
}

/// The averaged strain and stress rows of one node from its incident elements `inc`: only the
/// elements of the region with the largest attached volume count (module documentation).
fn node_rows(
    mesh: &Mesh,
    blocks: &[Block],
    ids: &[(usize, usize)],
    volumes: &[f64],
    inc: &[(u32, u8)],
    n_regions: usize,
) -> NodeRows {
    let mut per_region = vec![0.0; n_regions];
    for &(id, _) in inc {
        per_region[blocks[ids[id as usize].0].region_id] += volumes[id as usize];
    }
    let touched = per_region.iter().filter(|&&v| v > 0.0).count();
    // largest attached volume; equal up to round-off (1e-12 relative) is a tie, won by the
    // region met first
    let vmax = per_region.iter().copied().fold(0.0f64, f64::max);
    let region = (0..n_regions)
        .find(|&r| per_region[r] >= vmax * (1.0 - 1e-12))
        .unwrap_or(0);
    let mut acc: std::collections::BTreeMap<usize, [[f64; 3]; 6]> = Default::default();
    let mut material = None;
    let mut g = vec![[0.0; 3]; 27];
    for &(id, local) in inc {
        let (b, e) = ids[id as usize];
        let blk = &blocks[b];
        if blk.region_id != region {
            continue;
        }
        material = Some(blk.material);
        let w = volumes[id as usize] / per_region[region];
        let conn = blk.nodes(e);
        let coords: Vec<[f64; 3]> = conn.iter().map(|&i| mesh.nodes[i as usize]).collect();
        let xi = blk.family.reference_nodes[local as usize];
        let g = &mut g[..conn.len()];
        // checked in phase 1, so this cannot fail here
        if physical_gradients(blk.family, &coords, xi, g).is_err() {
            continue;
        }
        for (&k, gk) in conn.iter().zip(g.iter()) {
            let block = acc.entry(k as usize).or_insert([[0.0; 3]; 6]);
            for (r, row) in strain_block(gk).iter().enumerate() {
                for d in 0..3 {
                    block[r][d] += w * row[d];
                }
            }
        }
    }
    let d = material.map_or([[0.0; 6]; 6], |m| elasticity(&m));
    let neighbours: Vec<usize> = acc.keys().copied().collect();
    let strain: Vec<[[f64; 3]; 6]> = acc.into_values().collect();
    let stress = strain
        .iter()
        .map(|e| {
            std::array::from_fn(|r| {
                std::array::from_fn(|c| (0..6).map(|k| d[r][k] * e[k][c]).sum())
            })
        })
        .collect();
    NodeRows {
        neighbours,
        strain,
        stress,
        multi_region: touched > 1,
    }
}

/// The 6 × 3 block of the strain–displacement matrix B of one element node with physical
/// shape-function gradient `g` (1/m): Voigt strain `εxx εyy εzz γyz γxz γxy` per unit
/// displacement of that node in x, y, z (docs/theory.md §13.7).
fn strain_block(g: &[f64; 3]) -> [[f64; 3]; 6] {
    [
        [g[0], 0.0, 0.0],
        [0.0, g[1], 0.0],
        [0.0, 0.0, g[2]],
        [0.0, g[2], g[1]],
        [g[2], 0.0, g[0]],
        [g[1], g[0], 0.0],
    ]
}

/// The isotropic elasticity matrix D (Pa) in Voigt order `xx yy zz yz xz xy` with
/// engineering shear strains: σ = D [εxx εyy εzz γyz γxz γxy], built from [`Material::stress`].
fn elasticity(material: &Material) -> [[f64; 6]; 6] {
    let mut d = [[0.0; 6]; 6];
    for c in 0..6 {
        let mut eps = [[0.0; 3]; 3];
        let (a, b) = VOIGT[c];
        if a == b {
            eps[a][a] = 1.0;
        } else {
            eps[a][b] = 0.5;
            eps[b][a] = 0.5;
        }
        let s = material.stress(&eps);
        for (r, &(i, j)) in VOIGT.iter().enumerate() {
            d[r][c] = s[i][j];
        }
    }
    d
}

/// Tensor indices of the Voigt components `xx yy zz yz xz xy`.
const VOIGT: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// The 6n × 3n CSR matrix of the per-node blocks `part(row)`; exact zeros are left out.
fn to_csr(rows: &[NodeRows], n: usize, part: impl Fn(&NodeRows) -> &Vec<[[f64; 3]; 6]>) -> Csr {
    let mut csr = Csr {
        nrows: 6 * n,
        ncols: 3 * n,
        indptr: Vec::with_capacity(6 * n + 1),
        indices: Vec::new(),
        data: Vec::new(),
    };
    csr.indptr.push(0);
    for r in rows {
        let blocks = part(r);
        for c in 0..6 {
            for (&k, block) in r.neighbours.iter().zip(blocks) {
                for (d, &v) in block[c].iter().enumerate() {
                    if v != 0.0 {
                        csr.indices.push(3 * k + d);
                        csr.data.push(v);
                    }
                }
            }
            csr.indptr.push(csr.data.len());
        }
    }
    csr
}

/// Volume of element `e` of `blk` (mass rule, m³), after checking its node indices and the
/// Jacobian at each of its nodes.
fn element_volume(blk: &Block, e: usize, nodes: &[[f64; 3]]) -> Result<f64, StressError> {
    let conn = blk.nodes(e);
    let bad = |source: JacobianError| StressError::BadElement {
        tag: blk.tags[e],
        kind: blk.family.kind.name(),
        region: blk.group.to_string(),
        source: Box::new(source),
    };
    if let Some(&i) = conn.iter().find(|&&i| i as usize >= nodes.len()) {
        return Err(StressError::NodeOutOfRange {
            tag: blk.tags[e],
            region: blk.group.to_string(),
            index: i,
            n_nodes: nodes.len(),
        });
    }
    let coords: Vec<[f64; 3]> = conn.iter().map(|&i| nodes[i as usize]).collect();
    let mut g = vec![[0.0; 3]; conn.len()];
    for &xi in blk.family.reference_nodes {
        physical_gradients(blk.family, &coords, xi, &mut g).map_err(bad)?;
    }
    let rule = &blk.family.mass_rule;
    let mut volume = 0.0;
    for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
        volume += w * physical_gradients(blk.family, &coords, xi, &mut g).map_err(bad)?;
    }
    Ok(volume)
}

/// The solid blocks with their materials and material-region ids.
fn collect_blocks<'m>(
    mesh: &'m Mesh,
    materials: &Materials,
) -> Result<Vec<Block<'m>>, StressError> {
    materials
        .validate()
        .map_err(|(region, source)| StressError::Material {
            what: match region {
                Some(r) => format!("region '{r}'"),
                None => "the default material".to_string(),
            },
            source,
        })?;
    let mut elastic: Vec<(f64, f64)> = Vec::new();
    let mut blocks = Vec::new();
    for block in mesh.volumes.iter().filter(|b| !b.is_empty()) {
        let fam = family(block.kind)
            .filter(|_| block.kind.dim() == 3)
            .ok_or_else(|| StressError::UnsupportedKind {
                kind: block.kind.name(),
                region: block.group.clone(),
            })?;
        let material = *materials.for_region(&block.group);
        let key = (material.youngs_modulus, material.poisson_ratio);
        let region_id = match elastic.iter().position(|&k| k == key) {
            Some(r) => r,
            None => {
                elastic.push(key);
                elastic.len() - 1
            }
        };
        blocks.push(Block {
            family: fam,
            material,
            region_id,
            group: &block.group,
            tags: &block.tags,
            connectivity: &block.connectivity,
        });
    }
    Ok(blocks)
}
