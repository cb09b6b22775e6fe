//! # ri-ffi — the C ABI of ri
//!
//! A thin layer over [`ri_core`]: every number comes from the core, this crate only
//! checks pointers, places the grid in memory and translates errors into
//! [`ri_status`] codes. The header `include/ri.h` is generated from this file by a
//! pinned cbindgen (`ffi/cbindgen.toml`); the doc comments here are its documentation.
//!
//! ```
//! use core::ptr;
//! use ri::*;
//!
//! unsafe {
//!     let config = ri_config_default();
//!     let mut grid: *mut ri_grid = ptr::null_mut();
//!     // 25 × 20 cells of 0.2 m ahead of the vehicle, centred on its axis.
//!     assert_eq!(ri_grid_new(25, 20, &config, 0.0, -2.0, &mut grid), ri_status::Ok);
//!     let xyz = [0.5_f32, 0.1, -0.3, 0.52, 0.11, -0.31];
//!     let mut stats = ri_ingest_stats::default();
//!     let p = xyz.as_ptr();
//!     assert_eq!(
//!         ri_grid_ingest(grid, p, p.add(1), p.add(2), 2, 12, &mut stats),
//!         ri_status::Ok
//!     );
//!     assert_eq!(stats.accepted, 2);
//!     ri_grid_free(grid);
//! }
//! ```
//!
//! ## Conventions (the same as docs/c-and-cpp.md, "API conventions")
//!
//! * Every function returns an [`ri_status`] (except the few documented otherwise);
//!   `RI_STATUS_OK` is 0.
//! * Every pointer argument must be non-NULL: NULL returns `RI_STATUS_NULL_ARGUMENT`
//!   and changes nothing. `ri_grid_free(NULL)` is a no-op.
//! * Out-parameters are written only on success. The one exception is the
//!   `out_needed` length of the `ri_grid_copy_*` functions, which is also written when
//!   the buffer is too small, so that the caller learns how much to provide.
//! * No panic crosses the boundary: hosted builds catch it and return
//!   `RI_STATUS_PANIC` (which would be a bug); the core is written not to panic.
//! * A grid is not thread-safe: use one grid per thread (or lock). There is no global
//!   state; different grids may be used from different threads at the same time.
//! * Units: metres and radians, as the names say (`_m`, `_rad`).
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn)]
// The exported types carry their C names (`ri_grid`, `ri_status`), as rustls-ffi does,
// so that the Rust docs, the header and the C code all say the same thing.
#![allow(non_camel_case_types)]
#![cfg_attr(
    not(test),
    warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

use core::ffi::c_char;
use core::mem::{align_of, size_of};
use core::ptr;

use ri_core::{
    CellKind, CellState, Config, ConfigError, Extrinsics, FrameError, IngestError, IngestStats,
    Pose, ReadoutError, Welford,
};

mod advice;
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
mod ahead;
#[cfg(all(feature = "std", target_arch = "x86_64", not(miri)))]
mod avx512;
mod handle;
#[cfg(feature = "std")]
mod heap;
mod parallel;
mod tracked;
mod wide;
pub use advice::*;
#[cfg(feature = "std")]
pub use heap::{ri_grid_free, ri_grid_new, ri_tracked_grid_free, ri_tracked_grid_new};
#[cfg(feature = "std")]
pub use parallel::threads_for;
pub use parallel::{ingest_xyz_parallel, ri_grid_ingest_parallel, ParallelIngestError};
pub use tracked::*;
pub use wide::{
    ingest_isa, ingest_planar, ingest_points, ingest_xyz, ingest_xyz_as, push_blocks, IngestIsa,
};

use handle::{
    copy_out, grid_mut, grid_ref, ingest_args, set_matrix, storage_bytes, Handle, Layout, Placed,
    Transform,
};

/// The result of every fallible call. `RI_STATUS_OK` (0) is success; every other
/// value names what was wrong, and `ri_status_str` gives a sentence for it.
///
/// In C this is a `uint32_t`; new codes may be added at the end in later versions.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ri_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL. Nothing was changed.
    NullArgument = 1,
    /// The grid handle does not point to a live grid (never initialised, freed, or
    /// misaligned).
    InvalidGrid = 2,
    /// `cell_size_m` is outside [0.001, 10000] metres (or NaN), or differs from the grid's own cell size
    /// in `ri_grid_set_config` (changing it would need re-binning).
    CellSize = 3,
    /// `clearance_m` is outside [0.001, 1000] metres (or NaN): the range keeps every
    /// valid RI = sigma / h finite.
    Clearance = 4,
    /// `min_points` is below 2 (a standard deviation needs two points).
    MinPoints = 5,
    /// `cols` or `rows` is 0, `cols * rows` does not fit `uint32_t`, the storage size
    /// does not fit `size_t`, or two grids differ in shape.
    Dimensions = 6,
    /// The grid origin is not finite, or the grid's far edge overflows `float` (also
    /// returned when a scroll would move it there).
    Origin = 7,
    /// The caller's storage is smaller than `ri_grid_storage_size(cols, rows)`.
    StorageTooSmall = 8,
    /// The caller's storage is not aligned to `RI_GRID_ALIGN` bytes.
    StorageMisaligned = 9,
    /// `ri_grid_new` could not allocate.
    OutOfMemory = 10,
    /// A translation, angle or matrix entry is NaN or infinite.
    TransformNonFinite = 11,
    /// The bottom row of a 4 x 4 transform is not `[0, 0, 0, 1]`.
    TransformNotAffine = 12,
    /// The rotation part of a transform is not a rotation (scale, shear or mirror):
    /// it would silently rescale every elevation and so every RI.
    TransformNotRigid = 13,
    /// `stride_bytes` is below 4 (one `float`).
    StrideTooSmall = 14,
    /// `n` points at `stride_bytes` describe more memory than can exist.
    InputTooLarge = 15,
    /// An output buffer holds fewer elements than the grid has cells; `*out_needed`
    /// says how many are needed.
    BufferTooSmall = 16,
    /// `(col, row)` is outside the grid.
    OutsideGrid = 17,
    /// The cell is empty or has fewer than `min_points` points, so it has no RI.
    CellNotValid = 18,
    /// A probability or confidence is not strictly between 0 and 1.
    Probability = 19,
    /// The destination and source of `ri_grid_merge` are the same grid.
    SameGrid = 20,
    /// A panic was caught at the boundary. This is a bug in ri; please report it.
    Panic = 21,
    /// `ri_forgetting.factor` is not in (0, 1] (or NaN).
    ForgetFactor = 22,
    /// `ri_range_noise.sigma_ref_m` is not a finite number of metres >= 0.
    NoiseSigma = 23,
    /// `ri_range_noise.range_ref_m` is not a finite number of metres > 0.
    NoiseRange = 24,
    /// `ri_range_noise.exponent` is not a finite number in [0, 4].
    NoiseExponent = 25,
    // Speed advice (ffi/src/advice.rs) numbers its codes from 40, so that other
    // additions can take 22 on without a clash.
    /// `validity_tolerance` is not 0 or a number in (0, 100].
    ValidityTolerance = 40,
    /// A speed table breakpoint is bad (`*out_bad_index` names it): not finite, a
    /// negative RI or speed, an RI not above the previous one or a speed above it;
    /// or the table has 0 or more than 16 breakpoints.
    SpeedTable = 41,
    /// `corridor.start_m` is not in [0, 10000] m.
    CorridorStart = 42,
    /// `corridor.length_m` is not in (0, 10000] m.
    CorridorLength = 43,
    /// `corridor.width_m` is not in (0, 1000] m.
    CorridorWidth = 44,
    /// `corridor.curvature_per_m` is not finite, or bends the corridor past its turn
    /// centre (|k| * width / 2 > 1) or past a full turn (|k| * (start + length) > 2 pi).
    CorridorCurvature = 45,
    /// The corridor's bounding box covers more than 2^20 cells.
    CorridorTooLarge = 46,
    /// `statistic` is not an `ri_statistic`, or its percentile is not in (0, 1].
    Statistic = 47,
    /// `min_known_share` is not in [0, 1].
    KnownShare = 48,
    /// `unknown_speed_mps` is negative or not finite.
    UnknownSpeed = 49,
}

/// Required alignment (bytes) of the memory given to `ri_grid_init`. `malloc` on
/// 64-bit hosted platforms returns memory aligned at least this much; on other
/// platforms use `aligned_alloc`, `posix_memalign` or an aligned static buffer.
pub const RI_GRID_ALIGN: usize = 16;

/// The state of a cell, as in `ri_cell.state` and the bytes of `ri_grid_copy_states`.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ri_cell_state {
    /// No point fell in the cell.
    Empty = 0,
    /// Fewer than `min_points` points: σ is too uncertain to act on.
    TooFew = 1,
    /// Enough points for a roughness estimate.
    Valid = 2,
}

/// The parameters of the roughness method. Start from `ri_config_default()`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_config {
    /// Edge length of a square grid cell (metres). Smaller cells show more detail but
    /// hold fewer points far from the sensor.
    pub cell_size_m: f32,
    /// The vehicle's ground clearance h (metres): RI = σ / h.
    pub clearance_m: f32,
    /// Fewest points for a cell to be valid (default 30, the point from which the
    /// t-distribution is close to the normal one). At least 2.
    pub min_points: u32,
    /// Confidence-based validity instead of `min_points`: 0 (the default) keeps
    /// `min_points`; t > 0 makes a cell of n >= 2 points valid when the 95 % chi-squared
    /// upper bound on sigma is within t * s of its sample sigma s (t = 0.28 asks for
    /// about the paper's 30 points, 0.5 for 14, 0.2 for 51). At most 100.
    pub validity_tolerance: f32,
}

/// What happened to the points of one `ri_grid_ingest` call. Always
/// `points_in = non_finite + out_of_grid + cell_full + accepted`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ri_ingest_stats {
    /// Points offered.
    pub points_in: u64,
    /// Points with a NaN or infinite coordinate (rejected; e.g. SR4000 pixels the
    /// driver marked invalid).
    pub non_finite: u64,
    /// Points outside the grid's cells, or more than 10 km above or below the map
    /// origin (rejected).
    pub out_of_grid: u64,
    /// Points that fell in a cell whose count was already `UINT32_MAX` (rejected).
    pub cell_full: u64,
    /// Points added to a cell.
    pub accepted: u64,
}

/// One cell's read-out, from `ri_grid_cell`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_cell {
    /// Empty, too few points, or valid.
    pub state: ri_cell_state,
    /// Points in the cell.
    pub count: u32,
    /// Roughness index σ / h (dimensionless); NaN unless the cell is valid.
    pub ri: f32,
    /// Mean elevation (map-frame z, metres); NaN unless the cell is valid.
    pub mean_m: f32,
    /// Sample standard deviation of elevation (n − 1, metres); NaN unless valid.
    pub std_m: f32,
}

/// Where a grid lies in the map, from `ri_grid_geometry`. Cell `(col, row)` covers
/// map x in `[origin_m[0] + col * cell_size_m, + cell_size_m)` and likewise y;
/// flat buffers are row-major, `index = row * cols + col`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_geometry {
    /// Number of columns (along map x).
    pub cols: u32,
    /// Number of rows (along map y).
    pub rows: u32,
    /// Cell edge length (metres).
    pub cell_size_m: f32,
    /// Map-frame x, y of the outer corner of cell (0, 0) (metres).
    pub origin_m: [f32; 2],
}

/// Counts over a whole grid, from `ri_grid_summary`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_summary {
    /// Cells with no point.
    pub empty: u32,
    /// Cells with fewer than `min_points` points.
    pub too_few: u32,
    /// Valid cells.
    pub valid: u32,
    /// Largest RI over valid cells; NaN if there are none.
    pub max_ri: f32,
    /// Mean RI over valid cells; NaN if there are none.
    pub mean_ri: f32,
}

/// One entry of `ri_grid_roughest`: a valid cell and its RI.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ri_rough_cell {
    /// Column (map x).
    pub col: u32,
    /// Row (map y).
    pub row: u32,
    /// Roughness index.
    pub ri: f32,
    /// Points in the cell.
    pub n: u32,
}

// `ri_grid_roughest` lets the core write straight into the caller's array, so the C
// struct must have exactly the core's layout.
const _: () = {
    use core::mem::offset_of;
    use ri_core::RoughCell;
    assert!(size_of::<ri_rough_cell>() == size_of::<RoughCell>());
    assert!(align_of::<ri_rough_cell>() == align_of::<RoughCell>());
    assert!(offset_of!(ri_rough_cell, col) == offset_of!(RoughCell, col));
    assert!(offset_of!(ri_rough_cell, row) == offset_of!(RoughCell, row));
    assert!(offset_of!(ri_rough_cell, ri) == offset_of!(RoughCell, ri));
    assert!(offset_of!(ri_rough_cell, n) == offset_of!(RoughCell, n));
};

/// A roughness grid (opaque). It lives at the start of the memory given to
/// `ri_grid_init` (or allocated by `ri_grid_new`), with its cells right after it.
pub struct ri_grid {
    placed: Placed<Welford>,
}

impl Handle for ri_grid {
    type Cell = Welford;
    const MAGIC: u64 = 0x7269_5f67_7269_6431; // "ri_grid1"
    fn wrap(placed: Placed<Welford>) -> Self {
        ri_grid { placed }
    }
    unsafe fn placed(h: *const Self) -> *const Placed<Welford> {
        // SAFETY: the caller's promise; no reference is formed.
        unsafe { ptr::addr_of!((*h).placed) }
    }
}

const _: () = {
    assert!(align_of::<ri_grid>() <= RI_GRID_ALIGN);
    assert!(core::mem::offset_of!(ri_grid, placed) == 0);
    assert!(RI_GRID_ALIGN.is_multiple_of(align_of::<Welford>()));
    assert!(CellKind::Empty as u32 == ri_cell_state::Empty as u32);
    assert!(CellKind::TooFew as u32 == ri_cell_state::TooFew as u32);
    assert!(CellKind::Valid as u32 == ri_cell_state::Valid as u32);
};

impl From<ConfigError> for ri_status {
    fn from(e: ConfigError) -> Self {
        match e {
            ConfigError::CellSize => ri_status::CellSize,
            ConfigError::Clearance => ri_status::Clearance,
            ConfigError::MinPoints => ri_status::MinPoints,
            ConfigError::Dimensions => ri_status::Dimensions,
            ConfigError::Origin => ri_status::Origin,
            ConfigError::CellBuffer => ri_status::StorageTooSmall,
            ConfigError::ValidityTolerance => ri_status::ValidityTolerance,
        }
    }
}

impl From<FrameError> for ri_status {
    fn from(e: FrameError) -> Self {
        match e {
            FrameError::NonFinite => ri_status::TransformNonFinite,
            FrameError::NotAffine => ri_status::TransformNotAffine,
            FrameError::NotRigid => ri_status::TransformNotRigid,
        }
    }
}

impl From<IngestError> for ri_status {
    fn from(e: IngestError) -> Self {
        match e {
            IngestError::StrideTooSmall { .. } => ri_status::StrideTooSmall,
            // The slice lengths are computed from n and the stride here, so these
            // cannot happen; if they ever did, "too large" is the honest family.
            IngestError::BufferTooShort { .. }
            | IngestError::NotMultipleOf3 { .. }
            | IngestError::LengthMismatch { .. } => ri_status::InputTooLarge,
        }
    }
}

impl From<ReadoutError> for ri_status {
    fn from(e: ReadoutError) -> Self {
        match e {
            ReadoutError::BufferTooSmall { .. } => ri_status::BufferTooSmall,
            ReadoutError::OutsideGrid => ri_status::OutsideGrid,
            ReadoutError::NotValid => ri_status::CellNotValid,
            ReadoutError::Probability => ri_status::Probability,
        }
    }
}

impl From<ri_config> for Config {
    fn from(c: ri_config) -> Self {
        Config {
            cell_size_m: c.cell_size_m,
            clearance_m: c.clearance_m,
            min_points: c.min_points,
            validity_tolerance: c.validity_tolerance,
        }
    }
}

impl From<Config> for ri_config {
    fn from(c: Config) -> Self {
        ri_config {
            cell_size_m: c.cell_size_m,
            clearance_m: c.clearance_m,
            min_points: c.min_points,
            validity_tolerance: c.validity_tolerance,
        }
    }
}

impl From<IngestStats> for ri_ingest_stats {
    fn from(s: IngestStats) -> Self {
        ri_ingest_stats {
            points_in: s.points_in,
            non_finite: s.non_finite,
            out_of_grid: s.out_of_grid,
            cell_full: s.cell_full,
            accepted: s.accepted,
        }
    }
}

impl From<CellState> for ri_cell {
    fn from(s: CellState) -> Self {
        match s {
            CellState::Empty => ri_cell {
                state: ri_cell_state::Empty,
                count: 0,
                ri: f32::NAN,
                mean_m: f32::NAN,
                std_m: f32::NAN,
            },
            CellState::TooFew { n } => ri_cell {
                state: ri_cell_state::TooFew,
                count: n,
                ri: f32::NAN,
                mean_m: f32::NAN,
                std_m: f32::NAN,
            },
            CellState::Valid {
                ri,
                n,
                mean_m,
                std_m,
            } => ri_cell {
                state: ri_cell_state::Valid,
                count: n,
                ri,
                mean_m,
                std_m,
            },
        }
    }
}

/// Runs the body of an export; on hosted builds a panic becomes `RI_STATUS_PANIC`
/// instead of unwinding into C (on bare metal the panic handler halts).
fn guard(body: impl FnOnce() -> Result<(), ri_status>) -> ri_status {
    #[cfg(feature = "std")]
    let result = std::panic::catch_unwind(core::panic::AssertUnwindSafe(body))
        .unwrap_or(Err(ri_status::Panic));
    #[cfg(not(feature = "std"))]
    let result = body();
    match result {
        Ok(()) => ri_status::Ok,
        Err(status) => status,
    }
}

/// `Some(&T)` for a non-NULL pointer.
///
/// # Safety
/// A non-NULL `p` must point to a valid, initialised `T` for `'a`.
unsafe fn arg<'a, T>(p: *const T) -> Result<&'a T, ri_status> {
    // SAFETY: the caller's promise.
    unsafe { p.as_ref() }.ok_or(ri_status::NullArgument)
}

/// Writes an out-parameter (the caller has checked it for NULL).
///
/// # Safety
/// `out` must be valid for writing a `T`.
unsafe fn put<T>(out: *mut T, value: T) {
    // SAFETY: the caller's promise. `write` does not drop (or read) the old value,
    // which may be uninitialised memory.
    unsafe { out.write(value) }
}

/// Fails with `RI_STATUS_NULL_ARGUMENT` if any pointer is NULL.
fn non_null(pointers: &[bool]) -> Result<(), ri_status> {
    if pointers.iter().any(|&is_null| is_null) {
        Err(ri_status::NullArgument)
    } else {
        Ok(())
    }
}

/// A sentence describing a status code (static, NUL-terminated, never NULL; unknown
/// codes give "unknown ri_status").
///
/// Takes a plain `uint32_t` so that any value, even one not in `ri_status`, is safe
/// to pass.
///
/// # Safety
/// None: any value may be passed. The returned string must not be freed or written.
#[no_mangle]
pub unsafe extern "C" fn ri_status_str(status: u32) -> *const c_char {
    let s: &'static core::ffi::CStr = match status {
        0 => c"ok",
        1 => c"a required pointer argument was NULL",
        2 => c"the grid handle does not point to a live grid",
        3 => c"cell_size_m must be a number of metres in [0.001, 10000] and cannot change on a live grid",
        4 => c"clearance_m must be a number of metres in [0.001, 1000]",
        5 => c"min_points must be >= 2",
        6 => c"cols and rows must be >= 1, cols * rows must fit uint32_t, and grids must match in shape",
        7 => c"the grid origin must be finite and the grid extent must fit float",
        8 => c"the storage is smaller than ri_grid_storage_size(cols, rows)",
        9 => c"the storage is not aligned to RI_GRID_ALIGN bytes",
        10 => c"out of memory",
        11 => c"transform entries must all be finite",
        12 => c"the bottom row of a 4x4 transform must be [0, 0, 0, 1]",
        13 => c"the rotation part must be orthonormal with determinant +1 (no scale or shear)",
        14 => c"stride_bytes must be >= 4 (one float)",
        15 => c"n points at stride_bytes describe more memory than can exist",
        16 => c"the output buffer is too small; *out_needed holds the length needed",
        17 => c"cell index outside the grid",
        18 => c"the cell has fewer than min_points points, so no RI",
        19 => c"probability must be in (0, 1)",
        20 => c"destination and source are the same grid",
        21 => c"a panic was caught at the C boundary (a bug in ri)",
        22 => c"forgetting factor must be a number in (0, 1] (1 = no forgetting)",
        23 => c"noise sigma_ref_m must be a finite number of metres >= 0",
        24 => c"noise range_ref_m must be a finite number of metres > 0",
        25 => c"noise exponent must be a finite number in [0, 4]",
        40 => c"validity_tolerance must be 0 (use min_points) or a fraction of sigma in (0, 100]",
        41 => c"speed table: 1 to 16 breakpoints, finite, ri >= 0 and increasing, speed_mps >= 0 and not increasing (*out_bad_index names the breakpoint)",
        42 => c"corridor start_m must be a number of metres in [0, 10000]",
        43 => c"corridor length_m must be a number of metres in (0, 10000]",
        44 => c"corridor width_m must be a number of metres in (0, 1000]",
        45 => c"corridor curvature_per_m must be finite, |k| * width_m / 2 <= 1 and |k| * (start_m + length_m) <= 2 pi",
        46 => c"the corridor covers more than 1048576 cells: use larger cells or a smaller corridor",
        47 => c"statistic must be an ri_statistic; percentile in (0, 1], confidence in (0, 1)",
        48 => c"min_known_share must be in [0, 1]",
        49 => c"unknown_speed_mps must be a finite number >= 0 (0 stops)",
        _ => c"unknown ri_status",
    };
    s.as_ptr()
}

/// The library version, e.g. "0.1.0" (static, NUL-terminated, never NULL).
///
/// # Safety
/// None. The returned string must not be freed or written.
#[no_mangle]
pub unsafe extern "C" fn ri_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// The paper's reference setting: 0.2 m cells, 0.09 m clearance, 30 points per cell.
///
/// # Safety
/// None.
#[no_mangle]
pub unsafe extern "C" fn ri_config_default() -> ri_config {
    Config::PAPER.into()
}

/// Checks every field of `config`: `RI_STATUS_OK`, or `RI_STATUS_CELL_SIZE`,
/// `RI_STATUS_CLEARANCE`, `RI_STATUS_MIN_POINTS`, `RI_STATUS_NULL_ARGUMENT`.
///
/// # Safety
/// `config` must be NULL or point to a readable `ri_config`.
#[no_mangle]
pub unsafe extern "C" fn ri_config_validate(config: *const ri_config) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let config = unsafe { arg(config) }?;
        Config::from(*config).validate()?;
        Ok(())
    })
}

/// Bytes of storage a `cols` × `rows` grid needs (the handle and its cells), for
/// `ri_grid_init`. Returns 0 if `cols` or `rows` is 0 or the size does not fit.
/// The storage must also be aligned to `RI_GRID_ALIGN`.
///
/// # Safety
/// None.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_storage_size(cols: u32, rows: u32) -> usize {
    storage_bytes::<ri_grid>(cols, rows).unwrap_or(0)
}

/// Places a `cols` × `rows` grid in caller-provided memory; nothing is allocated.
/// Cell (0, 0) has its outer corner at map `(origin_x_m, origin_y_m)`; extrinsics and
/// pose start as identity. On success `*out_grid` is the handle (equal to `storage`).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`; the config errors of `ri_config_validate`;
/// `RI_STATUS_DIMENSIONS`, `RI_STATUS_ORIGIN`; `RI_STATUS_STORAGE_MISALIGNED` unless
/// `storage` is aligned to `RI_GRID_ALIGN`; `RI_STATUS_STORAGE_TOO_SMALL` if
/// `storage_size < ri_grid_storage_size(cols, rows)`.
///
/// The grid needs no teardown: when done, reuse or release the memory.
///
/// # Safety
/// `storage` must be valid for reads and writes of `storage_size` bytes, and must
/// stay valid, and be used only through the returned handle, while the grid is used.
/// `config` and `out_grid` must be NULL or valid for reading / writing one value.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_init(
    storage: *mut core::ffi::c_void,
    storage_size: usize,
    cols: u32,
    rows: u32,
    config: *const ri_config,
    origin_x_m: f32,
    origin_y_m: f32,
    out_grid: *mut *mut ri_grid,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe {
        handle::init(
            storage,
            storage_size,
            cols,
            rows,
            config,
            origin_x_m,
            origin_y_m,
            out_grid,
        )
    }
}

/// Sets the sensor → vehicle transform (where the sensor is mounted): translation in
/// metres, then R = Rz(yaw) · Ry(pitch) · Rx(roll) in radians. The vehicle frame is x
/// forward, y left, z up. Applies to the following ingests.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_TRANSFORM_NON_FINITE` (the grid keeps its old transform).
///
/// # Safety
/// `grid` must be NULL or a handle from `ri_grid_init` / `ri_grid_new` that is not
/// in use by another thread.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_extrinsics_rpy(
    grid: *mut ri_grid,
    x_m: f32,
    y_m: f32,
    z_m: f32,
    roll_rad: f32,
    pitch_rad: f32,
    yaw_rad: f32,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_mut(grid) }?;
        grid.set_extrinsics(Extrinsics::from_translation_rpy(
            [x_m, y_m, z_m],
            roll_rad,
            pitch_rad,
            yaw_rad,
        )?);
        Ok(())
    })
}

/// Reads 16 floats, a row-major 4 × 4 homogeneous matrix (translation in elements
/// 3, 7, 11).
///
/// # Safety
/// `m` must be NULL or valid for reading 16 floats.
unsafe fn matrix_arg<'a>(m: *const f32) -> Result<&'a [f32; 16], ri_status> {
    // SAFETY: the caller's promise; `[f32; 16]` has the alignment of `f32`.
    unsafe { arg(m.cast::<[f32; 16]>()) }
}

/// Sets the sensor → vehicle transform from a row-major 4 × 4 matrix `m` (16 floats,
/// translation in `m[3]`, `m[7]`, `m[11]`, metres). It must be rigid.
///
/// Row-major: `m[4 * row + col]`. Eigen's default storage (and glm's, OpenGL's) is
/// column-major; pass that to `ri_grid_set_extrinsics_matrix_col_major`. Given here, a
/// column-major rigid matrix with a translation is refused as not affine, but a pure
/// rotation would be accepted as its inverse.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_TRANSFORM_NON_FINITE`, `RI_STATUS_TRANSFORM_NOT_AFFINE`,
/// `RI_STATUS_TRANSFORM_NOT_RIGID` (the grid keeps its old transform).
///
/// # Safety
/// `grid` as for `ri_grid_set_extrinsics_rpy`; `m` must be NULL or valid for reading
/// 16 floats.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_extrinsics_matrix(
    grid: *mut ri_grid,
    m: *const f32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::RowMajor, Transform::Extrinsics) }
}

/// Sets the vehicle → map transform (where the vehicle is), as
/// `ri_grid_set_extrinsics_rpy`. Keep map coordinates local (metres from a nearby
/// origin): in `float`, 300 km from the origin is resolved to only ~3 cm.
///
/// Errors: as `ri_grid_set_extrinsics_rpy`.
///
/// # Safety
/// As `ri_grid_set_extrinsics_rpy`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_pose_rpy(
    grid: *mut ri_grid,
    x_m: f32,
    y_m: f32,
    z_m: f32,
    roll_rad: f32,
    pitch_rad: f32,
    yaw_rad: f32,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_mut(grid) }?;
        grid.set_pose(Pose::from_translation_rpy(
            [x_m, y_m, z_m],
            roll_rad,
            pitch_rad,
            yaw_rad,
        )?);
        Ok(())
    })
}

/// Sets the vehicle → map transform from a row-major 4 × 4 matrix, as
/// `ri_grid_set_extrinsics_matrix` (column-major: `ri_grid_set_pose_matrix_col_major`).
///
/// Errors: as `ri_grid_set_extrinsics_matrix`.
///
/// # Safety
/// As `ri_grid_set_extrinsics_matrix`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_pose_matrix(grid: *mut ri_grid, m: *const f32) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::RowMajor, Transform::Pose) }
}

/// Sets the sensor → vehicle transform from a column-major 4 × 4 matrix `m` (16
/// floats, translation in `m[12]`, `m[13]`, `m[14]`, metres): the layout of Eigen's
/// `Matrix4f::data()` (and `Isometry3f::matrix().data()`), glm and OpenGL. It must be
/// rigid. Otherwise as `ri_grid_set_extrinsics_matrix`, which takes row-major.
///
/// Errors: as `ri_grid_set_extrinsics_matrix` (the grid keeps its old transform).
///
/// # Safety
/// As `ri_grid_set_extrinsics_matrix`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_extrinsics_matrix_col_major(
    grid: *mut ri_grid,
    m: *const f32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::ColMajor, Transform::Extrinsics) }
}

/// Sets the vehicle → map transform from a column-major 4 × 4 matrix, as
/// `ri_grid_set_extrinsics_matrix_col_major`.
///
/// Errors: as `ri_grid_set_extrinsics_matrix`.
///
/// # Safety
/// As `ri_grid_set_extrinsics_matrix`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_pose_matrix_col_major(
    grid: *mut ri_grid,
    m: *const f32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::ColMajor, Transform::Pose) }
}

/// Bytes spanned by `n` values every `stride_bytes` bytes, the last one a float.
fn strided_len(n: usize, stride_bytes: usize) -> Result<usize, ri_status> {
    if n == 0 {
        return Ok(0);
    }
    (n - 1)
        .checked_mul(stride_bytes)
        .and_then(|b| b.checked_add(size_of::<f32>()))
        .filter(|&b| b <= isize::MAX as usize)
        .ok_or(ri_status::InputTooLarge)
}

/// Adds `n` sensor-frame points (metres): point i has coordinates
/// `*(const float*)((const char*)x + i * stride_bytes)`, and likewise y and z. So
/// without copying:
///
/// * SR4000 planar images (`SR_CoordTrfFlt` with pitch 4): three arrays, stride 4;
/// * interleaved `float xyz[3 * n]`: `x = xyz, y = xyz + 1, z = xyz + 2`, stride 12;
/// * PCL `pcl::PointXYZ` (16 bytes, padded): `&pts[0].x, &pts[0].y, &pts[0].z`,
///   stride 16 (`sizeof(pcl::PointXYZ)`).
///
/// The floats are read byte-wise, so any stride ≥ 4 works (packed records too).
/// Each point goes through
/// pose ∘ extrinsics; NaN/inf points and points outside the grid are counted in
/// `*out_stats` and skipped (a valid call, not an error).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT` (all pointers are required, even for n = 0),
/// `RI_STATUS_INVALID_GRID`, `RI_STATUS_STRIDE_TOO_SMALL` (stride < 4),
/// `RI_STATUS_INPUT_TOO_LARGE`. On error nothing is ingested.
///
/// # Safety
/// `grid` as for `ri_grid_set_extrinsics_rpy`. For n > 0, each of `x`, `y`, `z` must
/// be valid for reading `(n - 1) * stride_bytes + 4` bytes, which must not overlap
/// the grid's storage. `out_stats` must be NULL or valid for writing.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_ingest(
    grid: *mut ri_grid,
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
    out_stats: *mut ri_ingest_stats,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe {
        handle::ingest(grid, x, y, z, n, stride_bytes, out_stats, |g, p| {
            wide::ingest_strided(g, &p, 0, n)
        })
    }
}

/// A caller's strided point buffers, checked by [`ingest_args`]: point `i < n` has
/// its coordinates at byte `i · stride_bytes` of `x`, `y` and `z`.
///
/// Each float is read on its own, unaligned, straight from the caller's pointer. No
/// slice is formed over the records: the padding between the floats (e.g. of a C
/// struct, often uninitialised) is never borrowed, let alone read, and packed records
/// at any address work.
#[derive(Clone, Copy)]
struct StridedPoints {
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
}

// SAFETY: the buffers are only read, and the contract of the ingest functions (under
// which `ingest_args` made this) keeps them valid and unchanged for the call, which
// outlives every thread that reads them.
#[cfg(feature = "std")]
unsafe impl Sync for StridedPoints {}

impl StridedPoints {
    /// Points `start..end` (clamped to `n`).
    fn range(&self, start: usize, end: usize) -> impl Iterator<Item = [f32; 3]> + '_ {
        let read = move |p: *const f32, i: usize| {
            // SAFETY: `i < n`, so the 4 bytes at `i * stride_bytes` lie within the
            // `strided_len(n, stride_bytes) <= isize::MAX` bytes that the caller's
            // contract makes readable from `p` (and the offset cannot overflow).
            unsafe { p.byte_add(i * self.stride_bytes).read_unaligned() }
        };
        (start..end.min(self.n)).map(move |i| [read(self.x, i), read(self.y, i), read(self.z, i)])
    }

    /// Points `start..end` (clamped to `n`) as one interleaved `[x0, y0, z0, x1, …]`
    /// slice, when the buffers are exactly that: stride 12, `y = x + 1`, `z = x + 2`
    /// and 4-byte aligned (a C `float xyz[3 * n]`). No padding lies between such
    /// records, so the slice borrows only the caller's floats.
    #[cfg(feature = "std")]
    fn as_xyz(&self, start: usize, end: usize) -> Option<&[f32]> {
        let end = end.min(self.n);
        let start = start.min(end);
        let interleaved = self.stride_bytes == 12
            && self.y == self.x.wrapping_add(1)
            && self.z == self.x.wrapping_add(2)
            && self.x.is_aligned();
        if !interleaved || start == end {
            return None;
        }
        // SAFETY: the caller's contract makes `(n − 1) · 12 + 4` bytes readable from
        // each of x, y = x + 4 bytes and z = x + 8 bytes, overlapping ranges of one
        // buffer whose union is the `12 · n` bytes from x; aligned (checked), valid
        // `f32`s (every bit pattern is), not written during the call (the contract)
        // and not the grid's memory. Points `start..end` are floats `3 · start` to
        // `3 · end` of it.
        Some(unsafe { core::slice::from_raw_parts(self.x.add(3 * start), 3 * (end - start)) })
    }

    /// Points `start..end` (clamped to `n`) as three planar slices, when the stride
    /// is 4 and the pointers are 4-byte aligned (the SR4000's x, y, z images).
    #[cfg(feature = "std")]
    fn as_planar(&self, start: usize, end: usize) -> Option<[&[f32]; 3]> {
        let end = end.min(self.n);
        let start = start.min(end);
        let planar = self.stride_bytes == 4
            && self.x.is_aligned()
            && self.y.is_aligned()
            && self.z.is_aligned();
        if !planar || start == end {
            return None;
        }
        // SAFETY: the caller's contract makes `4 · n` bytes readable from each of x,
        // y and z, unchanged during the call and apart from the grid's memory;
        // aligned (checked) and valid `f32`s (every bit pattern is).
        let plane =
            |p: *const f32| unsafe { core::slice::from_raw_parts(p.add(start), end - start) };
        Some([plane(self.x), plane(self.y), plane(self.z)])
    }
}

/// Empties every cell (an ego grid does this once per frame). Transforms stay.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// As `ri_grid_set_extrinsics_rpy`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_clear(grid: *mut ri_grid) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        unsafe { grid_mut(grid) }?.clear();
        Ok(())
    })
}

/// The state of cell `(col, row)` (col along map x, row along map y) into `*out`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, `RI_STATUS_OUTSIDE_GRID`.
///
/// # Safety
/// `grid` must be NULL or a live handle not being modified by another thread; `out`
/// must be NULL or valid for writing.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_cell(
    grid: *const ri_grid,
    col: u32,
    row: u32,
    out: *mut ri_cell,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null()])?;
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_ref(grid) }?;
        let state = grid.cell(col, row).ok_or(ri_status::OutsideGrid)?;
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out, state.into()) };
        Ok(())
    })
}

/// Copies the RI of every cell into `out[0 .. cols * rows]`, row-major
/// (`index = row * cols + col`); NaN where a cell is not valid.
///
/// `*out_needed` is set to `cols * rows` on success and on
/// `RI_STATUS_BUFFER_TOO_SMALL` (then `out` is untouched), so a caller can ask with
/// `out_len = 0` and a dummy non-NULL `out`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_BUFFER_TOO_SMALL`.
///
/// # Safety
/// `grid` as for `ri_grid_cell`; `out` must be NULL or valid for writing `out_len`
/// elements; `out_needed` must be NULL or valid for writing.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_copy_ri(
    grid: *const ri_grid,
    out: *mut f32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_ri(o)) }
}

/// Copies the point count of every cell, as `ri_grid_copy_ri`.
///
/// # Safety
/// As `ri_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_copy_counts(
    grid: *const ri_grid,
    out: *mut u32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_counts(o)) }
}

/// Copies the mean elevation of every cell (metres; NaN where not valid), as
/// `ri_grid_copy_ri`.
///
/// # Safety
/// As `ri_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_copy_mean_m(
    grid: *const ri_grid,
    out: *mut f32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_mean_m(o)) }
}

/// Copies the elevation standard deviation of every cell (metres; NaN where not
/// valid), as `ri_grid_copy_ri`.
///
/// # Safety
/// As `ri_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_copy_std_m(
    grid: *const ri_grid,
    out: *mut f32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_std_m(o)) }
}

/// Copies the `ri_cell_state` of every cell as one byte each (0 empty, 1 too few,
/// 2 valid), as `ri_grid_copy_ri`.
///
/// # Safety
/// As `ri_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_copy_states(
    grid: *const ri_grid,
    out: *mut u8,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_states(o)) }
}

/// Probabilistic maximum step height of a valid cell (metres): the width of the
/// central `probability` band of its elevations, 2 · z((1 + p) / 2) · σ (3.92 σ for
/// p = 0.95), into `*out_m`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_OUTSIDE_GRID`, `RI_STATUS_CELL_NOT_VALID`, `RI_STATUS_PROBABILITY`.
///
/// # Safety
/// As `ri_grid_cell`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_step_height_m(
    grid: *const ri_grid,
    col: u32,
    row: u32,
    probability: f32,
    out_m: *mut f32,
) -> ri_status {
    guard(|| {
        non_null(&[out_m.is_null()])?;
        // SAFETY: the caller's contract.
        let h = unsafe { grid_ref(grid) }?.step_height_m(col, row, probability)?;
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_m, h) };
        Ok(())
    })
}

/// Upper confidence bound on a valid cell's RI at `confidence` (e.g. 0.95), from the
/// χ² distribution of the sample variance of its n points, into `*out_ri`. Few points
/// give a wide bound (30 points at 0.95: 1.28 × RI).
///
/// Errors: as `ri_grid_step_height_m`.
///
/// # Safety
/// As `ri_grid_cell`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_ri_upper_bound(
    grid: *const ri_grid,
    col: u32,
    row: u32,
    confidence: f32,
    out_ri: *mut f32,
) -> ri_status {
    guard(|| {
        non_null(&[out_ri.is_null()])?;
        // SAFETY: the caller's contract.
        let b = unsafe { grid_ref(grid) }?.ri_upper_bound(col, row, confidence)?;
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_ri, b) };
        Ok(())
    })
}

/// Counts of empty / too-few / valid cells and the RI range, into `*out`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// As `ri_grid_cell`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_summary(grid: *const ri_grid, out: *mut ri_summary) -> ri_status {
    guard(|| {
        non_null(&[out.is_null()])?;
        // SAFETY: the caller's contract.
        let s = unsafe { grid_ref(grid) }?.summary();
        let summary = ri_summary {
            empty: s.empty,
            too_few: s.too_few,
            valid: s.valid,
            max_ri: s.max_ri.unwrap_or(f32::NAN),
            mean_ri: s.mean_ri.unwrap_or(f32::NAN),
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out, summary) };
        Ok(())
    })
}

/// The grid's shape and placement in the map, into `*out` (the origin moves with
/// `ri_grid_scroll` / `ri_grid_follow`).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// As `ri_grid_cell`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_geometry(
    grid: *const ri_grid,
    out: *mut ri_geometry,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null()])?;
        // SAFETY: the caller's contract.
        let g = *unsafe { grid_ref(grid) }?.geometry();
        let geometry = ri_geometry {
            cols: g.cols(),
            rows: g.rows(),
            cell_size_m: g.cell_size_m(),
            origin_m: g.origin_m(),
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out, geometry) };
        Ok(())
    })
}

/// The grid's configuration, into `*out`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// As `ri_grid_cell`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_get_config(
    grid: *const ri_grid,
    out: *mut ri_config,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null()])?;
        // SAFETY: the caller's contract.
        let config = *unsafe { grid_ref(grid) }?.config();
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out, config.into()) };
        Ok(())
    })
}

/// Changes clearance and `min_points` (read-out settings: accumulated points stay).
/// `config->cell_size_m` must equal the grid's (else `RI_STATUS_CELL_SIZE`).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, the config errors.
///
/// # Safety
/// `grid` as for `ri_grid_set_extrinsics_rpy`; `config` must be NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_set_config(
    grid: *mut ri_grid,
    config: *const ri_config,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let config = unsafe { arg(config) }?;
        // SAFETY: the caller's contract.
        unsafe { grid_mut(grid) }?.set_config((*config).into())?;
        Ok(())
    })
}

/// Moves the grid over the map by whole cells (a rolling world-fixed map): logical
/// cell (c, r) afterwards covers the ground that (c + d_cols, r + d_rows) covered
/// before. Cells that stay in view keep their points; those coming into view start
/// empty.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, `RI_STATUS_ORIGIN`
/// (the new origin would not be finite; nothing changed).
///
/// # Safety
/// As `ri_grid_set_extrinsics_rpy`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_scroll(grid: *mut ri_grid, d_cols: i32, d_rows: i32) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        if unsafe { grid_mut(grid) }?.scroll(d_cols, d_rows) {
            Ok(())
        } else {
            Err(ri_status::Origin)
        }
    })
}

/// Scrolls so that map point `(x_m, y_m)` (typically the vehicle) lies in the grid's
/// central cell; call it every frame for a rolling map. The shift made is written to
/// `*out_d_cols`, `*out_d_rows` (0, 0 if none was needed or possible).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// As `ri_grid_set_extrinsics_rpy`; the out-pointers must be NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_follow(
    grid: *mut ri_grid,
    x_m: f32,
    y_m: f32,
    out_d_cols: *mut i32,
    out_d_rows: *mut i32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { handle::follow(grid, x_m, y_m, out_d_cols, out_d_rows) }
}

/// Folds every cell of `src` into `dst`, as if `dst` had seen all of `src`'s points
/// (tiles, or grids filled on several threads — one grid per thread, then merge).
/// Both must have the same geometry. `*out_overflowed` receives the number of cells
/// that could not merge because their count would overflow (normally 0).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, `RI_STATUS_SAME_GRID`,
/// `RI_STATUS_DIMENSIONS` (geometries differ; nothing changed).
///
/// # Safety
/// `dst` as for `ri_grid_set_extrinsics_rpy`, `src` as for `ri_grid_cell`; their
/// storages must not overlap. `out_overflowed` must be NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_merge(
    dst: *mut ri_grid,
    src: *const ri_grid,
    out_overflowed: *mut u32,
) -> ri_status {
    guard(|| {
        non_null(&[out_overflowed.is_null()])?;
        if ptr::eq(dst.cast_const(), src) && !dst.is_null() {
            return Err(ri_status::SameGrid);
        }
        // SAFETY: the caller's contract; distinct grids (checked above).
        let src = unsafe { grid_ref(src) }?;
        // SAFETY: as above.
        let dst = unsafe { grid_mut(dst) }?;
        let overflowed = dst.merge_from(src)?;
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_overflowed, overflowed) };
        Ok(())
    })
}

/// The roughest valid cells, roughest first (ties: lower row-major index first), into
/// `out[0 .. *out_written]`: as many as `out_len` allows or the grid has valid cells.
/// What a speed planner asks: "where is the worst ground ahead, and how bad is it".
/// `out_len` may be 0 (then `*out_written` is 0).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`.
///
/// # Safety
/// `grid` as for `ri_grid_cell`; `out` must be valid for writing `out_len` elements
/// and `out_written` for writing one `size_t`.
#[no_mangle]
pub unsafe extern "C" fn ri_grid_roughest(
    grid: *const ri_grid,
    out: *mut ri_rough_cell,
    out_len: usize,
    out_written: *mut usize,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null(), out_written.is_null()])?;
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_ref(grid) }?;
        // The core fills exactly `min(out_len, valid cells)` entries; only those are
        // borrowed. `out` may be uninitialised (and, for `out_len` 0, any non-NULL
        // pointer), while a slice must hold initialised values: those entries are
        // set through raw writes first, and nothing past them is touched.
        let valid = grid
            .states()
            .filter(|s| matches!(s, CellState::Valid { .. }))
            .count();
        let len = out_len.min(valid);
        let out = out.cast::<ri_core::RoughCell>();
        let written = if len == 0 {
            0
        } else {
            for i in 0..len {
                // SAFETY: `i < len <= out_len` elements the caller made writable;
                // `ri_rough_cell` has `RoughCell`'s layout (checked at compile time).
                unsafe { out.add(i).write(ri_core::RoughCell::default()) };
            }
            // SAFETY: as above, and the `len` elements are initialised.
            grid.roughest_into(unsafe { core::slice::from_raw_parts_mut(out, len) })
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_written, written) };
        Ok(())
    })
}

#[cfg(all(not(feature = "std"), target_os = "none"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // Only in the bare-metal staticlib. ri-core is written not to panic; if it ever
    // did, halting is the one safe thing a C firmware can expect (its watchdog resets).
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(test)]
mod tests;
