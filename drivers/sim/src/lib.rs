//! A simulated MESA SwissRanger SR4000 time-of-flight camera on a vehicle driving over
//! procedural terrain — deterministic with a seed.
//!
//! The camera model: 176 × 144 pinhole, 43.6° × 34.6°; amplitude from range, incidence
//! and reflectivity; radial range noise ≈ 4 mm (1σ) at 30 MHz on a bright target at 2 m,
//! growing as 1/√amplitude; confidence from amplitude (0xFFFF best); returns from beyond
//! the unambiguous range (5 m at 30 MHz, 10 m at 15 MHz) fold back; the two low bits of a
//! distance word are flags; distance 0 marks a rejected pixel. Points come out as
//! `SR_CoordTrfFlt` gives them: metres in the camera frame, z along the optical axis, y up,
//! x left (right-handed). Faults: dropped frames, timeouts, disconnects, bursts of
//! spurious pixels (street lights).
//!
//! The library core uses no threads, files or clocks, so it runs in a browser
//! (wasm32-unknown-unknown) as well.
//!
//! ```
//! use ri_sim::{CloudFilter, PointCloud, SimConfig, Sr4000Sim, TerrainKind};
//!
//! let mut sim = Sr4000Sim::new(SimConfig::new(TerrainKind::Roots, 42)).unwrap();
//! let extrinsics = sim.extrinsics_row_major(); // camera → vehicle, row-major 4×4
//! let mut cloud = PointCloud::default();
//! sim.next_cloud(&CloudFilter::DEFAULT, &mut cloud).unwrap();
//! // Camera-frame points and the vehicle → map pose of the frame:
//! let pose = cloud.pose.to_row_major();
//! assert!(cloud.points_m.len() > 10_000);
//! # let _ = (extrinsics, pose);
//! ```

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod camera;
pub mod config;
pub mod raycast;
pub mod rng;
mod sim;
pub mod terrain;

pub use camera::{ModulationFrequency, COLS, PIXELS, ROWS};
pub use config::{ConfigError, Faults, SimConfig, SpecError};
pub use sim::{AcquireError, CloudFilter, FilterStats, Frame, PointCloud, Sr4000Sim, VehiclePose};
pub use terrain::{Terrain, TerrainKind, UnknownTerrain};
