//! The output plan of a scene: for each `[[output]]` what to evaluate, its column names and unit.

use flexbody_io::scene::{
    Located, MarkerRef as SceneRef, NodeSelection, Output, OutputTarget, Quantity,
};
use nalgebra::{Matrix3, Vector3};

use super::{at, nodes, Builder, OutputPlan, OutputSource};
use crate::error::RuntimeError;
use crate::system::MarkerRef;

/// The plan of output `o` (markers it measures at are added to the system).
pub(super) fn plan(bld: &mut Builder, o: &Output) -> Result<OutputPlan, RuntimeError> {
    let scene = bld.scene;
    let (source, columns, unit) = match &o.target.value {
        OutputTarget::Marker(r) => marker_output(bld, o, r)?,
        OutputTarget::Body(name) => {
            let b = bld
                .system
                .body_index(name)
                .ok_or_else(|| at(scene, &o.target.span, format!("unknown body '{name}'")))?;
            match o.quantity {
                Quantity::ModalCoordinates => {
                    let m = modal_count(&bld.system, b);
                    if m == 0 {
                        let body = &bld.system.bodies()[b];
                        return Err(at(
                            scene,
                            &o.target.span,
                            format!(
                                "output '{}': body '{name}' is a {} body without modal \
                                 coordinates; modal_coordinates needs an ffrf body with \
                                 at least one mode",
                                o.name.value,
                                body.kind()
                            ),
                        ));
                    }
                    (
                        OutputSource::Modal(b),
                        (1..=m).map(|j| format!("zeta{j}")).collect(),
                        "sqrt(kg)*m",
                    )
                }
                _ => (OutputSource::BodyEnergy(b), energy_columns(), "J"),
            }
        }
        OutputTarget::Joint(name) => {
            let j = bld
                .system
                .joint_index(name)
                .ok_or_else(|| at(scene, &o.target.span, format!("unknown joint '{name}'")))?;
            joint_output(bld, o, j)?
        }
        OutputTarget::System if o.quantity == Quantity::Work => (
            OutputSource::SystemWork,
            crate::balance::WORK_COLUMNS
                .iter()
                .map(|s| s.to_string())
                .collect(),
            "J",
        ),
        OutputTarget::System => (OutputSource::SystemEnergy, energy_columns(), "J"),
        OutputTarget::Nodes { body, nodes } if o.quantity.is_stress_like() => {
            stress_output(bld, o, body, nodes)?
        }
        OutputTarget::Nodes { body, nodes } => node_output(bld, o, body, nodes)?,
        OutputTarget::Force(name) => {
            let l = bld
                .system
                .loads()
                .iter()
                .position(|l| l.name == *name)
                .ok_or_else(|| at(scene, &o.target.span, format!("unknown force '{name}'")))?;
            (
                OutputSource::Force {
                    load: l,
                    frame: o.frame,
                },
                names(&["fx", "fy", "fz", "tx", "ty", "tz"]),
                "N, N*m",
            )
        }
    };
    Ok(OutputPlan {
        name: o.name.value.clone(),
        quantity: o.quantity.name().to_string(),
        at: target_text(&o.target.value),
        columns,
        unit: unit.to_string(),
        source,
    })
}

type Planned = (OutputSource, Vec<String>, &'static str);

/// `reaction_force`, `joint_coordinates` or `drive` of joint `j`.
fn joint_output(bld: &Builder, o: &Output, j: usize) -> Result<Planned, RuntimeError> {
    let constraint = &bld.system.joints()[j].constraint;
    Ok(match o.quantity {
        Quantity::JointCoordinates => (
            OutputSource::JointCoordinates(j),
            names(&["x", "y", "z", "rx", "ry", "rz"]),
            "m, rad",
        ),
        Quantity::Drive => {
            let d = constraint.drive().ok_or_else(|| {
                at(
                    bld.scene,
                    &o.target.span,
                    format!("joint '{}' has no drive", target_text(&o.target.value)),
                )
            })?;
            let unit = match d.axis() {
                crate::joint::JointAxis::Translation(_) => "m, m, m/s, N, W, m/s",
                crate::joint::JointAxis::Rotation(_) => "rad, rad, rad/s, N*m, W, rad/s",
            };
            (
                OutputSource::Drive(j),
                names(&[
                    "coordinate",
                    "prescribed",
                    "rate",
                    "reaction",
                    "power",
                    "prescribed_rate",
                ]),
                unit,
            )
        }
        _ => (
            OutputSource::Reaction {
                joint: j,
                frame: o.frame,
            },
            names(&["fx", "fy", "fz", "tx", "ty", "tz"]),
            "N, N*m",
        ),
    })
}

fn names(n: &[&str]) -> Vec<String> {
    n.iter().map(|s| s.to_string()).collect()
}

fn marker_output(bld: &mut Builder, o: &Output, r: &SceneRef) -> Result<Planned, RuntimeError> {
    let located = Located {
        value: r.clone(),
        span: o.target.span.clone(),
    };
    let m = match bld.marker(&located)? {
        Some(m) => m,
        None => MarkerRef::ground(Vector3::zeros(), Matrix3::identity()),
    };
    let (initial, _) = bld.initial_kinematics(&m);
    let Some((cols, unit)) = marker_columns(o.quantity) else {
        return Err(at(
            bld.scene,
            &o.target.span,
            format!("quantity {} does not apply to a marker", o.quantity.name()),
        ));
    };
    Ok((
        OutputSource::Marker {
            marker: m,
            quantity: o.quantity,
            initial,
        },
        cols,
        unit,
    ))
}

/// The column names and unit of marker quantity `q`; `None` if it does not apply to a marker.
pub(crate) fn marker_columns(q: Quantity) -> Option<(Vec<String>, &'static str)> {
    let xyz = |p: &str| vec![format!("{p}x"), format!("{p}y"), format!("{p}z")];
    Some(match q {
        Quantity::Position => (xyz(""), "m"),
        Quantity::Velocity => (xyz("v"), "m/s"),
        Quantity::Displacement | Quantity::DisplacementLocal => (xyz("u"), "m"),
        Quantity::Rotation => (
            (0..3)
                .flat_map(|i| (0..3).map(move |j| format!("r{i}{j}")))
                .collect(),
            "1",
        ),
        Quantity::EulerParameters => (names(&["e0", "e1", "e2", "e3"]), "1"),
        Quantity::TaitBryan => (names(&["phi_x", "theta_y", "psi_z"]), "rad"),
        Quantity::AngularVelocity => (xyz("w"), "rad/s"),
        Quantity::Acceleration => (xyz("a"), "m/s^2"),
        Quantity::AngularAcceleration => (xyz("alpha"), "rad/s^2"),
        _ => return None,
    })
}

/// `stress`, `von_mises`, `principal_stress`, `strain`, `max_von_mises` at mesh nodes: a
/// [`StressProbe`] of those nodes.
///
/// [`StressProbe`]: crate::stress::StressProbe
fn stress_output(
    bld: &mut Builder,
    o: &Output,
    body: &str,
    selection: &NodeSelection,
) -> Result<Planned, RuntimeError> {
    let (b, list) = resolve_nodes(bld, o, body, selection)?;
    let scene = bld.scene;
    let file = nodes::body_file(scene, body).expect("resolve_nodes checked the file");
    let probe = crate::stress::StressProbe::plan(
        &bld.system,
        b,
        file,
        &list,
        o.quantity,
        o.stress_precision,
        &o.name.value,
    )
    .map_err(|e| at(scene, &o.target.span, e))?;
    let probe = match o.hot_spots {
        Some(n) => probe.with_hot_spots(n),
        None => probe,
    }
    .with_threads(o.stress_threads);
    let (columns, unit) = (probe.columns(), probe.unit());
    Ok((OutputSource::Stress(Box::new(probe)), columns, unit))
}

/// `nodal_displacements`: the node list, their initial global positions, columns `n<i>.x` ….
fn node_output(
    bld: &mut Builder,
    o: &Output,
    body: &str,
    selection: &NodeSelection,
) -> Result<Planned, RuntimeError> {
    let (b, list) = resolve_nodes(bld, o, body, selection)?;
    let scene = bld.scene;
    let span = &o.target.span;
    let err = |e: &dyn std::fmt::Display| at(scene, span, e);
    bld.system
        .prepare_node_motion(b, &list)
        .map_err(|e| err(&e))?;
    let (q, v) = bld.system.initial_state();
    let motion = bld
        .system
        .node_motion(b, q.as_slice(), v.as_slice(), &list)
        .map_err(|e| err(&e))?;
    let columns = list
        .iter()
        .flat_map(|i| ["x", "y", "z"].map(|c| format!("n{i}.{c}")))
        .collect();
    Ok((
        OutputSource::Nodes {
            body: b,
            nodes: list,
            initial: motion.position,
            frame: o.frame,
        },
        columns,
        "m",
    ))
}

/// The body index and the mesh nodes of a node output's `at` (all nodes, a node set or
/// interface, or a list of nodes, each at most once).
fn resolve_nodes(
    bld: &mut Builder,
    o: &Output,
    body: &str,
    selection: &NodeSelection,
) -> Result<(usize, Vec<usize>), RuntimeError> {
    let scene = bld.scene;
    let span = &o.target.span;
    let err = |e: &dyn std::fmt::Display| at(scene, span, e);
    let b = bld
        .system
        .body_index(body)
        .ok_or_else(|| err(&format!("unknown body '{body}'")))?;
    let file = nodes::body_file(scene, body).ok_or_else(|| {
        err(&format!(
            "body '{body}' has no body file, so it has no nodes"
        ))
    })?;
    let list: Vec<usize> = match selection {
        NodeSelection::All => (0..bld.meshes.nodes(file).map_err(|e| err(&e))?.len()).collect(),
        NodeSelection::Named(name) => nodes::named_nodes(file, name).map_err(|e| err(&e))?,
        NodeSelection::List(refs) => {
            let mut out: Vec<usize> = Vec::with_capacity(refs.len());
            for (k, r) in refs.iter().enumerate() {
                let node = match r {
                    SceneRef::Node { index, .. } => *index,
                    SceneRef::NodeAt { point, .. } => {
                        let located = Located {
                            value: r.clone(),
                            span: span.clone(),
                        };
                        bld.node_at(&located, *point)?
                    }
                    other => return Err(err(&format!("{other} is not a mesh node"))),
                };
                if let Some(first) = out.iter().position(|&n| n == node) {
                    return Err(err(&format!(
                        "output '{}': entries {} ({}) and {} ({}) are both node #{node}; list each node once",
                        o.name.value,
                        first + 1,
                        refs[first],
                        k + 1,
                        r
                    )));
                }
                out.push(node);
            }
            out
        }
    };
    Ok((b, list))
}

fn energy_columns() -> Vec<String> {
    names(&["kinetic", "elastic", "gravity", "springs", "total"])
}

fn target_text(t: &OutputTarget) -> String {
    match t {
        OutputTarget::Marker(m) => m.to_string(),
        OutputTarget::Joint(j) | OutputTarget::Body(j) | OutputTarget::Force(j) => j.clone(),
        OutputTarget::System => "system".to_string(),
        OutputTarget::Nodes { body, nodes } => match nodes {
            NodeSelection::All => body.clone(),
            NodeSelection::Named(n) => format!("{body}:{n}"),
            NodeSelection::List(refs) => refs
                .iter()
                .map(|r| r.to_string())
                .collect::<Vec<_>>()
                .join("; "),
        },
    }
}

/// How many values `modal_coordinates` gives for body `b` (0: the body has none, e.g. rigid,
/// ACF or GCMS), taken from the body itself at its initial state.
fn modal_count(system: &crate::system::System, b: usize) -> usize {
    let (q, _) = system.initial_state();
    let o = system.offset(b);
    let body = &system.bodies()[b];
    body.modal_coordinates(&q.as_slice()[o..o + body.n_coordinates()])
        .len()
}
