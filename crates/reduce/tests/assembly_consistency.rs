//! The direct-scatter parallel assembly against a naive triplet assembly, determinism across
//! thread counts, per-region materials, and M̄ = M_s ⊗ I₃.

use crate::element_support;

use element_support::{box_mesh, dense, norm, rigid_modes, spmv, KINDS};
use faer::sparse::{SparseColMat, Triplet};
use flexbody_io::{ElementKind, Mesh};
use flexbody_reduce::assembly::{assemble, expand_mass};
use flexbody_reduce::element::{element_matrices, family};
use flexbody_reduce::material::{Material, Materials};

/// Two disjoint parts in one mesh: a hex20 box (region "housing", aluminium) and a tet10 box
/// shifted in x (region "shaft", steel).
fn two_region_mesh() -> Mesh {
    let mut mesh = box_mesh(
        ElementKind::Hex20,
        [2, 2, 1],
        [0.2, 0.2, 0.1],
        0.15,
        3,
        None,
    );
    mesh.volumes[0].group = "housing".into();
    let other = box_mesh(
        ElementKind::Tet10,
        [2, 1, 1],
        [0.2, 0.1, 0.1],
        0.15,
        4,
        None,
    );
    let offset = mesh.nodes.len() as u32;
    mesh.nodes
        .extend(other.nodes.iter().map(|p| [p[0] + 1.0, p[1], p[2]]));
    mesh.node_tags = (1..=mesh.nodes.len() as i64).collect();
    let mut block = other.volumes[0].clone();
    block.group = "shaft".into();
    block.tags = block.tags.iter().map(|t| t + 1000).collect();
    block.connectivity = block.connectivity.iter().map(|i| i + offset).collect();
    mesh.volumes.push(block);
    mesh
}

fn materials() -> Materials {
    Materials::uniform(Material::preset("steel").unwrap())
        .with_region("housing", Material::preset("aluminium").unwrap())
}

/// Reference: every element matrix pushed as triplets, summed by faer.
fn naive(mesh: &Mesh, mats: &Materials) -> (SparseColMat<usize, f64>, SparseColMat<usize, f64>) {
    let n = mesh.node_count();
    let (mut mt, mut kt) = (Vec::new(), Vec::new());
    for block in &mesh.volumes {
        let fam = family(block.kind).unwrap();
        let k = fam.node_count();
        for e in 0..block.len() {
            let conn = block.element(e);
            let x: Vec<[f64; 3]> = conn.iter().map(|&i| mesh.nodes[i as usize]).collect();
            let em = element_matrices(fam, &x, mats.for_region(&block.group)).unwrap();
            for a in 0..k {
                for b in 0..k {
                    let (ga, gb) = (conn[a] as usize, conn[b] as usize);
                    mt.push(Triplet::new(ga, gb, em.mass[a * k + b]));
                    for i in 0..3 {
                        for j in 0..3 {
                            kt.push(Triplet::new(
                                3 * ga + i,
                                3 * gb + j,
                                em.stiffness[(3 * a + i) * 3 * k + 3 * b + j],
                            ));
                        }
                    }
                }
            }
        }
    }
    (
        SparseColMat::try_new_from_triplets(n, n, &mt).unwrap(),
        SparseColMat::try_new_from_triplets(3 * n, 3 * n, &kt).unwrap(),
    )
}

fn max_abs_diff(a: &SparseColMat<usize, f64>, b: &SparseColMat<usize, f64>) -> (f64, f64) {
    let (da, db) = (dense(a), dense(b));
    let mut d = 0.0f64;
    let mut m = 0.0f64;
    for j in 0..da.ncols() {
        for i in 0..da.nrows() {
            d = d.max((da[(i, j)] - db[(i, j)]).abs());
            m = m.max(db[(i, j)].abs());
        }
    }
    (d, m)
}

#[test]
fn direct_scatter_equals_triplet_assembly() {
    let mesh = two_region_mesh();
    let mats = materials();
    let fe = assemble(&mesh, &mats).unwrap();
    let (m_ref, k_ref) = naive(&mesh, &mats);
    let (dm, mm) = max_abs_diff(&fe.mass_scalar, &m_ref);
    let (dk, mk) = max_abs_diff(&fe.stiffness, &k_ref);
    println!(
        "vs triplets: max |ΔM|/max|M| = {:.1e}, max |ΔK|/max|K| = {:.1e}; {} colours",
        dm / mm,
        dk / mk,
        fe.colours
    );
    assert!(dm <= 1e-14 * mm && dk <= 1e-14 * mk);
    // same sparsity (no structural zeros beyond the node adjacency)
    assert_eq!(fe.mass_scalar.compute_nnz(), m_ref.compute_nnz());
    assert_eq!(fe.stiffness.compute_nnz(), k_ref.compute_nnz());

    let housing = fe.regions["housing"];
    let shaft = fe.regions["shaft"];
    let (vh, vs) = (0.2 * 0.2 * 0.1, 0.2 * 0.1 * 0.1);
    assert!((housing.volume - vh).abs() < 1e-15 && (shaft.volume - vs).abs() < 1e-15);
    assert!((housing.mass - 2700.0 * vh).abs() < 1e-12 * 2700.0 * vh);
    assert!((shaft.mass - 7850.0 * vs).abs() < 1e-12 * 7850.0 * vs);
    assert_eq!((housing.elements, shaft.elements), (4, 12));
    let total: f64 = fe.mass_scalar.val().iter().sum();
    assert!((total - fe.mass).abs() < 1e-13 * fe.mass);
}

#[test]
fn assembly_is_bitwise_independent_of_the_thread_count() {
    let mesh = box_mesh(ElementKind::Tet10, [4, 3, 3], [1.0, 0.5, 0.5], 0.2, 8, None);
    let mats = Materials::uniform(Material::preset("titanium").unwrap());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let a = one.install(|| assemble(&mesh, &mats).unwrap());
    let b = assemble(&mesh, &mats).unwrap();
    assert!(a.mass_scalar.val() == b.mass_scalar.val());
    assert!(a.stiffness.val() == b.stiffness.val());
    assert_eq!(a.volume.to_bits(), b.volume.to_bits());
}

#[test]
fn assembled_matrices_are_symmetric_and_annihilate_rigid_motions() {
    let mats = Materials::uniform(Material::preset("steel").unwrap());
    for kind in KINDS {
        let mesh = box_mesh(kind, [3, 2, 2], [0.3, 0.2, 0.2], 0.2, 2, None);
        let fe = assemble(&mesh, &mats).unwrap();
        let k = dense(&fe.stiffness);
        let m = dense(&fe.mass_scalar);
        let mut asym = 0.0f64;
        for j in 0..k.ncols() {
            for i in 0..k.nrows() {
                asym = asym.max((k[(i, j)] - k[(j, i)]).abs());
            }
        }
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                asym = asym.max((m[(i, j)] - m[(j, i)]).abs());
            }
        }
        let kmax = fe
            .stiffness
            .val()
            .iter()
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let worst = rigid_modes(&mesh.nodes)
            .iter()
            .map(|r| norm(&spmv(&fe.stiffness, r)) / (kmax * norm(r)))
            .fold(0.0f64, f64::max);
        println!("{kind:?}: asymmetry {asym}, rigid ‖K r‖/(max|K|‖r‖) = {worst:.1e}");
        assert!(asym == 0.0 && worst < 1e-13, "{kind:?}");
    }
}

#[test]
fn expanded_mass_is_scalar_mass_kron_identity() {
    let mesh = box_mesh(
        ElementKind::Wedge15,
        [2, 2, 1],
        [1.0, 1.0, 0.5],
        0.1,
        6,
        None,
    );
    let fe = assemble(
        &mesh,
        &Materials::uniform(Material::preset("steel").unwrap()),
    )
    .unwrap();
    let mbar = expand_mass(&fe.mass_scalar);
    let n = mesh.node_count();
    assert_eq!((mbar.nrows(), mbar.ncols()), (3 * n, 3 * n));
    assert_eq!(mbar.compute_nnz(), 3 * fe.mass_scalar.compute_nnz());
    let (ms, mb) = (dense(&fe.mass_scalar), dense(&mbar));
    for i in 0..3 * n {
        for j in 0..3 * n {
            let expect = if i % 3 == j % 3 {
                ms[(i / 3, j / 3)]
            } else {
                0.0
            };
            assert_eq!(mb[(i, j)], expect);
        }
    }
    // translations: uᵀ M̄ u = total mass
    let mut u = vec![0.0; 3 * n];
    for i in 0..n {
        u[3 * i + 1] = 1.0;
    }
    let mu: f64 = spmv(&mbar, &u).iter().zip(&u).map(|(a, b)| a * b).sum();
    assert!((mu - fe.mass).abs() < 1e-13 * fe.mass);
}
