//! [`ReferenceBody`]: any [`Kinematics`] as a runtime body, through the generic evaluator
//! (docs/theory.md §2.4). Exact but slow (dense, O(n_q²) kinematics evaluations per tangent):
//! for small meshes, new formulations before their fast path, and checks.

use nalgebra::{DMatrix, DVector, Vector3};

use super::evaluator as ev;
use super::kinematics::Kinematics;
use crate::error::RuntimeError;
use crate::formulation::{BodyConstraintEval, BodyEnergy, Formulation, FormulationKind};
use crate::formulation::{BodyConstraints, BodyMarkers};
use crate::marker::{MarkerJacobian, MarkerKinematics, MarkerSpec};

/// A body of the unified EOM evaluated by the reference path from its kinematics alone.
pub struct ReferenceBody<K: Kinematics> {
    name: String,
    kin: K,
    q0: DVector<f64>,
    v0: DVector<f64>,
    scales: DVector<f64>,
}

impl<K: Kinematics> ReferenceBody<K> {
    /// The body `name` with kinematics `kin`, starting at coordinates `q0` with velocities
    /// `v0` (n_q each; the internal constraints should hold). Errors name the wrong length.
    pub fn new(
        name: &str,
        kin: K,
        q0: Vec<f64>,
        v0: Vec<f64>,
    ) -> Result<ReferenceBody<K>, RuntimeError> {
        let n = kin.n_coordinates();
        if q0.len() != n || v0.len() != n {
            return Err(RuntimeError::Body {
                body: name.to_string(),
                what: format!(
                    "initial coordinates have {} entries and velocities {}, the {} kinematics has {n} coordinates",
                    q0.len(),
                    v0.len(),
                    kin.kind()
                ),
            });
        }
        Ok(ReferenceBody {
            name: name.to_string(),
            scales: DVector::from_element(n, 1.0),
            kin,
            q0: DVector::from_vec(q0),
            v0: DVector::from_vec(v0),
        })
    }

    /// The kinematics.
    pub fn kinematics(&self) -> &K {
        &self.kin
    }

    /// Newton's characteristic magnitude of each coordinate (default 1 each).
    pub fn set_coordinate_scales(&mut self, scales: DVector<f64>) {
        self.scales = scales;
    }

    /// Minimum-norm Gauss–Newton steps onto g(q) = 0 (a few; exact for linear rows).
    fn project_position(&self, q: &mut [f64]) {
        if self.kin.n_constraints() == 0 {
            return;
        }
        for _ in 0..3 {
            let c = ev::constraints(&self.kin, q, &vec![0.0; q.len()]);
            let jjt = &c.jacobian * c.jacobian.transpose();
            let Some(y) = jjt.lu().solve(&c.residual) else {
                return;
            };
            let dq = c.jacobian.transpose() * y;
            for (x, d) in q.iter_mut().zip(dq.iter()) {
                *x -= d;
            }
        }
    }
}

impl<K: Kinematics> Formulation for ReferenceBody<K> {
    fn name(&self) -> &str {
        &self.name
    }
    fn kind(&self) -> FormulationKind {
        self.kin.kind()
    }
    fn n_coordinates(&self) -> usize {
        self.kin.n_coordinates()
    }
    fn initial_state(&self) -> (DVector<f64>, DVector<f64>) {
        (self.q0.clone(), self.v0.clone())
    }
    fn coordinate_scales(&self) -> DVector<f64> {
        self.scales.clone()
    }
    fn mass(&self, q: &[f64], out: &mut DMatrix<f64>) {
        out.copy_from(&ev::mass(&self.kin, q));
    }
    fn forces(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>, out: &mut [f64]) {
        out.copy_from_slice(ev::forces(&self.kin, q, v, gravity).total().as_slice());
    }
    fn tangent(
        &self,
        q: &[f64],
        v: &[f64],
        stiffness: &mut DMatrix<f64>,
        damping: &mut DMatrix<f64>,
    ) {
        // the body's own gravity is not known here (the trait passes none): its q-derivative
        // is left out, everything else is exact (a partial stiffness)
        let (k, c) = ev::tangent(&self.kin, q, v, &Vector3::zeros());
        *stiffness += k;
        *damping += c;
    }
    fn modal_coordinates<'a>(&self, q: &'a [f64]) -> &'a [f64] {
        &q[self.kin.modal_range()]
    }
    fn energy(&self, q: &[f64], v: &[f64], gravity: &Vector3<f64>) -> BodyEnergy {
        ev::energy(&self.kin, q, v, gravity)
    }
    fn damping_power(&self, q: &[f64], v: &[f64]) -> f64 {
        let f = ev::forces(&self.kin, q, v, &Vector3::zeros());
        -f.damping.dot(&DVector::from_column_slice(v))
    }
    fn momentum(&self, q: &[f64], v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        ev::momentum(&self.kin, q, v)
    }
}

impl<K: Kinematics> BodyConstraints for ReferenceBody<K> {
    fn n_constraints(&self) -> usize {
        self.kin.n_constraints()
    }
    fn constraints(&self, q: &[f64], v: &[f64], out: &mut BodyConstraintEval) {
        *out = ev::constraints(&self.kin, q, v);
    }
    fn normalize_position(&self, q: &mut [f64]) {
        self.project_position(q);
    }
}

impl<K: Kinematics> BodyMarkers for ReferenceBody<K> {
    fn add_marker(&mut self, spec: &MarkerSpec) -> Result<usize, RuntimeError> {
        self.kin.add_marker(spec).map_err(|e| match e {
            RuntimeError::Marker { what, .. } => RuntimeError::Marker {
                body: self.name.clone(),
                what,
            },
            other => other,
        })
    }
    fn marker(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
        kin: &mut MarkerKinematics,
        jac: &mut MarkerJacobian,
    ) {
        let (k, j) = ev::marker(&self.kin, id, q, v);
        *kin = k;
        *jac = j;
    }
    fn marker_load_tangent(
        &self,
        id: usize,
        q: &[f64],
        force: &Vector3<f64>,
        torque: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let n = q.len();
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            let col = ev::marker_load_tangent_along(&self.kin, id, q, force, torque, &e);
            for r in 0..n {
                out[(r, c)] += col[r];
            }
        }
    }
    fn marker_velocity_tangent(
        &self,
        id: usize,
        q: &[f64],
        v: &[f64],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        ev::marker_velocity_tangent(&self.kin, id, q, v)
    }
    fn marker_local_displacement(&self, id: usize, q: &[f64]) -> Vector3<f64> {
        ev::marker_local_displacement(&self.kin, id, q)
    }
}
