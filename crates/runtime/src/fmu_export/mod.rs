//! `simulate system.toml --fmu out.fmu` (docs/embedding-fmu.md): the scene packaged as an
//! FMI 2.0 co-simulation FMU — modelDescription.xml (the facade's variables with units, a
//! DefaultExperiment from the scene), `binaries/linux64/<modelIdentifier>.so` (the flexbody-fmu
//! shared library, crates/fmu) and `resources/` with the scene as `scene.toml` and its body
//! files (paths rewritten relative to it). Written atomically: a temporary file in the target
//! folder renamed at the end, removed on an error.

mod model_description;
pub mod zip;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::simulation::{Simulation, SimulationError};
pub use model_description::model_description;

/// The shared library's file name (`cargo build --release -p flexbody-fmu` writes it into
/// target/release/, next to `simulate`).
pub const LIBRARY_FILE: &str = "libflexbody_fmu.so";

/// Environment variable naming the library's path (overrides the place next to `simulate`).
pub const LIBRARY_ENV: &str = "FLEXBODY_FMU_LIBRARY";

/// Why an FMU was not written.
#[derive(Debug, Error)]
pub enum FmuExportError {
    /// The scene is not valid (the message of `simulate`).
    #[error(transparent)]
    Scene(#[from] SimulationError),
    /// A file to package cannot be read.
    #[error("{what} {path}: {source}")]
    Read {
        /// What the file is.
        what: &'static str,
        /// Its path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The shared library is missing.
    #[error(
        "the FMU's shared library {path} does not exist; build it with `cargo build --release \
         -p flexbody-fmu` (it is written next to `simulate`), or set {LIBRARY_ENV} to its path"
    )]
    NoLibrary {
        /// Where it was looked for.
        path: PathBuf,
    },
    /// The scene text cannot be rewritten.
    #[error("{path}: {what}")]
    SceneText {
        /// The scene file.
        path: PathBuf,
        /// What went wrong.
        what: String,
    },
    /// The FMU cannot be written.
    #[error("cannot write the FMU {path}: {source}")]
    Write {
        /// The FMU's path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// What was packaged.
#[derive(Debug, Clone)]
pub struct FmuSummary {
    /// The model identifier (the library's name in the FMU).
    pub model_identifier: String,
    /// The inputs' names (scalar variables, value references 0, 1, …).
    pub inputs: Vec<String>,
    /// The scene's point forces and torques that are no inputs: constant global `value`
    /// loads (they have a potential; a `table` makes a load settable).
    pub constant_loads: Vec<String>,
    /// Number of output columns.
    pub outputs: usize,
    /// The body files packaged.
    pub body_files: Vec<PathBuf>,
}

/// The library to package: `$FLEXBODY_FMU_LIBRARY`, or [`LIBRARY_FILE`] next to the running
/// executable.
pub fn find_library() -> Result<PathBuf, FmuExportError> {
    let path = match std::env::var_os(LIBRARY_ENV) {
        Some(p) if !p.is_empty() => PathBuf::from(p),
        _ => std::env::current_exe()
            .ok()
            .and_then(|e| e.parent().map(|d| d.join(LIBRARY_FILE)))
            .unwrap_or_else(|| PathBuf::from(LIBRARY_FILE)),
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(FmuExportError::NoLibrary { path })
    }
}

/// The model identifier of scene file `scene`: its stem with characters other than ASCII
/// letters, digits and `_` replaced by `_`, starting with a letter.
pub fn model_identifier(scene: &Path) -> String {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let id: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if id.starts_with(|c: char| c.is_ascii_alphabetic()) {
        id
    } else {
        format!("scene_{id}")
    }
}

/// Writes the FMU of scene file `scene` to `out` with the shared library `library`.
pub fn export_fmu(scene: &Path, out: &Path, library: &Path) -> Result<FmuSummary, FmuExportError> {
    let mut sim = Simulation::from_scene_file(scene)?;
    let read = |what: &'static str, path: &Path| {
        std::fs::read(path).map_err(|source| FmuExportError::Read {
            what,
            path: path.to_path_buf(),
            source,
        })
    };
    let text = String::from_utf8_lossy(&read("scene file", scene)?).into_owned();
    let (scene_text, bodies) = packaged_scene(scene, &text)?;
    let id = model_identifier(scene);
    let without_guid = model_description(&mut sim, &id, &id, "");
    let guid = guid(&[without_guid.as_bytes(), scene_text.as_bytes()]);
    let mut entries = vec![
        (
            "modelDescription.xml".to_string(),
            model_description(&mut sim, &id, &id, &guid).into_bytes(),
        ),
        (
            format!("binaries/linux64/{id}.so"),
            read("FMU library", library)?,
        ),
        ("resources/scene.toml".to_string(), scene_text.into_bytes()),
    ];
    for (inside, path) in &bodies {
        entries.push((format!("resources/{inside}"), read("body file", path)?));
    }
    write_atomically(out, &entries)?;
    let inputs: Vec<String> = sim.inputs().iter().map(|i| i.name.clone()).collect();
    Ok(FmuSummary {
        model_identifier: id,
        constant_loads: constant_loads(&text, &inputs),
        outputs: sim.variables().len() - inputs.len(),
        inputs,
        body_files: bodies.into_iter().map(|(_, p)| p).collect(),
    })
}

/// The names of the scene's point forces and torques (`[[force]]` of kind `point` or
/// `torque`; unnamed: `force<i>`) that give no input among `inputs`: those with a constant
/// global `value` (docs/embedding-fmu.md, Variables).
fn constant_loads(scene_text: &str, inputs: &[String]) -> Vec<String> {
    let Ok(table) = scene_text.parse::<toml::Table>() else {
        return Vec::new();
    };
    let forces = table.get("force").and_then(|f| f.as_array());
    let mut names = Vec::new();
    for (i, f) in forces.into_iter().flatten().enumerate() {
        let kind = f.get("kind").and_then(|k| k.as_str()).unwrap_or("");
        if kind != "point" && kind != "torque" {
            continue;
        }
        let name = f
            .get("name")
            .and_then(|n| n.as_str())
            .map_or_else(|| format!("force{i}"), str::to_string);
        let prefix = format!("{name}.");
        if !inputs.iter().any(|n| n.starts_with(&prefix)) {
            names.push(name);
        }
    }
    names
}

/// The scene text with each `[[body]] file` pointed at `bodies/<k>_<name>` inside the FMU's
/// resources, and the (path inside, file on disk) pairs.
fn packaged_scene(
    scene: &Path,
    text: &str,
) -> Result<(String, Vec<(String, PathBuf)>), FmuExportError> {
    let bad = |what: String| FmuExportError::SceneText {
        path: scene.to_path_buf(),
        what,
    };
    let mut table: toml::Table = text.parse().map_err(|e| bad(format!("{e}")))?;
    let dir = scene.parent().unwrap_or(Path::new("."));
    let mut bodies = Vec::new();
    if let Some(toml::Value::Array(list)) = table.get_mut("body") {
        for (k, body) in list.iter_mut().enumerate() {
            let Some(toml::Value::String(file)) = body.get_mut("file") else {
                continue;
            };
            let on_disk = dir.join(&*file);
            let base = on_disk
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "body.h5".to_string());
            let inside = format!("bodies/{k}_{base}");
            *file = inside.clone();
            bodies.push((inside, on_disk));
        }
    }
    let text = toml::to_string(&table).map_err(|e| bad(format!("{e}")))?;
    Ok((text, bodies))
}

/// A GUID-shaped hex digest (two 64-bit FNV-1a hashes) of `parts`.
fn guid(parts: &[&[u8]]) -> String {
    let fnv = |seed: u64| {
        let mut h = seed;
        for p in parts {
            for &b in *p {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    };
    let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x84222325_cbf29ce4));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// Writes the ZIP of `entries` to `out` through a temporary file in its folder, renamed at
/// the end; removed on an error.
fn write_atomically(out: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), FmuExportError> {
    let err = |source| FmuExportError::Write {
        path: out.to_path_buf(),
        source,
    };
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&dir).map_err(err)?;
    let name = out
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out.fmu".to_string());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        zip::write_zip(&mut f, entries)?;
        use std::io::Write;
        f.flush()?;
        f.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, out)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    Ok(())
}
