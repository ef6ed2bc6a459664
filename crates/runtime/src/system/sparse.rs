//! Evaluations of a [`System`] that never form an n×n dense matrix, for systems with a
//! [`crate::formulation::SparseBody`] (full-order formulations): the dynamic residual `M(q) a − f` and
//! the Newton iteration matrix `c_m M + c_d C + c_k K` as triplets. Loads enter through the
//! non-zero columns of their markers' Jacobians only.

use nalgebra::DMatrix;

use super::eval::MarkerEval;
use super::{MarkerRef, System};
use crate::formulation::{capability, Triplets};
use crate::interaction::LoadEval;
use crate::marker::{MarkerJacobian, MarkerKinematics};

/// Where [`System::load_tangents`] puts its pieces.
pub(crate) enum TangentSink<'a> {
    /// Dense stiffness `K += ∂(−f)/∂q` and damping `C += −∂f/∂q̇` (n×n).
    Dense {
        stiffness: &'a mut DMatrix<f64>,
        damping: &'a mut DMatrix<f64>,
    },
    /// Triplets of `c_d C + c_k K`.
    Sparse {
        out: &'a mut Triplets,
        c_d: f64,
        c_k: f64,
    },
}

/// Columns (local) where a marker Jacobian is non-zero, and the 6 × |cols| compressed
/// [∂p/∂q; ∂θ/∂q].
fn compressed(j: &MarkerJacobian) -> (Vec<usize>, DMatrix<f64>) {
    let n = j.position.ncols();
    let cols: Vec<usize> = (0..n)
        .filter(|&c| (0..3).any(|i| j.position[(i, c)] != 0.0 || j.rotation[(i, c)] != 0.0))
        .collect();
    let mut s = DMatrix::zeros(6, cols.len());
    for (k, &c) in cols.iter().enumerate() {
        for i in 0..3 {
            s[(i, k)] = j.position[(i, c)];
            s[(3 + i, k)] = j.rotation[(i, c)];
        }
    }
    (cols, s)
}

/// Union of the non-zero columns of two 3 × n matrices and of `cols`.
fn union_columns(cols: &[usize], a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<usize> {
    let mut u: Vec<usize> = cols.to_vec();
    for c in 0..a.ncols() {
        if (0..3).any(|i| a[(i, c)] != 0.0 || b[(i, c)] != 0.0) {
            u.push(c);
        }
    }
    u.sort_unstable();
    u.dedup();
    u
}

impl System {
    /// Sets `out` (n) to `M(q) a − f(t, q, q̇)` (bodies and loads, no constraints): each body's
    /// [`crate::formulation::Formulation::dynamic_residual`] (matrix-free where the body has
    /// one), then the loads.
    pub fn dynamic_residual(&self, t: f64, q: &[f64], v: &[f64], a: &[f64], out: &mut [f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            b.dynamic_residual(
                &q[r.clone()],
                &v[r.clone()],
                &a[r.clone()],
                &self.gravity,
                &mut out[r],
            );
        }
        if self.has_loads() {
            // the loads' sum first, then subtracted (the order of the sums as before)
            LOAD_SUM.with(|cell| {
                let mut f = cell.borrow_mut();
                f.clear();
                f.resize(self.n, 0.0);
                self.add_load_forces(t, q, v, &mut f);
                for (o, fi) in out.iter_mut().zip(f.iter()) {
                    *o -= fi;
                }
            });
        }
    }

    /// Appends `c_m M(q) + c_d C + c_k K` (n×n, global indices) to `out`: each body's
    /// iteration matrix ([`crate::formulation::capability::iteration_triplets`]) and the load
    /// tangents.
    pub fn iteration_triplets(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        [c_m, c_d, c_k]: [f64; 3],
        out: &mut Triplets,
    ) {
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            capability::iteration_triplets(
                b.as_ref(),
                &q[r.clone()],
                &v[r.clone()],
                [c_m, c_d, c_k],
                r.start,
                out,
            );
        }
        if c_d != 0.0 || c_k != 0.0 {
            self.load_tangents(t, q, v, &mut TangentSink::Sparse { out, c_d, c_k });
        }
    }

    /// Appends the loads' part `c_d C + c_k K` of the iteration matrix (global indices) to `out`.
    pub(crate) fn load_triplets(
        &self,
        t: f64,
        q: &[f64],
        v: &[f64],
        c_d: f64,
        c_k: f64,
        out: &mut Triplets,
    ) {
        if c_d != 0.0 || c_k != 0.0 {
            self.load_tangents(t, q, v, &mut TangentSink::Sparse { out, c_d, c_k });
        }
    }

    /// The loads' part of the Newton tangent: the geometric term ∂(Jᵀ F)/∂q at fixed F, T and,
    /// for state-dependent loads, Jᵀ (∂F/∂pose J + ∂F/∂twist ∂(J q̇)/∂q) and Jᵀ ∂F/∂twist J,
    /// restricted to the non-zero columns of the marker Jacobians.
    pub(crate) fn load_tangents(&self, t: f64, q: &[f64], v: &[f64], sink: &mut TangentSink) {
        for l in &self.loads {
            let evals: Vec<MarkerEval> = l
                .markers
                .iter()
                .map(|m| self.marker_eval(m, q, v))
                .collect();
            let kins: Vec<&MarkerKinematics> = evals.iter().map(|e| &e.kin).collect();
            let mut le = LoadEval::zeros(l.load.markers());
            l.load.evaluate(t, &kins, &mut le);
            let packed: Vec<Option<(Vec<usize>, DMatrix<f64>)>> = evals
                .iter()
                .map(|e| e.body.map(|_| compressed(&e.jac)))
                .collect();
            for (k, ek) in evals.iter().enumerate() {
                let Some(bk) = ek.body else { continue };
                let ok = self.offsets[bk];
                let rk = self.range(bk);
                if let MarkerRef::Body { marker, .. } = &l.markers[k] {
                    let body = &self.bodies[bk];
                    match sink {
                        TangentSink::Dense { stiffness, .. } => {
                            let mut geo = DMatrix::zeros(rk.len(), rk.len());
                            body.marker_load_tangent(
                                *marker,
                                &q[rk.clone()],
                                &le.force[k],
                                &le.torque[k],
                                &mut geo,
                            );
                            let mut ks = stiffness.view_mut((ok, ok), (rk.len(), rk.len()));
                            ks -= &geo;
                        }
                        TangentSink::Sparse { out, c_k, .. } => {
                            capability::marker_load_tangent_triplets(
                                body.as_ref(),
                                *marker,
                                &q[rk.clone()],
                                &le.force[k],
                                &le.torque[k],
                                ok,
                                -*c_k,
                                out,
                            )
                        }
                    }
                }
                if !l.load.state_dependent() {
                    continue;
                }
                let (cols_k, jk) = packed[k].as_ref().expect("body marker");
                let rows: Vec<usize> = cols_k.iter().map(|c| ok + c).collect();
                for (m, em) in evals.iter().enumerate() {
                    let Some(bm) = em.body else { continue };
                    let om = self.offsets[bm];
                    let (cols_m, _) = packed[m].as_ref().expect("body marker");
                    let dp = le.d_pose.view((6 * k, 6 * m), (6, 6));
                    let dt = le.d_twist.view((6 * k, 6 * m), (6, 6));
                    // velocity-dependent loads also change with q through the marker
                    // velocities: ∂(J q̇)/∂q at fixed q̇
                    let (dvel, domg) = match &l.markers[m] {
                        MarkerRef::Body { body, marker } => {
                            let r = self.range(*body);
                            self.bodies[*body].marker_velocity_tangent(
                                *marker,
                                &q[r.clone()],
                                &v[r],
                            )
                        }
                        MarkerRef::Ground(_) => unreachable!("ground markers have no body"),
                    };
                    let cols = union_columns(cols_m, &dvel, &domg);
                    let mut jm = DMatrix::zeros(6, cols.len());
                    let mut jv = DMatrix::zeros(6, cols.len());
                    for (x, &c) in cols.iter().enumerate() {
                        for i in 0..3 {
                            jm[(i, x)] = em.jac.position[(i, c)];
                            jm[(3 + i, x)] = em.jac.rotation[(i, c)];
                            jv[(i, x)] = dvel[(i, c)];
                            jv[(3 + i, x)] = domg[(i, c)];
                        }
                    }
                    let kk = jk.transpose() * (dp * &jm + dt * jv);
                    let cc = jk.transpose() * dt * &jm;
                    let gcols: Vec<usize> = cols.iter().map(|c| om + c).collect();
                    match sink {
                        TangentSink::Dense { stiffness, damping } => {
                            for (x, &gc) in gcols.iter().enumerate() {
                                for (y, &gr) in rows.iter().enumerate() {
                                    stiffness[(gr, gc)] -= kk[(y, x)];
                                    damping[(gr, gc)] -= cc[(y, x)];
                                }
                            }
                        }
                        TangentSink::Sparse { out, c_d, c_k } => {
                            out.push_scattered(&rows, &gcols, &kk, -*c_k);
                            out.push_scattered(&rows, &gcols, &cc, -*c_d);
                        }
                    }
                }
            }
        }
    }
}

thread_local! {
    /// The loads' generalized forces of [`System::dynamic_residual`], kept per thread.
    static LOAD_SUM: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}
