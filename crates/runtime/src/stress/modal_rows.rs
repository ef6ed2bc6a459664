//! The stress-mode rows of a probe's nodes as one column-major 6k × m block Σ_N, and its
//! product with a block of modal coordinates, one column per recorded row
//! (docs/theory.md §13.5, §13.12, §13.14, §13.18).
//!
//! Column j of Σ_N is mode j; its rows come in panels of [`PANEL_NODES`] nodes, in one of two
//! [`Layout`]s: node by node (row 6i + c = component c, xx yy zz yz xz xy, of node i: the
//! order of a `stress` or `strain` row, so the product goes straight into the recorder) or,
//! inside each panel, component by component (the six components of the panel's nodes as six
//! runs, so von Mises of a panel is one vectorised pass). A block of b recorded rows is
//! Σ_N Z with Z the m × b modal coordinates (column r = ζ of row r), formed by faer's
//! matrix–matrix product panel by panel, so that the rows are read once per block instead of
//! once per row and each panel's product stays in L2 while it is handed out.

use faer::prelude::ReborrowMut;
use faer::traits::ComplexField;
use faer::{Accum, MatMut, MatRef, Par};

use super::panel_kernel::{self, NodePanel, PanelShape};
use super::panel_kernel_f64;
use super::workers::Workers;

/// Precision in which the rows are kept (docs/theory.md §13.12, §13.14).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowPrecision {
    /// The f64 values of the body file; the products in f64.
    Double,
    /// Each value rounded to the nearest f32 (half the bytes), the modal coordinates rounded
    /// to f32 and the products summed in f32 (twice the SIMD width of f64).
    Single,
}

/// Order of the rows of [`ModalRows`] inside each panel of [`PANEL_NODES`] nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Layout {
    /// Node by node: row 6i + c of the panel is component c of its node i (the column order
    /// of `stress` and `strain` rows).
    NodeMajor,
    /// Component by component: row c·n + i of a panel of n nodes is component c of its node i
    /// (von Mises and principal values, computed from six runs).
    ComponentPanels,
}

/// The stored values of [`ModalRows`].
#[derive(Debug, Clone, PartialEq)]
enum Values {
    Double(Vec<f64>),
    Single(Vec<f32>),
}

/// A row value that cannot be kept in single precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OutOfSingleRange {
    /// The k-th node of the rows.
    pub(crate) node: usize,
    /// Mode j.
    pub(crate) mode: usize,
    /// Voigt component c (xx yy zz yz xz xy).
    pub(crate) component: usize,
    /// The value \[Pa, or 1 for strains, per unit modal coordinate\].
    pub(crate) value: f64,
}

/// `zeta` rounded to f32 into `buffer`.
fn rounded<'a>(buffer: &'a mut Vec<f32>, zeta: &[f64]) -> &'a [f32] {
    buffer.clear();
    buffer.extend(zeta.iter().map(|&x| x as f32));
    buffer
}

/// First node and node count of panel `p` of the rows of `nodes` nodes.
fn panel_of(p: usize, nodes: usize) -> (usize, usize) {
    let first = p * PANEL_NODES;
    (first, PANEL_NODES.min(nodes - first))
}

/// Row, inside a panel of `count` nodes in `layout`, of component c of its node i.
#[inline(always)]
fn position(layout: Layout, count: usize, i: usize, c: usize) -> usize {
    match layout {
        Layout::NodeMajor => 6 * i + c,
        Layout::ComponentPanels => c * count + i,
    }
}

/// A stored row value: f64, or f32 (widened exactly to f64 when handed out).
trait Entry: ComplexField + Copy + Default + Into<f64> + Send + Sync {
    const ONE: Self;

    /// The panel product C = A Z (`a` from the panel's first row, column stride `shape.lda`;
    /// `z` m × b and `c` h × b column-major).
    fn panel_product(shape: PanelShape, a: &[Self], z: &[Self], c: &mut [Self]) {
        faer_panel_product(shape, a, z, c);
    }
}

/// [`Entry::panel_product`] by faer's matrix–matrix product on one thread.
fn faer_panel_product<T: Entry>(shape: PanelShape, a: &[T], z: &[T], c: &mut [T]) {
    let PanelShape {
        rows,
        inner,
        columns,
        lda,
    } = shape;
    let a = MatRef::from_column_major_slice_with_stride(a, rows, inner, lda);
    faer::linalg::matmul::matmul(
        MatMut::from_column_major_slice_mut(&mut c[..rows * columns], rows, columns),
        Accum::Replace,
        a,
        MatRef::from_column_major_slice(&z[..inner * columns], inner, columns),
        T::ONE,
        Par::Seq,
    );
}

impl Entry for f64 {
    const ONE: f64 = 1.0;
}

impl Entry for f32 {
    const ONE: f32 = 1.0;

    /// The register-tiled AVX2 + FMA kernel when the CPU has it (docs/theory.md §13.20),
    /// faer's product otherwise; both within the bound of docs/theory.md §13.14.
    fn panel_product(shape: PanelShape, a: &[f32], z: &[f32], c: &mut [f32]) {
        if crate::kernels::has_avx2_fma() {
            panel_kernel::panel_product(shape, a, z, c);
        } else {
            faer_panel_product(shape, a, z, c);
        }
    }
}

/// The f64 register tile of docs/theory.md §13.24 into a contiguous panel `c` where the CPU
/// has AVX2 + FMA, faer's product otherwise (the bench's floor table,
/// `super::double_panel_product`; the runtime's double `stress` rows keep faer's product,
/// which executes fewer instructions, BENCHMARKS.md issue 22).
pub(crate) fn double_panel_product(shape: PanelShape, a: &[f64], z: &[f64], c: &mut [f64]) {
    if crate::kernels::has_avx2_fma() {
        let c = MatMut::from_column_major_slice_mut(
            &mut c[..shape.rows * shape.columns],
            shape.rows,
            shape.columns,
        );
        panel_kernel_f64::panel_product(shape, a, z, c);
    } else {
        faer_panel_product(shape, a, z, c);
    }
}

/// Nodes per panel of the block product: a panel's product for 64 recorded rows is 64 × 6 ×
/// 64 values (196 KB in f64), inside a 512 KiB L2 cache with its 64 × 6 × m rows
/// (BENCHMARKS.md "Stress output cost", the floor table).
pub(crate) const PANEL_NODES: usize = 64;

/// Stress-mode (or strain-mode) rows of the nodes of one output, column-major 6k × m (see the
/// module doc) \[Pa, or 1 for strains, per unit modal coordinate\], in f64 or f32.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ModalRows {
    /// Modal coordinates used, m.
    m: usize,
    /// Number of nodes k.
    nodes: usize,
    /// Order of the rows inside a panel.
    layout: Layout,
    /// 6k × m values, column-major.
    values: Values,
    /// Threads that form a block's panel products (1: this thread alone;
    /// docs/theory.md §13.20).
    threads: usize,
}

/// Buffers the block product reuses from block to block (one per output and run), so that
/// evaluating a block allocates nothing once they have grown.
#[derive(Debug, Clone, Default)]
pub(crate) struct BlockScratch {
    /// A panel's product in f64 (6·[`PANEL_NODES`] × b, column-major).
    product: Vec<f64>,
    /// A panel's product in f32 (single-precision rows).
    product_single: Vec<f32>,
    /// The modal coordinates rounded to f32 (m × b).
    zeta_single: Vec<f32>,
    /// Per group of panels the buffers of its thread.
    groups: Vec<GroupScratch>,
    /// The parked threads of the groups after the first (docs/theory.md §13.24).
    workers: Workers,
}

/// One group's part of a grouped block: its thread's buffers, its sink, its nodes.
struct GroupWork<'a, S> {
    own: &'a mut GroupScratch,
    sink: &'a mut S,
    /// First and end node of the group.
    nodes: (usize, usize),
}

/// The buffers one thread reuses for its group of panels.
#[derive(Debug, Clone, Default)]
struct GroupScratch {
    /// A panel's product in f64 (6·[`PANEL_NODES`] × b).
    product: Vec<f64>,
    /// A panel's product in f32.
    product_single: Vec<f32>,
    /// Squared von Mises stresses of a panel's nodes, column r at r·count \[Pa²\].
    squared: Vec<f64>,
}

impl ModalRows {
    /// Rows of `nodes` nodes for `m` modes from `value(k, j, c)`: component c (xx yy zz yz xz
    /// xy) of mode j at the k-th node.
    pub(crate) fn from_fn(
        nodes: usize,
        m: usize,
        mut value: impl FnMut(usize, usize, usize) -> f64,
    ) -> ModalRows {
        let mut data = vec![0.0; 6 * nodes * m];
        for k in 0..nodes {
            for j in 0..m {
                for c in 0..6 {
                    data[6 * nodes * j + 6 * k + c] = value(k, j, c);
                }
            }
        }
        ModalRows {
            m,
            nodes,
            layout: Layout::NodeMajor,
            values: Values::Double(data),
            threads: 1,
        }
    }

    /// The same rows with a block's panel products formed by `threads` threads (at least 1,
    /// at most one per panel; the values are the same bit for bit, docs/theory.md §13.20).
    pub(crate) fn with_threads(self, threads: usize) -> ModalRows {
        ModalRows {
            threads: threads.max(1),
            ..self
        }
    }

    /// Threads of a block product: the rows' setting, at most one per panel.
    fn block_threads(&self) -> usize {
        self.threads
            .clamp(1, self.nodes.div_ceil(PANEL_NODES).max(1))
    }

    /// The first panel of each of `threads` contiguous groups of panels, and the panel
    /// count at the end (`threads` + 1 values).
    fn group_bounds(&self, threads: usize) -> Vec<usize> {
        let panels = self.nodes.div_ceil(PANEL_NODES);
        (0..=threads).map(|g| g * panels / threads).collect()
    }

    /// The same rows in `layout` (a permutation of the rows inside each panel; the values
    /// and the products are unchanged).
    pub(crate) fn in_layout(self, layout: Layout) -> ModalRows {
        if layout == self.layout {
            return self;
        }
        let rows = 6 * self.nodes;
        // (row in the new layout) ← (row in the old one), for both directions
        let order: Vec<usize> = (0..rows)
            .map(|new| {
                let (first, count) = panel_of(new / (6 * PANEL_NODES), self.nodes);
                let local = new - 6 * first;
                let (i, c) = match layout {
                    Layout::NodeMajor => (local / 6, local % 6),
                    Layout::ComponentPanels => (local % count, local / count),
                };
                6 * first + position(self.layout, count, i, c)
            })
            .collect();
        fn permute<T: Copy>(data: &[T], rows: usize, order: &[usize]) -> Vec<T> {
            data.chunks_exact(rows.max(1))
                .flat_map(|column| order.iter().map(|&o| column[o]))
                .collect()
        }
        let values = match &self.values {
            Values::Double(d) => Values::Double(permute(d, rows, &order)),
            Values::Single(d) => Values::Single(permute(d, rows, &order)),
        };
        ModalRows {
            layout,
            values,
            ..self
        }
    }

    /// Rows of `nodes` nodes for `m` modes from the node-major layout of `/stress/modes`
    /// (`nodes × m × 6` values, mode j's six components of node k at `6m·k + 6j`).
    pub(crate) fn from_node_major(m: usize, nodes: usize, data: &[f64]) -> ModalRows {
        assert_eq!(data.len(), 6 * m * nodes, "ModalRows: nodes × m × 6 values");
        ModalRows::from_fn(nodes, m, |k, j, c| data[6 * m * k + 6 * j + c])
    }

    /// The rows in `precision`: unchanged for double; for single every value rounded to the
    /// nearest f32 (|x̃ − x| ≤ 2⁻²⁴ |x| in f32's normal range, docs/theory.md §13.14). An
    /// error names the first finite value beyond f32's range (|x| > 3.4e38).
    pub(crate) fn in_precision(
        self,
        precision: RowPrecision,
    ) -> Result<ModalRows, OutOfSingleRange> {
        let data = match (precision, self.values) {
            (RowPrecision::Single, Values::Double(data)) => data,
            (_, values) => return Ok(ModalRows { values, ..self }),
        };
        let rows = 6 * self.nodes;
        let mut single = Vec::with_capacity(data.len());
        for (e, &x) in data.iter().enumerate() {
            let s = x as f32;
            if s.is_infinite() && x.is_finite() {
                let r = e % rows;
                return Err(OutOfSingleRange {
                    node: r / 6,
                    mode: e / rows,
                    component: r % 6,
                    value: x,
                });
            }
            single.push(s);
        }
        Ok(ModalRows {
            values: Values::Single(single),
            ..self
        })
    }

    /// The precision the rows are kept in.
    #[cfg(test)]
    fn precision(&self) -> RowPrecision {
        match self.values {
            Values::Double(_) => RowPrecision::Double,
            Values::Single(_) => RowPrecision::Single,
        }
    }

    /// The order of the rows inside a panel.
    #[cfg(test)]
    fn layout(&self) -> Layout {
        self.layout
    }

    /// Number of modal coordinates m a column of the block has.
    pub(crate) fn modes(&self) -> usize {
        self.m
    }

    /// Calls `f(k, σ_k)` for every node k in order with σ_k = Σⱼ σ_kj ζⱼ, `zeta` (at least)
    /// the m modal coordinates: [`ModalRows::for_each_in_block`] of a block of one column.
    pub(crate) fn for_each_node(&self, zeta: &[f64], mut f: impl FnMut(usize, &[f64; 6])) {
        let mut scratch = BlockScratch::default();
        self.for_each_in_block(&zeta[..self.m], 1, &mut scratch, |_, k, s| f(k, s));
    }

    /// Calls `f(r, k, σ)` for the `b` columns r of the block `zeta` (m × b column-major, column
    /// r the modal coordinates of recorded row r) and every node k, σ = Σⱼ σ_kj ζⱼ(r): panel
    /// by panel of [`PANEL_NODES`] nodes, in a panel column by column, in a column node by
    /// node — so per column the nodes come in increasing order, and per node the columns.
    /// Double rows: the product in f64. Single rows: ζ rounded to f32, the product in f32,
    /// each σ widened exactly to f64 (docs/theory.md §13.14).
    pub(crate) fn for_each_in_block(
        &self,
        zeta: &[f64],
        b: usize,
        scratch: &mut BlockScratch,
        mut f: impl FnMut(usize, usize, &[f64; 6]),
    ) {
        assert_eq!(zeta.len(), self.m * b, "ModalRows: an m × b block");
        if self.m == 0 {
            for r in 0..b {
                (0..self.nodes).for_each(|k| f(r, k, &[0.0; 6]));
            }
            return;
        }
        match &self.values {
            Values::Double(data) => {
                self.hand_out(data, zeta, b, &mut scratch.product, &mut f);
            }
            Values::Single(data) => {
                let z = rounded(&mut scratch.zeta_single, zeta);
                self.hand_out(data, z, b, &mut scratch.product_single, &mut f);
            }
        }
    }

    /// The node ranges (first, end) of the groups of panels a block is split into, one per
    /// thread ([`ModalRows::with_threads`], at most one per panel; one group of no nodes
    /// for rows of no nodes).
    pub(crate) fn group_nodes(&self) -> Vec<(usize, usize)> {
        self.group_bounds(self.block_threads())
            .windows(2)
            .map(|g| {
                let end = (g[1] * PANEL_NODES).min(self.nodes);
                ((g[0] * PANEL_NODES).min(end), end)
            })
            .collect()
    }

    /// Calls `f(&mut sinks[g], r, first, σ²_vM)` for the `b` columns r of the block `zeta`
    /// (as [`ModalRows::for_each_in_block`]) and every panel of group g
    /// ([`ModalRows::group_nodes`], `sinks` one per group), `first` the panel's first node
    /// and `σ²_vM` the squared von Mises stresses of its nodes \[Pa²\]
    /// ([`super::von_mises_squared`] of the σ [`ModalRows::for_each_in_block`] hands out, bit
    /// for bit), formed in one pass over the panel's product while it is in cache. Group g's
    /// panels are formed and handed out on its own thread (group 0 on this one, the others
    /// on the parked workers of `scratch`), each in the order of
    /// [`ModalRows::for_each_in_block`] (docs/theory.md §13.24).
    ///
    /// # Panics
    /// If `sinks` does not hold one sink per group or the lengths do not match.
    pub(crate) fn squared_von_mises_by_group<S: Send>(
        &self,
        zeta: &[f64],
        b: usize,
        scratch: &mut BlockScratch,
        sinks: &mut [S],
        f: impl Fn(&mut S, usize, usize, &[f64]) + Sync,
    ) {
        assert_eq!(zeta.len(), self.m * b, "ModalRows: an m × b block");
        let ranges = self.group_nodes();
        assert_eq!(sinks.len(), ranges.len(), "ModalRows: one sink per group");
        let single = match &self.values {
            Values::Single(_) => rounded(&mut scratch.zeta_single, zeta),
            Values::Double(_) => &[],
        };
        scratch
            .groups
            .resize_with(ranges.len(), GroupScratch::default);
        let mut groups: Vec<GroupWork<'_, S>> = scratch
            .groups
            .iter_mut()
            .zip(sinks.iter_mut())
            .zip(ranges)
            .map(|((own, sink), nodes)| GroupWork { own, sink, nodes })
            .collect();
        let work = |_: usize, g: &mut GroupWork<'_, S>| {
            let (start, end) = g.nodes;
            for first in (start..end).step_by(PANEL_NODES) {
                let count = PANEL_NODES.min(end - first);
                let squared = self.panel_squared(first, count, zeta, single, b, g.own);
                for (r, column) in squared.chunks_exact(count).enumerate() {
                    f(g.sink, r, first, column);
                }
            }
        };
        scratch.workers.run(&mut groups, &work);
    }

    /// The squared von Mises stresses of the panel of `count` nodes from node `first` for the
    /// `b` columns of the block (`zeta` in f64, `single` its f32 rounding for single rows),
    /// column r at r·count of the returned values: fused on the register tile where the CPU
    /// has AVX2 + FMA and the rows are component-major (docs/theory.md §13.22, §13.24), else
    /// from the panel's product in `own`.
    fn panel_squared<'a>(
        &self,
        first: usize,
        count: usize,
        zeta: &[f64],
        single: &[f32],
        b: usize,
        own: &'a mut GroupScratch,
    ) -> &'a [f64] {
        // grown once, never zero-filled again: the kernels replace every value
        if own.squared.len() < count * b {
            own.squared.resize(count * b, 0.0);
        }
        let squared = &mut own.squared[..count * b];
        if self.m == 0 || count == 0 {
            squared.fill(0.0);
            return squared;
        }
        let fused = self.layout == Layout::ComponentPanels && crate::kernels::has_avx2_fma();
        let (rows, m) = (6 * self.nodes, self.m);
        let panel = NodePanel {
            nodes: count,
            inner: m,
            columns: b,
            lda: rows,
        };
        match &self.values {
            Values::Double(data) if fused => {
                panel_kernel_f64::panel_von_mises_squared(panel, &data[6 * first..], zeta, squared)
            }
            Values::Single(data) if fused => {
                panel_kernel::panel_von_mises_squared(panel, &data[6 * first..], single, squared)
            }
            Values::Double(data) => {
                self.squared_of_product((first, count), data, zeta, b, &mut own.product, squared)
            }
            Values::Single(data) => {
                let product = &mut own.product_single;
                self.squared_of_product((first, count), data, single, b, product, squared)
            }
        }
        squared
    }

    /// The squared von Mises stresses of a panel (as [`ModalRows::panel_squared`]) from its
    /// product C = A Z formed into `product` (the path without the fused kernels), `span`
    /// the panel's first node and node count.
    fn squared_of_product<T: Entry>(
        &self,
        (first, count): (usize, usize),
        data: &[T],
        zeta: &[T],
        b: usize,
        product: &mut Vec<T>,
        squared: &mut [f64],
    ) {
        let shape = PanelShape {
            rows: 6 * count,
            inner: self.m,
            columns: b,
            lda: 6 * self.nodes,
        };
        product.resize(6 * count * b, T::default());
        T::panel_product(shape, &data[6 * first..], zeta, product);
        let layout = self.layout;
        for (column, out) in product
            .chunks_exact(6 * count)
            .zip(squared.chunks_exact_mut(count))
        {
            for (i, o) in out.iter_mut().enumerate() {
                let s = std::array::from_fn(|c| column[position(layout, count, i, c)].into());
                *o = super::von_mises_squared(&s);
            }
        }
    }

    /// Calls `f(r, first, σ²_vM)` for the `b` columns r of the block `zeta` and every panel
    /// in the order of [`ModalRows::for_each_in_block`] on this thread: the values of
    /// [`ModalRows::squared_von_mises_by_group`], each group's kept until handed out.
    #[cfg(test)]
    fn squared_von_mises_in_block(
        &self,
        zeta: &[f64],
        b: usize,
        scratch: &mut BlockScratch,
        mut f: impl FnMut(usize, usize, &[f64]),
    ) {
        let ranges = self.group_nodes();
        let mut kept: Vec<Vec<(usize, usize, Vec<f64>)>> = vec![Vec::new(); ranges.len()];
        self.squared_von_mises_by_group(zeta, b, scratch, &mut kept, |k, r, first, sq| {
            k.push((r, first, sq.to_vec()))
        });
        for (r, first, sq) in kept.iter().flatten() {
            f(*r, *first, sq);
        }
    }

    /// The block product Σ_N Z of the `b` columns of `zeta` (as
    /// [`ModalRows::for_each_in_block`]) written into `out`, `b` rows of 6k values (row r's
    /// values of node i at `6k·r + 6i + c`, the order of a `stress` or `strain` row): double
    /// rows are multiplied straight into `out`, panel by panel, with no copy; single rows are
    /// multiplied in f32 on the register tile and each sum widened exactly into `out` (on a
    /// CPU without AVX2 + FMA: into an f32 panel, then widened; docs/theory.md §13.22). The
    /// values equal those [`ModalRows::for_each_in_block`] hands out, bit for bit.
    ///
    /// # Panics
    /// If the rows are not node-major ([`Layout::NodeMajor`]) or the lengths do not match (a
    /// programming error of the caller).
    pub(crate) fn write_block(
        &self,
        zeta: &[f64],
        b: usize,
        scratch: &mut BlockScratch,
        out: &mut [f64],
    ) {
        assert_eq!(self.layout, Layout::NodeMajor, "ModalRows: node-major rows");
        let rows = 6 * self.nodes;
        assert_eq!(zeta.len(), self.m * b, "ModalRows: an m × b block");
        assert_eq!(out.len(), rows * b, "ModalRows: b rows of 6k values");
        if self.m == 0 {
            out.fill(0.0);
            return;
        }
        let data = match &self.values {
            Values::Double(data) => data,
            Values::Single(data) if crate::kernels::has_avx2_fma() => {
                let z = rounded(&mut scratch.zeta_single, zeta);
                let (rows, m) = (6 * self.nodes, self.m);
                let panel = move |first: usize, dst: MatMut<'_, f64>| {
                    let shape = PanelShape {
                        rows: dst.nrows(),
                        inner: m,
                        columns: b,
                        lda: rows,
                    };
                    panel_kernel::panel_product_widened(shape, &data[6 * first..], z, dst);
                };
                self.write_groups(out, b, &mut scratch.workers, panel);
                return;
            }
            Values::Single(data) => {
                let z = rounded(&mut scratch.zeta_single, zeta);
                let product = &mut scratch.product_single;
                self.panels(data, z, b, product, |first, _, column, r| {
                    let row = &mut out[r * rows + 6 * first..][..column.len()];
                    row.iter_mut()
                        .zip(column)
                        .for_each(|(o, &x)| *o = f64::from(x));
                });
                return;
            }
        };
        let a = MatRef::from_column_major_slice(data, rows, self.m);
        let z = MatRef::from_column_major_slice(zeta, self.m, b);
        let panel = move |first: usize, dst: MatMut<'_, f64>| {
            let panel = a.subrows(6 * first, dst.nrows());
            faer::linalg::matmul::matmul(dst, Accum::Replace, panel, z, 1.0, Par::Seq);
        };
        self.write_groups(out, b, &mut scratch.workers, panel);
    }

    /// The panels of `out` (b rows of 6k values, a 6k × b matrix of column stride 6k), each
    /// formed by `panel(first, dst)` into its rows 6·first … of every recorded row, `dst`
    /// that 6·count × b block: one group of panels per thread, each group owning its rows
    /// (disjoint blocks of the same matrix; docs/theory.md §13.20), the groups after the
    /// first on the parked `workers` (docs/theory.md §13.24).
    fn write_groups(
        &self,
        out: &mut [f64],
        b: usize,
        workers: &mut Workers,
        panel: impl Fn(usize, MatMut<'_, f64>) + Sync,
    ) {
        let rows = 6 * self.nodes;
        let mut rest = MatMut::from_column_major_slice_mut(out, rows, b);
        let bounds = self.group_bounds(self.block_threads());
        let mut groups = Vec::with_capacity(bounds.len() - 1);
        for g in bounds.windows(2) {
            let first = g[0] * PANEL_NODES;
            let end = (g[1] * PANEL_NODES).min(self.nodes);
            let (mine, more) = rest.split_at_row_mut(6 * (end - first));
            groups.push((first, end, mine));
            rest = more;
        }
        let panel = &panel;
        // rows 6·first … of every recorded row: a height × b matrix of column stride 6k
        let group = |_: usize, (start, end, dst): &mut (usize, usize, MatMut<'_, f64>)| {
            for first in (*start..*end).step_by(PANEL_NODES) {
                let height = 6 * PANEL_NODES.min(*end - first);
                panel(
                    first,
                    dst.rb_mut().subrows_mut(6 * (first - *start), height),
                );
            }
        };
        workers.run(&mut groups, &group);
    }

    /// [`ModalRows::for_each_in_block`] of the rows `data` and coordinates `zeta` in `T`.
    fn hand_out<T: Entry>(
        &self,
        data: &[T],
        zeta: &[T],
        b: usize,
        product: &mut Vec<T>,
        f: &mut impl FnMut(usize, usize, &[f64; 6]),
    ) {
        let layout = self.layout;
        self.panels(data, zeta, b, product, |first, count, column, r| {
            for i in 0..count {
                let s = std::array::from_fn(|c| column[position(layout, count, i, c)].into());
                f(r, first + i, &s);
            }
        });
    }

    /// The block product panel by panel into `product`: `f(first, count, column, r)` for
    /// every panel and column r of its product (6·count values), panel after panel. With
    /// more than one thread ([`ModalRows::with_threads`]) the panels come in contiguous
    /// groups: this thread forms the first group's products one panel at a time and hands
    /// each out while the other groups' products are formed by scoped threads into their own
    /// parts of `product`, which are handed out after them — the same panels, values and
    /// order as on one thread.
    fn panels<T: Entry>(
        &self,
        data: &[T],
        zeta: &[T],
        b: usize,
        product: &mut Vec<T>,
        f: impl FnMut(usize, usize, &[T], usize),
    ) {
        let (rows, m) = (6 * self.nodes, self.m);
        let form = move |first: usize, count: usize, c: &mut [T]| {
            let shape = PanelShape {
                rows: 6 * count,
                inner: m,
                columns: b,
                lda: rows,
            };
            T::panel_product(shape, &data[6 * first..], zeta, c);
        };
        self.panels_formed_by(b, 6, product, form, f);
    }

    /// [`ModalRows::panels`] with the values of a panel formed by `form(first, count, c)`,
    /// `width` values per node and column (`c` is `width`·count × b, column-major), and
    /// handed out as `f(first, count, column, r)` with `column` the `width`·count values of
    /// column r: the same groups, threads and order as [`ModalRows::panels`].
    fn panels_formed_by<U: Copy + Default + Send>(
        &self,
        b: usize,
        width: usize,
        product: &mut Vec<U>,
        form: impl Fn(usize, usize, &mut [U]) + Sync,
        mut f: impl FnMut(usize, usize, &[U], usize),
    ) {
        let nodes = self.nodes;
        let bounds = self.group_bounds(self.block_threads());
        let form = &form;
        // this thread's panel buffer, then the other groups' products one after the other
        let own = width * PANEL_NODES.min(nodes) * b;
        let split = (bounds[1] * PANEL_NODES).min(nodes);
        let needed = own + width * (nodes - split) * b;
        // grown once, never zero-filled again: the products replace every value
        if product.len() < needed {
            product.resize(needed, U::default());
        }
        let (here, mut rest) = product[..needed].split_at_mut(own);
        std::thread::scope(|scope| {
            let mut others = Vec::with_capacity(bounds.len().saturating_sub(2));
            for g in bounds.windows(2).skip(1) {
                let (start, end) = (g[0] * PANEL_NODES, (g[1] * PANEL_NODES).min(nodes));
                let (mine, more) =
                    std::mem::take(&mut rest).split_at_mut(width * (end - start) * b);
                rest = more;
                others.push(scope.spawn(move || {
                    for first in (start..end).step_by(PANEL_NODES) {
                        let count = PANEL_NODES.min(end - first);
                        let at = width * (first - start) * b;
                        form(first, count, &mut mine[at..at + width * count * b]);
                    }
                }));
            }
            for first in (0..split).step_by(PANEL_NODES) {
                let count = PANEL_NODES.min(nodes - first);
                let c = &mut here[..width * count * b];
                form(first, count, c);
                for (r, column) in c.chunks_exact(width * count).enumerate() {
                    f(first, count, column, r);
                }
            }
            join_all(others);
        });
        let formed = &product[own..needed];
        for first in (split..nodes).step_by(PANEL_NODES) {
            let count = PANEL_NODES.min(nodes - first);
            let at = width * (first - split) * b;
            for (r, column) in formed[at..at + width * count * b]
                .chunks_exact(width * count)
                .enumerate()
            {
                f(first, count, column, r);
            }
        }
    }

    /// Bytes of rows one block reads (once per block; ζ stays in L1).
    pub(crate) fn bytes(&self) -> usize {
        match &self.values {
            Values::Double(data) => std::mem::size_of_val(data.as_slice()),
            Values::Single(data) => std::mem::size_of_val(data.as_slice()),
        }
    }
}

/// Waits for the scoped threads `handles`, passing a panic of one on.
fn join_all(handles: Vec<std::thread::ScopedJoinHandle<'_, ()>>) {
    for h in handles {
        if let Err(panic) = h.join() {
            std::panic::resume_unwind(panic);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row value of node k, mode j, component c for the tests (wide range of magnitudes, so
    /// the f32 rounding is not exact).
    fn value(k: usize, j: usize, c: usize) -> f64 {
        (((k * 31 + j * 7 + c) % 11) as f64 - 4.5)
            * (1.0 + 0.1 * (k + 3 * j + c) as f64).sqrt()
            * 1e7
    }

    /// An m × b block of modal coordinates, column r shifted by r.
    fn zeta(m: usize, b: usize) -> Vec<f64> {
        (0..m * b)
            .map(|e| {
                let (j, r) = (e % m, e / m);
                0.5 + j as f64 * (-1.25f64).powi(j as i32) + 0.1 * r as f64
            })
            .collect()
    }

    /// (nodes, m): empty, fewer than a panel, across two and three panels, no modes.
    const SHAPES: [(usize, usize); 7] =
        [(0, 3), (1, 3), (5, 3), (70, 16), (130, 22), (11, 1), (3, 0)];

    /// γ_n = n u / (1 − n u), the bound of a sum of n products in unit round-off u.
    fn gamma(n: usize, u: f64) -> f64 {
        n as f64 * u / (1.0 - n as f64 * u)
    }

    /// (plain f64 sum, Σⱼ |terms|) of node k, component c, column r.
    fn plain(zeta: &[f64], m: usize, k: usize, c: usize, r: usize) -> (f64, f64) {
        let z = &zeta[r * m..(r + 1) * m];
        let want = (0..m).map(|j| value(k, j, c) * z[j]).sum();
        let scale = (0..m).map(|j| (value(k, j, c) * z[j]).abs()).sum();
        (want, scale)
    }

    /// The block product against the plain double sum, every node and column handed out once,
    /// per column the nodes in increasing order and per node the columns.
    #[test]
    fn block_product_equals_the_plain_sum_in_order() {
        let u = 2f64.powi(-53);
        for (nodes, m) in SHAPES {
            let rows = ModalRows::from_fn(nodes, m, value);
            assert_eq!(rows.precision(), RowPrecision::Double);
            assert_eq!(rows.bytes(), 8 * 6 * m * nodes);
            for b in [1, 3, 64] {
                let z = zeta(m, b);
                let mut scratch = BlockScratch::default();
                let (mut last_node, mut last_column) = (vec![None; b], vec![None; nodes]);
                let mut seen = 0;
                rows.for_each_in_block(&z, b, &mut scratch, |r, k, s| {
                    assert!(last_node[r].is_none_or(|p| p < k), "column {r}: node {k}");
                    assert!(last_column[k].is_none_or(|p| p < r), "node {k}: column {r}");
                    (last_node[r], last_column[k]) = (Some(k), Some(r));
                    seen += 1;
                    for (c, got) in s.iter().enumerate() {
                        let (want, scale) = plain(&z, m, k, c, r);
                        // both sums within γ_m Σ|terms| of the exact one
                        let bound = 2.0 * gamma(m, u) * scale;
                        assert!(
                            (got - want).abs() <= bound,
                            "{nodes} nodes, m = {m}, node {k} column {r} component {c}: \
                             {got} vs {want}"
                        );
                    }
                });
                assert_eq!(seen, nodes * b);
            }
            // one column: the same values as a block column
            let z = zeta(m, 1);
            let mut scratch = BlockScratch::default();
            let mut block = vec![[0.0; 6]; nodes];
            rows.for_each_in_block(&z, 1, &mut scratch, |_, k, s| block[k] = *s);
            let mut n = 0;
            rows.for_each_node(&z, |k, s| {
                assert_eq!((k, s), (n, &block[k]));
                n += 1;
            });
            assert_eq!(n, nodes);
        }
    }

    /// The rows of `/stress/modes`' node-major layout are the rows of the same values.
    #[test]
    fn node_major_rows_are_repacked_column_major() {
        let (nodes, m) = (7, 4);
        let data: Vec<f64> = (0..nodes * m * 6)
            .map(|e| value(e / (6 * m), e % (6 * m) / 6, e % 6))
            .collect();
        assert_eq!(
            ModalRows::from_node_major(m, nodes, &data),
            ModalRows::from_fn(nodes, m, value)
        );
    }

    /// Single-precision rows: half the bytes, and every component within the bound of
    /// docs/theory.md §13.14, (2u + u² + (1 + u)² γ_m(u) + γ_m(2⁻⁵³)) Σⱼ|σ_kj ζⱼ| with
    /// u = 2⁻²⁴, of the double product; the rounding shows (the test values do not hide it).
    #[test]
    fn single_rows_stay_within_the_rounding_bound() {
        let (u, u53) = (2f64.powi(-24), 2f64.powi(-53));
        let mut worst = 0.0f64;
        for (nodes, m) in SHAPES {
            let double = ModalRows::from_fn(nodes, m, value);
            let single = double.clone().in_precision(RowPrecision::Single).unwrap();
            assert_eq!(single.precision(), RowPrecision::Single);
            assert_eq!(single.bytes(), 4 * 6 * m * nodes);
            let b = 64;
            let z = zeta(m, b);
            let mut scratch = BlockScratch::default();
            let mut want = vec![[0.0; 6]; nodes * b];
            double.for_each_in_block(&z, b, &mut scratch, |r, k, s| want[r * nodes + k] = *s);
            let factor = 2.0 * u + u * u + (1.0 + u).powi(2) * gamma(m, u) + gamma(m, u53);
            single.for_each_in_block(&z, b, &mut scratch, |r, k, s| {
                for (c, got) in s.iter().enumerate() {
                    let (_, scale) = plain(&z, m, k, c, r);
                    let d = (got - want[r * nodes + k][c]).abs();
                    assert!(
                        d <= factor * scale,
                        "node {k} column {r} component {c}: |Δ| {d} > {}",
                        factor * scale
                    );
                    if scale > 0.0 {
                        worst = worst.max(d / (u * scale));
                    }
                }
            });
        }
        assert!(worst > 0.1, "the f32 rounding shows: {worst}");
    }

    /// Both layouts and both precisions: the hand-out, the squared von Mises pass and (node
    /// major) the block written in place give the same values bit for bit, and a layout
    /// round trip gives the rows back.
    #[test]
    fn layouts_and_in_place_blocks_equal_the_hand_out_bit_for_bit() {
        for (nodes, m) in SHAPES {
            for precision in [RowPrecision::Double, RowPrecision::Single] {
                let node_major = ModalRows::from_fn(nodes, m, value)
                    .in_precision(precision)
                    .unwrap();
                let panels = node_major.clone().in_layout(Layout::ComponentPanels);
                assert_eq!(panels.layout(), Layout::ComponentPanels);
                assert_eq!(panels.clone().in_layout(Layout::NodeMajor), node_major);
                let b = 3;
                let z = zeta(m, b);
                let mut scratch = BlockScratch::default();
                let mut want = vec![0.0; 6 * nodes * b];
                node_major.for_each_in_block(&z, b, &mut scratch, |r, k, s| {
                    want[6 * nodes * r + 6 * k..][..6].copy_from_slice(s)
                });
                let mut got = vec![f64::NAN; 6 * nodes * b];
                panels.for_each_in_block(&z, b, &mut scratch, |r, k, s| {
                    got[6 * nodes * r + 6 * k..][..6].copy_from_slice(s)
                });
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&got),
                    bits(&want),
                    "{nodes} nodes, m = {m}, {precision:?}"
                );
                let mut written = vec![f64::NAN; 6 * nodes * b];
                node_major.write_block(&z, b, &mut scratch, &mut written);
                assert_eq!(
                    bits(&written),
                    bits(&want),
                    "write_block, {nodes} nodes, m = {m}"
                );
                for rows in [&node_major, &panels] {
                    let mut seen = 0;
                    rows.squared_von_mises_in_block(&z, b, &mut scratch, |r, first, squared| {
                        for (i, &x) in squared.iter().enumerate() {
                            let s: [f64; 6] =
                                std::array::from_fn(|c| want[6 * nodes * r + 6 * (first + i) + c]);
                            assert_eq!(x.to_bits(), super::super::von_mises_squared(&s).to_bits());
                            seen += 1;
                        }
                    });
                    assert_eq!(seen, nodes * b);
                }
            }
        }
    }

    /// Several threads: the hand-out, the squared von Mises pass and the block written in
    /// place give the values of one thread bit for bit, in the same order, for both
    /// precisions and layouts, with fewer, as many and more threads than panels.
    #[test]
    fn threads_give_the_values_of_one_thread_bit_for_bit() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (nodes, m) in [(130, 22), (300, 16), (64, 3), (5, 3), (0, 3)] {
            for precision in [RowPrecision::Double, RowPrecision::Single] {
                for layout in [Layout::NodeMajor, Layout::ComponentPanels] {
                    let one = ModalRows::from_fn(nodes, m, value)
                        .in_precision(precision)
                        .unwrap()
                        .in_layout(layout);
                    let b = 64;
                    let z = zeta(m, b);
                    // (r, k, σ) in hand-out order, and (r, first, σ²) of the von Mises pass
                    let record = |rows: &ModalRows| {
                        let mut scratch = BlockScratch::default();
                        let mut seen = Vec::new();
                        rows.for_each_in_block(&z, b, &mut scratch, |r, k, s| {
                            seen.push((r as f64, k as f64));
                            seen.extend(s.iter().map(|&x| (x, 0.0)));
                        });
                        let mut squares = Vec::new();
                        rows.squared_von_mises_in_block(&z, b, &mut scratch, |r, first, sq| {
                            squares.push((r + 1000 * first) as f64);
                            squares.extend_from_slice(sq);
                        });
                        let mut written = Vec::new();
                        if layout == Layout::NodeMajor {
                            written = vec![f64::NAN; 6 * nodes * b];
                            rows.write_block(&z, b, &mut scratch, &mut written);
                        }
                        let flat: Vec<f64> = seen.iter().flat_map(|&(a, c)| [a, c]).collect();
                        (bits(&flat), bits(&squares), bits(&written))
                    };
                    let want = record(&one);
                    for threads in [2, 3, 64] {
                        let many = one.clone().with_threads(threads);
                        assert_eq!(
                            record(&many),
                            want,
                            "{nodes} nodes, m = {m}, {precision:?}, {layout:?}, {threads} threads"
                        );
                    }
                }
            }
        }
    }

    /// A value beyond f32's range is refused, naming where it is.
    #[test]
    fn values_beyond_single_range_are_refused() {
        let rows = ModalRows::from_fn(
            3,
            2,
            |k, j, c| {
                if (k, j, c) == (2, 1, 4) {
                    1e39
                } else {
                    1.0
                }
            },
        );
        let e = rows.in_precision(RowPrecision::Single).unwrap_err();
        assert_eq!((e.node, e.mode, e.component, e.value), (2, 1, 4, 1e39));
    }
}
