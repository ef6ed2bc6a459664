//! Issue 7 item 3: a 0.1 kg point mass at a node (block_hex8, steel) shifts the total mass, the
//! centre of mass and the inertia exactly as the analytic point-mass formulas say, and the
//! free-free frequencies as a dense solve of the modified matrices predicts. A mass on a node
//! set is distributed by the set's weights.

use crate::external_support as support;

use faer::Mat;
use flexbody_reduce::assembly::expand_mass;
use flexbody_reduce::eigen::{free_free_modes, EigenOptions};
use flexbody_reduce::external::{
    import_matrices, parse_added_mass, resolve_added_mass, to_coo, CheckTolerances, DofMap,
    ExternalBody,
};
use flexbody_reduce::invariants::ffrf_invariants;
use support::{dense_eigenvalues, dense_mass_bar, load, max_rel};

const KG: f64 = 0.1;

fn body_of(name: &str) -> (flexbody_io::Mesh, ExternalBody) {
    let (mesh, fe) = load(name);
    let n = mesh.nodes.len();
    let body = import_matrices(
        &to_coo(&expand_mass(&fe.mass_scalar)),
        &to_coo(&fe.stiffness),
        mesh.nodes.clone(),
        mesh.node_sets.clone(),
        &DofMap::interleaved(n),
        &CheckTolerances::default(),
    )
    .expect("import");
    (mesh, body)
}

#[test]
fn point_mass_at_a_node_shifts_mass_properties_and_frequencies() {
    let (_, mut body) = body_of("block_hex8.msh");
    let n = body.nodes.len();
    // the node farthest from the origin (a corner), so the shifts are large
    let norm = |x: &[f64; 3]| x.iter().map(|v| v * v).sum::<f64>();
    let p = (0..n)
        .max_by(|&a, &b| norm(&body.nodes[a]).total_cmp(&norm(&body.nodes[b])))
        .unwrap();
    let xp = body.nodes[p];
    let none = Mat::<f64>::zeros(3 * n, 0);
    let before = ffrf_invariants(&body.mass_scalar, &body.nodes, none.as_ref());

    let (target, kg) = parse_added_mass(&format!("{p}:{KG}")).expect("spec");
    let added = resolve_added_mass(&target, kg, n, &body.node_sets, &body.set_weights, None)
        .expect("resolve");
    assert_eq!(
        (added.nodes.clone(), added.weights.clone()),
        (vec![p as u32], vec![1.0])
    );
    body.add_mass(added);
    assert_eq!(body.added_masses.len(), 1);
    let after = ffrf_invariants(&body.mass_scalar, &body.nodes, none.as_ref());

    // analytic: m' = m + μ, (mχ)' = mχ + μ x_p, Θ' = Θ + μ (|x_p|² I − x_p x_pᵀ) about the origin
    let m1 = before.mass + KG;
    assert!(
        (after.mass - m1).abs() <= 1e-14 * m1,
        "mass {} vs {m1}",
        after.mass
    );
    let chi_want: Vec<f64> = (0..3)
        .map(|a| (before.first_moment[a] + KG * xp[a]) / m1)
        .collect();
    let chi = after.centre_of_mass();
    let l = norm(&xp).sqrt();
    for a in 0..3 {
        assert!(
            (chi[a] - chi_want[a]).abs() <= 1e-14 * l,
            "COM {a}: {} vs {}",
            chi[a],
            chi_want[a]
        );
    }
    let r2 = norm(&xp);
    let tr: f64 = (0..3).map(|a| before.inertia[a][a]).sum();
    let mut dev = 0.0f64;
    for a in 0..3 {
        for b in 0..3 {
            let want = before.inertia[a][b] + KG * (if a == b { r2 } else { 0.0 } - xp[a] * xp[b]);
            dev = dev.max((after.inertia[a][b] - want).abs() / tr);
        }
    }
    assert!(dev <= 1e-14, "inertia deviation {dev:e}");
    println!(
        "node {p} at {xp:?}: mass {:.6} → {:.6} kg, COM shift {:.3e} m, inertia deviation {dev:.1e}",
        before.mass,
        after.mass,
        ((0..3).map(|a| (chi[a] - before.centre_of_mass()[a]).powi(2)).sum::<f64>()).sqrt()
    );

    // frequencies against a dense solve of the modified pencil (rigid modes skipped)
    let opts = EigenOptions {
        n_modes: 10,
        ..Default::default()
    };
    let modes = free_free_modes(&body.stiffness, &body.mass_scalar, &opts).expect("modes");
    let dense = dense_eigenvalues(
        &body.stiffness.as_ref().to_dense(),
        &dense_mass_bar(&body.mass_scalar),
    );
    let m = modes.eigenvalues.len().min(10);
    let rel = max_rel(&modes.eigenvalues[..m], &dense[6..6 + m]);
    println!(
        "eigenvalues vs dense: max rel {rel:.2e}; λ₇ {:.6e} (dense {:.6e})",
        modes.eigenvalues[0], dense[6]
    );
    assert!(rel <= 1e-9, "eigenvalues deviate {rel:e}");
    // and they did move: the unmodified first elastic eigenvalue differs
    let (_, plain) = body_of("block_hex8.msh");
    let base = free_free_modes(&plain.stiffness, &plain.mass_scalar, &opts).expect("modes");
    let shift = (modes.eigenvalues[0] - base.eigenvalues[0]).abs() / base.eigenvalues[0];
    println!("first elastic eigenvalue shift {shift:.3e}");
    assert!(
        shift > 1e-4,
        "the point mass did not shift the frequencies ({shift:e})"
    );
}

#[test]
fn mass_on_a_set_uses_surface_weights_with_a_mesh_and_equal_weights_without() {
    let (mesh, mut body) = body_of("block_hex8.msh");
    let (name, nodes) = mesh
        .node_sets
        .iter()
        .next()
        .expect("the mesh has node sets");
    let n = body.nodes.len();
    let m0 = body.total_mass();
    let none = Mat::<f64>::zeros(3 * n, 0);
    let first0 = ffrf_invariants(&body.mass_scalar, &body.nodes, none.as_ref()).first_moment;

    let weighted = resolve_added_mass(name, KG, n, &body.node_sets, &body.set_weights, Some(&mesh))
        .expect("weighted");
    let equal =
        resolve_added_mass(name, KG, n, &body.node_sets, &body.set_weights, None).expect("equal");
    assert_eq!(&equal.nodes, nodes);
    assert!(equal.weights.iter().all(|&w| w == 1.0 / nodes.len() as f64));
    let sum: f64 = weighted.weights.iter().sum();
    assert!((sum - 1.0).abs() < 1e-12, "weights sum {sum}");
    assert!(
        weighted
            .weights
            .iter()
            .any(|&w| (w - equal.weights[0]).abs() > 1e-6),
        "area weights are not all equal on a hex8 face set"
    );

    body.add_mass(weighted.clone());
    assert!((body.total_mass() - (m0 + KG)).abs() <= 1e-14 * m0);
    let first = ffrf_invariants(&body.mass_scalar, &body.nodes, none.as_ref()).first_moment;
    for a in 0..3 {
        let want = first0[a]
            + KG * weighted
                .nodes
                .iter()
                .zip(&weighted.weights)
                .map(|(&i, &w)| w * body.nodes[i as usize][a])
                .sum::<f64>();
        assert!((first[a] - want).abs() <= 1e-14 * m0, "first moment {a}");
    }
    // M̄ = M_s ⊗ I₃ (docs/theory.md §1.2) still holds: the kron structure is untouched by isotropic
    // point masses
    assert_eq!(body.added_masses[0].target, *name);
}

#[test]
fn bad_added_mass_specifications_are_refused() {
    let (_, body) = body_of("block_hex8.msh");
    let n = body.nodes.len();
    for (spec, needle) in [
        ("12", "expected NODE_OR_SET:KG"),
        ("12:abc", "not a number"),
        ("12:-1", "positive"),
        (":1", "no node index"),
    ] {
        let e = parse_added_mass(spec).unwrap_err().to_string();
        assert!(e.contains(needle), "{spec}: {e}");
    }
    let e = resolve_added_mass(
        &n.to_string(),
        1.0,
        n,
        &body.node_sets,
        &body.set_weights,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("out of range"), "{e}");
    let e = resolve_added_mass("nowhere", 1.0, n, &body.node_sets, &body.set_weights, None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no node set 'nowhere'"), "{e}");
}
