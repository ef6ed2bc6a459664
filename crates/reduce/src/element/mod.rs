//! Solid element library: reference nodes (Gmsh order), shape functions and their reference
//! gradients, quadrature rules, and the element mass and stiffness matrices.
//!
//! Every family is isoparametric: the geometry is interpolated with the same shape functions as
//! the displacement, so curved (non-midpoint) edge nodes of quadratic elements (tet10, hex20,
//! hex27, wedge15) are supported; det J is then checked at every quadrature point of both rules.
//! What each rule integrates exactly is documented in the family's module; in short, with full
//! integration everywhere:
//!
//! | family | mass rule | stiffness rule | exact for |
//! |---|---|---|---|
//! | tet4 | 4 pt (deg 2) | 1 pt | every tet4 |
//! | tet10 | 14 pt (deg 5) | 4 pt (deg 2) | straight-sided; total mass also curved |
//! | hex8 | 3×3×3 | 2×2×2 | mass: every hex8; stiffness: parallelepipeds |
//! | hex20, hex27 | 3×3×3 | 3×3×3 | parallelepipeds; total mass any geometry |
//! | wedge6 | tri 7 pt × 3 | tri 3 pt × 2 | mass: every wedge6; stiffness: affine prisms |
//! | wedge15 | tri 7 pt × 3 | tri 7 pt × 3 | affine prisms; total mass any geometry |
//!
//! On non-affine geometry the stiffness integrand is rational and no rule is exact; all families
//! still pass the patch test there (see `tests/element_patch.rs`).

pub mod geometric;
pub mod hex20;
pub mod hex27;
pub mod hex8;
pub mod matrices;
pub mod quadrature;
pub mod tet10;
pub mod tet4;
pub mod wedge15;
pub mod wedge6;

use std::sync::LazyLock;

use flexbody_io::ElementKind;

pub use matrices::{
    element_matrices, physical_gradients, ElementMatrices, JacobianError, JacobianProblem,
};
pub use quadrature::QuadratureRule;

/// The solid (volume) element kinds the library supports.
pub const SOLID_KINDS: [ElementKind; 7] = [
    ElementKind::Tet4,
    ElementKind::Tet10,
    ElementKind::Hex8,
    ElementKind::Hex20,
    ElementKind::Hex27,
    ElementKind::Wedge6,
    ElementKind::Wedge15,
];

/// Shape functions (or reference gradients) tabulated at the points of a quadrature rule.
#[derive(Debug, Clone)]
pub struct Tabulation {
    /// Weights of the rule, one per point.
    pub weights: Vec<f64>,
    /// Nᵢ at point q: `shape[q * k + i]`.
    pub shape: Vec<f64>,
    /// ∂Nᵢ/∂(ξ,η,ζ) at point q: `gradients[q * k + i]`.
    pub gradients: Vec<[f64; 3]>,
}

impl Tabulation {
    fn new(rule: &QuadratureRule, k: usize, family: &FamilyFns) -> Tabulation {
        let q = rule.len();
        let mut shape = vec![0.0; q * k];
        let mut gradients = vec![[0.0; 3]; q * k];
        for (p, xi) in rule.points.iter().enumerate() {
            (family.shape)(*xi, &mut shape[p * k..(p + 1) * k]);
            (family.gradients)(*xi, &mut gradients[p * k..(p + 1) * k]);
        }
        Tabulation {
            weights: rule.weights.clone(),
            shape,
            gradients,
        }
    }

    /// Number of quadrature points.
    pub fn len(&self) -> usize {
        self.weights.len()
    }

    /// True if there is no point.
    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }
}

struct FamilyFns {
    shape: fn([f64; 3], &mut [f64]),
    gradients: fn([f64; 3], &mut [[f64; 3]]),
}

/// One element family: reference cell, shape functions, quadrature rules and their
/// tabulations.
pub struct ElementFamily {
    /// The element kind (Gmsh type).
    pub kind: ElementKind,
    /// Reference coordinates of the nodes in Gmsh order.
    pub reference_nodes: &'static [[f64; 3]],
    /// Volume of the reference cell (1/6 tetrahedron, 8 cube, 1 wedge).
    pub reference_volume: f64,
    /// Rule used for the consistent mass.
    pub mass_rule: QuadratureRule,
    /// Rule used for the stiffness.
    pub stiffness_rule: QuadratureRule,
    /// Shape functions and gradients at the mass rule's points.
    pub mass_table: Tabulation,
    /// Shape functions and gradients at the stiffness rule's points.
    pub stiffness_table: Tabulation,
    fns: FamilyFns,
}

impl std::fmt::Debug for ElementFamily {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ElementFamily")
            .field("kind", &self.kind)
            .field("mass_points", &self.mass_rule.len())
            .field("stiffness_points", &self.stiffness_rule.len())
            .finish()
    }
}

impl ElementFamily {
    fn new(
        kind: ElementKind,
        reference_nodes: &'static [[f64; 3]],
        reference_volume: f64,
        fns: FamilyFns,
        mass_rule: QuadratureRule,
        stiffness_rule: QuadratureRule,
    ) -> ElementFamily {
        let k = reference_nodes.len();
        debug_assert_eq!(k, kind.node_count());
        ElementFamily {
            kind,
            reference_nodes,
            reference_volume,
            mass_table: Tabulation::new(&mass_rule, k, &fns),
            stiffness_table: Tabulation::new(&stiffness_rule, k, &fns),
            mass_rule,
            stiffness_rule,
            fns,
        }
    }

    /// Number of nodes of one element.
    pub fn node_count(&self) -> usize {
        self.reference_nodes.len()
    }

    /// Shape functions Nᵢ at reference point `xi` into `n` (length = node count).
    pub fn shape(&self, xi: [f64; 3], n: &mut [f64]) {
        (self.fns.shape)(xi, n)
    }

    /// Reference gradients ∂Nᵢ/∂(ξ,η,ζ) at `xi` into `dn` (length = node count).
    pub fn gradients(&self, xi: [f64; 3], dn: &mut [[f64; 3]]) {
        (self.fns.gradients)(xi, dn)
    }
}

static FAMILIES: LazyLock<Vec<ElementFamily>> = LazyLock::new(|| {
    vec![
        ElementFamily::new(
            ElementKind::Tet4,
            &tet4::REFERENCE_NODES,
            1.0 / 6.0,
            FamilyFns {
                shape: tet4::shape,
                gradients: tet4::gradients,
            },
            tet4::mass_rule(),
            tet4::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Tet10,
            &tet10::REFERENCE_NODES,
            1.0 / 6.0,
            FamilyFns {
                shape: tet10::shape,
                gradients: tet10::gradients,
            },
            tet10::mass_rule(),
            tet10::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Hex8,
            &hex8::REFERENCE_NODES,
            8.0,
            FamilyFns {
                shape: hex8::shape,
                gradients: hex8::gradients,
            },
            hex8::mass_rule(),
            hex8::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Hex20,
            &hex20::REFERENCE_NODES,
            8.0,
            FamilyFns {
                shape: hex20::shape,
                gradients: hex20::gradients,
            },
            hex20::mass_rule(),
            hex20::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Hex27,
            &hex27::REFERENCE_NODES,
            8.0,
            FamilyFns {
                shape: hex27::shape,
                gradients: hex27::gradients,
            },
            hex27::mass_rule(),
            hex27::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Wedge6,
            &wedge6::REFERENCE_NODES,
            1.0,
            FamilyFns {
                shape: wedge6::shape,
                gradients: wedge6::gradients,
            },
            wedge6::mass_rule(),
            wedge6::stiffness_rule(),
        ),
        ElementFamily::new(
            ElementKind::Wedge15,
            &wedge15::REFERENCE_NODES,
            1.0,
            FamilyFns {
                shape: wedge15::shape,
                gradients: wedge15::gradients,
            },
            wedge15::mass_rule(),
            wedge15::stiffness_rule(),
        ),
    ]
});

/// The element family of `kind`, or `None` for surface kinds (tri/quad), which carry no mass
/// or stiffness.
pub fn family(kind: ElementKind) -> Option<&'static ElementFamily> {
    FAMILIES.iter().find(|f| f.kind == kind)
}
