//! The optional parts `uses`, `/interfaces`, `/invariants/ffrf`, `/invariants/gcms`, `/stress`:
//! each round-trips bit for bit alone and together, loads on its own, is absent when empty, and
//! files without them (as written before they existed) still read. Storage per group.

use crate::body_support;

use body_support::{assert_bitwise_eq, minimal_body, synthetic_body, MODES, NODES};
use flexbody_io::body::{group_sizes, read_body, write_body, BodyError, BodyReader};

#[test]
fn each_part_round_trips_alone() {
    let full = synthetic_body(50);
    let dir = tempfile::tempdir().unwrap();
    let mut variants = Vec::new();
    let mut b = minimal_body(50);
    b.meta.uses = vec!["acf".into()];
    variants.push(("uses", b, vec![]));
    let mut b = minimal_body(50);
    b.interfaces = full.interfaces.clone();
    variants.push(("interfaces", b, vec!["interfaces"]));
    let mut b = minimal_body(50);
    b.ffrf_invariants = full.ffrf_invariants.clone();
    variants.push(("ffrf", b, vec!["invariants/ffrf"]));
    let mut b = minimal_body(50);
    b.gcms = full.gcms.clone();
    variants.push(("gcms", b, vec!["invariants/gcms"]));
    let mut b = minimal_body(50);
    b.stress = full.stress.clone();
    variants.push(("stress", b, vec!["stress"]));
    for (label, body, present) in variants {
        let path = dir.path().join(format!("{label}.h5"));
        write_body(&path, &body).unwrap();
        {
            let file = flexbody_io::h5file::open_read(&path).unwrap();
            for group in ["interfaces", "invariants/ffrf", "invariants/gcms", "stress"] {
                let top = group.split('/').next().unwrap();
                let exists = file.link_exists(top) && file.link_exists(group);
                assert_eq!(exists, present.contains(&group), "{label}: /{group}");
            }
            let has_uses = file.attr_names().unwrap().iter().any(|a| a == "uses");
            assert_eq!(has_uses, label == "uses", "{label}: /@uses");
        }
        let back = read_body(&path).unwrap();
        assert_bitwise_eq(&body, &back);
        assert_eq!(body, back, "{label}");
    }
}

#[test]
fn reader_loads_each_part_on_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(51);
    write_body(&path, &body).unwrap();
    let reader = BodyReader::open(&path).unwrap();
    assert_eq!(reader.uses().unwrap(), vec!["ffrf", "gcms", "full"]);
    assert_eq!(reader.meta().unwrap().uses, body.meta.uses);
    assert_eq!(reader.interface_names().unwrap(), vec!["left", "right"]);
    assert_eq!(reader.interface("right").unwrap(), body.interfaces[1]);
    assert_eq!(reader.interfaces().unwrap(), body.interfaces);
    assert_eq!(reader.ffrf_invariants().unwrap(), body.ffrf_invariants);
    assert_eq!(reader.gcms().unwrap(), body.gcms);
    let stress = reader.stress().unwrap().unwrap();
    assert_eq!((stress.n_nodes, stress.n_modes), (NODES, MODES));
    assert_eq!(Some(&stress), body.stress.as_ref());

    // A part loads even when another part of the file is broken.
    drop(reader);
    flexbody_io::h5file::open_rw(&path)
        .unwrap()
        .group("invariants/gcms")
        .unwrap()
        .unlink("gravity")
        .unwrap();
    let reader = BodyReader::open(&path).unwrap();
    assert_eq!(reader.ffrf_invariants().unwrap(), body.ffrf_invariants);
    assert_eq!(reader.stress().unwrap(), body.stress);
    assert_eq!(reader.interfaces().unwrap(), body.interfaces);
    let msg = reader.gcms().unwrap_err().to_string();
    assert!(
        msg.contains("body.h5") && msg.contains("required /invariants/gcms/gravity is missing"),
        "{msg}"
    );
}

#[test]
fn interfaces_come_back_sorted_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let mut body = synthetic_body(52);
    body.interfaces.reverse();
    assert_eq!(body.interfaces[0].name, "right");
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    body.interfaces.reverse();
    assert_bitwise_eq(&body, &back);
}

#[test]
fn an_unknown_interface_is_explained_with_the_available_ones() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    write_body(&path, &synthetic_body(53)).unwrap();
    let reader = BodyReader::open(&path).unwrap();
    for name in ["middle", "", "left/nodes"] {
        let err = reader.interface(name).unwrap_err();
        assert!(matches!(err, BodyError::NoSuchInterface { .. }), "{err:?}");
        let msg = err.to_string();
        assert!(
            msg.contains("body.h5")
                && msg.contains(&format!("no interface named {name:?}"))
                && msg.contains("available: left, right"),
            "{msg}"
        );
        assert!(!msg.contains("did you mean"), "{msg}");
    }
    // a misspelt one names the closest
    let msg = reader.interface("lefft").unwrap_err().to_string();
    assert!(
        msg.contains(
            "no interface named \"lefft\" (did you mean \"left\"?); available: left, right"
        ),
        "{msg}"
    );
    let bare = dir.path().join("bare.h5");
    write_body(&bare, &minimal_body(53)).unwrap();
    let reader = BodyReader::open(&bare).unwrap();
    assert!(reader.interfaces().unwrap().is_empty());
    assert!(reader.interface_names().unwrap().is_empty());
    let msg = reader.interface("left").unwrap_err().to_string();
    assert!(msg.contains("available: (none)"), "{msg}");
    assert!(reader.uses().unwrap().is_empty());
    assert!(reader.ffrf_invariants().unwrap().is_none());
    assert!(reader.gcms().unwrap().is_none());
    assert!(reader.stress().unwrap().is_none());
}

#[test]
fn files_without_the_new_parts_still_read() {
    // A v1 file as written before these parts existed: remove them from a full file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.h5");
    let mut body = synthetic_body(54);
    write_body(&path, &body).unwrap();
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        for group in ["interfaces", "invariants", "stress"] {
            file.unlink(group).unwrap();
        }
        file.delete_attr("uses").unwrap();
    }
    let back = read_body(&path).unwrap();
    body.meta.uses.clear();
    body.interfaces.clear();
    body.ffrf_invariants = None;
    body.ffrf_lumped = None;
    body.gcms = None;
    body.stress = None;
    assert_bitwise_eq(&body, &back);
    assert!(back.modes.is_some() && back.fe.is_some());

    // An /invariants group with only one of its parts.
    let path = dir.path().join("ffrf-only.h5");
    let mut body = synthetic_body(55);
    body.gcms = None;
    body.ffrf_lumped = None;
    write_body(&path, &body).unwrap();
    assert_bitwise_eq(&body, &read_body(&path).unwrap());
}

#[test]
fn mode_table_may_name_an_interface_that_is_not_a_node_set() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let mut body = synthetic_body(56);
    let mut iface = body.interfaces[0].clone();
    iface.name = "flange".into();
    body.interfaces.insert(0, iface);
    body.modes.as_mut().unwrap().table[6].interface = Some("flange".into());
    write_body(&path, &body).unwrap();
    let back = read_body(&path).unwrap();
    assert_eq!(
        back.modes.unwrap().table[6].interface.as_deref(),
        Some("flange")
    );
}

/// Bytes of `len` values of `size` bytes.
fn bytes(len: usize, size: usize) -> u64 {
    (len * size) as u64
}

#[test]
fn group_sizes_states_the_storage_of_each_part() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(57);
    let file_size = write_body(&path, &body).unwrap();
    let sizes = group_sizes(&path).unwrap();
    let names: Vec<&str> = sizes.iter().map(|(g, _)| g.as_str()).collect();
    assert_eq!(
        names,
        [
            "/mesh",
            "/material",
            "/fe",
            "/modes",
            "/reduced",
            "/interfaces",
            "/invariants/ffrf",
            "/invariants/ffrf_lumped",
            "/invariants/gcms",
            "/stress"
        ]
    );
    let size = |g: &str| sizes.iter().find(|(n, _)| n == g).unwrap().1;
    let (n, m) = (NODES, MODES);

    let mesh = &body.mesh;
    let conn: usize = mesh.elements.iter().map(|(_, c)| c.len()).sum();
    let sets: usize = mesh.node_sets.values().map(Vec::len).sum();
    let expected_mesh = bytes(3 * n, 8)
        + bytes(n, 8)
        + bytes(3 * mesh.surface.len(), 4)
        + bytes(conn, 4)
        + bytes(sets, 4);
    assert_eq!(size("/mesh"), expected_mesh);
    assert_eq!(size("/material"), 0, "materials are attributes only");
    let fe = body.fe.as_ref().unwrap();
    let csr =
        |c: &flexbody_io::body::Csr| bytes(c.indptr.len() + c.indices.len() + c.data.len(), 8);
    assert_eq!(size("/fe"), csr(&fe.mass_scalar) + csr(&fe.stiffness));
    assert_eq!(size("/reduced"), bytes(3 * m * m, 8));
    let iface: u64 = body
        .interfaces
        .iter()
        .map(|i| bytes(i.nodes.len(), 4) + bytes(i.weights.len(), 8))
        .sum();
    assert_eq!(size("/interfaces"), iface);
    assert_eq!(
        size("/invariants/ffrf"),
        bytes(1 + 3 + 9 + 9 + 3 * m + 9 * m + 9 * m * m, 8)
    );
    assert_eq!(
        size("/invariants/ffrf_lumped"),
        bytes(1 + 3 + 9 + 9 + 3 * m + 9 * m + 9 * m * m + n, 8)
    );
    let gcms = body.gcms.as_ref().unwrap();
    let s = gcms.n_fields;
    let numeric = bytes(n * s + s * s + 9 * s * s + s, 8);
    // Plus one variable-length string reference per field name (a few bytes each).
    let gcms_size = size("/invariants/gcms");
    assert!(
        gcms_size > numeric && gcms_size <= numeric + bytes(s, 32),
        "{gcms_size} vs {numeric} numeric bytes"
    );
    assert_eq!(size("/stress"), bytes(n * 6 * m, 8));
    // The basis and the mode table (strings as references) are in /modes.
    assert!(size("/modes") > bytes(3 * n * m + 3 * m, 8));
    let total: u64 = sizes.iter().map(|(_, b)| b).sum();
    assert!(total < file_size, "{total} of {file_size} bytes");

    // Absent parts are not listed.
    let minimal = dir.path().join("minimal.h5");
    write_body(&minimal, &minimal_body(57)).unwrap();
    let names: Vec<String> = group_sizes(&minimal)
        .unwrap()
        .into_iter()
        .map(|(g, _)| g)
        .collect();
    assert_eq!(names, ["/mesh", "/material"]);

    // A file that is not a body is refused.
    let text = dir.path().join("notes.h5");
    std::fs::write(&text, "not hdf5").unwrap();
    assert!(matches!(
        group_sizes(&text).unwrap_err(),
        BodyError::NotHdf5 { .. }
    ));
}
