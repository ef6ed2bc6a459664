//! The one vocabulary of body formulations, shared by the scene file (`formulation = "…"`),
//! `reduce --for` and the body file's `@uses` attribute, and the runtime (`Formulation::kind`):
//! each kind's name and what it needs from the body file. Vocabulary only, no numerics.
//!
//! Adding a formulation adds one [`FormulationKind`] variant and one row of [`KINDS`].

use std::fmt;

/// A part of a body file that a formulation reads (docs/body-format.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BodyData {
    /// A mode basis: `/modes` and the reduced matrices `/reduced`.
    ModeBasis,
    /// The FFRF invariants `/invariants/ffrf` (their rigid part serves rigid bodies).
    FfrfInvariants,
    /// The FFRF invariants of a lumped (diagonal) mass `/invariants/ffrf_lumped`.
    LumpedFfrfInvariants,
    /// The GCMS fields and constant matrices `/invariants/gcms`.
    GcmsInvariants,
    /// The full-order FE matrices M_s and K̄ (`/fe`).
    FeMatrices,
    /// The per-element tables of the total-Lagrangian elastic force (`/nonlinear`: connectivity,
    /// reference shape-function gradients and weights at the quadrature points, Lamé constants).
    NonlinearElements,
}

/// A body formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FormulationKind {
    /// Reduced floating frame of reference (modal body from a body file).
    Ffrf,
    /// The same reduced FFRF body with the invariants of a lumped mass (the conventional FFRF
    /// of FE-interface files, `/invariants/ffrf_lumped`), same modes.
    FfrfLumped,
    /// Flexible natural coordinates: the reduced body of `Ffrf` (same file, same keys) with its
    /// frame carried by a point and three vectors under six orthonormality constraints.
    Fncf,
    /// Unreduced nodal-based floating frame of reference (every node of the mesh; Buckens frame).
    FfrfFull,
    /// Absolute nodal coordinates with the co-rotated elastic force of the best-fit frame.
    Acf,
    /// Generalized component mode synthesis (constant mass matrix, fields of the body file).
    Gcms,
    /// Small-displacement linear finite elements (no frame; a comparison baseline).
    Linear,
    /// Rigid body (mass properties given or taken from a body file).
    Rigid,
    /// Geometrically nonlinear full-order FE: total-Lagrangian Saint Venant–Kirchhoff elements
    /// on absolute nodal positions (the reference for large deformation and fast rotation).
    Nonlinear,
}

/// One row of the formulation table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KindInfo {
    /// The kind.
    pub kind: FormulationKind,
    /// Its name in scene files, on `reduce --for`, in `@uses` and in the runtime's messages.
    pub name: &'static str,
    /// What it reads from the body file (and `reduce --for` therefore computes and stores).
    pub needs: &'static [BodyData],
    /// A modal body: it reads a mode basis and reduced FFRF data, takes `modes`, modal damping
    /// and initial modal coordinates in a scene, and has modal coordinates.
    pub modal: bool,
    /// One coordinate triple per mesh node (full order).
    pub full_order: bool,
    /// Its coordinates are absolute nodal positions of the mesh (no body frame in q).
    pub absolute_nodal: bool,
}

/// Every implemented formulation, in the order they are listed to users (a slice: adding a
/// row needs no length edit; the tests and messages that list kinds derive from it).
pub const KINDS: &[KindInfo] = &[
    KindInfo {
        kind: FormulationKind::Ffrf,
        name: "ffrf",
        needs: &[BodyData::ModeBasis, BodyData::FfrfInvariants],
        modal: true,
        full_order: false,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::FfrfLumped,
        name: "ffrf-lumped",
        needs: &[BodyData::ModeBasis, BodyData::LumpedFfrfInvariants],
        modal: true,
        full_order: false,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::Fncf,
        name: "fncf",
        needs: &[BodyData::ModeBasis, BodyData::FfrfInvariants],
        modal: true,
        full_order: false,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::FfrfFull,
        name: "ffrf-full",
        needs: &[BodyData::FeMatrices],
        modal: false,
        full_order: true,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::Acf,
        name: "acf",
        needs: &[BodyData::FeMatrices],
        modal: false,
        full_order: true,
        absolute_nodal: true,
    },
    KindInfo {
        kind: FormulationKind::Gcms,
        name: "gcms",
        needs: &[BodyData::ModeBasis, BodyData::GcmsInvariants],
        modal: false,
        full_order: false,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::Linear,
        name: "linear",
        needs: &[BodyData::FeMatrices],
        modal: false,
        full_order: true,
        absolute_nodal: true,
    },
    KindInfo {
        kind: FormulationKind::Rigid,
        name: "rigid",
        needs: &[BodyData::FfrfInvariants],
        modal: false,
        full_order: false,
        absolute_nodal: false,
    },
    KindInfo {
        kind: FormulationKind::Nonlinear,
        name: "nonlinear",
        needs: &[BodyData::FeMatrices, BodyData::NonlinearElements],
        modal: false,
        full_order: true,
        absolute_nodal: true,
    },
];

/// Names that belong to the design but are not implemented in this version (none now).
pub const PLANNED: [&str; 0] = [];

/// Earlier spellings still read (`reduce --for full`, `@uses = "…,full"` of older body files).
pub const ALIASES: [(&str, FormulationKind); 1] = [("full", FormulationKind::FfrfFull)];

impl FormulationKind {
    /// Every implemented kind, in table order.
    pub fn all() -> impl Iterator<Item = FormulationKind> {
        KINDS.iter().map(|k| k.kind)
    }

    /// Its row of [`KINDS`].
    pub fn info(self) -> &'static KindInfo {
        KINDS
            .iter()
            .find(|k| k.kind == self)
            .expect("every kind has a row in KINDS")
    }

    /// The name in scene files, on `reduce --for` and in messages.
    pub fn name(self) -> &'static str {
        self.info().name
    }

    /// The kind of `name` (or of an earlier spelling in [`ALIASES`]).
    pub fn from_name(name: &str) -> Option<FormulationKind> {
        KINDS
            .iter()
            .map(|k| (k.name, k.kind))
            .chain(ALIASES)
            .find(|(n, _)| *n == name)
            .map(|(_, k)| k)
    }

    /// The implemented names, comma-separated (for messages).
    pub fn names() -> String {
        KINDS.iter().map(|k| k.name).collect::<Vec<_>>().join(", ")
    }

    /// What it reads from the body file.
    pub fn needs(self) -> &'static [BodyData] {
        self.info().needs
    }

    /// True for the modal formulations (`ffrf`, `ffrf-lumped`, `fncf`): they read a body file's
    /// reduced FFRF data, take `modes`, damping and initial modal coordinates, and have modal
    /// coordinates.
    pub fn is_modal(self) -> bool {
        self.info().modal
    }

    /// True for the formulations with one coordinate triple per mesh node (full order).
    pub fn is_full_order(self) -> bool {
        self.info().full_order
    }

    /// True if the coordinates are absolute nodal positions of the mesh (acf, linear FEM).
    pub fn has_absolute_nodal_coordinates(self) -> bool {
        self.info().absolute_nodal
    }
}

impl fmt::Display for FormulationKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_one_row_and_its_name_reads_back() {
        for row in KINDS {
            assert_eq!(KINDS.iter().filter(|k| k.kind == row.kind).count(), 1);
            assert_eq!(FormulationKind::from_name(row.name), Some(row.kind));
            assert!(
                !PLANNED.contains(&row.name),
                "{} is both planned and done",
                row.name
            );
        }
        assert_eq!(
            FormulationKind::from_name("full"),
            Some(FormulationKind::FfrfFull)
        );
        assert_eq!(
            FormulationKind::from_name("fncf"),
            Some(FormulationKind::Fncf)
        );
        assert_eq!(FormulationKind::from_name("lumped"), None);
        // the message lists every row once, in table order, comma-separated
        let names = FormulationKind::names();
        let listed: Vec<&str> = names.split(", ").collect();
        let rows: Vec<&str> = KINDS.iter().map(|k| k.name).collect();
        assert_eq!(listed, rows);
        assert!(rows.starts_with(&["ffrf", "ffrf-lumped", "fncf"]));
    }

    #[test]
    fn modal_kinds_read_a_mode_basis_and_are_reduced() {
        let modal: Vec<&str> = KINDS.iter().filter(|k| k.modal).map(|k| k.name).collect();
        // the three original modal kinds stay modal (a new modal kind may join them)
        for name in ["ffrf", "ffrf-lumped", "fncf"] {
            assert!(modal.contains(&name), "{name} is modal");
        }
        for name in ["ffrf-full", "acf", "gcms", "linear", "rigid"] {
            assert!(!modal.contains(&name), "{name} is not modal");
        }
        for row in KINDS.iter().filter(|k| k.modal) {
            assert!(!row.full_order, "{}", row.name);
            assert!(row.needs.contains(&BodyData::ModeBasis), "{}", row.name);
        }
    }

    #[test]
    fn absolute_nodal_kinds_are_full_order() {
        for row in KINDS.iter().filter(|k| k.absolute_nodal) {
            assert!(row.full_order, "{}", row.name);
            assert!(row.needs.contains(&BodyData::FeMatrices), "{}", row.name);
        }
    }
}
