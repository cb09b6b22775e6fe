//! Drives over each terrain and prints the median Roughness Index of 0.2 m cells
//! (h = 0.09 m), computed here with a plain f64 two-pass standard deviation.
//!
//! `cargo run --release -p ri-sim --example roughness [frames]`

use std::collections::HashMap;
use std::time::Instant;

use ri_sim::{CloudFilter, PointCloud, SimConfig, Sr4000Sim, TerrainKind};

fn main() {
    let frames: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    for kind in TerrainKind::ALL {
        let mut sim = match Sr4000Sim::new(SimConfig::new(kind, 11)) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{e}");
                return;
            }
        };
        let mut cloud = PointCloud::default();
        let mut per_frame_ri = Vec::new();
        let mut cells: HashMap<(i64, i64), Vec<f64>> = HashMap::new();
        let mut accepted = 0u64;
        let start = Instant::now();
        for _ in 0..frames {
            if sim.next_cloud(&CloudFilter::DEFAULT, &mut cloud).is_err() {
                continue;
            }
            accepted += u64::from(cloud.stats.accepted);
            let pose = cloud.pose.to_row_major();
            let mut ego: HashMap<(i64, i64), Vec<f64>> = HashMap::new();
            for p in &cloud.points_m {
                let v = sim.camera_to_vehicle(*p);
                let m = [
                    pose[0] * v[0] + pose[1] * v[1] + pose[2] * v[2] + pose[3],
                    pose[4] * v[0] + pose[5] * v[1] + pose[6] * v[2] + pose[7],
                    pose[8] * v[0] + pose[9] * v[1] + pose[10] * v[2] + pose[11],
                ];
                let key = ((m[0] / 0.2).floor() as i64, (m[1] / 0.2).floor() as i64);
                cells.entry(key).or_default().push(f64::from(m[2]));
                let ekey = ((v[0] / 0.2).floor() as i64, (v[1] / 0.2).floor() as i64);
                ego.entry(ekey).or_default().push(f64::from(v[2]));
            }
            per_frame_ri.push(median_ri(&ego));
        }
        let dt = start.elapsed().as_secs_f64() / frames as f64;
        per_frame_ri.sort_by(f64::total_cmp);
        println!(
            "{kind:9} map-grid median RI {:.3}  per-frame median RI {:.3}  ({} cells, {:.0} pts/frame, {:.1} ms/frame)",
            median_ri(&cells),
            per_frame_ri.get(per_frame_ri.len() / 2).copied().unwrap_or(f64::NAN),
            cells.values().filter(|v| v.len() >= 30).count(),
            accepted as f64 / frames as f64,
            dt * 1e3
        );
    }
}

fn median_ri(cells: &HashMap<(i64, i64), Vec<f64>>) -> f64 {
    let mut ris: Vec<f64> = cells
        .values()
        .filter(|v| v.len() >= 30)
        .map(|v| {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0);
            var.sqrt() / 0.09
        })
        .collect();
    ris.sort_by(f64::total_cmp);
    ris.get(ris.len() / 2).copied().unwrap_or(f64::NAN)
}
