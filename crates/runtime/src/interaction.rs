//! The contract between the system and the things that act between markers: index-3
//! constraints ([`Constraint`], joints) and applied loads ([`Load`], forces and torques).
//!
//! Both see only [`MarkerKinematics`] and answer with derivatives with respect to each marker's
//! global position p and global small rotation θ. The system turns those into generalized
//! quantities with the body's marker Jacobians: `J_body = (∂g/∂p) ∂p/∂q + (∂g/∂θ) ∂θ/∂q`,
//! `Q_body = (∂p/∂q)ᵀ F + (∂θ/∂q)ᵀ T`.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::marker::MarkerKinematics;

/// Result of evaluating a constraint with `rows` equations g(q, t) = 0 between markers 0 and 1.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintEval {
    /// Residual g (rows) in the unit of each row (m for positions, dimensionless for angles).
    pub residual: DVector<f64>,
    /// ∂g/∂p_k (rows × 3) for marker k = 0, 1.
    pub d_position: [DMatrix<f64>; 2],
    /// ∂g/∂θ_k (rows × 3) for marker k = 0, 1 (global small rotation).
    pub d_rotation: [DMatrix<f64>; 2],
    /// Velocity-product part of g̈ plus ∂²g/∂t²: g̈ = Σ_k (∂g/∂p_k) p̈_k + (∂g/∂θ_k) ω̇_k +
    /// `convective` (rows; uses the marker velocities only, not their convective accelerations;
    /// ∂²g/∂t² is non-zero for driven rows only, docs/theory.md §14.4).
    pub convective: DVector<f64>,
    /// Explicit time derivative ∂g/∂t (rows; zero for scleronomic joints, −ṡ(t) for a drive).
    pub time_derivative: DVector<f64>,
}

impl ConstraintEval {
    /// Zeroed evaluation buffers for `rows` equations.
    pub fn zeros(rows: usize) -> ConstraintEval {
        ConstraintEval {
            residual: DVector::zeros(rows),
            d_position: [DMatrix::zeros(rows, 3), DMatrix::zeros(rows, 3)],
            d_rotation: [DMatrix::zeros(rows, 3), DMatrix::zeros(rows, 3)],
            convective: DVector::zeros(rows),
            time_derivative: DVector::zeros(rows),
        }
    }
}

/// An index-3 constraint between two markers (marker 0 may be the ground).
pub trait Constraint: Send + Sync {
    /// Number of equations.
    fn rows(&self) -> usize;
    /// Characteristic magnitude of each row's residual (m for a position row, 1 for an
    /// angle row) used to scale Newton's constraint rows and its convergence test.
    fn row_scale(&self, row: usize) -> f64;
    /// The scales of all rows, [`Constraint::row_scale`] of each, appended to `out`. Default:
    /// one call per row.
    fn row_scales(&self, out: &mut Vec<f64>) {
        out.extend((0..self.rows()).map(|k| self.row_scale(k)));
    }
    /// Evaluate at time `t` \[s\] with the markers' kinematics; `out` has `rows()` rows.
    fn evaluate(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval);
    /// The residual, the gradients and ∂g/∂t of [`Constraint::evaluate`] only, for Newton's
    /// iterations; `convective` is left unspecified. Default: evaluate.
    fn evaluate_position(&self, t: f64, markers: [&MarkerKinematics; 2], out: &mut ConstraintEval) {
        self.evaluate(t, markers, out);
    }
    /// Newton's residual rows and marker forces of the weights `c` (one per row) without the
    /// gradients: the residuals g into `residual` (rows; units as [`ConstraintEval::residual`])
    /// and, added to `forces` = [F₀, T₀, F₁, T₁], the marker forces F_k = Σ_r c_r ∂g_r/∂p_k and
    /// torques T_k = Σ_r c_r ∂g_r/∂θ_k, summed in row order (docs/theory.md §16.20). `scratch`
    /// has `rows()` rows. Default: [`Constraint::evaluate_position`] into `scratch`, then the
    /// sums over its gradients; a constraint that writes its rows in closed form overrides it
    /// with the same sums without the zero terms.
    fn position_forces(
        &self,
        t: f64,
        markers: [&MarkerKinematics; 2],
        c: &[f64],
        scratch: &mut ConstraintEval,
        residual: &mut [f64],
        forces: &mut [Vector3<f64>; 4],
    ) {
        self.evaluate_position(t, markers, scratch);
        let nr = self.rows();
        residual[..nr].copy_from_slice(&scratch.residual.as_slice()[..nr]);
        for (side, pair) in forces.chunks_exact_mut(2).enumerate() {
            let (dp, dr) = (
                scratch.d_position[side].as_slice(),
                scratch.d_rotation[side].as_slice(),
            );
            let stride = scratch.d_position[side].nrows();
            let (f, tq) = pair.split_at_mut(1);
            let (f, tq) = (&mut f[0], &mut tq[0]);
            for (k, &ck) in c.iter().enumerate().take(nr) {
                for i in 0..3 {
                    f[i] += ck * dp[i * stride + k];
                    tq[i] += ck * dr[i * stride + k];
                }
            }
        }
    }
    /// True if [`Constraint::evaluate_position`] reads only the markers' positions and
    /// rotations, so that Newton's iterations may pass markers whose velocities and convective
    /// terms were not evaluated (`System::constraint_terms`). Default: false.
    fn pose_only(&self) -> bool {
        false
    }
    /// The constant joint frames (frame0, frame1) in marker 0 / marker 1 coordinates, for the
    /// `joint_coordinates` output; `None` for constraints without joint frames.
    fn joint_frames(&self) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
        None
    }
    /// The driven joint behind this constraint, if one of its rows is a drive (its last row).
    fn drive(&self) -> Option<&crate::joint::DrivenJoint> {
        None
    }
    /// Name of row `row` for messages and warnings (e.g. `"rx"`). Default: its index.
    fn row_name(&self, row: usize) -> String {
        row.to_string()
    }
}

/// Result of evaluating a load acting on `n` markers: a global force and torque per marker and
/// their derivatives with respect to the marker states (for Newton's iteration matrix).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadEval {
    /// Force F_k on marker k \[N\], global.
    pub force: Vec<Vector3<f64>>,
    /// Torque T_k on marker k \[N·m\], global.
    pub torque: Vec<Vector3<f64>>,
    /// ∂[F_k; T_k]/∂[p_l; θ_l] as a (6n × 6n) matrix, block (k, l) at rows 6k.., columns 6l..
    /// \[N/m, N/rad, N·m/m, N·m/rad\].
    pub d_pose: DMatrix<f64>,
    /// ∂[F_k; T_k]/∂[ṗ_l; ω_l] (6n × 6n) \[N·s/m, …\].
    pub d_twist: DMatrix<f64>,
    /// Potential energy of the load \[J\] if it is conservative (springs), else 0.
    pub potential: f64,
}

impl LoadEval {
    /// Zeroed buffers for a load on `n` markers.
    pub fn zeros(n: usize) -> LoadEval {
        LoadEval {
            force: vec![Vector3::zeros(); n],
            torque: vec![Vector3::zeros(); n],
            d_pose: DMatrix::zeros(6 * n, 6 * n),
            d_twist: DMatrix::zeros(6 * n, 6 * n),
            potential: 0.0,
        }
    }
}

/// Where the power of a load goes at one instant \[W\] (docs/theory.md §17): its power on the
/// markers, Σ_k F_k·ṗ_k + T_k·ω_k, is split as `−dV/dt − dissipated + nonconservative`, V being
/// [`LoadEval::potential`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadPower {
    /// Power removed by the load's dampers (≥ 0 for non-negative damping) \[W\].
    pub dissipated: f64,
    /// Power of the part of the load that has no potential (time-dependent, follower or
    /// torque loads; the non-potential part of an anisotropic rotational spring) \[W\].
    pub nonconservative: f64,
}

/// A load applied at one or two markers.
pub trait Load: Send + Sync {
    /// Number of markers it acts on (1 or 2).
    fn markers(&self) -> usize;
    /// Whether the load depends on the marker states (false: `d_pose`, `d_twist` stay zero and
    /// the system skips the tangent).
    fn state_dependent(&self) -> bool;
    /// Evaluate at time `t` \[s\]; `out` was made by `LoadEval::zeros(self.markers())` and is
    /// fully overwritten.
    fn evaluate(&self, t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval);
    /// Only the forces and torques of [`Load::evaluate`] (`force[k]`, `torque[k]` of `out`; the
    /// tangents and the potential are left as they are), for Newton's residual, which needs no
    /// tangents. Default: the whole [`Load::evaluate`].
    fn evaluate_forces(&self, t: f64, markers: &[&MarkerKinematics], out: &mut LoadEval) {
        self.evaluate(t, markers, out);
    }
    /// The dissipated and the non-conservative power of the load at time `t` \[s\] for the
    /// markers' kinematics (positions, rotations and velocities), such that the load's power on
    /// the markers is −dV/dt − dissipated + nonconservative. Used only by the energy balance
    /// (once per accepted step), never by Newton.
    fn power(&self, t: f64, markers: &[&MarkerKinematics]) -> LoadPower;
    /// The potential energy \[J\] of the load at time `t` \[s\] for the markers' kinematics
    /// ([`LoadEval::potential`]), for the energy bookkeeping. Default: through
    /// [`Load::evaluate`].
    fn potential(&self, t: f64, markers: &[&MarkerKinematics]) -> f64 {
        let mut e = LoadEval::zeros(self.markers());
        self.evaluate(t, markers, &mut e);
        e.potential
    }
    /// True if [`Load::evaluate_forces`], [`Load::power`] and [`Load::potential`] read only the
    /// markers' positions and velocities (not their rotations, angular velocities or convective
    /// terms): the system then evaluates only those
    /// ([`crate::formulation::BodyMarkers::marker_translation`]). Default: false.
    fn reads_translation_only(&self) -> bool {
        false
    }
    /// True if the load is zero at time `t` whatever the markers' motion (a point load whose
    /// value is zero then), so that its evaluation can be skipped. Default: false.
    fn vanishes_at(&self, _t: f64) -> bool {
        false
    }
    /// This load as a point load whose force and torque an embedding program may set between
    /// steps (`System::set_point_load`); `None` for the other loads.
    fn point_load_mut(&mut self) -> Option<&mut crate::force::PointLoad> {
        None
    }
}

/// Σ_k F_k·ṗ_k + T_k·ω_k: the power \[W\] of the forces and torques of `eval` on markers moving
/// with `markers`' velocities.
pub fn marker_power(eval: &LoadEval, markers: &[&MarkerKinematics]) -> f64 {
    markers
        .iter()
        .enumerate()
        .map(|(k, m)| eval.force[k].dot(&m.velocity) + eval.torque[k].dot(&m.angular_velocity))
        .sum()
}
