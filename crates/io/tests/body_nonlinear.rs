//! `/nonlinear` (the element tables of the total-Lagrangian formulation): written and read back
//! bit for bit, absent when not written, and each bad part rejected naming the dataset.

use crate::body_support;

use body_support::{assert_write_rejected as rejected, synthetic_body};
use flexbody_io::body::{read_body, write_body, BodyFile, BodyReader, NonlinearElements};

/// Two made-up elements of 4 and 3 nodes on the synthetic body's first nodes, with 2 and 1
/// points.
fn with_tables(seed: u64) -> BodyFile {
    let mut body = synthetic_body(seed);
    let g = |x: f64| [x, -0.5 * x, 0.25 + x];
    body.nonlinear = Some(NonlinearElements {
        node_offsets: vec![0, 4, 7],
        connectivity: vec![0, 1, 2, 3, 1, 2, 4],
        point_offsets: vec![0, 2, 3],
        weights: vec![1e-3, 2e-3, 5e-4],
        gradients: (0..4 * 2 + 3).map(|i| g(i as f64 * 0.1 - 0.3)).collect(),
        lame: vec![[1.2e11, 8.1e10], [1.0e9, 2.0e9]],
        rule: "two test rules".into(),
    });
    body
}

#[test]
fn nonlinear_tables_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = with_tables(90);
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(back.nonlinear, body.nonlinear);
    let t = back.nonlinear.unwrap();
    assert_eq!(t.nodes(1), &[1, 2, 4]);
    assert_eq!(t.points(1), 2..3);
    assert_eq!(t.gradient_offsets(), vec![0, 8, 11]);
    assert!(BodyReader::open(&path).unwrap().has_nonlinear());
    let plain = dir.path().join("plain.h5");
    write_body(&plain, &synthetic_body(91)).unwrap();
    let r = BodyReader::open(&plain).unwrap();
    assert!(!r.has_nonlinear() && r.nonlinear().unwrap().is_none());
}

#[test]
fn bad_nonlinear_tables_are_rejected() {
    let base = with_tables(92);
    let edit = |f: &dyn Fn(&mut NonlinearElements)| {
        let mut body = base.clone();
        f(body.nonlinear.as_mut().unwrap());
        body
    };
    let n = base.mesh.node_count() as u32;
    rejected(
        &edit(&|t| t.connectivity[5] = n),
        "/nonlinear/connectivity",
        "is not below the",
    );
    rejected(
        &edit(&|t| t.node_offsets[2] = 8),
        "/nonlinear/node_offsets",
        "must run from 0 to 7",
    );
    rejected(
        &edit(&|t| t.point_offsets = vec![0, 0, 3]),
        "/nonlinear/point_offsets",
        "element 0 has no entries",
    );
    rejected(
        &edit(&|t| {
            t.gradients.pop();
        }),
        "/nonlinear/gradients",
        "points × nodes rows",
    );
    rejected(
        &edit(&|t| t.weights[1] = -1e-3),
        "/nonlinear/weights",
        "an inverted element",
    );
    rejected(
        &edit(&|t| t.gradients[3][1] = f64::NAN),
        "/nonlinear/gradients",
        "NaN",
    );
    rejected(
        &edit(&|t| t.lame[1] = [1e9, 0.0]),
        "/nonlinear/lame",
        "need μ > 0 and 3λ + 2μ > 0",
    );
}
