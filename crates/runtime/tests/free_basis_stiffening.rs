//! The set-up warning for geometric stiffening on unit cases solved for a free body
//! (docs/scene-format.md, "Geometric stiffening of a rotating blade: which basis"): a stiffened
//! ffrf or ffrf-full body of a free-free basis that a `fixed`, `revolute` or `spherical` joint
//! holds gets one warning naming the body, the joint and the marker, with the measured 8.6 %
//! and the fix, in the built scene and in the run's summary; none for the same body free, on a
//! `prismatic` joint or unstiffened, and none for the Craig–Bampton basis clamped at the joint's
//! face.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::scene::{build, stiffening::FREE_BASIS_ERROR_PERCENT, Built};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The hex8 block (4 modes, ffrf and ffrf-full, unit-case geometric stiffness): free-free, or
/// Craig–Bampton on the RBE2 clamp `left`.
fn block(dir: &Path, craig_bampton: bool) -> PathBuf {
    let out = dir.join(format!("block-cb{craig_bampton}.h5"));
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &out,
        4,
        Materials::uniform(Material::preset("steel").unwrap()),
    );
    if craig_bampton {
        req.basis = BasisChoice::CraigBampton;
        req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
    }
    req.uses = vec![FormulationKind::Ffrf, FormulationKind::FfrfFull];
    req.geometric_stiffness = true;
    reduce(&req, &Silent).expect("reduce the block");
    out
}

/// A scene of one body `blade` (`formulation`, `key`) spinning about z at 50 rad/s, held by
/// `joint` (a `[[joint]]` body, or empty) at its marker `root` on the face x = 0.
fn scene(dir: &Path, file: &Path, formulation: &str, key: &str, joint: &str) -> Built {
    let text = format!(
        "[simulation]\nend_time = 3e-4\nstep = 1e-4\nintegrator = \"generalized-alpha\"\n\n\
         [[body]]\nname = \"blade\"\nformulation = \"{formulation}\"\nfile = {:?}\n{key}\n\
         angular_velocity = [0.0, 0.0, 50.0]\nmarkers = {{ root = [0.0, 0.05, 0.05] }}\n\n{joint}",
        file.display().to_string()
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    build(&scene).unwrap_or_else(|e| panic!("{e}"))
}

fn joint(kind: &str) -> String {
    let axis = match kind {
        "revolute" | "prismatic" => "axis = [0.0, 0.0, 1.0]\n",
        _ => "",
    };
    format!("[[joint]]\nname = \"hub\"\nkind = \"{kind}\"\nbetween = [\"ground\", \"blade:root\"]\n{axis}")
}

#[test]
fn a_stiffened_free_free_body_held_by_a_joint_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let free = block(dir.path(), false);
    let on = "geometric_stiffness = true";
    for (formulation, kind) in [
        ("ffrf", "fixed"),
        ("ffrf", "spherical"),
        ("ffrf-full", "revolute"),
    ] {
        let built = scene(dir.path(), &free, formulation, on, &joint(kind));
        assert_eq!(
            built.warnings.len(),
            1,
            "{formulation} on {kind}: {:?}",
            built.warnings
        );
        let w = &built.warnings[0];
        for part in [
            "body 'blade'",
            "joint 'hub'",
            "'blade:root'",
            "free-free basis",
            &format!("{FREE_BASIS_ERROR_PERCENT} % low"),
            "--basis cb --interface",
        ] {
            assert!(
                w.contains(part),
                "{formulation} on {kind}: no {part:?} in {w}"
            );
        }
    }
    // the run's summary (printed by `simulate`, /summary@warnings) lists it
    let built = scene(
        dir.path(),
        &free,
        "ffrf",
        "geometric_stiffness = \"all\"",
        &joint("fixed"),
    );
    let r = flexbody_runtime::run::run(&built, "free-basis", &mut |_| {}).expect("the run");
    assert_eq!(
        r.summary.warnings.first(),
        built.warnings.first(),
        "{:?}",
        r.summary.warnings
    );
}

#[test]
fn no_warning_for_a_free_body_a_sliding_joint_no_stiffening_or_a_clamped_basis() {
    let dir = tempfile::tempdir().unwrap();
    let free = block(dir.path(), false);
    let cb = block(dir.path(), true);
    let on = "geometric_stiffness = true";
    let cases = [
        (&free, "ffrf", on, String::new(), "free body"),
        (
            &free,
            "ffrf-full",
            on,
            String::new(),
            "free full-order body",
        ),
        (&free, "ffrf", on, joint("prismatic"), "prismatic joint"),
        (
            &free,
            "ffrf",
            "geometric_stiffness = false",
            joint("fixed"),
            "unstiffened",
        ),
        (
            &free,
            "ffrf-full",
            "",
            joint("fixed"),
            "unstiffened full-order",
        ),
        (&cb, "ffrf", on, joint("fixed"), "Craig–Bampton basis"),
        (
            &cb,
            "ffrf-full",
            on,
            joint("revolute"),
            "Craig–Bampton basis, full-order",
        ),
    ];
    for (file, formulation, key, joint, what) in cases {
        let built = scene(dir.path(), file, formulation, key, &joint);
        assert!(built.warnings.is_empty(), "{what}: {:?}", built.warnings);
    }
}
