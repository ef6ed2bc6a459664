//! A force and/or torque applied at one marker.

use nalgebra::{DMatrix, Vector3};

use super::error::LoadError;
use super::time_table::TimeTable;
use crate::interaction::{Load, LoadEval, LoadPower};
use crate::joint::Profile;
use crate::marker::MarkerKinematics;
use crate::rotation::skew;

/// A 3-vector load value: constant or a piecewise-linear function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadValue {
    /// The same value at all times.
    Constant(Vector3<f64>),
    /// Interpolated from a table.
    Table(TimeTable),
    /// `value` times the factor f(t) of a time profile (e.g. a smooth step or a harmonic);
    /// no potential (its work counts as external work in the energy balance).
    Profiled {
        /// The load the factor scales.
        value: Vector3<f64>,
        /// The dimensionless factor f(t).
        profile: Profile,
    },
    /// Set by the embedding program between steps ([`PointLoad::set_force`],
    /// `System::set_point_load`) and held over each step; it has no potential (its work counts
    /// as external work in the energy balance).
    External(Vector3<f64>),
    /// The load's own value with some components set by the embedding program (the others
    /// still follow `own`, e.g. its table): what a co-simulation master gets when it sets
    /// one component of a load (docs/embedding-fmu.md, Variables). No potential.
    Held {
        /// The value the unset components follow.
        own: Box<LoadValue>,
        /// The set components (x, y, z); `None` follows `own`.
        held: [Option<f64>; 3],
    },
}

impl LoadValue {
    /// The value at time `t` \[s\].
    pub fn at(&self, t: f64) -> Vector3<f64> {
        match self {
            LoadValue::Constant(v) | LoadValue::External(v) => *v,
            LoadValue::Table(table) => table.value(t),
            LoadValue::Profiled { value, profile } => value * profile.at(t)[2],
            LoadValue::Held { own, held } => {
                let mut v = own.at(t);
                for (x, h) in v.iter_mut().zip(held) {
                    if let Some(h) = h {
                        *x = *h;
                    }
                }
                v
            }
        }
    }

    fn check(&self, what: &'static str) -> Result<(), LoadError> {
        match self {
            LoadValue::Constant(v)
            | LoadValue::External(v)
            | LoadValue::Profiled { value: v, .. }
                if v.iter().any(|x| !x.is_finite()) =>
            {
                Err(LoadError::NonFiniteVector {
                    what,
                    value: [v.x, v.y, v.z],
                })
            }
            LoadValue::Held { own, held } => {
                if held.iter().flatten().any(|x| !x.is_finite()) {
                    let value = held.map(|h| h.unwrap_or(0.0));
                    return Err(LoadError::NonFiniteVector { what, value });
                }
                own.check(what)
            }
            _ => Ok(()),
        }
    }

    fn is_zero(&self) -> bool {
        matches!(self, LoadValue::Constant(v) if *v == Vector3::zeros())
    }
}

/// Frame in which the components of a point load are given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadFrame {
    /// Global components: the load keeps its direction.
    Global,
    /// Marker components (follower load): F = R f_local, T = R τ_local.
    Marker,
}

/// Force f \[N\] and torque τ \[N·m\] at one marker, in the global or the marker frame.
///
/// A follower load depends on the marker rotation: ∂F/∂θ = −(R f)~ and ∂T/∂θ = −(R τ)~
/// (δR = θ~ R). A constant global force without torque is conservative with potential −F·p;
/// any other point load reports potential 0 (its work is not a function of the state).
#[derive(Debug, Clone, PartialEq)]
pub struct PointLoad {
    force: LoadValue,
    torque: LoadValue,
    frame: LoadFrame,
}

impl PointLoad {
    /// A force \[N\] and a torque \[N·m\] in `frame`; constant values must be finite.
    pub fn new(
        force: LoadValue,
        torque: LoadValue,
        frame: LoadFrame,
    ) -> Result<PointLoad, LoadError> {
        force.check("point force [N]")?;
        torque.check("point torque [N·m]")?;
        Ok(PointLoad {
            force,
            torque,
            frame,
        })
    }

    /// A force only \[N\].
    pub fn force(force: LoadValue, frame: LoadFrame) -> Result<PointLoad, LoadError> {
        PointLoad::new(force, LoadValue::Constant(Vector3::zeros()), frame)
    }

    /// A torque only \[N·m\].
    pub fn torque(torque: LoadValue, frame: LoadFrame) -> Result<PointLoad, LoadError> {
        PointLoad::new(LoadValue::Constant(Vector3::zeros()), torque, frame)
    }

    /// Frame of the components.
    pub fn frame(&self) -> LoadFrame {
        self.frame
    }

    /// Sets the force \[N\] (components in [`PointLoad::frame`]) to `force` from now on, as a
    /// [`LoadValue::External`]; NaN or ∞ components are refused. A load with a potential
    /// ([`PointLoad::is_conservative`]) is refused too: its potential is in the energy balance,
    /// so changing it between steps would make the balance wrong — give it an
    /// [`LoadValue::External`] (or, in a scene, a `table` instead of `value`) from the start.
    pub fn set_force(&mut self, force: Vector3<f64>) -> Result<(), LoadError> {
        self.settable()?;
        let value = LoadValue::External(force);
        value.check("point force [N]")?;
        self.force = value;
        Ok(())
    }

    /// Sets the torque \[N·m\] (components in [`PointLoad::frame`]) to `torque` from now on;
    /// refused as [`PointLoad::set_force`] is.
    pub fn set_torque(&mut self, torque: Vector3<f64>) -> Result<(), LoadError> {
        self.settable()?;
        let value = LoadValue::External(torque);
        value.check("point torque [N·m]")?;
        self.torque = value;
        Ok(())
    }

    /// This load with the components given in `held` (force x, y, z \[N\], torque x, y, z
    /// \[N·m\], in [`PointLoad::frame`]) set from now on and the others following `own`'s
    /// values (its table): `own` is the load as it was built (never itself partly held).
    /// Refused as [`PointLoad::set_force`] is.
    pub fn with_held(own: &PointLoad, held: [Option<f64>; 6]) -> Result<PointLoad, LoadError> {
        own.settable()?;
        let part = |value: &LoadValue, h: &[Option<f64>]| {
            let h = [h[0], h[1], h[2]];
            match h {
                [None, None, None] => value.clone(),
                [Some(x), Some(y), Some(z)] => LoadValue::External(Vector3::new(x, y, z)),
                _ => LoadValue::Held {
                    own: Box::new(value.clone()),
                    held: h,
                },
            }
        };
        PointLoad::new(
            part(&own.force, &held[..3]),
            part(&own.torque, &held[3..]),
            own.frame,
        )
    }

    fn settable(&self) -> Result<(), LoadError> {
        if self.is_conservative() {
            return Err(LoadError::HasPotential);
        }
        Ok(())
    }

    /// The force value.
    pub fn force_value(&self) -> &LoadValue {
        &self.force
    }

    /// The torque value.
    pub fn torque_value(&self) -> &LoadValue {
        &self.torque
    }

    /// Force \[N\] and torque \[N·m\] at time `t` in global axes, for the marker `m`.
    fn global_values(&self, t: f64, m: &MarkerKinematics) -> (Vector3<f64>, Vector3<f64>) {
        let (f, tau) = (self.force.at(t), self.torque.at(t));
        match self.frame {
            LoadFrame::Global => (f, tau),
            LoadFrame::Marker => (m.rotation * f, m.rotation * tau),
        }
    }

    /// Whether the load has a potential (constant global force, no torque).
    pub fn is_conservative(&self) -> bool {
        self.frame == LoadFrame::Global
            && matches!(self.force, LoadValue::Constant(_))
            && self.torque.is_zero()
    }
}

fn set_block(m: &mut DMatrix<f64>, row: usize, col: usize, b: &nalgebra::Matrix3<f64>) {
    m.fixed_view_mut::<3, 3>(row, col).copy_from(b);
}

impl Load for PointLoad {
    fn markers(&self) -> usize {
        1
    }

    fn point_load_mut(&mut self) -> Option<&mut PointLoad> {
        Some(self)
    }

    fn state_dependent(&self) -> bool {
        self.frame == LoadFrame::Marker
    }

    fn evaluate(&self, t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        let m = markers[0];
        let (f, tau) = (self.force.at(t), self.torque.at(t));
        out.d_pose.fill(0.0);
        out.d_twist.fill(0.0);
        let (force, torque) = match self.frame {
            LoadFrame::Global => (f, tau),
            LoadFrame::Marker => {
                let (force, torque) = (m.rotation * f, m.rotation * tau);
                set_block(&mut out.d_pose, 0, 3, &-skew(&force));
                set_block(&mut out.d_pose, 3, 3, &-skew(&torque));
                (force, torque)
            }
        };
        out.force[0] = force;
        out.torque[0] = torque;
        out.potential = if self.is_conservative() {
            -force.dot(&m.position)
        } else {
            0.0
        };
    }

    /// Zero force and torque at `t` are zero in any frame.
    fn vanishes_at(&self, t: f64) -> bool {
        self.force.at(t) == Vector3::zeros() && self.torque.at(t) == Vector3::zeros()
    }

    /// Force and torque only: no tangents (Newton's residual, evaluated every iteration).
    fn evaluate_forces(&self, t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        let (force, torque) = self.global_values(t, markers[0]);
        out.force[0] = force;
        out.torque[0] = torque;
    }

    /// Nothing is dissipated; a load with a potential (constant global force) has no
    /// non-conservative power (its power F·ṗ is −dV/dt), any other point load supplies
    /// F·ṗ + T·ω (docs/theory.md §17).
    fn power(&self, t: f64, markers: &[&MarkerKinematics]) -> LoadPower {
        if self.is_conservative() {
            return LoadPower::default();
        }
        let m = markers[0];
        let (force, torque) = self.global_values(t, m);
        LoadPower {
            dissipated: 0.0,
            nonconservative: force.dot(&m.velocity) + torque.dot(&m.angular_velocity),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::test_support::{load_tangents_fd, power_split_error, relative_error, Lcg};

    fn evaluate(load: &PointLoad, t: f64, m: &MarkerKinematics) -> LoadEval {
        let mut out = LoadEval::zeros(1);
        load.evaluate(t, &[m], &mut out);
        out
    }

    #[test]
    fn follower_load_tangent_matches_central_differences() {
        let mut rng = Lcg::new(99);
        let m = rng.marker();
        let table = TimeTable::from_rows(&[[0.0, 1.0, 2.0, 3.0], [1.0, -4.0, 5.0, 0.5]]).unwrap();
        let load = PointLoad::new(
            LoadValue::Table(table),
            LoadValue::Constant(Vector3::new(0.3, -0.7, 2.0)),
            LoadFrame::Marker,
        )
        .unwrap();
        assert!(load.state_dependent());
        let e = evaluate(&load, 0.3, &m);
        let f_local = Vector3::new(1.0 - 5.0 * 0.3, 2.0 + 3.0 * 0.3, 3.0 - 2.5 * 0.3);
        assert!((e.force[0] - m.rotation * f_local).norm() < 1e-14);
        let (d_pose, d_twist) = load_tangents_fd(&load, 0.3, std::slice::from_ref(&m), 1e-6);
        let err = relative_error(&e.d_pose, &d_pose);
        assert!(err < 1e-6, "{err:.2e}");
        assert_eq!(d_twist.norm(), 0.0);
        assert_eq!(e.potential, 0.0);
    }

    #[test]
    fn nonconservative_power_is_the_power_of_loads_without_potential() {
        let mut rng = Lcg::new(17);
        let m = rng.marker();
        let table = TimeTable::from_rows(&[[0.0, 1.0, 2.0, 3.0], [1.0, -4.0, 5.0, 0.5]]).unwrap();
        let tau = Vector3::new(0.3, -0.7, 2.0);
        let f = Vector3::new(3.0, -100.0, 7.0);
        let loads = [
            PointLoad::force(LoadValue::Constant(f), LoadFrame::Global).unwrap(),
            PointLoad::force(LoadValue::Table(table.clone()), LoadFrame::Global).unwrap(),
            PointLoad::torque(LoadValue::Constant(tau), LoadFrame::Global).unwrap(),
            PointLoad::new(
                LoadValue::Table(table),
                LoadValue::Constant(tau),
                LoadFrame::Marker,
            )
            .unwrap(),
        ];
        for (i, load) in loads.iter().enumerate() {
            let (err, split) = power_split_error(load, 0.3, std::slice::from_ref(&m), 1e-6);
            assert!(err < 1e-8, "load {i}: {err:.2e}");
            assert_eq!(split.dissipated, 0.0);
            let e = evaluate(load, 0.3, &m);
            let p = e.force[0].dot(&m.velocity) + e.torque[0].dot(&m.angular_velocity);
            let expected = if load.is_conservative() { 0.0 } else { p };
            assert!(
                (split.nonconservative - expected).abs() <= 1e-14 * p.abs(),
                "load {i}"
            );
        }
    }

    /// One component set: it holds, the other components follow the table (interpolated by
    /// hand here); all three set: a plain external value; a constant global force refused.
    #[test]
    fn held_components_hold_and_the_others_follow_the_table() {
        let table = TimeTable::from_rows(&[[0.0, 1.0, 2.0, 3.0], [1.0, -4.0, 5.0, 0.5]]).unwrap();
        let own = PointLoad::force(LoadValue::Table(table), LoadFrame::Global).unwrap();
        let mut held = [None; 6];
        held[1] = Some(7.0);
        held[5] = Some(-2.0);
        let load = PointLoad::with_held(&own, held).unwrap();
        for t in [0.0, 0.25, 1.0] {
            let f = load.force_value().at(t);
            assert_eq!(
                f,
                Vector3::new(1.0 - 5.0 * t, 7.0, 3.0 - 2.5 * t),
                "t = {t}"
            );
            assert_eq!(load.torque_value().at(t), Vector3::new(0.0, 0.0, -2.0));
        }
        assert!(!load.is_conservative());
        let all = PointLoad::with_held(&own, [Some(1.0), Some(2.0), Some(3.0), None, None, None])
            .unwrap();
        assert_eq!(
            all.force_value(),
            &LoadValue::External(Vector3::new(1.0, 2.0, 3.0))
        );
        let constant =
            PointLoad::force(LoadValue::Constant(Vector3::x()), LoadFrame::Global).unwrap();
        assert!(matches!(
            PointLoad::with_held(&constant, held),
            Err(LoadError::HasPotential)
        ));
    }

    #[test]
    fn global_load_is_constant_and_its_potential_gradient_is_the_force() {
        let mut rng = Lcg::new(5);
        let m = rng.marker();
        let f = Vector3::new(3.0, -100.0, 7.0);
        let load = PointLoad::force(LoadValue::Constant(f), LoadFrame::Global).unwrap();
        assert!(!load.state_dependent() && load.is_conservative());
        let e = evaluate(&load, 0.0, &m);
        assert_eq!((e.force[0], e.torque[0]), (f, Vector3::zeros()));
        assert_eq!(e.d_pose.norm(), 0.0);
        let h = 1e-6;
        let grad = Vector3::from_fn(|i, _| {
            let mut p = m.clone();
            let mut q = m.clone();
            p.position[i] += h;
            q.position[i] -= h;
            (evaluate(&load, 0.0, &p).potential - evaluate(&load, 0.0, &q).potential) / (2.0 * h)
        });
        assert!((grad + f).norm() < 1e-6 * f.norm());
        let torque = PointLoad::torque(LoadValue::Constant(f), LoadFrame::Global).unwrap();
        assert!(!torque.is_conservative());
        assert!(matches!(
            PointLoad::force(
                LoadValue::Constant(Vector3::new(f64::NAN, 0.0, 0.0)),
                LoadFrame::Global
            ),
            Err(LoadError::NonFiniteVector { .. })
        ));
    }
}
