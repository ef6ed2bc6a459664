//! GCMS body (docs/theory.md §9 and §8.2, the improved variant): coordinates q_G (3s: s scalar
//! fields × 3 directions, interleaved as `/invariants/gcms/stiffness`), r = x̄ + (S ⊗ I₃) q_G,
//! constant dense mass M_G = (Sᵀ M_s S) ⊗ I₃, no quadratic velocity terms, gravity ((Sᵀ M_s 1) ⊗
//! I₃) g and the exact co-rotated elastic force of the kernel with triplets Q̂_b = q_b + e_b, where
//! e are the field coefficients of x̄ (field "1" → x̄₁ of the reference node, fields "x", "y", "z"
//! → L e_a), so S Q̂ = r. The frame weights c_b = (Sᵀ M_s (x̄ − x_c))_b = Σ_f G_bf e_f − G_b0 x_c
//! with G = Sᵀ M_s S (the file's `mass`; field 0 is the constant 1, so G e₀ = Sᵀ M_s 1 and x_c =
//! Σ_f G_0f e_f / G_00): Σ_b Q̂_b c_bᵀ is exactly the H of ACF, so the frame is the mass-weighted
//! best fit and GCMS with all fields equals ACF. τ_b = δ_b0 (field "1" carries translations), ρ_b =
//! G_b0 / G_00.

use flexbody_io::body::GcmsData;
use nalgebra::{DMatrix, Vector3};

use super::corotated::{
    BlockMatrix, CorotatedBody, CorotatedParts, InterfaceNodes, NodeMap, RayleighDamping,
    ScalarMatrix, TripletModel,
};
use super::{FormulationKind, InitialState, Storage};
use crate::error::RuntimeError;

/// A GCMS body: a [`CorotatedBody`] over the field coefficient triples.
pub type GcmsBody = CorotatedBody;

/// What a GCMS body is built from.
#[derive(Debug, Clone, PartialEq)]
pub struct GcmsBodyData {
    /// Reference node positions x̄ \[m\] (rows of `/mesh/nodes`).
    pub nodes: Vec<Vector3<f64>>,
    /// The body file's `/invariants/gcms`.
    pub gcms: GcmsData,
    /// Co-rotated Rayleigh damping (α M_G + β K_G), or none.
    pub damping: Option<RayleighDamping>,
    /// Interfaces for interface markers.
    pub interfaces: Vec<InterfaceNodes>,
}

/// Field coefficients e (s triplets) of the reference positions: x̄ = Σ_b s_b e_b.
fn reference_coefficients(
    d: &GcmsData,
    nodes: &[Vector3<f64>],
) -> Result<Vec<Vector3<f64>>, String> {
    let names = ["1", "x", "y", "z"];
    if d.n_fields < 4 || d.field_names[..4] != names {
        return Err(format!(
            "the first GCMS fields are {:?}, expected [\"1\", \"x\", \"y\", \"z\"]; re-run `reduce … --for gcms`",
            &d.field_names[..d.n_fields.min(4)]
        ));
    }
    let r = d.reference_node as usize;
    let x1 = *nodes.get(r).ok_or_else(|| {
        format!(
            "GCMS reference node #{r} does not exist ({} nodes)",
            nodes.len()
        )
    })?;
    let l = d.length_scale;
    let mut e = vec![Vector3::zeros(); d.n_fields];
    e[0] = x1;
    for a in 0..3 {
        e[1 + a][a] = l;
    }
    // Ψ_G e = x̄ at every node (fields 0…3 are exactly 1 and (x̄ − x̄₁)/L)
    let size = nodes
        .iter()
        .map(|x| (x - x1).norm())
        .fold(0.0, f64::max)
        .max(l);
    for (i, x) in nodes.iter().enumerate() {
        let row = &d.fields[i * d.n_fields..(i + 1) * d.n_fields];
        let r: Vector3<f64> = row
            .iter()
            .zip(&e)
            .fold(Vector3::zeros(), |s, (v, eb)| s + eb * *v);
        if (r - x).norm() > 1e-9 * size {
            return Err(format!(
                "the affine GCMS fields do not reproduce node #{i} ({:.3e} m off); the body file is inconsistent",
                (r - x).norm()
            ));
        }
    }
    Ok(e)
}

impl CorotatedBody {
    /// A GCMS body (`kind` "gcms", dense storage) named `name` at the initial pose.
    pub fn gcms(
        name: &str,
        data: &GcmsBodyData,
        initial: &InitialState,
    ) -> Result<CorotatedBody, RuntimeError> {
        let bad = |what: String| RuntimeError::Body {
            body: name.to_string(),
            what,
        };
        let d = &data.gcms;
        let s = d.n_fields;
        if d.n_nodes != data.nodes.len() {
            return Err(bad(format!(
                "the GCMS fields have {} rows, the mesh {} nodes",
                d.n_nodes,
                data.nodes.len()
            )));
        }
        let e = reference_coefficients(d, &data.nodes).map_err(bad)?;
        let g = DMatrix::from_row_slice(s, s, &d.mass);
        let g = (&g + g.transpose()) * 0.5;
        let total_mass = g[(0, 0)];
        if !(total_mass > 0.0 && total_mass.is_finite()) {
            return Err(bad(format!(
                "GCMS mass[0, 0] = {total_mass} is not a positive total mass"
            )));
        }
        let gap = (0..s)
            .map(|b| (d.gravity[b] - g[(b, 0)]).abs())
            .fold(0.0, f64::max);
        if gap > 1e-9 * total_mass * (1.0 + d.length_scale) {
            return Err(bad(format!(
                "GCMS gravity differs from mass[:, 0] (= Sᵀ M_s 1) by {gap:.3e}; the body file is inconsistent"
            )));
        }
        let centre: Vec<f64> = (0..s).map(|b| g[(b, 0)] / total_mass).collect();
        let x_c = (0..s).fold(Vector3::zeros(), |acc, f| acc + e[f] * centre[f]);
        let weights = (0..s)
            .map(|b| {
                (0..s).fold(Vector3::zeros(), |acc, f| acc + e[f] * g[(b, f)]) - x_c * g[(b, 0)]
            })
            .collect();
        let mut translation = vec![0.0; s];
        translation[0] = 1.0;
        let model = TripletModel::new(e, weights, translation, centre);
        let k = DMatrix::from_row_slice(3 * s, 3 * s, &d.stiffness);
        let k = (&k + k.transpose()) * 0.5;
        let parts = CorotatedParts {
            name: name.to_string(),
            kind: FormulationKind::Gcms,
            storage: Storage::Dense,
            frame_on: true,
            model,
            mass: ScalarMatrix::from_dense(&g),
            stiffness: BlockMatrix::from_dense(&k),
            damping: data.damping,
            total_mass,
            node_map: NodeMap::Fields {
                n_nodes: d.n_nodes,
                n_fields: s,
                rows: d.fields.clone(),
            },
            node_positions: data.nodes.clone(),
            interfaces: data.interfaces.clone(),
            nonlinear: None,
        };
        CorotatedBody::assemble(parts, initial)
    }
}
