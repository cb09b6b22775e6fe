//! The point-cloud readers of `ri-io` — the same code as the CLI's (feature `io`).

use js_sys::{Array, Float32Array, Object};
use ri_io::{Format, ReadOptions, UpAxis};
use wasm_bindgen::prelude::*;

use crate::js::set;

#[wasm_bindgen(typescript_custom_section)]
const TS_IO: &'static str = r#"
/** A point cloud read by `readCloud`. */
export interface CloudData {
  /** "LAS", "LAZ", "PCD", "PLY" or "XYZ". */
  format: string;
  /** Points, interleaved x, y, z, map frame (z up), relative to `originM`, m. */
  xyz: Float32Array;
  /** Number of points kept. */
  count: number;
  /** World coordinates of the local origin, m (f64: UTM-sized values survive). */
  originM: [number, number, number];
  /** Smallest world x, y, z of the points kept, m. */
  minM: [number, number, number];
  /** Largest world x, y, z of the points kept, m. */
  maxM: [number, number, number];
  /** Points dropped because a coordinate was NaN or infinite. */
  nonFinite: number;
}
"#;

fn triple(v: [f64; 3]) -> Array {
    v.iter().map(|&c| JsValue::from(c)).collect()
}

/// Reads a PLY (ascii/binary), PCD (ascii/binary/binary_compressed), XYZ text or
/// LAS/LAZ file from its bytes. The format comes from the content's signature, else
/// from `fileName`'s extension. `upAxis` ("x", "y" or "z", default "z") is the input
/// axis that points up. Throws an `Error` saying what is wrong with the file.
#[wasm_bindgen(js_name = readCloud, unchecked_return_type = "CloudData")]
pub fn read_cloud(
    bytes: &[u8],
    #[wasm_bindgen(js_name = fileName)] file_name: Option<String>,
    #[wasm_bindgen(js_name = upAxis)] up_axis: Option<String>,
) -> Result<JsValue, JsError> {
    let up_axis: UpAxis = match up_axis {
        Some(s) => s.parse().map_err(|e: String| JsError::new(&e))?,
        None => UpAxis::Z,
    };
    let format =
        Format::detect(file_name.as_deref(), bytes).map_err(|e| JsError::new(&e.to_string()))?;
    let cloud = ri_io::read_cloud(
        bytes,
        format,
        &ReadOptions {
            up_axis,
            ..ReadOptions::default()
        },
    )
    .map_err(|e| JsError::new(&e.to_string()))?;
    let o = Object::new();
    set(&o, "format", format.name());
    set(&o, "xyz", Float32Array::from(&cloud.xyz_m[..]));
    set(&o, "count", cloud.len() as f64);
    set(&o, "originM", triple(cloud.origin_m));
    set(&o, "minM", triple(cloud.min_m));
    set(&o, "maxM", triple(cloud.max_m));
    set(&o, "nonFinite", cloud.non_finite as f64);
    Ok(o.into())
}
