//! `reduce`: Gmsh mesh → reduced flexible body file. See `reduce --help`.

use clap::Parser;
use flexbody_reduce::cli::{run, Args};

fn main() {
    let args = Args::parse();
    match run(&args) {
        Ok(summary) => print!("{summary}"),
        Err(msg) => {
            eprintln!("reduce: error: {msg}");
            std::process::exit(2);
        }
    }
}
