//! `make bench`, native side: generates the benchmark's points once (written to files
//! so that numpy, scipy, DuckDB, Polars and the wasm build read the very same
//! floats), then times ri-core on them — ingest and RI read-out, best of N — beside a
//! plain vectorised read of the same buffer (the ceiling), and one simulated SR4000
//! frame in the camera's own pixel order. Writes `ri.json` and each grid's RI (for the
//! cell-by-cell cross-check) into the output directory.
//!
//! `ri-bench-core --dir DIR [--points N] [--reps R]`

use std::fs;
use std::hint::black_box;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ri_core::{
    AdviceConfig, Config, Extrinsics, Forgetting, GridView, Pose, RangeNoise, Statistic, Tracked,
    Welford,
};
use serde_json::{json, Value};

mod wide_row;
use wide_row::{ingest_readout, IngestPath};
mod workload;
use workload::{points, sr4000_frame, GridCase, SimFrame, CASES};

/// This thread's CPU time (s).
fn thread_cpu_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid out-pointer to a live timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Fastest wall-clock and fastest thread-CPU time of `reps` runs of `f` (s).
#[derive(Clone, Copy)]
struct Timing {
    wall_s: f64,
    cpu_s: f64,
}

fn best_of(reps: usize, mut f: impl FnMut()) -> Timing {
    let mut best = Timing {
        wall_s: f64::INFINITY,
        cpu_s: f64::INFINITY,
    };
    for _ in 0..reps {
        let (t, c) = (Instant::now(), thread_cpu_s());
        f();
        best.cpu_s = best.cpu_s.min(thread_cpu_s() - c);
        best.wall_s = best.wall_s.min(t.elapsed().as_secs_f64());
    }
    best
}

/// How long [`best_of_warm`] runs its job untimed first.
const WARM_UP: Duration = Duration::from_millis(500);

/// [`best_of`] after running `f` untimed for [`WARM_UP`] at least: for the all-core
/// rows. On the VM measured here (session 8), a core left idle came back slowly: the
/// first 10 ms two-thread runs after single-threaded work gained 1.0–1.1×, the same
/// runs half a second later 1.8–2.1×, and two processes ingesting at once each kept
/// their single-threaded speed. A long job (a survey map) keeps its cores busy; a
/// short burst after idle time measures the host waking the second vCPU, not ri.
fn best_of_warm(reps: usize, mut f: impl FnMut()) -> Timing {
    let start = Instant::now();
    while start.elapsed() < WARM_UP {
        f();
    }
    best_of(reps, f)
}

/// The ceiling: a plain streaming read of the same buffer that the compiler
/// vectorises (16 independent f32 sums), nothing else.
fn plain_sum(xyz: &[f32]) -> f32 {
    let mut acc = [0.0_f32; 16];
    let chunks = xyz.chunks_exact(16);
    let tail: f32 = chunks.remainder().iter().sum();
    for c in chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v;
        }
    }
    acc.iter().sum::<f32>() + tail
}

/// A 16-byte cell of plain sums, as large as ri-core's (a count, Σz, Σz², padding).
#[derive(Clone, Copy, Default)]
#[repr(C, align(16))]
struct SumCell {
    n: u32,
    s1: f32,
    s2: f32,
    _pad: f32,
}

/// The cell update alone, each point's cell given (worked out before the timing):
/// what any binning that updates a cell per point, in input order, does once it knows
/// the cell, here with nothing else (no transform, no choice of cell, no checks).
/// With `welford` the update is the textbook Welford step (one divide); without, plain
/// sums, which cancel in `f32` and give no usable σ: a floor set by the machine's
/// caches and memory, not a rival implementation.
fn update_floor(slots: &[u32], z_m: &[f32], cells: &mut [SumCell], welford: bool) {
    cells.fill(SumCell::default());
    if welford {
        for (&i, &z) in slots.iter().zip(z_m) {
            if let Some(c) = cells.get_mut(i as usize) {
                welford_step(c, z);
            }
        }
    } else {
        for (&i, &z) in slots.iter().zip(z_m) {
            if let Some(c) = cells.get_mut(i as usize) {
                c.n = c.n.wrapping_add(1);
                c.s1 += z;
                c.s2 += z * z;
            }
        }
    }
}

/// The textbook Welford step on one 16-byte cell.
#[inline(always)]
fn welford_step(c: &mut SumCell, z: f32) {
    c.n = c.n.wrapping_add(1);
    let d = z - c.s1;
    c.s1 += d / c.n as f32;
    c.s2 += d * (z - c.s1);
}

/// Cells per band of [`blocked_floor`]: 1 MiB of 16-byte cells, half a core's L2.
const BAND_CELLS_LOG2: u32 = 16;

/// [`update_floor`]'s Welford step after the points are sorted by band of cells
/// (a counting pass, then a stable scatter of (cell, z) pairs into `scratch`, then
/// the updates band by band, each band's cells staying in L2): what a cache-blocked
/// update of a grid larger than the cache costs, the cells still given. Stable, so
/// each cell sees its points in input order. `scratch` and `starts` are reused.
fn blocked_floor(
    slots: &[u32],
    z_m: &[f32],
    cells: &mut [SumCell],
    scratch: &mut Vec<(u32, f32)>,
    starts: &mut Vec<usize>,
) {
    cells.fill(SumCell::default());
    let bands = (cells.len() >> BAND_CELLS_LOG2) + 1;
    // Band `bands` collects the points outside the grid (`u32::MAX`).
    let band = |slot: u32| ((slot >> BAND_CELLS_LOG2) as usize).min(bands);
    starts.clear();
    starts.resize(bands + 2, 0);
    for &slot in slots {
        starts[band(slot) + 1] += 1;
    }
    for b in 0..=bands {
        starts[b + 1] += starts[b];
    }
    scratch.resize(slots.len(), (0, 0.0));
    for (&slot, &z) in slots.iter().zip(z_m) {
        let at = &mut starts[band(slot)];
        scratch[*at] = (slot, z);
        *at += 1;
    }
    for &(slot, z) in scratch.iter() {
        if let Some(c) = cells.get_mut(slot as usize) {
            welford_step(c, z);
        }
    }
}

/// Each point's cell (row-major; `u32::MAX` outside) and elevation, for
/// [`update_floor`]: the identity transform, the division in `f64`.
fn cells_given(case: &GridCase, xyz: &[f32]) -> (Vec<u32>, Vec<f32>) {
    let cell = f64::from(case.cell_m);
    xyz.chunks_exact(3)
        .map(|p| {
            let col = ((f64::from(p[0]) - f64::from(case.origin_m[0])) / cell).floor();
            let row = ((f64::from(p[1]) - f64::from(case.origin_m[1])) / cell).floor();
            let inside = (0.0..f64::from(case.cols)).contains(&col)
                && (0.0..f64::from(case.rows)).contains(&row);
            let slot = if inside {
                row as u32 * case.cols + col as u32
            } else {
                u32::MAX
            };
            (slot, p[2])
        })
        .unzip()
}

fn write_f32(path: &Path, values: &[f32]) -> std::io::Result<()> {
    let mut bytes = Vec::with_capacity(4 * values.len());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    fs::File::create(path)?.write_all(&bytes)
}

fn identity() -> (Extrinsics, Pose) {
    (Extrinsics::IDENTITY, Pose::IDENTITY)
}

fn grid_case(dir: &Path, case: &GridCase, n: usize, reps: usize) -> Result<Value, String> {
    let xyz = points(case, n, 0x5EED ^ u64::from(case.cols));
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    write_f32(&dir.join(format!("{}.xyz.f32", case.name)), &xyz).map_err(io)?;
    let cells_n = (case.cols * case.rows) as usize;
    let mut cells = vec![Welford::EMPTY; cells_n];
    let mut ri = vec![0.0_f32; cells_n];
    let accepted = ingest_readout(
        IngestPath::Portable,
        &mut cells,
        case,
        identity(),
        &xyz,
        &mut ri,
    );
    write_f32(&dir.join(format!("{}.ri.f32", case.name)), &ri).map_err(io)?;
    wide_row::check(case, identity(), &xyz, &cells, &ri)?;
    let t_ri = best_of(reps, || {
        black_box(ingest_readout(
            IngestPath::Portable,
            &mut cells,
            case,
            identity(),
            black_box(&xyz),
            &mut ri,
        ));
    });
    let t_wide = best_of(reps, || {
        black_box(ingest_readout(
            IngestPath::Dispatched,
            &mut cells,
            case,
            identity(),
            black_box(&xyz),
            &mut ri,
        ));
    });
    // Where the dispatch took AVX-512, the AVX2 code too (what an AVX2-only CPU runs).
    let t_avx2 = (ri::ingest_isa() == ri::IngestIsa::Avx512).then(|| {
        best_of(reps, || {
            black_box(ingest_readout(
                IngestPath::Avx2,
                &mut cells,
                case,
                identity(),
                black_box(&xyz),
                &mut ri,
            ));
        })
    });
    // All cores: per-thread grids, merged (ri-ffi's hosted layer over ri-core).
    let threads = ri::threads_for(n, 0);
    let t_par = best_of_warm(reps, || {
        let config = Config {
            cell_size_m: case.cell_m,
            min_points: case.min_points,
            ..Config::PAPER
        };
        if let Ok(mut grid) =
            GridView::with_storage(&mut cells[..], case.cols, case.rows, config, case.origin_m)
        {
            black_box(
                ri::ingest_xyz_parallel(&mut grid, black_box(&xyz), 0)
                    .map(|s| s.accepted)
                    .ok(),
            );
            let _ = grid.write_ri(&mut ri);
        }
    });
    // The machine's own scaling for this work: the same chunks, each thread ingesting
    // into a grid made beforehand, nothing allocated and nothing merged. What
    // `ingest_xyz_parallel` adds beyond this (its grids, their merge) is its overhead;
    // what this misses of `threads`× is the machine's (shared caches, memory, clocks).
    let mut own_cells = vec![vec![Welford::EMPTY; cells_n]; threads];
    let mut own_ri = vec![vec![0.0_f32; cells_n]; threads];
    let t_split = best_of_warm(reps, || {
        std::thread::scope(|s| {
            let parts = own_cells.iter_mut().zip(own_ri.iter_mut()).enumerate();
            for (t, (cells, ri)) in parts {
                let chunk = &xyz[3 * (n * t / threads)..3 * (n * (t + 1) / threads)];
                // The dispatched job, as `ingest_xyz_parallel`'s threads run it.
                s.spawn(move || {
                    black_box(ingest_readout(
                        IngestPath::Dispatched,
                        cells,
                        case,
                        identity(),
                        black_box(chunk),
                        ri,
                    ))
                });
            }
        });
    });
    let t_sum = best_of(reps, || {
        black_box(plain_sum(black_box(&xyz)));
    });
    let (slots, z_m) = cells_given(case, &xyz);
    let mut floor_cells = vec![SumCell::default(); cells_n];
    let t_floor_sums = best_of(reps, || {
        update_floor(black_box(&slots), black_box(&z_m), &mut floor_cells, false);
        black_box(&floor_cells);
    });
    let t_floor_welford = best_of(reps, || {
        update_floor(black_box(&slots), black_box(&z_m), &mut floor_cells, true);
        black_box(&floor_cells);
    });
    let (mut scratch, mut starts) = (Vec::new(), Vec::new());
    let t_floor_blocked = best_of(reps, || {
        blocked_floor(
            black_box(&slots),
            black_box(&z_m),
            &mut floor_cells,
            &mut scratch,
            &mut starts,
        );
        black_box(&floor_cells);
    });
    // ri's own block update (the dispatched code: AVX-512 here), the cells given: what
    // is left of ri's job without the transform, the choice of cell and the read of xyz.
    let mut ri_cells = vec![Welford::EMPTY; cells_n];
    let t_floor_ri = best_of(reps, || {
        ri_cells.fill(Welford::EMPTY);
        black_box(ri::push_blocks(
            &mut ri_cells,
            black_box(&slots),
            black_box(&z_m),
        ));
    });
    println!(
        "{:>5} grid, the cell update alone (cell given): sums {:.1} M points/s, Welford {:.1}, \
         Welford cache-blocked {:.1}, ri's own ({:?}) {:.1}",
        case.name,
        n as f64 / t_floor_sums.wall_s / 1e6,
        n as f64 / t_floor_welford.wall_s / 1e6,
        n as f64 / t_floor_blocked.wall_s / 1e6,
        ri::ingest_isa(),
        n as f64 / t_floor_ri.wall_s / 1e6
    );
    println!(
        "{:>5} grid, all {threads} cores: {:.1} M points/s (independent chunks, no merge: {:.1})",
        case.name,
        n as f64 / t_par.wall_s / 1e6,
        n as f64 / t_split.wall_s / 1e6
    );
    println!(
        "{:>5} grid {}x{}: ri-core {:.1} M points/s ({:.1} by CPU time), {:?} dispatch {:.1}{}, \
         plain read {:.1} ({:.1})",
        case.name,
        case.cols,
        case.rows,
        n as f64 / t_ri.wall_s / 1e6,
        n as f64 / t_ri.cpu_s / 1e6,
        ri::ingest_isa(),
        n as f64 / t_wide.wall_s / 1e6,
        t_avx2.map_or(String::new(), |t| format!(
            " (Avx2 {:.1})",
            n as f64 / t.wall_s / 1e6
        )),
        n as f64 / t_sum.wall_s / 1e6,
        n as f64 / t_sum.cpu_s / 1e6,
    );
    Ok(json!({
        "cols": case.cols, "rows": case.rows, "cell_m": case.cell_m,
        "origin_m": case.origin_m, "min_points": case.min_points, "points": n, "accepted": accepted,
        "xyz": format!("{}.xyz.f32", case.name), "ri": format!("{}.ri.f32", case.name),
        "ri_core_s": t_ri.wall_s, "ri_core_cpu_s": t_ri.cpu_s,
        "dispatch": {
            "s": t_wide.wall_s, "cpu_s": t_wide.cpu_s, "isa": format!("{:?}", ri::ingest_isa()),
            "avx2_s": t_avx2.map(|t| t.wall_s),
        },
        "plain_read_s": t_sum.wall_s, "plain_read_cpu_s": t_sum.cpu_s,
        "update_floor_s": {
            "sums": t_floor_sums.wall_s, "welford": t_floor_welford.wall_s,
            "welford_blocked": t_floor_blocked.wall_s, "ri_dispatched": t_floor_ri.wall_s,
        },
        "parallel": { "s": t_par.wall_s, "threads": threads, "independent_chunks_s": t_split.wall_s },
    }))
}

/// One simulated SR4000 frame, its points in the camera's own pixel order, into the
/// paper's ego grid (25 × 20 cells of 0.2 m ahead of the vehicle).
fn frame_case(dir: &Path, reps: usize) -> Result<Value, String> {
    let SimFrame {
        transform: (e, p),
        origin_m,
        xyz,
        extrinsics_row_major: extrinsics_rm,
        pose_row_major: pose_rm,
    } = sr4000_frame()?;
    let case = GridCase {
        name: "frame",
        cols: 25,
        rows: 20,
        cell_m: 0.2,
        origin_m,
        min_points: 30,
    };
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    write_f32(&dir.join("frame.xyz.f32"), &xyz).map_err(io)?;
    let mut cells = vec![Welford::EMPTY; 500];
    let mut ri = vec![0.0_f32; 500];
    let accepted = ingest_readout(
        IngestPath::Portable,
        &mut cells,
        &case,
        (e, p),
        &xyz,
        &mut ri,
    );
    write_f32(&dir.join("frame.ri.f32"), &ri).map_err(io)?;
    wide_row::check(&case, (e, p), &xyz, &cells, &ri)?;
    let t = best_of(reps * 200, || {
        black_box(ingest_readout(
            IngestPath::Portable,
            &mut cells,
            &case,
            (e, p),
            black_box(&xyz),
            &mut ri,
        ));
    });
    let t_wide = best_of(reps * 200, || {
        black_box(ingest_readout(
            IngestPath::Dispatched,
            &mut cells,
            &case,
            (e, p),
            black_box(&xyz),
            &mut ri,
        ));
    });
    let t_avx2 = (ri::ingest_isa() == ri::IngestIsa::Avx512).then(|| {
        best_of(reps * 200, || {
            black_box(ingest_readout(
                IngestPath::Avx2,
                &mut cells,
                &case,
                (e, p),
                black_box(&xyz),
                &mut ri,
            ));
        })
    });
    println!(
        "frame: {} points ({} accepted) in {:.3} ms ({:.3} ms CPU); {:?} dispatch {:.3} ms{}",
        xyz.len() / 3,
        accepted,
        t.wall_s * 1e3,
        t.cpu_s * 1e3,
        ri::ingest_isa(),
        t_wide.wall_s * 1e3,
        t_avx2.map_or(String::new(), |t| format!(
            " (Avx2 {:.3} ms)",
            t.wall_s * 1e3
        )),
    );
    Ok(json!({
        "cols": case.cols, "rows": case.rows, "cell_m": case.cell_m,
        "origin_m": case.origin_m, "min_points": case.min_points, "points": xyz.len() / 3, "accepted": accepted,
        "extrinsics_row_major": extrinsics_rm, "pose_row_major": pose_rm,
        "xyz": "frame.xyz.f32", "ri": "frame.ri.f32", "ri_core_s": t.wall_s,
        "ri_core_cpu_s": t.cpu_s,
        "dispatch": {
            "s": t_wide.wall_s, "cpu_s": t_wide.cpu_s, "isa": format!("{:?}", ri::ingest_isa()),
            "avx2_s": t_avx2.map(|t| t.wall_s),
        },
    }))
}

/// Bytes of stack painted below the probe's caller: far more than ingest needs.
const PAINT_BYTES: usize = 256 * 1024;
const PAINT: u8 = 0xA5;

/// Fills the stack below the caller with [`PAINT`]; returns the lowest painted
/// address.
#[inline(never)]
fn paint_stack() -> usize {
    let mut buf = [0_u8; PAINT_BYTES];
    for b in buf.iter_mut() {
        // SAFETY: a write to a live local; volatile so that it is not elided.
        unsafe { std::ptr::write_volatile(b, PAINT) };
    }
    black_box(&buf).as_ptr() as usize
}

/// The deepest stack `work` used (bytes below this function's frame), by a painted
/// stack: paint, run, find the lowest byte that is no longer paint. Reading the
/// stack below the live frame is outside Rust's rules, but it is what a firmware's
/// stack watermark does, on a thread of its own with nothing else on it.
#[inline(never)]
fn stack_used(work: fn()) -> usize {
    let top = black_box(0_u8);
    let top_addr = &top as *const u8 as usize;
    let low = paint_stack();
    work();
    let mut deepest = top_addr;
    for addr in low..top_addr {
        // SAFETY: inside this thread's stack (painted above), below the live frame.
        if unsafe { std::ptr::read_volatile(addr as *const u8) } != PAINT {
            deepest = addr;
            break;
        }
    }
    top_addr - deepest
}

fn frame_grid() -> Result<GridView<'static, Welford>, String> {
    let cells: &'static mut [Welford] = Box::leak(vec![Welford::EMPTY; 500].into_boxed_slice());
    GridView::with_storage(cells, 25, 20, Config::PAPER, [0.0, -2.0]).map_err(|e| e.to_string())
}

/// The frame grid's own extent, so that its cells hold ~100 points each and read out
/// valid (a read-out of empty or too-few cells would not reach the σ and RI code).
const FRAME_GRID: GridCase = GridCase {
    name: "frame grid",
    cols: 25,
    rows: 20,
    cell_m: 0.2,
    origin_m: [0.0, -2.0],
    min_points: 30,
};

/// A frame-sized cloud over the frame grid, made once.
fn frame_cloud() -> &'static [f32] {
    static XYZ: std::sync::OnceLock<Vec<f32>> = std::sync::OnceLock::new();
    XYZ.get_or_init(|| points(&FRAME_GRID, 2 * 25_344, 3))
}

/// The frame grid filled with [`frame_cloud`] (Welford and rolling-map cells, the
/// latter with the SR4000 noise model), made once outside the measurements.
type FilledGrids = (
    GridView<'static, Welford>,
    std::sync::Mutex<GridView<'static, Tracked>>,
);
fn filled_grids() -> Option<&'static FilledGrids> {
    static GRIDS: std::sync::OnceLock<Option<FilledGrids>> = std::sync::OnceLock::new();
    GRIDS
        .get_or_init(|| {
            let mut g = frame_grid().ok()?;
            g.ingest_xyz(frame_cloud()).ok()?;
            let mut t = tracked_frame_grid()?;
            t.ingest_xyz_with_noise(frame_cloud(), &RangeNoise::SR4000)
                .ok()?;
            Some((g, std::sync::Mutex::new(t)))
        })
        .as_ref()
}

fn tracked_frame_grid() -> Option<GridView<'static, Tracked>> {
    let cells: &'static mut [Tracked] = Box::leak(vec![Tracked::EMPTY; 500].into_boxed_slice());
    GridView::with_storage(cells, 25, 20, Config::PAPER, [0.0, -2.0]).ok()
}

/// Stack used by ingest (a frame-sized interleaved buffer, with a transform), by the
/// read-outs of a filled grid (RI; speed advice), and by the rolling-map grid's ingest
/// with the noise model and its frame end + noise-corrected read-out, each measured on
/// a fresh thread.
fn stack_depths() -> Result<Value, String> {
    fn ingest() {
        if let Ok(mut g) = frame_grid() {
            if let Ok(p) = Pose::from_translation_rpy([0.1, 0.2, 0.3], 0.01, 0.02, 0.3) {
                g.set_pose(p);
            }
            black_box(
                g.ingest_xyz(black_box(frame_cloud()))
                    .map(|s| s.accepted)
                    .unwrap_or(0),
            );
        }
    }
    fn readout() {
        static RI: std::sync::Mutex<[f32; 500]> = std::sync::Mutex::new([0.0; 500]);
        if let (Some((g, _)), Ok(mut ri)) = (filled_grids(), RI.lock()) {
            black_box(g.write_ri(&mut ri[..]).unwrap_or(0));
        }
    }
    fn advice() {
        if let Some((g, _)) = filled_grids() {
            for statistic in [
                Statistic::MaxRi,
                Statistic::Percentile { p: 0.95 },
                Statistic::MaxRiUpperBound { confidence: 0.95 },
            ] {
                let config = AdviceConfig {
                    statistic,
                    ..AdviceConfig::PAPER_VEHICLE
                };
                black_box(g.advise_speed(&Pose::IDENTITY, black_box(&config)).ok());
            }
        }
    }
    fn tracked_ingest() {
        if let Some(mut t) = tracked_frame_grid() {
            black_box(
                t.ingest_xyz_with_noise(black_box(frame_cloud()), &RangeNoise::SR4000)
                    .map(|s| s.accepted)
                    .unwrap_or(0),
            );
        }
    }
    fn tracked_readout() {
        static RI: std::sync::Mutex<[f32; 500]> = std::sync::Mutex::new([0.0; 500]);
        let Some((_, t)) = filled_grids() else {
            return;
        };
        if let (Ok(mut t), Ok(mut ri)) = (t.lock(), RI.lock()) {
            black_box(
                t.end_frame(&Forgetting {
                    factor: 0.9,
                    max_age_frames: 10,
                })
                .ok(),
            );
            black_box(t.write_terrain_ri(&mut ri[..]).unwrap_or(0));
        }
    }
    fn nothing() {}
    let on_thread = |f: fn()| {
        std::thread::Builder::new()
            .stack_size(4 * PAINT_BYTES)
            .spawn(move || stack_used(f))
            .map_err(|e| e.to_string())?
            .join()
            .map_err(|_| "stack probe thread panicked".to_string())
    };
    // Warm the lazily made inputs outside the measurement.
    on_thread(ingest)?;
    if filled_grids().is_none() {
        return Err("the filled frame grids could not be made".into());
    }
    let base = on_thread(nothing)?;
    let ingest_b = on_thread(ingest)?.saturating_sub(base);
    let readout_b = on_thread(readout)?.saturating_sub(base);
    let advice_b = on_thread(advice)?.saturating_sub(base);
    let tracked_ingest_b = on_thread(tracked_ingest)?.saturating_sub(base);
    let tracked_readout_b = on_thread(tracked_readout)?.saturating_sub(base);
    println!(
        "stack (host x86_64, painted): ingest {ingest_b} B, RI read-out {readout_b} B, \
         speed advice {advice_b} B, rolling map: ingest with noise {tracked_ingest_b} B, \
         frame end + terrain RI {tracked_readout_b} B"
    );
    Ok(json!({
        "ingest_bytes": ingest_b, "readout_bytes": readout_b, "advice_bytes": advice_b,
        "tracked_ingest_bytes": tracked_ingest_b, "tracked_readout_bytes": tracked_readout_b,
    }))
}

fn run() -> Result<(), String> {
    let mut dir = PathBuf::from("target/bench-core");
    let mut n = 10_000_000_usize;
    let mut reps = 5_usize;
    let mut only: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--dir" => dir = PathBuf::from(value()?),
            "--points" => n = value()?.parse().map_err(|e| format!("--points: {e}"))?,
            "--reps" => reps = value()?.parse().map_err(|e| format!("--reps: {e}"))?,
            // Profiling aid: one grid (small, big) or the frame only.
            "--only" => only = Some(value()?),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut grids = serde_json::Map::new();
    let wanted = |name: &str| only.as_deref().is_none_or(|o| o == name);
    for case in CASES.iter().filter(|c| wanted(c.name)) {
        grids.insert(case.name.into(), grid_case(&dir, case, n, reps)?);
    }
    if only.as_deref() == Some("stack") {
        stack_depths()?;
        return Ok(());
    }
    let frame = if wanted("frame") {
        frame_case(&dir, reps)?
    } else {
        Value::Null
    };
    if only.is_some() {
        return Ok(());
    }
    let stack = stack_depths()?;
    let out = json!({
        "reps": reps, "grids": grids, "frame": frame, "stack": stack,
        "bytes_per_cell": std::mem::size_of::<Welford>(),
    });
    fs::write(dir.join("ri.json"), format!("{out:#}")).map_err(|e| e.to_string())?;
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("ri-bench-core: {e}");
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    //! The floors compute what they claim: the cache-blocked Welford gives every cell
    //! the direct one's count, mean and M2 bit for bit (stable: each cell sees its
    //! points in input order), and both agree with a two-pass `f64` reference.
    use super::*;

    #[test]
    fn blocked_floor_equals_the_direct_update() {
        // 3 bands and a partial one (2^16 cells each), points outside the grid too.
        let case = GridCase {
            name: "test",
            cols: 700,
            rows: 300,
            cell_m: 0.1,
            origin_m: [0.0, -15.0],
            min_points: 5,
        };
        let cells_n = (case.cols * case.rows) as usize;
        assert!(cells_n > 3 << BAND_CELLS_LOG2);
        let xyz = points(&case, 2_000_000, 11);
        let (slots, z_m) = cells_given(&case, &xyz);
        assert!(slots.contains(&u32::MAX));
        let mut direct = vec![SumCell::default(); cells_n];
        update_floor(&slots, &z_m, &mut direct, true);
        let mut blocked = vec![
            SumCell {
                n: 9,
                ..SumCell::default()
            };
            cells_n
        ];
        let (mut scratch, mut starts) = (Vec::new(), Vec::new());
        blocked_floor(&slots, &z_m, &mut blocked, &mut scratch, &mut starts);
        // Twice: the reused scratch and starts give the same again.
        blocked_floor(&slots, &z_m, &mut blocked, &mut scratch, &mut starts);
        // Two-pass f64 reference per cell.
        let mut n = vec![0_u64; cells_n];
        let mut sum = vec![0.0_f64; cells_n];
        for (&s, &z) in slots.iter().zip(&z_m) {
            if let Some(k) = n.get_mut(s as usize) {
                *k += 1;
                sum[s as usize] += f64::from(z);
            }
        }
        let mean: Vec<f64> = sum
            .iter()
            .zip(&n)
            .map(|(&s, &k)| s / k.max(1) as f64)
            .collect();
        let mut m2 = vec![0.0_f64; cells_n];
        for (&s, &z) in slots.iter().zip(&z_m) {
            if let Some(m) = m2.get_mut(s as usize) {
                *m += (f64::from(z) - mean[s as usize]).powi(2);
            }
        }
        let mut sums = vec![SumCell::default(); cells_n];
        update_floor(&slots, &z_m, &mut sums, false);
        for i in 0..cells_n {
            let (d, b) = (direct[i], blocked[i]);
            assert_eq!(
                (d.n, d.s1.to_bits(), d.s2.to_bits()),
                (b.n, b.s1.to_bits(), b.s2.to_bits()),
                "cell {i}"
            );
            assert_eq!((u64::from(d.n), sums[i].n), (n[i], d.n), "cell {i}");
            if n[i] >= 2 {
                assert!((f64::from(d.s1) - mean[i]).abs() < 1e-5, "cell {i} mean");
                let var = m2[i] / (n[i] - 1) as f64;
                let got = f64::from(d.s2) / (n[i] - 1) as f64;
                assert!(
                    (got - var).abs() < 1e-3 * var + 1e-9,
                    "cell {i} var {got} vs {var}"
                );
            }
        }
        assert_eq!(
            n.iter().sum::<u64>(),
            slots.iter().filter(|&&s| s != u32::MAX).count() as u64
        );
    }
}
