//! `reduce --vtu DIR`: the mode shapes of a finished body file as ParaView files. Everything
//! is read back from the body file (not taken from memory), so the pictures show what a
//! runtime will load. Layout and units: `docs/vtu.md`.

use std::path::{Path, PathBuf};

use flexbody_io::body::{BodyError, BodyReader, ModeBasis, StressModes};
use flexbody_io::vtu::{cell_type, write_vtu, Field, PvdSeries, VtuCells, VtuData, VtuError};

/// Largest displacement of a mode in its `mode_<j>.vtu`, as a fraction of the diagonal of
/// the body's bounding box.
pub const DISPLAY_FRACTION: f64 = 0.1;

/// What can go wrong writing the mode shapes.
#[derive(Debug, thiserror::Error)]
pub enum ModeShapeError {
    /// The `--vtu` folder cannot be used.
    #[error("--vtu {}: {reason}", dir.display())]
    BadFolder {
        /// The folder given.
        dir: PathBuf,
        /// What is wrong and what to do.
        reason: String,
    },
    /// The body file has no mode basis to draw.
    #[error("{}: --vtu: the body file has no mode basis (/modes); add ffrf to --for", body.display())]
    NoModes {
        /// The body file.
        body: PathBuf,
    },
    /// The body file has no surface triangles to draw.
    #[error("{}: --vtu: /mesh/surface holds no triangle; nothing to draw", body.display())]
    NoSurface {
        /// The body file.
        body: PathBuf,
    },
    /// Reading the body file failed.
    #[error(transparent)]
    Body(#[from] BodyError),
    /// Writing a VTK file failed.
    #[error(transparent)]
    Vtu(#[from] VtuError),
}

/// Files written by [`write_mode_shapes`].
#[derive(Debug, Clone, PartialEq)]
pub struct ModeShapeFiles {
    /// `DIR/modes.vtu`: all modes as fields on the undeformed surface.
    pub all_modes: PathBuf,
    /// `DIR/modes.pvd`: the series of `mode_<j>.vtu`.
    pub series: PathBuf,
    /// Number of modes written.
    pub modes: usize,
}

/// Makes `dir` (and missing parents) so that a bad `--vtu` is reported before any work.
pub fn prepare_folder(dir: &Path) -> Result<(), ModeShapeError> {
    let bad = |reason: String| ModeShapeError::BadFolder {
        dir: dir.to_path_buf(),
        reason,
    };
    if dir.exists() && !dir.is_dir() {
        return Err(bad(
            "exists and is not a folder; give a folder for the VTK files".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        bad(format!(
            "cannot create the folder: {e}; check the path and permissions"
        ))
    })
}

/// The surface of the body: the nodes used by `/mesh/surface` (sorted, renumbered 0…) and
/// its triangles on them.
struct Surface {
    /// Body node index of each surface point.
    nodes: Vec<usize>,
    /// Coordinates of each surface point \[m\].
    points: Vec<[f64; 3]>,
    /// The triangles, on surface point indices.
    cells: VtuCells,
}

fn surface(nodes: &[[f64; 3]], triangles: &[[u32; 3]]) -> Surface {
    let mut used: Vec<usize> = triangles.iter().flatten().map(|&i| i as usize).collect();
    used.sort_unstable();
    used.dedup();
    let mut point_of = vec![u32::MAX; nodes.len()];
    for (k, &i) in used.iter().enumerate() {
        point_of[i] = k as u32;
    }
    let conn: Vec<u32> = triangles
        .iter()
        .flatten()
        .map(|&i| point_of[i as usize])
        .collect();
    Surface {
        points: used.iter().map(|&i| nodes[i]).collect(),
        nodes: used,
        cells: VtuCells::uniform(cell_type::TRIANGLE, 3, &conn),
    }
}

/// ψⱼ at the surface points, 3 numbers per point (x y z) \[m per unit modal coordinate;
/// 1/√kg for mass-normalised modes\].
fn mode_at(basis: &ModeBasis, j: usize, nodes: &[usize]) -> Vec<f64> {
    let m = basis.n_modes;
    nodes
        .iter()
        .flat_map(|&i| (0..3).map(move |c| basis.basis[(3 * i + c) * m + j]))
        .collect()
}

/// Stress of mode j at the surface points in ParaView's symmetric-tensor order
/// xx yy zz xy yz xz \[Pa per unit modal coordinate\], and its von Mises value.
fn stress_at(stress: &StressModes, j: usize, nodes: &[usize]) -> (Vec<f64>, Vec<f64>) {
    // Columns of /stress are xx yy zz yz xz xy.
    const PARAVIEW_ORDER: [usize; 6] = [0, 1, 2, 5, 3, 4];
    let mut tensor = Vec::with_capacity(6 * nodes.len());
    let mut von_mises = Vec::with_capacity(nodes.len());
    for &i in nodes {
        let s: [f64; 6] = std::array::from_fn(|c| stress.at(i, j, c));
        tensor.extend(PARAVIEW_ORDER.iter().map(|&c| s[c]));
        von_mises.push(von_mises_of(&s));
    }
    (tensor, von_mises)
}

/// Von Mises stress of σ given as xx yy zz yz xz xy \[Pa\].
pub fn von_mises_of(s: &[f64; 6]) -> f64 {
    let [xx, yy, zz, yz, xz, xy] = *s;
    (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
        + 3.0 * (xy * xy + yz * yz + xz * xz))
        .sqrt()
}

/// Diagonal of the axis-aligned bounding box of `points` \[m\].
fn diagonal(points: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    (0..3).map(|c| (hi[c] - lo[c]).powi(2)).sum::<f64>().sqrt()
}

/// The factor that makes the largest point displacement of `mode` (3 per point) equal to
/// `DISPLAY_FRACTION · diagonal`; 0 for a mode that does not move the surface.
fn display_scale(mode: &[f64], diagonal: f64) -> f64 {
    let largest = mode
        .chunks_exact(3)
        .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
        .fold(0.0, f64::max);
    if largest > 0.0 {
        DISPLAY_FRACTION * diagonal / largest
    } else {
        0.0
    }
}

/// Reads the body file `body` and writes `dir/modes.vtu`, `dir/mode_<j>.vtu` and
/// `dir/modes.pvd` (the folder must exist: [`prepare_folder`]).
pub fn write_mode_shapes(body: &Path, dir: &Path) -> Result<ModeShapeFiles, ModeShapeError> {
    let reader = BodyReader::open(body)?;
    let mesh = reader.mesh()?;
    let basis = reader.modes()?.ok_or_else(|| ModeShapeError::NoModes {
        body: body.to_path_buf(),
    })?;
    let stress = reader.stress()?;
    if mesh.surface.is_empty() {
        return Err(ModeShapeError::NoSurface {
            body: body.to_path_buf(),
        });
    }
    let surf = surface(&mesh.nodes, &mesh.surface);
    let m = basis.n_modes;
    let modes: Vec<Vec<f64>> = (0..m).map(|j| mode_at(&basis, j, &surf.nodes)).collect();
    let stresses: Vec<(Vec<f64>, Vec<f64>)> = match &stress {
        Some(s) => (0..m.min(s.n_modes))
            .map(|j| stress_at(s, j, &surf.nodes))
            .collect(),
        None => Vec::new(),
    };

    let names: Vec<[String; 3]> = (0..m)
        .map(|j| {
            [
                format!("mode_{j}"),
                format!("stress_{j}"),
                format!("von_mises_{j}"),
            ]
        })
        .collect();
    let mut point = Vec::with_capacity(3 * m);
    for (j, mode) in modes.iter().enumerate() {
        point.push(Field::new(&names[j][0], 3, mode));
        if let Some((tensor, vm)) = stresses.get(j) {
            point.push(Field::new(&names[j][1], 6, tensor));
            point.push(Field::new(&names[j][2], 1, vm));
        }
    }
    let field = [Field::new("frequency_hz", 1, &basis.frequencies_hz)];
    let mesh_view = surf.cells.mesh(&surf.points);
    let all_modes = dir.join("modes.vtu");
    let data = VtuData {
        point: &point,
        cell: &[],
        field: &field,
    };
    write_vtu(&all_modes, &mesh_view, &data)?;

    let series_path = dir.join("modes.pvd");
    let mut series = PvdSeries::create(&series_path)?;
    let diag = diagonal(&mesh.nodes);
    for (j, mode) in modes.iter().enumerate() {
        write_one_mode(
            dir,
            j,
            mode,
            stresses.get(j),
            &surf,
            diag,
            basis.frequencies_hz[j],
        )?;
        series.append(j as f64, &format!("mode_{j}.vtu"))?;
    }
    Ok(ModeShapeFiles {
        all_modes,
        series: series_path,
        modes: m,
    })
}

/// Writes `dir/mode_<j>.vtu`: the surface displaced by scale·ψⱼ with the point field
/// `displacement` (= scale·ψⱼ \[m\]), `von_mises` (scaled likewise \[Pa\]) if stress modes
/// exist, and field data `mode`, `frequency_hz`, `scale`.
fn write_one_mode(
    dir: &Path,
    j: usize,
    mode: &[f64],
    stress: Option<&(Vec<f64>, Vec<f64>)>,
    surf: &Surface,
    diagonal: f64,
    frequency_hz: f64,
) -> Result<(), VtuError> {
    let scale = display_scale(mode, diagonal);
    let displacement: Vec<f64> = mode.iter().map(|u| scale * u).collect();
    let points: Vec<[f64; 3]> = surf
        .points
        .iter()
        .zip(displacement.chunks_exact(3))
        .map(|(x, u)| [x[0] + u[0], x[1] + u[1], x[2] + u[2]])
        .collect();
    let von_mises: Vec<f64> = stress
        .map(|(_, vm)| vm.iter().map(|s| scale * s).collect())
        .unwrap_or_default();
    let mut point = vec![Field::new("displacement", 3, &displacement)];
    if stress.is_some() {
        point.push(Field::new("von_mises", 1, &von_mises));
    }
    let (number, freq, scale) = ([j as f64], [frequency_hz], [scale]);
    let field = [
        Field::new("mode", 1, &number),
        Field::new("frequency_hz", 1, &freq),
        Field::new("scale", 1, &scale),
    ];
    let data = VtuData {
        point: &point,
        cell: &[],
        field: &field,
    };
    write_vtu(
        &dir.join(format!("mode_{j}.vtu")),
        &surf.cells.mesh(&points),
        &data,
    )
}
