//! Mesh nodes named in a scene by position (`"arm@[x, y, z]"`: the nearest node, accepted within
//! a tolerance; `"arm@~[x, y, z]"`: the nearest node at any distance) or as a group (`nodal_displacements` at a body, a node set or an interface),
//! resolved against the body file's `/mesh`.

use std::path::{Path, PathBuf};

use flexbody_io::body::BodyReader;
use flexbody_io::scene::{BodyModel, RigidMass, Scene};

use crate::error::RuntimeError;

/// Relative tolerance of a node given by position: the nearest node must lie within this
/// fraction of the diagonal of the mesh's bounding box.
pub const NODE_POSITION_TOLERANCE: f64 = 1e-6;

/// The body file of `body` (`None`: a rigid body without a file, or no such body).
pub(crate) fn body_file<'s>(scene: &'s Scene, body: &str) -> Option<&'s Path> {
    match &scene.body(body)?.model {
        BodyModel::Ffrf(f) => Some(&f.file.value),
        BodyModel::Full(f) => Some(&f.file.value),
        BodyModel::Rigid(RigidMass::FromFile(f)) => Some(&f.value),
        BodyModel::Rigid(RigidMass::Given(_)) => None,
    }
}

/// Undeformed node coordinates of a body file (rows of `/mesh/nodes`, m).
pub(crate) fn mesh_nodes(path: &Path) -> Result<Vec<[f64; 3]>, RuntimeError> {
    let r = BodyReader::open(path)?;
    let n = r.node_count()?;
    let all: Vec<u32> = (0..n as u32).collect();
    Ok(r.node_coordinates(&all)?)
}

/// The node picked for a point.
#[derive(Debug, Clone, PartialEq)]
pub struct NodePick {
    /// 0-based node index.
    pub index: usize,
    /// Its mesh coordinates \[m\].
    pub position: [f64; 3],
    /// Distance from the point to that node \[m\].
    pub distance: f64,
}

/// How a point names a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PointRule {
    /// `@[x, y, z]`: the nearest node, accepted only within [`NODE_POSITION_TOLERANCE`] × the
    /// mesh's bounding-box diagonal.
    AtNode,
    /// `@~[x, y, z]`: the nearest node at any distance.
    Nearest,
}

/// The node of `nodes` nearest to `point` (mesh coordinates, m; of several at the same
/// distance the lowest index). With [`PointRule::AtNode`] it must lie within
/// [`NODE_POSITION_TOLERANCE`] × the bounding-box diagonal; otherwise an error naming the nearest
/// node, its coordinates and distance and what to write instead.
pub(crate) fn nearest_node(
    nodes: &[[f64; 3]],
    point: [f64; 3],
    rule: PointRule,
    body: &str,
    file: &Path,
) -> Result<NodePick, String> {
    let dist = |x: &[f64; 3]| {
        ((x[0] - point[0]).powi(2) + (x[1] - point[1]).powi(2) + (x[2] - point[2]).powi(2)).sqrt()
    };
    let Some((index, x)) = nodes
        .iter()
        .enumerate()
        .min_by(|a, b| dist(a.1).total_cmp(&dist(b.1)))
    else {
        return Err(format!("{} has no mesh nodes", file.display()));
    };
    let pick = NodePick {
        index,
        position: *x,
        distance: dist(x),
    };
    if rule == PointRule::Nearest {
        return Ok(pick);
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for n in nodes {
        for k in 0..3 {
            lo[k] = lo[k].min(n[k]);
            hi[k] = hi[k].max(n[k]);
        }
    }
    let diagonal = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let tolerance = NODE_POSITION_TOLERANCE * diagonal;
    let distance = pick.distance;
    if distance > tolerance {
        return Err(format!(
            "no mesh node of body '{body}' lies at [{}, {}, {}] (mesh coordinates of {}): the \
             nearest is node #{index} at [{}, {}, {}], {distance:.6e} m away, beyond the \
             tolerance {tolerance:.3e} m ({NODE_POSITION_TOLERANCE:e} of the mesh's \
             bounding-box diagonal {diagonal:.6} m); write \"{body}#{index}\" or that node's \
             coordinates, or \"{body}@~[{}, {}, {}]\" for the nearest node at any distance",
            point[0],
            point[1],
            point[2],
            file.display(),
            x[0],
            x[1],
            x[2],
            point[0],
            point[1],
            point[2]
        ));
    }
    Ok(pick)
}

/// The nodes of node set or interface `name` of a body file (node sets first), sorted.
pub(crate) fn named_nodes(path: &Path, name: &str) -> Result<Vec<usize>, String> {
    let r = BodyReader::open(path).map_err(|e| e.to_string())?;
    let sets = r.node_set_names().map_err(|e| e.to_string())?;
    let mut nodes: Vec<usize> = if sets.iter().any(|s| s == name) {
        r.node_set(name)
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|i| i as usize)
            .collect()
    } else {
        let interfaces = r.interface_names().map_err(|e| e.to_string())?;
        if !interfaces.iter().any(|s| s == name) {
            return Err(format!(
                "'{name}' is neither a node set nor an interface of {}; node sets: {}; \
                 interfaces: {}",
                path.display(),
                list_or_none(&sets),
                list_or_none(&interfaces)
            ));
        }
        r.interface(name)
            .map_err(|e| e.to_string())?
            .nodes
            .into_iter()
            .map(|i| i as usize)
            .collect()
    };
    nodes.sort_unstable();
    nodes.dedup();
    Ok(nodes)
}

fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// A cache of mesh node coordinates per body file (a scene may name many nodes by position).
#[derive(Default)]
pub(crate) struct MeshCache {
    files: Vec<(PathBuf, Vec<[f64; 3]>)>,
}

impl MeshCache {
    /// The node coordinates of `path`, read on first use.
    pub(crate) fn nodes(&mut self, path: &Path) -> Result<&[[f64; 3]], RuntimeError> {
        if let Some(i) = self.files.iter().position(|(p, _)| p == path) {
            return Ok(&self.files[i].1);
        }
        let nodes = mesh_nodes(path)?;
        self.files.push((path.to_path_buf(), nodes));
        Ok(&self.files.last().expect("just pushed").1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four corners of a unit square (z = 0) and its centre, twice (nodes 4 and 5).
    fn square() -> Vec<[f64; 3]> {
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 0.0],
            [0.5, 0.5, 0.0],
        ]
    }

    #[test]
    fn the_nearest_rule_takes_any_distance_and_the_lowest_index_on_ties() {
        let file = Path::new("plate.h5");
        let nodes = square();
        // 0.3 m above the centre: far beyond the tolerance (1e-6 × √2 m)
        let far = [0.5, 0.5, 0.3];
        let e = nearest_node(&nodes, far, PointRule::AtNode, "plate", file).unwrap_err();
        assert!(e.contains("nearest is node #4"), "{e}");
        assert!(e.contains("\"plate@~[0.5, 0.5, 0.3]\""), "{e}");
        let p = nearest_node(&nodes, far, PointRule::Nearest, "plate", file).unwrap();
        assert_eq!(p.index, 4, "nodes 4 and 5 coincide: the lower index");
        assert_eq!(p.position, [0.5, 0.5, 0.0]);
        assert!((p.distance - 0.3).abs() < 1e-15, "{p:?}");
        // halfway between corners 1 and 2 (both 0.5 m away, the centre 0.5 m too): node 1
        let p = nearest_node(&nodes, [1.0, 0.5, 0.0], PointRule::Nearest, "plate", file).unwrap();
        assert_eq!((p.index, p.distance), (1, 0.5));
        // on a node, both rules agree
        let on = [1.0, 1.0, 0.0];
        for rule in [PointRule::AtNode, PointRule::Nearest] {
            let p = nearest_node(&nodes, on, rule, "plate", file).unwrap();
            assert_eq!((p.index, p.distance), (2, 0.0));
        }
    }
}
