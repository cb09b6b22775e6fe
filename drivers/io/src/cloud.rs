//! The point cloud a reader returns: f32 points relative to an f64 local origin.

use std::fmt;
use std::str::FromStr;

/// Which input axis points up (along gravity, the elevation axis of the RI).
///
/// Surveys (LAS) are z-up; many PLY/graphics files and the SR4000 camera frame are
/// y-up. The remap is a cyclic permutation of the axes so the frame stays
/// right-handed: the up axis becomes z and the other two keep their cyclic order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpAxis {
    /// x is up: (x, y, z) → (y, z, x).
    X,
    /// y is up: (x, y, z) → (z, x, y).
    Y,
    /// z is up (no change).
    #[default]
    Z,
}

impl UpAxis {
    /// Maps an input point to the map frame (x, y horizontal, z up).
    pub fn remap(self, p: [f64; 3]) -> [f64; 3] {
        match self {
            UpAxis::X => [p[1], p[2], p[0]],
            UpAxis::Y => [p[2], p[0], p[1]],
            UpAxis::Z => p,
        }
    }
}

impl FromStr for UpAxis {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" => Ok(UpAxis::X),
            "y" => Ok(UpAxis::Y),
            "z" => Ok(UpAxis::Z),
            other => Err(format!("unknown up axis {other:?} (expected x, y or z)")),
        }
    }
}

impl fmt::Display for UpAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            UpAxis::X => "x",
            UpAxis::Y => "y",
            UpAxis::Z => "z",
        })
    }
}

/// GeoTIFF georeferencing keys carried over from a LAS file's `LASF_Projection` VLRs.
///
/// LAS stores its CRS in exactly the GeoTIFF key layout, so passing these through
/// lets a GeoTIFF map land on the same CRS as the survey without a projection library.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GeoKeys {
    /// GeoKeyDirectoryTag (34735) contents.
    pub directory: Vec<u16>,
    /// GeoDoubleParamsTag (34736) contents.
    pub doubles: Vec<f64>,
    /// GeoAsciiParamsTag (34737) contents.
    pub ascii: String,
}

impl GeoKeys {
    /// GeoTIFF keys for an OGC WKT CRS (WKT1 or WKT2) that names its EPSG code at its
    /// top level (`AUTHORITY["EPSG","32633"]` or `ID["EPSG",32633]`): a projected or a
    /// geographic CRS, or the horizontal part of a compound one. The WKT itself goes
    /// into the citation. `None` when the WKT names no EPSG code: GeoTIFF 1.1 cannot
    /// carry an arbitrary WKT, and guessing a CRS would be worse than none.
    pub fn from_wkt(wkt: &str) -> Option<GeoKeys> {
        let (kind, body) = wkt_node(wkt.trim())?;
        let (kind, body) = match kind.as_str() {
            // A compound CRS: its first child is the horizontal CRS.
            "COMPD_CS" | "COMPOUNDCRS" => wkt_children(body).into_iter().find_map(|c| {
                wkt_node(c).filter(|(k, _)| k.contains("PROJ") || k.contains("GEOG"))
            })?,
            _ => (kind, body),
        };
        let key = match kind.as_str() {
            "PROJCS" | "PROJCRS" | "PROJECTEDCRS" => (3072, 1),
            "GEOGCS" | "GEOGCRS" | "GEOGRAPHICCRS" | "GEODCRS" => (2048, 2),
            _ => return None,
        };
        let code = wkt_children(body).into_iter().rev().find_map(|c| {
            let (k, b) = wkt_node(c)?;
            if k != "AUTHORITY" && k != "ID" {
                return None;
            }
            let parts = wkt_children(b);
            let name = parts.first()?.trim().trim_matches('"');
            if !name.eq_ignore_ascii_case("EPSG") {
                return None;
            }
            parts.get(1)?.trim().trim_matches('"').parse::<u16>().ok()
        })?;
        let citation = format!("{}|", wkt.trim());
        Some(GeoKeys {
            directory: vec![
                1,
                1,
                0,
                3,
                1024,
                0,
                1,
                key.1,
                1026,
                34737,
                citation.len() as u16,
                0,
                key.0,
                0,
                1,
                code,
            ],
            doubles: Vec::new(),
            ascii: citation,
        })
    }

    /// The EPSG code of the projected (3072) or else geographic (2048) CRS, if any.
    pub fn epsg(&self) -> Option<u16> {
        let entries = self.directory.get(4..)?;
        let mut found = None;
        for e in entries.chunks_exact(4) {
            // Location 0 means the value is stored inline in the entry.
            if e[1] == 0 && (1..32767).contains(&e[3]) {
                if e[0] == 3072 {
                    return Some(e[3]);
                }
                if e[0] == 2048 {
                    found = Some(e[3]);
                }
            }
        }
        found
    }
}

/// `KEYWORD[body]` → (KEYWORD upper-cased, body); `None` if `s` is not one node.
fn wkt_node(s: &str) -> Option<(String, &str)> {
    let s = s.trim();
    let open = s.find(['[', '('])?;
    let close = s.rfind([']', ')'])?;
    (close > open).then(|| (s[..open].trim().to_ascii_uppercase(), &s[open + 1..close]))
}

/// The comma-separated children of a WKT node body, at depth 0 (quotes respected).
fn wkt_children(body: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut depth, mut quoted, mut start) = (0i32, false, 0);
    for (i, ch) in body.char_indices() {
        match ch {
            '"' => quoted = !quoted,
            '[' | '(' if !quoted => depth += 1,
            ']' | ')' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                parts.push(&body[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&body[start..]);
    parts
}

/// Points read from a file, ready for a grid.
///
/// Coordinates in `xyz_m` are f32, interleaved x, y, z, in the map frame (z up) and
/// relative to `origin_m`. The origin is chosen in f64 *before* any value becomes f32:
/// a UTM northing of 5 274 357 m has an f32 spacing of 0.5 m, which would wipe out
/// the centimetre-scale roughness the RI measures.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// Map-frame (after the up-axis remap) world coordinates of the local origin.
    pub origin_m: [f64; 3],
    /// Interleaved x, y, z relative to `origin_m`.
    pub xyz_m: Vec<f32>,
    /// Smallest world coordinate of the points kept (x, y, z).
    pub min_m: [f64; 3],
    /// Largest world coordinate of the points kept (x, y, z).
    pub max_m: [f64; 3],
    /// Points dropped because a coordinate was NaN or infinite (PCL writes NaN for
    /// missing returns in organised clouds).
    pub non_finite: u64,
    /// Points dropped because their elevation is outside
    /// [`crate::survey::DEFAULT_Z_RANGE_M`] (nodata values, outliers): kept, one such
    /// point would move the origin and the extent far from the data.
    pub elevation_out_of_range: u64,
    /// GeoTIFF CRS keys, when the input carried them (LAS/LAZ).
    pub geo_keys: Option<GeoKeys>,
}

impl PointCloud {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.xyz_m.len() / 3
    }

    /// True when no point was kept.
    pub fn is_empty(&self) -> bool {
        self.xyz_m.is_empty()
    }

    /// World (input) coordinates of point `i`, in f64.
    pub fn point_world_m(&self, i: usize) -> Option<[f64; 3]> {
        let p = self.xyz_m.get(3 * i..3 * i + 3)?;
        Some([
            self.origin_m[0] + f64::from(p[0]),
            self.origin_m[1] + f64::from(p[1]),
            self.origin_m[2] + f64::from(p[2]),
        ])
    }

    /// Builds a cloud from world points in f64, choosing the origin and dropping
    /// non-finite points.
    ///
    /// The origin is the centre of the bounding box rounded to whole metres: the
    /// centre halves the largest magnitude an f32 must hold (so a 10 km survey still
    /// keeps ~0.5 mm), and whole metres keep the numbers readable in a debugger.
    pub fn from_world_points(points: &[[f64; 3]], up: UpAxis, geo_keys: Option<GeoKeys>) -> Self {
        let [z_lo, z_hi] = crate::survey::DEFAULT_Z_RANGE_M;
        let mut min_m = [f64::INFINITY; 3];
        let mut max_m = [f64::NEG_INFINITY; 3];
        let mut non_finite = 0u64;
        let mut elevation_out_of_range = 0u64;
        let mut kept = 0usize;
        let keep = |q: &[f64; 3]| (z_lo..=z_hi).contains(&q[2]);
        for p in points {
            if p.iter().all(|v| v.is_finite()) {
                let q = up.remap(*p);
                if !keep(&q) {
                    elevation_out_of_range += 1;
                    continue;
                }
                for a in 0..3 {
                    min_m[a] = min_m[a].min(q[a]);
                    max_m[a] = max_m[a].max(q[a]);
                }
                kept += 1;
            } else {
                non_finite += 1;
            }
        }
        if kept == 0 {
            return PointCloud {
                non_finite,
                elevation_out_of_range,
                geo_keys,
                ..PointCloud::default()
            };
        }
        let origin_m = [0, 1, 2].map(|a| (0.5 * (min_m[a] + max_m[a])).round());
        let mut xyz_m = Vec::with_capacity(kept * 3);
        for p in points {
            if p.iter().all(|v| v.is_finite()) {
                let q = up.remap(*p);
                if !keep(&q) {
                    continue;
                }
                // The subtraction happens in f64; only the small remainder is rounded.
                xyz_m.push((q[0] - origin_m[0]) as f32);
                xyz_m.push((q[1] - origin_m[1]) as f32);
                xyz_m.push((q[2] - origin_m[2]) as f32);
            }
        }
        PointCloud {
            origin_m,
            xyz_m,
            min_m,
            max_m,
            non_finite,
            elevation_out_of_range,
            geo_keys,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remap_keeps_right_handedness() {
        // e_x × e_y = e_z must hold after the remap for each choice of up axis.
        for up in [UpAxis::X, UpAxis::Y, UpAxis::Z] {
            let ex = up.remap([1.0, 0.0, 0.0]);
            let ey = up.remap([0.0, 1.0, 0.0]);
            let ez = up.remap([0.0, 0.0, 1.0]);
            let cross = [
                ex[1] * ey[2] - ex[2] * ey[1],
                ex[2] * ey[0] - ex[0] * ey[2],
                ex[0] * ey[1] - ex[1] * ey[0],
            ];
            assert_eq!(cross, ez, "{up}");
        }
        assert_eq!(UpAxis::Y.remap([1.0, 2.0, 3.0])[2], 2.0);
        assert_eq!(UpAxis::X.remap([1.0, 2.0, 3.0])[2], 1.0);
    }

    #[test]
    fn origin_keeps_millimetres() {
        let pts = [
            [273_357.001, 5_274_357.002, 789.003],
            [273_643.999, 5_274_643.998, 829.997],
        ];
        let c = PointCloud::from_world_points(&pts, UpAxis::Z, None);
        for (i, p) in pts.iter().enumerate() {
            let w = c.point_world_m(i).unwrap();
            for a in 0..3 {
                assert!((w[a] - p[a]).abs() < 1e-4, "{w:?} vs {p:?}");
            }
        }
    }

    #[test]
    fn a_nodata_elevation_moves_neither_origin_nor_extent() {
        // A 4 m patch near z = 0 plus one -99999 (a common nodata value).
        let mut pts: Vec<[f64; 3]> = (0..100)
            .map(|i| [f64::from(i % 10) * 0.4, f64::from(i / 10) * 0.4, 0.01])
            .collect();
        pts.push([1.0, 1.0, -99_999.0]);
        let c = PointCloud::from_world_points(&pts, UpAxis::Z, None);
        assert_eq!(c.len(), 100);
        assert_eq!(c.elevation_out_of_range, 1);
        assert_eq!(c.min_m[2], 0.01);
        assert_eq!(c.origin_m[2], 0.0);
    }

    #[test]
    fn wkt_crs_gives_its_epsg_code() {
        let wkt1 = r#"PROJCS["WGS 84 / UTM zone 33N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563,AUTHORITY["EPSG","7030"]],AUTHORITY["EPSG","6326"]],AUTHORITY["EPSG","4326"]],PROJECTION["Transverse_Mercator"],UNIT["metre",1,AUTHORITY["EPSG","9001"]],AUTHORITY["EPSG","32633"]]"#;
        let k = GeoKeys::from_wkt(wkt1).unwrap();
        assert_eq!(k.epsg(), Some(32633));
        let wkt2 = r#"PROJCRS["ETRS89 / UTM zone 32N",BASEGEOGCRS["ETRS89",DATUM["European Terrestrial Reference System 1989",ELLIPSOID["GRS 1980",6378137,298.257222101]],ID["EPSG",4258]],CONVERSION["UTM zone 32N",METHOD["Transverse Mercator",ID["EPSG",9807]]],CS[Cartesian,2],ID["EPSG",25832]]"#;
        assert_eq!(GeoKeys::from_wkt(wkt2).unwrap().epsg(), Some(25832));
        let compound = format!(
            r#"COMPD_CS["UTM 33N + height",{wkt1},VERT_CS["EGM96",AUTHORITY["EPSG","5773"]]]"#
        );
        assert_eq!(GeoKeys::from_wkt(&compound).unwrap().epsg(), Some(32633));
        let geog = r#"GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563]],AUTHORITY["EPSG","4326"]]"#;
        assert_eq!(GeoKeys::from_wkt(geog).unwrap().epsg(), Some(4326));
        assert_eq!(
            GeoKeys::from_wkt(r#"PROJCS["local",UNIT["metre",1]]"#),
            None
        );
    }

    #[test]
    fn non_finite_points_are_counted_and_dropped() {
        let pts = [
            [0.0, 0.0, 0.0],
            [f64::NAN, 1.0, 1.0],
            [1.0, f64::INFINITY, 0.0],
        ];
        let c = PointCloud::from_world_points(&pts, UpAxis::Z, None);
        assert_eq!(c.len(), 1);
        assert_eq!(c.non_finite, 2);
    }
}
