//! Exact half-open binning of world coordinates on a lattice of whole cells, in `f64`.
//!
//! A survey's cells are `[k·s, (k + 1)·s)` in the input's own coordinates (UTM metres,
//! say), `k` an integer, so maps of neighbouring files share cell edges like GIS
//! rasters do. Deciding the cell in `f32`, or as `floor(x / s)` in `f64`, puts points
//! that lie *on* an edge in the wrong cell: `1000.2 / 0.2` is `5000.999999999999` in
//! binary floating point, although the decimal 1000.2 is exactly on the edge of cell
//! 5001. Every real coordinate is a short decimal (LAS stores integers times a decimal
//! scale, text files print a few decimals), so a point that differs from an edge by
//! no more than the rounding of its own parse is *on* the edge: [`Lattice::index_of`]
//! treats anything within a few units in the last place of an edge as on it. Points
//! that are truly closer than that to an edge would need 15+ significant digits, which
//! no survey has.
//!
//! ```
//! use ri_core::Lattice;
//! let lattice = Lattice::new(0.2).unwrap();
//! // 1000.0, 1000.2, …, 1001.0: one point per cell, each on its cell's lower edge.
//! let cells: Vec<i64> = (0..=5)
//!     .map(|i| lattice.index_of(1000.0 + 0.2 * i as f64).unwrap())
//!     .collect();
//! assert_eq!(cells, [5000, 5001, 5002, 5003, 5004, 5005]);
//! // Just below an edge is the cell below.
//! assert_eq!(lattice.index_of(1000.19), Some(5000));
//! ```

use core::fmt;

/// Relative distance from an edge within which a coordinate is *on* the edge: 8 half
/// units in the last place. A decimal parsed to `f64` is off by at most half a unit,
/// and the edge `k · s` by a little more (the rounding of `s` and of the product).
const EDGE_SNAP_REL: f64 = 8.0 * f64::EPSILON / 2.0;

/// Largest |coordinate / cell size| handled: beyond 2^52 an `f64` cannot tell
/// neighbouring cells apart.
const MAX_INDEX_ABS: f64 = 4_503_599_627_370_496.0;

/// A lattice of square cells of one size, with edges at whole multiples of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    cell_size_m: f64,
    /// 1 / cell size: a multiply per coordinate instead of a divide. Its rounding is
    /// far inside the edge tolerance, so the cell found is the same.
    cells_per_m: f64,
}

/// Why a [`Lattice`] was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LatticeError;

impl fmt::Display for LatticeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("cell size must be finite and > 0 (metres)")
    }
}

impl core::error::Error for LatticeError {}

impl Lattice {
    /// A lattice of `cell_size_m` cells; finite and > 0.
    pub fn new(cell_size_m: f64) -> Result<Self, LatticeError> {
        if cell_size_m.is_finite() && cell_size_m > 0.0 {
            Ok(Self {
                cell_size_m,
                cells_per_m: 1.0 / cell_size_m,
            })
        } else {
            Err(LatticeError)
        }
    }

    /// The cell edge length (metres).
    pub const fn cell_size_m(&self) -> f64 {
        self.cell_size_m
    }

    /// The lower edge of cell `k`: `k · s`.
    pub fn edge_m(&self, k: i64) -> f64 {
        k as f64 * self.cell_size_m
    }

    /// The cell `k` with `k·s ≤ x < (k + 1)·s`, counting a coordinate within rounding
    /// of an edge as on it; `None` for a non-finite `x` or one too far out for `f64`
    /// to separate cells.
    #[inline]
    pub fn index_of(&self, x_m: f64) -> Option<i64> {
        let q = x_m * self.cells_per_m;
        if q.is_nan() || q.abs() >= MAX_INDEX_ABS {
            return None;
        }
        let floor = floor_i64(q);
        // Most points are nowhere near an edge: then floor is the answer. "Near" is
        // generous (2^-40 of |q| plus 2^-30 cells, far beyond the rounding of q) so
        // the careful test below sees every point it could change.
        let frac = q - floor as f64;
        let near = q.abs() * (1.0 / 1_099_511_627_776.0) + 1.0 / 1_073_741_824.0;
        if frac > near && frac < 1.0 - near {
            return Some(floor);
        }
        let nearest = floor_i64(q + 0.5);
        let edge = nearest as f64 * self.cell_size_m;
        let tolerance = EDGE_SNAP_REL * x_m.abs().max(edge.abs());
        Some(if (x_m - edge).abs() <= tolerance {
            nearest
        } else {
            // Away from every edge by more than the rounding of q, so floor is exact.
            floor_i64(q)
        })
    }

    /// The cells a half-open window `[lo, hi)` touches, snapped outward to whole cells:
    /// `(first, end)` with `end` exclusive, so `[0, 0.3)` at 0.2 m is cells 0 and 1.
    /// `None` when the window is empty or not finite.
    pub fn cells_covering(&self, lo_m: f64, hi_m: f64) -> Option<(i64, i64)> {
        if lo_m.is_nan() || hi_m.is_nan() || lo_m >= hi_m {
            return None;
        }
        let first = self.index_of(lo_m)?;
        let last_edge = self.index_of(hi_m)?;
        // `hi` itself is outside the window: if it is on an edge, that cell is not
        // needed.
        let end = if self.on_edge(hi_m, last_edge) {
            last_edge
        } else {
            last_edge + 1
        };
        Some((first, end.max(first + 1)))
    }

    fn on_edge(&self, x_m: f64, k: i64) -> bool {
        let edge = self.edge_m(k);
        (x_m - edge).abs() <= EDGE_SNAP_REL * x_m.abs().max(edge.abs())
    }
}

/// `floor` of |q| < 2^52 by truncation (one instruction, no libm call): the integer
/// part is exact in f64 there.
#[inline]
fn floor_i64(q: f64) -> i64 {
    let t = q as i64;
    if (t as f64) > q {
        t - 1
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::format;

    #[test]
    fn lattice_points_fill_one_per_cell() {
        let l = Lattice::new(0.2).unwrap();
        for i in 0..=5 {
            let x = 1000.0 + 0.2 * f64::from(i);
            assert_eq!(l.index_of(x), Some(5000 + i64::from(i)), "x = {x}");
        }
        // The same lattice parsed from text, as a reader sees it.
        for (i, s) in ["1000.0", "1000.2", "1000.4", "1000.6", "1000.8", "1001.0"]
            .iter()
            .enumerate()
        {
            let x: f64 = s.parse().unwrap();
            assert_eq!(l.index_of(x), Some(5000 + i as i64), "x = {s}");
        }
    }

    #[test]
    fn integer_records_bin_like_integers() {
        // LAS: x = X · 0.01 + offset; 0.2 m cells are 20 record units.
        let l = Lattice::new(0.2).unwrap();
        let offset = 273_000.0;
        let span: i64 = if cfg!(miri) { 500 } else { 50_000 };
        for raw in -span..span {
            let x = raw as f64 * 0.01 + offset;
            let exact = (raw + 27_300_000).div_euclid(20);
            assert_eq!(l.index_of(x), Some(exact), "raw = {raw}");
        }
    }

    #[test]
    fn decimals_bin_like_exact_rational_arithmetic() {
        // x = m / 10^d and s = c / 10^e as a person writes them; the exact cell is
        // floor(m · 10^e / (c · 10^d)) in integers. Coordinates up to UTM northings,
        // a third of them exactly on an edge.
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let sizes: [(i128, u32); 12] = [
            (5, 2),
            (1, 1),
            (2, 1),
            (25, 2),
            (5, 1),
            (1, 0),
            (2, 0),
            (5, 0),
            (3, 1),
            (7, 1),
            (15, 2),
            (3, 2),
        ];
        // Miri interprets every instruction: a few hundred cases there, all natively.
        let cases = if cfg!(miri) { 300 } else { 200_000 };
        for _ in 0..cases {
            let (c, e) = sizes[(next() % 12) as usize];
            let d = (next() % 4) as u32;
            let scale = 10_i128.pow(d);
            let mut m = (next() % 10_000_000_000) as i128 - 3_000_000_000;
            if next() % 3 == 0 {
                // Snap m onto a cell edge: m · 10^e divisible by c · 10^d.
                let unit = c * scale;
                let num = m * 10_i128.pow(e);
                m = (num - num.rem_euclid(unit)) / 10_i128.pow(e);
            }
            let exact = (m * 10_i128.pow(e)).div_euclid(c * scale) as i64;
            let x: f64 = format!("{m}e-{d}").parse().unwrap();
            let s: f64 = format!("{c}e-{e}").parse().unwrap();
            let l = Lattice::new(s).unwrap();
            assert_eq!(l.index_of(x), Some(exact), "x = {m}e-{d}, s = {c}e-{e}");
        }
    }

    #[test]
    fn negative_and_tiny_coordinates() {
        let l = Lattice::new(0.5).unwrap();
        assert_eq!(l.index_of(-0.0), Some(0));
        assert_eq!(l.index_of(-1e-20), Some(-1));
        assert_eq!(l.index_of(-0.5), Some(-1));
        assert_eq!(l.index_of(-0.49), Some(-1));
        assert_eq!(l.index_of(-0.51), Some(-2));
        assert_eq!(l.index_of(f64::NAN), None);
        assert_eq!(l.index_of(f64::INFINITY), None);
        assert_eq!(l.index_of(1e300), None);
    }

    #[test]
    fn windows_snap_outward() {
        let l = Lattice::new(0.2).unwrap();
        assert_eq!(l.cells_covering(0.0, 0.3), Some((0, 2)));
        assert_eq!(l.cells_covering(0.0, 0.4), Some((0, 2)));
        assert_eq!(l.cells_covering(0.1, 0.2), Some((0, 1)));
        assert_eq!(l.cells_covering(0.4, 6.4), Some((2, 32)));
        assert_eq!(l.cells_covering(0.3, 0.3), None);
        assert_eq!(l.cells_covering(f64::NAN, 1.0), None);
    }

    #[test]
    fn bad_cell_sizes_are_refused() {
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(Lattice::new(s), Err(LatticeError));
        }
    }
}
