//! The loads' generalized forces in Newton's residual: marker kinematics without Jacobians,
//! the loads' forces, and the bodies' mapping of them back to q, with one evaluation of each
//! body's frame quantities and of each marker's local position per residual
//! (docs/theory.md §16.17).

use nalgebra::{Matrix3, Vector3};

use super::{MarkerRef, System};
use crate::interaction::LoadEval;
use crate::marker::{MarkerFrameCache, MarkerKinematics};

impl System {
    /// Adds to `out` (n) the generalized forces of the loads at (t, q, q̇) as
    /// [`System::add_loads`] does, but without marker Jacobians: each load's marker forces and
    /// torques are mapped by the body
    /// ([`crate::formulation::Formulation::add_marker_generalized_force_shared`]), as the
    /// joints' constraint forces are. This is the per-iteration path of Newton's residual
    /// (measured on the spinning rotor of data/scenes/rotor.toml, two per-axis spring-dampers
    /// on interface markers: 17k → 4k instructions per residual, docs/runtime.md). A body's
    /// frame quantities A(θ), G_b(θ) and a marker's local position are formed once here and
    /// shared by the markers' kinematics and the mapping of their forces
    /// ([`MarkerFrameCache`]); a ground marker's kinematics are read in place. It allocates
    /// nothing (the buffers are kept per thread), and a marker whose force and torque are zero
    /// is not mapped (BENCHMARKS.md, "Runtime: the cost of a point load on a node").
    pub(crate) fn add_load_forces(&self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        if self.loads.is_empty() {
            return; // nothing to add (no buffers to clear)
        }
        LOAD_SCRATCH.with(|cell| {
            let mut guard = cell.borrow_mut();
            let LoadScratch {
                kins,
                evals,
                frames,
            } = &mut *guard;
            self.clear_frames(frames);
            for l in &self.loads {
                if l.load.vanishes_at(t) {
                    continue; // adds nothing
                }
                let n = l.markers.len();
                self.load_kinematics_into(l, q, v, frames, kins);
                let kin = |k: usize| match &l.markers[k] {
                    MarkerRef::Ground(g) => &**g,
                    MarkerRef::Body { .. } => &kins[k],
                };
                let le = scratch_eval(evals, n);
                match n {
                    1 => l.load.evaluate_forces(t, &[kin(0)], le),
                    2 => l.load.evaluate_forces(t, &[kin(0), kin(1)], le),
                    _ => {
                        let refs: Vec<&MarkerKinematics> = (0..n).map(kin).collect();
                        l.load.evaluate_forces(t, &refs, le);
                    }
                }
                for (k, m) in l.markers.iter().enumerate() {
                    if let MarkerRef::Body { body, marker } = m {
                        let (f, tq) = (&le.force[k], &le.torque[k]);
                        if *f == Vector3::zeros() && *tq == Vector3::zeros() {
                            continue; // adds nothing
                        }
                        let r = self.range(*body);
                        self.bodies[*body].add_marker_generalized_force_shared(
                            *marker,
                            &q[r.clone()],
                            f,
                            tq,
                            &frames[*body],
                            &mut out[r],
                        );
                    }
                }
            }
        });
    }

    /// Calls `f` with each of `loads` and the kinematics it reads at (q, q̇), as
    /// [`System::add_load_forces`] forms them (one frame evaluation per body, ground markers
    /// read in place), for the energy and power bookkeeping.
    pub(crate) fn for_each_load_kinematics<'a>(
        &self,
        loads: impl Iterator<Item = &'a super::LoadEntry>,
        q: &[f64],
        v: &[f64],
        mut f: impl FnMut(&super::LoadEntry, &[&MarkerKinematics]),
    ) {
        if self.loads.is_empty() {
            return; // nothing to evaluate (no buffers to clear)
        }
        LOAD_SCRATCH.with(|cell| {
            let mut guard = cell.borrow_mut();
            let LoadScratch { kins, frames, .. } = &mut *guard;
            self.clear_frames(frames);
            for l in loads {
                let n = l.markers.len();
                self.load_kinematics_into(l, q, v, frames, kins);
                let kin = |k: usize| match &l.markers[k] {
                    MarkerRef::Ground(g) => &**g,
                    MarkerRef::Body { .. } => &kins[k],
                };
                match n {
                    1 => f(l, &[kin(0)]),
                    2 => f(l, &[kin(0), kin(1)]),
                    _ => f(l, &(0..n).map(kin).collect::<Vec<_>>()),
                }
            }
        });
    }

    /// One empty [`MarkerFrameCache`] per body in `frames` (for a new state).
    pub(crate) fn clear_frames(&self, frames: &mut Vec<MarkerFrameCache>) {
        frames.resize_with(self.bodies.len(), MarkerFrameCache::default);
        frames.iter_mut().for_each(MarkerFrameCache::clear);
    }

    /// The kinematics load `l` reads
    /// ([`crate::interaction::Load::reads_translation_only`]) of its body markers at (q, q̇)
    /// into `kins` (entry k for marker k; a ground marker's entry is not written), sharing each
    /// body's frame in `frames` (one per body, all at this state).
    pub(crate) fn load_kinematics_into(
        &self,
        l: &super::LoadEntry,
        q: &[f64],
        v: &[f64],
        frames: &mut [MarkerFrameCache],
        kins: &mut Vec<MarkerKinematics>,
    ) {
        let n = l.markers.len();
        if kins.len() < n {
            kins.resize(
                n,
                MarkerKinematics::at_rest(Vector3::zeros(), Matrix3::identity()),
            );
        }
        let only = l.load.reads_translation_only();
        for (k, m) in l.markers.iter().enumerate() {
            let MarkerRef::Body { body, marker } = m else {
                continue;
            };
            if only {
                let r = self.range(*body);
                self.bodies[*body].marker_translation_shared(
                    *marker,
                    &q[r.clone()],
                    &v[r],
                    &mut frames[*body],
                    &mut kins[k],
                );
            } else {
                kins[k] = self.marker_kinematics(m, q, v);
            }
        }
    }
}

/// The buffers of [`System::add_load_forces`], kept per thread so that Newton's residual
/// allocates nothing for its loads.
struct LoadScratch {
    /// Kinematics of the body markers of one load.
    kins: Vec<MarkerKinematics>,
    /// Load evaluations for 1, 2, … markers (made when first needed).
    evals: Vec<LoadEval>,
    /// One frame cache per body.
    frames: Vec<MarkerFrameCache>,
}

/// A zeroed evaluation from `evals` for a load on `n` markers (its force and torque are
/// overwritten by `evaluate_forces`; its tangents are not read).
fn scratch_eval(evals: &mut Vec<LoadEval>, n: usize) -> &mut LoadEval {
    if evals.len() < n {
        let have = evals.len();
        evals.extend((have + 1..=n).map(LoadEval::zeros));
    }
    let e = &mut evals[n - 1];
    e.force.iter_mut().for_each(|f| *f = Vector3::zeros());
    e.torque.iter_mut().for_each(|f| *f = Vector3::zeros());
    e
}

thread_local! {
    static LOAD_SCRATCH: std::cell::RefCell<LoadScratch> = const {
        std::cell::RefCell::new(LoadScratch {
            kins: Vec::new(),
            evals: Vec::new(),
            frames: Vec::new(),
        })
    };
}
