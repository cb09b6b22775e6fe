//! A cell for rolling maps: optional exponential forgetting, a per-cell age, and the
//! sensor-noise variance of its points (for a noise-corrected terrain σ, see
//! [`crate::noise`]).
//!
//! A world-fixed map that follows the vehicle keeps cells for many frames. Over ground
//! that changes (a person walks through, a door opens, dust settles) the points of long
//! ago should stop counting. [`Tracked`] weighs a point `factor^k` after `k` frames
//! ([`Forgetting`]): a weighted Welford whose effective count is the sum of the
//! weights, folded once per frame by [`Grid::end_frame`]. It also counts the frames
//! since each cell last received a point, so that cells nobody has seen for a while are
//! reported as unknown rather than as the ground they used to be.
//!
//! Without forgetting (`factor` = 1) a `Tracked` grid gives *exactly* the numbers of a
//! [`Welford`] grid, bit for bit: the points of a cell go into an embedded [`Welford`]
//! through [`Welford`]'s own block update.
//!
//! ```
//! use ri_core::{Config, Forgetting, RiGrid, Tracked};
//!
//! let mut grid: RiGrid<4, 4, Tracked> = RiGrid::new(Config::PAPER, [0.0, 0.0])?;
//! // Points older than 25 frames keep at most 5 % of their weight; cells not seen for
//! // 100 frames read as empty.
//! let forgetting = Forgetting::from_horizon(25, 0.05, 100)?;
//! for _frame in 0..3 {
//!     let xyz: Vec<f32> = (0..40).flat_map(|i| [0.1, 0.1, 0.01 * (i % 2) as f32]).collect();
//!     grid.ingest_xyz(&xyz)?;
//!     grid.end_frame(&forgetting)?;
//! }
//! assert_eq!(grid.age_frames(0, 0), Some(0));
//! assert!(grid.cell(0, 0).unwrap().is_valid());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use core::fmt;

use glam::Vec3A;

use crate::cell::CellState;
use crate::corridor::{Advice, AdviceConfig, AdviceError};
use crate::frames::Pose;
use crate::grid::{CellStorage, Grid, ReadoutError, INGEST_BLOCK};
use crate::welford::{Accumulator, Welford};

/// Why a forgetting or noise setting was refused (nothing changed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackError {
    /// `factor` is not in (0, 1].
    ForgetFactor,
    /// `horizon_frames` is 0.
    HorizonFrames,
    /// `residual` is not in (0, 1).
    Residual,
    /// `sigma_ref_m` is not a finite number ≥ 0.
    NoiseSigma,
    /// `range_ref_m` is not a finite number > 0.
    NoiseRange,
    /// `exponent` is not a finite number in [0, 4].
    NoiseExponent,
}

impl TrackError {
    /// A message a person can act on, naming the field and its allowed range.
    pub const fn message(&self) -> &'static str {
        match self {
            TrackError::ForgetFactor => "factor must be a number in (0, 1] (1 = no forgetting)",
            TrackError::HorizonFrames => "horizon_frames must be >= 1",
            TrackError::Residual => "residual must be a number in (0, 1)",
            TrackError::NoiseSigma => "sigma_ref_m must be a finite number of metres >= 0",
            TrackError::NoiseRange => "range_ref_m must be a finite number of metres > 0",
            TrackError::NoiseExponent => "exponent must be a finite number in [0, 4]",
        }
    }
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for TrackError {}

/// Exponential forgetting and staleness, applied by [`Grid::end_frame`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Forgetting {
    /// Weight a point keeps per frame, in (0, 1]: after `k` frames it counts
    /// `factor^k`. 1 forgets nothing (and the cells equal [`Welford`]'s bit for bit).
    pub factor: f32,
    /// A cell that received no point for more than this many frames is emptied (reads
    /// as unknown) at the end of a frame; its age is kept. `u32::MAX`: never.
    pub max_age_frames: u32,
}

impl Default for Forgetting {
    fn default() -> Self {
        Self::NONE
    }
}

impl Forgetting {
    /// Forget nothing, never expire: a `Tracked` grid then equals a [`Welford`] grid.
    pub const NONE: Forgetting = Forgetting {
        factor: 1.0,
        max_age_frames: u32::MAX,
    };

    /// The factor under which points `horizon_frames` old keep `residual` of their
    /// weight: `factor = residual^(1 / horizon_frames)`.
    pub fn from_horizon(
        horizon_frames: u32,
        residual: f32,
        max_age_frames: u32,
    ) -> Result<Self, TrackError> {
        if horizon_frames == 0 {
            return Err(TrackError::HorizonFrames);
        }
        if !(residual > 0.0 && residual < 1.0) {
            return Err(TrackError::Residual);
        }
        let factor = libm::pow(f64::from(residual), 1.0 / f64::from(horizon_frames)) as f32;
        let f = Forgetting {
            factor,
            max_age_frames,
        };
        f.validate()?;
        Ok(f)
    }

    /// Checks `factor` ∈ (0, 1] (NaN refused).
    pub const fn validate(&self) -> Result<(), TrackError> {
        if !(self.factor > 0.0 && self.factor <= 1.0) {
            return Err(TrackError::ForgetFactor);
        }
        Ok(())
    }

    /// Whether points lose weight at all.
    pub const fn forgets(&self) -> bool {
        self.factor < 1.0
    }

    /// The fewest frames after which points keep at most `share` (in (0, 1)) of their
    /// weight: `ceil(ln share / ln factor)`. `None` without forgetting or for a share
    /// outside (0, 1).
    pub fn frames_until(&self, share: f64) -> Option<u32> {
        if !(self.forgets() && share > 0.0 && share < 1.0) || self.validate().is_err() {
            return None;
        }
        let k = libm::ceil(libm::log(share) / libm::log(f64::from(self.factor)));
        // A factor within one ulp of 1 can need more frames than u32 holds.
        (k.is_finite() && k >= 0.0 && k <= f64::from(u32::MAX)).then_some(k as u32)
    }
}

/// Past weights below this (in points) are dropped: they no longer change any
/// read-out, and decaying them further would only walk into subnormals.
const MIN_PAST_WEIGHT: f32 = 1.0e-3;

/// Age of a cell that never received a point (the largest age; not [`FRESH`]).
const NEVER: u32 = 0x7FFF_FFFF;
/// Flag bit of `age_frames`: the cell received a point during the current frame.
const FRESH: u32 = 0x8000_0000;

/// A roughness cell with forgetting, an age and sensor-noise bookkeeping (44 bytes).
///
/// * `live` — the points since the last forgetting step, an exact [`Welford`] (updated
///   by [`Welford`]'s own block code, so without forgetting nothing differs).
/// * `past` — the older points as a weighted Welford: effective count W = Σ wᵢ, mean,
///   and M2 = Σ wᵢ (eᵢ − ē)², relative to its own first sample like [`Welford`].
/// * `noise` — the weighted mean elevation-noise variance σ_s² of the points that came
///   with one ([`Grid::ingest_xyz_with_noise`]) and their effective count.
/// * `age_frames` — frames that ended without a point for the cell since its last one
///   (0 while it is being seen), and a flag for "seen during this frame".
///
/// The σ read out is the weighted sample standard deviation Σ wᵢ (eᵢ − ē)² / (W − 1)
/// (frequency weights: with all weights 1 it is the usual n − 1 form).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Tracked {
    live: Welford,
    past_weight: f32,
    past_shift_m: f32,
    past_mean_rel_m: f32,
    past_m2_m2: f32,
    noise_weight: f32,
    noise_var_m2: f32,
    age_frames: u32,
}

// The layout the docs state (44 bytes: a 16-byte `Welford`, 16 of past moments, 8 of
// noise, 4 of age), so a change is a decision, not an accident.
const _: () = assert!(core::mem::size_of::<Tracked>() == 44);

impl Default for Tracked {
    fn default() -> Self {
        Self::EMPTY
    }
}

/// Weighted moments in `f64`: effective count, mean (absolute), M2.
#[derive(Clone, Copy)]
struct Moments {
    weight: f64,
    mean: f64,
    m2: f64,
}

impl Moments {
    /// Chan's combination of two weighted groups (exact for any positive weights).
    fn combine(a: Moments, b: Moments) -> Moments {
        let weight = a.weight + b.weight;
        if weight.is_nan() || weight <= 0.0 {
            return a;
        }
        let delta = b.mean - a.mean;
        Moments {
            weight,
            mean: a.mean + delta * (b.weight / weight),
            m2: a.m2 + b.m2 + delta * delta * (a.weight * b.weight / weight),
        }
    }
}

impl Tracked {
    /// No points, never updated.
    pub const EMPTY: Self = Self {
        live: Welford::EMPTY,
        past_weight: 0.0,
        past_shift_m: 0.0,
        past_mean_rel_m: 0.0,
        past_m2_m2: 0.0,
        noise_weight: 0.0,
        noise_var_m2: 0.0,
        age_frames: NEVER,
    };

    /// Adds one elevation (metres) with weight 1. Returns `false`, changing nothing,
    /// for a non-finite value or a full count.
    pub fn push(&mut self, elevation_m: f32) -> bool {
        let taken = self.live.push(elevation_m);
        if taken {
            self.age_frames = FRESH;
        }
        taken
    }

    /// Adds one elevation (metres) and the variance of its sensor noise along the
    /// elevation (m²). A non-finite or negative variance adds the point without noise
    /// information. Returns `false`, changing nothing, when the point is refused.
    pub fn push_with_noise(&mut self, elevation_m: f32, noise_var_m2: f32) -> bool {
        if !self.push(elevation_m) {
            return false;
        }
        if noise_var_m2.is_finite() && noise_var_m2 >= 0.0 {
            // A running weighted mean: no sum that grows with the count.
            self.noise_weight += 1.0;
            self.noise_var_m2 += (noise_var_m2 - self.noise_var_m2) / self.noise_weight;
        }
        true
    }

    /// The points since the last forgetting step (all points without forgetting).
    pub const fn live(&self) -> &Welford {
        &self.live
    }

    /// Effective number of points, Σ wᵢ (= the count without forgetting).
    pub fn effective_count(&self) -> f32 {
        (f64::from(self.past_weight) + f64::from(self.live.count())) as f32
    }

    /// Frames that ended without a point for this cell since its last point: 0 for a
    /// cell seen in the current or the last frame. `None` if it never had a point (or
    /// was cleared, e.g. scrolled into view).
    pub const fn age_frames(&self) -> Option<u32> {
        let age = self.age_frames & !FRESH;
        if age == NEVER {
            None
        } else {
            Some(age)
        }
    }

    /// Weighted mean sensor-noise variance along the elevation (m²) of the points that
    /// came with one; `None` if none did.
    pub fn sensor_noise_var_m2(&self) -> Option<f32> {
        (self.noise_weight > 0.0).then_some(self.noise_var_m2)
    }

    /// Root of [`Tracked::sensor_noise_var_m2`] (metres): the cell's typical sensor
    /// noise along the elevation.
    pub fn sensor_noise_std_m(&self) -> Option<f32> {
        self.sensor_noise_var_m2().map(|v| libm::sqrtf(v.max(0.0)))
    }

    fn past(&self) -> Moments {
        Moments {
            weight: f64::from(self.past_weight),
            mean: f64::from(self.past_shift_m) + f64::from(self.past_mean_rel_m),
            m2: f64::from(self.past_m2_m2),
        }
    }

    fn live_moments(&self) -> Moments {
        let (n, shift, mean_rel, m2) = self.live.parts();
        Moments {
            weight: f64::from(n),
            mean: f64::from(shift) + f64::from(mean_rel),
            m2: f64::from(m2),
        }
    }

    /// All points: past ⊕ live.
    fn moments(&self) -> Moments {
        Moments::combine(self.past(), self.live_moments())
    }

    /// Mean elevation (metres), `None` when empty.
    pub fn mean(&self) -> Option<f32> {
        if self.past_weight == 0.0 {
            return self.live.mean();
        }
        Some(self.moments().mean as f32)
    }

    /// Weighted sample variance Σ wᵢ (eᵢ − ē)² / (W − 1) (m²); `None` below an
    /// effective count of 2.
    pub fn variance(&self) -> Option<f32> {
        if self.past_weight == 0.0 {
            return self.live.variance();
        }
        let m = self.moments();
        (m.weight >= 2.0).then(|| (m.m2 / (m.weight - 1.0)).max(0.0) as f32)
    }

    /// Weighted sample standard deviation (metres); `None` below an effective count of 2.
    pub fn std(&self) -> Option<f32> {
        self.variance().map(libm::sqrtf)
    }

    /// The terrain's own spread (metres): `sqrt(max(0, s² − mean σ_s²))`, the sample
    /// variance less the mean sensor-noise variance of the cell's points. A cell whose
    /// points came without noise information reads uncorrected (`s`): unknown noise is
    /// never assumed away. `None` below an effective count of 2.
    pub fn terrain_std_m(&self) -> Option<f32> {
        let s2 = f64::from(self.variance()?);
        let noise = f64::from(self.sensor_noise_var_m2().unwrap_or(0.0));
        Some(libm::sqrt((s2 - noise).max(0.0)) as f32)
    }

    /// One frame ends for this cell (what [`Grid::end_frame`] does to each): with
    /// forgetting, every point loses `1 − factor` of its weight; the age advances, and
    /// a cell older than `max_age_frames` is emptied (returns `Ok(true)`). Refuses,
    /// changing nothing, an invalid [`Forgetting`].
    pub fn end_frame(&mut self, forgetting: &Forgetting) -> Result<bool, TrackError> {
        forgetting.validate()?;
        Ok(self.advance(forgetting))
    }

    /// [`Tracked::end_frame`] with a validated `forgetting`: live points join the past
    /// ones, and all lose weight. With `factor` = 1 nothing moves (bit identity).
    fn advance(&mut self, forgetting: &Forgetting) -> bool {
        // Whether it holds points as the frame ends: a cell whose weight runs out in
        // the frame its age passes the limit held them, and expires.
        let had_points = self.live.count() > 0 || self.past_weight > 0.0;
        if forgetting.forgets() {
            // Every point, the frame's own included, keeps `factor` of its weight:
            // during the next frame its new points weigh 1, these `factor`.
            let lambda = f64::from(forgetting.factor);
            let mut all = Moments::combine(self.past(), self.live_moments());
            all.weight *= lambda;
            all.m2 *= lambda;
            if all.weight >= f64::from(MIN_PAST_WEIGHT) {
                // Keep the first sample's shift so stored values stay of the order of
                // the spread (see `Welford`).
                let shift = if self.past_weight > 0.0 {
                    self.past_shift_m
                } else {
                    self.live.parts().1
                };
                self.past_weight = all.weight as f32;
                self.past_shift_m = shift;
                self.past_mean_rel_m = (all.mean - f64::from(shift)) as f32;
                self.past_m2_m2 = all.m2.max(0.0) as f32;
            } else {
                self.clear_past();
            }
            self.live = Welford::EMPTY;
            self.noise_weight *= forgetting.factor;
            if self.noise_weight < MIN_PAST_WEIGHT {
                self.noise_weight = 0.0;
                self.noise_var_m2 = 0.0;
            }
        }
        self.age_frames = if self.age_frames & FRESH != 0 {
            0
        } else if self.age_frames == NEVER {
            NEVER
        } else {
            (self.age_frames + 1).min(NEVER - 1)
        };
        if self.age_frames != NEVER && self.age_frames > forgetting.max_age_frames {
            // Stale: unknown ground, but how long unseen is still worth reporting.
            let age = self.age_frames;
            *self = Self::EMPTY;
            self.age_frames = age;
            return had_points;
        }
        false
    }

    fn clear_past(&mut self) {
        self.past_weight = 0.0;
        self.past_shift_m = 0.0;
        self.past_mean_rel_m = 0.0;
        self.past_m2_m2 = 0.0;
    }
}

impl Accumulator for Tracked {
    const EMPTY: Self = Tracked::EMPTY;

    fn push_point(&mut self, point_m: Vec3A) -> bool {
        self.push(point_m.z)
    }

    /// Weighted Chan combination: exact for two cells that went through the same
    /// frames (forgetting is linear in the weights). Ages: the younger.
    fn merge(&mut self, other: &Self) -> bool {
        let mut live = self.live;
        if !live.merge(&other.live) {
            return false;
        }
        self.live = live;
        if other.past_weight > 0.0 {
            if self.past_weight > 0.0 {
                let m = Moments::combine(self.past(), other.past());
                self.past_weight = m.weight as f32;
                self.past_mean_rel_m = (m.mean - f64::from(self.past_shift_m)) as f32;
                self.past_m2_m2 = m.m2.max(0.0) as f32;
            } else {
                self.past_weight = other.past_weight;
                self.past_shift_m = other.past_shift_m;
                self.past_mean_rel_m = other.past_mean_rel_m;
                self.past_m2_m2 = other.past_m2_m2;
            }
        }
        let w = self.noise_weight + other.noise_weight;
        if w > 0.0 {
            let (wa, wb) = (f64::from(self.noise_weight), f64::from(other.noise_weight));
            let mean = (wa * f64::from(self.noise_var_m2) + wb * f64::from(other.noise_var_m2))
                / (wa + wb);
            self.noise_weight = w;
            self.noise_var_m2 = mean as f32;
        }
        let fresh = (self.age_frames | other.age_frames) & FRESH;
        self.age_frames = (self.age_frames & !FRESH).min(other.age_frames & !FRESH) | fresh;
        true
    }

    fn count(&self) -> u32 {
        if self.past_weight == 0.0 {
            return self.live.count();
        }
        // Saturating float → int: an effective count, rounded down.
        (f64::from(self.past_weight) + f64::from(self.live.count())) as u32
    }

    fn mean_elevation_m(&self) -> Option<f32> {
        self.mean()
    }

    fn roughness_std_m(&self) -> Option<f32> {
        self.std()
    }

    /// The block goes through [`Welford::push_block`] on copies of the cells' live
    /// accumulators (each distinct cell once, in a stack buffer), so runs of points in
    /// one cell are folded exactly as in a [`Welford`] grid.
    fn push_block(
        cells: &mut [Self],
        slots: &[u32],
        x_m: &[f32],
        y_m: &[f32],
        z_m: &[f32],
    ) -> (u64, u64) {
        let (mut accepted, mut full) = (0, 0);
        let chunks = slots
            .chunks(INGEST_BLOCK)
            .zip(x_m.chunks(INGEST_BLOCK))
            .zip(y_m.chunks(INGEST_BLOCK))
            .zip(z_m.chunks(INGEST_BLOCK));
        for (((s, x), y), z) in chunks {
            let (a, f) = push_chunk(cells, s, x, y, z);
            accepted += a;
            full += f;
        }
        (accepted, full)
    }
}

/// [`Tracked::push_block`] for at most [`INGEST_BLOCK`] points.
fn push_chunk(
    cells: &mut [Tracked],
    slots: &[u32],
    x_m: &[f32],
    y_m: &[f32],
    z_m: &[f32],
) -> (u64, u64) {
    let mut local = [Welford::EMPTY; INGEST_BLOCK];
    let mut owner = [0_u32; INGEST_BLOCK];
    // A local slot past `used` is "no cell" to `Welford::push_block`, as an outside slot
    // is to it in a grid: the run structure and the counts stay the same.
    let mut local_slots = [u32::MAX; INGEST_BLOCK];
    let mut used = 0_usize;
    let (mut last_slot, mut last_local) = (u32::MAX, u32::MAX);
    for (dst, &slot) in local_slots.iter_mut().zip(slots) {
        if slot != last_slot {
            last_slot = slot;
            last_local = match cells.get(slot as usize) {
                None => u32::MAX,
                Some(cell) => {
                    let seen = owner.get(..used).unwrap_or(&[]);
                    match seen.iter().position(|&o| o == slot) {
                        Some(j) => j as u32,
                        None => {
                            if let (Some(o), Some(l)) = (owner.get_mut(used), local.get_mut(used)) {
                                *o = slot;
                                *l = cell.live;
                            }
                            used += 1;
                            (used - 1) as u32
                        }
                    }
                }
            };
        }
        *dst = last_local;
    }
    let n = slots.len().min(INGEST_BLOCK);
    let (accepted, full) = Welford::push_block(
        local.get_mut(..used).unwrap_or(&mut []),
        local_slots.get(..n).unwrap_or(&[]),
        x_m,
        y_m,
        z_m,
    );
    for (&slot, w) in owner.iter().zip(&local).take(used) {
        if let Some(cell) = cells.get_mut(slot as usize) {
            if w.count() != cell.live.count() {
                cell.age_frames = FRESH;
            }
            cell.live = *w;
        }
    }
    (accepted, full)
}

/// What one [`Grid::end_frame`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(C)]
pub struct FrameEnd {
    /// Cells that held points as the frame ended and were emptied for being older
    /// than `max_age_frames` (also when the frame's forgetting took their last
    /// weight).
    pub expired: u32,
}

impl<S: CellStorage<Cell = Tracked>> Grid<S> {
    /// Ends a frame: with forgetting, every point loses `1 − factor` of its weight;
    /// every cell ages by one frame, and cells older than `max_age_frames` are emptied.
    /// Call once per sensor frame, after its ingest. Refuses (changing nothing) an
    /// invalid [`Forgetting`].
    pub fn end_frame(&mut self, forgetting: &Forgetting) -> Result<FrameEnd, TrackError> {
        forgetting.validate()?;
        let mut end = FrameEnd::default();
        for cell in self.cells_mut() {
            if cell.advance(forgetting) {
                end.expired = end.expired.saturating_add(1);
            }
        }
        Ok(end)
    }

    /// Frames that ended without a point for logical cell `(col, row)` since its last
    /// one ([`Tracked::age_frames`]); `None` outside the grid or if it never had one.
    pub fn age_frames(&self, col: u32, row: u32) -> Option<u32> {
        self.accumulator(col, row)?.age_frames()
    }

    /// The terrain σ of a valid cell (metres): its σ less the sensor noise
    /// ([`Tracked::terrain_std_m`]).
    pub fn terrain_std_m(&self, col: u32, row: u32) -> Result<f32, ReadoutError> {
        let cell = self
            .accumulator(col, row)
            .ok_or(ReadoutError::OutsideGrid)?;
        if !self.state_of(cell).is_valid() {
            return Err(ReadoutError::NotValid);
        }
        cell.terrain_std_m().ok_or(ReadoutError::NotValid)
    }

    /// [`Grid::advise_speed`] over the noise-corrected map: every valid cell's RI is
    /// its terrain RI, terrain σ / clearance, exactly as [`Grid::write_terrain_ri`]
    /// gives it (the advice comes from what the map shows), and
    /// [`Statistic::MaxRiUpperBound`] bounds the terrain σ as
    /// sqrt(max(0, (f·s)² − mean σ_s²)) from the χ² factor f of the measured s. Which
    /// cells are valid, and so the counts, known share and unknown-ground policy, are
    /// [`Grid::advise_speed`]'s; cells whose points came without noise read as
    /// measured. With no noise anywhere it is [`Grid::advise_speed`] bit for bit.
    ///
    /// [`Statistic::MaxRiUpperBound`]: crate::Statistic::MaxRiUpperBound
    pub fn advise_speed_terrain(
        &self,
        pose: &Pose,
        config: &AdviceConfig,
    ) -> Result<Advice, AdviceError> {
        let clearance_m = self.config().clearance_m;
        self.advise_speed_by(pose, config, &|col, row| {
            let cell = self.accumulator(col, row)?;
            let state = match self.state_of(cell) {
                CellState::Valid {
                    ri,
                    n,
                    mean_m,
                    std_m,
                } => {
                    let noise = cell.sensor_noise_var_m2().unwrap_or(0.0);
                    // Valid cells have a σ; `ri` only if that ever changed (cautious).
                    let ri = cell.terrain_std_m().map_or(ri, |t| t / clearance_m);
                    return Some((
                        CellState::Valid {
                            ri,
                            n,
                            mean_m,
                            std_m,
                        },
                        noise,
                    ));
                }
                s => s,
            };
            Some((state, 0.0))
        })
    }

    /// Writes `value(cell)` per cell, logical row-major, into `out[..cols × rows]`.
    fn write_tracked<T>(
        &self,
        out: &mut [T],
        value: impl Fn(&Tracked) -> T,
    ) -> Result<usize, ReadoutError> {
        let needed = self.geometry().cell_count();
        let got = out.len();
        let out = out
            .get_mut(..needed)
            .ok_or(ReadoutError::BufferTooSmall { needed, got })?;
        let (cols, rows) = (self.geometry().cols(), self.geometry().rows());
        let logical = (0..rows).flat_map(|row| (0..cols).map(move |col| (col, row)));
        for (slot, (col, row)) in out.iter_mut().zip(logical) {
            if let Some(cell) = self.accumulator(col, row) {
                *slot = value(cell);
            }
        }
        Ok(needed)
    }

    /// [`Tracked::age_frames`] per cell (`u32::MAX` for never), logical row-major.
    pub fn write_age_frames(&self, out: &mut [u32]) -> Result<usize, ReadoutError> {
        self.write_tracked(out, |c| c.age_frames().unwrap_or(u32::MAX))
    }

    /// Noise-corrected terrain σ per cell (metres; NaN where not valid).
    pub fn write_terrain_std_m(&self, out: &mut [f32]) -> Result<usize, ReadoutError> {
        self.write_tracked(out, |c| {
            if self.state_of(c).is_valid() {
                c.terrain_std_m().unwrap_or(f32::NAN)
            } else {
                f32::NAN
            }
        })
    }

    /// Noise-corrected RI (terrain σ / clearance) per cell (NaN where not valid).
    pub fn write_terrain_ri(&self, out: &mut [f32]) -> Result<usize, ReadoutError> {
        let written = self.write_terrain_std_m(out)?;
        let clearance_m = self.config().clearance_m;
        // Only the numbers: NaN / h would be a NaN of unspecified sign and payload.
        for v in out.iter_mut().take(written).filter(|v| !v.is_nan()) {
            *v /= clearance_m;
        }
        Ok(written)
    }
}

/// A [`Tracked`] cell's stored state as plain numbers, for front ends that move cells
/// between processes (Python pickles, partial rolling maps merged elsewhere), as
/// [`Welford::parts`] and [`crate::PlaneFitParts`] do for the other cells.
/// [`Tracked::from_parts`] rebuilds exactly the cell that gave them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackedParts {
    /// The points since the last forgetting step: [`Welford::parts`]
    /// `(count, shift_m, mean_rel_m, m2_m2)`.
    pub live: (u32, f32, f32, f32),
    /// Effective count of the older, weighted points (Σ wᵢ; 0 without forgetting).
    pub past_weight: f32,
    /// The older points' shift (their first sample, metres).
    pub past_shift_m: f32,
    /// Their weighted mean relative to `past_shift_m` (metres).
    pub past_mean_rel_m: f32,
    /// Their weighted M2, Σ wᵢ (eᵢ − ē)² (m²).
    pub past_m2_m2: f32,
    /// Effective count of the points that came with a sensor-noise variance.
    pub noise_weight: f32,
    /// Their weighted mean elevation-noise variance (m²).
    pub noise_var_m2: f32,
    /// [`Tracked::age_frames`]: `None` for a cell that never had a point.
    pub age_frames: Option<u32>,
    /// Whether the cell received a point during the current (not yet ended) frame.
    pub seen_this_frame: bool,
}

/// Why [`Tracked::from_parts`] refused a cell's parts: no sequence of pushes, merges
/// and frame ends gives them (state read from a file or the network that would
/// otherwise turn into a NaN or a made-up roughness).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackedPartsError {
    /// The live points' parts are impossible ([`Welford::from_parts`] refused them).
    Live,
    /// A stored value is NaN or infinite.
    NonFinite,
    /// `past_weight` or `noise_weight` is negative, or positive below the 0.001 below
    /// which the cell drops weights.
    Weight,
    /// `past_m2_m2` or `noise_var_m2` is negative.
    NegativeMoment,
    /// A weight of 0 with a non-zero shift, mean, M2 or noise variance beside it.
    EmptyWithMoments,
    /// `age_frames` is beyond the largest age a cell keeps (2³¹ − 2).
    Age,
    /// The counts and the age disagree: points but never seen, or seen during this
    /// frame with an age above 0 or no live point.
    CountMismatch,
}

impl TrackedPartsError {
    /// A message a person can act on.
    pub const fn message(&self) -> &'static str {
        match self {
            TrackedPartsError::Live => "the live points' count, shift, mean and M2 are impossible",
            TrackedPartsError::NonFinite => "a stored value is not finite",
            TrackedPartsError::Weight => {
                "past_weight and noise_weight must be 0 or at least 0.001 (never negative)"
            }
            TrackedPartsError::NegativeMoment => "past_m2_m2 and noise_var_m2 must be >= 0",
            TrackedPartsError::EmptyWithMoments => "a zero weight has non-zero moments beside it",
            TrackedPartsError::Age => "age_frames must be at most 2147483646",
            TrackedPartsError::CountMismatch => {
                "the counts and the age disagree (points never seen, or seen this frame \
                 without a live point)"
            }
        }
    }
}

impl fmt::Display for TrackedPartsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl core::error::Error for TrackedPartsError {}

impl Tracked {
    /// The stored state, bit for bit; [`Tracked::from_parts`] rebuilds it.
    pub const fn parts(&self) -> TrackedParts {
        let age = self.age_frames & !FRESH;
        TrackedParts {
            live: self.live.parts(),
            past_weight: self.past_weight,
            past_shift_m: self.past_shift_m,
            past_mean_rel_m: self.past_mean_rel_m,
            past_m2_m2: self.past_m2_m2,
            noise_weight: self.noise_weight,
            noise_var_m2: self.noise_var_m2,
            age_frames: if age == NEVER { None } else { Some(age) },
            seen_this_frame: self.age_frames & FRESH != 0,
        }
    }

    /// Rebuilds a cell from [`Tracked::parts`], bit for bit. Refuses, with the reason,
    /// parts that no sequence of pushes, merges and frame ends produces (see
    /// [`TrackedPartsError`]). What it cannot check: that the noise weight is at most
    /// the points' weight (both are rounded separately, frame after frame).
    pub fn from_parts(parts: TrackedParts) -> Result<Self, TrackedPartsError> {
        let TrackedParts {
            live: (count, shift_m, mean_rel_m, m2_m2),
            past_weight,
            past_shift_m,
            past_mean_rel_m,
            past_m2_m2,
            noise_weight,
            noise_var_m2,
            age_frames,
            seen_this_frame,
        } = parts;
        let live = Welford::from_parts(count, shift_m, mean_rel_m, m2_m2)
            .ok_or(TrackedPartsError::Live)?;
        let values = [
            past_weight,
            past_shift_m,
            past_mean_rel_m,
            past_m2_m2,
            noise_weight,
            noise_var_m2,
        ];
        if !values.iter().all(|v| v.is_finite()) {
            return Err(TrackedPartsError::NonFinite);
        }
        // Weights are 0 or were kept for being at least MIN_PAST_WEIGHT (frame ends
        // drop smaller ones; pushes add 1, merges add weights).
        let weight_ok = |w: f32| w == 0.0 || w >= MIN_PAST_WEIGHT;
        if !(weight_ok(past_weight) && weight_ok(noise_weight)) {
            return Err(TrackedPartsError::Weight);
        }
        if past_m2_m2 < 0.0 || noise_var_m2 < 0.0 {
            return Err(TrackedPartsError::NegativeMoment);
        }
        let past_empty = past_weight == 0.0
            && (past_shift_m != 0.0 || past_mean_rel_m != 0.0 || past_m2_m2 != 0.0);
        if past_empty || (noise_weight == 0.0 && noise_var_m2 != 0.0) {
            return Err(TrackedPartsError::EmptyWithMoments);
        }
        let age = match age_frames {
            None => NEVER,
            Some(a) if a < NEVER => a,
            Some(_) => return Err(TrackedPartsError::Age),
        };
        // A point sets "seen" with age 0; a frame end clears the flag. A cell with
        // points has been seen at some time (scrolling in or clearing empties it).
        let has_points = count > 0 || past_weight > 0.0;
        if (has_points && age == NEVER) || (seen_this_frame && (age != 0 || count == 0)) {
            return Err(TrackedPartsError::CountMismatch);
        }
        Ok(Tracked {
            live,
            past_weight,
            past_shift_m,
            past_mean_rel_m,
            past_m2_m2,
            noise_weight,
            noise_var_m2,
            age_frames: if seen_this_frame { FRESH } else { age },
        })
    }
}
