//! The C ABI of the rolling-map grid (`ri_tracked_grid`): [`ri_core::Tracked`] cells
//! with exponential forgetting, per-cell ages and the noise-corrected terrain σ.
//!
//! The same conventions as `ri_grid` (see the crate docs): caller memory
//! (`ri_tracked_grid_storage_size`, then `ri_tracked_grid_init`) or, on hosted builds,
//! the heap (`ri_tracked_grid_new` / `ri_tracked_grid_free`), every pointer checked,
//! outputs written only on success, panics caught on hosted builds. The bodies the two
//! grids share are in `handle.rs`.

use core::mem::align_of;
use core::ptr;

use ri_core::{Forgetting, RangeNoise, TrackError, Tracked};

use crate::advice::advise_into;
use crate::handle::{
    self, copy_out, grid_mut, grid_ref, set_matrix, storage_bytes, CoreGrid, Handle, Layout,
    Placed, Transform,
};
use crate::{
    arg, guard, non_null, put, ri_advice, ri_advice_config, ri_cell_state, ri_config, ri_corridor,
    ri_ingest_stats, ri_status, RI_GRID_ALIGN,
};

/// Exponential forgetting and staleness for `ri_tracked_grid_end_frame`. Start from
/// `ri_forgetting_none()`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_forgetting {
    /// Weight a point keeps per frame, in (0, 1]: after k frames it counts factor^k.
    /// 1 forgets nothing (the cells then equal `ri_grid`'s bit for bit). For points
    /// `H` frames old to keep a share `r` of their weight: `factor = pow(r, 1.0 / H)`.
    pub factor: f32,
    /// A cell that received no point for more than this many frames is emptied (reads
    /// as unknown, `RI_CELL_STATE_EMPTY`) at the end of a frame. `UINT32_MAX`: never.
    pub max_age_frames: u32,
}

/// A range sensor's noise model for `ri_tracked_grid_ingest_with_noise`: radial range
/// noise (1σ) `sigma_ref_m * pow(r / range_ref_m, exponent)` at range r.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_range_noise {
    /// Range noise at `range_ref_m` (metres, finite, >= 0).
    pub sigma_ref_m: f32,
    /// Reference range (metres, finite, > 0).
    pub range_ref_m: f32,
    /// Growth with range (finite, in [0, 4]).
    pub exponent: f32,
}

/// One cell of a tracked grid, from `ri_tracked_grid_cell`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ri_tracked_cell {
    /// Empty (also: stale, emptied by `max_age_frames`), too few points, or valid.
    pub state: ri_cell_state,
    /// Effective number of points (the sum of their weights, rounded down).
    pub count: u32,
    /// Roughness index σ / h of the measured elevations; NaN unless valid.
    pub ri: f32,
    /// Noise-corrected RI: the terrain's σ / h, sqrt(max(0, σ² − mean σ_s²)) / h; the
    /// raw RI where no point came with a noise model. NaN unless valid.
    pub terrain_ri: f32,
    /// Mean elevation (metres); NaN unless valid.
    pub mean_m: f32,
    /// Weighted sample standard deviation of elevation (metres); NaN unless valid.
    pub std_m: f32,
    /// Root of the mean sensor-noise variance along the elevation (metres); NaN if no
    /// point came with a noise model.
    pub sensor_noise_m: f32,
    /// Frames that ended without a point for this cell since its last one (0: seen in
    /// the current or last frame); `UINT32_MAX` if it never had a point.
    pub age_frames: u32,
}

/// A rolling-map grid (opaque): `Tracked` cells in caller memory (or allocated by
/// `ri_tracked_grid_new`), right after it.
pub struct ri_tracked_grid {
    placed: Placed<Tracked>,
}

impl Handle for ri_tracked_grid {
    type Cell = Tracked;
    const MAGIC: u64 = 0x7269_5f74_7267_6431; // "ri_trgd1"
    fn wrap(placed: Placed<Tracked>) -> Self {
        ri_tracked_grid { placed }
    }
    unsafe fn placed(h: *const Self) -> *const Placed<Tracked> {
        // SAFETY: the caller's promise; no reference is formed.
        unsafe { ptr::addr_of!((*h).placed) }
    }
}

const _: () = {
    assert!(align_of::<ri_tracked_grid>() <= RI_GRID_ALIGN);
    assert!(core::mem::offset_of!(ri_tracked_grid, placed) == 0);
    assert!(RI_GRID_ALIGN.is_multiple_of(align_of::<Tracked>()));
};

impl From<TrackError> for ri_status {
    fn from(e: TrackError) -> Self {
        match e {
            TrackError::ForgetFactor | TrackError::HorizonFrames | TrackError::Residual => {
                ri_status::ForgetFactor
            }
            TrackError::NoiseSigma => ri_status::NoiseSigma,
            TrackError::NoiseRange => ri_status::NoiseRange,
            TrackError::NoiseExponent => ri_status::NoiseExponent,
        }
    }
}

impl From<ri_forgetting> for Forgetting {
    fn from(f: ri_forgetting) -> Self {
        Forgetting {
            factor: f.factor,
            max_age_frames: f.max_age_frames,
        }
    }
}

/// Forget nothing and never expire (`factor` 1, `max_age_frames` `UINT32_MAX`).
///
/// # Safety
/// None.
#[no_mangle]
pub unsafe extern "C" fn ri_forgetting_none() -> ri_forgetting {
    ri_forgetting {
        factor: Forgetting::NONE.factor,
        max_age_frames: Forgetting::NONE.max_age_frames,
    }
}

/// The SR4000 default noise model: 4 mm at 2 m, growing as r (the datasheet's
/// repeatability on a bright target facing the camera, the least noise at a range, so
/// at the default integration time it does not over-correct). See docs/rust.md for its derivation and a ground-aware
/// model.
///
/// # Safety
/// None.
#[no_mangle]
pub unsafe extern "C" fn ri_range_noise_sr4000() -> ri_range_noise {
    let n = RangeNoise::SR4000;
    ri_range_noise {
        sigma_ref_m: n.sigma_ref_m(),
        range_ref_m: n.range_ref_m(),
        exponent: n.exponent(),
    }
}

/// Bytes of storage a `cols` × `rows` tracked grid needs, for `ri_tracked_grid_init`
/// (0 if the shape is refused). Aligned to `RI_GRID_ALIGN`.
///
/// # Safety
/// None.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_storage_size(cols: u32, rows: u32) -> usize {
    storage_bytes::<ri_tracked_grid>(cols, rows).unwrap_or(0)
}

/// Places a `cols` × `rows` tracked grid in caller memory, as `ri_grid_init` does for
/// `ri_grid` (same errors, same contract). On success `*out_grid` is the handle.
///
/// # Safety
/// `storage` must be valid for reads and writes of `storage_size` bytes, and must
/// stay valid, and be used only through the handle, while the grid is used. `config`
/// and `out_grid` must be NULL or valid for reading / writing one value.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_init(
    storage: *mut core::ffi::c_void,
    storage_size: usize,
    cols: u32,
    rows: u32,
    config: *const ri_config,
    origin_x_m: f32,
    origin_y_m: f32,
    out_grid: *mut *mut ri_tracked_grid,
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

/// Sets the sensor → vehicle transform from a row-major rigid 4 × 4 matrix, as
/// `ri_grid_set_extrinsics_matrix` (same errors).
///
/// # Safety
/// `grid` must be NULL or a live handle not in use by another thread; `m` NULL or
/// valid for reading 16 floats.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_set_extrinsics_matrix(
    grid: *mut ri_tracked_grid,
    m: *const f32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::RowMajor, Transform::Extrinsics) }
}

/// Sets the vehicle → map transform from a row-major rigid 4 × 4 matrix, as
/// `ri_grid_set_pose_matrix` (same errors).
///
/// # Safety
/// As `ri_tracked_grid_set_extrinsics_matrix`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_set_pose_matrix(
    grid: *mut ri_tracked_grid,
    m: *const f32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { set_matrix(grid, m, Layout::RowMajor, Transform::Pose) }
}

/// Adds `n` sensor-frame points, as `ri_grid_ingest` (same layouts, errors and
/// contract); the cells equal `ri_grid`'s bit for bit.
///
/// # Safety
/// As `ri_grid_ingest`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_ingest(
    grid: *mut ri_tracked_grid,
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
            crate::wide::ingest_strided(g, &p, 0, n)
        })
    }
}

/// Adds `n` sensor-frame points (the sensor at the frame's origin, as the SR4000 gives
/// them), each with the elevation-noise variance `*noise` gives it at its range, so
/// that `terrain_ri` can leave the sensor's noise out. Layouts, errors and contract as
/// `ri_grid_ingest`, plus `RI_STATUS_NOISE_SIGMA`, `RI_STATUS_NOISE_RANGE`,
/// `RI_STATUS_NOISE_EXPONENT` for a bad model (nothing ingested).
///
/// # Safety
/// As `ri_grid_ingest`; `noise` must be NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_ingest_with_noise(
    grid: *mut ri_tracked_grid,
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
    noise: *const ri_range_noise,
    out_stats: *mut ri_ingest_stats,
) -> ri_status {
    guard(|| {
        non_null(&[out_stats.is_null()])?;
        // SAFETY: the caller's contract.
        let noise = *unsafe { arg(noise) }?;
        let model = RangeNoise::new(noise.sigma_ref_m, noise.range_ref_m, noise.exponent)?;
        // SAFETY: the caller's contract.
        let (grid, points) =
            unsafe { handle::ingest_args(grid, x, y, z, n, stride_bytes, out_stats) }?;
        let stats = grid.ingest_points_with_noise(points.range(0, n), &model);
        // SAFETY: checked non-NULL.
        unsafe { put(out_stats, stats.into()) };
        Ok(())
    })
}

/// Ends a frame: with forgetting every point loses `1 - factor` of its weight, every
/// cell ages by one frame, and cells older than `max_age_frames` are emptied
/// (`*out_expired` of them held points). Call once per sensor frame after its ingest.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_FORGET_FACTOR` (nothing changed).
///
/// # Safety
/// `grid` as for `ri_tracked_grid_set_pose_matrix`; `forgetting` NULL or readable;
/// `out_expired` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_end_frame(
    grid: *mut ri_tracked_grid,
    forgetting: *const ri_forgetting,
    out_expired: *mut u32,
) -> ri_status {
    guard(|| {
        non_null(&[out_expired.is_null()])?;
        // SAFETY: the caller's contract.
        let forgetting = Forgetting::from(*unsafe { arg(forgetting) }?);
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_mut(grid) }?;
        let end = grid.end_frame(&forgetting)?;
        // SAFETY: checked non-NULL.
        unsafe { put(out_expired, end.expired) };
        Ok(())
    })
}

/// Scrolls so that map point `(x_m, y_m)` lies in the central cell, as
/// `ri_grid_follow` (cells coming into view start empty, with no age).
///
/// # Safety
/// `grid` as for `ri_tracked_grid_set_pose_matrix`; the outputs NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_follow(
    grid: *mut ri_tracked_grid,
    x_m: f32,
    y_m: f32,
    out_d_cols: *mut i32,
    out_d_rows: *mut i32,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { handle::follow(grid, x_m, y_m, out_d_cols, out_d_rows) }
}

fn tracked_cell(grid: &CoreGrid<ri_tracked_grid>, col: u32, row: u32) -> Option<ri_tracked_cell> {
    let acc = grid.accumulator(col, row)?;
    let state = grid.state_of(acc);
    let h = grid.config().clearance_m;
    let base = crate::ri_cell::from(state);
    let terrain = grid.terrain_std_m(col, row).ok();
    Some(ri_tracked_cell {
        state: base.state,
        count: base.count,
        ri: base.ri,
        terrain_ri: terrain.map_or(f32::NAN, |s| s / h),
        mean_m: base.mean_m,
        std_m: base.std_m,
        sensor_noise_m: acc.sensor_noise_std_m().unwrap_or(f32::NAN),
        age_frames: acc.age_frames().unwrap_or(u32::MAX),
    })
}

/// The read-out of cell `(col, row)` into `*out`.
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, `RI_STATUS_OUTSIDE_GRID`.
///
/// # Safety
/// `grid` NULL or a live handle not being modified by another thread; `out` NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_cell(
    grid: *const ri_tracked_grid,
    col: u32,
    row: u32,
    out: *mut ri_tracked_cell,
) -> ri_status {
    guard(|| {
        non_null(&[out.is_null()])?;
        // SAFETY: the caller's contract.
        let grid = unsafe { grid_ref(grid) }?;
        let cell = tracked_cell(grid, col, row).ok_or(ri_status::OutsideGrid)?;
        // SAFETY: checked non-NULL.
        unsafe { put(out, cell) };
        Ok(())
    })
}

/// Copies the RI of every cell, row-major, NaN where not valid; `*out_needed` as
/// `ri_grid_copy_ri` (same errors).
///
/// # Safety
/// As `ri_grid_copy_ri`, with a tracked grid.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_copy_ri(
    grid: *const ri_tracked_grid,
    out: *mut f32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_ri(o)) }
}

/// Copies the noise-corrected RI (`ri_tracked_cell.terrain_ri`) of every cell, as
/// `ri_tracked_grid_copy_ri`.
///
/// # Safety
/// As `ri_tracked_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_copy_terrain_ri(
    grid: *const ri_tracked_grid,
    out: *mut f32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_terrain_ri(o)) }
}

/// Copies every cell's age in frames (`UINT32_MAX`: never seen), as
/// `ri_tracked_grid_copy_ri`.
///
/// # Safety
/// As `ri_tracked_grid_copy_ri`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_copy_age_frames(
    grid: *const ri_tracked_grid,
    out: *mut u32,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { copy_out(grid, out, out_len, out_needed, |g, o| g.write_age_frames(o)) }
}

/// The advised maximum speed over the corridor ahead of the vehicle (the grid's pose,
/// `ri_tracked_grid_set_pose_matrix`), into `*out`, as `ri_grid_advise_speed` gives it
/// but over the noise-corrected map: each valid cell counts with its terrain RI
/// (`ri_tracked_cell.terrain_ri`, what `ri_tracked_grid_copy_terrain_ri` copies), and
/// `RI_STATISTIC_MAX_RI_UPPER_BOUND` bounds the terrain σ,
/// sqrt(max(0, (f·s)² − mean σ_s²)) / h with f the chi-squared factor of the measured
/// s. Which cells are valid, and so the counts, `known_share` and the unknown-ground
/// policy, are as `ri_grid_advise_speed`'s. Cells whose points came without a noise
/// model (`ri_tracked_grid_ingest`) count as measured, so a grid fed only by
/// `ri_tracked_grid_ingest` gets exactly the advice `ri_grid_advise_speed` gives for
/// the same points (bit for bit).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`, and those of
/// `ri_advice_config_validate`; `RI_STATUS_CORRIDOR_TOO_LARGE` when the corridor's
/// bounding box covers more than 2^20 cells. `*out` is written only on success.
///
/// # Safety
/// `grid` NULL or a live handle not being modified by another thread; `config` NULL
/// or pointing to a readable `ri_advice_config`; `out` NULL or valid for writing one
/// `ri_advice`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_advise_speed(
    grid: *const ri_tracked_grid,
    config: *const ri_advice_config,
    out: *mut ri_advice,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe {
        advise_into(grid, config, out, |g, c| {
            g.advise_speed_terrain(g.pose(), c)
        })
    }
}

/// `ri_tracked_grid_advise_speed` over the measured (raw) RI instead of the
/// noise-corrected terrain RI: each valid cell counts with `ri_tracked_cell.ri`, the
/// sensor's own noise included, as `ri_grid_advise_speed` reads a plain grid. For a
/// caller that wants the cautious reading, or to compare the two; on a grid fed only
/// by `ri_tracked_grid_ingest` both give the same advice.
///
/// Errors and safety: as `ri_tracked_grid_advise_speed`.
///
/// # Safety
/// As `ri_tracked_grid_advise_speed`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_advise_speed_raw(
    grid: *const ri_tracked_grid,
    config: *const ri_advice_config,
    out: *mut ri_advice,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { advise_into(grid, config, out, |g, c| g.advise_speed(g.pose(), c)) }
}

/// The corridor ahead of the vehicle (the grid's pose) as `ri_grid_corridor_mask`
/// marks it, on the rolling map: 1 for the cells `ri_tracked_grid_advise_speed` reads,
/// 0 elsewhere, row-major in `out[0 .. cols * rows]`. `*out_needed` is set as for the
/// `ri_tracked_grid_copy_*` functions (also on `RI_STATUS_BUFFER_TOO_SMALL`).
///
/// Errors: `RI_STATUS_NULL_ARGUMENT`, `RI_STATUS_INVALID_GRID`,
/// `RI_STATUS_BUFFER_TOO_SMALL`, `RI_STATUS_CORRIDOR_*`.
///
/// # Safety
/// `grid` NULL or a live handle not being modified by another thread; `corridor` NULL
/// or readable; `out` valid for writing `out_len` bytes; `out_needed` valid for
/// writing one `size_t`.
#[no_mangle]
pub unsafe extern "C" fn ri_tracked_grid_corridor_mask(
    grid: *const ri_tracked_grid,
    corridor: *const ri_corridor,
    out: *mut u8,
    out_len: usize,
    out_needed: *mut usize,
) -> ri_status {
    // SAFETY: the caller's contract.
    unsafe { crate::advice::corridor_mask(grid, corridor, out, out_len, out_needed) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        ri_advice_config_default, ri_config_default, ri_grid, ri_grid_advise_speed,
        ri_grid_copy_ri, ri_grid_corridor_mask, ri_grid_free, ri_grid_ingest, ri_grid_new,
        ri_statistic, ri_tracked_grid_free, ri_tracked_grid_new,
    };
    use core::ffi::CStr;
    use core::mem::MaybeUninit;
    use core::ptr::{null, null_mut};

    #[repr(C, align(16))]
    #[derive(Clone, Copy)]
    struct Block([u8; 16]);

    fn scratch(bytes: usize) -> Vec<MaybeUninit<Block>> {
        vec![MaybeUninit::new(Block([0xA5; 16])); bytes.div_ceil(16) + 1]
    }

    fn init(mem: &mut [MaybeUninit<Block>], cols: u32, rows: u32) -> *mut ri_tracked_grid {
        let config = unsafe { ri_config_default() };
        let size = unsafe { ri_tracked_grid_storage_size(cols, rows) };
        assert!(size > 0 && size <= mem.len() * 16);
        let mut g = null_mut();
        let s = unsafe {
            ri_tracked_grid_init(
                mem.as_mut_ptr().cast(),
                size,
                cols,
                rows,
                &config,
                0.0,
                -0.4,
                &mut g,
            )
        };
        assert_eq!(s, ri_status::Ok);
        g
    }

    /// Scan-order points: runs of neighbours in one cell.
    fn points(n: usize) -> Vec<f32> {
        let mut s = 1_u32;
        (0..n)
            .flat_map(|i| {
                s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let r = (s >> 8) as f32 / (1 << 24) as f32;
                [
                    0.003 * (i % 250) as f32,
                    -0.35 + 0.0025 * (i / 250) as f32,
                    0.02 * r,
                ]
            })
            .collect()
    }

    #[test]
    fn heap_grid_checks_its_arguments_and_equals_one_in_caller_memory() {
        let config = unsafe { ri_config_default() };
        let sentinel = ptr::without_provenance_mut::<ri_tracked_grid>(0x1234);
        let mut h = sentinel;
        let bad_config = ri_config {
            min_points: 1,
            ..config
        };
        for (cols, cfg, ox, want) in [
            (4, null(), 0.0, ri_status::NullArgument),
            (0, &config as *const ri_config, 0.0, ri_status::Dimensions),
            (4, &config, f32::NAN, ri_status::Origin),
            (4, &bad_config, 0.0, ri_status::MinPoints),
        ] {
            let s = unsafe { ri_tracked_grid_new(cols, 4, cfg, ox, -0.4, &mut h) };
            assert_eq!(s, want);
            assert_eq!(h, sentinel, "written on error");
        }
        assert_eq!(
            unsafe { ri_tracked_grid_new(4, 4, &config, 0.0, -0.4, null_mut()) },
            ri_status::NullArgument
        );
        assert_eq!(
            unsafe { ri_tracked_grid_new(4, 4, &config, 0.0, -0.4, &mut h) },
            ri_status::Ok
        );
        assert!(!h.is_null() && h != sentinel);
        assert_eq!(h.align_offset(RI_GRID_ALIGN), 0);
        let mut mem = scratch(unsafe { ri_tracked_grid_storage_size(4, 4) });
        let t = init(&mut mem, 4, 4);
        let xyz = points(if cfg!(miri) { 200 } else { 2000 });
        let n = xyz.len() / 3;
        let p = xyz.as_ptr();
        let noise = unsafe { ri_range_noise_sr4000() };
        let half = ri_forgetting {
            factor: 0.5,
            max_age_frames: 3,
        };
        let (mut a, mut b, mut ea, mut eb) =
            (ri_ingest_stats::default(), ri_ingest_stats::default(), 0, 0);
        unsafe {
            for g in [h, t] {
                let s = ri_tracked_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut a);
                assert_eq!(s, ri_status::Ok);
            }
            assert_eq!(ri_tracked_grid_end_frame(h, &half, &mut ea), ri_status::Ok);
            assert_eq!(ri_tracked_grid_end_frame(t, &half, &mut eb), ri_status::Ok);
            for g in [h, t] {
                let s = ri_tracked_grid_ingest_with_noise(
                    g,
                    p,
                    p.add(1),
                    p.add(2),
                    n,
                    12,
                    &noise,
                    &mut b,
                );
                assert_eq!(s, ri_status::Ok);
            }
        }
        assert_eq!(a.points_in as usize, n);
        assert_eq!(b.points_in as usize, n);
        assert_eq!(ea, eb);
        let (mut ra, mut rb, mut need) = ([0.0_f32; 16], [0.0_f32; 16], 0);
        unsafe {
            let s = ri_tracked_grid_copy_terrain_ri(h, ra.as_mut_ptr(), 16, &mut need);
            assert_eq!(s, ri_status::Ok);
            let s = ri_tracked_grid_copy_terrain_ri(t, rb.as_mut_ptr(), 16, &mut need);
            assert_eq!(s, ri_status::Ok);
        }
        assert_eq!(ra.map(f32::to_bits), rb.map(f32::to_bits));
        assert!(ra.iter().any(|v| !v.is_nan()));
        unsafe {
            // A grid in caller memory, NULL, and another handle type are left alone;
            // the caller-memory grid still works afterwards.
            ri_tracked_grid_free(t);
            ri_tracked_grid_free(null_mut());
            let mut plain: *mut ri_grid = null_mut();
            assert_eq!(
                ri_grid_new(4, 4, &config, 0.0, -0.4, &mut plain),
                ri_status::Ok
            );
            ri_tracked_grid_free(plain.cast());
            ri_grid_free(h.cast());
            assert_eq!(
                ri_grid_copy_ri(plain, ra.as_mut_ptr(), 16, &mut need),
                ri_status::Ok
            );
            ri_grid_free(plain);
            assert_eq!(
                ri_tracked_grid_copy_ri(t, rb.as_mut_ptr(), 16, &mut need),
                ri_status::Ok
            );
            assert_eq!(
                ri_tracked_grid_copy_ri(h, rb.as_mut_ptr(), 16, &mut need),
                ri_status::Ok
            );
            ri_tracked_grid_free(h);
        }
    }

    #[test]
    fn status_strings_name_the_fields() {
        for (code, field) in [
            (22, "factor"),
            (23, "sigma_ref_m"),
            (24, "range_ref_m"),
            (25, "exponent"),
        ] {
            let s = unsafe { CStr::from_ptr(crate::ri_status_str(code)) }
                .to_str()
                .unwrap();
            assert!(s.contains(field), "{code}: {s}");
        }
    }

    #[test]
    fn without_forgetting_equals_ri_grid_bit_for_bit() {
        let xyz = if cfg!(miri) {
            points(300)
        } else {
            points(4000)
        };
        let n = xyz.len() / 3;
        let mut mem = scratch(unsafe { ri_tracked_grid_storage_size(4, 4) });
        let t = init(&mut mem, 4, 4);
        let config = unsafe { ri_config_default() };
        let mut g: *mut ri_grid = null_mut();
        assert_eq!(
            unsafe { ri_grid_new(4, 4, &config, 0.0, -0.4, &mut g) },
            ri_status::Ok
        );
        let p = xyz.as_ptr();
        let (mut a, mut b) = (ri_ingest_stats::default(), ri_ingest_stats::default());
        unsafe {
            assert_eq!(
                ri_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut a),
                ri_status::Ok
            );
            assert_eq!(
                ri_tracked_grid_ingest(t, p, p.add(1), p.add(2), n, 12, &mut b),
                ri_status::Ok
            );
        }
        assert_eq!(a, b);
        let none = unsafe { ri_forgetting_none() };
        let mut expired = 7;
        assert_eq!(
            unsafe { ri_tracked_grid_end_frame(t, &none, &mut expired) },
            ri_status::Ok
        );
        assert_eq!(expired, 0);
        let (mut ra, mut rb, mut need) = ([0.0_f32; 16], [0.0_f32; 16], 0);
        unsafe {
            assert_eq!(
                ri_grid_copy_ri(g, ra.as_mut_ptr(), 16, &mut need),
                ri_status::Ok
            );
            assert_eq!(
                ri_tracked_grid_copy_ri(t, rb.as_mut_ptr(), 16, &mut need),
                ri_status::Ok
            );
        }
        assert_eq!(ra.map(f32::to_bits), rb.map(f32::to_bits));
        assert!(ra.iter().any(|v| !v.is_nan()));
        // No noise model: the terrain RI is the RI.
        let mut tr = [0.0_f32; 16];
        assert_eq!(
            unsafe { ri_tracked_grid_copy_terrain_ri(t, tr.as_mut_ptr(), 16, &mut need) },
            ri_status::Ok
        );
        assert_eq!(tr.map(f32::to_bits), rb.map(f32::to_bits));
        unsafe { ri_grid_free(g) };
    }

    #[test]
    fn noise_forgetting_ages_and_errors() {
        let xyz = points(if cfg!(miri) { 300 } else { 3000 });
        let n = xyz.len() / 3;
        let p = xyz.as_ptr();
        let mut mem = scratch(unsafe { ri_tracked_grid_storage_size(4, 4) });
        let t = init(&mut mem, 4, 4);
        let mut stats = ri_ingest_stats::default();
        let noise = unsafe { ri_range_noise_sr4000() };
        assert_eq!(
            (noise.sigma_ref_m, noise.range_ref_m, noise.exponent),
            (0.004, 2.0, 1.0)
        );
        // Bad models are refused naming the field, nothing changes, stats untouched.
        let bad = [
            (
                ri_range_noise {
                    sigma_ref_m: -1.0,
                    ..noise
                },
                ri_status::NoiseSigma,
            ),
            (
                ri_range_noise {
                    range_ref_m: 0.0,
                    ..noise
                },
                ri_status::NoiseRange,
            ),
            (
                ri_range_noise {
                    exponent: f32::NAN,
                    ..noise
                },
                ri_status::NoiseExponent,
            ),
        ];
        for (model, want) in bad {
            let s = unsafe {
                ri_tracked_grid_ingest_with_noise(
                    t,
                    p,
                    p.add(1),
                    p.add(2),
                    n,
                    12,
                    &model,
                    &mut stats,
                )
            };
            assert_eq!(s, want);
            assert_eq!(stats, ri_ingest_stats::default());
        }
        unsafe {
            assert_eq!(
                ri_tracked_grid_ingest_with_noise(
                    t,
                    p,
                    p.add(1),
                    p.add(2),
                    n,
                    12,
                    null(),
                    &mut stats
                ),
                ri_status::NullArgument
            );
            assert_eq!(
                ri_tracked_grid_ingest_with_noise(
                    t,
                    p,
                    p.add(1),
                    p.add(2),
                    n,
                    2,
                    &noise,
                    &mut stats
                ),
                ri_status::StrideTooSmall
            );
            assert_eq!(
                ri_tracked_grid_ingest_with_noise(
                    t,
                    p,
                    p.add(1),
                    p.add(2),
                    n,
                    12,
                    &noise,
                    &mut stats
                ),
                ri_status::Ok
            );
        }
        assert_eq!(stats.points_in as usize, n);
        let mut cell = MaybeUninit::<ri_tracked_cell>::uninit();
        assert_eq!(
            unsafe { ri_tracked_grid_cell(t, 1, 0, cell.as_mut_ptr()) },
            ri_status::Ok
        );
        let c = unsafe { cell.assume_init() };
        assert_eq!(c.state, ri_cell_state::Valid);
        assert_eq!(c.age_frames, 0);
        // The core's numbers, converted.
        let grid = unsafe { grid_ref(t) }.unwrap();
        assert_eq!(
            Ok(c.terrain_ri * 0.09),
            grid.terrain_std_m(1, 0).map(|s| s / 0.09 * 0.09)
        );
        assert!(c.terrain_ri < c.ri && c.sensor_noise_m > 0.0);
        // Forgetting: a bad factor is refused; a good one halves the weight.
        let mut expired = 9;
        let bad = ri_forgetting {
            factor: 1.5,
            max_age_frames: 2,
        };
        assert_eq!(
            unsafe { ri_tracked_grid_end_frame(t, &bad, &mut expired) },
            ri_status::ForgetFactor
        );
        assert_eq!(expired, 9);
        let half = ri_forgetting {
            factor: 0.5,
            max_age_frames: 2,
        };
        let mut seen_cells = 0;
        for frame in 1..=4_u32 {
            assert_eq!(
                unsafe { ri_tracked_grid_end_frame(t, &half, &mut expired) },
                ri_status::Ok
            );
            let mut ages = [0_u32; 16];
            let mut need = 0;
            assert_eq!(
                unsafe { ri_tracked_grid_copy_age_frames(t, ages.as_mut_ptr(), 16, &mut need) },
                ri_status::Ok
            );
            // Seen in frame 1 only: 0, 1, 2 frames missed, then more than 2: emptied.
            assert_eq!(ages[1], frame - 1);
            if frame == 1 {
                seen_cells = ages.iter().filter(|&&a| a != u32::MAX).count() as u32;
                assert!(seen_cells >= 2);
            }
            assert_eq!(expired, if frame == 4 { seen_cells } else { 0 });
        }
        assert_eq!(
            unsafe { ri_tracked_grid_cell(t, 1, 0, cell.as_mut_ptr()) },
            ri_status::Ok
        );
        assert_eq!(unsafe { cell.assume_init() }.state, ri_cell_state::Empty);
        // Handles: NULL, not a tracked grid.
        let mut dc = 0;
        let mut dr = 0;
        unsafe {
            assert_eq!(
                ri_tracked_grid_follow(null_mut(), 0.0, 0.0, &mut dc, &mut dr),
                ri_status::NullArgument
            );
            assert_eq!(
                ri_tracked_grid_follow(t, 10.0, 0.0, &mut dc, &mut dr),
                ri_status::Ok
            );
        }
        assert!(dc > 0);
        let mut other = scratch(size_of::<ri_tracked_grid>());
        let fake = other.as_mut_ptr().cast::<ri_tracked_grid>();
        assert_eq!(
            unsafe { ri_tracked_grid_cell(fake, 0, 0, cell.as_mut_ptr()) },
            ri_status::InvalidGrid
        );
        assert_eq!(
            unsafe { ri_tracked_grid_cell(t, 9, 0, cell.as_mut_ptr()) },
            ri_status::OutsideGrid
        );
        let m = [
            1.0_f32, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
        ];
        unsafe {
            assert_eq!(
                ri_tracked_grid_set_pose_matrix(t, m.as_ptr()),
                ri_status::Ok
            );
            assert_eq!(
                ri_tracked_grid_set_extrinsics_matrix(t, m.as_ptr()),
                ri_status::Ok
            );
            assert_eq!(
                ri_tracked_grid_set_pose_matrix(t, null()),
                ri_status::NullArgument
            );
        }
        // Storage checks.
        let config = unsafe { ri_config_default() };
        let size = unsafe { ri_tracked_grid_storage_size(4, 4) };
        let mut g = null_mut();
        let base = mem.as_mut_ptr().cast::<u8>();
        unsafe {
            assert_eq!(
                ri_tracked_grid_init(base.cast(), size - 1, 4, 4, &config, 0.0, 0.0, &mut g),
                ri_status::StorageTooSmall
            );
            assert_eq!(
                ri_tracked_grid_init(base.add(4).cast(), size, 4, 4, &config, 0.0, 0.0, &mut g),
                ri_status::StorageMisaligned
            );
            assert_eq!(ri_tracked_grid_storage_size(0, 4), 0);
        }
        assert!(g.is_null());
        let mut need = 0;
        let mut small = [0.0_f32; 2];
        assert_eq!(
            unsafe { ri_tracked_grid_copy_ri(t, small.as_mut_ptr(), 2, &mut need) },
            ri_status::BufferTooSmall
        );
        assert_eq!(need, 16);
    }

    /// The terrain RIs (NaN skipped) of the cells `mask` marks, sorted.
    fn terrain_in(t: *const ri_tracked_grid, mask: &[u8]) -> Vec<f32> {
        let mut tr = vec![0.0_f32; mask.len()];
        let mut need = 0;
        let s = unsafe { ri_tracked_grid_copy_terrain_ri(t, tr.as_mut_ptr(), tr.len(), &mut need) };
        assert_eq!((s, need), (ri_status::Ok, mask.len()));
        let mut v: Vec<f32> = tr
            .iter()
            .zip(mask)
            .filter(|&(r, &m)| m == 1 && !r.is_nan())
            .map(|(&r, _)| r)
            .collect();
        v.sort_by(f32::total_cmp);
        v
    }

    #[test]
    fn advice_over_the_terrain_ri() {
        let xyz = points(if cfg!(miri) { 300 } else { 4000 });
        let n = xyz.len() / 3;
        let p = xyz.as_ptr();
        let config = unsafe { ri_config_default() };
        let mut mem = scratch(unsafe { ri_tracked_grid_storage_size(4, 4) });
        let t = init(&mut mem, 4, 4);
        let mut g: *mut ri_grid = null_mut();
        assert_eq!(
            unsafe { ri_grid_new(4, 4, &config, 0.0, -0.4, &mut g) },
            ri_status::Ok
        );
        let mut stats = ri_ingest_stats::default();
        unsafe {
            let s = ri_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut stats);
            assert_eq!(s, ri_status::Ok);
            let s = ri_tracked_grid_ingest(t, p, p.add(1), p.add(2), n, 12, &mut stats);
            assert_eq!(s, ri_status::Ok);
        }
        let mut ac = unsafe { ri_advice_config_default() };
        ac.corridor.length_m = 0.7;
        ac.corridor.width_m = 0.5;
        ac.statistic = ri_statistic::MaxRi as u32;
        // The corridor's cells, from the plain grid of the same geometry and pose.
        let mut mask = [0_u8; 16];
        let mut need = 0;
        let s = unsafe { ri_grid_corridor_mask(g, &ac.corridor, mask.as_mut_ptr(), 16, &mut need) };
        assert_eq!(s, ri_status::Ok);

        // No noise model: the plain grid's advice, bit for bit.
        let (mut a, mut b) = (ri_advice::default(), ri_advice::default());
        for statistic in [0, 1, 2] {
            ac.statistic = statistic;
            unsafe {
                assert_eq!(ri_grid_advise_speed(g, &ac, &mut a), ri_status::Ok);
                assert_eq!(ri_tracked_grid_advise_speed(t, &ac, &mut b), ri_status::Ok);
            }
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "statistic {statistic}");
            assert!(a.valid > 0);
        }

        // With the SR4000's noise: the max and the nearest-rank percentile of the terrain
        // RI layer over the mask, below the raw RI's.
        let noise = unsafe { ri_range_noise_sr4000() };
        let s = unsafe {
            ri_tracked_grid_ingest_with_noise(t, p, p.add(1), p.add(2), n, 12, &noise, &mut stats)
        };
        assert_eq!(s, ri_status::Ok);
        let terrain = terrain_in(t, &mask);
        assert!(!terrain.is_empty());
        ac.statistic = ri_statistic::MaxRi as u32;
        let mut raw = ri_advice::default();
        let mut out = MaybeUninit::<ri_advice>::uninit();
        unsafe {
            assert_eq!(
                ri_tracked_grid_advise_speed(t, &ac, out.as_mut_ptr()),
                ri_status::Ok
            );
        }
        let a = unsafe { out.assume_init() };
        assert_eq!(a.statistic, *terrain.last().unwrap());
        assert_eq!(a.valid as usize, terrain.len());
        assert_eq!(a.has_limiting, 1);
        let mut cell = ri_tracked_cell_zero();
        let s = unsafe { ri_tracked_grid_cell(t, a.limiting.col, a.limiting.row, &mut cell) };
        assert_eq!((s, cell.terrain_ri), (ri_status::Ok, a.statistic));
        // The raw RI of the same cells is larger: the noise is left out.
        let mut ri = [0.0_f32; 16];
        let s = unsafe { ri_tracked_grid_copy_ri(t, ri.as_mut_ptr(), 16, &mut need) };
        assert_eq!(s, ri_status::Ok);
        let raw_max = ri
            .iter()
            .zip(mask)
            .filter(|&(r, m)| m == 1 && !r.is_nan())
            .map(|(&r, _)| r)
            .fold(f32::NEG_INFINITY, f32::max);
        assert!(a.statistic < raw_max, "{} vs {raw_max}", a.statistic);
        // The raw advice reads that layer: its max over the mask, from the same cell.
        let mut r = MaybeUninit::<ri_advice>::uninit();
        unsafe {
            assert_eq!(
                ri_tracked_grid_advise_speed_raw(t, &ac, r.as_mut_ptr()),
                ri_status::Ok
            );
        }
        let r = unsafe { r.assume_init() };
        assert_eq!((r.statistic, r.valid), (raw_max, a.valid));
        assert_eq!(r.has_limiting, 1);
        let k = (r.limiting.row * 4 + r.limiting.col) as usize;
        assert_eq!((mask[k], ri[k]), (1, raw_max));
        // The rolling map marks the very cells the plain grid does.
        let mut tmask = [MaybeUninit::<u8>::uninit(); 16];
        let mut tneed = MaybeUninit::<usize>::uninit();
        let s = unsafe {
            ri_tracked_grid_corridor_mask(
                t,
                &ac.corridor,
                tmask.as_mut_ptr().cast(),
                16,
                tneed.as_mut_ptr(),
            )
        };
        assert_eq!(s, ri_status::Ok);
        let tmask = tmask.map(|b| unsafe { b.assume_init() });
        assert_eq!((tmask, unsafe { tneed.assume_init() }), (mask, 16));
        let mut short = [7_u8; 15];
        let s = unsafe {
            ri_tracked_grid_corridor_mask(t, &ac.corridor, short.as_mut_ptr(), 15, &mut need)
        };
        assert_eq!((s, need, short), (ri_status::BufferTooSmall, 16, [7; 15]));
        ac.statistic = ri_statistic::Percentile as u32;
        ac.percentile = 0.5;
        let rank = (0.5 * terrain.len() as f64).ceil() as usize;
        unsafe {
            assert_eq!(
                ri_tracked_grid_advise_speed(t, &ac, &mut raw),
                ri_status::Ok
            );
        }
        assert_eq!(raw.statistic, terrain[rank - 1]);

        // Argument checks: nothing written on an error.
        let before = format!("{raw:?}");
        let mut bad = ac;
        bad.corridor.width_m = -1.0;
        let mut other = scratch(size_of::<ri_tracked_grid>());
        let fake = other.as_mut_ptr().cast::<ri_tracked_grid>();
        unsafe {
            for (grid, cfg, want) in [
                (t.cast_const(), null(), ri_status::NullArgument),
                (
                    null(),
                    &ac as *const ri_advice_config,
                    ri_status::NullArgument,
                ),
                (t.cast_const(), &bad, ri_status::CorridorWidth),
                (fake.cast_const(), &ac, ri_status::InvalidGrid),
                (g.cast_const().cast(), &ac, ri_status::InvalidGrid),
            ] {
                assert_eq!(ri_tracked_grid_advise_speed(grid, cfg, &mut raw), want);
                assert_eq!(format!("{raw:?}"), before);
                assert_eq!(ri_tracked_grid_advise_speed_raw(grid, cfg, &mut raw), want);
                assert_eq!(format!("{raw:?}"), before);
            }
            assert_eq!(
                ri_tracked_grid_advise_speed(t, &ac, null_mut()),
                ri_status::NullArgument
            );
            assert_eq!(
                ri_tracked_grid_advise_speed_raw(t, &ac, null_mut()),
                ri_status::NullArgument
            );
            let mut m = [0_u8; 16];
            for (grid, want) in [
                (null(), ri_status::NullArgument),
                (fake.cast_const(), ri_status::InvalidGrid),
                (g.cast_const().cast(), ri_status::InvalidGrid),
            ] {
                assert_eq!(
                    ri_tracked_grid_corridor_mask(
                        grid,
                        &ac.corridor,
                        m.as_mut_ptr(),
                        16,
                        &mut need
                    ),
                    want
                );
            }
            assert_eq!(
                ri_tracked_grid_corridor_mask(t, &bad.corridor, m.as_mut_ptr(), 16, &mut need),
                ri_status::CorridorWidth
            );
            assert_eq!(
                ri_tracked_grid_corridor_mask(t, &ac.corridor, null_mut(), 16, &mut need),
                ri_status::NullArgument
            );
            assert_eq!(m, [0; 16]);
            ri_grid_free(g);
        }
    }

    fn ri_tracked_cell_zero() -> ri_tracked_cell {
        ri_tracked_cell {
            state: ri_cell_state::Empty,
            count: 0,
            ri: 0.0,
            terrain_ri: 0.0,
            mean_m: 0.0,
            std_m: 0.0,
            sensor_noise_m: 0.0,
            age_frames: 0,
        }
    }
}
