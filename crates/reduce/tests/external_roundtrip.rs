//! Issue 7 acceptance: matrices exported from a mesh-built body (block_tet4, steel) and
//! re-imported through MatrixMarket + CSV, through a blocked DOF ordering, and through an
//! Abaqus-style `.inp` + `.mtx` (permuted node numbering, 1-based labels) give the same
//! matrices bit for bit, and the same free-free frequencies, modes and FFRF invariants.

use crate::external_support as support;

use std::collections::BTreeMap;
use std::fmt::Write as _;

use faer::sparse::{SparseColMat, Triplet};
use flexbody_io::abaqus::{read_abaqus_mtx, read_inp};
use flexbody_io::matrix_market::{read_matrix_market, write_matrix_market, CooMatrix, MmSymmetry};
use flexbody_io::nodes_csv::{read_nodes_csv, read_sets_csv, NodeRefs};
use flexbody_reduce::eigen::{free_free_modes, EigenOptions, Eigenmodes};
use flexbody_reduce::external::{
    export_matrices, import_abaqus, import_matrices, to_coo, CheckTolerances, DofMap, ExternalBody,
    MassKind,
};
use flexbody_reduce::invariants::ffrf_invariants;
use support::{bit_differences, load, max_rel};

const MODES: usize = 8;

fn modes(k: &SparseColMat<usize, f64>, m_s: &SparseColMat<usize, f64>) -> Eigenmodes {
    let opts = EigenOptions {
        n_modes: MODES,
        ..Default::default()
    };
    free_free_modes(k, m_s, &opts).expect("free-free modes")
}

/// Frequencies, modes (up to sign, after the node permutation `perm`: new = perm[old]) and
/// invariants of `body` against the reference; returns the largest relative deviations.
fn compare(
    body: &ExternalBody,
    reference: &Eigenmodes,
    ref_m_s: &SparseColMat<usize, f64>,
    ref_nodes: &[[f64; 3]],
    perm: &[usize],
) -> (f64, f64, f64) {
    let got = modes(&body.stiffness, &body.mass_scalar);
    let n_cmp = MODES
        .min(got.eigenvalues.len())
        .min(reference.eigenvalues.len());
    let freq = max_rel(
        &got.frequencies_hz()[..n_cmp],
        &reference.frequencies_hz()[..n_cmp],
    );
    // modes: skip (near-)degenerate pairs, whose vectors are not unique
    let ev = &reference.eigenvalues;
    let mut mode_dev = 0.0f64;
    let mut compared = 0;
    for k in 0..n_cmp {
        let gap = |j: usize| (ev[j] - ev[k]).abs() / ev[k];
        if (k > 0 && gap(k - 1) < 1e-6) || (k + 1 < ev.len() && gap(k + 1) < 1e-6) {
            continue;
        }
        let (mut dot, mut scale) = (0.0, 0.0f64);
        for (old, &new) in perm.iter().enumerate() {
            for c in 0..3 {
                let a = reference.vectors[(3 * old + c, k)];
                let b = got.vectors[(3 * new + c, k)];
                dot += a * b;
                scale = scale.max(a.abs());
            }
        }
        compared += 1;
        let s = dot.signum();
        for (old, &new) in perm.iter().enumerate() {
            for c in 0..3 {
                let a = reference.vectors[(3 * old + c, k)];
                let b = got.vectors[(3 * new + c, k)];
                mode_dev = mode_dev.max((a - s * b).abs() / scale);
            }
        }
    }
    assert!(
        compared >= 2,
        "only {compared} non-degenerate modes compared"
    );
    let inv_ref = ffrf_invariants(ref_m_s, ref_nodes, reference.vectors.as_ref());
    let inv = ffrf_invariants(&body.mass_scalar, &body.nodes, got.vectors.as_ref());
    let mut inv_dev = ((inv.mass - inv_ref.mass) / inv_ref.mass).abs();
    let scale_first = inv_ref.mass
        * ref_nodes
            .iter()
            .flatten()
            .fold(0.0f64, |m, x| m.max(x.abs()));
    for a in 0..3 {
        inv_dev = inv_dev.max((inv.first_moment[a] - inv_ref.first_moment[a]).abs() / scale_first);
        for b in 0..3 {
            let s = inv_ref.inertia[0][0] + inv_ref.inertia[1][1] + inv_ref.inertia[2][2];
            inv_dev = inv_dev.max((inv.inertia[a][b] - inv_ref.inertia[a][b]).abs() / s);
        }
    }
    // M_ΨΨ = I and the rigid–elastic coupling are sign-independent in magnitude
    for i in 0..n_cmp {
        for j in 0..n_cmp {
            inv_dev = inv_dev
                .max((inv.mass_psi_psi[(i, j)].abs() - inv_ref.mass_psi_psi[(i, j)].abs()).abs());
        }
    }
    (freq, mode_dev, inv_dev)
}

#[test]
fn matrix_market_round_trip_is_bit_exact_and_keeps_modes() {
    let (mesh, fe) = load("block_tet4.msh");
    let n = mesh.nodes.len();
    let dir = tempfile::tempdir().expect("tempdir");
    let files = export_matrices(dir.path(), &fe, &mesh.nodes, &mesh.node_sets).expect("export");

    let m = read_matrix_market(&files.mass).expect("mass.mtx").matrix;
    let k = read_matrix_market(&files.stiffness)
        .expect("stiffness.mtx")
        .matrix;
    let m_s_file = read_matrix_market(&files.mass_scalar)
        .expect("mass_scalar.mtx")
        .matrix;
    let nodes = read_nodes_csv(&files.nodes).expect("nodes.csv");
    let sets = read_sets_csv(
        &files.node_sets,
        NodeRefs::Rows {
            count: nodes.len(),
            file: "nodes.csv",
        },
    )
    .expect("sets.csv");
    assert!(sets.weights.is_empty());
    let sets = sets.nodes;
    assert_eq!(nodes.len(), n);
    assert!(nodes
        .iter()
        .flatten()
        .zip(mesh.nodes.iter().flatten())
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(sets, mesh.node_sets);
    let dof_text = std::fs::read_to_string(&files.dof_map).expect("dofs.csv");
    assert_eq!(dof_text.lines().count(), 3 * n + 1);
    assert_eq!(dof_text.lines().nth(3 * 7 + 2 + 1), Some("23,7,2"));

    let body = import_matrices(
        &m,
        &k,
        nodes,
        sets,
        &DofMap::interleaved(n),
        &CheckTolerances::default(),
    )
    .expect("import");
    assert_eq!(
        bit_differences(&body.mass_scalar, &fe.mass_scalar),
        0,
        "M_s differs"
    );
    assert_eq!(
        bit_differences(&body.stiffness, &fe.stiffness),
        0,
        "K̄ differs"
    );
    let m_s_direct = SparseColMat::<usize, f64>::try_new_from_triplets(
        m_s_file.nrows,
        m_s_file.ncols,
        &m_s_file
            .entries
            .iter()
            .map(|&(i, j, v)| Triplet::new(i, j, v))
            .collect::<Vec<_>>(),
    )
    .expect("M_s");
    assert_eq!(
        bit_differences(&m_s_direct, &fe.mass_scalar),
        0,
        "mass_scalar.mtx differs"
    );
    assert_eq!(body.mass_kind, MassKind::Consistent);
    let c = body.checks;
    println!(
        "tet4 n={} checks: asym M {:.2e} K {:.2e}, kron {:.2e}, rigid {:.2e}",
        c.nodes, c.mass_asymmetry, c.stiffness_asymmetry, c.kronecker_defect, c.rigid_residual
    );
    assert!(c.kronecker_defect == 0.0, "exported M̄ is exactly M_s ⊗ I₃");
    assert!(
        c.rigid_residual < 1e-12,
        "rigid residual {:e}",
        c.rigid_residual
    );
    assert_eq!(
        body.fe_matrices().mass.to_bits(),
        body.total_mass().to_bits()
    );
    assert!((body.total_mass() - fe.mass).abs() <= 1e-13 * fe.mass);

    let reference = modes(&fe.stiffness, &fe.mass_scalar);
    let identity: Vec<usize> = (0..n).collect();
    let (freq, mode, inv) = compare(&body, &reference, &fe.mass_scalar, &mesh.nodes, &identity);
    println!("MatrixMarket route: freq {freq:.2e}, modes {mode:.2e}, invariants {inv:.2e}");
    assert!(
        freq <= 1e-12 && mode <= 1e-8 && inv <= 1e-12,
        "{freq:e} {mode:e} {inv:e}"
    );
}

#[test]
fn blocked_dof_ordering_maps_to_the_same_matrices() {
    let (mesh, fe) = load("block_hex8.msh");
    let n = mesh.nodes.len();
    let to_blocked = |i: usize| (i % 3) * n + i / 3;
    let blocked = |a: &CooMatrix| CooMatrix {
        entries: a
            .entries
            .iter()
            .map(|&(i, j, v)| (to_blocked(i), to_blocked(j), v))
            .collect(),
        ..a.clone()
    };
    let m = blocked(&to_coo(&flexbody_reduce::assembly::expand_mass(
        &fe.mass_scalar,
    )));
    let k = blocked(&to_coo(&fe.stiffness));
    let body = import_matrices(
        &m,
        &k,
        mesh.nodes.clone(),
        BTreeMap::new(),
        &DofMap::blocked(n),
        &CheckTolerances::default(),
    )
    .expect("import blocked");
    assert_eq!(bit_differences(&body.mass_scalar, &fe.mass_scalar), 0);
    assert_eq!(bit_differences(&body.stiffness, &fe.stiffness), 0);
}

#[test]
fn abaqus_route_with_permuted_labels_matches_matrix_market_route() {
    let (mesh, fe) = load("block_tet4.msh");
    let n = mesh.nodes.len();
    // new position of old node i: a stride permutation (gcd(389, n) = 1 checked below)
    let stride = 389;
    assert_eq!(gcd(stride, n), 1);
    let perm: Vec<usize> = (0..n).map(|i| (i * stride + 11) % n).collect();
    let mut inverse = vec![0; n];
    for (old, &new) in perm.iter().enumerate() {
        inverse[new] = old;
    }
    let label = |old: usize| perm[old] as i64 + 1;
    let dir = tempfile::tempdir().expect("tempdir");

    let mut inp =
        String::from("*Heading\n** written by the flexbody test\n*Part, name=block\n*Node\n");
    for (new, &old) in inverse.iter().enumerate() {
        let x = mesh.nodes[old];
        let _ = writeln!(
            inp,
            "{}, {:.16e}, {:.16e}, {:.16e}",
            new + 1,
            x[0],
            x[1],
            x[2]
        );
    }
    inp.push_str("*Element, type=C3D4, elset=block\n1, 1, 2, 3, 4\n*Nset, nset=ALL, generate\n1, ");
    let _ = writeln!(inp, "{n}, 1");
    for (name, nodes) in &mesh.node_sets {
        let _ = writeln!(inp, "*Nset, nset={name}");
        for chunk in nodes.chunks(16) {
            let s: Vec<String> = chunk
                .iter()
                .map(|&i| label(i as usize).to_string())
                .collect();
            let _ = writeln!(inp, "{},", s.join(", "));
        }
    }
    inp.push_str("*End Part\n");
    let inp_path = dir.path().join("block.inp");
    std::fs::write(&inp_path, inp).expect("write inp");

    // Abaqus coordinate lines; the mass as one triangle (symmetric storage), K̄ in full
    let write_mtx = |a: &SparseColMat<usize, f64>, lower_only: bool, path: &std::path::Path| {
        let mut s = String::new();
        for (i, j, v) in to_coo(a).entries {
            let (ri, rj) = ((label(i / 3), i % 3 + 1), (label(j / 3), j % 3 + 1));
            if lower_only && ri < rj {
                continue;
            }
            let _ = writeln!(s, "{}, {}, {}, {}, {:.16e}", ri.0, ri.1, rj.0, rj.1, v);
        }
        std::fs::write(path, s).expect("write mtx");
    };
    let mass_path = dir.path().join("block_MASS2.mtx");
    let stiff_path = dir.path().join("block_STIF2.mtx");
    write_mtx(
        &flexbody_reduce::assembly::expand_mass(&fe.mass_scalar),
        true,
        &mass_path,
    );
    write_mtx(&fe.stiffness, false, &stiff_path);

    let model = read_inp(&inp_path).expect("inp");
    assert_eq!(model.node_sets["ALL"].len(), n);
    let body = import_abaqus(
        &model,
        &read_abaqus_mtx(&mass_path).expect("mass mtx"),
        &read_abaqus_mtx(&stiff_path).expect("stiffness mtx"),
        &CheckTolerances::default(),
    )
    .expect("Abaqus import");

    // expected: the MatrixMarket-route matrices renumbered by perm
    let renumber = |a: &SparseColMat<usize, f64>, block: usize| {
        let t: Vec<Triplet<usize, usize, f64>> = to_coo(a)
            .entries
            .iter()
            .map(|&(i, j, v)| {
                let p = |d: usize| block * perm[d / block] + d % block;
                Triplet::new(p(i), p(j), v)
            })
            .collect();
        SparseColMat::<usize, f64>::try_new_from_triplets(a.nrows(), a.ncols(), &t)
            .expect("renumber")
    };
    assert_eq!(
        bit_differences(&body.mass_scalar, &renumber(&fe.mass_scalar, 1)),
        0,
        "M_s differs"
    );
    assert_eq!(
        bit_differences(&body.stiffness, &renumber(&fe.stiffness, 3)),
        0,
        "K̄ differs"
    );
    for (old, x) in mesh.nodes.iter().enumerate() {
        assert_eq!(body.nodes[perm[old]], *x);
    }
    for (name, nodes) in &mesh.node_sets {
        let mut want: Vec<u32> = nodes.iter().map(|&i| perm[i as usize] as u32).collect();
        want.sort_unstable();
        assert_eq!(body.node_sets[name], want, "set {name}");
    }
    let reference = modes(&fe.stiffness, &fe.mass_scalar);
    let (freq, mode, inv) = compare(&body, &reference, &fe.mass_scalar, &mesh.nodes, &perm);
    println!("Abaqus route (permuted): freq {freq:.2e}, modes {mode:.2e}, invariants {inv:.2e}");
    assert!(
        freq <= 1e-9 && mode <= 1e-6 && inv <= 1e-9,
        "{freq:e} {mode:e} {inv:e}"
    );
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

#[test]
fn symmetric_matrix_market_file_expands_to_the_full_matrix() {
    let (mesh, fe) = load("block_hex8.msh");
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("k_sym.mtx");
    write_matrix_market(
        &path,
        &to_coo(&fe.stiffness),
        MmSymmetry::Symmetric,
        &["lower triangle"],
    )
    .expect("write");
    let read = read_matrix_market(&path).expect("read");
    assert_eq!(read.symmetry, MmSymmetry::Symmetric);
    let m = to_coo(&flexbody_reduce::assembly::expand_mass(&fe.mass_scalar));
    let body = import_matrices(
        &m,
        &read.matrix,
        mesh.nodes.clone(),
        BTreeMap::new(),
        &DofMap::interleaved(mesh.nodes.len()),
        &CheckTolerances::default(),
    )
    .expect("import");
    // mirrored upper triangle equals the stored lower one up to the assembly's own asymmetry
    let dense_a = body.stiffness.as_ref().to_dense();
    let dense_b = fe.stiffness.as_ref().to_dense();
    let scale = dense_b.norm_max();
    let mut dev = 0.0f64;
    for j in 0..dense_a.ncols() {
        for i in 0..dense_a.nrows() {
            dev = dev.max((dense_a[(i, j)] - dense_b[(i, j)]).abs() / scale);
        }
    }
    assert!(dev <= 1e-14, "symmetric expansion deviates {dev:e}");
}
