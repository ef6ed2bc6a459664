//! Markers: points with an attached frame on a body (or on the ground), and their kinematics.
//!
//! A joint or a force never sees a body's coordinates: it sees the [`MarkerKinematics`] of its
//! markers — global position, orientation, velocity, angular velocity and the convective parts of
//! the accelerations — and returns derivatives with respect to the marker's position p and its
//! global small rotation θ (δR = θ~ R). The system chains those with the body's marker
//! Jacobians ∂p/∂q and ∂θ/∂q ([`MarkerJacobian`]), which only the body knows.

use nalgebra::{DMatrix, Matrix3, Matrix3x4, Vector3};

/// Where a marker sits on its body, as the scene names it.
#[derive(Debug, Clone, PartialEq)]
pub enum MarkerSpec {
    /// A point fixed in the body frame (m, body coordinates) with a frame rotated by
    /// `orientation` (marker → body) relative to the body frame.
    Frame {
        /// Point in body coordinates \[m\].
        point: Vector3<f64>,
        /// Marker axes in body coordinates (columns), orthonormal.
        orientation: Matrix3<f64>,
    },
    /// Mesh node `index` (0-based row of `/mesh/nodes`) of a flexible body; its frame is the body
    /// frame (a solid node carries no rotation).
    Node(usize),
    /// Interface `name` of a flexible body file (node set with weights; rigid = RBE2-like or
    /// averaged = RBE3-like as stored, docs/theory.md §14.1).
    Interface(String),
}

/// Kinematic state of one marker at (q, q̇), all global, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerKinematics {
    /// Position p \[m\].
    pub position: Vector3<f64>,
    /// Orientation R (marker axes → global, columns are the marker axes).
    pub rotation: Matrix3<f64>,
    /// Velocity ṗ \[m/s\].
    pub velocity: Vector3<f64>,
    /// Angular velocity ω of the marker frame \[rad/s\].
    pub angular_velocity: Vector3<f64>,
    /// Convective acceleration γ_p = p̈ − (∂p/∂q) q̈ \[m/s²\].
    pub acceleration_convective: Vector3<f64>,
    /// Convective angular acceleration γ_θ = ω̇ − (∂θ/∂q) q̈ \[rad/s²\].
    pub angular_acceleration_convective: Vector3<f64>,
}

impl MarkerKinematics {
    /// A marker at rest at `position` with orientation `rotation` (ground markers).
    pub fn at_rest(position: Vector3<f64>, rotation: Matrix3<f64>) -> MarkerKinematics {
        MarkerKinematics {
            position,
            rotation,
            velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            acceleration_convective: Vector3::zeros(),
            angular_acceleration_convective: Vector3::zeros(),
        }
    }
}

/// Jacobians of a marker with respect to its body's coordinates q (n_body columns):
/// δp = `position` δq, δθ = `rotation` δq (global small rotation, δR = δθ~ R), so
/// ṗ = `position` q̇ and ω = `rotation` q̇.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerJacobian {
    /// ∂p/∂q (3 × n_body) \[m per unit coordinate\].
    pub position: DMatrix<f64>,
    /// ∂θ/∂q (3 × n_body) \[rad per unit coordinate\].
    pub rotation: DMatrix<f64>,
}

impl MarkerJacobian {
    /// Zero Jacobians for a body with `n` coordinates.
    pub fn zeros(n: usize) -> MarkerJacobian {
        MarkerJacobian {
            position: DMatrix::zeros(3, n),
            rotation: DMatrix::zeros(3, n),
        }
    }

    /// Zeroes both Jacobians and writes the floating-frame columns of a point at body-frame
    /// position `p` \[m\] on a body with coordinates [r₀ (3), θ (4), …]: ∂p/∂r₀ = I,
    /// ∂p/∂θ = −A p~ G, ∂θ/∂θ = A G (`a` = A(θ), `g` = G(θ) of the Euler parameters).
    pub fn set_frame_columns(&mut self, a: &Matrix3<f64>, g: &Matrix3x4<f64>, p: &Vector3<f64>) {
        self.position.as_mut_slice().fill(0.0);
        self.rotation.as_mut_slice().fill(0.0);
        for i in 0..3 {
            self.position[(i, i)] = 1.0;
        }
        let jp_theta = -(a * crate::rotation::skew(p) * g);
        let jr_theta = a * g;
        for i in 0..3 {
            for k in 0..4 {
                self.position[(i, 3 + k)] = jp_theta[(i, k)];
                self.rotation[(i, 3 + k)] = jr_theta[(i, k)];
            }
        }
    }
}

/// The floating frame of a body at (q, q̇), q = [r₀ (3), θ (4), …]: what every marker of the body
/// reads of the frame (docs/theory.md §16.17).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameState {
    /// Frame origin r₀ \[m\].
    pub r0: Vector3<f64>,
    /// Its velocity ṙ₀ \[m/s\].
    pub r0_dot: Vector3<f64>,
    /// Rotation A(θ) (body → global).
    pub a: Matrix3<f64>,
    /// G_b(θ) (3×4), w = G_b θ̇.
    pub gb: Matrix3x4<f64>,
    /// Angular velocity in body axes w \[rad/s\].
    pub w: Vector3<f64>,
}

/// The frame quantities and the markers' body-axes positions of one body at one (q, q̇),
/// formed by the first marker evaluated there and read by the others and by the mapping of the
/// markers' forces back to q (docs/theory.md §16.17): one A(θ), G_b(θ) per body and one Ψ_p ζ
/// per marker in a residual instead of one per use. Valid for one (q, q̇) only: the caller
/// clears it ([`MarkerFrameCache::clear`]) before using it at another state. A body without a
/// floating frame leaves it empty.
#[derive(Debug, Clone, Default)]
pub struct MarkerFrameCache {
    frame: Option<FrameState>,
    /// (marker index on the body, local position p = s + Ψ_p ζ \[m\]).
    points: Vec<(usize, Vector3<f64>)>,
}

impl MarkerFrameCache {
    /// Forgets the frame and the positions (before the next state).
    pub fn clear(&mut self) {
        self.frame = None;
        self.points.clear();
    }

    /// The frame, formed by `at` if it is not kept yet.
    pub fn frame_or_insert_with(&mut self, at: impl FnOnce() -> FrameState) -> &FrameState {
        self.frame.get_or_insert_with(at)
    }

    /// The kept frame, if any.
    pub fn frame(&self) -> Option<&FrameState> {
        self.frame.as_ref()
    }

    /// Keeps the local position `p` \[m\] of marker `marker`.
    pub fn keep_point(&mut self, marker: usize, p: Vector3<f64>) {
        if self.point(marker).is_none() {
            self.points.push((marker, p));
        }
    }

    /// The kept local position of marker `marker` \[m\], if it was evaluated at this state.
    pub fn point(&self, marker: usize) -> Option<Vector3<f64>> {
        self.points
            .iter()
            .find(|(m, _)| *m == marker)
            .map(|(_, p)| *p)
    }
}

/// W⁻¹ of an averaged interface marker, W = Σ wᵢ (|dᵢ|² I − dᵢ dᵢᵀ) for the nodes' offsets dᵢ
/// \[m\] from the interface point and their weights wᵢ: the least-squares small rotation of the
/// interface is T = W⁻¹ Σ wᵢ dᵢ~ uᵢ for nodal displacements uᵢ, exact for rigid motions
/// (docs/runtime.md, "Markers on a flexible body"). The one fit every nodal formulation uses;
/// the error names interface `name` if its nodes are collinear (W singular).
pub fn interface_fit_inverse(
    name: &str,
    offsets_and_weights: impl IntoIterator<Item = (Vector3<f64>, f64)>,
) -> Result<Matrix3<f64>, String> {
    let mut w_mat = Matrix3::zeros();
    for (d, w) in offsets_and_weights {
        w_mat += (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * w;
    }
    w_mat.try_inverse().ok_or_else(|| {
        format!("interface '{name}': its nodes are collinear, so it has no rotation; use a node or a spherical joint")
    })
}
