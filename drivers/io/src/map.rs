//! A finished RI map in the shape the writers need, independent of how the grid
//! that produced it was stored.

/// What a cell holds. Mirrors `ri_core::CellState` without its payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CellKind {
    /// No point fell in the cell.
    #[default]
    Empty,
    /// Fewer than `min_points` points: the RI is not trustworthy, so it has none.
    TooFew,
    /// Enough points for an RI.
    Valid,
}

impl CellKind {
    /// The word used in CSV and JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            CellKind::Empty => "empty",
            CellKind::TooFew => "too_few",
            CellKind::Valid => "valid",
        }
    }

    /// The code used in the GeoTIFF state band (0 empty, 1 too few, 2 valid).
    pub fn code(self) -> u8 {
        match self {
            CellKind::Empty => 0,
            CellKind::TooFew => 1,
            CellKind::Valid => 2,
        }
    }
}

/// One cell's read-out. Floats are NaN where the cell has no such value (mean needs
/// one point, σ two, RI `min_points`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellRecord {
    /// Points in the cell.
    pub count: u32,
    /// Mean elevation relative to `MapLayers::elevation_origin_m`.
    pub mean_m: f64,
    /// Sample standard deviation (n − 1) of the elevations.
    pub std_m: f64,
    /// Roughness index σ / h.
    pub ri: f64,
    /// Empty, too few or valid.
    pub kind: CellKind,
}

impl Default for CellRecord {
    fn default() -> Self {
        CellRecord {
            count: 0,
            mean_m: f64::NAN,
            std_m: f64::NAN,
            ri: f64::NAN,
            kind: CellKind::Empty,
        }
    }
}

/// A grid of cells in the input's own coordinates.
///
/// Cell `(col, row)` covers x ∈ [corner_x + col·s, corner_x + (col+1)·s) and
/// y ∈ [corner_y + row·s, …); `cells` is row-major (`row * cols + col`), row 0 at the
/// smallest y. Writers that draw pictures put the largest y at the top (north up).
#[derive(Debug, Clone, PartialEq)]
pub struct MapLayers {
    /// Cells along x.
    pub cols: u32,
    /// Cells along y.
    pub rows: u32,
    /// Cell edge length.
    pub cell_size_m: f64,
    /// World (x, y) of the outer corner of cell (0, 0), in f64.
    pub corner_m: [f64; 2],
    /// Added to every `mean_m` to give the input's own elevation.
    pub elevation_origin_m: f64,
    /// Vehicle ground clearance h used for the RI.
    pub clearance_m: f64,
    /// Points a cell needs to be valid.
    pub min_points: u32,
    /// Row-major cells, `cols * rows` of them.
    pub cells: Vec<CellRecord>,
}

impl MapLayers {
    /// An all-empty map.
    pub fn empty(cols: u32, rows: u32, cell_size_m: f64, corner_m: [f64; 2]) -> Self {
        MapLayers {
            cols,
            rows,
            cell_size_m,
            corner_m,
            elevation_origin_m: 0.0,
            clearance_m: 0.09,
            min_points: 30,
            cells: vec![CellRecord::default(); cols as usize * rows as usize],
        }
    }

    /// The cell at `(col, row)`.
    pub fn cell(&self, col: u32, row: u32) -> Option<&CellRecord> {
        if col >= self.cols || row >= self.rows {
            return None;
        }
        self.cells
            .get(row as usize * self.cols as usize + col as usize)
    }

    /// World (x, y) of the centre of cell `(col, row)`.
    pub fn cell_center_m(&self, col: u32, row: u32) -> [f64; 2] {
        [
            self.corner_m[0] + (f64::from(col) + 0.5) * self.cell_size_m,
            self.corner_m[1] + (f64::from(row) + 0.5) * self.cell_size_m,
        ]
    }

    /// Width and height of the map in metres.
    pub fn extent_m(&self) -> [f64; 2] {
        [
            f64::from(self.cols) * self.cell_size_m,
            f64::from(self.rows) * self.cell_size_m,
        ]
    }

    /// Reads a finished `ri_core` grid. `origin_m` is the world position of the grid's
    /// map frame (the point cloud's f64 origin), added back here in f64.
    pub fn from_grid<S: ri_core::CellStorage>(grid: &ri_core::Grid<S>, origin_m: [f64; 3]) -> Self {
        use ri_core::{Accumulator, CellState};
        let g = grid.geometry();
        let corner = g.origin_m();
        let mut map = MapLayers {
            cols: g.cols(),
            rows: g.rows(),
            cell_size_m: f32_to_f64_shortest(g.cell_size_m()),
            corner_m: [
                origin_m[0] + f64::from(corner[0]),
                origin_m[1] + f64::from(corner[1]),
            ],
            elevation_origin_m: origin_m[2],
            clearance_m: f32_to_f64_shortest(grid.config().clearance_m),
            min_points: grid.config().min_points,
            cells: Vec::with_capacity(g.cell_count()),
        };
        for row in 0..g.rows() {
            for col in 0..g.cols() {
                let acc = grid.accumulator(col, row);
                // Too-few cells still have a mean (and σ from two points on): worth
                // showing in the CSV even though they get no RI.
                let mean_m = acc
                    .and_then(|a| a.mean_elevation_m())
                    .map_or(f64::NAN, f64::from);
                let std_m = acc
                    .and_then(|a| a.roughness_std_m())
                    .map_or(f64::NAN, f64::from);
                let rec = match grid.cell(col, row) {
                    Some(CellState::Valid { ri, n, .. }) => CellRecord {
                        count: n,
                        mean_m,
                        std_m,
                        ri: f64::from(ri),
                        kind: CellKind::Valid,
                    },
                    Some(CellState::TooFew { n }) => CellRecord {
                        count: n,
                        mean_m,
                        std_m,
                        ri: f64::NAN,
                        kind: CellKind::TooFew,
                    },
                    _ => CellRecord::default(),
                };
                map.cells.push(rec);
            }
        }
        map
    }

    /// Counts and RI statistics over the valid cells.
    pub fn stats(&self) -> RiStats {
        RiStats::of(self)
    }
}

/// The f64 a person meant when they typed the f32 (0.09, not 0.0900000035…): the
/// shortest decimal that round-trips the f32, read back as f64.
fn f32_to_f64_shortest(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(f64::from(v))
}

/// Summary numbers of a map.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct RiStats {
    /// Cells with an RI.
    pub valid_cells: u64,
    /// Cells with points but fewer than `min_points`.
    pub too_few_cells: u64,
    /// Cells without points.
    pub empty_cells: u64,
    /// Mean RI over valid cells (None without any).
    pub ri_mean: Option<f64>,
    /// 95th percentile (nearest rank) of the valid cells' RI.
    pub ri_p95: Option<f64>,
    /// Largest RI.
    pub ri_max: Option<f64>,
    /// Median points per cell that received any.
    pub median_points_per_occupied_cell: Option<u32>,
}

impl RiStats {
    /// Statistics of one map.
    pub fn of(map: &MapLayers) -> Self {
        let mut s = RiStats::default();
        let mut ri: Vec<f64> = Vec::new();
        let mut counts: Vec<u32> = Vec::new();
        for c in &map.cells {
            match c.kind {
                CellKind::Empty => s.empty_cells += 1,
                CellKind::TooFew => s.too_few_cells += 1,
                CellKind::Valid => {
                    s.valid_cells += 1;
                    if c.ri.is_finite() {
                        ri.push(c.ri);
                    }
                }
            }
            if c.count > 0 {
                counts.push(c.count);
            }
        }
        if !ri.is_empty() {
            ri.sort_by(f64::total_cmp);
            s.ri_mean = Some(ri.iter().sum::<f64>() / ri.len() as f64);
            s.ri_p95 = Some(percentile_sorted(&ri, 0.95));
            s.ri_max = ri.last().copied();
        }
        if !counts.is_empty() {
            counts.sort_unstable();
            s.median_points_per_occupied_cell = counts.get(counts.len() / 2).copied();
        }
        s
    }
}

/// Nearest-rank percentile of sorted data (`q` in [0, 1]); NaN when empty.
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentile() {
        let v: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(percentile_sorted(&v, 0.95), 19.0);
        assert_eq!(percentile_sorted(&v, 1.0), 20.0);
        assert_eq!(percentile_sorted(&v, 0.0), 1.0);
        assert!(percentile_sorted(&[], 0.5).is_nan());
    }
}
