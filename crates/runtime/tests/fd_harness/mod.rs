//! The finite-difference harness of the tangent tests (tests/system_tangent.rs,
//! tests/force_element_tangent.rs): a state away from the initial one, directions tangent to
//! every body's internal position constraints, central differences of `System::forces` along
//! them and of the velocities, and the comparison with `System::tangent` — whole, or the load
//! part alone (each body's own `Formulation::forces` / `Formulation::tangent` taken out).
//!
//! A module of the tests' binary (`tests/integration.rs`), used with `use crate::fd_harness;` by
//! the tangent tests; kept apart from tests/support, which the other files use.

use std::path::{Path, PathBuf};

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, ReduceRequest, Silent};
use flexbody_runtime::formulation::{BodyConstraintEval, Formulation, FormulationKind};
use flexbody_runtime::rotation::ep_g_local;
use flexbody_runtime::system::System;
use nalgebra::{DMatrix, DVector, Vector3, Vector4};

/// Number of modes of the reduced test bodies.
pub const MODES: usize = 6;
/// Finite-difference step along a unit direction.
pub const EPS: f64 = 1e-5;

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Reduces `mesh` (a file of data/meshes) of `material` with [`MODES`] free-free modes for the
/// formulations `uses` and the interfaces "left" (RBE2) and "right" (RBE3) into
/// `dir/block.h5`.
pub fn block_file_for(
    dir: &Path,
    mesh: &str,
    material: Material,
    uses: Vec<FormulationKind>,
) -> PathBuf {
    let path = dir.join("block.h5");
    let mut req = ReduceRequest::new(
        root().join("data/meshes").join(mesh),
        &path,
        MODES,
        Materials::uniform(material),
    );
    req.interfaces = vec![
        ("left".to_string(), InterfaceKind::Rbe2),
        ("right".to_string(), InterfaceKind::Rbe3),
    ];
    req.uses = uses;
    reduce(&req, &Silent).expect("reduce the block");
    path
}

/// The coarse tet10 block reduced for `ffrf` with the interfaces "left" (RBE2) and "right"
/// (RBE3).
pub fn block_file(dir: &Path) -> PathBuf {
    block_file_for(
        dir,
        "block_coarse_tet10_gmsh_41_ascii.msh",
        Material::preset("steel").expect("steel preset"),
        vec![FormulationKind::Ffrf],
    )
}

/// True for the bodies whose coordinates are (frame position, Euler parameters, elastic
/// coordinates): rigid, ffrf, ffrf-lumped, ffrf-full.
fn has_euler_parameters(b: &dyn Formulation) -> bool {
    matches!(
        b.kind(),
        FormulationKind::Rigid
            | FormulationKind::Ffrf
            | FormulationKind::FfrfLumped
            | FormulationKind::FfrfFull
    )
}

/// `x` (a body's n-vector) with its component along the rows of the body's internal
/// constraint Jacobian at `q` removed: x − Jᵀ (J Jᵀ)⁻¹ J x.
fn project_tangent(b: &dyn Formulation, q: &[f64], x: &DVector<f64>) -> DVector<f64> {
    let (n, rows) = (b.n_coordinates(), b.n_constraints());
    if rows == 0 {
        return x.clone();
    }
    let mut eval = BodyConstraintEval {
        residual: DVector::zeros(rows),
        jacobian: DMatrix::zeros(rows, n),
        convective: DVector::zeros(rows),
    };
    b.constraints(q, &vec![0.0; n], &mut eval);
    let j = &eval.jacobian;
    let jjt = j * j.transpose();
    let y = jjt
        .lu()
        .solve(&(j * x))
        .expect("independent internal constraint rows");
    x - j.transpose() * y
}

/// A state away from the initial one: every body displaced and turned, the flexible ones
/// deformed, back on their internal position constraints; velocities zero or not (tangent
/// to those constraints).
pub fn state(sys: &System, moving: bool) -> (DVector<f64>, DVector<f64>) {
    let (mut q, _) = sys.initial_state();
    let n = sys.n_coordinates();
    let mut v = DVector::zeros(n);
    for (i, b) in sys.bodies().iter().enumerate() {
        let (o, nb) = (sys.offset(i), b.n_coordinates());
        let s = (i + 1) as f64;
        if has_euler_parameters(b.as_ref()) {
            for k in 0..3 {
                q[o + k] += 0.01 * s * (k as f64 - 1.0);
            }
            let turn = Vector4::new(0.01, 0.05 * s, -0.03, 0.04 * s);
            let th = (Vector4::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6]) + turn).normalize();
            q.rows_mut(o + 3, 4).copy_from(&th);
            for j in 7..nb {
                q[o + j] = 3e-4 * ((j as f64) * 1.7).sin();
            }
            if moving {
                let w_body = Vector3::new(3.0, -2.0 * s, 4.0);
                let td = ep_g_local(&th).transpose() * w_body * 0.25;
                v.rows_mut(o, 3)
                    .copy_from(&Vector3::new(0.5, -0.3 * s, 0.8));
                v.rows_mut(o + 3, 4).copy_from(&td);
                for j in 7..nb {
                    v[o + j] = 0.05 * ((j as f64) * 0.9).cos();
                }
            }
        } else {
            // nodal triples (acf, gcms, linear) or fncf's point, axes and modes: a shift per
            // triple and a small irregular deformation, a translation rate and deformation rates
            for j in 0..nb {
                q[o + j] += 0.01 * s * ((j % 3) as f64 - 1.0) + 3e-4 * ((j as f64) * 1.7).sin();
                if moving {
                    v[o + j] = [0.5, -0.3 * s, 0.8][j % 3] + 0.05 * ((j as f64) * 0.9).cos();
                }
            }
        }
    }
    sys.normalize_positions(q.as_mut_slice());
    for (i, b) in sys.bodies().iter().enumerate() {
        let r = sys.offset(i)..sys.offset(i) + b.n_coordinates();
        if b.n_constraints() > 1 || !has_euler_parameters(b.as_ref()) {
            let vb = project_tangent(
                b.as_ref(),
                &q.as_slice()[r.clone()],
                &v.rows(r.start, r.len()).into_owned(),
            );
            v.rows_mut(r.start, r.len()).copy_from(&vb);
        }
    }
    (q, v)
}

/// Directions tangent to every body's internal position constraints at q. Bodies with Euler
/// parameters and no other internal constraint: unit translations and elastic coordinates and
/// the three body-axis rotations θ' = ½ G_bᵀ eₖ; every other body: each unit coordinate
/// direction projected onto the null space of its constraint Jacobian.
pub fn tangent_directions(sys: &System, q: &DVector<f64>) -> Vec<DVector<f64>> {
    let n = sys.n_coordinates();
    let mut dirs = Vec::new();
    for (i, b) in sys.bodies().iter().enumerate() {
        let (o, nb) = (sys.offset(i), b.n_coordinates());
        if has_euler_parameters(b.as_ref()) && b.n_constraints() == 1 {
            let th = Vector4::new(q[o + 3], q[o + 4], q[o + 5], q[o + 6]);
            for j in (0..3).chain(7..nb) {
                let mut d = DVector::zeros(n);
                d[o + j] = 1.0;
                dirs.push(d);
            }
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = 1.0;
                let mut d = DVector::zeros(n);
                d.rows_mut(o + 3, 4)
                    .copy_from(&(ep_g_local(&th).transpose() * e * 0.5));
                dirs.push(d);
            }
        } else {
            let qb = &q.as_slice()[o..o + nb];
            for j in 0..nb {
                let mut e = DVector::zeros(nb);
                e[j] = 1.0;
                let t = project_tangent(b.as_ref(), qb, &e);
                if t.norm() > 1e-8 {
                    let mut d = DVector::zeros(n);
                    d.rows_mut(o, nb).copy_from(&t);
                    dirs.push(d);
                }
            }
        }
    }
    dirs
}

/// The curve q(s) = (q + s d, then every body put back on its internal position
/// constraints); q'(0) = d for a tangent d.
pub fn on_sphere(sys: &System, q: &DVector<f64>, d: &DVector<f64>, s: f64) -> DVector<f64> {
    let mut c = q + d * s;
    sys.normalize_positions(c.as_mut_slice());
    c
}

/// Fourth-order central first derivative at s = 0 of a vector function.
pub fn fd1(f: impl Fn(f64) -> DVector<f64>, h: f64) -> DVector<f64> {
    (f(-2.0 * h) - f(-h) * 8.0 + f(h) * 8.0 - f(2.0 * h)) / (12.0 * h)
}

/// `System::forces` at (q, q̇), t = 0.
pub fn forces(sys: &System, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    let mut f = vec![0.0; sys.n_coordinates()];
    sys.forces(0.0, q.as_slice(), v.as_slice(), &mut f);
    DVector::from_vec(f)
}

/// Forces of the loads alone: f − Σ f_body.
pub fn load_forces(sys: &System, q: &DVector<f64>, v: &DVector<f64>) -> DVector<f64> {
    let mut f = forces(sys, q, v);
    for (i, b) in sys.bodies().iter().enumerate() {
        let r = sys.offset(i)..sys.offset(i) + b.n_coordinates();
        let mut fb = vec![0.0; r.len()];
        b.forces(
            &q.as_slice()[r.clone()],
            &v.as_slice()[r.clone()],
            &sys.gravity(),
            &mut fb,
        );
        for (k, x) in r.zip(fb) {
            f[k] -= x;
        }
    }
    f
}

/// (K, C) of `System::tangent`, optionally minus every body's own `Formulation::tangent`.
pub fn tangent(
    sys: &System,
    q: &DVector<f64>,
    v: &DVector<f64>,
    loads_only: bool,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = sys.n_coordinates();
    let (mut k, mut c) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    sys.tangent(0.0, q.as_slice(), v.as_slice(), &mut k, &mut c);
    if loads_only {
        for (i, b) in sys.bodies().iter().enumerate() {
            let (o, nb) = (sys.offset(i), b.n_coordinates());
            let (mut kb, mut cb) = (DMatrix::zeros(nb, nb), DMatrix::zeros(nb, nb));
            let r = o..o + nb;
            b.tangent(&q.as_slice()[r.clone()], &v.as_slice()[r], &mut kb, &mut cb);
            let mut ks = k.view_mut((o, o), (nb, nb));
            ks -= &kb;
            let mut cs = c.view_mut((o, o), (nb, nb));
            cs -= &cb;
        }
    }
    (k, c)
}

/// Analytic products and finite differences along a set of directions, with the size of the
/// differences' round-off.
pub struct Comparison {
    /// (analytic · d, finite difference) per direction d.
    pub pairs: Vec<(DVector<f64>, DVector<f64>)>,
    /// Round-off of a finite difference: [`fd_noise`] of the largest value differenced.
    pub noise: f64,
}

/// Round-off of [`fd1`] with step [`EPS`] of a function whose values (or the terms summed
/// into them) reach `magnitude`: the weights (1 + 8 + 8 + 1)/12 times the unit round-off of
/// each value over the step, with a margin of 10 for the sums inside one evaluation.
pub fn fd_noise(magnitude: f64) -> f64 {
    10.0 * 1.5 * f64::EPSILON * magnitude / EPS
}

/// The largest force differenced at (q, q̇): max of ‖f‖∞ and every body's ‖f_body‖∞ (the load
/// forces are their difference).
fn force_magnitude(sys: &System, q: &DVector<f64>, v: &DVector<f64>) -> f64 {
    let mut m = forces(sys, q, v).amax();
    for (i, b) in sys.bodies().iter().enumerate() {
        let r = sys.offset(i)..sys.offset(i) + b.n_coordinates();
        let mut fb = vec![0.0; r.len()];
        b.forces(
            &q.as_slice()[r.clone()],
            &v.as_slice()[r],
            &sys.gravity(),
            &mut fb,
        );
        m = fb.iter().fold(m, |m, x| m.max(x.abs()));
    }
    m
}

/// Largest relative error ‖analytic·d − fd‖ / ‖fd‖ over the directions, printed as measured
/// and without the part of each difference within the round-off [`Comparison::noise`]; the
/// latter is checked against `tol` and returned.
pub fn worst(what: &str, c: &Comparison, tol: f64) -> f64 {
    let (mut raw, mut err) = (0.0f64, 0.0f64);
    let mut size = 0.0f64;
    for (_, b) in &c.pairs {
        size = size.max(b.norm());
    }
    for (a, b) in &c.pairs {
        // relative to the direction's own column, floored at 1e-9 of the largest column so that
        // columns that are (nearly) zero are judged absolutely
        let scale = b.norm().max(1e-9 * size);
        let diff = (a - b).norm();
        raw = raw.max(diff / scale);
        err = err.max((diff - c.noise).max(0.0) / scale);
    }
    println!(
        "{what}: worst relative error {raw:.3e}, {err:.3e} beyond the round-off of the \
         differences ({:.1e} of the largest column {size:.3e}), over {} directions (tolerance \
         {tol:.0e})",
        c.noise / size.max(f64::MIN_POSITIVE),
        c.pairs.len()
    );
    assert!(err <= tol, "{what}: {err:.3e} > {tol:.0e}");
    err
}

/// −∂f/∂q along the tangent directions against `System::tangent` (the load part only when
/// `loads_only`) at the state given.
pub fn stiffness_pairs(
    sys: &System,
    q: &DVector<f64>,
    v: &DVector<f64>,
    loads_only: bool,
) -> Comparison {
    let (k, _) = tangent(sys, q, v, loads_only);
    let f = |qq: &DVector<f64>| {
        if loads_only {
            load_forces(sys, qq, v)
        } else {
            forces(sys, qq, v)
        }
    };
    let pairs = tangent_directions(sys, q)
        .into_iter()
        .map(|d| (&k * &d, -fd1(|s| f(&on_sphere(sys, q, &d, s)), EPS)))
        .collect();
    Comparison {
        pairs,
        noise: fd_noise(force_magnitude(sys, q, v)),
    }
}

/// −∂f/∂q̇ along every unit velocity direction against the damping matrix of
/// `System::tangent` (the load part only when `loads_only`) at the state given.
pub fn damping_pairs(
    sys: &System,
    q: &DVector<f64>,
    v: &DVector<f64>,
    loads_only: bool,
) -> Comparison {
    let (_, c) = tangent(sys, q, v, loads_only);
    let f = |vv: &DVector<f64>| {
        if loads_only {
            load_forces(sys, q, vv)
        } else {
            forces(sys, q, vv)
        }
    };
    let n = sys.n_coordinates();
    let pairs = (0..n)
        .map(|j| {
            let mut d = DVector::zeros(n);
            d[j] = 1.0;
            (&c * &d, -fd1(|s| f(&(v + &d * s)), EPS))
        })
        .collect();
    Comparison {
        pairs,
        noise: fd_noise(force_magnitude(sys, q, v)),
    }
}
