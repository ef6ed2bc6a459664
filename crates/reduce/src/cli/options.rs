//! Options that cannot apply to the chosen input are refused, never ignored: the mesh-only
//! options with external matrices, and the external-matrix options with a mesh. Each message
//! names the option, says why it cannot apply and what to do.

use super::Args;

/// Why each mesh-only option given with external matrices (`--mass/--stiffness/--nodes`)
/// cannot apply; empty when none was given.
pub fn mesh_only(args: &Args) -> Vec<String> {
    let mut out = Vec::new();
    let no_material =
        "M̄ and K̄ come from the matrix files as written, so the material is already in them";
    if let Some(m) = &args.material {
        out.push(format!("--material {m} sets the material of a mesh's elements; {no_material}: drop --material (to change the material, re-export the matrices or reduce a mesh)"));
    }
    if args.youngs_modulus.is_some() {
        out.push(format!("-E/--youngs-modulus is used to assemble a mesh; {no_material}: drop -E (to change the stiffness, re-export K̄ from the FE code or reduce a mesh)"));
    }
    if args.poisson_ratio.is_some() {
        out.push(format!("--nu is used to assemble a mesh; {no_material}: drop --nu (to change it, re-export K̄ from the FE code or reduce a mesh)"));
    }
    if args.density.is_some() {
        out.push(format!("--rho is used to assemble a mesh; {no_material}: drop --rho (to change the mass, re-export M̄, or add point masses with --add-mass)"));
    }
    if !args.region_materials.is_empty() {
        out.push("--region-material sets the material of a mesh's physical volume groups; external matrices have no regions and already hold their material: drop --region-material".into());
    }
    if let Some(u) = &args.length_unit {
        out.push(format!("--length-unit {u} converts mesh coordinates; external matrices must be SI throughout (nodes in m, M̄ in kg, K̄ in N/m), and converting the coordinates alone would leave K̄ in the old unit: convert the files (e.g. from mm–t–s: coordinates ×1e-3, mass ×1e3, stiffness ×1e3) and drop --length-unit"));
    }
    if args.stress_modes {
        out.push("--stress-modes needs the elements of a mesh (strains from shape functions); external matrices have none: drop --stress-modes".into());
    }
    if args.geometric_stiffness {
        out.push("--geometric-stiffness needs the elements of a mesh (the stress of the unit inertial loads comes from shape functions); external matrices have none: drop --geometric-stiffness".into());
    }
    if args.vtu.is_some() {
        out.push("--vtu draws the surface elements of a mesh; external matrices have none to draw: drop --vtu (the mode shapes are in the body file's /modes, the nodes in /mesh/nodes)".into());
    }
    out
}

/// Why each external-matrix option given with a mesh cannot apply; empty when none was given.
pub fn external_only(args: &Args) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(o) = &args.dof_order {
        out.push(format!("--dof-order {o} describes the DOF order of external MatrixMarket matrices (--mass/--stiffness); a mesh is assembled in flexbody's own order: drop --dof-order"));
    }
    if !args.node_sets.is_empty() {
        out.push("--node-sets reads node sets for external matrices (with --nodes); a mesh's node sets are its physical surface groups: drop --node-sets (or add the groups to the mesh)".into());
    }
    out
}
