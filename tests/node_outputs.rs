//! Nodal outputs of every formulation and the joint reaction of a flexible body, on the small
//! block `data/meshes/block_hex8.msh` (99 nodes, 1 × 0.1 × 0.1 m steel) reduced with 12 free-free
//! modes and the data of every formulation:
//!
//! - `nodal_displacements` (global and body frame) equal the per-node `displacement` and
//!   `displacement_local` outputs of the same nodes (marker path) for ffrf, ffrf-full, acf,
//!   gcms, linear and rigid (with the body file);
//! - all nodes (`at = "arm"`) and a node set (`"arm:left"`) give the right node lists;
//! - a node given by position is the nearest node, and a point off the mesh is refused with the
//!   nearest node named;
//! - a clamped flexible cantilever at rest: the reaction on it is its weight, the torque about
//!   the clamp what statics says, in global and in the (rotated) marker axes.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use flexbody_reduce::interface::InterfaceKind;
use flexbody_reduce::material::{Material, Materials};
use flexbody_reduce::pipeline::{reduce, BasisChoice, FormulationKind, ReduceRequest, Silent};
use nalgebra::{Matrix3, Vector3};

fn body_file() -> &'static Path {
    static FILE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &FILE
        .get_or_init(|| {
            let dir = tempfile::tempdir().unwrap();
            let out = dir.path().join("block.h5");
            let mut req = ReduceRequest::new(
                PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/meshes/block_hex8.msh"),
                &out,
                12,
                Materials::uniform(Material::preset("steel").expect("steel preset")),
            );
            req.basis = BasisChoice::Free;
            req.interfaces = vec![("left".to_string(), InterfaceKind::Rbe2)];
            req.uses = vec![
                FormulationKind::Ffrf,
                FormulationKind::Gcms,
                FormulationKind::Acf,
                FormulationKind::FfrfFull,
            ];
            reduce(&req, &Silent).unwrap();
            (dir, out)
        })
        .1
}

/// Nodes compared (the tip (1, 0.05, 0.05) is node 53).
const NODES: [usize; 4] = [53, 0, 20, 77];

fn built(text: &str) -> flexbody_runtime::scene::Built {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    flexbody_runtime::scene::build(&scene).unwrap_or_else(|e| panic!("{e}"))
}

struct Table {
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn run(text: &str) -> Vec<(String, Table)> {
    let b = built(text);
    let r = flexbody_runtime::run::run(&b, "scene", &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    r.recorder
        .outputs()
        .map(|(spec, values)| {
            let k = spec.columns.len();
            (
                spec.name.clone(),
                Table {
                    columns: spec.columns.clone(),
                    rows: values.chunks(k).map(|c| c.to_vec()).collect(),
                },
            )
        })
        .collect()
}

fn table<'a>(t: &'a [(String, Table)], name: &str) -> &'a Table {
    &t.iter().find(|(n, _)| n == name).unwrap().1
}

fn header(formulation: &str, sim: &str, body: &str) -> String {
    format!(
        "[simulation]\n{sim}\nintegrator = \"generalized-alpha\"\n\n[[body]]\nname = \"arm\"\n\
         formulation = \"{formulation}\"\nfile = {file:?}\n{body}\n",
        file = body_file().display().to_string()
    )
}

fn output(name: &str, at: &str, quantity: &str, extra: &str) -> String {
    format!("\n[[output]]\nname = \"{name}\"\nat = {at}\nquantity = \"{quantity}\"\n{extra}\n")
}

/// A swing on a spherical joint at the left face with a spin and a tip load (motion and
/// deformation), outputs of the nodes in NODES both ways.
fn swing_scene(formulation: &str) -> String {
    let sim = "end_time = 0.05\nstep = 1e-3\nrho_inf = 0.8\ngravity = [0.0, -9.81, 0.0]";
    let mut s = header(formulation, sim, "angular_velocity = [0.0, 1.5, 0.0]");
    s += "\n[[joint]]\nname = \"ball\"\nkind = \"spherical\"\nbetween = [\"ground\", \"arm:left\"]\n\
          \n[[force]]\nname = \"push\"\nkind = \"point\"\nat = \"arm#53\"\nvalue = [0.0, -2e5, 0.0]\n";
    let list = NODES
        .iter()
        .map(|i| format!("\"arm#{i}\""))
        .collect::<Vec<_>>()
        .join(", ");
    s += &output(
        "nodes_global",
        &format!("[{list}]"),
        "nodal_displacements",
        "",
    );
    s += &output(
        "nodes_body",
        &format!("[{list}]"),
        "nodal_displacements",
        "frame = \"body\"",
    );
    for i in NODES {
        s += &output(
            &format!("d{i}"),
            &format!("\"arm#{i}\""),
            "displacement",
            "",
        );
        s += &output(
            &format!("l{i}"),
            &format!("\"arm#{i}\""),
            "displacement_local",
            "",
        );
    }
    s
}

#[test]
fn nodal_displacements_match_the_node_markers_for_every_formulation() {
    for f in ["ffrf", "ffrf-full", "acf", "gcms", "linear", "rigid"] {
        let t = run(&swing_scene(f));
        let (global, body) = (table(&t, "nodes_global"), table(&t, "nodes_body"));
        assert_eq!(global.columns[..3], ["n53.x", "n53.y", "n53.z"]);
        assert_eq!(global.columns.len(), 3 * NODES.len());
        let (mut range, mut elastic, mut dg, mut db) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (k, i) in NODES.iter().enumerate() {
            let (d, l) = (table(&t, &format!("d{i}")), table(&t, &format!("l{i}")));
            for row in 0..d.rows.len() {
                for c in 0..3 {
                    let (a, b) = (global.rows[row][3 * k + c], d.rows[row][c]);
                    dg = dg.max((a - b).abs());
                    range = range.max(b.abs());
                    let (a, b) = (body.rows[row][3 * k + c], l.rows[row][c]);
                    db = db.max((a - b).abs());
                    elastic = elastic.max(b.abs());
                }
            }
        }
        println!(
            "{f}: |nodal global − displacement| {dg:.2e} of {range:.2e} m, \
             |nodal body − displacement_local| {db:.2e} of {elastic:.2e} m"
        );
        assert!(range > 1e-3, "{f}: the nodes must move ({range:.3e} m)");
        assert!(dg <= 1e-12 * range, "{f}: global {dg:.3e} m");
        if f == "rigid" {
            assert_eq!(elastic, 0.0);
            assert_eq!(db, 0.0);
        } else {
            assert!(
                elastic > 1e-7,
                "{f}: the body must deform ({elastic:.3e} m)"
            );
            assert!(
                db <= 1e-9 * elastic,
                "{f}: body frame {db:.3e} m of {elastic:.3e} m"
            );
        }
    }
}

#[test]
fn all_nodes_a_node_set_and_nodes_by_position() {
    let sim = "end_time = 0.002\nstep = 1e-3\ngravity = [0.0, -9.81, 0.0]";
    let mut s = header("ffrf", sim, "");
    s += &output("all", "\"arm\"", "nodal_displacements", "");
    s += &output(
        "left",
        "\"arm:left\"",
        "nodal_displacements",
        "frame = \"body\"",
    );
    s += &output("tip_at", "\"arm@[1.0, 0.05, 0.05]\"", "position", "");
    s += &output("tip", "\"arm#53\"", "position", "");
    let b = built(&s);
    assert!(
        b.node_picks
            .iter()
            .any(|p| p.starts_with("arm@[1, 0.05, 0.05] is node #53")),
        "{:?}",
        b.node_picks
    );
    let t = run(&s);
    let all = table(&t, "all");
    assert_eq!(all.columns.len(), 3 * 99);
    assert_eq!(all.columns[3 * 98], "n98.x");
    // the node set `left` is the nodes at x = 0 of the mesh, sorted
    let reader = flexbody_io::body::BodyReader::open(body_file()).unwrap();
    let xs = reader
        .node_coordinates(&(0..99).collect::<Vec<u32>>())
        .unwrap();
    let at_left: Vec<String> = (0..99)
        .filter(|&i| xs[i][0].abs() < 1e-12)
        .map(|i| format!("n{i}.x"))
        .collect();
    let left = table(&t, "left");
    let listed: Vec<String> = left
        .columns
        .iter()
        .filter(|c| c.ends_with(".x"))
        .cloned()
        .collect();
    assert_eq!(listed, at_left);
    assert_eq!(table(&t, "tip_at").rows, table(&t, "tip").rows);

    // a point off the mesh by 1 mm: refused, naming the nearest node and its distance
    let mut s = header("ffrf", sim, "");
    s += &output("tip", "\"arm@[1.0, 0.05, 0.051]\"", "position", "");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &s).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap();
    let err = flexbody_runtime::scene::build(&scene)
        .err()
        .expect("refused")
        .to_string();
    for needle in [
        "scene.toml:",
        "nearest is node #53",
        "1.000000e-3 m away",
        "write \"arm#53\"",
        "\"arm@~[1, 0.05, 0.051]\" for the nearest node at any distance",
    ] {
        assert!(err.contains(needle), "{needle:?} missing in: {err}");
    }
    println!("{err}");

    // the same point with `@~`: the nearest node whatever the distance, logged with its
    // coordinates and distance, and recording what "arm#53" records
    let mut s = header("ffrf", sim, "");
    s += &output("near", "\"arm@~[1.0, 0.05, 0.051]\"", "position", "");
    s += &output("tip", "\"arm#53\"", "position", "");
    let b = built(&s);
    let note = b
        .node_picks
        .iter()
        .find(|p| p.starts_with("arm@~[1, 0.05, 0.051] is node #53 at [1, 0.05"))
        .unwrap_or_else(|| panic!("{:?}", b.node_picks));
    assert!(note.ends_with("(distance 1.000e-3 m)"), "{note}");
    let t = run(&s);
    assert_eq!(table(&t, "near").rows, table(&t, "tip").rows);

    // the same node twice in a list (once by position, once by index): refused at its line
    let mut s = header("ffrf", sim, "");
    s += &output(
        "tips",
        "[\"arm@[1.0, 0.05, 0.05]\", \"arm#53\"]",
        "nodal_displacements",
        "",
    );
    std::fs::write(&path, &s).unwrap();
    let scene = flexbody_io::scene::load_scene(&path).unwrap();
    let err = flexbody_runtime::scene::build(&scene)
        .err()
        .expect("refused")
        .to_string();
    for needle in [
        "scene.toml:",
        "entries 1 (arm@[1, 0.05, 0.05]) and 2 (arm#53)",
        "node #53",
        "list each node once",
    ] {
        assert!(err.contains(needle), "{needle:?} missing in: {err}");
    }
}

/// The block clamped (fixed joint) at its left face, rotated by `r` about its own axis x, at
/// rest under gravity −y after the modal damping has removed the start transient.
fn cantilever(r: &Matrix3<f64>) -> Vec<(String, Table)> {
    let sim = "end_time = 0.4\nstep = 2e-3\nrho_inf = 0.5\ngravity = [0.0, -9.81, 0.0]\n\
               newton = { tolerance = 1e-12 }";
    let row = |i: usize| {
        format!(
            "[{:.17e}, {:.17e}, {:.17e}]",
            r[(i, 0)],
            r[(i, 1)],
            r[(i, 2)]
        )
    };
    let body = format!(
        "damping = {{ modal = 0.7 }}\norientation = {{ matrix = [{}, {}, {}] }}",
        row(0),
        row(1),
        row(2)
    );
    let mut s = header("ffrf", sim, &body);
    s += "\n[[joint]]\nname = \"clamp\"\nkind = \"fixed\"\nbetween = [\"ground\", \"arm:left\"]\n";
    s += &output("global", "\"clamp\"", "reaction_force", "");
    s += &output(
        "marker",
        "\"clamp\"",
        "reaction_force",
        "frame = \"marker\"",
    );
    run(&s)
}

#[test]
fn clamped_flexible_cantilever_carries_its_weight_and_moment() {
    // 1 × 0.1 × 0.1 m of steel (7850 kg/m³); the centre of mass lies 0.5 m from the clamp's
    // reference point (the centre of the left face) along the block axis
    let (m, g) = (7850.0 * 0.01, 9.81);
    let r =
        nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), 40f64.to_radians()).into_inner();
    let t = cantilever(&r);
    let last = |name: &str| {
        let rows = &table(&t, name).rows;
        let x = rows.last().unwrap();
        (
            Vector3::new(x[0], x[1], x[2]),
            Vector3::new(x[3], x[4], x[5]),
        )
    };
    let weight = Vector3::new(0.0, -m * g, 0.0);
    let lever = r * Vector3::new(0.5, 0.0, 0.0);
    let (force, torque) = (-weight, -lever.cross(&weight));
    let (f, tq) = last("global");
    let (fm, tm) = last("marker");
    println!(
        "clamped cantilever at rest: F = {:?} N, T = {:?} N·m; statics F = {:?}, T = {:?}; \
         marker axes F = {:?}",
        f.as_slice(),
        tq.as_slice(),
        force.as_slice(),
        torque.as_slice(),
        fm.as_slice()
    );
    assert!((f - force).norm() < 1e-6 * m * g, "force {f:?}");
    assert!((tq - torque).norm() < 1e-5 * m * g * 0.5, "torque {tq:?}");
    // the marker (clamped interface) keeps its initial axes, the body's rotated ones
    assert!(
        (fm - r.transpose() * force).norm() < 1e-6 * m * g,
        "marker force {fm:?}"
    );
    assert!(
        (tm - r.transpose() * torque).norm() < 1e-5 * m * g * 0.5,
        "marker torque {tm:?}"
    );
}
