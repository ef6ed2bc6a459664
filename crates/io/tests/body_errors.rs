//! Body files that are not what they claim, bodies that fail validation, and writes that fail:
//! each gives a clear error and never leaves a partial file under the output name.

use crate::body_support;

use std::path::Path;

use body_support::{synthetic_body, NODES};
use flexbody_io::body::{read_body, write_body, BodyError, BodyReader};
use hdf5::types::VarLenUnicode;

fn open_error(path: &Path) -> String {
    match BodyReader::open(path) {
        Ok(_) => panic!("{} opened as a body file", path.display()),
        Err(e) => e.to_string(),
    }
}

/// An HDF5 file whose root has the given string and integer attributes.
fn hdf5_with_attrs(path: &Path, strings: &[(&str, &str)], ints: &[(&str, i64)]) {
    let file = hdf5::File::create(path).unwrap();
    for (name, value) in strings {
        let v: VarLenUnicode = value.parse().unwrap();
        file.new_attr::<VarLenUnicode>()
            .shape(())
            .create(*name)
            .unwrap()
            .write_scalar(&v)
            .unwrap();
    }
    for (name, value) in ints {
        file.new_attr::<i64>()
            .shape(())
            .create(*name)
            .unwrap()
            .write_scalar(value)
            .unwrap();
    }
}

const GOOD_STRINGS: [(&str, &str); 3] = [
    ("format", "flexbody-body"),
    ("units", "SI"),
    ("dof_order", "interleaved xyz"),
];

#[test]
fn a_text_file_is_not_hdf5() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notes.h5");
    std::fs::write(&path, "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n").unwrap();
    let msg = open_error(&path);
    assert!(
        msg.contains("notes.h5") && msg.contains("is not an HDF5 file"),
        "{msg}"
    );
}

#[test]
fn a_missing_file_is_an_io_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("absent.h5");
    let err = BodyReader::open(&path).err().unwrap();
    assert!(matches!(err, BodyError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("absent.h5"), "{err}");
}

#[test]
fn an_hdf5_file_of_another_format_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("other.h5");
    hdf5_with_attrs(&path, &[("format", "other")], &[("version", 1)]);
    let msg = open_error(&path);
    assert!(
        msg.contains("other.h5") && msg.contains("not a flexbody body file"),
        "{msg}"
    );
    assert!(msg.contains("`format` is \"other\""), "{msg}");

    let bare = dir.path().join("bare.h5");
    hdf5_with_attrs(&bare, &[], &[]);
    let msg = open_error(&bare);
    assert!(msg.contains("`format` is missing"), "{msg}");
}

#[test]
fn a_newer_major_version_asks_for_an_upgrade() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("future.h5");
    hdf5_with_attrs(&path, &GOOD_STRINGS, &[("version", 2)]);
    let msg = open_error(&path);
    assert!(msg.contains("future.h5"), "{msg}");
    assert!(
        msg.contains("version 2 is newer than this flexbody reads (1): upgrade flexbody"),
        "{msg}"
    );

    let zero = dir.path().join("zero.h5");
    hdf5_with_attrs(&zero, &GOOD_STRINGS, &[("version", 0)]);
    let msg = open_error(&zero);
    assert!(
        msg.contains("`version` is 0, expected the integer 1"),
        "{msg}"
    );
}

#[test]
fn other_units_or_dof_order_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mm.h5");
    hdf5_with_attrs(
        &path,
        &[
            ("format", "flexbody-body"),
            ("units", "mm"),
            ("dof_order", "interleaved xyz"),
        ],
        &[("version", 1)],
    );
    let msg = open_error(&path);
    assert!(msg.contains("`units` is \"mm\", expected \"SI\""), "{msg}");

    let blocked = dir.path().join("blocked.h5");
    hdf5_with_attrs(
        &blocked,
        &[
            ("format", "flexbody-body"),
            ("units", "SI"),
            ("dof_order", "blocked"),
        ],
        &[("version", 1)],
    );
    let msg = open_error(&blocked);
    assert!(msg.contains("`dof_order` is \"blocked\""), "{msg}");
}

#[test]
fn a_missing_dataset_is_named_with_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(20)).unwrap();
    flexbody_io::h5file::open_rw(&path)
        .unwrap()
        .group("mesh")
        .unwrap()
        .unlink("node_tags")
        .unwrap();
    let err = read_body(&path).unwrap_err();
    assert!(matches!(err, BodyError::Missing { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("body.h5") && msg.contains("required /mesh/node_tags is missing"),
        "{msg}"
    );
    // Parts that do not need the missing dataset still load.
    let reader = BodyReader::open(&path).unwrap();
    assert!(reader.modes().unwrap().is_some());
    drop(reader);

    flexbody_io::h5file::open_rw(&path)
        .unwrap()
        .group("modes")
        .unwrap()
        .unlink("residuals")
        .unwrap();
    let msg = BodyReader::open(&path)
        .unwrap()
        .modes()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("required /modes/residuals is missing"),
        "{msg}"
    );
}

#[test]
fn a_dataset_of_the_wrong_shape_or_type_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(21)).unwrap();
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        let mesh = file.group("mesh").unwrap();
        mesh.unlink("node_tags").unwrap();
        mesh.new_dataset_builder()
            .with_data(&[0.5f64; NODES])
            .create("node_tags")
            .unwrap();
        let table = file.group("modes/table").unwrap();
        table.unlink("freq_hz").unwrap();
        table
            .new_dataset_builder()
            .with_data(&[1.0f64; 3])
            .create("freq_hz")
            .unwrap();
    }
    let msg = read_body(&path).unwrap_err().to_string();
    assert!(
        msg.contains("/mesh/node_tags: has type float64, expected Int"),
        "{msg}"
    );
    let msg = BodyReader::open(&path)
        .unwrap()
        .modes()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("/modes/table/freq_hz: length 3, expected 7"),
        "{msg}"
    );
}

#[test]
fn a_truncated_file_is_reported_as_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let size = write_body(&path, &synthetic_body(22)).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    for cut in [size as usize / 2, size as usize - 1] {
        let cut_path = dir.path().join(format!("cut-{cut}.h5"));
        std::fs::write(&cut_path, &bytes[..cut]).unwrap();
        let msg = open_error(&cut_path);
        assert!(msg.contains(&format!("cut-{cut}.h5")), "{msg}");
        assert!(msg.contains("damaged or truncated HDF5 file"), "{msg}");
        assert!(
            msg.contains("truncated file"),
            "HDF5's own diagnosis must be kept: {msg}"
        );
    }
    let stub = dir.path().join("stub.h5");
    std::fs::write(&stub, &bytes[..4]).unwrap();
    assert!(open_error(&stub).contains("is not an HDF5 file"));
}

#[test]
fn writing_into_a_missing_directory_fails_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-dir").join("body.h5");
    let err = write_body(&path, &synthetic_body(23)).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("directory") && msg.contains("no-such-dir does not exist"),
        "{msg}"
    );
    assert!(!path.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing may be left behind"
    );
}

#[test]
fn a_failed_rename_removes_the_temporary_file() {
    // The output name is taken by a directory: the body is written to the temporary file, the
    // rename fails, and the temporary file must be gone.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    std::fs::create_dir(&path).unwrap();
    std::fs::write(path.join("keep"), "x").unwrap();
    let msg = write_body(&path, &synthetic_body(24))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("cannot move the finished body file into place"),
        "{msg}"
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("body.h5")]);
    assert!(path.join("keep").exists());
}

/// Writes `body` (expected invalid) and checks the message names `dataset` and no file appears.
fn assert_rejected(body: &flexbody_io::body::BodyFile, dataset: &str, words: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let err = write_body(&path, body).unwrap_err();
    assert!(matches!(err, BodyError::Invalid { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{dataset}: ")),
        "expected {dataset} in: {msg}"
    );
    assert!(msg.contains(words), "expected {words:?} in: {msg}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file may be created"
    );
}

#[test]
fn non_finite_values_are_rejected_before_writing() {
    let mut body = synthetic_body(25);
    body.mesh.nodes[7][1] = f64::NAN;
    assert_rejected(&body, "/mesh/nodes", "node 7 has a non-finite coordinate");

    let mut body = synthetic_body(25);
    let modes = body.modes.as_mut().unwrap();
    let m = modes.n_modes;
    modes.basis[10 * m + 3] = f64::INFINITY;
    assert_rejected(&body, "/modes/basis", "DOF 10 of mode 3 is inf");

    let mut body = synthetic_body(25);
    body.fe.as_mut().unwrap().stiffness.data[4] = f64::NEG_INFINITY;
    assert_rejected(&body, "/fe/stiffness/data", "entry 4 is -inf");

    let mut body = synthetic_body(25);
    body.reduced.as_mut().unwrap().damping.as_mut().unwrap()[0] = f64::NAN;
    assert_rejected(&body, "/reduced/damping", "entry 0 is NaN");

    let mut body = synthetic_body(25);
    body.modes.as_mut().unwrap().eigenvalues[2] = f64::NAN;
    assert_rejected(&body, "/modes/eigenvalues", "entry 2 is NaN");
}

#[test]
fn an_existing_body_survives_a_rejected_write() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let good = synthetic_body(26);
    write_body(&path, &good).unwrap();
    let mut bad = synthetic_body(27);
    bad.mesh.nodes[0][0] = f64::NAN;
    assert!(write_body(&path, &bad).is_err());
    assert_eq!(read_body(&path).unwrap(), good);
}

#[test]
fn inconsistent_shapes_and_indices_are_rejected() {
    let mut body = synthetic_body(28);
    body.mesh
        .node_sets
        .get_mut("left")
        .unwrap()
        .push(NODES as u32);
    assert_rejected(
        &body,
        "/mesh/node_sets/left",
        &format!("node {NODES} but the mesh has {NODES} nodes"),
    );

    let mut body = synthetic_body(28);
    body.mesh.node_sets.insert("unsorted".into(), vec![3, 2]);
    assert_rejected(&body, "/mesh/node_sets/unsorted", "not sorted and unique");

    let mut body = synthetic_body(28);
    body.mesh.node_tags.pop();
    assert_rejected(
        &body,
        "/mesh/node_tags",
        &format!("has {} tags for {NODES} nodes", NODES - 1),
    );

    let mut body = synthetic_body(28);
    body.mesh.surface[3][2] = 1000;
    assert_rejected(&body, "/mesh/surface", "entry 11 is node 1000");

    let mut body = synthetic_body(28);
    body.mesh.elements[1].1.pop();
    assert_rejected(&body, "/mesh/elements/tet10", "not a multiple of 10");

    let mut body = synthetic_body(28);
    let modes = body.modes.as_mut().unwrap();
    modes.n_dofs -= 3;
    assert_rejected(
        &body,
        "/modes/basis",
        &format!("has {} rows but the mesh has {NODES} nodes", 3 * NODES - 3),
    );

    let mut body = synthetic_body(28);
    body.modes.as_mut().unwrap().table.pop();
    assert_rejected(
        &body,
        "/modes/table",
        "length 6, expected 7 (one row per mode)",
    );

    let mut body = synthetic_body(28);
    body.modes.as_mut().unwrap().table[6].interface = Some("top".into());
    assert_rejected(
        &body,
        "/modes/table/interface",
        "row 6: interface \"top\" is not a node set",
    );

    let mut body = synthetic_body(28);
    body.modes.as_mut().unwrap().fixed_node_set = Some("clamp".into());
    assert_rejected(&body, "/modes@fixed_node_set", "not clamped");

    let mut body = synthetic_body(28);
    body.reduced.as_mut().unwrap().m = 6;
    assert_rejected(
        &body,
        "/reduced/mass",
        "is 6×6 but /modes/basis has 7 modes",
    );

    let mut body = synthetic_body(28);
    let k = &mut body.fe.as_mut().unwrap().stiffness;
    k.indices.swap(0, 1);
    assert_rejected(
        &body,
        "/fe/stiffness/indices",
        "row 0: columns not strictly increasing",
    );

    let mut body = synthetic_body(28);
    let k = &mut body.fe.as_mut().unwrap().mass_scalar;
    *k.indptr.last_mut().unwrap() -= 1;
    assert_rejected(
        &body,
        "/fe/mass_scalar/indptr",
        "must start at 0 and end at nnz",
    );

    let mut body = synthetic_body(28);
    body.fe.as_mut().unwrap().stiffness.nrows = NODES;
    assert_rejected(
        &body,
        "/fe/stiffness",
        &format!(
            "shape {NODES}×{}, expected {}×{}",
            3 * NODES,
            3 * NODES,
            3 * NODES
        ),
    );

    let mut body = synthetic_body(28);
    body.materials[0].poisson_ratio = 0.5;
    assert_rejected(&body, "/material/aluminium@nu", "must lie in (-1, 0.5)");

    let mut body = synthetic_body(28);
    body.materials[1].region = "a/b".into();
    assert_rejected(&body, "/material/a/b", "not usable as an HDF5 name");

    let mut body = synthetic_body(28);
    body.materials[0].region = String::new();
    assert_rejected(&body, "/material/", "name is empty");

    let mut body = synthetic_body(28);
    body.meta.source_sha256 = "abc".into();
    assert_rejected(&body, "/@source_sha256", "not a SHA-256 digest");
}

/// `/modes/table/label` and `/modes/craig_bampton`: each inconsistency names its dataset.
#[test]
fn inconsistent_labels_and_craig_bampton_columns_are_rejected() {
    let mut body = synthetic_body(29);
    body.modes.as_mut().unwrap().table[2].label = None;
    assert_rejected(
        &body,
        "/modes/table/label",
        "6 of 7 rows have a label: label every row or none",
    );

    let mut body = synthetic_body(29);
    body.modes.as_mut().unwrap().table[1].label = Some(String::new());
    assert_rejected(&body, "/modes/table/label", "row 1: label is empty");

    let cb = |body: &mut flexbody_io::body::BodyFile| {
        body.modes
            .as_mut()
            .unwrap()
            .craig_bampton
            .as_mut()
            .unwrap()
            .clone()
    };
    let set = |body: &mut flexbody_io::body::BodyFile, c| {
        body.modes.as_mut().unwrap().craig_bampton = Some(c);
    };

    let mut body = synthetic_body(29);
    let mut c = cb(&mut body);
    c.participation[3] += 0.5;
    set(&mut body, c);
    assert_rejected(
        &body,
        "/modes/craig_bampton/participation",
        "column 3: shares must be ≥ 0 and sum to 1",
    );

    let mut body = synthetic_body(29);
    let mut c = cb(&mut body);
    c.raw.swap(0, 7);
    set(&mut body, c);
    assert_rejected(
        &body,
        "/modes/craig_bampton/raw_kind",
        "raw column 1: static modes must come before the fixed-interface modes",
    );

    let mut body = synthetic_body(29);
    let mut c = cb(&mut body);
    c.raw[2].interface = Some("hinge".into());
    set(&mut body, c);
    assert_rejected(
        &body,
        "/modes/craig_bampton/raw_interface",
        "raw column 2: \"hinge\" is not an interface or node set",
    );

    let mut body = synthetic_body(29);
    let mut c = cb(&mut body);
    c.fixed_interface_residuals.pop();
    set(&mut body, c);
    assert_rejected(
        &body,
        "/modes/craig_bampton/fixed_interface_residuals",
        "length 3, expected 4 (one per fixed-interface raw column)",
    );

    let mut body = synthetic_body(29);
    let mut c = cb(&mut body);
    c.coefficients[5] = f64::NAN;
    set(&mut body, c);
    assert_rejected(&body, "/modes/craig_bampton/coefficients", "entry 5 is NaN");

    let mut body = synthetic_body(29);
    body.modes.as_mut().unwrap().basis_kind = flexbody_io::body::BasisKind::FreeFree;
    assert_rejected(
        &body,
        "/modes/craig_bampton",
        "present but the basis is free-free, not craig-bampton",
    );
}

/// More `/modes/craig_bampton` inconsistencies before writing, and in a file on reading.
#[test]
fn craig_bampton_columns_of_the_wrong_kind_or_shape_are_named() {
    let edit = |f: &dyn Fn(&mut flexbody_io::body::CraigBamptonColumns)| {
        let mut body = synthetic_body(30);
        f(body.modes.as_mut().unwrap().craig_bampton.as_mut().unwrap());
        body
    };
    assert_rejected(
        &edit(&|c| c.raw[4].dof = Some(6)),
        "/modes/craig_bampton/raw_dof",
        "raw column 4: a static mode needs its interface coordinate 0…5",
    );
    assert_rejected(
        &edit(&|c| c.raw[8].kind = "attachment".into()),
        "/modes/craig_bampton/raw_kind",
        "raw column 8: kind \"attachment\" is not \"static\" or \"fixed-interface\"",
    );
    assert_rejected(
        &edit(&|c| c.raw[8].dof = Some(1)),
        "/modes/craig_bampton/raw_interface",
        "raw column 8: a fixed-interface mode has no interface or dof",
    );
    assert_rejected(
        &edit(&|c| c.raw[3].label.clear()),
        "/modes/craig_bampton/raw_label",
        "raw column 3: label is empty",
    );
    assert_rejected(
        &edit(&|c| c.frame_interface = Some("hub".into())),
        "/modes/craig_bampton@frame_interface",
        "\"hub\" is not an interface or node set",
    );

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(31)).unwrap();
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        let cb = file.group("modes/craig_bampton").unwrap();
        cb.unlink("participation").unwrap();
        cb.new_dataset_builder()
            .with_data(&ndarray::Array2::<f64>::zeros((10, 6)))
            .create("participation")
            .unwrap();
        cb.unlink("raw_dof").unwrap();
        cb.new_dataset_builder()
            .with_data(&[0i32; 4])
            .create("raw_dof")
            .unwrap();
    }
    let msg = BodyReader::open(&path)
        .unwrap()
        .modes()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("/modes/craig_bampton/raw_dof: length 4, expected 10 (one per raw column"),
        "{msg}"
    );
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        let cb = file.group("modes/craig_bampton").unwrap();
        cb.unlink("raw_dof").unwrap();
        let dofs: Vec<i32> = (0..10).map(|k| if k < 6 { k } else { -1 }).collect();
        cb.new_dataset_builder()
            .with_data(&dofs)
            .create("raw_dof")
            .unwrap();
    }
    let msg = BodyReader::open(&path)
        .unwrap()
        .modes()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("/modes/craig_bampton/participation: is 10×6, expected 10×7 (raw columns × stored columns)"),
        "{msg}"
    );
}

#[test]
fn an_unknown_factor_precision_is_refused_on_write_and_on_read() {
    let mut body = synthetic_body(22);
    body.modes.as_mut().unwrap().factor_precision = Some("half".to_string());
    assert_rejected(
        &body,
        "/modes@factor_precision",
        "expected double or single",
    );

    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(22)).unwrap();
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        let modes = file.group("modes").unwrap();
        modes.delete_attr("factor_precision").unwrap();
        modes
            .new_attr::<VarLenUnicode>()
            .create("factor_precision")
            .unwrap()
            .write_scalar(&"quad".parse::<VarLenUnicode>().unwrap())
            .unwrap();
    }
    let msg = BodyReader::open(&path)
        .unwrap()
        .modes()
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("/modes@factor_precision")
            && msg.contains("is \"quad\", expected double or single"),
        "{msg}"
    );
}
