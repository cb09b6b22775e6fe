//! The `Tracked` cell: bit identity with `Welford` without forgetting, forgetting
//! against an f64 weighted two-pass reference, the analytic bound for an object that
//! leaves a cell, staleness, merge, and parameter validation.

mod common;

use common::Rng;
use ri_core::{
    Accumulator, CellState, Config, Forgetting, Pose, RiGrid, TrackError, Tracked, Welford,
};

/// Points in scan order (like an SR4000 frame: runs of neighbours in one cell), a few
/// off the grid and a few non-finite, in a 3.2 × 2.4 m area.
fn scan_frame(rng: &mut Rng, frame: u32, xyz: &mut Vec<f32>) {
    xyz.clear();
    let x0 = 0.02 * frame as f64;
    for row in 0..48 {
        for col in 0..64 {
            let x = x0 - 0.3 + 0.06 * f64::from(col) + rng.uniform(0.0, 0.004);
            let y = -1.3 + 0.055 * f64::from(row);
            let z = 0.3 + 0.01 * rng.normal() + if col > 40 { 0.2 } else { 0.0 };
            let p = match (row * 64 + col) % 997 {
                0 => [f32::NAN, 0.0, 0.0],
                _ => [x as f32, y as f32, z as f32],
            };
            xyz.extend_from_slice(&p);
        }
    }
}

fn assert_bit_identical(w: &RiGrid<16, 12, Welford>, t: &RiGrid<16, 12, Tracked>) {
    for row in 0..12 {
        for col in 0..16 {
            let (a, b) = (
                w.accumulator(col, row).unwrap(),
                t.accumulator(col, row).unwrap(),
            );
            assert_eq!(a, b.live(), "cell ({col}, {row})");
            assert_eq!(a.count(), Accumulator::count(b));
            assert_eq!(a.mean().map(f32::to_bits), b.mean().map(f32::to_bits));
            assert_eq!(a.std().map(f32::to_bits), b.std().map(f32::to_bits));
            let (sa, sb) = (w.cell(col, row).unwrap(), t.cell(col, row).unwrap());
            assert_eq!(format!("{sa:?}"), format!("{sb:?}"));
        }
    }
    let (mut ra, mut rb) = ([0.0_f32; 192], [0.0_f32; 192]);
    w.write_ri(&mut ra).unwrap();
    t.write_ri(&mut rb).unwrap();
    assert!(ra.iter().zip(&rb).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn without_forgetting_a_tracked_grid_is_a_welford_grid_bit_for_bit() {
    let origin = [-0.4, -1.2];
    let mut w: RiGrid<16, 12, Welford> = RiGrid::new(Config::PAPER, origin).unwrap();
    let mut t: RiGrid<16, 12, Tracked> = RiGrid::new(Config::PAPER, origin).unwrap();
    let pose = Pose::from_translation_rpy([0.05, 0.02, -0.1], 0.01, -0.02, 0.03).unwrap();
    w.set_pose(pose);
    t.set_pose(pose);
    let mut rng = Rng::new(11);
    let mut xyz = Vec::new();
    // Factor 1 with a staleness limit that never triggers, and the NONE preset.
    let keep_all = Forgetting {
        factor: 1.0,
        max_age_frames: 1_000,
    };
    for frame in 0..30 {
        scan_frame(&mut rng, frame, &mut xyz);
        let (planar, rest) = xyz.split_at(xyz.len() / 3 / 2 * 3);
        let (a, b) = (w.ingest_xyz(planar).unwrap(), t.ingest_xyz(planar).unwrap());
        assert_eq!(a, b);
        // The same points as planar x, y, z and one point at a time.
        let pts: Vec<[f32; 3]> = rest.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
        let (half1, half2) = pts.split_at(pts.len() / 2);
        let xs: Vec<f32> = half1.iter().map(|p| p[0]).collect();
        let ys: Vec<f32> = half1.iter().map(|p| p[1]).collect();
        let zs: Vec<f32> = half1.iter().map(|p| p[2]).collect();
        assert_eq!(
            w.ingest_planar(&xs, &ys, &zs).unwrap(),
            t.ingest_planar(&xs, &ys, &zs).unwrap()
        );
        for p in half2.iter().take(50) {
            assert_eq!(w.ingest_points([*p]), t.ingest_points([*p]));
        }
        assert_eq!(
            w.ingest_points(half2.iter().skip(50).copied()),
            t.ingest_points(half2.iter().skip(50).copied())
        );
        let forgetting = if frame % 2 == 0 {
            Forgetting::NONE
        } else {
            keep_all
        };
        assert_eq!(t.end_frame(&forgetting).unwrap().expired, 0);
        if frame % 7 == 6 {
            assert_eq!(
                w.follow(0.02 * frame as f32 + 1.0, 0.1),
                t.follow(0.02 * frame as f32 + 1.0, 0.1)
            );
        }
        assert_bit_identical(&w, &t);
    }
    // Merging two grids: Welford's own merge on the live part.
    let (w2, t2) = (w.clone(), t.clone());
    w.merge_from(&w2).unwrap();
    t.merge_from(&t2).unwrap();
    assert_bit_identical(&w, &t);
    // And the test can fail: one forgetting step changes the bits.
    let mut forgot = t.clone();
    forgot
        .end_frame(&Forgetting {
            factor: 0.9,
            max_age_frames: u32::MAX,
        })
        .unwrap();
    let differs = (0..12).any(|row| {
        (0..16).any(|col| {
            w.accumulator(col, row).unwrap().std().map(f32::to_bits)
                != forgot
                    .accumulator(col, row)
                    .unwrap()
                    .std()
                    .map(f32::to_bits)
        })
    });
    assert!(differs);
}

/// f64 weighted two-pass: mean and Σ w (e − mean)² / (Σ w − 1) for (elevation, weight).
fn weighted_two_pass(points: &[(f64, f64)]) -> (f64, f64, f64) {
    let w: f64 = points.iter().map(|p| p.1).sum();
    let mean = points.iter().map(|p| p.0 * p.1).sum::<f64>() / w;
    let ss: f64 = points.iter().map(|p| p.1 * (p.0 - mean).powi(2)).sum();
    (w, mean, (ss / (w - 1.0)).sqrt())
}

#[test]
fn forgetting_equals_a_weighted_two_pass() {
    let forgetting = Forgetting {
        factor: 0.9,
        max_age_frames: u32::MAX,
    };
    let mut cell = Tracked::EMPTY;
    let mut rng = Rng::new(5);
    // (elevation, frame) of every point, far from the origin to exercise the shifts.
    let mut seen: Vec<(f64, u32)> = Vec::new();
    for frame in 0..120_u32 {
        // The level drifts (changing ground), the number of points varies, some
        // frames see nothing.
        let n = if frame % 13 == 5 { 0 } else { 5 + frame % 17 };
        for _ in 0..n {
            let e = (812.0 + 0.002 * f64::from(frame) + 0.02 * rng.normal()) as f32;
            assert!(cell.push(e));
            seen.push((f64::from(e), frame));
        }
        let weighted: Vec<(f64, f64)> = seen
            .iter()
            .map(|&(e, f)| (e, 0.9_f64.powi((frame - f) as i32)))
            .collect();
        // Before the frame ends: the frame's points have weight 1.
        let (w, mean, std) = weighted_two_pass(&weighted);
        assert!(
            (f64::from(cell.effective_count()) - w).abs() < 1e-4 * w,
            "{frame}"
        );
        assert!(
            (f64::from(cell.mean().unwrap()) - mean).abs() < 2e-4,
            "{frame}"
        );
        let got = f64::from(cell.std().unwrap());
        assert!(
            (got - std).abs() < 1e-3 * std,
            "frame {frame}: {got} vs {std}"
        );
        cell.end_frame(&forgetting).unwrap();
    }
}

/// The ground, then an object that leaves it: `k` points per frame.
struct Scene {
    k: usize,
    ground_sigma_m: f64,
    object_height_m: f64,
    object_frames: u32,
}

#[test]
fn an_object_that_leaves_stops_dominating_within_the_analytic_bound() {
    // A 0.3 m box stands in a cell for 200 frames, then is gone; 50 points per frame
    // with 5 mm of spread on either surface.
    let scene = Scene {
        k: 50,
        ground_sigma_m: 0.005,
        object_height_m: 0.3,
        object_frames: 200,
    };
    // Configured: points 20 frames old keep 5 % of their weight.
    let forgetting = Forgetting::from_horizon(20, 0.05, u32::MAX).unwrap();
    let lambda = f64::from(forgetting.factor);
    assert!((lambda.powi(20) - 0.05).abs() < 1e-6);
    // Bound. After m frames without the object its points hold a share
    // ρ = λ^m (1 − λ^F) / (1 − λ^(m+F)) ≤ λ^m of the weight, and the cell's variance is
    // ρ σ_o² + (1 − ρ) σ_g² + ρ (1 − ρ) d². The object no longer dominates once its
    // excess is at most the ground's own variance, RI ≤ √2 · RI_ground; with σ_o = σ_g
    // that holds when ρ (1 − ρ) d² ≤ σ_g², so surely once λ^m ≤ σ_g² / d²:
    // m* = ceil(ln(σ_g² / d²) / ln λ) = ceil(20 · ln(σ_g²/d²) / ln 0.05).
    let share = (scene.ground_sigma_m / scene.object_height_m).powi(2);
    let bound = forgetting.frames_until(share).unwrap();
    assert_eq!(bound, (20.0 * share.ln() / 0.05_f64.ln()).ceil() as u32);
    assert_eq!(bound, 55);

    let run = |forgetting: &Forgetting| -> Vec<(f64, f64)> {
        // Per frame after the object left: (cell σ, reference σ of the ground points
        // alone with the same weights).
        let mut rng = Rng::new(77);
        let mut cell = Tracked::EMPTY;
        let mut ground: Vec<(f64, u32)> = Vec::new();
        let mut out = Vec::new();
        for frame in 0..scene.object_frames + 120 {
            let object = frame < scene.object_frames;
            for _ in 0..scene.k {
                let base = if object { scene.object_height_m } else { 0.0 };
                let e = (base + scene.ground_sigma_m * rng.normal()) as f32;
                assert!(cell.push(e));
                if !object {
                    ground.push((f64::from(e), frame));
                }
            }
            cell.end_frame(forgetting).unwrap();
            if !object {
                let l = f64::from(forgetting.factor);
                let w: Vec<(f64, f64)> = ground
                    .iter()
                    .map(|&(e, f)| (e, l.powi((frame - f) as i32)))
                    .collect();
                out.push((f64::from(cell.std().unwrap()), weighted_two_pass(&w).2));
            }
        }
        out
    };
    let with = run(&forgetting);
    // m frames after the object left is index m − 1.
    for (m, &(s, g)) in with.iter().enumerate().map(|(i, v)| (i + 1, v)) {
        if m >= bound as usize {
            assert!(s <= 2f64.sqrt() * g, "frame {m} after: σ {s} vs ground {g}");
        }
    }
    // Not trivially: halfway to the bound the object still dominates.
    let (s, g) = with[bound as usize / 2 - 1];
    assert!(s > 3.0 * g, "{s} vs {g}");
    // The first frame it stops dominating is close to the bound (it is a bound on the
    // worst case ρ(1 − ρ) ≤ ρ, not a loose one).
    let first = with
        .iter()
        .position(|&(s, g)| s <= 2f64.sqrt() * g)
        .unwrap()
        + 1;
    eprintln!("object gone: RI within sqrt(2) of the ground after {first} frames (bound {bound})");
    assert!(
        first <= bound as usize && first + 10 >= bound as usize,
        "{first}"
    );
    // Without forgetting the object dominates long after.
    let without = run(&Forgetting::NONE);
    let (s, g) = without[bound as usize * 2];
    assert!(
        s > 10.0 * scene.ground_sigma_m && g < 2.0 * scene.ground_sigma_m,
        "{s} {g}"
    );
}

#[test]
fn stale_cells_read_as_unknown_after_max_age() {
    let forgetting = Forgetting {
        factor: 1.0,
        max_age_frames: 5,
    };
    let mut grid: RiGrid<2, 1, Tracked> = RiGrid::new(Config::PAPER, [0.0, 0.0]).unwrap();
    let seen: Vec<f32> = (0..40)
        .flat_map(|i| [0.1, 0.1, 0.01 * (i % 3) as f32])
        .collect();
    let other: Vec<f32> = (0..40)
        .flat_map(|i| [0.3, 0.1, 0.01 * (i % 3) as f32])
        .collect();
    assert_eq!(grid.age_frames(0, 0), None);
    // Frame 0 sees both cells.
    grid.ingest_xyz(&seen).unwrap();
    grid.ingest_xyz(&other).unwrap();
    assert_eq!(
        (grid.age_frames(0, 0), grid.age_frames(1, 0)),
        (Some(0), Some(0))
    );
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
    assert_eq!(grid.age_frames(0, 0), Some(0));
    // Frames 1..=5 see only cell (1, 0): cell (0, 0) has missed 1..=5 frames, still known.
    for missed in 1..=5 {
        grid.ingest_xyz(&other).unwrap();
        assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
        assert_eq!(grid.age_frames(0, 0), Some(missed));
        assert!(grid.cell(0, 0).unwrap().is_valid());
        assert_eq!(grid.age_frames(1, 0), Some(0));
    }
    // A sixth missed frame is more than max_age_frames: unknown, age kept.
    grid.ingest_xyz(&other).unwrap();
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 1);
    assert_eq!(grid.age_frames(0, 0), Some(6));
    assert_eq!(grid.cell(0, 0), Some(CellState::Empty));
    assert!(grid.cell(1, 0).unwrap().is_valid());
    let mut ages = [0_u32; 2];
    grid.write_age_frames(&mut ages).unwrap();
    assert_eq!(ages, [6, 0]);
    // Already empty: not expired again; the other cell is one frame old.
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
    assert_eq!(
        (grid.age_frames(0, 0), grid.age_frames(1, 0)),
        (Some(7), Some(1))
    );
    // Seen again: fresh, and only the new points count.
    grid.ingest_xyz(&seen).unwrap();
    assert_eq!(grid.age_frames(0, 0), Some(0));
    assert_eq!(grid.cell(0, 0).unwrap().count(), 40);
    // A scroll brings in never-seen cells.
    assert!(grid.scroll(1, 0));
    assert_eq!(grid.age_frames(1, 0), None);
}

#[test]
fn a_cell_whose_weight_runs_out_in_the_frame_it_expires_counts_as_expired() {
    // 40 points at factor 0.01 weigh 0.4 after their frame and 0.004 after the
    // next: above the least weight kept (1e-3) both times, so the cell still holds
    // points when the third frame ends. Then its weight drops below that least
    // weight in the same frame as its age passes `max_age_frames` (1): it held
    // points when the frame ended and was emptied for its age, so it expired (a
    // fuzzer found the count leaving out such a cell).
    let forgetting = Forgetting {
        factor: 0.01,
        max_age_frames: 1,
    };
    let mut grid: RiGrid<2, 1, Tracked> = RiGrid::new(Config::PAPER, [0.0, 0.0]).unwrap();
    let seen: Vec<f32> = (0..40)
        .flat_map(|i| [0.1, 0.1, 0.01 * (i % 3) as f32])
        .collect();
    grid.ingest_xyz(&seen).unwrap();
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
    let held = grid.accumulator(0, 0).unwrap().effective_count();
    assert!(held > 0.0 && held < 0.01, "{held}");
    assert_eq!(grid.age_frames(0, 0), Some(1));
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 1);
    assert_eq!(grid.age_frames(0, 0), Some(2));
    assert_eq!(grid.cell(0, 0), Some(CellState::Empty));
    // Empty now: not again.
    assert_eq!(grid.end_frame(&forgetting).unwrap().expired, 0);
}

#[test]
fn forgetting_without_new_points_makes_a_cell_unknown() {
    let forgetting = Forgetting {
        factor: 0.5,
        max_age_frames: u32::MAX,
    };
    let mut cell = Tracked::EMPTY;
    for i in 0..64 {
        cell.push(0.01 * (i % 4) as f32);
    }
    cell.end_frame(&forgetting).unwrap();
    // 64 → 32 → 16 effective points: below min_points.
    assert_eq!(Accumulator::count(&cell), 32);
    assert!(CellState::from_accumulator(&cell, &Config::PAPER).is_valid());
    cell.end_frame(&forgetting).unwrap();
    assert_eq!(
        CellState::from_accumulator(&cell, &Config::PAPER),
        CellState::TooFew { n: 16 }
    );
    for _ in 0..20 {
        cell.end_frame(&forgetting).unwrap();
    }
    assert_eq!(
        CellState::from_accumulator(&cell, &Config::PAPER),
        CellState::Empty
    );
}

#[test]
fn merging_forgetting_grids_equals_one_grid() {
    // Two vehicles (or threads) see disjoint halves of each frame; their maps merged
    // equal one map of everything, and both equal the weighted reference.
    let forgetting = Forgetting {
        factor: 0.8,
        max_age_frames: u32::MAX,
    };
    let (mut a, mut b, mut all) = (Tracked::EMPTY, Tracked::EMPTY, Tracked::EMPTY);
    let mut rng = Rng::new(9);
    let mut seen = Vec::new();
    for frame in 0..40_u32 {
        for i in 0..30 {
            let e = (0.05 * f64::from(frame % 5) + 0.01 * rng.normal()) as f32;
            if i % 3 == 0 {
                a.push(e)
            } else {
                b.push(e)
            };
            all.push(e);
            seen.push((f64::from(e), frame));
        }
        for c in [&mut a, &mut b, &mut all] {
            c.end_frame(&forgetting).unwrap();
        }
    }
    assert!(a.merge(&b));
    let weighted: Vec<(f64, f64)> = seen
        .iter()
        .map(|&(e, f)| (e, 0.8_f64.powi((40 - f) as i32)))
        .collect();
    let (w, mean, std) = weighted_two_pass(&weighted);
    for c in [&a, &all] {
        assert!((f64::from(c.effective_count()) - w).abs() < 1e-4 * w);
        assert!((f64::from(c.mean().unwrap()) - mean).abs() < 1e-5);
        assert!((f64::from(c.std().unwrap()) - std).abs() < 1e-4 * std);
    }
}

#[test]
fn bad_settings_are_refused_naming_the_field() {
    for factor in [0.0, -0.1, 1.000_001, f32::NAN, f32::INFINITY] {
        let f = Forgetting {
            factor,
            max_age_frames: 3,
        };
        assert_eq!(f.validate(), Err(TrackError::ForgetFactor));
        let mut grid: RiGrid<2, 2, Tracked> = RiGrid::new(Config::PAPER, [0.0, 0.0]).unwrap();
        grid.ingest_points([[0.1, 0.1, 0.0]]);
        let before = grid.clone();
        assert_eq!(grid.end_frame(&f), Err(TrackError::ForgetFactor));
        assert_eq!(grid.accumulator(0, 0), before.accumulator(0, 0));
    }
    assert!(TrackError::ForgetFactor.to_string().contains("factor"));
    assert_eq!(
        Forgetting::from_horizon(0, 0.05, 1),
        Err(TrackError::HorizonFrames)
    );
    for r in [0.0, 1.0, f32::NAN, -1.0] {
        assert_eq!(
            Forgetting::from_horizon(10, r, 1),
            Err(TrackError::Residual)
        );
    }
    assert!(TrackError::Residual.to_string().contains("residual"));
    assert_eq!(Forgetting::NONE.frames_until(0.5), None);
}

#[test]
fn bit_identical_on_a_grid_larger_than_the_cache_too() {
    // Above 65 536 cells `Welford`'s block update takes another path (it touches the
    // block's cells first); a Tracked grid must still give the same bits.
    let (cols, rows) = (300_u32, 250_u32);
    let origin = [-10.0, -25.0];
    let mut w_cells = vec![Welford::EMPTY; (cols * rows) as usize];
    let mut t_cells = vec![Tracked::EMPTY; (cols * rows) as usize];
    let mut w =
        ri_core::GridView::with_storage(&mut w_cells[..], cols, rows, Config::PAPER, origin)
            .unwrap();
    let mut t =
        ri_core::GridView::with_storage(&mut t_cells[..], cols, rows, Config::PAPER, origin)
            .unwrap();
    let mut rng = Rng::new(21);
    let mut xyz = Vec::new();
    for frame in 0..4 {
        scan_frame(&mut rng, frame, &mut xyz);
        // Scattered points too (no runs), over the whole grid.
        for _ in 0..5_000 {
            xyz.extend_from_slice(&[
                rng.uniform(-10.0, 50.0) as f32,
                rng.uniform(-25.0, 25.0) as f32,
                rng.uniform(-0.1, 0.1) as f32,
            ]);
        }
        assert_eq!(w.ingest_xyz(&xyz).unwrap(), t.ingest_xyz(&xyz).unwrap());
        t.end_frame(&Forgetting::NONE).unwrap();
    }
    let (mut a, mut b) = (
        vec![0.0_f32; (cols * rows) as usize],
        vec![0.0_f32; (cols * rows) as usize],
    );
    w.write_ri(&mut a).unwrap();
    t.write_ri(&mut b).unwrap();
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.iter().filter(|v| !v.is_nan()).count() > 20);
    for row in 0..rows {
        for col in 0..cols {
            assert_eq!(
                w.accumulator(col, row),
                t.accumulator(col, row).map(|c| c.live())
            );
        }
    }
}
