//! Issue 7 item 2: every structure check of external matrices refuses a bad matrix with its
//! message; good consistent and lumped masses pass (block_hex8, steel).

use crate::external_support as support;

use std::collections::BTreeMap;

use flexbody_io::abaqus::AbaqusMatrixEntry;
use flexbody_io::abaqus::InpModel;
use flexbody_io::matrix_market::CooMatrix;
use flexbody_reduce::assembly::expand_mass;
use flexbody_reduce::external::{
    import_abaqus, import_matrices, to_coo, CheckTolerances, DofMap, ExternalBody, ExternalError,
    MassKind,
};
use support::load;

struct Case {
    nodes: Vec<[f64; 3]>,
    mass: CooMatrix,
    stiffness: CooMatrix,
}

fn good() -> Case {
    let (mesh, fe) = load("block_hex8.msh");
    Case {
        nodes: mesh.nodes,
        mass: to_coo(&expand_mass(&fe.mass_scalar)),
        stiffness: to_coo(&fe.stiffness),
    }
}

fn import(c: &Case) -> Result<ExternalBody, ExternalError> {
    let n = c.nodes.len();
    import_matrices(
        &c.mass,
        &c.stiffness,
        c.nodes.clone(),
        BTreeMap::new(),
        &DofMap::interleaved(n),
        &CheckTolerances::default(),
    )
}

fn refused(c: &Case, needle: &str) -> ExternalError {
    let e = import(c)
        .err()
        .unwrap_or_else(|| panic!("accepted, expected an error containing '{needle}'"));
    let msg = e.to_string();
    println!("{msg}");
    assert!(msg.contains(needle), "message '{msg}' lacks '{needle}'");
    e
}

fn max_abs(a: &CooMatrix) -> f64 {
    a.entries.iter().fold(0.0, |m, e| m.max(e.2.abs()))
}

#[test]
fn good_consistent_body_passes_with_small_figures() {
    let body = import(&good()).expect("good body");
    assert_eq!(body.mass_kind, MassKind::Consistent);
    let c = body.checks;
    assert!(
        c.mass_asymmetry <= 1e-15 && c.stiffness_asymmetry <= 1e-14,
        "{c:?}"
    );
    assert!(
        c.kronecker_defect == 0.0 && c.rigid_residual < 1e-12,
        "{c:?}"
    );
}

#[test]
fn lumped_mass_is_accepted_and_recorded() {
    let mut c = good();
    let n3 = 3 * c.nodes.len();
    let mut row_sum = vec![0.0; n3];
    for &(i, _, v) in &c.mass.entries {
        row_sum[i] += v;
    }
    c.mass.entries = (0..n3).map(|i| (i, i, row_sum[i])).collect();
    let body = import(&c).expect("lumped body");
    assert_eq!(body.mass_kind, MassKind::Lumped);
    assert_eq!(body.mass_kind.name(), "lumped");
}

#[test]
fn non_square_matrix_is_refused() {
    let mut c = good();
    c.stiffness.ncols += 1;
    let e = refused(&c, "not square");
    assert!(matches!(
        e,
        ExternalError::NotSquare {
            what: "stiffness",
            ..
        }
    ));
}

#[test]
fn asymmetric_stiffness_is_refused_with_its_asymmetry() {
    let mut c = good();
    let scale = max_abs(&c.stiffness);
    let k = c
        .stiffness
        .entries
        .iter()
        .position(|e| e.0 > e.1)
        .expect("off-diagonal");
    c.stiffness.entries[k].2 += 1e-3 * scale;
    let e = refused(&c, "not symmetric");
    let ExternalError::Asymmetric { asymmetry, .. } = e else {
        panic!("{e:?}")
    };
    assert!((asymmetry - 1e-3).abs() < 1e-9, "asymmetry {asymmetry:e}");
}

#[test]
fn one_stored_triangle_in_a_general_file_gets_a_hint() {
    let mut c = good();
    c.stiffness.entries.retain(|e| e.0 >= e.1);
    refused(&c, "only one triangle");
}

#[test]
fn wrong_size_is_refused() {
    let mut c = good();
    c.nodes.pop();
    let e = refused(&c, "do not belong together");
    assert!(matches!(e, ExternalError::SizeMismatch { .. }));
}

#[test]
fn six_dofs_per_node_are_refused_as_rotational() {
    let c = good();
    let widen = |a: &CooMatrix| CooMatrix {
        nrows: 2 * a.nrows,
        ncols: 2 * a.ncols,
        entries: a
            .entries
            .iter()
            .map(|&(i, j, v)| (6 * (i / 3) + i % 3, 6 * (j / 3) + j % 3, v))
            .chain((0..a.nrows).map(|i| (6 * (i / 3) + 3 + i % 3, 6 * (i / 3) + 3 + i % 3, 1.0)))
            .collect(),
    };
    let c6 = Case {
        mass: widen(&c.mass),
        stiffness: widen(&c.stiffness),
        nodes: c.nodes.clone(),
    };
    let e = refused(&c6, "rotational DOFs (shell/beam elements): flexbody needs solid elements with 3 translational DOFs per node");
    assert!(matches!(e, ExternalError::RotationalDofs { .. }));
    // the Abaqus route sees rotational DOFs as DOF numbers 4..6
    let model = InpModel {
        node_labels: (1..=c.nodes.len() as i64).collect(),
        nodes: c.nodes.clone(),
        node_sets: BTreeMap::new(),
    };
    let entry = |d: u32| AbaqusMatrixEntry {
        row_node: 1,
        row_dof: d,
        col_node: 1,
        col_dof: d,
        value: 1.0,
    };
    let e = import_abaqus(
        &model,
        &[entry(1), entry(4)],
        &[entry(1)],
        &CheckTolerances::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("rotational DOFs (shell/beam elements)"),
        "{e}"
    );
}

#[test]
fn anisotropic_mass_is_not_kronecker_and_refused_for_invariant_formulations() {
    let mut c = good();
    // 1 % more mass in y at node 5 only
    let k = c
        .mass
        .entries
        .iter()
        .position(|e| e.0 == 16 && e.1 == 16)
        .expect("yy entry of node 5");
    c.mass.entries[k].2 *= 1.01;
    let e = refused(&c, "not M_s ⊗ I₃");
    let msg = e.to_string();
    assert!(msg.contains("ffrf") && msg.contains("gcms"), "{msg}");
    let ExternalError::NotKronecker { defect, .. } = e else {
        panic!()
    };
    assert!(defect > 1e-5 && defect < 1e-2, "defect {defect:e}");
}

#[test]
fn support_spring_in_stiffness_is_refused() {
    let mut c = good();
    let k00 = c
        .stiffness
        .entries
        .iter()
        .find(|e| e.0 == 0 && e.1 == 0)
        .expect("k00")
        .2;
    c.stiffness.entries.push((0, 0, k00));
    let e = refused(&c, "supports");
    let ExternalError::NotFreeFree { residual, .. } = e else {
        panic!()
    };
    assert!(residual > 1e-6, "residual {residual:e}");
}

#[test]
fn indefinite_consistent_mass_is_refused() {
    let mut c = good();
    // a large coupling between nodes 0 and 1 (all three components, so M̄ = M_s ⊗ I₃ of
    // docs/theory.md §1.2 still holds) makes the 2×2 principal minor negative while every diagonal
    // entry stays positive
    let m00 = c
        .mass
        .entries
        .iter()
        .find(|e| e.0 == 0 && e.1 == 0)
        .expect("m00")
        .2;
    for a in 0..3 {
        c.mass.entries.push((a, 3 + a, 10.0 * m00));
        c.mass.entries.push((3 + a, a, 10.0 * m00));
    }
    let e = refused(&c, "not positive definite");
    assert!(e.to_string().contains("Cholesky"), "{e}");
}

#[test]
fn lumped_mass_with_a_massless_node_is_refused() {
    let mut c = good();
    let n3 = 3 * c.nodes.len();
    let mut row_sum = vec![0.0; n3];
    for &(i, _, v) in &c.mass.entries {
        row_sum[i] += v;
    }
    c.mass.entries = (0..n3)
        .filter(|i| i / 3 != 7)
        .map(|i| (i, i, row_sum[i]))
        .collect();
    let e = refused(&c, "node 7 has diagonal mass 0");
    assert!(
        e.to_string()
            .contains("lumped mass matrix M_s is not positive definite"),
        "{e}"
    );
}

#[test]
fn bad_dof_maps_and_out_of_range_entries_are_refused() {
    let c = good();
    let n = c.nodes.len();
    let tol = CheckTolerances::default();
    let mut map = DofMap::interleaved(n);
    map.dofs[4] = map.dofs[3];
    let e = import_matrices(
        &c.mass,
        &c.stiffness,
        c.nodes.clone(),
        BTreeMap::new(),
        &map,
        &tol,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("node 1 component 0 appears twice"), "{e}");
    map.dofs.pop();
    let e = import_matrices(
        &c.mass,
        &c.stiffness,
        c.nodes.clone(),
        BTreeMap::new(),
        &map,
        &tol,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("DOF map has"), "{e}");
    let mut bad = c.stiffness.clone();
    bad.entries.push((3 * n, 0, 1.0));
    let e = import_matrices(
        &c.mass,
        &bad,
        c.nodes.clone(),
        BTreeMap::new(),
        &DofMap::interleaved(n),
        &tol,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("outside its"), "{e}");
}

#[test]
fn abaqus_matrix_with_an_unknown_node_label_is_refused() {
    let c = good();
    let model = InpModel {
        node_labels: (1..=c.nodes.len() as i64).collect(),
        nodes: c.nodes.clone(),
        node_sets: BTreeMap::from([("s".to_string(), vec![1, 1000])]),
    };
    let entry = |node: i64| AbaqusMatrixEntry {
        row_node: node,
        row_dof: 1,
        col_node: node,
        col_dof: 1,
        value: 1.0,
    };
    let e = import_abaqus(
        &model,
        &[entry(1000)],
        &[entry(1)],
        &CheckTolerances::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("refers to node label 1000"), "{e}");
    let e = import_abaqus(
        &model,
        &[entry(1)],
        &[entry(1)],
        &CheckTolerances::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("node set 's' lists node label 1000"),
        "{e}"
    );
}
