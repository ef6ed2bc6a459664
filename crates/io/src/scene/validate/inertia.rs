//! Rigid-body mass properties given in the scene: mass > 0, finite centre of mass, and an
//! inertia tensor that a real body can have (symmetric, positive definite, principal moments
//! obeying the triangle inequality).

use toml::Spanned;

use super::{values, Checker};
use crate::scene::error::ProblemKind;
use crate::scene::schema::MassProperties;

/// Relative tolerance of the symmetry and triangle-inequality checks (relative to the largest
/// entry / the trace).
pub(crate) const INERTIA_TOLERANCE: f64 = 1e-9;

/// Validates `mass`, `com`, `inertia`.
pub(crate) fn mass_properties(
    c: &mut Checker,
    mass: &Spanned<f64>,
    com: &Spanned<[f64; 3]>,
    inertia: &Spanned<[[f64; 3]; 3]>,
) -> Option<MassProperties> {
    let mass = values::positive(c, "mass", " in kg", mass);
    let com = values::finite(c, "com", com);
    let inertia = tensor(c, inertia);
    Some(MassProperties {
        mass: mass?,
        com: com?,
        inertia: inertia?,
    })
}

fn tensor(c: &mut Checker, raw: &Spanned<[[f64; 3]; 3]>) -> Option<[[f64; 3]; 3]> {
    let j = *raw.get_ref();
    let bad = |c: &mut Checker, why: String| {
        c.report(
            &raw.span(),
            ProblemKind::BadInertia,
            format!("`inertia` (about the centre of mass, body axes, kg·m²) {why}"),
        );
    };
    if !j.iter().flatten().all(|x| x.is_finite()) {
        bad(c, "must contain finite numbers".into());
        return None;
    }
    let scale = j.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    let asym = (0..3)
        .flat_map(|r| (0..3).map(move |s| (r, s)))
        .fold(0.0_f64, |m, (r, s)| m.max((j[r][s] - j[s][r]).abs()));
    if asym > INERTIA_TOLERANCE * scale {
        bad(
            c,
            format!("must be symmetric; |J_ij − J_ji| is up to {asym:e}"),
        );
        return None;
    }
    let moments = principal_moments(&j);
    if moments[0] <= INERTIA_TOLERANCE * scale {
        bad(
            c,
            format!(
                "must be positive definite; its principal moments are {moments:?}; off-diagonal \
                 entries are −(products of inertia)"
            ),
        );
        return None;
    }
    let trace = moments.iter().sum::<f64>();
    if moments[2] > moments[0] + moments[1] + INERTIA_TOLERANCE * trace {
        bad(
            c,
            format!(
                "violates the triangle inequality: principal moments {moments:?}, the largest \
                 exceeds the sum of the other two, which no mass distribution allows"
            ),
        );
        return None;
    }
    Some(j)
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (closed form, Smith 1961).
pub(crate) fn principal_moments(j: &[[f64; 3]; 3]) -> [f64; 3] {
    let p1 = j[0][1].powi(2) + j[0][2].powi(2) + j[1][2].powi(2);
    let mut e = if p1 == 0.0 {
        [j[0][0], j[1][1], j[2][2]]
    } else {
        let q = (j[0][0] + j[1][1] + j[2][2]) / 3.0;
        let p2 = (j[0][0] - q).powi(2) + (j[1][1] - q).powi(2) + (j[2][2] - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        let b = |r: usize, s: usize| (j[r][s] - if r == s { q } else { 0.0 }) / p;
        let det = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
            - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
            + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
        let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
        let largest = q + 2.0 * p * phi.cos();
        let smallest = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
        [smallest, 3.0 * q - largest - smallest, largest]
    };
    e.sort_by(f64::total_cmp);
    e
}
