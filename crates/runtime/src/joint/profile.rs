//! Prescribed motions of a driven joint coordinate (docs/theory.md §14.4): a profile f(t) given
//! at position, velocity or acceleration level, integrated exactly to the position s(t) that the
//! drive's constraint g = coordinate − s(t) holds, with ṡ and s̈ exact.

use std::f64::consts::PI;

use super::error::JointError;
use super::spline::NaturalSpline;
use super::steps::StepTable;

/// A time function f(t) with its derivatives and antiderivatives in closed form. Units are those
/// of the level it is given at (rad or m, per s, per s²).
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// f = `value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// f = value·t/T for t < T, then `value` (linear rise over `duration` T \[s\]).
    Ramp {
        /// Value reached at t = T.
        value: f64,
        /// Rise time T \[s\], > 0.
        duration: f64,
    },
    /// Kane's smooth spin-up: f = value/T·(t − T/(2π)·sin(2πt/T)) for t < T, then `value`;
    /// f' = value/T·(1 − cos(2πt/T)) rises and falls smoothly (f, f' continuous at T).
    SpinUp {
        /// Value reached at t = T.
        value: f64,
        /// Spin-up time T \[s\], > 0.
        duration: f64,
    },
    /// f = amplitude·sin(2π·frequency·t + phase).
    Harmonic {
        /// Amplitude.
        amplitude: f64,
        /// Frequency \[Hz\], > 0.
        frequency: f64,
        /// Phase \[rad\].
        phase: f64,
    },
    /// Natural cubic spline through a table (see [`NaturalSpline`]).
    Table(NaturalSpline),
    /// Step table: each row's value held until the next row (see [`StepTable`]).
    Steps(StepTable),
}

impl Profile {
    /// [F₂, F₁, f, f', f''] at t ≥ 0: the second and first antiderivatives from t = 0 (F(0) = 0),
    /// the value and its first two derivatives. At the corners of `Ramp` (t = T) and of
    /// `SpinUp` (f'' at t = T) the right-hand values are taken.
    pub fn at(&self, t: f64) -> [f64; 5] {
        match *self {
            Profile::Constant { value } => [value * t * t / 2.0, value * t, value, 0.0, 0.0],
            Profile::Ramp { value, duration } => ramp(value, duration, t),
            Profile::SpinUp { value, duration } => spin_up(value, duration, t),
            Profile::Harmonic {
                amplitude,
                frequency,
                phase,
            } => harmonic(amplitude, 2.0 * PI * frequency, phase, t),
            Profile::Table(ref s) => s.at(t),
            Profile::Steps(ref s) => s.at(t),
        }
    }
}

fn ramp(v: f64, tr: f64, t: f64) -> [f64; 5] {
    if t < tr {
        let k = v / tr;
        [k * t * t * t / 6.0, k * t * t / 2.0, k * t, k, 0.0]
    } else {
        let u = t - tr;
        [
            v * tr * tr / 6.0 + v * tr / 2.0 * u + v * u * u / 2.0,
            v * tr / 2.0 + v * u,
            v,
            0.0,
            0.0,
        ]
    }
}

fn spin_up(v: f64, ts: f64, t: f64) -> [f64; 5] {
    let w = 2.0 * PI / ts;
    let k = v / ts;
    if t < ts {
        let (s, c) = (w * t).sin_cos();
        [
            k * (t * t * t / 6.0 + (s / w - t) / (w * w)),
            k * (t * t / 2.0 + (c - 1.0) / (w * w)),
            k * (t - s / w),
            k * (1.0 - c),
            k * w * s,
        ]
    } else {
        let u = t - ts;
        let f2 = v * ts * ts * (1.0 / 6.0 - 1.0 / (4.0 * PI * PI));
        let f1 = v * ts / 2.0;
        [f2 + f1 * u + v * u * u / 2.0, f1 + v * u, v, 0.0, 0.0]
    }
}

fn harmonic(a: f64, w: f64, phi: f64, t: f64) -> [f64; 5] {
    let (s, c) = (w * t + phi).sin_cos();
    let (s0, c0) = phi.sin_cos();
    [
        a / w * (t * c0 - (s - s0) / w),
        a / w * (c0 - c),
        a * s,
        a * w * c,
        -a * w * w * s,
    ]
}

/// The level a profile prescribes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveLevel {
    /// The coordinate itself: s = f (f(0) must be 0: the coordinate is measured from the
    /// assembled configuration).
    Position,
    /// Its rate: ṡ = f, s = ∫f.
    Velocity,
    /// Its second derivative: s̈ = f, ṡ = v₀ + ∫f, s = v₀ t + ∫∫f.
    Acceleration {
        /// Rate of the coordinate at t = 0 (rad/s or m/s).
        initial_rate: f64,
    },
}

impl DriveLevel {
    /// Scene-file name of the level.
    pub fn name(self) -> &'static str {
        match self {
            DriveLevel::Position => "position",
            DriveLevel::Velocity => "velocity",
            DriveLevel::Acceleration { .. } => "acceleration",
        }
    }
}

/// A prescribed motion s(t) of one joint coordinate: a profile at a level.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    level: DriveLevel,
    profile: Profile,
}

/// Largest |f(0)| accepted for a position-level profile (the coordinate is 0 at t = 0).
const START_TOLERANCE: f64 = 1e-12;

impl Motion {
    /// The motion of `profile` at `level`. Errors: a position profile that does not start at 0,
    /// non-positive durations or frequencies, non-finite parameters.
    pub fn new(level: DriveLevel, profile: Profile) -> Result<Motion, JointError> {
        let bad = |what: &str| Err(JointError::DriveProfile(what.to_string()));
        match &profile {
            Profile::Ramp { duration, .. } | Profile::SpinUp { duration, .. }
                if !(duration.is_finite() && *duration > 0.0) =>
            {
                return bad(&format!("`duration` must be > 0 s, got {duration}"));
            }
            Profile::Harmonic { frequency, .. } if !(frequency.is_finite() && *frequency > 0.0) => {
                return bad(&format!("`frequency` must be > 0 Hz, got {frequency}"));
            }
            _ => {}
        }
        let f = profile.at(0.0);
        if f.iter().any(|x| !x.is_finite()) {
            return bad("its parameters must be finite numbers");
        }
        if let DriveLevel::Acceleration { initial_rate } = level {
            if !initial_rate.is_finite() {
                return bad("`initial_velocity` must be a finite number");
            }
        }
        if level == DriveLevel::Position && f[2].abs() > START_TOLERANCE {
            return bad(&format!(
                "a position drive gives the coordinate measured from the assembled \
                 configuration, which is 0 at t = 0, but this profile starts at {}; start it at \
                 0 (or prescribe the velocity)",
                f[2]
            ));
        }
        Ok(Motion { level, profile })
    }

    /// The level.
    pub fn level(&self) -> DriveLevel {
        self.level
    }

    /// (s, ṡ, s̈) at time `t` ≥ 0 \[s\]: the prescribed coordinate and its exact rates.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let [f2, f1, f, d1, d2] = self.profile.at(t);
        match self.level {
            DriveLevel::Position => (f, d1, d2),
            DriveLevel::Velocity => (f1, f, d1),
            DriveLevel::Acceleration { initial_rate } => {
                (initial_rate * t + f2, initial_rate + f1, f)
            }
        }
    }
}

/// A drive's set-point given between steps (a co-simulation input, docs/theory.md §14.9): after
/// time `start` the value at the drive's level is held, and the lower levels continue from
/// the coordinate and rate the motion had at `start`, so s stays continuous (and ṡ too for an
/// acceleration drive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetPoint {
    /// The level the value is given at (the drive's own).
    pub level: DriveLevel,
    /// Time from which the value holds \[s\].
    pub start: f64,
    /// The prescribed coordinate at `start` (rad or m).
    pub coordinate: f64,
    /// The prescribed rate at `start` (rad/s or m/s).
    pub rate: f64,
    /// The value held: a coordinate, a rate or an acceleration, per `level`.
    pub value: f64,
}

impl SetPoint {
    /// The set-point `value` at `level` from `start` on, continuing from the prescribed
    /// (s, ṡ) = (`coordinate`, `rate`) there.
    pub fn new(level: DriveLevel, start: f64, (coordinate, rate): (f64, f64), value: f64) -> Self {
        SetPoint {
            level,
            start,
            coordinate,
            rate,
            value,
        }
    }

    /// Whether the set-point is in force at `t`: after its start (the step that ends at the
    /// start time still had the value before), or from t = 0 on for one given at t = 0.
    pub fn holds_at(&self, t: f64) -> bool {
        super::steps::after_switch(t, self.start) || self.start == 0.0
    }

    /// (s, ṡ, s̈) at `t` ≥ `start`: position s = u (ṡ = s̈ = 0); velocity s = s₀ + u τ, ṡ = u;
    /// acceleration s = s₀ + ṡ₀ τ + u τ²/2, ṡ = ṡ₀ + u τ, s̈ = u (τ = t − start).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let (tau, u) = (t - self.start, self.value);
        match self.level {
            DriveLevel::Position => (u, 0.0, 0.0),
            DriveLevel::Velocity => (self.coordinate + u * tau, u, 0.0),
            DriveLevel::Acceleration { .. } => (
                self.coordinate + self.rate * tau + u * tau * tau / 2.0,
                self.rate + u * tau,
                u,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profiles() -> Vec<Profile> {
        vec![
            Profile::Constant { value: 1.7 },
            Profile::Ramp {
                value: 3.0,
                duration: 0.4,
            },
            Profile::SpinUp {
                value: 5.0,
                duration: 0.6,
            },
            Profile::Harmonic {
                amplitude: 0.8,
                frequency: 2.5,
                phase: 0.3,
            },
            Profile::Table(
                NaturalSpline::new(&[(0.0, 0.0), (0.2, 1.0), (0.7, -0.5), (1.0, 0.2)]).unwrap(),
            ),
        ]
    }

    #[test]
    fn each_entry_is_the_derivative_of_the_one_before() {
        let h = 1e-6;
        for p in profiles() {
            for t in [0.1, 0.35, 0.55, 0.9, 1.3] {
                let (a, b, c) = (p.at(t + h), p.at(t - h), p.at(t));
                for k in 0..4 {
                    let fd = (a[k] - b[k]) / (2.0 * h);
                    assert!(
                        (fd - c[k + 1]).abs() < 1e-6 * (1.0 + c[k + 1].abs()),
                        "{p:?} t {t} level {k}: {fd} vs {}",
                        c[k + 1]
                    );
                }
            }
            let z = p.at(0.0);
            assert_eq!((z[0], z[1]), (0.0, 0.0), "{p:?}: antiderivatives from 0");
        }
    }

    #[test]
    fn kane_spin_up_is_the_published_profile() {
        // ω(t) = Ω/T (t − T/(2π) sin(2πt/T)), θ(t) = Ω/T (t²/2 + (T/2π)² (cos(2πt/T) − 1))
        let (om, ts) = (314.0, 0.5);
        let p = Profile::SpinUp {
            value: om,
            duration: ts,
        };
        for t in [0.05, 0.2, 0.49, 0.5, 0.8] {
            let [_, theta, omega, _, _] = p.at(t);
            let (w, th) = if t < ts {
                let c = ts / (2.0 * PI);
                (
                    om / ts * (t - c * (t / c).sin()),
                    om / ts * (t * t / 2.0 + c * c * ((t / c).cos() - 1.0)),
                )
            } else {
                (om, om * ts / 2.0 + om * (t - ts))
            };
            assert!((omega - w).abs() < 1e-10 * om, "t {t}");
            assert!((theta - th).abs() < 1e-10 * om, "t {t}");
        }
    }

    #[test]
    fn levels_integrate_the_profile_and_bad_profiles_are_refused() {
        let p = Profile::Harmonic {
            amplitude: 2.0,
            frequency: 1.0,
            phase: 0.0,
        };
        let m = Motion::new(DriveLevel::Acceleration { initial_rate: 0.5 }, p.clone()).unwrap();
        let (s, v, a) = m.at(0.3);
        let [f2, f1, f, ..] = p.at(0.3);
        assert_eq!((s, v, a), (0.5 * 0.3 + f2, 0.5 + f1, f));
        let shifted = Profile::Harmonic {
            amplitude: 2.0,
            frequency: 1.0,
            phase: 0.5,
        };
        let e = Motion::new(DriveLevel::Position, shifted).unwrap_err();
        assert!(e.to_string().contains("starts at 0.95"), "{e}");
        let e = Motion::new(
            DriveLevel::Velocity,
            Profile::Ramp {
                value: 1.0,
                duration: 0.0,
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("`duration` must be > 0 s"), "{e}");
        let e = Motion::new(
            DriveLevel::Velocity,
            Profile::Harmonic {
                amplitude: 1.0,
                frequency: -1.0,
                phase: 0.0,
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("`frequency` must be > 0 Hz"), "{e}");
    }
}
