//! Projection of the element geometric stiffness of each unit stress state on the mode basis
//! (docs/theory.md §13.11): K_G,c = Σ_e Ψ_eᵀ (H_e,c ⊗ I₃) Ψ_e = Σ_e Σᵢ Ψ_e,iᵀ H_e,c Ψ_e,i
//! (Ψ_e,i: the k_e × m rows of direction i of the element's nodes), without assembling the
//! global 3n × 3n matrices.
//!
//! Parallelism: elements are cut into fixed chunks (independent of the thread count), each
//! chunk sums its elements in order, and the chunk sums are added in chunk order, so the
//! result is deterministic.

use faer::MatRef;
use flexbody_io::Mesh;
use rayon::prelude::*;

use super::loads::N_CASES;
use super::GeometricError;
use crate::element::geometric::{geometric_matrix_into, stress_at_points};
use crate::element::{family, ElementFamily};
use crate::material::{Material, Materials};

/// Elements per parallel chunk.
const CHUNK: usize = 128;

/// A solid element of the mesh with its family and material.
pub(super) struct Element<'m> {
    pub(super) family: &'static ElementFamily,
    pub(super) material: Material,
    pub(super) group: &'m str,
    pub(super) tag: i64,
    pub(super) nodes: &'m [u32],
}

/// The k × k geometric stiffness Ψᵀ K_G,c Ψ (row-major, symmetric, N/m per unit load factor)
/// of every stress state c, the columns of `states` (3n × 12 displacements, m), on `basis`
/// (3n × m) of `mesh` with `materials`.
pub fn project_on_basis(
    mesh: &Mesh,
    materials: &Materials,
    states: MatRef<'_, f64>,
    basis: MatRef<'_, f64>,
) -> Result<Vec<Vec<f64>>, GeometricError> {
    let m = basis.ncols();
    let elements = elements(mesh, materials)?;
    let partial: Vec<Result<Vec<Vec<f64>>, GeometricError>> = elements
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut acc = vec![vec![0.0; m * m]; N_CASES];
            let mut work = Work::default();
            for e in chunk {
                add_element(e, &mesh.nodes, states, basis, &mut acc, &mut work)?;
            }
            Ok(acc)
        })
        .collect();
    let mut total = vec![vec![0.0; m * m]; N_CASES];
    for p in partial {
        for (t, a) in total.iter_mut().zip(p?) {
            for (x, y) in t.iter_mut().zip(a) {
                *x += y;
            }
        }
    }
    for t in &mut total {
        for a in 0..m {
            for b in a + 1..m {
                let s = 0.5 * (t[a * m + b] + t[b * m + a]);
                t[a * m + b] = s;
                t[b * m + a] = s;
            }
        }
    }
    Ok(total)
}

#[derive(Default)]
struct Work {
    coords: Vec<[f64; 3]>,
    u: Vec<[f64; 3]>,
    h: Vec<f64>,
    hpsi: Vec<f64>,
}

/// Adds element `e`'s Σᵢ Ψ_e,iᵀ H_e,c Ψ_e,i of every case c to `acc`.
fn add_element(
    e: &Element,
    nodes: &[[f64; 3]],
    states: MatRef<'_, f64>,
    basis: MatRef<'_, f64>,
    acc: &mut [Vec<f64>],
    w: &mut Work,
) -> Result<(), GeometricError> {
    let k = e.nodes.len();
    let m = basis.ncols();
    let bad = |source| GeometricError::BadElement {
        tag: e.tag,
        kind: e.family.kind.name(),
        region: e.group.to_string(),
        source: Box::new(source),
    };
    w.coords.clear();
    w.coords.extend(e.nodes.iter().map(|&i| nodes[i as usize]));
    w.hpsi.resize(k * m, 0.0);
    for (c, out) in acc.iter_mut().enumerate() {
        w.u.clear();
        w.u.extend(e.nodes.iter().map(|&i| {
            let r = 3 * i as usize;
            [states[(r, c)], states[(r + 1, c)], states[(r + 2, c)]]
        }));
        if w.u.iter().all(|x| x.iter().all(|v| *v == 0.0)) {
            continue;
        }
        let stress = stress_at_points(e.family, &w.coords, &e.material, &w.u).map_err(bad)?;
        geometric_matrix_into(e.family, &w.coords, &stress, &mut w.h).map_err(bad)?;
        for dir in 0..3 {
            // hpsi = H Ψ_e,dir (k × m)
            for a in 0..k {
                for j in 0..m {
                    let mut s = 0.0;
                    for (b, &nb) in e.nodes.iter().enumerate() {
                        s += w.h[a * k + b] * basis[(3 * nb as usize + dir, j)];
                    }
                    w.hpsi[a * m + j] = s;
                }
            }
            for (a, &na) in e.nodes.iter().enumerate() {
                let row = 3 * na as usize + dir;
                for i in 0..m {
                    let pai = basis[(row, i)];
                    if pai == 0.0 {
                        continue;
                    }
                    let dst = &mut out[i * m..(i + 1) * m];
                    for (d, hp) in dst.iter_mut().zip(&w.hpsi[a * m..(a + 1) * m]) {
                        *d += pai * hp;
                    }
                }
            }
        }
    }
    Ok(())
}

/// Every solid element of the mesh with its family and material.
pub(super) fn elements<'m>(
    mesh: &'m Mesh,
    materials: &Materials,
) -> Result<Vec<Element<'m>>, GeometricError> {
    let mut out = Vec::with_capacity(mesh.volume_element_count());
    for block in mesh.volumes.iter().filter(|b| !b.is_empty()) {
        let fam = family(block.kind)
            .filter(|_| block.kind.dim() == 3)
            .ok_or_else(|| GeometricError::UnsupportedKind {
                kind: block.kind.name(),
                region: block.group.clone(),
            })?;
        let material = *materials.for_region(&block.group);
        let k = fam.node_count();
        for (e, &tag) in block.tags.iter().enumerate() {
            out.push(Element {
                family: fam,
                material,
                group: &block.group,
                tag,
                nodes: &block.connectivity[e * k..(e + 1) * k],
            });
        }
    }
    Ok(out)
}
