//! Sections of MSH 4.1 (ASCII and binary): `$Entities`, `$Nodes`, `$Elements`.

use std::collections::HashMap;

use super::builder::MeshBuilder;
use super::cursor::Cursor;
use super::element_types::gmsh_type;
use super::error::{MshError, Problem};
use crate::mesh::ElementKind;

/// Physical tags of the surface and volume entities, from `$Entities`: `(dim, tag) → tags`.
pub(crate) type EntityGroups = HashMap<(u8, i64), Vec<i64>>;

fn tag_of(c: &Cursor, at: usize, v: u64, what: &str) -> Result<i64, MshError> {
    i64::try_from(v).map_err(|_| {
        c.error_at(
            at,
            Problem::Invalid {
                what: format!("{what} {v}"),
            },
        )
    })
}

/// Read `$Entities` up to and including `$EndEntities`.
pub(crate) fn entities(c: &mut Cursor) -> Result<EntityGroups, MshError> {
    if c.binary {
        c.skip_line();
    }
    let mut counts = [0u64; 4];
    for (dim, n) in counts.iter_mut().enumerate() {
        *n = c.size(&format!("number of entities of dimension {dim}"))?;
    }
    let mut groups = EntityGroups::new();
    for (dim, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let tag = c.int(&format!("tag of an entity of dimension {dim}"))?;
            let reals = if dim == 0 { 3 } else { 6 };
            for _ in 0..reals {
                c.real("entity bounding box")?;
            }
            let nphys = c.size("number of physical tags of an entity")?;
            let mut phys = Vec::new();
            for _ in 0..nphys {
                let p = c.int("physical tag of an entity")?;
                phys.push(p);
            }
            if dim > 0 {
                let nb = c.size("number of bounding entities")?;
                for _ in 0..nb {
                    c.int("bounding entity tag")?;
                }
            }
            if dim >= 2 && !phys.is_empty() {
                groups.insert((dim as u8, tag), phys);
            }
        }
    }
    c.expect("$EndEntities")?;
    Ok(groups)
}

/// Read `$Nodes` up to and including `$EndNodes`.
pub(crate) fn nodes(c: &mut Cursor, b: &mut MeshBuilder) -> Result<(), MshError> {
    if c.binary {
        c.skip_line();
    }
    let blocks = c.size("number of node blocks")?;
    let total = c.size("number of nodes")?;
    c.size("smallest node tag")?;
    c.size("largest node tag")?;
    b.reserve_nodes(c.capacity_for(total, 6));
    let mut tags: Vec<i64> = Vec::new();
    for _ in 0..blocks {
        let dim = c.int("entity dimension of a node block")?;
        c.int("entity tag of a node block")?;
        let at = c.mark();
        let parametric = c.int("parametric flag of a node block")?;
        let n = c.size("number of nodes in a node block")?;
        let params = match (parametric, dim) {
            (0, _) => 0,
            (1, 0..=3) => dim as usize,
            _ => {
                return Err(c.error_at(
                    at,
                    Problem::Invalid {
                        what: format!("node block (dimension {dim}, parametric flag {parametric})"),
                    },
                ))
            }
        };
        tags.clear();
        tags.reserve(c.capacity_for(n, 2));
        for _ in 0..n {
            let at = c.mark();
            let t = c.size("node tag")?;
            tags.push(tag_of(c, at, t, "node tag")?);
        }
        for &tag in &tags {
            let at = c.mark();
            let x = c.real("x coordinate of a node")?;
            let y = c.real("y coordinate of a node")?;
            let z = c.real("z coordinate of a node")?;
            for _ in 0..params {
                c.real("parametric coordinate of a node")?;
            }
            b.add_node(tag, [x, y, z]).map_err(|p| c.error_at(at, p))?;
        }
    }
    c.expect("$EndNodes")?;
    Ok(())
}

/// Read `$Elements` up to and including `$EndElements`.
pub(crate) fn elements(
    c: &mut Cursor,
    b: &mut MeshBuilder,
    groups: &EntityGroups,
) -> Result<(), MshError> {
    if c.binary {
        c.skip_line();
    }
    let blocks = c.size("number of element blocks")?;
    c.size("number of elements")?;
    c.size("smallest element tag")?;
    c.size("largest element tag")?;
    let mut targets: Vec<usize> = Vec::new();
    let mut nodes: Vec<i64> = Vec::new();
    for _ in 0..blocks {
        c.int("entity dimension of an element block")?;
        let entity = c.int("entity tag of an element block")?;
        let type_at = c.mark();
        let code = c.int("element type of an element block")?;
        let n = c.size("number of elements in an element block")?;
        let gt = gmsh_type(code)
            .ok_or_else(|| c.error_at(type_at, Problem::UnknownElementType { code }))?;
        let per = usize::from(gt.nodes);
        let kind = if gt.dim <= 1 {
            None
        } else {
            Some(ElementKind::from_gmsh_type(code as i32).ok_or_else(|| {
                c.error_at(
                    type_at,
                    Problem::UnsupportedElementType {
                        code,
                        name: gt.name,
                    },
                )
            })?)
        };
        targets.clear();
        if let Some(kind) = kind {
            let phys = groups.get(&(gt.dim, entity));
            match phys.map(Vec::as_slice) {
                None | Some([]) => targets.push(b.block(kind, None)),
                Some(list) => {
                    if kind.dim() == 3 {
                        if let [first, second, ..] = list {
                            if first != second {
                                let first_elem = first_element_tag(c)?;
                                return Err(c.error_at(
                                    type_at,
                                    b.region_conflict(first_elem, Some(*first), Some(*second)),
                                ));
                            }
                        }
                    }
                    for &p in list {
                        let blk = b.block(kind, Some(p));
                        if !targets.contains(&blk) {
                            targets.push(blk);
                        }
                    }
                }
            }
        }
        for _ in 0..n {
            let at = c.mark();
            let t = c.size("element tag")?;
            let tag = tag_of(c, at, t, "element tag")?;
            nodes.clear();
            for _ in 0..per {
                let nat = c.mark();
                let v = c.size("node tag of an element")?;
                nodes.push(tag_of(c, nat, v, "node tag")?);
            }
            if kind.is_some() {
                b.add_element(&targets, tag, nodes.iter().copied())
                    .map_err(|p| c.error_at(at, p))?;
            }
        }
    }
    c.expect("$EndElements")?;
    Ok(())
}

/// The tag of the next element (for a message about the block it starts).
fn first_element_tag(c: &mut Cursor) -> Result<i64, MshError> {
    let at = c.mark();
    let t = c.size("element tag")?;
    tag_of(c, at, t, "element tag")
}
