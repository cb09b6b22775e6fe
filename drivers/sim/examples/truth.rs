//! Median within-cell RI of the bare height fields (no sensor): 0.2 m cells, h = 0.09 m.
//! For grass also the soil under the blades: what the camera sees vs what is there.
//!
//! `cargo run --release -p ri-sim --example truth`
use ri_sim::{Terrain, TerrainKind};

fn main() {
    for kind in TerrainKind::ALL {
        let t = Terrain::new(kind, 11);
        let mut seen = Vec::new();
        let mut ground = Vec::new();
        for cx in 0..20 {
            for cy in 0..10 {
                let mut v = Vec::new();
                let mut g = Vec::new();
                for k in 0..400 {
                    let x = 1.0 + cx as f32 * 0.2 + (k % 20) as f32 * 0.01;
                    let y = -1.0 + cy as f32 * 0.2 + (k / 20) as f32 * 0.01;
                    v.push(f64::from(t.surface_height_m(x, y)));
                    g.push(f64::from(t.ground_height_m(x, y)));
                }
                seen.push(sd(&v) / 0.09);
                ground.push(sd(&g) / 0.09);
            }
        }
        seen.sort_by(f64::total_cmp);
        ground.sort_by(f64::total_cmp);
        println!(
            "{kind:9} surface median RI {:.3} (p90 {:.3}); ground median RI {:.3}",
            seen[seen.len() / 2],
            seen[seen.len() * 9 / 10],
            ground[ground.len() / 2]
        );
    }
}

fn sd(v: &[f64]) -> f64 {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}
