//! Small helpers between JS values and Rust.

use js_sys::{Array, Object, Reflect};
use wasm_bindgen::{JsCast, JsValue};

use crate::options::{Raw, RawOptions, KNOWN};

/// Sets `o[key] = value`. `Reflect::set` fails only on frozen objects or proxies;
/// ours are fresh plain objects.
pub fn set(o: &Object, key: &str, value: impl Into<JsValue>) {
    let _ = Reflect::set(o, &JsValue::from_str(key), &value.into());
}

/// Sets a field only when there is a value, so TS's `field?: number` holds.
pub trait ObjectExt {
    /// `o[key] = value` if `value` is `Some`.
    fn set_opt(&self, key: &str, value: Option<f32>);
}

impl ObjectExt for Object {
    fn set_opt(&self, key: &str, value: Option<f32>) {
        if let Some(v) = value {
            set(self, key, v);
        }
    }
}

fn get(o: &JsValue, key: &str) -> JsValue {
    Reflect::get(o, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
}

/// What a JS value is, for an error message ("a string", "null", "an array of 3").
pub fn describe(v: &JsValue) -> String {
    if v.is_null() {
        return "null".into();
    }
    if Array::is_array(v) {
        return format!("an array of {}", Array::from(v).length());
    }
    match v.js_typeof().as_string().as_deref() {
        Some("string") => format!("the string {:?}", v.as_string().unwrap_or_default()),
        Some("boolean") => format!("{}", v.as_bool().unwrap_or_default()),
        Some("object") => "an object".into(),
        Some("bigint") => "a BigInt (use a Number)".into(),
        Some(other) => format!("a {other}"),
        None => "an unknown value".into(),
    }
}

fn number(v: JsValue) -> Raw {
    if v.is_undefined() || v.is_null() {
        Raw::Missing
    } else if let Some(f) = v.as_f64() {
        Raw::Number(f)
    } else {
        Raw::Other(describe(&v))
    }
}

/// `[x, y]` from an array or a typed array of two numbers.
fn pair(v: JsValue) -> Raw {
    if v.is_undefined() || v.is_null() {
        return Raw::Missing;
    }
    let is_list = Array::is_array(&v)
        || v.is_instance_of::<js_sys::Float32Array>()
        || v.is_instance_of::<js_sys::Float64Array>();
    if is_list && get(&v, "length").as_f64() == Some(2.0) {
        let x = Reflect::get_u32(&v, 0).ok().and_then(|x| x.as_f64());
        let y = Reflect::get_u32(&v, 1).ok().and_then(|y| y.as_f64());
        if let (Some(x), Some(y)) = (x, y) {
            return Raw::Pair([x, y]);
        }
    }
    Raw::Other(describe(&v))
}

/// Reads the constructor's options object; refuses non-objects and unknown keys (a
/// misspelt `cellsize` must not silently fall back to the default).
pub fn read_options(options: &JsValue) -> Result<RawOptions, String> {
    let is_plain_object = options.is_object() && !Array::is_array(options);
    if !is_plain_object {
        return Err(format!(
            "RoughnessGrid options must be an object such as {{ cols: 25, rows: 20, cellSize: 0.2 }} (got {})",
            describe(options)
        ));
    }
    let obj: &Object = options.unchecked_ref();
    for key in Object::keys(obj).iter() {
        let key = key.as_string().unwrap_or_default();
        if !KNOWN.contains(&key.as_str()) {
            return Err(format!(
                "unknown option {key:?} (known: {})",
                KNOWN.join(", ")
            ));
        }
    }
    Ok(RawOptions {
        cols: number(get(options, "cols")),
        rows: number(get(options, "rows")),
        cell_size: number(get(options, "cellSize")),
        clearance: number(get(options, "clearance")),
        min_points: number(get(options, "minPoints")),
        origin: pair(get(options, "origin")),
    })
}
