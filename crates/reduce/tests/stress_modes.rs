//! Stress modes on the block meshes: exact uniform tension on every element type, the
//! clamped bar away from its ends, the free-body static mode of an axial tip force (linear σxx),
//! and linearity in the modal coordinates.

use std::path::PathBuf;

use faer::Mat;
use flexbody_io::Mesh;
use flexbody_reduce::assembly::{assemble, FeMatrices};
use flexbody_reduce::eigen::{free_free_modes, EigenOptions};
use flexbody_reduce::interface::{interface_from_mesh, Interface, InterfaceKind, WeightRule};
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::modes::static_::{solve_supported, static_modes};
use flexbody_reduce::modes::stress::{stress_modes, StressError};

/// Axial force, N; the block's cross-section is 0.1 m × 0.1 m.
const FORCE: f64 = 1.0e4;
const AREA: f64 = 0.01;

fn steel() -> Materials {
    Materials::uniform(Material::preset("steel").expect("steel"))
}

fn block(name: &str) -> (Mesh, FeMatrices) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    let mesh = flexbody_io::msh::read_msh(&path).expect("mesh");
    let fe = assemble(&mesh, &steel()).expect("assembly");
    (mesh, fe)
}

/// `right` with consistent weights ∫N_i dA / A: f_j = F w_j e_x is the consistent nodal load
/// of a uniform traction F/A.
fn right_consistent(mesh: &Mesh) -> Interface {
    interface_from_mesh(mesh, "right", InterfaceKind::Rbe3, WeightRule::Consistent).expect("right")
}

fn axial_load(mesh: &Mesh) -> Mat<f64> {
    let itf = right_consistent(mesh);
    let mut f = Mat::<f64>::zeros(3 * mesh.nodes.len(), 1);
    for (&a, &w) in itf.nodes.iter().zip(&itf.weights) {
        f[(3 * a as usize, 0)] += FORCE * w;
    }
    f
}

fn nearest(mesh: &Mesh, p: [f64; 3]) -> usize {
    let d = |x: [f64; 3]| (x[0] - p[0]).powi(2) + (x[1] - p[1]).powi(2) + (x[2] - p[2]).powi(2);
    (0..mesh.nodes.len())
        .min_by(|&a, &b| d(mesh.nodes[a]).total_cmp(&d(mesh.nodes[b])))
        .expect("nodes")
}

/// (max |σxx/σ0 − 1|, max |other components| / σ0) over the nodes selected by `keep`, with
/// σ0 = `sigma0(x)`.
fn stress_errors(
    mesh: &Mesh,
    u: &Mat<f64>,
    keep: impl Fn([f64; 3]) -> bool,
    sigma0: impl Fn([f64; 3]) -> f64,
) -> (f64, f64, usize) {
    let s = stress_modes(mesh, &steel(), u.as_ref()).expect("stress");
    let scale = FORCE / AREA;
    let (mut exx, mut eoth, mut count) = (0.0f64, 0.0f64, 0);
    for (i, &x) in mesh.nodes.iter().enumerate() {
        if !keep(x) {
            continue;
        }
        count += 1;
        let v = s.at(i, 0);
        exx = exx.max((v[0] - sigma0(x)).abs() / scale);
        for &c in &v[1..] {
            eoth = eoth.max(c.abs() / scale);
        }
    }
    (exx, eoth, count)
}

/// Uniform tension with minimal supports (ux on the whole left face; uy, uz at (0,0,0); uz at
/// (0,0.1,0)), so Poisson contraction is free and the exact solution is linear: σxx = F/A at
/// every node, all other components 0, on every element type.
#[test]
fn uniform_tension_is_exact_on_every_element_type() {
    for name in [
        "block_tet4.msh",
        "block_tet10.msh",
        "block_hex8.msh",
        "block_hex20.msh",
        "block_hex27.msh",
        "block_wedge6.msh",
        "block_wedge15.msh",
    ] {
        let (mesh, fe) = block(name);
        let mut fixed: Vec<usize> = mesh.node_sets["left"]
            .iter()
            .map(|&a| 3 * a as usize)
            .collect();
        let a = nearest(&mesh, [0.0, 0.0, 0.0]);
        let b = nearest(&mesh, [0.0, 0.1, 0.0]);
        fixed.extend([3 * a + 1, 3 * a + 2, 3 * b + 2]);
        let u = solve_supported(&fe.stiffness, &fixed, axial_load(&mesh).as_ref()).expect("solve");
        let (exx, eoth, count) = stress_errors(&mesh, &u, |_| true, |_| FORCE / AREA);
        println!("{name}: {count} nodes, max |σxx/(F/A) − 1| = {exx:.2e}, max |other|/(F/A) = {eoth:.2e}");
        assert!(exx < 1e-9 && eoth < 1e-9, "{name}: {exx:e} {eoth:e}");
    }
}

/// Clamped left face (all DOFs): σxx = F/A away from the ends (|x − 0.5| < 0.3) up to the
/// discretisation error of the end effect.
#[test]
fn clamped_bar_has_uniform_stress_away_from_the_ends() {
    for (name, tol) in [("block_tet10.msh", 2e-4), ("block_hex20.msh", 2e-3)] {
        let (mesh, fe) = block(name);
        let fixed: Vec<usize> = mesh.node_sets["left"]
            .iter()
            .flat_map(|&a| (0..3).map(move |c| 3 * a as usize + c))
            .collect();
        let u = solve_supported(&fe.stiffness, &fixed, axial_load(&mesh).as_ref()).expect("solve");
        let (exx, eoth, count) =
            stress_errors(&mesh, &u, |x| (x[0] - 0.5).abs() < 0.3, |_| FORCE / AREA);
        let (exx_all, _, _) = stress_errors(&mesh, &u, |_| true, |_| FORCE / AREA);
        println!(
            "{name} clamped: {count} nodes with |x−0.5|<0.3: max |σxx/(F/A) − 1| = {exx:.2e}, \
             max |other|/(F/A) = {eoth:.2e}; over all nodes (end effect) {exx_all:.2e}"
        );
        assert!(exx < tol && eoth < tol, "{name}: {exx:e} {eoth:e}");
        assert!(exx_all > 10.0 * exx, "{name}: no end effect visible?");
    }
}

/// The free-body static mode of an axial unit force on `right` (inertia relief) has
/// σxx = (F/A)·x/L exactly (quadratic displacement): reproduced to round-off on the quadratic
/// meshes — static modes and stress modes together.
#[test]
fn free_body_axial_static_mode_has_linear_stress() {
    for name in [
        "block_tet10.msh",
        "block_hex20.msh",
        "block_hex27.msh",
        "block_wedge15.msh",
    ] {
        let (mesh, fe) = block(name);
        let st = static_modes(&fe, &mesh.nodes, &right_consistent(&mesh)).expect("static");
        let u = Mat::from_fn(st.vectors.nrows(), 1, |r, _| FORCE * st.vectors[(r, 0)]);
        let (exx, eoth, _) = stress_errors(&mesh, &u, |_| true, |x| FORCE / AREA * x[0]);
        println!("{name}: free-body axial static mode: max |σxx − F x/(A L)|/(F/A) = {exx:.2e}, other {eoth:.2e}");
        assert!(exx < 1e-9 && eoth < 1e-9, "{name}: {exx:e} {eoth:e}");
    }
}

/// Stress of a combination Φc equals the combination Σ c_j S_j of the stress modes.
#[test]
fn stress_is_linear_in_the_modal_coordinates() {
    let (mesh, fe) = block("block_hex20.msh");
    let eo = EigenOptions {
        n_modes: 8,
        ..Default::default()
    };
    let eig = free_free_modes(&fe.stiffness, &fe.mass_scalar, &eo).expect("eigen");
    let m = eig.vectors.ncols();
    let s = stress_modes(&mesh, &steel(), eig.vectors.as_ref()).expect("stress modes");
    assert_eq!((s.n_nodes, s.n_modes), (mesh.nodes.len(), m));
    assert_eq!(s.multi_region_nodes, 0);
    let c: Vec<f64> = (0..m).map(|j| (j as f64 * 0.7 + 0.3).sin()).collect();
    let u = Mat::from_fn(eig.vectors.nrows(), 1, |r, _| {
        (0..m).map(|j| c[j] * eig.vectors[(r, j)]).sum()
    });
    let sc = stress_modes(&mesh, &steel(), u.as_ref()).expect("stress");
    let (mut err, mut size) = (0.0f64, 0.0f64);
    for i in 0..mesh.nodes.len() {
        let direct = sc.at(i, 0);
        for (k, &d) in direct.iter().enumerate() {
            let combo: f64 = (0..m).map(|j| c[j] * s.at(i, j)[k]).sum();
            err = err.max((combo - d).abs());
            size = size.max(d.abs());
        }
    }
    println!(
        "linearity: max |Σ c_j S_j − S(Φc)| / max|S| = {:.2e}",
        err / size
    );
    assert!(size > 0.0 && err < 1e-12 * size);
}

/// Two material regions (the hex8 block split at x = 0.5, E differing by 3×): under the uniform
/// displacement gradient u = ε x e_x every node carries its own region's σxx = (λ+2μ)ε; the nodes
/// on the interface plane are not averaged across it but take the first region's value (equal
/// attached volumes: the tie goes to the region met first).
#[test]
fn stress_is_not_averaged_across_material_regions() {
    let (mut mesh, _) = block("block_hex8.msh");
    let whole = mesh.volumes.remove(0);
    assert!(mesh.volumes.is_empty());
    let k = whole.kind.node_count();
    let (mut a, mut b) = (whole.clone(), whole.clone());
    a.group = "a".into();
    b.group = "b".into();
    for blk in [&mut a, &mut b] {
        blk.tags.clear();
        blk.connectivity.clear();
    }
    for e in 0..whole.len() {
        let conn = whole.element(e);
        let xc = conn.iter().map(|&i| mesh.nodes[i as usize][0]).sum::<f64>() / k as f64;
        let blk = if xc < 0.5 { &mut a } else { &mut b };
        blk.tags.push(whole.tags[e]);
        blk.connectivity.extend_from_slice(conn);
    }
    mesh.volumes = vec![a, b];
    let soft = Material {
        youngs_modulus: 7.0e10,
        ..Material::preset("steel").expect("steel")
    };
    let materials = steel().with_region("b", soft);
    let eps = 1e-4;
    let u = Mat::from_fn(3 * mesh.nodes.len(), 1, |r, _| {
        if r % 3 == 0 {
            eps * mesh.nodes[r / 3][0]
        } else {
            0.0
        }
    });
    let s = stress_modes(&mesh, &materials, u.as_ref()).expect("stress");
    let axial = |m: &Material| (m.lame_lambda() + 2.0 * m.lame_mu()) * eps;
    let (sa, sb) = (axial(&steel().default), axial(&soft));
    let mut interface_nodes = 0;
    let mut worst = 0.0f64;
    for (i, x) in mesh.nodes.iter().enumerate() {
        let want = if x[0] <= 0.5 + 1e-12 { sa } else { sb };
        if (x[0] - 0.5).abs() < 1e-12 {
            interface_nodes += 1;
        }
        worst = worst.max((s.at(i, 0)[0] - want).abs() / sa);
    }
    println!(
        "two regions: {} interface nodes (counted {}), max |σxx − own region| / σa = {worst:.2e} (σa/σb = {:.2})",
        interface_nodes,
        s.multi_region_nodes,
        sa / sb
    );
    assert_eq!(s.multi_region_nodes, interface_nodes);
    assert!(interface_nodes == 9 && worst < 1e-12);
}

/// A basis whose row count is not 3n is a clear error.
#[test]
fn bad_basis_shape_is_an_error() {
    let (mesh, _) = block("block_hex8.msh");
    let u = Mat::<f64>::zeros(3 * mesh.nodes.len() - 3, 2);
    let err = stress_modes(&mesh, &steel(), u.as_ref()).expect_err("shape");
    assert!(matches!(err, StressError::Shape { .. }), "{err}");
    println!("{err}");
}
