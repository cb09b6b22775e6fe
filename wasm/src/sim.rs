//! The simulated SR4000 of `ri-sim`, for the demo page (feature `sim`).

use js_sys::{Float32Array, Object};
use ri_sim::{CloudFilter, PointCloud, SimConfig, Sr4000Sim, TerrainKind};
use wasm_bindgen::prelude::*;

use crate::js::set;

#[wasm_bindgen(typescript_custom_section)]
const TS_SIM: &'static str = r#"
/** One filtered frame of the simulated SR4000, from `SimDrive.nextCloud()`. */
export interface SimCloud {
  /** Camera-frame points (x left, y up, z along the optical axis), interleaved, m. */
  xyz: Float32Array;
  /** Vehicle → map when the frame was taken, row-major 4 × 4: pass to `setPoseMatrix`. */
  pose: Float32Array;
  /** Frame slot since the drive started. */
  frameIndex: number;
  /** Time since the drive started, s. */
  timeS: number;
}
"#;

/// A simulated MESA SwissRanger SR4000 on a vehicle driving along map +x over a
/// procedural terrain, deterministic with its seed.
#[wasm_bindgen]
pub struct SimDrive {
    sim: Sr4000Sim,
    filter: CloudFilter,
    cloud: PointCloud,
}

#[wasm_bindgen]
impl SimDrive {
    /// The reference drive (1.5 m/s, camera 0.9 m up, 30° down) over `terrain` (one
    /// of `SimDrive.terrains()`), at `frameRateHz` frames per second (default 50, the
    /// SR4000's; a map over a few metres needs only a few frames, and each frame costs
    /// a full ray-march of the terrain). `settings`: further `key=value` settings as in
    /// `RI_SIM_CONFIG`, e.g. `"preset=paper"` (the paper's low mount) or
    /// `"height=0.5 pitch_deg=26 max_range=4"`; a mount that breaks the folding rule is
    /// refused with the reason.
    #[wasm_bindgen(constructor)]
    pub fn new(
        terrain: &str,
        seed: u32,
        #[wasm_bindgen(js_name = frameRateHz)] frame_rate_hz: Option<f32>,
        settings: Option<String>,
    ) -> Result<SimDrive, JsError> {
        let kind: TerrainKind = terrain.parse().map_err(|e| JsError::new(&format!("{e}")))?;
        let mut config = SimConfig::new(kind, u64::from(seed));
        if let Some(hz) = frame_rate_hz {
            config.frame_rate_hz = hz;
        }
        config
            .validate()
            .map_err(|e| JsError::new(&format!("{e}")))?;
        if let Some(spec) = settings {
            // apply_spec checks the ranges and the folding rule.
            config
                .apply_spec(&spec)
                .map_err(|e| JsError::new(&format!("SimDrive settings: {e}")))?;
        }
        let sim = Sr4000Sim::new(config).map_err(|e| JsError::new(&format!("{e}")))?;
        Ok(SimDrive {
            filter: config.cloud_filter(),
            sim,
            cloud: PointCloud::default(),
        })
    }

    /// Farthest range of the points `nextCloud` keeps, m.
    #[wasm_bindgen(getter, js_name = maxRangeM)]
    pub fn max_range_m(&self) -> f32 {
        self.filter.max_range_m
    }

    /// The terrain names the constructor accepts.
    pub fn terrains() -> Vec<String> {
        TerrainKind::ALL.iter().map(|k| k.name().into()).collect()
    }

    /// Camera → vehicle, row-major 4 × 4: pass to `setExtrinsicsMatrix`.
    #[wasm_bindgen(js_name = extrinsicsMatrix)]
    pub fn extrinsics_matrix(&self) -> Vec<f32> {
        self.sim.extrinsics_row_major().to_vec()
    }

    /// Acquires the next frame and returns its points after the C driver's default
    /// filter (confidence ≥ 0x8000, 0.3 m to `maxRangeM`, 4.5 m by default).
    #[wasm_bindgen(js_name = nextCloud, unchecked_return_type = "SimCloud")]
    pub fn next_cloud(&mut self) -> Result<JsValue, JsError> {
        self.sim
            .next_cloud(&self.filter, &mut self.cloud)
            .map_err(|e| JsError::new(&format!("nextCloud: {e}")))?;
        let o = Object::new();
        set(
            &o,
            "xyz",
            Float32Array::from(self.cloud.points_m.as_flattened()),
        );
        set(
            &o,
            "pose",
            Float32Array::from(&self.cloud.pose.to_row_major()[..]),
        );
        set(&o, "frameIndex", self.cloud.frame_index as f64);
        set(&o, "timeS", self.cloud.time_s);
        Ok(o.into())
    }
}
