//! Bad input and failed writes: clear errors, no file or temporary file left behind, readers
//! reject foreign files.

use std::path::Path;

use super::support::*;
use crate::results::*;

#[test]
fn missing_folder_is_named_and_nothing_is_created() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("no-such-folder").join("results.h5");
    let err = write_hdf5(&path, &sample_recorder(5, false), &sample_summary()).unwrap_err();
    assert!(matches!(err, ResultsError::FolderMissing { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("no-such-folder") && msg.contains("does not exist"),
        "{msg}"
    );
    assert!(dir_entries(dir.path()).is_empty());
}

#[test]
fn failed_write_leaves_the_old_file_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("results.h5");
    write_hdf5(&path, &sample_recorder(4, false), &sample_summary()).unwrap();
    let before = std::fs::read(&path).unwrap();
    // A NUL cannot be stored in an HDF5 string: this fails after /time and /outputs are written.
    let summary = RunSummary {
        integrator: "generalized\0alpha".to_string(),
        ..sample_summary()
    };
    let err = write_hdf5(&path, &sample_recorder(40, false), &summary).unwrap_err();
    match &err {
        ResultsError::Hdf5 { object, .. } => assert_eq!(object, "/summary@integrator"),
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().contains("results.h5"), "{err}");
    assert_eq!(std::fs::read(&path).unwrap(), before, "old file untouched");
    assert_eq!(dir_entries(dir.path()), ["results.h5"]);

    let fresh = dir.path().join("fresh.h5");
    write_hdf5(&fresh, &sample_recorder(4, false), &summary).unwrap_err();
    assert_eq!(
        dir_entries(dir.path()),
        ["results.h5"],
        "nothing at the new path"
    );
}

#[test]
fn target_that_is_a_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let err = write_hdf5(dir.path(), &sample_recorder(2, false), &sample_summary()).unwrap_err();
    assert!(err.to_string().contains("is a folder"), "{err}");
    assert!(dir_entries(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn read_only_folder_gives_an_error_naming_the_file() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::File::create(ro.join("probe")).is_ok() {
        // Running as root: permissions are not enforced, the case cannot be produced.
        eprintln!("NOTICE: read-only folder is writable here (root?): test skipped");
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
        return;
    }
    let path = ro.join("results.h5");
    let err = write_hdf5(&path, &sample_recorder(2, false), &sample_summary()).unwrap_err();
    assert!(err.to_string().contains("writable"), "{err}");
    assert!(dir_entries(&ro).is_empty());
    let err = write_csv(&ro, &sample_recorder(2, false)).unwrap_err();
    assert!(err.to_string().contains("writable"), "{err}");
    std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn csv_failure_for_one_output_writes_none() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("angle.csv")).unwrap(); // blocks the second output
    let err = write_csv(dir.path(), &sample_recorder(10, false)).unwrap_err();
    assert!(err.to_string().contains("angle.csv"), "{err}");
    assert_eq!(
        dir_entries(dir.path()),
        ["angle.csv"],
        "tip.csv not written, temporaries removed"
    );
}

#[test]
fn bad_specs_are_rejected_with_the_output_named() {
    let cases: [(&str, &[&str], &str); 7] = [
        ("", &["x"], "empty"),
        ("a/b", &["x"], "'/'"),
        (".hidden", &["x"], "start with"),
        ("tip", &[], "no columns"),
        ("tip", &["x", "x"], "twice"),
        ("tip", &["time"], "reserved"),
        ("tip", &["x,y"], "CSV header"),
    ];
    for (name, columns, needle) in cases {
        let spec = ResultsSpec {
            outputs: vec![output(name, "position", "arm", columns, "m")],
            ..sample_spec()
        };
        let err = Recorder::new(spec, 1).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains(needle) && msg.contains(&format!("{name:?}")),
            "{msg}"
        );
    }
    let mut spec = sample_spec();
    spec.outputs.push(spec.outputs[1].clone());
    let msg = Recorder::new(spec, 1).unwrap_err().to_string();
    assert!(msg.contains("\"angle\"") && msg.contains("unique"), "{msg}");
}

#[test]
#[should_panic(expected = "output \"angle\" has 1 columns, got 2 values")]
fn record_with_a_wrong_width_panics() {
    let mut rec = Recorder::new(sample_spec(), 1).unwrap();
    rec.record(0.0, &[&[1.0, 2.0, 3.0], &[1.0, 2.0], &[0.0; 6]]);
}

#[test]
#[should_panic(expected = "Recorder::rows_mut: rows 1..3 of 2 recorded")]
fn rows_mut_beyond_the_recorded_rows_panics() {
    let mut rec = Recorder::new(sample_spec(), 1).unwrap();
    for t in [0.0, 1.0] {
        rec.record(t, &[&[1.0, 2.0, 3.0], &[1.0], &[0.0; 6]]);
    }
    rec.rows_mut(1, 1, 2);
}

/// Writes a good file, then lets `edit` damage it.
fn damaged(dir: &Path, edit: impl FnOnce(&hdf5::File)) -> std::path::PathBuf {
    let path = dir.join("edited.h5");
    write_hdf5(&path, &sample_recorder(5, false), &sample_summary()).unwrap();
    let file = crate::h5file::open_rw(&path).unwrap();
    edit(&file);
    file.close().unwrap();
    path
}

fn set_i64(loc: &hdf5::Location, name: &str, value: i64) {
    loc.delete_attr(name).unwrap();
    loc.new_attr::<i64>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&value)
        .unwrap();
}

fn set_str(loc: &hdf5::Location, name: &str, value: &str) {
    loc.delete_attr(name).unwrap();
    loc.new_attr::<hdf5::types::VarLenUnicode>()
        .shape(())
        .create(name)
        .unwrap()
        .write_scalar(&value.parse::<hdf5::types::VarLenUnicode>().unwrap())
        .unwrap();
}

fn read_error(path: &Path) -> String {
    read_results(path).unwrap_err().to_string()
}

#[test]
fn reader_rejects_foreign_and_damaged_files() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.h5");
    std::fs::write(&text, "time,x\n0,1\n").unwrap();
    assert!(read_error(&text).contains("is not an HDF5 file"));

    let p = damaged(dir.path(), |f| set_str(f, "format", "flexbody-body"));
    let msg = read_error(&p);
    assert!(
        msg.contains("not a flexbody results file") && msg.contains("\"flexbody-body\""),
        "{msg}"
    );

    let p = damaged(dir.path(), |f| set_i64(f, "version", 2));
    let msg = read_error(&p);
    assert!(
        msg.contains("version 2 is newer than this flexbody reads (1): upgrade flexbody"),
        "{msg}"
    );

    let p = damaged(dir.path(), |f| f.delete_attr("version").unwrap());
    assert!(read_error(&p).contains("`version` is missing"));

    let p = damaged(dir.path(), |f| set_str(f, "units", "mm"));
    assert!(read_error(&p).contains("`units` is \"mm\", expected \"SI\""));

    let p = damaged(dir.path(), |f| f.unlink("summary").unwrap());
    assert!(read_error(&p).contains("required /summary is missing"));

    let p = damaged(dir.path(), |f| {
        f.group("summary").unwrap().delete_attr("steps").unwrap()
    });
    assert!(read_error(&p).contains("/summary@steps is missing"));

    let p = damaged(dir.path(), |f| {
        let ds = f.dataset("outputs/tip").unwrap();
        ds.delete_attr("columns").unwrap();
        let two: Vec<hdf5::types::VarLenUnicode> =
            ["x", "y"].iter().map(|s| s.parse().unwrap()).collect();
        ds.new_attr::<hdf5::types::VarLenUnicode>()
            .shape(2)
            .create("columns")
            .unwrap()
            .write_raw(&two)
            .unwrap();
    });
    let msg = read_error(&p);
    assert!(
        msg.contains("/outputs/tip: has shape [5, 3], expected [5, 2]"),
        "{msg}"
    );

    let p = damaged(dir.path(), |f| f.unlink("outputs/angle").unwrap());
    assert!(read_error(&p).contains("/outputs@order"));
}

#[test]
fn csv_reader_names_the_bad_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tip.csv");
    std::fs::write(&path, "time,x,y\n0,1,2\n0.1,1\n").unwrap();
    let msg = read_csv(&path).unwrap_err().to_string();
    assert!(msg.contains("tip.csv:3: 2 fields, expected 3"), "{msg}");
    std::fs::write(&path, "time,x\n0,one\n").unwrap();
    let msg = read_csv(&path).unwrap_err().to_string();
    assert!(
        msg.contains(":2: field 2 (\"one\") is not a number"),
        "{msg}"
    );
    std::fs::write(&path, "t,x\n").unwrap();
    assert!(read_csv(&path).unwrap_err().to_string().contains(":1:"));
}
