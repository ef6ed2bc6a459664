//! Binary encodings built by hand: both endiannesses, 4- and 8-byte size_t (MSH 4.1), against
//! the same mesh in ASCII.

use flexbody_io::msh::parse_msh;
use flexbody_io::Mesh;

/// Writes binary MSH data with a chosen byte order and size_t width.
struct Writer {
    out: Vec<u8>,
    big: bool,
    size_t: usize,
}

impl Writer {
    fn text(&mut self, s: &str) {
        self.out.extend_from_slice(s.as_bytes());
    }
    fn int(&mut self, v: i32) {
        let b = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.out.extend_from_slice(&b);
    }
    fn size(&mut self, v: u64) {
        if self.size_t == 4 {
            let v = v as u32;
            let b = if self.big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            self.out.extend_from_slice(&b);
        } else {
            let b = if self.big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            self.out.extend_from_slice(&b);
        }
    }
    fn real(&mut self, v: f64) {
        let b = if self.big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.out.extend_from_slice(&b);
    }
}

// Node tags chosen so that some bytes of the binary data look like ASCII whitespace and '$'.
const TAGS: [u64; 4] = [10, 32, 9, 36];
const XYZ: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
];
const NAMES: &str = "$PhysicalNames\n2\n2 2 \"fixed\"\n3 1 \"solid\"\n$EndPhysicalNames\n";

fn ascii41() -> String {
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    s += NAMES;
    s += "$Entities\n0 0 1 1\n1 0 0 0 1 1 0 1 2 0\n1 0 0 0 1 1 1 1 1 1 1\n$EndEntities\n";
    s += "$Nodes\n1 4 9 36\n3 1 0 4\n";
    for t in TAGS {
        s += &format!("{t}\n");
    }
    for p in XYZ {
        s += &format!("{} {} {}\n", p[0], p[1], p[2]);
    }
    s += "$EndNodes\n$Elements\n2 2 1 2\n2 1 2 1\n1 10 9 32\n3 1 4 1\n2 10 32 9 36\n$EndElements\n";
    s
}

fn binary41(big: bool, size_t: usize) -> Vec<u8> {
    let mut w = Writer {
        out: Vec::new(),
        big,
        size_t,
    };
    w.text(&format!("$MeshFormat\n4.1 1 {size_t}\n"));
    w.int(1);
    w.text("\n$EndMeshFormat\n");
    w.text(NAMES);
    w.text("$Entities\n");
    for n in [0, 0, 1, 1] {
        w.size(n);
    }
    w.int(1);
    for v in [0.0, 0.0, 0.0, 1.0, 1.0, 0.0] {
        w.real(v);
    }
    w.size(1);
    w.int(2);
    w.size(0);
    w.int(1);
    for v in [0.0, 0.0, 0.0, 1.0, 1.0, 1.0] {
        w.real(v);
    }
    w.size(1);
    w.int(1);
    w.size(1);
    w.int(1);
    w.text("\n$EndEntities\n$Nodes\n");
    for n in [1, 4, 9, 36] {
        w.size(n);
    }
    w.int(3);
    w.int(1);
    w.int(0);
    w.size(4);
    for t in TAGS {
        w.size(t);
    }
    for p in XYZ {
        for c in p {
            w.real(c);
        }
    }
    w.text("\n$EndNodes\n$Elements\n");
    for n in [2, 2, 1, 2] {
        w.size(n);
    }
    w.int(2);
    w.int(1);
    w.int(2);
    w.size(1);
    for v in [1, 10, 9, 32] {
        w.size(v);
    }
    w.int(3);
    w.int(1);
    w.int(4);
    w.size(1);
    for v in [2, 10, 32, 9, 36] {
        w.size(v);
    }
    w.text("\n$EndElements\n");
    w.out
}

fn binary22(big: bool) -> Vec<u8> {
    let mut w = Writer {
        out: Vec::new(),
        big,
        size_t: 8,
    };
    w.text("$MeshFormat\n2.2 1 8\n");
    w.int(1);
    w.text("\n$EndMeshFormat\n");
    w.text(NAMES);
    w.text("$Nodes\n4\n");
    for (t, p) in TAGS.iter().zip(XYZ) {
        w.int(*t as i32);
        for c in p {
            w.real(c);
        }
    }
    w.text("\n$EndNodes\n$Elements\n2\n");
    // header: type, count, number of tags; then tag, tags (physical, elementary), nodes
    for v in [2, 1, 2, 1, 2, 1, 10, 9, 32] {
        w.int(v);
    }
    for v in [4, 1, 2, 2, 1, 1, 10, 32, 9, 36] {
        w.int(v);
    }
    w.text("\n$EndElements\n");
    w.out
}

fn parse(bytes: &[u8], name: &str) -> Mesh {
    parse_msh(bytes, name).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn binary_encodings_agree_with_ascii() {
    let reference = parse(ascii41().as_bytes(), "ascii41");
    assert_eq!(reference.node_tags, [10, 32, 9, 36]);
    assert_eq!(reference.volumes[0].connectivity, [0, 1, 2, 3]);
    assert_eq!(reference.node_sets["fixed"], [0, 1, 2]);
    for big in [false, true] {
        for size_t in [4, 8] {
            let m = parse(&binary41(big, size_t), "bin41");
            assert_eq!(
                m, reference,
                "4.1 binary, big endian {big}, size_t {size_t}"
            );
        }
        assert_eq!(
            parse(&binary22(big), "bin22"),
            reference,
            "2.2 binary, big endian {big}"
        );
    }
}

#[test]
fn binary_errors_give_byte_offsets() {
    let mut bytes = binary41(false, 8);
    // Make the triangle reference node tag 77 (the last size_t of the first element).
    let nodes_of_tri: Vec<u8> = [1u64, 10, 9, 32]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let at = bytes
        .windows(32)
        .position(|w| w == nodes_of_tri.as_slice())
        .unwrap();
    bytes[at + 24] = 77;
    let e = parse_msh(&bytes, "b.msh").unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "b.msh, byte offset {at}: element 1 references node 77, which $Nodes does not define; \
             the file is corrupt or was edited by hand, export it again"
        )
    );
    let bad = String::from_utf8_lossy(&binary41(false, 8)).replace("4.1 1 8", "4.1 1 2");
    let e = parse_msh(bad.as_bytes(), "ds.msh").unwrap_err();
    assert!(e.to_string().contains("data size 2"), "{e}");
}
