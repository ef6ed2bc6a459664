//! Rigid-body mass properties from the consistent mass against the analytic values of the steel
//! block [0, 1] × [0, 0.1] × [0, 0.1] m (the consistent mass integrates x_a x_b exactly).

use crate::invariants_support as support;

use faer::Mat;
use flexbody_reduce::invariants::{ffrf_invariants, Mat3};
use support::{load, mat3, rel, steel};

const TOL: f64 = 1e-12;
const SIZE: [f64; 3] = [1.0, 0.1, 0.1];

fn analytic_second_moment(mass: f64) -> Mat3 {
    // ∫ρ x_a x_b dV over the box: m l_a²/3 on the diagonal, m l_a l_b / 4 off it
    let mut s = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            s[a][b] = mass * SIZE[a] * SIZE[b] * if a == b { 1.0 / 3.0 } else { 0.25 };
        }
    }
    s
}

fn check(mesh: &str) {
    let (m, fe) = load(mesh);
    let inv = ffrf_invariants(
        &fe.mass_scalar,
        &m.nodes,
        Mat::<f64>::zeros(3 * m.nodes.len(), 0).as_ref(),
    );
    let mass = steel().density * SIZE[0] * SIZE[1] * SIZE[2];
    let second = analytic_second_moment(mass);
    let tr = second[0][0] + second[1][1] + second[2][2];
    let theta = Mat::from_fn(3, 3, |i, j| if i == j { tr } else { 0.0 } - second[j][i]);
    let com = SIZE.map(|l| l / 2.0);
    let about_com = Mat::from_fn(3, 3, |i, j| {
        if i == j {
            mass * (SIZE[(i + 1) % 3].powi(2) + SIZE[(i + 2) % 3].powi(2)) / 12.0
        } else {
            0.0
        }
    });
    let errs = [
        ("mass", (inv.mass - mass).abs() / mass),
        (
            "COM",
            rel(
                &Mat::from_fn(3, 1, |a, _| inv.centre_of_mass()[a]),
                &Mat::from_fn(3, 1, |a, _| com[a]),
            ),
        ),
        (
            "second moment",
            rel(&mat3(&inv.second_moment), &mat3(&second)),
        ),
        ("Theta (origin corner)", rel(&mat3(&inv.inertia), &theta)),
        // about the COM: cancellation Θ − m(|χ|²I − χχᵀ) loses ~ |Θ|/|Θ_c| ≈ 3.9 in relative accuracy
        (
            "Theta (COM)",
            rel(&mat3(&inv.inertia_about_com()), &about_com),
        ),
    ];
    for (name, e) in errs {
        println!("{mesh:>40} {name:>22}: rel. error {e:.2e}");
        assert!(e < TOL, "{mesh}: {name} error {e:e}");
    }
}

#[test]
fn block_mass_properties_are_exact_for_every_element_type() {
    for mesh in [
        "block_tet4.msh",
        "block_tet10.msh",
        "block_coarse_tet10_gmsh_41_ascii.msh",
        "block_hex8.msh",
        "block_hex20.msh",
        "block_hex27.msh",
        "block_wedge6.msh",
        "block_wedge15.msh",
    ] {
        check(mesh);
    }
}
