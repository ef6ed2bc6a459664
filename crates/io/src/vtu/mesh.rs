//! The geometry written to a `.vtu` file: points and cells in VTK's layout, and the VTK cell
//! type ids flexbody uses.

/// VTK cell type ids (the `types` array of a `.vtu` file), as in VTK's `vtkCellType.h`.
pub mod cell_type {
    /// One point.
    pub const VERTEX: u8 = 1;
    /// Two-point line.
    pub const LINE: u8 = 3;
    /// Three-point triangle.
    pub const TRIANGLE: u8 = 5;
    /// Four-point quadrilateral, points in cyclic order.
    pub const QUAD: u8 = 9;
    /// Four-point tetrahedron.
    pub const TETRA: u8 = 10;
    /// Eight-point hexahedron (bottom face cyclic, then top face cyclic).
    pub const HEXAHEDRON: u8 = 12;
    /// Six-point triangle (corners, then edge midpoints 01 12 20).
    pub const QUADRATIC_TRIANGLE: u8 = 22;
    /// Ten-point tetrahedron (corners, then edges 01 12 20 03 13 23).
    pub const QUADRATIC_TETRA: u8 = 24;

    /// Number of points of a cell of type `id`, or `None` for a type this crate does not
    /// check (such cells are written as given).
    pub fn points_per_cell(id: u8) -> Option<usize> {
        match id {
            VERTEX => Some(1),
            LINE => Some(2),
            TRIANGLE => Some(3),
            QUAD | TETRA => Some(4),
            HEXAHEDRON => Some(8),
            QUADRATIC_TRIANGLE => Some(6),
            QUADRATIC_TETRA => Some(10),
            _ => None,
        }
    }
}

/// A mesh as a `.vtu` file stores it, borrowed from the caller (no copy is made).
///
/// `connectivity` holds the 0-based point indices of all cells one after the other;
/// cell `i` is `connectivity[offsets[i-1]..offsets[i]]` (with `offsets[-1] = 0`), i.e.
/// `offsets` are the VTK *end* offsets; `types[i]` is its VTK type id ([`cell_type`]).
/// Coordinates in metres (any consistent unit; the file stores what is given).
#[derive(Clone, Copy, Debug)]
pub struct VtuMesh<'a> {
    /// Point coordinates x, y, z.
    pub points: &'a [[f64; 3]],
    /// Point indices of all cells, concatenated.
    pub connectivity: &'a [u32],
    /// End offset of every cell in `connectivity` (non-decreasing, last = its length).
    pub offsets: &'a [u64],
    /// VTK cell type id of every cell.
    pub types: &'a [u8],
}

/// Cells of a [`VtuMesh`] owned by the caller: build them once (e.g. with
/// [`VtuCells::uniform`]) and write them with many point sets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VtuCells {
    /// Point indices of all cells, concatenated.
    pub connectivity: Vec<u32>,
    /// End offset of every cell in `connectivity`.
    pub offsets: Vec<u64>,
    /// VTK cell type id of every cell.
    pub types: Vec<u8>,
}

impl VtuCells {
    /// Cells all of one type `cell_type` with `points_per_cell` points each, from the
    /// concatenated point indices `connectivity` (its length a multiple of
    /// `points_per_cell`; a partial last cell is dropped — check the length first if that
    /// matters).
    pub fn uniform(cell_type: u8, points_per_cell: usize, connectivity: &[u32]) -> VtuCells {
        let mut cells = VtuCells::default();
        if points_per_cell == 0 {
            return cells;
        }
        for cell in connectivity.chunks_exact(points_per_cell) {
            cells.push(cell_type, cell);
        }
        cells
    }

    /// Appends one cell of VTK type `cell_type` with the point indices `points`.
    pub fn push(&mut self, cell_type: u8, points: &[u32]) {
        self.connectivity.extend_from_slice(points);
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(cell_type);
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.types.len()
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.types.is_empty()
    }

    /// The mesh made of these cells on the points `points`.
    pub fn mesh<'a>(&'a self, points: &'a [[f64; 3]]) -> VtuMesh<'a> {
        VtuMesh {
            points,
            connectivity: &self.connectivity,
            offsets: &self.offsets,
            types: &self.types,
        }
    }
}

impl VtuMesh<'_> {
    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.types.len()
    }

    /// Checks the layout: one offset per type, offsets non-decreasing and ending at the
    /// connectivity length, indices below the point count, and the point count of every
    /// cell of a known type. Returns what is wrong.
    pub fn check(&self) -> Result<(), String> {
        if self.offsets.len() != self.types.len() {
            return Err(format!(
                "{} cell offsets but {} cell types; give one of each per cell",
                self.offsets.len(),
                self.types.len()
            ));
        }
        let end = self.offsets.last().copied().unwrap_or(0);
        if end != self.connectivity.len() as u64 {
            return Err(format!(
                "the last cell offset is {end} but the connectivity has {} entries",
                self.connectivity.len()
            ));
        }
        let mut start = 0u64;
        for (i, (&stop, &kind)) in self.offsets.iter().zip(self.types).enumerate() {
            if stop < start {
                return Err(format!(
                    "cell {i}: offset {stop} is below the previous offset {start}"
                ));
            }
            let count = (stop - start) as usize;
            if let Some(expected) = cell_type::points_per_cell(kind) {
                if count != expected {
                    return Err(format!(
                        "cell {i}: VTK type {kind} has {expected} points, this cell has {count}"
                    ));
                }
            }
            start = stop;
        }
        let n = self.points.len();
        if let Some((k, &p)) = self
            .connectivity
            .iter()
            .enumerate()
            .find(|&(_, &p)| p as usize >= n)
        {
            return Err(format!(
                "connectivity entry {k} is point {p}, but there are only {n} points"
            ));
        }
        Ok(())
    }
}
