//! The elastic part of the geometrically nonlinear full-order body (`nonlinear`,
//! docs/theory.md §10.2): total-Lagrangian finite elements with a Saint Venant–Kirchhoff
//! material, evaluated from the element tables of the body file (`/nonlinear`: nodes, w·det J
//! and ∂N_a/∂X per quadrature point, λ and μ per element) — the runtime knows no shape
//! functions or quadrature rules. At every point, with the nodal displacements u_a:
//!
//! ```text
//!   F = I + Σ_a u_a ⊗ ∂N_a/∂X,   E = ½ (FᵀF − I),   S = λ tr(E) I + 2μ E,
//!   U = Σ_qp w (½ λ tr(E)² + μ E : E),
//!   f_a = ∂U/∂u_a = Σ_qp w F S g_a,                                   (g_a = ∂N_a/∂X)
//!   K_ab = Σ_qp w [ (g_a · S g_b) I + λ (F g_a)(F g_b)ᵀ + μ (F g_b)(F g_a)ᵀ + μ (g_a · g_b) F Fᵀ ]
//! ```
//!
//! (geometric part first, then the material part C : (Fᵀ δF)). At u = 0 (F = I, S = 0) K is
//! the linear K̄. The body itself (coordinates = nodal displacements from the mesh, constant
//! mass M̄, the polar-frame markers) is the co-rotated body of `corotated/` with this elastic
//! law in place of Pᵀ K̄ c̄_f.

use flexbody_io::body::NonlinearElements;
use nalgebra::{Matrix3, Vector3};

/// The total-Lagrangian SVK elements of one body (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct SvkElements {
    n_nodes: usize,
    /// Start of element e's nodes in `nodes` (n_elements + 1).
    node_offsets: Vec<usize>,
    nodes: Vec<usize>,
    /// Start of element e's points in `weights` (n_elements + 1).
    point_offsets: Vec<usize>,
    weights: Vec<f64>,
    /// Start of element e's gradient rows (n_elements + 1).
    gradient_offsets: Vec<usize>,
    gradients: Vec<Vector3<f64>>,
    lame: Vec<[f64; 2]>,
    /// The node-pair pattern of the tangent (that of K̄): block row i holds the columns
    /// `pattern_cols[pattern_indptr[i]..pattern_indptr[i + 1]]` (sorted).
    pattern_indptr: Vec<usize>,
    pattern_cols: Vec<usize>,
    /// For element e (from `slot_offsets[e]`), the pattern slot of each node pair (a, b),
    /// row-major k × k.
    slot_offsets: Vec<usize>,
    slots: Vec<usize>,
}

/// Receives one point contribution K_ab of element e: `(e, a, b, K_ab)`, a and b local.
type PointBlockSink<'a> = dyn FnMut(usize, usize, usize, &Matrix3<f64>) + 'a;

/// The kinematic and stress state at one quadrature point.
struct PointState {
    f: Matrix3<f64>,
    s: Matrix3<f64>,
    energy_density: f64,
}

impl SvkElements {
    /// The elements of the tables `t` for a mesh of `n_nodes` nodes; `Err` names what does not
    /// fit (a node index out of range).
    pub fn new(t: &NonlinearElements, n_nodes: usize) -> Result<SvkElements, String> {
        if let Some(&i) = t.connectivity.iter().find(|&&i| i as usize >= n_nodes) {
            return Err(format!(
                "/nonlinear/connectivity names node {i}, but the body has {n_nodes} nodes"
            ));
        }
        let node_offsets: Vec<usize> = t.node_offsets.iter().map(|&o| o as usize).collect();
        let nodes: Vec<usize> = t.connectivity.iter().map(|&i| i as usize).collect();
        let mut neighbours = vec![std::collections::BTreeSet::new(); n_nodes];
        for e in 0..t.lame.len() {
            let el = &nodes[node_offsets[e]..node_offsets[e + 1]];
            for &a in el {
                neighbours[a].extend(el.iter().copied());
            }
        }
        let mut pattern_indptr = vec![0];
        let mut pattern_cols = Vec::new();
        for row in &neighbours {
            pattern_cols.extend(row.iter().copied());
            pattern_indptr.push(pattern_cols.len());
        }
        let mut slot_offsets = vec![0];
        let mut slots = Vec::new();
        for e in 0..t.lame.len() {
            let el = &nodes[node_offsets[e]..node_offsets[e + 1]];
            for &a in el {
                let row = &pattern_cols[pattern_indptr[a]..pattern_indptr[a + 1]];
                for b in el {
                    let k = row.binary_search(b).expect("b is a neighbour of a");
                    slots.push(pattern_indptr[a] + k);
                }
            }
            slot_offsets.push(slots.len());
        }
        Ok(SvkElements {
            n_nodes,
            node_offsets,
            nodes,
            point_offsets: t.point_offsets.iter().map(|&o| o as usize).collect(),
            weights: t.weights.clone(),
            gradient_offsets: t.gradient_offsets(),
            gradients: t.gradients.iter().map(|g| Vector3::from(*g)).collect(),
            lame: t.lame.clone(),
            pattern_indptr,
            pattern_cols,
            slot_offsets,
            slots,
        })
    }

    /// The tangent K = ∂²U/∂u² at `u` summed into the node-pair pattern (that of K̄), and
    /// passed block by block to `add(a, b, K_ab)` once per node pair.
    pub fn for_each_assembled_block(
        &self,
        u: &[f64],
        add: &mut dyn FnMut(usize, usize, &Matrix3<f64>),
    ) {
        let mut values = vec![Matrix3::zeros(); self.pattern_cols.len()];
        self.point_blocks(u, &mut |e, a, b, kab| {
            let k = self.node_offsets[e + 1] - self.node_offsets[e];
            values[self.slots[self.slot_offsets[e] + a * k + b]] += kab;
        });
        for (i, w) in self.pattern_indptr.windows(2).enumerate() {
            for (j, v) in self.pattern_cols[w[0]..w[1]]
                .iter()
                .zip(&values[w[0]..w[1]])
            {
                add(i, *j, v);
            }
        }
    }

    /// Number of nodes of the mesh.
    pub fn n_nodes(&self) -> usize {
        self.n_nodes
    }

    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.lame.len()
    }

    fn element_nodes(&self, e: usize) -> &[usize] {
        &self.nodes[self.node_offsets[e]..self.node_offsets[e + 1]]
    }

    /// The gradients g_a of element e at its p-th point.
    fn point_gradients(&self, e: usize, p: usize, k: usize) -> &[Vector3<f64>] {
        &self.gradients[self.gradient_offsets[e] + p * k..][..k]
    }

    fn point_state(&self, e: usize, nodes: &[usize], g: &[Vector3<f64>], u: &[f64]) -> PointState {
        let mut f = Matrix3::identity();
        for (&a, ga) in nodes.iter().zip(g) {
            let ua = Vector3::new(u[3 * a], u[3 * a + 1], u[3 * a + 2]);
            f += ua * ga.transpose();
        }
        let e_green = (f.transpose() * f - Matrix3::identity()) * 0.5;
        let [lambda, mu] = self.lame[e];
        let tr = e_green.trace();
        let s = Matrix3::identity() * (lambda * tr) + e_green * (2.0 * mu);
        let energy_density = 0.5 * lambda * tr * tr + mu * e_green.component_mul(&e_green).sum();
        PointState {
            f,
            s,
            energy_density,
        }
    }

    /// Strain energy U \[J\] at the nodal displacements `u` (3n, m).
    pub fn energy(&self, u: &[f64]) -> f64 {
        let mut total = 0.0;
        for e in 0..self.n_elements() {
            let nodes = self.element_nodes(e);
            for (p, qp) in (self.point_offsets[e]..self.point_offsets[e + 1]).enumerate() {
                let g = self.point_gradients(e, p, nodes.len());
                total += self.weights[qp] * self.point_state(e, nodes, g, u).energy_density;
            }
        }
        total
    }

    /// `out += scale · ∂U/∂u` (the internal forces f_a = Σ w F S g_a, N) and returns U \[J\].
    pub fn add_forces(&self, u: &[f64], scale: f64, out: &mut [f64]) -> f64 {
        let mut total = 0.0;
        for e in 0..self.n_elements() {
            let nodes = self.element_nodes(e);
            for (p, qp) in (self.point_offsets[e]..self.point_offsets[e + 1]).enumerate() {
                let g = self.point_gradients(e, p, nodes.len());
                let st = self.point_state(e, nodes, g, u);
                let w = self.weights[qp];
                total += w * st.energy_density;
                let piola = st.f * st.s * (w * scale);
                for (&a, ga) in nodes.iter().zip(g) {
                    let fa = piola * ga;
                    for i in 0..3 {
                        out[3 * a + i] += fa[i];
                    }
                }
            }
        }
        total
    }

    /// The tangent K = ∂²U/∂u² at `u`, block by block: `add(a, b, K_ab)` for every pair of
    /// nodes of every element and point (blocks of shared nodes come several times and add up).
    #[cfg(test)]
    pub fn for_each_tangent_block(
        &self,
        u: &[f64],
        add: &mut dyn FnMut(usize, usize, &Matrix3<f64>),
    ) {
        self.point_blocks(u, &mut |e, a, b, kab| {
            let nodes = self.element_nodes(e);
            add(nodes[a], nodes[b], kab);
        });
    }

    /// The point contributions to K: `add(e, a, b, K_ab)` with a, b local node numbers of
    /// element e.
    fn point_blocks(&self, u: &[f64], add: &mut PointBlockSink<'_>) {
        let mut h = Vec::new();
        let mut sg = Vec::new();
        for e in 0..self.n_elements() {
            let nodes = self.element_nodes(e);
            let k = nodes.len();
            let [lambda, mu] = self.lame[e];
            for (p, qp) in (self.point_offsets[e]..self.point_offsets[e + 1]).enumerate() {
                let g = self.point_gradients(e, p, k);
                let st = self.point_state(e, nodes, g, u);
                let w = self.weights[qp];
                let fft_mu = st.f * st.f.transpose() * (w * mu);
                h.clear();
                h.extend(g.iter().map(|ga| st.f * ga));
                sg.clear();
                sg.extend(g.iter().map(|ga| st.s * ga * w));
                for a in 0..k {
                    for b in 0..k {
                        let geo = g[a].dot(&sg[b]);
                        let mut kab = h[a] * h[b].transpose() * (w * lambda)
                            + h[b] * h[a].transpose() * (w * mu)
                            + fft_mu * g[a].dot(&g[b]);
                        for i in 0..3 {
                            kab[(i, i)] += geo;
                        }
                        add(e, a, b, &kab);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing a face, with made-up but valid tables (gradients of linear shape
    /// functions of the actual geometry, so the element is a true tet4).
    fn two_tets() -> SvkElements {
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [0.2, 0.9, 0.1],
            [0.1, 0.2, 1.1],
            [0.9, 0.8, 0.9],
        ];
        let elements = [[0usize, 1, 2, 3], [1, 2, 3, 4]];
        let mut t = NonlinearElements {
            node_offsets: vec![0],
            connectivity: Vec::new(),
            point_offsets: vec![0],
            weights: Vec::new(),
            gradients: Vec::new(),
            lame: Vec::new(),
            rule: "one point".into(),
        };
        for (e, el) in elements.iter().enumerate() {
            let p = |i: usize| Vector3::from(x[el[i]]);
            let j = Matrix3::from_columns(&[p(1) - p(0), p(2) - p(0), p(3) - p(0)]);
            let det = j.determinant();
            let jinv_t = j.try_inverse().unwrap().transpose();
            let dn = [
                Vector3::new(-1.0, -1.0, -1.0),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(0.0, 1.0, 0.0),
                Vector3::new(0.0, 0.0, 1.0),
            ];
            for d in dn {
                let g = jinv_t * d;
                t.gradients.push([g[0], g[1], g[2]]);
            }
            t.weights.push(det.abs() / 6.0);
            t.connectivity.extend(el.iter().map(|&i| i as u32));
            t.node_offsets.push(t.connectivity.len() as u64);
            t.point_offsets.push(t.weights.len() as u64);
            t.lame.push([1.0e3 * (1.0 + e as f64), 7.0e2]);
        }
        SvkElements::new(&t, 5).unwrap()
    }

    fn large_state() -> Vec<f64> {
        // a large rotation about an oblique axis plus a stretch and shear of O(0.3)
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 1.1);
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [0.2, 0.9, 0.1],
            [0.1, 0.2, 1.1],
            [0.9, 0.8, 0.9],
        ];
        let mut u = Vec::new();
        for (i, xi) in x.iter().enumerate() {
            let p = Vector3::from(*xi);
            let stretched =
                Vector3::new(1.2 * p[0] + 0.3 * p[1], 0.9 * p[1], p[2] + 0.1 * i as f64);
            let d = r * stretched - p;
            u.extend(d.iter());
        }
        u
    }

    #[test]
    fn forces_and_tangent_are_the_derivatives_of_the_energy() {
        let b = two_tets();
        let u = large_state();
        let n = u.len();
        let mut f = vec![0.0; n];
        let energy = b.add_forces(&u, 1.0, &mut f);
        assert!((energy - b.energy(&u)).abs() <= 1e-14 * energy);
        let h = 1e-6;
        let fmax = f.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let mut worst_f = 0.0f64;
        for i in 0..n {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[i] += h;
            um[i] -= h;
            let fd = (b.energy(&up) - b.energy(&um)) / (2.0 * h);
            worst_f = worst_f.max((fd - f[i]).abs() / fmax);
        }
        let mut k = vec![0.0; n * n];
        b.for_each_tangent_block(&u, &mut |a, c, m| {
            for i in 0..3 {
                for j in 0..3 {
                    k[(3 * a + i) * n + 3 * c + j] += m[(i, j)];
                }
            }
        });
        let kmax = k.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        let mut worst_k = 0.0f64;
        for j in 0..n {
            let (mut up, mut um) = (u.clone(), u.clone());
            up[j] += h;
            um[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            b.add_forces(&up, 1.0, &mut fp);
            b.add_forces(&um, 1.0, &mut fm);
            for i in 0..n {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                worst_k = worst_k.max((fd - k[i * n + j]).abs() / kmax);
            }
        }
        let mut k2 = vec![0.0; n * n];
        b.for_each_assembled_block(&u, &mut |a, c, m| {
            for i in 0..3 {
                for j in 0..3 {
                    k2[(3 * a + i) * n + 3 * c + j] += m[(i, j)];
                }
            }
        });
        let assembled = k
            .iter()
            .zip(&k2)
            .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()));
        assert!(
            assembled <= 1e-14 * kmax,
            "assembled pattern: {assembled:e}"
        );
        let asym = (0..n * n).fold(0.0f64, |s, r| s.max((k[r] - k[(r % n) * n + r / n]).abs()));
        println!("SVK force vs FD of U: {worst_f:.2e}; tangent vs FD of f: {worst_k:.2e}; asymmetry {:.1e}", asym / kmax);
        assert!(worst_f < 1e-7, "force {worst_f:e}");
        assert!(worst_k < 1e-7, "tangent {worst_k:e}");
        assert!(asym < 1e-13 * kmax);
    }

    #[test]
    fn rigid_motions_carry_no_energy_and_no_force() {
        let b = two_tets();
        let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, 2.0, -0.5));
        let r = nalgebra::Rotation3::from_axis_angle(&axis, 2.3);
        let x = [
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [0.2, 0.9, 0.1],
            [0.1, 0.2, 1.1],
            [0.9, 0.8, 0.9],
        ];
        let t = Vector3::new(0.4, -3.0, 1.0);
        let u: Vec<f64> = x
            .iter()
            .flat_map(|xi| {
                let p = Vector3::from(*xi);
                (r * p + t - p).iter().copied().collect::<Vec<_>>()
            })
            .collect();
        let mut f = vec![0.0; u.len()];
        let energy = b.add_forces(&u, 1.0, &mut f);
        let fmax = f.iter().fold(0.0f64, |s, x| s.max(x.abs()));
        // against the force scale μ·volume·|strain| of a unit strain: 1e3
        assert!(
            energy.abs() < 1e-10 && fmax < 1e-10,
            "U {energy:e}, |f| {fmax:e}"
        );
    }
}
