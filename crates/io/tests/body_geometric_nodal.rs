//! `/geometric_stiffness_nodal` (the full-order geometric stiffness of the unit inertial load
//! cases, for ffrf-full): written and read back bit for bit, and each bad part rejected naming
//! the dataset.

use crate::body_support;

use body_support::{assert_write_rejected as rejected, synthetic_body, Rng};
use flexbody_io::body::{
    read_body, write_body, BodyFile, BodyReader, Csr, NodalGeometricStiffness, GEOMETRIC_CASES,
};

/// A symmetric n × n CSR matrix with a tridiagonal pattern and random values.
fn symmetric(rng: &mut Rng, n: usize) -> Csr {
    let mut dense = vec![0.0; n * n];
    for i in 0..n {
        for j in i..(i + 2).min(n) {
            let x = rng.unit() - 0.5;
            dense[i * n + j] = x;
            dense[j * n + i] = x;
        }
    }
    let (mut indptr, mut indices, mut data) = (vec![0], Vec::new(), Vec::new());
    for i in 0..n {
        for j in i.saturating_sub(1)..(i + 2).min(n) {
            indices.push(j);
            data.push(dense[i * n + j]);
        }
        indptr.push(indices.len());
    }
    Csr {
        nrows: n,
        ncols: n,
        indptr,
        indices,
        data,
    }
}

fn with_nodal(seed: u64) -> BodyFile {
    let mut body = synthetic_body(seed);
    let n = body.mesh.node_count();
    let mut rng = Rng::new(seed);
    body.geometric_stiffness_nodal = Some(NodalGeometricStiffness {
        matrices: (0..GEOMETRIC_CASES.len())
            .map(|_| symmetric(&mut rng, n))
            .collect(),
        support: "clamped: node set 'left'".into(),
        static_residual: 1e-14,
    });
    body
}

#[test]
fn nodal_geometric_stiffness_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = with_nodal(90);
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(
        back.geometric_stiffness_nodal,
        body.geometric_stiffness_nodal
    );
    assert!(BodyReader::open(&path)
        .unwrap()
        .has_nodal_geometric_stiffness());
    let plain = dir.path().join("plain.h5");
    write_body(&plain, &synthetic_body(91)).unwrap();
    let r = BodyReader::open(&plain).unwrap();
    assert!(!r.has_nodal_geometric_stiffness() && r.nodal_geometric_stiffness().unwrap().is_none());
}

#[test]
fn bad_nodal_geometric_stiffness_is_rejected() {
    let base = with_nodal(92);
    let edit = |f: &dyn Fn(&mut NodalGeometricStiffness)| {
        let mut body = base.clone();
        f(body.geometric_stiffness_nodal.as_mut().unwrap());
        body
    };
    rejected(
        &edit(&|g| g.matrices[4].data[1] += 1.0),
        "/geometric_stiffness_nodal/ww_xz",
        "is not symmetric",
    );
    rejected(
        &edit(&|g| g.matrices[0].data[0] = f64::NAN),
        "/geometric_stiffness_nodal/ww_xx/data",
        "NaN",
    );
    rejected(
        &edit(&|g| {
            g.matrices.pop();
        }),
        "/geometric_stiffness_nodal",
        "one matrix per load case",
    );
    rejected(
        &edit(&|g| g.matrices[2].nrows += 1),
        "/geometric_stiffness_nodal/ww_zz",
        "expected",
    );
    rejected(
        &edit(&|g| g.support.clear()),
        "/geometric_stiffness_nodal@support",
        "is empty",
    );
}
