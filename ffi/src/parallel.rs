//! One large buffer on all cores: hosted builds split the points into contiguous
//! chunks, fill one grid of the same geometry per thread, and fold them into the
//! caller's grid in chunk order (Chan's merge, as `ri_grid_merge`). ri-core itself
//! stays single-threaded and allocation-free; this is the hosted layer on it.

use ri_core::{CellStorage, Grid, IngestStats};
#[cfg(feature = "std")]
use ri_core::{GridView, Welford};

use crate::wide::{ingest_strided, ingest_xyz};
use crate::{guard, ingest_args, put, ri_grid, ri_ingest_stats, ri_status};

/// Points per thread below which another thread does not pay for its grid.
#[cfg(feature = "std")]
pub(crate) const MIN_POINTS_PER_THREAD: usize = 1 << 16;

/// Why [`ingest_xyz_parallel`] refused (nothing was ingested).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParallelIngestError {
    /// The buffer's length is not a multiple of 3.
    NotMultipleOf3,
    /// A per-thread grid could not be allocated.
    OutOfMemory,
    /// A worker thread panicked (a bug in ri).
    WorkerPanicked,
}

impl core::fmt::Display for ParallelIngestError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NotMultipleOf3 => "interleaved xyz buffer length is not a multiple of 3",
            Self::OutOfMemory => "could not allocate a per-thread grid",
            Self::WorkerPanicked => "an ingest thread panicked (a bug in ri)",
        })
    }
}

impl core::error::Error for ParallelIngestError {}

impl From<ParallelIngestError> for ri_status {
    fn from(e: ParallelIngestError) -> Self {
        match e {
            ParallelIngestError::NotMultipleOf3 => ri_status::InputTooLarge,
            ParallelIngestError::OutOfMemory => ri_status::OutOfMemory,
            ParallelIngestError::WorkerPanicked => ri_status::Panic,
        }
    }
}

/// Threads to use for `n` points when `requested` are asked for (0: all cores).
#[cfg(feature = "std")]
pub fn threads_for(n: usize, requested: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let want = if requested == 0 { cores } else { requested };
    want.min(n / MIN_POINTS_PER_THREAD).clamp(1, 256)
}

/// Adds interleaved xyz sensor-frame points (metres) to `grid` on `threads` threads
/// (0: one per core; fewer when there would be under 65 536 points per thread). The result equals [`Grid::ingest_xyz`] up to the rounding of the
/// merges; the stats are the same. Without the `std` feature this is `ingest_xyz`.
///
/// Memory: one grid of the same size per extra thread, for the duration of the call.
/// If a thread cannot start or fails, the error comes back and the grid holds the
/// first chunk's points only (use one thread where all-or-nothing matters).
pub fn ingest_xyz_parallel<S: CellStorage<Cell = ri_core::Welford>>(
    grid: &mut Grid<S>,
    xyz_m: &[f32],
    threads: usize,
) -> Result<IngestStats, ParallelIngestError> {
    if !xyz_m.len().is_multiple_of(3) {
        return Err(ParallelIngestError::NotMultipleOf3);
    }
    #[cfg(feature = "std")]
    {
        let n = xyz_m.len() / 3;
        let threads = threads_for(n, threads);
        if threads > 1 {
            let chunk = |start: usize, end: usize| xyz_m.get(3 * start..3 * end).unwrap_or(&[]);
            return in_parallel(
                grid,
                n,
                threads,
                &mut |g, start, end| ingest_xyz(g, chunk(start, end)).unwrap_or_default(),
                &|view, start, end| ingest_xyz(view, chunk(start, end)).unwrap_or_default(),
            );
        }
    }
    let _ = threads;
    ingest_xyz(grid, xyz_m).map_err(|_| ParallelIngestError::NotMultipleOf3)
}

/// The threaded part: chunk `t` of `threads` is points `[n·t/threads, n·(t+1)/threads)`.
/// The calling thread adds chunk 0 to `grid` itself (`ingest_here`) while chunk
/// `t ≥ 1` goes to a fresh grid of `grid`'s geometry, config and transforms on a
/// thread of its own (`ingest`); those grids are then merged into `grid` in chunk
/// order. If a thread cannot start or fails, the call fails; `grid` then holds chunk
/// 0 only, so callers that need all-or-nothing use one thread.
#[cfg(feature = "std")]
fn in_parallel<S: CellStorage<Cell = Welford>>(
    grid: &mut Grid<S>,
    n: usize,
    threads: usize,
    ingest_here: &mut dyn FnMut(&mut Grid<S>, usize, usize) -> IngestStats,
    ingest: &(dyn Fn(&mut GridView<'_>, usize, usize) -> IngestStats + Sync),
) -> Result<IngestStats, ParallelIngestError> {
    let geometry = *grid.geometry();
    let config = *grid.config();
    let (extrinsics, pose) = (*grid.extrinsics(), *grid.pose());
    let cells = geometry.cell_count();
    // Reserved here, so that running out of memory fails before anything is
    // ingested; filled by the workers, so that zeroing the grids (and the page
    // faults of fresh memory) run in parallel too.
    let mut buffers: Vec<Vec<Welford>> = Vec::new();
    buffers
        .try_reserve_exact(threads - 1)
        .map_err(|_| ParallelIngestError::OutOfMemory)?;
    for _ in 1..threads {
        let mut b = Vec::new();
        b.try_reserve_exact(cells)
            .map_err(|_| ParallelIngestError::OutOfMemory)?;
        buffers.push(b);
    }
    let grid_here = &mut *grid;
    let (here, filled) = std::thread::scope(|s| {
        let mut handles = Vec::with_capacity(threads);
        for (t, mut buf) in (1..).zip(buffers) {
            let spawned = std::thread::Builder::new()
                .name(format!("ri-ingest-{t}"))
                .spawn_scoped(s, move || {
                    buf.resize(cells, Welford::EMPTY);
                    let mut view = GridView::with_storage(
                        &mut buf[..],
                        geometry.cols(),
                        geometry.rows(),
                        config,
                        geometry.origin_m(),
                    )
                    .map_err(|_| ParallelIngestError::WorkerPanicked)?;
                    view.set_extrinsics(extrinsics);
                    view.set_pose(pose);
                    let stats = ingest(&mut view, n * t / threads, n * (t + 1) / threads);
                    Ok((stats, buf))
                });
            // No thread to be had: the ones started finish, then the call fails.
            handles.push(spawned.ok());
        }
        let here = ingest_here(grid_here, 0, n / threads);
        let filled = handles
            .into_iter()
            .map(|h| {
                h.map_or(Err(ParallelIngestError::WorkerPanicked), |h| {
                    h.join().unwrap_or(Err(ParallelIngestError::WorkerPanicked))
                })
            })
            .collect::<Result<Vec<_>, _>>();
        (here, filled)
    });
    let filled = filled?;
    let mut total = here;
    let mut rejected = 0_u64;
    for (stats, buf) in &filled {
        total += *stats;
        // The worker's grid is unscrolled: logical (col, row) is its physical
        // row-major index.
        for (i, src) in (0_u32..).zip(buf.iter()) {
            if src.count() == 0 {
                continue;
            }
            let (col, row) = (i % geometry.cols(), i / geometry.cols());
            if let Some(dst) = grid.accumulator_mut(col, row) {
                if !dst.merge(src) {
                    rejected += u64::from(src.count());
                }
            }
        }
    }
    // Cells whose count would have overflowed kept their own points; the chunk's
    // points there are rejected, as a single-threaded ingest would reject them.
    total.cell_full += rejected;
    total.accepted = total.accepted.saturating_sub(rejected);
    Ok(total)
}

/// As `ri_grid_ingest`, on several threads: the points are split into `threads`
/// contiguous chunks (0: one per core; fewer if a chunk would hold under 65 536
/// points, so small inputs use one), each chunk fills a temporary grid of the same
/// geometry, and these are merged into `grid` in chunk order, as `ri_grid_merge`
/// does; the calling thread takes the first chunk itself. The cells equal a
/// single-threaded ingest's up to rounding; the stats are the same. Memory: one grid
/// of `grid`'s size per extra thread, for the call.
///
/// Hosted builds only use threads; the bare-metal library ingests on the calling
/// thread (it has neither threads nor a heap), so the same code runs on both.
///
/// Errors: those of `ri_grid_ingest`, nothing ingested; `RI_STATUS_OUT_OF_MEMORY`
/// (a temporary grid could not be allocated), nothing ingested; `RI_STATUS_PANIC`
/// (a thread could not start or failed): the grid then holds the first chunk only.
///
/// # Safety
/// As `ri_grid_ingest`; additionally the point buffers must not change during the
/// call (other threads read them).
#[no_mangle]
pub unsafe extern "C" fn ri_grid_ingest_parallel(
    grid: *mut ri_grid,
    x: *const f32,
    y: *const f32,
    z: *const f32,
    n: usize,
    stride_bytes: usize,
    threads: u32,
    out_stats: *mut ri_ingest_stats,
) -> ri_status {
    guard(|| {
        // SAFETY: the caller's contract (the buffers also stay unchanged, so the
        // threads may read them).
        let (grid, points) = unsafe { ingest_args(grid, x, y, z, n, stride_bytes, out_stats) }?;
        #[cfg(feature = "std")]
        let stats = match threads_for(n, threads as usize) {
            1 => ingest_strided(grid, &points, 0, n),
            threads => {
                let points = &points;
                in_parallel(
                    grid,
                    n,
                    threads,
                    &mut |g, start, end| ingest_strided(g, points, start, end),
                    &|view, start, end| ingest_strided(view, points, start, end),
                )?
            }
        };
        #[cfg(not(feature = "std"))]
        let stats = {
            let _ = threads;
            ingest_strided(grid, &points, 0, n)
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe { put(out_stats, stats.into()) };
        Ok(())
    })
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use crate::{ri_config_default, ri_grid_free, ri_grid_ingest, ri_grid_new, ri_grid_scroll};
    use ri_core::{CellState, Config, Pose};

    /// 300 000 points over a 20 × 20 grid of 0.2 m and a margin (some outside, some
    /// NaN), in an order with runs, as a camera gives them.
    fn cloud() -> Vec<f32> {
        let mut s = 0x9E37_79B9_u32;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            f64::from(s) / f64::from(u32::MAX)
        };
        let mut xyz = Vec::with_capacity(900_000);
        for i in 0..300_000 {
            let x = if i % 1001 == 0 {
                f64::NAN
            } else {
                4.4 * next() - 0.2
            };
            let y = 4.4 * next() - 2.2;
            let z = 0.3 + 0.02 * (next() + next() - 1.0) + 0.001 * x;
            xyz.extend_from_slice(&[x as f32, y as f32, z as f32]);
        }
        xyz
    }

    fn two_pass(v: &[f64]) -> (f64, f64) {
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let ss: f64 = v.iter().map(|e| (e - mean) * (e - mean)).sum();
        (mean, (ss / (n - 1.0)).sqrt())
    }

    #[test]
    #[cfg_attr(
        miri,
        ignore = "300 000 points on threads take minutes under Miri; make rust-test runs it"
    )]
    fn all_cores_equal_one_core_and_the_two_pass_reference() {
        let xyz = cloud();
        let pose = Pose::from_translation_rpy([0.05, -0.02, 0.1], 0.0, 0.0, 0.02).unwrap();
        fn make(cells: &mut [Welford], pose: Pose) -> GridView<'_> {
            let mut g = GridView::with_storage(cells, 20, 20, Config::PAPER, [0.0, -2.0]).unwrap();
            g.set_pose(pose);
            // Scrolled, so the per-thread grids must match a ring-shifted one.
            assert!(g.scroll(2, -1));
            g
        }
        let (mut a, mut b) = (vec![Welford::EMPTY; 400], vec![Welford::EMPTY; 400]);
        let mut one = make(&mut a, pose);
        let mut all = make(&mut b, pose);
        assert!(threads_for(xyz.len() / 3, 4) == 4);
        let want = one.ingest_xyz(&xyz).unwrap();
        let got = ingest_xyz_parallel(&mut all, &xyz, 4).unwrap();
        assert_eq!(got, want);
        assert!(want.accepted > 200_000 && want.non_finite > 0 && want.out_of_grid > 0);
        // The f64 reference: every point, transformed by glam, binned by the division.
        let g = *one.geometry();
        let mut exact = vec![Vec::new(); 400];
        for p in xyz.chunks(3) {
            let m = pose
                .affine()
                .transform_point3a(ri_core::glam::Vec3A::new(p[0], p[1], p[2]));
            if !m.is_finite() {
                continue;
            }
            if let Some((c, r)) = g.cell_of(m.x, m.y) {
                exact[(r * 20 + c) as usize].push(f64::from(m.z));
            }
        }
        for row in 0..20 {
            for col in 0..20 {
                let (x, y) = (one.cell(col, row).unwrap(), all.cell(col, row).unwrap());
                let v = &exact[(row * 20 + col) as usize];
                assert_eq!(x.count() as usize, v.len());
                assert_eq!(y.count() as usize, v.len());
                if let (
                    CellState::Valid { std_m: s1, .. },
                    CellState::Valid {
                        std_m: s2, mean_m, ..
                    },
                ) = (x, y)
                {
                    let (mean, std) = two_pass(v);
                    assert!(((f64::from(s2) - std) / std).abs() < 1e-4, "{s2} vs {std}");
                    assert!(((f64::from(s1) - std) / std).abs() < 1e-4, "{s1} vs {std}");
                    assert!((f64::from(mean_m) - mean).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    #[cfg_attr(
        miri,
        ignore = "300 000 points on threads take minutes under Miri; make rust-test runs it"
    )]
    fn the_c_function_checks_its_arguments_and_matches_ri_grid_ingest() {
        let xyz = cloud();
        let n = xyz.len() / 3;
        let p = xyz.as_ptr();
        // SAFETY: live locals and grids from ri_grid_new, freed below.
        unsafe {
            let config = ri_config_default();
            let (mut a, mut b) = (core::ptr::null_mut(), core::ptr::null_mut());
            assert_eq!(
                ri_grid_new(20, 20, &config, 0.0, -2.0, &mut a),
                ri_status::Ok
            );
            assert_eq!(
                ri_grid_new(20, 20, &config, 0.0, -2.0, &mut b),
                ri_status::Ok
            );
            assert_eq!(ri_grid_scroll(b, -3, 1), ri_status::Ok);
            assert_eq!(ri_grid_scroll(a, -3, 1), ri_status::Ok);
            let mut st = ri_ingest_stats::default();
            let mut want = ri_ingest_stats::default();
            let bad = ri_grid_ingest_parallel(a, core::ptr::null(), p, p, n, 12, 2, &mut st);
            assert_eq!(bad, ri_status::NullArgument);
            let bad = ri_grid_ingest_parallel(a, p, p, p, n, 2, 2, &mut st);
            assert_eq!(bad, ri_status::StrideTooSmall);
            let bad = ri_grid_ingest_parallel(a, p, p, p, usize::MAX, 12, 2, &mut st);
            assert_eq!(bad, ri_status::InputTooLarge);
            let ok = ri_grid_ingest_parallel(a, p, p.add(1), p.add(2), n, 12, 0, &mut st);
            assert_eq!(ok, ri_status::Ok);
            let ok = ri_grid_ingest(b, p, p.add(1), p.add(2), n, 12, &mut want);
            assert_eq!(ok, ri_status::Ok);
            assert_eq!(st, want);
            for i in 0..400 {
                let (ga, gb) = (&(*a).placed.grid, &(*b).placed.grid);
                let (x, y) = (
                    ga.cell(i % 20, i / 20).unwrap(),
                    gb.cell(i % 20, i / 20).unwrap(),
                );
                assert_eq!(x.count(), y.count());
                if let (Some(r1), Some(r2)) = (x.ri(), y.ri()) {
                    assert!((r1 - r2).abs() <= 1e-4 * r2, "{r1} vs {r2}");
                }
            }
            ri_grid_free(a);
            ri_grid_free(b);
        }
    }
}
