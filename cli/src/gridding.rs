//! Point cloud → runtime-sized `ri_core` grid → `MapLayers`.

use crate::error::CliError;
use ri_core::{Accumulator, Config, GridView, IngestStats};
use ri_io::{MapLayers, PointCloud};

/// Beyond this many cells the grid's memory (16 bytes a `Welford` cell, 52 a
/// `PlaneFit` one) and the pictures get unreasonable for a desktop tool: 25 M cells is
/// 400 MB (1.3 GB detrended).
pub const MAX_CELLS: u64 = 25_000_000;

/// Points ingested per call, so the progress bar moves on big files.
const CHUNK_POINTS: usize = 1 << 18;

/// A grid placement in world (input) coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldGrid {
    /// World x, y of cell (0, 0)'s outer corner.
    pub corner_m: [f64; 2],
    /// Columns along x.
    pub cols: u32,
    /// Rows along y.
    pub rows: u32,
}

/// Parses `xmin,ymin,xmax,ymax`.
pub fn parse_bounds(s: &str) -> Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected xmin,ymin,xmax,ymax as numbers, got {s:?}"))?;
    match v[..] {
        [x0, y0, x1, y1]
            if [x0, y0, x1, y1].iter().all(|c| c.is_finite()) && x1 > x0 && y1 > y0 =>
        {
            Ok([x0, y0, x1, y1])
        }
        _ => Err(format!(
            "expected xmin,ymin,xmax,ymax with xmax > xmin and ymax > ymin, got {s:?}"
        )),
    }
}

/// Where the grid goes: `bounds` exactly when given, else the data's extent snapped
/// outward to whole multiples of the cell size in world coordinates, so maps of
/// neighbouring files share cell edges the way GIS rasters do.
pub fn place_grid(
    cloud: &PointCloud,
    cell_size_m: f64,
    bounds: Option<[f64; 4]>,
) -> Result<WorldGrid, CliError> {
    let (corner, far) = match bounds {
        Some([x0, y0, x1, y1]) => ([x0, y0], [x1, y1]),
        None => {
            let c = [
                (cloud.min_m[0] / cell_size_m).floor() * cell_size_m,
                (cloud.min_m[1] / cell_size_m).floor() * cell_size_m,
            ];
            // A point exactly on the far edge still needs a cell: hence floor + 1.
            let f = [
                c[0] + ((cloud.max_m[0] - c[0]) / cell_size_m).floor() * cell_size_m + cell_size_m,
                c[1] + ((cloud.max_m[1] - c[1]) / cell_size_m).floor() * cell_size_m + cell_size_m,
            ];
            (c, f)
        }
    };
    let cols = ((far[0] - corner[0]) / cell_size_m).ceil().max(1.0);
    let rows = ((far[1] - corner[1]) / cell_size_m).ceil().max(1.0);
    let cells = cols * rows;
    if !cells.is_finite() || cells > MAX_CELLS as f64 {
        return Err(CliError::GridTooLarge {
            cols: cols as u64,
            rows: rows as u64,
            cells: cells as u64,
            cell_size_m,
            limit: MAX_CELLS,
        });
    }
    Ok(WorldGrid {
        corner_m: corner,
        cols: cols as u32,
        rows: rows as u32,
    })
}

/// The RI parameters, checked by `ri_core`.
pub fn config(cell_size_m: f64, clearance_m: f64, min_points: u32) -> Result<Config, CliError> {
    let c = Config {
        cell_size_m: cell_size_m as f32,
        clearance_m: clearance_m as f32,
        min_points,
    };
    c.validate()
        .map_err(|e| CliError::Usage(format!("invalid RI settings: {e}")))?;
    Ok(c)
}

/// Bins every point of `cloud` into a grid of `A` cells at `place` and reads it out:
/// `Welford` for the paper's RI, `PlaneFit` for roughness about each cell's slope.
pub fn grid_cloud<A: Accumulator>(
    cloud: &PointCloud,
    config: Config,
    place: WorldGrid,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<(MapLayers, IngestStats), CliError> {
    let mut cells = vec![A::EMPTY; place.cols as usize * place.rows as usize];
    // The grid lives in the cloud's local frame; its corner is moved there in f64
    // before it becomes f32, like the points.
    let corner_local = [
        (place.corner_m[0] - cloud.origin_m[0]) as f32,
        (place.corner_m[1] - cloud.origin_m[1]) as f32,
    ];
    let mut grid =
        GridView::with_storage(&mut cells[..], place.cols, place.rows, config, corner_local)
            .map_err(|e| CliError::Usage(format!("cannot build the grid: {e}")))?;
    let mut stats = IngestStats::default();
    let total = cloud.len() as u64;
    let mut done = 0u64;
    for chunk in cloud.xyz_m.chunks(3 * CHUNK_POINTS) {
        stats += grid
            .ingest_xyz(chunk)
            .map_err(|e| CliError::Usage(format!("cannot ingest points: {e}")))?;
        done += (chunk.len() / 3) as u64;
        progress(done, total);
    }
    let map = MapLayers::from_grid(&grid, cloud.origin_m);
    Ok((map, stats))
}
