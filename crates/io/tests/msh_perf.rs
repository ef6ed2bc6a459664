//! Parse time of a large ASCII file: a 67³-node (300 763 nodes, 287 496 hex8) MSH 4.1 grid
//! generated in memory.

use std::fmt::Write;
use std::time::Instant;

use flexbody_io::msh::parse_msh;

fn grid41(n: usize) -> String {
    let nodes = n * n * n;
    let cells = (n - 1) * (n - 1) * (n - 1);
    let mut s = String::with_capacity(nodes * 70 + cells * 70);
    s += "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
    s += "$PhysicalNames\n1\n3 1 \"grid\"\n$EndPhysicalNames\n";
    s += "$Entities\n0 0 0 1\n1 0 0 0 1 1 1 1 1 0\n$EndEntities\n";
    writeln!(s, "$Nodes\n1 {nodes} 1 {nodes}\n3 1 0 {nodes}").unwrap();
    for t in 1..=nodes {
        writeln!(s, "{t}").unwrap();
    }
    let h = 1.0 / (n - 1) as f64;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                writeln!(s, "{} {} {}", i as f64 * h, j as f64 * h, k as f64 * h).unwrap();
            }
        }
    }
    writeln!(
        s,
        "$EndNodes\n$Elements\n1 {cells} 1 {cells}\n3 1 5 {cells}"
    )
    .unwrap();
    let id = |i: usize, j: usize, k: usize| 1 + i + n * (j + n * k);
    let mut tag = 0;
    for k in 0..n - 1 {
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                tag += 1;
                let c = [
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ];
                writeln!(
                    s,
                    "{tag} {} {} {} {} {} {} {} {}",
                    c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
                )
                .unwrap();
            }
        }
    }
    s += "$EndElements\n";
    s
}

#[test]
fn a_300k_node_ascii_file_parses_in_well_under_a_few_seconds() {
    let n = 67;
    let text = grid41(n);
    let start = Instant::now();
    let m = parse_msh(text.as_bytes(), "grid.msh").unwrap();
    let secs = start.elapsed().as_secs_f64();
    assert_eq!(m.node_count(), n * n * n);
    assert_eq!(m.volume_element_count(), (n - 1).pow(3));
    assert_eq!(m.nodes[n * n * n - 1], [1.0, 1.0, 1.0]);
    println!(
        "{} nodes, {} hex8, {:.1} MB: parsed in {:.3} s",
        m.node_count(),
        m.volume_element_count(),
        text.len() as f64 / 1e6,
        secs
    );
    assert!(secs < 2.0, "{secs} s");
}
