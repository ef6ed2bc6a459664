//! The per-node peak von Mises stresses of a `max_von_mises` output over a run (its hot-spot
//! table), bookable group by group: the nodes of a group of panels are booked by the thread
//! that forms them (docs/theory.md §13.24).

/// The largest von Mises stress of each node of a probe over a run, and when it was first
/// reached.
#[derive(Debug, Clone)]
pub struct NodePeaks {
    /// Peak per node \[Pa\] (−∞ before the first row).
    peak: Vec<f64>,
    /// Square of each peak \[Pa²\] (−∞ before the first row).
    squared: Vec<f64>,
    /// Time of each peak \[s\].
    time: Vec<f64>,
}

/// The peaks of the nodes `first …` of a [`NodePeaks`] (one group's nodes).
#[derive(Debug)]
pub(crate) struct NodePeaksMut<'a> {
    first: usize,
    peak: &'a mut [f64],
    squared: &'a mut [f64],
    time: &'a mut [f64],
}

/// Books node `k`'s von Mises stress √x at time `t` from its square x into the peak,
/// square and time of that node (see [`NodePeaks::observe_squared`]).
#[inline]
fn book(peak: &mut f64, squared: &mut f64, time: &mut f64, t: f64, x: f64) {
    if x > *squared {
        *squared = x;
        let vm = x.sqrt();
        if vm > *peak {
            *peak = vm;
            *time = t;
        }
    }
}

impl NodePeaks {
    /// No peaks yet for `n` nodes.
    pub fn new(n: usize) -> NodePeaks {
        NodePeaks {
            peak: vec![f64::NEG_INFINITY; n],
            squared: vec![f64::NEG_INFINITY; n],
            time: vec![f64::NAN; n],
        }
    }

    /// Books the von Mises stress √x of node `k` at time `t` \[s\] from its square x \[Pa²\]
    /// (a NaN value is skipped): the root is taken only when x exceeds the node's largest
    /// square so far, and the peak moves only when the root exceeds it, so peak and time
    /// are those of booking √x itself (the root is monotone).
    #[inline]
    pub fn observe_squared(&mut self, k: usize, t: f64, x: f64) {
        book(
            &mut self.peak[k],
            &mut self.squared[k],
            &mut self.time[k],
            t,
            x,
        );
    }

    /// The `n` nodes (indices into the probe) of largest peak, largest first (ties: lower
    /// index first), as (index, peak \[Pa\], time \[s\]); nodes never booked are left out.
    pub fn largest(&self, n: usize) -> Vec<(usize, f64, f64)> {
        let mut order: Vec<usize> = (0..self.peak.len())
            .filter(|&k| self.peak[k].is_finite())
            .collect();
        order.sort_by(|&a, &b| self.peak[b].total_cmp(&self.peak[a]).then(a.cmp(&b)));
        order
            .into_iter()
            .take(n)
            .map(|k| (k, self.peak[k], self.time[k]))
            .collect()
    }

    /// The peaks split into the contiguous node ranges `ranges` (first, end), in order from
    /// node 0 to the last node.
    ///
    /// # Panics
    /// If the ranges do not cover the nodes in order (a programming error of the caller).
    pub(crate) fn split(&mut self, ranges: &[(usize, usize)]) -> Vec<NodePeaksMut<'_>> {
        let (mut peak, mut squared, mut time) = (
            &mut self.peak[..],
            &mut self.squared[..],
            &mut self.time[..],
        );
        let mut parts = Vec::with_capacity(ranges.len());
        let mut at = 0;
        for &(first, end) in ranges {
            assert_eq!(first, at, "NodePeaks: contiguous ranges");
            let n = end - first;
            let (p, more_p) = std::mem::take(&mut peak).split_at_mut(n);
            let (s, more_s) = std::mem::take(&mut squared).split_at_mut(n);
            let (t, more_t) = std::mem::take(&mut time).split_at_mut(n);
            (peak, squared, time) = (more_p, more_s, more_t);
            parts.push(NodePeaksMut {
                first,
                peak: p,
                squared: s,
                time: t,
            });
            at = end;
        }
        assert!(peak.is_empty(), "NodePeaks: the ranges cover the nodes");
        parts
    }
}

impl NodePeaksMut<'_> {
    /// [`NodePeaks::observe_squared`] of node `k` (a node of this part).
    #[inline]
    pub(crate) fn observe_squared(&mut self, k: usize, t: f64, x: f64) {
        let i = k - self.first;
        book(
            &mut self.peak[i],
            &mut self.squared[i],
            &mut self.time[i],
            t,
            x,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Booking through the parts of a split gives the peaks, squares and times of booking
    /// the whole, bit for bit, and the largest are ordered by peak, then index.
    #[test]
    fn parts_book_as_the_whole() {
        let n = 10;
        let value = |k: usize, r: usize| ((k * 7 + r * 3) % 11) as f64 * 1e6 + k as f64;
        let mut whole = NodePeaks::new(n);
        let mut parted = NodePeaks::new(n);
        for r in 0..5 {
            let t = r as f64 * 0.1;
            for k in 0..n {
                whole.observe_squared(k, t, value(k, r));
            }
            let mut parts = parted.split(&[(0, 3), (3, 3), (3, 10)]);
            for k in 0..n {
                let g = if k < 3 { 0 } else { 2 };
                parts[g].observe_squared(k, t, value(k, r));
            }
        }
        let bits = |p: &NodePeaks| {
            [&p.peak, &p.squared, &p.time]
                .iter()
                .flat_map(|v| v.iter().map(|x| x.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&parted), bits(&whole));
        let top = whole.largest(3);
        assert_eq!(top.len(), 3);
        assert!(top[0].1 >= top[1].1 && top[1].1 >= top[2].1);
    }
}
