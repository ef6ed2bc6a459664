//! Assembles a [`Mesh`] from what the version-specific parsers read: nodes with their tags,
//! element blocks keyed by (kind, physical tag), physical names; then checks the result.

use std::collections::{BTreeMap, HashMap};

use super::error::Problem;
use crate::mesh::{ElementBlock, ElementKind, Mesh};

const NONE: u32 = u32::MAX;

/// Map from Gmsh tags to 0-based indices: a dense vector for small non-negative tags, a hash
/// map for the rest.
pub(crate) struct TagIndex {
    dense: Vec<u32>,
    sparse: HashMap<i64, u32>,
    dense_limit: u64,
}

impl TagIndex {
    /// An index that keeps tags below `dense_limit` in a vector.
    pub fn new(dense_limit: usize) -> Self {
        TagIndex {
            dense: Vec::new(),
            sparse: HashMap::new(),
            dense_limit: dense_limit as u64,
        }
    }

    /// Record `tag → index`; returns the earlier index if the tag was already present.
    pub fn insert(&mut self, tag: i64, index: u32) -> Option<u32> {
        match u64::try_from(tag) {
            Ok(t) if t < self.dense_limit => {
                let t = t as usize;
                if t >= self.dense.len() {
                    self.dense.resize(t + 1, NONE);
                }
                match self.dense.get_mut(t) {
                    Some(slot) if *slot == NONE => {
                        *slot = index;
                        None
                    }
                    Some(slot) => Some(*slot),
                    None => None,
                }
            }
            _ => self.sparse.insert(tag, index),
        }
    }

    /// The index of `tag`.
    pub fn get(&self, tag: i64) -> Option<u32> {
        match u64::try_from(tag) {
            Ok(t) if t < self.dense_limit => usize::try_from(t)
                .ok()
                .and_then(|t| self.dense.get(t))
                .copied()
                .filter(|&i| i != NONE),
            _ => self.sparse.get(&tag).copied(),
        }
    }
}

/// Elements of one kind and one physical tag (`None`: no physical group), in file order.
struct RawBlock {
    kind: ElementKind,
    physical: Option<i64>,
    tags: Vec<i64>,
    connectivity: Vec<u32>,
}

/// Collects nodes and elements while a file is parsed.
pub(crate) struct MeshBuilder {
    nodes: Vec<[f64; 3]>,
    node_tags: Vec<i64>,
    node_index: TagIndex,
    /// Volume element tag → block index (duplicate and two-region detection).
    volume_index: TagIndex,
    names: HashMap<(u8, i64), String>,
    blocks: Vec<RawBlock>,
    block_of: HashMap<(ElementKind, Option<i64>), usize>,
    surface_elements: usize,
    /// Node tags → indices of the element being added (reused buffer).
    scratch: Vec<u32>,
}

impl MeshBuilder {
    /// A builder for a file of `file_len` bytes (sizes the dense tag maps).
    pub fn new(file_len: usize) -> Self {
        // A node or element needs at least ~6 bytes of file; allow tags up to 4x that count
        // in dense maps (u32 each), larger or negative tags go to a hash map.
        let dense = 4 * (file_len / 6) + 1024;
        MeshBuilder {
            nodes: Vec::new(),
            node_tags: Vec::new(),
            node_index: TagIndex::new(dense),
            volume_index: TagIndex::new(dense),
            names: HashMap::new(),
            blocks: Vec::new(),
            block_of: HashMap::new(),
            surface_elements: 0,
            scratch: Vec::new(),
        }
    }

    /// Reserve room for `n` more nodes (`n` already capped by the file size).
    pub fn reserve_nodes(&mut self, n: usize) {
        self.nodes.reserve(n);
        self.node_tags.reserve(n);
    }

    /// Number of nodes so far.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Add node `tag` at `xyz` (metres as in the file).
    pub fn add_node(&mut self, tag: i64, xyz: [f64; 3]) -> Result<(), Problem> {
        let index = u32::try_from(self.nodes.len())
            .ok()
            .filter(|&i| i != NONE)
            .ok_or_else(|| Problem::Invalid {
                what: "node count (more than 4 294 967 294 nodes)".to_string(),
            })?;
        if self.node_index.insert(tag, index).is_some() {
            return Err(Problem::DuplicateNode { tag });
        }
        self.nodes.push(xyz);
        self.node_tags.push(tag);
        Ok(())
    }

    /// Name physical group `(dim, tag)`.
    pub fn add_physical_name(&mut self, dim: u8, tag: i64, name: String) {
        self.names.insert((dim, tag), name);
    }

    fn group_name(&self, dim: u8, physical: Option<i64>) -> String {
        match physical {
            None => String::new(),
            Some(tag) => self
                .names
                .get(&(dim, tag))
                .cloned()
                .unwrap_or_else(|| format!("physical_{tag}")),
        }
    }

    /// Index of the block for elements of `kind` in physical group `physical`.
    pub fn block(&mut self, kind: ElementKind, physical: Option<i64>) -> usize {
        if let Some(&b) = self.block_of.get(&(kind, physical)) {
            return b;
        }
        let b = self.blocks.len();
        self.blocks.push(RawBlock {
            kind,
            physical,
            tags: Vec::new(),
            connectivity: Vec::new(),
        });
        self.block_of.insert((kind, physical), b);
        b
    }

    /// The two region names of a volume element in physical groups `a` and `b`.
    pub fn region_conflict(&self, element: i64, a: Option<i64>, b: Option<i64>) -> Problem {
        Problem::ConflictingRegions {
            element,
            first: self.group_name(3, a),
            second: self.group_name(3, b),
        }
    }

    /// Add element `tag` with Gmsh node tags `nodes` to the blocks `blocks` (all of the same
    /// kind; several for a surface element in several physical groups).
    pub fn add_element(
        &mut self,
        blocks: &[usize],
        tag: i64,
        nodes: impl Iterator<Item = i64>,
    ) -> Result<(), Problem> {
        self.scratch.clear();
        for n in nodes {
            let i = self.node_index.get(n).ok_or(Problem::UndefinedNode {
                element: tag,
                node: n,
            })?;
            self.scratch.push(i);
        }
        for &b in blocks {
            let (kind, physical) = match self.blocks.get(b) {
                Some(blk) => (blk.kind, blk.physical),
                None => continue,
            };
            if kind.dim() == 3 {
                let id = u32::try_from(b).unwrap_or(NONE);
                if let Some(prev) = self.volume_index.insert(tag, id) {
                    let prev_phys = self.blocks.get(prev as usize).and_then(|p| p.physical);
                    return Err(if prev_phys == physical {
                        Problem::DuplicateElement { tag }
                    } else {
                        self.region_conflict(tag, prev_phys, physical)
                    });
                }
            } else {
                self.surface_elements += 1;
            }
            if let Some(blk) = self.blocks.get_mut(b) {
                blk.tags.push(tag);
                blk.connectivity.extend_from_slice(&self.scratch);
            }
        }
        Ok(())
    }

    /// The finished mesh: blocks with the same (kind, group name) merged in order of first
    /// appearance, node sets from the named surface groups. Fails on an empty mesh or one
    /// without volume elements.
    pub fn finish(self) -> Result<Mesh, Problem> {
        if self.nodes.is_empty() {
            return Err(Problem::EmptyMesh);
        }
        let mut volumes: Vec<ElementBlock> = Vec::new();
        let mut surfaces: Vec<ElementBlock> = Vec::new();
        let names: Vec<String> = self
            .blocks
            .iter()
            .map(|b| self.group_name(b.kind.dim() as u8, b.physical))
            .collect();
        for (raw, group) in self.blocks.into_iter().zip(names) {
            let list = if raw.kind.dim() == 3 {
                &mut volumes
            } else {
                &mut surfaces
            };
            match list
                .iter_mut()
                .find(|b| b.kind == raw.kind && b.group == group)
            {
                Some(b) => {
                    b.tags.extend_from_slice(&raw.tags);
                    b.connectivity.extend_from_slice(&raw.connectivity);
                }
                None => list.push(ElementBlock {
                    kind: raw.kind,
                    group,
                    tags: raw.tags,
                    connectivity: raw.connectivity,
                }),
            }
        }
        volumes.retain(|b| !b.is_empty());
        surfaces.retain(|b| !b.is_empty());
        if volumes.is_empty() {
            return Err(Problem::NoVolumeElements {
                surfaces: self.surface_elements,
            });
        }
        let mut node_sets: BTreeMap<String, Vec<u32>> = BTreeMap::new();
        for b in surfaces.iter().filter(|b| !b.group.is_empty()) {
            node_sets
                .entry(b.group.clone())
                .or_default()
                .extend_from_slice(&b.connectivity);
        }
        for set in node_sets.values_mut() {
            set.sort_unstable();
            set.dedup();
        }
        Ok(Mesh {
            nodes: self.nodes,
            node_tags: self.node_tags,
            volumes,
            surfaces,
            node_sets,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tag_index_dense_and_sparse() {
        let mut t = TagIndex::new(10);
        assert_eq!(t.insert(3, 0), None);
        assert_eq!(t.insert(1_000_000, 1), None);
        assert_eq!(t.insert(-5, 2), None);
        assert_eq!(t.insert(3, 7), Some(0));
        assert_eq!(t.get(3), Some(0));
        assert_eq!(t.get(1_000_000), Some(1));
        assert_eq!(t.get(-5), Some(2));
        assert_eq!(t.get(4), None);
        assert_eq!(t.get(i64::MAX), None);
    }
}
