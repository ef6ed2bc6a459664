//! Quadrature rules on the reference elements (Gmsh's reference cells): the unit tetrahedron
//! {ξ,η,ζ ≥ 0, ξ+η+ζ ≤ 1} (volume 1/6), the cube [−1,1]³ (volume 8) and the wedge
//! (unit triangle × [−1,1], volume 1).

/// A quadrature rule: points in reference coordinates and their weights (the weights sum to
/// the reference cell's volume).
#[derive(Debug, Clone, PartialEq)]
pub struct QuadratureRule {
    /// Reference coordinates (ξ, η, ζ) of the points.
    pub points: Vec<[f64; 3]>,
    /// Weights, one per point.
    pub weights: Vec<f64>,
    /// Exactness: total polynomial degree for tetrahedra; for cubes the degree in each variable;
    /// for wedges the total degree on the triangle (ξ, η) — the degree in ζ is `line_degree`.
    pub degree: usize,
    /// For wedges: degree in ζ integrated exactly; equal to `degree` otherwise.
    pub line_degree: usize,
}

impl QuadratureRule {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// True if the rule has no point.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
}

/// Gauss–Legendre points and weights on [−1, 1] with `n` = 1..=4 points (exact to degree 2n−1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    match n {
        1 => (vec![0.0], vec![2.0]),
        2 => {
            let a = 1.0 / 3f64.sqrt();
            (vec![-a, a], vec![1.0, 1.0])
        }
        3 => {
            let a = (3.0f64 / 5.0).sqrt();
            (vec![-a, 0.0, a], vec![5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])
        }
        4 => {
            let s = (6.0f64 / 5.0).sqrt();
            let a = ((3.0 - 2.0 * s) / 7.0).sqrt();
            let b = ((3.0 + 2.0 * s) / 7.0).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            (vec![-b, -a, a, b], vec![wb, wa, wa, wb])
        }
        _ => panic!("gauss_legendre: {n} points not tabulated (1..=4)"),
    }
}

/// Tensor Gauss rule with `n`³ points on [−1,1]³ (exact to degree 2n−1 in each variable).
pub fn hex_gauss(n: usize) -> QuadratureRule {
    let (x, w) = gauss_legendre(n);
    let mut points = Vec::with_capacity(n * n * n);
    let mut weights = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                points.push([x[i], x[j], x[k]]);
                weights.push(w[i] * w[j] * w[k]);
            }
        }
    }
    QuadratureRule {
        points,
        weights,
        degree: 2 * n - 1,
        line_degree: 2 * n - 1,
    }
}

/// Tetrahedron rule exact for total degree `degree` ≤ 5: 1 point (degree 1), 4 points
/// (degree 2) or the 14-point positive-weight rule (degree 5, Walkington / Jaśkowiec–Sukumar).
pub fn tet_rule(degree: usize) -> QuadratureRule {
    let mut points = Vec::new();
    let mut weights = Vec::new();
    let push_aaab = |a: f64, w: f64, points: &mut Vec<[f64; 3]>, weights: &mut Vec<f64>| {
        let b = 1.0 - 3.0 * a;
        for p in [[a, a, a], [b, a, a], [a, b, a], [a, a, b]] {
            points.push(p);
            weights.push(w);
        }
    };
    let real_degree = match degree {
        0 | 1 => {
            points.push([0.25; 3]);
            weights.push(1.0 / 6.0);
            1
        }
        2 => {
            let a = (5.0 - 5f64.sqrt()) / 20.0;
            push_aaab(a, 1.0 / 24.0, &mut points, &mut weights);
            2
        }
        3..=5 => {
            push_aaab(
                0.09273525031089122,
                0.012248840519393659,
                &mut points,
                &mut weights,
            );
            push_aaab(
                0.3108859192633006,
                0.018781320953002643,
                &mut points,
                &mut weights,
            );
            let a = 0.04550370412564965;
            let b = 0.5 - a;
            let w = 0.007091003462846912;
            for p in [
                [a, a, b],
                [a, b, a],
                [b, a, a],
                [a, b, b],
                [b, a, b],
                [b, b, a],
            ] {
                points.push(p);
                weights.push(w);
            }
            5
        }
        _ => panic!("tet_rule: degree {degree} not tabulated (<= 5)"),
    };
    QuadratureRule {
        points,
        weights,
        degree: real_degree,
        line_degree: real_degree,
    }
}

/// Triangle rule on {ξ,η ≥ 0, ξ+η ≤ 1} (area 1/2) exact for total degree `degree` ≤ 5:
/// 1 point (1), 3 points (2), 7-point Radon rule (5). Returns (points (ξ,η), weights, degree).
pub fn triangle_rule(degree: usize) -> (Vec<[f64; 2]>, Vec<f64>, usize) {
    match degree {
        0 | 1 => (vec![[1.0 / 3.0; 2]], vec![0.5], 1),
        2 => (
            vec![
                [1.0 / 6.0, 1.0 / 6.0],
                [2.0 / 3.0, 1.0 / 6.0],
                [1.0 / 6.0, 2.0 / 3.0],
            ],
            vec![1.0 / 6.0; 3],
            2,
        ),
        3..=5 => {
            let s = 15f64.sqrt();
            let a1 = (6.0 - s) / 21.0;
            let a2 = (6.0 + s) / 21.0;
            let w1 = (155.0 - s) / 2400.0;
            let w2 = (155.0 + s) / 2400.0;
            let b1 = 1.0 - 2.0 * a1;
            let b2 = 1.0 - 2.0 * a2;
            (
                vec![
                    [1.0 / 3.0, 1.0 / 3.0],
                    [a1, a1],
                    [b1, a1],
                    [a1, b1],
                    [a2, a2],
                    [b2, a2],
                    [a2, b2],
                ],
                vec![9.0 / 80.0, w1, w1, w1, w2, w2, w2],
                5,
            )
        }
        _ => panic!("triangle_rule: degree {degree} not tabulated (<= 5)"),
    }
}

/// Wedge rule: triangle rule of total degree `tri_degree` × Gauss rule with `line_points`
/// points in ζ.
pub fn wedge_rule(tri_degree: usize, line_points: usize) -> QuadratureRule {
    let (tp, tw, deg) = triangle_rule(tri_degree);
    let (lx, lw) = gauss_legendre(line_points);
    let mut points = Vec::with_capacity(tp.len() * lx.len());
    let mut weights = Vec::with_capacity(tp.len() * lx.len());
    for (z, wz) in lx.iter().zip(&lw) {
        for (p, w) in tp.iter().zip(&tw) {
            points.push([p[0], p[1], *z]);
            weights.push(w * wz);
        }
    }
    QuadratureRule {
        points,
        weights,
        degree: deg,
        line_degree: 2 * line_points - 1,
    }
}
