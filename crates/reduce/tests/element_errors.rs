//! Bad elements and bad materials give errors that name the element and say what to do.

use crate::element_support;

use element_support::{box_mesh, distorted_element, single_element_mesh};
use flexbody_io::{ElementBlock, ElementKind};
use flexbody_reduce::assembly::{assemble, AssemblyError};
use flexbody_reduce::element::JacobianProblem;
use flexbody_reduce::material::{Material, MaterialError, Materials};

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").unwrap())
}

#[test]
fn inverted_elements_are_named_by_tag_and_region() {
    // mirror the node order: tet swap 1↔2 (and edges accordingly for tet10), hex swap the
    // top and bottom faces, wedge swap the two triangles
    let cases: [(ElementKind, Vec<usize>); 4] = [
        (ElementKind::Tet4, vec![0, 2, 1, 3]),
        (ElementKind::Tet10, vec![0, 2, 1, 3, 6, 5, 4, 7, 9, 8]),
        (ElementKind::Hex8, vec![4, 5, 6, 7, 0, 1, 2, 3]),
        (ElementKind::Wedge6, vec![3, 4, 5, 0, 1, 2]),
    ];
    for (kind, perm) in cases {
        let x = distorted_element(kind, 3, 0.1, 0.0);
        let mirrored: Vec<[f64; 3]> = perm.iter().map(|&i| x[i]).collect();
        let mesh = single_element_mesh(kind, mirrored, "crank arm", 4711);
        let err = assemble(&mesh, &steel()).unwrap_err();
        let text = err.to_string();
        println!("{kind:?}: {text}");
        match &err {
            AssemblyError::BadElement {
                tag,
                region,
                source,
                others,
                ..
            } => {
                assert_eq!(*tag, 4711);
                assert_eq!(region, "crank arm");
                assert_eq!(source.problem, JacobianProblem::Inverted);
                assert_eq!(*others, 0);
            }
            e => panic!("{kind:?}: unexpected {e:?}"),
        }
        assert!(text.contains("4711") && text.contains("crank arm") && text.contains("inverted"));
        assert!(text.contains("fix its node order or re-mesh"));
    }
}

#[test]
fn one_inverted_element_in_a_mesh_is_found() {
    let mut mesh = box_mesh(ElementKind::Hex8, [3, 2, 2], [3.0, 2.0, 2.0], 0.1, 1, None);
    let block = &mut mesh.volumes[0];
    block.tags = (0..block.len() as i64).map(|e| 100 + e).collect();
    // mirror element 5 (tag 105) and element 9 (tag 109)
    for e in [5usize, 9] {
        let c = &mut block.connectivity[8 * e..8 * e + 8];
        let (lo, hi) = c.split_at_mut(4);
        lo.swap_with_slice(hi);
    }
    match assemble(&mesh, &steel()).unwrap_err() {
        AssemblyError::BadElement {
            tag,
            others,
            region,
            ..
        } => {
            assert_eq!((tag, others, region.as_str()), (105, 1, "solid"));
        }
        e => panic!("unexpected {e:?}"),
    }
}

#[test]
fn degenerate_element_is_reported() {
    let mut x = distorted_element(ElementKind::Tet4, 2, 0.0, 0.0);
    x[3] = [
        (x[0][0] + x[1][0] + x[2][0]) / 3.0,
        (x[0][1] + x[1][1] + x[2][1]) / 3.0,
        (x[0][2] + x[1][2] + x[2][2]) / 3.0,
    ]; // flat tet
    let mesh = single_element_mesh(ElementKind::Tet4, x, "flat", 7);
    let err = assemble(&mesh, &steel()).unwrap_err();
    println!("{err}");
    match &err {
        AssemblyError::BadElement { tag, source, .. } => {
            assert_eq!(*tag, 7);
            assert_eq!(source.problem, JacobianProblem::Degenerate);
        }
        e => panic!("unexpected {e:?}"),
    }
    assert!(err.to_string().contains("degenerate"));
}

#[test]
fn connectivity_errors() {
    let x = distorted_element(ElementKind::Tet4, 2, 0.0, 0.0);
    let mut mesh = single_element_mesh(ElementKind::Tet4, x.clone(), "r", 3);
    mesh.volumes[0].connectivity = vec![0, 1, 1, 3];
    let err = assemble(&mesh, &steel()).unwrap_err();
    assert!(
        matches!(
            err,
            AssemblyError::RepeatedNode {
                tag: 3,
                node_tag: 2,
                ..
            }
        ),
        "{err:?}"
    );

    mesh.volumes[0].connectivity = vec![0, 1, 2, 9];
    let err = assemble(&mesh, &steel()).unwrap_err();
    assert!(
        matches!(
            err,
            AssemblyError::NodeOutOfRange {
                tag: 3,
                index: 9,
                ..
            }
        ),
        "{err:?}"
    );

    let mut mesh = single_element_mesh(ElementKind::Tet4, x, "r", 3);
    mesh.nodes.push([5.0, 5.0, 5.0]);
    mesh.node_tags.push(77);
    let err = assemble(&mesh, &steel()).unwrap_err();
    println!("{err}");
    assert!(
        matches!(
            err,
            AssemblyError::OrphanNode {
                node_tag: 77,
                others: 0
            }
        ),
        "{err:?}"
    );

    let mut mesh = single_element_mesh(ElementKind::Tet4, vec![[0.0; 3]; 3], "r", 3);
    mesh.volumes[0] = ElementBlock {
        kind: ElementKind::Tri3,
        group: "skin".into(),
        tags: vec![1],
        connectivity: vec![0, 1, 2],
    };
    let err = assemble(&mesh, &steel()).unwrap_err();
    assert!(
        matches!(err, AssemblyError::UnsupportedKind { kind: "tri3", .. }),
        "{err:?}"
    );

    let mut mesh = single_element_mesh(ElementKind::Tet4, vec![[0.0; 3]; 4], "r", 3);
    mesh.volumes.clear();
    assert_eq!(
        assemble(&mesh, &steel()).unwrap_err(),
        AssemblyError::NoVolumeElements
    );
}

#[test]
fn material_presets_and_validation() {
    let s = Material::preset("steel").unwrap();
    assert_eq!(
        (s.youngs_modulus, s.poisson_ratio, s.density),
        (2.1e11, 0.3, 7850.0)
    );
    let a = Material::preset("Aluminium").unwrap();
    assert_eq!(
        (a.youngs_modulus, a.poisson_ratio, a.density),
        (7.0e10, 0.33, 2700.0)
    );
    let t = Material::preset("titanium").unwrap();
    assert_eq!(
        (t.youngs_modulus, t.poisson_ratio, t.density),
        (1.1e11, 0.34, 4430.0)
    );
    let err = Material::preset("unobtainium").unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MaterialError::UnknownPreset { .. }));
    assert!(text.contains("steel, aluminium, titanium"), "{text}");

    // Lamé parameters of steel: λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν))
    assert!((s.lame_lambda() - 2.1e11 * 0.3 / (1.3 * 0.4)).abs() < 1.0);
    assert!((s.lame_mu() - 2.1e11 / 2.6).abs() < 1.0);

    for (bad, what) in [
        (
            Material {
                youngs_modulus: -1.0,
                ..s
            },
            "E",
        ),
        (
            Material {
                poisson_ratio: 0.5,
                ..s
            },
            "nu",
        ),
        (
            Material {
                poisson_ratio: -1.0,
                ..s
            },
            "nu",
        ),
        (Material { density: 0.0, ..s }, "rho"),
        (
            Material {
                density: f64::NAN,
                ..s
            },
            "rho",
        ),
        (
            Material {
                youngs_modulus: f64::INFINITY,
                ..s
            },
            "E",
        ),
    ] {
        match bad.validate().unwrap_err() {
            MaterialError::OutOfRange { parameter, .. } => assert_eq!(parameter, what),
            e => panic!("{e:?}"),
        }
    }
    assert!(s.validate().is_ok());
}

#[test]
fn material_map_errors_name_the_region() {
    let mesh = box_mesh(ElementKind::Tet4, [1, 1, 1], [1.0, 1.0, 1.0], 0.0, 1, None);
    let steel = Material::preset("steel").unwrap();
    let m = Materials::uniform(steel).with_region("soild", steel);
    let err = assemble(&mesh, &m).unwrap_err();
    println!("{err}");
    assert!(
        matches!(&err, AssemblyError::UnknownRegion { region, known } if region == "soild" && known == "solid")
    );

    let bad = Material {
        poisson_ratio: 0.7,
        ..steel
    };
    let m = Materials::uniform(steel).with_region("solid", bad);
    let err = assemble(&mesh, &m).unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("region 'solid'") && err.to_string().contains("nu = 0.7"));
}
