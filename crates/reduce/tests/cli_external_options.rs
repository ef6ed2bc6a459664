//! Options that cannot apply to the input are errors, never ignored: every mesh-only option
//! with external matrices, every external-matrix option with a mesh. Each message names the
//! option, says why it cannot apply and what to do; nothing is written.

use crate::external_cli_support as support;

use support::{mesh, reduce, Fixture};

#[test]
fn mesh_only_options_with_external_matrices_are_refused() {
    let f = Fixture::exported();
    let (m, k, n) = (
        f.p("fe/mass.mtx"),
        f.p("fe/stiffness.mtx"),
        f.p("fe/nodes.csv"),
    );
    let vtu = f.p("vtu");
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["--material", "aluminium"], vec!["--material aluminium sets the material of a mesh's elements", "the material is already in them", "drop --material"]),
        (vec!["-E", "7e10"], vec!["-E/--youngs-modulus is used to assemble a mesh", "drop -E"]),
        (vec!["--youngs-modulus", "7e10"], vec!["-E/--youngs-modulus is used to assemble a mesh"]),
        (vec!["--nu", "0.33"], vec!["--nu is used to assemble a mesh", "drop --nu"]),
        (vec!["--rho", "2700"], vec!["--rho is used to assemble a mesh", "drop --rho", "--add-mass"]),
        (vec!["--region-material", "block=aluminium"], vec!["--region-material sets the material of a mesh's physical volume groups; external matrices have no regions", "drop --region-material"]),
        (vec!["--length-unit", "mm"], vec!["--length-unit mm converts mesh coordinates; external matrices must be SI throughout (nodes in m, M̄ in kg, K̄ in N/m)", "drop --length-unit"]),
        (vec!["--length-unit", "m"], vec!["--length-unit m converts mesh coordinates"]),
        (vec!["--stress-modes"], vec!["--stress-modes needs the elements of a mesh", "drop --stress-modes"]),
        (vec!["--vtu", &vtu], vec!["--vtu draws the surface elements of a mesh; external matrices have none to draw: drop --vtu"]),
        (vec!["--material", "steel", "--rho", "7850"], vec!["--material steel sets", "; --rho is used to assemble a mesh"]),
    ];
    for (extra, needles) in &cases {
        let o = f.external(&m, &k, &n, "x.h5", extra);
        let e = f.refused(o, "x.h5", needles);
        assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
        println!("{extra:?}: {e}");
    }
    assert!(
        !std::path::Path::new(&vtu).exists(),
        "--vtu folder made before refusing"
    );
}

#[test]
fn external_matrix_options_with_a_mesh_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.h5");
    let sets = dir.path().join("s.csv");
    std::fs::write(&sets, "name,node\na,1\n").unwrap();
    let msh = mesh("block_tet4.msh");
    for (extra, needle) in [
        (vec!["--dof-order", "blocked"], "--dof-order blocked describes the DOF order of external MatrixMarket matrices (--mass/--stiffness); a mesh is assembled in flexbody's own order: drop --dof-order"),
        (vec!["--node-sets", sets.to_str().unwrap()], "--node-sets reads node sets for external matrices (with --nodes); a mesh's node sets are its physical surface groups: drop --node-sets"),
    ] {
        let mut args = vec![msh.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"];
        args.extend(extra);
        let o = reduce(&args);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(needle), "'{e}' lacks '{needle}'");
        assert!(!out.exists());
    }
}
