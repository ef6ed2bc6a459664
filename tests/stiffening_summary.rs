//! `simulate`'s summary names, per body, the geometric stiffening it applies and which unit
//! cases (docs/theory.md §6.5, §6.6, §5.7): the modal ffrf body and the full-order ffrf-full
//! body with `geometric_stiffness = true` or `"all"`, the nonlinear body (built into its
//! strain); no line for a body without it.

use std::path::PathBuf;

use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, FormulationKind, ReduceRequest, Silent};
use flexbody_runtime::formulation::geometric_stiffening_lines;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_summary_lines_name_each_stiffened_body_and_its_cases() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes/block_hex8.msh"),
        &file,
        4,
        Materials::uniform(Material::preset("steel").expect("steel preset")),
    );
    req.uses = vec![
        FormulationKind::Ffrf,
        FormulationKind::Nonlinear,
        FormulationKind::FfrfFull,
    ];
    req.geometric_stiffness = true;
    reduce(&req, &Silent).expect("reduce the block");
    let body = |name: &str, formulation: &str, key: &str| {
        format!(
            "[[body]]\nname = \"{name}\"\nformulation = \"{formulation}\"\nfile = {:?}\n{key}\n\
             position = [0.0, 0.0, {}]\n",
            file.display().to_string(),
            name.len()
        )
    };
    let text = format!(
        "[simulation]\nend_time = 0.01\nstep = 1e-3\nintegrator = \"generalized-alpha\"\n\n{}\n{}\n{}\n{}\n{}\n{}\n{}\n",
        body("spun", "ffrf", "geometric_stiffness = true"),
        body("all", "ffrf", "geometric_stiffness = \"all\""),
        body("plain", "ffrf", "geometric_stiffness = false"),
        body("svk", "nonlinear", ""),
        body("full-spun", "ffrf-full", "geometric_stiffness = true"),
        body("full-all", "ffrf-full", "geometric_stiffness = \"all\""),
        body("full-plain", "ffrf-full", "geometric_stiffness = false"),
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let built = flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"));
    let lines = geometric_stiffening_lines(built.system.bodies());
    // the modal size is the file's column count
    let stored = flexbody_io::body::read_body(&file).expect("body file");
    let k = stored.modes.expect("modes").frequencies_hz.len();
    let modal = format!("{k}×{k} modal");
    // the full-order size is the mesh's node count
    let full = format!("full-order ({} nodes, sparse", stored.mesh.nodes.len());
    println!("{}", lines.join("\n"));
    assert_eq!(lines.len(), 5, "{lines:?}");
    assert!(
        lines[0].starts_with(&format!("spun: centrifugal: 6 unit cases ωᵢωⱼ, {modal}")),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with("all: centrifugal (6 cases ωᵢωⱼ), angular and translational")
            && lines[1].contains(&modal),
        "{}",
        lines[1]
    );
    assert!(lines[2].starts_with("svk: exact"), "{}", lines[2]);
    assert!(
        lines[3].starts_with(&format!(
            "full-spun: centrifugal: 6 unit cases ωᵢωⱼ, {full}"
        )),
        "{}",
        lines[3]
    );
    assert!(
        lines[4].starts_with("full-all: centrifugal (6 cases ωᵢωⱼ), angular and translational")
            && lines[4].contains(&full),
        "{}",
        lines[4]
    );
    assert!(
        !lines
            .iter()
            .any(|l| l.starts_with("plain") || l.starts_with("full-plain")),
        "{lines:?}"
    );
}
