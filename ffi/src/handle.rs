//! What the two grid handles of the C ABI share. `ri_grid` ([`Welford`] cells) and
//! `ri_tracked_grid` ([`ri_core::Tracked`] cells) are the same thing over a different
//! cell: a [`Placed`] header at the start of the caller's (or the heap's) memory, the
//! cells right after it. The checks, the placement and the bodies of the exports both
//! offer are written once here, generic over the handle, so that the two cannot drift
//! apart in what they check or in which order.
//!
//! [`Welford`]: ri_core::Welford

use core::mem::{align_of, size_of};
use core::ptr::{self, NonNull};

use ri_core::{
    Accumulator, CellStorage, Config, Extrinsics, Grid, GridGeometry, IngestStats, Pose,
    ReadoutError,
};

use crate::{
    arg, guard, matrix_arg, non_null, put, ri_config, ri_ingest_stats, ri_status, strided_len,
    StridedPoints, RI_GRID_ALIGN,
};

/// What a handle holds, at the start of its storage. `repr(C)` puts the marker first
/// whatever the cell type, and each handle type asserts that its `Placed` is at offset
/// 0: so checking one type's handle as the other's reads an initialised `u64` marker
/// (which then does not match), never the other's padding.
#[repr(C)]
pub(crate) struct Placed<C: Accumulator> {
    /// The handle type's [`Handle::MAGIC`] while the grid is live: catches
    /// uninitialised or freed handles, and one handle type passed as the other.
    pub(crate) magic: u64,
    /// Bytes to give back to the allocator (`ri_*grid_new`); 0 for caller memory.
    #[cfg_attr(not(feature = "std"), allow(dead_code))]
    pub(crate) heap_size: usize,
    pub(crate) grid: Grid<CallerCells<C>>,
}

/// A C grid handle type: an opaque struct (cbindgen's `typedef struct ri_grid ri_grid`)
/// around a [`Placed`] of its cell type.
pub(crate) trait Handle: Sized {
    /// The accumulator in each cell.
    type Cell: Accumulator;
    /// Marks a live handle of this type.
    const MAGIC: u64;
    /// The handle around a placed grid.
    fn wrap(placed: Placed<Self::Cell>) -> Self;
    /// The address of the [`Placed`] inside `*h`, without reading anything.
    ///
    /// # Safety
    /// `h` must be non-NULL, aligned, and point into one allocation at least
    /// `size_of::<Self>()` long.
    unsafe fn placed(h: *const Self) -> *const Placed<Self::Cell>;
}

/// The cells of a grid in memory the caller provided, right after the handle.
///
/// Invariant: `ptr` points to `len` initialised cells that stay valid, and are reached
/// only through this grid, for as long as the grid is used (the caller's promise in
/// `ri_grid_init` / `ri_tracked_grid_init`).
pub(crate) struct CallerCells<C> {
    ptr: NonNull<C>,
    len: usize,
}

impl<C: Accumulator> CellStorage for CallerCells<C> {
    type Cell = C;
    fn cells(&self) -> &[C] {
        // SAFETY: the struct invariant.
        unsafe { core::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
    fn cells_mut(&mut self) -> &mut [C] {
        // SAFETY: the struct invariant; `&mut self` makes the borrow exclusive.
        unsafe { core::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

/// The core grid behind a handle of type `H`.
pub(crate) type CoreGrid<H> = Grid<CallerCells<<H as Handle>::Cell>>;

/// Offset of the first cell from the start of the storage.
pub(crate) const fn cells_offset<H: Handle>() -> usize {
    size_of::<H>().next_multiple_of(align_of::<H::Cell>())
}

/// Checks a handle: non-NULL, aligned, and marked live as an `H`.
pub(crate) fn check_handle<H: Handle>(grid: *const H) -> Result<(), ri_status> {
    if grid.is_null() {
        return Err(ri_status::NullArgument);
    }
    if !(grid as usize).is_multiple_of(align_of::<H>()) {
        return Err(ri_status::InvalidGrid);
    }
    // SAFETY: the exports' contract makes a non-NULL handle point to at least a
    // readable handle-sized block; read the marker without asserting the rest.
    let magic = unsafe { ptr::addr_of!((*H::placed(grid)).magic).read() };
    if magic != H::MAGIC {
        return Err(ri_status::InvalidGrid);
    }
    Ok(())
}

/// # Safety
/// `grid` must be NULL or point to memory of at least the handle's size that is a live
/// grid or carries no marker of its type, not being modified elsewhere.
pub(crate) unsafe fn grid_ref<'a, H: Handle>(grid: *const H) -> Result<&'a CoreGrid<H>, ri_status> {
    check_handle(grid)?;
    // SAFETY: checked live above; the caller's contract covers the rest.
    Ok(unsafe { &(*H::placed(grid)).grid })
}

/// # Safety
/// As [`grid_ref`], and no other reference to the grid may be live.
pub(crate) unsafe fn grid_mut<'a, H: Handle>(
    grid: *mut H,
) -> Result<&'a mut CoreGrid<H>, ri_status> {
    check_handle(grid)?;
    // SAFETY: checked live above; the caller's contract covers the rest (the pointer
    // is the caller's mutable one, only passed through `placed`).
    Ok(unsafe { &mut (*H::placed(grid).cast_mut()).grid })
}

/// The storage size in bytes of a `cols` × `rows` grid of handle type `H`,
/// `Err(Dimensions)` for a shape core refuses or a size beyond `isize::MAX`.
pub(crate) fn storage_bytes<H: Handle>(cols: u32, rows: u32) -> Result<usize, ri_status> {
    // The shape rule is core's: any valid cell size and origin give the same verdict.
    let cells = GridGeometry::new(cols, rows, 1.0, [0.0, 0.0])?.cell_count();
    cells
        .checked_mul(size_of::<H::Cell>())
        .and_then(|b| b.checked_add(cells_offset::<H>()))
        .filter(|&b| b <= isize::MAX as usize)
        .ok_or(ri_status::Dimensions)
}

/// Places a grid in `storage`: validates everything, then resets the cells and writes
/// the handle. Returns the handle (which equals `storage`).
///
/// # Safety
/// `storage` must be valid for reads and writes of `storage_size` bytes.
pub(crate) unsafe fn place_grid<H: Handle>(
    storage: *mut u8,
    storage_size: usize,
    cols: u32,
    rows: u32,
    config: Config,
    origin_m: [f32; 2],
    heap_size: usize,
) -> Result<NonNull<H>, ri_status> {
    config.validate()?;
    GridGeometry::new(cols, rows, config.cell_size_m, origin_m)?;
    let needed = storage_bytes::<H>(cols, rows)?;
    if !(storage as usize).is_multiple_of(RI_GRID_ALIGN) {
        return Err(ri_status::StorageMisaligned);
    }
    if storage_size < needed {
        return Err(ri_status::StorageTooSmall);
    }
    let handle = NonNull::new(storage.cast::<H>()).ok_or(ri_status::NullArgument)?;
    let offset = cells_offset::<H>();
    let len = needed.saturating_sub(offset) / size_of::<H::Cell>();
    // SAFETY: `offset + len * size_of::<Cell>() <= storage_size` and the alignment was
    // checked (RI_GRID_ALIGN is a multiple of each cell's, asserted beside the types).
    let first = unsafe { storage.add(offset) }.cast::<H::Cell>();
    for i in 0..len {
        // SAFETY: in bounds (above). Initialise before any slice is formed over the
        // cells: the caller's memory may be uninitialised.
        unsafe { first.add(i).write(H::Cell::EMPTY) };
    }
    let cells = CallerCells {
        ptr: NonNull::new(first).ok_or(ri_status::NullArgument)?,
        len,
    };
    let grid = Grid::with_storage(cells, cols, rows, config, origin_m)?;
    // SAFETY: aligned, in bounds, and `write` does not drop whatever was there.
    unsafe {
        handle.as_ptr().write(H::wrap(Placed {
            magic: H::MAGIC,
            heap_size,
            grid,
        }))
    };
    Ok(handle)
}

/// The body of `ri_grid_init` and `ri_tracked_grid_init`.
///
/// # Safety
/// As those functions.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn init<H: Handle>(
    storage: *mut core::ffi::c_void,
    storage_size: usize,
    cols: u32,
    rows: u32,
    config: *const ri_config,
    origin_x_m: f32,
    origin_y_m: f32,
    out_grid: *mut *mut H,
) -> ri_status {
    guard(|| {
        non_null(&[storage.is_null(), out_grid.is_null()])?;
        // SAFETY: the caller's contract.
        let config = unsafe { arg(config) }?;
        // SAFETY: the caller's contract on `storage`.
        let handle = unsafe {
            place_grid::<H>(
                storage.cast(),
                storage_size,
                cols,
                rows,
                (*config).into(),
                [origin_x_m, origin_y_m],
                0,
            )
        }?;
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_grid, handle.as_ptr()) };
        Ok(())
    })
}

/// Which transform a `*_set_*_matrix*` export sets.
#[derive(Clone, Copy)]
pub(crate) enum Transform {
    /// Sensor → vehicle.
    Extrinsics,
    /// Vehicle → map.
    Pose,
}

/// How the caller's 16 floats are laid out.
#[derive(Clone, Copy)]
pub(crate) enum Layout {
    /// `m[4 * row + col]`.
    RowMajor,
    /// `m[4 * col + row]` (Eigen, glm, OpenGL).
    ColMajor,
}

/// The body of the `*_set_extrinsics_matrix*` / `*_set_pose_matrix*` exports: reads the
/// matrix (NULL checked first), then the handle, then sets the transform if it is rigid.
///
/// # Safety
/// `grid` must be NULL or a live handle not in use by another thread; `m` NULL or
/// valid for reading 16 floats.
pub(crate) unsafe fn set_matrix<H: Handle>(
    grid: *mut H,
    m: *const f32,
    layout: Layout,
    transform: Transform,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let given = unsafe { matrix_arg(m) }?;
        let m: [f32; 16] = match layout {
            Layout::RowMajor => *given,
            // Element (row r, column c) is at 4c + r column-major and 4r + c row-major.
            Layout::ColMajor => core::array::from_fn(|i| given[(i % 4) * 4 + i / 4]),
        };
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_mut(grid) }?;
        match transform {
            Transform::Extrinsics => grid.set_extrinsics(Extrinsics::from_row_major(&m)?),
            Transform::Pose => grid.set_pose(Pose::from_row_major(&m)?),
        }
        Ok(())
    })
}

/// The checks shared by every strided ingest (`ri_grid_ingest`, its parallel and
/// tracked peers), in their documented order: NULL pointers, the grid handle, the
/// buffer size, the stride.
///
/// # Safety
/// As `ri_grid_ingest`: `grid` NULL or a live handle not used by another thread, and
/// each of `x`, `y`, `z` NULL or readable for `(n − 1) · stride_bytes + 4` bytes for
/// as long as the returned points are used.
pub(crate) unsafe fn ingest_args<'a, H: Handle>(
    grid: *mut H,
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
    out_stats: *mut ri_ingest_stats,
) -> Result<(&'a mut CoreGrid<H>, StridedPoints), ri_status> {
    non_null(&[x.is_null(), y.is_null(), z.is_null(), out_stats.is_null()])?;
    // SAFETY: the caller's contract.
    let grid = unsafe { grid_mut(grid) }?;
    strided_len(n, stride_bytes)?;
    if stride_bytes < size_of::<f32>() {
        return Err(ri_status::StrideTooSmall);
    }
    Ok((
        grid,
        StridedPoints {
            x,
            y,
            z,
            n,
            stride_bytes,
        },
    ))
}

/// The body of a single-threaded strided ingest: [`ingest_args`], then `ingest` (a
/// closure, so the core's ingest stays monomorphic and inlined), then the stats.
///
/// # Safety
/// As `ri_grid_ingest`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn ingest<H: Handle>(
    grid: *mut H,
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
    out_stats: *mut ri_ingest_stats,
    ingest: impl FnOnce(&mut CoreGrid<H>, StridedPoints) -> IngestStats,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract.
        let (grid, points) = unsafe { ingest_args(grid, x, y, z, n, stride_bytes, out_stats) }?;
        let stats = ingest(grid, points);
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_stats, stats.into()) };
        Ok(())
    })
}

/// The body of `ri_grid_follow` and `ri_tracked_grid_follow`.
///
/// # Safety
/// As those functions.
pub(crate) unsafe fn follow<H: Handle>(
    grid: *mut H,
    x_m: f32,
    y_m: f32,
    out_d_cols: *mut i32,
    out_d_rows: *mut i32,
) -> ri_status {
    guard(|| {
        non_null(&[out_d_cols.is_null(), out_d_rows.is_null()])?;
        // SAFETY: the caller's contract.
        let (dc, dr) = unsafe { grid_mut(grid) }?.follow(x_m, y_m);
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe {
            put(out_d_cols, dc);
            put(out_d_rows, dr);
        }
        Ok(())
    })
}

/// The signature of a core per-cell writer (`Grid::write_ri` and its peers).
pub(crate) type Writer<H, T> = fn(&CoreGrid<H>, &mut [T]) -> Result<usize, ReadoutError>;

/// Shared body of the `ri_grid_copy_*` and `ri_tracked_grid_copy_*` functions.
///
/// # Safety
/// As those functions.
pub(crate) unsafe fn copy_out<H: Handle, T: Copy + Default>(
    grid: *const H,
    out: *mut T,
    out_len: usize,
    out_needed: *mut usize,
    write: Writer<H, T>,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null(), out_needed.is_null()])?;
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_ref(grid) }?;
        let needed = grid.geometry().cell_count();
        // SAFETY: checked non-NULL. Written on this error too: see the docs.
        unsafe { put(out_needed, needed) };
        if out_len < needed {
            return Err(ri_status::BufferTooSmall);
        }
        // The caller's buffer may be uninitialised (malloc, the stack), and a slice
        // must hold initialised values: fill the `needed` elements the core is about
        // to overwrite anyway through raw writes first (this compiles to a memset).
        for i in 0..needed {
            // SAFETY: `i < needed <= out_len` elements the caller made writable.
            unsafe { out.add(i).write(T::default()) };
        }
        // SAFETY: `out` holds `out_len >= needed` elements (the caller's contract),
        // initialised above; `needed` elements of a live grid's size fit `isize`. Only
        // `needed` are borrowed, so a buffer with a generous `out_len` is never
        // over-borrowed.
        let slice = unsafe { core::slice::from_raw_parts_mut(out, needed) };
        write(grid, slice)?;
        Ok(())
    })
}
