//! `/stress_recovery` (the nodal stress- and strain-recovery operators): written and read back
//! bit for bit, rows of some nodes picked in order, and each bad operator rejected naming the
//! dataset — before writing, and on reading a damaged file.

use crate::body_support;

use body_support::{assert_write_rejected as rejected, random_csr, synthetic_body, Rng, NODES};
use flexbody_io::body::{node_rows, read_body, write_body, BodyReader, StressRecovery};
use hdf5::types::VarLenUnicode;

fn with_recovery(seed: u64) -> flexbody_io::body::BodyFile {
    let mut body = synthetic_body(seed);
    let mut rng = Rng::new(seed);
    body.stress_recovery = Some(StressRecovery {
        stress: random_csr(&mut rng, 6 * NODES, 3 * NODES, 5),
        strain: random_csr(&mut rng, 6 * NODES, 3 * NODES, 4),
        averaging: "volume-weighted".into(),
    });
    body
}

#[test]
fn recovery_operators_round_trip_and_rows_are_picked_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = with_recovery(70);
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(back.stress_recovery, body.stress_recovery);
    let r = BodyReader::open(&path).unwrap();
    assert!(r.has_stress_recovery());
    let rec = body.stress_recovery.as_ref().unwrap();
    let rows = r.stress_recovery_rows(&[3, 1]).unwrap().unwrap();
    assert_eq!(rows.stress, node_rows(&rec.stress, &[3, 1]));
    assert_eq!(rows.strain.nrows, 12);
    // row 6 of the pick is row 6·1 + 0 of the operator
    let (a, b) = (rec.stress.indptr[6], rec.stress.indptr[7]);
    let (c, d) = (rows.stress.indptr[6], rows.stress.indptr[7]);
    assert_eq!(rows.stress.data[c..d], rec.stress.data[a..b]);
    let err = r.stress_recovery_rows(&[NODES]).unwrap_err().to_string();
    assert!(
        err.contains("/stress_recovery/stress")
            && err.contains(&format!(
                "has no node {NODES}: node indices are 0 … {}",
                NODES - 1
            )),
        "{err}"
    );
    // a file without the part
    let plain = dir.path().join("plain.h5");
    write_body(&plain, &synthetic_body(71)).unwrap();
    let r = BodyReader::open(&plain).unwrap();
    assert!(!r.has_stress_recovery() && r.stress_recovery_rows(&[0]).unwrap().is_none());
}

#[test]
fn bad_recovery_operators_are_rejected() {
    let base = with_recovery(72);
    let edit = |f: &dyn Fn(&mut StressRecovery)| {
        let mut body = base.clone();
        f(body.stress_recovery.as_mut().unwrap());
        body
    };
    let short = edit(&|r| {
        r.stress.nrows -= 6;
        r.stress.indptr.truncate(r.stress.nrows + 1);
    });
    rejected(
        &short,
        "/stress_recovery/stress",
        &format!("expected {}×{}", 6 * NODES, 3 * NODES),
    );
    let nan = edit(&|r| r.strain.data[0] = f64::NAN);
    rejected(&nan, "/stress_recovery/strain/data", "NaN");
    let empty = edit(&|r| r.averaging.clear());
    rejected(&empty, "/stress_recovery@averaging", "is empty");
}

#[test]
fn a_damaged_recovery_attribute_is_named_on_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &with_recovery(73)).unwrap();
    {
        let file = hdf5::File::open_rw(&path).unwrap();
        let g = file.group("stress_recovery").unwrap();
        g.delete_attr("strain_components").unwrap();
        let v: VarLenUnicode = "xx yy zz xy yz xz".parse().unwrap();
        g.new_attr::<VarLenUnicode>()
            .create("strain_components")
            .unwrap()
            .write_scalar(&v)
            .unwrap();
    }
    let err = BodyReader::open(&path)
        .unwrap()
        .stress_recovery()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/stress_recovery@strain_components") && err.contains("engineering shear"),
        "{err}"
    );
}
