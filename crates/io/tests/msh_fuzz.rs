//! Random byte mutations of small valid files never make the reader panic (a deterministic
//! loop; a proper fuzz target can reuse `parse_msh`).

use std::path::PathBuf;

use flexbody_io::msh::parse_msh;

/// xorshift64*: a small deterministic generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Bytes that steer a parser into interesting states.
const INTERESTING: &[u8] = b"0123456789-+.e $\n\t\"\x00\xff\x01\x7f";

fn mutate(rng: &mut Rng, base: &[u8]) -> Vec<u8> {
    let mut v = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len());
        let byte = if rng.below(2) == 0 {
            INTERESTING[rng.below(INTERESTING.len())]
        } else {
            rng.next() as u8
        };
        match rng.below(5) {
            0 | 1 => {
                if let Some(b) = v.get_mut(at) {
                    *b = byte;
                }
            }
            2 => v.insert(at.min(v.len()), byte),
            3 => {
                if at < v.len() {
                    v.remove(at);
                }
            }
            _ => v.truncate(at),
        }
    }
    v
}

fn data(name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/meshes")
        .join(name);
    std::fs::read(p).unwrap()
}

#[test]
fn mutations_never_panic() {
    let files = [
        "block_hex8.msh",
        "block_wedge6.msh",
        "block_coarse_tet10_gmsh_41_bin.msh",
        "block_coarse_tet10_gmsh_22_bin.msh",
        "block_coarse_tet10_gmsh_22_ascii.msh",
    ];
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for name in files {
        let base = data(name);
        assert!(parse_msh(&base, name).is_ok());
        let (mut ok, mut failed) = (0, 0);
        for _ in 0..1500 {
            let bytes = mutate(&mut rng, &base);
            match parse_msh(&bytes, name) {
                Ok(_) => ok += 1,
                Err(e) => {
                    // Every error names the source.
                    assert!(e.to_string().starts_with(name), "{e}");
                    failed += 1;
                }
            }
        }
        println!("{name}: {ok} mutants parsed, {failed} rejected");
        assert!(failed > 0, "mutations were rejected at least sometimes");
    }
}
