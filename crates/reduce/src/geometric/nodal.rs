//! The full-order geometric stiffness of each unit stress state, for the unreduced FFRF body
//! `ffrf-full` (docs/theory.md §13.11, §5.7). The element matrix is
//! K_G,e[(a,i),(b,j)] = δᵢⱼ H_e[a,b] with H_e[a,b] = ∫ ∇N_a · σ ∇N_b dV, so the assembled
//! case is K_G,c = H_c ⊗ I₃ with a scalar n × n matrix H_c = Σ_e H_e,c on the node graph of
//! the mesh (the pattern of the consistent M_s): 1/9 of the entries of K̄.
//!
//! Sequential over the elements (in mesh order, so the sums are deterministic); per element
//! and case one stress evaluation and one k_e × k_e matrix.

use faer::MatRef;
use flexbody_io::body::Csr;
use flexbody_io::Mesh;

use super::loads::N_CASES;
use super::project::{elements, Element};
use super::GeometricError;
use crate::element::geometric::{geometric_matrix_into, stress_at_points};
use crate::material::Materials;

/// The scalar matrices H_c (n × n CSR, symmetric, N/m per unit load factor; K_G,c = H_c ⊗ I₃)
/// of every stress state c, the columns of `states` (3n × 12 displacements, m), of `mesh`
/// with `materials`.
pub fn assemble_nodal(
    mesh: &Mesh,
    materials: &Materials,
    states: MatRef<'_, f64>,
) -> Result<Vec<Csr>, GeometricError> {
    let n = mesh.node_count();
    if states.nrows() != 3 * n {
        return Err(GeometricError::Shape {
            rows: states.nrows(),
            n_nodes: n,
        });
    }
    let elements = elements(mesh, materials)?;
    let (indptr, indices) = node_graph(n, &elements);
    let nnz = indices.len();
    let mut data = vec![vec![0.0; nnz]; N_CASES];
    let mut coords = Vec::new();
    let mut u = Vec::new();
    let mut h = Vec::new();
    let mut slots = Vec::new();
    for e in &elements {
        let bad = |source| GeometricError::BadElement {
            tag: e.tag,
            kind: e.family.kind.name(),
            region: e.group.to_string(),
            source: Box::new(source),
        };
        let k = e.nodes.len();
        coords.clear();
        coords.extend(e.nodes.iter().map(|&i| mesh.nodes[i as usize]));
        // position of (a, b) in the CSR data, once per element
        slots.clear();
        for &na in e.nodes {
            let (lo, hi) = (indptr[na as usize], indptr[na as usize + 1]);
            for &nb in e.nodes {
                let at = indices[lo..hi]
                    .binary_search(&(nb as usize))
                    .expect("the node graph holds every element pair");
                slots.push(lo + at);
            }
        }
        for (c, out) in data.iter_mut().enumerate() {
            u.clear();
            u.extend(e.nodes.iter().map(|&i| {
                let r = 3 * i as usize;
                [states[(r, c)], states[(r + 1, c)], states[(r + 2, c)]]
            }));
            if u.iter().all(|x: &[f64; 3]| x.iter().all(|v| *v == 0.0)) {
                continue;
            }
            let stress = stress_at_points(e.family, &coords, &e.material, &u).map_err(bad)?;
            geometric_matrix_into(e.family, &coords, &stress, &mut h).map_err(bad)?;
            for (slot, v) in slots.iter().zip(&h[..k * k]) {
                out[*slot] += v;
            }
        }
    }
    Ok(data
        .into_iter()
        .map(|d| Csr {
            nrows: n,
            ncols: n,
            indptr: indptr.clone(),
            indices: indices.clone(),
            data: symmetrised(&indptr, &indices, d),
        })
        .collect())
}

/// The CSR pattern (row pointers, sorted column indices) of the node graph: (a, b) stored if
/// some element holds both nodes (the diagonal included).
fn node_graph(n: usize, elements: &[Element]) -> (Vec<usize>, Vec<usize>) {
    let mut rows: Vec<Vec<usize>> = vec![Vec::new(); n];
    for e in elements {
        for &a in e.nodes {
            rows[a as usize].extend(e.nodes.iter().map(|&b| b as usize));
        }
    }
    let mut indptr = Vec::with_capacity(n + 1);
    let mut indices = Vec::new();
    indptr.push(0);
    for r in &mut rows {
        r.sort_unstable();
        r.dedup();
        indices.extend_from_slice(r);
        indptr.push(indices.len());
    }
    (indptr, indices)
}

/// ½ (H + Hᵀ) on the symmetric pattern (removes the round-off asymmetry of the sums).
fn symmetrised(indptr: &[usize], indices: &[usize], data: Vec<f64>) -> Vec<f64> {
    let mut out = data.clone();
    for i in 0..indptr.len() - 1 {
        for k in indptr[i]..indptr[i + 1] {
            let j = indices[k];
            if j <= i {
                continue;
            }
            let (lo, hi) = (indptr[j], indptr[j + 1]);
            if let Ok(t) = indices[lo..hi].binary_search(&i) {
                let s = 0.5 * (data[k] + data[lo + t]);
                out[k] = s;
                out[lo + t] = s;
            }
        }
    }
    out
}
