//! Sparse assembly of the scalar mass matrix M_s (n×n, kg) and the stiffness K̄ (3n×3n, N/m,
//! interleaved DOFs) of a solid mesh.
//!
//! Method: the CSC pattern is built once from node adjacency (both triangles, rows sorted);
//! elements are greedily coloured so that no two elements of one colour share a node; the
//! colours are processed one after the other, the elements of a colour in parallel (rayon),
//! each computing its matrices into per-thread buffers and adding them straight into the value
//! arrays. Each value slot is written by at most one element per colour, so the result is
//! deterministic (bitwise independent of the thread count) and no element matrix is kept.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use flexbody_io::{ElementKind, Mesh};
use rayon::prelude::*;

use crate::element::matrices::{compute_into, ElementMatrices, JacobianError};
use crate::element::{family, ElementFamily};
use crate::material::{Material, MaterialError, Materials};

/// The assembled finite-element matrices of a mesh and a few cheap by-products.
#[derive(Debug, Clone)]
pub struct FeMatrices {
    /// Scalar consistent mass M_s, n×n, kg, both triangles stored (M̄ = M_s ⊗ I₃).
    pub mass_scalar: SparseColMat<usize, f64>,
    /// Stiffness K̄, 3n×3n, N/m, interleaved DOFs x₀ y₀ z₀ x₁ …, both triangles stored.
    pub stiffness: SparseColMat<usize, f64>,
    /// Total volume, m³.
    pub volume: f64,
    /// Total mass, kg (= sum of all entries of M_s).
    pub mass: f64,
    /// Per volume region (physical group name): element count, volume, mass.
    pub regions: BTreeMap<String, RegionSummary>,
    /// Number of element colours used by the parallel assembly.
    pub colours: usize,
}

/// Size of one volume region.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RegionSummary {
    /// Number of volume elements.
    pub elements: usize,
    /// Volume, m³.
    pub volume: f64,
    /// Mass, kg.
    pub mass: f64,
}

/// Why a mesh could not be assembled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssemblyError {
    /// The mesh has no volume element.
    #[error("the mesh has no volume elements: mesh the volume (gmsh -3) and put it in a physical volume group")]
    NoVolumeElements,
    /// A volume block has a kind that is not a solid element.
    #[error("region '{region}' holds {kind} elements, which are not solid elements; supported: tet4, tet10, hex8, hex20, hex27, wedge6, wedge15")]
    UnsupportedKind {
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
    },
    /// An element references a node index outside the node table.
    #[error("element {tag} ({kind}) in region '{region}' references node index {index}, but the mesh has only {node_count} nodes: the mesh file is inconsistent")]
    NodeOutOfRange {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// The bad 0-based node index.
        index: u32,
        /// Number of nodes of the mesh.
        node_count: usize,
    },
    /// An element lists the same node twice.
    #[error("element {tag} ({kind}) in region '{region}' lists node {node_tag} more than once: fix the connectivity or re-mesh")]
    RepeatedNode {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// Gmsh tag of the repeated node.
        node_tag: i64,
    },
    /// Some nodes belong to no volume element (their mass and stiffness would be zero).
    #[error("node {node_tag} (and {others} more) belongs to no volume element, so M and K would be singular: remove unused nodes (re-export from Gmsh with Mesh.SaveAll = 0) or mesh the missing volume")]
    OrphanNode {
        /// Gmsh tag of the first such node.
        node_tag: i64,
        /// How many further nodes are in the same situation.
        others: usize,
    },
    /// A material is invalid.
    #[error("material of {what}: {source}")]
    Material {
        /// `region 'name'` or `the default material`.
        what: String,
        /// The problem.
        source: MaterialError,
    },
    /// A material was given for a region the mesh does not have.
    #[error("a material is given for region '{region}', which the mesh does not have; its volume regions are: {known}")]
    UnknownRegion {
        /// The region name given.
        region: String,
        /// The mesh's region names, comma-separated.
        known: String,
    },
    /// An element has a non-positive or degenerate Jacobian.
    #[error("element {tag} ({kind}) in region '{region}': {source}{}", others_note(*others))]
    BadElement {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// The Jacobian problem.
        source: JacobianError,
        /// How many further elements failed the same check.
        others: usize,
    },
}

fn others_note(others: usize) -> String {
    if others == 0 {
        String::new()
    } else {
        format!(" ({others} more elements fail the same check)")
    }
}

/// Largest node count of a solid element (hex27).
const MAX_NODES: usize = 27;

/// One volume block as the assembly sees it.
struct Block<'m> {
    family: &'static ElementFamily,
    material: Material,
    region: &'m str,
    tags: &'m [i64],
    connectivity: &'m [u32],
}

impl Block<'_> {
    fn nodes(&self, e: usize) -> &[u32] {
        let k = self.family.node_count();
        &self.connectivity[e * k..(e + 1) * k]
    }
}

/// Volume elements in a flat numbering: global id → (block, index in block).
struct Elements<'m> {
    blocks: Vec<Block<'m>>,
    /// (block, element) per global element id.
    ids: Vec<(u32, u32)>,
}

impl Elements<'_> {
    fn nodes(&self, id: usize) -> &[u32] {
        let (b, e) = self.ids[id];
        self.blocks[b as usize].nodes(e as usize)
    }
}

/// Node → incident elements, CSR.
struct Incidence {
    ptr: Vec<usize>,
    elements: Vec<u32>,
}

impl Incidence {
    fn of(&self, node: usize) -> &[u32] {
        &self.elements[self.ptr[node]..self.ptr[node + 1]]
    }
}

/// Assemble M_s and K̄ of `mesh` with `materials` (per volume region).
pub fn assemble(mesh: &Mesh, materials: &Materials) -> Result<FeMatrices, AssemblyError> {
    let elements = collect_elements(mesh, materials)?;
    let n = mesh.node_count();
    let incidence = incidence(&elements, n);
    if let Some(first) = (0..n).find(|&i| incidence.of(i).is_empty()) {
        let others = (first + 1..n).filter(|&i| incidence.of(i).is_empty()).count();
        return Err(AssemblyError::OrphanNode {
            node_tag: node_tag(mesh, first),
            others,
        });
    }
    let (col_ptr, row_idx) = node_pattern(&elements, &incidence, n);
    let (colour_ptr, colour_elems) = colour_elements(&elements, &incidence);

    let mass_vals: Vec<AtomicU64> = (0..row_idx.len()).map(|_| AtomicU64::new(0)).collect();
    let stiff_vals: Vec<AtomicU64> = (0..9 * row_idx.len()).map(|_| AtomicU64::new(0)).collect();
    let target = Target {
        col_ptr: &col_ptr,
        row_idx: &row_idx,
        mass: &mass_vals,
        stiffness: &stiff_vals,
    };

    let mut regions: BTreeMap<String, RegionSummary> = BTreeMap::new();
    let mut failures: Vec<(usize, JacobianError)> = Vec::new();
    for c in 0..colour_ptr.len() - 1 {
        let ids = &colour_elems[colour_ptr[c]..colour_ptr[c + 1]];
        let results: Vec<Result<(f64, f64), JacobianError>> = ids
            .par_iter()
            .map_init(ElementMatrices::new, |scratch, &id| {
                let id = id as usize;
                let (b, e) = elements.ids[id];
                let block = &elements.blocks[b as usize];
                let conn = block.nodes(e as usize);
                let mut coords = [[0.0; 3]; MAX_NODES];
                for (x, &i) in coords.iter_mut().zip(conn) {
                    *x = mesh.nodes[i as usize];
                }
                compute_into(block.family, &coords[..conn.len()], &block.material, scratch)?;
                target.add(conn, scratch);
                Ok((scratch.volume, scratch.volume * block.material.density))
            })
            .collect();
        for (&id, r) in ids.iter().zip(results) {
            let block = &elements.blocks[elements.ids[id as usize].0 as usize];
            match r {
                Ok((v, m)) => {
                    let s = regions.entry(block.region.to_string()).or_default();
                    s.elements += 1;
                    s.volume += v;
                    s.mass += m;
                }
                Err(err) => failures.push((id as usize, err)),
            }
        }
    }
    if let Some(&(id, source)) = failures.iter().min_by_key(|(id, _)| *id) {
        let (b, e) = elements.ids[id];
        let block = &elements.blocks[b as usize];
        return Err(AssemblyError::BadElement {
            tag: block.tags[e as usize],
            kind: block.family.kind.name(),
            region: block.region.to_string(),
            source,
            others: failures.len() - 1,
        });
    }

    let volume = regions.values().map(|s| s.volume).sum();
    let mass = regions.values().map(|s| s.mass).sum();
    let (kcol_ptr, krow_idx) = vector_pattern(&col_ptr, &row_idx);
    let mass_scalar = SparseColMat::new(
        SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
        into_f64(mass_vals),
    );
    let stiffness = SparseColMat::new(
        SymbolicSparseColMat::new_checked(3 * n, 3 * n, kcol_ptr, None, krow_idx),
        into_f64(stiff_vals),
    );
    Ok(FeMatrices {
        mass_scalar,
        stiffness,
        volume,
        mass,
        regions,
        colours: colour_ptr.len() - 1,
    })
}

/// M̄ = M_s ⊗ I₃ (3n×3n, interleaved DOFs) from the scalar mass M_s (n×n).
pub fn expand_mass(mass_scalar: &SparseColMat<usize, f64>) -> SparseColMat<usize, f64> {
    let n = mass_scalar.ncols();
    let sym = mass_scalar.symbolic();
    let (cp, ri) = (sym.col_ptr(), sym.row_idx());
    let vals = mass_scalar.val();
    let mut col_ptr = Vec::with_capacity(3 * n + 1);
    let mut row_idx = Vec::with_capacity(3 * ri.len());
    let mut values = Vec::with_capacity(3 * ri.len());
    col_ptr.push(0);
    for j in 0..n {
        let range = cp[j]..cp[j + 1];
        for a in 0..3 {
            row_idx.extend(ri[range.clone()].iter().map(|&r| 3 * r + a));
            values.extend_from_slice(&vals[range.clone()]);
            col_ptr.push(row_idx.len());
        }
    }
    SparseColMat::new(
        SymbolicSparseColMat::new_checked(3 * mass_scalar.nrows(), 3 * n, col_ptr, None, row_idx),
        values,
    )
}

fn node_tag(mesh: &Mesh, index: usize) -> i64 {
    mesh.node_tags.get(index).copied().unwrap_or(index as i64 + 1)
}

/// Validate materials and connectivity; number the volume elements.
fn collect_elements<'m>(
    mesh: &'m Mesh,
    materials: &Materials,
) -> Result<Elements<'m>, AssemblyError> {
    materials.validate().map_err(|(region, source)| AssemblyError::Material {
        what: match region {
            Some(r) => format!("region '{r}'"),
            None => "the default material".to_string(),
        },
        source,
    })?;
    let known = mesh.region_names();
    if let Some(region) = materials.per_region.keys().find(|r| !known.contains(r)) {
        return Err(AssemblyError::UnknownRegion {
            region: region.clone(),
            known: known.join(", "),
        });
    }
    let n = mesh.node_count();
    let mut blocks = Vec::new();
    let mut ids = Vec::new();
    for block in mesh.volumes.iter().filter(|b| !b.is_empty()) {
        let fam = family(block.kind)
            .filter(|_| block.kind.dim() == 3)
            .ok_or_else(|| AssemblyError::UnsupportedKind {
                kind: block.kind.name(),
                region: block.group.clone(),
            })?;
        for e in 0..block.len() {
            check_connectivity(mesh, block.kind, &block.group, block.tags[e], block.element(e), n)?;
        }
        let b = blocks.len() as u32;
        ids.extend((0..block.len() as u32).map(|e| (b, e)));
        blocks.push(Block {
            family: fam,
            material: *materials.for_region(&block.group),
            region: &block.group,
            tags: &block.tags,
            connectivity: &block.connectivity,
        });
    }
    if ids.is_empty() {
        return Err(AssemblyError::NoVolumeElements);
    }
    Ok(Elements { blocks, ids })
}

fn check_connectivity(
    mesh: &Mesh,
    kind: ElementKind,
    region: &str,
    tag: i64,
    conn: &[u32],
    n: usize,
) -> Result<(), AssemblyError> {
    for (a, &i) in conn.iter().enumerate() {
        if i as usize >= n {
            return Err(AssemblyError::NodeOutOfRange {
                tag,
                kind: kind.name(),
                region: region.to_string(),
                index: i,
                node_count: n,
            });
        }
        if conn[..a].contains(&i) {
            return Err(AssemblyError::RepeatedNode {
                tag,
                kind: kind.name(),
                region: region.to_string(),
                node_tag: node_tag(mesh, i as usize),
            });
        }
    }
    Ok(())
}

fn incidence(elements: &Elements, n: usize) -> Incidence {
    let mut ptr = vec![0usize; n + 1];
    for id in 0..elements.ids.len() {
        for &i in elements.nodes(id) {
            ptr[i as usize + 1] += 1;
        }
    }
    for i in 0..n {
        ptr[i + 1] += ptr[i];
    }
    let mut fill = ptr.clone();
    let mut list = vec![0u32; ptr[n]];
    for id in 0..elements.ids.len() {
        for &i in elements.nodes(id) {
            list[fill[i as usize]] = id as u32;
            fill[i as usize] += 1;
        }
    }
    Incidence {
        ptr,
        elements: list,
    }
}

/// Scalar CSC pattern (both triangles, sorted rows): column i holds every node sharing an
/// element with node i.
fn node_pattern(elements: &Elements, incidence: &Incidence, n: usize) -> (Vec<usize>, Vec<usize>) {
    let columns: Vec<Vec<usize>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut rows: Vec<usize> = incidence
                .of(i)
                .iter()
                .flat_map(|&id| elements.nodes(id as usize).iter().map(|&j| j as usize))
                .collect();
            rows.sort_unstable();
            rows.dedup();
            rows
        })
        .collect();
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    for c in &columns {
        col_ptr.push(col_ptr.last().unwrap() + c.len());
    }
    let mut row_idx = Vec::with_capacity(col_ptr[n]);
    for c in columns {
        row_idx.extend_from_slice(&c);
    }
    (col_ptr, row_idx)
}

/// 3×3-block expansion of the scalar pattern: column 3i+a holds rows 3j, 3j+1, 3j+2 for every
/// row j of scalar column i, so entry (3j+b, 3i+a) sits at 9·ptr[i] + 3·a·len_i + 3·p + b.
fn vector_pattern(col_ptr: &[usize], row_idx: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n = col_ptr.len() - 1;
    let mut kptr = Vec::with_capacity(3 * n + 1);
    let mut krow = Vec::with_capacity(9 * row_idx.len());
    kptr.push(0);
    for i in 0..n {
        let rows = &row_idx[col_ptr[i]..col_ptr[i + 1]];
        for _ in 0..3 {
            for &j in rows {
                krow.extend_from_slice(&[3 * j, 3 * j + 1, 3 * j + 2]);
            }
            kptr.push(krow.len());
        }
    }
    (kptr, krow)
}

/// Greedy colouring: no two elements of one colour share a node. Returns (colour pointers,
/// element ids grouped by colour).
fn colour_elements(elements: &Elements, incidence: &Incidence) -> (Vec<usize>, Vec<u32>) {
    let ne = elements.ids.len();
    let mut colour = vec![u32::MAX; ne];
    let mut mark: Vec<usize> = Vec::new(); // mark[c] == id+1: colour c taken by a neighbour of id
    let mut count: Vec<usize> = Vec::new();
    for id in 0..ne {
        for &node in elements.nodes(id) {
            for &other in incidence.of(node as usize) {
                let c = colour[other as usize];
                if c != u32::MAX {
                    mark[c as usize] = id + 1;
                }
            }
        }
        let c = mark.iter().position(|&m| m != id + 1).unwrap_or(mark.len());
        if c == mark.len() {
            mark.push(0);
            count.push(0);
        }
        colour[id] = c as u32;
        count[c] += 1;
    }
    let mut ptr = vec![0usize; count.len() + 1];
    for c in 0..count.len() {
        ptr[c + 1] = ptr[c] + count[c];
    }
    let mut fill = ptr.clone();
    let mut grouped = vec![0u32; ne];
    for (id, &c) in colour.iter().enumerate() {
        grouped[fill[c as usize]] = id as u32;
        fill[c as usize] += 1;
    }
    (ptr, grouped)
}

/// Where element matrices are added: the shared pattern and the value arrays.
struct Target<'a> {
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
    mass: &'a [AtomicU64],
    stiffness: &'a [AtomicU64],
}

/// `slot += v`. Only one element of a colour touches a slot, so a relaxed load/store pair is
/// race-free here (the atomics only make the sharing across threads safe Rust).
#[inline]
fn add(slot: &AtomicU64, v: f64) {
    let cur = f64::from_bits(slot.load(Ordering::Relaxed));
    slot.store((cur + v).to_bits(), Ordering::Relaxed);
}

impl Target<'_> {
    /// Add one element's mass and stiffness (nodes `conn`) into the global values.
    fn add(&self, conn: &[u32], em: &ElementMatrices) {
        let k = conn.len();
        let nd = 3 * k;
        for (a, &ca) in conn.iter().enumerate() {
            let col = ca as usize;
            let start = self.col_ptr[col];
            let rows = &self.row_idx[start..self.col_ptr[col + 1]];
            let len = rows.len();
            for (b, &cb) in conn.iter().enumerate() {
                let p = rows
                    .binary_search(&(cb as usize))
                    .expect("the pattern holds every pair of nodes of an element");
                add(&self.mass[start + p], em.mass[b * k + a]);
                for i in 0..3 {
                    let base = 9 * start + 3 * i * len + 3 * p;
                    for j in 0..3 {
                        add(
                            &self.stiffness[base + j],
                            em.stiffness[(3 * b + j) * nd + 3 * a + i],
                        );
                    }
                }
            }
        }
    }
}

fn into_f64(values: Vec<AtomicU64>) -> Vec<f64> {
    values
        .into_iter()
        .map(|a| f64::from_bits(a.into_inner()))
        .collect()
}
