//! The kept dense iteration matrix in body axes (docs/theory.md §16.7). A floating-frame body's
//! mass matrix is `M(q) = Tᵀ M̂ T` with the orthogonal `T = diag(Aᵀ, E, I)`,
//! `E = [G_b/2; θᵀ]` (4×4), and M̂ depending on the elastic state only; the gyroscopic,
//! elastic and (axisymmetric) bearing terms are, in body axes, functions of the body-frame
//! angular velocity and the elastic state. So a matrix `S_k` factorised at the state k is moved
//! to the current state by `S ≈ P S_k Pᵀ`, `P = T⁻¹ T_k = diag(A A_kᵀ, Eᵀ E_k, I)`, and solved as
//! `S⁻¹ r ≈ P S_k⁻¹ Pᵀ r`: two 3×3 and two 4×4 products per body and solve, kept on the stack
//! for up to [`INLINE_FRAMES`] bodies (no allocation per solve, docs/theory.md §16.19). The
//! Euler-parameter row θᵀθ̇ stays exact under this map (`θᵀ = e₄ᵀ E`).

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

use crate::rotation::ep_rotation;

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

/// E = [G_b/2; θᵀ] of unit Euler parameters θ (G_b of [`crate::rotation::ep_g_local`]).
fn euler_map(t: &Vector4<f64>) -> Matrix4<f64> {
    let (e0, e1, e2, e3) = (t[0], t[1], t[2], t[3]);
    Matrix4::new(
        -e1, e0, e3, -e2, //
        -e2, -e3, e0, e1, //
        -e3, e2, -e1, e0, //
        e0, e1, e2, e3,
    )
}

/// Bodies whose current frames a solve keeps on the stack (more take one allocation).
pub(crate) const INLINE_FRAMES: usize = 4;

/// The map P = (A A_kᵀ, Eᵀ E_k) of one frame at the current state.
#[derive(Clone, Copy)]
struct FrameMap {
    rotation: Matrix3<f64>,
    euler: Matrix4<f64>,
}

impl FrameMap {
    const IDENTITY: FrameMap = FrameMap {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        euler: Matrix4::new(
            1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ),
    };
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

    /// Solves `S⁻¹ x ≈ P S_k⁻¹ Pᵀ x` in place at the state q with `solve_kept` (x ← S_k⁻¹ x):
    /// x is mapped to the kept axes, solved, and mapped back; returns what `solve_kept` does.
    pub(crate) fn solve_at(
        &self,
        q: &[f64],
        x: &mut [f64],
        solve_kept: impl FnOnce(&mut [f64]) -> bool,
    ) -> bool {
        let n = self.frames.len();
        if n <= INLINE_FRAMES {
            let mut maps = [FrameMap::IDENTITY; INLINE_FRAMES];
            self.solve_with(&mut maps[..n], q, x, solve_kept)
        } else {
            let mut maps = vec![FrameMap::IDENTITY; n];
            self.solve_with(&mut maps, q, x, solve_kept)
        }
    }

    fn solve_with(
        &self,
        maps: &mut [FrameMap],
        q: &[f64],
        x: &mut [f64],
        solve_kept: impl FnOnce(&mut [f64]) -> bool,
    ) -> bool {
        for (m, f) in maps.iter_mut().zip(&self.frames) {
            let t = unit_euler(q, f.euler);
            *m = FrameMap {
                rotation: ep_rotation(&t) * f.rotation.transpose(),
                euler: euler_map(&t).transpose() * f.euler_map,
            };
        }
        self.apply(maps, x, true);
        let ok = solve_kept(x);
        self.apply(maps, x, false);
        ok
    }

    /// x ← Pᵀ x (`to_kept`, before the kept solve) or x ← P x (after it) on every frame's
    /// coordinates, with the frames' `maps`.
    fn apply(&self, maps: &[FrameMap], x: &mut [f64], to_kept: bool) {
        for (f, m) in self.frames.iter().zip(maps) {
            let (p, e) = (f.position, f.euler);
            let xt = Vector3::new(x[p], x[p + 1], x[p + 2]);
            let xe = Vector4::new(x[e], x[e + 1], x[e + 2], x[e + 3]);
            let (yt, ye) = if to_kept {
                (m.rotation.tr_mul(&xt), m.euler.tr_mul(&xe))
            } else {
                (m.rotation * xt, m.euler * xe)
            };
            x[p..p + 3].copy_from_slice(yt.as_slice());
            x[e..e + 4].copy_from_slice(ye.as_slice());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::ep_g_local;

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
        assert_eq!(e.fixed_rows::<3>(0), ep_g_local(&t) * 0.5);
        let q = [1.0, 2.0, 3.0, t[0], t[1], t[2], t[3], 4.0];
        let axes = BodyAxes::new(&[(0, 3)], &q).expect("one frame");
        let mut x = [0.5, -1.0, 2.0, 0.1, 0.2, 0.3, 0.4, 7.0];
        let x0 = x;
        let mut seen = [0.0; 8];
        axes.solve_at(&q, &mut x, |y| {
            seen.copy_from_slice(y);
            true
        });
        assert!(seen.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-15));
        // P = A A_kᵀ is the identity to round-off: two applications on entries up to 7
        assert!(x.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-14));
    }

    /// The solve applies P = diag(A A_kᵀ, Eᵀ E_k) of docs/theory.md §16.7 bit for bit: Pᵀ x
    /// before the kept solve and P y after it, for one frame and for more frames than are kept
    /// on the stack.
    #[test]
    fn solve_applies_the_map_on_both_sides() {
        let kept = Vector4::new(0.3, -0.5, 0.7, 0.1).normalize();
        let now = Vector4::new(-0.2, 0.6, 0.1, 0.75).normalize();
        for frames in [1usize, INLINE_FRAMES + 1] {
            let n = 7 * frames + 2;
            let layout: Vec<(usize, usize)> = (0..frames).map(|b| (7 * b, 7 * b + 3)).collect();
            let at = |t: &Vector4<f64>| {
                let mut q = vec![0.25; n];
                for &(_, e) in &layout {
                    q[e..e + 4].copy_from_slice(t.as_slice());
                }
                q
            };
            let axes = BodyAxes::new(&layout, &at(&kept)).expect("frames");
            // the unit Euler parameters as the solve reads them from q
            let (tn, tk) = (unit_euler(&at(&now), 3), unit_euler(&at(&kept), 3));
            let (pt, pe) = (
                ep_rotation(&tn) * ep_rotation(&tk).transpose(),
                euler_map(&tn).transpose() * euler_map(&tk),
            );
            let x0: Vec<f64> = (0..n).map(|i| (i as f64 * 0.9).sin()).collect();
            // the kept solve: a fixed permutation-free scaling, so that P is seen on both sides
            let scale = |y: &mut [f64]| {
                y.iter_mut()
                    .enumerate()
                    .for_each(|(i, v)| *v *= 1.0 + i as f64)
            };
            let mut expect = x0.clone();
            for &(p, e) in &layout {
                let yt = pt.tr_mul(&Vector3::from_column_slice(&x0[p..p + 3]));
                let ye = pe.tr_mul(&Vector4::from_column_slice(&x0[e..e + 4]));
                expect[p..p + 3].copy_from_slice(yt.as_slice());
                expect[e..e + 4].copy_from_slice(ye.as_slice());
            }
            scale(&mut expect);
            for &(p, e) in &layout {
                let yt = pt * Vector3::from_column_slice(&expect[p..p + 3]);
                let ye = pe * Vector4::from_column_slice(&expect[e..e + 4]);
                expect[p..p + 3].copy_from_slice(yt.as_slice());
                expect[e..e + 4].copy_from_slice(ye.as_slice());
            }
            let mut x = x0.clone();
            assert!(axes.solve_at(&at(&now), &mut x, |y| {
                scale(y);
                true
            }));
            assert_eq!(x, expect, "{frames} frames");
            assert!(x.iter().zip(&x0).any(|(a, b)| (a - b).abs() > 0.1));
        }
    }
}
