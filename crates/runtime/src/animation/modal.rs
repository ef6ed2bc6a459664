//! Evaluation of a modal shape (reduced FFRF or rigid body) for a frame: the points
//! r = r0 + A (x̄ + Ψ ζ) and their fields, in blocks of [`LANES`] points laid out so that
//! every inner loop runs over the points of a block (the compiler vectorises them). Each
//! sum is taken in the same order as a plain row-times-vector product, so the values are
//! those of the straightforward evaluation.

use nalgebra::{Matrix3, Vector3, Vector4};

use super::FrameCoordinates;
use crate::rotation::{ep_g_local, ep_rotation};

/// Points per block.
const LANES: usize = 8;

/// A modal shape rearranged for evaluation: per block of [`LANES`] points, x̄ as
/// `[component][lane]` and the mode rows as `[mode][component][lane]` (a partial last block
/// padded with zeros).
#[derive(Debug, Clone)]
pub(super) struct ModalKernel {
    /// Number of points.
    n: usize,
    /// Modal coordinates used.
    m: usize,
    /// How q carries the frame.
    frame: FrameCoordinates,
    /// x̄ \[m\], body frame: blocks × 3 × LANES.
    x: Vec<f64>,
    /// Mode rows \[m per unit ζ\]: blocks × m × 3 × LANES.
    rows: Vec<f64>,
}

/// The values of the points of one block, x y z per point.
struct Block {
    points: [[f64; 3]; LANES],
    displacement: [f64; 3 * LANES],
    displacement_local: [f64; 3 * LANES],
    velocity: [f64; 3 * LANES],
}

/// The body motion of one frame: r0 \[m\], ṙ0 \[m/s\], the frame matrix A, its rate, ζ, ζ̇.
#[derive(Clone, Copy)]
struct Motion<'a> {
    r0: [f64; 3],
    r0_dot: [f64; 3],
    a: [[f64; 3]; 3],
    rate: FrameRate,
    zeta: &'a [f64],
    zeta_dot: &'a [f64],
}

/// How the frame moves: ṙ = ṙ0 + A (w × p + u̇) with the body-axes angular velocity w \[rad/s\]
/// (Euler parameters), or ṙ = ṙ0 + Ȧ p + A u̇ with the rate Ȧ of the natural coordinates.
#[derive(Clone, Copy)]
enum FrameRate {
    Spin([f64; 3]),
    Rate([[f64; 3]; 3]),
}

fn rows3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

impl<'a> Motion<'a> {
    /// The motion at q, q̇ with `m` modal coordinates: q = [r0, θ, ζ] with θ normalised, or
    /// q = [r0, a₁, a₂, a₃, ζ] with A = [a₁ a₂ a₃] used as it is (docs/theory.md §11.1).
    fn new(q: &'a [f64], v: &'a [f64], m: usize, frame: FrameCoordinates) -> Motion<'a> {
        let (a, rate, first) = match frame {
            FrameCoordinates::EulerParameters => {
                let theta = Vector4::new(q[3], q[4], q[5], q[6]);
                let theta = theta / theta.norm();
                let theta_dot = Vector4::new(v[3], v[4], v[5], v[6]);
                let a: Matrix3<f64> = ep_rotation(&theta);
                let w = ep_g_local(&theta) * theta_dot;
                (a, FrameRate::Spin([w.x, w.y, w.z]), 7)
            }
            FrameCoordinates::Natural => {
                let a = Matrix3::from_column_slice(&q[3..12]);
                let ad = Matrix3::from_column_slice(&v[3..12]);
                (a, FrameRate::Rate(rows3(&ad)), 12)
            }
            FrameCoordinates::Fixed { rotation } => {
                let a = Matrix3::from_fn(|i, j| rotation[i][j]);
                (a, FrameRate::Spin([0.0; 3]), 3)
            }
        };
        Motion {
            r0: [q[0], q[1], q[2]],
            r0_dot: [v[0], v[1], v[2]],
            a: rows3(&a),
            rate,
            zeta: &q[first..first + m],
            zeta_dot: &v[first..first + m],
        }
    }
}

impl ModalKernel {
    /// The kernel of body-frame points `points` with mode rows `mode_rows` (3·points × `m`,
    /// row-major) of a body whose coordinates carry the frame as `frame`.
    pub(super) fn new(
        points: &[Vector3<f64>],
        mode_rows: &[f64],
        m: usize,
        frame: FrameCoordinates,
    ) -> ModalKernel {
        let n = points.len();
        let blocks = n.div_ceil(LANES);
        let mut x = vec![0.0; blocks * 3 * LANES];
        let mut rows = vec![0.0; blocks * m * 3 * LANES];
        for (i, p) in points.iter().enumerate() {
            let (b, l) = (i / LANES, i % LANES);
            for c in 0..3 {
                x[(b * 3 + c) * LANES + l] = p[c];
                for j in 0..m {
                    rows[((b * m + j) * 3 + c) * LANES + l] = mode_rows[(3 * i + c) * m + j];
                }
            }
        }
        ModalKernel {
            n,
            m,
            frame,
            x,
            rows,
        }
    }

    /// Evaluates every point at q = [r0, θ, ζ], q̇ (θ normalised before use) or
    /// q = [r0, a₁, a₂, a₃, ζ], q̇ (natural coordinates, A as it is) and hands them,
    /// in order and a few at a time, to `sink`: their global positions r \[m\] and their
    /// point fields `[A u, u, ṙ]` (displacement global, displacement local \[m\], velocity
    /// \[m/s\]; x y z per point).
    pub(super) fn eval(&self, q: &[f64], v: &[f64], sink: impl FnMut(&[[f64; 3]], [&[f64]; 3])) {
        let motion = Motion::new(q, v, self.m, self.frame);
        #[cfg(target_arch = "x86_64")]
        if crate::kernels::has_avx() {
            // SAFETY: the CPU has AVX (checked just above).
            unsafe { self.blocks_avx(&motion, sink) };
            return;
        }
        self.blocks(&motion, sink);
    }

    /// [`ModalKernel::blocks`] compiled for AVX: four points per instruction, the twelve
    /// running sums of a block in registers. No FMA, so the values are the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn blocks_avx(&self, motion: &Motion<'_>, sink: impl FnMut(&[[f64; 3]], [&[f64]; 3])) {
        self.blocks(motion, sink);
    }

    /// Evaluates the blocks of points at `motion`, handing each point to `sink`.
    #[inline(always)]
    fn blocks(&self, motion: &Motion<'_>, mut sink: impl FnMut(&[[f64; 3]], [&[f64]; 3])) {
        let Motion {
            r0: r0_,
            r0_dot,
            a,
            rate,
            zeta,
            zeta_dot,
        } = *motion;
        let m = self.m;
        let block_rows = 3 * LANES * m;
        for (b, xb) in self.x.chunks_exact(3 * LANES).enumerate() {
            let rb = &self.rows[b * block_rows..(b + 1) * block_rows];
            // u = Ψ ζ, u̇ = Ψ ζ̇ of the block's points, summed over the modes in order
            let mut u = [[0.0; LANES]; 3];
            let mut ud = [[0.0; LANES]; 3];
            for ((mode, &z), &zd) in rb.chunks_exact(3 * LANES).zip(zeta).zip(zeta_dot) {
                for c in 0..3 {
                    let row = &mode[c * LANES..(c + 1) * LANES];
                    for l in 0..LANES {
                        u[c][l] += row[l] * z;
                        ud[c][l] += row[l] * zd;
                    }
                }
            }
            let mut p = [[0.0; LANES]; 3];
            for c in 0..3 {
                for l in 0..LANES {
                    p[c][l] = xb[c * LANES + l] + u[c][l];
                }
            }
            // B y, summed column by column as nalgebra does
            let times = |b: &[[f64; 3]; 3], y: &[[f64; LANES]; 3]| {
                let mut out = [[0.0; LANES]; 3];
                for (r, o) in out.iter_mut().enumerate() {
                    for l in 0..LANES {
                        o[l] = b[r][0] * y[0][l] + b[r][1] * y[1][l] + b[r][2] * y[2][l];
                    }
                }
                out
            };
            let (ap, d) = (times(&a, &p), times(&a, &u));
            let vl = match rate {
                FrameRate::Spin(w) => {
                    let mut s = [[0.0; LANES]; 3]; // w × p + u̇
                    for l in 0..LANES {
                        s[0][l] = (w[1] * p[2][l] - w[2] * p[1][l]) + ud[0][l];
                        s[1][l] = (w[2] * p[0][l] - w[0] * p[2][l]) + ud[1][l];
                        s[2][l] = (w[0] * p[1][l] - w[1] * p[0][l]) + ud[2][l];
                    }
                    times(&a, &s)
                }
                FrameRate::Rate(ad) => {
                    // Ȧ p + A u̇
                    let (dp, au) = (times(&ad, &p), times(&a, &ud));
                    let mut s = [[0.0; LANES]; 3];
                    for c in 0..3 {
                        for l in 0..LANES {
                            s[c][l] = dp[c][l] + au[c][l];
                        }
                    }
                    s
                }
            };
            let count = (self.n - b * LANES).min(LANES);
            let mut block = Block {
                points: [[0.0; 3]; LANES],
                displacement: [0.0; 3 * LANES],
                displacement_local: [0.0; 3 * LANES],
                velocity: [0.0; 3 * LANES],
            };
            for l in 0..LANES {
                block.points[l] = [r0_[0] + ap[0][l], r0_[1] + ap[1][l], r0_[2] + ap[2][l]];
                for c in 0..3 {
                    block.displacement[3 * l + c] = d[c][l];
                    block.displacement_local[3 * l + c] = u[c][l];
                    block.velocity[3 * l + c] = r0_dot[c] + vl[c][l];
                }
            }
            sink(
                &block.points[..count],
                [
                    &block.displacement[..3 * count],
                    &block.displacement_local[..3 * count],
                    &block.velocity[..3 * count],
                ],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain evaluation, point by point with nalgebra.
    fn plain(x: &[Vector3<f64>], rows: &[f64], m: usize, q: &[f64], v: &[f64]) -> Vec<f64> {
        let theta = Vector4::new(q[3], q[4], q[5], q[6]).normalize();
        let a = ep_rotation(&theta);
        let w = ep_g_local(&theta) * Vector4::new(v[3], v[4], v[5], v[6]);
        let mut out = Vec::new();
        for (i, xi) in x.iter().enumerate() {
            let row = |c: usize, z: &[f64]| {
                let r = &rows[(3 * i + c) * m..(3 * i + c + 1) * m];
                r.iter().zip(z).fold(0.0, |s, (p, z)| s + p * z)
            };
            let u = Vector3::from_fn(|c, _| row(c, &q[7..]));
            let ud = Vector3::from_fn(|c, _| row(c, &v[7..]));
            let p = xi + u;
            let r = Vector3::new(q[0], q[1], q[2]) + a * p;
            let vel = Vector3::new(v[0], v[1], v[2]) + a * (w.cross(&p) + ud);
            for vec in [r, a * u, u, vel] {
                out.extend_from_slice(vec.as_slice());
            }
        }
        out
    }

    /// Appends r, A u, u, ṙ of each point of a block, as [`plain`] orders them.
    fn collect(out: &mut Vec<f64>, r: &[[f64; 3]], fields: [&[f64]; 3]) {
        for (i, p) in r.iter().enumerate() {
            out.extend_from_slice(p);
            for f in fields {
                out.extend_from_slice(&f[3 * i..3 * i + 3]);
            }
        }
    }

    #[test]
    fn blocked_evaluation_equals_the_plain_one_bit_for_bit() {
        // 19 points: two full blocks and a partial one; 5 modes; odd values
        let n = 19;
        let m = 5;
        let f = |k: usize| ((k as f64) * 0.7311).sin() * (1.0 + k as f64 * 1e-3);
        let x: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(f(3 * i), f(3 * i + 1), f(3 * i + 2)))
            .collect();
        let rows: Vec<f64> = (0..3 * n * m).map(|k| 1e-2 * f(k + 1000)).collect();
        let mut q = vec![0.3, -0.2, 0.1, 0.9, 0.1, -0.3, 0.2];
        let mut v = vec![0.5, 0.25, -1.0, 0.1, -0.2, 0.3, 0.05];
        q.extend((0..m).map(|j| f(j + 77)));
        v.extend((0..m).map(|j| f(j + 99)));
        let expect = plain(&x, &rows, m, &q, &v);
        let kernel = ModalKernel::new(&x, &rows, m, FrameCoordinates::EulerParameters);
        // the dispatched path (AVX where the CPU has it) and the portable one
        let mut dispatched = Vec::new();
        kernel.eval(&q, &v, |r, fl| collect(&mut dispatched, r, fl));
        let mut portable = Vec::new();
        kernel.blocks(
            &Motion::new(&q, &v, m, FrameCoordinates::EulerParameters),
            |r, fl| collect(&mut portable, r, fl),
        );
        for got in [dispatched, portable] {
            assert_eq!(got.len(), expect.len());
            for (k, (g, e)) in got.iter().zip(&expect).enumerate() {
                assert_eq!(g.to_bits(), e.to_bits(), "value {k}: {g} vs {e}");
            }
        }
        // a rigid shape (no modes) is the rotated, moved points
        let mut got = Vec::new();
        ModalKernel::new(&x, &[], 0, FrameCoordinates::EulerParameters).eval(
            &q[..7],
            &v[..7],
            |r, fl| collect(&mut got, r, fl),
        );
        assert_eq!(got, plain(&x, &[], 0, &q[..7], &v[..7]));
    }

    #[test]
    fn natural_coordinates_give_r_of_q_and_its_rate() {
        let (n, m) = (13, 4);
        let f = |k: usize| ((k as f64) * 0.5173).cos() * (1.0 + k as f64 * 1e-3);
        let x: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(f(3 * i), f(3 * i + 1), f(3 * i + 2)))
            .collect();
        let rows: Vec<f64> = (0..3 * n * m).map(|k| 1e-2 * f(k + 500)).collect();
        let kernel = ModalKernel::new(&x, &rows, m, FrameCoordinates::Natural);
        let row = |i: usize, c: usize, z: &[f64]| -> f64 {
            rows[(3 * i + c) * m..(3 * i + c + 1) * m]
                .iter()
                .zip(z)
                .map(|(p, z)| p * z)
                .sum()
        };
        // (1) any A, Ȧ: r = r0 + A (x̄ + Ψζ), ṙ = ṙ0 + Ȧ (x̄ + Ψζ) + A Ψζ̇, displacement A Ψζ
        let mut q: Vec<f64> = (0..12 + m).map(|k| f(k + 40)).collect();
        let v: Vec<f64> = (0..12 + m).map(|k| f(k + 60)).collect();
        q[3] += 1.0; // a generic, non-orthonormal A
        let (a, ad) = (
            Matrix3::from_column_slice(&q[3..12]),
            Matrix3::from_column_slice(&v[3..12]),
        );
        let mut expect = Vec::new();
        for (i, xi) in x.iter().enumerate() {
            let u = Vector3::from_fn(|c, _| row(i, c, &q[12..]));
            let ud = Vector3::from_fn(|c, _| row(i, c, &v[12..]));
            let p = xi + u;
            let r = Vector3::new(q[0], q[1], q[2]) + a * p;
            let vel = Vector3::new(v[0], v[1], v[2]) + ad * p + a * ud;
            for vec in [r, a * u, u, vel] {
                expect.extend_from_slice(vec.as_slice());
            }
        }
        let mut got = Vec::new();
        kernel.eval(&q, &v, |r, fl| collect(&mut got, r, fl));
        assert_eq!(got.len(), expect.len());
        let err = got
            .iter()
            .zip(&expect)
            .map(|(g, e)| (g - e).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-14, "natural-coordinate frame off by {err:e}");
        // (2) A = A(θ), Ȧ = A w~ (w = G_b θ̇): the frame of the same motion in Euler parameters
        let theta = Vector4::new(0.9, 0.1, -0.3, 0.2).normalize();
        let theta_dot = Vector4::new(0.1, -0.2, 0.3, 0.05);
        let theta_dot = theta_dot - theta * theta.dot(&theta_dot);
        let a = ep_rotation(&theta);
        let ad = a * (ep_g_local(&theta) * theta_dot).cross_matrix();
        let mut qe = vec![0.3, -0.2, 0.1];
        qe.extend_from_slice(theta.as_slice());
        qe.extend((0..m).map(|j| f(j + 77)));
        let mut ve = vec![0.5, 0.25, -1.0];
        ve.extend_from_slice(theta_dot.as_slice());
        ve.extend((0..m).map(|j| f(j + 99)));
        let mut qn = qe[..3].to_vec();
        qn.extend_from_slice(a.as_slice());
        qn.extend_from_slice(&qe[7..]);
        let mut vn = ve[..3].to_vec();
        vn.extend_from_slice(ad.as_slice());
        vn.extend_from_slice(&ve[7..]);
        let (mut euler, mut natural) = (Vec::new(), Vec::new());
        ModalKernel::new(&x, &rows, m, FrameCoordinates::EulerParameters).eval(
            &qe,
            &ve,
            |r, fl| collect(&mut euler, r, fl),
        );
        kernel.eval(&qn, &vn, |r, fl| collect(&mut natural, r, fl));
        let err = euler
            .iter()
            .zip(&natural)
            .map(|(g, e)| (g - e).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-14, "natural vs Euler-parameter frame: {err:e}");
    }

    #[test]
    fn a_fixed_frame_is_the_euler_frame_at_rest() {
        // q = [r0, ζ] with A = A(θ) constant equals q = [r0, θ, ζ] with θ̇ = 0
        let (n, m) = (11, 3);
        let f = |k: usize| ((k as f64) * 0.3917).sin() * (1.0 + k as f64 * 1e-3);
        let x: Vec<Vector3<f64>> = (0..n)
            .map(|i| Vector3::new(f(3 * i), f(3 * i + 1), f(3 * i + 2)))
            .collect();
        let rows: Vec<f64> = (0..3 * n * m).map(|k| 1e-2 * f(k + 300)).collect();
        let theta = Vector4::new(0.8, -0.2, 0.4, 0.1).normalize();
        let a = ep_rotation(&theta);
        let rotation = [0, 1, 2].map(|i| [a[(i, 0)], a[(i, 1)], a[(i, 2)]]);
        let mut qe = vec![0.3, -0.2, 0.1];
        qe.extend_from_slice(theta.as_slice());
        qe.extend((0..m).map(|j| f(j + 17)));
        let mut ve = vec![0.5, 0.25, -1.0, 0.0, 0.0, 0.0, 0.0];
        ve.extend((0..m).map(|j| f(j + 29)));
        let qf: Vec<f64> = qe[..3].iter().chain(&qe[7..]).copied().collect();
        let vf: Vec<f64> = ve[..3].iter().chain(&ve[7..]).copied().collect();
        let (mut euler, mut fixed) = (Vec::new(), Vec::new());
        ModalKernel::new(&x, &rows, m, FrameCoordinates::EulerParameters).eval(
            &qe,
            &ve,
            |r, fl| collect(&mut euler, r, fl),
        );
        ModalKernel::new(&x, &rows, m, FrameCoordinates::Fixed { rotation }).eval(
            &qf,
            &vf,
            |r, fl| collect(&mut fixed, r, fl),
        );
        assert_eq!(euler.len(), fixed.len());
        let err = euler
            .iter()
            .zip(&fixed)
            .map(|(g, e)| (g - e).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-14,
            "fixed vs Euler-parameter frame at rest: {err:e}"
        );
    }
}
