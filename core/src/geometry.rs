//! Where the grid lies in the map and which cell a point falls in.

use crate::config::ConfigError;

/// A grid's placement in the map frame: `cols × rows` square cells of
/// `cell_size_m`, cell (0, 0) having its corner at `origin_m`. Columns index map x,
/// rows index map y; flat buffers are row-major (`index = row × cols + col`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct GridGeometry {
    cols: u32,
    rows: u32,
    cell_size_m: f32,
    origin_m: [f32; 2],
}

impl GridGeometry {
    /// Checks and builds a geometry: `cols`, `rows` ≥ 1 with `cols × rows` fitting
    /// `u32`, cell size finite and > 0, origin finite and the far edge finite.
    pub const fn new(
        cols: u32,
        rows: u32,
        cell_size_m: f32,
        origin_m: [f32; 2],
    ) -> Result<Self, ConfigError> {
        if cols == 0 || rows == 0 || cols.checked_mul(rows).is_none() {
            return Err(ConfigError::Dimensions);
        }
        if !(cell_size_m.is_finite() && cell_size_m > 0.0) {
            return Err(ConfigError::CellSize);
        }
        let far_x = origin_m[0] + cols as f32 * cell_size_m;
        let far_y = origin_m[1] + rows as f32 * cell_size_m;
        if !(origin_m[0].is_finite()
            && origin_m[1].is_finite()
            && far_x.is_finite()
            && far_y.is_finite())
        {
            return Err(ConfigError::Origin);
        }
        Ok(Self {
            cols,
            rows,
            cell_size_m,
            origin_m,
        })
    }

    /// The usual ego grid: x from 0 forward, y centred on the vehicle's axis
    /// (origin `[0, −rows × cell / 2]`).
    pub const fn ahead_of_vehicle(
        cols: u32,
        rows: u32,
        cell_size_m: f32,
    ) -> Result<Self, ConfigError> {
        Self::new(
            cols,
            rows,
            cell_size_m,
            [0.0, -(rows as f32) * cell_size_m * 0.5],
        )
    }

    /// Number of columns (along map x).
    pub const fn cols(&self) -> u32 {
        self.cols
    }

    /// Number of rows (along map y).
    pub const fn rows(&self) -> u32 {
        self.rows
    }

    /// Number of cells, `cols × rows` (fits `u32` by construction).
    pub const fn cell_count(&self) -> usize {
        self.cols as usize * self.rows as usize
    }

    /// Cell edge length (metres).
    pub const fn cell_size_m(&self) -> f32 {
        self.cell_size_m
    }

    /// Map-frame (x, y) of the outer corner of cell (0, 0) (metres).
    pub const fn origin_m(&self) -> [f32; 2] {
        self.origin_m
    }

    /// The cell holding map point (x, y), or `None` outside the grid (or non-finite).
    /// Cells are half-open: `[x0 + c·s, x0 + (c+1)·s)`.
    #[inline]
    pub fn cell_of(&self, x_m: f32, y_m: f32) -> Option<(u32, u32)> {
        // Divide rather than multiply by a reciprocal, so that a point exactly on a
        // cell boundary lands where the f64 reference puts it.
        let fx = (x_m - self.origin_m[0]) / self.cell_size_m;
        let fy = (y_m - self.origin_m[1]) / self.cell_size_m;
        // Written so that NaN fails the test.
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.cols as f32 && fy < self.rows as f32) {
            return None;
        }
        // `as` truncates (= floor for non-negative values) and saturates; the `min`
        // guards the rounding of `cols as f32` for very large grids.
        let col = (fx as u32).min(self.cols - 1);
        let row = (fy as u32).min(self.rows - 1);
        Some((col, row))
    }

    /// Map-frame (x, y) of a cell's centre (metres); `None` outside the grid.
    pub fn cell_center_m(&self, col: u32, row: u32) -> Option<[f32; 2]> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        Some([
            self.origin_m[0] + (col as f32 + 0.5) * self.cell_size_m,
            self.origin_m[1] + (row as f32 + 0.5) * self.cell_size_m,
        ])
    }

    /// Row-major flat index of a cell; `None` outside the grid.
    #[inline]
    pub const fn index(&self, col: u32, row: u32) -> Option<usize> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        Some(row as usize * self.cols as usize + col as usize)
    }

    /// The same grid moved by whole cells (used by the rolling map).
    pub(crate) fn shifted(&self, d_cols: i64, d_rows: i64) -> Option<Self> {
        let x = self.origin_m[0] + d_cols as f32 * self.cell_size_m;
        let y = self.origin_m[1] + d_rows as f32 * self.cell_size_m;
        Self::new(self.cols, self.rows, self.cell_size_m, [x, y]).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_map_to_half_open_cells() {
        let g = GridGeometry::new(4, 3, 0.5, [-1.0, 0.0]).unwrap();
        assert_eq!(g.cell_of(-1.0, 0.0), Some((0, 0)));
        assert_eq!(g.cell_of(-0.51, 0.49), Some((0, 0)));
        assert_eq!(g.cell_of(-0.5, 0.5), Some((1, 1)));
        assert_eq!(g.cell_of(0.99, 1.49), Some((3, 2)));
        assert_eq!(g.cell_of(1.0, 1.0), None);
        assert_eq!(g.cell_of(0.0, 1.5), None);
        assert_eq!(g.cell_of(-1.01, 0.0), None);
        assert_eq!(g.cell_of(f32::NAN, 0.0), None);
        assert_eq!(g.cell_of(0.0, f32::INFINITY), None);
        assert_eq!(g.cell_of(1e30, -1e30), None);
        assert_eq!(g.cell_center_m(3, 2), Some([0.75, 1.25]));
        assert_eq!(g.index(3, 2), Some(11));
        assert_eq!(g.index(4, 0), None);
    }

    #[test]
    fn bad_shapes_are_refused() {
        assert_eq!(
            GridGeometry::new(0, 1, 1.0, [0.0; 2]),
            Err(ConfigError::Dimensions)
        );
        assert_eq!(
            GridGeometry::new(1 << 16, 1 << 16, 1.0, [0.0; 2]),
            Err(ConfigError::Dimensions)
        );
        assert_eq!(
            GridGeometry::new(2, 2, -1.0, [0.0; 2]),
            Err(ConfigError::CellSize)
        );
        assert_eq!(
            GridGeometry::new(2, 2, 1.0, [f32::NAN, 0.0]),
            Err(ConfigError::Origin)
        );
        assert_eq!(
            GridGeometry::new(2, 2, 1e38, [3e38, 0.0]),
            Err(ConfigError::Origin)
        );
    }
}
