//! The element tables of the total-Lagrangian formulation `nonlinear` (`/nonlinear`,
//! docs/theory.md §10.2): for every volume element its nodes and the Lamé constants (λ, μ) of
//! its region, and at every point of the family's stiffness rule (the rule K̄ is integrated
//! with, so that the tangent at u = 0 is K̄ to round-off) the weight w·det J and the reference
//! gradients ∂N_a/∂X = J⁻ᵀ ∂N_a/∂ξ. The runtime evaluates F, E, S, the forces and the tangent
//! from these alone.

use flexbody_io::body::NonlinearElements;
use flexbody_io::Mesh;

use crate::element::family;
use crate::element::matrices::{physical_gradients, JacobianError};
use crate::material::Materials;

/// Why the tables could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NonlinearError {
    /// A volume block holds a kind that is not a solid element.
    #[error("region '{region}' holds {kind} elements, which are not solid elements; the nonlinear formulation needs tet4, tet10, hex8, hex20, hex27, wedge6 or wedge15")]
    UnsupportedKind {
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
    },
    /// An element has a non-positive or degenerate Jacobian at a quadrature point.
    #[error("element {tag} ({kind}) in region '{region}': {source}")]
    BadElement {
        /// Gmsh element tag.
        tag: i64,
        /// Element kind name.
        kind: &'static str,
        /// Region name.
        region: String,
        /// The problem.
        source: JacobianError,
    },
}

/// The `/nonlinear` tables of `mesh` with `materials` (docs/theory.md §10.2).
pub fn element_tables(
    mesh: &Mesh,
    materials: &Materials,
) -> Result<NonlinearElements, NonlinearError> {
    let mut t = NonlinearElements {
        node_offsets: vec![0],
        connectivity: Vec::new(),
        point_offsets: vec![0],
        weights: Vec::new(),
        gradients: Vec::new(),
        lame: Vec::new(),
        rule: "the stiffness rule of each element family (the rule of K̄)".into(),
    };
    for block in &mesh.volumes {
        let fam = family(block.kind).ok_or_else(|| NonlinearError::UnsupportedKind {
            kind: block.kind.name(),
            region: block.group.clone(),
        })?;
        let mat = materials.for_region(&block.group);
        let lame = [mat.lame_lambda(), mat.lame_mu()];
        let k = fam.node_count();
        let rule = &fam.stiffness_rule;
        let mut g = vec![[0.0; 3]; k];
        for (e, nodes) in block.connectivity.chunks_exact(k).enumerate() {
            let coords: Vec<[f64; 3]> = nodes.iter().map(|&i| mesh.nodes[i as usize]).collect();
            for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
                let det = physical_gradients(fam, &coords, xi, &mut g).map_err(|source| {
                    NonlinearError::BadElement {
                        tag: block.tags[e],
                        kind: block.kind.name(),
                        region: block.group.clone(),
                        source,
                    }
                })?;
                t.weights.push(w * det);
                t.gradients.extend_from_slice(&g);
            }
            t.connectivity.extend_from_slice(nodes);
            t.node_offsets.push(t.connectivity.len() as u64);
            t.point_offsets.push(t.weights.len() as u64);
            t.lame.push(lame);
        }
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;
    use crate::assembly::assemble;
    use crate::material::Material;

    /// K̄ from the tables, entry by entry: Σ_qp w [λ g_a g_bᵀ + μ g_b g_aᵀ + μ (g_a·g_b) I],
    /// the SVK tangent at F = I, S = 0 (docs/theory.md §10.2).
    fn stiffness_from_tables(t: &NonlinearElements) -> HashMap<(usize, usize), f64> {
        let mut k = HashMap::new();
        let offsets = t.gradient_offsets();
        for (e, first) in offsets.iter().take(t.n_elements()).enumerate() {
            let nodes = t.nodes(e);
            let [l, m] = t.lame[e];
            for (p, qp) in t.points(e).enumerate() {
                let w = t.weights[qp];
                let g = &t.gradients[first + p * nodes.len()..][..nodes.len()];
                for (a, &na) in nodes.iter().enumerate() {
                    for (b, &nb) in nodes.iter().enumerate() {
                        let dot: f64 = (0..3).map(|i| g[a][i] * g[b][i]).sum();
                        for i in 0..3 {
                            for j in 0..3 {
                                let mut v = l * g[a][i] * g[b][j] + m * g[b][i] * g[a][j];
                                if i == j {
                                    v += m * dot;
                                }
                                let key = (3 * na as usize + i, 3 * nb as usize + j);
                                *k.entry(key).or_insert(0.0) += w * v;
                            }
                        }
                    }
                }
            }
        }
        k
    }

    #[test]
    fn the_tables_reproduce_the_linear_stiffness_at_zero_displacement() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/meshes");
        for mesh_name in ["block_tet4.msh", "block_hex8.msh", "block_tet10.msh"] {
            let mesh = flexbody_io::msh::read_msh(&root.join(mesh_name)).expect("mesh");
            let mats = Materials::uniform(Material::preset("steel").unwrap());
            let fe = assemble(&mesh, &mats).expect("assemble");
            let t = element_tables(&mesh, &mats).expect("tables");
            let mut k = stiffness_from_tables(&t);
            let kbar = fe.stiffness.as_ref();
            let (mut big, mut diff) = (0.0f64, 0.0f64);
            for c in 0..kbar.ncols() {
                let rows = kbar.symbolic().row_idx_of_col_raw(c);
                for (r, v) in rows.iter().zip(kbar.val_of_col(c)) {
                    big = big.max(v.abs());
                    diff = diff.max((v - k.remove(&(*r, c)).unwrap_or(0.0)).abs());
                }
            }
            // entries outside K̄'s pattern
            diff = k.values().fold(diff, |s, v| s.max(v.abs()));
            println!(
                "{mesh_name}: max |K(tables) − K̄| / max |K̄| = {:.2e}",
                diff / big
            );
            assert!(diff <= 1e-12 * big, "{mesh_name}: {:e}", diff / big);
            let volume: f64 = t.weights.iter().sum();
            assert!((volume - fe.volume).abs() < 1e-12 * fe.volume);
        }
    }
}
