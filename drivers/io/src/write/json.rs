//! The JSON summary of a map.

use crate::map::{MapLayers, RiStats};
use serde::Serialize;

/// What `ri map --json` writes: where the grid is, how it was configured, what went
/// in and what came out.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MapSummary {
    /// The input file, as given.
    pub input: String,
    /// The input format name.
    pub format: String,
    /// Points read from the file.
    pub points_read: u64,
    /// Points the LAS classification filter (`--class`) dropped.
    pub class_filtered: u64,
    /// Points dropped as NaN / infinite.
    pub non_finite: u64,
    /// Points dropped for an elevation outside `--z-range` (nodata values, outliers).
    pub elevation_out_of_range: u64,
    /// Points outside the grid (`--bounds`).
    pub out_of_grid: u64,
    /// Points that reached a cell already holding `u32::MAX` points.
    pub cell_full: u64,
    /// Points that reached a cell.
    pub accepted: u64,
    /// Grid columns (along x).
    pub cols: u32,
    /// Grid rows (along y).
    pub rows: u32,
    /// Cell edge.
    pub cell_size_m: f64,
    /// Ground clearance h.
    pub clearance_m: f64,
    /// Points a valid cell needs.
    pub min_points: u32,
    /// World x, y of the grid's minimum corner.
    pub corner_m: [f64; 2],
    /// World x, y of the grid's maximum corner.
    pub far_corner_m: [f64; 2],
    /// EPSG code of the input's CRS, when the input carried one.
    pub epsg: Option<u16>,
    /// Cell counts and RI statistics.
    pub stats: RiStats,
    /// Worker threads that binned the points.
    pub threads: usize,
    /// The process's peak resident memory (bytes), where the OS reports it (Linux).
    pub peak_rss_bytes: Option<u64>,
    /// Wall-clock seconds for reading and gridding.
    pub elapsed_s: f64,
}

impl MapSummary {
    /// The geometry and statistics parts filled in from a map; the caller adds the
    /// input-side numbers.
    pub fn from_map(map: &MapLayers) -> Self {
        let [w, h] = map.extent_m();
        MapSummary {
            input: String::new(),
            format: String::new(),
            points_read: 0,
            class_filtered: 0,
            non_finite: 0,
            elevation_out_of_range: 0,
            out_of_grid: 0,
            cell_full: 0,
            accepted: 0,
            cols: map.cols,
            rows: map.rows,
            cell_size_m: map.cell_size_m,
            clearance_m: map.clearance_m,
            min_points: map.min_points,
            corner_m: map.corner_m,
            far_corner_m: [map.corner_m[0] + w, map.corner_m[1] + h],
            epsg: None,
            stats: map.stats(),
            threads: 1,
            peak_rss_bytes: None,
            elapsed_s: 0.0,
        }
    }
}

/// Pretty-printed JSON, newline-terminated.
pub fn summary_json(summary: &MapSummary) -> Vec<u8> {
    // Serialising plain numbers, strings and options cannot fail; an empty object is
    // the harmless fallback should serde_json ever disagree.
    let mut v = serde_json::to_vec_pretty(summary).unwrap_or_else(|_| b"{}".to_vec());
    v.push(b'\n');
    v
}
