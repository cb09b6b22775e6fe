//! The per-cell CSV table.

use crate::map::{CellKind, MapLayers};
use std::fmt::Write as _;

/// The CSV header line (without the newline).
pub const CSV_HEADER: &str = "col,row,x_m,y_m,count,mean_m,std_m,ri,state";

/// A coordinate rounded to the nanometre, without trailing zeros (1000.1, not
/// 1000.1000000000001 from `corner + (col + ½)·s`).
fn nm(v: f64) -> String {
    let s = format!("{v:.9}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.').unwrap_or(s).to_owned()
}

/// One row per cell, row-major from the smallest y. `x_m`, `y_m` are the cell centre
/// and `mean_m` the mean elevation, all in the input's own coordinates (the f64
/// origin added back). A value the cell does not have is an empty field, which
/// spreadsheet tools and pandas read as missing.
pub fn write_csv(map: &MapLayers) -> Vec<u8> {
    let mut s = String::with_capacity(64 * map.cells.len() + 64);
    s.push_str(CSV_HEADER);
    s.push('\n');
    // Cell centres to the nanometre (they are derived, not stored), formatted once per
    // column and per row; mean, σ and RI in the shortest form that reads back as the
    // same f64.
    let xs: Vec<String> = (0..map.cols)
        .map(|col| nm(map.cell_center_m(col, 0)[0]))
        .collect();
    for row in 0..map.rows {
        let y = nm(map.cell_center_m(0, row)[1]);
        for (col, x) in (0..map.cols).zip(&xs) {
            let Some(c) = map.cell(col, row) else {
                continue;
            };
            let _ = write!(s, "{col},{row},{x},{y},{},", c.count);
            if c.mean_m.is_finite() {
                let _ = write!(s, "{}", map.elevation_origin_m + c.mean_m);
            }
            s.push(',');
            if c.std_m.is_finite() {
                let _ = write!(s, "{}", c.std_m);
            }
            s.push(',');
            if c.kind == CellKind::Valid && c.ri.is_finite() {
                let _ = write!(s, "{}", c.ri);
            }
            s.push(',');
            s.push_str(c.kind.as_str());
            s.push('\n');
        }
    }
    s.into_bytes()
}
