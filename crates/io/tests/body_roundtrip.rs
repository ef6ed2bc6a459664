//! Body file round trips: everything written comes back bit for bit, optional groups are
//! absent when `None`, the reader loads parts selectively.

use crate::body_support;

use body_support::{assert_bitwise_eq, minimal_body, synthetic_body, MODES, NODES};
use flexbody_io::body::{read_body, write_body, BasisKind, BodyError, BodyReader};

#[test]
fn full_body_round_trips_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(1);
    let size = write_body(&path, &body).unwrap();
    assert_eq!(size, std::fs::metadata(&path).unwrap().len());
    let back = read_body(&path).unwrap();
    assert_bitwise_eq(&body, &back);
    assert_eq!(body, back);
    // Nothing but the body file is left in the directory (the temporary file was renamed).
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("body.h5")]);
}

#[test]
fn overwriting_replaces_the_previous_body() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(2)).unwrap();
    let second = synthetic_body(3);
    write_body(&path, &second).unwrap();
    assert_bitwise_eq(&second, &read_body(&path).unwrap());
}

#[test]
fn optional_groups_are_absent_when_none() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("minimal.h5");
    let body = minimal_body(4);
    write_body(&path, &body).unwrap();

    let file = flexbody_io::h5file::open_read(&path).unwrap();
    for group in [
        "fe",
        "modes",
        "reduced",
        "invariants",
        "interfaces",
        "stress",
    ] {
        assert!(!file.link_exists(group), "/{group} must not exist");
    }
    for group in ["mesh", "material"] {
        assert!(file.link_exists(group), "/{group} must exist");
    }
    drop(file);

    let reader = BodyReader::open(&path).unwrap();
    assert!(reader.fe().unwrap().is_none());
    assert!(reader.modes().unwrap().is_none());
    assert!(reader.reduced().unwrap().is_none());
    assert_eq!(reader.mode_count().unwrap(), None);
    assert_bitwise_eq(&body, &read_body(&path).unwrap());
}

#[test]
fn absent_damping_and_fixed_node_set_leave_no_trace() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nodamp.h5");
    let mut body = synthetic_body(5);
    body.reduced.as_mut().unwrap().damping = None;
    write_body(&path, &body).unwrap();
    let file = flexbody_io::h5file::open_read(&path).unwrap();
    assert!(!file.group("reduced").unwrap().link_exists("damping"));
    let names = file.group("modes").unwrap().attr_names().unwrap();
    assert!(!names.iter().any(|n| n == "fixed_node_set"), "{names:?}");
    drop(file);
    assert_bitwise_eq(&body, &read_body(&path).unwrap());
}

#[test]
fn clamped_basis_round_trips_with_its_node_set() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("clamped.h5");
    let mut body = synthetic_body(6);
    let modes = body.modes.as_mut().unwrap();
    modes.basis_kind = BasisKind::Clamped;
    modes.fixed_node_set = Some("clamp".into());
    modes.craig_bampton = None;
    for row in &mut modes.table {
        row.kind = "elastic".into();
        row.interface = None;
        row.dof = None;
    }
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(
        back.modes.as_ref().unwrap().fixed_node_set.as_deref(),
        Some("clamp")
    );
    assert_bitwise_eq(&body, &back);
}

#[test]
fn reader_loads_parts_selectively() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(7);
    write_body(&path, &body).unwrap();
    let reader = BodyReader::open(&path).unwrap();
    assert_eq!(reader.path(), path.as_path());
    assert_eq!(reader.node_count().unwrap(), NODES);
    assert_eq!(reader.mode_count().unwrap(), Some(MODES));
    assert_eq!(reader.meta().unwrap(), body.meta);
    assert_eq!(
        reader.node_set_names().unwrap(),
        vec!["clamp", "left", "right"]
    );
    assert_eq!(
        &reader.node_set("right").unwrap(),
        &body.mesh.node_sets["right"]
    );
    assert_eq!(reader.materials().unwrap(), body.materials);
    assert_eq!(reader.fe().unwrap(), body.fe);
    assert_eq!(reader.reduced().unwrap(), body.reduced);

    // The first k modes: the leading k columns of Ψ, and the first k table rows.
    let all = body.modes.as_ref().unwrap();
    let k = 3;
    let lead = reader.leading_modes(k).unwrap();
    assert_eq!((lead.n_dofs, lead.n_modes), (3 * NODES, k));
    for i in 0..lead.n_dofs {
        for j in 0..k {
            assert_eq!(
                lead.at(i, j).to_bits(),
                all.at(i, j).to_bits(),
                "Ψ[{i},{j}]"
            );
        }
    }
    assert_eq!(lead.eigenvalues, all.eigenvalues[..k]);
    assert_eq!(lead.table, all.table[..k]);
    // the Craig–Bampton coefficients and shares keep their first k columns
    let (cb, cb_all) = (
        lead.craig_bampton.as_ref().unwrap(),
        all.craig_bampton.as_ref().unwrap(),
    );
    assert_eq!(cb.raw, cb_all.raw);
    for r in 0..cb.raw_count() {
        for j in 0..k {
            assert_eq!(
                cb.coefficients[r * k + j],
                cb_all.coefficients[r * MODES + j]
            );
            assert_eq!(cb.share(r, j, k), cb_all.share(r, j, MODES));
        }
    }
    assert_eq!(reader.leading_modes(MODES).unwrap(), *all);
}

/// A body written without mode labels and without `/modes/craig_bampton` (as files made before
/// they existed) has neither in the file and reads back with `None` for both.
#[test]
fn files_without_labels_and_craig_bampton_columns_still_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.h5");
    let mut body = synthetic_body(9);
    let modes = body.modes.as_mut().unwrap();
    modes.craig_bampton = None;
    for row in &mut modes.table {
        row.label = None;
    }
    write_body(&path, &body).unwrap();
    let file = flexbody_io::h5file::open_read(&path).unwrap();
    let g = file.group("modes").unwrap();
    assert!(!g.link_exists("craig_bampton"));
    assert!(!g.group("table").unwrap().link_exists("label"));
    drop(file);
    let back = read_body(&path).unwrap();
    let modes = back.modes.as_ref().unwrap();
    assert!(modes.craig_bampton.is_none());
    assert!(modes.table.iter().all(|r| r.label.is_none()));
    assert_bitwise_eq(&body, &back);
}

#[test]
fn unknown_node_set_and_too_many_modes_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(8)).unwrap();
    let reader = BodyReader::open(&path).unwrap();
    let err = reader.node_set("middle").unwrap_err();
    assert!(matches!(err, BodyError::NoSuchNodeSet { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("\"middle\"") && msg.contains("clamp, left, right"),
        "{msg}"
    );
    assert!(msg.contains("body.h5"), "{msg}");

    let err = reader.leading_modes(MODES + 1).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{} modes requested", MODES + 1))
            && msg.contains(&format!("holds {MODES}")),
        "{msg}"
    );
}

#[test]
fn basis_is_chunked_and_typed_as_documented() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(9)).unwrap();
    let file = flexbody_io::h5file::open_read(&path).unwrap();
    let basis = file.dataset("modes/basis").unwrap();
    assert_eq!(basis.shape(), vec![3 * NODES, MODES]);
    assert_eq!(basis.chunk(), Some(vec![3 * NODES, MODES]));
    assert!(basis.dtype().unwrap().is::<f64>());
    assert!(file
        .dataset("mesh/surface")
        .unwrap()
        .dtype()
        .unwrap()
        .is::<u32>());
    assert!(file
        .dataset("mesh/node_tags")
        .unwrap()
        .dtype()
        .unwrap()
        .is::<i64>());
    assert!(file
        .dataset("fe/stiffness/indices")
        .unwrap()
        .dtype()
        .unwrap()
        .is::<u64>());
    assert!(file
        .dataset("modes/table/dof")
        .unwrap()
        .dtype()
        .unwrap()
        .is::<i32>());
    assert_eq!(
        file.attr("version").unwrap().read_scalar::<i64>().unwrap(),
        1
    );
}

#[test]
fn large_basis_uses_4096_row_chunks_and_slices_across_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("large.h5");
    let (n, m) = (1500, 6);
    let mut body = body_support::synthetic_body_sized(10, n, m);
    body.fe = None;
    write_body(&path, &body).unwrap();
    let file = flexbody_io::h5file::open_read(&path).unwrap();
    assert_eq!(
        file.dataset("modes/basis").unwrap().chunk(),
        Some(vec![4096, m])
    );
    drop(file);
    let reader = BodyReader::open(&path).unwrap();
    let lead = reader.leading_modes(2).unwrap();
    let all = body.modes.as_ref().unwrap();
    for i in [0, 4095, 4096, 3 * n - 1] {
        for j in 0..2 {
            assert_eq!(
                lead.at(i, j).to_bits(),
                all.at(i, j).to_bits(),
                "Ψ[{i},{j}]"
            );
        }
    }
    assert_bitwise_eq(&body, &read_body(&path).unwrap());
}
