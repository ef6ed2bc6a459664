//! Many `.vtu` files of one mesh (the frames of an animation): the XML header and the cell
//! blocks are the same in every frame, so they are encoded once; a frame only overwrites the
//! point coordinates and the point arrays in place in one reused buffer, which is written
//! with a single call.

use std::ops::Range;
use std::path::Path;

use super::atomic::write_atomically;
use super::error::VtuError;
use super::field::{Field, VtuData};
use super::mesh::VtuCells;
use super::write::{check, Document};

/// The fixed layout of a series of `.vtu` files sharing their cells and the names and
/// component counts of their point arrays (`Float64`); each file written from it has the
/// format of [`super::write_vtu`] with these point arrays and no cell or field data.
/// It holds one frame: fill it, save it ([`FrameTemplate::write_with`] and
/// [`FrameTemplate::write`] do both); clone it to fill one frame while another is saved.
#[derive(Debug, Clone)]
pub struct FrameTemplate {
    /// The whole file; points and point arrays are overwritten per frame.
    bytes: Vec<u8>,
    /// Bytes of the `Points` values.
    points: Range<usize>,
    /// Bytes of each point array's values, and its component count, in the order given.
    fields: Vec<(Range<usize>, usize)>,
    /// Number of points.
    n_points: usize,
    /// Components of one point over all point arrays.
    per_point: usize,
}

/// Filling one frame of a [`FrameTemplate`]: point after point (or a few at a time), the
/// coordinates and the tuples of all point arrays.
pub struct FrameFill<'a> {
    /// Bytes of the points not yet set.
    points: &'a mut [u8],
    /// Bytes of each point array's tuples not yet set, and its components.
    fields: Vec<(&'a mut [u8], usize)>,
    next: usize,
    n_points: usize,
    per_point: usize,
    overflow: bool,
}

impl FrameFill<'_> {
    /// Sets the next point: coordinates `point` \[the mesh's unit\] and `values`, the tuples
    /// of every point array one after the other (the arrays' components summed; e.g. 9 for
    /// three 3-component arrays). A point beyond the count or values of the wrong length
    /// make the write fail.
    #[inline]
    pub fn push(&mut self, point: [f64; 3], values: &[f64]) {
        if self.next >= self.n_points || values.len() != self.per_point {
            self.overflow = true;
            return;
        }
        self.next += 1;
        // the slices hold the points not yet set: take this point's bytes off their front
        let (dst, rest) = std::mem::take(&mut self.points).split_at_mut(24);
        self.points = rest;
        put(dst, &point);
        let mut rest_values = values;
        for (bytes, c) in &mut self.fields {
            let (dst, rest) = std::mem::take(bytes).split_at_mut(8 * *c);
            *bytes = rest;
            let (tuple, tail) = rest_values.split_at(*c);
            put(dst, tuple);
            rest_values = tail;
        }
    }
}

impl FrameFill<'_> {
    /// Sets the next `points.len()` points: their coordinates `points` and, for every point
    /// array in order, their tuples `fields[k]` (components × points values). More points
    /// than remain or arrays of the wrong length make the write fail.
    #[inline]
    pub fn push_many(&mut self, points: &[[f64; 3]], fields: &[&[f64]]) {
        let k = points.len();
        let fits = self.next + k <= self.n_points
            && fields.len() == self.fields.len()
            && fields
                .iter()
                .zip(&self.fields)
                .all(|(v, (_, c))| v.len() == c * k);
        if !fits {
            self.overflow = true;
            return;
        }
        self.next += k;
        let (dst, rest) = std::mem::take(&mut self.points).split_at_mut(24 * k);
        self.points = rest;
        for (c, x) in dst.chunks_exact_mut(8).zip(points.iter().flatten()) {
            c.copy_from_slice(&x.to_le_bytes());
        }
        for (values, (bytes, _)) in fields.iter().zip(&mut self.fields) {
            let (dst, rest) = std::mem::take(bytes).split_at_mut(8 * values.len());
            *bytes = rest;
            put(dst, values);
        }
    }
}

/// Writes `values` little-endian into `out` (8 bytes each).
#[inline]
fn put(out: &mut [u8], values: &[f64]) {
    for (c, x) in out.chunks_exact_mut(8).zip(values) {
        c.copy_from_slice(&x.to_le_bytes());
    }
}

impl FrameTemplate {
    /// The layout of frames with `n_points` points, the cells `cells` and the `Float64`
    /// point arrays `point_fields` (name, components), in that order. `label` (e.g. the
    /// series' `.pvd`) names the files in errors about the cells or arrays.
    pub fn new(
        label: &Path,
        cells: &VtuCells,
        n_points: usize,
        point_fields: &[(&str, usize)],
    ) -> Result<FrameTemplate, VtuError> {
        let zeros = vec![[0.0; 3]; n_points];
        let mesh = cells.mesh(&zeros);
        let values: Vec<Vec<f64>> = point_fields
            .iter()
            .map(|&(_, c)| vec![0.0; c * n_points])
            .collect();
        let point: Vec<Field> = point_fields
            .iter()
            .zip(&values)
            .map(|(&(name, c), v)| Field::new(name, c, v))
            .collect();
        let data = VtuData {
            point: &point,
            ..VtuData::default()
        };
        check(label, &mesh, &data)?;
        let assembled = Document::new(&mesh, &data).assemble();
        let fields = assembled
            .point_starts
            .iter()
            .zip(point_fields)
            .map(|(&s, &(_, c))| (s..s + 8 * c * n_points, c))
            .collect();
        let p = assembled.points_start;
        Ok(FrameTemplate {
            bytes: assembled.bytes,
            points: p..p + 24 * n_points,
            fields,
            n_points,
            per_point: point_fields.iter().map(|&(_, c)| c).sum(),
        })
    }

    /// Number of points of every frame.
    pub fn n_points(&self) -> usize {
        self.n_points
    }

    /// Size of every frame's file in bytes.
    pub fn file_size(&self) -> usize {
        self.bytes.len()
    }

    /// Writes the frame `path` (atomically) whose points and point arrays `fill` sets, one
    /// [`FrameFill::push`] per point in order. Fails, writing nothing, unless `fill` set
    /// exactly every point with values of the right length.
    pub fn write_with(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut FrameFill<'_>),
    ) -> Result<(), VtuError> {
        self.fill_with(path, fill)?;
        self.save(path)
    }

    /// Writes the frame `path` with the coordinates `points` and the values of every point
    /// array `fields` (in the template's order, `components` per point each).
    pub fn write(
        &mut self,
        path: &Path,
        points: &[[f64; 3]],
        fields: &[&[f64]],
    ) -> Result<(), VtuError> {
        self.fill(path, points, fields)?;
        self.save(path)
    }

    /// Writes the frame held (the last one filled) to `path`, atomically, in one call.
    pub fn save(&self, path: &Path) -> Result<(), VtuError> {
        write_atomically(path, &self.bytes)
    }

    /// Sets the frame to be saved as `path` (named in errors) point by point, as
    /// [`FrameTemplate::write_with`] does, without writing it.
    pub fn fill_with(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut FrameFill<'_>),
    ) -> Result<(), VtuError> {
        let (pushed, overflow) = {
            let mut frame = self.frame();
            fill(&mut frame);
            (frame.next, frame.overflow)
        };
        if overflow || pushed != self.n_points {
            return Err(VtuError::BadField {
                path: path.to_path_buf(),
                kind: "point",
                name: "Points".into(),
                reason: format!(
                    "the frame set {pushed}{} of {} points, each with {} values; set every point once",
                    if overflow { " (and more, or wrong-length values)" } else { "" },
                    self.n_points,
                    self.per_point
                ),
            });
        }
        Ok(())
    }

    /// Sets the frame to be saved as `path` (named in errors) from the slices `points` and
    /// `fields`, as [`FrameTemplate::write`] does, without writing it.
    pub fn fill(
        &mut self,
        path: &Path,
        points: &[[f64; 3]],
        fields: &[&[f64]],
    ) -> Result<(), VtuError> {
        let bad = |name: String, reason: String| VtuError::BadField {
            path: path.to_path_buf(),
            kind: "point",
            name,
            reason,
        };
        if points.len() != self.n_points {
            return Err(bad(
                "Points".into(),
                format!(
                    "{} points, but the template has {}",
                    points.len(),
                    self.n_points
                ),
            ));
        }
        if fields.len() != self.fields.len() {
            return Err(bad(
                "(all)".into(),
                format!(
                    "{} point arrays given, but the template has {}",
                    fields.len(),
                    self.fields.len()
                ),
            ));
        }
        for (k, (v, (_, c))) in fields.iter().zip(&self.fields).enumerate() {
            if v.len() != c * self.n_points {
                return Err(bad(
                    format!("#{k}"),
                    format!(
                        "{} values, but {} points × {c} components need {}",
                        v.len(),
                        self.n_points,
                        c * self.n_points
                    ),
                ));
            }
        }
        for (c, x) in self.bytes[self.points.clone()]
            .chunks_exact_mut(8)
            .zip(points.iter().flatten())
        {
            c.copy_from_slice(&x.to_le_bytes());
        }
        for (v, (range, _)) in fields.iter().zip(&self.fields) {
            put(&mut self.bytes[range.clone()], v);
        }
        Ok(())
    }

    /// The variable regions of the buffer, split into disjoint mutable slices.
    fn frame(&mut self) -> FrameFill<'_> {
        // Regions in file order: the points block, then the point arrays (in reverse).
        let mut order: Vec<usize> = (0..self.fields.len()).collect();
        order.sort_by_key(|&k| self.fields[k].0.start);
        let mut slots: Vec<Option<(&mut [u8], usize)>> = self.fields.iter().map(|_| None).collect();
        let mut points: &mut [u8] = &mut [];
        let mut regions: Vec<(usize, Range<usize>)> = order
            .iter()
            .map(|&k| (k, self.fields[k].0.clone()))
            .collect();
        regions.push((usize::MAX, self.points.clone()));
        regions.sort_by_key(|(_, r)| r.start);
        let mut rest: &mut [u8] = &mut self.bytes;
        let mut at = 0;
        for (k, r) in regions {
            let (_, tail) = rest.split_at_mut(r.start - at);
            let (mine, tail) = tail.split_at_mut(r.len());
            rest = tail;
            at = r.end;
            if k == usize::MAX {
                points = mine;
            } else {
                slots[k] = Some((mine, self.fields[k].1));
            }
        }
        FrameFill {
            points,
            fields: slots.into_iter().flatten().collect(),
            next: 0,
            n_points: self.n_points,
            per_point: self.per_point,
            overflow: false,
        }
    }
}
