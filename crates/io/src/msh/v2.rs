//! Sections of MSH 2.2 (ASCII and binary): `$Nodes`, `$Elements`. Each element carries its
//! physical tag (first tag); gmsh writes an element once per physical group it is in.

use super::builder::MeshBuilder;
use super::cursor::Cursor;
use super::element_types::{gmsh_type, GmshType};
use super::error::{MshError, Problem};
use crate::mesh::ElementKind;

/// Read `$Nodes` up to and including `$EndNodes`.
pub(crate) fn nodes(c: &mut Cursor, b: &mut MeshBuilder) -> Result<(), MshError> {
    let n = c.ascii_u64("number of nodes")?;
    b.reserve_nodes(c.capacity_for(n, 6));
    if c.binary {
        c.skip_line();
    }
    for _ in 0..n {
        let at = c.mark();
        let (tag, xyz) = if c.binary {
            let t = c.bin_i32("node tag")?;
            let x = c.bin_f64("x coordinate of a node")?;
            let y = c.bin_f64("y coordinate of a node")?;
            let z = c.bin_f64("z coordinate of a node")?;
            (i64::from(t), [x, y, z])
        } else {
            let t = c.ascii_i64("node tag")?;
            let x = c.ascii_f64("x coordinate of a node")?;
            let y = c.ascii_f64("y coordinate of a node")?;
            let z = c.ascii_f64("z coordinate of a node")?;
            (t, [x, y, z])
        };
        b.add_node(tag, xyz).map_err(|p| c.error_at(at, p))?;
    }
    c.expect("$EndNodes")?;
    Ok(())
}

/// Element type facts, remembering the last lookup (types repeat in long runs).
struct TypeCache {
    last: Option<(i64, GmshType, Option<ElementKind>)>,
}

impl TypeCache {
    fn lookup(
        &mut self,
        c: &Cursor,
        at: usize,
        code: i64,
    ) -> Result<(GmshType, Option<ElementKind>), MshError> {
        if let Some((last, t, k)) = self.last {
            if last == code {
                return Ok((t, k));
            }
        }
        let t =
            gmsh_type(code).ok_or_else(|| c.error_at(at, Problem::UnknownElementType { code }))?;
        if t.nodes == 0 {
            return Err(c.error_at(at, Problem::UnsupportedElementType { code, name: t.name }));
        }
        let kind = if t.dim <= 1 {
            None
        } else {
            Some(ElementKind::from_gmsh_type(code as i32).ok_or_else(|| {
                c.error_at(at, Problem::UnsupportedElementType { code, name: t.name })
            })?)
        };
        self.last = Some((code, t, kind));
        Ok((t, kind))
    }
}

/// Physical tag of an element from its tag list (0 = none).
fn physical(first_tag: Option<i64>) -> Option<i64> {
    first_tag.filter(|&p| p != 0)
}

/// Read `$Elements` up to and including `$EndElements`.
pub(crate) fn elements(c: &mut Cursor, b: &mut MeshBuilder) -> Result<(), MshError> {
    let n = c.ascii_u64("number of elements")?;
    let mut types = TypeCache { last: None };
    let mut nodes: Vec<i64> = Vec::new();
    if c.binary {
        c.skip_line();
        let mut read: u64 = 0;
        while read < n {
            let at = c.mark();
            let code = i64::from(c.bin_i32("element type of an element header")?);
            let follow = c.bin_i32("number of elements following a header")?;
            let ntags = c.bin_i32("number of tags of an element header")?;
            let (follow, ntags) = match (u64::try_from(follow), usize::try_from(ntags)) {
                (Ok(f), Ok(t)) if f > 0 && f <= n - read => (f, t),
                _ => {
                    return Err(c.error_at(
                        at,
                        Problem::Invalid {
                            what: format!(
                                "element header ({follow} elements with {ntags} tags each, \
                                 {} elements left)",
                                n - read
                            ),
                        },
                    ))
                }
            };
            let (t, kind) = types.lookup(c, at, code)?;
            for _ in 0..follow {
                let eat = c.mark();
                let tag = i64::from(c.bin_i32("element tag")?);
                let mut first = None;
                for i in 0..ntags {
                    let v = i64::from(c.bin_i32("element tag list")?);
                    if i == 0 {
                        first = Some(v);
                    }
                }
                nodes.clear();
                for _ in 0..t.nodes {
                    nodes.push(i64::from(c.bin_i32("node tag of an element")?));
                }
                if let Some(kind) = kind {
                    let blk = b.block(kind, physical(first));
                    b.add_element(&[blk], tag, nodes.iter().copied())
                        .map_err(|p| c.error_at(eat, p))?;
                }
            }
            read += follow;
        }
    } else {
        for _ in 0..n {
            let at = c.mark();
            let tag = c.ascii_i64("element tag")?;
            let tat = c.mark();
            let code = c.ascii_i64("element type")?;
            let ntags = c.ascii_u64("number of tags of an element")?;
            let (t, kind) = types.lookup(c, tat, code)?;
            let mut first = None;
            for i in 0..ntags {
                let v = c.ascii_i64("element tag list")?;
                if i == 0 {
                    first = Some(v);
                }
            }
            nodes.clear();
            for _ in 0..t.nodes {
                nodes.push(c.ascii_i64("node tag of an element")?);
            }
            if let Some(kind) = kind {
                let blk = b.block(kind, physical(first));
                b.add_element(&[blk], tag, nodes.iter().copied())
                    .map_err(|p| c.error_at(at, p))?;
            }
        }
    }
    c.expect("$EndElements")?;
    Ok(())
}
