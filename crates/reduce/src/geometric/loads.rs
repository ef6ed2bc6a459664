//! The unit inertial load cases (docs/theory.md §13.11). A point at x̄ (body axes, relative to
//! the frame origin) of a body whose frame moves with angular velocity ω, angular acceleration
//! α and origin acceleration a₀ (all in body axes), under gravity g, carries the d'Alembert
//! body force −ρ b(x̄) with
//!
//!   b(x̄) = (a₀ − g) + α × x̄ + ω × (ω × x̄) = (a₀ − g) + α × x̄ + (ωωᵀ − |ω|² I) x̄,
//!
//! which is linear in the twelve load factors λ = (ω_x², ω_y², ω_z², ω_yω_z, ω_xω_z, ω_xω_y,
//! α_x, α_y, α_z, (a₀ − g)_x, (a₀ − g)_y, (a₀ − g)_z). Case c is b with λ_c = 1 and the others 0
//! (for the off-diagonal centrifugal cases ωωᵀ = eᵢeⱼᵀ + eⱼeᵢᵀ, so that Σ_c λ_c W_c = ωωᵀ).
//! Its consistent nodal load is f_c = −M̄ b_c(x̄): exact for the isoparametric elements, since
//! b_c is linear in x̄.

use faer::sparse::SparseColMat;
use faer::Mat;

use crate::reduced::apply_mass;

/// Number of unit load cases.
pub const N_CASES: usize = 12;

/// Names of the unit load cases, in storage order (the load factor of each: (rad/s)² for the
/// `ww_*` centrifugal cases, rad/s² for `alpha_*`, m/s² for `accel_*`).
pub const CASES: [&str; N_CASES] = flexbody_io::body::GEOMETRIC_CASES;

/// Index pairs (i, j) of the six centrifugal cases, in [`CASES`] order.
pub const CENTRIFUGAL_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// The acceleration field b_c(x̄) of case `c` at the point `x` (m/s² per unit load factor).
pub fn unit_acceleration(c: usize, x: &[f64; 3]) -> [f64; 3] {
    match c {
        0..=5 => {
            let (i, j) = CENTRIFUGAL_PAIRS[c];
            // (W − tr W I) x with W = eᵢeⱼᵀ + eⱼeᵢᵀ (i ≠ j) or eᵢeᵢᵀ
            let mut b = [0.0; 3];
            if i == j {
                for (d, bd) in b.iter_mut().enumerate() {
                    if d != i {
                        *bd = -x[d];
                    }
                }
            } else {
                b[i] = x[j];
                b[j] = x[i];
            }
            b
        }
        6..=8 => {
            let mut e = [0.0; 3];
            e[c - 6] = 1.0;
            [
                e[1] * x[2] - e[2] * x[1],
                e[2] * x[0] - e[0] * x[2],
                e[0] * x[1] - e[1] * x[0],
            ]
        }
        _ => {
            let mut e = [0.0; 3];
            e[c - 9] = 1.0;
            e
        }
    }
}

/// The acceleration fields of all cases at the nodes (3n × 12, interleaved rows).
pub fn unit_accelerations(nodes: &[[f64; 3]]) -> Mat<f64> {
    Mat::from_fn(3 * nodes.len(), N_CASES, |r, c| {
        unit_acceleration(c, &nodes[r / 3])[r % 3]
    })
}

/// The consistent nodal loads f_c = −M̄ b_c (3n × 12, N per unit load factor) with the scalar
/// consistent mass `m_s` (n × n, kg) and the node coordinates `nodes` (m, frame origin at the
/// coordinate origin).
pub fn unit_loads(m_s: &SparseColMat<usize, f64>, nodes: &[[f64; 3]]) -> Mat<f64> {
    let b = unit_accelerations(nodes);
    let mut f = apply_mass(m_s, b.as_ref());
    for j in 0..f.ncols() {
        for i in 0..f.nrows() {
            f[(i, j)] = -f[(i, j)];
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cases_combine_to_the_rigid_body_acceleration_field() {
        let (w, al, a) = ([0.3, -1.2, 2.1], [0.5, 0.7, -0.4], [1.0, -2.0, 9.0]);
        let x = [0.4, -0.25, 1.3];
        let lambda = [
            w[0] * w[0],
            w[1] * w[1],
            w[2] * w[2],
            w[1] * w[2],
            w[0] * w[2],
            w[0] * w[1],
            al[0],
            al[1],
            al[2],
            a[0],
            a[1],
            a[2],
        ];
        let cross = |p: [f64; 3], q: [f64; 3]| {
            [
                p[1] * q[2] - p[2] * q[1],
                p[2] * q[0] - p[0] * q[2],
                p[0] * q[1] - p[1] * q[0],
            ]
        };
        let wx = cross(w, x);
        let expected: Vec<f64> = (0..3)
            .map(|d| a[d] + cross(al, x)[d] + cross(w, wx)[d])
            .collect();
        for (d, e) in expected.iter().enumerate() {
            let sum: f64 = (0..N_CASES)
                .map(|c| lambda[c] * unit_acceleration(c, &x)[d])
                .sum();
            assert!((sum - e).abs() < 1e-14, "component {d}: {sum} vs {e}");
        }
    }
}
