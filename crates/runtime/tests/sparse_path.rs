//! The sparse evaluation path (used when a body is stored sparsely) gives the same motion as the
//! dense one: the same rigid bodies, joint and spring-damper, once as they are (dense) and once
//! wrapped so that they offer `SparseBody` (the system then uses `mass_times`,
//! `iteration_matrix`, `marker_load_tangent_triplets` and the bordered sparse solve: positions in
//! the sparse LU block, Euler parameters and multipliers in the Schur-complement border).

use flexbody_runtime::force::SpringDamper;
use flexbody_runtime::formulation::{
    capability, rigid_body, BodyConstraintEval, BodyConstraints, BodyEnergy, BodyMarkers,
    Formulation, FormulationKind, InitialState, SparseBody, Triplets,
};
use flexbody_runtime::integrator::{initial_accelerations, GeneralizedAlpha, Settings};
use flexbody_runtime::joint::{joint_frames_for_axis, GenericJoint};
use flexbody_runtime::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};
use flexbody_runtime::rotation::axis_angle;
use flexbody_runtime::system::{JointEntry, LoadEntry, MarkerRef, System};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// A body that claims sparse storage and forwards everything else.
struct AsSparse(Box<dyn Formulation>);

impl Formulation for AsSparse {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn kind(&self) -> FormulationKind {
        self.0.kind()
    }
    fn n_coordinates(&self) -> usize {
        self.0.n_coordinates()
    }
    fn sparse(&self) -> Option<&dyn SparseBody> {
        Some(self)
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        self.0.initial_state()
    }
    fn coordinate_scales(&self) -> DVector<f64> {
        self.0.coordinate_scales()
    }
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        self.0.mass(q, out)
    }
    fn forces(&self, q: &[f64], v: &[f64], g: &Vector3<f64>, out: &mut [f64]) {
        self.0.forces(q, v, g, out)
    }
    fn tangent(&self, q: &[f64], v: &[f64], k: &mut DMatrix<f64>, c: &mut DMatrix<f64>) {
        self.0.tangent(q, v, k, c)
    }
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        self.0.modal_coordinates(q)
    }
    fn energy(&self, q: &[f64], v: &[f64], g: &Vector3<f64>) -> BodyEnergy {
        self.0.energy(q, v, g)
    }
    fn damping_power(&self, q: &[f64], v: &[f64]) -> f64 {
        self.0.damping_power(q, v)
    }
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        self.0.momentum(q, v)
    }
}

impl BodyConstraints for AsSparse {
    fn n_constraints(&self) -> usize {
        self.0.n_constraints()
    }
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval) {
        self.0.constraints(q, v, out)
    }
    fn normalize_position(&self, q: &mut [f64]) {
        self.0.normalize_position(q)
    }
}

impl BodyMarkers for AsSparse {
    fn add_marker(
        &mut self,
        spec: &MarkerSpec,
    ) -> Result<usize, flexbody_runtime::error::RuntimeError> {
        self.0.add_marker(spec)
    }
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    ) {
        self.0.marker(id, q, v, kin, jac)
    }
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        f: &Vector3<f64>,
        t: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        self.0.marker_load_tangent(id, q, f, t, out)
    }
    fn marker_velocity_tangent(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        self.0.marker_velocity_tangent(id, q, v)
    }
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64> {
        self.0.marker_local_displacement(id, q)
    }
}

/// The sparse products from the wrapped body's dense matrices.
impl SparseBody for AsSparse {
    fn mass_times(&self, q: &[f64], a: &[f64], out: &mut [f64]) {
        capability::dense_mass_times(self.0.as_ref(), q, a, out)
    }
    fn iteration_matrix(
        &self,
        q: &[f64],
        v: &[f64],
        coeffs: [f64; 3],
        offset: usize,
        out: &mut Triplets,
    ) {
        capability::iteration_triplets(self.0.as_ref(), q, v, coeffs, offset, out)
    }
    fn marker_load_tangent_triplets(
        &self,
        id: usize,
        q: &[f64],
        f: &Vector3<f64>,
        t: &Vector3<f64>,
        offset: usize,
        scale: f64,
        out: &mut Triplets,
    ) {
        capability::marker_load_tangent_triplets(self.0.as_ref(), id, q, f, t, offset, scale, out)
    }
    fn dense_coordinates(&self) -> Vec<usize> {
        // the Euler parameters (their mass block has rank 3 of 4); the positions go to the
        // sparse block, so both halves of the bordered solve are exercised
        (3..7).collect()
    }
}

/// Two rigid links: a pendulum on a hinge and a free second body hanging from its tip on a
/// spring-damper (so loads with configuration- and velocity-dependent tangents are exercised).
fn system(sparse: bool) -> System {
    let wrap = |b: Box<dyn Formulation>| -> Box<dyn Formulation> {
        if sparse {
            Box::new(AsSparse(b))
        } else {
            b
        }
    };
    let rot = axis_angle(&Vector3::z(), -0.9);
    let link = rigid_body(
        "link",
        2.0,
        Vector3::new(0.5, 0.0, 0.0),
        Matrix3::from_diagonal(&Vector3::new(0.01, 0.05, 0.05)),
        &InitialState {
            rotation: rot,
            ..InitialState::default()
        },
    )
    .unwrap();
    let bob = rigid_body(
        "bob",
        0.5,
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(0.002, 0.002, 0.002)),
        &InitialState {
            position: rot * Vector3::new(1.0, 0.0, 0.0) + Vector3::new(0.1, -0.3, 0.05),
            velocity: Vector3::new(0.2, 0.0, -0.1),
            angular_velocity: Vector3::new(0.0, 1.0, 2.0),
            ..InitialState::default()
        },
    )
    .unwrap();
    let mut sys = System::new();
    sys.set_gravity(Vector3::new(0.0, -9.81, 0.0));
    let a = sys.add_body(wrap(Box::new(link))).unwrap();
    let b = sys.add_body(wrap(Box::new(bob))).unwrap();
    let frame = |p: Vector3<f64>| MarkerSpec::Frame {
        point: p,
        orientation: Matrix3::identity(),
    };
    let hinge = sys.add_marker(a, &frame(Vector3::zeros())).unwrap();
    let tip = sys
        .add_marker(a, &frame(Vector3::new(1.0, 0.0, 0.0)))
        .unwrap();
    let eye = sys
        .add_marker(b, &frame(Vector3::new(0.0, 0.02, 0.0)))
        .unwrap();
    let (f0, f1) = joint_frames_for_axis(&Vector3::z(), &Matrix3::identity(), &rot).unwrap();
    sys.add_joint(JointEntry {
        name: "hinge".into(),
        constraint: Box::new(GenericJoint::revolute(f0, f1, 1.0).unwrap()),
        markers: [
            MarkerRef::ground(Vector3::zeros(), Matrix3::identity()),
            hinge,
        ],
    })
    .unwrap();
    sys.add_load(LoadEntry {
        name: "spring".into(),
        load: Box::new(SpringDamper::new(400.0, 2.0, 0.25).unwrap()),
        markers: vec![tip, eye],
    })
    .unwrap();
    sys
}

fn trajectory(sparse: bool) -> (Vec<DVector<f64>>, u64) {
    let sys = system(sparse);
    assert_eq!(sys.is_sparse(), sparse);
    let settings = Settings {
        step: 2e-3,
        end_time: 1.0,
        rho_inf: 0.7,
        tolerance: 1e-12,
        ..Settings::default()
    };
    let (q, v) = sys.initial_state();
    let mut state = initial_accelerations(&sys, 0.0, q, v).unwrap();
    let mut ga = GeneralizedAlpha::new(settings.clone(), &sys, &state);
    let mut out = vec![state.q.clone()];
    while state.time < settings.end_time - 1e-12 {
        ga.step(&sys, &mut state).unwrap();
        out.push(state.q.clone());
    }
    (out, ga.stats().newton_iterations)
}

#[test]
fn sparse_path_reproduces_the_dense_one() {
    let (dense, it_d) = trajectory(false);
    let (sparse, it_s) = trajectory(true);
    assert_eq!(dense.len(), sparse.len());
    let motion = dense
        .iter()
        .map(|q| (q - &dense[0]).amax())
        .fold(0.0, f64::max);
    let diff = dense
        .iter()
        .zip(&sparse)
        .map(|(a, b)| (a - b).amax())
        .fold(0.0, f64::max);
    println!(
        "sparse vs dense: max |Δq| = {diff:.3e} (motion {motion:.3e}), Newton iterations {it_d} / {it_s}"
    );
    assert!(motion > 0.1, "the scene must move: {motion}");
    assert!(diff <= 1e-9 * motion, "sparse path differs: {diff:.3e}");
}
