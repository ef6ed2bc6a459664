//! modelDescription.xml of an FMI 2.0 co-simulation FMU of a scene: the
//! [`Simulation::variables`] in order as value references 0, 1, … (inputs with causality
//! `input` and their value at t = 0 as start, output columns with causality `output`), their
//! units, and a DefaultExperiment with the scene's end time and the recording step
//! (`step` × `output_every`: the finest communication step whose outputs can be read).

use std::fmt::Write;

use crate::simulation::Simulation;

/// The `<fmiModelDescription>` text of `sim` with `model_identifier` (the shared library's
/// name in `binaries/linux64/`) and `guid`.
pub fn model_description(
    sim: &mut Simulation,
    model_name: &str,
    model_identifier: &str,
    guid: &str,
) -> String {
    let vars = sim.variables();
    let mut units: Vec<&str> = vars.iter().map(|v| v.unit.as_str()).collect();
    units.sort_unstable();
    units.dedup();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="flexbody scene {} (docs/embedding-fmu.md)" generationTool="flexbody simulate {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        esc(model_name),
        esc(guid),
        esc(model_name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        esc(model_identifier)
    );
    let _ = writeln!(x, "  <UnitDefinitions>");
    for u in &units {
        let _ = writeln!(x, r#"    <Unit name="{}"/>"#, esc(u));
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{:?}" stepSize="{:?}"/>"#,
        sim.end_time(),
        sim.step_size() * sim.built().output_every.max(1) as f64
    );
    let _ = writeln!(x, "  <ModelVariables>");
    let mut outputs = Vec::new();
    for (k, v) in vars.iter().enumerate() {
        if v.input {
            let start = sim.input(&v.name).unwrap_or(0.0);
            let _ = writeln!(
                x,
                r#"    <ScalarVariable name="{}" valueReference="{k}" causality="input" variability="continuous"><Real start="{start:?}" unit="{}"/></ScalarVariable>"#,
                esc(&v.name),
                esc(&v.unit)
            );
        } else {
            outputs.push(k + 1);
            let _ = writeln!(
                x,
                r#"    <ScalarVariable name="{}" valueReference="{k}" causality="output" variability="continuous" initial="calculated"><Real unit="{}"/></ScalarVariable>"#,
                esc(&v.name),
                esc(&v.unit)
            );
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    for tag in ["Outputs", "InitialUnknowns"] {
        let _ = writeln!(x, "    <{tag}>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(x, "    </{tag}>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `s` with the XML special characters escaped.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
