//! Ingest throughput: ri-core beside a naive f64 two-pass reference, in one run.
//!
//! `cargo bench -p ri-core --bench ingest` (or `make bench`). Criterion times both
//! sides of each group; at the end this prints points/s for each and their ratio,
//! read back from Criterion's own estimates.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput};
use ri_core::{Config, Extrinsics, GridView, Pose, Welford};

/// SplitMix64, for reproducible synthetic clouds.
struct Rng(u64);
impl Rng {
    fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

const COLS: u32 = 50;
const ROWS: u32 = 50;
const CELL_M: f32 = 0.2;

/// Sensor-frame points of a 10 m × 10 m patch ahead (±5 cm relief), seen from a sensor
/// 0.6 m up and pitched 20° down, so that every point goes through a real rotation.
fn cloud(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = Rng(seed);
    let (e, p) = transforms();
    let map_to_sensor = (*p.affine() * *e.affine()).inverse();
    let mut xyz = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let ground = ri_core::glam::Vec3::new(
            10.0 * rng.next_f32(),
            10.0 * rng.next_f32() - 5.0,
            0.05 * rng.next_f32(),
        );
        xyz.extend_from_slice(&map_to_sensor.transform_point3(ground).to_array());
    }
    xyz
}

fn transforms() -> (Extrinsics, Pose) {
    (
        Extrinsics::from_translation_rpy([0.1, 0.0, 0.6], 0.0, 20f32.to_radians(), 0.0).unwrap(),
        Pose::from_translation_rpy([0.0, 0.0, 0.0], 0.0, 0.0, 0.0).unwrap(),
    )
}

/// The project's path: one pass, Welford cells in a caller buffer, f32.
fn ri_core_ingest(cells: &mut [Welford], xyz: &[f32]) -> f32 {
    let origin = [0.0, -(ROWS as f32) * CELL_M / 2.0];
    let mut grid = GridView::with_storage(cells, COLS, ROWS, Config::PAPER, origin).unwrap();
    let (e, p) = transforms();
    grid.set_extrinsics(e);
    grid.set_pose(p);
    grid.ingest_xyz(xyz).unwrap();
    let mut ri = [0.0_f32; (COLS * ROWS) as usize];
    grid.write_ri(&mut ri).unwrap();
    ri.iter().filter(|v| v.is_finite()).sum()
}

/// The textbook reference: transform in f64, keep every elevation per cell, then a
/// two-pass mean and standard deviation.
fn naive_f64_two_pass(xyz: &[f32]) -> f64 {
    let (e, p) = transforms();
    let t = (*p.affine() * *e.affine()).to_cols_array().map(f64::from);
    let origin = [0.0, -f64::from(ROWS) * f64::from(CELL_M) / 2.0];
    let mut bins: Vec<Vec<f64>> = vec![Vec::new(); (COLS * ROWS) as usize];
    for q in xyz.chunks_exact(3) {
        let (x, y, z) = (f64::from(q[0]), f64::from(q[1]), f64::from(q[2]));
        let mx = t[0] * x + t[3] * y + t[6] * z + t[9];
        let my = t[1] * x + t[4] * y + t[7] * z + t[10];
        let mz = t[2] * x + t[5] * y + t[8] * z + t[11];
        let c = ((mx - origin[0]) / f64::from(CELL_M)).floor();
        let r = ((my - origin[1]) / f64::from(CELL_M)).floor();
        if c >= 0.0 && r >= 0.0 && c < f64::from(COLS) && r < f64::from(ROWS) {
            bins[r as usize * COLS as usize + c as usize].push(mz);
        }
    }
    let mut sum_ri = 0.0;
    for b in &bins {
        if b.len() >= 30 {
            let n = b.len() as f64;
            let mean = b.iter().sum::<f64>() / n;
            let ss: f64 = b.iter().map(|v| (v - mean) * (v - mean)).sum();
            sum_ri += (ss / (n - 1.0)).sqrt() / 0.09;
        }
    }
    sum_ri
}

fn bench_case(c: &mut Criterion, group_name: &str, n: usize) {
    let xyz = cloud(n, 42);
    // The two sides must agree before their speeds are worth comparing.
    let mut cells = vec![Welford::EMPTY; (COLS * ROWS) as usize];
    let ours = f64::from(ri_core_ingest(&mut cells, &xyz));
    let reference = naive_f64_two_pass(&xyz);
    assert!(
        (ours - reference).abs() <= 1e-4 * reference.abs(),
        "{group_name}: sum of RI {ours} vs reference {reference}"
    );
    let mut group = c.benchmark_group(group_name);
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    group.bench_function("ri_core", |b| {
        b.iter(|| ri_core_ingest(black_box(&mut cells), black_box(&xyz)))
    });
    group.bench_function("naive_f64_two_pass", |b| {
        b.iter(|| naive_f64_two_pass(black_box(&xyz)))
    });
    group.finish();
}

/// Criterion's mean time per iteration (ns) for a benchmark, from its estimates file —
/// only if this run wrote it (`--test` runs measure nothing and leave old files).
fn mean_ns(group: &str, function: &str, since: std::time::SystemTime) -> Option<f64> {
    let dir = std::env::var("CARGO_TARGET_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../target").to_string());
    let path = format!("{dir}/criterion/{group}/{function}/new/estimates.json");
    let written = std::fs::metadata(&path).and_then(|m| m.modified()).ok()?;
    if written < since {
        return None;
    }
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["mean"]["point_estimate"].as_f64()
}

fn main() {
    let cases = [
        ("ingest_1M_points_50x50_grid", 1_000_000usize),
        ("ingest_one_sr4000_frame_176x144", 176 * 144),
    ];
    let started = std::time::SystemTime::now();
    let mut c = Criterion::default().configure_from_args();
    for (name, n) in cases {
        bench_case(&mut c, name, n);
    }
    c.final_summary();
    println!("\nsummary (points/s; ratio = ri-core speed / naive f64 two-pass speed)");
    for (name, n) in cases {
        match (
            mean_ns(name, "ri_core", started),
            mean_ns(name, "naive_f64_two_pass", started),
        ) {
            (Some(ours), Some(reference)) => {
                let pps = |ns: f64| n as f64 / (ns * 1e-9);
                println!(
                    "  {name}: ri-core {:.1} Mpoints/s, naive {:.1} Mpoints/s, ratio {:.2}x",
                    pps(ours) / 1e6,
                    pps(reference) / 1e6,
                    reference / ours
                );
            }
            _ => println!("  {name}: not measured in this run (run without --test to measure)"),
        }
    }
}
