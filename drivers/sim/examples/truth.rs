//! Median within-cell RI of the bare height fields (no sensor): 0.2 m cells, h = 0.09 m.
use ri_sim::{Terrain, TerrainKind};
fn main() {
    for kind in TerrainKind::ALL {
        let t = Terrain::new(kind, 11);
        let mut ris = Vec::new();
        for cx in 0..20 {
            for cy in 0..10 {
                let mut v = Vec::new();
                for k in 0..400 {
                    let x = 1.0 + cx as f32 * 0.2 + (k % 20) as f32 * 0.01;
                    let y = -1.0 + cy as f32 * 0.2 + (k / 20) as f32 * 0.01;
                    v.push(f64::from(t.surface_height_m(x, y)));
                }
                let n = v.len() as f64;
                let m = v.iter().sum::<f64>() / n;
                let s = (v.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
                ris.push(s / 0.09);
            }
        }
        ris.sort_by(f64::total_cmp);
        println!(
            "{kind:9} true median RI {:.3}  p90 {:.3}",
            ris[ris.len() / 2],
            ris[ris.len() * 9 / 10]
        );
    }
}
