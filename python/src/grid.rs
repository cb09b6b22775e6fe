//! `ri.Grid`: the vehicle grid of `ri-core` (f32 cells, map frame) over a Rust `Vec`,
//! mirroring the wasm `RoughnessGrid` with Python conventions.

use numpy::ndarray::{Array2, ArrayView2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray2, PyArrayLike2, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use ri_core::{
    CellState, CellStorage, Config, ConfigError, Extrinsics, FrameError, Grid, IngestStats, Pose,
    ReadoutError, Welford, ELEVATION_LIMIT_M,
};

use crate::grid_methods::grid_pymethods;

/// Largest `cols` or `rows`.
const MAX_SIDE: u32 = 1 << 20;
/// Largest `cols × rows`: 64 Mi cells are 1 GiB of accumulators. Survey-sized maps
/// belong in `ri.SurveyGrid` (sparse tiles, f64 cells).
const MAX_CELLS: u64 = 1 << 26;
/// Probability of the step-height band and confidence of the RI bound by default.
const BAND_95: f32 = 0.95;

/// The cells of a runtime-sized grid, owned by Rust.
#[derive(Clone, Debug)]
pub struct Cells(Vec<Welford>);

impl Cells {
    /// `n` empty cells.
    pub(crate) fn new(n: usize) -> Self {
        Cells(vec![Welford::EMPTY; n])
    }
}

impl CellStorage for Cells {
    type Cell = Welford;
    fn cells(&self) -> &[Welford] {
        &self.0
    }
    fn cells_mut(&mut self) -> &mut [Welford] {
        &mut self.0
    }
}

/// A roughness grid over the vehicle's map frame: `cols × rows` square cells, each
/// holding the streaming statistics (count, mean, σ) of the elevations that fell in it.
///
/// Row `r`, column `c` covers map x ∈ [origin_x + c·s, origin_x + (c+1)·s) and
/// y ∈ [origin_y + r·s, …); every read-out is a numpy array shaped `(rows, cols)`.
#[pyclass(module = "ri", name = "Grid")]
#[derive(Clone)]
pub struct PyGrid {
    grid: Grid<Cells>,
}

/// What happened to the points of one `ingest` call.
/// `points_in = non_finite + out_of_grid + cell_full + accepted`.
#[pyclass(module = "ri", name = "IngestStats", frozen, get_all, eq)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PyIngestStats {
    /// Points offered.
    pub points_in: u64,
    /// Points with a NaN or infinite coordinate.
    pub non_finite: u64,
    /// Points outside the grid, or more than 10 km above or below the map origin.
    pub out_of_grid: u64,
    /// Points that met a cell already holding 2³² − 1 points.
    pub cell_full: u64,
    /// Points added to a cell.
    pub accepted: u64,
}

impl From<IngestStats> for PyIngestStats {
    fn from(s: IngestStats) -> Self {
        PyIngestStats {
            points_in: s.points_in,
            non_finite: s.non_finite,
            out_of_grid: s.out_of_grid,
            cell_full: s.cell_full,
            accepted: s.accepted,
        }
    }
}

#[pymethods]
impl PyIngestStats {
    fn __repr__(&self) -> String {
        format!(
            "IngestStats(points_in={}, non_finite={}, out_of_grid={}, cell_full={}, accepted={})",
            self.points_in, self.non_finite, self.out_of_grid, self.cell_full, self.accepted
        )
    }
}

/// One cell, from `Grid.cell(col, row)`. `ri`, `mean_m`, `std_m`, `step_height_m` and
/// `ri_upper_95` are `None` unless the cell is valid.
#[pyclass(module = "ri", name = "Cell", frozen, get_all)]
#[derive(Clone, Debug)]
pub struct PyCell {
    /// Column (map x).
    pub col: u32,
    /// Row (map y).
    pub row: u32,
    /// "empty", "too_few" (fewer than `min_points`: invalid, never a number) or "valid".
    pub state: &'static str,
    /// Points in the cell.
    pub n: u32,
    /// Roughness index σ / h.
    pub ri: Option<f32>,
    /// Mean elevation (map z, m).
    pub mean_m: Option<f32>,
    /// Sample standard deviation of elevation (n − 1, m).
    pub std_m: Option<f32>,
    /// Probabilistic maximum step height: the central 95 % band of elevations, 3.92 σ (m).
    pub step_height_m: Option<f32>,
    /// Upper 95 % confidence bound on the RI (χ² distribution of σ² with n − 1 dof).
    pub ri_upper_95: Option<f32>,
}

#[pymethods]
impl PyCell {
    fn __repr__(&self) -> String {
        let f = py_opt;
        format!(
            "Cell(col={}, row={}, state={:?}, n={}, ri={}, mean_m={}, std_m={})",
            self.col,
            self.row,
            self.state,
            self.n,
            f(self.ri),
            f(self.mean_m),
            f(self.std_m)
        )
    }
}

/// An optional number as Python prints it.
fn py_opt(v: Option<f32>) -> String {
    v.map_or_else(|| "None".to_owned(), |v| format!("{v}"))
}

/// Counts over the whole grid, from `Grid.summary()`.
#[pyclass(module = "ri", name = "Summary", frozen, get_all)]
#[derive(Clone, Debug)]
pub struct PySummary {
    /// Cells with no point.
    pub empty: u32,
    /// Cells with fewer than `min_points` points.
    pub too_few: u32,
    /// Valid cells.
    pub valid: u32,
    /// Largest RI of a valid cell; `None` if there is none.
    pub max_ri: Option<f32>,
    /// Mean RI over valid cells; `None` if there is none.
    pub mean_ri: Option<f32>,
}

#[pymethods]
impl PySummary {
    fn __repr__(&self) -> String {
        format!(
            "Summary(empty={}, too_few={}, valid={}, max_ri={}, mean_ri={})",
            self.empty,
            self.too_few,
            self.valid,
            py_opt(self.max_ri),
            py_opt(self.mean_ri)
        )
    }
}

pub(crate) fn config_error(
    e: ConfigError,
    cell_size: f64,
    clearance: f64,
    min_points: i64,
) -> PyErr {
    PyValueError::new_err(match e {
        ConfigError::CellSize => format!(
            "cell_size must be a number of metres in [{}, {}], got {cell_size}",
            Config::MIN_CELL_SIZE_M,
            Config::MAX_CELL_SIZE_M
        ),
        ConfigError::Clearance => format!(
            "clearance must be a number of metres in [{}, {}], got {clearance}",
            Config::MIN_CLEARANCE_M,
            Config::MAX_CLEARANCE_M
        ),
        ConfigError::MinPoints => format!("min_points must be an integer >= 2, got {min_points}"),
        ConfigError::ValidityTolerance => {
            "validity_tolerance must be 0 (use min_points) or a fraction of sigma in (0, 100]"
                .to_owned()
        }
        ConfigError::Origin => {
            "origin must be two finite numbers (metres) and the grid's far edge must fit f32"
                .to_owned()
        }
        other => other.message().to_owned(),
    })
}

pub(crate) fn frame_error(method: &str, e: FrameError) -> PyErr {
    PyValueError::new_err(format!("{method}: {e}"))
}

/// A length in metres as the f32 the core keeps; the error names the argument.
pub(crate) fn metres_f32(name: &str, v: f64) -> PyResult<f32> {
    let f = v as f32;
    if f.is_finite() {
        Ok(f)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a finite number of metres, got {v}"
        )))
    }
}

pub(crate) fn min_points_u32(v: i64) -> PyResult<u32> {
    u32::try_from(v).ok().filter(|n| *n >= 2).ok_or_else(|| {
        PyValueError::new_err(format!("min_points must be an integer >= 2, got {v}"))
    })
}

fn probability(name: &str, p: f64) -> PyResult<f32> {
    if p > 0.0 && p < 1.0 {
        Ok(p as f32)
    } else {
        Err(PyValueError::new_err(format!(
            "{name} must be a number in (0, 1), e.g. 0.95, got {p}"
        )))
    }
}

/// A 4 × 4 rigid transform from anything numpy reads as one, row-major (`m[row, col]`,
/// translation in the last column).
pub(crate) fn matrix4(
    method: &str,
    m: &PyArrayLike2<'_, f64, AllowTypeChange>,
) -> PyResult<[f32; 16]> {
    let view = m.as_array();
    if view.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "{method}: matrix must have shape (4, 4), got {:?}",
            view.shape()
        )));
    }
    let mut out = [0.0_f32; 16];
    for ((r, c), v) in view.indexed_iter() {
        out[4 * r + c] = *v as f32;
    }
    Ok(out)
}

pub(crate) fn affine_to_array<'py>(
    py: Python<'py>,
    a: &ri_core::glam::Affine3A,
) -> Bound<'py, PyArray2<f64>> {
    let c = a.to_cols_array();
    let m = [
        [c[0], c[3], c[6], c[9]],
        [c[1], c[4], c[7], c[10]],
        [c[2], c[5], c[8], c[11]],
        [0.0, 0.0, 0.0, 1.0],
    ];
    Array2::from_shape_fn((4, 4), |(r, k)| f64::from(m[r][k])).into_pyarray(py)
}

fn row_major(a: &ri_core::glam::Affine3A) -> [f32; 16] {
    let c = a.to_cols_array();
    [
        c[0], c[3], c[6], c[9], c[1], c[4], c[7], c[10], c[2], c[5], c[8], c[11], 0.0, 0.0, 0.0,
        1.0,
    ]
}

/// Feeds an `(N, 3)` float32 view to the core without copying it: a C-contiguous
/// array as interleaved xyz, a Fortran-ordered one as three planes, anything else
/// point by point through its strides.
pub(crate) fn ingest_f32<S: CellStorage<Cell: 'static>>(
    grid: &mut Grid<S>,
    v: ArrayView2<'_, f32>,
) -> IngestStats {
    if let Some(xyz) = v.as_slice() {
        // (N, 3) is always a multiple of 3, so this is never refused.
        if let Ok(stats) = ri::ingest_xyz(grid, xyz) {
            return stats;
        }
    }
    let (x, y, z) = (v.column(0), v.column(1), v.column(2));
    if let (Some(x), Some(y), Some(z)) = (x.as_slice(), y.as_slice(), z.as_slice()) {
        if let Ok(stats) = ri::ingest_planar(grid, x, y, z) {
            return stats;
        }
    }
    ri::ingest_points(grid, v.rows().into_iter().map(|p| [p[0], p[1], p[2]]))
}

/// Feeds an `(N, 3)` float64 view to the core, any layout, narrowing each coordinate
/// to the grid's f32 as it is read (no float32 copy of the array is made).
pub(crate) fn ingest_f64<S: CellStorage<Cell: 'static>>(
    grid: &mut Grid<S>,
    v: ArrayView2<'_, f64>,
) -> IngestStats {
    let narrow = |p: &[f64]| [p[0] as f32, p[1] as f32, p[2] as f32];
    if let Some(xyz) = v.as_slice() {
        return ri::ingest_points(grid, xyz.chunks_exact(3).map(narrow));
    }
    ri::ingest_points(
        grid,
        v.rows()
            .into_iter()
            .map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]),
    )
}

/// Most threads one `ingest` call may ask for.
const MAX_THREADS: usize = 256;
/// Points per thread below which another thread does not pay for its grid (as the C
/// library's `ri_grid_ingest_parallel`).
const MIN_POINTS_PER_THREAD: usize = 1 << 16;

/// Adds the points of `view` to `grid` with `ingest` on up to `threads` threads (0:
/// one per core): chunk 0 on the calling thread into `grid`, chunk t ≥ 1 into a fresh
/// grid of the same geometry, config and transforms on a thread of its own, merged
/// into `grid` in chunk order, so the result is the same on every run.
fn in_chunks<T: Sync>(
    grid: &mut Grid<Cells>,
    view: ArrayView2<'_, T>,
    threads: usize,
    ingest: fn(&mut Grid<Cells>, ArrayView2<'_, T>) -> IngestStats,
) -> Result<IngestStats, String> {
    let n = view.nrows();
    let wanted = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |c| c.get())
    } else {
        threads
    };
    let threads = wanted.min(n / MIN_POINTS_PER_THREAD).clamp(1, MAX_THREADS);
    if threads == 1 {
        return Ok(ingest(grid, view));
    }
    let chunk = |t: usize| {
        view.slice(numpy::ndarray::s![
            n * t / threads..n * (t + 1) / threads,
            ..
        ])
    };
    let fresh = |g: &Grid<Cells>| -> Result<Grid<Cells>, String> {
        let geometry = g.geometry();
        let mut part = Grid::with_storage(
            Cells::new(geometry.cell_count()),
            geometry.cols(),
            geometry.rows(),
            *g.config(),
            geometry.origin_m(),
        )
        .map_err(|e| e.message().to_owned())?;
        part.set_extrinsics(*g.extrinsics());
        part.set_pose(*g.pose());
        Ok(part)
    };
    let mut parts = (1..threads)
        .map(|_| fresh(grid))
        .collect::<Result<Vec<_>, _>>()?;
    let (here, filled) = std::thread::scope(|s| {
        let handles: Vec<_> = parts
            .iter_mut()
            .enumerate()
            .map(|(i, part)| {
                let points = chunk(i + 1);
                std::thread::Builder::new()
                    .name(format!("ri-ingest-{}", i + 1))
                    .spawn_scoped(s, move || ingest(part, points))
                    .ok()
            })
            .collect();
        let here = ingest(grid, chunk(0));
        // A thread that could not start (or failed): its chunk is redone below, on
        // the calling thread, into a fresh grid.
        let filled: Vec<Option<IngestStats>> = handles
            .into_iter()
            .map(|h| h.and_then(|h| h.join().ok()))
            .collect();
        (here, filled)
    });
    let mut total = here;
    for (i, (part, stats)) in parts.iter_mut().zip(filled).enumerate() {
        let stats = match stats {
            Some(s) => s,
            None => {
                *part = fresh(grid)?;
                ingest(part, chunk(i + 1))
            }
        };
        total += stats;
    }
    let before = grid_points(grid);
    let mut overflowed = 0;
    for part in &parts {
        overflowed += grid
            .merge_from(part)
            .map_err(|e| format!("merging the threads' grids: {}", e.message()))?;
    }
    if overflowed > 0 {
        // A cell whose count would have overflowed kept its own points; the chunk's
        // points there are rejected, as one thread would have rejected them.
        let kept = grid_points(grid).saturating_sub(before) + here.accepted;
        total.cell_full += total.accepted.saturating_sub(kept);
        total.accepted = kept;
    }
    Ok(total)
}

/// Points held by all cells.
fn grid_points(grid: &Grid<Cells>) -> u64 {
    grid.states().map(|s| u64::from(s.count())).sum()
}

/// Checks that `points` is a numpy array shaped (N, 3) and returns its dtype's name.
pub(crate) fn points_array<'a, 'py>(
    points: &'a Bound<'py, PyAny>,
) -> PyResult<&'a Bound<'py, PyUntypedArray>> {
    let Ok(arr) = points.cast::<PyUntypedArray>() else {
        let type_name = points
            .get_type()
            .name()
            .map_or_else(|_| "?".to_owned(), |n| n.to_string());
        return Err(PyTypeError::new_err(format!(
            "points must be a numpy array of shape (N, 3), float32 or float64, got {type_name} \
             (use numpy.asarray(points, dtype=numpy.float32))"
        )));
    };
    let shape = arr.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "points must have shape (N, 3), got ({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
                + if shape.len() == 1 { "," } else { "" }
        )));
    }
    Ok(arr)
}

/// [`points_array`], and aligned: Rust may not read a float through a misaligned
/// address (numpy makes such arrays from a buffer at an odd byte offset), so those
/// alone are copied, by numpy, into an aligned array first. Every other layout is
/// returned as it is, to be read in place.
pub(crate) fn aligned_points<'py>(
    points: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    let arr = points_array(points)?;
    if arr.is_aligned() {
        return Ok(arr.clone());
    }
    let copy = arr.call_method0("copy")?;
    Ok(points_array(&copy)?.clone())
}

/// An `(N, 3)` points array as read in place.
pub(crate) enum Points<'a> {
    /// float32 coordinates.
    F32(ArrayView2<'a, f32>),
    /// float64 coordinates.
    F64(ArrayView2<'a, f64>),
}

/// Calls `ingest` on `points` ([`aligned_points`]) as read in place, with the GIL
/// released; any dtype but native float32 and float64 is refused ([`dtype_error`]).
pub(crate) fn with_points<R: Send>(
    py: Python<'_>,
    points: &Bound<'_, PyAny>,
    ingest: impl FnOnce(Points<'_>) -> R + Send,
) -> PyResult<R> {
    let arr = aligned_points(points)?;
    if let Ok(a) = arr.cast::<PyArray2<f32>>() {
        let ro = a.try_readonly()?;
        let view = ro.as_array();
        Ok(py.detach(|| ingest(Points::F32(view))))
    } else if let Ok(a) = arr.cast::<PyArray2<f64>>() {
        let ro = a.try_readonly()?;
        let view = ro.as_array();
        Ok(py.detach(|| ingest(Points::F64(view))))
    } else {
        Err(dtype_error(&arr))
    }
}

pub(crate) fn dtype_error(arr: &Bound<'_, PyUntypedArray>) -> PyErr {
    let dtype = arr
        .dtype()
        .str()
        .map_or_else(|_| "?".to_owned(), |s| s.to_string());
    PyTypeError::new_err(format!(
        "points must be float32 or float64 in native byte order, got dtype {dtype} \
         (use points.astype(numpy.float32))"
    ))
}

/// `(rows, cols)` of a grid: the shape of its read-outs.
pub(crate) fn shape_of<S: CellStorage>(grid: &Grid<S>) -> (usize, usize) {
    let g = grid.geometry();
    (g.rows() as usize, g.cols() as usize)
}

/// One per-cell read-out of `grid` as a `(rows, cols)` numpy array.
pub(crate) fn layer<'py, S: CellStorage, T: numpy::Element + Copy>(
    grid: &Grid<S>,
    py: Python<'py>,
    fill: T,
    write: impl Fn(&Grid<S>, &mut [T]) -> Result<usize, ReadoutError>,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let mut out = vec![fill; grid.geometry().cell_count()];
    write(grid, &mut out).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let a = Array2::from_shape_vec(shape_of(grid), out)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// `(col, row)` as the core's indices, or `IndexError` naming the grid's extent.
pub(crate) fn check_cell<S: CellStorage>(
    grid: &Grid<S>,
    col: i64,
    row: i64,
) -> PyResult<(u32, u32)> {
    let g = grid.geometry();
    match (u32::try_from(col), u32::try_from(row)) {
        (Ok(c), Ok(r)) if c < g.cols() && r < g.rows() => Ok((c, r)),
        _ => Err(PyIndexError::new_err(format!(
            "cell ({col}, {row}) is outside the grid: col in [0, {}), row in [0, {})",
            g.cols(),
            g.rows()
        ))),
    }
}

/// A new read-out setting (clearance, min_points), refused naming the argument.
pub(crate) fn set_config<S: CellStorage>(grid: &mut Grid<S>, config: Config) -> PyResult<()> {
    let c = config;
    grid.set_config(config).map_err(|e| {
        if e == ConfigError::ValidityTolerance {
            return tolerance_error(f64::from(c.validity_tolerance));
        }
        config_error(
            e,
            f64::from(c.cell_size_m),
            f64::from(c.clearance_m),
            i64::from(c.min_points),
        )
    })
}

/// `validity_tolerance` refused, with the value given.
pub(crate) fn tolerance_error(v: f64) -> PyErr {
    PyValueError::new_err(format!(
        "validity_tolerance must be 0 (use min_points) or a fraction of sigma in (0, {}], got {}",
        Config::MAX_VALIDITY_TOLERANCE,
        crate::advice::py_float(v)
    ))
}

/// `validity_tolerance` as the core's f32 (the core checks the range). A positive
/// value below the smallest positive f32 (e.g. 1e-50) rounds to 0.0, which is the
/// other rule (`min_points`): it becomes the smallest positive f32 instead, whose
/// meaning it shares (no count of points is that sure).
pub(crate) fn tolerance_f32(v: f64) -> PyResult<f32> {
    let t = if v > 0.0 && (v as f32) == 0.0 {
        f32::from_bits(1)
    } else {
        v as f32
    };
    if (0.0..=Config::MAX_VALIDITY_TOLERANCE).contains(&t) {
        Ok(t)
    } else {
        Err(tolerance_error(v))
    }
}

/// The core's grid summary as `ri.Summary`.
pub(crate) fn summary_of<S: CellStorage>(grid: &Grid<S>) -> PySummary {
    let s = grid.summary();
    PySummary {
        empty: s.empty,
        too_few: s.too_few,
        valid: s.valid,
        max_ri: s.max_ri,
        mean_ri: s.mean_ri,
    }
}

/// The checked constructor arguments of `ri.Grid` and `ri.RollingGrid`: columns,
/// rows, config and origin (default: the grid starts at the vehicle, centred on its
/// axis).
pub(crate) fn grid_spec(
    cols: i64,
    rows: i64,
    cell_size: f64,
    clearance: f64,
    min_points: i64,
    origin: Option<(f64, f64)>,
    validity_tolerance: f64,
) -> PyResult<(u32, u32, Config, [f32; 2])> {
    let side = |name: &str, v: i64| {
        u32::try_from(v)
            .ok()
            .filter(|n| (1..=MAX_SIDE).contains(n))
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "{name} must be an integer in [1, {MAX_SIDE}], got {v}"
                ))
            })
    };
    let (c, r) = (side("cols", cols)?, side("rows", rows)?);
    if u64::from(c) * u64::from(r) > MAX_CELLS {
        return Err(PyValueError::new_err(format!(
            "cols * rows must be at most {MAX_CELLS}, got {cols} * {rows} (use ri.SurveyGrid \
             for survey-sized maps)"
        )));
    }
    let config = Config {
        cell_size_m: metres_f32("cell_size", cell_size)?,
        clearance_m: metres_f32("clearance", clearance)?,
        min_points: min_points_u32(min_points)?,
        validity_tolerance: tolerance_f32(validity_tolerance)?,
    };
    config
        .validate()
        .map_err(|e| config_error(e, cell_size, clearance, min_points))?;
    let origin_m = match origin {
        Some((x, y)) => [metres_f32("origin[0]", x)?, metres_f32("origin[1]", y)?],
        None => [0.0, -(r as f32) * config.cell_size_m / 2.0],
    };
    Ok((c, r, config, origin_m))
}

/// Largest effective weight a restored cell may carry: a rolling map's past weight
/// stays below 2⁵⁶ (u32::MAX points a frame, forgetting by the largest `f32` factor
/// below 1), so this leaves room for 256 such maps merged, far from where `f32`
/// weights and M2 overflow.
pub(crate) const MAX_CELL_WEIGHT: f64 = 18_446_744_073_709_551_616.0; // 2⁶⁴

/// Whether a restored cell's moments are ones an `ri.Grid` or `ri.RollingGrid` can
/// hold: every point they take lies within [`ELEVATION_LIMIT_M`] of the map origin,
/// so a cell of effective weight `weight` has its shift and mean within the limit
/// (1 m of slack for the mean's `f32` rounding) and an M2 of at most
/// weight · (2 · limit)². A state beyond them (a flipped exponent bit) loaded as a
/// valid cell of mean 1e30 m, and the next point or merge turned its M2 into +inf:
/// a "valid" RI of +inf, and a grid that could no longer be pickled.
///
/// Moments of weight 0 must be +0.0 bit for bit, as every empty cell's are: the core
/// ORs a cell's first sample into its shift's bits, so a -0.0 shift (equal to 0.0,
/// and so accepted by `Welford::from_parts`) became −first, and σ of 1 mm at 1000 m
/// came out 0.5 % off.
pub(crate) fn check_moments(
    weight: f64,
    shift_m: f32,
    mean_rel_m: f32,
    m2_m2: f32,
) -> Result<(), &'static str> {
    if weight == 0.0 {
        return if [shift_m, mean_rel_m, m2_m2]
            .iter()
            .all(|v| v.to_bits() == 0)
        {
            Ok(())
        } else {
            Err("invalid: an empty cell's moments must be +0.0 (a -0.0 is tampered)")
        };
    }
    let limit = f64::from(ELEVATION_LIMIT_M);
    let mean = f64::from(shift_m) + f64::from(mean_rel_m);
    let in_range = weight <= MAX_CELL_WEIGHT
        && f64::from(shift_m).abs() <= limit
        && mean.abs() <= limit + 1.0
        && f64::from(m2_m2) <= weight * 4.0 * limit * limit;
    if in_range {
        Ok(())
    } else {
        Err(OUT_OF_RANGE)
    }
}

/// [`check_moments`]' refusal of moments out of range, after the cell's coordinates.
const OUT_OF_RANGE: &str =
    "invalid: an elevation beyond 10000 m of the map origin, an M2 no such points give, \
     or a weight above 2^64";

const STATE_MAGIC: &[u8; 8] = b"RIGRID\0\0";
/// Layout 1: the header below, then the cells. Layout 2 (written only for a grid with
/// confidence-based validity, so that other grids stay byte-identical to layout 1 and
/// readable by older builds): layout 1's header, then `validity_tolerance`, then the
/// cells.
const STATE_VERSION: u32 = 1;
const STATE_VERSION_TOLERANCE: u32 = 2;
/// Bytes before the cells in layout 1: magic, version, cols, rows, cell size,
/// clearance, min_points, origin (2), extrinsics (16), pose (16).
const STATE_HEADER_BYTES: usize = 8 + 4 * (1 + 2 + 3 + 2 + 16 + 16);

/// A grid's whole state as bytes: `magic`, `version`, then cols, rows, cell size,
/// clearance, min_points, origin (2), extrinsics (16), pose (16) as little-endian
/// 32-bit words, `validity_tolerance` if `with_tolerance`, then every cell in logical
/// row-major order as `cell` writes it. The layout `ri.Grid` and `ri.RollingGrid`
/// pickle as (each with its own magic and cell words).
pub(crate) fn write_state<S: CellStorage>(
    grid: &Grid<S>,
    magic: &[u8; 8],
    version: u32,
    with_tolerance: bool,
    cell: impl Fn(&S::Cell, &mut Vec<u8>),
) -> Vec<u8> {
    let g = grid.geometry();
    let c = grid.config();
    let cell_bytes = std::mem::size_of::<S::Cell>();
    let mut out = Vec::with_capacity(STATE_HEADER_BYTES + 4 + cell_bytes * g.cell_count());
    out.extend_from_slice(magic);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&g.cols().to_le_bytes());
    out.extend_from_slice(&g.rows().to_le_bytes());
    out.extend_from_slice(&c.cell_size_m.to_le_bytes());
    out.extend_from_slice(&c.clearance_m.to_le_bytes());
    out.extend_from_slice(&c.min_points.to_le_bytes());
    for v in g.origin_m() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in row_major(grid.extrinsics().affine())
        .into_iter()
        .chain(row_major(grid.pose().affine()))
    {
        out.extend_from_slice(&v.to_le_bytes());
    }
    if with_tolerance {
        out.extend_from_slice(&c.validity_tolerance.to_le_bytes());
    }
    for row in 0..g.rows() {
        for col in 0..g.cols() {
            if let Some(a) = grid.accumulator(col, row) {
                cell(a, &mut out);
            }
        }
    }
    out
}

/// Reads [`write_state`]'s bytes: `layouts` are the versions this build reads and
/// whether each carries `validity_tolerance`; every cell is `cell_words` words that
/// `cell` validates (its error is the reason). Refuses, with the reason, a wrong
/// magic, an unknown version, a size that does not match the geometry, settings or
/// frames the core refuses, or any invalid cell.
pub(crate) fn read_state<S: CellStorage>(
    bytes: &[u8],
    magic: &[u8; 8],
    layouts: &[(u32, bool)],
    cell_words: usize,
    storage: impl FnOnce(usize) -> S,
    mut cell: impl FnMut(&[u32]) -> Result<S::Cell, String>,
) -> Result<Grid<S>, String> {
    let mut words = bytes
        .get(8..)
        .ok_or("truncated")?
        .chunks_exact(4)
        .map(|w| [w[0], w[1], w[2], w[3]]);
    if bytes.get(..8) != Some(&magic[..]) {
        let name = String::from_utf8_lossy(magic);
        return Err(format!(
            "wrong signature (expected {})",
            name.trim_end_matches('\0')
        ));
    }
    let mut u32_ = || words.next().map(u32::from_le_bytes).ok_or("truncated");
    let version = u32_()?;
    let Some(&(_, with_tolerance)) = layouts.iter().find(|(v, _)| *v == version) else {
        let known: Vec<String> = layouts.iter().map(|(v, _)| v.to_string()).collect();
        return Err(format!(
            "layout version {version}, this build reads {}",
            known.join(" and ")
        ));
    };
    let cols = u32_()?;
    let rows = u32_()?;
    let cell_size_m = f32::from_bits(u32_()?);
    let clearance_m = f32::from_bits(u32_()?);
    let min_points = u32_()?;
    let origin_m = [f32::from_bits(u32_()?), f32::from_bits(u32_()?)];
    let mut frames = [0.0_f32; 32];
    for v in &mut frames {
        *v = f32::from_bits(u32_()?);
    }
    let (validity_tolerance, header) = if with_tolerance {
        (f32::from_bits(u32_()?), STATE_HEADER_BYTES + 4)
    } else {
        (0.0, STATE_HEADER_BYTES)
    };
    let cells = u64::from(cols) * u64::from(rows);
    if cols == 0 || rows == 0 || cols > MAX_SIDE || rows > MAX_SIDE || cells > MAX_CELLS {
        return Err(format!("grid of {cols} × {rows} cells is out of range"));
    }
    let expected = header + 4 * cell_words * cells as usize;
    if bytes.len() != expected {
        return Err(format!(
            "{} bytes for {cols} × {rows} cells, expected {expected}",
            bytes.len()
        ));
    }
    let config = Config {
        cell_size_m,
        clearance_m,
        min_points,
        validity_tolerance,
    };
    let mut grid = Grid::with_storage(storage(cells as usize), cols, rows, config, origin_m)
        .map_err(|e| e.message().to_owned())?;
    let mut m = [0.0_f32; 16];
    m.copy_from_slice(&frames[..16]);
    grid.set_extrinsics(Extrinsics::from_row_major(&m).map_err(|e| e.to_string())?);
    m.copy_from_slice(&frames[16..]);
    grid.set_pose(Pose::from_row_major(&m).map_err(|e| e.to_string())?);
    let mut w = vec![0_u32; cell_words];
    for row in 0..rows {
        for col in 0..cols {
            for v in &mut w {
                *v = u32_()?;
            }
            let c = cell(&w).map_err(|e| format!("cell ({col}, {row}) is {e}"))?;
            if let Some(slot) = grid.accumulator_mut(col, row) {
                *slot = c;
            }
        }
    }
    Ok(grid)
}

impl PyGrid {
    fn to_state(&self) -> Vec<u8> {
        let tolerance = self.grid.config().validity_tolerance != 0.0;
        let version = if tolerance {
            STATE_VERSION_TOLERANCE
        } else {
            STATE_VERSION
        };
        write_state(&self.grid, STATE_MAGIC, version, tolerance, |cell, out| {
            let (n, shift, mean, m2) = cell.parts();
            out.extend_from_slice(&n.to_le_bytes());
            for v in [shift, mean, m2] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        })
    }

    fn from_state(bytes: &[u8]) -> Result<Self, String> {
        let layouts = [(STATE_VERSION, false), (STATE_VERSION_TOLERANCE, true)];
        let grid = read_state(bytes, STATE_MAGIC, &layouts, 4, Cells::new, |w| {
            let f = f32::from_bits;
            let cell = Welford::from_parts(w[0], f(w[1]), f(w[2]), f(w[3])).ok_or("invalid")?;
            check_moments(f64::from(w[0]), f(w[1]), f(w[2]), f(w[3]))?;
            Ok(cell)
        })?;
        Ok(PyGrid { grid })
    }
}

grid_pymethods! {
    impl PyGrid { name: "ri.Grid", storage: Cells::new, restore: "_restore_grid" }

    /// A grid of `cols × rows` cells of `cell_size` metres, cell (0, 0) having its corner
    /// at map `origin` (default `(0, -rows * cell_size / 2)`: the grid starts at the
    /// vehicle and is centred on its axis). Identity extrinsics and pose.
    new;
    /// Ground clearance h (m): RI = σ / h. A read-out setting: changing it keeps the
    /// points, so sweeping h costs nothing.
    clearance;
    /// Fewest points in a valid cell (a read-out setting, like the clearance).
    min_points;
    /// Confidence-based validity: with t > 0 a cell of n ≥ 2 points is valid when the
    /// 95 % χ² upper bound on σ is within t · s of its sample σ s (a cell is valid when
    /// it is sure, not when it is full: 0.5 needs 14 points, 0.28 30, 0.2 51, 0.1
    /// 167); 0 (the default) uses `min_points`. A read-out setting, like the clearance.
    validity_tolerance;
    /// Map position `(x, y)` (m) of the corner of cell (0, 0).
    origin;
    /// Sensor → vehicle: the sensor's position (m) and roll, pitch, yaw (rad),
    /// R = Rz(yaw) · Ry(pitch) · Rx(roll). Positive pitch tilts the sensor's x down.
    set_extrinsics;
    /// Sensor → vehicle as a 4 × 4 rigid matrix (`m[row, col]`, translation in the last
    /// column), e.g. a numpy array; scale or shear is refused.
    set_extrinsics_matrix;
    /// Vehicle → map: where the vehicle is (m) and its roll, pitch, yaw (rad).
    set_pose;
    /// Vehicle → map as a 4 × 4 rigid matrix, as `set_extrinsics_matrix`.
    set_pose_matrix;
    /// Empties every cell (an ego grid does this once per frame).
    clear;
    /// Points per cell, uint32 `(rows, cols)`.
    count;
    /// Mean elevation per cell (m), float32 `(rows, cols)`; NaN where not valid.
    mean;
    /// Elevation standard deviation per cell (n − 1, m), float32 `(rows, cols)`; NaN
    /// where not valid.
    std;
    /// State per cell, uint8 `(rows, cols)`: 0 empty, 1 too few points, 2 valid.
    state;
    /// The cells `advise_speed` reads for this corridor: uint8 `(rows, cols)`, 1 where
    /// any part of the cell lies in the corridor, for drawing. Arguments as
    /// `advise_speed`.
    corridor_mask;
    /// Folds `other`'s cells into this grid, cell by cell (Chan's merge): partial grids
    /// of the same geometry (cols, rows, cell size, origin) filled from different points
    /// equal one grid fed all of them. Returns the number of cells that could not merge
    /// because their count would overflow.
    merge;
    /// A copy (cells, settings, extrinsics and pose).
    copy;
    /// The whole state (geometry, settings, extrinsics, pose, every cell) as bytes,
    /// versioned; `Grid.from_bytes` restores it exactly. Pickling uses this.
    to_bytes;
    /// A grid from `to_bytes()`. Raises `ValueError` on anything else.
    from_bytes;

    own {
        /// Adds sensor-frame points: an `(N, 3)` float32 or float64 array of x, y, z (m).
        /// C-contiguous, Fortran-ordered and strided views are read in place (float64 is
        /// narrowed to the grid's float32 point by point), with the GIL released; only a
        /// misaligned array (a buffer at an odd byte offset) is copied first.
        /// Non-finite and out-of-grid points are counted, not stored.
        ///
        /// `threads` > 1 (0: one per core) splits the points into that many contiguous
        /// chunks (at least 65 536 points each, so small calls stay on one thread): the
        /// calling thread adds the first, each other chunk fills a grid of the same
        /// geometry on its own thread, merged in chunk order (Chan). Counts are those of one
        /// thread; σ equal to rounding. Memory: one more grid per extra thread.
        #[pyo3(signature = (points, *, threads=1))]
        fn ingest(
            &mut self,
            py: Python<'_>,
            points: &Bound<'_, PyAny>,
            threads: i64,
        ) -> PyResult<PyIngestStats> {
            let threads = usize::try_from(threads)
                .ok()
                .filter(|t| *t <= MAX_THREADS)
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "threads must be an integer in [0, {MAX_THREADS}] (0: one per core), got \
                         {threads}"
                    ))
                })?;
            let grid = &mut self.grid;
            let stats = with_points(py, points, |points| match points {
                Points::F32(view) => in_chunks(grid, view, threads, ingest_f32),
                Points::F64(view) => in_chunks(grid, view, threads, ingest_f64),
            })?;
            stats.map(Into::into).map_err(PyRuntimeError::new_err)
        }

        /// One cell. Raises `IndexError` outside the grid.
        fn cell(&self, col: i64, row: i64) -> PyResult<PyCell> {
            let (c, r) = check_cell(&self.grid, col, row)?;
            let state = self
                .grid
                .cell(c, r)
                .ok_or_else(|| PyIndexError::new_err("cell outside the grid"))?;
            let mut out = PyCell {
                col: c,
                row: r,
                state: "empty",
                n: state.count(),
                ri: None,
                mean_m: None,
                std_m: None,
                step_height_m: None,
                ri_upper_95: None,
            };
            match state {
                CellState::Empty => {}
                CellState::TooFew { .. } => out.state = "too_few",
                CellState::Valid {
                    ri, mean_m, std_m, ..
                } => {
                    out.state = "valid";
                    out.ri = Some(ri);
                    out.mean_m = Some(mean_m);
                    out.std_m = Some(std_m);
                    out.step_height_m = self.grid.step_height_m(c, r, BAND_95).ok();
                    out.ri_upper_95 = self.grid.ri_upper_bound(c, r, BAND_95).ok();
                }
            }
            Ok(out)
        }

        /// Probabilistic maximum step height (m) of a valid cell: the width of the central
        /// `probability` band of its elevations (0.95 → 3.92 σ). `None` unless the cell is
        /// valid.
        #[pyo3(signature = (col, row, probability=0.95))]
        fn step_height(&self, col: i64, row: i64, probability: f64) -> PyResult<Option<f32>> {
            let p = self::probability("probability", probability)?;
            let (c, r) = check_cell(&self.grid, col, row)?;
            Ok(self.grid.step_height_m(c, r, p).ok())
        }

        /// Upper confidence bound on a valid cell's RI at `confidence`, from the χ²
        /// distribution of the sample variance of its n points. `None` unless the cell is
        /// valid.
        #[pyo3(signature = (col, row, confidence=0.95))]
        fn ri_upper_bound(&self, col: i64, row: i64, confidence: f64) -> PyResult<Option<f32>> {
            let p = probability("confidence", confidence)?;
            let (c, r) = check_cell(&self.grid, col, row)?;
            Ok(self.grid.ri_upper_bound(c, r, p).ok())
        }

        /// The advised maximum speed over a corridor ahead of the vehicle: the grid cells
        /// any part of which lies in the corridor are read out, a statistic of the valid
        /// ones' RI goes through the speed table, and unknown ground (empty, too-few and
        /// beyond-the-grid cells) is never smooth. Every default is the paper's vehicle
        /// (h = 0.09 m, 1.5 m/s); see docs/speed-advice.md.
        ///
        /// * `pose` — vehicle → map as a 4 × 4 rigid matrix; default the grid's own
        ///   (`set_pose`). The corridor is placed by its position and heading.
        /// * `table` — a `SpeedTable` or its `(ri, speed_mps)` breakpoints; default
        ///   `SpeedTable.PAPER_VEHICLE`.
        /// * `start_m`, `length_m`, `width_m`, `curvature_per_m` — the corridor in the
        ///   vehicle frame: from `start_m` (≥ 0) along the path for `length_m` (> 0),
        ///   `width_m` (> 0) wide, straight or an arc (1 / radius, positive left;
        ///   |k| · width / 2 ≤ 1, |k| · (start + length) ≤ 2π).
        /// * `statistic` — "percentile" (nearest rank, exact; `percentile`, default 0.95;
        ///   "p95" for short), "max_ri" ("max") or "max_ri_upper_bound" ("chi2": the
        ///   largest χ² upper bound of RI at `confidence`, default 0.95).
        /// * `min_known_share` — below this valid share of the corridor's cells (or with
        ///   none valid) `unknown_speed_mps` decides (0 stops), never above what the
        ///   known cells allow nor above the table's top speed.
        ///
        /// Raises `ValueError` naming the argument and its range.
        #[pyo3(signature = (pose=None, *, table=None, start_m=0.0, length_m=3.0, width_m=0.6,
            curvature_per_m=0.0, statistic="percentile", percentile=None, confidence=None,
            min_known_share=0.8, unknown_speed_mps=0.3))]
        #[allow(clippy::too_many_arguments)]
        fn advise_speed(
            &self,
            pose: Option<PyArrayLike2<'_, f64, AllowTypeChange>>,
            table: Option<&Bound<'_, PyAny>>,
            start_m: f64,
            length_m: f64,
            width_m: f64,
            curvature_per_m: f64,
            statistic: &str,
            percentile: Option<f64>,
            confidence: Option<f64>,
            min_known_share: f64,
            unknown_speed_mps: f64,
        ) -> PyResult<crate::advice::PyAdvice> {
            let args = crate::advice::AdviceArgs {
                table,
                start_m,
                length_m,
                width_m,
                curvature_per_m,
                statistic,
                percentile,
                confidence,
                min_known_share,
                unknown_speed_mps,
            };
            crate::advice::advise(&self.grid, pose.as_ref(), &args)
        }
    }
}

/// Unpickles a `ri.Grid` (the callable `Grid.__reduce__` names).
#[pyfunction]
pub fn _restore_grid(data: &[u8]) -> PyResult<PyGrid> {
    PyGrid::from_bytes(data)
}
