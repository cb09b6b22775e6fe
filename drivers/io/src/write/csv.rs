//! The per-cell CSV table.

use crate::map::{CellKind, MapLayers};
use std::fmt::Write as _;

/// The CSV header line (without the newline).
pub const CSV_HEADER: &str = "col,row,x_m,y_m,count,mean_m,std_m,ri,state";

/// One row per cell, row-major from the smallest y. `x_m`, `y_m` are the cell centre
/// and `mean_m` the mean elevation, all in the input's own coordinates (the f64
/// origin added back). A value the cell does not have is an empty field, which
/// spreadsheet tools and pandas read as missing.
pub fn write_csv(map: &MapLayers) -> Vec<u8> {
    let mut s = String::with_capacity(64 * map.cells.len() + 64);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for row in 0..map.rows {
        for col in 0..map.cols {
            let Some(c) = map.cell(col, row) else {
                continue;
            };
            let [x, y] = map.cell_center_m(col, row);
            // Millimetres for positions and elevations, more digits for σ and RI,
            // whose values are small.
            let _ = write!(s, "{col},{row},{x:.3},{y:.3},{},", c.count);
            if c.mean_m.is_finite() {
                let _ = write!(s, "{:.4}", map.elevation_origin_m + f64::from(c.mean_m));
            }
            s.push(',');
            if c.std_m.is_finite() {
                let _ = write!(s, "{:.6}", c.std_m);
            }
            s.push(',');
            if c.kind == CellKind::Valid && c.ri.is_finite() {
                let _ = write!(s, "{:.6}", c.ri);
            }
            s.push(',');
            s.push_str(c.kind.as_str());
            s.push('\n');
        }
    }
    s.into_bytes()
}
