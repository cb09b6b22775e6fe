//! # ri-core — terrain Roughness Index, allocation-free
//!
//! The Roughness Index of a grid cell is the sample standard deviation of the
//! elevations of the points in it, divided by the vehicle's ground clearance h:
//!
//! ```text
//! RI = s_e / h,   s_e = sqrt( Σ (e_i − ē)² / (n − 1) )
//! ```
//!
//! RI ≈ 0 is smooth ground; RI ≈ 1 means about a third of the points lie a whole
//! ground clearance or more from the mean. A cell with fewer than `min_points` points
//! (default 30) is invalid — a state, never a number.
//!
//! This crate is `#![no_std]`, uses no allocator and no `unsafe`, and does not panic
//! on any input: it runs on the vehicle, down to a Cortex-M4F. The C ABI (`ri-ffi`),
//! the wasm bindings (`ri-wasm`) and the CLI are thin layers over it.
//!
//! ```
//! use ri_core::{CellState, Config, Extrinsics, Pose, RiGrid};
//!
//! // 10 × 10 cells of 0.2 m ahead of the vehicle, h = 0.09 m, 30 points per cell.
//! let mut grid: RiGrid<10, 10> = RiGrid::new(Config::PAPER, [0.0, -1.0])?;
//! // The sensor sits 0.5 m above the vehicle origin.
//! grid.set_extrinsics(Extrinsics::from_translation_rpy([0.0, 0.0, 0.5], 0.0, 0.0, 0.0)?);
//! grid.set_pose(Pose::IDENTITY);
//!
//! // 40 points in the cell at x ∈ [0.2, 0.4), y ∈ [0, 0.2): a ±1 cm ripple on the ground.
//! let mut xyz = [0.0_f32; 120];
//! for (i, p) in xyz.chunks_exact_mut(3).enumerate() {
//!     let ripple_m = if i % 2 == 0 { 0.01 } else { -0.01 };
//!     p.copy_from_slice(&[0.25 + 0.001 * i as f32, 0.1, -0.5 + ripple_m]);
//! }
//! let stats = grid.ingest_xyz(&xyz)?;
//! assert_eq!(stats.accepted, 40);
//!
//! match grid.cell(1, 5) {
//!     Some(CellState::Valid { ri, n, std_m, .. }) => {
//!         assert_eq!(n, 40);
//!         // σ of ±1 cm with n − 1: 0.01 · sqrt(40 / 39) m; RI = σ / 0.09 m.
//!         assert!((std_m - 0.010127).abs() < 1e-5);
//!         assert!((ri - std_m / 0.09).abs() < 1e-6);
//!     }
//!     other => panic!("expected a valid cell, got {other:?}"),
//! }
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```
//!
//! ## Map
//!
//! * [`Welford`] — the per-cell accumulator; [`Accumulator`] lets a grid hold others,
//!   such as [`PlaneFit`] (roughness about the local slope, and the slope itself).
//! * [`Tracked`] — a cell for rolling maps: exponential [`Forgetting`] per frame, a
//!   per-cell age, and a noise-corrected terrain σ from a sensor model
//!   ([`RangeNoise`], [`noise`]).
//! * [`Welford64`] and [`Lattice`] — the `f64` cell and exact half-open binning of
//!   file maps (surveys in the input's own coordinates).
//! * [`Config`] — cell size, clearance, min points; [`Config::PAPER`].
//! * [`GridGeometry`] — where cells are; [`Extrinsics`], [`Pose`] — frames.
//! * [`Grid`] with [`RiGrid`] (owned, fixed size) and [`GridView`] (caller's memory).
//! * [`CellState`] — read-out; [`stats`] — step height and confidence bounds.
//! * [`SpeedTable`] — RI → maximum speed; [`Grid::advise_speed`] — the advised speed
//!   over a [`Corridor`] ahead of the vehicle ([`corridor`]).
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(
    not(test),
    warn(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod cell;
pub mod config;
pub mod corridor;
pub mod frames;
pub mod geometry;
pub mod grid;
pub mod ingest;
pub mod lattice;
pub mod noise;
pub mod plane;
pub mod speed;
pub mod stats;
pub mod tracked;
mod validity;
pub mod welford;

pub use cell::{CellKind, CellState};
pub use config::{Config, ConfigError};
pub use corridor::{
    Advice, AdviceConfig, AdviceError, Corridor, CorridorCounts, SpeedLimit, Statistic,
    UnknownPolicy,
};
pub use frames::{Extrinsics, FrameError, Pose};
pub use geometry::GridGeometry;
pub use grid::{
    CellStorage, CellsOwn, Grid, GridSummary, GridView, PushBlock, ReadoutError, RiGrid, RoughCell,
    ELEVATION_LIMIT_M,
};
pub use ingest::{IngestError, IngestStats};
pub use lattice::{Lattice, LatticeError};
pub use noise::RangeNoise;
pub use plane::{PlaneFit, PlaneFitParts};
pub use speed::{SpeedBreakpoint, SpeedTable, SpeedTableError};
pub use tracked::{Forgetting, FrameEnd, TrackError, Tracked, TrackedParts, TrackedPartsError};
pub use welford::{Accumulator, BlockOutcome, Welford, Welford64};

/// Re-export of `glam`, so callers can build transforms without pinning it themselves.
pub use glam;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;
