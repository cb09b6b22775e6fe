//! The block ingest decides each point's cell with a reciprocal and an exact
//! correction; these tests hold it to the division it replaced (`GridGeometry::cell_of`
//! on the point transformed by glam's `Affine3A`), point by point, with a third of the
//! points on cell edges or a few ulps from them. They also hold the run accumulation
//! (consecutive points in one cell) to an f64 two-pass reference.

mod common;

use common::{two_pass, Rng};
use proptest::prelude::*;
use ri_core::glam::Vec3A;
use ri_core::{CellState, Config, GridView, Pose, Welford};

/// `f32` neighbours of `v`, `steps` ulps away (either sign).
fn ulps(v: f32, steps: i32) -> f32 {
    let mut v = v;
    for _ in 0..steps.unsigned_abs() {
        v = if (steps > 0) == (v >= 0.0) {
            f32::from_bits(v.to_bits() + 1)
        } else if v == 0.0 {
            -f32::from_bits(1) * steps.signum() as f32
        } else {
            f32::from_bits(v.to_bits() - 1)
        };
    }
    v
}

/// Map-frame x (or y) coordinates on and around the edges of a grid axis: the edge
/// `origin + k·s` as f32 arithmetic gives it, and up to 3 ulps either side; or a
/// uniform position over the axis and a margin beyond both ends.
fn coordinate(rng: &mut Rng, origin: f32, cell: f32, cells: u32) -> f32 {
    let k = (rng.next_u64() % u64::from(cells + 3)) as f32 - 1.0;
    match rng.next_u64() % 3 {
        0 => ulps(origin + k * cell, (rng.next_u64() % 7) as i32 - 3),
        1 => origin + (k + 0.5) * cell,
        _ => {
            let span = cells as f32 * cell;
            origin + (rng.uniform(-0.05, 1.05) as f32) * span
        }
    }
}

struct Case {
    cols: u32,
    rows: u32,
    cell_m: f32,
    origin_m: [f32; 2],
    pose: Pose,
    scroll: (i32, i32),
}

fn cases() -> Vec<Case> {
    let yawed = Pose::from_translation_rpy([0.37, -1.1, 0.25], 0.0, 0.0, 0.52).unwrap();
    let moved = Pose::from_translation_rpy([3.3, 2.9, -0.5], 0.0, 0.0, 0.0).unwrap();
    let mut out = Vec::new();
    for (cell_m, cols, rows) in [
        (0.2, 50, 50),
        (0.1, 1000, 1000),
        (0.05, 37, 23),
        (0.3, 20, 31),
        (0.7, 9, 13),
        (0.15, 64, 16),
        (1.0 / 3.0, 30, 30),
        (0.03, 300, 200),
        // With these the product falls *below* a whole number that the division
        // reaches (the reciprocal rounds down): only the tolerance catches them.
        (0.11, 40, 25),
        (0.21, 33, 47),
        (0.07, 100, 60),
    ] {
        for (origin_m, pose, scroll) in [
            ([0.0, -(rows as f32) * cell_m / 2.0], Pose::IDENTITY, (0, 0)),
            ([-7.3, 12.1], moved, (3, -2)),
            ([1234.5, -987.6], yawed, (-5, 7)),
        ] {
            out.push(Case {
                cols,
                rows,
                cell_m,
                origin_m,
                pose,
                scroll,
            });
        }
    }
    out
}

/// A sensor-frame point and the cell the division puts it in.
type PointAndCell = ([f32; 3], Option<(u32, u32)>);

/// Sensor-frame points whose map-frame x, y are [`coordinate`]s, and the cell the
/// division puts each in (`None`: outside).
fn points_and_reference(
    case: &Case,
    g: &ri_core::GridGeometry,
    n: usize,
    seed: u64,
) -> Vec<PointAndCell> {
    let mut rng = Rng::new(seed);
    let affine = *case.pose.affine();
    let inverse = affine.inverse();
    (0..n)
        .map(|_| {
            let map_x = coordinate(&mut rng, g.origin_m()[0], g.cell_size_m(), g.cols());
            let map_y = coordinate(&mut rng, g.origin_m()[1], g.cell_size_m(), g.rows());
            let sensor = inverse.transform_point3a(Vec3A::new(map_x, map_y, 0.1));
            // The reference: glam's transform, then the division.
            let map = affine.transform_point3a(sensor);
            (sensor.to_array(), g.cell_of(map.x, map.y))
        })
        .collect()
}

fn grid_for<'a>(case: &Case, cells: &'a mut [Welford]) -> GridView<'a> {
    let config = Config {
        cell_size_m: case.cell_m,
        ..Config::PAPER
    };
    let mut grid = GridView::with_storage(cells, case.cols, case.rows, config, case.origin_m)
        .expect("valid grid");
    assert!(grid.scroll(case.scroll.0, case.scroll.1));
    grid.set_pose(case.pose);
    grid
}

#[test]
fn each_point_lands_where_the_division_puts_it() {
    // One point per call, so that the cell whose count went up is the point's cell:
    // an exact check per point, with a third on edges or a few ulps off them.
    let mut on_edge_cases = 0;
    for (i, case) in cases().iter().enumerate() {
        let mut cells = vec![Welford::EMPTY; (case.cols * case.rows) as usize];
        let mut grid = grid_for(case, &mut cells);
        let geometry = *grid.geometry();
        for (p, want) in points_and_reference(case, &geometry, 1_500, 77 + i as u64) {
            let before = want.map(|(c, r)| grid.cell(c, r).map_or(0, |s| s.count()));
            let stats = grid.ingest_points([p]);
            match want {
                Some((c, r)) => {
                    assert_eq!(stats.accepted, 1, "{p:?} should land in ({c}, {r})");
                    let after = grid.cell(c, r).map_or(0, |s| s.count());
                    assert_eq!(
                        Some(after),
                        before.map(|b| b + 1),
                        "{p:?} not in ({c}, {r})"
                    );
                    let [x0, y0] = geometry.origin_m();
                    let s = geometry.cell_size_m();
                    let map = case.pose.affine().transform_point3a(Vec3A::from_array(p));
                    let fx = (map.x - x0) / s;
                    let fy = (map.y - y0) / s;
                    if fx == fx.floor() || fy == fy.floor() {
                        on_edge_cases += 1;
                    }
                }
                None => assert_eq!(stats.out_of_grid, 1, "{p:?} should be outside"),
            }
        }
    }
    // The edges were really exercised (points whose quotient is a whole number).
    assert!(
        on_edge_cases > 2_000,
        "only {on_edge_cases} points exactly on edges"
    );
}

#[test]
fn a_million_points_in_one_call_land_where_the_division_puts_them() {
    // In one call (blocks, runs): every point carries its reference cell's index as
    // its elevation, so a point in any other cell gives that cell a second value and
    // a non-zero σ; counts must match as well.
    for (i, case) in cases().iter().enumerate().filter(|(i, _)| i % 2 == 0) {
        let mut cells = vec![Welford::EMPTY; (case.cols * case.rows) as usize];
        let mut grid = grid_for(case, &mut cells);
        let geometry = *grid.geometry();
        let points = points_and_reference(case, &geometry, 80_000, 1_000 + i as u64);
        let mut want = vec![0_u32; (case.cols * case.rows) as usize];
        let mut xyz = Vec::with_capacity(3 * points.len());
        for (p, cell) in &points {
            // Elevation signature: the map z is p.z + pose z, the same bits for every
            // point that shares a signature (yaw-only poses leave z alone).
            let signature = match cell {
                Some((c, r)) => {
                    want[(r * case.cols + c) as usize] += 1;
                    (r * case.cols + c) as f32 * 1e-3
                }
                None => 0.0,
            };
            xyz.extend_from_slice(&[p[0], p[1], signature]);
        }
        let stats = grid.ingest_xyz(&xyz).unwrap();
        assert_eq!(
            stats.accepted,
            want.iter().map(|&n| u64::from(n)).sum::<u64>()
        );
        let pz = case.pose.affine().translation.z;
        for row in 0..case.rows {
            for col in 0..case.cols {
                let n = want[(row * case.cols + col) as usize];
                let cell = grid.accumulator(col, row).unwrap();
                assert_eq!(cell.count(), n, "case {i} cell ({col}, {row})");
                if n >= 1 {
                    let signature = (row * case.cols + col) as f32 * 1e-3 + pz;
                    assert_eq!(cell.mean(), Some(signature), "case {i} ({col}, {row})");
                }
                if n >= 2 {
                    assert_eq!(
                        cell.std(),
                        Some(0.0),
                        "case {i} ({col}, {row}): a stray point"
                    );
                }
            }
        }
    }
}

#[test]
fn long_runs_in_one_cell_match_the_two_pass_reference() {
    // An SR4000 row crosses a cell in runs of consecutive pixels; here runs of 1 to
    // 5 000 points at 500 m, interleaved between two cells, against f64 two-pass.
    let mut rng = Rng::new(5);
    let mut cells = [Welford::EMPTY; 2];
    let config = Config {
        cell_size_m: 1.0,
        ..Config::PAPER
    };
    let mut grid = GridView::with_storage(&mut cells[..], 2, 1, config, [0.0, 0.0]).unwrap();
    let mut xyz = Vec::new();
    let mut exact: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for run in 0..60 {
        let cell = run % 2;
        let len = [1, 2, 3, 17, 128, 129, 5_000][run % 7];
        for _ in 0..len {
            let z = (500.0 + 0.01 * rng.normal() + 0.003 * cell as f64) as f32;
            exact[cell].push(f64::from(z));
            xyz.extend_from_slice(&[0.5 + cell as f32, 0.5, z]);
        }
    }
    assert_eq!(
        grid.ingest_xyz(&xyz).unwrap().accepted as usize,
        xyz.len() / 3
    );
    for (cell, values) in exact.iter().enumerate() {
        let (mean, std) = two_pass(values);
        let Some(CellState::Valid {
            std_m, mean_m, n, ..
        }) = grid.cell(cell as u32, 0)
        else {
            panic!("cell {cell} should be valid");
        };
        assert_eq!(n as usize, values.len());
        assert!(
            ((f64::from(std_m) - std) / std).abs() < 1e-4,
            "{std_m} vs {std}"
        );
        assert!((f64::from(mean_m) - mean).abs() <= 1e-4 + 2e-7 * mean.abs());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn grid_cells_match_two_pass_in_any_order(
        seed in any::<u64>(),
        n in 100usize..20_000,
        run_len in 1usize..300,
        offset_m in -1000.0f64..1000.0,
        log_sigma in -2.5f64..0.5,
    ) {
        // Points in runs of `run_len` in one cell of a 4 × 4 grid (as a camera row
        // gives them), each run's cell random.
        let sigma_m = 10f64.powf(log_sigma);
        let mut rng = Rng::new(seed);
        let mut cells = [Welford::EMPTY; 16];
        let mut grid = GridView::with_storage(&mut cells[..], 4, 4, Config::PAPER, [0.0, 0.0]).unwrap();
        let mut exact: Vec<Vec<f64>> = vec![Vec::new(); 16];
        let mut xyz = Vec::with_capacity(3 * n);
        let mut cell = 0;
        for i in 0..n {
            if i % run_len == 0 {
                cell = (rng.next_u64() % 16) as usize;
            }
            let z = (offset_m + sigma_m * rng.normal()) as f32;
            exact[cell].push(f64::from(z));
            let (c, r) = ((cell % 4) as f32, (cell / 4) as f32);
            xyz.extend_from_slice(&[0.2 * c + 0.1, 0.2 * r + 0.1, z]);
        }
        prop_assert_eq!(grid.ingest_xyz(&xyz).unwrap().accepted as usize, n);
        for (k, values) in exact.iter().enumerate() {
            let state = grid.cell((k % 4) as u32, (k / 4) as u32).unwrap();
            prop_assert_eq!(state.count() as usize, values.len());
            if let CellState::Valid { std_m, mean_m, .. } = state {
                let (mean, std) = two_pass(values);
                prop_assume!(std > 0.0);
                prop_assert!(((f64::from(std_m) - std) / std).abs() < 1e-4, "{} vs {}", std_m, std);
                prop_assert!((f64::from(mean_m) - mean).abs() <= 1e-4 + 2e-7 * mean.abs());
            }
        }
    }
}
