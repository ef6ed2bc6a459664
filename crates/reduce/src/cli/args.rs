//! Command-line arguments of `reduce`.

use clap::Parser;
use std::path::PathBuf;

/// Turn a solid Gmsh mesh into a reduced flexible body file (HDF5).
///
/// Reads the mesh (MSH 4.1 or 2.2, ASCII or binary), assembles the consistent mass matrix M̄ and the
/// linear-elastic stiffness matrix K̄, computes the lowest eigenmodes (free-free by default, or with
/// the nodes of a node set clamped) and writes them with the mesh to a body file whose schema is
/// documented in docs/body-format.md.
#[derive(Debug, Parser)]
#[command(name = "reduce", version, about, long_about = None)]
pub struct Args {
    /// Input mesh: Gmsh .msh (4.1 or 2.2, ASCII or binary). Physical volume groups are regions
    /// (materials), physical surface groups become node sets (interfaces, supports).
    pub mesh: PathBuf,

    /// Output body file (HDF5). Written to a temporary file beside it, then renamed.
    #[arg(short, long, value_name = "BODY.h5")]
    pub output: PathBuf,

    /// Number of elastic eigenmodes to keep (the six rigid-body modes of a free body are removed
    /// and not counted). A degenerate pair at the cut is kept whole, so one more may be stored.
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub modes: usize,

    /// Material preset for every region: steel (E=210 GPa, ν=0.3, ρ=7850 kg/m³), aluminium
    /// (70 GPa, 0.33, 2700), titanium (110 GPa, 0.34, 4430). Overridden per property by -E/--nu/--rho.
    #[arg(long, default_value = "steel", value_name = "NAME")]
    pub material: String,

    /// Young's modulus in Pa (overrides the preset's value).
    #[arg(short = 'E', long = "youngs-modulus", value_name = "PA")]
    pub youngs_modulus: Option<f64>,

    /// Poisson's ratio (overrides the preset's value), -1 < ν < 0.5.
    #[arg(long = "nu", value_name = "NU")]
    pub poisson_ratio: Option<f64>,

    /// Density in kg/m³ (overrides the preset's value).
    #[arg(long = "rho", value_name = "KG_PER_M3")]
    pub density: Option<f64>,

    /// Material of one region (physical volume group), repeatable: REGION=PRESET or
    /// REGION=E,NU,RHO (SI units), e.g. --region-material hub=aluminium --region-material rim=2e11,0.3,7800.
    #[arg(long = "region-material", value_name = "REGION=SPEC")]
    pub region_materials: Vec<String>,

    /// Clamp every DOF of the nodes of this node set (physical surface group) and compute the
    /// clamped eigenmodes instead of the free-free ones (for verification, e.g. a cantilever).
    #[arg(long, value_name = "NODESET")]
    pub fix: Option<String>,

    /// Length unit of the mesh coordinates; they are converted to metres on read.
    #[arg(long = "length-unit", default_value = "m", value_parser = ["m", "cm", "mm"])]
    pub length_unit: String,

    /// Convergence target of the Krylov iteration: a Ritz pair of the shift-inverted operator is
    /// accepted when its residual is below TOL times its Ritz value. The residuals of the
    /// original problem ‖K̄φ − λM̄φ‖/‖K̄φ‖ are reported per mode in the summary and the file.
    #[arg(long, default_value_t = 1e-12, value_name = "TOL")]
    pub tol: f64,

    /// Worker threads for assembly and the sparse factorisation (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,

    /// Do not draw progress bars (they are also off when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
}
