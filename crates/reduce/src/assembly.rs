//! Sparse assembly of the scalar mass matrix M_s (n×n, kg) and the stiffness K̄ (3n×3n, N/m,
//! interleaved DOFs) of a solid mesh.
//!
//! Method: the CSC pattern is built once from node adjacency (both triangles stored, rows
//! sorted; K̄'s pattern is its 3×3-block expansion). Elements are sorted along a Morton curve,
//! cut into compact chunks and the chunks coloured so that no two chunks of one colour share a
//! node (see `assembly/schedule.rs`); colours run one after the other, the chunks of a colour
//! in parallel (rayon), each element computing its matrices into per-thread buffers and adding
//! them straight into the value arrays. Each value slot is written by at most one thread per
//! colour and in a fixed order, so the result is deterministic (bitwise independent of the
//! thread count) and no element matrix is kept. Memory: the value and row-index arrays
//! (≈ 18 bytes per stored entry of K̄) plus O(elements) bookkeeping.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use flexbody_io::{ElementKind, Mesh};
use rayon::prelude::*;

use crate::element::matrices::{compute_into, ElementMatrices, JacobianError};
use crate::element::{family, ElementFamily};
use crate::material::{Material, MaterialError, Materials};

mod pattern;
mod schedule;

use pattern::{incidence, node_pattern, vector_pattern};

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
    /// Wall-clock time of each phase.
    pub timings: AssemblyTimings,
}

/// Wall-clock seconds spent in each phase of [`assemble`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AssemblyTimings {
    /// Checks, node→element incidence and the sparsity pattern, s.
    pub pattern: f64,
    /// Element colouring, s.
    pub colouring: f64,
    /// Element matrices and their scatter into the values, s.
    pub elements: f64,
    /// Building the final faer matrices (3×3-block pattern of K̄), s.
    pub finish: f64,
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
    #[error("node {node_tag}{} belongs to no volume element, so M and K would be singular: remove unused nodes (re-export from Gmsh with Mesh.SaveAll = 0) or mesh the missing volume", and_more(*others))]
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
        /// The Jacobian problem (boxed to keep the error small).
        source: Box<JacobianError>,
        /// How many further elements failed the same check.
        others: usize,
    },
}

fn and_more(others: usize) -> String {
    if others == 0 {
        String::new()
    } else {
        format!(" (and {others} more nodes)")
    }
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

/// Assemble M_s and K̄ of `mesh` with `materials` (per volume region).
pub fn assemble(mesh: &Mesh, materials: &Materials) -> Result<FeMatrices, AssemblyError> {
    let mut clock = Instant::now();
    let mut lap = move || {
        let now = Instant::now();
        let dt = (now - clock).as_secs_f64();
        clock = now;
        dt
    };
    let elements = collect_elements(mesh, materials)?;
    let n = mesh.node_count();
    let incidence = incidence(&elements, n);
    if let Some(first) = (0..n).find(|&i| incidence.of(i).is_empty()) {
        let others = (first + 1..n)
            .filter(|&i| incidence.of(i).is_empty())
            .count();
        return Err(AssemblyError::OrphanNode {
            node_tag: node_tag(mesh, first),
            others,
        });
    }
    let (col_ptr, row_idx) = node_pattern(&elements, &incidence, n);
    let pattern = lap();
    let schedule = schedule::schedule(&mesh.nodes, &elements, &incidence);
    let colouring = lap();

    let mass_vals: Vec<AtomicU64> = (0..row_idx.len()).map(|_| AtomicU64::new(0)).collect();
    let stiff_vals: Vec<AtomicU64> = (0..9 * row_idx.len()).map(|_| AtomicU64::new(0)).collect();
    let target = Target {
        col_ptr: &col_ptr,
        row_idx: &row_idx,
        mass: &mass_vals,
        stiffness: &stiff_vals,
    };

    // per element: Ok(volume) or the Jacobian problem; written once per element
    let mut outcome: Vec<Result<f64, JacobianError>> = vec![Ok(0.0); elements.ids.len()];
    for colour in 0..schedule.colours() {
        let chunks = &schedule.chunks[schedule.colour_ptr[colour]..schedule.colour_ptr[colour + 1]];
        let results: Vec<Vec<Result<f64, JacobianError>>> = chunks
            .par_iter()
            .map_init(ElementMatrices::new, |scratch, &chunk| {
                schedule
                    .chunk(chunk as usize)
                    .iter()
                    .map(|&id| {
                        let (b, e) = elements.ids[id as usize];
                        let block = &elements.blocks[b as usize];
                        let conn = block.nodes(e as usize);
                        let mut coords = [[0.0; 3]; MAX_NODES];
                        for (x, &i) in coords.iter_mut().zip(conn) {
                            *x = mesh.nodes[i as usize];
                        }
                        compute_into(
                            block.family,
                            &coords[..conn.len()],
                            &block.material,
                            scratch,
                        )?;
                        target.add(conn, scratch);
                        Ok(scratch.volume)
                    })
                    .collect()
            })
            .collect();
        for (&chunk, r) in chunks.iter().zip(results) {
            for (&id, r) in schedule.chunk(chunk as usize).iter().zip(r) {
                outcome[id as usize] = r;
            }
        }
    }
    let failures: Vec<(usize, JacobianError)> = outcome
        .iter()
        .enumerate()
        .filter_map(|(id, r)| r.err().map(|e| (id, e)))
        .collect();
    if let Some(&(id, source)) = failures.first() {
        let (b, e) = elements.ids[id];
        let block = &elements.blocks[b as usize];
        return Err(AssemblyError::BadElement {
            tag: block.tags[e as usize],
            kind: block.family.kind.name(),
            region: block.region.to_string(),
            source: Box::new(source),
            others: failures.len() - 1,
        });
    }
    let mut regions: BTreeMap<String, RegionSummary> = BTreeMap::new();
    for (&(b, _), r) in elements.ids.iter().zip(&outcome) {
        let (block, Ok(v)) = (&elements.blocks[b as usize], *r) else {
            continue; // unreachable: failures were returned above
        };
        let s = regions.entry(block.region.to_string()).or_default();
        s.elements += 1;
        s.volume += v;
        s.mass += v * block.material.density;
    }

    let elements_time = lap();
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
        colours: schedule.colours(),
        timings: AssemblyTimings {
            pattern,
            colouring,
            elements: elements_time,
            finish: lap(),
        },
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
    mesh.node_tags
        .get(index)
        .copied()
        .unwrap_or(index as i64 + 1)
}

/// Validate materials and connectivity; number the volume elements.
fn collect_elements<'m>(
    mesh: &'m Mesh,
    materials: &Materials,
) -> Result<Elements<'m>, AssemblyError> {
    materials
        .validate()
        .map_err(|(region, source)| AssemblyError::Material {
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
            check_connectivity(
                mesh,
                block.kind,
                &block.group,
                block.tags[e],
                block.element(e),
                n,
            )?;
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
