//! The wasm front end's options path (`new RoughnessGrid({...})`, `setClearance`,
//! `setMinPoints`) through its Rust API: no panic; an accepted set of options is one
//! ri-core accepts; a refusal names its field.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use ri_core::{ConfigError, GridGeometry};
use ri_wasm::options::{min_points_from, setter_message, Raw, RawOptions};

#[derive(Arbitrary, Debug)]
enum RawIn {
    Missing,
    Number(f64),
    Pair([f64; 2]),
    Other(String),
}

impl From<RawIn> for Raw {
    fn from(r: RawIn) -> Raw {
        match r {
            RawIn::Missing => Raw::Missing,
            RawIn::Number(v) => Raw::Number(v),
            RawIn::Pair(p) => Raw::Pair(p),
            RawIn::Other(s) => Raw::Other(s),
        }
    }
}

#[derive(Arbitrary, Debug)]
struct Input {
    cols: RawIn,
    rows: RawIn,
    cell_size: RawIn,
    clearance: RawIn,
    min_points: RawIn,
    origin: RawIn,
    setter_value: f64,
}

const FIELDS: [&str; 7] = ["cols", "rows", "cellSize", "clearance", "minPoints", "origin", "cols × rows"];

fuzz_target!(|input: Input| {
    let opts = RawOptions {
        cols: input.cols.into(),
        rows: input.rows.into(),
        cell_size: input.cell_size.into(),
        clearance: input.clearance.into(),
        min_points: input.min_points.into(),
        origin: input.origin.into(),
    };
    match opts.validate() {
        Ok(spec) => {
            assert_eq!(spec.config.validate(), Ok(()));
            assert!(GridGeometry::new(spec.cols, spec.rows, spec.config.cell_size_m, spec.origin_m).is_ok());
            assert!(u64::from(spec.cols) * u64::from(spec.rows) <= 4_194_304);
            assert!(spec.config.clearance_m.is_finite() && spec.config.clearance_m > 0.0);
        }
        Err(msg) => {
            assert!(FIELDS.iter().any(|f| msg.starts_with(f)), "{msg}");
        }
    }
    match min_points_from(input.setter_value) {
        Ok(n) => assert!(n >= 2 && f64::from(n) == input.setter_value),
        Err(msg) => assert!(msg.starts_with("minPoints"), "{msg}"),
    }
    for e in [ConfigError::Clearance, ConfigError::MinPoints, ConfigError::CellSize] {
        assert!(!setter_message(e, input.setter_value).is_empty());
    }
});
