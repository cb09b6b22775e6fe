//! Ingest and every read-out allocate nothing, through ri-core and through the C ABI
//! (the Welford grid, speed advice and corridors, confidence-based validity, the
//! rolling-map grid with noise-corrected ingest and read-outs):
//! a counting global allocator watches this thread while they run. The allocator is
//! shown to see allocations (`ri_grid_new` makes one), so a zero is a measurement.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ptr;

use ri_core::{Config, GridView, Pose, RoughCell, Welford};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static CALLS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn note(bytes: usize) {
    // `try_with`: the allocator may run while thread-locals are torn down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = CALLS.try_with(|c| c.set(c.get() + 1));
            let _ = BYTES.try_with(|b| b.set(b.get() + bytes as u64));
        }
    });
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        // SAFETY: as above.
        unsafe { System.realloc(p, layout, new_size) }
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// (allocation calls, bytes) made by `f` on this thread.
fn allocations<T>(f: impl FnOnce() -> T) -> (u64, u64, T) {
    CALLS.with(|c| c.set(0));
    BYTES.with(|b| b.set(0));
    COUNTING.with(|on| on.set(true));
    let out = f();
    COUNTING.with(|on| on.set(false));
    (CALLS.with(Cell::get), BYTES.with(Cell::get), out)
}

/// 20 000 points over a 10 × 10 grid of 0.2 m, a third of them outside or non-finite.
fn cloud() -> Vec<f32> {
    let mut xyz = Vec::with_capacity(60_000);
    let mut s = 0x1234_5678_u32;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s as f32 / u32::MAX as f32
    };
    for i in 0..20_000 {
        let x = if i % 97 == 0 {
            f32::NAN
        } else {
            2.6 * next() - 0.3
        };
        xyz.extend_from_slice(&[x, 2.4 * next() - 1.2, 0.05 * next()]);
    }
    xyz
}

#[test]
fn the_counter_sees_allocations() {
    let (calls, bytes, v) = allocations(|| vec![0_u8; 100]);
    assert!(calls >= 1 && bytes >= 100, "{calls} calls, {bytes} bytes");
    drop(v);
    let mut grid: *mut ri::ri_grid = ptr::null_mut();
    // SAFETY: no arguments.
    let config = unsafe { ri::ri_config_default() };
    // SAFETY: valid pointers to locals; freed below.
    let (calls, bytes, status) =
        allocations(|| unsafe { ri::ri_grid_new(10, 10, &config, 0.0, -1.0, &mut grid) });
    assert_eq!(status, ri::ri_status::Ok);
    assert!(
        calls == 1 && bytes > 1_600,
        "ri_grid_new: {calls} calls, {bytes} bytes"
    );
    // SAFETY: from ri_grid_new.
    unsafe { ri::ri_grid_free(grid) };
}

#[test]
fn ri_core_ingest_and_read_outs_allocate_nothing() {
    let xyz = cloud();
    let (x, y, z): (Vec<f32>, Vec<f32>, Vec<f32>) = (
        xyz.chunks(3).map(|p| p[0]).collect(),
        xyz.chunks(3).map(|p| p[1]).collect(),
        xyz.chunks(3).map(|p| p[2]).collect(),
    );
    let bytes: Vec<u8> = xyz.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let mut cells = vec![Welford::EMPTY; 100];
    let mut other_cells = vec![Welford::EMPTY; 100];
    let (mut ri, mut counts, mut kinds) = (vec![0.0_f32; 100], vec![0_u32; 100], vec![0_u8; 100]);
    let mut top = [RoughCell::default(); 5];
    let (calls, n, sink) = allocations(|| {
        let mut g =
            GridView::with_storage(&mut cells[..], 10, 10, Config::PAPER, [0.0, -1.0]).unwrap();
        g.set_pose(Pose::from_translation_rpy([0.1, 0.0, 0.3], 0.01, 0.02, 0.05).unwrap());
        let mut accepted = g.ingest_xyz(&xyz).unwrap().accepted;
        accepted += g.ingest_planar(&x, &y, &z).unwrap().accepted;
        accepted += g
            .ingest_strided(&bytes, &bytes[4..], &bytes[8..], x.len(), 12)
            .unwrap()
            .accepted;
        accepted += g
            .ingest_points(xyz.chunks(3).map(|p| [p[0], p[1], p[2]]))
            .accepted;
        let mut sink = accepted as f32;
        g.write_ri(&mut ri).unwrap();
        g.write_mean_m(&mut ri).unwrap();
        g.write_std_m(&mut ri).unwrap();
        g.write_counts(&mut counts).unwrap();
        g.write_states(&mut kinds).unwrap();
        sink += g.states().filter(|s| s.is_valid()).count() as f32;
        sink += g.cell(3, 4).and_then(|s| s.ri()).unwrap_or(0.0);
        sink += g.step_height_m(3, 4, 0.95).unwrap_or(0.0);
        sink += g.ri_upper_bound(3, 4, 0.95).unwrap_or(0.0);
        sink += g.roughest::<8>().len() as f32 + g.roughest_into(&mut top) as f32;
        sink += g.summary().max_ri.unwrap_or(0.0);
        let mut o =
            GridView::with_storage(&mut other_cells[..], 10, 10, Config::PAPER, [0.0, -1.0])
                .unwrap();
        o.ingest_xyz(&xyz).unwrap();
        sink += g.merge_from(&o).unwrap() as f32;
        g.scroll(2, -1);
        sink += g.follow(3.0, 0.5).0 as f32;
        g.clear();
        sink
    });
    assert!(sink > 10_000.0, "the calls did work ({sink})");
    assert_eq!(
        (calls, n),
        (0, 0),
        "ri-core allocated {n} bytes in {calls} calls"
    );
}

#[test]
fn c_abi_ingest_and_read_outs_allocate_nothing() {
    use ri::*;
    let xyz = cloud();
    let n = xyz.len() / 3;
    // SAFETY: plain C-ABI calls on live locals, as C would make them.
    unsafe {
        let size = ri_grid_storage_size(10, 10);
        let mut storage = vec![0_u128; size / 16 + 1];
        let mut storage2 = vec![0_u128; size / 16 + 1];
        // A grid past the cache (75 000 cells), whose update runs one block late
        // (the held block is on the stack).
        let big_size = ri_grid_storage_size(300, 250);
        let mut storage3 = vec![0_u128; big_size / 16 + 1];
        let config = ri_config_default();
        let (mut ri_out, mut counts, mut kinds) =
            (vec![0.0_f32; 100], vec![0_u32; 100], vec![0_u8; 100]);
        let mut top = [ri_rough_cell::default(); 4];
        let (calls, bytes, accepted) = allocations(|| {
            let (mut g, mut g2, mut g3) = (ptr::null_mut(), ptr::null_mut(), ptr::null_mut());
            let ok = |s: ri_status| assert_eq!(s, ri_status::Ok);
            ok(ri_grid_init(
                storage3.as_mut_ptr().cast(),
                big_size,
                300,
                250,
                &config,
                0.0,
                -1.0,
                &mut g3,
            ));
            ok(ri_grid_init(
                storage.as_mut_ptr().cast(),
                size,
                10,
                10,
                &config,
                0.0,
                -1.0,
                &mut g,
            ));
            ok(ri_grid_init(
                storage2.as_mut_ptr().cast(),
                size,
                10,
                10,
                &config,
                0.0,
                -1.0,
                &mut g2,
            ));
            ok(ri_grid_set_extrinsics_rpy(g, 0.0, 0.0, 0.3, 0.0, 0.02, 0.0));
            ok(ri_grid_set_pose_rpy(g, 0.1, 0.0, 0.0, 0.01, 0.0, 0.05));
            let m = [
                1.0_f32, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            ok(ri_grid_set_extrinsics_matrix(g2, m.as_ptr()));
            ok(ri_grid_set_pose_matrix_col_major(g2, m.as_ptr()));
            let mut stats = ri_ingest_stats::default();
            let p = xyz.as_ptr();
            ok(ri_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut stats));
            let accepted = stats.accepted;
            ok(ri_grid_ingest(g2, p, p.add(1), p.add(2), n, 12, &mut stats));
            let mut big = ri_ingest_stats::default();
            ok(ri_grid_ingest(g3, p, p.add(1), p.add(2), n, 12, &mut big));
            assert!(big.accepted >= accepted && big.accepted > 0);
            let mut needed = 0;
            ok(ri_grid_copy_ri(g, ri_out.as_mut_ptr(), 100, &mut needed));
            ok(ri_grid_copy_mean_m(
                g,
                ri_out.as_mut_ptr(),
                100,
                &mut needed,
            ));
            ok(ri_grid_copy_std_m(g, ri_out.as_mut_ptr(), 100, &mut needed));
            ok(ri_grid_copy_counts(
                g,
                counts.as_mut_ptr(),
                100,
                &mut needed,
            ));
            ok(ri_grid_copy_states(g, kinds.as_mut_ptr(), 100, &mut needed));
            let mut cell = core::mem::zeroed();
            ok(ri_grid_cell(g, 3, 4, &mut cell));
            let mut v = 0.0;
            let _ = ri_grid_step_height_m(g, 3, 4, 0.95, &mut v);
            let _ = ri_grid_ri_upper_bound(g, 3, 4, 0.95, &mut v);
            let mut summary = core::mem::zeroed();
            ok(ri_grid_summary(g, &mut summary));
            let mut geometry = core::mem::zeroed();
            ok(ri_grid_geometry(g, &mut geometry));
            let mut c = core::mem::zeroed();
            ok(ri_grid_get_config(g, &mut c));
            ok(ri_grid_set_config(g, &c));
            let mut written = 0;
            ok(ri_grid_roughest(
                g,
                top.as_mut_ptr(),
                top.len(),
                &mut written,
            ));
            let mut overflowed = 0;
            ok(ri_grid_merge(g, g2, &mut overflowed));
            ok(ri_grid_scroll(g, 1, 1));
            let (mut dc, mut dr) = (0, 0);
            ok(ri_grid_follow(g, 2.0, 0.0, &mut dc, &mut dr));
            ok(ri_grid_clear(g));
            let _ = ri_status_str(ri_status::CellSize as u32);
            let _ = ri_version();
            ok(ri_config_validate(&config));
            accepted
        });
        assert!(accepted > 5_000, "the calls did work ({accepted})");
        assert_eq!(
            (calls, bytes),
            (0, 0),
            "the C ABI allocated {bytes} bytes in {calls} calls"
        );
    }
}

/// The newer read-outs through ri-core: speed advice over a corridor (every
/// statistic), the corridor's counts and mask, a grid with confidence-based validity,
/// and the rolling-map (`Tracked`) grid: noise-corrected ingest in every form, frame
/// ends with forgetting, ages and the noise-corrected terrain σ and RI.
#[test]
fn ri_core_advice_rolling_and_noise_corrected_read_outs_allocate_nothing() {
    use ri_core::{
        AdviceConfig, Corridor, Forgetting, RangeNoise, Statistic, Tracked, UnknownPolicy,
    };
    let xyz = cloud();
    let bytes: Vec<u8> = xyz.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let n = xyz.len() / 3;
    let mut cells = vec![Welford::EMPTY; 100];
    let mut tracked_cells = vec![Tracked::EMPTY; 100];
    let (mut out_f, mut out_u, mut mask) = (vec![0.0_f32; 100], vec![0_u32; 100], vec![0_u8; 100]);
    let (calls, bytes_allocated, sink) = allocations(|| {
        let pose = Pose::from_translation_rpy([0.1, 0.0, 0.3], 0.01, 0.02, 0.05).unwrap();
        let mut g =
            GridView::with_storage(&mut cells[..], 10, 10, Config::PAPER, [0.0, -1.0]).unwrap();
        g.set_pose(pose);
        let mut sink = g.ingest_xyz(&xyz).unwrap().accepted as f32;
        let corridor = Corridor {
            start_m: 0.2,
            length_m: 1.6,
            width_m: 0.8,
            curvature_per_m: 0.3,
        };
        // With the fixed rule, then with confidence-based validity (resolved to a
        // count by set_config).
        for tolerance in [0.0, 0.3] {
            g.set_config(Config {
                validity_tolerance: tolerance,
                ..Config::PAPER
            })
            .unwrap();
            for statistic in [
                Statistic::MaxRi,
                Statistic::Percentile { p: 0.9 },
                Statistic::MaxRiUpperBound { confidence: 0.95 },
            ] {
                for unknown in [
                    UnknownPolicy::Stop,
                    UnknownPolicy::Cautious { speed_mps: 1.0 },
                ] {
                    let advice = AdviceConfig {
                        corridor,
                        statistic,
                        unknown,
                        ..AdviceConfig::PAPER_VEHICLE
                    };
                    let a = g.advise_speed(&pose, &advice).unwrap();
                    sink += a.speed_mps + a.counts.valid as f32;
                }
            }
            sink += g.corridor_counts(&pose, &corridor).unwrap().known_share();
            sink += g.write_corridor_mask(&pose, &corridor, &mut mask).unwrap() as f32;
            g.write_ri(&mut out_f).unwrap();
            sink += g.summary().valid as f32 + out_f.iter().filter(|v| !v.is_nan()).count() as f32;
        }
        let mut t =
            GridView::with_storage(&mut tracked_cells[..], 10, 10, Config::PAPER, [0.0, -1.0])
                .unwrap();
        t.set_pose(pose);
        let noise = RangeNoise::new(0.004, 1.0, 2.0).unwrap();
        sink += t.ingest_xyz_with_noise(&xyz, &noise).unwrap().accepted as f32;
        let forgetting = Forgetting {
            factor: 0.9,
            max_age_frames: 5,
        };
        sink += t.end_frame(&forgetting).unwrap().expired as f32;
        sink += t
            .ingest_strided_with_noise(&bytes, &bytes[4..], &bytes[8..], n, 12, &RangeNoise::SR4000)
            .unwrap()
            .accepted as f32;
        sink += t
            .ingest_points_with_noise(xyz.chunks(3).map(|p| [p[0], p[1], p[2]]), &noise)
            .accepted as f32;
        sink += t.ingest_xyz(&xyz).unwrap().accepted as f32;
        t.end_frame(&Forgetting::from_horizon(20, 0.1, 50).unwrap())
            .unwrap();
        sink += t.terrain_std_m(3, 4).unwrap_or(0.0) + t.age_frames(3, 4).unwrap_or(0) as f32;
        t.write_terrain_ri(&mut out_f).unwrap();
        t.write_terrain_std_m(&mut out_f).unwrap();
        t.write_age_frames(&mut out_u).unwrap();
        t.write_ri(&mut out_f).unwrap();
        sink += t.cell(3, 4).and_then(|s| s.ri()).unwrap_or(0.0);
        sink += t.summary().valid as f32;
        sink += t
            .advise_speed(&pose, &AdviceConfig::PAPER_VEHICLE)
            .map_or(0.0, |a| a.speed_mps);
        sink
    });
    assert!(sink > 50_000.0, "the calls did work ({sink})");
    assert_eq!(
        (calls, bytes_allocated),
        (0, 0),
        "ri-core allocated {bytes_allocated} bytes in {calls} calls"
    );
}

/// The newer read-outs through the C ABI: the speed table, advice and corridor mask on
/// `ri_grid` (every statistic, with and without confidence-based validity), and the
/// whole rolling-map `ri_tracked_grid` API (noise-corrected ingest, frame ends, cells,
/// RI, terrain RI and ages).
#[test]
fn c_abi_advice_and_rolling_map_allocate_nothing() {
    use ri::*;
    let xyz = cloud();
    let n = xyz.len() / 3;
    // SAFETY: plain C-ABI calls on live locals, as C would make them.
    unsafe {
        let size = ri_grid_storage_size(10, 10);
        let tracked_size = ri_tracked_grid_storage_size(10, 10);
        let mut storage = vec![0_u128; size / 16 + 1];
        let mut tracked_storage = vec![0_u128; tracked_size / 16 + 1];
        let (mut out_f, mut out_u, mut mask) =
            (vec![0.0_f32; 100], vec![0_u32; 100], vec![0_u8; 100]);
        let (calls, bytes, sink) = allocations(|| {
            let ok = |s: ri_status| assert_eq!(s, ri_status::Ok);
            let p = xyz.as_ptr();
            let mut stats = ri_ingest_stats::default();
            let mut needed = 0;
            let mut config = ri_config_default();
            let mut g = ptr::null_mut();
            ok(ri_grid_init(
                storage.as_mut_ptr().cast(),
                size,
                10,
                10,
                &config,
                0.0,
                -1.0,
                &mut g,
            ));
            ok(ri_grid_set_pose_rpy(g, 0.1, 0.0, 0.3, 0.01, 0.02, 0.05));
            ok(ri_grid_ingest(g, p, p.add(1), p.add(2), n, 12, &mut stats));
            let mut sink = stats.accepted as f32;
            let mut advice_config = ri_advice_config_default();
            ok(ri_advice_config_validate(&advice_config));
            let mut bad = 0;
            ok(ri_speed_table_validate(&advice_config.table, &mut bad));
            let mut speed = 0.0;
            ok(ri_speed_table_speed(&advice_config.table, 0.4, &mut speed));
            sink += speed;
            for tolerance in [0.0, 0.3] {
                config.validity_tolerance = tolerance;
                ok(ri_grid_set_config(g, &config));
                for statistic in [
                    ri_statistic::MaxRi,
                    ri_statistic::Percentile,
                    ri_statistic::MaxRiUpperBound,
                ] {
                    advice_config.statistic = statistic as u32;
                    let mut advice = core::mem::zeroed();
                    ok(ri_grid_advise_speed(g, &advice_config, &mut advice));
                    sink += advice.speed_mps + advice.valid as f32;
                }
                ok(ri_grid_corridor_mask(
                    g,
                    &advice_config.corridor,
                    mask.as_mut_ptr(),
                    100,
                    &mut needed,
                ));
                ok(ri_grid_copy_ri(g, out_f.as_mut_ptr(), 100, &mut needed));
                sink += out_f.iter().filter(|v| !v.is_nan()).count() as f32;
            }
            let mut t = ptr::null_mut();
            config.validity_tolerance = 0.0;
            ok(ri_tracked_grid_init(
                tracked_storage.as_mut_ptr().cast(),
                tracked_size,
                10,
                10,
                &config,
                0.0,
                -1.0,
                &mut t,
            ));
            let identity = [
                1.0_f32, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
            ];
            ok(ri_tracked_grid_set_extrinsics_matrix(t, identity.as_ptr()));
            ok(ri_tracked_grid_set_pose_matrix(t, identity.as_ptr()));
            let noise = ri_range_noise_sr4000();
            ok(ri_tracked_grid_ingest_with_noise(
                t,
                p,
                p.add(1),
                p.add(2),
                n,
                12,
                &noise,
                &mut stats,
            ));
            sink += stats.accepted as f32;
            let mut expired = 0;
            let forgetting = ri_forgetting {
                factor: 0.9,
                max_age_frames: 5,
            };
            ok(ri_tracked_grid_end_frame(t, &forgetting, &mut expired));
            ok(ri_tracked_grid_ingest(
                t,
                p,
                p.add(1),
                p.add(2),
                n,
                12,
                &mut stats,
            ));
            ok(ri_tracked_grid_end_frame(
                t,
                &ri_forgetting_none(),
                &mut expired,
            ));
            let mut cell = core::mem::zeroed();
            ok(ri_tracked_grid_cell(t, 3, 4, &mut cell));
            sink += cell.count as f32;
            ok(ri_tracked_grid_copy_ri(
                t,
                out_f.as_mut_ptr(),
                100,
                &mut needed,
            ));
            ok(ri_tracked_grid_copy_terrain_ri(
                t,
                out_f.as_mut_ptr(),
                100,
                &mut needed,
            ));
            sink += out_f.iter().filter(|v| !v.is_nan()).count() as f32;
            ok(ri_tracked_grid_copy_age_frames(
                t,
                out_u.as_mut_ptr(),
                100,
                &mut needed,
            ));
            let (mut dc, mut dr) = (0, 0);
            ok(ri_tracked_grid_follow(t, 1.0, 0.0, &mut dc, &mut dr));
            sink
        });
        assert!(sink > 10_000.0, "the calls did work ({sink})");
        assert_eq!(
            (calls, bytes),
            (0, 0),
            "the C ABI allocated {bytes} bytes in {calls} calls"
        );
    }
}
