//! Random mutations of valid scene files never make the scene reader panic, and every rejection
//! names the file, line and column (a deterministic loop over token-level and byte-level edits).

use std::path::{Path, PathBuf};

use flexbody_io::scene::parse_scene;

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

/// Fragments that steer a TOML/scene parser into interesting states.
const TOKENS: &[&str] = &[
    "=",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    "\"",
    "'",
    "#",
    "\n",
    "-1",
    "0",
    "1e400",
    "nan",
    "inf",
    "-0.0",
    "true",
    "\"ground\"",
    "\"arm:left\"",
    "\"arm#999999999999999999999\"",
    "\"arm#-1\"",
    "\"x:y:z\"",
    "[0.0, 0.0]",
    "[1, 2, 3, 4]",
    "{ axis = [0,0,0], angle_deg = 1 }",
    "modes = 0",
    "step = 0",
    "kind = \"revolute\"",
    "between = [\"ground\"]",
    "\u{feff}",
    "é",
    "\u{0}",
];

fn mutate(rng: &mut Rng, base: &str) -> String {
    let mut v: Vec<char> = base.chars().collect();
    for _ in 0..1 + rng.below(3) {
        let at = rng.below(v.len() + 1).min(v.len());
        match rng.below(5) {
            0 | 1 => {
                let t: Vec<char> = TOKENS[rng.below(TOKENS.len())].chars().collect();
                v.splice(at..at, t);
            }
            2 => {
                let end = (at + 1 + rng.below(12)).min(v.len());
                v.drain(at..end);
            }
            3 => {
                if at < v.len() {
                    v[at] = char::from_u32(rng.next() as u32 % 0x250).unwrap_or('?');
                }
            }
            _ => {
                // duplicate a line
                let lines: Vec<&str> = base.lines().collect();
                let l = lines[rng.below(lines.len())];
                v.splice(at..at, format!("\n{l}\n").chars());
            }
        }
    }
    v.into_iter().collect()
}

fn bundled_scene() -> (String, PathBuf) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("data/scenes/pendulum.toml")).unwrap();
    // the body file must exist for a valid scene: point it at any existing file
    let body = root.join("data/meshes/block_coarse_tet10_gmsh_41_ascii.msh");
    (
        text.replace("../../out/pendulum.h5", body.to_str().unwrap()),
        root.join("data/scenes/fuzz.toml"),
    )
}

const RIGID: &str = r#"
[simulation]
end_time = 1.0
step = 1e-3
integrator = "rk4"
gravity = [0.0, -9.81, 0.0]

[[body]]
name = "bob"
formulation = "rigid"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [[0.02, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.11]]
markers = { tip = [1.0, 0.0, 0.0] }

[[force]]
kind = "point"
at = "bob:tip"
table = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.0, -1.0, 0.0]]

[[output]]
name = "tip"
at = "bob:tip"
quantity = "position"
"#;

fn check_many(base: &str, path: &Path, seed: u64, n: usize) -> (usize, usize) {
    assert!(
        parse_scene(base, path).is_ok(),
        "the base scene must be valid"
    );
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let mut rng = Rng(seed);
    let (mut ok, mut rejected) = (0, 0);
    for i in 0..n {
        let text = mutate(&mut rng, base);
        let result = std::panic::catch_unwind(|| parse_scene(&text, path));
        match result {
            Err(_) => panic!("mutation {i} panicked:\n{text}"),
            Ok(Ok(_)) => ok += 1,
            Ok(Err(e)) => {
                rejected += 1;
                let msg = e.to_string();
                // every problem line starts with "<file>:<line>:<col>:"
                for line in msg.lines().filter(|l| !l.starts_with(' ') && !l.is_empty()) {
                    let rest = line
                        .split_once(&format!("{name}:"))
                        .map(|x| x.1)
                        .unwrap_or("");
                    let mut parts = rest.splitn(3, ':');
                    let l = parts.next().unwrap_or("");
                    let c = parts.next().unwrap_or("");
                    assert!(
                        l.parse::<usize>().is_ok() && c.parse::<usize>().is_ok(),
                        "mutation {i}: message line without file:line:col: {line:?}\n{text}"
                    );
                }
            }
        }
    }
    (ok, rejected)
}

#[test]
fn mutated_pendulum_scenes_never_panic_and_name_the_line() {
    let (base, path) = bundled_scene();
    let (ok, rejected) = check_many(&base, &path, 0x5eed_0001, 4000);
    println!("pendulum: {ok} accepted, {rejected} rejected");
    assert!(rejected > 1000);
}

#[test]
fn mutated_rigid_scenes_never_panic_and_name_the_line() {
    let path = PathBuf::from("rigid.toml");
    let (ok, rejected) = check_many(RIGID, &path, 0x5eed_0002, 4000);
    println!("rigid: {ok} accepted, {rejected} rejected");
    assert!(rejected > 1000);
}
