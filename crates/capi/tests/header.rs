//! The committed header include/flexbody.h is the one cbindgen makes from crates/capi/src now
//! (`FLEXBODY_BLESS=1` rewrites it).

use std::path::Path;

#[test]
fn the_committed_header_is_current() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    // lib.rs and the modules it declares
    let builder = cbindgen::Builder::new()
        .with_config(config)
        .with_src(crate_dir.join("src/lib.rs"));
    let mut generated = Vec::new();
    builder
        .generate()
        .expect("cbindgen parses crates/capi/src")
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let header = crate_dir.join("../../include/flexbody.h");
    if std::env::var("FLEXBODY_BLESS").as_deref() == Ok("1") {
        std::fs::write(&header, &generated).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&header).unwrap_or_default();
    assert!(
        committed == generated,
        "include/flexbody.h is not the header of crates/capi/src; regenerate it with \
         FLEXBODY_BLESS=1 cargo test --release -p flexbody-capi --test header"
    );
    // every entry point of the crate is declared
    for f in [
        "flexbody_open",
        "flexbody_step",
        "flexbody_set_input",
        "flexbody_restore",
    ] {
        assert!(generated.contains(&format!(" {f}(")), "{f} missing");
    }
}
