//! The kept dense iteration matrix in body axes (docs/theory.md §16.7). A floating-frame body's
//! mass matrix is `M(q) = Tᵀ M̂ T` with the orthogonal `T = diag(Aᵀ, E, I)`,
//! `E = [G_b/2; θᵀ]` (4×4), and M̂ depending on the elastic state only; the gyroscopic,
//! elastic and (axisymmetric) bearing terms are, in body axes, functions of the body-frame
//! angular velocity and the elastic state. So a matrix `S_k` factorised at the state k is moved
//! to the current state by `S ≈ P S_k Pᵀ`, `P = T⁻¹ T_k = diag(A A_kᵀ, Eᵀ E_k, I)`, and solved as
//! `S⁻¹ r ≈ P S_k⁻¹ Pᵀ r`: two 3×3 and two 4×4 products per body and solve. The
//! Euler-parameter row θᵀθ̇ stays exact under this map (`θᵀ = e₄ᵀ E`).

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use crate::rotation::{ep_g_local, ep_rotation};

/// The frames of a kept factorisation: where each body's r₀ and θ are and their rotation
/// operators at the state of the factorisation.
pub(crate) struct BodyAxes {
    frames: Vec<KeptFrame>,
}

struct KeptFrame {
    /// Global index of r₀ and of θ.
    position: usize,
    euler: usize,
    /// A and E at the factorisation.
    rotation: Matrix3<f64>,
    euler_map: Matrix4<f64>,
}

/// θ/|θ| at `euler` in q (the map E is orthogonal for unit θ only).
fn unit_euler(q: &[f64], euler: usize) -> Vector4<f64> {
    let t = Vector4::new(q[euler], q[euler + 1], q[euler + 2], q[euler + 3]);
    let n = t.norm();
    if n > 0.0 {
        t / n
    } else {
        Vector4::new(1.0, 0.0, 0.0, 0.0)
    }
}

/// E = [G_b/2; θᵀ] of unit Euler parameters θ.
fn euler_map(t: &Vector4<f64>) -> Matrix4<f64> {
    let g = ep_g_local(t) * 0.5;
    let mut e = Matrix4::zeros();
    e.fixed_view_mut::<3, 4>(0, 0).copy_from(&g);
    e.fixed_view_mut::<1, 4>(3, 0).copy_from(&t.transpose());
    e
}

impl BodyAxes {
    /// The frames `(r₀, θ)` (global indices) at the state q of a factorisation; `None` if there
    /// are none.
    pub(crate) fn new(frames: &[(usize, usize)], q: &[f64]) -> Option<BodyAxes> {
        if frames.is_empty() {
            return None;
        }
        let frames = frames
            .iter()
            .map(|&(position, euler)| {
                let t = unit_euler(q, euler);
                KeptFrame {
                    position,
                    euler,
                    rotation: ep_rotation(&t),
                    euler_map: euler_map(&t),
                }
            })
            .collect();
        Some(BodyAxes { frames })
    }

    /// The maps P = (A A_kᵀ, Eᵀ E_k) of every frame at the current state q.
    pub(crate) fn maps(&self, q: &[f64]) -> Vec<(Matrix3<f64>, Matrix4<f64>)> {
        self.frames
            .iter()
            .map(|f| {
                let t = unit_euler(q, f.euler);
                (
                    ep_rotation(&t) * f.rotation.transpose(),
                    euler_map(&t).transpose() * f.euler_map,
                )
            })
            .collect()
    }

    /// x ← Pᵀ x (`to_kept`, before the kept solve) or x ← P x (after it) on every frame's
    /// coordinates, with the maps P of [`BodyAxes::maps`].
    pub(crate) fn apply(
        &self,
        maps: &[(Matrix3<f64>, Matrix4<f64>)],
        x: &mut [f64],
        to_kept: bool,
    ) {
        for (f, (pt, pe)) in self.frames.iter().zip(maps) {
            let (p, e) = (f.position, f.euler);
            let xt = Vector3::new(x[p], x[p + 1], x[p + 2]);
            let xe = Vector4::new(x[e], x[e + 1], x[e + 2], x[e + 3]);
            let (yt, ye) = if to_kept {
                (pt.tr_mul(&xt), pe.tr_mul(&xe))
            } else {
                (pt * xt, pe * xe)
            };
            x[p..p + 3].copy_from_slice(yt.as_slice());
            x[e..e + 4].copy_from_slice(ye.as_slice());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// E is orthogonal and maps θ̇ to [w_b/2; θᵀθ̇]; P is the identity at the kept state.
    #[test]
    fn euler_map_is_orthogonal_and_identity_at_the_kept_state() {
        let t = Vector4::new(0.3, -0.5, 0.7, 0.1).normalize();
        let e = euler_map(&t);
        assert!((e.transpose() * e - Matrix4::identity()).abs().max() < 1e-15);
        let td = Vector4::new(0.2, 0.1, -0.4, 0.9);
        let w = ep_g_local(&t) * td;
        let y = e * td;
        assert!((y.fixed_rows::<3>(0) - w * 0.5).abs().max() < 1e-15);
        assert!((y[3] - t.dot(&td)).abs() < 1e-15);
        let q = [1.0, 2.0, 3.0, t[0], t[1], t[2], t[3], 4.0];
        let axes = BodyAxes::new(&[(0, 3)], &q).expect("one frame");
        let mut x = [0.5, -1.0, 2.0, 0.1, 0.2, 0.3, 0.4, 7.0];
        let x0 = x;
        axes.apply(&axes.maps(&q), &mut x, true);
        assert!(x.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-15));
    }
}
