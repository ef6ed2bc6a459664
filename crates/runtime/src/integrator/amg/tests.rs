use super::*;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::Triplet;
use faer::{Mat, Side};
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::material::{Material, Materials};

/// S₀ = M̄ + ratio·K̄ of a bundled steel mesh and its node positions.
fn s0(mesh: &str, ratio: f64) -> (SparseColMat<usize, f64>, Vec<Vector3<f64>>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(mesh);
    let m = flexbody_io::msh::read_msh(&path).unwrap();
    let fe = assemble(&m, &Materials::uniform(Material::preset("steel").unwrap())).unwrap();
    let mut t = Vec::new();
    let ms = &fe.mass_scalar;
    for j in 0..ms.ncols() {
        for (i, v) in ms.row_idx_of_col(j).zip(ms.val_of_col(j)) {
            for c in 0..3 {
                t.push(Triplet::new(3 * i + c, 3 * j + c, *v));
            }
        }
    }
    let k = &fe.stiffness;
    for j in 0..k.ncols() {
        for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            t.push(Triplet::new(i, j, ratio * v));
        }
    }
    let n = k.nrows();
    let a = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
    let nodes = m
        .nodes
        .iter()
        .map(|p| Vector3::new(p[0], p[1], p[2]))
        .collect();
    (a, nodes)
}

/// A right-hand side like Newton's: smooth in space plus a point load.
fn rhs(n: usize) -> Mat<f64> {
    Mat::from_fn(n, 1, |i, _| {
        (0.37 * i as f64).sin() + if i == n / 2 { 50.0 } else { 0.0 }
    })
}

fn direct(a: &SparseColMat<usize, f64>, b: &Mat<f64>) -> Mat<f64> {
    let sym = SymbolicLlt::try_new(a.symbolic(), Side::Lower).unwrap();
    let f = Llt::try_new_with_symbolic(sym, a.as_ref(), Side::Lower).unwrap();
    let mut x = b.clone();
    f.solve_in_place_with_conj(faer::Conj::No, x.as_mut());
    x
}

fn relative_residual(a: &SparseColMat<usize, f64>, x: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a * x - b).norm_l2() / b.norm_l2()
}

/// The bundled tet10 block (19 770 DOF) at the step sizes of a 1 ms step (β h² ≈ 3e-7 s²,
/// mass-dominated) and of a 0.1 s step (stiffness-dominated): CG meets the tolerance, agrees with
/// the direct solve, and needs few iterations with the rigid-body near-null space.
#[test]
fn amg_cg_solves_the_iteration_matrix_of_a_tet10_block() {
    // (c_k / c_m, CG iterations at most, true residual at most: the recurred one meets 1e-10;
    // b − A x follows down to ≈ ε κ(S₀), κ ≈ 1e9 at the larger ratio)
    for (ratio, max_its, max_res) in [(3e-7, 30, 1e-9), (3e-3, 40, 1e-7)] {
        let (a, nodes) = s0("block_tet10.msh", ratio);
        let b = rhs(a.nrows());
        let amg = AmgCg::new(&a, Some(&nodes), 1e-10, Default::default()).unwrap();
        let c = amg.complexity();
        assert!(c.unknowns.len() >= 2, "{c:?}");
        assert!(c.operator < 2.0, "{c:?}");
        let mut x = b.clone();
        amg.solve_in_place(x.as_mut());
        let (its, solves, unconverged) = amg.counts();
        assert_eq!((solves, unconverged), (1, 0));
        let res = relative_residual(&a, &x, &b);
        assert!(res <= max_res, "ratio {ratio}: residual {res}");
        let xd = direct(&a, &b);
        let err = (&x - &xd).norm_l2() / xd.norm_l2();
        assert!(
            err < 1e-6,
            "ratio {ratio}: error against the direct solve {err}"
        );
        assert!(
            its <= max_its,
            "ratio {ratio}: {its} CG iterations (levels {:?}, complexity {:.2})",
            c.unknowns,
            c.operator
        );
        eprintln!(
            "ratio {ratio}: {its} its, levels {:?}, complexity {:.2}",
            c.unknowns, c.operator
        );
    }
}

/// Without node positions (translations only) CG still converges, in more iterations.
#[test]
fn amg_cg_without_positions_still_converges() {
    let (a, _) = s0("block_tet10.msh", 3e-3);
    let b = rhs(a.nrows());
    let amg = AmgCg::new(&a, None, 1e-8, Default::default()).unwrap();
    let mut x = b.clone();
    amg.solve_in_place(x.as_mut());
    let (its, _, unconverged) = amg.counts();
    assert_eq!(unconverged, 0, "{its} iterations");
    assert!(relative_residual(&a, &x, &b) <= 1e-7);
}

/// A matrix small enough for the coarse solve alone is solved in one CG iteration.
#[test]
fn small_matrix_is_solved_directly() {
    let n = 300;
    let mut t = Vec::new();
    for i in 0..n {
        t.push(Triplet::new(i, i, 2.5));
        if i + 1 < n {
            t.push(Triplet::new(i, i + 1, -1.0));
            t.push(Triplet::new(i + 1, i, -1.0));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
    let b = rhs(n);
    let amg = AmgCg::new(&a, None, 1e-10, Default::default()).unwrap();
    assert_eq!(amg.complexity().unknowns, vec![n]);
    let mut x = b.clone();
    amg.solve_in_place(x.as_mut());
    assert!(relative_residual(&a, &x, &b) <= 1e-10);
    assert_eq!(amg.counts().0, 1);
}

/// Not positive definite: refused at setup (coarse Cholesky) or diagonal check.
#[test]
fn indefinite_matrix_is_refused() {
    let t: Vec<_> = (0..30)
        .map(|i| Triplet::new(i, i, if i == 7 { -1.0 } else { 2.0 }))
        .collect();
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(30, 30, &t).unwrap();
    assert!(AmgCg::new(&a, None, 1e-10, Default::default()).is_none());
}
