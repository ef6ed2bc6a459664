//! Writes the FE matrices of a mesh (steel) for reference scripts: `M_s` (n×n) and `K̄` (3n×3n)
//! as MatrixMarket coordinate files (lower triangle, `symmetric`, 17 significant digits), the node
//! coordinates (m) as `nodes.txt` and every node set as `set_<name>.txt` (0-based node indices).
//!
//! `cargo run --release -p flexbody-reduce --example export_fe -- MESH.msh OUT_DIR`

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use faer::sparse::SparseColMat;
use flexbody_reduce::assembly::assemble;
use flexbody_reduce::material::{Material, Materials};

fn write_mm(path: &Path, a: &SparseColMat<usize, f64>) -> std::io::Result<()> {
    let a = a.as_ref();
    let mut entries = Vec::new();
    for j in 0..a.ncols() {
        for (i, &v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
            if i >= j && v != 0.0 {
                entries.push((i, j, v));
            }
        }
    }
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "%%MatrixMarket matrix coordinate real symmetric")?;
    writeln!(w, "{} {} {}", a.nrows(), a.ncols(), entries.len())?;
    for (i, j, v) in entries {
        writeln!(w, "{} {} {:.17e}", i + 1, j + 1, v)?;
    }
    w.flush()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        return Err("usage: export_fe MESH.msh OUT_DIR".into());
    }
    let mesh = flexbody_io::msh::read_msh(Path::new(&args[1]))?;
    let out = PathBuf::from(&args[2]);
    std::fs::create_dir_all(&out)?;
    let fe = assemble(&mesh, &Materials::uniform(Material::preset("steel")?))?;
    write_mm(&out.join("mass_scalar.mtx"), &fe.mass_scalar)?;
    write_mm(&out.join("stiffness.mtx"), &fe.stiffness)?;
    let mut w = BufWriter::new(std::fs::File::create(out.join("nodes.txt"))?);
    for p in &mesh.nodes {
        writeln!(w, "{:.17e} {:.17e} {:.17e}", p[0], p[1], p[2])?;
    }
    w.flush()?;
    for (name, set) in &mesh.node_sets {
        let text: Vec<String> = set.iter().map(|i| i.to_string()).collect();
        std::fs::write(out.join(format!("set_{name}.txt")), text.join("\n") + "\n")?;
    }
    eprintln!(
        "wrote {} nodes, M_s nnz {}, K nnz {} to {}",
        mesh.nodes.len(),
        fe.mass_scalar.compute_nnz(),
        fe.stiffness.compute_nnz(),
        out.display()
    );
    Ok(())
}
