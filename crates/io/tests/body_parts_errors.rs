//! Bad optional parts: invalid in memory (rejected before writing, naming the dataset) and
//! inconsistent in a file (rejected on reading, naming the file and the dataset).

use crate::body_support;

use body_support::{assert_write_rejected as rejected, synthetic_body, MODES, NODES};
use flexbody_io::body::{read_body, write_body, BodyReader};
use hdf5::types::VarLenUnicode;

#[test]
fn bad_uses_are_rejected() {
    let mut body = synthetic_body(60);
    body.meta.uses = vec!["ffrf".into(), "lumped".into()];
    rejected(
        &body,
        "/@uses",
        &format!(
            "\"lumped\" is not a formulation flexbody knows (one of {})",
            flexbody_io::formulation::FormulationKind::names()
        ),
    );
    // the earlier spelling `full` and `ffrf-full` are one formulation
    body.meta.uses = vec!["full".into(), "ffrf-full".into()];
    rejected(&body, "/@uses", "\"ffrf-full\" appears twice");
    body.meta.uses = vec!["gcms".into(), "gcms".into()];
    rejected(&body, "/@uses", "\"gcms\" appears twice");
}

#[test]
fn bad_interfaces_are_rejected() {
    let base = synthetic_body(61);
    let edit = |f: &dyn Fn(&mut flexbody_io::body::InterfaceData)| {
        let mut body = base.clone();
        f(&mut body.interfaces[0]);
        body
    };
    let scaled = edit(&|i| i.weights.iter_mut().for_each(|w| *w *= 0.9));
    let sum: f64 = scaled.interfaces[0].weights.iter().sum();
    assert!((sum - 0.9).abs() < 1e-12);
    rejected(
        &scaled,
        "/interfaces/left/weights",
        &format!("weights sum to {sum}, expected 1"),
    );
    let nan = edit(&|i| i.weights[2] = f64::NAN);
    rejected(&nan, "/interfaces/left/weights", "entry 2 is NaN");
    let short = edit(&|i| {
        i.weights.pop();
    });
    rejected(
        &short,
        "/interfaces/left/weights",
        "expected 6 (one weight per node)",
    );
    let outside = edit(&|i| *i.nodes.last_mut().unwrap() = NODES as u32);
    rejected(
        &outside,
        "/interfaces/left/nodes",
        &format!("entry 5 is node {NODES} but the mesh has {NODES} nodes"),
    );
    let unsorted = edit(&|i| i.nodes.swap(0, 1));
    rejected(
        &unsorted,
        "/interfaces/left/nodes",
        "not sorted and unique at entry 1",
    );
    let empty = edit(&|i| {
        i.nodes.clear();
        i.weights.clear();
    });
    rejected(&empty, "/interfaces/left/nodes", "holds no node");
    let point = edit(&|i| i.reference_point[1] = f64::INFINITY);
    rejected(&point, "/interfaces/left@reference_point", "entry 1 is inf");
    let area = edit(&|i| i.area = 0.0);
    rejected(
        &area,
        "/interfaces/left@area",
        "area 0 m² must be finite and > 0",
    );
    let rule = edit(&|i| i.weight_rule.clear());
    rejected(&rule, "/interfaces/left@weight_rule", "is empty");
    let unnamed = edit(&|i| i.name.clear());
    rejected(&unnamed, "/interfaces/", "name is empty");
    let slash = edit(&|i| i.name = "a/b".into());
    rejected(&slash, "/interfaces/a/b", "not usable as an HDF5 name");
    let twice = edit(&|i| i.name = "right".into());
    rejected(&twice, "/interfaces/right", "interface appears twice");
}

#[test]
fn bad_ffrf_invariants_are_rejected() {
    let base = synthetic_body(62);
    let edit = |f: &dyn Fn(&mut flexbody_io::body::FfrfInvariantsData)| {
        let mut body = base.clone();
        f(body.ffrf_invariants.as_mut().unwrap());
        body
    };
    let m = MODES;
    let fewer = edit(&|i| {
        i.m = m - 1;
        i.phit_psi.truncate(3 * (m - 1));
    });
    rejected(
        &fewer,
        "/invariants/ffrf@n_modes",
        &format!("is {} but /modes/basis has {m} modes", m - 1),
    );
    let massless = edit(&|i| i.mass = -1.0);
    rejected(
        &massless,
        "/invariants/ffrf/mass",
        "mass -1 kg must be finite and > 0",
    );
    let short = edit(&|i| {
        i.psi_psi.pop();
    });
    rejected(
        &short,
        "/invariants/ffrf/psi_psi",
        &format!(
            "length {}, expected {} (9 × m × m entries)",
            9 * m * m - 1,
            9 * m * m
        ),
    );
    let nan = edit(&|i| i.x_psi[4] = f64::NAN);
    rejected(&nan, "/invariants/ffrf/x_psi", "entry 4 is NaN");
    let inertia = edit(&|i| i.inertia.truncate(6));
    rejected(&inertia, "/invariants/ffrf/inertia", "length 6, expected 9");
    let origin = edit(&|i| i.frame_origin[0] = f64::NEG_INFINITY);
    rejected(&origin, "/invariants/ffrf@frame_origin", "entry 0 is -inf");
}

#[test]
fn bad_lumped_invariants_are_rejected() {
    let base = synthetic_body(64);
    let edit = |f: &dyn Fn(&mut flexbody_io::body::LumpedFfrfData)| {
        let mut body = base.clone();
        f(body.ffrf_lumped.as_mut().unwrap());
        body
    };
    let rule = edit(&|l| l.lumping = "diagonal".into());
    rejected(
        &rule,
        "/invariants/ffrf_lumped@lumping",
        "is \"diagonal\", expected one of hrz, row-sum",
    );
    let negative = edit(&|l| {
        l.invariants.mass -= l.nodal_masses[3] + 0.5;
        l.nodal_masses[3] = -0.5;
    });
    rejected(
        &negative,
        "/invariants/ffrf_lumped/nodal_masses",
        "node 3 has lumped mass -5e-1 kg; lumped masses must be > 0",
    );
    let short = edit(&|l| {
        l.nodal_masses.pop();
    });
    rejected(
        &short,
        "/invariants/ffrf_lumped/nodal_masses",
        &format!(
            "length {}, expected {NODES} (one mass per node of /mesh/nodes)",
            NODES - 1
        ),
    );
    let sum = edit(&|l| l.invariants.mass *= 1.01);
    rejected(&sum, "/invariants/ffrf_lumped/nodal_masses", "sums to");
    let psi = edit(&|l| l.invariants.psi_psi[2] = f64::NAN);
    rejected(&psi, "/invariants/ffrf_lumped/psi_psi", "entry 2 is NaN");
}

#[test]
fn bad_gcms_data_are_rejected() {
    let base = synthetic_body(63);
    let edit = |f: &dyn Fn(&mut flexbody_io::body::GcmsData)| {
        let mut body = base.clone();
        f(body.gcms.as_mut().unwrap());
        body
    };
    let rows = edit(&|g| g.n_nodes = NODES - 1);
    rejected(
        &rows,
        "/invariants/gcms/fields",
        &format!("has {} rows but the mesh has {NODES} nodes", NODES - 1),
    );
    let names = edit(&|g| {
        g.field_names.pop();
    });
    rejected(
        &names,
        "/invariants/gcms/field_names",
        "length 4, expected 5 (one per field)",
    );
    let dup = edit(&|g| g.field_names[2] = "x".into());
    rejected(
        &dup,
        "/invariants/gcms/field_names",
        "field 2: name \"x\" appears twice",
    );
    let blank = edit(&|g| g.field_names[0].clear());
    rejected(
        &blank,
        "/invariants/gcms/field_names",
        "field 0: name is empty",
    );
    let k = edit(&|g| {
        g.stiffness.truncate(25);
    });
    rejected(
        &k,
        "/invariants/gcms/stiffness",
        "length 25, expected 225 (3s × 3s entries)",
    );
    let grav = edit(&|g| g.gravity[1] = f64::NAN);
    rejected(&grav, "/invariants/gcms/gravity", "entry 1 is NaN");
    let node = edit(&|g| g.reference_node = NODES as u32 + 3);
    rejected(
        &node,
        "/invariants/gcms@reference_node",
        &format!("is node {} but the mesh has {NODES} nodes", NODES + 3),
    );
    let scale = edit(&|g| g.length_scale = 0.0);
    rejected(
        &scale,
        "/invariants/gcms@length_scale",
        "must be finite and > 0",
    );
    let tol = edit(&|g| g.dependence_tol = f64::NAN);
    rejected(
        &tol,
        "/invariants/gcms@dependence_tol",
        "must be finite and > 0",
    );
    let before = edit(&|g| g.cond_before = f64::NAN);
    rejected(&before, "/invariants/gcms@cond_before", "must be ≥ 1");
    let below = edit(&|g| g.cond_before = 0.5);
    rejected(
        &below,
        "/invariants/gcms@cond_before",
        "condition number 0.5 must be ≥ 1",
    );
    let after = edit(&|g| g.cond_after = f64::INFINITY);
    rejected(
        &after,
        "/invariants/gcms@cond_after",
        "must be finite and ≥ 1",
    );
    let none = edit(&|g| {
        g.n_fields = 0;
        g.fields.clear();
        g.field_names.clear();
        g.mass.clear();
        g.stiffness.clear();
        g.gravity.clear();
    });
    rejected(&none, "/invariants/gcms/fields", "holds no field");
}

#[test]
fn bad_stress_modes_are_rejected() {
    let base = synthetic_body(64);
    let edit = |f: &dyn Fn(&mut flexbody_io::body::StressModes)| {
        let mut body = base.clone();
        f(body.stress.as_mut().unwrap());
        body
    };
    let m = MODES;
    let nan = edit(&|s| s.data[(4 * 6 * m) + 6 * 2 + 3] = f64::NAN);
    rejected(&nan, "/stress/modes", "node 4, mode 2, component yz is NaN");
    let fewer = edit(&|s| {
        s.n_modes = m - 1;
        s.data.truncate(NODES * 6 * (m - 1));
    });
    rejected(&fewer, "/stress/modes", &format!("has {} modes", m - 1));
    let short = edit(&|s| {
        s.data.pop();
    });
    rejected(&short, "/stress/modes", "(n × 6m entries)");
    let rows = edit(&|s| s.n_nodes = 2);
    rejected(&rows, "/stress/modes", "has 2 rows but the mesh has");
    let avg = edit(&|s| s.averaging.clear());
    rejected(&avg, "/stress@averaging", "is empty");
    let mut none = base.clone();
    none.modes = None;
    none.reduced = None;
    none.ffrf_invariants = None;
    let s = none.stress.as_mut().unwrap();
    s.n_modes = 0;
    s.data.clear();
    rejected(&none, "/stress/modes", "holds no mode");
}

fn set_string_attr(loc: &hdf5::Location, name: &str, value: &str) {
    loc.delete_attr(name).unwrap();
    let v: VarLenUnicode = value.parse().unwrap();
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&v)
        .unwrap();
}

/// Replaces dataset `name` of `group` by `values` with `shape`.
fn replace_floats(group: &hdf5::Group, name: &str, values: &[f64], shape: &[usize]) {
    group.unlink(name).unwrap();
    let a = ndarray::ArrayView::from_shape(shape, values).unwrap();
    group
        .new_dataset_builder()
        .with_data(a)
        .create(name)
        .unwrap();
}

#[test]
fn inconsistent_parts_in_a_file_are_named_on_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let body = synthetic_body(65);
    write_body(&path, &body).unwrap();
    let m = MODES;
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        set_string_attr(&file, "uses", "ffrf,foo");
        set_string_attr(&file.group("interfaces/left").unwrap(), "kind", "rbe9");
        let stress = file.group("stress").unwrap();
        replace_floats(&stress, "modes", &vec![0.0; NODES * 40], &[NODES, 40]);
        set_string_attr(&stress, "components", "xx yy zz xy yz xz");
        let ffrf = file.group("invariants/ffrf").unwrap();
        replace_floats(
            &ffrf,
            "psi_psi",
            &vec![0.0; 9 * m * (m - 1)],
            &[9, m, m - 1],
        );
        let w = file.group("interfaces/right").unwrap();
        let mut weights = body.interfaces[1].weights.clone();
        weights[0] += 0.5;
        replace_floats(&w, "weights", &weights, &[weights.len()]);
    }
    let reader = BodyReader::open(&path).unwrap();
    let msg = |r: Result<(), flexbody_io::body::BodyError>| {
        let m = r.unwrap_err().to_string();
        assert!(m.contains("body.h5"), "{m}");
        m
    };
    let uses = msg(reader.uses().map(drop));
    assert!(
        uses.contains("/@uses: \"foo\" is not a formulation"),
        "{uses}"
    );
    assert!(msg(reader.meta().map(drop)).contains("/@uses"));
    let kind = msg(reader.interface("left").map(drop));
    assert!(
        kind.contains("/interfaces/left@kind: is \"rbe9\", expected \"rbe2\" or \"rbe3\""),
        "{kind}"
    );
    let stress = msg(reader.stress().map(drop));
    assert!(
        stress.contains("/stress/modes: has 40 columns, not a multiple of 6"),
        "{stress}"
    );
    let psi = msg(reader.ffrf_invariants().map(drop));
    assert!(
        psi.contains(&format!(
            "/invariants/ffrf/psi_psi: has shape [9, {m}, {}], expected [9, {m}, {m}]",
            m - 1
        )),
        "{psi}"
    );
    // Read alone, the right interface loads; the whole body fails the weight check.
    assert_eq!(
        reader.interface("right").unwrap().weights[0],
        body.interfaces[1].weights[0] + 0.5
    );
    drop(reader);
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        file.delete_attr("uses").unwrap();
        set_string_attr(&file.group("interfaces/left").unwrap(), "kind", "rbe2");
        file.unlink("stress").unwrap();
        file.group("invariants").unwrap().unlink("ffrf").unwrap();
    }
    let whole = read_body(&path).unwrap_err().to_string();
    let mut weights = body.interfaces[1].weights.clone();
    weights[0] += 0.5;
    let sum: f64 = weights.iter().sum();
    assert!((sum - 1.5).abs() < 1e-12);
    assert!(
        whole.contains(&format!(
            "body.h5: /interfaces/right/weights: weights sum to {sum}, expected 1"
        )),
        "{whole}"
    );
    {
        let file = flexbody_io::h5file::open_rw(&path).unwrap();
        let stress = file.create_group("stress").unwrap();
        replace_floats_new(&stress, "modes", &vec![0.0; NODES * 6 * m], &[NODES, 6 * m]);
        set_new_string_attr(&stress, "averaging", "volume-weighted");
    }
    let reader = BodyReader::open(&path).unwrap();
    let comp = msg(reader.stress().map(drop));
    assert!(
        comp.contains("required /stress@components is missing"),
        "{comp}"
    );
}

fn replace_floats_new(group: &hdf5::Group, name: &str, values: &[f64], shape: &[usize]) {
    let a = ndarray::ArrayView::from_shape(shape, values).unwrap();
    group
        .new_dataset_builder()
        .with_data(a)
        .create(name)
        .unwrap();
}

fn set_new_string_attr(loc: &hdf5::Location, name: &str, value: &str) {
    let v: VarLenUnicode = value.parse().unwrap();
    loc.new_attr::<VarLenUnicode>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&v)
        .unwrap();
}
