//! The static stress of a truncated fixed-interface basis at a node far from a one-node load
//! (the hex20 block clamped at `left`, 1000 N on the node nearest (1, 0.1, 0.05), σ_vM at the
//! node nearest (0.1, 0.1, 0.05)): the error does not fall monotonically with the mode count,
//! because the load's self-equilibrated part, which has no effect at that node (Saint-Venant),
//! leaks there through every truncated modal series; a rigid (RBE2) interface at the loaded
//! face holds the whole static response and removes the leak.

use crate::craig_bampton_support as support;

use faer::linalg::solvers::Solve;
use faer::Mat;
use flexbody_io::Mesh;
use flexbody_reduce::eigen::{clamped_modes, EigenOptions};
use flexbody_reduce::interface::{interface_from_mesh, InterfaceKind, WeightRule};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::modes::craig_bampton::{craig_bampton, CbOptions};
use flexbody_reduce::modes::static_::solve_supported;
use flexbody_reduce::modes::stress::stress_modes;
use flexbody_reduce::reduced::apply_stiffness;
use support::{block, rbe2};

/// Transverse tip force, N (−y).
const FORCE: f64 = 1000.0;

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").expect("steel"))
}

fn nearest(mesh: &Mesh, p: [f64; 3]) -> usize {
    let d = |x: [f64; 3]| (0..3).map(|c| (x[c] - p[c]).powi(2)).sum::<f64>();
    (0..mesh.nodes.len())
        .min_by(|&a, &b| d(mesh.nodes[a]).total_cmp(&d(mesh.nodes[b])))
        .expect("nodes")
}

fn von_mises(s: [f64; 6]) -> f64 {
    let [xx, yy, zz, yz, xz, xy] = s;
    (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
        + 3.0 * (yz * yz + xz * xz + xy * xy))
        .sqrt()
}

/// The six nodal stress components (Pa) of each column of `u` at `node`.
fn node_stress(mesh: &Mesh, u: &Mat<f64>, node: usize) -> Vec<[f64; 6]> {
    let s = stress_modes(mesh, &steel(), u.as_ref()).expect("stress");
    (0..u.ncols()).map(|j| s.at(node, j)).collect()
}

/// The one-node load split into the part statically equivalent on the `right` face
/// (f_j = w_j (a + b × r_j), same resultant force and moment) and the self-equilibrated rest;
/// returns (point load, face part, rest) as the columns of a 3n × 3 matrix.
fn split_load(mesh: &Mesh, load_node: usize) -> Mat<f64> {
    let face = interface_from_mesh(mesh, "right", InterfaceKind::Rbe3, WeightRule::default())
        .expect("right");
    let n3 = 3 * mesh.nodes.len();
    let c = face.reference_point;
    let arm = |x: [f64; 3]| [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    // nodal forces of the unit pattern k (a = e_k for k < 3, b = e_{k−3} otherwise)
    let pattern = |k: usize, r: [f64; 3], w: f64| {
        let mut e = [0.0; 3];
        e[k % 3] = 1.0;
        let f = if k < 3 { e } else { cross(e, r) };
        [w * f[0], w * f[1], w * f[2]]
    };
    let mut a = Mat::<f64>::zeros(6, 6);
    for (&node, &w) in face.nodes.iter().zip(&face.weights) {
        let r = arm(mesh.nodes[node as usize]);
        for k in 0..6 {
            let f = pattern(k, r, w);
            let m = cross(r, f);
            for (c, (fc, mc)) in f.iter().zip(&m).enumerate() {
                a[(c, k)] += fc;
                a[(3 + c, k)] += mc;
            }
        }
    }
    let force = [0.0, -FORCE, 0.0];
    let moment = cross(arm(mesh.nodes[load_node]), force);
    let rhs = Mat::<f64>::from_fn(6, 1, |i, _| if i < 3 { force[i] } else { moment[i - 3] });
    let wrench = a.partial_piv_lu().solve(&rhs);
    let mut f = Mat::<f64>::zeros(n3, 3);
    f[(3 * load_node + 1, 0)] = -FORCE;
    for (&node, &w) in face.nodes.iter().zip(&face.weights) {
        let r = arm(mesh.nodes[node as usize]);
        for k in 0..6 {
            let p = pattern(k, r, w);
            for (c, pc) in p.iter().enumerate() {
                f[(3 * node as usize + c, 1)] += wrench[(k, 0)] * pc;
            }
        }
    }
    for i in 0..n3 {
        f[(i, 2)] = f[(i, 0)] - f[(i, 1)];
    }
    f
}

/// Resultant force (N) and moment about the origin (N·m) of a load column, largest component.
fn resultant(mesh: &Mesh, f: &Mat<f64>, col: usize) -> f64 {
    let mut r = [0.0f64; 6];
    for (i, x) in mesh.nodes.iter().enumerate() {
        let g = [f[(3 * i, col)], f[(3 * i + 1, col)], f[(3 * i + 2, col)]];
        for (rc, gc) in r.iter_mut().zip(g) {
            *rc += gc;
        }
        r[3] += x[1] * g[2] - x[2] * g[1];
        r[4] += x[2] * g[0] - x[0] * g[2];
        r[5] += x[0] * g[1] - x[1] * g[0];
    }
    r.iter().fold(0.0, |a, &b| a.max(b.abs()))
}

/// Cumulative modal static stress at `node`: entry N−1 holds Σ_{k<N} σ_k (φ_kᵀf)/λ_k for the
/// load column `col` (M̄-orthonormal modes, so the Galerkin solution in the first N modes).
fn partial_sums(
    phi: &Mat<f64>,
    lam: &[f64],
    sig: &[[f64; 6]],
    f: &Mat<f64>,
    col: usize,
) -> Vec<[f64; 6]> {
    let mut acc = [0.0; 6];
    (0..phi.ncols())
        .map(|k| {
            let q = (0..phi.nrows())
                .map(|i| phi[(i, k)] * f[(i, col)])
                .sum::<f64>()
                / lam[k];
            for (a, s) in acc.iter_mut().zip(sig[k]) {
                *a += q * s;
            }
            acc
        })
        .collect()
}

/// The three DOFs (3n, 3n + 1, 3n + 2) of each of `nodes`, in their order.
fn node_dofs(nodes: &[u32]) -> Vec<usize> {
    nodes
        .iter()
        .flat_map(|&n| (0..3).map(move |c| 3 * n as usize + c))
        .collect()
}

fn max_abs_diff(a: [f64; 6], b: [f64; 6]) -> f64 {
    (0..6).fold(0.0, |m, c| m.max((a[c] - b[c]).abs()))
}

/// The clamped block's 128 lowest fixed-interface modes: the node's static σ_vM error is 2.2e-4
/// with 33 modes, 1.2e-3 with 64 and 9.8e-4 with 128 (measured 2.221e-4, 1.178e-3, 9.757e-4;
/// the newcomer's study has these to 3e-6, docs/theory.md §18.17), while the energy-norm error
/// falls with every mode. The self-equilibrated part of the load, 6e-7 of σ_vM at the node in
/// the exact solution, is 1.1e-3 there after 128 modes, more than the face-equivalent part's
/// own error (5.6e-4).
#[test]
fn point_load_stress_leaks_through_the_truncated_modal_series() {
    let cite = "docs/theory.md §18.17";
    let (mesh, fe) = block("block_hex20.msh");
    let left = rbe2(&mesh, &["left"]).remove(0);
    let fixed = node_dofs(&left.nodes);
    let (load, root) = (
        nearest(&mesh, [1.0, 0.1, 0.05]),
        nearest(&mesh, [0.1, 0.1, 0.05]),
    );
    let f = split_load(&mesh, load);
    assert!(
        resultant(&mesh, &f, 2) < 1e-9 * FORCE,
        "rest not self-equilibrated"
    );
    let u = solve_supported(&fe.stiffness, &fixed, f.as_ref()).expect("static");
    let exact = node_stress(&mesh, &u, root);
    let vm = von_mises(exact[0]);
    let far = max_abs_diff(exact[2], [0.0; 6]) / vm;
    assert!(
        far < 1e-5,
        "{cite}: the self-equilibrated part reaches the root: {far:e}"
    );

    let opts = EigenOptions {
        n_modes: 128,
        ..EigenOptions::default()
    };
    let modes = clamped_modes(&fe.stiffness, &fe.mass_scalar, &left.nodes, &opts).expect("modes");
    let (phi, lam) = (&modes.vectors, &modes.eigenvalues);
    assert_eq!(phi.ncols(), 128, "the cut at 128 is not inside a cluster");
    let sig = node_stress(&mesh, phi, root);
    let point = partial_sums(phi, lam, &sig, &f, 0);
    let err = |n: usize| (von_mises(point[n - 1]) - vm).abs() / vm;
    assert!(err(33) < 5e-4, "{cite}: 33 modes {:e}", err(33));
    assert!(
        err(64) > 4.0 * err(33) && err(128) > 3.0 * err(33),
        "{cite}: 64 / 128 modes {:e} {:e}",
        err(64),
        err(128)
    );

    // energy norm of u − Φq: uᵀK̄u − Σ (φᵀf)²/λ (Galerkin), falling with every mode
    let ku = apply_stiffness(&fe.stiffness, u.as_ref());
    let energy = (0..u.nrows()).map(|i| u[(i, 0)] * ku[(i, 0)]).sum::<f64>();
    let mut left_over = energy;
    let mut shares = Vec::new();
    for (k, &l) in lam.iter().enumerate() {
        let p = (0..phi.nrows())
            .map(|i| phi[(i, k)] * f[(i, 0)])
            .sum::<f64>();
        left_over -= p * p / l;
        shares.push(left_over / energy);
    }
    assert!(
        shares.windows(2).all(|w| w[1] <= w[0]) && shares[127] < 0.9 * shares[32],
        "{cite}: energy shares {:e} {:e} {:e}",
        shares[7],
        shares[32],
        shares[127]
    );

    let face = partial_sums(phi, lam, &sig, &f, 1);
    let rest = partial_sums(phi, lam, &sig, &f, 2);
    let leak = max_abs_diff(rest[127], exact[2]) / vm;
    let face_err = max_abs_diff(face[127], exact[1]) / vm;
    eprintln!(
        "σ_vM error 33 / 64 / 128 modes {:.3e} {:.3e} {:.3e}; rest exact {far:.1e}, after 128 {leak:.3e}; face part {face_err:.3e}",
        err(33),
        err(64),
        err(128)
    );
    assert!(
        leak > 8e-4,
        "{cite}: leak of the rest after 128 modes {leak:e}"
    );
    assert!(
        face_err < leak,
        "{cite}: face part after 128 modes {face_err:e}"
    );
}

/// The remedy: the loaded face `right` as a second (RBE2) interface. Its six static modes hold
/// the static response of any load on its nodes, so the root σ_vM of 8 or 24 normal modes is the
/// full static one to 1e-6 (measured 1.0e-7: the rigid face changes the far field by
/// Saint-Venant's decay only), where the one-interface basis is 1.6e-2 off with 4 modes.
#[test]
fn rigid_loaded_face_holds_the_far_field_static_stress() {
    let cite = "docs/theory.md §18.17";
    let (mesh, fe) = block("block_hex20.msh");
    let itfs = rbe2(&mesh, &["left", "right"]);
    let fixed = node_dofs(&itfs[0].nodes);
    let (load, root) = (
        nearest(&mesh, [1.0, 0.1, 0.05]),
        nearest(&mesh, [0.1, 0.1, 0.05]),
    );
    assert!(
        itfs[1].nodes.contains(&(load as u32)),
        "the load node is on `right`"
    );
    let mut f = Mat::<f64>::zeros(3 * mesh.nodes.len(), 1);
    f[(3 * load + 1, 0)] = -FORCE;
    let u = solve_supported(&fe.stiffness, &fixed, f.as_ref()).expect("static");
    let vm = von_mises(node_stress(&mesh, &u, root)[0]);
    for n_normal in [8, 24] {
        let cb = craig_bampton(&fe, &mesh.nodes, &itfs, n_normal, &CbOptions::default())
            .expect("craig-bampton");
        let sig = node_stress(&mesh, &cb.vectors, root);
        let s = partial_sums(&cb.vectors, &cb.eigenvalues, &sig, &f, 0);
        let err = (von_mises(s[s.len() - 1]) - vm).abs() / vm;
        eprintln!("{n_normal} normal modes + right (RBE2): σ_vM error {err:.2e}");
        assert!(
            err < 1e-6,
            "{cite}: {n_normal} normal modes + right: {err:e}"
        );
    }
}
