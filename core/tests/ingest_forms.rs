//! The ingest forms agree, and a rolling map equals a map rebuilt from scratch.

mod common;

use common::Rng;
use ri_core::{Config, GridView, Pose, RiGrid, Welford};

fn cloud(seed: u64, n: usize) -> Vec<[f32; 3]> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            [
                rng.uniform(-0.5, 2.5) as f32,
                rng.uniform(-1.2, 1.2) as f32,
                (0.02 * rng.normal()) as f32,
            ]
        })
        .collect()
}

type G = RiGrid<10, 10>;

fn grid() -> G {
    let mut g = G::new(Config::PAPER, [0.0, -1.0]).unwrap();
    g.set_pose(Pose::from_translation_rpy([0.1, 0.0, 0.3], 0.01, 0.02, 0.05).unwrap());
    g
}

#[test]
fn interleaved_planar_and_strided_forms_agree() {
    let pts = cloud(1, 5_000);
    let mut reference = grid();
    let want_stats = reference.ingest_points(pts.iter().copied());
    let want: Vec<_> = reference.states().collect();
    assert!(want_stats.accepted > 2_000 && want_stats.out_of_grid > 1_000);

    let xyz: Vec<f32> = pts.iter().flatten().copied().collect();
    let mut g = grid();
    assert_eq!(g.ingest_xyz(&xyz).unwrap(), want_stats);
    assert_eq!(g.states().collect::<Vec<_>>(), want);

    let (x, y, z): (Vec<f32>, Vec<f32>, Vec<f32>) = (
        pts.iter().map(|p| p[0]).collect(),
        pts.iter().map(|p| p[1]).collect(),
        pts.iter().map(|p| p[2]).collect(),
    );
    let mut g = grid();
    assert_eq!(g.ingest_planar(&x, &y, &z).unwrap(), want_stats);
    assert_eq!(g.states().collect::<Vec<_>>(), want);

    let bytes = |v: &[f32]| v.iter().flat_map(|f| f.to_ne_bytes()).collect::<Vec<u8>>();
    // Planar, stride 4.
    let mut g = grid();
    let (bx, by, bz) = (bytes(&x), bytes(&y), bytes(&z));
    assert_eq!(
        g.ingest_strided(&bx, &by, &bz, pts.len(), 4).unwrap(),
        want_stats
    );
    assert_eq!(g.states().collect::<Vec<_>>(), want);
    // Interleaved xyz, stride 12: the three views start 0, 4 and 8 bytes in.
    let b = bytes(&xyz);
    let mut g = grid();
    assert_eq!(
        g.ingest_strided(&b, &b[4..], &b[8..], pts.len(), 12)
            .unwrap(),
        want_stats
    );
    assert_eq!(g.states().collect::<Vec<_>>(), want);
    // PCL PointXYZ, stride 16 (x, y, z, padding).
    let pcl: Vec<f32> = pts.iter().flat_map(|p| [p[0], p[1], p[2], 1.0]).collect();
    let b = bytes(&pcl);
    let mut g = grid();
    assert_eq!(
        g.ingest_strided(&b, &b[4..], &b[8..], pts.len(), 16)
            .unwrap(),
        want_stats
    );
    assert_eq!(g.states().collect::<Vec<_>>(), want);
}

#[test]
fn owned_and_view_grids_are_the_same_grid() {
    let pts = cloud(2, 3_000);
    let mut owned = grid();
    owned.ingest_points(pts.iter().copied());
    let mut cells = vec![Welford::EMPTY; 100];
    let mut view =
        GridView::with_storage(&mut cells[..], 10, 10, Config::PAPER, [0.0, -1.0]).unwrap();
    view.set_pose(*owned.pose());
    view.ingest_points(pts.iter().copied());
    assert!(owned.states().eq(view.states()));
    let (mut a, mut b) = ([0.0_f32; 100], [0.0_f32; 100]);
    owned.write_std_m(&mut a).unwrap();
    view.write_std_m(&mut b).unwrap();
    assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
}

#[test]
fn merging_tiles_equals_one_grid() {
    let pts = cloud(3, 4_000);
    let mut whole = grid();
    whole.ingest_points(pts.iter().copied());
    let (mut a, mut b) = (grid(), grid());
    a.ingest_points(pts[..1_500].iter().copied());
    b.ingest_points(pts[1_500..].iter().copied());
    assert_eq!(a.merge_from(&b), Ok(0));
    for (x, y) in whole.states().zip(a.states()) {
        assert_eq!(x.count(), y.count());
        if let (Some(rx), Some(ry)) = (x.ri(), y.ri()) {
            assert!((rx - ry).abs() <= 1e-4 * rx.max(1e-3), "{rx} vs {ry}");
        }
    }
    let other = RiGrid::<10, 10>::new(Config::PAPER, [0.2, -1.0]).unwrap();
    assert!(a.merge_from(&other).is_err(), "different geometry");
}

#[test]
fn rolling_map_keeps_exactly_the_points_seen_since_each_cell_came_into_view() {
    // A world-fixed 10 × 10 map of 0.2 m cells follows a vehicle driving a curve. The
    // reference knows nothing of ring buffers: it tracks world cell indices, and a
    // cell must hold the points of its footprint that arrived after the last step at
    // which it was out of view.
    let mut rolling = G::new(Config::PAPER, [-1.0, -1.0]).unwrap();
    let cell_m = 0.2_f32;
    let origin0 = rolling.geometry().origin_m();
    // (step, world col, world row) of every accepted point, and per step the grid's
    // origin in world cells.
    let mut arrivals: Vec<(usize, i64, i64)> = Vec::new();
    let mut origins: Vec<(i64, i64)> = Vec::new();
    let mut rng = Rng::new(4);
    let mut scrolled = 0;
    for step in 0..40 {
        let t = step as f32 * 0.1;
        let (vx, vy) = (t * 1.5, 0.3 * t * t);
        let (dc, dr) = rolling.follow(vx, vy);
        scrolled += dc.abs() + dr.abs();
        let g = *rolling.geometry();
        let o = (
            ((g.origin_m()[0] - origin0[0]) / cell_m).round() as i64,
            ((g.origin_m()[1] - origin0[1]) / cell_m).round() as i64,
        );
        origins.push(o);
        for _ in 0..300 {
            let p = [
                vx + rng.uniform(-1.0, 1.0) as f32,
                vy + rng.uniform(-1.0, 1.0) as f32,
                (0.01 * rng.normal()) as f32,
            ];
            if rolling.ingest_points([p]).accepted == 1 {
                let (c, r) = g.cell_of(p[0], p[1]).unwrap();
                arrivals.push((step, o.0 + c as i64, o.1 + r as i64));
            }
        }
        let in_view = |s: usize, wc: i64, wr: i64| {
            let (ox, oy) = origins[s];
            (ox..ox + 10).contains(&wc) && (oy..oy + 10).contains(&wr)
        };
        for row in 0..10u32 {
            for col in 0..10u32 {
                let (wc, wr) = (o.0 + col as i64, o.1 + row as i64);
                let since = (0..=step)
                    .rev()
                    .find(|&s| !in_view(s, wc, wr))
                    .map_or(0, |s| s + 1);
                let want = arrivals
                    .iter()
                    .filter(|&&(s, c, r)| s >= since && (c, r) == (wc, wr))
                    .count() as u32;
                assert_eq!(
                    rolling.cell(col, row).unwrap().count(),
                    want,
                    "step {step} cell ({col}, {row})"
                );
            }
        }
    }
    assert!(scrolled > 20, "the test must actually scroll");
    // The vehicle ends near the map centre.
    let centre = rolling.geometry().cell_center_m(5, 5).unwrap();
    let (vx, vy) = (3.9 * 1.5, 0.3 * 3.9 * 3.9);
    assert!((centre[0] - vx).abs() <= 0.2 && (centre[1] - vy).abs() <= 0.2);
}

#[test]
fn scrolled_cells_hold_exactly_the_points_of_their_footprint() {
    // Independent of the ring buffer: after a scroll, every cell that stayed in view
    // must hold exactly the points whose map position falls in its footprint.
    let mut g = G::new(Config::PAPER, [0.0, 0.0]).unwrap();
    let pts = cloud(5, 6_000)
        .into_iter()
        .map(|p| [p[0] * 0.8 + 0.1, p[1] * 0.8 + 1.0, p[2]])
        .collect::<Vec<_>>();
    g.ingest_points(pts.iter().copied());
    for (dc, dr) in [(3, 0), (0, -2), (-4, 5), (1, 1), (12, 0)] {
        let old = *g.geometry();
        assert!(g.scroll(dc, dr));
        let new = *g.geometry();
        for row in 0..10u32 {
            for col in 0..10u32 {
                let (oc, or) = (col as i64 + dc as i64, row as i64 + dr as i64);
                let stayed = (0..10).contains(&oc) && (0..10).contains(&or);
                let count = g.cell(col, row).unwrap().count();
                if !stayed {
                    assert_eq!(count, 0, "new cell ({col}, {row}) must start empty");
                    continue;
                }
                // Points whose map (x, y) fall in this cell's footprint (the grid has
                // identity pose, so sensor = map).
                let want = pts
                    .iter()
                    .filter(|p| new.cell_of(p[0], p[1]) == Some((col, row)))
                    .filter(|p| old.cell_of(p[0], p[1]).is_some())
                    .count() as u32;
                assert_eq!(count, want, "cell ({col}, {row}) after scroll ({dc}, {dr})");
            }
        }
        // Refill so later scrolls have data everywhere.
        g.clear();
        g.ingest_points(pts.iter().copied());
    }
}

#[test]
fn roughest_cells_come_out_sorted_like_a_full_sort() {
    let pts = cloud(6, 20_000);
    let mut g = grid();
    // Roughness that varies by cell: scale z by the cell's x.
    g.ingest_points(
        pts.iter()
            .map(|p| [p[0], p[1], p[2] * (1.0 + 3.0 * p[0].abs() + p[1])]),
    );
    let mut all: Vec<(f32, usize, u32, u32)> = Vec::new();
    for row in 0..10 {
        for col in 0..10 {
            if let Some(ri) = g.cell(col, row).and_then(|s| s.ri()) {
                all.push((ri, (row * 10 + col) as usize, col, row));
            }
        }
    }
    // Independent reference: a full stable sort, roughest first, ties by index.
    all.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    assert!(all.len() > 20);
    for k in [0usize, 1, 5, 20, all.len(), all.len() + 7] {
        let mut out = vec![ri_core::RoughCell::default(); k];
        let written = g.roughest_into(&mut out);
        assert_eq!(written, k.min(all.len()));
        for (got, want) in out.iter().zip(&all).take(written) {
            assert_eq!((got.ri, got.col, got.row), (want.0, want.2, want.3));
        }
    }
    let top = g.roughest::<3>();
    assert_eq!(top.len(), 3);
    assert_eq!((top[0].col, top[0].row), (all[0].2, all[0].3));
}
