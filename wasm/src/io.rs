//! The point-cloud readers of `ri-io` — the same code as the CLI's (feature `io`).

use js_sys::{Array, Float32Array, Object};
use ri_io::{Format, ReadOptions, UpAxis};
use wasm_bindgen::prelude::*;

use crate::js::set;

#[wasm_bindgen(typescript_custom_section)]
const TS_IO: &'static str = r#"
/** A point cloud read by `readCloud`. */
export interface CloudData {
  /** "LAS", "LAZ", "PCD", "PLY" or "XYZ". */
  format: string;
  /** Points, interleaved x, y, z, map frame (z up), relative to `originM`, m. */
  xyz: Float32Array;
  /** Number of points kept. */
  count: number;
  /** World coordinates of the local origin, m (f64: UTM-sized values survive). */
  originM: [number, number, number];
  /** Smallest world x, y, z of the points kept, m. */
  minM: [number, number, number];
  /** Largest world x, y, z of the points kept, m. */
  maxM: [number, number, number];
  /** Points dropped because a coordinate was NaN or infinite. */
  nonFinite: number;
}
"#;

fn triple(v: [f64; 3]) -> Array {
    v.iter().map(|&c| JsValue::from(c)).collect()
}

/// Reads a PLY (ascii/binary), PCD (ascii/binary/binary_compressed), XYZ text or
/// LAS/LAZ file from its bytes. The format comes from the content's signature, else
/// from `fileName`'s extension. `upAxis` ("x", "y" or "z", default "z") is the input
/// axis that points up. Throws an `Error` saying what is wrong with the file.
#[wasm_bindgen(js_name = readCloud, unchecked_return_type = "CloudData")]
pub fn read_cloud(
    bytes: &[u8],
    #[wasm_bindgen(js_name = fileName)] file_name: Option<String>,
    #[wasm_bindgen(js_name = upAxis)] up_axis: Option<String>,
) -> Result<JsValue, JsError> {
    let up_axis: UpAxis = match up_axis {
        Some(s) => s.parse().map_err(|e: String| JsError::new(&e))?,
        None => UpAxis::Z,
    };
    let format =
        Format::detect(file_name.as_deref(), bytes).map_err(|e| JsError::new(&e.to_string()))?;
    let cloud = ri_io::read_cloud(
        bytes,
        format,
        &ReadOptions {
            up_axis,
            ..ReadOptions::default()
        },
    )
    .map_err(|e| JsError::new(&e.to_string()))?;
    let o = Object::new();
    set(&o, "format", format.name());
    set(&o, "xyz", Float32Array::from(&cloud.xyz_m[..]));
    set(&o, "count", cloud.len() as f64);
    set(&o, "originM", triple(cloud.origin_m));
    set(&o, "minM", triple(cloud.min_m));
    set(&o, "maxM", triple(cloud.max_m));
    set(&o, "nonFinite", cloud.non_finite as f64);
    Ok(o.into())
}

// ---------------------------------------------------------------------------------
// Survey maps of files: the exact path of `ri map` (f64 world lattice, f64 cells).
// ---------------------------------------------------------------------------------

use std::sync::Arc;

use js_sys::{Float64Array, Function, Uint32Array, Uint8Array};
use ri_io::{MapError, MapOptions, PointSource, RiStats, SurveyMap};
use wasm_bindgen::JsCast;

/// A JS value for an error message: numbers as numbers ("0", "-1", "NaN").
fn describe(v: &JsValue) -> String {
    match v.as_f64() {
        Some(x) => format!("{x}"),
        None => crate::js::describe(v),
    }
}

#[wasm_bindgen(typescript_custom_section)]
const TS_SURVEY: &'static str = r#"
/** Options of `CloudFile.map` and `mapCloud`. Lengths are metres, in the file's own coordinates. */
export interface CloudMapOptions {
  /** Cell edge, > 0 m. Default 0.2. Cells are [k·s, (k + 1)·s) on the world lattice, as `ri map --cell`. */
  cellSize?: number;
  /** Ground clearance h, > 0 m: RI = σ / h. Default 0.09. */
  clearance?: number;
  /** Fewest points for a valid cell, an integer ≥ 2. Default 30. */
  minPoints?: number;
  /** The input axis that points up: "x", "y" or "z" (default). */
  upAxis?: "x" | "y" | "z";
  /** Elevations accepted [min, max] (inclusive), m. Default [−10000, 10000] (drops nodata values). */
  zRange?: [number, number];
  /** Largest map in cells, an integer ≥ 1. Default 4194304 (what a browser tab holds comfortably). */
  maxCells?: number;
  /**
   * Roughness about each cell's least-squares plane instead of its mean elevation (σ of
   * the residuals, n − 3 dof), as `ri map --detrend`: slopes stop counting as rough.
   * Default false (the paper's RI).
   */
  detrend?: boolean;
}

/** What happened to every point `CloudFile.map` read. pointsIn = nonFinite + elevationOutOfRange + outsideBounds + cellFull + accepted. */
export interface SurveyCounts {
  pointsIn: number;
  nonFinite: number;
  /** Elevation outside `zRange` (nodata values, outliers). */
  elevationOutOfRange: number;
  outsideBounds: number;
  cellFull: number;
  accepted: number;
}

/** Summary of a map's cells (as `ri map` prints it). */
export interface CloudMapStats {
  valid: number;
  tooFew: number;
  empty: number;
  /** null when no cell is valid. */
  riMean: number | null;
  riP95: number | null;
  riMax: number | null;
  /** Median points per cell that holds any; null for an empty map. */
  medianPointsPerOccupiedCell: number | null;
}

/** Where a file's points are, from `CloudFile.extent`. */
export interface CloudExtent {
  format: string;
  /** Points with finite coordinates and an elevation inside zRange (or the header's count). */
  points: number;
  /** Smallest world x, y, z, m. */
  minM: [number, number, number];
  /** Largest world x, y, z, m. */
  maxM: [number, number, number];
  /** true: from the LAS header (no pass over the points); false: from reading every point. */
  fromHeader: boolean;
}

/** Step height and RI bound of one survey cell, from `surveyCellBands`. */
export interface CellBands {
  /** Central 95 % band of elevations, 3.92 σ (m). */
  stepHeightM: number;
  /** Upper 95 % confidence bound on the RI (χ², n − 1 dof). */
  riUpper95: number;
}
"#;

/// The page's cap on a survey map (cells): the same 4 Mi as a `RoughnessGrid`, since
/// the map, its tiles and the arrays handed to JS all live in one tab's wasm32 memory.
const PAGE_MAX_CELLS: u64 = crate::options::MAX_CELLS;

/// The file's bytes, shared by every reader opened on them (no copy per map).
#[derive(Clone)]
struct Shared(Arc<[u8]>);

impl AsRef<[u8]> for Shared {
    fn as_ref(&self) -> &[u8] {
        &self.0
    }
}

/// Validated options of a survey map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurveySettings {
    /// What `ri_io::map_source` needs.
    pub map: MapOptions,
    /// The input axis that points up.
    pub up_axis: UpAxis,
}

const SURVEY_KNOWN: [&str; 7] = [
    "cellSize",
    "clearance",
    "minPoints",
    "upAxis",
    "zRange",
    "maxCells",
    "detrend",
];

fn field(o: &JsValue, key: &str) -> JsValue {
    js_sys::Reflect::get(o, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

fn positive_m(o: &JsValue, key: &str, default: f64, what: &str) -> Result<f64, String> {
    let v = field(o, key);
    if v.is_undefined() {
        return Ok(default);
    }
    match v.as_f64() {
        // The f32 the core validates must be > 0 too (1e-50 is not a cell size).
        Some(x) if x.is_finite() && x > 0.0 && (x as f32) > 0.0 && (x as f32).is_finite() => Ok(x),
        _ => Err(format!(
            "{key} must be a finite number > 0 (metres{what}) (got {})",
            describe(&v)
        )),
    }
}

/// Reads `CloudMapOptions`; every refusal names the field.
pub fn read_survey_options(options: &JsValue) -> Result<SurveySettings, String> {
    if options.is_undefined() || options.is_null() {
        return read_survey_options(&Object::new().into());
    }
    if !options.is_object() || Array::is_array(options) {
        return Err(format!(
            "map options must be an object such as {{ cellSize: 5, clearance: 0.09 }} (got {})",
            describe(options)
        ));
    }
    let obj: &Object = options.unchecked_ref();
    for key in Object::keys(obj).iter() {
        let key = key.as_string().unwrap_or_default();
        if !SURVEY_KNOWN.contains(&key.as_str()) {
            return Err(format!(
                "unknown map option {key:?} (known: {})",
                SURVEY_KNOWN.join(", ")
            ));
        }
    }
    let defaults = MapOptions::default();
    let cell_size_m = positive_m(options, "cellSize", defaults.cell_size_m, "")?;
    let clearance_m = positive_m(
        options,
        "clearance",
        defaults.clearance_m,
        ": the vehicle's ground clearance h",
    )?;
    let min_points = match field(options, "minPoints") {
        v if v.is_undefined() => defaults.min_points,
        v => match v.as_f64() {
            Some(x) => crate::options::min_points_from(x)?,
            None => {
                return Err(format!(
                    "minPoints must be an integer ≥ 2 (got {})",
                    describe(&v)
                ))
            }
        },
    };
    let up_axis = match field(options, "upAxis") {
        v if v.is_undefined() => UpAxis::Z,
        v => match v.as_string() {
            Some(s) => s.parse().map_err(|e: String| format!("upAxis: {e}"))?,
            None => {
                return Err(format!(
                    "upAxis must be \"x\", \"y\" or \"z\" (got {})",
                    describe(&v)
                ))
            }
        },
    };
    let z_range_m = match field(options, "zRange") {
        v if v.is_undefined() => defaults.z_range_m,
        v => {
            let pair = Array::is_array(&v)
                .then(|| Array::from(&v))
                .filter(|a| a.length() == 2)
                .and_then(|a| Some([a.get(0).as_f64()?, a.get(1).as_f64()?]));
            match pair {
                Some([lo, hi]) if lo.is_finite() && hi.is_finite() && lo <= hi => [lo, hi],
                _ => {
                    return Err(format!(
                        "zRange must be [min, max], two finite numbers with min ≤ max (metres) (got {})",
                        describe(&v)
                    ))
                }
            }
        }
    };
    let max_cells = match field(options, "maxCells") {
        v if v.is_undefined() => PAGE_MAX_CELLS,
        v => match v.as_f64() {
            Some(n) if n.fract() == 0.0 && (1.0..=1e15).contains(&n) => n as u64,
            _ => {
                return Err(format!(
                    "maxCells must be an integer ≥ 1 (got {})",
                    describe(&v)
                ))
            }
        },
    };
    let detrend = match field(options, "detrend") {
        v if v.is_undefined() => false,
        v => v
            .as_bool()
            .ok_or_else(|| format!("detrend must be true or false (got {})", describe(&v)))?,
    };
    Ok(SurveySettings {
        map: MapOptions {
            detrend,
            cell_size_m,
            clearance_m,
            min_points,
            z_range_m,
            max_cells,
            // The page's worker is one thread; wasm32 has no threads here anyway.
            threads: 1,
            ..defaults
        },
        up_axis,
    })
}

/// A map error in the page's words: the CLI's flags mean nothing in a browser.
fn map_error(e: MapError) -> String {
    match e {
        MapError::GridTooLarge {
            cols,
            rows,
            cell_size_m,
            limit,
        } => {
            let cells = cols
                .checked_mul(rows)
                .map_or_else(|| "too many".to_owned(), |n| n.to_string());
            format!(
                "the map would need {cols} × {rows} cells of {cell_size_m} m ({cells} cells), \
                 more than the limit of {limit}: use a larger cell size"
            )
        }
        e => e.to_string(),
    }
}

/// A point-cloud file held in wasm memory, to be mapped as often as the settings
/// change without copying it again.
#[wasm_bindgen]
pub struct CloudFile {
    bytes: Shared,
    name: Option<String>,
    format: Format,
}

impl CloudFile {
    /// A file from its bytes (the native entry point; JS uses the constructor).
    pub fn from_bytes(bytes: Vec<u8>, file_name: Option<String>) -> Result<Self, String> {
        let format = Format::detect(file_name.as_deref(), &bytes).map_err(|e| e.to_string())?;
        Ok(CloudFile {
            bytes: Shared(bytes.into()),
            name: file_name,
            format,
        })
    }

    fn open(&self, up_axis: UpAxis) -> Result<Box<dyn PointSource>, String> {
        let len = self.bytes.0.len() as u64;
        ri_io::open_source(
            Box::new(std::io::Cursor::new(self.bytes.clone())),
            len,
            self.format,
            &ReadOptions {
                up_axis,
                ..ReadOptions::default()
            },
        )
        .map_err(|e| e.to_string())
    }

    /// The map of `ri map` for these settings. `progress(done, total)` after each chunk.
    pub fn survey(
        &self,
        settings: &SurveySettings,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<SurveyMap, String> {
        let mut source = self.open(settings.up_axis)?;
        ri_io::map_source(source.as_mut(), &settings.map, progress).map_err(map_error)
    }

    /// Count and bounding box of the points a map would take (finite, elevation in
    /// range): from the LAS header when it has them, else from one pass.
    pub fn bounds(
        &self,
        settings: &SurveySettings,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<(u64, [f64; 3], [f64; 3], bool), String> {
        let mut source = self.open(settings.up_axis)?;
        let info = source.info().clone();
        if let (Some(n), Some([lo, hi])) = (info.declared_points, info.header_extent_m) {
            if n > 0 && lo.iter().chain(&hi).all(|v| v.is_finite()) {
                return Ok((n, lo, hi, true));
            }
        }
        let [z_lo, z_hi] = settings.map.z_range_m;
        let chunk = ri_io::preferred_chunk_points(self.format);
        let mut buf = Vec::with_capacity(chunk);
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut n = 0u64;
        loop {
            buf.clear();
            let more = source
                .read_chunk(&mut buf, chunk)
                .map_err(|e| e.to_string())?;
            for p in &buf {
                if p.iter().all(|v| v.is_finite()) && p[2] >= z_lo && p[2] <= z_hi {
                    n += 1;
                    for k in 0..3 {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
            }
            let (d, t) = source.progress();
            progress(d, t);
            if !more {
                break;
            }
        }
        if n == 0 {
            return Err(format!(
                "{}: no point with finite coordinates and an elevation in [{z_lo}, {z_hi}] m",
                self.format
            ));
        }
        Ok((n, lo, hi, false))
    }
}

/// Calls a JS progress callback; a callback that throws does not stop the map.
fn js_progress(f: Option<&Function>) -> impl FnMut(u64, u64) + '_ {
    move |done, total| {
        if let Some(f) = f {
            let _ = f.call2(
                &JsValue::NULL,
                &(done as f64).into(),
                &(total as f64).into(),
            );
        }
    }
}

#[wasm_bindgen]
impl CloudFile {
    /// Keeps a copy of a file's bytes. The format comes from the content's signature,
    /// else from `fileName`'s extension. Throws if neither tells.
    #[wasm_bindgen(constructor)]
    pub fn new(
        bytes: Vec<u8>,
        #[wasm_bindgen(js_name = fileName)] file_name: Option<String>,
    ) -> Result<CloudFile, JsError> {
        CloudFile::from_bytes(bytes, file_name).map_err(|m| JsError::new(&m))
    }

    /// "LAS", "LAZ", "PCD", "PLY" or "XYZ".
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        self.format.name().into()
    }

    /// The file's size in bytes.
    #[wasm_bindgen(getter, js_name = byteLength)]
    pub fn byte_length(&self) -> f64 {
        self.bytes.0.len() as f64
    }

    /// The file name given to the constructor, if any.
    #[wasm_bindgen(getter, js_name = fileName)]
    pub fn file_name(&self) -> Option<String> {
        self.name.clone()
    }

    /// Count and bounding box of the points (for choosing a cell size). Uses `upAxis`
    /// and `zRange` of `options`; `onProgress(done, total)` as the file is read.
    #[wasm_bindgen(unchecked_return_type = "CloudExtent")]
    pub fn extent(
        &self,
        #[wasm_bindgen(unchecked_param_type = "CloudMapOptions")] options: JsValue,
        #[wasm_bindgen(js_name = onProgress)] on_progress: Option<Function>,
    ) -> Result<JsValue, JsError> {
        let settings = read_survey_options(&options).map_err(|m| JsError::new(&m))?;
        let (n, lo, hi, from_header) = self
            .bounds(&settings, &mut js_progress(on_progress.as_ref()))
            .map_err(|m| JsError::new(&m))?;
        let o = Object::new();
        set(&o, "format", self.format.name());
        set(&o, "points", n as f64);
        set(&o, "minM", triple(lo));
        set(&o, "maxM", triple(hi));
        set(&o, "fromHeader", from_header);
        Ok(o.into())
    }

    /// Streams every point into an RI map exactly as `ri map` does (f64 binning on
    /// the world lattice, f64 cells). `onProgress(done, total)` after each chunk, in
    /// the reader's units. Throws with the reader's message on a bad file.
    pub fn map(
        &self,
        #[wasm_bindgen(unchecked_param_type = "CloudMapOptions")] options: JsValue,
        #[wasm_bindgen(js_name = onProgress)] on_progress: Option<Function>,
    ) -> Result<CloudMap, JsError> {
        let settings = read_survey_options(&options).map_err(|m| JsError::new(&m))?;
        let map = self
            .survey(&settings, &mut js_progress(on_progress.as_ref()))
            .map_err(|m| JsError::new(&m))?;
        Ok(CloudMap {
            map,
            format: self.format,
            detrended: settings.map.detrend,
        })
    }
}

/// `new CloudFile(bytes, fileName).map(options, onProgress)` in one call.
#[wasm_bindgen(js_name = mapCloud)]
pub fn map_cloud(
    bytes: Vec<u8>,
    #[wasm_bindgen(js_name = fileName)] file_name: Option<String>,
    #[wasm_bindgen(unchecked_param_type = "CloudMapOptions")] options: JsValue,
    #[wasm_bindgen(js_name = onProgress)] on_progress: Option<Function>,
) -> Result<CloudMap, JsError> {
    CloudFile::new(bytes, file_name)?.map(options, on_progress)
}

/// A survey map: `ri map`'s cells, row-major from the smallest y (`row * cols + col`).
#[wasm_bindgen]
pub struct CloudMap {
    map: SurveyMap,
    format: Format,
    detrended: bool,
}

impl CloudMap {
    /// The map (native tests).
    pub fn survey_map(&self) -> &SurveyMap {
        &self.map
    }

    fn layers(&self) -> &ri_io::MapLayers {
        &self.map.layers
    }
}

#[wasm_bindgen]
impl CloudMap {
    /// Cells along x.
    #[wasm_bindgen(getter)]
    pub fn cols(&self) -> u32 {
        self.layers().cols
    }

    /// Cells along y.
    #[wasm_bindgen(getter)]
    pub fn rows(&self) -> u32 {
        self.layers().rows
    }

    /// Cell edge (m).
    #[wasm_bindgen(getter, js_name = cellSize)]
    pub fn cell_size(&self) -> f64 {
        self.layers().cell_size_m
    }

    /// Ground clearance h (m).
    #[wasm_bindgen(getter)]
    pub fn clearance(&self) -> f64 {
        self.layers().clearance_m
    }

    /// Fewest points in a valid cell.
    #[wasm_bindgen(getter, js_name = minPoints)]
    pub fn min_points(&self) -> u32 {
        self.layers().min_points
    }

    /// "LAS", "LAZ", "PCD", "PLY" or "XYZ".
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        self.format.name().into()
    }

    /// Whether σ is about each cell's plane (`detrend: true`) rather than its mean.
    #[wasm_bindgen(getter)]
    pub fn detrended(&self) -> bool {
        self.detrended
    }

    /// World `[x, y]` (m, f64) of the outer corner of cell (0, 0): a multiple of the cell size.
    #[wasm_bindgen(getter, js_name = cornerM, unchecked_return_type = "[number, number]")]
    pub fn corner_m(&self) -> JsValue {
        let [x, y] = self.layers().corner_m;
        Array::of2(&x.into(), &y.into()).into()
    }

    /// RI per cell; NaN where not valid. f32 for drawing (the CSV has the f64).
    pub fn ri(&self) -> Float32Array {
        let v: Vec<f32> = self.layers().cells.iter().map(|c| c.ri as f32).collect();
        Float32Array::from(&v[..])
    }

    /// RI per cell in full precision (the CSV's `ri`); NaN where not valid.
    #[wasm_bindgen(js_name = riF64)]
    pub fn ri_f64(&self) -> Float64Array {
        let v: Vec<f64> = self.layers().cells.iter().map(|c| c.ri).collect();
        Float64Array::from(&v[..])
    }

    /// Points per cell.
    pub fn count(&self) -> Uint32Array {
        let v: Vec<u32> = self.layers().cells.iter().map(|c| c.count).collect();
        Uint32Array::from(&v[..])
    }

    /// State per cell: 0 empty, 1 too few points, 2 valid.
    pub fn state(&self) -> Uint8Array {
        let v: Vec<u8> = self.layers().cells.iter().map(|c| c.kind.code()).collect();
        Uint8Array::from(&v[..])
    }

    /// Mean elevation per cell in the file's own coordinates (m, f64; NaN without
    /// points) — the CSV's `mean_m`.
    #[wasm_bindgen(js_name = meanM)]
    pub fn mean_m(&self) -> Float64Array {
        let z0 = self.layers().elevation_origin_m;
        let v: Vec<f64> = self.layers().cells.iter().map(|c| z0 + c.mean_m).collect();
        Float64Array::from(&v[..])
    }

    /// Elevation standard deviation (n − 1) per cell (m, f64; NaN below 2 points).
    #[wasm_bindgen(js_name = stdM)]
    pub fn std_m(&self) -> Float64Array {
        let v: Vec<f64> = self.layers().cells.iter().map(|c| c.std_m).collect();
        Float64Array::from(&v[..])
    }

    /// What happened to every point read.
    #[wasm_bindgen(unchecked_return_type = "SurveyCounts")]
    pub fn counts(&self) -> JsValue {
        let c = self.map.counts;
        let o = Object::new();
        set(&o, "pointsIn", c.points_in as f64);
        set(&o, "nonFinite", c.non_finite as f64);
        set(&o, "elevationOutOfRange", c.elevation_out_of_range as f64);
        set(&o, "outsideBounds", c.outside_bounds as f64);
        set(&o, "cellFull", c.cell_full as f64);
        set(&o, "accepted", c.accepted as f64);
        o.into()
    }

    /// Cell counts and RI statistics, as `ri map` prints them.
    #[wasm_bindgen(unchecked_return_type = "CloudMapStats")]
    pub fn stats(&self) -> JsValue {
        let s = RiStats::of(self.layers());
        let opt = |v: Option<f64>| v.map_or(JsValue::NULL, JsValue::from);
        let o = Object::new();
        set(&o, "valid", s.valid_cells as f64);
        set(&o, "tooFew", s.too_few_cells as f64);
        set(&o, "empty", s.empty_cells as f64);
        set(&o, "riMean", opt(s.ri_mean));
        set(&o, "riP95", opt(s.ri_p95));
        set(&o, "riMax", opt(s.ri_max));
        set(
            &o,
            "medianPointsPerOccupiedCell",
            opt(s.median_points_per_occupied_cell.map(f64::from)),
        );
        o.into()
    }

    /// The per-cell table of `ri map --csv`, byte for byte
    /// (`col,row,x_m,y_m,count,mean_m,std_m,ri,state`).
    pub fn csv(&self) -> Vec<u8> {
        ri_io::write_csv(self.layers())
    }

    /// The heatmap of `ri map --png`. `riMax`: top of the colour scale (default: 1, or
    /// higher when the map is rougher); `title`: a line above the map.
    pub fn png(
        &self,
        #[wasm_bindgen(js_name = riMax)] ri_max: Option<f32>,
        title: Option<String>,
    ) -> Result<Vec<u8>, JsError> {
        let options = ri_io::PngOptions {
            ri_max,
            title,
            ..ri_io::PngOptions::default()
        };
        ri_io::render_png(self.layers(), &options).map_err(|e| JsError::new(&e.to_string()))
    }
}

/// Step height (central 95 % band, 3.92 σ) and the upper 95 % confidence bound on the
/// RI of a survey cell with `n` points and elevation σ `stdM`, for ground clearance
/// `clearance` — ri-core's formulas, in f64. `detrended`: σ is about the cell's plane,
/// so the χ² bound has n − 3 degrees of freedom, not n − 1. `undefined` below 2 points
/// (4 detrended) or for a σ or h that is not a finite number ≥ 0 (> 0 for h).
#[wasm_bindgen(js_name = surveyCellBands, unchecked_return_type = "CellBands | undefined")]
pub fn survey_cell_bands(
    n: u32,
    #[wasm_bindgen(js_name = stdM)] std_m: f64,
    clearance: f64,
    detrended: Option<bool>,
) -> JsValue {
    const P: f64 = 0.95;
    let ok =
        n >= 2 && std_m.is_finite() && std_m >= 0.0 && clearance.is_finite() && clearance > 0.0;
    let band = ri_core::stats::central_band_factor(P);
    // std_upper_factor(m) uses m − 1 dof: m = n − 2 gives the plane fit's n − 3.
    let dof_points = if detrended.unwrap_or(false) {
        n.checked_sub(2).filter(|&m| m >= 2)
    } else {
        Some(n)
    };
    let upper = dof_points.and_then(|m| ri_core::stats::std_upper_factor(m, P));
    match (ok, band, upper) {
        (true, Some(b), Some(u)) => {
            let o = Object::new();
            set(&o, "stepHeightM", b * std_m);
            set(&o, "riUpper95", u * std_m / clearance);
            o.into()
        }
        _ => JsValue::UNDEFINED,
    }
}

/// The per-cell table of a `RoughnessGrid` (the simulated drive's map), in the columns
/// of `ri map --csv`; cell centres and mean elevations in the grid's map frame.
#[wasm_bindgen(js_name = gridCsv)]
pub fn grid_csv(grid: &crate::RoughnessGrid) -> Vec<u8> {
    ri_io::write_csv(&ri_io::MapLayers::from_grid(grid.core(), [0.0; 3]))
}

/// The heatmap of a `RoughnessGrid`, drawn as `ri map --png` draws a file's map.
#[wasm_bindgen(js_name = gridPng)]
pub fn grid_png(
    grid: &crate::RoughnessGrid,
    #[wasm_bindgen(js_name = riMax)] ri_max: Option<f32>,
    title: Option<String>,
) -> Result<Vec<u8>, JsError> {
    let layers = ri_io::MapLayers::from_grid(grid.core(), [0.0; 3]);
    let options = ri_io::PngOptions {
        ri_max,
        title,
        ..ri_io::PngOptions::default()
    };
    ri_io::render_png(&layers, &options).map_err(|e| JsError::new(&e.to_string()))
}
