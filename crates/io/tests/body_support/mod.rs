//! Shared by the body-file tests: a synthetic body from a deterministic random generator,
//! and a bit-for-bit comparison of two bodies.
#![allow(dead_code)]

mod parts;

use std::collections::BTreeMap;

pub use parts::{assert_parts_bitwise_eq, synthetic_parts};

use flexbody_io::body::{
    BasisKind, BodyFile, BodyMesh, BodyMeta, CraigBamptonColumns, Csr, FeMatrices, MassKind,
    ModeBasis, ModeRow, RawColumn, ReducedMatrices, RegionMaterial, RAW_FIXED_INTERFACE,
    RAW_STATIC,
};
use flexbody_io::ElementKind;

/// SplitMix64: small, deterministic, good enough for test data.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Uniform integer in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// `count` distinct sorted values in 0..n.
    pub fn subset(&mut self, n: usize, count: usize) -> Vec<usize> {
        let mut chosen = std::collections::BTreeSet::new();
        while chosen.len() < count {
            chosen.insert(self.below(n));
        }
        chosen.into_iter().collect()
    }
}

/// A random CSR matrix with sorted, unique columns and `per_row` entries per row.
pub fn random_csr(rng: &mut Rng, nrows: usize, ncols: usize, per_row: usize) -> Csr {
    let mut indptr = vec![0];
    let mut indices = Vec::new();
    let mut data = Vec::new();
    for _ in 0..nrows {
        for c in rng.subset(ncols, per_row) {
            indices.push(c);
            data.push(rng.unit() * 1e9);
        }
        indptr.push(indices.len());
    }
    Csr {
        nrows,
        ncols,
        indptr,
        indices,
        data,
    }
}

/// A `/modes/craig_bampton` part for `m` stored columns: 6 static modes of `left`, then
/// m − 3 fixed-interface modes (m₀ = m + 3 raw columns), random coefficients, shares that sum to 1.
pub fn synthetic_cb_columns(rng: &mut Rng, m: usize) -> CraigBamptonColumns {
    const DOFS: [&str; 6] = ["ux", "uy", "uz", "rx", "ry", "rz"];
    let n_fixed = m - 3;
    let mut raw: Vec<RawColumn> = (0..6)
        .map(|d| RawColumn {
            kind: RAW_STATIC.into(),
            interface: Some("left".into()),
            dof: Some(d as i32),
            label: format!("static mode of interface left, {}", DOFS[d]),
        })
        .collect();
    raw.extend((0..n_fixed).map(|k| RawColumn {
        kind: RAW_FIXED_INTERFACE.into(),
        interface: None,
        dof: None,
        label: format!("fixed-interface mode {}", k + 1),
    }));
    let m0 = raw.len();
    let eig: Vec<f64> = (0..n_fixed).map(|k| 1e5 * (k + 1) as f64).collect();
    let mut participation: Vec<f64> = (0..m0 * m).map(|_| rng.unit().abs() + 1e-3).collect();
    for j in 0..m {
        let sum: f64 = (0..m0).map(|k| participation[k * m + j]).sum();
        for k in 0..m0 {
            participation[k * m + j] /= sum;
        }
    }
    CraigBamptonColumns {
        raw,
        fixed_interface_frequencies_hz: eig
            .iter()
            .map(|l| l.sqrt() / (2.0 * std::f64::consts::PI))
            .collect(),
        fixed_interface_residuals: (0..n_fixed).map(|_| 1e-12 * (1.5 + rng.unit())).collect(),
        fixed_interface_eigenvalues: eig,
        coefficients: (0..m0 * m).map(|_| rng.unit()).collect(),
        participation,
        frame_interface: Some("right".into()),
    }
}

/// Number of nodes of the synthetic body.
pub const NODES: usize = 60;
/// Number of modes of the synthetic body.
pub const MODES: usize = 7;

/// A complete body (every optional part present) with random but deterministic data, and
/// awkward floats (−0, subnormals, extremes) that must survive bit for bit.
pub fn synthetic_body(seed: u64) -> BodyFile {
    synthetic_body_sized(seed, NODES, MODES)
}

/// As [`synthetic_body`] with `n` nodes (n ≥ 10) and `m` modes (m ≥ 6).
pub fn synthetic_body_sized(seed: u64, n: usize, m: usize) -> BodyFile {
    let mut rng = Rng::new(seed);
    let mut nodes: Vec<[f64; 3]> = (0..n)
        .map(|_| [rng.unit() * 0.1, rng.unit() * 0.02, rng.unit() * 0.03])
        .collect();
    nodes[0] = [-0.0, 5e-324, f64::MIN_POSITIVE];
    nodes[1] = [f64::MAX, -f64::MAX, 1.0 / 3.0];
    let node_tags = (0..n as i64)
        .map(|i| 1 + 7 * i + (i % 3) * (1 << 40))
        .collect();
    let surface = (0..45)
        .map(|_| {
            [
                rng.below(n) as u32,
                rng.below(n) as u32,
                rng.below(n) as u32,
            ]
        })
        .collect();
    let elements = vec![
        (
            ElementKind::Tet4,
            (0..12 * 4).map(|_| rng.below(n) as u32).collect(),
        ),
        (
            ElementKind::Tet10,
            (0..5 * 10).map(|_| rng.below(n) as u32).collect(),
        ),
    ];
    let mut node_sets = BTreeMap::new();
    for (name, count) in [("left", 6), ("right", 9), ("clamp", 4)] {
        let set = rng.subset(n, count).into_iter().map(|i| i as u32).collect();
        node_sets.insert(name.to_string(), set);
    }
    let mesh = BodyMesh {
        nodes,
        node_tags,
        surface,
        elements,
        node_sets,
    };
    let materials = vec![
        RegionMaterial {
            region: "aluminium".into(),
            youngs_modulus: 7.0e10,
            poisson_ratio: 0.33,
            density: 2700.0,
        },
        RegionMaterial {
            region: "steel".into(),
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        },
    ];
    let fe = FeMatrices {
        mass_scalar: random_csr(&mut rng, n, n, 5),
        stiffness: random_csr(&mut rng, 3 * n, 3 * n, 11),
        mass_kind: MassKind::Consistent,
    };
    let mut basis: Vec<f64> = (0..3 * n * m).map(|_| rng.unit() * 0.05).collect();
    basis[5] = -0.0;
    let eigenvalues: Vec<f64> = (0..m)
        .map(|j| {
            (2.0 * std::f64::consts::PI * 100.0 * (j + 1) as f64).powi(2) * (1.0 + 0.1 * rng.unit())
        })
        .collect();
    let frequencies_hz: Vec<f64> = eigenvalues
        .iter()
        .map(|l| l.sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    let residuals = (0..m).map(|_| 1e-12 * (1.5 + rng.unit())).collect();
    let table = (0..m)
        .map(|j| {
            let constraint = j >= 5;
            ModeRow {
                kind: if constraint {
                    "constraint"
                } else {
                    "fixed-interface"
                }
                .into(),
                interface: constraint.then(|| "left".to_string()),
                dof: constraint.then_some(j as i32 - 5),
                freq_hz: frequencies_hz[j],
                label: Some(format!("reduced mode {}, test label ✓", j + 1)),
            }
        })
        .collect();
    let craig_bampton = Some(synthetic_cb_columns(&mut rng, m));
    let modes = ModeBasis {
        n_dofs: 3 * n,
        n_modes: m,
        basis,
        eigenvalues,
        frequencies_hz,
        residuals,
        table,
        basis_kind: BasisKind::CraigBampton,
        fixed_node_set: None,
        rigid_modes_removed: 0,
        craig_bampton,
        factor_precision: Some("single".to_string()),
    };
    let square = |rng: &mut Rng| (0..m * m).map(|_| rng.unit()).collect::<Vec<f64>>();
    let reduced = ReducedMatrices {
        m,
        mass: square(&mut rng),
        stiffness: square(&mut rng),
        damping: Some(square(&mut rng)),
    };
    let mut body = BodyFile {
        meta: BodyMeta {
            created_by: "flexbody-reduce 0.1.0 (test)".into(),
            source_sha256: format!(
                "{:016x}{:016x}{:016x}{:016x}",
                rng.next_u64(),
                rng.next_u64(),
                rng.next_u64(),
                rng.next_u64()
            ),
            source_name: "synthetic-ü.msh".into(),
            uses: vec!["ffrf".into(), "gcms".into(), "full".into()],
            mass_kind: Some("consistent".into()),
            added_masses: vec!["tip:0.5".into(), "12:0.1".into()],
        },
        mesh,
        materials,
        fe: Some(fe),
        modes: Some(modes),
        reduced: Some(reduced),
        interfaces: Vec::new(),
        ffrf_invariants: None,
        ffrf_lumped: None,
        gcms: None,
        stress: None,
        stress_recovery: None,
        geometric_stiffness: None,
        geometric_stiffness_nodal: None,
        nonlinear: None,
    };
    synthetic_parts(&mut body, seed);
    body
}

/// A minimal valid body: mesh and materials only (every optional part `None` or empty).
pub fn minimal_body(seed: u64) -> BodyFile {
    let mut body = synthetic_body(seed);
    body.meta.uses.clear();
    body.fe = None;
    body.modes = None;
    body.reduced = None;
    body.interfaces.clear();
    body.ffrf_invariants = None;
    body.ffrf_lumped = None;
    body.gcms = None;
    body.stress = None;
    body
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

pub fn assert_bits(name: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{name}: lengths differ");
    if let Some(i) = (0..a.len()).find(|&i| a[i].to_bits() != b[i].to_bits()) {
        panic!("{name}: entry {i} differs: {:e} vs {:e}", a[i], b[i]);
    }
    assert_eq!(bits(a), bits(b));
}

/// Asserts `a` and `b` are equal, every float compared by its bit pattern.
pub fn assert_bitwise_eq(a: &BodyFile, b: &BodyFile) {
    assert_parts_bitwise_eq(a, b);
    assert_eq!(a.meta, b.meta);
    assert_bits(
        "nodes",
        a.mesh.nodes.as_flattened(),
        b.mesh.nodes.as_flattened(),
    );
    assert_eq!(a.mesh.node_tags, b.mesh.node_tags);
    assert_eq!(a.mesh.surface, b.mesh.surface);
    assert_eq!(a.mesh.elements, b.mesh.elements);
    assert_eq!(a.mesh.node_sets, b.mesh.node_sets);
    assert_eq!(a.materials.len(), b.materials.len());
    for (x, y) in a.materials.iter().zip(&b.materials) {
        assert_eq!(x.region, y.region);
        assert_bits(
            &x.region,
            &[x.youngs_modulus, x.poisson_ratio, x.density],
            &[y.youngs_modulus, y.poisson_ratio, y.density],
        );
    }
    assert_eq!(a.fe.is_some(), b.fe.is_some(), "fe presence");
    if let (Some(x), Some(y)) = (&a.fe, &b.fe) {
        assert_eq!(x.mass_kind, y.mass_kind);
        for (name, p, q) in [
            ("mass_scalar", &x.mass_scalar, &y.mass_scalar),
            ("stiffness", &x.stiffness, &y.stiffness),
        ] {
            assert_eq!((p.nrows, p.ncols), (q.nrows, q.ncols), "{name} shape");
            assert_eq!(p.indptr, q.indptr, "{name} indptr");
            assert_eq!(p.indices, q.indices, "{name} indices");
            assert_bits(name, &p.data, &q.data);
        }
    }
    assert_eq!(a.modes.is_some(), b.modes.is_some(), "modes presence");
    if let (Some(x), Some(y)) = (&a.modes, &b.modes) {
        assert_eq!((x.n_dofs, x.n_modes), (y.n_dofs, y.n_modes));
        assert_bits("basis", &x.basis, &y.basis);
        assert_bits("eigenvalues", &x.eigenvalues, &y.eigenvalues);
        assert_bits("frequencies_hz", &x.frequencies_hz, &y.frequencies_hz);
        assert_bits("residuals", &x.residuals, &y.residuals);
        assert_eq!(x.table.len(), y.table.len());
        for (r, s) in x.table.iter().zip(&y.table) {
            assert_eq!(
                (&r.kind, &r.interface, r.dof, &r.label),
                (&s.kind, &s.interface, s.dof, &s.label)
            );
            assert_eq!(r.freq_hz.to_bits(), s.freq_hz.to_bits());
        }
        assert_eq!(x.basis_kind, y.basis_kind);
        assert_eq!(x.fixed_node_set, y.fixed_node_set);
        assert_eq!(x.rigid_modes_removed, y.rigid_modes_removed);
        assert_eq!(x.craig_bampton.is_some(), y.craig_bampton.is_some());
        if let (Some(p), Some(q)) = (&x.craig_bampton, &y.craig_bampton) {
            assert_eq!(p.raw, q.raw);
            assert_eq!(p.frame_interface, q.frame_interface);
            for (name, u, v) in [
                (
                    "fi eigenvalues",
                    &p.fixed_interface_eigenvalues,
                    &q.fixed_interface_eigenvalues,
                ),
                (
                    "fi frequencies",
                    &p.fixed_interface_frequencies_hz,
                    &q.fixed_interface_frequencies_hz,
                ),
                (
                    "fi residuals",
                    &p.fixed_interface_residuals,
                    &q.fixed_interface_residuals,
                ),
                ("coefficients", &p.coefficients, &q.coefficients),
                ("participation", &p.participation, &q.participation),
            ] {
                assert_bits(name, u, v);
            }
        }
    }
    assert_eq!(a.reduced.is_some(), b.reduced.is_some(), "reduced presence");
    if let (Some(x), Some(y)) = (&a.reduced, &b.reduced) {
        assert_eq!(x.m, y.m);
        assert_bits("reduced mass", &x.mass, &y.mass);
        assert_bits("reduced stiffness", &x.stiffness, &y.stiffness);
        assert_eq!(x.damping.is_some(), y.damping.is_some(), "damping presence");
        if let (Some(p), Some(q)) = (&x.damping, &y.damping) {
            assert_bits("reduced damping", p, q);
        }
    }
}

/// Writes `body` (expected invalid) and checks the error is `Invalid`, its message names
/// `dataset` and contains `words`, and no file appears.
pub fn assert_write_rejected(body: &BodyFile, dataset: &str, words: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("body.h5");
    let err = flexbody_io::body::write_body(&path, body).unwrap_err();
    assert!(
        matches!(err, flexbody_io::body::BodyError::Invalid { .. }),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{dataset}: ")),
        "expected {dataset} in: {msg}"
    );
    assert!(msg.contains(words), "expected {words:?} in: {msg}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file may be created"
    );
}
