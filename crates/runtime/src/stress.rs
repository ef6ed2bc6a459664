//! Runtime stress and strain outputs (`stress`, `von_mises`, `principal_stress`, `strain` at
//! mesh nodes; docs/theory.md §13.7 and §13.8). A [`StressProbe`] is planned once per output
//! for its own nodes and reads only what they need from the body file:
//!
//! - **modal bodies** (ffrf, ffrf-lumped, fncf) with stress modes (`/stress/modes`): the rows of
//!   those nodes for the body's kept columns, σ = Σⱼ σⱼ ζⱼ (6k × m per output);
//! - **modal bodies without stress modes, and strains of modal bodies**: the same modal rows
//!   made when planned, S Ψ (or E Ψ) with the rows of S or E of those nodes and the mode rows
//!   Ψ of the nodes they touch, since u = Ψζ;
//! - **full-order and GCMS bodies**: the rows of the recovery operator S or E of those nodes
//!   (`/stress_recovery`, 6k × 3n sparse) applied to the elastic displacement in body axes of
//!   the nodes those rows touch (the element patches around the nodes, never the whole body
//!   unless asked for), in the frame of the formulation's `displacement_local`.
//!
//! A probe needs no preparation of the system (it is planned from `&System`), so the
//! animation plans one for the surface nodes of a body (von Mises and stress point data).
//!
//! The runtime does no FE assembly: S and E come from `reduce --stress-modes`.

use std::collections::BTreeMap;
use std::path::Path;

use flexbody_io::body::{BodyReader, Csr};
use flexbody_io::formulation::FormulationKind as Kind;
use flexbody_io::scene::{Quantity, StressPrecision};
use nalgebra::{Matrix3, SymmetricEigen};

use crate::system::System;

mod modal_rows;
mod node_peaks;
mod panel_kernel;
mod panel_kernel_f64;
mod workers;

pub use node_peaks::NodePeaks;
pub use panel_kernel::{panel_product as single_panel_product, PanelShape};

/// C = A Z in f64 (`a` from the panel's first row, column stride `shape.lda`; `z` m × b and
/// `c` h × b column-major) as the runtime forms a double-precision panel: the register tile
/// of docs/theory.md §13.24 where the CPU has AVX2 + FMA, faer's product otherwise.
///
/// # Panics
/// If the slices are shorter than the shape needs.
pub fn double_panel_product(shape: PanelShape, a: &[f64], z: &[f64], c: &mut [f64]) {
    modal_rows::double_panel_product(shape, a, z, c);
}

use modal_rows::{BlockScratch, Layout, ModalRows, OutOfSingleRange, RowPrecision};

/// How the six Voigt components of each node are obtained.
#[derive(Debug, Clone, PartialEq)]
enum Recovery {
    /// Rows of the stress modes of the output's nodes, kept columns only (Pa per unit modal
    /// coordinate), packed node by node (docs/theory.md §13.12).
    Modal(ModalRows),
    /// Rows of S or E (6k rows) with columns renumbered to the 3 DOFs of `patch` (the nodes the
    /// rows touch, sorted).
    Nodal {
        /// The rows, columns `3p + d` = direction d of `patch[p]`.
        rows: Csr,
        /// `stress_precision = "single"`: the values of `rows` rounded to f32 (read instead of
        /// `rows.data`) and per output node the patch node whose displacement is subtracted
        /// first (docs/theory.md §13.14); both empty for double precision.
        single: Vec<f32>,
        reference: Vec<usize>,
        /// Mesh nodes whose displacements the rows need.
        patch: Vec<usize>,
    },
}

/// A planned stress-like output of one body at a list of its mesh nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct StressProbe {
    body: usize,
    nodes: Vec<usize>,
    quantity: Quantity,
    recovery: Recovery,
    /// `max_von_mises` only: mesh position of each node \[m\] (body file coordinates).
    positions: Vec<[f64; 3]>,
    /// `max_von_mises` only: rows of the run's hot-spot table.
    hot_spots: usize,
    /// Precision of the recovery rows (docs/theory.md §13.14).
    precision: StressPrecision,
}

/// Buffers a stress output's evaluation reuses from row to row (the elastic displacements of
/// the patch of a full-order or GCMS body), so that recording a row allocates nothing; one per
/// run and output ([`crate::run::OutputHistory`] keeps them).
#[derive(Debug, Clone, Default)]
pub struct StressScratch {
    /// c̄_f of the patch nodes, 3 per node \[m\].
    displacements: Vec<f64>,
    /// The panel products of a batched modal probe.
    block: BlockScratch,
    /// `max_von_mises` of a batch: per group of panels the running maximum of each row.
    peaks: Vec<Vec<Peak>>,
}

impl StressProbe {
    /// Plans `quantity` (stress, von_mises, principal_stress, strain or max_von_mises) at mesh
    /// nodes `nodes` of body `body`, made from body file `file`, its recovery rows kept in
    /// `precision` (docs/theory.md §13.14). `output` names the scene output for the messages.
    /// Errors are sentences naming the body, the file and what to do.
    pub fn plan(
        system: &System,
        body: usize,
        file: &Path,
        nodes: &[usize],
        quantity: Quantity,
        precision: StressPrecision,
        output: &str,
    ) -> Result<StressProbe, String> {
        let b = &system.bodies()[body];
        let kind = b.kind();
        let name = system.body_name(body).to_string();
        if kind == Kind::Rigid {
            return Err(format!(
                "output '{output}': body '{name}' is rigid and has no stress; {} needs a \
                 flexible body (ffrf, ffrf-lumped, fncf, ffrf-full, acf, gcms, linear)",
                quantity.name()
            ));
        }
        // the reduced FFRF family: elastic displacement Ψζ in its frame
        let m = if matches!(kind, Kind::Ffrf | Kind::FfrfLumped | Kind::Fncf) {
            let (q0, _) = system.initial_state();
            let o = system.offset(body);
            b.modal_coordinates(&q0.as_slice()[o..o + b.n_coordinates()])
                .len()
        } else {
            0
        };
        let fail = |e: flexbody_io::body::BodyError| format!("output '{output}': {e}");
        let reader = BodyReader::open(file).map_err(fail)?;
        let positions = if quantity == Quantity::MaxVonMises {
            let mesh = reader.mesh().map_err(fail)?;
            nodes.iter().map(|&i| mesh.nodes[i]).collect()
        } else {
            Vec::new()
        };
        let beyond_single = |e| beyond_single_message(output, file, &name, nodes, e);
        let row_precision = match precision {
            StressPrecision::Double => RowPrecision::Double,
            StressPrecision::Single => RowPrecision::Single,
        };
        // stress and strain rows in the order of their columns (written straight into the
        // recorder), the others component by component per panel (one pass for von Mises)
        let layout = match quantity {
            Quantity::VonMises | Quantity::PrincipalStress | Quantity::MaxVonMises => {
                Layout::ComponentPanels
            }
            _ => Layout::NodeMajor,
        };
        let probe = |recovery| StressProbe {
            body,
            nodes: nodes.to_vec(),
            quantity,
            recovery,
            positions: positions.clone(),
            hot_spots: flexbody_io::scene::DEFAULT_HOT_SPOTS,
            precision,
        };
        let no_data = |what: &str| {
            format!(
                "output '{output}': {} has no {what}, so body '{name}' ({}) cannot output {}: \
                 make the body file with `reduce … --stress-modes` (it stores the nodal \
                 stress- and strain-recovery operators /stress_recovery, and the stress modes \
                 /stress of the basis)",
                file.display(),
                kind.name(),
                quantity.name()
            )
        };
        if m > 0 && quantity != Quantity::Strain {
            if let Some(stored) = reader.stress_mode_count().map_err(fail)? {
                if stored < m {
                    return Err(format!(
                        "output '{output}': {} has stress modes of {stored} columns, but body \
                         '{name}' uses {m} modes: make the body file again with \
                         --stress-modes, or use at most {stored} modes",
                        file.display(),
                    ));
                }
                // only the rows of these nodes, already node-major in the file
                let data = reader
                    .stress_mode_rows(nodes, m)
                    .map_err(fail)?
                    .ok_or_else(|| no_data("stress modes (/stress)"))?;
                let rows = ModalRows::from_node_major(m, nodes.len(), &data)
                    .in_precision(row_precision)
                    .map_err(beyond_single)?
                    .in_layout(layout);
                return Ok(probe(Recovery::Modal(rows)));
            }
        }
        let what = if quantity == Quantity::Strain {
            "strain-recovery operator (/stress_recovery)"
        } else if m > 0 {
            "stress data (neither /stress nor /stress_recovery)"
        } else {
            "stress-recovery operator (/stress_recovery)"
        };
        let rows = reader
            .stress_recovery_rows(nodes)
            .map_err(fail)?
            .ok_or_else(|| no_data(what))?;
        let rows = if quantity == Quantity::Strain {
            rows.strain
        } else {
            rows.stress
        };
        let mesh_nodes = rows.ncols / 3;
        let (rows, patch) = renumber(rows);
        if m > 0 {
            // u = Ψζ on the patch: the rows times the patch's mode rows are modal rows
            // (S Ψ, or E Ψ for strains), evaluated like stress modes
            let psi = patch_mode_rows(&reader, &patch, mesh_nodes, m).map_err(fail)?;
            let rows = sparse_times_rows(&rows, &psi, m)
                .in_precision(row_precision)
                .map_err(beyond_single)?
                .in_layout(layout);
            return Ok(probe(Recovery::Modal(rows)));
        }
        let (single, reference) = match precision {
            StressPrecision::Double => (Vec::new(), Vec::new()),
            StressPrecision::Single => (
                single_values(&rows).map_err(beyond_single)?,
                reference_nodes(&rows),
            ),
        };
        Ok(probe(Recovery::Nodal {
            rows,
            single,
            reference,
            patch,
        }))
    }

    /// Column names: per node `n<i>.sxx … n<i>.sxy` (stress), `n<i>.von_mises`,
    /// `n<i>.s1 n<i>.s2 n<i>.s3` (principal, descending) or `n<i>.exx … n<i>.gxy` (strain).
    pub fn columns(&self) -> Vec<String> {
        let names: &[&str] = match self.quantity {
            Quantity::MaxVonMises => return MAX_COLUMNS.iter().map(|c| c.to_string()).collect(),
            Quantity::VonMises => &["von_mises"],
            Quantity::PrincipalStress => &["s1", "s2", "s3"],
            Quantity::Strain => &["exx", "eyy", "ezz", "gyz", "gxz", "gxy"],
            _ => &["sxx", "syy", "szz", "syz", "sxz", "sxy"],
        };
        self.nodes
            .iter()
            .flat_map(|i| names.iter().map(move |c| format!("n{i}.{c}")))
            .collect()
    }

    /// Unit of every column: `"Pa"`, `"1"` for strains, `"Pa, 1, m, m, m"` for
    /// `max_von_mises`.
    pub fn unit(&self) -> &'static str {
        match self.quantity {
            Quantity::Strain => "1",
            Quantity::MaxVonMises => "Pa, 1, m, m, m",
            _ => "Pa",
        }
    }

    /// The probe with `n` rows in its run's hot-spot table (`hot_spots` of a
    /// `max_von_mises` output; default [`flexbody_io::scene::DEFAULT_HOT_SPOTS`]).
    pub fn with_hot_spots(mut self, n: usize) -> StressProbe {
        self.hot_spots = n;
        self
    }

    /// The probe with its batches' panel products formed by `threads` threads (the output's
    /// `stress_threads`, at least 1; docs/theory.md §13.20): modal bodies only, whose rows are
    /// batched — the values are the same bit for bit; full-order and GCMS bodies, evaluated
    /// row by row, stay on one thread.
    pub fn with_threads(mut self, threads: usize) -> StressProbe {
        if let Recovery::Modal(rows) = self.recovery {
            self.recovery = Recovery::Modal(rows.with_threads(threads));
        }
        self
    }

    /// Rows of the run's hot-spot table (`max_von_mises` probes).
    pub fn hot_spots(&self) -> usize {
        self.hot_spots
    }

    /// The quantity planned.
    pub fn quantity(&self) -> Quantity {
        self.quantity
    }

    /// The precision the recovery rows are kept in (`stress_precision`).
    pub fn precision(&self) -> StressPrecision {
        self.precision
    }

    /// The mesh nodes of the probe, in column order.
    pub fn nodes(&self) -> &[usize] {
        &self.nodes
    }

    /// Mesh position of the k-th node of the probe \[m\] (body file coordinates;
    /// `max_von_mises` probes only, zeros otherwise).
    pub fn position(&self, k: usize) -> [f64; 3] {
        self.positions.get(k).copied().unwrap_or([0.0; 3])
    }

    /// The von Mises stress of every node of the probe \[Pa\] (docs/theory.md §13.8), in
    /// node order; for stress-like probes other than strain.
    pub fn von_mises_all(&self, system: &System, q: &[f64], v: &[f64]) -> Vec<f64> {
        let mut vm = vec![f64::NAN; self.nodes.len()];
        let mut scratch = StressScratch::default();
        self.for_each_voigt(system, q, v, &mut scratch, |k, s| vm[k] = von_mises(s));
        vm
    }

    /// The six Voigt stress components of every node \[Pa\] (`xx yy zz yz xz xy`, body axes),
    /// 6 values per node in node order (strains for a strain probe).
    pub fn voigt_all(&self, system: &System, q: &[f64], v: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; 6 * self.nodes.len()];
        let mut scratch = StressScratch::default();
        self.for_each_voigt(system, q, v, &mut scratch, |k, s| {
            out[6 * k..6 * k + 6].copy_from_slice(s)
        });
        out
    }

    /// The `max_von_mises` row `value node x y z` of the per-node von Mises stresses `vm`:
    /// the largest (the first node of a tie), its mesh node and that node's mesh position.
    pub fn max_row(&self, vm: &[f64]) -> Vec<f64> {
        let mut peak = Peak::default();
        vm.iter().enumerate().for_each(|(k, &x)| peak.observe(k, x));
        let mut row = vec![0.0; MAX_COLUMNS.len()];
        self.write_max_row(&peak, &mut row);
        row
    }

    /// The values at the system state (q, q̇), aligned with [`StressProbe::columns`]; NaN if
    /// the body cannot give its node displacements (checked when planned).
    pub fn evaluate(&self, system: &System, q: &[f64], v: &[f64]) -> Vec<f64> {
        let mut row = vec![0.0; self.width()];
        self.evaluate_into(system, q, v, &mut row);
        row
    }

    /// Number of columns of a row ([`StressProbe::columns`]).
    pub fn width(&self) -> usize {
        let per_node = match self.quantity {
            Quantity::MaxVonMises => return MAX_COLUMNS.len(),
            Quantity::VonMises => 1,
            Quantity::PrincipalStress => 3,
            _ => 6,
        };
        per_node * self.nodes.len()
    }

    /// [`StressProbe::evaluate`] into `row` (length [`StressProbe::width`]) in one pass over
    /// the nodes (docs/theory.md §13.12).
    pub fn evaluate_into(&self, system: &System, q: &[f64], v: &[f64], row: &mut [f64]) {
        let mut scratch = StressScratch::default();
        self.evaluate_peak_into(system, q, v, &mut scratch, |_, _| {}, row);
    }

    /// [`StressProbe::evaluate_into`] with reused buffers `scratch` (no allocation per call,
    /// for any formulation) that also hands every node's squared von Mises stress to
    /// `book(k, σ_vM²)` \[Pa²\] in the same pass ([`von_mises_squared`]; `max_von_mises`
    /// probes; for other quantities `book` is not called).
    pub fn evaluate_peak_into(
        &self,
        system: &System,
        q: &[f64],
        v: &[f64],
        scratch: &mut StressScratch,
        mut book: impl FnMut(usize, f64),
        row: &mut [f64],
    ) {
        assert_eq!(
            row.len(),
            self.width(),
            "StressProbe: row of the wrong width"
        );
        let done = match self.quantity {
            Quantity::MaxVonMises => {
                let mut peak = Peak::default();
                let done = self.for_each_voigt(system, q, v, scratch, |k, s| {
                    let squared = von_mises_squared(s);
                    book(k, squared);
                    peak.observe_squared(k, squared);
                });
                self.write_max_row(&peak, row);
                done
            }
            Quantity::VonMises => {
                self.for_each_voigt(system, q, v, scratch, |k, s| row[k] = von_mises(s))
            }
            Quantity::PrincipalStress => self.for_each_voigt(system, q, v, scratch, |k, s| {
                row[3 * k..3 * k + 3].copy_from_slice(&principal_stresses(s))
            }),
            _ => self.for_each_voigt(system, q, v, scratch, |k, s| {
                row[6 * k..6 * k + 6].copy_from_slice(s)
            }),
        };
        if !done {
            row.fill(f64::NAN);
        }
    }

    /// Writes `value node x y z` of the largest von Mises stress `peak` into `row` (NaN if a
    /// node had none or there are no nodes).
    fn write_max_row(&self, peak: &Peak, row: &mut [f64]) {
        match peak.best() {
            Some((k, value)) => {
                let [x, y, z] = self.position(k);
                row.copy_from_slice(&[value, self.nodes[k] as f64, x, y, z]);
            }
            None => row.fill(f64::NAN),
        }
    }

    /// Calls `f(k, σ_k)` with the six Voigt components of every node k of the probe in node
    /// order; false (and no calls) if the body cannot give its node displacements.
    fn for_each_voigt(
        &self,
        system: &System,
        q: &[f64],
        v: &[f64],
        scratch: &mut StressScratch,
        f: impl FnMut(usize, &[f64; 6]),
    ) -> bool {
        match &self.recovery {
            Recovery::Modal(rows) => {
                let o = system.offset(self.body);
                let b = &system.bodies()[self.body];
                rows.for_each_node(b.modal_coordinates(&q[o..o + b.n_coordinates()]), f);
                true
            }
            Recovery::Nodal {
                rows,
                single,
                reference,
                patch,
            } => {
                // c̄_f of the patch into the reused buffer: no allocation per row
                let u = &mut scratch.displacements;
                if system
                    .node_local_displacements_into(self.body, q, v, patch, u)
                    .is_err()
                {
                    return false;
                }
                if single.is_empty() {
                    sparse_rows(rows, |_, e| rows.data[e] * u[rows.indices[e]], f);
                } else {
                    // S (u − u_ref): the rows annihilate a translation, and the f32 rounding
                    // then scales with the local differences, not the displacements
                    sparse_rows(
                        rows,
                        |k, e| {
                            let c = rows.indices[e];
                            f64::from(single[e]) * (u[c] - u[3 * reference[k] + c % 3])
                        },
                        f,
                    );
                }
                true
            }
        }
    }

    /// The number of values of the state a batched row of this probe needs (the body's m
    /// modal coordinates), or None if its rows are evaluated one by one (full-order and GCMS
    /// bodies: the sparse rows of S or E on the patch's displacements, docs/theory.md §13.14).
    pub fn batch_state(&self) -> Option<usize> {
        match &self.recovery {
            Recovery::Modal(rows) => Some(rows.modes()),
            Recovery::Nodal { .. } => None,
        }
    }

    /// Appends the state a batched row needs at coordinates `q` (the body's m modal
    /// coordinates, [`StressProbe::batch_state`]) to `block`; nothing for a probe evaluated
    /// row by row.
    pub fn push_state(&self, system: &System, q: &[f64], block: &mut Vec<f64>) {
        if let Recovery::Modal(rows) = &self.recovery {
            let o = system.offset(self.body);
            let b = &system.bodies()[self.body];
            let zeta = b.modal_coordinates(&q[o..o + b.n_coordinates()]);
            block.extend_from_slice(&zeta[..rows.modes()]);
        }
    }

    /// The rows of a batch of `count` recorded rows from their states `block` (m × count,
    /// column r the state [`StressProbe::push_state`] appended for row r) into `out` (`count`
    /// rows of [`StressProbe::width`], row-major, e.g. the recorder's rows of the batch), as
    /// one matrix–matrix product (docs/theory.md §13.14): `stress` and `strain` values are
    /// multiplied straight into `out`, von Mises and principal values are formed from each
    /// panel's product while it is in cache (docs/theory.md §13.18). `peaks` (`max_von_mises`
    /// probes; ignored for other quantities), with `times[r]` the time of row r \[s\], books
    /// every node's von Mises stress of every row, per node in row order. With
    /// `stress_threads` above 1 each thread hands out its own nodes' values (roots, row
    /// parts, node peaks, its part of each row's maximum; docs/theory.md §13.24). Equal to
    /// [`StressProbe::evaluate_peak_into`] row by row to round-off, and to one thread bit for
    /// bit.
    ///
    /// # Panics
    /// If the probe is evaluated row by row ([`StressProbe::batch_state`] None) or the
    /// lengths do not match (a programming error of the caller).
    pub fn evaluate_block(
        &self,
        block: &[f64],
        count: usize,
        scratch: &mut StressScratch,
        peaks: Option<(&mut NodePeaks, &[f64])>,
        out: &mut [f64],
    ) {
        let Recovery::Modal(rows) = &self.recovery else {
            panic!("StressProbe::evaluate_block: a probe evaluated row by row");
        };
        let w = self.width();
        assert_eq!(out.len(), count * w, "StressProbe: rows of the wrong width");
        let (block_scratch, row_peaks) = (&mut scratch.block, &mut scratch.peaks);
        match self.quantity {
            Quantity::MaxVonMises => {
                let ranges = rows.group_nodes();
                row_peaks.resize_with(ranges.len(), Vec::new);
                for p in row_peaks.iter_mut() {
                    p.clear();
                    p.resize(count, Peak::default());
                }
                let (nodes, times) = match peaks {
                    Some((n, t)) => (Some(n.split(&ranges)), t),
                    None => (None, &[][..]),
                };
                let mut nodes = nodes.map(|v| v.into_iter().map(Some).collect::<Vec<_>>());
                let mut sinks: Vec<_> = row_peaks
                    .iter_mut()
                    .enumerate()
                    .map(|(g, p)| (p, nodes.as_mut().and_then(|n| n[g].take())))
                    .collect();
                rows.squared_von_mises_by_group(
                    block,
                    count,
                    block_scratch,
                    &mut sinks,
                    |(peak, node), r, first, squared| {
                        let peak = &mut peak[r];
                        for (i, &x) in squared.iter().enumerate() {
                            if let Some(node) = node {
                                node.observe_squared(first + i, times[r], x);
                            }
                            peak.observe_squared(first + i, x);
                        }
                    },
                );
                drop(sinks);
                for (r, row) in out.chunks_exact_mut(w).enumerate() {
                    // the groups' maxima in group order: a tie keeps the lower group's node
                    let mut peak = row_peaks[0][r].clone();
                    row_peaks[1..].iter().for_each(|g| peak.merge(&g[r]));
                    self.write_max_row(&peak, row);
                }
            }
            Quantity::VonMises => {
                let ranges = rows.group_nodes();
                // each group's part of every row: disjoint slices of `out`
                let mut sinks: Vec<Vec<&mut [f64]>> = (0..ranges.len())
                    .map(|_| Vec::with_capacity(count))
                    .collect();
                for row in out.chunks_exact_mut(w) {
                    let mut rest = row;
                    for (sink, &(first, end)) in sinks.iter_mut().zip(&ranges) {
                        let (mine, more) = std::mem::take(&mut rest).split_at_mut(end - first);
                        sink.push(mine);
                        rest = more;
                    }
                }
                let starts: Vec<usize> = ranges.iter().map(|g| g.0).collect();
                let mut sinks: Vec<_> = sinks.into_iter().zip(starts).collect();
                rows.squared_von_mises_by_group(
                    block,
                    count,
                    block_scratch,
                    &mut sinks,
                    |(parts, start), r, first, squared| {
                        let row = &mut parts[r][first - *start..][..squared.len()];
                        row.iter_mut()
                            .zip(squared)
                            .for_each(|(o, &x)| *o = x.sqrt());
                    },
                );
            }
            Quantity::PrincipalStress => {
                rows.for_each_in_block(block, count, block_scratch, |r, k, s| {
                    out[r * w + 3 * k..r * w + 3 * k + 3].copy_from_slice(&principal_stresses(s))
                })
            }
            _ => rows.write_block(block, count, block_scratch, out),
        }
    }

    /// Bytes of recovery data one evaluation reads (the packed rows of a modal probe, the
    /// values and column indices of the sparse rows otherwise).
    pub fn bytes_per_evaluation(&self) -> usize {
        match &self.recovery {
            Recovery::Modal(rows) => rows.bytes(),
            Recovery::Nodal { rows, single, .. } if !single.is_empty() => {
                std::mem::size_of_val(single.as_slice())
                    + std::mem::size_of_val(rows.indices.as_slice())
            }
            Recovery::Nodal { rows, .. } => {
                std::mem::size_of_val(rows.data.as_slice())
                    + std::mem::size_of_val(rows.indices.as_slice())
            }
        }
    }
}

/// Calls `f(k, σ_k)` for the nodes k of the sparse rows `rows` (6 per node), component c the
/// sum of `term(k, e)` over the entries e of row 6k + c (the value of entry e times the
/// displacement of its column).
#[inline(always)]
fn sparse_rows(
    rows: &Csr,
    term: impl Fn(usize, usize) -> f64,
    mut f: impl FnMut(usize, &[f64; 6]),
) {
    let mut s = [0.0; 6];
    for k in 0..rows.nrows / 6 {
        for (c, sc) in s.iter_mut().enumerate() {
            let r = 6 * k + c;
            *sc = (rows.indptr[r]..rows.indptr[r + 1])
                .map(|e| term(k, e))
                .sum();
        }
        f(k, &s);
    }
}

/// Per node of the sparse `rows` (6 rows per node, columns `3p + d`) the patch node p of its
/// first entry: the reference whose displacement the single-precision path subtracts (0 for
/// a node without entries, which then sums nothing).
fn reference_nodes(rows: &Csr) -> Vec<usize> {
    (0..rows.nrows / 6)
        .map(|k| {
            (6 * k..6 * k + 6)
                .find(|&r| rows.indptr[r + 1] > rows.indptr[r])
                .map_or(0, |r| rows.indices[rows.indptr[r]] / 3)
        })
        .collect()
}

/// The values of the sparse `rows` rounded to f32; an error names the first finite value
/// beyond f32's range (as [`OutOfSingleRange`], node = the row's node, mode = the column).
fn single_values(rows: &Csr) -> Result<Vec<f32>, OutOfSingleRange> {
    let mut out = Vec::with_capacity(rows.data.len());
    for r in 0..rows.nrows {
        for e in rows.indptr[r]..rows.indptr[r + 1] {
            let x = rows.data[e];
            let s = x as f32;
            if s.is_infinite() && x.is_finite() {
                return Err(OutOfSingleRange {
                    node: r / 6,
                    mode: rows.indices[e],
                    component: r % 6,
                    value: x,
                });
            }
            out.push(s);
        }
    }
    Ok(out)
}

/// The error of a recovery row value `e` that f32 cannot hold, for output `output` of body
/// `name` (file `file`, the output's mesh nodes `nodes`).
fn beyond_single_message(
    output: &str,
    file: &Path,
    name: &str,
    nodes: &[usize],
    e: OutOfSingleRange,
) -> String {
    format!(
        "output '{output}': {} holds {:e} in the {} row of node #{}, beyond single precision's \
         range (±3.4e38), so body '{name}' cannot keep its recovery rows in f32: use \
         stress_precision = \"double\"",
        file.display(),
        e.value,
        VOIGT[e.component],
        nodes[e.node]
    )
}

/// Voigt component names in row order, for the messages.
const VOIGT: [&str; 6] = ["xx", "yy", "zz", "yz", "xz", "xy"];

/// The largest von Mises stress seen in a pass over the nodes: the first node of a tie; a
/// NaN anywhere makes it none.
#[derive(Debug, Clone, Default)]
struct Peak {
    best: Option<(usize, f64)>,
    /// The largest squared von Mises stress observed \[Pa²\] ([`Peak::observe_squared`]).
    squared: f64,
    nan: bool,
}

impl Peak {
    fn observe(&mut self, k: usize, x: f64) {
        if x.is_nan() {
            self.nan = true;
        } else if self.best.is_none_or(|(_, b)| x > b) {
            self.best = Some((k, x));
        }
    }

    /// [`Peak::observe`] of node k's von Mises stress √x from its square x \[Pa²\], the root
    /// taken only when x exceeds every square before it (the same peak and node as
    /// observing √x: the root is monotone, and a larger square of an equal root keeps the
    /// earlier node).
    #[inline]
    fn observe_squared(&mut self, k: usize, x: f64) {
        if x.is_nan() {
            self.nan = true;
        } else if self.best.is_none() || x > self.squared {
            self.squared = x;
            self.observe(k, x.sqrt());
        }
    }

    /// The peak of observing this pass's nodes and then `later`'s (a pass over nodes that
    /// all come after this pass's): the larger root wins, an equal root keeps this node;
    /// a NaN in either makes it none.
    fn merge(&mut self, later: &Peak) {
        self.nan |= later.nan;
        if let Some((k, x)) = later.best {
            if self.best.is_none_or(|(_, b)| x > b) {
                self.best = Some((k, x));
            }
            self.squared = self.squared.max(later.squared);
        }
    }

    fn best(&self) -> Option<(usize, f64)> {
        if self.nan {
            None
        } else {
            self.best
        }
    }
}

/// Columns of a `max_von_mises` output: the value \[Pa\], the mesh node, its mesh position
/// \[m\].
pub const MAX_COLUMNS: [&str; 5] = ["value", "node", "x", "y", "z"];

/// Mode rows Ψ of the nodes `patch` for the first `m` modes (3·patch × m, row-major): one read
/// of the leading columns when the patch is a good part of the `mesh_nodes` nodes, else node
/// by node.
fn patch_mode_rows(
    reader: &BodyReader,
    patch: &[usize],
    mesh_nodes: usize,
    m: usize,
) -> Result<Vec<f64>, flexbody_io::body::BodyError> {
    if 4 * patch.len() > mesh_nodes {
        let basis = reader.leading_modes(m)?;
        let row = 3 * m;
        return Ok(patch
            .iter()
            .flat_map(|&i| &basis.basis[i * row..(i + 1) * row])
            .copied()
            .collect());
    }
    let nodes: Vec<u32> = patch.iter().map(|&i| i as u32).collect();
    reader.mode_rows(&nodes, m)
}

/// The dense product of sparse `rows` (columns `3p + d`, rows `6k + c`) with the row-major
/// block `psi` (rows `3p + d`, `m` columns), packed node by node.
fn sparse_times_rows(rows: &Csr, psi: &[f64], m: usize) -> ModalRows {
    let mut out = vec![0.0; rows.nrows * m];
    for r in 0..rows.nrows {
        for k in rows.indptr[r]..rows.indptr[r + 1] {
            let (c, a) = (rows.indices[k], rows.data[k]);
            for j in 0..m {
                out[r * m + j] += a * psi[c * m + j];
            }
        }
    }
    ModalRows::from_fn(rows.nrows / 6, m, |k, j, c| out[(6 * k + c) * m + j])
}

/// Renumbers the columns of `rows` (global DOFs 3j + d) to the nodes they touch: returns the
/// rows with columns `3p + d` and the sorted node list (p ↦ node).
fn renumber(mut rows: Csr) -> (Csr, Vec<usize>) {
    let mut local: BTreeMap<usize, usize> = rows.indices.iter().map(|&c| (c / 3, 0)).collect();
    for (p, slot) in local.values_mut().enumerate() {
        *slot = p;
    }
    for c in rows.indices.iter_mut() {
        *c = 3 * local[&(*c / 3)] + *c % 3;
    }
    rows.ncols = 3 * local.len();
    (rows, local.into_keys().collect())
}

/// The symmetric stress tensor of Voigt components `xx yy zz yz xz xy`.
fn tensor(s: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(s[0], s[5], s[4], s[5], s[1], s[3], s[4], s[3], s[2])
}

/// Von Mises equivalent stress of Voigt stress `xx yy zz yz xz xy` \[Pa\] (docs/theory.md §13.8):
/// √(½[(σxx−σyy)² + (σyy−σzz)² + (σzz−σxx)²] + 3(σyz² + σxz² + σxy²)), the root of
/// [`von_mises_squared`].
pub fn von_mises(s: &[f64; 6]) -> f64 {
    von_mises_squared(s).sqrt()
}

/// The square of [`von_mises`] \[Pa²\]: ½[(σxx−σyy)² + (σyy−σzz)² + (σzz−σxx)²] + 3(σyz² +
/// σxz² + σxy²) (docs/theory.md §13.18); its root is [`von_mises`] bit for bit.
#[inline(always)]
pub fn von_mises_squared(s: &[f64; 6]) -> f64 {
    let d = (s[0] - s[1]).powi(2) + (s[1] - s[2]).powi(2) + (s[2] - s[0]).powi(2);
    0.5 * d + 3.0 * (s[3] * s[3] + s[4] * s[4] + s[5] * s[5])
}

/// Principal stresses of Voigt stress `xx yy zz yz xz xy`, descending σ₁ ≥ σ₂ ≥ σ₃ \[Pa\]
/// (eigenvalues of the symmetric tensor; docs/theory.md §13.8).
pub fn principal_stresses(s: &[f64; 6]) -> [f64; 3] {
    let e = SymmetricEigen::new(tensor(s)).eigenvalues;
    let mut p = [e[0], e[1], e[2]];
    p.sort_by(|a, b| b.total_cmp(a));
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn von_mises_of_uniaxial_and_pure_shear() {
        assert!((von_mises(&[7.0, 0.0, 0.0, 0.0, 0.0, 0.0]) - 7.0).abs() < 1e-12);
        // pure shear τ: √3 τ
        let vm = von_mises(&[0.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
        assert!((vm - 2.0 * 3f64.sqrt()).abs() < 1e-12);
        // hydrostatic: 0
        assert!(von_mises(&[5.0, 5.0, 5.0, 0.0, 0.0, 0.0]).abs() < 1e-12);
    }

    #[test]
    fn principal_stresses_are_invariant_and_descending() {
        // a diagonal tensor rotated by R: the principal values are the diagonal, sorted
        let d = Matrix3::from_diagonal(&nalgebra::Vector3::new(-3.0, 10.0, 2.0));
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let t = r * d * r.transpose();
        let s = [
            t[(0, 0)],
            t[(1, 1)],
            t[(2, 2)],
            t[(1, 2)],
            t[(0, 2)],
            t[(0, 1)],
        ];
        let p = principal_stresses(&s);
        for (got, want) in p.iter().zip([10.0, 2.0, -3.0]) {
            assert!((got - want).abs() < 1e-12, "{p:?}");
        }
        // von Mises from the principal values equals von Mises from the components
        let vm_p = von_mises(&[p[0], p[1], p[2], 0.0, 0.0, 0.0]);
        assert!((vm_p - von_mises(&s)).abs() < 1e-10 * vm_p);
    }

    /// Observing squares gives the peak and node of observing their roots: ties of the root
    /// keep the first node even where the squares differ, NaN makes it none.
    #[test]
    fn peaks_of_squares_equal_peaks_of_roots() {
        // two neighbouring squares a < b with the same correctly rounded root
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        let mut a = 2.0f64;
        while a.sqrt() != up(a).sqrt() {
            a = up(a);
        }
        let b = up(a);
        assert!(a < b && a.sqrt() == b.sqrt());
        let cases: [&[f64]; 5] = [
            &[1.0, 4.0, 9.0, 4.0],
            &[a, b, 1.0],
            &[0.0, 0.0],
            &[3.0, f64::NAN, 5.0],
            &[],
        ];
        for squares in cases {
            let (mut roots, mut sq) = (Peak::default(), Peak::default());
            for (k, &x) in squares.iter().enumerate() {
                roots.observe(k, x.sqrt());
                sq.observe_squared(k, x);
            }
            let bits = |p: &Peak| p.best().map(|(k, x)| (k, x.to_bits()));
            assert_eq!(bits(&sq), bits(&roots), "{squares:?}");
        }
        // [a, b]: node 0 keeps the peak, as with the roots
        let mut p = Peak::default();
        p.observe_squared(0, a);
        p.observe_squared(1, b);
        assert_eq!(p.best().map(|(k, _)| k), Some(0));
    }

    /// Two passes over consecutive nodes merged (the groups of panels of two threads, in
    /// group order) give the peak and node of one pass over all of them, at every split,
    /// ties of equal roots (equal squares and neighbouring squares of one root) and NaNs
    /// included: an equal root keeps the earlier group's node (docs/theory.md §13.24).
    #[test]
    fn merged_peaks_of_two_groups_equal_one_pass() {
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        let mut a = 2.0f64;
        while a.sqrt() != up(a).sqrt() {
            a = up(a);
        }
        let b = up(a);
        let cases: [&[f64]; 7] = [
            &[1.0, 4.0, 9.0, 4.0, 9.0],
            &[a, b, 1.0, b, a],
            &[b, a, a, b],
            &[0.0, 0.0, 0.0],
            &[3.0, f64::NAN, 5.0],
            &[7.0, 2.0, 7.0, f64::NAN],
            &[],
        ];
        let bits = |p: &Peak| p.best().map(|(k, x)| (k, x.to_bits()));
        for squares in cases {
            let mut whole = Peak::default();
            for (k, &x) in squares.iter().enumerate() {
                whole.observe_squared(k, x);
            }
            for split in 0..=squares.len() {
                let (mut first, mut second) = (Peak::default(), Peak::default());
                for (k, &x) in squares.iter().enumerate() {
                    if k < split {
                        first.observe_squared(k, x);
                    } else {
                        second.observe_squared(k, x);
                    }
                }
                first.merge(&second);
                assert_eq!(bits(&first), bits(&whole), "{squares:?} split at {split}");
            }
        }
    }

    #[test]
    fn a_value_beyond_single_range_is_refused_naming_node_and_component() {
        let rows = ModalRows::from_fn(2, 1, |k, _, c| if (k, c) == (1, 3) { -5e38 } else { 1.0 });
        let e = rows.in_precision(RowPrecision::Single).unwrap_err();
        let msg = beyond_single_message("s", Path::new("arm.h5"), "arm", &[7, 42], e);
        assert_eq!(
            msg,
            "output 's': arm.h5 holds -5e38 in the yz row of node #42, beyond single \
             precision's range (±3.4e38), so body 'arm' cannot keep its recovery rows in f32: \
             use stress_precision = \"double\""
        );
        let csr = Csr {
            nrows: 6,
            ncols: 6,
            indptr: vec![0, 1, 1, 1, 1, 2, 2],
            indices: vec![1, 4],
            data: vec![2.0, 1e300],
        };
        let e = single_values(&csr).unwrap_err();
        assert_eq!((e.node, e.component, e.value), (0, 4, 1e300));
        assert_eq!(reference_nodes(&csr), vec![0]);
    }

    #[test]
    fn renumbering_keeps_the_values_and_lists_the_touched_nodes() {
        let rows = Csr {
            nrows: 2,
            ncols: 30,
            indptr: vec![0, 2, 3],
            indices: vec![4, 27, 13],
            data: vec![1.0, 2.0, 3.0],
        };
        let (r, patch) = renumber(rows);
        assert_eq!(patch, vec![1, 4, 9]);
        assert_eq!(r.indices, vec![1, 6, 4]);
        assert_eq!(r.ncols, 9);
    }
}
