//! PlaneFit against an f64 least-squares reference, and in a grid.

mod common;

use common::Rng;
use proptest::prelude::*;
use ri_core::{Accumulator, CellState, Config, PlaneFit, RiGrid, Welford};

/// f64 least squares z = a + b x + c y via centred normal equations (two-pass).
/// Returns (b, c, residual σ with n − 3 dof).
fn reference(points: &[[f64; 3]]) -> (f64, f64, f64) {
    let n = points.len() as f64;
    let m = |k: usize| points.iter().map(|p| p[k]).sum::<f64>() / n;
    let (mx, my, mz) = (m(0), m(1), m(2));
    let s = |i: usize, j: usize, mi: f64, mj: f64| {
        points
            .iter()
            .map(|p| (p[i] - mi) * (p[j] - mj))
            .sum::<f64>()
    };
    let (sxx, sxy, syy) = (s(0, 0, mx, mx), s(0, 1, mx, my), s(1, 1, my, my));
    let (sxz, syz) = (s(0, 2, mx, mz), s(1, 2, my, mz));
    let det = sxx * syy - sxy * sxy;
    let b = (syy * sxz - sxy * syz) / det;
    let c = (sxx * syz - sxy * sxz) / det;
    let rss: f64 = points
        .iter()
        .map(|p| {
            let r = (p[2] - mz) - b * (p[0] - mx) - c * (p[1] - my);
            r * r
        })
        .sum();
    (b, c, (rss / (n - 3.0)).sqrt())
}

fn cloud(seed: u64, n: usize, slope: [f64; 2], offset: [f64; 3], noise_m: f64) -> Vec<[f32; 3]> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| {
            let x = rng.uniform(0.0, 0.2);
            let y = rng.uniform(0.0, 0.2);
            let z = slope[0] * x + slope[1] * y + noise_m * rng.normal();
            [
                (x + offset[0]) as f32,
                (y + offset[1]) as f32,
                (z + offset[2]) as f32,
            ]
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn residual_sigma_and_slope_match_f64_least_squares(
        seed in any::<u64>(),
        n in 30usize..3_000,
        bx in -0.3f64..0.3,
        by in -0.3f64..0.3,
        log_noise in -2.7f64..-1.0,
        ox in -500.0f64..500.0,
        oz in -300.0f64..300.0,
    ) {
        let noise = 10f64.powf(log_noise);
        let pts = cloud(seed, n, [bx, by], [ox, 0.0, oz], noise);
        let exact: Vec<[f64; 3]> = pts.iter().map(|p| p.map(f64::from)).collect();
        let (b, c, sigma) = reference(&exact);
        let mut fit = PlaneFit::default();
        for p in &pts {
            prop_assert!(fit.push(*p));
        }
        let got = f64::from(fit.residual_std_m().unwrap());
        prop_assert!((got - sigma).abs() / sigma < 1e-3, "σ {} vs {}", got, sigma);
        let slope = f64::from(fit.slope_rad().unwrap());
        let want = (b * b + c * c).sqrt().atan();
        prop_assert!((slope - want).abs() < 1e-3, "slope {} vs {}", slope, want);
    }

    #[test]
    fn merge_equals_pushing_everything(seed in any::<u64>(), n in 8usize..2_000, k in 0usize..2_000) {
        let pts = cloud(seed, n, [0.2, -0.1], [10.0, -20.0, 100.0], 0.01);
        let k = k.min(n);
        let (mut a, mut b, mut all) = (PlaneFit::default(), PlaneFit::default(), PlaneFit::default());
        pts[..k].iter().for_each(|p| { a.push(*p); });
        pts[k..].iter().for_each(|p| { b.push(*p); });
        pts.iter().for_each(|p| { all.push(*p); });
        prop_assert!(Accumulator::merge(&mut a, &b));
        prop_assert_eq!(a.count(), all.count());
        let (x, y) = (a.residual_std_m().unwrap(), all.residual_std_m().unwrap());
        prop_assert!((x - y).abs() / y < 1e-3, "{} vs {}", x, y);
    }
}

#[test]
fn a_smooth_ramp_is_rough_to_welford_and_smooth_to_plane_fit() {
    // A 20 % ramp with 2 mm noise, in 0.2 m cells: the raw σ includes the slope.
    let config = Config::PAPER;
    let mut raw: RiGrid<1, 1, Welford> = RiGrid::new(config, [0.0, 0.0]).unwrap();
    let mut detrended: RiGrid<1, 1, PlaneFit> = RiGrid::new(config, [0.0, 0.0]).unwrap();
    let pts = cloud(9, 500, [0.2, 0.0], [0.0; 3], 0.002);
    raw.ingest_points(pts.iter().copied());
    detrended.ingest_points(pts.iter().copied());
    let ri = |s: Option<CellState>| s.and_then(|s| s.ri()).unwrap();
    let (r_raw, r_flat) = (ri(raw.cell(0, 0)), ri(detrended.cell(0, 0)));
    // Slope alone: 0.2 × 0.2 m / sqrt(12) ≈ 11.5 mm → RI ≈ 0.13; noise 2 mm → RI ≈ 0.022.
    assert!((r_raw - 0.130).abs() < 0.01, "raw RI {r_raw}");
    assert!((r_flat - 0.0222).abs() < 0.003, "detrended RI {r_flat}");
    let slope = detrended.accumulator(0, 0).unwrap().slope_rad().unwrap();
    assert!((slope - 0.2_f32.atan()).abs() < 0.01);
}

#[test]
fn degenerate_footprints_have_no_plane() {
    let mut line = PlaneFit::default();
    for i in 0..50 {
        line.push([0.01 * i as f32, 0.5, 0.001 * (i % 3) as f32]);
    }
    assert_eq!(line.residual_std_m(), None, "collinear (x, y): no plane");
    let mut three = PlaneFit::default();
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        three.push(p);
    }
    assert_eq!(three.residual_std_m(), None, "n − 3 = 0 degrees of freedom");
    assert!(three.slope_rad().is_some());
    assert!(!three.push([f32::NAN, 0.0, 0.0]));
    // In a grid, a cell without a plane is "too few", never a number.
    let mut g: RiGrid<1, 1, PlaneFit> = RiGrid::new(Config::PAPER, [0.0, 0.0]).unwrap();
    g.ingest_points((0..40).map(|i| [0.005 * i as f32, 0.1, 0.0]));
    assert_eq!(g.cell(0, 0), Some(CellState::TooFew { n: 40 }));
}
