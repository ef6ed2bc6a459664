//! `/geometric_stiffness` (the modal geometric stiffness of the unit inertial load cases):
//! written and read back bit for bit, cut to the leading modes, and each bad part rejected
//! naming the dataset — before writing, and on reading a damaged file.

use crate::body_support;

use body_support::{assert_write_rejected as rejected, synthetic_body, Rng};
use flexbody_io::body::{
    read_body, write_body, BodyFile, BodyReader, GeometricStiffnessData, GEOMETRIC_CASES,
};

fn with_geometric(seed: u64) -> BodyFile {
    let mut body = synthetic_body(seed);
    let m = body.modes.as_ref().unwrap().n_modes;
    let mut rng = Rng::new(seed);
    let matrices = (0..GEOMETRIC_CASES.len())
        .map(|_| {
            let mut a = vec![0.0; m * m];
            for i in 0..m {
                for j in i..m {
                    let x = rng.unit() - 0.5;
                    a[i * m + j] = x;
                    a[j * m + i] = x;
                }
            }
            a
        })
        .collect();
    body.geometric_stiffness = Some(GeometricStiffnessData {
        n_modes: m,
        matrices,
        support: "clamped: node set 'left'".into(),
        static_residual: 1e-14,
    });
    body
}

#[test]
fn geometric_stiffness_round_trips_and_is_cut_to_leading_modes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = with_geometric(80);
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(back.geometric_stiffness, body.geometric_stiffness);
    let r = BodyReader::open(&path).unwrap();
    assert!(r.has_geometric_stiffness());
    let g = body.geometric_stiffness.as_ref().unwrap();
    let m = g.n_modes;
    let lead = g.leading(2);
    assert_eq!(lead.matrices[3][2 + 1], g.matrices[3][m + 1]);
    assert_eq!(lead.matrices[3].len(), 4);
    let plain = dir.path().join("plain.h5");
    write_body(&plain, &synthetic_body(81)).unwrap();
    let r = BodyReader::open(&plain).unwrap();
    assert!(!r.has_geometric_stiffness() && r.geometric_stiffness().unwrap().is_none());
}

#[test]
fn bad_geometric_stiffness_is_rejected() {
    let base = with_geometric(82);
    let edit = |f: &dyn Fn(&mut GeometricStiffnessData)| {
        let mut body = base.clone();
        f(body.geometric_stiffness.as_mut().unwrap());
        body
    };
    let asym = edit(&|g| g.matrices[4][1] += 1.0);
    rejected(
        &asym,
        "/geometric_stiffness/matrices",
        "case ww_xz is not symmetric",
    );
    let nan = edit(&|g| g.matrices[0][0] = f64::NAN);
    rejected(&nan, "/geometric_stiffness/matrices", "NaN");
    let few = edit(&|g| {
        g.matrices.pop();
    });
    rejected(
        &few,
        "/geometric_stiffness/matrices",
        "one matrix per load case",
    );
    let wrong_m = edit(&|g| {
        g.n_modes -= 1;
        let m = g.n_modes;
        for a in &mut g.matrices {
            a.truncate(m * m);
        }
    });
    rejected(
        &wrong_m,
        "/geometric_stiffness/matrices",
        "/modes/basis has",
    );
    let empty = edit(&|g| g.support.clear());
    rejected(&empty, "/geometric_stiffness@support", "is empty");
}

#[test]
fn damaged_case_names_are_named_on_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &with_geometric(83)).unwrap();
    {
        let file = hdf5::File::open_rw(&path).unwrap();
        let g = file.group("geometric_stiffness").unwrap();
        g.unlink("cases").unwrap();
        let names: Vec<hdf5::types::VarLenUnicode> = (0..12)
            .map(|i| format!("case{i}").parse().unwrap())
            .collect();
        g.new_dataset_builder()
            .with_data(&names)
            .create("cases")
            .unwrap();
    }
    let err = BodyReader::open(&path)
        .unwrap()
        .geometric_stiffness()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/geometric_stiffness/cases") && err.contains("ww_xx"),
        "{err}"
    );
}
