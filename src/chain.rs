//! The chain of N flexible links of the issue-21 bench (`bench-chain`) and of
//! tests/block_sparse.rs: N copies of one Craig–Bampton body file (the bundled hex8 block,
//! 1 m × 0.1 m × 0.1 m along x, interfaces `left` at x = 0 and `right` at x = 1) laid out along
//! global x, link 0's `left` hinged to the ground and each link's `left` hinged to the previous
//! link's `right`, all revolute about global z, falling under gravity from rest
//! (data/scenes/chain.toml is this text for N = 16). The output `tip_deflection` is mesh node
//! 53 of the block, (1, 0.05, 0.05) m, the centre of `right`.

use std::fmt::Write;

/// What a chain scene holds besides its links.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainScene {
    /// Number of links N ≥ 1.
    pub links: usize,
    /// Body file of every link, as written into the scene (relative paths resolve against the
    /// scene file's folder).
    pub body_file: String,
    /// Modal columns of the file each link keeps.
    pub modes: usize,
    /// Step h \[s\] and number of steps (end time = steps · h).
    pub step: f64,
    pub steps: usize,
    /// Newton tolerance (relative).
    pub tolerance: f64,
}

impl ChainScene {
    /// The scene text: `[simulation]` (generalized-α, ρ∞ = 0.8, gravity −9.81 m/s² along y), the
    /// links `link0 … link{N−1}`, the hinges `hinge0 … hinge{N−1}` and the outputs `tip` (position
    /// of the last link's `right` interface, m), `tip_deflection` (the elastic displacement of
    /// its centre node in body axes, m) and `hinge0` (the ground hinge's reaction force, N).
    pub fn text(&self) -> String {
        let mut s = String::new();
        let end = self.step * self.steps as f64;
        let _ = write!(
            s,
            "# Chain of {n} flexible links: the bundled hex8 block (1 m × 0.1 m × 0.1 m along x) as a\n\
             # two-interface Craig–Bampton body (`reduce data/meshes/block_hex8.msh -o out/chain_link.h5\n\
             # --basis cb --interface left --interface right --modes 16`; {modes} columns kept per link), laid\n\
             # out along x and hinged end to end about global z, link0:left to the ground; falling from rest.\n\
             # Written by src/chain.rs (bench-chain writes N = 1, 4, 16, 64).\n\n\
             [simulation]\n\
             end_time = {end:?}\n\
             step = {step:?}\n\
             integrator = \"generalized-alpha\"\n\
             rho_inf = 0.8\n\
             gravity = [0.0, -9.81, 0.0]\n\
             newton = {{ tolerance = {tol:e} }}\n",
            n = self.links,
            modes = self.modes,
            step = self.step,
            tol = self.tolerance,
        );
        for i in 0..self.links {
            let _ = write!(
                s,
                "\n[[body]]\nname = \"link{i}\"\nformulation = \"ffrf\"\nfile = \"{file}\"\n\
                 modes = {modes}\nposition = [{x:?}, 0.0, 0.0]\n",
                file = self.body_file,
                modes = self.modes,
                x = i as f64,
            );
        }
        for i in 0..self.links {
            let first = if i == 0 {
                "ground".to_string()
            } else {
                format!("link{}:right", i - 1)
            };
            let _ = write!(
                s,
                "\n[[joint]]\nname = \"hinge{i}\"\nkind = \"revolute\"\n\
                 between = [\"{first}\", \"link{i}:left\"]\naxis = [0.0, 0.0, 1.0]\n"
            );
        }
        let last = self.links - 1;
        let _ = write!(
            s,
            "\n[[output]]\nname = \"tip\"\nat = \"link{last}:right\"\nquantity = \"position\"\n\
             \n[[output]]\nname = \"tip_deflection\"\nat = \"link{last}#53\"\n\
             quantity = \"displacement_local\"\n\
             \n[[output]]\nname = \"hinge0\"\nat = \"hinge0\"\nquantity = \"reaction_force\"\n"
        );
        s
    }
}
