//! Where the energy of a [`System`] goes at one instant: the power dissipated by the bodies'
//! structural damping and the loads' dampers, and the power supplied by loads without a
//! potential (docs/theory.md §17). Gravity, springs and constant global forces are potentials
//! in [`super::Energy`]; ideal (scleronomic) joints do no work.

use super::System;

/// Power flows of the system at one instant \[W\].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Power {
    /// Power dissipated (bodies' Rayleigh / modal damping, spring-damper and rotational
    /// spring-damper damping), ≥ 0.
    pub dissipated: f64,
    /// Power supplied by the loads without a potential (point forces and torques that are
    /// time-dependent, follower or torques; the non-potential part of anisotropic rotational
    /// springs).
    pub external: f64,
}

impl System {
    /// The dissipated and the external power at (t, q, q̇) \[W\]: the rate terms of the energy
    /// balance d/dt E = P_ext − P_diss (docs/theory.md §17).
    pub fn power(&self, t: f64, q: &[f64], v: &[f64]) -> Power {
        let mut p = Power::default();
        for (i, b) in self.bodies.iter().enumerate() {
            let r = self.range(i);
            p.dissipated += b.damping_power(&q[r.clone()], &v[r]);
        }
        let loads = self.loads.iter().filter(|l| !l.load.vanishes_at(t));
        self.for_each_load_kinematics(loads, q, v, |l, k| {
            let lp = l.load.power(t, k);
            p.dissipated += lp.dissipated;
            p.external += lp.nonconservative;
        });
        p
    }

    /// The power of the driven joint rows on the bodies at time `t` for the scaled multipliers
    /// `lambda` (one per constraint row) \[W\]: the constraint force −J̃ᵀλ̃ on velocities with
    /// J̃ q̇ = −∂g̃/∂t does the work λ̃ᵀ ∂g̃/∂t per second (docs/theory.md §14.4). With
    /// g = c − s(t) that is −λ ṡ = τ ṡ, τ = −λ the drive's reaction; zero without drives.
    pub fn drive_power(&self, t: f64, lambda: &[f64]) -> f64 {
        let mut p = 0.0;
        for (j, joint) in self.joints.iter().enumerate() {
            let Some(d) = joint.constraint.drive() else {
                continue;
            };
            // the drive row is the constraint's last row (kept last when redundant rows are removed)
            let k = joint.constraint.rows() - 1;
            let lam = lambda.get(self.joint_row(j) + k).copied().unwrap_or(0.0)
                / joint.constraint.row_scale(k);
            p -= lam * d.prescribed(t).1;
        }
        p
    }
}
