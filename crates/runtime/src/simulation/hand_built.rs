//! A system built in code as a [`Built`], so that a [`super::Simulation`] records, steps and
//! writes it as it does a scene: [`Built::from_system`] and marker outputs by reference string
//! ([`Built::add_marker_output`]).

use flexbody_io::scene::Quantity;

use crate::error::RuntimeError;
use crate::integrator::Settings;
use crate::scene::{outputs::marker_columns, Built, OutputPlan, OutputSource};
use crate::system::System;

impl Built {
    /// `system` with the integrator `settings` (generalized-α), no outputs yet, recording every
    /// step. Its joint rows go through the scene's start-up analysis (rows dependent at the
    /// start removed, docs/theory.md §14.6; switches for singular positions of closed loops,
    /// docs/theory.md §14.8), so it runs as the same mechanism from a scene does.
    pub fn from_system(mut system: System, settings: Settings) -> Result<Built, RuntimeError> {
        let redundancy = crate::joint::redundancy::remove_dependent_rows(&mut system)
            .map_err(|e| RuntimeError::System(e.to_string()))?;
        Ok(Built {
            system,
            settings,
            explicit: false,
            output_every: 1,
            outputs: Vec::new(),
            node_picks: Vec::new(),
            linearity: Vec::new(),
            redundancy,
            warnings: Vec::new(),
        })
    }

    /// Adds output `name` of marker quantity `quantity` (a scene's `quantity` name, e.g.
    /// `"position"`, `"velocity"`, `"euler_parameters"`) at the marker `at` (a reference string
    /// as in a scene: `"arm#525"`, `"arm:tip"`, `"ground"`, see
    /// [`System::find_marker`]), with the columns and unit of the scene's output.
    pub fn add_marker_output(
        &mut self,
        name: &str,
        at: &str,
        quantity: &str,
    ) -> Result<(), RuntimeError> {
        let bad = |what: String| RuntimeError::System(format!("output '{name}': {what}"));
        if self.outputs.iter().any(|o| o.name == name) {
            return Err(bad("an output of that name exists already".to_string()));
        }
        let q = Quantity::AVAILABLE
            .iter()
            .find(|(n, _)| *n == quantity)
            .map(|(_, q)| *q)
            .ok_or_else(|| bad(format!("unknown quantity {quantity:?}")))?;
        let (columns, unit) = marker_columns(q).ok_or_else(|| {
            bad(format!(
                "quantity {quantity:?} does not apply to a marker; marker quantities: {}",
                Quantity::AVAILABLE
                    .iter()
                    .filter(|(_, q)| marker_columns(*q).is_some())
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?;
        let marker = self
            .system
            .find_marker(at)
            .map_err(|e| bad(e.to_string()))?;
        let (q0, v0) = self.system.initial_state();
        let initial = self
            .system
            .marker_kinematics(&marker, q0.as_slice(), v0.as_slice())
            .position;
        self.outputs.push(OutputPlan {
            name: name.to_string(),
            quantity: quantity.to_string(),
            at: at.to_string(),
            columns,
            unit: unit.to_string(),
            source: OutputSource::Marker {
                marker,
                quantity: q,
                initial,
            },
        });
        Ok(())
    }
}
