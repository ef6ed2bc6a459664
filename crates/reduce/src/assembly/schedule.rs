//! Parallel schedule of the element loop: elements sorted along a Morton (Z-order) curve of
//! their centroids, cut into spatially compact chunks, and the chunks greedily coloured so that
//! no two chunks of one colour share a node. Chunks of one colour run in parallel, the elements
//! of a chunk one after the other (cache reuse of the columns they share); each value slot is
//! then written by at most one thread per colour and in a fixed order.

use super::pattern::Incidence;
use super::Elements;

/// Elements per chunk.
pub(super) const ELEMENTS_PER_CHUNK: usize = 256;

/// The schedule: chunks of element ids, grouped by colour.
pub(super) struct Schedule {
    /// Element ids in Morton order; chunk c is `order[chunk_ptr[c]..chunk_ptr[c + 1]]`.
    pub(super) order: Vec<u32>,
    /// Chunk boundaries in `order`.
    pub(super) chunk_ptr: Vec<usize>,
    /// Chunk ids grouped by colour; colour c is `chunks[colour_ptr[c]..colour_ptr[c + 1]]`.
    pub(super) chunks: Vec<u32>,
    /// Colour boundaries in `chunks`.
    pub(super) colour_ptr: Vec<usize>,
}

impl Schedule {
    /// Element ids of chunk `c`.
    pub(super) fn chunk(&self, c: usize) -> &[u32] {
        &self.order[self.chunk_ptr[c]..self.chunk_ptr[c + 1]]
    }

    /// Number of colours.
    pub(super) fn colours(&self) -> usize {
        self.colour_ptr.len() - 1
    }
}

/// Interleave the low 21 bits of x, y, z into a 63-bit Morton code.
fn morton(x: u64, y: u64, z: u64) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f00000000ffff;
        v = (v | v << 16) & 0x1f0000ff0000ff;
        v = (v | v << 8) & 0x100f00f00f00f00f;
        v = (v | v << 4) & 0x10c30c30c30c30c3;
        v = (v | v << 2) & 0x1249249249249249;
        v
    }
    spread(x) | spread(y) << 1 | spread(z) << 2
}

/// Build the schedule for `elements` with node coordinates `nodes`.
pub(super) fn schedule(nodes: &[[f64; 3]], elements: &Elements, incidence: &Incidence) -> Schedule {
    let ne = elements.ids.len();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in nodes {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let scale: Vec<f64> = (0..3)
        .map(|d| {
            let span = hi[d] - lo[d];
            if span > 0.0 && span.is_finite() {
                ((1u64 << 21) - 1) as f64 / span
            } else {
                0.0
            }
        })
        .collect();
    let mut keyed: Vec<(u64, u32)> = (0..ne)
        .map(|id| {
            let conn = elements.nodes(id);
            let mut c = [0.0; 3];
            for &i in conn {
                for d in 0..3 {
                    c[d] += nodes[i as usize][d] / conn.len() as f64;
                }
            }
            let q = |d: usize| {
                let v = (c[d] - lo[d]) * scale[d];
                if v.is_finite() && v > 0.0 {
                    v as u64
                } else {
                    0
                }
            };
            (morton(q(0), q(1), q(2)), id as u32)
        })
        .collect();
    keyed.sort_unstable();
    let order: Vec<u32> = keyed.into_iter().map(|(_, id)| id).collect();
    let nchunks = ne.div_ceil(ELEMENTS_PER_CHUNK);
    let chunk_ptr: Vec<usize> = (0..=nchunks)
        .map(|c| (c * ELEMENTS_PER_CHUNK).min(ne))
        .collect();
    let mut chunk_of = vec![0u32; ne];
    for c in 0..nchunks {
        for &id in &order[chunk_ptr[c]..chunk_ptr[c + 1]] {
            chunk_of[id as usize] = c as u32;
        }
    }

    // greedy colouring of the chunk graph (chunks sharing a node are adjacent)
    let mut colour = vec![u32::MAX; nchunks];
    let mut mark: Vec<usize> = Vec::new(); // mark[k] == c + 1: colour k taken by a neighbour of c
    let mut count: Vec<usize> = Vec::new();
    for c in 0..nchunks {
        for &id in &order[chunk_ptr[c]..chunk_ptr[c + 1]] {
            for &node in elements.nodes(id as usize) {
                for &other in incidence.of(node as usize) {
                    let k = colour[chunk_of[other as usize] as usize];
                    if k != u32::MAX {
                        mark[k as usize] = c + 1;
                    }
                }
            }
        }
        let k = mark.iter().position(|&m| m != c + 1).unwrap_or(mark.len());
        if k == mark.len() {
            mark.push(0);
            count.push(0);
        }
        colour[c] = k as u32;
        count[k] += 1;
    }
    let mut colour_ptr = vec![0usize; count.len() + 1];
    for k in 0..count.len() {
        colour_ptr[k + 1] = colour_ptr[k] + count[k];
    }
    let mut fill = colour_ptr.clone();
    let mut chunks = vec![0u32; nchunks];
    for (c, &k) in colour.iter().enumerate() {
        chunks[fill[k as usize]] = c as u32;
        fill[k as usize] += 1;
    }
    Schedule {
        order,
        chunk_ptr,
        chunks,
        colour_ptr,
    }
}
