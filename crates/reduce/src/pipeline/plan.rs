//! What a reduction computes and stores, derived from `--for`, `--basis` and the mode options:
//! only what the named formulations need, nothing else is computed (docs/body-format.md, root
//! attribute `uses`).

/// The formulations a body file is made for (`reduce --for`): the shared vocabulary of
/// `flexbody-io`, whose table says what each one needs from the file.
pub use flexbody_io::formulation::{BodyData, FormulationKind};

/// Parses a comma-separated `--for` list such as `ffrf,gcms` (formulation names as in scene
/// files; `full` is read as `ffrf-full`); the result is sorted and unique.
pub fn parse_uses(list: &str) -> Result<Vec<FormulationKind>, String> {
    let mut uses = Vec::new();
    for word in list.split(',').map(str::trim).filter(|w| !w.is_empty()) {
        match FormulationKind::from_name(word) {
            Some(u) => uses.push(u),
            None => {
                return Err(format!(
                    "--for: unknown formulation '{word}'; choose from {}",
                    FormulationKind::names()
                ))
            }
        }
    }
    if uses.is_empty() {
        return Err(format!(
            "--for: name at least one formulation ({})",
            FormulationKind::names()
        ));
    }
    uses.sort();
    uses.dedup();
    Ok(uses)
}

/// The local mode basis (`--basis`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BasisChoice {
    /// Free-free eigenmodes (rigid modes removed), or clamped eigenmodes with `--fix`.
    Free,
    /// Craig–Bampton (Hurty) modes on the `--interface` node sets.
    CraigBampton,
}

/// The steps a reduction runs; everything not named here is neither computed nor stored.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// Formulations the file is for.
    pub uses: Vec<FormulationKind>,
    /// Compute a mode basis (and `/modes`, `/reduced`).
    pub modes: bool,
    /// Compute and store the FFRF invariants.
    pub ffrf_invariants: bool,
    /// Compute and store the FFRF invariants of a lumped mass (`/invariants/ffrf_lumped`).
    pub ffrf_lumped: bool,
    /// Compute and store the GCMS fields and matrices.
    pub gcms: bool,
    /// Store M_s and K̄ (`/fe`).
    pub fe_matrices: bool,
    /// Compute and store the element tables of the nonlinear formulation (`/nonlinear`).
    pub nonlinear_elements: bool,
    /// Compute and store the stress-recovery operators (`/stress_recovery`) and, with a mode
    /// basis, the stress modes (`/stress`).
    pub stress_modes: bool,
}

impl Plan {
    /// The plan for `uses`; `static_modes` needs a mode basis (`stress_modes` without one
    /// stores only the recovery operators).
    pub fn new(
        uses: &[FormulationKind],
        stress_modes: bool,
        static_modes: bool,
    ) -> Result<Plan, String> {
        let has = |d: BodyData| uses.iter().any(|u| u.needs().contains(&d));
        // the FFRF invariants are built from a mode basis
        let ffrf_invariants = has(BodyData::FfrfInvariants);
        let ffrf_lumped = has(BodyData::LumpedFfrfInvariants);
        let modes = has(BodyData::ModeBasis) || ffrf_invariants || ffrf_lumped;
        if !modes && static_modes {
            let what = "--static-modes";
            return Err(format!(
                "{what} needs a mode basis, but --for {} uses none: add ffrf, ffrf-lumped or gcms to --for",
                uses.iter().map(|u| u.name()).collect::<Vec<_>>().join(",")
            ));
        }
        Ok(Plan {
            uses: uses.to_vec(),
            modes,
            ffrf_invariants,
            ffrf_lumped,
            gcms: has(BodyData::GcmsInvariants),
            fe_matrices: has(BodyData::FeMatrices),
            nonlinear_elements: has(BodyData::NonlinearElements),
            stress_modes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_what_the_uses_need() {
        let p = Plan::new(&parse_uses("ffrf").unwrap(), false, false).unwrap();
        assert!(p.modes && p.ffrf_invariants && !p.gcms && !p.fe_matrices);
        let p = Plan::new(&parse_uses("acf").unwrap(), false, false).unwrap();
        assert!(!p.modes && !p.ffrf_invariants && !p.gcms && p.fe_matrices);
        let p = Plan::new(&parse_uses("gcms,full").unwrap(), false, false).unwrap();
        assert!(p.modes && !p.ffrf_invariants && p.gcms && p.fe_matrices);
        let p = Plan::new(&parse_uses("ffrf-lumped").unwrap(), false, false).unwrap();
        assert!(p.modes && !p.ffrf_invariants && p.ffrf_lumped && !p.fe_matrices);
        assert_eq!(
            parse_uses("ffrf-lumped,ffrf").unwrap(),
            vec![FormulationKind::Ffrf, FormulationKind::FfrfLumped]
        );
        assert_eq!(
            parse_uses("ffrf-full, full,linear").unwrap(),
            vec![FormulationKind::FfrfFull, FormulationKind::Linear]
        );
        let p = Plan::new(&parse_uses("linear").unwrap(), false, false).unwrap();
        assert!(!p.modes && !p.ffrf_invariants && !p.gcms && p.fe_matrices);
        let p = Plan::new(&parse_uses("nonlinear").unwrap(), false, false).unwrap();
        assert!(!p.modes && p.fe_matrices && p.nonlinear_elements);
        let p = Plan::new(&parse_uses("acf").unwrap(), false, false).unwrap();
        assert!(!p.nonlinear_elements);
        let p = Plan::new(&parse_uses("rigid").unwrap(), false, false).unwrap();
        assert!(p.modes && p.ffrf_invariants && !p.gcms && !p.fe_matrices);
        let p = Plan::new(&parse_uses("fncf").unwrap(), false, false).unwrap();
        assert!(p.modes && p.ffrf_invariants && !p.ffrf_lumped && !p.gcms && !p.fe_matrices);
        // stress recovery needs no basis (full-order formulations); static modes do
        let p = Plan::new(&[FormulationKind::Acf], true, false).unwrap();
        assert!(p.stress_modes && !p.modes && p.fe_matrices);
        assert!(Plan::new(&[FormulationKind::Acf], false, true)
            .unwrap_err()
            .contains("--static-modes needs a mode basis"));
        assert!(parse_uses("ffrf,lumped").unwrap_err().contains("lumped"));
        assert_eq!(
            parse_uses("gcms, ffrf,gcms").unwrap(),
            vec![FormulationKind::Ffrf, FormulationKind::Gcms]
        );
    }
}
