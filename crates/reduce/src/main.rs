//! `reduce`: Gmsh mesh → reduced flexible body file. See `reduce --help`.

use clap::Parser;
use flexbody_reduce::cli::{run, Args};

fn main() {
    let args = Args::parse();
    let result = run(&args);
    // ends PETSc/SLEPc and MPI when --engine slepc started them (a no-op otherwise)
    let finalised = flexbody_reduce::eigen::slepc::finalize();
    match result {
        Ok(summary) => print!("{summary}"),
        Err(msg) => {
            eprintln!("reduce: error: {msg}");
            std::process::exit(2);
        }
    }
    if let Err(e) = finalised {
        eprintln!("reduce: error: {e}");
        std::process::exit(2);
    }
}
